//! The simulation: a [`Model`] (everything that does not change in time, plus
//! scratch space) that evaluates the rates of a [`State`], and a driver that
//! advances the state with an [`Integrator`].
//!
//! One rates function serves pure SPH, pure MPM and coupled runs: SPH particles
//! get neighbour-sum rates, material points get grid rates, and the coupling
//! strategy decides who reads whom. The time step is Δt = C·ℓ/max(c + |v|) with
//! ℓ the smaller of the particle spacing and the cell width (the shortest length
//! either discretisation resolves) and c each particle's dilatational wave speed.

use crate::adjoint::{self, ForceInput, Hourglass, SphRows};
use crate::band::{self, BandCorrection, BandInput};
use crate::bc::ParticleBcs;
use crate::coupling::{AdjointForm, Consistent, Coupling};
use crate::effect::Effect;
use crate::error::Error;
use crate::grid::Grid;
use crate::integrate::{Integrator, IntegratorKind, System};
use crate::kernel::Kernel;
use crate::least_squares::{FitInput, LeastSquares, NodalVelocity};
use crate::material::{Body, Constitutive, MaterialBatch, strain_rate};
use crate::math::{Dim, Matrix, Vector, ddot};
use crate::mpm::{self, G2pOutput, GridState, NodeVelocity, P2gInput};
use crate::neighbors::NeighborList;
use crate::particles::{Particles, Scheme};
use crate::shape::{ShapeFn, Stencil};
use crate::sph::{self, ArtificialStress, ArtificialStressTerm, ArtificialViscosity, NoPairTerm, SphInput, SphOutput};
use crate::state::{Rates, State};
use nalgebra::Const;
use rayon::prelude::*;
use std::ops::Range;

/// The largest Courant number accepted for a prescribed time step. Above it the
/// explicit update is unstable for both SPH and MPM on the particle spacing.
pub const MAX_COURANT: f64 = 1.0;

/// How far (as a factor) a Courant-set step may sit above its target before
/// it is cut; it grows back at this factor squared below.
pub const DT_MARGIN: f64 = 1.05;

/// One body: a contiguous range of particles sharing a material.
pub struct BodySlot<const D: usize> {
    /// The particles of the body.
    pub range: Range<usize>,
    /// Its material, with the particles' history variables.
    pub material: Box<dyn MaterialBatch<D>>,
}

/// Energy and momentum of a state.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Diagnostics<const D: usize> {
    /// Σ ½ m v² (J).
    pub kinetic: f64,
    /// Σ ∫ V σ : ε̇ dt: stress work, the internal energy of the constitutive update (J).
    pub internal: f64,
    /// Σ m v (kg m/s).
    #[serde(skip)]
    pub momentum: Vector<D>,
}

impl<const D: usize> Diagnostics<D> {
    /// Kinetic plus internal energy.
    pub fn energy(&self) -> f64 {
        self.kinetic + self.internal
    }
}

