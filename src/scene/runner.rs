//! From a [`Scene`] to a running simulation: the dimension, kernel and shape
//! function are chosen at run time and fixed in the types from there on, so
//! the time loop is the same monomorphised code a hand-written program gets.

use super::{Idealisation, KernelName, MaterialSpec, RampSpec, RunSpec, Scene, ShapeFnName, geometry};
use crate::bc::{LayerStress, ParticleVelocity, Ramp, Traction};
use crate::coupling::CouplingPass;
use crate::error::Error;
use crate::kernel::{CubicSpline, Kernel, WendlandC2};
use crate::material::{Constitutive, LinearElastic};
use crate::math::{Dim, Matrix, Vector};
use crate::mpm::NodeVelocity;
use crate::particles::{Region, Scheme};
use crate::shape::{Gimp, Linear, ShapeFn};
use crate::sim::{Simulation, SimulationBuilder};
use nalgebra::Const;
use std::path::Path;

/// Most particles a scene body may have (its bounding box over the spacing):
/// far more than fits in this machine's memory, so a mistyped spacing gets
/// an error instead of an allocation failure.
pub const MAX_PARTICLES: f64 = 2e8;
/// Most grid nodes a scene may have, for the same reason.
pub const MAX_GRID_NODES: f64 = 2e8;

/// A scene's simulation, whatever its dimension, kernel and shape function.
pub trait Runner {
    /// The scene it was built from.
    fn scene(&self) -> &Scene;
    /// Particles in all.
    fn particle_count(&self) -> usize;
    /// Particles advanced by SPH and by MPM.
    fn scheme_counts(&self) -> (usize, usize);
    /// Grid nodes.
    fn grid_nodes(&self) -> usize;
    /// The time step (s).
    fn dt(&self) -> f64;
    /// The stability limit of the time step now (s), and what sets it.
    fn stable_dt(&self) -> (f64, String);
    /// Simulated time (s).
    fn time(&self) -> f64;
    /// Completed steps.
    fn step(&self) -> u64;
    /// Steps the scene's run asks for in all.
    fn total_steps(&self) -> u64;
    /// The effects that are computed (everything else is not).
    fn active_effects(&self) -> Vec<String>;
    /// Take `n` steps.
    fn advance(&mut self, n: u64) -> Result<(), Error>;
    /// Everything that changes during the run (see [`crate::checkpoint`]).
    fn checkpoint(&self) -> crate::checkpoint::Checkpoint;
    /// Continue from a checkpoint (on a freshly built runner of the same scene).
    fn restore(&mut self, cp: &crate::checkpoint::Checkpoint) -> Result<(), Error>;
    /// Kinetic energy, stress work and momentum now.
    fn report(&self) -> StepReport;
    /// Write the particles as VTK (XML for `.vtu`).
    fn write_vtk(&self, path: &Path) -> Result<(), Error>;
    /// Draw the von Mises stress of the particles (2-D scenes only; `Ok(false)` otherwise).
    fn draw_von_mises(&self, path: &Path) -> Result<bool, Error>;
    /// Wall time of each stage of the rate evaluations so far (s).
    fn stage_times(&self) -> Vec<(String, f64)>;
    /// Sample a probe line now: a CSV header and one row per point.
    fn probe(&self, spec: &super::ProbeSpec) -> (Vec<String>, Vec<Vec<String>>);
}

/// Energies and momentum of a state.
#[derive(Clone, Debug, serde::Serialize)]
pub struct StepReport {
    /// Completed steps.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Kinetic energy (J).
    pub kinetic: f64,
    /// Stress work (J).
    pub internal: f64,
    /// Momentum (kg m/s).
    pub momentum: Vec<f64>,
}

struct SceneSim<const D: usize, K: Kernel<D>, S: ShapeFn<D>> {
    scene: Scene,
    sim: Simulation<D, K, S>,
    total: u64,
    /// The step `total` was counted with.
    total_dt: f64,
}

impl<const D: usize, K: Kernel<D>, S: ShapeFn<D>> SceneSim<D, K, S> {
    /// After the step size has followed the stability limit, the steps
    /// still to take to the scene's end time are counted again.
    fn recount(&mut self) {
        if self.sim.dt() != self.total_dt {
            self.total_dt = self.sim.dt();
            if self.scene.run.steps.is_none() {
                let rest = RunSpec { end_time: self.scene.run.end_time.map(|t| t - self.sim.time), steps: None };
                self.total = self.sim.step + rest.total_steps(self.total_dt);
            }
        }
    }
}

