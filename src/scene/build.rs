//! From a scene to a typed simulation: its bodies, conditions, effects and
//! numerics passed to a [`SimulationBuilder`].

use super::library::{Hooked, Hooks};
use super::{BuiltinMaterials, MAX_GRID_NODES, MAX_PARTICLES, MaterialLibrary, NewBody};
use super::{HourglassSpec, Idealisation, MaterialSpec, RampSpec, Scene, StressRate, geometry};
use crate::bc::{LayerStress, ParticleVelocity, Ramp, Traction};
use crate::coupling::adjoint::Hourglass;
use crate::error::Error;
use crate::kernel::Kernel;
use crate::material::{Constitutive, Jaumann, LinearElastic};
use crate::math::{Dim, Matrix, Vector};
use crate::mpm::NodeVelocity;
use crate::particles::{Region, Scheme};
use crate::shape::ShapeFn;
use crate::sim::{Simulation, SimulationBuilder};
use nalgebra::Const;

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
    simulation_hooked(scene, kernel, shape, &Hooked(lib))
}

/// [`simulation_with`] through the library's [`Hooks`].
pub(super) fn simulation_hooked<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    scene: &Scene,
    kernel: K,
    shape: S,
    lib: &dyn Hooks<D, K, S>,
) -> Result<Simulation<D, K, S>, Error>
where
    Const<D>: Dim<D>,
{
    scene.validate()?;
    let (grid, body_solids) = grid_of::<D>(scene)?;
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
    let ranges = add_bodies(scene, &mut b, body_solids, &regions, lib)?;
    let b = add_conditions(scene, b)?;
    let b = add_effects_and_numerics(scene, b, regions)?;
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
    check_time_step(scene, &sim)?;
    Ok(sim)
}

/// Most steps a scene may plan: a run that needs more has a time step far
/// below anything meant (a tiny Courant number, density or a huge speed).
pub const MAX_STEPS: f64 = 1e9;

/// The first time step is positive and finite, and the run needs at most
/// [`MAX_STEPS`] of it; the error names the input that set it.
fn check_time_step<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    scene: &Scene,
    sim: &Simulation<D, K, S>,
) -> Result<(), Error>
where
    Const<D>: Dim<D>,
{
    let dt = sim.dt();
    let why = || sim.model.stable_dt(sim.state()).1;
    if !(dt > 0.0 && dt.is_finite()) {
        let path = if scene.numerics.dt.is_some() { "numerics.dt" } else { "numerics.courant" };
        return Err(Error::invalid(
            path,
            format!("gives a time step of {dt:e} s (the stability limit from {})", why()),
        ));
    }
    let (path, steps) = match (scene.run.steps, scene.run.end_time) {
        (Some(n), _) => ("run.steps", n as f64),
        (None, Some(t)) => ("run.end_time", t / dt),
        (None, None) => return Ok(()),
    };
    if !(steps <= MAX_STEPS) {
        return Err(Error::invalid(
            path,
            format!(
                "needs {steps:.3e} steps of {dt:.3e} s (the stability limit from {}), more than mpmsph allows ({MAX_STEPS:e})",
                why()
            ),
        ));
    }
    // A time series is held in memory (and in checkpoints) until it is written.
    let rows = |points: usize, every: u64| points as f64 * (steps / every as f64 + 2.0);
    let series = scene
        .output
        .probe
        .iter()
        .enumerate()
        .filter_map(|(i, p)| p.every.map(|k| (format!("output.probe[{i}].every"), rows(p.points, k))));
    let history = scene.output.history_every.map(|k| ("output.history_every".to_string(), rows(1, k)));
    for (path, n) in series.chain(history) {
        if n > MAX_SERIES_ROWS {
            return Err(Error::invalid(
                path,
                format!(
                    "gives {n:.3e} rows over the run's {steps:.3e} steps, more than a series may hold ({MAX_SERIES_ROWS:e}): sample less often"
                ),
            ));
        }
    }
    Ok(())
}

/// Most rows a time series (a probe with `every`, the history) may have.
pub const MAX_SERIES_ROWS: f64 = 1e7;

