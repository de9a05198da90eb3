//! Assembling a simulation: bodies, boundary conditions, effects, coupling
//! and integrator.

use super::{BodySlot, Model, SchemeMap, Simulation};
use crate::bc::ParticleBcs;
use crate::coupling::adjoint::Hourglass;
use crate::coupling::{self, Consistent, Coupling, CouplingPass};
use crate::effect::{AbsorbingLayer, Damping, Effect, Effects, Gravity};
use crate::error::Error;
use crate::grid::Grid;
use crate::integrate::IntegratorKind;
use crate::kernel::Kernel;
use crate::material::{Body, Constitutive};
use crate::math::{Dim, Matrix, Vector};
use crate::mpm::NodeVelocity;
use crate::mpm::{BulkViscosity, NodalRule, VelocityTransfer};
use crate::particles::{Particles, Scheme};
use crate::shape::{ShapeFn, Stencil};
use crate::sph::{ArtificialStress, ArtificialViscosity};
use crate::state::State;
use nalgebra::Const;
use std::ops::Range;

/// Hourglass control as the builder was told.
#[derive(Clone, Copy, Debug)]
enum HourglassChoice {
    /// [`Hourglass::DEFAULT`] where it applies: SPH under an adjoint coupling.
    Default,
    /// None.
    Off,
    /// These coefficients.
    On(Hourglass),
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
    coupling: Box<dyn CouplingPass<D, K, S>>,
    viscosity: Option<ArtificialViscosity>,
    bulk_viscosity: Option<BulkViscosity>,
    damping: Option<f64>,
    hourglass: HourglassChoice,
    artificial_stress: Option<ArtificialStress>,
    gravity: Option<Vector<D>>,
    effects: Vec<Box<dyn Effect<D>>>,
    node_bcs: Vec<NodeVelocity>,
    bcs: ParticleBcs<D>,
    spacing: f64,
    nodal_velocity: NodalRule,
    transfer: VelocityTransfer,
    retype: Option<SchemeMap<D>>,
    /// Initial velocities, sized to the particles when one is given.
    v: Vec<Vector<D>>,
    /// Their affine moments over the shape function's inertia, ∇v (sized
    /// with `v`), for the affine transfer.
    v_grad: Vec<Matrix<D>>,
    /// Initial stresses, sized to the particles when one is given.
    stress: Vec<Matrix<D>>,
    dt: Option<f64>,
    node_mass_cutoff: f64,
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
            coupling: coupling::boxed(Consistent),
            viscosity: None,
            bulk_viscosity: None,
            damping: None,
            hourglass: HourglassChoice::Default,
            artificial_stress: None,
            gravity: None,
            effects: Vec::new(),
            node_bcs: Vec::new(),
            bcs: ParticleBcs::default(),
            spacing: f64::INFINITY,
            nodal_velocity: NodalRule::MassWeighted,
            transfer: VelocityTransfer::Flip,
            retype: None,
            v: Vec::new(),
            v_grad: Vec::new(),
            stress: Vec::new(),
            dt: None,
            node_mass_cutoff: 0.0,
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
            let body = self.bodies.len();
            self.particles.push(density * vol * f, density, Vector::repeat(0.5 * spacing), scheme_at(x), body);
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
    pub fn coupling(mut self, c: impl Coupling<D>) -> Self {
        self.coupling = coupling::boxed(c);
        self
    }
    /// Use another coupling strategy, already made a pass (from
    /// [`coupling::by_name`], say).
    pub fn coupling_pass(mut self, c: Box<dyn CouplingPass<D, K, S>>) -> Self {
        self.coupling = c;
        self
    }
    /// Turn artificial viscosity on (it is off unless asked for).
    pub fn viscosity(mut self, av: ArtificialViscosity) -> Self {
        self.viscosity = Some(av);
        self
    }
    /// Bulk viscosity of material points against the ringing of shock
    /// fronts (off unless asked for; see [`crate::mpm::bulk_viscosity`]).
    pub fn bulk_viscosity(mut self, bv: BulkViscosity) -> Self {
        self.bulk_viscosity = Some(bv);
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
    /// Hourglass control of SPH pairs with these coefficients (needs an
    /// adjoint coupling). Without this call, or [`Self::no_hourglass`], an
    /// adjoint coupling applies [`Hourglass::DEFAULT`] to SPH particles.
    pub fn hourglass(mut self, hg: Hourglass) -> Self {
        self.hourglass = HourglassChoice::On(hg);
        self
    }

    /// No hourglass control, not even the default: SPH pairs at a support of
    /// two spacings then have zero-energy modes, which tension makes grow.
    pub fn no_hourglass(mut self) -> Self {
        self.hourglass = HourglassChoice::Off;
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
    /// How nodal velocities are formed (see [`crate::mpm::least_squares`]); the
    /// least-squares fit needs linear hats.
    pub fn nodal_velocity(mut self, nv: NodalRule) -> Self {
        self.nodal_velocity = nv;
        self
    }
    /// How material points take their velocity from the grid (see
    /// [`crate::mpm::affine`]); the affine transfer needs a B-spline shape
    /// function, mass-weighted nodal velocities and the symplectic Euler
    /// step.
    pub fn transfer(mut self, transfer: VelocityTransfer) -> Self {
        self.transfer = transfer;
        self
    }
    /// Add `velocity(x)` to the initial velocity of each of `particles`, x
    /// being its initial position (calls add up). Prescribed particle
    /// velocities then overwrite theirs, and the time step of a Courant
    /// number is set for the moving state.
    pub fn initial_velocity(mut self, particles: &[usize], velocity: impl Fn(&Vector<D>) -> Vector<D>) -> Self {
        self.v.resize(self.x.len(), Vector::zeros());
        self.v_grad.resize(self.x.len(), Matrix::zeros());
        let step = 1e-3 * self.grid.dx;
        for &p in particles {
            self.v[p] += velocity(&self.x[p]);
            self.v_grad[p] += crate::mpm::affine::moment_of(&velocity, &self.x[p], step, 1.0);
        }
        self
    }
    /// Add `stress[k]` to the initial stress of particle `particles[k]`.
    pub fn initial_stress(mut self, particles: &[usize], stress: &[Matrix<D>]) -> Self {
        self.stress.resize(self.x.len(), Matrix::zeros());
        for (&p, s) in particles.iter().zip(stress) {
            self.stress[p] += s;
        }
        self
    }
    /// Position of a particle added so far.
    pub fn position(&self, p: usize) -> Vector<D> {
        self.x[p]
    }
    /// A fixed time step (s) instead of the Courant number's, refused at
    /// build above the stability limit.
    pub fn fixed_dt(mut self, dt: f64) -> Self {
        self.dt = Some(dt);
        self
    }
    /// Nodes lighter than `fraction` × the lightest particle's mass get no
    /// acceleration (zero by default: see [`crate::mpm::MassWeighted`]).
    pub fn node_mass_cutoff(mut self, fraction: f64) -> Self {
        self.node_mass_cutoff = fraction;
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

    /// An absorbing layer ([`AbsorbingLayer`]) of `width` metres inside the
    /// bodies' face on the `high` (or low) side along `axis`, its strength
    /// `strength` (1/s) or, if None, the one that damps the fastest wave of
    /// any particle to 1 % through the layer and back.
    pub fn absorbing_layer(&mut self, axis: usize, high: bool, width: f64, strength: Option<f64>) -> Result<(), Error> {
        if axis >= D {
            return Err(Error::invalid("absorbing_layer.axis", format!("must be below {D}, got {axis}")));
        }
        if !(width > 0.0 && width.is_finite()) {
            return Err(Error::invalid("absorbing_layer.width", format!("must be positive, got {width}")));
        }
        if let Some(a) = strength
            && !(a > 0.0 && a.is_finite())
        {
            return Err(Error::invalid("absorbing_layer.strength", format!("must be positive, got {a}")));
        }
        if self.x.is_empty() {
            return Err(Error::invalid("absorbing_layer", "no particles to put it in"));
        }
        let sign = if high { 1.0 } else { -1.0 };
        let face = sign
            * (0..self.x.len())
                .map(|p| sign * self.x[p][axis] + self.particles.half_size[p][axis])
                .fold(f64::NEG_INFINITY, f64::max);
        let strength = match strength {
            Some(a) => a,
            None => {
                let c = (0..self.x.len())
                    .map(|p| {
                        let body = &self.bodies[self.particles.body[p]];
                        body.material.wave_speed_pair(self.particles.rest_density[p]).0
                    })
                    .fold(0.0, f64::max);
                AbsorbingLayer::strength_for(c, width, 0.01)
            }
        };
        self.effects.push(Box::new(AbsorbingLayer { axis, high, face, width, strength }));
        Ok(())
    }

    /// A viscous boundary ([`crate::bc::ViscousBoundary`]) on the face of
    /// `particles` with outward `normal`, its dashpots matched to each
    /// particle's material at its density: Zₙ = ρ c_p, Zₛ = ρ c_s. Refused if
    /// a material gives no shear wave speed ([`Constitutive::shear_wave_speed`])
    /// where one is needed (D > 1); [`Self::bcs`] takes one with impedances
    /// of the program's own.
    pub fn viscous_boundary(&mut self, particles: Vec<usize>, normal: Vector<D>) -> Result<(), Error> {
        let n = self.x.len();
        let mut impedance = Vec::with_capacity(particles.len());
        for &p in &particles {
            if p >= n {
                return Err(Error::invalid(
                    "viscous_boundary.particles",
                    format!("particle index {p} out of range (n = {n})"),
                ));
            }
            let rho = self.particles.rest_density[p];
            let body = &self.bodies[self.particles.body[p]];
            let (cp, cs) = body.material.wave_speed_pair(rho);
            let cs = match cs {
                Some(cs) => cs,
                None if D == 1 => 0.0,
                None => {
                    return Err(Error::invalid(
                        "viscous_boundary",
                        format!("the material `{}` gives no shear wave speed to match", body.material.name()),
                    ));
                }
            };
            impedance.push((rho * cp, rho * cs));
        }
        self.bcs.viscous.push(crate::bc::ViscousBoundary { particles, normal, impedance });
        Ok(())
    }

    /// Every setting checked before anything is built.
    fn check(&self) -> Result<(), Error> {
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
        for vb in &self.bcs.viscous {
            check(&vb.particles, "viscous_boundary.particles")?;
            let nonzero = vb.normal.iter().filter(|c| **c != 0.0).count();
            if nonzero != 1 || (vb.normal.norm() - 1.0).abs() > 1e-12 {
                return Err(Error::invalid("viscous_boundary.normal", "must be a unit vector along a coordinate axis"));
            }
            if vb.impedance.len() != vb.particles.len()
                || vb.impedance.iter().any(|&(zn, zs)| !(zn >= 0.0 && zs >= 0.0 && zn.is_finite() && zs.is_finite()))
            {
                return Err(Error::invalid(
                    "viscous_boundary.impedance",
                    "one pair of finite, non-negative impedances per particle",
                ));
            }
        }
        for v in &self.bcs.velocity {
            check(&v.particles, "particle_velocity.particles")?;
            if v.axes.iter().any(|&a| a >= D) {
                return Err(Error::invalid("particle_velocity.axes", format!("every axis must be below {D}")));
            }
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
            return Err(Error::invalid("effects.damping", format!("must be non-negative, got {c}")));
        }
        if let Some(bv) = &self.bulk_viscosity {
            bv.check("effects.bulk_viscosity")?;
        }
        if matches!(self.hourglass, HourglassChoice::On(_)) && !self.coupling.supports_hourglass() {
            return Err(Error::invalid(
                "effects.hourglass",
                format!(
                    "hourglass control needs an adjoint coupling (blended or consistent), not `{}`",
                    self.coupling.name()
                ),
            ));
        }
        if self.nodal_velocity == NodalRule::LeastSquares {
            let lp = self.particles.half_size.iter().map(|l| l.amax()).fold(0.0, f64::max);
            if self.shape.radius(self.grid.dx, lp) > self.grid.dx * (1.0 + 1e-12) {
                return Err(Error::invalid(
                    "numerics.nodal_velocity",
                    format!(
                        "least-squares nodal velocities need a shape function whose support is the cell (linear hats), not `{}`: a free surface's points sit on the edge of the next nodes' support, whose fits then cannot see the slope (see mpmsph::mpm::least_squares)",
                        self.shape.name()
                    ),
                ));
            }
        }
        if self.transfer == VelocityTransfer::Apic {
            if self.shape.inertia().is_none() {
                return Err(crate::coupling::one_way::apic_needs_constant_inertia(self.shape.name()));
            }
            if !self.coupling.affine_with_sph() && self.particles.scheme.contains(&Scheme::Sph) {
                return Err(crate::coupling::one_way::apic_needs_a_fused_kick());
            }
            let scheme = &self.particles.scheme;
            if self.bcs.velocity.iter().any(|pv| pv.particles.iter().any(|&p| scheme[p] == Scheme::Mpm)) {
                return Err(Error::invalid(
                    "numerics.transfer",
                    "`apic` cannot hold material points by `particle_velocity`: its step is fused, so a held component would move and strain with the grid's kicked velocity; hold them by `node_velocity`",
                ));
            }
            if self.nodal_velocity != NodalRule::MassWeighted {
                return Err(Error::invalid(
                    "numerics.transfer",
                    "`apic` forms nodal velocities as mass-weighted means of the affine momenta: it needs `nodal_velocity = \"mass_weighted\"`",
                ));
            }
        }
        if !(self.node_mass_cutoff >= 0.0 && self.node_mass_cutoff.is_finite()) {
            return Err(Error::invalid(
                "numerics.node_mass_cutoff",
                format!("must be non-negative, got {}", self.node_mass_cutoff),
            ));
        }
        Ok(())
    }

    /// Finish with an integrator and a Courant number. A setting that is
    /// refused is named by its path in a scene file (`numerics.courant`,
    /// `effects.damping`, ...), so a scene's errors need no translation.
    pub fn build(mut self, integrator: IntegratorKind, courant: f64) -> Result<Simulation<D, K, S>, Error>
    where
        Const<D>: Dim<D>,
    {
        self.check()?;
        if self.transfer == VelocityTransfer::Apic && integrator != IntegratorKind::SymplecticEuler {
            return Err(crate::coupling::one_way::apic_needs_a_fused_kick());
        }
        let n = self.x.len();
        // Sums over a condition's particles follow their ids.
        let places: Vec<usize> = (0..n).collect();
        self.bcs.rename(&places, self.particles.ids());
        // Damping first, then gravity, then the program's effects, as added.
        let mut effects = Effects::default();
        if let Some(c) = self.damping {
            effects.push(Box::new(Damping(c)));
        }
        if let Some(g) = self.gravity {
            effects.push(Box::new(Gravity(g)));
        }
        for e in self.effects {
            effects.push(e);
        }
        let lightest = self.particles.mass.iter().copied().fold(f64::INFINITY, f64::min);
        let mass_cutoff = if self.node_mass_cutoff > 0.0 { self.node_mass_cutoff * lightest } else { 0.0 };
        let moving = !self.v.is_empty();
        let mut state = State::zeros(n);
        state.x = self.x;
        if moving {
            self.v.resize(n, Vector::zeros());
            state.v = self.v;
        }
        state.density = self.particles.rest_density.clone();
        if !self.stress.is_empty() {
            self.stress.resize(n, Matrix::zeros());
            state.stress = self.stress;
        }
        if self.transfer == VelocityTransfer::Apic {
            // The initial velocity's own affine part, so that the first P2G
            // already carries its linear part to the grid (with none, the
            // nodes at a free surface see their points' centroid velocity).
            let inertia = self.shape.inertia().unwrap_or(0.0) * self.grid.dx * self.grid.dx;
            state.affine = vec![Matrix::zeros(); n];
            if moving {
                self.v_grad.resize(n, Matrix::zeros());
                // SPH particles take no velocity from the grid: no moment.
                let points = self.particles.scheme.iter().map(|&s| s == Scheme::Mpm);
                for ((b, g), point) in state.affine.iter_mut().zip(&self.v_grad).zip(points) {
                    if point {
                        *b = g * inertia;
                    }
                }
            }
        }
        let hourglass = match self.hourglass {
            HourglassChoice::On(h) => Some(h),
            HourglassChoice::Off => None,
            HourglassChoice::Default => {
                let sph = self.retype.is_some() || self.particles.scheme.contains(&Scheme::Sph);
                (sph && self.coupling.supports_hourglass()).then_some(Hourglass::DEFAULT)
            }
        };
        let model = Model {
            particles: self.particles,
            bodies: self.bodies,
            grid: self.grid,
            kernel: self.kernel,
            shape: self.shape,
            coupling: self.coupling,
            viscosity: self.viscosity,
            bulk_viscosity: self.bulk_viscosity,
            hourglass,
            artificial_stress: self.artificial_stress,
            positive_part: <Const<D> as Dim<D>>::positive_part,
            reference: state.x.clone(),
            effects,
            node_bcs: self.node_bcs,
            bcs: self.bcs,
            spacing: self.spacing,
            mass_cutoff,
            nodal_velocity: self.nodal_velocity,
            transfer: self.transfer,
            retype: self.retype,
            coupling_reference: None,
            ws: Default::default(),
        };
        // Material points must start with their whole support on the grid.
        // The nodes they touch are what a node condition can hold; those
        // only SPH particles are near (as if they were points) it cannot.
        let nodes = if model.node_bcs.is_empty() { 0 } else { model.grid.num_nodes() };
        let (mut by_points, mut by_sph) = (vec![false; nodes], vec![false; nodes]);
        for p in 0..n {
            let mpm = model.particles.scheme[p] == Scheme::Mpm;
            if mpm || nodes > 0 {
                let mut st = Stencil::default();
                if !model.shape.stencil(&model.grid, &state.x[p], &model.particles.half_size[p], &mut st) && mpm {
                    return Err(Error::ParticleOutsideGrid {
                        step: 0,
                        particle: p,
                        position: state.x[p].iter().copied().collect(),
                    });
                }
                if nodes > 0 {
                    let near = if mpm { &mut by_points } else { &mut by_sph };
                    st.for_each(|i, w, _| near[i] |= w > 0.0);
                }
            }
        }
        // SPH reads no node: a condition among SPH particles with no
        // material point on its nodes would silently hold nothing (one no
        // particle reaches yet is a wall the body may meet; under re-typing
        // points may reach it later).
        if model.retype.is_none() {
            for (i, bc) in model.node_bcs.iter().enumerate() {
                if !bc.nodes.iter().any(|&k| by_points[k]) && bc.nodes.iter().any(|&k| by_sph[k]) {
                    return Err(Error::invalid(
                        format!("node_velocity[{i}]"),
                        format!(
                            "holds no particle: its {} nodes lie among SPH particles, which read no node, and no material point reaches them (make the body there MPM, or move the condition onto material points' nodes)",
                            bc.nodes.len()
                        ),
                    ));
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
        if moving {
            crate::integrate::System::constrain(&sim.model, &mut sim.state, 0.0);
        }
        sim.set_courant(courant).map_err(|e| match e {
            Error::InvalidParameter { reason, .. } => Error::invalid("numerics.courant", reason),
            e => e,
        })?;
        if let Some(dt) = self.dt {
            sim.set_dt(dt).map_err(|e| match e {
                Error::InvalidParameter { reason, .. } => Error::invalid("numerics.dt", reason),
                e @ Error::TimeStepTooLarge { .. } => Error::invalid("numerics.dt", e.to_string()),
                e => e,
            })?;
        }
        Ok(sim)
    }
}
