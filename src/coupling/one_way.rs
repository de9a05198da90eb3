//! One-way couplings: each particle is advanced by its own scheme, SPH
//! particles by neighbour sums and material points through the grid, each
//! reading the other scheme's particles as a [`ScatterRule`] says.
//!
//! One generic pass serves every rule: the rule is a zero-sized type whose
//! two answers are compiled into the loops, so asking it costs nothing per
//! particle. Any `ScatterRule` is a [`Coupling`].

use super::grid_pass::ViscousInput;
use super::{Context, Coupling, GridPass, Output, Shares, loads};
use crate::error::Error;
use crate::kernel::Kernel;
use crate::math::{Matrix, Vector};
use crate::mpm::affine::{self, AffineInput};
use crate::mpm::{self, G2pOutput, GridState, P2gInput, VelocityTransfer};
use crate::particles::Scheme;
use crate::shape::ShapeFn;
use crate::sph::neighbors::NeighborList;
use crate::sph::{self, ArtificialStress, ArtificialStressTerm, NoPairTerm, SphInput, SphOutput, TensionTensors};
use crate::state::{Rates, State};
use rayon::prelude::*;

/// Who reads whom in a one-way coupling. Implement it on a zero-sized type
/// and the type is a [`Coupling`]:
///
/// ```
/// use mpmsph::coupling::ScatterRule;
/// use mpmsph::particles::Scheme;
///
/// /// The paper's rule, but SPH sums do not see material points.
/// #[derive(Clone, Copy)]
/// struct Blind;
///
/// impl ScatterRule for Blind {
///     fn name(&self) -> &'static str {
///         "blind"
///     }
///     fn sph_sees_points(&self) -> bool {
///         false
///     }
/// }
/// ```
pub trait ScatterRule: Copy + Send + Sync + 'static {
    /// Name used in logs and result files.
    fn name(&self) -> &'static str;
    /// Whether a particle of `scheme` contributes mass, momentum and
    /// internal force to the grid (and receives from it), given whether its
    /// stencil touches a node that some material point activates. The
    /// default is the paper's rule: material points, and SPH particles that
    /// reach an active node.
    fn scatters(&self, scheme: Scheme, touches_active_node: bool) -> bool {
        scheme == Scheme::Mpm || touches_active_node
    }
    /// Whether SPH neighbour sums include material points (default: yes,
    /// the paper's rule).
    fn sph_sees_points(&self) -> bool {
        true
    }
}

/// The coupling of Raymond, Jones & Williams (2016), as the paper describes it.
///
/// - SPH particles inside the support of an active grid node (one touched by a
///   material point) add to that node's mass, momentum and internal force, so
///   the nodes at the edge of the MPM region are complete;
/// - material points inside an SPH particle's support are ordinary neighbours;
/// - with h equal to the cell width, both reaches are one cell: the transition
///   band is one cell wide.
///
/// Statically exact (a uniform stress gives no force, a linear velocity a
/// uniform strain rate), but one-way reads across the band are not the adjoint
/// of each other, so energy and momentum are not conserved (physics reference §5.1).
#[derive(Clone, Copy, Debug, Default)]
pub struct Paper;

impl ScatterRule for Paper {
    fn name(&self) -> &'static str {
        "paper"
    }
}

/// No coupling: the regions ignore each other (each sees a free surface).
/// Useful only as a reference for what the coupling buys.
#[derive(Clone, Copy, Debug, Default)]
pub struct Uncoupled;

impl ScatterRule for Uncoupled {
    fn name(&self) -> &'static str {
        "uncoupled"
    }
    fn scatters(&self, scheme: Scheme, _: bool) -> bool {
        scheme == Scheme::Mpm
    }
    fn sph_sees_points(&self) -> bool {
        false
    }
}

/// The buffers of a one-way coupling: its shares, its grid pass and its SPH
/// sums (each sized when first used).
#[derive(Default)]
pub struct OneWayWorkspace<const D: usize> {
    /// SPH share 1/0 by scheme.
    pub shares: Shares,
    /// The MPM pass.
    pub grid: GridPass<D>,
    sph: SphBuffers<D>,
}

/// What the SPH sums of a one-way coupling keep.
#[derive(Default)]
struct SphBuffers<const D: usize> {
    neighbors: NeighborList,
    candidate: Vec<bool>,
    stress_over_rho2: Vec<Matrix<D>>,
    tension: TensionTensors<D>,
    v_kick: Vec<Vector<D>>,
}

