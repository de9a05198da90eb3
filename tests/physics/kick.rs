//! The kick-first (symplectic Euler) step: the model's fused kick against
//! the integrator's plain two evaluations, and the energy ledger of the
//! update-stress-last MPM step it makes.

use mpmsph::cases::bar::{self, Method};
use mpmsph::cases::block::{self, BlockSpec};
use mpmsph::prelude::*;

/// A system that forwards rates and constraints but not the fused kick, so
/// the integrator falls back to two evaluations.
struct Unfused<'a, S>(&'a mut S);

impl<S: System<2>> System<2> for Unfused<'_, S> {
    fn rates(&mut self, state: &State<2>, t: f64, out: &mut Rates<2>) -> Result<(), Error> {
        self.0.rates(state, t, out)
    }
    fn constrain(&self, state: &mut State<2>, t: f64) {
        self.0.constrain(state, t)
    }
}

fn sheared_sph_block() -> Simulation<2, CubicSpline, Gimp> {
    let spec = BlockSpec::cells(12);
    let mut sim = block::free::<2, _>(&spec, Method::Sph, Gimp, IntegratorKind::SymplecticEuler).unwrap();
    // A one-way coupling: the adjoint ones do not fuse the kick.
    sim.set_coupling(Paper);
    sim.model.viscosity = Some(ArtificialViscosity::default());
    let st = sim.state_mut();
    for (v, x) in st.v.iter_mut().zip(&st.x) {
        *v = Vector::<2>::new(30.0 * (5.0 * x[1]).sin(), 20.0 * (3.0 * x[0]).cos());
    }
    sim
}

/// SPH's fused kick (the force loop, then the velocity sums again with the
/// kicked velocities) is the same arithmetic as two full evaluations whose
/// second one keeps all but the accelerations: positions, velocities,
/// densities and stresses agree to round-off after 100 steps with
/// artificial viscosity (velocity-dependent forces) on.
#[test]
fn the_fused_sph_kick_equals_two_full_evaluations() {
    let mut fused = sheared_sph_block();
    let mut plain = sheared_sph_block();
    let dt = fused.dt();
    fused.set_dt(dt).unwrap();
    let mut st = plain.state().clone();
    let mut integ = SymplecticEuler::<2>::default();
    for k in 0..100 {
        fused.advance().unwrap();
        assert_eq!(fused.last_evaluations(), 1);
        integ.step(&mut Unfused(&mut plain.model), &mut st, k as f64 * dt, dt).unwrap();
        assert_eq!(integ.last_evaluations(), 2);
    }
    let a = fused.state();
    let rel = |f: &dyn Fn(&State<2>, usize) -> f64| {
        let scale = (0..st.len()).map(|p| f(a, p).abs()).fold(0.0, f64::max);
        (0..st.len()).map(|p| (f(a, p) - f(&st, p)).abs()).fold(0.0, f64::max) / scale
    };
    let dx = rel(&|s, p| s.x[p][0] - s.x[p][1]);
    let dv = rel(&|s, p| s.v[p][0] + s.v[p][1]);
    let drho = rel(&|s, p| s.density[p] - 1000.0);
    let ds = rel(&|s, p| s.stress[p][(0, 1)]);
    eprintln!("fused vs two evaluations: x {dx:.1e}, v {dv:.1e}, density {drho:.1e}, stress {ds:.1e}");
    for (what, e) in [("position", dx), ("velocity", dv), ("density", drho), ("stress", ds)] {
        assert!(e < 1e-11, "{what} differs by {e:e}");
    }
}

/// Update-stress-last MPM with FLIP velocities loses mechanical energy: a
/// particle's velocity gains Δt Σᵢ Sᵢₚ aᵢ while the grid did the work with
/// the nodal kicks, and Σₚ mₚ(Σᵢ Sᵢₚ aᵢ)² ≤ Σᵢ mᵢ aᵢ² (Jensen), so each step
/// loses O(Δt²): an exponential decay at a rate ∝ Δt. The free bar's energy
/// never rises beyond the step's O(ω₁Δt) oscillation, and halving Δt halves
/// the decay rate over the same time (ratio 2 ± 0.15; measured 1.97).
#[test]
fn usl_mpm_loses_energy_at_a_rate_proportional_to_the_step() {
    let mut rates = Vec::new();
    for courant in [0.05, 0.025] {
        let v0 = |x: f64| 0.01 * (std::f64::consts::PI * x).cos() + 0.002;
        let mut sim = bar::free_vibration(Method::Mpm, Gimp, IntegratorKind::SymplecticEuler, courant, v0).unwrap();
        let e0 = sim.diagnostics().energy();
        let omega1 = std::f64::consts::PI * (1.28e11f64 / 8960.0).sqrt();
        let w = omega1 * sim.dt();
        let steps = (0.02 / sim.dt()) as u64;
        let mut rise = f64::NEG_INFINITY;
        sim.run(steps, |s| rise = rise.max(s.diagnostics().energy() / e0 - 1.0)).unwrap();
        let end = sim.diagnostics().energy() / e0;
        eprintln!("C {courant}: energy end {end:.4} of start, largest rise {rise:.2e} (ω₁Δt {w:.2e})");
        assert!(rise < w, "C {courant}: energy rose by {rise:e}");
        assert!(end < 1.0, "C {courant}: no loss");
        rates.push(-end.ln());
    }
    let ratio = rates[0] / rates[1];
    eprintln!("decay rate ratio at half the step: {ratio:.3}");
    assert!((ratio - 2.0).abs() < 0.15, "decay rate ratio {ratio}");
}