/// Wall time of each stage of the rate evaluation, accumulated over a run:
/// a lap is the time since the previous one, so the stages partition the
/// evaluation without nesting. Two clock reads per stage, nothing else.
#[derive(Clone, Debug, Default)]
pub struct StageClock {
    last: Option<std::time::Instant>,
    totals: Vec<(&'static str, f64)>,
    /// Inside [`Simulation::advance`]: the time between rate evaluations is
    /// the integrator's.
    in_step: bool,
}

impl StageClock {
    fn start(&mut self) {
        self.last = Some(std::time::Instant::now());
    }
    /// At the start of a rate evaluation: inside a step the time since the
    /// last stage was the integrator's (its stage updates, the step-size
    /// check); outside one it belongs to nobody.
    fn start_evaluation(&mut self) {
        if self.in_step {
            self.lap(INTEGRATOR_STAGE);
        } else {
            self.start();
        }
    }
    fn lap(&mut self, stage: &'static str) {
        let now = std::time::Instant::now();
        let dt = self.last.map_or(0.0, |l| (now - l).as_secs_f64());
        self.last = Some(now);
        // Stage names are literals: the pointer test settles nearly every lap.
        match self.totals.iter_mut().find(|t| std::ptr::eq(t.0, stage) || t.0 == stage) {
            Some(t) => t.1 += dt,
            None => self.totals.push((stage, dt)),
        }
    }
    /// (stage, seconds) in the order the stages first ran.
    pub fn totals(&self) -> &[(&'static str, f64)] {
        &self.totals
    }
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

/// The stage of [`StageClock`] that holds the integrator's own work: its
/// updates of the state, the step-size check and the finiteness check.
const INTEGRATOR_STAGE: &str = "integrator and checks";

/// The scheme a particle takes at a position: the regions of a scene that
/// re-types particles as they move (see [`SimulationBuilder::retype`]).
pub type SchemeMap<const D: usize> = Box<dyn Fn(&Vector<D>) -> Scheme + Send + Sync>;

#[derive(Default)]
struct Workspace<const D: usize> {
    clock: StageClock,
    least_squares: LeastSquares<D>,
    neighbors: NeighborList,
    /// ∇ₐWₐb of every listed pair (adjoint couplings).
    pair_grad: Vec<Vector<D>>,
    stencils: Vec<Stencil<D>>,
    grid: GridState<D>,
    wave: Vec<f64>,
    volume: Vec<f64>,
    vel_grad: Vec<Matrix<D>>,
    sph: Vec<bool>,
    mpm: Vec<bool>,
    candidate: Vec<bool>,
    all: Vec<bool>,
    scatter: Vec<bool>,
    // Adjoint couplings only.
    alpha: Vec<f64>,
    grid_row: Vec<bool>,
    /// α > 0: the particle has an SPH row.
    sph_row: Vec<bool>,
    /// α = 1: the particle has no grid row.
    sph_only: Vec<bool>,
    grid_share: Vec<f64>,
    l_sph: Vec<Matrix<D>>,
    l_grid: Vec<Matrix<D>>,
    m_inv: Vec<Matrix<D>>,
    p_stress: Vec<Matrix<D>>,
    vs: Vec<Matrix<D>>,
    acc_grid: Vec<Vector<D>>,
    v_grid: Vec<Vector<D>>,
    /// The velocity each particle moves with (dx/dt).
    w_kin: Vec<Vector<D>>,
    /// 1/W(Δpₐ, h) of every particle (artificial stress only).
    inv_w_dp: Vec<f64>,
    f_route: Vec<Vector<D>>,
    acc_route: Vec<Vector<D>>,
    node_force: Vec<Vector<D>>,
    node_accel: Vec<Vector<D>>,
    band: Option<BandCorrection<D>>,
    /// Some particle has an SPH share (α > 0).
    any_sph_share: bool,
    /// Some particle has a grid share (α < 1); if none, an adjoint pass has
    /// no grid rows, nothing scatters and the grid is skipped.
    any_grid_share: bool,
    r_stress: Vec<Matrix<D>>,
    /// Whether a particle's Rₐ is non-zero.
    tension: Vec<bool>,
    /// σ/ρ² of every particle, for the plain SPH force sums.
    stress_over_rho2: Vec<Matrix<D>>,
    disp: Vec<Vector<D>>,
    disp_grad: Vec<Matrix<D>>,
    disp_minv: Vec<Matrix<D>>,
    // Kick-first steps only.
    v_kick: Vec<Vector<D>>,
    kick_state: State<D>,
    kick_accel: Vec<Vector<D>>,
}

/// Everything about a simulation except its time-varying state.
pub struct Model<const D: usize, K: Kernel<D>, S: ShapeFn<D>> {
    /// Static particle data.
    pub particles: Particles<D>,
    /// Bodies and their materials.
    pub bodies: Vec<BodySlot<D>>,
    /// Background grid; its cell width is the SPH support radius h.
    pub grid: Grid<D>,
    /// SPH kernel.
    pub kernel: K,
    /// MPM shape function.
    pub shape: S,
    /// Coupling strategy.
    pub coupling: Box<dyn Coupling>,
    /// Artificial viscosity; `None` removes it from the SPH loop entirely.
    pub viscosity: Option<ArtificialViscosity>,
    /// Mass-proportional damping coefficient c (1/s) (dv/dt −= c v); `None` for none.
    pub damping: Option<f64>,
    /// Hourglass control of SPH pairs (adjoint couplings only); `None` for none.
    pub hourglass: Option<Hourglass>,
    /// Artificial stress against the SPH tensile instability; `None` for none.
    pub artificial_stress: Option<ArtificialStress>,
    /// Positive part of a symmetric tensor for this dimension (from [`Dim`]).
    positive_part: fn(&Matrix<D>) -> Matrix<D>,
    /// Initial positions X, the reference of displacement-based terms.
    pub reference: Vec<Vector<D>>,
    /// Uniform body acceleration (m/s²).
    pub gravity: Option<Vector<D>>,
    /// Effects added by the program (see [`crate::effect`]); empty by default.
    pub effects: Vec<Box<dyn Effect<D>>>,
    /// Prescribed nodal velocities.
    pub node_bcs: Vec<NodeVelocity>,
    /// Particle boundary conditions.
    pub bcs: ParticleBcs<D>,
    /// Smallest particle spacing (m).
    pub spacing: f64,
    /// Nodes lighter than this get no acceleration (kg); zero by default (see [`mpm::solve`]).
    pub mass_cutoff: f64,
    /// How the grid forms nodal velocities, in the one-way MPM pass and in
    /// the adjoint couplings' grid operator, kinematics and band correction
    /// (mass-weighted by default); set by the builder, which checks it
    /// against the shape function.
    nodal_velocity: NodalVelocity,
    /// Re-typing: after every step each particle takes the scheme this map
    /// gives at its position (`None`: schemes stay as built).
    retype: Option<SchemeMap<D>>,
    /// The state an adjoint coupling's shares and band correction were last
    /// rebuilt from by re-typing or after a change of coupling (`None`: built
    /// from the state of the first evaluation, the initial one).
    coupling_reference: Option<State<D>>,
    /// An evaluation has rebuilt an adjoint coupling's shares from the state
    /// it was given (the first evaluation, or the first after
    /// [`Simulation::set_coupling`]); the step that made it records that
    /// state as the reference.
    shares_rebuilt: bool,
    ws: Workspace<D>,
}

impl<const D: usize, K: Kernel<D>, S: ShapeFn<D>> Model<D, K, S> {
    /// SPH support radius h (= cell width).
    pub fn h(&self) -> f64 {
        self.grid.dx
    }

    /// Dilatational wave speed of every particle at the given densities.
    fn wave_speeds(&self, density: &[f64], out: &mut [f64]) {
        for b in &self.bodies {
            b.material.wave_speeds(&density[b.range.clone()], &mut out[b.range.clone()]);
        }
    }

    /// Largest stable time step at Courant number 1 for a state, with the length
    /// and speed it came from.
    pub fn stable_dt(&self, state: &State<D>) -> (f64, String) {
        let (limit, len, speed) = self.stable_dt_with(state, &mut Vec::new());
        (limit, format!("length {len} m (min of particle spacing and cell), speed max(c + |v|) = {speed:.6e} m/s"))
    }

    /// [`Model::stable_dt`] with the wave speeds in a buffer the caller
    /// keeps (no allocation once it has grown): (limit, length, speed).
    fn stable_dt_with(&self, state: &State<D>, c: &mut Vec<f64>) -> (f64, f64, f64) {
        c.resize(state.len(), 0.0);
        self.wave_speeds(&state.density, c);
        // A maximum is exact, so its parallel reduction is thread-independent.
        let speed = c
            .par_iter()
            .zip(state.v.par_iter())
            .with_min_len(crate::PAR_MIN_LEN)
            .map(|(c, v)| c + v.norm())
            .reduce(|| 0.0, f64::max);
        let len = self.spacing.min(self.grid.dx);
        (len / speed, len, speed)
    }

    /// The out-of-plane normal stress of every particle as its material
    /// gives it (2-D plane strain; zero otherwise).
    pub fn out_of_plane_stress(&self, state: &State<D>) -> Vec<f64> {
        let mut szz = vec![0.0; state.len()];
        for b in &self.bodies {
            b.material.out_of_plane_stress(&state.stress[b.range.clone()], &mut szz[b.range.clone()]);
        }
        szz
    }

    /// von Mises equivalent stress of every particle (with each material's
    /// out-of-plane stress in 2-D).
    pub fn von_mises(&self, state: &State<D>) -> Vec<f64> {
        let szz = self.out_of_plane_stress(state);
        state.stress.iter().zip(&szz).map(|(s, z)| crate::math::von_mises(s, *z)).collect()
    }

    /// Energy and momentum of a state.
    pub fn diagnostics(&self, state: &State<D>) -> Diagnostics<D> {
        let mut d = Diagnostics { kinetic: 0.0, internal: 0.0, momentum: Vector::zeros() };
        for p in 0..state.len() {
            let m = self.particles.mass[p];
            d.kinetic += 0.5 * m * state.v[p].norm_squared();
            d.internal += state.work[p];
            d.momentum += state.v[p] * m;
        }
        d
    }

    /// Apply each material's return mapping after a completed step.
    pub fn project(&mut self, state: &mut State<D>) {
        for b in &mut self.bodies {
            b.material.project(&mut state.stress[b.range.clone()]);
        }
    }

    /// 1/W(Δpₐ, h) of every particle, Δpₐ its initial local spacing (nearest
    /// neighbour in the reference configuration, at most the lattice
    /// spacing): the scale of artificial stress. Computed once.
    fn ensure_w_dp(&mut self) {
        if self.ws.inv_w_dp.len() == self.reference.len() {
            return;
        }
        let n = self.reference.len();
        let all = vec![true; n];
        let mut nl = NeighborList::default();
        nl.build(&self.reference, &all, &all, self.grid.dx);
        self.ws.inv_w_dp = (0..n)
            .map(|p| {
                let d = nl
                    .of(p)
                    .iter()
                    .map(|&b| (self.reference[p] - self.reference[b as usize]).norm())
                    .fold(self.spacing, f64::min);
                1.0 / self.kernel.w(d, self.grid.dx)
            })
            .collect();
    }

    /// Artificial-stress tensors Rₐ of the particles with an SPH share (α > 0).
    fn artificial_stress_tensors(&mut self, state: &State<D>) {
        if let Some(a) = self.artificial_stress {
            self.ensure_w_dp();
            let positive_part = self.positive_part;
            let ws = &mut self.ws;
            let alpha = &ws.alpha;
            ws.r_stress
                .par_iter_mut()
                .zip(ws.tension.par_iter_mut())
                .enumerate()
                .with_min_len(crate::PAR_MIN_LEN)
                .for_each(|(p, (r, tension))| {
                    *r = if alpha[p] > 0.0 {
                        a.tensor(&state.stress[p], state.density[p], positive_part)
                    } else {
                        Matrix::zeros()
                    };
                    *tension = r.iter().any(|c| *c != 0.0);
                });
        }
    }

    /// Each particle's SPH share α and grid share 1 − α, fixed from the first
    /// evaluation: 1/0 by scheme for a one-way coupling, the blend of an
    /// adjoint one. Every stage reads the shares instead of asking the coupling.
    fn ensure_shares(&mut self, x: &[Vector<D>], form: Option<AdjointForm>) {
        let n = x.len();
        if self.ws.alpha.len() == n {
            return;
        }
        self.shares_rebuilt = form.is_some();
        let width = form.map_or(0.0, |f| f.blend_cells * self.grid.dx);
        self.ws.alpha = adjoint::blend_weights(x, &self.particles.scheme, width, self.spacing);
        for p in 0..n {
            self.ws.grid_row[p] = self.ws.alpha[p] < 1.0;
            self.ws.sph_row[p] = self.ws.alpha[p] > 0.0;
            self.ws.sph_only[p] = !self.ws.grid_row[p];
            self.ws.grid_share[p] = 1.0 - self.ws.alpha[p];
        }
        self.ws.any_sph_share = self.ws.alpha.iter().any(|&a| a > 0.0);
        self.ws.any_grid_share = self.ws.alpha.iter().any(|&a| a < 1.0);
    }

    fn sph_pass(&mut self, state: &State<D>, out: &mut Rates<D>) {
        self.artificial_stress_tensors(state);
        let ws = &mut self.ws;
        let sees = self.coupling.sph_sees_points();
        ws.candidate.par_iter_mut().zip(&ws.sph).with_min_len(crate::PAR_MIN_LEN).for_each(|(c, &s)| *c = sees || s);
        ws.neighbors.build_candidates(&state.x, &ws.sph, &ws.candidate, self.grid.dx);
        sph::stress_over_rho2(&state.stress, &state.density, &mut ws.stress_over_rho2);
        let inp = SphInput {
            x: &state.x,
            v: &state.v,
            density: &state.density,
            stress_over_rho2: &ws.stress_over_rho2,
            mass: &self.particles.mass,
            volume: &ws.volume,
            wave_speed: &ws.wave,
            active: &ws.sph,
            neighbors: &ws.neighbors,
            h: self.grid.dx,
        };
        let o = SphOutput { accel: &mut out.v, drho: &mut out.density, vel_grad: &mut ws.vel_grad };
        // The pair terms a scene names are compiled into the loop; the others are absent.
        let k = self.kernel;
        let term = |a: ArtificialStress| ArtificialStressTerm {
            r: &ws.r_stress,
            tension: &ws.tension,
            kernel: k,
            inv_w_dp: &ws.inv_w_dp,
            params: a,
            reference: &self.reference,
        };
        match (&self.viscosity, self.artificial_stress) {
            (None, None) => sph::rates(&k, &NoPairTerm, &inp, o),
            (Some(av), None) => sph::rates(&k, av, &inp, o),
            (None, Some(a)) => sph::rates(&k, &term(a), &inp, o),
            (Some(av), Some(a)) => sph::rates(&k, &(*av, term(a)), &inp, o),
        }
        moves_with(&mut out.x, &state.v, &ws.sph);
    }

    fn mpm_pass(&mut self, state: &State<D>, t: f64, out: &mut Rates<D>, kick: Option<f64>) -> Result<(), Error> {
        let ws = &mut self.ws;
        ws.grid.reset(self.grid.num_nodes());
        let outside = mpm::stencils(
            &self.shape,
            &self.grid,
            &state.x,
            &self.particles.half_size,
            &ws.all,
            &ws.mpm,
            &mut ws.stencils,
        );
        if let Some(p) = outside {
            return Err(Error::ParticleOutsideGrid {
                step: 0,
                particle: p,
                position: state.x[p].iter().copied().collect(),
            });
        }
        ws.grid.bin(&self.grid, &state.x);
        // Material points only, all scattering: a node is active iff it
        // receives mass, so the marking pass and the touch tests are skipped.
        let points_only = !ws.any_sph_share && self.coupling.scatters(Scheme::Mpm, true);
        if points_only {
            ws.scatter.copy_from_slice(&ws.mpm);
        } else {
            mpm::mark_active(&mut ws.grid, &ws.stencils, &ws.mpm);
            let (grid, stencils, scheme, coupling) = (&ws.grid, &ws.stencils, &self.particles.scheme, &self.coupling);
            let marked = &ws.mpm;
            ws.scatter.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, sc)| {
                *sc = coupling.scatters(scheme[p], mpm::touches_active_as(grid, &stencils[p], marked[p]));
            });
        }
        ws.clock.lap("MPM stencils and active nodes");
        mpm::p2g(
            &mut ws.grid,
            &P2gInput {
                v: &state.v,
                volume: &ws.volume,
                stress: &state.stress,
                mass: &self.particles.mass,
                scatter: &ws.scatter,
                stencils: &ws.stencils,
                body_accel: self.gravity,
                grid_share: None,
            },
        );
        grid_tractions(
            &self.shape,
            &self.grid,
            &self.particles,
            &self.bcs,
            &state.x,
            t,
            &ws.grid_share,
            &mut ws.grid.force,
        );
        if points_only {
            let GridState { active, mass, .. } = &mut ws.grid;
            active.par_iter_mut().zip(&*mass).with_min_len(crate::PAR_MIN_LEN).for_each(|(a, &m)| *a = m > 0.0);
        }
        ws.clock.lap("P2G");
        // A kick is fused only with the mean (see `kicked_rates`).
        let fit = FitInput {
            x: &state.x,
            v: &state.v,
            mass: &self.particles.mass,
            scatter: &ws.scatter,
            stencils: &ws.stencils,
            mass_cutoff: self.mass_cutoff,
            bcs: &self.node_bcs,
        };
        let g2p_out = G2pOutput { accel: &mut out.v, dx: &mut out.x, vel_grad: &mut ws.vel_grad };
        self.nodal_velocity.update_nodes_and_g2p(
            &mut ws.least_squares,
            &mut ws.grid,
            &self.grid,
            &fit,
            kick,
            &ws.mpm,
            g2p_out,
        );
        let (mpm, vel_grad) = (&ws.mpm, &ws.vel_grad);
        out.density.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, d)| {
            if mpm[p] {
                *d = -state.density[p] * vel_grad[p].trace();
            }
        });
        ws.clock.lap("grid nodes and G2P");
        Ok(())
    }

    /// Gravity and tractions acting directly on particles, on each particle's
    /// SPH share α (1 for SPH and 0 for MPM particles in a one-way coupling).
    fn sph_external(&self, t: f64, out: &mut Rates<D>) {
        let share = |p: usize| self.ws.alpha[p];
        // With no SPH share anywhere every term would be g·0.
        if let Some(g) = self.gravity
            && self.ws.any_sph_share
        {
            out.v.par_iter_mut().zip(&self.ws.alpha).with_min_len(crate::PAR_MIN_LEN).for_each(|(a, &s)| *a += g * s);
        }
        for tr in &self.bcs.tractions {
            let axis = tr.axis();
            let tv = tr.traction(t);
            for &p in &tr.particles {
                let a = share(p);
                if a > 0.0 {
                    let lp = self.particles.half_size[p];
                    let area = self.particles.rest_volume(p) / (2.0 * lp[axis]);
                    out.v[p] += tv * (a * area / self.particles.mass[p]);
                }
            }
        }
    }

    /// Stencils, active nodes and scatter flags for an adjoint coupling: nodes
    /// touched by a particle with α < 1 are active, and every particle touching
    /// an active node scatters (so nodal velocities are complete and grid
    /// shares sum to one).
    fn adjoint_stencils(&mut self, x: &[Vector<D>]) -> Result<(), Error> {
        let ws = &mut self.ws;
        ws.grid.reset(self.grid.num_nodes());
        let outside = mpm::stencils(
            &self.shape,
            &self.grid,
            x,
            &self.particles.half_size,
            &ws.grid_row,
            &ws.grid_row,
            &mut ws.stencils,
        );
        if let Some(p) = outside {
            return Err(Error::ParticleOutsideGrid { step: 0, particle: p, position: x[p].iter().copied().collect() });
        }
        ws.grid.bin(&self.grid, x);
        mpm::mark_active(&mut ws.grid, &ws.stencils, &ws.grid_row);
        // Pure SPH particles (α = 1) need a stencil only if they reach an
        // active node: most of an SPH region never computes its weights.
        mpm::stencils_near_active(
            &self.shape,
            &self.grid,
            &ws.grid,
            x,
            &self.particles.half_size,
            &ws.sph_only,
            &mut ws.stencils,
        );
        let (grid, stencils, alpha, marked) = (&ws.grid, &ws.stencils, &ws.alpha, &ws.grid_row);
        ws.scatter
            .par_iter_mut()
            .zip(ws.grid_share.par_iter_mut())
            .enumerate()
            .with_min_len(crate::PAR_MIN_LEN)
            .for_each(|(p, (sc, share))| {
                *sc = mpm::touches_active_as(grid, &stencils[p], marked[p]);
                *share = if *sc { 1.0 - alpha[p] } else { 0.0 };
            });
        Ok(())
    }

    /// The nominal (uncorrected) coupled velocity gradient of every particle
    /// for positions `x`, velocities `v` and densities `rho`, with stress
    /// `stress` also pushed to the grid (zero when only L is wanted).
    fn adjoint_core(
        &mut self,
        x: &[Vector<D>],
        v: &[Vector<D>],
        rho: &[f64],
        stress: &[Matrix<D>],
        t: f64,
        form: AdjointForm,
    ) -> Result<(), Error> {
        let h = self.grid.dx;
        if self.ws.any_grid_share {
            self.adjoint_stencils(x)?;
        }
        let ws = &mut self.ws;
        ws.clock.lap("stencils");
        // Two material points (α = 0) add nothing to any SPH sum, so their
        // pairs are not listed.
        ws.neighbors.build_one_sided(x, &ws.sph_row, h);
        adjoint::pair_gradients(&self.kernel, x, &ws.neighbors, h, &mut ws.pair_grad);
        ws.clock.lap("neighbour search and kernel gradients");
        let mass = &self.particles.mass;
        ws.volume.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, vol)| {
            *vol = mass[p] / rho[p];
        });
        if ws.any_grid_share {
            self.adjoint_grid(x, v, stress, t);
        }
        self.adjoint_rows(x, v, rho, form);
        Ok(())
    }

    /// The grid's part of the nominal coupled operator: P2G of the particles
    /// that scatter, the nodal solve and G2P.
    fn adjoint_grid(&mut self, x: &[Vector<D>], v: &[Vector<D>], stress: &[Matrix<D>], t: f64) {
        let ws = &mut self.ws;
        mpm::p2g(
            &mut ws.grid,
            &P2gInput {
                v,
                volume: &ws.volume,
                stress,
                mass: &self.particles.mass,
                scatter: &ws.scatter,
                stencils: &ws.stencils,
                body_accel: self.gravity,
                grid_share: Some(&ws.grid_share),
            },
        );
        grid_tractions(&self.shape, &self.grid, &self.particles, &self.bcs, x, t, &ws.grid_share, &mut ws.grid.force);
        let fit = FitInput {
            x,
            v,
            mass: &self.particles.mass,
            scatter: &ws.scatter,
            stencils: &ws.stencils,
            mass_cutoff: self.mass_cutoff,
            bcs: &self.node_bcs,
        };
        let out = G2pOutput { accel: &mut ws.acc_grid, dx: &mut ws.v_grid, vel_grad: &mut ws.l_grid };
        self.nodal_velocity.update_nodes_and_g2p(
            &mut ws.least_squares,
            &mut ws.grid,
            &self.grid,
            &fit,
            None,
            &ws.scatter,
            out,
        );
        ws.clock.lap("grid transfer (P2G, nodes, G2P)");
    }

    /// The SPH rows of the nominal coupled operator and the blended velocity
    /// gradient.
    fn adjoint_rows(&mut self, x: &[Vector<D>], v: &[Vector<D>], rho: &[f64], form: AdjointForm) {
        let h = self.grid.dx;
        let ws = &mut self.ws;
        // The velocity each particle moves with; SPH rows read it when the
        // form asks for grid kinematics (see AdjointForm::grid_kinematics).
        let (alpha, scatter, v_grid) = (&ws.alpha, &ws.scatter, &ws.v_grid);
        ws.w_kin.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, w)| {
            let a = alpha[p];
            *w = if scatter[p] && a < 1.0 { v[p] * a + v_grid[p] * (1.0 - a) } else { v[p] };
        });
        let rows = SphRows {
            x,
            v: if form.grid_kinematics { &ws.w_kin } else { v },
            density: rho,
            mass: &self.particles.mass,
            alpha: &ws.alpha,
            neighbors: &ws.neighbors,
            grad_w: &ws.pair_grad,
            h,
        };
        adjoint::gradients(&rows, form.corrected_gradient, &mut ws.l_sph, &mut ws.m_inv);
        ws.clock.lap("SPH velocity gradients");
        let (alpha, l_sph, l_grid) = (&ws.alpha, &ws.l_sph, &ws.l_grid);
        ws.vel_grad.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, l)| {
            let a = alpha[p];
            *l = l_sph[p] * a + if a < 1.0 { l_grid[p] * (1.0 - a) } else { Matrix::zeros() };
        });
    }

    /// Rates for an adjoint coupling: one strain-rate operator for every
    /// particle and forces that are its exact adjoint.
    fn adjoint_pass(&mut self, state: &State<D>, t: f64, out: &mut Rates<D>, form: AdjointForm) -> Result<(), Error> {
        if form.band_correction && self.ws.band.is_none() {
            self.ws.clock.lap("wave speeds and volumes");
            self.ws.band = Some(self.band_correction(state, form)?);
            self.ws.clock.lap("band correction solve (once)");
        }
        self.adjoint_core(&state.x, &state.v, &state.density, &state.stress, t, form)?;
        let ws = &mut self.ws;
        if let Some(band) = &ws.band {
            band.add_velocity_gradient(if form.grid_kinematics { &ws.w_kin } else { &state.v }, &mut ws.vel_grad);
        }
        let (alpha, m_inv) = (&ws.alpha, &ws.m_inv);
        ws.p_stress.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, ps)| {
            let a = alpha[p];
            let rho = state.density[p];
            *ps = if a > 0.0 { state.stress[p] * m_inv[p].transpose() * (a / (rho * rho)) } else { Matrix::zeros() };
        });
        self.ws.clock.lap("band correction");
        self.artificial_stress_tensors(state);
        let elastic_hg = self.hourglass.is_some_and(|h| h.stiffness > 0.0);
        if elastic_hg {
            let ws = &mut self.ws;
            let reference = &self.reference;
            ws.disp.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, d)| {
                *d = state.x[p] - reference[p];
            });
            let rows = SphRows {
                x: &state.x,
                v: &ws.disp,
                density: &state.density,
                mass: &self.particles.mass,
                alpha: &ws.alpha,
                neighbors: &ws.neighbors,
                grad_w: &ws.pair_grad,
                h: self.grid.dx,
            };
            adjoint::gradients(&rows, form.corrected_gradient, &mut ws.disp_grad, &mut ws.disp_minv);
        }
        let ws = &mut self.ws;
        let rows = SphRows {
            x: &state.x,
            v: if form.grid_kinematics { &ws.w_kin } else { &state.v },
            density: &state.density,
            mass: &self.particles.mass,
            alpha: &ws.alpha,
            neighbors: &ws.neighbors,
            grad_w: &ws.pair_grad,
            h: self.grid.dx,
        };
        let fin = ForceInput {
            artificial_stress: self
                .artificial_stress
                .map(|a| (&ws.r_stress[..], &ws.inv_w_dp[..], a, &self.reference[..])),
            displacement: elastic_hg.then_some((&ws.disp[..], &ws.disp_grad[..])),
            p: &ws.p_stress,
            vel_grad: &ws.vel_grad,
            wave_speed: &ws.wave,
            viscosity: self.viscosity,
            hourglass: self.hourglass,
        };
        ws.clock.lap("SPH stress tensors");
        adjoint::forces(&self.kernel, &rows, &fin, &mut out.v);
        ws.clock.lap("SPH forces");
        if let Some(band) = &ws.band {
            let volume = &ws.volume;
            ws.vs.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, vs)| {
                *vs = state.stress[p] * volume[p];
            });
            band.add_forces(&ws.vs, &self.particles.mass, &mut out.v);
            ws.clock.lap("band correction");
        }
        if form.grid_kinematics && ws.any_grid_share {
            // The SPH rows read (1 − α) of a particle's velocity from the grid,
            // so (1 − α) of the force they exert on it goes back through the grid.
            let (alpha, scatter, mass) = (&ws.alpha, &ws.scatter, &self.particles.mass);
            ws.f_route.par_iter_mut().zip(out.v.par_iter_mut()).enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(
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
            // The adjoint of the nodal rule the grid velocity was read with.
            let rule = mpm::AdjointWeights::of(self.nodal_velocity, &ws.least_squares, &self.grid, &state.x);
            mpm::route_weighted(
                &mut ws.grid,
                &ws.stencils,
                &ws.scatter,
                &ws.f_route,
                self.mass_cutoff,
                &self.node_bcs,
                &mut ws.node_force,
                &mut ws.node_accel,
                &mut ws.acc_route,
                rule,
            );
            ws.clock.lap("forces routed through the grid");
        }
        let (scatter, acc_grid, acc_route) = (&ws.scatter, &ws.acc_grid, &ws.acc_route);
        out.v.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, a)| {
            if scatter[p] {
                *a += acc_grid[p];
                if form.grid_kinematics {
                    *a += acc_route[p];
                }
            }
        });
        out.x.copy_from_slice(&ws.w_kin);
        let vel_grad = &ws.vel_grad;
        out.density.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, d)| {
            *d = -state.density[p] * vel_grad[p].trace();
        });
        self.sph_external(t, out);
        Ok(())
    }

    /// Solve for the band correction in the configuration of `state`, from
    /// the explicit entries of the nominal operator: SPH rows
    /// gₚq = α Mₚ⁻ᵀ ∇ₚWₚq m_q/ρₚ (and −Σ on the diagonal) applied to the
    /// velocity each neighbour is read at (with grid kinematics, a material
    /// point's grid velocity, itself a nodal average of particle velocities),
    /// grid rows gₚq = (1 − α) Σᵢ ∇Sᵢₚ m_q Sᵢq / Mᵢ over free nodes.
    fn band_correction(&mut self, state: &State<D>, form: AdjointForm) -> Result<BandCorrection<D>, Error> {
        let n = state.len();
        let zeros_v = vec![Vector::<D>::zeros(); n];
        let zeros_s = vec![Matrix::<D>::zeros(); n];
        self.adjoint_core(&state.x, &zeros_v, &state.density, &zeros_s, 0.0, form)?;
        let ws = &self.ws;
        let nn = self.grid.num_nodes();
        let mut bc_node = vec![false; nn];
        for bc in &self.node_bcs {
            for &i in &bc.nodes {
                bc_node[i] = true;
            }
        }
        // Node → (particle, weight) lists of the scattering particles.
        let mut start = vec![0usize; nn + 1];
        for q in 0..n {
            if ws.scatter[q] {
                for (i, _, _) in ws.stencils[q].iter() {
                    start[i + 1] += 1;
                }
            }
        }
        for i in 0..nn {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut list = vec![(0u32, 0.0f64); start[nn]];
        for q in 0..n {
            if ws.scatter[q] {
                for (i, w, _) in ws.stencils[q].iter() {
                    list[fill[i]] = (q as u32, w);
                    fill[i] += 1;
                }
            }
        }
        let h = self.grid.dx;
        let mass = &self.particles.mass;
        // A free node's velocity as weights on particle velocities,
        // vᵢ = Σ_r Kᵢr v_r: the particles (r, Sᵢr) of a node whose velocity is
        // not prescribed or zero (as in mpm::solve), and `pre` Kᵢr, with
        // Kᵢr = m_r Sᵢr / Mᵢ for the mean, m_r Sᵢr (αᵢ + βᵢ·(x_r − xᵢ)) for the
        // least-squares fit.
        let node_list = |i: usize| -> Option<&[(u32, f64)]> {
            let mi = ws.grid.mass[i];
            (!bc_node[i] && mi > 0.0 && ws.grid.active[i]).then(|| &list[start[i]..start[i + 1]])
        };
        let (grid, nodal_velocity) = (&self.grid, self.nodal_velocity);
        // Kᵢr is m_r times the rule's adjoint weight (the same weights the
        // routing uses), over Mᵢ for the mean.
        let rule = mpm::AdjointWeights::of(nodal_velocity, &ws.least_squares, grid, &state.x);
        let node_weight = |i: usize, r: u32, s: f64, pre: f64| -> f64 {
            let r = r as usize;
            let per_mass = if rule.per_mass() { 1.0 / ws.grid.mass[i] } else { 1.0 };
            pre * mass[r] * rule.weight(r, i, s, grid.multi(i)) * per_mass
        };
        // The velocity SPH rows (and the correction) read for particle q, as
        // weights on the particle velocities: its own, or with grid kinematics
        // α_q of it and (1 − α_q) of its grid velocity Σᵢ Sᵢq Σ_r m_r Sᵢr v_r / Mᵢ.
        let kin_row = |q: usize| -> Vec<(u32, f64)> {
            let aq = ws.alpha[q];
            if !(form.grid_kinematics && ws.scatter[q] && aq < 1.0) {
                return vec![(q as u32, 1.0)];
            }
            let mut k: std::collections::BTreeMap<u32, f64> = std::collections::BTreeMap::new();
            if aq > 0.0 {
                k.insert(q as u32, aq);
            }
            for (i, wq, _) in ws.stencils[q].iter() {
                if let Some(avg) = node_list(i) {
                    for &(r, sr) in avg {
                        *k.entry(r).or_insert(0.0) += node_weight(i, r, sr, (1.0 - aq) * wq);
                    }
                }
            }
            k.into_iter().collect()
        };
        let rows = |p: usize| -> Vec<(u32, Vector<D>)> {
            let mut row: std::collections::BTreeMap<u32, Vector<D>> = std::collections::BTreeMap::new();
            let a = ws.alpha[p];
            let seen = |q: usize, g: Vector<D>, row: &mut std::collections::BTreeMap<u32, Vector<D>>| {
                for (r, k) in kin_row(q) {
                    *row.entry(r).or_insert_with(Vector::zeros) += g * k;
                }
            };
            if a > 0.0 {
                let mt = ws.m_inv[p].transpose();
                let mut diagonal = Vector::<D>::zeros();
                for &b in ws.neighbors.of(p) {
                    let bu = b as usize;
                    let g = mt * self.kernel.grad_w(&(state.x[p] - state.x[bu]), h) * (a * mass[bu] / state.density[p]);
                    seen(bu, g, &mut row);
                    diagonal -= g;
                }
                seen(p, diagonal, &mut row);
            }
            if a < 1.0 {
                for (i, _, gip) in ws.stencils[p].iter() {
                    if let Some(avg) = node_list(i) {
                        for &(q, s) in avg {
                            *row.entry(q).or_insert_with(Vector::zeros) += gip * node_weight(i, q, s, 1.0 - a);
                        }
                    }
                }
            }
            row.into_iter().collect()
        };
        let lp = self.particles.half_size.iter().map(|l| l.amax()).fold(0.0, f64::max);
        let volume: Vec<f64> = (0..n).map(|p| mass[p] / state.density[p]).collect();
        // Column targets: pure MPM on all particles, Σᵢ bᵢ m_q Sᵢq / Mᵢ with
        // bᵢ = Σₚ Vₚ ∇Sᵢₚ (zero at interior nodes, the boundary term outside).
        // The evaluations skip the stencils and pairs that add nothing to the
        // coupled sums; pure MPM and pure SPH on all particles need them all.
        let mut full_stencils = vec![Stencil::default(); n];
        mpm::stencils(
            &self.shape,
            &self.grid,
            &state.x,
            &self.particles.half_size,
            &ws.all,
            &ws.grid_row,
            &mut full_stencils,
        );
        let mut all_pairs = NeighborList::default();
        all_pairs.build(&state.x, &ws.all, &ws.all, h);
        let mut full_mass = vec![0.0; nn];
        let mut b = vec![Vector::<D>::zeros(); nn];
        // First and second moments about the node, for the least-squares rule.
        let mut first = vec![Vector::<D>::zeros(); nn];
        let mut second = vec![Matrix::<D>::zeros(); nn];
        for p in 0..n {
            for (i, w, g) in full_stencils[p].iter() {
                full_mass[i] += mass[p] * w;
                b[i] += g * volume[p];
                if nodal_velocity == NodalVelocity::LeastSquares {
                    let wdx = (state.x[p] - grid.node_position(i)) * (mass[p] * w);
                    first[i] += wdx;
                    second[i] += wdx * (state.x[p] - grid.node_position(i)).transpose();
                }
            }
        }
        // Kᵢq / m_q of pure MPM on all particles under the scene's rule.
        let penalty = crate::least_squares::slope_penalty(grid);
        let full_coef: Vec<(f64, Vector<D>)> = (0..nn)
            .map(|i| match nodal_velocity {
                NodalVelocity::LeastSquares if full_mass[i] > 0.0 => {
                    crate::least_squares::coefficients(full_mass[i], &first[i], &second[i], penalty)
                }
                _ => (0.0, Vector::zeros()),
            })
            .collect();
        // SPH columns target the column sums of pure SPH on all particles
        // (rows with the same gradient correction), MPM columns those of pure
        // MPM: zero inside either, each scheme's own boundary term at a surface.
        let mut sph_target = vec![Vector::<D>::zeros(); n];
        for p in 0..n {
            let mut moment = Matrix::<D>::zeros();
            let grads: Vec<(usize, Vector<D>)> = all_pairs
                .of(p)
                .iter()
                .map(|&q| {
                    let q = q as usize;
                    (q, self.kernel.grad_w(&(state.x[p] - state.x[q]), h) * (mass[q] / state.density[p]))
                })
                .collect();
            for (q, g) in &grads {
                moment += (state.x[*q] - state.x[p]) * g.transpose();
            }
            let mt = if form.corrected_gradient {
                moment.try_inverse().map(|m| m.transpose()).unwrap_or_else(Matrix::identity)
            } else {
                Matrix::identity()
            };
            for (q, g) in &grads {
                let g = mt * g * volume[p];
                sph_target[*q] += g;
                sph_target[p] -= g;
            }
        }
        let column_target: Vec<Vector<D>> = (0..n)
            .map(|q| {
                if ws.alpha[q] > 0.0 {
                    return sph_target[q];
                }
                let mut t = Vector::<D>::zeros();
                // Over the nodes the coupled grid rows read (free ones): a
                // prescribed node's boundary term is not in any row, and
                // asking for it made a fixed-end bar's constraints
                // inconsistent (misfit 3.4 instead of 1e-14).
                for (i, w, _) in ws.stencils[q].iter() {
                    if full_mass[i] > 0.0 && !bc_node[i] {
                        t += match nodal_velocity {
                            NodalVelocity::MassWeighted => b[i] * (mass[q] * w / full_mass[i]),
                            NodalVelocity::LeastSquares => {
                                let (alpha, beta) = full_coef[i];
                                b[i] * (mass[q] * w * (alpha + beta.dot(&(state.x[q] - grid.node_position(i)))))
                            }
                        };
                    }
                }
                t
            })
            .collect();
        let exact_rows: Vec<bool> = ws.alpha.iter().map(|&a| a > 0.0).collect();
        let inp = BandInput {
            column_target: &column_target,
            exact_rows: &exact_rows,
            x: &state.x,
            volume: &volume,
            scheme: &self.particles.scheme,
            reach: 2.0 * (self.grid.dx + lp),
            spacing: self.spacing,
            kinematics: if form.grid_kinematics { Some(&kin_row) } else { None },
        };
        Ok(band::solve(&inp, rows))
    }

    /// Figures of the band correction, once it has been computed.
    pub fn band_report(&self) -> Option<crate::band::CorrectionReport> {
        self.ws.band.as_ref().map(|b| b.report)
    }

    /// Rebuild what an adjoint coupling fixes from one configuration, its
    /// shares and band correction, from `state` (after re-typing changed a
    /// scheme), and keep `state` as their reference for checkpoints. A
    /// one-way coupling only recomputes its shares, at the next evaluation.
    ///
    /// Energy stays balanced across a rebuild: the forces of every evaluation
    /// are the exact adjoint of that evaluation's operator, so the power of
    /// the forces is minus the stress power whatever operator it is.
    fn rebuild_coupling(&mut self, state: &State<D>) -> Result<(), Error> {
        let Some(form) = self.coupling.adjoint() else { return Ok(()) };
        self.resize(state.len());
        self.ws.alpha.clear();
        self.ws.band = None;
        self.ensure_shares(&state.x, Some(form));
        if form.band_correction && self.ws.any_sph_share {
            self.ws.band = Some(self.band_correction(state, form)?);
        }
        self.coupling_reference = Some(state.clone());
        self.shares_rebuilt = false;
        Ok(())
    }

    /// Give every particle the scheme of the re-typing map at `x`; returns
    /// how many changed. The per-scheme flags and the shares are rebuilt
    /// only when one did.
    fn retype_particles(&mut self, x: &[Vector<D>]) -> usize {
        let Some(map) = &self.retype else { return 0 };
        let scheme = &mut self.particles.scheme;
        let changed = scheme
            .par_iter_mut()
            .zip(x.par_iter())
            .with_min_len(crate::PAR_MIN_LEN)
            .map(|(s, x)| {
                let new = map(x);
                let c = usize::from(new != *s);
                *s = new;
                c
            })
            .sum::<usize>();
        // Before the first evaluation `resize` sets the flags from the schemes.
        if changed > 0 && self.ws.sph.len() == x.len() {
            self.scheme_flags();
            // Recomputed from the schemes at the next evaluation.
            self.ws.alpha.clear();
        }
        changed
    }

    /// The per-scheme particle flags, from the schemes, in place (sized by
    /// [`Model::resize`]).
    fn scheme_flags(&mut self) {
        let (scheme, ws) = (&self.particles.scheme, &mut self.ws);
        for (p, &s) in scheme.iter().enumerate() {
            ws.sph[p] = s == Scheme::Sph;
            ws.mpm[p] = s == Scheme::Mpm;
        }
    }

    fn resize(&mut self, n: usize) {
        let ws = &mut self.ws;
        if ws.sph.len() == n {
            return;
        }
        ws.stencils = vec![Stencil::default(); n];
        ws.wave = vec![0.0; n];
        ws.volume = vec![0.0; n];
        ws.vel_grad = vec![Matrix::zeros(); n];
        ws.candidate = vec![true; n];
        ws.all = vec![true; n];
        ws.scatter = vec![false; n];
        ws.grid_row = vec![false; n];
        ws.sph_row = vec![false; n];
        ws.sph_only = vec![false; n];
        ws.grid_share = vec![0.0; n];
        ws.l_sph = vec![Matrix::zeros(); n];
        ws.l_grid = vec![Matrix::zeros(); n];
        ws.m_inv = vec![Matrix::identity(); n];
        ws.p_stress = vec![Matrix::zeros(); n];
        ws.vs = vec![Matrix::zeros(); n];
        ws.acc_grid = vec![Vector::zeros(); n];
        ws.v_grid = vec![Vector::zeros(); n];
        ws.w_kin = vec![Vector::zeros(); n];
        ws.f_route = vec![Vector::zeros(); n];
        ws.acc_route = vec![Vector::zeros(); n];
        ws.alpha.clear();
        ws.band = None;
        ws.r_stress = vec![Matrix::zeros(); n];
        ws.tension = vec![false; n];
        ws.stress_over_rho2 = vec![Matrix::zeros(); n];
        ws.disp = vec![Vector::zeros(); n];
        ws.disp_grad = vec![Matrix::zeros(); n];
        ws.disp_minv = vec![Matrix::identity(); n];
        ws.v_kick = vec![Vector::zeros(); n];
        ws.sph = vec![false; n];
        ws.mpm = vec![false; n];
        self.scheme_flags();
    }

    /// How many times the SPH neighbour search has run its cell search (the
    /// other evaluations reused the Verlet rows).
    pub fn neighbour_searches(&self) -> u64 {
        self.ws.neighbors.searches()
    }

    /// Wall time of each stage of the rate evaluations so far.
    pub fn stage_times(&self) -> &StageClock {
        &self.ws.clock
    }

    /// The grid state of the last rate evaluation (nodal mass, velocity, ...).
    pub fn grid_state(&self) -> &GridState<D> {
        &self.ws.grid
    }
}

