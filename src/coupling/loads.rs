//! External loads split by share: gravity, tractions and viscous boundaries
//! act on a particle's SPH share α directly and on its grid share 1 − α
//! through the grid.

use super::Context;
use crate::bc::ParticleBcs;
use crate::kernel::Kernel;
use crate::math::Vector;
use crate::shape::{ShapeFn, Stencil};
use crate::state::Rates;
use rayon::prelude::*;

/// Every face load at time t: each loaded particle, the axis and outward
/// normal of its face and the traction on it (tractions, then viscous
/// boundaries, which read the particle velocities `v`).
fn face_loads<'a, const D: usize>(
    bcs: &'a ParticleBcs<D>,
    v: &'a [Vector<D>],
    t: f64,
) -> impl Iterator<Item = (usize, usize, Vector<D>, Vector<D>)> + 'a {
    let tractions = bcs.tractions.iter().flat_map(move |tr| {
        let (axis, normal, tv) = (tr.axis(), tr.normal, tr.traction(t));
        tr.particles.iter().map(move |&p| (p, axis, normal, tv))
    });
    let viscous = bcs.viscous.iter().flat_map(move |vb| {
        let (axis, normal) = (vb.axis(), vb.normal);
        vb.particles.iter().enumerate().map(move |(i, &p)| (p, axis, normal, vb.traction(i, &v[p])))
    });
    tractions.chain(viscous)
}

/// Gravity and face loads acting directly on particles, on each particle's
/// SPH share α (1 for SPH and 0 for MPM particles in a one-way coupling).
/// `any_sph_share`: some α is positive (with none every term would be g·0).
/// `v`: the particle velocities.
pub fn on_particles<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    cx: &Context<'_, D, K, S>,
    alpha: &[f64],
    any_sph_share: bool,
    t: f64,
    v: &[Vector<D>],
    out: &mut Rates<D>,
) {
    if let Some(g) = cx.gravity
        && any_sph_share
    {
        out.v.par_iter_mut().zip(alpha).with_min_len(crate::PAR_MIN_LEN).for_each(|(a, &s)| *a += g * s);
    }
    let particles = cx.particles;
    for (p, axis, _, tv) in face_loads(cx.bcs, v, t) {
        let a = alpha[p];
        if a > 0.0 {
            let lp = particles.half_size[p];
            let area = particles.rest_volume(p) / (2.0 * lp[axis]);
            out.v[p] += tv * (a * area / particles.mass[p]);
        }
    }
}

/// Face loads through the grid: each loaded particle's share of t·A acts at
/// its face point x_p + l_p n, with the hat along the normal and the shape
/// function along the face (a surface integral of the node functions).
pub fn through_grid<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    cx: &Context<'_, D, K, S>,
    x: &[Vector<D>],
    v: &[Vector<D>],
    t: f64,
    share: &[f64],
    force: &mut [Vector<D>],
) {
    let mut face = Stencil::<D>::default();
    let particles = cx.particles;
    for (p, axis, normal, tv) in face_loads(cx.bcs, v, t) {
        if share[p] <= 0.0 {
            continue;
        }
        let lp = particles.half_size[p];
        let area = particles.rest_volume(p) / (2.0 * lp[axis]);
        let xs = x[p] + normal * lp[axis];
        let mut lp_face = lp;
        lp_face[axis] = 0.0;
        cx.shape.stencil(cx.grid, &xs, &lp_face, &mut face);
        for (n, w, _) in face.iter() {
            force[n] += tv * (share[p] * area * w);
        }
    }
}
