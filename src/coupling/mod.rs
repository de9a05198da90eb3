//! How SPH particles and material points see each other: coupling strategies.
//!
//! Every particle carries the full state; a coupling decides which operator
//! reads which particle, and computes the rates. A coupling is a strategy
//! that owns its pass: given a read-only [`Context`] (particles, grid,
//! kernel, shape function, boundary conditions, reference configuration and
//! the volumes and wave speeds of this evaluation) and a workspace of its
//! own, it fills the accelerations, position rates, density rates and
//! velocity gradients. Two families are built in:
//!
//! - **one-way** couplings ([`one_way`], the paper's): each particle is
//!   advanced by its own scheme, reading the other scheme's particles; a
//!   zero-sized [`ScatterRule`] says which particles contribute to the grid
//!   sums and whether SPH sums include material points, compiled into the
//!   pass. Any `ScatterRule` is a coupling: a downstream crate writes one in
//!   a few lines;
//! - **adjoint** couplings ([`adjoint`]): one strain-rate operator B for all
//!   particles, ε̇ = B v, each particle's row a blend α·(SPH row) + (1 − α)·(MPM
//!   row), and forces that are its exact adjoint, F = −Bᵀ(Vσ). Then the stress
//!   power equals the work of the forces and pair forces balance, so energy and
//!   momentum are conserved; the remaining question is static consistency,
//!   which [`Consistent`] settles with a band correction.
//!
//! The model holds its coupling as a [`CouplingPass`] (one dynamic call per
//! evaluation, none per particle): [`Strategy`] pairs a [`Coupling`] with its
//! workspace, so a run allocates only the buffers its coupling reads.

pub mod adjoint;
mod grid_pass;
pub mod loads;
pub mod one_way;
mod shares;

pub use adjoint::{AdjointForm, Blended, Consistent};
pub use grid_pass::GridPass;
pub use one_way::{OneWayWorkspace, Paper, ScatterRule, Uncoupled};
pub use shares::Shares;

use crate::bc::ParticleBcs;
use crate::error::Error;
use crate::grid::Grid;
use crate::kernel::Kernel;
use crate::math::{Matrix, Vector};
use crate::mpm::NodalRule;
use crate::mpm::{GridState, NodeVelocity};
use crate::particles::Particles;
use crate::shape::ShapeFn;
use crate::sim::StageClock;
use crate::sph::{ArtificialStress, ArtificialViscosity};
use crate::state::{Rates, State};
use adjoint::Hourglass;

/// The kicked velocities v + Δt·a of a kick-first step into `out`, for the
/// sums that read every particle at the end of its kick.
fn kicked_velocities<const D: usize>(v: &[Vector<D>], accel: &[Vector<D>], dt: f64, out: &mut [Vector<D>]) {
    use rayon::prelude::*;
    out.par_iter_mut().zip(v.par_iter().zip(accel)).with_min_len(crate::PAR_MIN_LEN).for_each(|(k, (v, a))| {
        *k = v + a * dt;
    });
}

/// What a coupling reads: the model's static data and the fields of this
/// evaluation that the model computed before calling it.
pub struct Context<'a, const D: usize, K: Kernel<D>, S: ShapeFn<D>> {
    /// Static particle data (mass, half-size, scheme, body).
    pub particles: &'a Particles<D>,
    /// The background grid; its cell width is the SPH support radius h.
    pub grid: &'a Grid<D>,
    /// SPH kernel.
    pub kernel: &'a K,
    /// MPM shape function.
    pub shape: &'a S,
    /// Initial positions X, the reference of displacement-based terms.
    pub reference: &'a [Vector<D>],
    /// Smallest particle spacing (m).
    pub spacing: f64,
    /// Uniform body acceleration (m/s²).
    pub gravity: Option<Vector<D>>,
    /// Artificial viscosity of SPH pairs.
    pub viscosity: Option<ArtificialViscosity>,
    /// Bulk viscosity of material points (through the grid, by grid share).
    pub bulk_viscosity: Option<crate::mpm::BulkViscosity>,
    /// Artificial stress against the tensile instability (its per-particle
    /// scale is [`Context::inv_w_dp`]).
    pub artificial_stress: Option<ArtificialStress>,
    /// 1/W(Δpₐ, h) of every particle when artificial stress is on (empty
    /// without it).
    pub inv_w_dp: &'a [f64],
    /// Positive part of a symmetric tensor in this dimension.
    pub positive_part: fn(&Matrix<D>) -> Matrix<D>,
    /// Hourglass control of SPH pairs (adjoint couplings).
    pub hourglass: Option<Hourglass>,
    /// Particle boundary conditions (tractions act through the coupling's shares).
    pub bcs: &'a ParticleBcs<D>,
    /// Prescribed nodal velocities.
    pub node_bcs: &'a [NodeVelocity],
    /// Nodes lighter than this get no acceleration (kg).
    pub mass_cutoff: f64,
    /// How the grid forms nodal velocities.
    pub nodal_velocity: NodalRule,
    /// How material points take their velocity from the grid.
    pub transfer: crate::mpm::VelocityTransfer,
    /// Volumes m/ρ of this evaluation.
    pub volume: &'a [f64],
    /// Dilatational wave speeds of this evaluation; when
    /// [`Coupling::prepare`] said no SPH sum runs and there is no bulk
    /// viscosity they are not recomputed and hold an earlier evaluation's
    /// values (or zeros): read them only in SPH sums and the bulk viscosity.
    pub wave: &'a [f64],
    /// Particles advanced by SPH.
    pub sph: &'a [bool],
    /// Particles advanced by MPM (material points).
    pub mpm: &'a [bool],
}

