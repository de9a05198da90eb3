//! Effects: laws of motion added to the equations beyond the stress
//! divergence, built in ([`Gravity`], [`Damping`], [`AbsorbingLayer`]) or a
//! program's own.
//!
//! An [`Effect`] is a body force, a drag, an elastic foundation, contact
//! with a rigid obstacle. It is called once per rate evaluation (every stage
//! of every step, so any integrator sees it consistently), after the
//! coupling's forces and before the prescribed velocities, with the whole
//! state: one virtual call per stage, never per particle. A simulation with
//! no effects runs no extra loop. A uniform acceleration
//! ([`Effect::body_acceleration`], gravity's) is not added to the particles
//! but handed to the coupling, which splits it by share: through the grid for
//! the grid's share, so that held nodes hold against it as they hold against
//! any nodal force. The SPH pair terms (artificial viscosity and stress,
//! hourglass control) are part of the SPH pass, not effects: they change the
//! pair loop it is compiled with.

mod absorbing_layer;
mod damping;
mod gravity;

pub use absorbing_layer::AbsorbingLayer;
pub use damping::Damping;
pub use gravity::Gravity;

use crate::math::Vector;
use crate::particles::Particles;
use crate::state::State;

/// Extra particle accelerations from the state.
///
/// ```
/// use mpmsph::effect::Effect;
/// use mpmsph::math::Vector;
/// use mpmsph::particles::Particles;
/// use mpmsph::state::State;
///
/// /// Linear drag dv/dt −= k v.
/// struct Drag(f64);
///
/// impl<const D: usize> Effect<D> for Drag {
///     fn name(&self) -> &str {
///         "drag"
///     }
///     fn accelerate(&self, _t: f64, state: &State<D>, _p: &Particles<D>, accel: &mut [Vector<D>]) {
///         for (a, v) in accel.iter_mut().zip(&state.v) {
///             *a -= v * self.0;
///         }
///     }
/// }
/// ```
pub trait Effect<const D: usize>: Send + Sync {
    /// Name listed among the active effects.
    fn name(&self) -> &str;
    /// Add this effect's acceleration (m/s²) of every particle to `accel`
    /// (dv/dt, already holding the other forces), for `state` at time `t`.
    /// Must not depend on anything but its arguments and the effect's own
    /// constant data, so results stay deterministic and checkpoints exact;
    /// to single particles out, name them by id ([`Particles::ids`]), not
    /// by storage place, which a run may reorder.
    fn accelerate(&self, t: f64, state: &State<D>, particles: &Particles<D>, accel: &mut [Vector<D>]);
    /// A uniform acceleration of every particle (m/s²) that the coupling
    /// applies by share instead of [`Effect::accelerate`] (see the module);
    /// none by default.
    fn body_acceleration(&self) -> Option<Vector<D>> {
        None
    }
}

/// The effects of a simulation, in the order they were added.
#[derive(Default)]
pub struct Effects<const D: usize> {
    list: Vec<Box<dyn Effect<D>>>,
}

impl<const D: usize> Effects<D> {
    /// Add an effect after the others.
    pub fn push(&mut self, effect: Box<dyn Effect<D>>) {
        self.list.push(effect);
    }

    /// The effects, in order.
    pub fn iter(&self) -> impl Iterator<Item = &dyn Effect<D>> {
        self.list.iter().map(|e| &**e)
    }

    /// The sum of the effects' body accelerations (`None` if none has one).
    pub fn body_acceleration(&self) -> Option<Vector<D>> {
        self.list.iter().filter_map(|e| e.body_acceleration()).reduce(|a, b| a + b)
    }

    /// Every effect's acceleration of every particle added to `accel`, in order.
    pub fn accelerate(&self, t: f64, state: &State<D>, particles: &Particles<D>, accel: &mut [Vector<D>]) {
        for e in &self.list {
            e.accelerate(t, state, particles, accel);
        }
    }
}