impl<const D: usize> SphBuffers<D> {
    fn resize(&mut self, n: usize) {
        if self.candidate.len() != n {
            self.candidate = vec![true; n];
            self.stress_over_rho2 = vec![Matrix::zeros(); n];
            self.v_kick = vec![Vector::zeros(); n];
        }
    }
}

impl<const D: usize, R: ScatterRule> Coupling<D> for R {
    type Workspace = OneWayWorkspace<D>;

    fn name(&self) -> &'static str {
        ScatterRule::name(self)
    }
    fn prepare<K: Kernel<D>, S: ShapeFn<D>>(
        &self,
        ws: &mut Self::Workspace,
        cx: &Context<'_, D, K, S>,
        x: &[Vector<D>],
    ) -> bool {
        if ws.shares.stale(x.len()) {
            ws.shares.compute(x, &cx.particles.scheme, 0.0, cx.spacing);
        }
        cx.any_sph()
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
        rates(*self, ws, cx, state, t, out, kick)
    }
    fn after_kick<K: Kernel<D>, S: ShapeFn<D>>(
        &self,
        ws: &mut Self::Workspace,
        cx: &Context<'_, D, K, S>,
        state: &State<D>,
        dt: f64,
        out: Output<'_, D>,
    ) {
        sph_kinematics(&mut ws.sph, cx, state, dt, out);
    }
    fn fuses_kick<K: Kernel<D>, S: ShapeFn<D>>(&self, ws: &Self::Workspace, cx: &Context<'_, D, K, S>) -> bool {
        ws.grid.nodal.get(cx.nodal_velocity).fuses_kick()
    }
    fn schemes_changed(&self, ws: &mut Self::Workspace) {
        ws.shares.clear();
    }
    fn grid_state<'w>(&self, ws: &'w Self::Workspace) -> Option<&'w GridState<D>> {
        Some(&ws.grid.grid)
    }
    fn neighbour_searches(&self, ws: &Self::Workspace) -> u64 {
        ws.sph.neighbors.searches()
    }
}

/// The rates of a one-way coupling under `rule`: SPH sums for SPH
/// particles, the grid for material points, external loads by share.
pub(crate) fn rates<const D: usize, K: Kernel<D>, S: ShapeFn<D>, R: ScatterRule>(
    rule: R,
    ws: &mut OneWayWorkspace<D>,
    cx: &Context<'_, D, K, S>,
    state: &State<D>,
    t: f64,
    out: Output<'_, D>,
    kick: Option<f64>,
) -> Result<(), Error> {
    let Output { rates, vel_grad, clock } = out;
    if cx.any_sph() {
        sph_pass(rule, &mut ws.sph, &ws.shares, cx, state, rates, vel_grad);
        clock.lap("SPH");
    }
    if cx.any_mpm() {
        let out = Output { rates: &mut *rates, vel_grad: &mut *vel_grad, clock: &mut *clock };
        mpm_pass(rule, ws, cx, state, t, out, kick)?;
    }
    loads::on_particles(cx, &ws.shares.alpha, ws.shares.any_sph_share, t, &state.v, rates);
    Ok(())
}

/// dx/dt = v for the particles flagged in `who` (SPH particles move with
/// their own velocity), the others left as they are.
fn moves_with<const D: usize>(dx: &mut [Vector<D>], v: &[Vector<D>], who: &[bool]) {
    dx.par_iter_mut().zip(v.par_iter().zip(who)).with_min_len(crate::PAR_MIN_LEN).for_each(|(x, (v, &w))| {
        if w {
            *x = *v;
        }
    });
}

