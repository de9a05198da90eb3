//! The second-order midpoint predictor–corrector (Monaghan 1989; physics reference §6.1).

use super::{Integrator, System};
use crate::error::Error;
use crate::state::{Rates, State};

/// yⁿ⁺½ = yⁿ + ½Δt F(yⁿ), then yⁿ⁺¹ = yⁿ + Δt F(yⁿ⁺½): second order, two rate
/// evaluations per step, not time-symmetric (its reversal error is O(Δt²)).
#[derive(Debug, Default)]
pub struct PredictorCorrector<const D: usize> {
    y0: State<D>,
    r: Rates<D>,
}

impl<const D: usize> Integrator<D> for PredictorCorrector<D> {
    fn name(&self) -> &'static str {
        "predictor-corrector"
    }
    fn step(&mut self, sys: &mut dyn System<D>, state: &mut State<D>, t: f64, dt: f64) -> Result<(), Error> {
        self.y0.clone_from(state);
        if self.r.x.len() != state.len() {
            self.r = Rates::zeros(state.len());
        }
        sys.rates(state, t, &mut self.r)?;
        state.set_axpy(&self.y0, 0.5 * dt, &self.r);
        sys.constrain(state, t + 0.5 * dt);
        sys.rates(state, t + 0.5 * dt, &mut self.r)?;
        state.set_axpy(&self.y0, dt, &self.r);
        sys.constrain(state, t + dt);
        Ok(())
    }
    fn step_into(
        &mut self,
        sys: &mut dyn System<D>,
        old: &State<D>,
        new: &mut State<D>,
        t: f64,
        dt: f64,
    ) -> Result<(), Error> {
        // `old` is yⁿ itself: no copy of it is needed.
        if self.r.x.len() != old.len() {
            self.r = Rates::zeros(old.len());
        }
        sys.rates(old, t, &mut self.r)?;
        new.set_axpy(old, 0.5 * dt, &self.r);
        sys.constrain(new, t + 0.5 * dt);
        sys.rates(new, t + 0.5 * dt, &mut self.r)?;
        new.set_axpy(old, dt, &self.r);
        sys.constrain(new, t + dt);
        Ok(())
    }
    fn last_evaluations(&self) -> usize {
        2
    }
}
