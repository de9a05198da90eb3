//! The model: everything about a simulation except its time-varying state,
//! and the rates of a state.

use super::{BodySlot, SchemeMap, StageClock};
use crate::bc::ParticleBcs;
use crate::coupling::adjoint::{CorrectionReport, Hourglass};
use crate::coupling::{Context, CouplingPass, Output};
use crate::effect::Effects;
use crate::error::Error;
use crate::grid::Grid;
use crate::integrate::System;
use crate::kernel::Kernel;
use crate::material::strain_rate;
use crate::math::{Matrix, Vector, ddot};
use crate::mpm::{BulkViscosity, NodalRule, VelocityTransfer};
use crate::mpm::{GridState, NodeVelocity};
use crate::particles::{Particles, Scheme};
use crate::shape::ShapeFn;
use crate::sph::neighbors::NeighborList;
use crate::sph::{ArtificialStress, ArtificialViscosity};
use crate::state::{Rates, State};
use rayon::prelude::*;

/// What the model computes per evaluation for every coupling to read.
#[derive(Default)]
pub(crate) struct Workspace<const D: usize> {
    pub(crate) clock: StageClock,
    volume: Vec<f64>,
    wave: Vec<f64>,
    vel_grad: Vec<Matrix<D>>,
    sph: Vec<bool>,
    mpm: Vec<bool>,
    /// 1/W(Δpₐ, h) of every particle (artificial stress only).
    inv_w_dp: Vec<f64>,
    // Kick-first steps that do not fuse their kick.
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
    /// Coupling strategy, with its workspace.
    pub(crate) coupling: Box<dyn CouplingPass<D, K, S>>,
    /// Artificial viscosity; `None` removes it from the SPH loop entirely.
    pub viscosity: Option<ArtificialViscosity>,
    /// Bulk viscosity of material points; `None` runs no pass for it.
    pub bulk_viscosity: Option<BulkViscosity>,
    /// Hourglass control of SPH pairs (adjoint couplings only); `None` for none.
    pub hourglass: Option<Hourglass>,
    /// Artificial stress against the SPH tensile instability; `None` for none.
    pub artificial_stress: Option<ArtificialStress>,
    /// Positive part of a symmetric tensor for this dimension (from [`crate::math::Dim`]).
    pub(crate) positive_part: fn(&Matrix<D>) -> Matrix<D>,
    /// Initial positions X, the reference of displacement-based terms.
    pub reference: Vec<Vector<D>>,
    /// Effects, built in (gravity, damping) and the program's own, in order (see [`crate::effect`]).
    pub effects: Effects<D>,
    /// Prescribed nodal velocities.
    pub node_bcs: Vec<NodeVelocity>,
    /// Particle boundary conditions.
    pub bcs: ParticleBcs<D>,
    /// Smallest particle spacing (m).
    pub spacing: f64,
    /// Nodes lighter than this get no acceleration (kg); zero by default (see [`crate::mpm::MassWeighted`]).
    pub mass_cutoff: f64,
    /// How the grid forms nodal velocities, in the one-way MPM pass and in
    /// the adjoint couplings' grid operator, kinematics and band correction
    /// (mass-weighted by default); set by the builder, which checks it
    /// against the shape function.
    pub(crate) nodal_velocity: NodalRule,
    /// How material points take their velocity from the grid (FLIP by
    /// default); set by the builder, which checks it against the shape
    /// function and the integrator.
    pub(crate) transfer: VelocityTransfer,
    /// Re-typing: after every step each particle takes the scheme this map
    /// gives at its position (`None`: schemes stay as built).
    pub(crate) retype: Option<SchemeMap<D>>,
    /// The state an adjoint coupling's shares and band correction were last
    /// rebuilt from by re-typing or after a change of coupling (`None`: built
    /// from the state of the first evaluation, the initial one).
    pub(crate) coupling_reference: Option<State<D>>,
    pub(crate) ws: Workspace<D>,
}