impl<const D: usize, K: Kernel<D>, S: ShapeFn<D>> Model<D, K, S> {
    /// The rates at `state`; with `kick = Some(Δt)` (not for an adjoint pass)
    /// every field but the velocity is evaluated with the kicked velocities
    /// v + Δt·a: the grid velocities are kicked before G2P (update stress
    /// last), and SPH's velocity sums rerun with the kicked velocities.
    fn evaluate(&mut self, state: &State<D>, t: f64, out: &mut Rates<D>, kick: Option<f64>) -> Result<(), Error> {
        let n = state.len();
        self.ws.clock.start_evaluation();
        self.resize(n);
        let mass = &self.particles.mass;
        self.ws.volume.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, v)| {
            *v = mass[p] / state.density[p];
        });
        let adjoint = self.coupling.adjoint();
        self.ensure_shares(&state.x, adjoint);
        // With no SPH share anywhere an adjoint coupling is plain MPM (no
        // band, no SPH rows, nothing to route): the one-way MPM pass is the
        // same sums without the neighbour search and the SPH passes.
        let adjoint = adjoint.filter(|_| self.ws.any_sph_share);
        let any_sph = self.ws.sph.iter().any(|&s| s);
        // Only SPH's pair terms read the wave speeds: MPM alone skips them.
        if adjoint.is_some() || any_sph {
            let mut wave = std::mem::take(&mut self.ws.wave);
            self.wave_speeds(&state.density, &mut wave);
            self.ws.wave = wave;
        }
        self.ws.clock.lap("wave speeds and volumes");
        if let Some(form) = adjoint {
            self.adjoint_pass(state, t, out, form)?;
        } else {
            if any_sph {
                self.sph_pass(state, out);
                self.ws.clock.lap("SPH");
            }
            if self.ws.mpm.iter().any(|&s| s) {
                self.mpm_pass(state, t, out, kick)?;
            }
            self.sph_external(t, out);
        }
        self.ws.clock.lap("external forces");
        if let Some(c) = self.damping {
            out.v.par_iter_mut().zip(&state.v).with_min_len(crate::PAR_MIN_LEN).for_each(|(a, v)| *a -= v * c);
        }
        for e in &self.effects {
            e.accelerate(t, state, &self.particles, &mut out.v);
        }
        for pv in &self.bcs.velocity {
            let a = pv.velocity * pv.ramp.rate(t);
            for &p in &pv.particles {
                out.v[p] = a;
                out.x[p] = state.v[p] + a * kick.unwrap_or(0.0);
            }
        }
        self.ws.clock.lap("damping and boundary conditions");
        if let Some(dt) = kick {
            self.sph_kinematics(state, dt, out);
        }
        let ws = &self.ws;
        out.strain
            .par_iter_mut()
            .zip(ws.vel_grad.par_iter())
            .with_min_len(crate::PAR_MIN_LEN)
            .for_each(|(e, l)| *e = strain_rate(l));
        for b in &self.bodies {
            let r = b.range.clone();
            b.material.stress_rates(&state.stress[r.clone()], &ws.vel_grad[r.clone()], &mut out.stress[r]);
        }
        for ls in &self.bcs.layer_stress {
            let rate = ls.stress * ls.ramp.rate(t);
            for &p in &ls.particles {
                out.stress[p] = rate;
            }
        }
        self.stress_work(state, kick, out);
        self.ws.clock.lap("constitutive update");
        Ok(())
    }

    /// d(work)/dt = V σ : ε̇. In a kick-first step σ is taken at the middle of
    /// the step, σ + ½Δt σ̇: with σⁿ alone the summed work would fall short of
    /// the stored elastic energy by ½Δt² ε̇ : C : ε̇ every step, a drift that
    /// grows with the run; the midpoint makes it exact for linear elasticity.
    fn stress_work(&self, state: &State<D>, kick: Option<f64>, out: &mut Rates<D>) {
        let half = 0.5 * kick.unwrap_or(0.0);
        let volume = &self.ws.volume;
        let (rate, strain) = (&out.stress, &out.strain);
        out.work.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, w)| {
            *w = volume[p] * ddot(&(state.stress[p] + rate[p] * half), &strain[p]);
        });
    }

    /// SPH's velocity sums again, with the kicked velocities v + Δt·a of every
    /// particle (material points among the neighbours included), and SPH
    /// particles moving with them.
    fn sph_kinematics(&mut self, state: &State<D>, dt: f64, out: &mut Rates<D>) {
        let ws = &mut self.ws;
        if !ws.sph.iter().any(|&s| s) {
            return;
        }
        ws.v_kick
            .par_iter_mut()
            .zip(state.v.par_iter().zip(&out.v))
            .with_min_len(crate::PAR_MIN_LEN)
            .for_each(|(k, (v, a))| *k = v + a * dt);
        let inp = SphInput {
            x: &state.x,
            v: &ws.v_kick,
            density: &state.density,
            stress_over_rho2: &[],
            mass: &self.particles.mass,
            volume: &ws.volume,
            wave_speed: &ws.wave,
            active: &ws.sph,
            neighbors: &ws.neighbors,
            h: self.grid.dx,
        };
        let o = SphOutput { accel: &mut out.v, drho: &mut out.density, vel_grad: &mut ws.vel_grad };
        sph::kinematics(&self.kernel, &inp, o);
        moves_with(&mut out.x, &ws.v_kick, &ws.sph);
        ws.clock.lap("SPH kinematics");
    }
}

