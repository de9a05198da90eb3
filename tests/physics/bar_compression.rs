//! Paper §5.2: the free bar under 1 MPa compression at both ends, damped to
//! rest. Static strain −σ/E = −7.8125e-6 exactly; target: every interior
//! particle within 0.1 % (ten times better than the paper's 1.04 %), for SPH,
//! MPM and the coupled bar with the paper's and the default coupling.

use mpmsph::cases::bar::{self, Loading, Method};
use mpmsph::prelude::*;

fn compress(method: Method, coupling: Option<&str>, loading: Loading) -> bar::CompressionResult {
    let mut sim = bar::compression(method, Gimp, IntegratorKind::PredictorCorrector, loading, 5.0, 0.1).unwrap();
    bar::apply_variant(&mut sim, coupling).unwrap();
    let r = bar::run_compression(&mut sim, 40.0).unwrap();
    eprintln!(
        "{} {coupling:?} {}: mean {:.3e}, worst {:.3e}",
        method.name(),
        loading.name(),
        r.rel_error,
        r.rel_error_worst
    );
    r
}

#[test]
fn traction_gives_analytic_strain_for_every_method() {
    for (m, c) in bar::VARIANTS {
        let r = compress(m, c, Loading::Traction);
        assert!(r.rel_error_worst < 1e-3, "{} {c:?}: worst interior particle {:.3e} off", m.name(), r.rel_error_worst);
    }
}

#[test]
fn paper_layer_loading_with_balancing_traction_is_also_exact() {
    for (m, c) in bar::VARIANTS {
        let r = compress(m, c, Loading::LayerStress);
        assert!(r.rel_error_worst < 1e-3, "{} {c:?}: worst interior particle {:.3e} off", m.name(), r.rel_error_worst);
    }
}

#[test]
fn linear_hat_mpm_bar_reaches_the_same_state() {
    let mut sim =
        bar::compression(Method::Mpm, Linear, IntegratorKind::PredictorCorrector, Loading::Traction, 5.0, 0.1).unwrap();
    let r = bar::run_compression(&mut sim, 40.0).unwrap();
    assert!(r.rel_error_worst < 1e-3, "worst {:.3e}", r.rel_error_worst);
}