/// The coupling's read-only view of a model: a macro, so that the borrows of
/// the model's fields stay apart from the coupling's and the outputs'.
macro_rules! context {
    ($m:expr) => {
        Context {
            particles: &$m.particles,
            grid: &$m.grid,
            kernel: &$m.kernel,
            shape: &$m.shape,
            reference: &$m.reference,
            spacing: $m.spacing,
            gravity: $m.effects.body_acceleration(),
            viscosity: $m.viscosity,
            bulk_viscosity: $m.bulk_viscosity,
            artificial_stress: $m.artificial_stress,
            inv_w_dp: &$m.ws.inv_w_dp,
            positive_part: $m.positive_part,
            hourglass: $m.hourglass,
            bcs: &$m.bcs,
            node_bcs: &$m.node_bcs,
            mass_cutoff: $m.mass_cutoff,
            nodal_velocity: $m.nodal_velocity,
            transfer: $m.transfer,
            volume: &$m.ws.volume,
            wave: &$m.ws.wave,
            sph: &$m.ws.sph,
            mpm: &$m.ws.mpm,
        }
    };
}

impl<const D: usize, K: Kernel<D>, S: ShapeFn<D>> Model<D, K, S> {
    /// The rates at `state`; with `kick = Some(Δt)` (only when the coupling
    /// fuses a kick) every field but the velocity is evaluated with the
    /// kicked velocities v + Δt·a.
    fn evaluate(&mut self, state: &State<D>, t: f64, out: &mut Rates<D>, kick: Option<f64>) -> Result<(), Error> {
        self.ws.clock.start_evaluation();
        self.resize(state.len());
        out.affine.resize(state.affine.len(), Matrix::zeros());
        self.volumes(state);
        if self.coupling.prepare(&context!(self), &state.x) || self.bulk_viscosity.is_some() {
            // Only SPH's pair terms and the bulk viscosity read the wave
            // speeds: MPM alone skips them.
            self.wave_speeds(&state.density);
        }
        self.ws.clock.lap("wave speeds and volumes");
        let o = Output { rates: &mut *out, vel_grad: &mut self.ws.vel_grad, clock: &mut self.ws.clock };
        self.coupling.rates(&context!(self), state, t, o, kick)?;
        self.ws.clock.lap("external forces");
        self.forces_and_conditions(state, t, out, kick);
        self.ws.clock.lap("effects and boundary conditions");
        if let Some(dt) = kick {
            let o = Output { rates: &mut *out, vel_grad: &mut self.ws.vel_grad, clock: &mut self.ws.clock };
            self.coupling.after_kick(&context!(self), state, dt, o);
        }
        self.constitutive(state, t, out);
        self.stress_work(state, kick, out);
        self.ws.clock.lap("constitutive update");
        Ok(())
    }

