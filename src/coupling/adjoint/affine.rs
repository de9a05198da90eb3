//! The affine transfer ([`crate::mpm::affine`]) in an adjoint pass with an
//! SPH share: a kick-first step whose unknowns are the SPH particles'
//! velocities and, for the material points, the velocities of the nodes
//! they read.
//!
//! P2G carries each point's velocity and affine moment to the nodes, which
//! makes a node's velocity exact for linear fields from its points alone. So
//! every row of the operator, grid rows and SPH rows reading points through
//! the grid, turns a rigid motion into a pure spin in any configuration; the
//! band correction, set up against such rows, has no moments, so it adds
//! none either. The operator's adjoint forces kick the SPH particles and,
//! for the points, the nodes (every force on a point reaches the nodes it
//! reads); the points then take the kicked grid's velocity and moment whole,
//! and every particle moves with its own kicked velocity. The transfers
//! carry linear and angular momentum from points to nodes and back exactly,
//! and the forces of an operator that reads rigid motions exactly exert no
//! torque: a spinning coupled body keeps its angular momentum.

use super::{AdjointForm, AdjointWorkspace, blended_rows, nominal_and_forces};
use crate::coupling::grid_pass::{GridPass, ViscousInput};
use crate::coupling::{Context, Output, loads, one_way};
use crate::error::Error;
use crate::kernel::Kernel;
use crate::math::{Matrix, Vector};
use crate::mpm::{self, G2pOutput, VelocityTransfer, affine};
use crate::shape::ShapeFn;
use crate::state::State;
use rayon::prelude::*;

/// Whether the pass runs the fused affine step: the affine transfer with
/// an SPH share.
pub(super) fn fused<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    ws: &AdjointWorkspace<D>,
    cx: &Context<'_, D, K, S>,
) -> bool {
    cx.transfer == VelocityTransfer::Apic && ws.shares().any_sph_share
}

/// The step's rates at `state` before the kick: the SPH particles'
/// accelerations, and the points' velocity and moment rates that take them
/// to the kicked grid's over `dt`. [`after_kick`] completes them.
pub(super) fn kicked_rates<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    ws: &mut AdjointWorkspace<D>,
    cx: &Context<'_, D, K, S>,
    state: &State<D>,
    t: f64,
    out: Output<'_, D>,
    dt: f64,
    form: AdjointForm,
) -> Result<(), Error> {
    if form.blend_cells > 0.0 {
        return Err(one_way::apic_needs_a_fused_kick());
    }
    let mut out = out;
    nominal_and_forces(ws, cx, state, t, form, &mut out)?;
    let Output { rates: out, vel_grad, clock } = out;
    let GridPass { stencils, grid, nodal, scatter, moments, .. } = &mut ws.base.grid;
    let mass = &cx.particles.mass;
    ws.f_route.par_iter_mut().zip(out.v.par_iter_mut()).enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(
        |(p, (f, a))| {
            *f = if scatter[p] { std::mem::replace(a, Vector::zeros()) * mass[p] } else { Vector::zeros() };
        },
    );
    let tr = cx.transfer(&state.x, stencils, scatter, t);
    let rule = nodal.get(cx.nodal_velocity);
    mpm::kick_nodes(rule, grid, &tr, &ws.f_route, &mut ws.route, dt);
    let g2p = G2pOutput { accel: &mut ws.acc_grid, dx: &mut out.x, vel_grad: &mut ws.l_grid };
    rule.g2p(grid, &tr, scatter, g2p);
    moments.resize(state.len(), Matrix::zeros());
    affine::moments(cx.grid, grid, &state.x, stencils, scatter, moments);
    affine::rates(state, moments, scatter, dt, out);
    clock.lap("grid kick and G2P");
    if let Some(bv) = &cx.bulk_viscosity {
        // As in the one-way pass, it reaches the points' kinematics a step later.
        let shares = &ws.base.shares;
        let inp = ViscousInput {
            x: &state.x,
            density: &state.density,
            vel_grad,
            share: &shares.grid_share,
            receive: Some(&shares.grid_row),
            t,
        };
        ws.base.grid.add_bulk_viscosity(bv, cx, &inp, &mut out.v);
        clock.lap("bulk viscosity");
    }
    loads::on_particles(cx, &ws.base.shares.alpha, true, t, &state.v, out);
    Ok(())
}

/// After the effects and conditions completed the accelerations: every
/// particle moves with its kicked velocity, the SPH rows read the kicked
/// velocities, the grid rows the kicked nodes (left by [`kicked_rates`]).
pub(super) fn after_kick<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    ws: &mut AdjointWorkspace<D>,
    cx: &Context<'_, D, K, S>,
    state: &State<D>,
    dt: f64,
    out: Output<'_, D>,
    form: AdjointForm,
) {
    let Output { rates: out, vel_grad, clock } = out;
    crate::coupling::kicked_velocities(&state.v, &out.v, dt, &mut ws.w_read);
    blended_rows(ws, cx, &state.x, None, &state.density, form, vel_grad);
    if let Some(band) = &ws.band {
        band.add_velocity_gradient(&ws.w_read, vel_grad);
    }
    out.x.copy_from_slice(&ws.w_read);
    let vel_grad = &*vel_grad;
    out.density.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, d)| {
        *d = -state.density[p] * vel_grad[p].trace();
    });
    clock.lap("SPH kinematics");
}
