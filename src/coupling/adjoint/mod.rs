//! Adjoint couplings: one strain-rate operator for every particle and forces
//! that are its exact adjoint, so energy and momentum are conserved.
//!
//! Each particle's row of the operator is a blend α·(SPH row) + (1 − α)·(grid
//! row): the grid rows come from P2G, the nodal rule and G2P of the particles
//! with a grid share ([`GridPass`]), the SPH rows from [`operator`]. The
//! consistent coupling adds the band correction ([`band`], set up by
//! `band_setup`), a fixed sparse operator that restores the patch test.
//! Under the affine transfer the material points take the grid's velocity
//! whole in a fused kick (`affine.rs`).

mod affine;
pub mod band;
mod band_constraints;
mod band_setup;
mod band_solver;
pub mod operator;
mod sparse;

pub use band::{BandCorrection, CorrectionReport, Kinematics, NominalRow};
pub use operator::Hourglass;

use super::grid_pass::ViscousInput;
use super::one_way::{self, OneWayWorkspace, Paper};
use super::{Context, Coupling, GridPass, Output, Shares, loads};
use crate::error::Error;
use crate::kernel::Kernel;
use crate::math::{Matrix, Vector};
use crate::mpm::{self, G2pOutput, GridState, P2gInput, RouteWork, VelocityTransfer};
use crate::shape::ShapeFn;
use crate::shape::Stencil;
use crate::sim::StageClock;
use crate::sph::TensionTensors;
use crate::sph::neighbors::NeighborList;
use crate::state::State;
use operator::{ForceInput, SphRows};
use rayon::prelude::*;

/// How an adjoint coupling builds its strain-rate operator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdjointForm {
    /// Width of the linear SPH→MPM blend of α, in cells, centred on the
    /// interface; 0 for a sharp switch.
    pub blend_cells: f64,
    /// Use the kernel-gradient-corrected SPH gradient (Randles–Libersky):
    /// Lₐ = [Σ V (v_b − vₐ) ⊗ ∇W] Mₐ⁻¹ with Mₐ = Σ V (x_b − xₐ) ⊗ ∇W, exact for
    /// linear fields in every dimension and at free surfaces.
    pub corrected_gradient: bool,
    /// Add the band correction: a fixed sparse operator δB, computed from the
    /// initial configuration, that makes the coupled operator reproduce linear
    /// fields and obey the discrete divergence theorem Σₚ Vₚ Bₚq = 0 at every
    /// interior particle of the band.
    pub band_correction: bool,
    /// SPH rows see every neighbour at the velocity it moves with, dx/dt =
    /// α v + (1 − α) v̂ with v̂ = Σᵢ Sᵢ vᵢ the grid velocity at the point, instead
    /// of its own velocity. A material point's own velocity carries components
    /// the grid cannot see (MPM's null space: they strain nothing and move
    /// nothing); read by SPH rows they give those components a stiffness only
    /// the band has, a soft mode that lets the band drift under a stress
    /// gradient. Seen through the grid, the null space stays null; the forces,
    /// the adjoint, reach material points through the grid.
    pub grid_kinematics: bool,
    /// With grid kinematics and FLIP transfers, SPH rows read a material
    /// point at W′v = (2W − W²)v instead of Wv (W the reading above; the
    /// band correction still reads Wv): one Jacobi step of the projection
    /// onto what the grid can represent. The grid velocity is a smoothed
    /// field, Wv = v + O(Δx²) v″ for a smooth v, so SPH rows reading it next
    /// to SPH particles read at their own velocity see a step of that size
    /// at the interface, which reflects waves; W′v = v + O(Δx⁴), while a
    /// mode the grid cannot see (Wv = 0) stays unseen, and W′'s spectrum
    /// stays in [0, 1] as W's does.
    pub sharpened_kinematics: bool,
}

/// The one-cell linear blend (physics reference §5.1): α = 1 in SPH, 0 in MPM,
/// linear across one cell centred on the interface; SPH rows use the adjoint
/// weights m_b/ρₐ; forces are the exact adjoint. Conserves energy and momentum,
/// but leaves ghost forces in the band (a uniform stress is not in equilibrium
/// there).
#[derive(Clone, Copy, Debug, Default)]
pub struct Blended;

