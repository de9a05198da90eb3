//! The stability map: for a method and an integrator, the largest Courant
//! number at which an undamped free vibration stays bounded, found by
//! bisection. The standard cases are the free 1-D bar and the free 2-D
//! block (`scenes/biaxial_2d.toml` without its loads and damping), launched
//! in their first mode with a small broadband part (so that the fastest
//! modes, which set the limit, are present from the start rather than grown
//! from round-off), and run for 20 wave transits.

use crate::cases::bar::{self, Method};
use crate::cases::biaxial::{self, BiaxialSpec};
use crate::error::Error;
use crate::integrate::IntegratorKind;
use crate::kernel::CubicSpline;
use crate::scene::{InitialVelocitySpec, SineSpec, simulation};
use crate::shape::Gimp;
use crate::sim::MAX_COURANT;

/// Wave transits each trial runs for.
pub const TRANSITS: f64 = 20.0;
/// A trial is unstable if its energy ever exceeds this multiple of the start.
pub const ENERGY_LIMIT: f64 = 1.5;

/// One entry of the map.
#[derive(Clone, Debug, serde::Serialize)]
pub struct StabilityPoint {
    /// Dimension of the standard case (1 or 2).
    pub dimension: usize,
    /// Method.
    pub method: &'static str,
    /// Integrator.
    pub integrator: &'static str,
    /// Largest stable Courant number found (the largest allowed if stable there).
    pub courant: f64,
    /// Whether the case was stable at the largest Courant number allowed.
    pub stable_at_max: bool,
    /// Trials run.
    pub trials: usize,
}

/// Run the standard case of `dimension` at `courant`: `Ok(true)` if it stays
/// finite and its energy below [`ENERGY_LIMIT`] times the start for
/// [`TRANSITS`] wave transits.
pub fn is_stable(dimension: usize, method: Method, integrator: IntegratorKind, courant: f64) -> Result<bool, Error> {
    match dimension {
        1 => {
            let v0 = |x: f64| 0.01 * (std::f64::consts::PI * x).cos() + 1e-4 * (37.0 * x).sin();
            let mut sim = bar::free_vibration(method, Gimp, integrator, courant, v0)?;
            let transit = bar::LENGTH / (bar::YOUNG / bar::DENSITY).sqrt();
            bounded(&mut sim, transit)
        }
        2 => {
            let spec = BiaxialSpec::paper(0.1);
            let mut s = biaxial::scene(2, &spec, integrator, bar::Loading::Traction, 5.0, courant)?;
            s.traction.clear();
            s.effects.damping = None;
            s = bar::with_method(s, method);
            let mode = |v: [f64; 2], k: f64| InitialVelocitySpec {
                select: None,
                velocity: v.to_vec(),
                sine: Some(SineSpec { axis: 0, wavenumber: k, phase: 0.5 * std::f64::consts::PI }),
                expression: None,
            };
            s.initial_velocity = vec![mode([0.01, 0.0], std::f64::consts::PI), mode([0.0, 1e-4], 37.0)];
            let mut sim = simulation::<2, _, _>(&s, CubicSpline, Gimp)?;
            bounded(&mut sim, biaxial::transit_time(&spec))
        }
        d => Err(Error::invalid("dimension", format!("the stability map has 1-D and 2-D cases, not {d}-D"))),
    }
}

fn bounded<const D: usize>(
    sim: &mut crate::sim::Simulation<D, CubicSpline, Gimp>,
    transit: f64,
) -> Result<bool, Error> {
    let e0 = sim.diagnostics().energy();
    let steps = (TRANSITS * transit / sim.dt()).ceil() as u64;
    for _ in 0..steps {
        match sim.advance() {
            Ok(()) => {}
            Err(Error::NonFinite { .. }) => return Ok(false),
            Err(e) => return Err(e),
        }
        let e = sim.diagnostics().energy();
        if !(e <= ENERGY_LIMIT * e0) {
            return Ok(false);
        }
    }
    Ok(true)
}

/// The largest stable Courant number of a method and integrator on the
/// standard case, by bisection between 0.05 (checked stable) and
/// [`MAX_COURANT`] in `iterations` halvings.
pub fn largest_stable_courant(
    dimension: usize,
    method: Method,
    integrator: IntegratorKind,
    iterations: usize,
) -> Result<StabilityPoint, Error> {
    let point = |courant, stable_at_max, trials| StabilityPoint {
        dimension,
        method: method.name(),
        integrator: integrator.name(),
        courant,
        stable_at_max,
        trials,
    };
    if is_stable(dimension, method, integrator, MAX_COURANT)? {
        return Ok(point(MAX_COURANT, true, 1));
    }
    let (mut lo, mut hi) = (0.05, MAX_COURANT);
    if !is_stable(dimension, method, integrator, lo)? {
        return Ok(point(0.0, false, 2));
    }
    for _ in 0..iterations {
        let mid = 0.5 * (lo + hi);
        if is_stable(dimension, method, integrator, mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(point(lo, false, 2 + iterations))
}