/// The grid a scene names, or the one covering its bodies, and the bodies' solids.
pub(super) fn grid_of<const D: usize>(scene: &Scene) -> Result<(crate::grid::Grid<D>, Vec<geometry::Solid<D>>), Error> {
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
    let mut counts = Vec::new();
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
        counts.push(count);
    }
    let memory = memory_of::<D>(scene, &counts, nodes);
    if let Some(free) = available_memory()
        && memory.bytes > free
    {
        let (i, _) = counts.iter().enumerate().fold((0, 0.0), |m, (i, &c)| if c > m.1 { (i, c) } else { m });
        return Err(Error::invalid(
            format!("bodies[{i}].spacing"),
            format!(
                "the scene needs about {} ({}), more than the {} this machine has available; coarsen the spacing",
                gib(memory.bytes),
                memory.detail,
                gib(free)
            ),
        ));
    }
    Ok((crate::grid::Grid::covering(lo, hi, scene.grid.cell)?, body_solids))
}

/// What a scene's run needs in memory, estimated before anything is
/// allocated.
#[derive(Clone, Debug, PartialEq)]
pub struct MemoryEstimate {
    /// Bytes, at most (the bodies' bounding boxes filled).
    pub bytes: f64,
    /// How it was counted.
    pub detail: String,
}

/// Bytes a particle costs per scheme at two particle spacings per cell, in
/// 1, 2 and 3 dimensions: the peak resident memory per particle that
/// `scripts/memory.sh` measures (the book's performance chapter), rounded
/// up. An SPH particle's share beyond the MPM one is its neighbour list,
/// which grows as (cell / spacing)^D.
const MPM_BYTES: [f64; 3] = [400.0, 700.0, 1100.0];
const SPH_EXTRA_BYTES: [f64; 3] = [400.0, 1700.0, 8200.0];
/// What the adjoint couplings' band operator and correction add per
/// particle of a body with both schemes (its set-up's peak, measured on the
/// coupled plate in 2-D and a coupled block in 3-D).
const ADJOINT_EXTRA_BYTES: [f64; 3] = [1000.0, 3000.0, 55_000.0];
/// Bytes a grid node costs (its mass, momentum, force and velocity, and
/// the scatter's block patches).
const NODE_BYTES: f64 = 200.0;

pub(super) fn memory_of<const D: usize>(scene: &Scene, counts: &[f64], nodes: f64) -> MemoryEstimate {
    use super::SchemeName::{Mpm, Sph};
    let has = |s| scene.default_scheme == s || scene.regions.iter().any(|r| r.scheme == s);
    let sph = has(Sph);
    let adjoint = sph && has(Mpm) && matches!(scene.numerics.coupling.as_str(), "consistent" | "blended");
    let mut bytes = nodes * NODE_BYTES;
    let mut particles = 0.0;
    for (b, &n) in scene.bodies.iter().zip(counts) {
        let neighbours = (scene.grid.cell / b.spacing / 2.0).powi(D as i32);
        let extra = f64::from(u8::from(sph)) * SPH_EXTRA_BYTES[D - 1]
            + f64::from(u8::from(adjoint)) * ADJOINT_EXTRA_BYTES[D - 1];
        bytes += n * (MPM_BYTES[D - 1] + extra * neighbours);
        particles += n;
    }
    let scheme = match (sph, adjoint) {
        (_, true) => "coupled",
        (true, _) => "SPH",
        _ => "MPM",
    };
    MemoryEstimate { bytes, detail: format!("up to {particles:.3e} particles as {scheme}, {nodes:.3e} grid nodes") }
}

/// The memory this machine can give a new run now (bytes), where the
/// system says (`MemAvailable` of Linux's `/proc/meminfo`).
fn available_memory() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

/// Bytes in GiB (or MiB, below one GiB), for messages.
pub(super) fn gib(bytes: f64) -> String {
    if bytes >= (1u64 << 30) as f64 {
        format!("{:.1} GiB", bytes / (1u64 << 30) as f64)
    } else {
        format!("{:.1} MiB", bytes / (1u64 << 20) as f64)
    }
}

/// [`Scene::memory_estimate`] in `D` dimensions.
pub(super) fn memory_estimate<const D: usize>(scene: &Scene) -> Result<MemoryEstimate, Error> {
    let counts = particle_bounds::<D>(scene)?;
    let (grid, _) = grid_of::<D>(scene)?;
    Ok(memory_of::<D>(scene, &counts, grid.num_nodes() as f64))
}