impl<const D: usize, K: Kernel<D>, S: ShapeFn<D>> System<D> for Model<D, K, S> {
    fn rates(&mut self, state: &State<D>, t: f64, out: &mut Rates<D>) -> Result<(), Error> {
        self.evaluate(state, t, out, None)
    }

    fn kicked_rates(&mut self, state: &State<D>, t: f64, dt: f64, out: &mut Rates<D>) -> Result<Option<usize>, Error> {
        self.resize(state.len());
        self.ensure_shares(&state.x, self.coupling.adjoint());
        let fused = self.coupling.adjoint().is_none() || !self.ws.any_sph_share;
        if fused && self.nodal_velocity == NodalVelocity::MassWeighted {
            self.evaluate(state, t, out, Some(dt))?;
            return Ok(Some(1));
        }
        // The adjoint pass couples every velocity to every other through the
        // band, and a least-squares nodal velocity is not linear in the
        // nodal momentum alone, so neither fuses its kick: accelerations at
        // yⁿ, then the rest at (xⁿ, vⁿ⁺¹).
        let mut kicked = std::mem::take(&mut self.ws.kick_state);
        let mut accel = std::mem::take(&mut self.ws.kick_accel);
        let res = (|| {
            self.evaluate(state, t, out, None)?;
            accel.clone_from(&out.v);
            kicked.clone_from(state);
            for (v, a) in kicked.v.iter_mut().zip(&accel) {
                *v += a * dt;
            }
            self.constrain(&mut kicked, t + dt);
            self.evaluate(&kicked, t, out, None)?;
            out.v.clone_from(&accel);
            self.stress_work(state, Some(dt), out);
            Ok(Some(2))
        })();
        self.ws.kick_state = kicked;
        self.ws.kick_accel = accel;
        res
    }

