//! External loads split by share: gravity and tractions act on a particle's
//! SPH share α directly and on its grid share 1 − α through the grid.

use super::Context;
use crate::kernel::Kernel;
use crate::math::Vector;
use crate::shape::{ShapeFn, Stencil};
use crate::state::Rates;
use rayon::prelude::*;

/// Gravity and tractions acting directly on particles, on each particle's
/// SPH share α (1 for SPH and 0 for MPM particles in a one-way coupling).
/// `any_sph_share`: some α is positive (with none every term would be g·0).
pub fn on_particles<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    cx: &Context<'_, D, K, S>,
    alpha: &[f64],
    any_sph_share: bool,
    t: f64,
    out: &mut Rates<D>,
) {
    if let Some(g) = cx.gravity
        && any_sph_share
    {
        out.v.par_iter_mut().zip(alpha).with_min_len(crate::PAR_MIN_LEN).for_each(|(a, &s)| *a += g * s);
    }
    let particles = cx.particles;
    for tr in &cx.bcs.tractions {
        let axis = tr.axis();
        let tv = tr.traction(t);
        for &p in &tr.particles {
            let a = alpha[p];
            if a > 0.0 {
                let lp = particles.half_size[p];
                let area = particles.rest_volume(p) / (2.0 * lp[axis]);
                out.v[p] += tv * (a * area / particles.mass[p]);
            }
        }
    }
}

/// Tractions through the grid: each loaded particle's share of t·A acts at its
/// face point x_p + l_p n, with the hat along the normal and the shape
/// function along the face (a surface integral of the node functions).
pub fn through_grid<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    cx: &Context<'_, D, K, S>,
    x: &[Vector<D>],
    t: f64,
    share: &[f64],
    force: &mut [Vector<D>],
) {
    let mut face = Stencil::<D>::default();
    let particles = cx.particles;
    for tr in &cx.bcs.tractions {
        let axis = tr.axis();
        let tv = tr.traction(t);
        for &p in &tr.particles {
            if share[p] <= 0.0 {
                continue;
            }
            let lp = particles.half_size[p];
            let area = particles.rest_volume(p) / (2.0 * lp[axis]);
            let xs = x[p] + tr.normal * lp[axis];
            let mut lp_face = lp;
            lp_face[axis] = 0.0;
            cx.shape.stencil(cx.grid, &xs, &lp_face, &mut face);
            for (n, w, _) in face.iter() {
                force[n] += tv * (share[p] * area * w);
            }
        }
    }
}
