//! Paper §5.1: run the fixed-end bar 500 steps, reverse every velocity, run 500
//! more. The leapfrog is time-symmetric, so it must retrace the run: velocity
//! back to −v₀ and energy back to E₀ within 1e-8 (round-off accumulates to about
//! 1e-14 here). The predictor–corrector is not symmetric; its accuracy is
//! checked instead as second order in time.

use mpmsph::cases::bar::{self, Method};
use mpmsph::prelude::*;

#[test]
fn leapfrog_reverses_every_method_and_mode() {
    for (method, coupling) in bar::VARIANTS {
        for mode in [10, 1] {
            let mut sim = bar::reversibility(method, Gimp, IntegratorKind::Leapfrog, mode, 0.01, 0.1).unwrap();
            bar::apply_variant(&mut sim, coupling).unwrap();
            let r = bar::run_reversal(&mut sim, 500).unwrap();
            eprintln!(
                "{} {coupling:?} sin({mode}πx): v error {:.2e}, energy drift {:.2e}",
                method.name(),
                r.velocity_error_rel,
                r.energy_drift_rel
            );
            assert!(r.velocity_error_rel < 1e-8, "{} mode {mode}: {:e}", method.name(), r.velocity_error_rel);
            assert!(r.energy_drift_rel < 1e-8, "{} mode {mode}: {:e}", method.name(), r.energy_drift_rel);
        }
    }
}

/// Velocity of the sin(πx) mode at a fixed physical time, for a Courant number.
fn velocity_at(method: Method, coupling: Option<&str>, courant: f64, time: f64) -> Vec<f64> {
    let mut sim = bar::reversibility(method, Gimp, IntegratorKind::PredictorCorrector, 1, 1e-3, courant).unwrap();
    bar::apply_variant(&mut sim, coupling).unwrap();
    let steps = (time / sim.dt()).round() as u64;
    // Land exactly on `time`: the step is adjusted down, never up.
    sim.set_dt(time / steps as f64).unwrap();
    sim.run(steps, |_| {}).unwrap();
    sim.state().v.iter().map(|v| v[0]).collect()
}

#[test]
fn predictor_corrector_is_second_order() {
    for (method, coupling) in bar::VARIANTS {
        let time = 0.6 * bar::transit_time();
        let reference = velocity_at(method, coupling, 0.0125, time);
        let err = |c: f64| {
            let v = velocity_at(method, coupling, c, time);
            let num: f64 = v.iter().zip(&reference).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
            num / reference.iter().map(|b| b * b).sum::<f64>().sqrt()
        };
        let (e1, e2) = (err(0.2), err(0.1));
        eprintln!(
            "{} {coupling:?}: error at C = 0.2: {e1:.3e}, at C = 0.1: {e2:.3e}, ratio {:.2}",
            method.name(),
            e1 / e2
        );
        assert!(e1 / e2 >= 3.5, "{}: ratio {:.2} below 3.5", method.name(), e1 / e2);
    }
}
