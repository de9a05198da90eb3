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
        // In place, yⁿ must be kept aside: a copy, then the same step as
        // `step_into` (the buffer is taken out of `self` for the call).
        let mut y0 = std::mem::take(&mut self.y0);
        y0.clone_from(state);
        let result = self.step_into(sys, &y0, state, t, dt);
        self.y0 = y0;
        result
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
