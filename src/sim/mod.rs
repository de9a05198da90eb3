//! The simulation: a [`Model`] (everything that does not change in time, plus
//! scratch space) that evaluates the rates of a [`State`], and a driver that
//! advances the state with an [`Integrator`].
//!
//! One rates function serves pure SPH, pure MPM and coupled runs: the model
//! computes volumes and wave speeds, its coupling strategy
//! ([`crate::coupling`]) the rates of every particle, then come the effects,
//! the boundary conditions and the constitutive update. The time step is
//! Δt = C·ℓ/max(c + |v|) with ℓ the smaller of the particle spacing and the
//! cell width (the shortest length either discretisation resolves) and c each
//! particle's dilatational wave speed.

mod builder;
mod clock;
mod model;

pub use builder::SimulationBuilder;
pub use clock::StageClock;
pub use model::Model;

use crate::coupling::{Coupling, CouplingPass};
use crate::effect::Effect;
use crate::error::Error;
use crate::integrate::{Integrator, System};
use crate::kernel::Kernel;
use crate::material::MaterialBatch;
use crate::math::{Matrix, Vector};
use crate::particles::Scheme;
use crate::shape::ShapeFn;
use crate::state::{Rates, State};
use clock::INTEGRATOR_STAGE;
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
    /// Angular momentum about the origin as a skew matrix,
    /// Σ m (x vᵀ − v xᵀ) (kg m²/s), in every dimension: entry (i, j) is the
    /// component about eᵢ × eⱼ (in 2-D, (0, 1) is J_z = Σ m (x v_y − y v_x)).
    /// Under the affine transfer it includes each point's affine part
    /// m (Bᵀ − B), which the grid carries too.
    #[serde(skip)]
    pub angular_momentum: Matrix<D>,
}

impl<const D: usize> Diagnostics<D> {
    /// Kinetic plus internal energy.
    pub fn energy(&self) -> f64 {
        self.kinetic + self.internal
    }
}