    fn constrain(&self, state: &mut State<D>, t: f64) {
        for ls in &self.bcs.layer_stress {
            let s = ls.stress * ls.ramp.value(t);
            for &p in &ls.particles {
                state.stress[p] = s;
            }
        }
        for pv in &self.bcs.velocity {
            let v = pv.velocity * pv.ramp.value(t);
            for &p in &pv.particles {
                state.v[p] = v;
            }
        }
    }
}

/// Tractions through the grid: each loaded particle's share of t·A acts at its
/// face point x_p + l_p n, with the hat along the normal and the shape
/// function along the face (a surface integral of the node functions).
#[allow(clippy::too_many_arguments)]
fn grid_tractions<const D: usize, S: ShapeFn<D>>(
    shape: &S,
    grid: &Grid<D>,
    particles: &Particles<D>,
    bcs: &ParticleBcs<D>,
    x: &[Vector<D>],
    t: f64,
    share: &[f64],
    force: &mut [Vector<D>],
) {
    let mut face = Stencil::<D>::default();
    for tr in &bcs.tractions {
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
            shape.stencil(grid, &xs, &lp_face, &mut face);
            for (n, w, _) in face.iter() {
                force[n] += tv * (share[p] * area * w);
            }
        }
    }
}

/// A model, its state and an integrator: what a user steps.
pub struct Simulation<const D: usize, K: Kernel<D>, S: ShapeFn<D>> {
    /// The model.
    pub model: Model<D, K, S>,
    state: State<D>,
    /// The second state buffer: the step writes into it, then the two swap.
    spare: State<D>,
    integrator: Box<dyn Integrator<D>>,
    /// Simulated time (s).
    pub time: f64,
    /// Completed steps.
    pub step: u64,
    dt: f64,
    /// The Courant number the step follows (`None`: a fixed step, only checked).
    courant: Option<f64>,
    /// Wave speeds, kept for the step-size check of every step.
    speeds: Vec<f64>,
    /// Scheme changes made by re-typing so far.
    retyped: u64,
}

