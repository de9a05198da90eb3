//! Rigid translation through both regions, D = 1, 2, 3: a block moving at a
//! constant velocity has no strain rate, so its stress must stay zero to
//! round-off and its velocity must not change. Round-off here means a stress
//! below 1e-12 of the impact stress scale ρ c |u| of that velocity.

use mpmsph::cases::bar::Method;
use mpmsph::cases::block::{self, BlockSpec};
use mpmsph::prelude::*;

fn translate<const D: usize>()
where
    Const<D>: Dim<D>,
{
    let mut spec = BlockSpec::cells(6);
    spec.padding = 3.0;
    let mut sim = block::free::<D, _>(&spec, Method::Coupled, Gimp, IntegratorKind::PredictorCorrector).unwrap();
    // The paper's coupling: the core test; `consistent` has its own (tests/physics/coupling.rs).
    sim.set_coupling(Box::new(Paper));
    let mut u = Vector::<D>::zeros();
    for d in 0..D {
        u[d] = 150.0 * (1.0 - 0.3 * d as f64);
    }
    for v in sim.state_mut().v.iter_mut() {
        *v = u;
    }
    sim.set_courant(0.2).unwrap();
    // Move one and a half cells: every material point crosses a node line.
    let steps = (1.5 * spec.cell / (u.norm() * sim.dt())).ceil() as u64;
    sim.run(steps, |_| {}).unwrap();
    let rho_c_u = 8960.0 * 3779.6 * u.norm();
    let st = sim.state();
    let smax = st.stress.iter().map(|s| s.amax()).fold(0.0, f64::max);
    let dv = st.v.iter().map(|v| (v - u).norm()).fold(0.0, f64::max);
    eprintln!("D = {D}: {steps} steps, max |σ| / ρc|u| = {:.3e}, max |Δv|/|u| = {:.3e}", smax / rho_c_u, dv / u.norm());
    assert!(smax < 1e-12 * rho_c_u, "stress {smax:e} Pa is not round-off");
    assert!(dv < 1e-12 * u.norm(), "velocity changed by {dv:e}");
}

#[test]
fn rigid_translation_keeps_zero_stress_1d() {
    translate::<1>();
}

#[test]
fn rigid_translation_keeps_zero_stress_2d() {
    translate::<2>();
}

#[test]
fn rigid_translation_keeps_zero_stress_3d() {
    translate::<3>();
}