/// The scheme a particle takes at a position: the regions of a scene that
/// re-types particles as they move (see [`SimulationBuilder::retype`]).
pub type SchemeMap<const D: usize> = Box<dyn Fn(&Vector<D>) -> Scheme + Send + Sync>;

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
    /// Set every particle's velocity to `velocity` at its position, and
    /// under the affine transfer its affine moment to that field's (see
    /// [`crate::mpm::affine::moment_of`]): what
    /// [`SimulationBuilder::initial_velocity`] does at build, for a state
    /// edited later (prescribed particle velocities are not applied).
    pub fn set_velocity_field(&mut self, velocity: impl Fn(&Vector<D>) -> Vector<D>) {
        self.integrator.invalidate();
        let inertia = self.model.shape.inertia().unwrap_or(0.0) * self.model.grid.dx * self.model.grid.dx;
        let step = 1e-3 * self.model.grid.dx;
        let State { x, v, affine, .. } = &mut self.state;
        let scheme = &self.model.particles.scheme;
        for (p, x) in x.iter().enumerate() {
            v[p] = velocity(x);
            // SPH particles take no velocity from the grid: no moment.
            if let Some(b) = affine.get_mut(p)
                && scheme[p] == Scheme::Mpm
            {
                *b = crate::mpm::affine::moment_of(&velocity, x, step, inertia);
            }
        }
    }
    /// Replace the coupling strategy (before or between steps); scratch data that
    /// depends on it (blend weights, band correction) is rebuilt at the next step,
    /// from the state at its start, and a later checkpoint carries that state
    /// so that a run resumed with the new coupling rebuilds the same.
    pub fn set_coupling(&mut self, coupling: impl Coupling<D>) {
        self.set_coupling_pass(crate::coupling::boxed(coupling));
    }
    /// [`Simulation::set_coupling`] for a coupling already made a pass (from
    /// [`crate::coupling::by_name`], say).
    pub fn set_coupling_pass(&mut self, coupling: Box<dyn CouplingPass<D, K, S>>) {
        self.model.coupling = coupling;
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
        if !(self.dt > 0.0) || !self.dt.is_finite() || self.time + self.dt == self.time {
            return Err(Error::TimeStepCollapsed {
                step: self.step + 1,
                dt: self.dt,
                why: format!("length {len} m, speed max(c + |v|) = {speed:.6e} m/s"),
            });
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
        self.advance_clocked(true)
    }

    /// One step that ends at time `t`, less than a step after the current
    /// time, as the last step of a run that must land on an end time; the
    /// steps after it keep the step size (and the integrator starts them
    /// afresh).
    pub fn advance_to(&mut self, t: f64) -> Result<(), Error> {
        let dt = t - self.time;
        if !(dt > 0.0 && dt <= self.dt) {
            return Err(Error::invalid(
                "advance_to",
                format!("{t} s must lie within one step ({} s) after the time now, {} s", self.dt, self.time),
            ));
        }
        let keep = self.dt;
        self.integrator.invalidate();
        self.dt = dt;
        let res = self.advance_clocked(false);
        self.dt = keep;
        self.integrator.invalidate();
        if res.is_ok() {
            self.time = t;
        }
        res
    }

    /// [`Simulation::advance`] in the stage clock's step; `follow`: let the
    /// step size follow the stability limit first.
    fn advance_clocked(&mut self, follow: bool) -> Result<(), Error> {
        let clock = &mut self.model.ws.clock;
        clock.in_step = true;
        clock.start();
        let res = self.advance_timed(follow);
        let clock = &mut self.model.ws.clock;
        clock.lap(INTEGRATOR_STAGE);
        clock.in_step = false;
        res
    }

    /// [`Simulation::advance`], inside the stage clock's step.
    fn advance_timed(&mut self, follow: bool) -> Result<(), Error> {
        if follow {
            self.follow_stability_limit()?;
        }
        // The step writes into the second buffer and the state before it
        // stays where it is, to fall back on if the step fails; the buffers
        // are swapped once it succeeded (no copy of the state per step).
        let (old, new) = (&self.state, &mut self.spare);
        let res = self.integrator.step_into(&mut self.model, old, new, self.time, self.dt);
        let particles = &self.model.particles;
        let res = res.and_then(|_| match new.first_non_finite() {
            Some(first) => {
                // Named by id, the lowest that failed wherever it is stored.
                let (p, field) = match particles.by_id() {
                    None => first,
                    Some(_) => {
                        particles.in_id_order().find_map(|p| new.non_finite_field(p).map(|f| (p, f))).unwrap_or(first)
                    }
                };
                let particle = particles.ids()[p] as usize;
                Err(Error::NonFinite { step: self.step + 1, time: self.time + self.dt, particle, field })
            }
            None => Ok(()),
        });
        if let Err(e) = res {
            self.integrator.invalidate();
            return Err(e.at_step(self.step + 1));
        }
        std::mem::swap(&mut self.state, &mut self.spare);
        if self.model.coupling.take_rebuilt() && self.step > 0 {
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
        // Particles in id order, so a checkpoint does not depend on how
        // storage is arranged (and resumes into any arrangement).
        let order: Option<Vec<usize>> = self.model.particles.by_id().map(|o| o.iter().map(|&p| p as usize).collect());
        fn in_order<'a, const D: usize>(s: &'a State<D>, order: Option<&[usize]>) -> std::borrow::Cow<'a, State<D>> {
            match order {
                Some(o) => {
                    let mut s = s.clone();
                    s.permute(o);
                    std::borrow::Cow::Owned(s)
                }
                None => std::borrow::Cow::Borrowed(s),
            }
        }
        let state = in_order(&self.state, order.as_deref());
        // Saved as laid out by the integrator and the materials: particle by particle.
        let blocks = |v: Vec<f64>, order: &[usize]| crate::particles::permute_blocks(&v, order).unwrap_or(v);
        let histories = self.model.bodies.iter().map(|b| {
            let h = b.material.save_history();
            match &order {
                Some(o) => blocks(h, &o[b.range.clone()].iter().map(|&p| p - b.range.start).collect::<Vec<_>>()),
                None => h,
            }
        });
        let cache = self.integrator.save();
        crate::checkpoint::Checkpoint {
            dimension: D,
            particles: self.state.len(),
            integrator: self.integrator.name().to_string(),
            step: self.step,
            time: self.time,
            dt: self.dt,
            fields: crate::checkpoint::Checkpoint::fields_of(&state),
            integrator_cache: match &order {
                Some(o) => blocks(cache, o),
                None => cache,
            },
            histories: histories.collect(),
            coupling_reference: self
                .model
                .coupling_reference
                .as_ref()
                .map(|s| crate::checkpoint::Checkpoint::fields_of(&in_order(s, order.as_deref()))),
            affine: crate::checkpoint::flatten(&state.affine),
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
        // A checkpoint holds its particles in id order.
        if let Some(order) = self.model.particles.by_id() {
            let order: Vec<usize> = order.iter().map(|&p| p as usize).collect();
            self.permute(&order)?;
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
        if state.affine.len() != self.state.affine.len() {
            return Err(Error::invalid(
                "restore",
                format!(
                    "the checkpoint has affine moments for {} particles, this simulation's transfer ({}) for {}",
                    state.affine.len(),
                    self.model.transfer.name(),
                    self.state.affine.len()
                ),
            ));
        }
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
                self.model.coupling.take_rebuilt();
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
    /// Reorder particle storage: the particle at place `order[k]` moves to
    /// place k, with everything kept per particle (state, reference
    /// configuration, boundary-condition lists, material history,
    /// integrator cache, coupling shares and band correction). Every sum
    /// follows global ids ([`crate::particles::Particles::ids`]), so the run
    /// continues with the same bits it would have had. Each body keeps its
    /// range: `order` must map every body's places onto themselves.
    pub fn permute(&mut self, order: &[usize]) -> Result<(), Error> {
        let n = self.state.len();
        if order.len() != n {
            return Err(Error::invalid("permute", format!("{} places for {n} particles", order.len())));
        }
        let mut seen = vec![false; n];
        for (k, &p) in order.iter().enumerate() {
            if p >= n || std::mem::replace(&mut seen[p], true) {
                return Err(Error::invalid("permute", format!("place {p} (at {k}) is out of range or repeated")));
            }
        }
        for b in &self.model.bodies {
            if let Some(k) = b.range.clone().find(|&k| !b.range.contains(&order[k])) {
                return Err(Error::invalid(
                    "permute",
                    format!("place {k} of body {:?} would take particle {} from outside it", b.range, order[k]),
                ));
            }
        }
        self.integrator.permute(order)?;
        self.model.permute(order);
        self.state.permute(order);
        Ok(())
    }
    /// [`Simulation::permute`] with each body's particles in a random order
    /// drawn from `seed`: a check that nothing depends on storage order.
    pub fn shuffle(&mut self, seed: u64) -> Result<(), Error> {
        let mut state = seed;
        // SplitMix64: a full-period stream from any seed.
        let mut next = move || {
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        };
        let mut order: Vec<usize> = (0..self.state.len()).collect();
        for b in &self.model.bodies {
            let places = &mut order[b.range.clone()];
            for i in (1..places.len()).rev() {
                places.swap(i, (next() % (i as u64 + 1)) as usize);
            }
        }
        self.permute(&order)
    }
    /// Evaluate the rates at the current state without stepping (for tests and probes).
    pub fn rates(&mut self) -> Result<Rates<D>, Error> {
        let mut r = Rates::zeros(self.state.len());
        self.model.rates(&self.state, self.time, &mut r)?;
        Ok(r)
    }
}