/// SPH's neighbour sums for the SPH particles, with the pair terms the scene
/// names compiled into the loop.
fn sph_pass<const D: usize, K: Kernel<D>, S: ShapeFn<D>, R: ScatterRule>(
    rule: R,
    sb: &mut SphBuffers<D>,
    shares: &Shares,
    cx: &Context<'_, D, K, S>,
    state: &State<D>,
    out: &mut Rates<D>,
    vel_grad: &mut [Matrix<D>],
) {
    sb.resize(state.len());
    if let Some(a) = cx.artificial_stress {
        sb.tension.compute(a, &shares.alpha, &state.stress, &state.density, cx.positive_part);
    }
    let sees = rule.sph_sees_points();
    sb.candidate.par_iter_mut().zip(cx.sph).with_min_len(crate::PAR_MIN_LEN).for_each(|(c, &s)| *c = sees || s);
    sb.neighbors.build_candidates(&state.x, cx.sph, &sb.candidate, cx.h(), cx.particles.permuted_ids());
    sph::stress_over_rho2(&state.stress, &state.density, &mut sb.stress_over_rho2);
    let inp = SphInput {
        x: &state.x,
        v: &state.v,
        density: &state.density,
        stress_over_rho2: &sb.stress_over_rho2,
        mass: &cx.particles.mass,
        volume: cx.volume,
        wave_speed: cx.wave,
        active: cx.sph,
        neighbors: &sb.neighbors,
        h: cx.h(),
    };
    let o = SphOutput { accel: &mut out.v, drho: &mut out.density, vel_grad };
    let k = *cx.kernel;
    let term = |a: ArtificialStress| ArtificialStressTerm {
        r: &sb.tension.r,
        tension: &sb.tension.tension,
        kernel: k,
        inv_w_dp: cx.inv_w_dp,
        params: a,
        reference: cx.reference,
    };
    match (&cx.viscosity, cx.artificial_stress) {
        (None, None) => sph::rates(&k, &NoPairTerm, &inp, o),
        (Some(av), None) => sph::rates(&k, av, &inp, o),
        (None, Some(a)) => sph::rates(&k, &term(a), &inp, o),
        (Some(av), Some(a)) => sph::rates(&k, &(*av, term(a)), &inp, o),
    }
    moves_with(&mut out.x, &state.v, cx.sph);
}

/// The MPM pass under `rule`: stencils and scatter flags, P2G, the nodal
/// solve (with the kick of a fused step) and G2P to the material points.
fn mpm_pass<const D: usize, K: Kernel<D>, S: ShapeFn<D>, R: ScatterRule>(
    rule: R,
    ws: &mut OneWayWorkspace<D>,
    cx: &Context<'_, D, K, S>,
    state: &State<D>,
    t: f64,
    out: Output<'_, D>,
    kick: Option<f64>,
) -> Result<(), Error> {
    let Output { rates: out, vel_grad, clock } = out;
    let (gp, shares) = (&mut ws.grid, &ws.shares);
    gp.resize(state.len());
    gp.grid.reset(cx.grid.num_nodes());
    let outside =
        mpm::stencils(cx.shape, cx.grid, &state.x, &cx.particles.half_size, &gp.all, cx.mpm, &mut gp.stencils);
    if let Some(p) = outside {
        return Err(Error::ParticleOutsideGrid {
            step: 0,
            particle: cx.particles.ids()[p] as usize,
            position: state.x[p].iter().copied().collect(),
        });
    }
    gp.grid.bin(cx.grid, &state.x, cx.particles.by_id());
    // Material points only, all scattering: a node is active iff it
    // receives mass, so the marking pass and the touch tests are skipped.
    let points_only = !shares.any_sph_share && rule.scatters(Scheme::Mpm, true);
    if points_only {
        gp.scatter.copy_from_slice(cx.mpm);
    } else {
        mpm::mark_active(&mut gp.grid, &gp.stencils, cx.mpm);
        let (grid, stencils, scheme, marked) = (&gp.grid, &gp.stencils, &cx.particles.scheme, cx.mpm);
        gp.scatter.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, sc)| {
            *sc = rule.scatters(scheme[p], mpm::touches_active_as(grid, &stencils[p], marked[p]));
        });
    }
    clock.lap("MPM stencils and active nodes");
    mpm::p2g(
        &mut gp.grid,
        &P2gInput {
            v: &state.v,
            volume: cx.volume,
            stress: &state.stress,
            mass: &cx.particles.mass,
            scatter: &gp.scatter,
            stencils: &gp.stencils,
            body_accel: cx.gravity,
            grid_share: None,
            affine: affine_input(cx, &state.x, &state.affine)?,
        },
    );
    loads::through_grid(cx, &state.x, &state.v, t, &shares.grid_share, &mut gp.grid.force);
    if points_only {
        let GridState { active, mass, .. } = &mut gp.grid;
        active.par_iter_mut().zip(&*mass).with_min_len(crate::PAR_MIN_LEN).for_each(|(a, &m)| *a = m > 0.0);
    }
    clock.lap("P2G");
    // A kick is fused only by a rule that can (see `Coupling::fuses_kick`).
    let tr = cx.transfer(&state.x, &gp.stencils, &gp.scatter, t);
    let rule = gp.nodal.get_mut(cx.nodal_velocity);
    rule.solve(&mut gp.grid, &tr, &state.v, &cx.particles.mass, kick);
    rule.g2p(&gp.grid, &tr, cx.mpm, G2pOutput { accel: &mut out.v, dx: &mut out.x, vel_grad: &mut *vel_grad });
    // Without a kick (rates asked for outside a step) the points get the
    // grid's acceleration, as under FLIP.
    if let (VelocityTransfer::Apic, Some(dt)) = (cx.transfer, kick) {
        gp.moments.resize(state.len(), Matrix::zeros());
        affine::moments(cx.grid, &gp.grid, &state.x, &gp.stencils, cx.mpm, &mut gp.moments);
        affine::rates(state, &gp.moments, cx.mpm, dt, &mut *out);
    }
    let (mpm, vel_grad) = (cx.mpm, &*vel_grad);
    out.density.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, d)| {
        if mpm[p] {
            *d = -state.density[p] * vel_grad[p].trace();
        }
    });
    clock.lap("grid nodes and G2P");
    if let Some(bv) = &cx.bulk_viscosity {
        // Under a fused kick the points have moved with the nodal velocities
        // before this force: it reaches their kinematics a step later, as
        // the effects' forces do.
        let inp = ViscousInput {
            x: &state.x,
            density: &state.density,
            vel_grad,
            share: &shares.grid_share,
            receive: Some(cx.mpm),
            t,
        };
        gp.add_bulk_viscosity(bv, cx, &inp, &mut out.v);
        clock.lap("bulk viscosity");
    }
    Ok(())
}