/// Conservative and consistent: the sharp adjoint coupling (each particle's
/// row from its own scheme, forces the exact adjoint) with corrected SPH
/// gradients, grid kinematics and the band correction, so that it conserves
/// energy and momentum *and* passes the patch test (linear velocity → uniform strain rate, uniform
/// stress → no force on any interior particle).
#[derive(Clone, Copy, Debug, Default)]
pub struct Consistent;

impl Blended {
    /// The operator's form.
    pub const FORM: AdjointForm = AdjointForm {
        blend_cells: 1.0,
        corrected_gradient: false,
        band_correction: false,
        grid_kinematics: false,
        sharpened_kinematics: false,
    };
}

impl Consistent {
    /// The operator's form.
    pub const FORM: AdjointForm = AdjointForm {
        blend_cells: 0.0,
        corrected_gradient: true,
        band_correction: true,
        grid_kinematics: true,
        sharpened_kinematics: true,
    };
}

/// The buffers of an adjoint coupling, each sized at its first evaluation.
#[derive(Default)]
pub struct AdjointWorkspace<const D: usize> {
    /// Shares and grid pass; with no SPH share the one-way pass runs on them.
    base: OneWayWorkspace<D>,
    neighbors: NeighborList,
    /// ∇ₐWₐb of every listed pair.
    pair_grad: Vec<Vector<D>>,
    l_sph: Vec<Matrix<D>>,
    l_grid: Vec<Matrix<D>>,
    m_inv: Vec<Matrix<D>>,
    p_stress: Vec<Matrix<D>>,
    vs: Vec<Matrix<D>>,
    acc_grid: Vec<Vector<D>>,
    v_grid: Vec<Vector<D>>,
    /// The velocity each particle moves with (dx/dt).
    w_kin: Vec<Vector<D>>,
    /// The velocity SPH rows and the band read each particle at (see
    /// [`AdjointForm::sharpened_kinematics`]), and its second reading.
    w_read: Vec<Vector<D>>,
    w_twice: Vec<Vector<D>>,
    /// Accelerations routed once through the grid, and the band
    /// correction's, routed apart under sharpened kinematics.
    routed_once: Vec<Vector<D>>,
    band_accel: Vec<Vector<D>>,
    f_route: Vec<Vector<D>>,
    acc_route: Vec<Vector<D>>,
    route: RouteWork<D>,
    band: Option<BandCorrection<D>>,
    tension: TensionTensors<D>,
    /// The SPH deformation gradient from the reference configuration.
    deformation: Vec<Matrix<D>>,
    /// The shares were rebuilt from the state of the last evaluation.
    rebuilt: bool,
}

impl<const D: usize> AdjointWorkspace<D> {
    fn resize(&mut self, n: usize) {
        self.base.grid.resize(n);
        if self.l_sph.len() == n {
            return;
        }
        for m in [&mut self.l_sph, &mut self.l_grid, &mut self.p_stress, &mut self.vs, &mut self.deformation] {
            *m = vec![Matrix::zeros(); n];
        }
        self.m_inv = vec![Matrix::identity(); n];
        for v in [
            &mut self.acc_grid,
            &mut self.v_grid,
            &mut self.w_kin,
            &mut self.w_read,
            &mut self.w_twice,
            &mut self.f_route,
            &mut self.acc_route,
            &mut self.routed_once,
            &mut self.band_accel,
        ] {
            *v = vec![Vector::zeros(); n];
        }
    }

    fn shares(&self) -> &Shares {
        &self.base.shares
    }

    /// Storage reordered: the shares and the band correction move with
    /// their particles; the rest is rebuilt by the next evaluation.
    fn permute(&mut self, order: &[usize]) {
        let mut shares = std::mem::take(&mut self.base.shares);
        let (band, rebuilt) = (self.band.take(), self.rebuilt);
        *self = Self::default();
        shares.permute(order);
        self.base.shares = shares;
        self.band = band.map(|b| b.permute(order));
        self.rebuilt = rebuilt;
    }
}