impl<const D: usize, K: Kernel<D>, S: ShapeFn<D>> Context<'_, D, K, S> {
    /// SPH support radius h (= cell width).
    pub fn h(&self) -> f64 {
        self.grid.dx
    }
    /// What a nodal rule reads of a pass through this grid: the particles
    /// at `x` with their `stencils` and `scatter` flags, at time `t`, under
    /// this model's node conditions and cut-off.
    pub fn transfer<'b>(
        &'b self,
        x: &'b [Vector<D>],
        stencils: &'b [crate::shape::Stencil<D>],
        scatter: &'b [bool],
        t: f64,
    ) -> crate::mpm::Transfer<'b, D> {
        crate::mpm::Transfer {
            grid: self.grid,
            x,
            stencils,
            scatter,
            mass_cutoff: self.mass_cutoff,
            bcs: self.node_bcs,
            t,
        }
    }
    /// Some particle is advanced by SPH.
    pub fn any_sph(&self) -> bool {
        self.sph.iter().any(|&s| s)
    }
    /// Some particle is a material point.
    pub fn any_mpm(&self) -> bool {
        self.mpm.iter().any(|&s| s)
    }
}

/// What a coupling writes: the rates and every particle's velocity gradient
/// (the constitutive update reads it), and the stage clock its stages lap.
pub struct Output<'a, const D: usize> {
    /// dx/dt, dv/dt and dρ/dt (the coupling's; effects and boundary
    /// conditions come after).
    pub rates: &'a mut Rates<D>,
    /// Velocity gradient L of every particle.
    pub vel_grad: &'a mut [Matrix<D>],
    /// The stage clock.
    pub clock: &'a mut StageClock,
}