/// The affine part of P2G under the affine transfer for particles at `x`
/// with affine moments `moments` (`None` for FLIP).
pub(crate) fn affine_input<'a, const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    cx: &Context<'a, D, K, S>,
    x: &'a [Vector<D>],
    moments: &'a [Matrix<D>],
) -> Result<Option<AffineInput<'a, D>>, Error> {
    if cx.transfer != VelocityTransfer::Apic {
        return Ok(None);
    }
    let inertia = cx.shape.inertia().ok_or_else(|| apic_needs_constant_inertia(cx.shape.name()))?;
    Ok(Some(AffineInput { x, moments, inv_inertia: 1.0 / (inertia * cx.grid.dx * cx.grid.dx), grid: cx.grid }))
}

/// The error of an affine transfer on a shape function of varying inertia.
pub(crate) fn apic_needs_constant_inertia(shape: &str) -> Error {
    Error::invalid(
        "numerics.transfer",
        format!(
            "`apic` needs a shape function of constant inertia (`quadratic_bspline`, `cubic_bspline`), not `{shape}`"
        ),
    )
}

/// The error of an affine transfer in a step that does not fuse its kick.
pub(crate) fn apic_needs_a_fused_kick() -> Error {
    Error::invalid(
        "numerics.transfer",
        "`apic` runs in the kick-first step (`integrator = \"symplectic-euler\"`) with mass-weighted nodal velocities, and with an SPH share only under a coupling with a sharp band (`consistent`, `paper`; not `blended`)",
    )
}

/// SPH's velocity sums again, with the kicked velocities v + Δt·a of every
/// particle (material points among the neighbours included), and SPH
/// particles moving with them.
fn sph_kinematics<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    sb: &mut SphBuffers<D>,
    cx: &Context<'_, D, K, S>,
    state: &State<D>,
    dt: f64,
    out: Output<'_, D>,
) {
    if !cx.any_sph() {
        return;
    }
    let Output { rates: out, vel_grad, clock } = out;
    super::kicked_velocities(&state.v, &out.v, dt, &mut sb.v_kick);
    let inp = SphInput {
        x: &state.x,
        v: &sb.v_kick,
        density: &state.density,
        stress_over_rho2: &[],
        mass: &cx.particles.mass,
        volume: cx.volume,
        wave_speed: cx.wave,
        active: cx.sph,
        neighbors: &sb.neighbors,
        h: cx.h(),
    };
    let o = SphOutput { accel: &mut out.v, drho: &mut out.density, vel_grad };
    sph::kinematics(cx.kernel, &inp, o);
    moves_with(&mut out.x, &sb.v_kick, cx.sph);
    clock.lap("SPH kinematics");
}