/// An adjoint coupling is a [`Coupling`] through its [`AdjointForm`].
macro_rules! adjoint_coupling {
    ($ty:ty, $name:literal) => {
        impl<const D: usize> Coupling<D> for $ty {
            type Workspace = AdjointWorkspace<D>;
            fn name(&self) -> &'static str {
                $name
            }
            fn prepare<K: Kernel<D>, S: ShapeFn<D>>(
                &self,
                ws: &mut Self::Workspace,
                cx: &Context<'_, D, K, S>,
                x: &[Vector<D>],
            ) -> bool {
                prepare(ws, cx, x, Self::FORM)
            }
            fn rates<K: Kernel<D>, S: ShapeFn<D>>(
                &self,
                ws: &mut Self::Workspace,
                cx: &Context<'_, D, K, S>,
                state: &State<D>,
                t: f64,
                out: Output<'_, D>,
                kick: Option<f64>,
            ) -> Result<(), Error> {
                match kick {
                    Some(dt) if affine::fused(ws, cx) => affine::kicked_rates(ws, cx, state, t, out, dt, Self::FORM),
                    _ => rates(ws, cx, state, t, out, kick, Self::FORM),
                }
            }
            fn after_kick<K: Kernel<D>, S: ShapeFn<D>>(
                &self,
                ws: &mut Self::Workspace,
                cx: &Context<'_, D, K, S>,
                state: &State<D>,
                dt: f64,
                out: Output<'_, D>,
            ) {
                if affine::fused(ws, cx) {
                    affine::after_kick(ws, cx, state, dt, out, Self::FORM);
                }
            }
            fn fuses_kick<K: Kernel<D>, S: ShapeFn<D>>(&self, ws: &Self::Workspace, cx: &Context<'_, D, K, S>) -> bool {
                // The pass couples every velocity to every other through the
                // band: with an SPH share only the affine transfer, whose
                // points take the kicked grid whole, fuses a kick.
                if ws.shares().any_sph_share {
                    affine::fused(ws, cx)
                } else {
                    ws.base.grid.nodal.get(cx.nodal_velocity).fuses_kick()
                }
            }
            fn schemes_changed(&self, ws: &mut Self::Workspace) {
                ws.base.shares.clear();
            }
            fn permute(&self, ws: &mut Self::Workspace, order: &[usize]) {
                ws.permute(order);
            }
            fn rebuild<K: Kernel<D>, S: ShapeFn<D>>(
                &self,
                ws: &mut Self::Workspace,
                cx: &Context<'_, D, K, S>,
                state: &State<D>,
            ) -> Result<bool, Error> {
                rebuild(ws, cx, state, Self::FORM)
            }
            fn take_rebuilt(&self, ws: &mut Self::Workspace) -> bool {
                std::mem::take(&mut ws.rebuilt)
            }
            fn sph_reads_grid(&self) -> bool {
                true
            }
            fn supports_hourglass(&self) -> bool {
                true
            }
            fn affine_with_sph(&self) -> bool {
                // A point with a share of an SPH row would be two things at once.
                Self::FORM.blend_cells == 0.0
            }
            fn band_report(&self, ws: &Self::Workspace) -> Option<CorrectionReport> {
                ws.band.as_ref().map(|b| b.report)
            }
            fn grid_state<'w>(&self, ws: &'w Self::Workspace) -> Option<&'w GridState<D>> {
                Some(&ws.base.grid.grid)
            }
            fn neighbour_searches(&self, ws: &Self::Workspace) -> u64 {
                ws.neighbors.searches()
            }
        }
    };
}

adjoint_coupling!(Blended, "blended");
adjoint_coupling!(Consistent, "consistent");

/// Shares from the blend of `form` if they are stale; whether SPH sums run.
fn prepare<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    ws: &mut AdjointWorkspace<D>,
    cx: &Context<'_, D, K, S>,
    x: &[Vector<D>],
    form: AdjointForm,
) -> bool {
    if ws.base.shares.stale(x.len()) {
        ws.rebuilt = true;
        ws.base.shares.compute(x, &cx.particles.scheme, form.blend_cells * cx.h(), cx.spacing);
        let held = held_points(cx, x, &ws.base.shares);
        ws.base.shares.hold(&held);
    }
    ws.shares().any_sph_share || cx.any_sph()
}