/// Where the `custom` materials of a scene come from: a program that links
/// mpmsph implements this for its own constitutive laws and passes it to
/// [`Scene::build_with`]. The law is chosen at run time by name and then
/// fixed in the types like a built-in one (no virtual call per particle).
///
/// ```
/// use mpmsph::prelude::*;
/// use mpmsph::scene::{MaterialLibrary, NewBody};
/// /// A library with one law, "hooke": linear elasticity under another name.
/// struct Mine;
/// impl MaterialLibrary for Mine {
///     fn add_body<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
///         &self,
///         name: &str,
///         body: NewBody<'_, D, K, S>,
///     ) -> Result<(), Error>
///     where
///         Const<D>: Dim<D>,
///     {
///         match name {
///             "hooke" => {
///                 let m = LinearElastic::plane_strain(body.param("young")?, body.param("poisson")?)?;
///                 body.fill_with(m)
///             }
///             _ => Err(body.unknown(&["hooke"])),
///         }
///     }
/// }
/// ```
pub trait MaterialLibrary {
    /// Add `body` with the library's law `name` (parameters from
    /// [`NewBody::param`]); an unknown name is [`NewBody::unknown`].
    fn add_body<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
        &self,
        name: &str,
        body: NewBody<'_, D, K, S>,
    ) -> Result<(), Error>
    where
        Const<D>: Dim<D>;

    /// The library's coupling named `name` (a scene's `numerics.coupling`),
    /// or `None` if it has none of that name; the built-in couplings are
    /// looked up after the library's. Made with [`crate::coupling::boxed`].
    fn coupling<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
        &self,
        name: &str,
    ) -> Option<Box<dyn CouplingPass<D, K, S>>> {
        let _ = name;
        None
    }

    /// The names [`MaterialLibrary::coupling`] knows, listed in the error
    /// for an unknown coupling.
    fn coupling_names(&self) -> &[&str] {
        &[]
    }
}

/// The library of a program with no laws of its own: `custom` materials are refused.
pub struct BuiltinMaterials;

impl MaterialLibrary for BuiltinMaterials {
    fn add_body<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
        &self,
        _: &str,
        body: NewBody<'_, D, K, S>,
    ) -> Result<(), Error>
    where
        Const<D>: Dim<D>,
    {
        Err(body.unknown(&[]))
    }
}

/// A body of a scene waiting for its material: its particles, spacing,
/// density and schemes are fixed by the scene; [`NewBody::fill_with`] gives it a law.
pub struct NewBody<'a, const D: usize, K: Kernel<D>, S: ShapeFn<D>> {
    builder: &'a mut SimulationBuilder<D, K, S>,
    points: &'a [Vector<D>],
    fractions: &'a [f64],
    spacing: f64,
    density: f64,
    params: &'a std::collections::BTreeMap<String, f64>,
    scheme_at: &'a dyn Fn(&Vector<D>) -> Scheme,
    path: String,
    name: &'a str,
}

impl<const D: usize, K: Kernel<D>, S: ShapeFn<D>> NewBody<'_, D, K, S> {
    /// A parameter of the material; an error naming the material if absent.
    pub fn param(&self, key: &str) -> Result<f64, Error> {
        self.params.get(key).copied().ok_or_else(|| {
            let have: Vec<&String> = self.params.keys().collect();
            Error::invalid(format!("{}.params.{key}", self.path), format!("`{}` needs it (given: {have:?})", self.name))
        })
    }
    /// Where the material is defined in the scene (`materials.NAME`).
    pub fn path(&self) -> &str {
        &self.path
    }
    /// The error for a law the library does not have, listing those it has.
    pub fn unknown(&self, known: &[&str]) -> Error {
        Error::invalid(
            format!("{}.name", self.path),
            format!(
                "custom model `{}` is not known to this program (known: {known:?}); a program that links mpmsph provides its own through Scene::build_with",
                self.name
            ),
        )
    }
    /// Fill the body with particles of `material`.
    pub fn fill_with<M: Constitutive<D>>(self, material: M) -> Result<(), Error> {
        self.builder
            .body_with_fractions(self.points, self.fractions, self.spacing, self.density, material, self.scheme_at)
            .map(|_| ())
    }
}

