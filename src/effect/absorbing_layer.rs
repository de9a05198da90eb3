//! A graded absorbing layer: damping that rises smoothly towards a face.

use super::Effect;
use crate::math::Vector;
use crate::particles::Particles;
use crate::state::State;
use rayon::prelude::*;

/// dv/dt −= α v with α = `strength` · s², s the depth into a layer of
/// `width` metres inside a face (0 at its inner edge, 1 at the face). A wave
/// running into the layer and back out after the face reflects it is damped
/// by exp(−2∫α dx / c) = exp(−2 `strength` `width` / 3c); rising from zero,
/// the damping itself reflects little of a wave much shorter than the layer.
/// It reflects less the wider the layer, at the cost of the particles in it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AbsorbingLayer {
    /// The axis the face is normal to.
    pub axis: usize,
    /// The face is on the high side along `axis` (else the low side).
    pub high: bool,
    /// The face's position along `axis` (m).
    pub face: f64,
    /// The layer's width (m).
    pub width: f64,
    /// The damping at the face (1/s).
    pub strength: f64,
}

impl AbsorbingLayer {
    /// The strength that damps a wave of speed `c` by `reduction` (say
    /// 0.01) going through the layer and back: 3c ln(1/reduction) / (2 width).
    pub fn strength_for(c: f64, width: f64, reduction: f64) -> f64 {
        1.5 * c * (1.0 / reduction).ln() / width
    }

    /// The damping at position `x` (1/s).
    #[inline]
    pub fn damping_at<const D: usize>(&self, x: &Vector<D>) -> f64 {
        let inward = if self.high { self.face - x[self.axis] } else { x[self.axis] - self.face };
        let s = (1.0 - inward / self.width).clamp(0.0, 1.0);
        self.strength * s * s
    }
}

impl<const D: usize> Effect<D> for AbsorbingLayer {
    fn name(&self) -> &str {
        "absorbing layer"
    }
    fn accelerate(&self, _t: f64, state: &State<D>, _p: &Particles<D>, accel: &mut [Vector<D>]) {
        accel.par_iter_mut().zip(state.x.par_iter().zip(&state.v)).with_min_len(crate::PAR_MIN_LEN).for_each(
            |(a, (x, v))| {
                let alpha = self.damping_at(x);
                if alpha > 0.0 {
                    *a -= v * alpha;
                }
            },
        );
    }
}