/// Material points the grid holds next to SPH particles: every node their
/// shape function reaches has every velocity component prescribed, and an
/// SPH particle lies within two supports (its row reads them, or the rows
/// of their neighbours do, which read theirs). Their grid rows read no free
/// velocity, so they would not strain however their SPH neighbours move: a
/// clamp would carry no stress into the SPH body beside it and hold it like
/// a hinge. With SPH rows (see [`Shares::hold`]) they are SPH's own held
/// particles, and the reaction of their stress, the rows' adjoint, holds the body.
fn held_points<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    cx: &Context<'_, D, K, S>,
    x: &[Vector<D>],
    shares: &Shares,
) -> Vec<bool> {
    let n = x.len();
    if cx.node_bcs.is_empty() || !shares.any_sph_share {
        return vec![false; n];
    }
    let mut axes = vec![0u32; cx.grid.num_nodes()];
    for bc in cx.node_bcs {
        for &i in &bc.nodes {
            axes[i] |= 1 << bc.axis;
        }
    }
    let every = (1u32 << D) - 1;
    let (alpha, half_size) = (&shares.alpha, &cx.particles.half_size);
    let held: Vec<bool> = (0..n)
        .into_par_iter()
        .with_min_len(crate::PAR_MIN_LEN)
        .map_init(Stencil::default, |st, p| {
            alpha[p] < 1.0
                && cx.shape.stencil(cx.grid, &x[p], &half_size[p], st)
                && st.iter().all(|(i, w, _)| w <= 1e-12 || axes[i] == every)
        })
        .collect();
    if !held.contains(&true) {
        return held;
    }
    let mut near = NeighborList::default();
    near.build(x, &held, &shares.sph_row, 2.0 * cx.h(), cx.particles.permuted_ids());
    (0..n).map(|p| held[p] && !near.of(p).is_empty()).collect()
}

/// Rebuild the shares and the band correction from `state` (re-typing).
///
/// Energy stays balanced across a rebuild: the forces of every evaluation
/// are the exact adjoint of that evaluation's operator, so the power of
/// the forces is minus the stress power whatever operator it is.
fn rebuild<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    ws: &mut AdjointWorkspace<D>,
    cx: &Context<'_, D, K, S>,
    state: &State<D>,
    form: AdjointForm,
) -> Result<bool, Error> {
    ws.base.shares.clear();
    ws.band = None;
    prepare(ws, cx, &state.x, form);
    if form.band_correction && ws.shares().any_sph_share {
        let mut clock = StageClock::default();
        ws.band = Some(band_setup::solve(ws, cx, state, form, &mut clock)?);
    }
    ws.rebuilt = false;
    Ok(true)
}

/// Stencils, active nodes and scatter flags: nodes touched by a particle
/// with α < 1 are active, and every particle touching an active node
/// scatters (so nodal velocities are complete and grid shares sum to one).
fn stencils<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    gp: &mut GridPass<D>,
    shares: &mut Shares,
    cx: &Context<'_, D, K, S>,
    x: &[Vector<D>],
) -> Result<(), Error> {
    let half_size = &cx.particles.half_size;
    gp.grid.reset(cx.grid.num_nodes());
    let outside = mpm::stencils(cx.shape, cx.grid, x, half_size, &shares.grid_row, &shares.grid_row, &mut gp.stencils);
    if let Some(p) = outside {
        let (particle, position) = (cx.particles.ids()[p] as usize, x[p].iter().copied().collect());
        return Err(Error::ParticleOutsideGrid { step: 0, particle, position });
    }
    gp.grid.bin(cx.grid, x, cx.particles.by_id());
    mpm::mark_active(&mut gp.grid, &gp.stencils, &shares.grid_row);
    // Pure SPH particles (α = 1) need a stencil only if they reach an
    // active node: most of an SPH region never computes its weights.
    mpm::stencils_near_active(cx.shape, cx.grid, &gp.grid, x, half_size, &shares.sph_only, &mut gp.stencils);
    // Under the affine transfer a node's velocity is exact for linear
    // fields from its material points alone, and only they take it back:
    // nodal momentum is theirs, which keeps the transfers conservative.
    let points_only = cx.transfer == VelocityTransfer::Apic;
    let (grid, stencils, alpha, marked) = (&gp.grid, &gp.stencils, &shares.alpha, &shares.grid_row);
    gp.scatter
        .par_iter_mut()
        .zip(shares.grid_share.par_iter_mut())
        .enumerate()
        .with_min_len(crate::PAR_MIN_LEN)
        .for_each(|(p, (sc, share))| {
            *sc = if points_only { marked[p] } else { mpm::touches_active_as(grid, &stencils[p], marked[p]) };
            *share = if *sc { 1.0 - alpha[p] } else { 0.0 };
        });
    Ok(())
}

