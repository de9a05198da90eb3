//! Time-symmetric kick–drift–kick leapfrog.

use super::{Integrator, System};
use crate::error::Error;
use crate::state::{Rates, State};

/// Kick–drift–kick with a symmetric drift:
///
/// 1. vⁿ⁺½ = vⁿ + ½Δt a(xⁿ, ρⁿ, σⁿ);
/// 2. every other field yⁿ⁺¹ = yⁿ + Δt F(ȳ, vⁿ⁺½) with ȳ = ½(yⁿ + yⁿ⁺¹): the
///    drift rates are evaluated at the midpoint, solved by fixed-point iteration
///    (needed because material points move with the grid velocity, which depends
///    on their positions; it contracts like Δt·|∇v|, so two or three evaluations
///    reach round-off);
/// 3. vⁿ⁺¹ = vⁿ⁺½ + ½Δt a(xⁿ⁺¹, ρⁿ⁺¹, σⁿ⁺¹).
///
/// With accelerations that depend only on positions, densities and stresses
/// (no artificial viscosity or damping), reversing every velocity retraces the
/// run to round-off, and for conservative forces the energy error stays bounded
/// and O(Δt²). The last acceleration is reused as the next step's first kick.
#[derive(Debug)]
pub struct Leapfrog<const D: usize> {
    y0: State<D>,
    mid: State<D>,
    prev: State<D>,
    r: Rates<D>,
    accel: Vec<nalgebra::SVector<f64, D>>,
    cached: bool,
    evaluations: usize,
    /// Largest number of drift evaluations per step.
    pub max_iterations: usize,
    /// Convergence threshold of the drift iteration: largest change of a position
    /// (relative to the largest coordinate) and of a density (relative).
    pub tolerance: f64,
}

impl<const D: usize> Default for Leapfrog<D> {
    fn default() -> Self {
        Self {
            y0: State::default(),
            mid: State::default(),
            prev: State::default(),
            r: Rates::default(),
            accel: Vec::new(),
            cached: false,
            evaluations: 0,
            max_iterations: 12,
            tolerance: 4.0 * f64::EPSILON,
        }
    }
}

impl<const D: usize> Integrator<D> for Leapfrog<D> {
    fn name(&self) -> &'static str {
        "leapfrog"
    }

    fn step(&mut self, sys: &mut dyn System<D>, state: &mut State<D>, t: f64, dt: f64) -> Result<(), Error> {
        let n = state.len();
        if self.r.x.len() != n {
            self.r = Rates::zeros(n);
            self.cached = false;
        }
        self.evaluations = 0;
        if !self.cached {
            sys.rates(state, t, &mut self.r)?;
            self.evaluations += 1;
            self.accel.clone_from(&self.r.v);
        }
        for (v, a) in state.v.iter_mut().zip(&self.accel) {
            *v += a * (0.5 * dt);
        }
        sys.constrain(state, t + 0.5 * dt);
        self.y0.clone_from(state);
        self.mid.clone_from(state);
        // Converged when positions and densities stop changing beyond round-off.
        let xmax = state.x.iter().map(|x| x.amax()).fold(0.0, f64::max);
        for k in 0..self.max_iterations {
            sys.rates(&self.mid, t + 0.5 * dt, &mut self.r)?;
            self.evaluations += 1;
            if k > 0 {
                self.prev.clone_from(state);
            }
            state.set_drift(&self.y0, dt, &self.r);
            if k > 0 {
                let p = &self.prev;
                let dx = state.x.iter().zip(&p.x).map(|(a, b)| (a - b).amax()).fold(0.0, f64::max);
                let drho = state.density.iter().zip(&p.density).map(|(a, b)| ((a - b) / b).abs()).fold(0.0, f64::max);
                let smax = state.stress.iter().map(|s| s.amax()).fold(0.0, f64::max);
                let ds = state.stress.iter().zip(&p.stress).map(|(a, b)| (a - b).amax()).fold(0.0, f64::max);
                // Stress is tested too: the stress work is integrated with the
                // midpoint stress, which must itself have converged.
                if dx <= self.tolerance * xmax && drho <= self.tolerance && ds <= self.tolerance * smax {
                    break;
                }
            }
            self.mid.set_midpoint(&self.y0, state, &self.y0.v);
        }
        sys.constrain(state, t + dt);
        sys.rates(state, t + dt, &mut self.r)?;
        self.evaluations += 1;
        self.accel.clone_from(&self.r.v);
        for (v, a) in state.v.iter_mut().zip(&self.accel) {
            *v += a * (0.5 * dt);
        }
        sys.constrain(state, t + dt);
        self.cached = true;
        Ok(())
    }

    fn invalidate(&mut self) {
        self.cached = false;
    }

    fn save(&self) -> Vec<f64> {
        if self.cached { crate::checkpoint::flatten(&self.accel) } else { Vec::new() }
    }

    fn restore(&mut self, saved: &[f64], n: usize) -> Result<(), Error> {
        if saved.is_empty() {
            self.cached = false;
            return Ok(());
        }
        if saved.len() != n * D {
            return Err(Error::invalid(
                "leapfrog checkpoint",
                format!("{} acceleration components saved, {} expected", saved.len(), n * D),
            ));
        }
        self.accel = crate::checkpoint::unflatten(saved);
        self.r = Rates::zeros(n);
        self.cached = true;
        Ok(())
    }

    fn last_evaluations(&self) -> usize {
        self.evaluations
    }
}
