//! Mass-proportional damping.

use super::Effect;
use crate::math::Vector;
use crate::particles::Particles;
use crate::state::State;
use rayon::prelude::*;

/// dv/dt −= c v with c (1/s) the damping coefficient: removes kinetic
/// energy at the rate 2c, for quasi-static runs that must settle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Damping(pub f64);

impl<const D: usize> Effect<D> for Damping {
    fn name(&self) -> &str {
        "damping"
    }
    fn accelerate(&self, _t: f64, state: &State<D>, _p: &Particles<D>, accel: &mut [Vector<D>]) {
        let c = self.0;
        accel.par_iter_mut().zip(&state.v).with_min_len(crate::PAR_MIN_LEN).for_each(|(a, v)| *a -= v * c);
    }
}