/// The fields the nominal operator is evaluated at.
struct Fields<'a, const D: usize> {
    x: &'a [Vector<D>],
    v: &'a [Vector<D>],
    rho: &'a [f64],
    /// Pushed to the grid (zero when only L is wanted).
    stress: &'a [Matrix<D>],
    /// The affine moments under the affine transfer (empty otherwise).
    affine: &'a [Matrix<D>],
    t: f64,
}

/// The nominal (uncorrected) coupled velocity gradient of every particle
/// into `vel_grad`, with the stress of `f` also pushed to the grid.
fn core<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    ws: &mut AdjointWorkspace<D>,
    cx: &Context<'_, D, K, S>,
    f: &Fields<'_, D>,
    form: AdjointForm,
    vel_grad: &mut [Matrix<D>],
    clock: &mut StageClock,
) -> Result<(), Error> {
    ws.resize(f.x.len());
    if ws.shares().any_grid_share {
        stencils(&mut ws.base.grid, &mut ws.base.shares, cx, f.x)?;
    }
    clock.lap("stencils");
    // Two material points (α = 0) add nothing to any SPH sum, so their
    // pairs are not listed.
    ws.neighbors.build_one_sided(f.x, &ws.base.shares.sph_row, cx.h(), cx.particles.permuted_ids());
    operator::pair_gradients(cx.kernel, f.x, &ws.neighbors, cx.h(), &mut ws.pair_grad);
    clock.lap("neighbour search and kernel gradients");
    if ws.shares().any_grid_share {
        grid(ws, cx, f)?;
        clock.lap("grid transfer (P2G, nodes, G2P)");
    }
    rows(ws, cx, f, form, vel_grad);
    clock.lap("SPH velocity gradients");
    Ok(())
}

/// The grid's part of the nominal coupled operator: P2G of the particles
/// that scatter, the nodal solve and G2P.
fn grid<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    ws: &mut AdjointWorkspace<D>,
    cx: &Context<'_, D, K, S>,
    f: &Fields<'_, D>,
) -> Result<(), Error> {
    let (gp, shares) = (&mut ws.base.grid, &ws.base.shares);
    let inp = P2gInput {
        v: f.v,
        volume: cx.volume,
        stress: f.stress,
        mass: &cx.particles.mass,
        scatter: &gp.scatter,
        stencils: &gp.stencils,
        body_accel: cx.gravity,
        grid_share: Some(&shares.grid_share),
        affine: one_way::affine_input(cx, f.x, f.affine)?,
    };
    mpm::p2g(&mut gp.grid, &inp);
    loads::through_grid(cx, f.x, f.v, f.t, &shares.grid_share, &mut gp.grid.force);
    let tr = cx.transfer(f.x, &gp.stencils, &gp.scatter, f.t);
    let out = G2pOutput { accel: &mut ws.acc_grid, dx: &mut ws.v_grid, vel_grad: &mut ws.l_grid };
    let rule = gp.nodal.get_mut(cx.nodal_velocity);
    rule.solve(&mut gp.grid, &tr, f.v, &cx.particles.mass, None);
    rule.g2p(&gp.grid, &tr, &gp.scatter, out);
    Ok(())
}

/// The SPH rows' inputs, reading velocities `v`.
/// A macro, so that the borrows of the workspace's fields stay apart.
macro_rules! sph_rows {
    ($ws:expr, $cx:expr, $x:expr, $v:expr, $rho:expr) => {
        SphRows {
            x: $x,
            v: $v,
            density: $rho,
            mass: &$cx.particles.mass,
            alpha: &$ws.base.shares.row,
            neighbors: &$ws.neighbors,
            grad_w: &$ws.pair_grad,
            h: $cx.h(),
        }
    };
}