/// A coupling strategy between the SPH and MPM regions, with a workspace of
/// its own. Implement it (or, for a one-way rule, just [`ScatterRule`]) in
/// another crate and hand it to [`crate::sim::SimulationBuilder::coupling`].
pub trait Coupling<const D: usize>: Send + Sync + 'static {
    /// The buffers the coupling reads and writes between evaluations; empty
    /// until its first evaluation sizes them.
    type Workspace: Default + Send + Sync + 'static;
    /// Name used in logs and result files.
    fn name(&self) -> &'static str;
    /// Before the wave speeds: fix what the coupling keeps per particle for
    /// positions `x` (its shares) if they are stale (the first evaluation,
    /// or after [`Coupling::schemes_changed`]). Returns whether an SPH sum
    /// runs in this evaluation (then the wave speeds are computed).
    fn prepare<K: Kernel<D>, S: ShapeFn<D>>(
        &self,
        ws: &mut Self::Workspace,
        cx: &Context<'_, D, K, S>,
        x: &[Vector<D>],
    ) -> bool;
    /// The rates at `state`. With `kick = Some(Δt)` (only if
    /// [`Coupling::fuses_kick`] said so) every field but the velocity is
    /// evaluated with the kicked velocities v + Δt·a.
    fn rates<K: Kernel<D>, S: ShapeFn<D>>(
        &self,
        ws: &mut Self::Workspace,
        cx: &Context<'_, D, K, S>,
        state: &State<D>,
        t: f64,
        out: Output<'_, D>,
        kick: Option<f64>,
    ) -> Result<(), Error>;
    /// In a fused kick, after the effects and boundary conditions have
    /// completed the accelerations: the sums that read the kicked velocities
    /// of every particle (SPH's, for a one-way coupling). Nothing by default.
    fn after_kick<K: Kernel<D>, S: ShapeFn<D>>(
        &self,
        _ws: &mut Self::Workspace,
        _cx: &Context<'_, D, K, S>,
        _state: &State<D>,
        _dt: f64,
        _out: Output<'_, D>,
    ) {
    }
    /// Whether a kick-first step may fuse its kick into one evaluation
    /// (after [`Coupling::prepare`]); otherwise the model evaluates twice.
    fn fuses_kick<K: Kernel<D>, S: ShapeFn<D>>(&self, _ws: &Self::Workspace, _cx: &Context<'_, D, K, S>) -> bool {
        false
    }
    /// The particles' schemes changed (re-typing): the shares are stale.
    fn schemes_changed(&self, ws: &mut Self::Workspace);
    /// Storage was reordered: the particle at place `order[k]` is now at k.
    /// Move what the coupling keeps per particle with it, so the run
    /// continues bit for bit. The default empties the workspace, which a
    /// coupling that keeps nothing from one evaluation to the next can keep.
    fn permute(&self, ws: &mut Self::Workspace, order: &[usize]) {
        let _ = order;
        *ws = Self::Workspace::default();
    }
    /// Rebuild what the coupling fixes from one configuration from `state`
    /// (after re-typing). Returns whether it keeps such data, so that the
    /// driver records `state` for checkpoints. Nothing by default.
    fn rebuild<K: Kernel<D>, S: ShapeFn<D>>(
        &self,
        _ws: &mut Self::Workspace,
        _cx: &Context<'_, D, K, S>,
        _state: &State<D>,
    ) -> Result<bool, Error> {
        Ok(false)
    }
    /// Whether the last evaluation rebuilt configuration-fixed data from the
    /// state it was given (then cleared). False by default.
    fn take_rebuilt(&self, _ws: &mut Self::Workspace) -> bool {
        false
    }
    /// Whether SPH particles near the grid are read through it (their rows
    /// read nodal velocities), so a pure-SPH body still uses the grid.
    fn sph_reads_grid(&self) -> bool {
        false
    }
    /// Whether the coupling applies hourglass control of SPH pairs.
    fn supports_hourglass(&self) -> bool {
        false
    }
    /// Whether the affine transfer ([`crate::mpm::affine`]) can run with an
    /// SPH share: the coupling then fuses the kick of material points into
    /// the grid in a kick-first step. True by default (a one-way pass fuses
    /// its MPM kick whatever SPH does).
    fn affine_with_sph(&self) -> bool {
        true
    }
    /// Figures of a band correction, once computed.
    fn band_report(&self, _ws: &Self::Workspace) -> Option<adjoint::CorrectionReport> {
        None
    }
    /// The grid state of the last evaluation, if it used the grid.
    fn grid_state<'w>(&self, _ws: &'w Self::Workspace) -> Option<&'w GridState<D>> {
        None
    }
    /// How many times the SPH neighbour search ran its cell search.
    fn neighbour_searches(&self, _ws: &Self::Workspace) -> u64 {
        0
    }
}

