//! Hard cases (issue 6): each provokes a known failure of particle methods
//! and asserts what "stable" means for it. See the book's "Hard cases".

use mpmsph::cases::bar::{self, Method};
use mpmsph::prelude::*;

#[test]
fn an_automatic_step_follows_the_velocities_and_a_fixed_one_stops_when_they_make_it_unstable() {
    let courant = 0.2;
    let mut sim = bar::free_vibration(Method::Coupled, Gimp, IntegratorKind::Leapfrog, courant, |_| 0.0).unwrap();
    let (dt0, c) = (sim.dt(), (1.28e11f64 / 8960.0).sqrt());
    // Launch the bar at 0.3 c: the limit ℓ/(c + |v|) falls by 1.3, and the
    // next step follows it.
    for v in &mut sim.state_mut().v {
        v[0] = 0.3 * c;
    }
    sim.advance().unwrap();
    let (limit, _) = sim.model.stable_dt(sim.state());
    assert!((sim.dt() / (courant * limit) - 1.0).abs() < 1e-12, "dt {} vs C × limit {}", sim.dt(), courant * limit);
    assert!((sim.dt() / dt0 - 1.0 / 1.3).abs() < 1e-3, "dt fell by {}", dt0 / sim.dt());
    // Stopped again, the step grows back (beyond the hysteresis of DT_MARGIN²).
    for v in &mut sim.state_mut().v {
        v[0] = 0.0;
    }
    sim.advance().unwrap();
    assert!((sim.dt() / dt0 - 1.0).abs() < 1e-3, "dt back to {} of the first", sim.dt() / dt0);
    // Slow motion (|v| ≪ c) changes nothing: the step stays bit for bit.
    let before = sim.dt();
    for v in &mut sim.state_mut().v {
        v[0] = 1e-3 * c;
    }
    sim.advance().unwrap();
    assert_eq!(sim.dt(), before);

    // A fixed step at 0.9 of the limit is fine at rest and stops the run,
    // naming the step and the limit, once the motion makes it unstable.
    let mut sim = bar::free_vibration(Method::Mpm, Gimp, IntegratorKind::PredictorCorrector, courant, |_| 0.0).unwrap();
    let (limit, _) = sim.model.stable_dt(sim.state());
    sim.set_dt(0.9 * limit).unwrap();
    sim.run(3, |_| {}).unwrap();
    for v in &mut sim.state_mut().v {
        v[0] = 0.5 * c;
    }
    match sim.advance() {
        Err(e @ Error::TimeStepTooLarge { .. }) => {
            let msg = e.to_string();
            assert!(msg.contains("at step 4") && msg.contains("Courant"), "{msg}");
        }
        other => panic!("expected TimeStepTooLarge, got {other:?}"),
    }
    assert_eq!(sim.step, 3, "the refused step was not taken");
}

#[test]
fn undamped_runs_of_a_hundred_thousand_steps_keep_energy_within_the_integrators_known_error() {
    // The free bar in its first mode (plus a drift), 10⁵ steps at Courant
    // 0.1, for each method and integrator. Known errors: the leapfrog's
    // energy oscillates within O((ω₁Δt)²) and does not grow; the
    // predictor–corrector (the explicit midpoint rule) multiplies a mode's
    // energy by 1 + (ωΔt)⁴/4 per step, n(ω₁Δt)⁴/4 after n steps.
    let steps = 100_000u64;
    let omega1 = std::f64::consts::PI * (1.28e11f64 / 8960.0).sqrt();
    for method in Method::ALL {
        for integrator in [IntegratorKind::Leapfrog, IntegratorKind::PredictorCorrector] {
            let v0 = |x: f64| 0.01 * (std::f64::consts::PI * x).cos() + 0.002;
            let mut sim = bar::free_vibration(method, Gimp, integrator, 0.1, v0).unwrap();
            let d0 = sim.diagnostics();
            let (mut energy, mut momentum) = (0.0f64, 0.0f64);
            sim.run(steps, |s| {
                if s.step % 100 == 0 {
                    let d = s.diagnostics();
                    energy = energy.max((d.energy() / d0.energy() - 1.0).abs());
                    momentum = momentum.max((d.momentum[0] / d0.momentum[0] - 1.0).abs());
                }
            })
            .unwrap();
            let w = omega1 * sim.dt();
            let bound = match integrator {
                IntegratorKind::Leapfrog => w * w,
                IntegratorKind::PredictorCorrector => steps as f64 * w.powi(4) / 4.0,
            };
            eprintln!(
                "{} {}: energy within {energy:.3e} (bound {bound:.3e}), momentum {momentum:.3e}",
                method.name(),
                integrator.name()
            );
            assert!(
                energy < bound,
                "{} {}: energy off by {energy:e}, bound {bound:e}",
                method.name(),
                integrator.name()
            );
            // Pure SPH and pure MPM conserve momentum exactly; the consistent
            // coupling does too (its drift is reported above).
            assert!(momentum < 1e-12, "{} {}: momentum drift {momentum:e}", method.name(), integrator.name());
        }
    }
}