pub(super) fn build(scene: &Scene, lib: &impl MaterialLibrary) -> Result<Box<dyn Runner>, Error> {
    match scene.dimension {
        1 => with_dim::<1>(scene, lib),
        2 => with_dim::<2>(scene, lib),
        _ => with_dim::<3>(scene, lib),
    }
}

fn with_dim<const D: usize>(scene: &Scene, lib: &impl MaterialLibrary) -> Result<Box<dyn Runner>, Error>
where
    Const<D>: Dim<D>,
{
    match (scene.numerics.kernel, scene.numerics.shape_function) {
        (KernelName::CubicSpline, ShapeFnName::Gimp) => boxed::<D, _, _>(scene, CubicSpline, Gimp, lib),
        (KernelName::CubicSpline, ShapeFnName::Linear) => boxed::<D, _, _>(scene, CubicSpline, Linear, lib),
        (KernelName::WendlandC2, ShapeFnName::Gimp) => boxed::<D, _, _>(scene, WendlandC2, Gimp, lib),
        (KernelName::WendlandC2, ShapeFnName::Linear) => boxed::<D, _, _>(scene, WendlandC2, Linear, lib),
    }
}

fn boxed<const D: usize, K: Kernel<D> + 'static, S: ShapeFn<D> + 'static>(
    scene: &Scene,
    kernel: K,
    shape: S,
    lib: &impl MaterialLibrary,
) -> Result<Box<dyn Runner>, Error>
where
    Const<D>: Dim<D>,
{
    Ok(runner(scene, simulation_with::<D, K, S>(scene, kernel, shape, lib)?))
}

/// A [`Runner`] (for [`super::execute()`]: frames, checkpoints, summary) around
/// a simulation built from `scene` and then changed by the program: a kernel
/// or shape function of its own, effects added ([`Simulation::add_effect`]).
/// The scene is still what its run, output and checkpoints follow.
pub fn runner<const D: usize, K: Kernel<D> + 'static, S: ShapeFn<D> + 'static>(
    scene: &Scene,
    sim: Simulation<D, K, S>,
) -> Box<dyn Runner>
where
    Const<D>: Dim<D>,
{
    let total = scene.run.total_steps(sim.dt());
    Box::new(SceneSim { scene: scene.clone(), total_dt: sim.dt(), sim, total })
}

/// Linear elasticity in an idealisation (by default the dimension's own).
fn elastic<const D: usize>(
    young: f64,
    poisson: f64,
    idealisation: Option<Idealisation>,
) -> Result<LinearElastic, Error> {
    let ideal = idealisation.unwrap_or(match D {
        1 => Idealisation::Bar,
        2 => Idealisation::PlaneStrain,
        _ => Idealisation::Solid,
    });
    match ideal {
        Idealisation::Bar => LinearElastic::bar(young),
        Idealisation::PlaneStrain => LinearElastic::plane_strain(young, poisson),
        Idealisation::PlaneStress => LinearElastic::plane_stress(young, poisson),
        Idealisation::Solid => LinearElastic::solid(young, poisson),
    }
}

/// Lattice cells in a solid's bounding box: an upper bound on its particles.
fn particle_bound<const D: usize>(solid: &geometry::Solid<D>, spacing: f64) -> f64 {
    let (l, h) = solid.bounds();
    (0..D).map(|d| ((h[d] - l[d]) / spacing).max(0.0).ceil()).product()
}

/// [`Scene::particle_bounds`] in `D` dimensions.
pub(super) fn particle_bounds<const D: usize>(scene: &Scene) -> Result<Vec<f64>, Error> {
    scene
        .bodies
        .iter()
        .enumerate()
        .map(|(i, b)| b.shape.solid::<D>(&format!("bodies[{i}].shape")).map(|s| particle_bound(&s, b.spacing)))
        .collect()
}

fn ramp(r: &RampSpec) -> Ramp {
    match r.hold {
        Some(h) => Ramp::pulse(r.rise, h),
        None => Ramp::over(r.rise),
    }
}