/// The velocity each particle moves with, and the SPH rows of the nominal
/// operator blended with the grid rows into `vel_grad`.
fn rows<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    ws: &mut AdjointWorkspace<D>,
    cx: &Context<'_, D, K, S>,
    f: &Fields<'_, D>,
    form: AdjointForm,
    vel_grad: &mut [Matrix<D>],
) {
    // SPH rows read it when the form asks for grid kinematics (see
    // AdjointForm::grid_kinematics).
    let (alpha, scatter, v_grid, v) = (&ws.base.shares.alpha, &ws.base.grid.scatter, &ws.v_grid, f.v);
    ws.w_kin.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, w)| {
        let a = alpha[p];
        *w = if scatter[p] && a < 1.0 { v[p] * a + v_grid[p] * (1.0 - a) } else { v[p] };
    });
    if sharpens(cx, form) && ws.shares().any_grid_share {
        sharpen(ws, cx, f);
    } else {
        ws.w_read.copy_from_slice(&ws.w_kin);
    }
    blended_rows(ws, cx, f.x, (!form.grid_kinematics).then_some(f.v), f.rho, form, vel_grad);
}

/// Whether SPH rows read material points at the sharpened velocity
/// ([`AdjointForm::sharpened_kinematics`]); under the affine transfer they
/// read the kicked grid's (see `affine.rs`).
fn sharpens<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(cx: &Context<'_, D, K, S>, form: AdjointForm) -> bool {
    form.grid_kinematics && form.sharpened_kinematics && cx.transfer == VelocityTransfer::Flip
}

/// w_read = 2 w − W w, with w = W v the kinematic velocities.
fn sharpen<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    ws: &mut AdjointWorkspace<D>,
    cx: &Context<'_, D, K, S>,
    f: &Fields<'_, D>,
) {
    let (gp, shares) = (&mut ws.base.grid, &ws.base.shares);
    let tr = cx.transfer(f.x, &gp.stencils, &gp.scatter, f.t);
    let rule = gp.nodal.get_mut(cx.nodal_velocity);
    mpm::read_through_grid(rule, &mut gp.grid, &tr, &ws.w_kin, &cx.particles.mass, &mut ws.w_twice);
    let (alpha, scatter, w, twice) = (&shares.alpha, &gp.scatter, &ws.w_kin, &ws.w_twice);
    ws.w_read.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, r)| {
        let a = alpha[p];
        *r = if scatter[p] && a < 1.0 { w[p] * (2.0 - a) - twice[p] * (1.0 - a) } else { w[p] };
    });
}

/// The SPH rows reading velocities `v` (the workspace's read velocities
/// if `None`), blended with the grid rows into `vel_grad`.
fn blended_rows<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    ws: &mut AdjointWorkspace<D>,
    cx: &Context<'_, D, K, S>,
    x: &[Vector<D>],
    v: Option<&[Vector<D>]>,
    rho: &[f64],
    form: AdjointForm,
    vel_grad: &mut [Matrix<D>],
) {
    let rows = sph_rows!(ws, cx, x, v.unwrap_or(&ws.w_read), rho);
    operator::gradients(&rows, form.corrected_gradient, &mut ws.l_sph, &mut ws.m_inv);
    let (alpha, l_sph, l_grid) = (&ws.base.shares.row, &ws.l_sph, &ws.l_grid);
    vel_grad.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, l)| {
        let a = alpha[p];
        *l = l_sph[p] * a + if a < 1.0 { l_grid[p] * (1.0 - a) } else { Matrix::zeros() };
    });
}

