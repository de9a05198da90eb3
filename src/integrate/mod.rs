//! Time integrators: they advance a whole [`State`] from one rates function
//! shared by SPH and MPM, so a coupled run has one time discretisation.

mod leapfrog;
mod predictor_corrector;
mod symplectic_euler;

pub use leapfrog::Leapfrog;
pub use predictor_corrector::PredictorCorrector;
pub use symplectic_euler::SymplecticEuler;

use crate::error::Error;
use crate::state::{Rates, State};

/// Anything an integrator can advance: rates of a state at a time, and the
/// constraints (prescribed velocities and stresses) that hold at every instant.
pub trait System<const D: usize> {
    /// All rates at `state` and time `t`.
    fn rates(&mut self, state: &State<D>, t: f64, out: &mut Rates<D>) -> Result<(), Error>;
    /// Overwrite the prescribed components of a state at time `t`.
    fn constrain(&self, state: &mut State<D>, t: f64);
    /// Rates for a kick-first step of size `dt` ([`SymplecticEuler`]):
    /// `out.v` = a(`state`) as [`System::rates`] gives it, and every other
    /// field evaluated with the kicked velocities v + Δt·a (constrained at
    /// t + Δt). Returns the number of rate evaluations it took, or `None` if
    /// the system does not provide it (the default): the integrator then
    /// calls [`System::rates`] twice.
    fn kicked_rates(&mut self, state: &State<D>, t: f64, dt: f64, out: &mut Rates<D>) -> Result<Option<usize>, Error> {
        let _ = (state, t, dt, out);
        Ok(None)
    }
}

/// A time-stepping scheme.
pub trait Integrator<const D: usize>: Send {
    /// Name used in logs and result files.
    fn name(&self) -> &'static str;
    /// Advance `state` from `t` to `t + dt`.
    fn step(&mut self, sys: &mut dyn System<D>, state: &mut State<D>, t: f64, dt: f64) -> Result<(), Error>;
    /// Forget anything cached from earlier steps (call after editing the state by hand).
    fn invalidate(&mut self) {}
    /// Rate evaluations used by the last step.
    fn last_evaluations(&self) -> usize;
    /// What the integrator carries from one step to the next (a cached
    /// acceleration, say), flattened for a checkpoint; empty if nothing.
    fn save(&self) -> Vec<f64> {
        Vec::new()
    }
    /// Restore what [`Integrator::save`] returned, for a state of `n` particles.
    fn restore(&mut self, saved: &[f64], n: usize) -> Result<(), Error> {
        let _ = n;
        if saved.is_empty() {
            Ok(())
        } else {
            Err(Error::invalid(format!("{} checkpoint", self.name()), "this integrator carries nothing between steps"))
        }
    }
}

/// The integrators mpmsph ships, by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorKind {
    /// [`Leapfrog`].
    Leapfrog,
    /// [`PredictorCorrector`].
    PredictorCorrector,
    /// [`SymplecticEuler`].
    SymplecticEuler,
}

impl IntegratorKind {
    /// Name as written in result files.
    pub fn name(self) -> &'static str {
        match self {
            IntegratorKind::Leapfrog => "leapfrog",
            IntegratorKind::PredictorCorrector => "predictor-corrector",
            IntegratorKind::SymplecticEuler => "symplectic-euler",
        }
    }
    /// A boxed integrator of this kind.
    pub fn build<const D: usize>(self) -> Box<dyn Integrator<D>> {
        match self {
            IntegratorKind::Leapfrog => Box::new(Leapfrog::default()),
            IntegratorKind::PredictorCorrector => Box::new(PredictorCorrector::default()),
            IntegratorKind::SymplecticEuler => Box::new(SymplecticEuler::default()),
        }
    }
}
