//! Effects a program adds to the equations of motion from outside the crate.
//!
//! The built-in effects (artificial viscosity and stress, damping, gravity,
//! hourglass control) are fields of [`crate::sim::Model`] that cost nothing
//! when absent. An [`Effect`] is the same for a law of motion mpmsph does not
//! have: a body force, a drag, an elastic foundation, contact with a rigid
//! obstacle. It is called once per rate evaluation (every stage of every
//! step, so any integrator sees it consistently), after the built-in forces
//! and before the prescribed velocities, with the whole state: one virtual
//! call per stage, never per particle. A simulation with no effects runs no
//! extra loop.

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
    /// constant data, so results stay deterministic and checkpoints exact.
    fn accelerate(&self, t: f64, state: &State<D>, particles: &Particles<D>, accel: &mut [Vector<D>]);
}
