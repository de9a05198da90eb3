//! The one-evaluation symplectic Euler step (kick first): in MPM terms the
//! update-stress-last (USL) step that explicit MPM codes run.

use super::{Integrator, System};
use crate::error::Error;
use crate::state::{Rates, State};

/// vⁿ⁺¹ = vⁿ + Δt a(yⁿ), then every other field yⁿ⁺¹ = yⁿ + Δt F(yⁿ, vⁿ⁺¹):
/// positions move, and strain rates and density rates are measured, with the
/// velocities already kicked. That ordering is what makes the step symplectic
/// and stable up to the same Courant limit as the leapfrog (a forward Euler
/// step, with the old velocities, is unstable for waves at any step).
///
/// First order in the trajectory; for conservative forces the energy error
/// is O(ωΔt) and oscillates without growing. One rate evaluation per step
/// when the [`System`] fuses the kick into its rates ([`System::kicked_rates`]:
/// mpmsph's model does, for everything except an adjoint coupling with an SPH
/// share, where it evaluates twice); two otherwise.
#[derive(Debug, Default)]
pub struct SymplecticEuler<const D: usize> {
    r: Rates<D>,
    kicked: State<D>,
    accel: Vec<nalgebra::SVector<f64, D>>,
    evaluations: usize,
}

impl<const D: usize> Integrator<D> for SymplecticEuler<D> {
    fn name(&self) -> &'static str {
        "symplectic-euler"
    }

    fn step(&mut self, sys: &mut dyn System<D>, state: &mut State<D>, t: f64, dt: f64) -> Result<(), Error> {
        self.rates(sys, state, t, dt)?;
        state.add_kick(dt, &self.r);
        state.add_drift(dt, &self.r);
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
        self.rates(sys, old, t, dt)?;
        // The same sums as the in-place step (yⁿ + Δt·F), written once.
        new.set_axpy(old, dt, &self.r);
        sys.constrain(new, t + dt);
        Ok(())
    }

    fn last_evaluations(&self) -> usize {
        self.evaluations
    }
}

impl<const D: usize> SymplecticEuler<D> {
    /// The step's rates at `state` into `self.r`: accelerations at yⁿ, every
    /// other field with the kicked velocities.
    fn rates(&mut self, sys: &mut dyn System<D>, state: &State<D>, t: f64, dt: f64) -> Result<(), Error> {
        if self.r.x.len() != state.len() {
            self.r = Rates::zeros(state.len());
        }
        match sys.kicked_rates(state, t, dt, &mut self.r)? {
            Some(evaluations) => self.evaluations = evaluations,
            None => {
                // A system that cannot fuse the kick: evaluate at yⁿ for the
                // accelerations, then at (xⁿ, vⁿ⁺¹) for everything else.
                sys.rates(state, t, &mut self.r)?;
                self.accel.clone_from(&self.r.v);
                self.kicked.clone_from(state);
                for (v, a) in self.kicked.v.iter_mut().zip(&self.accel) {
                    *v += a * dt;
                }
                sys.constrain(&mut self.kicked, t + dt);
                sys.rates(&self.kicked, t, &mut self.r)?;
                self.r.v.clone_from(&self.accel);
                self.evaluations = 2;
            }
        }
        Ok(())
    }
}