/// The typed simulation of a scene, for programs that want to reach into it
/// (the examples and tests measure through this).
pub fn simulation<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    scene: &Scene,
    kernel: K,
    shape: S,
) -> Result<Simulation<D, K, S>, Error>
where
    Const<D>: Dim<D>,
{
    simulation_with(scene, kernel, shape, &BuiltinMaterials)
}

/// [`simulation`] with the scene's `custom` materials from `lib`.
pub fn simulation_with<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    scene: &Scene,
    kernel: K,
    shape: S,
    lib: &impl MaterialLibrary,
) -> Result<Simulation<D, K, S>, Error>
where
    Const<D>: Dim<D>,
{
    scene.validate()?;
    let body_solids: Vec<geometry::Solid<D>> = scene
        .bodies
        .iter()
        .enumerate()
        .map(|(i, b)| b.shape.solid::<D>(&format!("bodies[{i}].shape")))
        .collect::<Result<_, _>>()?;
    let (lo, hi) = match (&scene.grid.lo, &scene.grid.hi) {
        (Some(lo), Some(hi)) => (geometry::vector::<D>(lo, "grid.lo")?, geometry::vector::<D>(hi, "grid.hi")?),
        _ => {
            let pad = scene.grid.pad_cells.unwrap_or(1.0) * scene.grid.cell;
            let (lo, hi) = body_solids.iter().map(|s| s.bounds()).fold(
                (Vector::repeat(f64::INFINITY), Vector::repeat(f64::NEG_INFINITY)),
                |(lo, hi): (Vector<D>, Vector<D>), (l, h)| (lo.inf(&l), hi.sup(&h)),
            );
            (lo.add_scalar(-pad), hi.add_scalar(pad))
        }
    };
    let nodes: f64 = (0..D).map(|d| ((hi[d] - lo[d]) / scene.grid.cell).ceil() + 1.0).product();
    if !(nodes <= MAX_GRID_NODES) {
        return Err(Error::invalid(
            "grid.cell",
            format!(
                "a cell of {} m gives about {nodes:.3e} grid nodes, more than mpmsph allows ({MAX_GRID_NODES:e})",
                scene.grid.cell
            ),
        ));
    }
    for (i, (b, solid)) in scene.bodies.iter().zip(&body_solids).enumerate() {
        let count = particle_bound(solid, b.spacing);
        if !(count <= MAX_PARTICLES) {
            return Err(Error::invalid(
                format!("bodies[{i}].spacing"),
                format!(
                    "a spacing of {} m gives up to {count:.3e} particles, more than mpmsph allows ({MAX_PARTICLES:e})",
                    b.spacing
                ),
            ));
        }
    }
    let grid = crate::grid::Grid::covering(lo, hi, scene.grid.cell)?;
    let name = scene.numerics.coupling.as_str();
    let coupling = lib.coupling(name).or_else(|| crate::coupling::by_name(name)).ok_or_else(|| {
        let known: Vec<&str> = lib.coupling_names().iter().copied().chain(crate::coupling::NAMES).collect();
        Error::invalid("numerics.coupling", format!("unknown coupling `{name}` (allowed: {})", known.join(", ")))
    })?;
    let mut b = SimulationBuilder::new(grid, kernel, shape).coupling_pass(coupling);
    let regions: Vec<(Scheme, geometry::Solid<D>)> = scene
        .regions
        .iter()
        .enumerate()
        .map(|(i, r)| r.shape.solid::<D>(&format!("regions[{i}].shape")).map(|g| (r.scheme.into(), g)))
        .collect::<Result<_, _>>()?;
    let default_scheme: Scheme = scene.default_scheme.into();
    let mut solids: Vec<geometry::Solid<D>> = Vec::new();
    let mut ranges: Vec<std::ops::Range<usize>> = Vec::new();
    for ((i, body), solid) in scene.bodies.iter().enumerate().zip(body_solids) {
        let filled = geometry::fill(&solid, body.spacing, body.conforming);
        if filled.is_empty() {
            return Err(Error::invalid(
                format!("bodies[{i}]"),
                format!("no particles: the shape holds no lattice cell of spacing {}", body.spacing),
            ));
        }
        if let Some((j, _)) = solids.iter().enumerate().find(|(_, s)| filled.iter().any(|(x, _)| s.contains(x))) {
            return Err(Error::invalid(format!("bodies[{i}]"), format!("overlaps bodies[{j}]")));
        }
        let (pts, frac): (Vec<Vector<D>>, Vec<f64>) = filled.into_iter().unzip();
        let scheme_at = |x: &Vector<D>| regions.iter().find(|(_, r)| r.contains(x)).map_or(default_scheme, |(s, _)| *s);
        match &scene.materials[&body.material] {
            MaterialSpec::LinearElastic { young, poisson, density, idealisation } => {
                let mat = elastic::<D>(*young, *poisson, *idealisation)?;
                ranges.push(b.body_with_fractions(&pts, &frac, body.spacing, *density, mat, scheme_at)?);
            }
            spec @ (MaterialSpec::J2Plastic { young, poisson, density, idealisation, .. }
            | MaterialSpec::DruckerPrager { young, poisson, density, idealisation, .. }) => {
                let el = elastic::<D>(*young, *poisson, *idealisation)?;
                ranges.push(match spec.j2_plastic(el) {
                    Some(j2) => b.body_with_fractions(&pts, &frac, body.spacing, *density, j2?, scheme_at)?,
                    None => {
                        let dp = spec.drucker_prager(el).expect("a Drucker–Prager material")?;
                        b.body_with_fractions(&pts, &frac, body.spacing, *density, dp, scheme_at)?
                    }
                });
            }
            MaterialSpec::Custom { name, density, params } => {
                let before = b.particle_count();
                let new = NewBody {
                    builder: &mut b,
                    points: &pts,
                    fractions: &frac,
                    spacing: body.spacing,
                    density: *density,
                    params,
                    scheme_at: &scheme_at,
                    path: format!("materials.{}", body.material),
                    name,
                };
                lib.add_body(name, new)?;
                ranges.push(before..b.particle_count());
            }
        }
        solids.push(solid);
    }
    let select = |b: &SimulationBuilder<D, K, S>, spec: &super::SelectSpec, path: &str| -> Result<Vec<usize>, Error> {
        let list = match spec {
            super::SelectSpec::Shape(shape) => {
                let solid = shape.solid::<D>(&format!("{path}.where"))?;
                b.particles_where(|x| solid.contains(x))
            }
            super::SelectSpec::Layers { layers } => {
                b.outer_layers(layers.axis, layers.side == super::Side::Max, layers.count)
            }
        };
        if list.is_empty() {
            return Err(Error::invalid(format!("{path}.where"), "selects no particles"));
        }
        Ok(list)
    };
    for (i, t) in scene.traction.iter().enumerate() {
        let path = format!("traction[{i}]");
        let particles = select(&b, &t.select, &path)?;
        let normal = geometry::vector::<D>(&t.normal, &format!("{path}.normal"))?;
        b.bcs().tractions.push(Traction { particles, normal, normal_stress: t.stress, ramp: ramp(&t.ramp) });
    }
    for (i, l) in scene.layer_stress.iter().enumerate() {
        let path = format!("layer_stress[{i}]");
        let particles = select(&b, &l.select, &path)?;
        let stress = Matrix::<D>::from_fn(|r, c| l.stress[r][c]);
        b.bcs().layer_stress.push(LayerStress { particles, stress, ramp: ramp(&l.ramp) });
    }
    for (i, v) in scene.particle_velocity.iter().enumerate() {
        let path = format!("particle_velocity[{i}]");
        let particles = select(&b, &v.select, &path)?;
        let velocity = geometry::vector::<D>(&v.velocity, &format!("{path}.velocity"))?;
        b.bcs().velocity.push(ParticleVelocity { particles, velocity, ramp: ramp(&v.ramp) });
    }
    let mut b = b;
    for (i, n) in scene.node_velocity.iter().enumerate() {
        let path = format!("node_velocity[{i}].where");
        let solid = n.select.solid::<D>(&path)?;
        let nodes = b.nodes_where(|x| solid.contains(x));
        if nodes.is_empty() {
            return Err(Error::invalid(path, "selects no grid nodes"));
        }
        b = b.node_velocity(NodeVelocity { nodes, axis: n.axis, value: n.value });
    }
    let fx = &scene.effects;
    if let Some(g) = &fx.gravity {
        b = b.gravity(geometry::vector::<D>(g, "effects.gravity")?);
    }
    if let Some(av) = fx.artificial_viscosity {
        b = b.viscosity(av);
    }
    if let Some(a) = fx.artificial_stress {
        b = b.artificial_stress(a);
    }
    if let Some(c) = fx.damping {
        b = b.damping(c);
    }
    if let Some(h) = fx.hourglass {
        b = b.hourglass(h);
    }
    b = b.nodal_velocity(scene.numerics.nodal_velocity);
    if scene.retype {
        let map = regions.clone();
        b = b.retype(Box::new(move |x: &Vector<D>| {
            map.iter().find(|(_, r)| r.contains(x)).map_or(default_scheme, |(s, _)| *s)
        }));
    }
    for (i, v) in scene.initial_velocity.iter().enumerate() {
        let path = format!("initial_velocity[{i}]");
        let particles = match &v.select {
            Some(sel) => select(&b, sel, &path)?,
            None => (0..b.particle_count()).collect(),
        };
        let (velocity, sine) = (geometry::vector::<D>(&v.velocity, &format!("{path}.velocity"))?, v.sine);
        b = b.initial_velocity(&particles, |x| {
            velocity * sine.map_or(1.0, |s| (s.wavenumber * x[s.axis] + s.phase).sin())
        });
    }
    b = b.node_mass_cutoff(scene.numerics.node_mass_cutoff);
    if let Some(dt) = scene.numerics.dt {
        b = b.fixed_dt(dt);
    }
    let sim = b.build(scene.numerics.integrator, scene.numerics.courant).map_err(|e| match e {
        Error::ParticleOutsideGrid { particle, position, .. } => {
            let body = ranges.iter().position(|r| r.contains(&particle)).unwrap_or(0);
            Error::invalid(
                format!("bodies[{body}]"),
                format!(
                    "particle {particle} at {position:?} is advanced by MPM but its shape function reaches outside the grid (widen grid.lo/grid.hi or grid.pad_cells)"
                ),
            )
        }
        e => e,
    })?;
    Ok(sim)
}