impl<const D: usize, K: Kernel<D>, S: ShapeFn<D>> Simulation<D, K, S> {
    /// The current state.
    pub fn state(&self) -> &State<D> {
        &self.state
    }
    /// Mutable access to the state (invalidates the integrator's cache).
    pub fn state_mut(&mut self) -> &mut State<D> {
        self.integrator.invalidate();
        &mut self.state
    }
    /// Replace the coupling strategy (before or between steps); scratch data that
    /// depends on it (blend weights, band correction) is rebuilt at the next step,
    /// from the state at its start, and a later checkpoint carries that state
    /// so that a run resumed with the new coupling rebuilds the same.
    pub fn set_coupling(&mut self, coupling: Box<dyn Coupling>) {
        self.model.coupling = coupling;
        self.model.ws.alpha.clear();
        self.model.ws.band = None;
        self.integrator.invalidate();
    }
    /// Replace the integrator (one of the program's own, say) before or
    /// between steps; the step size stays.
    pub fn set_integrator(&mut self, integrator: Box<dyn Integrator<D>>) {
        self.integrator = integrator;
    }
    /// Add an effect of the program's own (see [`crate::effect`]) before or
    /// between steps (invalidates the integrator's cache).
    pub fn add_effect(&mut self, effect: impl Effect<D> + 'static) {
        self.model.effects.push(Box::new(effect));
        self.integrator.invalidate();
    }
    /// Time step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// Name of the integrator.
    pub fn integrator_name(&self) -> &'static str {
        self.integrator.name()
    }
    /// Rate evaluations the last step took.
    pub fn last_evaluations(&self) -> usize {
        self.integrator.last_evaluations()
    }
    /// Set the time step from a Courant number: Δt = C·ℓ/max(c + |v|).
    pub fn set_courant(&mut self, courant: f64) -> Result<f64, Error> {
        if !(courant > 0.0 && courant <= MAX_COURANT) {
            return Err(Error::invalid("courant", format!("must lie in (0, {MAX_COURANT}], got {courant}")));
        }
        let (limit, _) = self.model.stable_dt(&self.state);
        self.dt = courant * limit;
        self.courant = Some(courant);
        Ok(self.dt)
    }
    /// Set the time step explicitly; refused above the stability limit.
    pub fn set_dt(&mut self, dt: f64) -> Result<(), Error> {
        let (limit, why) = self.model.stable_dt(&self.state);
        let limit = MAX_COURANT * limit;
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(Error::invalid("dt", format!("must be positive and finite, got {dt}")));
        }
        if dt > limit {
            return Err(Error::TimeStepTooLarge { dt, limit, why });
        }
        self.dt = dt;
        self.courant = None;
        Ok(())
    }

    /// Before every step: a step set by a Courant number follows the
    /// stability limit as the velocities (and densities) change, shrinking as
    /// soon as it is more than [`DT_MARGIN`] above C × limit and growing back
    /// once it is [`DT_MARGIN`]² below (the hysteresis keeps a run near rest
    /// at one step, bit for bit); a fixed step that the motion has made
    /// unstable stops the run with the limit.
    fn follow_stability_limit(&mut self) -> Result<(), Error> {
        let (limit, len, speed) = self.model.stable_dt_with(&self.state, &mut self.speeds);
        match self.courant {
            Some(c) => {
                let target = c * limit;
                if self.dt > target * DT_MARGIN || self.dt * DT_MARGIN * DT_MARGIN < target {
                    self.dt = target;
                }
            }
            None if self.dt > MAX_COURANT * limit => {
                return Err(Error::TimeStepTooLarge {
                    dt: self.dt,
                    limit: MAX_COURANT * limit,
                    why: format!(
                        "at step {}: length {len} m, speed max(c + |v|) = {speed:.6e} m/s; give a Courant number instead of a fixed step",
                        self.step + 1
                    ),
                });
            }
            None => {}
        }
        Ok(())
    }
    /// Impose the prescribed velocities and stresses on the current state at
    /// the current time (after editing it by hand).
    pub fn apply_constraints(&mut self) {
        self.integrator.invalidate();
        self.model.constrain(&mut self.state, self.time);
    }
    /// Energy and momentum now.
    pub fn diagnostics(&self) -> Diagnostics<D> {
        self.model.diagnostics(&self.state)
    }
    /// Advance one step. A non-finite field stops the run with the step,
    /// particle and field named; the state is left as it was before the step.
    pub fn advance(&mut self) -> Result<(), Error> {
        let clock = &mut self.model.ws.clock;
        clock.in_step = true;
        clock.start();
        let res = self.advance_timed();
        let clock = &mut self.model.ws.clock;
        clock.lap(INTEGRATOR_STAGE);
        clock.in_step = false;
        res
    }

    /// [`Simulation::advance`], inside the stage clock's step.
    fn advance_timed(&mut self) -> Result<(), Error> {
        self.follow_stability_limit()?;
        // The step writes into the second buffer and the state before it
        // stays where it is, to fall back on if the step fails; the buffers
        // are swapped once it succeeded (no copy of the state per step).
        let (old, new) = (&self.state, &mut self.spare);
        let res = self.integrator.step_into(&mut self.model, old, new, self.time, self.dt);
        let res = res.and_then(|_| match new.first_non_finite() {
            Some((particle, field)) => {
                Err(Error::NonFinite { step: self.step + 1, time: self.time + self.dt, particle, field })
            }
            None => Ok(()),
        });
        if let Err(e) = res {
            self.integrator.invalidate();
            return Err(e.at_step(self.step + 1));
        }
        std::mem::swap(&mut self.state, &mut self.spare);
        if std::mem::take(&mut self.model.shares_rebuilt) && self.step > 0 {
            // The step's first evaluation rebuilt the coupling (after
            // `set_coupling`) from the state before the step: a checkpoint
            // must carry it, or a resumed run would rebuild from the initial
            // state.
            self.model.coupling_reference = Some(self.spare.clone());
        }
        self.model.project(&mut self.state);
        self.time += self.dt;
        self.step += 1;
        let changed = self.model.retype_particles(&self.state.x);
        if changed > 0 {
            // Rates cached by the integrator were for the old schemes.
            self.integrator.invalidate();
            self.retyped += changed as u64;
            self.model.rebuild_coupling(&self.state).map_err(|e| e.at_step(self.step))?;
        }
        Ok(())
    }
    /// Scheme changes re-typing has made by the steps of this simulation
    /// (not counting those before a restored checkpoint; 0 without re-typing).
    pub fn retyped(&self) -> u64 {
        self.retyped
    }
    /// Advance `n` steps, calling `observe` after each.
    ///
    /// Call it from inside a rayon pool (`rayon::scope(|_| ...)` or
    /// `pool.install(|| ...)`): a step is some thirty parallel loops, and
    /// from a thread outside the pool each of them costs a sleep and a
    /// wake-up (45 % of a 1-thread MPM step in the Performance chapter).
    pub fn run(&mut self, n: u64, mut observe: impl FnMut(&Self)) -> Result<(), Error> {
        for _ in 0..n {
            self.advance()?;
            observe(self);
        }
        Ok(())
    }
    /// Everything that changes during the run, for a checkpoint.
    pub fn checkpoint(&self) -> crate::checkpoint::Checkpoint {
        crate::checkpoint::Checkpoint {
            dimension: D,
            particles: self.state.len(),
            integrator: self.integrator.name().to_string(),
            step: self.step,
            time: self.time,
            dt: self.dt,
            fields: crate::checkpoint::Checkpoint::fields_of(&self.state),
            integrator_cache: self.integrator.save(),
            histories: self.model.bodies.iter().map(|b| b.material.save_history()).collect(),
            coupling_reference: self.model.coupling_reference.as_ref().map(crate::checkpoint::Checkpoint::fields_of),
        }
    }
    /// Continue from a checkpoint. `self` must be freshly built from the same
    /// scene (step 0): the caches an adjoint coupling fixes from one
    /// configuration (coupling shares, band correction) are computed here
    /// from the state the original run last computed them from (the initial
    /// state, or the one the checkpoint holds when re-typing rebuilt them),
    /// and then the checkpointed state, time, step, integrator cache and
    /// material histories replace the current ones. The run then continues
    /// bit for bit.
    pub fn restore(&mut self, cp: &crate::checkpoint::Checkpoint) -> Result<(), Error> {
        if self.step != 0 {
            return Err(Error::invalid("restore", "needs a freshly built simulation (step 0)"));
        }
        if cp.particles != self.state.len() || cp.integrator != self.integrator.name() {
            return Err(Error::invalid(
                "restore",
                format!(
                    "the checkpoint has {} particles and the {} integrator; this simulation has {} and {}",
                    cp.particles,
                    cp.integrator,
                    self.state.len(),
                    self.integrator.name()
                ),
            ));
        }
        if cp.histories.len() != self.model.bodies.len() {
            return Err(Error::invalid(
                "restore",
                format!(
                    "the checkpoint has {} bodies, this simulation {}",
                    cp.histories.len(),
                    self.model.bodies.len()
                ),
            ));
        }
        let state = cp.state::<D>()?;
        match cp.coupling_reference::<D>()? {
            Some(reference) => {
                // Re-typing rebuilt the coupling from this state, with the
                // schemes of its positions (which the checkpointed state has
                // too: any later change would have rebuilt it again).
                self.model.retype_particles(&reference.x);
                self.model.rebuild_coupling(&reference)?;
            }
            None => {
                self.rates()?;
                // Built from the initial state, which is what `None` says.
                self.model.shares_rebuilt = false;
            }
        }
        for (b, h) in self.model.bodies.iter_mut().zip(&cp.histories) {
            b.material.load_history(h)?;
        }
        self.integrator.restore(&cp.integrator_cache, cp.particles)?;
        self.state = state;
        // Under re-typing a particle's scheme is a function of its position.
        self.model.retype_particles(&self.state.x);
        self.time = cp.time;
        self.step = cp.step;
        self.dt = cp.dt;
        Ok(())
    }
    /// Evaluate the rates at the current state without stepping (for tests and probes).
    pub fn rates(&mut self) -> Result<Rates<D>, Error> {
        let mut r = Rates::zeros(self.state.len());
        self.model.rates(&self.state, self.time, &mut r)?;
        Ok(r)
    }
}