/// A coupling as the model holds it: [`Coupling`] with its workspace, for a
/// kernel and shape function, behind one dynamic call per evaluation.
/// Implemented by [`Strategy`]; the model never sees another type.
pub trait CouplingPass<const D: usize, K: Kernel<D>, S: ShapeFn<D>>: Send + Sync {
    /// [`Coupling::name`].
    fn name(&self) -> &'static str;
    /// [`Coupling::prepare`].
    fn prepare(&mut self, cx: &Context<'_, D, K, S>, x: &[Vector<D>]) -> bool;
    /// [`Coupling::rates`].
    fn rates(
        &mut self,
        cx: &Context<'_, D, K, S>,
        state: &State<D>,
        t: f64,
        out: Output<'_, D>,
        kick: Option<f64>,
    ) -> Result<(), Error>;
    /// [`Coupling::after_kick`].
    fn after_kick(&mut self, cx: &Context<'_, D, K, S>, state: &State<D>, dt: f64, out: Output<'_, D>);
    /// [`Coupling::fuses_kick`].
    fn fuses_kick(&self, cx: &Context<'_, D, K, S>) -> bool;
    /// [`Coupling::schemes_changed`].
    fn schemes_changed(&mut self);
    /// [`Coupling::permute`].
    fn permute(&mut self, order: &[usize]);
    /// [`Coupling::rebuild`].
    fn rebuild(&mut self, cx: &Context<'_, D, K, S>, state: &State<D>) -> Result<bool, Error>;
    /// [`Coupling::take_rebuilt`].
    fn take_rebuilt(&mut self) -> bool;
    /// [`Coupling::sph_reads_grid`].
    fn sph_reads_grid(&self) -> bool;
    /// [`Coupling::supports_hourglass`].
    fn supports_hourglass(&self) -> bool;
    /// [`Coupling::affine_with_sph`].
    fn affine_with_sph(&self) -> bool;
    /// [`Coupling::band_report`].
    fn band_report(&self) -> Option<adjoint::CorrectionReport>;
    /// [`Coupling::grid_state`].
    fn grid_state(&self) -> Option<&GridState<D>>;
    /// [`Coupling::neighbour_searches`].
    fn neighbour_searches(&self) -> u64;
}

/// A [`Coupling`] and its workspace.
pub struct Strategy<const D: usize, C: Coupling<D>> {
    coupling: C,
    ws: C::Workspace,
}

impl<const D: usize, C: Coupling<D>> Strategy<D, C> {
    /// `coupling` with an empty workspace.
    pub fn new(coupling: C) -> Self {
        Self { coupling, ws: C::Workspace::default() }
    }
}

impl<const D: usize, K: Kernel<D>, S: ShapeFn<D>, C: Coupling<D>> CouplingPass<D, K, S> for Strategy<D, C> {
    fn name(&self) -> &'static str {
        self.coupling.name()
    }
    fn prepare(&mut self, cx: &Context<'_, D, K, S>, x: &[Vector<D>]) -> bool {
        self.coupling.prepare(&mut self.ws, cx, x)
    }
    fn rates(
        &mut self,
        cx: &Context<'_, D, K, S>,
        state: &State<D>,
        t: f64,
        out: Output<'_, D>,
        kick: Option<f64>,
    ) -> Result<(), Error> {
        self.coupling.rates(&mut self.ws, cx, state, t, out, kick)
    }
    fn after_kick(&mut self, cx: &Context<'_, D, K, S>, state: &State<D>, dt: f64, out: Output<'_, D>) {
        self.coupling.after_kick(&mut self.ws, cx, state, dt, out)
    }
    fn fuses_kick(&self, cx: &Context<'_, D, K, S>) -> bool {
        self.coupling.fuses_kick(&self.ws, cx)
    }
    fn schemes_changed(&mut self) {
        self.coupling.schemes_changed(&mut self.ws)
    }
    fn permute(&mut self, order: &[usize]) {
        self.coupling.permute(&mut self.ws, order)
    }
    fn rebuild(&mut self, cx: &Context<'_, D, K, S>, state: &State<D>) -> Result<bool, Error> {
        self.coupling.rebuild(&mut self.ws, cx, state)
    }
    fn take_rebuilt(&mut self) -> bool {
        self.coupling.take_rebuilt(&mut self.ws)
    }
    fn sph_reads_grid(&self) -> bool {
        self.coupling.sph_reads_grid()
    }
    fn supports_hourglass(&self) -> bool {
        self.coupling.supports_hourglass()
    }
    fn affine_with_sph(&self) -> bool {
        self.coupling.affine_with_sph()
    }
    fn band_report(&self) -> Option<adjoint::CorrectionReport> {
        self.coupling.band_report(&self.ws)
    }
    fn grid_state(&self) -> Option<&GridState<D>> {
        self.coupling.grid_state(&self.ws)
    }
    fn neighbour_searches(&self) -> u64 {
        self.coupling.neighbour_searches(&self.ws)
    }
}

/// A coupling ready for the model: `Box::new(Strategy::new(coupling))`.
pub fn boxed<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    coupling: impl Coupling<D>,
) -> Box<dyn CouplingPass<D, K, S>> {
    Box::new(Strategy::new(coupling))
}

/// The names [`by_name`] knows.
pub const NAMES: [&str; 4] = ["consistent", "paper", "blended", "uncoupled"];

/// A built-in coupling by name: `paper`, `blended`, `consistent`, `uncoupled`.
pub fn by_name<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(name: &str) -> Option<Box<dyn CouplingPass<D, K, S>>> {
    match name {
        "paper" => Some(boxed(Paper)),
        "blended" => Some(boxed(Blended)),
        "consistent" => Some(boxed(Consistent)),
        "uncoupled" => Some(boxed(Uncoupled)),
        _ => None,
    }
}