impl<const D: usize, K: Kernel<D>, S: ShapeFn<D>> Runner for SceneSim<D, K, S>
where
    Const<D>: Dim<D>,
{
    fn scene(&self) -> &Scene {
        &self.scene
    }
    fn particle_count(&self) -> usize {
        self.sim.state().len()
    }
    fn scheme_counts(&self) -> (usize, usize) {
        let p = &self.sim.model.particles;
        (p.count(Scheme::Sph), p.count(Scheme::Mpm))
    }
    fn grid_nodes(&self) -> usize {
        self.sim.model.grid.num_nodes()
    }
    fn dt(&self) -> f64 {
        self.sim.dt()
    }
    fn stable_dt(&self) -> (f64, String) {
        self.sim.model.stable_dt(self.sim.state())
    }
    fn time(&self) -> f64 {
        self.sim.time
    }
    fn step(&self) -> u64 {
        self.sim.step
    }
    fn total_steps(&self) -> u64 {
        self.total
    }
    fn active_effects(&self) -> Vec<String> {
        let m = &self.sim.model;
        let mut v = Vec::new();
        let (sph, mpm) = self.scheme_counts();
        if sph > 0 {
            v.push(format!("sph ({} kernel)", m.kernel.name()));
        }
        if mpm > 0 || m.coupling_reads_grid() && sph > 0 {
            v.push(format!("mpm ({} shape)", m.shape.name()));
        }
        if sph > 0 && mpm > 0 {
            v.push(format!("coupling `{}`", m.coupling_name()));
        }
        if m.viscosity.is_some() {
            v.push("artificial viscosity".into());
        }
        if m.artificial_stress.is_some() {
            v.push("artificial stress".into());
        }
        if m.hourglass.is_some() {
            v.push("hourglass control".into());
        }
        v.extend(m.effects.iter().map(|e| e.name().to_string()));
        let bcs = &m.bcs;
        for (n, what) in [
            (bcs.tractions.len(), "traction"),
            (bcs.layer_stress.len(), "layer stress"),
            (bcs.velocity.len(), "particle velocity"),
            (m.node_bcs.len(), "node velocity"),
        ] {
            if n > 0 {
                v.push(format!("{what} ×{n}"));
            }
        }
        v
    }
    fn advance(&mut self, n: u64) -> Result<(), Error> {
        let res = self.sim.run(n, |_| {});
        self.recount();
        res
    }
    fn checkpoint(&self) -> crate::checkpoint::Checkpoint {
        self.sim.checkpoint()
    }
    fn restore(&mut self, cp: &crate::checkpoint::Checkpoint) -> Result<(), Error> {
        self.sim.restore(cp)?;
        self.recount();
        Ok(())
    }
    fn report(&self) -> StepReport {
        let d = self.sim.diagnostics();
        StepReport {
            step: self.sim.step,
            time: self.sim.time,
            kinetic: d.kinetic,
            internal: d.internal,
            momentum: d.momentum.iter().copied().collect(),
        }
    }
    fn write_vtk(&self, path: &Path) -> Result<(), Error> {
        crate::output::vtk::write_particles(path, &self.sim)
    }
    fn probe(&self, spec: &super::ProbeSpec) -> (Vec<String>, Vec<Vec<String>>) {
        let st = self.sim.state();
        let fields: Vec<super::ProbeField> =
            spec.fields.iter().map(|f| super::ProbeField::parse(f, D).expect("validated probe field")).collect();
        let vm = fields.contains(&super::ProbeField::VonMises).then(|| self.sim.model.von_mises(st));
        let from = Vector::<D>::from_column_slice(&spec.from);
        let to = Vector::<D>::from_column_slice(&spec.to);
        let axes = ["x", "y", "z"];
        let mut header = vec!["s".to_string()];
        header.extend((0..D).map(|d| axes[d].to_string()));
        header.extend(["particle".to_string(), "distance".to_string()]);
        header.extend(spec.fields.iter().cloned());
        let rows = (0..spec.points)
            .map(|k| {
                let s = k as f64 / (spec.points - 1) as f64;
                let x = from + (to - from) * s;
                // Nearest particle: a linear scan, once per point at the end of a run.
                let (p, dist) = (0..st.len())
                    .map(|p| (p, (st.x[p] - x).norm()))
                    .fold((0, f64::INFINITY), |b, c| if c.1 < b.1 { c } else { b });
                let mut row = vec![format!("{:.6e}", s * (to - from).norm())];
                row.extend((0..D).map(|d| format!("{:.6e}", x[d])));
                row.extend([p.to_string(), format!("{dist:.3e}")]);
                row.extend(fields.iter().map(|f| {
                    let v = match *f {
                        super::ProbeField::Stress(i, j) => st.stress[p][(i, j)],
                        super::ProbeField::Strain(i, j) => st.strain[p][(i, j)],
                        super::ProbeField::Velocity(i) => st.v[p][i],
                        super::ProbeField::Displacement(i) => st.x[p][i] - self.sim.model.reference[p][i],
                        super::ProbeField::VonMises => vm.as_ref().expect("computed above")[p],
                        super::ProbeField::Density => st.density[p],
                        super::ProbeField::Scheme => match self.sim.model.particles.scheme[p] {
                            Scheme::Sph => 0.0,
                            Scheme::Mpm => 1.0,
                        },
                    };
                    format!("{v:.9e}")
                }));
                row
            })
            .collect();
        (header, rows)
    }
    fn stage_times(&self) -> Vec<(String, f64)> {
        self.sim.model.stage_times().totals().iter().map(|(n, t)| (n.to_string(), *t)).collect()
    }
    #[cfg(feature = "cli")]
    fn draw_von_mises(&self, path: &Path) -> Result<bool, Error> {
        crate::output::map::draw_von_mises(path, &self.scene.name, &self.sim)
    }
    #[cfg(not(feature = "cli"))]
    fn draw_von_mises(&self, _path: &Path) -> Result<bool, Error> {
        Ok(false)
    }
}

impl ShapeFnName {
    /// Name as written in scene files.
    pub fn name(self) -> &'static str {
        match self {
            ShapeFnName::Linear => "linear",
            ShapeFnName::Gimp => "gimp",
        }
    }
}
