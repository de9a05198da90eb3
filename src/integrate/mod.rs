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
    /// Advance `old` from `t` to `t + dt` into `new`, leaving `old` as it
    /// was (what [`crate::sim::Simulation`] calls: `old` is then the state
    /// to fall back on if the step fails, with no copy made for it). `new`
    /// is scratch of any content. The default copies `old` into `new` and
    /// calls [`Integrator::step`]; a scheme that writes every field from
    /// `old` and its rates (yⁿ⁺¹ = yⁿ + Δt F) can skip that copy.
    fn step_into(
        &mut self,
        sys: &mut dyn System<D>,
        old: &State<D>,
        new: &mut State<D>,
        t: f64,
        dt: f64,
    ) -> Result<(), Error> {
        new.clone_from(old);
        self.step(sys, new, t, dt)
    }
    /// Forget anything cached from earlier steps (call after editing the state by hand).
    fn invalidate(&mut self) {}
    /// Rate evaluations used by the last step.
    fn last_evaluations(&self) -> usize;
    /// What the integrator carries from one step to the next (a cached
    /// acceleration, say), flattened for a checkpoint particle by particle
    /// (the same count of numbers for each, in storage order, so that
    /// [`Integrator::permute`] can move them); empty if nothing.
    fn save(&self) -> Vec<f64> {
        Vec::new()
    }
    /// Storage was reordered: the particle at place `order[k]` is now at k.
    /// The default moves what [`Integrator::save`] gives particle by
    /// particle and restores it.
    fn permute(&mut self, order: &[usize]) -> Result<(), Error> {
        let (saved, n) = (self.save(), order.len());
        if saved.is_empty() || n == 0 {
            return Ok(());
        }
        let Some(moved) = crate::particles::permute_blocks(&saved, order) else {
            return Err(Error::invalid(
                format!("{} cache", self.name()),
                format!("{} numbers for {n} particles: not the same count for each", saved.len()),
            ));
        };
        self.restore(&moved, n)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Matrix, Vector};

    /// Oscillators x'' = −x with a stress that follows the strain rate, and
    /// a prescribed velocity on particle 0: every field has a rate.
    struct Springs;

    impl System<2> for Springs {
        fn rates(&mut self, s: &State<2>, _t: f64, out: &mut Rates<2>) -> Result<(), Error> {
            for p in 0..s.len() {
                out.x[p] = s.v[p];
                out.v[p] = -s.x[p];
                out.density[p] = -s.density[p] * s.v[p][0];
                out.strain[p] = Matrix::from_diagonal(&s.v[p]);
                out.stress[p] = out.strain[p] * 3.0;
                out.work[p] = s.stress[p].dot(&out.strain[p]);
            }
            Ok(())
        }
        fn constrain(&self, s: &mut State<2>, t: f64) {
            s.v[0] = Vector::<2>::from([t, 0.0]);
        }
    }

    /// `step_into` leaves the old state untouched and writes exactly what
    /// `step` writes in place, for each shipped integrator and into a spare
    /// buffer of any content (empty, or another state).
    #[test]
    fn step_into_matches_step_and_keeps_the_old_state() {
        let mut old = State::<2>::zeros(5);
        for p in 0..5 {
            old.x[p] = Vector::<2>::from([1.0 + p as f64, -0.5 * p as f64]);
            old.v[p] = Vector::<2>::from([0.3, 0.1 * p as f64]);
            old.density[p] = 1000.0 + p as f64;
            old.stress[p] = Matrix::identity() * p as f64;
        }
        for kind in [IntegratorKind::Leapfrog, IntegratorKind::PredictorCorrector, IntegratorKind::SymplecticEuler] {
            let (mut a, mut b) = (kind.build::<2>(), kind.build::<2>());
            let mut in_place = old.clone();
            let mut from = old.clone();
            let mut spare = State::default();
            for k in 0..3 {
                let t = 0.01 * k as f64;
                a.step(&mut Springs, &mut in_place, t, 0.01).unwrap();
                let before = from.clone();
                b.step_into(&mut Springs, &from, &mut spare, t, 0.01).unwrap();
                assert_eq!(from, before, "{}: the old state changed", kind.name());
                std::mem::swap(&mut from, &mut spare);
                assert_eq!(from, in_place, "{}: step {k} differs", kind.name());
            }
        }
    }
}