/// Rates for an adjoint coupling: one strain-rate operator for every
/// particle and forces that are its exact adjoint.
fn rates<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    ws: &mut AdjointWorkspace<D>,
    cx: &Context<'_, D, K, S>,
    state: &State<D>,
    t: f64,
    out: Output<'_, D>,
    kick: Option<f64>,
    form: AdjointForm,
) -> Result<(), Error> {
    // With no SPH share anywhere the coupling is plain MPM (no band, no SPH
    // rows, nothing to route): the one-way MPM pass is the same sums without
    // the neighbour search and the SPH passes.
    if !ws.shares().any_sph_share {
        return one_way::rates(Paper, &mut ws.base, cx, state, t, out, kick);
    }
    if cx.transfer == VelocityTransfer::Apic && form.blend_cells > 0.0 {
        return Err(one_way::apic_needs_a_fused_kick());
    }
    let mut out = out;
    nominal_and_forces(ws, cx, state, t, form, &mut out)?;
    let Output { rates: out, vel_grad, clock } = out;
    route_and_gather(ws, cx, state, form, &mut out.v, clock);
    if let Some(bv) = &cx.bulk_viscosity
        && ws.shares().any_grid_share
    {
        let (gp, shares) = (&mut ws.base.grid, &ws.base.shares);
        let inp = ViscousInput {
            x: &state.x,
            density: &state.density,
            vel_grad,
            share: &shares.grid_share,
            receive: None,
            t,
        };
        gp.add_bulk_viscosity(bv, cx, &inp, &mut out.v);
        clock.lap("bulk viscosity");
    }
    out.x.copy_from_slice(&ws.w_kin);
    let vel_grad = &*vel_grad;
    out.density.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, d)| {
        *d = -state.density[p] * vel_grad[p].trace();
    });
    loads::on_particles(cx, &ws.base.shares.alpha, ws.shares().any_sph_share, t, &state.v, out);
    Ok(())
}

/// The coupled velocity gradient of `state` into `out.vel_grad` (with the
/// band correction, set up first if it is due) and its adjoint forces into
/// the accelerations `out.rates.v`: the SPH forces and the band
/// correction's, with the grid's internal forces left on the nodes.
fn nominal_and_forces<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    ws: &mut AdjointWorkspace<D>,
    cx: &Context<'_, D, K, S>,
    state: &State<D>,
    t: f64,
    form: AdjointForm,
    out: &mut Output<'_, D>,
) -> Result<(), Error> {
    let Output { rates, vel_grad, clock } = out;
    if form.band_correction && ws.band.is_none() {
        clock.lap("wave speeds and volumes");
        ws.band = Some(band_setup::solve(ws, cx, state, form, clock)?);
        clock.lap("band correction solve (once)");
    }
    if cx.transfer == VelocityTransfer::Apic
        && let Some(band) = &mut ws.band
    {
        band.follow(&state.x);
    }
    let f = Fields { x: &state.x, v: &state.v, rho: &state.density, stress: &state.stress, affine: &state.affine, t };
    core(ws, cx, &f, form, vel_grad, clock)?;
    let kin = if form.grid_kinematics { &ws.w_kin } else { &state.v };
    if let Some(band) = &ws.band {
        band.add_velocity_gradient(kin, vel_grad);
    }
    let (alpha, m_inv) = (&ws.base.shares.row, &ws.m_inv);
    ws.p_stress.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, ps)| {
        let a = alpha[p];
        let rho = state.density[p];
        *ps = if a > 0.0 { state.stress[p] * m_inv[p].transpose() * (a / (rho * rho)) } else { Matrix::zeros() };
    });
    clock.lap("band correction");
    forces(ws, cx, state, form, vel_grad, &mut rates.v, clock);
    Ok(())
}

/// The SPH forces, the adjoint of the SPH rows (with the pair terms), and
/// the band correction's forces.
fn forces<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    ws: &mut AdjointWorkspace<D>,
    cx: &Context<'_, D, K, S>,
    state: &State<D>,
    form: AdjointForm,
    vel_grad: &[Matrix<D>],
    accel: &mut [Vector<D>],
    clock: &mut StageClock,
) {
    if let Some(a) = cx.artificial_stress {
        ws.tension.compute(a, &ws.base.shares.row, &state.stress, &state.density, cx.positive_part);
    }
    let elastic_hg = cx.hourglass.is_some_and(|h| h.stiffness > 0.0);
    if elastic_hg {
        let rows = sph_rows!(ws, cx, &state.x, &state.v, &state.density);
        operator::deformation_gradients(&rows, cx.reference, &mut ws.deformation);
    }
    let rows = sph_rows!(ws, cx, &state.x, if form.grid_kinematics { &ws.w_read } else { &state.v }, &state.density);
    let fin = ForceInput {
        artificial_stress: cx.artificial_stress.map(|a| (&ws.tension.r[..], cx.inv_w_dp, a, cx.reference)),
        deformation: elastic_hg.then_some((cx.reference, &ws.deformation[..])),
        p: &ws.p_stress,
        vel_grad,
        wave_speed: cx.wave,
        viscosity: cx.viscosity,
        hourglass: cx.hourglass,
    };
    clock.lap("SPH stress tensors");
    operator::forces(cx.kernel, &rows, &fin, accel);
    clock.lap("SPH forces");
    if let Some(band) = &ws.band {
        let volume = cx.volume;
        ws.vs.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, vs)| {
            *vs = state.stress[p] * volume[p];
        });
        if sharpens(cx, form) {
            ws.band_accel.iter_mut().for_each(|a| *a = Vector::zeros());
            band.add_forces(&ws.vs, &cx.particles.mass, &mut ws.band_accel);
        } else {
            band.add_forces(&ws.vs, &cx.particles.mass, accel);
        }
        clock.lap("band correction");
    }
}

