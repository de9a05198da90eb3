//! Gravity: a uniform body acceleration.

use super::Effect;
use crate::math::Vector;
use crate::particles::Particles;
use crate::state::State;

/// A uniform body acceleration g (m/s²), applied by the coupling on each
/// particle's shares (see [`Effect::body_acceleration`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gravity<const D: usize>(pub Vector<D>);

impl<const D: usize> Effect<D> for Gravity<D> {
    fn name(&self) -> &str {
        "gravity"
    }
    fn accelerate(&self, _t: f64, _s: &State<D>, _p: &Particles<D>, _a: &mut [Vector<D>]) {}
    fn body_acceleration(&self) -> Option<Vector<D>> {
        Some(self.0)
    }
}