    /// Volumes m/ρ of `state`.
    fn volumes(&mut self, state: &State<D>) {
        let mass = &self.particles.mass;
        self.ws.volume.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, v)| {
            *v = mass[p] / state.density[p];
        });
    }

    /// The effects and the prescribed particle velocities.
    fn forces_and_conditions(&self, state: &State<D>, t: f64, out: &mut Rates<D>, kick: Option<f64>) {
        self.effects.accelerate(t, state, &self.particles, &mut out.v);
        for pv in &self.bcs.velocity {
            let a = pv.velocity * pv.ramp.rate(t);
            for &p in &pv.particles {
                for &d in &pv.axes {
                    out.v[p][d] = a[d];
                    out.x[p][d] = state.v[p][d] + a[d] * kick.unwrap_or(0.0);
                }
            }
        }
    }

    /// Strain and stress rates from the velocity gradients, and the
    /// prescribed stress rates of loaded layers.
    fn constitutive(&self, state: &State<D>, t: f64, out: &mut Rates<D>) {
        let vel_grad = &self.ws.vel_grad;
        out.strain
            .par_iter_mut()
            .zip(vel_grad.par_iter())
            .with_min_len(crate::PAR_MIN_LEN)
            .for_each(|(e, l)| *e = strain_rate(l));
        for b in &self.bodies {
            let r = b.range.clone();
            b.material.stress_rates(&state.stress[r.clone()], &vel_grad[r.clone()], &mut out.stress[r]);
        }
        for ls in &self.bcs.layer_stress {
            let rate = ls.stress * ls.ramp.rate(t);
            for &p in &ls.particles {
                out.stress[p] = rate;
            }
        }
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

    /// SPH support radius h (= cell width).
    pub fn h(&self) -> f64 {
        self.grid.dx
    }

    /// The rule that forms nodal velocities.
    pub fn nodal_rule(&self) -> NodalRule {
        self.nodal_velocity
    }

    /// How material points take their velocity from the grid.
    pub fn transfer(&self) -> VelocityTransfer {
        self.transfer
    }

    /// Whether a particle-velocity condition holds a material point.
    pub(crate) fn holds_points(&self) -> bool {
        let scheme = &self.particles.scheme;
        self.bcs.velocity.iter().any(|pv| pv.particles.iter().any(|&p| scheme[p] == Scheme::Mpm))
    }

    /// Name of the coupling.
    pub fn coupling_name(&self) -> &'static str {
        self.coupling.name()
    }

    /// Dilatational wave speed of every particle at the given densities, into
    /// the workspace.
    fn wave_speeds(&mut self, density: &[f64]) {
        for b in &self.bodies {
            b.material.wave_speeds(&density[b.range.clone()], &mut self.ws.wave[b.range.clone()]);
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
    pub(crate) fn stable_dt_with(&self, state: &State<D>, c: &mut Vec<f64>) -> (f64, f64, f64) {
        c.resize(state.len(), 0.0);
        for b in &self.bodies {
            b.material.wave_speeds(&state.density[b.range.clone()], &mut c[b.range.clone()]);
        }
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

    /// Energy, momentum and angular momentum of a state; under the affine
    /// transfer with the affine part of each point's motion (see
    /// [`crate::mpm::affine`]).
    pub fn diagnostics(&self, state: &State<D>) -> super::Diagnostics<D> {
        use crate::exact_sum::ExactSum;
        // Exact sums: the same bits in any order, on any thread count, and
        // when partial sums of several processes are merged. One vector of
        // them (kinetic, internal, momentum, angular momentum), so that the
        // fold moves a pointer, not the accumulators, per particle.
        let (kinetic, internal, momentum, angular) = (0, 1, 2, 2 + D);
        let zero = || vec![ExactSum::new(); 2 + D + D * D];
        let merge = |mut a: Vec<ExactSum>, b: Vec<ExactSum>| {
            a.iter_mut().zip(&b).for_each(|(a, b)| a.merge(b));
            a
        };
        let affine = match (self.shape.inertia(), state.affine.is_empty()) {
            // ½ m tr(C D Cᵀ) with C = B D⁻¹ and D = k dx² I.
            (Some(k), false) => Some(1.0 / (k * self.grid.dx * self.grid.dx)),
            _ => None,
        };
        let mass = &self.particles.mass;
        let sums = (0..state.len())
            .into_par_iter()
            .with_min_len(crate::PAR_MIN_LEN)
            .fold(zero, |mut s, p| {
                let m = mass[p];
                let (x, v) = (&state.x[p], &state.v[p]);
                s[kinetic].add(0.5 * m * v.norm_squared());
                s[internal].add(state.work[p]);
                for d in 0..D {
                    s[momentum + d].add(v[d] * m);
                }
                let mut l = (x * v.transpose() - v * x.transpose()) * m;
                if let Some(inv) = affine {
                    let b = &state.affine[p];
                    s[kinetic].add(0.5 * m * b.norm_squared() * inv);
                    l += (b.transpose() - b) * m;
                }
                for (a, c) in s[angular..].iter_mut().zip(l.iter()) {
                    a.add(*c);
                }
                s
            })
            .reduce(zero, merge);
        super::Diagnostics {
            kinetic: sums[kinetic].value(),
            internal: sums[internal].value(),
            momentum: Vector::from_fn(|d, _| sums[momentum + d].value()),
            angular_momentum: Matrix::from_iterator(sums[angular..].iter().map(ExactSum::value)),
        }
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
        nl.build(&self.reference, &all, &all, self.grid.dx, self.particles.permuted_ids());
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

    /// Figures of the band correction, once it has been computed.
    pub fn band_report(&self) -> Option<CorrectionReport> {
        self.coupling.band_report()
    }

    /// Rebuild what the coupling fixes from one configuration (an adjoint
    /// coupling's shares and band correction) from `state`, after re-typing
    /// changed a scheme, and keep `state` as their reference for
    /// checkpoints. A one-way coupling recomputes its shares at the next
    /// evaluation.
    pub(crate) fn rebuild_coupling(&mut self, state: &State<D>) -> Result<(), Error> {
        self.resize(state.len());
        self.volumes(state);
        if self.coupling.rebuild(&context!(self), state)? {
            self.coupling_reference = Some(state.clone());
        }
        Ok(())
    }

    /// Reorder storage: the particle at place `order[k]` moves to place k,
    /// with everything the model keeps per particle (checked by
    /// [`super::Simulation::permute`]).
    pub(crate) fn permute(&mut self, order: &[usize]) {
        use crate::particles::permute;
        let n = order.len();
        self.particles.permute(order);
        permute(&mut self.reference, order);
        let mut place = vec![0usize; n];
        for (k, &p) in order.iter().enumerate() {
            place[p] = k;
        }
        self.bcs.rename(&place, self.particles.ids());
        for b in &mut self.bodies {
            let start = b.range.start;
            let local: Vec<usize> = order[b.range.clone()].iter().map(|&p| p - start).collect();
            b.material.permute(&local);
        }
        if let Some(s) = &mut self.coupling_reference {
            s.permute(order);
        }
        permute(&mut self.ws.inv_w_dp, order);
        if self.ws.sph.len() == n {
            self.scheme_flags();
        }
        self.coupling.permute(order);
    }

    /// Give every particle the scheme of the re-typing map at `x`; returns
    /// how many changed. The per-scheme flags and the shares are rebuilt
    /// only when one did.
    pub(crate) fn retype_particles(&mut self, x: &[Vector<D>]) -> usize {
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
            self.coupling.schemes_changed();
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

    /// Size the model's per-particle buffers (the coupling sizes its own).
    fn resize(&mut self, n: usize) {
        if self.artificial_stress.is_some() {
            self.ensure_w_dp();
        }
        let ws = &mut self.ws;
        if ws.sph.len() == n {
            return;
        }
        ws.wave = vec![0.0; n];
        ws.volume = vec![0.0; n];
        ws.vel_grad = vec![Matrix::zeros(); n];
        ws.sph = vec![false; n];
        ws.mpm = vec![false; n];
        self.scheme_flags();
    }

    /// How many times the SPH neighbour search has run its cell search (the
    /// other evaluations reused the Verlet rows).
    pub fn neighbour_searches(&self) -> u64 {
        self.coupling.neighbour_searches()
    }

    /// Wall time of each stage of the rate evaluations so far.
    pub fn stage_times(&self) -> &StageClock {
        &self.ws.clock
    }

    /// The grid state of the last rate evaluation (nodal mass, velocity, ...),
    /// if the coupling keeps one.
    pub fn grid_state(&self) -> Option<&GridState<D>> {
        self.coupling.grid_state()
    }
}

impl<const D: usize, K: Kernel<D>, S: ShapeFn<D>> System<D> for Model<D, K, S> {
    fn rates(&mut self, state: &State<D>, t: f64, out: &mut Rates<D>) -> Result<(), Error> {
        self.evaluate(state, t, out, None)
    }

    fn kicked_rates(&mut self, state: &State<D>, t: f64, dt: f64, out: &mut Rates<D>) -> Result<Option<usize>, Error> {
        self.resize(state.len());
        self.coupling.prepare(&context!(self), &state.x);
        // A point held by a particle-velocity condition must not move or
        // strain with the kicked grid velocity of its held component: only
        // the kicked state, constrained, tells the grid what it is.
        if self.coupling.fuses_kick(&context!(self)) && !self.holds_points() {
            self.evaluate(state, t, out, Some(dt))?;
            return Ok(Some(1));
        }
        // An adjoint pass couples every velocity to every other through the
        // band, and a least-squares nodal velocity is not linear in the
        // nodal momentum alone, so neither fuses its kick: accelerations at
        // yⁿ, then the rest at (xⁿ, vⁿ⁺¹). The affine transfer needs it fused.
        if self.transfer == VelocityTransfer::Apic {
            return Err(crate::coupling::one_way::apic_needs_a_fused_kick());
        }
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
                for &d in &pv.axes {
                    state.v[p][d] = v[d];
                    // A prescribed component is uniform over the point: no
                    // affine part of it reaches the grid.
                    if let Some(b) = state.affine.get_mut(p) {
                        b.row_mut(d).fill(0.0);
                    }
                }
            }
        }
    }
}
