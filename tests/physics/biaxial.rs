//! Paper §6.1 on the same code path in 2-D and 3-D: a copper plate (plane
//! strain) and a cube, MPM shell and SPH core, under equal compression of
//! 1 MPa on every face. Analytic state σ = −1 MPa·I, ε = −4.0625e-6 (plane
//! strain) or −3.125e-6 (3-D). Targets (issue): every centre-line particle's
//! normal stress and strain within 0.5 %, shear below 0.5 % of 1 MPa, asserted
//! for the default (`consistent`) coupling. The paper coupling's figures are
//! reported by `examples/biaxial_compression.rs` (it misses 0.5 % here).

use mpmsph::cases::bar::Loading;
use mpmsph::cases::biaxial::{self, BiaxialSpec};
use mpmsph::prelude::*;

fn check(r: &biaxial::BiaxialResult, what: &str) {
    eprintln!("{what}: {r:?}");
    assert!(r.max_stress_error_rel < 5e-3, "{what}: stress {:.3e}", r.max_stress_error_rel);
    assert!(r.max_shear_rel < 5e-3, "{what}: shear {:.3e}", r.max_shear_rel);
    assert!(r.strain_error_rel < 5e-3, "{what}: strain {:.3e}", r.strain_error_rel);
}

#[test]
fn plate_under_biaxial_traction_reaches_the_analytic_state() {
    let spec = BiaxialSpec::paper(0.1);
    for loading in [Loading::Traction, Loading::LayerStress] {
        let mut sim = biaxial::build::<2, _>(
            &spec,
            Gimp,
            IntegratorKind::PredictorCorrector,
            loading,
            Box::new(Consistent),
            5.0,
            0.1,
        )
        .unwrap();
        // The layer loading relaxes more slowly (prescribed-stress layers carry
        // mass but no stiffness): 1.2 % after 30 transits, 0.8 % after 60,
        // 0.38 % after 120 (strain 0.63 %); traction: 8.4e-4 from 30 transits on.
        let transits = if loading == Loading::LayerStress { 240.0 } else { 30.0 };
        let r = biaxial::run(&mut sim, &spec, transits).unwrap();
        check(&r, &format!("2-D {}", loading.name()));
    }
}

/// The cube at CI size: cell 0.125 m (4,096 particles, MPM shell 0.25 m = two cells).
#[test]
fn cube_under_triaxial_traction_reaches_the_analytic_state() {
    let mut spec = BiaxialSpec::paper(0.125);
    spec.shell = 0.25;
    let mut sim = biaxial::build::<3, _>(
        &spec,
        Gimp,
        IntegratorKind::PredictorCorrector,
        Loading::Traction,
        Box::new(Consistent),
        5.0,
        0.1,
    )
    .unwrap();
    let r = biaxial::run(&mut sim, &spec, 30.0).unwrap();
    check(&r, "3-D traction");
}