/// The scene's bodies filled with particles of their materials and schemes;
/// returns each body's particle range.
fn add_bodies<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    scene: &Scene,
    b: &mut SimulationBuilder<D, K, S>,
    body_solids: Vec<geometry::Solid<D>>,
    regions: &[(Scheme, geometry::Solid<D>)],
    lib: &dyn Hooks<D, K, S>,
) -> Result<Vec<std::ops::Range<usize>>, Error>
where
    Const<D>: Dim<D>,
{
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
        let spec = &scene.materials[&body.material];
        let fill = Fill {
            points: &pts,
            fractions: &frac,
            spacing: body.spacing,
            density: spec.density(),
            scheme_at: &scheme_at,
        };
        match spec {
            MaterialSpec::LinearElastic { young, poisson, idealisation, stress_rate, .. } => {
                let mat = elastic::<D>(*young, *poisson, *idealisation)?;
                ranges.push(fill.with(b, mat, *stress_rate)?);
            }
            MaterialSpec::J2Plastic { young, poisson, idealisation, stress_rate, .. }
            | MaterialSpec::DruckerPrager { young, poisson, idealisation, stress_rate, .. } => {
                let el = elastic::<D>(*young, *poisson, *idealisation)?;
                ranges.push(match spec.j2_plastic(el) {
                    Some(j2) => fill.with(b, j2?, *stress_rate)?,
                    None => fill.with(b, spec.drucker_prager(el).expect("a Drucker–Prager material")?, *stress_rate)?,
                });
            }
            MaterialSpec::Custom { name, density, params } => {
                let before = b.particle_count();
                let new = NewBody {
                    builder: b,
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
    Ok(ranges)
}

/// A body's particles, waiting for their material.
struct Fill<'a, const D: usize> {
    points: &'a [Vector<D>],
    fractions: &'a [f64],
    spacing: f64,
    density: f64,
    scheme_at: &'a dyn Fn(&Vector<D>) -> Scheme,
}

impl<const D: usize> Fill<'_, D> {
    /// The body added to `b` with `material` under the stress rate `rate`.
    fn with<K: Kernel<D>, S: ShapeFn<D>, M: Constitutive<D> + 'static>(
        &self,
        b: &mut SimulationBuilder<D, K, S>,
        material: M,
        rate: StressRate,
    ) -> Result<std::ops::Range<usize>, Error>
    where
        Const<D>: Dim<D>,
    {
        let (p, f, s, d, at) = (self.points, self.fractions, self.spacing, self.density, self.scheme_at);
        match rate {
            StressRate::SmallStrain => b.body_with_fractions(p, f, s, d, material, at),
            StressRate::Jaumann => b.body_with_fractions(p, f, s, d, Jaumann(material), at),
        }
    }
}

/// The particles a condition's `where` selects (an error if none).
fn select<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    b: &SimulationBuilder<D, K, S>,
    spec: &super::SelectSpec,
    path: &str,
) -> Result<Vec<usize>, Error> {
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
}