/// Assembles a [`Simulation`]: bodies of particles, boundary conditions,
/// effects, coupling and integrator.
pub struct SimulationBuilder<const D: usize, K: Kernel<D>, S: ShapeFn<D>> {
    particles: Particles<D>,
    x: Vec<Vector<D>>,
    bodies: Vec<BodySlot<D>>,
    grid: Grid<D>,
    kernel: K,
    shape: S,
    coupling: Box<dyn Coupling>,
    viscosity: Option<ArtificialViscosity>,
    damping: Option<f64>,
    hourglass: Option<Hourglass>,
    artificial_stress: Option<ArtificialStress>,
    gravity: Option<Vector<D>>,
    effects: Vec<Box<dyn Effect<D>>>,
    node_bcs: Vec<NodeVelocity>,
    bcs: ParticleBcs<D>,
    spacing: f64,
    nodal_velocity: NodalVelocity,
    retype: Option<SchemeMap<D>>,
}

impl<const D: usize, K: Kernel<D>, S: ShapeFn<D>> SimulationBuilder<D, K, S> {
    /// Start from a grid (its cell width is also the SPH support radius), a
    /// kernel and a shape function. The coupling defaults to [`Consistent`],
    /// the one that conserves energy and momentum and passes the patch test.
    pub fn new(grid: Grid<D>, kernel: K, shape: S) -> Self {
        Self {
            particles: Particles::default(),
            x: Vec::new(),
            bodies: Vec::new(),
            grid,
            kernel,
            shape,
            coupling: Box::new(Consistent),
            viscosity: None,
            damping: None,
            hourglass: None,
            artificial_stress: None,
            gravity: None,
            effects: Vec::new(),
            node_bcs: Vec::new(),
            bcs: ParticleBcs::default(),
            spacing: f64::INFINITY,
            nodal_velocity: NodalVelocity::MassWeighted,
            retype: None,
        }
    }

    /// Add a body: particles at `positions` on a lattice of spacing `spacing`
    /// (volume spacing^D each, GIMP half-size spacing/2), of one material and
    /// density, each advanced by the scheme `scheme_at` returns for its position.
    /// Returns the body's particle range.
    pub fn body<M: Constitutive<D>>(
        &mut self,
        positions: &[Vector<D>],
        spacing: f64,
        density: f64,
        material: M,
        scheme_at: impl Fn(&Vector<D>) -> Scheme,
    ) -> Result<Range<usize>, Error> {
        let full = vec![1.0; positions.len()];
        self.body_with_fractions(positions, &full, spacing, density, material, scheme_at)
    }