/// With grid kinematics, the (1 − α) share of the SPH forces goes back
/// through the grid; then every scattering particle adds its grid forces.
fn route_and_gather<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    ws: &mut AdjointWorkspace<D>,
    cx: &Context<'_, D, K, S>,
    state: &State<D>,
    form: AdjointForm,
    accel: &mut [Vector<D>],
    clock: &mut StageClock,
) {
    if form.grid_kinematics && ws.shares().any_grid_share {
        if sharpens(cx, form) {
            // The SPH rows read W′ = 2W − W² and the band W: the adjoint is
            // 2Wᵀa − WᵀWᵀa + Wᵀb = Wᵀ(2a − Wᵀa + b) for the SPH forces a and
            // the band's b (as accelerations, Wᵀ standing for M⁻¹WᵀM).
            let mut once = std::mem::take(&mut ws.routed_once);
            once.copy_from_slice(accel);
            route_once(ws, cx, state, &mut once);
            let band = &ws.band_accel;
            accel
                .par_iter_mut()
                .zip(once.par_iter().zip(band))
                .with_min_len(crate::PAR_MIN_LEN)
                .for_each(|(a, (o, b))| *a = *a * 2.0 - o + b);
            ws.routed_once = once;
            route_once(ws, cx, state, accel);
        } else {
            route_once(ws, cx, state, accel);
        }
        clock.lap("forces routed through the grid");
    }
    let (scatter, acc_grid) = (&ws.base.grid.scatter, &ws.acc_grid);
    accel.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, a)| {
        if scatter[p] {
            *a += acc_grid[p];
        }
    });
}

/// a ← M⁻¹WᵀM a: the accelerations `accel` of forces on the velocities the
/// SPH rows read, W = α + (1 − α) K, carried to the particles' own
/// velocities. The SPH rows read (1 − α) of a particle's velocity from the
/// grid, so (1 − α) of the force they exert on it goes back through the
/// grid, by the adjoint of the nodal rule the grid velocity was read with.
fn route_once<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    ws: &mut AdjointWorkspace<D>,
    cx: &Context<'_, D, K, S>,
    state: &State<D>,
    accel: &mut [Vector<D>],
) {
    let (gp, shares) = (&mut ws.base.grid, &ws.base.shares);
    let (alpha, scatter, mass) = (&shares.alpha, &gp.scatter, &cx.particles.mass);
    ws.f_route.par_iter_mut().zip(accel.par_iter_mut()).enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(
        |(p, (f, acc))| {
            let a = alpha[p];
            *f = if scatter[p] && a < 1.0 {
                let routed = *acc * ((1.0 - a) * mass[p]);
                *acc *= a;
                routed
            } else {
                Vector::zeros()
            };
        },
    );
    // Routing reads no prescribed value, so the time is immaterial.
    let tr = cx.transfer(&state.x, &gp.stencils, &gp.scatter, 0.0);
    gp.nodal.get(cx.nodal_velocity).route(&mut gp.grid, &tr, &ws.f_route, &mut ws.route, &mut ws.acc_route);
    let (scatter, routed) = (&gp.scatter, &ws.acc_route);
    accel.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, a)| {
        if scatter[p] {
            *a += routed[p];
        }
    });
}