/// Boundary and initial conditions.
fn add_conditions<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    scene: &Scene,
    mut b: SimulationBuilder<D, K, S>,
) -> Result<SimulationBuilder<D, K, S>, Error> {
    for (i, t) in scene.traction.iter().enumerate() {
        let path = format!("traction[{i}]");
        let particles = select(&b, &t.select, &path)?;
        let normal = geometry::vector::<D>(&t.normal, &format!("{path}.normal"))?;
        let shear = match &t.shear {
            Some(s) => geometry::vector::<D>(s, &format!("{path}.shear"))?,
            None => Vector::<D>::zeros(),
        };
        b.bcs().tractions.push(Traction { particles, normal, normal_stress: t.stress, shear, ramp: ramp(&t.ramp) });
    }
    for (i, v) in scene.viscous_boundary.iter().enumerate() {
        let path = format!("viscous_boundary[{i}]");
        let particles = select(&b, &v.select, &path)?;
        let normal = geometry::vector::<D>(&v.normal, &format!("{path}.normal"))?;
        b.viscous_boundary(particles, normal).map_err(|e| e.rebase("viscous_boundary", &path))?;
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
        let axes = v.axes.clone().unwrap_or_else(|| (0..D).collect());
        b.bcs().velocity.push(ParticleVelocity { particles, velocity, ramp: ramp(&v.ramp), axes });
    }
    for (i, n) in scene.node_velocity.iter().enumerate() {
        let path = format!("node_velocity[{i}].where");
        let solid = n.select.solid::<D>(&path)?;
        let nodes = b.nodes_where(|x| solid.contains(x));
        if nodes.is_empty() {
            return Err(Error::invalid(path, "selects no grid nodes"));
        }
        b = b.node_velocity(NodeVelocity { nodes, axis: n.axis, value: n.value, ramp: ramp(&n.ramp) });
    }
    for (i, v) in scene.initial_velocity.iter().enumerate() {
        let path = format!("initial_velocity[{i}]");
        let particles = match &v.select {
            Some(sel) => select(&b, sel, &path)?,
            None => (0..b.particle_count()).collect(),
        };
        if let Some(texts) = &v.expression {
            let e = super::expression::Expression::parse_all(texts, D, &format!("{path}.expression"))?;
            for &p in &particles {
                for c in &e {
                    c.at(b.position(p).as_slice())?;
                }
            }
            b = b.initial_velocity(&particles, |x| Vector::<D>::from_fn(|a, _| e[a].value(x.as_slice())));
            continue;
        }
        let (velocity, sine) = (geometry::vector::<D>(&v.velocity, &format!("{path}.velocity"))?, v.sine);
        b = b.initial_velocity(&particles, |x| {
            velocity * sine.map_or(1.0, |s| (s.wavenumber * x[s.axis] + s.phase).sin())
        });
    }
    for (i, s) in scene.initial_stress.iter().enumerate() {
        let path = format!("initial_stress[{i}]");
        let particles = match &s.select {
            Some(sel) => select(&b, sel, &path)?,
            None => (0..b.particle_count()).collect(),
        };
        let stresses: Vec<Matrix<D>> = match &s.expression {
            None => vec![Matrix::<D>::from_fn(|r, c| s.stress[r][c]); particles.len()],
            Some(rows) => {
                let e: Vec<Vec<super::expression::Expression>> = rows
                    .iter()
                    .enumerate()
                    .map(|(r, row)| {
                        super::expression::Expression::parse_all(row, D, &format!("{path}.expression[{r}]"))
                    })
                    .collect::<Result<_, _>>()?;
                particles
                    .iter()
                    .map(|&p| {
                        let x = b.position(p);
                        let mut m = Matrix::<D>::zeros();
                        for r in 0..D {
                            for c in 0..D {
                                m[(r, c)] = e[r][c].at(x.as_slice())?;
                            }
                        }
                        let scale = m.amax();
                        if (m - m.transpose()).amax() > 1e-12 * scale {
                            return Err(Error::invalid(
                                format!("{path}.expression"),
                                format!(
                                    "is not symmetric at ({})",
                                    x.iter().map(|c| c.to_string()).collect::<Vec<_>>().join(", ")
                                ),
                            ));
                        }
                        Ok(m)
                    })
                    .collect::<Result<_, _>>()?
            }
        };
        b = b.initial_stress(&particles, &stresses);
    }
    Ok(b)
}

/// Effects, pair terms, the nodal rule, re-typing and the time step.
fn add_effects_and_numerics<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    scene: &Scene,
    mut b: SimulationBuilder<D, K, S>,
    regions: Vec<(Scheme, geometry::Solid<D>)>,
) -> Result<SimulationBuilder<D, K, S>, Error> {
    let default_scheme: Scheme = scene.default_scheme.into();
    let fx = &scene.effects;
    if let Some(g) = &fx.gravity {
        b = b.gravity(geometry::vector::<D>(g, "effects.gravity")?);
    }
    if let Some(bv) = fx.bulk_viscosity {
        b = b.bulk_viscosity(bv);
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
    for (i, l) in fx.absorbing_layer.iter().enumerate() {
        b.absorbing_layer(l.axis, l.side == super::Side::Max, l.width, l.strength)
            .map_err(|e| e.rebase("absorbing_layer", &format!("effects.absorbing_layer[{i}]")))?;
    }
    match fx.hourglass {
        None => {}
        Some(HourglassSpec::Default(true)) => b = b.hourglass(Hourglass::DEFAULT),
        Some(HourglassSpec::Default(false)) => b = b.no_hourglass(),
        Some(HourglassSpec::Custom(h)) => b = b.hourglass(h),
    }
    b = b.nodal_velocity(scene.numerics.nodal_velocity).transfer(scene.numerics.transfer);
    if scene.retype {
        let map = regions;
        b = b.retype(Box::new(move |x: &Vector<D>| {
            map.iter().find(|(_, r)| r.contains(x)).map_or(default_scheme, |(s, _)| *s)
        }));
    }
    b = b.node_mass_cutoff(scene.numerics.node_mass_cutoff);
    if let Some(dt) = scene.numerics.dt {
        b = b.fixed_dt(dt);
    }
    Ok(b)
}