    /// Like [`Self::body`], with particle p carrying the fraction `fraction[p]`
    /// of a full lattice cell's volume (and mass): a cell cut by a curved
    /// surface keeps only its material part, so the body's volume is that of
    /// the shape rather than of a staircase. GIMP half-sizes stay spacing/2.
    pub fn body_with_fractions<M: Constitutive<D>>(
        &mut self,
        positions: &[Vector<D>],
        fraction: &[f64],
        spacing: f64,
        density: f64,
        material: M,
        scheme_at: impl Fn(&Vector<D>) -> Scheme,
    ) -> Result<Range<usize>, Error> {
        if fraction.len() != positions.len() {
            return Err(Error::invalid(
                "body.fraction",
                format!("{} fractions for {} particles", fraction.len(), positions.len()),
            ));
        }
        if let Some(p) = fraction.iter().position(|f| !(*f > 0.0 && *f <= 1.0)) {
            return Err(Error::invalid(
                "body.fraction",
                format!("particle {p}: must be in (0, 1], got {}", fraction[p]),
            ));
        }
        if positions.is_empty() {
            return Err(Error::invalid("body.positions", "a body needs at least one particle"));
        }
        if !(spacing > 0.0 && spacing.is_finite()) {
            return Err(Error::invalid("body.spacing", format!("must be positive, got {spacing}")));
        }
        if !(density > 0.0 && density.is_finite()) {
            return Err(Error::invalid("body.density", format!("must be positive, got {density}")));
        }
        let start = self.x.len();
        let vol = spacing.powi(D as i32);
        for (x, f) in positions.iter().zip(fraction) {
            self.x.push(*x);
            self.particles.mass.push(density * vol * f);
            self.particles.rest_density.push(density);
            self.particles.half_size.push(Vector::repeat(0.5 * spacing));
            self.particles.scheme.push(scheme_at(x));
            self.particles.body.push(self.bodies.len());
        }
        let range = start..self.x.len();
        self.bodies.push(BodySlot { range: range.clone(), material: Box::new(Body::new(material, positions.len())) });
        self.spacing = self.spacing.min(spacing);
        Ok(range)
    }

    /// Particles added so far.
    pub fn particle_count(&self) -> usize {
        self.x.len()
    }
    /// Indices of the particles added so far that satisfy a predicate on position.
    pub fn particles_where(&self, pred: impl Fn(&Vector<D>) -> bool) -> Vec<usize> {
        (0..self.x.len()).filter(|&p| pred(&self.x[p])).collect()
    }

    /// Indices of the particles in the `count` outermost lattice layers along
    /// `axis`, on the high side if `high`: within (count − ½) of its own
    /// spacing of the extreme coordinate, so a layer is a row of the lattice.
    pub fn outer_layers(&self, axis: usize, high: bool, count: usize) -> Vec<usize> {
        let c = |p: usize| if high { self.x[p][axis] } else { -self.x[p][axis] };
        let extreme = (0..self.x.len()).map(c).fold(f64::NEG_INFINITY, f64::max);
        (0..self.x.len())
            .filter(|&p| extreme - c(p) < (2.0 * count as f64 - 1.0) * self.particles.half_size[p][axis])
            .collect()
    }

    /// Indices of the grid nodes that satisfy a predicate on position.
    pub fn nodes_where(&self, pred: impl Fn(&Vector<D>) -> bool) -> Vec<usize> {
        (0..self.grid.num_nodes()).filter(|&n| pred(&self.grid.node_position(n))).collect()
    }

    /// Use another coupling strategy.
    pub fn coupling(mut self, c: impl Coupling + 'static) -> Self {
        self.coupling = Box::new(c);
        self
    }
    /// Use another coupling strategy, already boxed.
    pub fn coupling_boxed(mut self, c: Box<dyn Coupling>) -> Self {
        self.coupling = c;
        self
    }
    /// Turn artificial viscosity on (it is off unless asked for).
    pub fn viscosity(mut self, av: ArtificialViscosity) -> Self {
        self.viscosity = Some(av);
        self
    }
    /// Mass-proportional damping dv/dt −= c v (off unless asked for).
    pub fn damping(mut self, c: f64) -> Self {
        self.damping = Some(c);
        self
    }
    /// Monaghan–Gray artificial stress against the tensile instability (off unless asked for).
    pub fn artificial_stress(mut self, a: ArtificialStress) -> Self {
        self.artificial_stress = Some(a);
        self
    }
    /// Hourglass control of SPH pairs (needs an adjoint coupling).
    pub fn hourglass(mut self, hg: Hourglass) -> Self {
        self.hourglass = Some(hg);
        self
    }
    /// Re-type particles as they move: after every step each particle takes
    /// the scheme `map` gives at its position, keeping its whole state (so
    /// velocity and stress are continuous by construction). With an adjoint
    /// coupling a step that changes a scheme also rebuilds the shares and
    /// the band correction from the new configuration (one band solve).
    pub fn retype(mut self, map: SchemeMap<D>) -> Self {
        self.retype = Some(map);
        self
    }
    /// How nodal velocities are formed (see [`crate::least_squares`]); the
    /// least-squares fit needs linear hats.
    pub fn nodal_velocity(mut self, nv: NodalVelocity) -> Self {
        self.nodal_velocity = nv;
        self
    }
    /// Add an effect of the program's own (see [`crate::effect`]).
    pub fn effect(mut self, effect: impl Effect<D> + 'static) -> Self {
        self.effects.push(Box::new(effect));
        self
    }

    /// A uniform body acceleration (m/s²).
    pub fn gravity(mut self, g: Vector<D>) -> Self {
        self.gravity = Some(g);
        self
    }
    /// Prescribe a nodal velocity component.
    pub fn node_velocity(mut self, bc: NodeVelocity) -> Self {
        self.node_bcs.push(bc);
        self
    }
    /// Particle boundary conditions.
    pub fn bcs(&mut self) -> &mut ParticleBcs<D> {
        &mut self.bcs
    }

    /// Finish with an integrator and a Courant number.
    pub fn build(self, integrator: IntegratorKind, courant: f64) -> Result<Simulation<D, K, S>, Error>
    where
        Const<D>: Dim<D>,
    {
        if self.x.is_empty() {
            return Err(Error::invalid("bodies", "the simulation has no particles"));
        }
        let n = self.x.len();
        let check = |list: &[usize], what: &str| -> Result<(), Error> {
            match list.iter().find(|&&p| p >= n) {
                Some(p) => Err(Error::invalid(what, format!("particle index {p} out of range (n = {n})"))),
                None => Ok(()),
            }
        };
        for t in &self.bcs.tractions {
            check(&t.particles, "traction.particles")?;
            let nonzero = t.normal.iter().filter(|c| **c != 0.0).count();
            if nonzero != 1 || (t.normal.norm() - 1.0).abs() > 1e-12 {
                return Err(Error::invalid("traction.normal", "must be a unit vector along a coordinate axis"));
            }
        }
        for l in &self.bcs.layer_stress {
            check(&l.particles, "layer_stress.particles")?;
        }
        for v in &self.bcs.velocity {
            check(&v.particles, "particle_velocity.particles")?;
        }
        let nn = self.grid.num_nodes();
        for b in &self.node_bcs {
            if b.axis >= D || b.nodes.iter().any(|&i| i >= nn) {
                return Err(Error::invalid("node_velocity", "axis or node index out of range"));
            }
        }
        if let Some(c) = self.damping
            && !(c >= 0.0 && c.is_finite())
        {
            return Err(Error::invalid("damping", format!("must be non-negative, got {c}")));
        }
        if self.hourglass.is_some() && self.coupling.adjoint().is_none() {
            return Err(Error::invalid(
                "hourglass",
                format!(
                    "hourglass control needs an adjoint coupling (blended or consistent), not `{}`",
                    self.coupling.name()
                ),
            ));
        }
        if self.nodal_velocity == NodalVelocity::LeastSquares {
            let lp = self.particles.half_size.iter().map(|l| l.amax()).fold(0.0, f64::max);
            if self.shape.radius(self.grid.dx, lp) > self.grid.dx * (1.0 + 1e-12) {
                return Err(Error::invalid(
                    "nodal_velocity",
                    format!(
                        "least-squares nodal velocities need a shape function whose support is the cell (linear hats), not `{}`: a free surface's points sit on the edge of the next nodes' support, whose fits then cannot see the slope (see mpmsph::least_squares)",
                        self.shape.name()
                    ),
                ));
            }
        }
        let mut state = State::zeros(n);
        state.x = self.x;
        state.density = self.particles.rest_density.clone();
        let model = Model {
            particles: self.particles,
            bodies: self.bodies,
            grid: self.grid,
            kernel: self.kernel,
            shape: self.shape,
            coupling: self.coupling,
            viscosity: self.viscosity,
            damping: self.damping,
            hourglass: self.hourglass,
            artificial_stress: self.artificial_stress,
            positive_part: <Const<D> as Dim<D>>::positive_part,
            reference: state.x.clone(),
            gravity: self.gravity,
            effects: self.effects,
            node_bcs: self.node_bcs,
            bcs: self.bcs,
            spacing: self.spacing,
            mass_cutoff: 0.0,
            nodal_velocity: self.nodal_velocity,
            retype: self.retype,
            coupling_reference: None,
            shares_rebuilt: false,
            ws: Workspace::default(),
        };
        // Material points must start with their whole support on the grid.
        for p in 0..n {
            if model.particles.scheme[p] == Scheme::Mpm {
                let mut st = Stencil::default();
                if !model.shape.stencil(&model.grid, &state.x[p], &model.particles.half_size[p], &mut st) {
                    return Err(Error::ParticleOutsideGrid {
                        step: 0,
                        particle: p,
                        position: state.x[p].iter().copied().collect(),
                    });
                }
            }
        }
        let mut sim = Simulation {
            model,
            state,
            spare: State::default(),
            integrator: integrator.build(),
            time: 0.0,
            step: 0,
            dt: 0.0,
            courant: None,
            speeds: Vec::new(),
            retyped: 0,
        };
        sim.set_courant(courant)?;
        Ok(sim)
    }
}
