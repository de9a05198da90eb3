//! The measurements that tell couplings apart, on the 1-D copper bar (MPM on
//! [0, 0.3] and [0.7, 1], SPH between), shared by `examples/coupling_1d.rs` and
//! the tests.

use crate::cases::bar::{self, Loading, Method};
use crate::coupling;
use crate::error::Error;
use crate::integrate::IntegratorKind;
use crate::kernel::CubicSpline;
use crate::math::{Matrix, Vector, sym};
use crate::shape::Gimp;
use crate::sim::Simulation;

/// The couplings compared, by name.
pub const COUPLINGS: [&str; 3] = ["paper", "blended", "consistent"];

/// The default coupling of mpmsph.
pub const DEFAULT: &str = "consistent";

fn with(mut sim: Simulation<1, CubicSpline, Gimp>, name: &str) -> Result<Simulation<1, CubicSpline, Gimp>, Error> {
    let c = coupling::by_name(name).ok_or_else(|| Error::invalid("coupling", format!("unknown coupling `{name}`")))?;
    sim.set_coupling_pass(c);
    Ok(sim)
}

/// Largest |E(t) − E₀|/E₀ of the fixed-end coupled bar vibrating in sin(πx) at
/// 10⁻⁴ c, leapfrog, at each of the step counts in `checkpoints` (ascending).
pub fn energy_excursion(name: &str, courant: f64, checkpoints: &[u64]) -> Result<Vec<f64>, Error> {
    let sim = bar::reversibility(Method::Coupled, Gimp, IntegratorKind::Leapfrog, 1, 1e-4, courant)?;
    let mut sim = with(sim, name)?;
    let e0 = sim.diagnostics().energy();
    let mut exc: f64 = 0.0;
    let mut out = Vec::new();
    let mut step = 0;
    for &c in checkpoints {
        while step < c {
            sim.advance()?;
            exc = exc.max(((sim.diagnostics().energy() - e0) / e0).abs());
            step += 1;
        }
        out.push(exc);
    }
    Ok(out)
}

/// Energy history (step, E/E₀) of the same run, sampled every `every` steps.
pub fn energy_history(name: &str, steps: u64, every: u64) -> Result<Vec<(f64, f64)>, Error> {
    let sim = bar::reversibility(Method::Coupled, Gimp, IntegratorKind::Leapfrog, 1, 1e-4, 0.1)?;
    let mut sim = with(sim, name)?;
    let e0 = sim.diagnostics().energy();
    let mut h = vec![(0.0, 1.0)];
    for k in 1..=steps {
        sim.advance()?;
        if k % every == 0 {
            h.push((k as f64, sim.diagnostics().energy() / e0));
        }
    }
    Ok(h)
}

/// |P(t) − P(0)| / Σ m|v₀| of the free bar started with the zero-mean,
/// asymmetric velocity 10⁻⁴ c (cos πx + cos 2πx), after `steps` leapfrog steps.
pub fn momentum_drift(name: &str, steps: u64) -> Result<f64, Error> {
    let c = bar::wave_speed();
    let pi = std::f64::consts::PI;
    let sim = bar::free_vibration(Method::Coupled, Gimp, IntegratorKind::Leapfrog, 0.1, |x| {
        1e-4 * c * ((pi * x).cos() + (2.0 * pi * x).cos())
    })?;
    let mut sim = with(sim, name)?;
    let scale: f64 = sim.state().v.iter().zip(&sim.model.particles.mass).map(|(v, m)| m * v.norm()).sum();
    let p0 = sim.diagnostics().momentum;
    sim.run(steps, |_| {})?;
    Ok((sim.diagnostics().momentum - p0).norm() / scale)
}

/// (strain-rate patch error, largest interior force under uniform stress / σ₀A)
/// of the free bar, interior meaning one operator reach (0.25 m) from the ends.
pub fn statics(name: &str) -> Result<(f64, f64), Error> {
    let sim = bar::free_vibration(Method::Coupled, Gimp, IntegratorKind::Leapfrog, 0.1, |_| 0.0)?;
    let mut sim = with(sim, name)?;
    let x: Vec<Vector<1>> = sim.state().x.clone();
    let reach = 0.25;
    let interior: Vec<usize> = (0..x.len()).filter(|&p| x[p][0] > reach && x[p][0] < bar::LENGTH - reach).collect();
    let g = Matrix::<1>::new(3.0);
    for (v, x) in sim.state_mut().v.iter_mut().zip(&x) {
        *v = g * x + Vector::repeat(0.5);
    }
    let r = sim.rates()?;
    let patch = interior.iter().map(|&p| (r.strain[p] - sym(&g)).norm() / g.norm()).fold(0.0, f64::max);
    let sigma0 = bar::LOAD;
    let st = sim.state_mut();
    for p in 0..x.len() {
        st.v[p] = Vector::zeros();
        st.stress[p] = Matrix::repeat(-sigma0);
    }
    let r = sim.rates()?;
    let ghost = interior.iter().map(|&p| (r.v[p] * sim.model.particles.mass[p]).norm() / sigma0).fold(0.0, f64::max);
    Ok((patch, ghost))
}

/// Worst interior particle's strain error in the damped compression bar.
pub fn compression_worst(name: &str) -> Result<f64, Error> {
    let sim = bar::compression(Method::Coupled, Gimp, IntegratorKind::PredictorCorrector, Loading::Traction, 5.0, 0.1)?;
    let mut sim = with(sim, name)?;
    Ok(bar::run_compression(&mut sim, 40.0)?.rel_error_worst)
}

/// Largest reversal error ‖v_end + v₀‖/‖v₀‖ over the modes sin(10πx) and sin(πx).
pub fn reversal_error(name: &str) -> Result<f64, Error> {
    let mut worst: f64 = 0.0;
    for mode in [10, 1] {
        let sim = bar::reversibility(Method::Coupled, Gimp, IntegratorKind::Leapfrog, mode, 0.01, 0.1)?;
        let mut sim = with(sim, name)?;
        worst = worst.max(bar::run_reversal(&mut sim, 500)?.velocity_error_rel);
    }
    Ok(worst)
}
