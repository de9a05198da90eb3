//! Scenes: a whole simulation described by one value, read from a TOML file
//! or built in code, and run the same way.
//!
//! A [`Scene`] names everything a run computes: the dimension, the grid, the
//! materials, the bodies and the regions of each scheme, the boundary
//! conditions, the effects, the numerics, how long to run and what to write.
//! What it does not name is not computed: an effect left out is not in any
//! loop (see [`EffectsSpec`]).
//!
//! ```
//! let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/plate_hole.toml")).unwrap();
//! let scene = mpmsph::scene::Scene::from_toml(&text, "plate_hole.toml").unwrap().refined(0.25);
//! assert_eq!(scene.dimension, 2);
//! let sim = scene.build().unwrap();
//! assert!(sim.particle_count() > 1000);
//! ```
//!
//! The file format is the serde form of these types, with unknown keys
//! rejected; an error names the file, line and column, the field and what is
//! allowed.

pub mod execute;
pub mod geometry;
mod runner;

pub use execute::{RunOptions, RunSummary, execute};
pub use geometry::{ShapeSpec, Solid};
pub use runner::{
    BuiltinMaterials, MAX_GRID_NODES, MAX_PARTICLES, MaterialLibrary, NewBody, Runner, StepReport, runner, simulation,
    simulation_with,
};

use crate::error::Error;
use crate::integrate::IntegratorKind;
pub use crate::mpm::NodalRule;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The scene `mpmsph` runs when it is given none: the coupled plate with a
/// hole (`scenes/plate_hole.toml`) at 5 particles per hole radius, which
/// takes seconds.
pub fn default_scene() -> Scene {
    let base = Scene::from_toml(PLATE_HOLE, "scenes/plate_hole.toml").expect("the embedded plate scene is valid");
    // The file has 20 particles per hole radius.
    let mut s = base.refined(DEFAULT_PER_RADIUS / 20.0);
    s.name = format!("{}-demo", s.name);
    s
}

/// The plate-with-hole scene file (`scenes/plate_hole.toml`, 20 particles
/// per hole radius), embedded: the default scene is this file refined.
pub const PLATE_HOLE: &str = include_str!("../../scenes/plate_hole.toml");

/// Particles per hole radius of the default scene.
pub const DEFAULT_PER_RADIUS: f64 = 5.0;

/// Most particle spacings a grid cell may span: the cell is the SPH support
/// radius, so the neighbours of a particle grow as this ratio to the power D.
pub const MAX_SPACINGS_PER_CELL: f64 = 8.0;

/// A whole simulation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Name used in logs and result files.
    #[serde(default = "default_name")]
    pub name: String,
    /// Dimension: 1, 2 or 3.
    pub dimension: usize,
    /// The background grid of MPM (its cell is also the SPH support radius).
    pub grid: GridSpec,
    /// Materials by name.
    pub materials: BTreeMap<String, MaterialSpec>,
    /// Bodies filled with particles.
    pub bodies: Vec<BodySpec>,
    /// Regions of each scheme; the first region containing a particle decides
    /// its scheme, and particles in none get `default_scheme`.
    #[serde(default)]
    pub regions: Vec<RegionSpec>,
    /// Scheme of particles outside every region.
    #[serde(default = "default_scheme")]
    pub default_scheme: SchemeName,
    /// Re-type particles as they move: after every step each particle takes
    /// the scheme of the region it is in now (needs a one-way coupling).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub retype: bool,
    /// Surface tractions on particle layers.
    #[serde(default)]
    pub traction: Vec<TractionSpec>,
    /// Stress prescribed on particle layers (the paper's loading).
    #[serde(default)]
    pub layer_stress: Vec<LayerStressSpec>,
    /// Prescribed particle velocities.
    #[serde(default)]
    pub particle_velocity: Vec<ParticleVelocitySpec>,
    /// Prescribed nodal velocity components.
    #[serde(default)]
    pub node_velocity: Vec<NodeVelocitySpec>,
    /// Initial velocities (summed, then overridden by the prescribed ones).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub initial_velocity: Vec<InitialVelocitySpec>,
    /// Effects: each one named is computed, each one left out costs nothing.
    #[serde(default)]
    pub effects: EffectsSpec,
    /// Kernel, shape function, integrator, coupling and time step.
    #[serde(default)]
    pub numerics: NumericsSpec,
    /// How long to run.
    pub run: RunSpec,
    /// What to write.
    #[serde(default)]
    pub output: OutputSpec,
}

fn default_name() -> String {
    "scene".into()
}
fn default_scheme() -> SchemeName {
    SchemeName::Mpm
}
fn yes() -> bool {
    true
}

/// The background grid: nodes covering [lo, hi] at spacing `cell`, or, if
/// `lo` and `hi` are left out, covering the bodies with `pad_cells` cells to
/// spare on every side (so the grid follows the bodies when refined).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// Cell width (m); also the SPH kernel's support radius.
    pub cell: f64,
    /// Lower corner (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lo: Option<Vec<f64>>,
    /// Upper corner (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hi: Option<Vec<f64>>,
    /// Cells between the bodies' bounding box and the grid's edge when `lo`
    /// and `hi` are not given (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pad_cells: Option<f64>,
}

/// Which particles a boundary condition acts on: those whose initial
/// position lies in a shape, or the outermost lattice layers on one side.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum SelectSpec {
    /// `{ layers = { axis, side, count } }`: the `count` outermost particle
    /// layers on the `min` or `max` side along `axis` (a layer is one particle
    /// spacing), whatever the resolution.
    Layers {
        /// The layers.
        layers: LayersSpec,
    },
    /// Any shape: `{ box = ... }`, `{ ball = ... }`, ...
    Shape(ShapeSpec),
}

/// The outermost particle layers along an axis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LayersSpec {
    /// Axis (0-based).
    pub axis: usize,
    /// `min` or `max`.
    pub side: Side,
    /// Number of layers (at least 1).
    pub count: usize,
}

/// One side along an axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// The lowest coordinates.
    Min,
    /// The highest coordinates.
    Max,
}

/// A material: a constitutive model and a density.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum MaterialSpec {
    /// Small-strain linear elasticity.
    LinearElastic {
        /// Young's modulus (Pa).
        young: f64,
        /// Poisson's ratio, in (−1, 0.5); ignored by the 1-D bar.
        #[serde(default)]
        poisson: f64,
        /// Density (kg/m³).
        density: f64,
        /// `bar` (1-D), `plane_strain` or `plane_stress` (2-D), `solid` (3-D);
        /// by default the one of the scene's dimension (plane strain in 2-D).
        #[serde(default)]
        idealisation: Option<Idealisation>,
    },
    /// J2 (von Mises) plasticity with linear isotropic hardening on top of
    /// linear elasticity (bar, plane strain or solid; not plane stress).
    J2Plastic {
        /// Young's modulus (Pa).
        young: f64,
        /// Poisson's ratio, in (−1, 0.5); ignored by the 1-D bar.
        #[serde(default)]
        poisson: f64,
        /// Density (kg/m³).
        density: f64,
        /// `bar`, `plane_strain` or `solid`; by default the one of the dimension.
        #[serde(default)]
        idealisation: Option<Idealisation>,
        /// Initial yield stress in uniaxial terms (Pa).
        yield_stress: f64,
        /// Hardening modulus H = dσ_y/dē_p (Pa); 0 for perfect plasticity.
        #[serde(default)]
        hardening: f64,
    },
    /// Drucker–Prager plasticity (soils) with linear cohesion hardening and
    /// its own dilatancy angle, on top of linear elasticity (bar, plane strain
    /// or solid; not plane stress).
    DruckerPrager {
        /// Young's modulus (Pa).
        young: f64,
        /// Poisson's ratio, in (−1, 0.5); ignored by the 1-D bar.
        #[serde(default)]
        poisson: f64,
        /// Density (kg/m³).
        density: f64,
        /// `bar`, `plane_strain` or `solid`; by default the one of the dimension.
        #[serde(default)]
        idealisation: Option<Idealisation>,
        /// Cohesion c₀ (Pa).
        cohesion: f64,
        /// Friction angle φ (degrees, in [0, 90)).
        friction_angle: f64,
        /// Dilatancy angle ψ (degrees, in [0, φ]); 0 by default (no dilatancy).
        #[serde(default)]
        dilatancy_angle: f64,
        /// Cohesion hardening modulus H = dc/dē_p (Pa); 0 for perfect plasticity.
        #[serde(default)]
        hardening: f64,
    },
    /// A model the program running the scene provides (a downstream crate's
    /// own law), looked up by `name` in the [`MaterialLibrary`] given to
    /// [`Scene::build_with`]; `mpmsph` itself knows none.
    Custom {
        /// The model's name in the library.
        name: String,
        /// Density (kg/m³).
        density: f64,
        /// The model's parameters, by name.
        #[serde(default)]
        params: BTreeMap<String, f64>,
    },
}

impl MaterialSpec {
    /// The plastic law of a `j2_plastic` material on top of `elastic`
    /// (whose constants are its own); `None` for another model.
    pub fn j2_plastic(
        &self,
        elastic: crate::material::LinearElastic,
    ) -> Option<Result<crate::material::J2Plastic, Error>> {
        match self {
            MaterialSpec::J2Plastic { yield_stress, hardening, .. } => {
                Some(crate::material::J2Plastic::new(elastic, *yield_stress, *hardening))
            }
            _ => None,
        }
    }

    /// The plastic law of a `drucker_prager` material on top of `elastic`;
    /// `None` for another model.
    pub fn drucker_prager(
        &self,
        elastic: crate::material::LinearElastic,
    ) -> Option<Result<crate::material::DruckerPrager, Error>> {
        match self {
            MaterialSpec::DruckerPrager { cohesion, friction_angle, dilatancy_angle, hardening, .. } => Some(
                crate::material::DruckerPrager::new(elastic, *cohesion, *friction_angle, *dilatancy_angle, *hardening),
            ),
            _ => None,
        }
    }

    /// Density (kg/m³).
    pub fn density(&self) -> f64 {
        match self {
            MaterialSpec::LinearElastic { density, .. }
            | MaterialSpec::J2Plastic { density, .. }
            | MaterialSpec::DruckerPrager { density, .. }
            | MaterialSpec::Custom { density, .. } => *density,
        }
    }
}

/// An elastic part of the given idealisation for checking a plastic model's
/// own constants (its elastic constants are checked separately).
fn probe_elastic(idealisation: Option<Idealisation>) -> crate::material::LinearElastic {
    let probe = match idealisation {
        Some(Idealisation::PlaneStress) => crate::material::LinearElastic::plane_stress(1.0, 0.0),
        _ => crate::material::LinearElastic::solid(1.0, 0.0),
    };
    probe.expect("unit constants are valid")
}

/// How a linear-elastic material is idealised in D dimensions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Idealisation {
    /// 1-D bar under uniaxial stress.
    Bar,
    /// 2-D plane strain.
    PlaneStrain,
    /// 2-D plane stress.
    PlaneStress,
    /// 3-D solid.
    Solid,
}

/// A body: a shape filled with particles of one material.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    /// Name of a material in `materials`.
    pub material: String,
    /// The shape filled.
    pub shape: ShapeSpec,
    /// Particle spacing (m).
    pub spacing: f64,
    /// Cells cut by a curved surface keep their material part (see
    /// [`geometry::fill`]); `false` keeps whole cells whose centres are inside.
    #[serde(default = "yes")]
    pub conforming: bool,
}

/// Which scheme advances a particle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SchemeName {
    /// Smoothed particle hydrodynamics.
    Sph,
    /// The material point method.
    Mpm,
}

impl From<SchemeName> for crate::particles::Scheme {
    fn from(s: SchemeName) -> Self {
        match s {
            SchemeName::Sph => Self::Sph,
            SchemeName::Mpm => Self::Mpm,
        }
    }
}

/// A region advanced by one scheme.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionSpec {
    /// The scheme.
    pub scheme: SchemeName,
    /// Where (particles are assigned by their initial position).
    pub shape: ShapeSpec,
}

/// A time factor: rises smoothly (half-cosine) from 0 to 1 over `rise`
/// seconds, and, if `hold` is given, falls back to 0 after holding for `hold`
/// seconds (a pulse). No `ramp` at all is a constant 1.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RampSpec {
    /// Rise (and fall) time (s).
    #[serde(default)]
    pub rise: f64,
    /// Hold time of a pulse (s).
    #[serde(default)]
    pub hold: Option<f64>,
}

/// A surface traction through the outer faces of the particles in `select`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TractionSpec {
    /// The loaded particles (the outermost layer).
    #[serde(rename = "where")]
    pub select: SelectSpec,
    /// Outward unit normal along a coordinate axis.
    pub normal: Vec<f64>,
    /// Normal stress at full load (Pa), tension positive.
    pub stress: f64,
    /// Time factor.
    #[serde(default)]
    pub ramp: RampSpec,
}

/// Stress prescribed on the particles in `select`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LayerStressSpec {
    /// The particles.
    #[serde(rename = "where")]
    pub select: SelectSpec,
    /// Stress at full load, D rows of D numbers (Pa).
    pub stress: Vec<Vec<f64>>,
    /// Time factor.
    #[serde(default)]
    pub ramp: RampSpec,
}

/// Velocity prescribed on the particles in `select`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleVelocitySpec {
    /// The particles.
    #[serde(rename = "where")]
    pub select: SelectSpec,
    /// Velocity at full ramp (m/s).
    pub velocity: Vec<f64>,
    /// Time factor.
    #[serde(default)]
    pub ramp: RampSpec,
}

/// An initial velocity: `velocity` on the particles in `select` (all if
/// absent), times sin(k·x_axis + phase) if `sine` is given. Several add up
/// (a sum of modes).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialVelocitySpec {
    /// The particles (all if absent).
    #[serde(rename = "where", default, skip_serializing_if = "Option::is_none")]
    pub select: Option<SelectSpec>,
    /// Velocity, or its amplitude with `sine` (m/s).
    pub velocity: Vec<f64>,
    /// A standing-wave profile.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sine: Option<SineSpec>,
}

/// The profile sin(k·x_axis + phase).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SineSpec {
    /// Axis of the coordinate (0-based).
    pub axis: usize,
    /// Wavenumber k (rad/m): mode n of a bar of length L fixed at both ends is nπ/L.
    pub wavenumber: f64,
    /// Phase (rad).
    #[serde(default)]
    pub phase: f64,
}

/// One velocity component prescribed on the grid nodes in `select`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeVelocitySpec {
    /// The nodes, by position.
    #[serde(rename = "where")]
    pub select: ShapeSpec,
    /// Axis of the component (0-based).
    pub axis: usize,
    /// Its value (m/s).
    #[serde(default)]
    pub value: f64,
}

/// Effects a scene may name. Each one left out is not computed at all: the
/// SPH loop is compiled without the pair terms not named, and a stage whose
/// effect is absent is not run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EffectsSpec {
    /// Uniform body acceleration (m/s²), D numbers.
    #[serde(default)]
    pub gravity: Option<Vec<f64>>,
    /// Monaghan artificial viscosity in the SPH momentum equation.
    #[serde(default)]
    pub artificial_viscosity: Option<crate::sph::ArtificialViscosity>,
    /// Monaghan–Gray artificial stress against the SPH tensile instability.
    #[serde(default)]
    pub artificial_stress: Option<crate::sph::ArtificialStress>,
    /// Mass-proportional damping dv/dt −= c v, c in 1/s.
    #[serde(default)]
    pub damping: Option<f64>,
    /// Hourglass control of SPH pairs (adjoint couplings only).
    #[serde(default)]
    pub hourglass: Option<crate::coupling::adjoint::Hourglass>,
}

/// SPH kernels by name.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KernelName {
    /// [`crate::kernel::CubicSpline`] (support radius = cell).
    #[default]
    CubicSpline,
    /// [`crate::kernel::WendlandC2`].
    WendlandC2,
}

/// MPM shape functions by name.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShapeFnName {
    /// Linear hats.
    Linear,
    /// uGIMP.
    #[default]
    Gimp,
}

/// Numerics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NumericsSpec {
    /// SPH kernel.
    #[serde(default)]
    pub kernel: KernelName,
    /// MPM shape function.
    #[serde(default)]
    pub shape_function: ShapeFnName,
    /// Time integrator.
    #[serde(default = "default_integrator")]
    pub integrator: IntegratorKind,
    /// Coupling: `consistent` (default), `paper`, `blended`, `uncoupled`.
    #[serde(default = "default_coupling")]
    pub coupling: String,
    /// Courant number of the automatic time step (ignored if `dt` is given).
    #[serde(default = "default_courant")]
    pub courant: f64,
    /// A fixed time step (s), refused if above the stability limit.
    #[serde(default)]
    pub dt: Option<f64>,
    /// Grid nodes lighter than this fraction of the lightest particle's mass
    /// get no acceleration (their force is dropped, and with it a little
    /// momentum). Zero (the default) drops nothing. Needed only by linear
    /// hats with the one-transfer `symplectic-euler` step where points cross
    /// cells: a node a point has just reached has mass m S and force ∝ m/h,
    /// so its kicked velocity grows like 1/S and the strain rate with it
    /// (the "cell crossing" hard case: in 2-D, 1e-3 stops the blow-up and
    /// 5e-2 brings the noise down to the predictor–corrector's).
    #[serde(default)]
    pub node_mass_cutoff: f64,
    /// How the grid forms nodal velocities: `mass_weighted` (default) or
    /// `least_squares` (exact for linear fields at free surfaces; see
    /// [`crate::mpm::least_squares`]).
    #[serde(default)]
    pub nodal_velocity: NodalRule,
}

fn default_integrator() -> IntegratorKind {
    IntegratorKind::PredictorCorrector
}
fn default_coupling() -> String {
    "consistent".into()
}
fn default_courant() -> f64 {
    0.2
}

impl Default for NumericsSpec {
    fn default() -> Self {
        Self {
            kernel: KernelName::default(),
            shape_function: ShapeFnName::default(),
            integrator: default_integrator(),
            coupling: default_coupling(),
            courant: default_courant(),
            dt: None,
            node_mass_cutoff: 0.0,
            nodal_velocity: NodalRule::MassWeighted,
        }
    }
}

/// How long to run: an end time or a step count (exactly one).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Simulated time to reach (s).
    #[serde(default)]
    pub end_time: Option<f64>,
    /// Steps to take.
    #[serde(default)]
    pub steps: Option<u64>,
}

impl RunSpec {
    /// Steps the run takes at time step `dt`: `steps`, or enough to reach
    /// `end_time` (the last step may pass it by less than one step).
    pub fn total_steps(&self, dt: f64) -> u64 {
        match (self.steps, self.end_time) {
            (Some(n), _) => n,
            (None, Some(t)) => (t / dt - 1e-9).ceil().max(1.0) as u64,
            (None, None) => 0,
        }
    }
}

/// What a run writes.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Write a VTK frame every this many steps (and the last one); none if absent.
    #[serde(default)]
    pub vtk_every: Option<u64>,
    /// Write a PNG map of the final von Mises stress (2-D).
    #[serde(default)]
    pub von_mises_png: bool,
    /// Values sampled along lines at the end of the run, one CSV each.
    #[serde(default)]
    pub probe: Vec<ProbeSpec>,
}

/// A line of sample points from `from` to `to`; at each, the particle
/// nearest to it (by current position) gives the fields, and the CSV says
/// which particle and how far it was.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeSpec {
    /// File name stem: `probe_<name>.csv`.
    pub name: String,
    /// Start of the line (m).
    pub from: Vec<f64>,
    /// End of the line (m).
    pub to: Vec<f64>,
    /// Sample points, ends included (at least 2).
    pub points: usize,
    /// Fields: `stress_ij`, `strain_ij`, `velocity_i`, `displacement_i` (i, j
    /// among x, y, z), `von_mises`, `density`, `scheme` (0 SPH, 1 MPM).
    pub fields: Vec<String>,
}

/// What a probe field reads from a particle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProbeField {
    /// A stress component.
    Stress(usize, usize),
    /// A strain component.
    Strain(usize, usize),
    /// A velocity component.
    Velocity(usize),
    /// A displacement component (from the initial position).
    Displacement(usize),
    /// von Mises stress.
    VonMises,
    /// Density.
    Density,
    /// Scheme (0 SPH, 1 MPM).
    Scheme,
}

impl ProbeField {
    /// Parse a field name for dimension `d`.
    pub fn parse(name: &str, d: usize) -> Option<Self> {
        let axis = |c: char| {
            match c {
                'x' => Some(0),
                'y' => Some(1),
                'z' => Some(2),
                _ => None,
            }
            .filter(|&a| a < d)
        };
        let pair = |s: &str| {
            let mut c = s.chars();
            match (c.next(), c.next(), c.next()) {
                (Some(a), Some(b), None) => Some((axis(a)?, axis(b)?)),
                _ => None,
            }
        };
        let one = |s: &str| {
            let mut c = s.chars();
            match (c.next(), c.next()) {
                (Some(a), None) => axis(a),
                _ => None,
            }
        };
        match name {
            "von_mises" => Some(ProbeField::VonMises),
            "density" => Some(ProbeField::Density),
            "scheme" => Some(ProbeField::Scheme),
            _ => {
                let (kind, comp) = name.rsplit_once('_')?;
                match kind {
                    "stress" => pair(comp).map(|(i, j)| ProbeField::Stress(i, j)),
                    "strain" => pair(comp).map(|(i, j)| ProbeField::Strain(i, j)),
                    "velocity" => one(comp).map(ProbeField::Velocity),
                    "displacement" => one(comp).map(ProbeField::Displacement),
                    _ => None,
                }
            }
        }
    }
}

impl Scene {
    /// Parse a scene from TOML text; `file` names it in errors, which give
    /// the line and column of the offending key or value.
    pub fn from_toml(text: &str, file: &str) -> Result<Self, Error> {
        let scene = Self::parse(text, file)?;
        scene.validate().map_err(|e| located(e, text, file))?;
        Ok(scene)
    }

    /// Parse without validating (building validates).
    fn parse(text: &str, file: &str) -> Result<Self, Error> {
        toml::from_str(text).map_err(|e| {
            let (line, col) = e.span().map(|s| line_col(text, s.start)).unwrap_or((0, 0));
            Error::Scene { file: file.into(), line, column: col, message: e.message().to_string() }
        })
    }

    /// Read, parse and build a scene file; an error found only when building
    /// (a selection that selects nothing, overlapping bodies, a body off the
    /// grid, a time step above the limit) is located in the file too.
    pub fn build_file(path: &std::path::Path) -> Result<(Self, Box<dyn Runner>), Error> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
        let file = path.display().to_string();
        // Validated once, by the build.
        let scene = Self::parse(&text, &file)?;
        let runner = scene.build().map_err(|e| located(e, &text, &file))?;
        Ok((scene, runner))
    }

    /// Read and parse a scene file.
    pub fn from_file(path: &std::path::Path) -> Result<Self, Error> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// The scene as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scene always serialises")
    }

    /// Check everything that can be checked without building: ranges of
    /// numbers, names, dimensions of lists. Errors name the field.
    pub fn validate(&self) -> Result<(), Error> {
        if !(1..=3).contains(&self.dimension) {
            return Err(Error::invalid("dimension", format!("must be 1, 2 or 3, got {}", self.dimension)));
        }
        let d = self.dimension;
        positive("grid.cell", self.grid.cell)?;
        match (&self.grid.lo, &self.grid.hi, self.grid.pad_cells) {
            (Some(lo), Some(hi), None) => {
                coords("grid.lo", lo, d)?;
                coords("grid.hi", hi, d)?;
            }
            (None, None, pad) => {
                if let Some(p) = pad
                    && !(p >= 0.0 && p.is_finite())
                {
                    return Err(Error::invalid("grid.pad_cells", format!("must be non-negative, got {p}")));
                }
            }
            _ => return Err(Error::invalid("grid", "give `lo` and `hi`, or neither (and optionally `pad_cells`)")),
        }
        if self.materials.is_empty() {
            return Err(Error::invalid("materials", "define at least one material"));
        }
        for (name, m) in &self.materials {
            let p = format!("materials.{name}");
            positive(&format!("{p}.density"), m.density())?;
            let (young, poisson, idealisation) = match m {
                MaterialSpec::LinearElastic { young, poisson, idealisation, .. } => (young, poisson, idealisation),
                MaterialSpec::J2Plastic { young, poisson, idealisation, .. }
                | MaterialSpec::DruckerPrager { young, poisson, idealisation, .. } => {
                    // The model's constructor is where its constants are checked.
                    let probe = probe_elastic(*idealisation);
                    let checked = match m.j2_plastic(probe) {
                        Some(j2) => j2.map(|_| ()),
                        None => m.drucker_prager(probe).expect("a Drucker–Prager material").map(|_| ()),
                    };
                    checked.map_err(|e| e.rebase("material", &p))?;
                    (young, poisson, idealisation)
                }
                MaterialSpec::Custom { params, .. } => {
                    if let Some((k, v)) = params.iter().find(|(_, v)| !v.is_finite()) {
                        return Err(Error::invalid(format!("{p}.params.{k}"), format!("must be finite, got {v}")));
                    }
                    continue;
                }
            };
            positive(&format!("{p}.young"), *young)?;
            if !(*poisson > -1.0 && *poisson < 0.5) {
                return Err(Error::invalid(format!("{p}.poisson"), format!("must lie in (-1, 0.5), got {poisson}")));
            }
            let allowed: &[Idealisation] = match d {
                1 => &[Idealisation::Bar],
                2 => &[Idealisation::PlaneStrain, Idealisation::PlaneStress],
                _ => &[Idealisation::Solid],
            };
            if let Some(i) = idealisation
                && !allowed.contains(i)
            {
                return Err(Error::invalid(
                    format!("{p}.idealisation"),
                    format!("{i:?} is not a {d}-D idealisation (allowed: {allowed:?})"),
                ));
            }
        }
        if self.bodies.is_empty() {
            return Err(Error::invalid("bodies", "define at least one body"));
        }
        for (i, b) in self.bodies.iter().enumerate() {
            if !self.materials.contains_key(&b.material) {
                let names: Vec<&String> = self.materials.keys().collect();
                return Err(Error::invalid(
                    format!("bodies[{i}].material"),
                    format!("unknown material `{}` (defined: {names:?})", b.material),
                ));
            }
            positive(&format!("bodies[{i}].spacing"), b.spacing)?;
            // The cell is also the SPH support radius: neighbours per particle
            // grow as (cell/spacing)^D, and below one spacing there are none.
            let ratio = self.grid.cell / b.spacing;
            if !(1.0 - 1e-9..=MAX_SPACINGS_PER_CELL).contains(&ratio) {
                return Err(Error::invalid(
                    format!("bodies[{i}].spacing"),
                    format!(
                        "the grid cell ({} m, also the SPH support radius) spans {ratio:.3} spacings of {} m; it must span 1 to {MAX_SPACINGS_PER_CELL} (2 is the usual choice)",
                        self.grid.cell, b.spacing
                    ),
                ));
            }
        }
        positive("numerics.courant", self.numerics.courant)?;
        if let Some(dt) = self.numerics.dt {
            positive("numerics.dt", dt)?;
        }
        if self.retype && self.regions.is_empty() {
            return Err(Error::invalid(
                "retype",
                "re-typing assigns the scheme of the region a particle is in: name at least one region",
            ));
        }
        if !(0.0..1.0).contains(&self.numerics.node_mass_cutoff) {
            return Err(Error::invalid(
                "numerics.node_mass_cutoff",
                format!("must be a fraction of a particle's mass in [0, 1), got {}", self.numerics.node_mass_cutoff),
            ));
        }
        let selection = |path: String, s: &SelectSpec| -> Result<(), Error> {
            match s {
                SelectSpec::Layers { layers } if layers.axis >= d => Err(Error::invalid(
                    format!("{path}.layers.axis"),
                    format!("must be below {d}, got {}", layers.axis),
                )),
                SelectSpec::Layers { layers } if layers.count == 0 => {
                    Err(Error::invalid(format!("{path}.layers.count"), "must be at least 1"))
                }
                _ => Ok(()),
            }
        };
        for (i, t) in self.traction.iter().enumerate() {
            selection(format!("traction[{i}].where"), &t.select)?;
            coords(&format!("traction[{i}].normal"), &t.normal, d)?;
            finite(&format!("traction[{i}].stress"), t.stress)?;
            ramp(&format!("traction[{i}].ramp"), &t.ramp)?;
        }
        for (i, l) in self.layer_stress.iter().enumerate() {
            selection(format!("layer_stress[{i}].where"), &l.select)?;
            if l.stress.len() != d || l.stress.iter().any(|r| r.len() != d) {
                return Err(Error::invalid(
                    format!("layer_stress[{i}].stress"),
                    format!("must be {d} rows of {d} numbers"),
                ));
            }
            for row in &l.stress {
                coords(&format!("layer_stress[{i}].stress"), row, d)?;
            }
            ramp(&format!("layer_stress[{i}].ramp"), &l.ramp)?;
        }
        for (i, v) in self.particle_velocity.iter().enumerate() {
            selection(format!("particle_velocity[{i}].where"), &v.select)?;
            coords(&format!("particle_velocity[{i}].velocity"), &v.velocity, d)?;
            ramp(&format!("particle_velocity[{i}].ramp"), &v.ramp)?;
        }
        for (i, v) in self.initial_velocity.iter().enumerate() {
            if let Some(sel) = &v.select {
                selection(format!("initial_velocity[{i}].where"), sel)?;
            }
            coords(&format!("initial_velocity[{i}].velocity"), &v.velocity, d)?;
            if let Some(s) = &v.sine {
                if s.axis >= d {
                    return Err(Error::invalid(
                        format!("initial_velocity[{i}].sine.axis"),
                        format!("must be below {d}, got {}", s.axis),
                    ));
                }
                if !(s.wavenumber.is_finite() && s.phase.is_finite()) {
                    return Err(Error::invalid(
                        format!("initial_velocity[{i}].sine"),
                        "wavenumber and phase must be finite",
                    ));
                }
            }
        }
        for (i, n) in self.node_velocity.iter().enumerate() {
            finite(&format!("node_velocity[{i}].value"), n.value)?;
            if n.axis >= d {
                return Err(Error::invalid(
                    format!("node_velocity[{i}].axis"),
                    format!("must be below {d}, got {}", n.axis),
                ));
            }
        }
        if let Some(g) = &self.effects.gravity {
            coords("effects.gravity", g, d)?;
        }
        if let Some(av) = &self.effects.artificial_viscosity {
            non_negative("effects.artificial_viscosity.alpha", av.alpha)?;
            non_negative("effects.artificial_viscosity.beta", av.beta)?;
            positive("effects.artificial_viscosity.eps", av.eps)?;
        }
        if let Some(a) = &self.effects.artificial_stress {
            non_negative("effects.artificial_stress.epsilon", a.epsilon)?;
            if !(1..=16).contains(&a.exponent) {
                return Err(Error::invalid(
                    "effects.artificial_stress.exponent",
                    format!("must lie in 1..=16 (4 is usual), got {}", a.exponent),
                ));
            }
        }
        if let Some(h) = &self.effects.hourglass {
            non_negative("effects.hourglass.coefficient", h.coefficient)?;
            non_negative("effects.hourglass.stiffness", h.stiffness)?;
        }
        if let Some(c) = self.effects.damping
            && !(c >= 0.0 && c.is_finite())
        {
            return Err(Error::invalid("effects.damping", format!("must be non-negative, got {c}")));
        }
        match (self.run.end_time, self.run.steps) {
            (Some(t), None) => positive("run.end_time", t)?,
            (None, Some(0)) => return Err(Error::invalid("run.steps", "must be at least 1")),
            (None, Some(_)) => {}
            _ => return Err(Error::invalid("run", "give exactly one of `end_time` and `steps`")),
        }
        for (i, p) in self.output.probe.iter().enumerate() {
            let path = format!("output.probe[{i}]");
            coords(&format!("{path}.from"), &p.from, d)?;
            coords(&format!("{path}.to"), &p.to, d)?;
            if p.points < 2 {
                return Err(Error::invalid(format!("{path}.points"), "needs at least 2 points"));
            }
            if p.name.is_empty() || !p.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
                return Err(Error::invalid(format!("{path}.name"), "letters, digits, `_` and `-` only"));
            }
            if let Some(f) = p.fields.iter().find(|f| ProbeField::parse(f, d).is_none()) {
                return Err(Error::invalid(
                    format!("{path}.fields"),
                    format!(
                        "unknown field `{f}` in {d}-D (allowed: stress_ij, strain_ij, velocity_i, displacement_i with i, j among the first {d} of x, y, z; von_mises, density, scheme)"
                    ),
                ));
            }
        }
        if self.output.vtk_every == Some(0) {
            return Err(Error::invalid("output.vtk_every", "must be at least 1"));
        }
        Ok(())
    }

    /// The same scene at `factor` times the resolution: every body's spacing
    /// and the cell divided by `factor` (a grid given by `lo` and `hi` keeps
    /// them; one given by padding follows). Selections by layers, physical
    /// times and loads are unchanged, so the refined scene is the same problem.
    /// A fixed `numerics.dt` is divided by `factor` too: it was chosen for the
    /// coarser cell, and the stability limit scales with it (a Courant
    /// number needs nothing).
    pub fn refined(mut self, factor: f64) -> Self {
        self.grid.cell /= factor;
        for b in &mut self.bodies {
            b.spacing /= factor;
        }
        if let Some(dt) = &mut self.numerics.dt {
            *dt /= factor;
        }
        self
    }

    /// For each body, an upper bound on its particles (the lattice cells of
    /// its bounding box), without filling it: what a run would cost, cheaply.
    pub fn particle_bounds(&self) -> Result<Vec<f64>, Error> {
        self.validate()?;
        match self.dimension {
            1 => runner::particle_bounds::<1>(self),
            2 => runner::particle_bounds::<2>(self),
            _ => runner::particle_bounds::<3>(self),
        }
    }

    /// Build the simulation the scene describes (validating it first).
    pub fn build(&self) -> Result<Box<dyn Runner>, Error> {
        runner::build(self, &BuiltinMaterials)
    }

    /// Build with the `custom` materials resolved by `library` (a downstream
    /// crate's own constitutive laws); otherwise as [`Scene::build`].
    pub fn build_with(&self, library: &impl MaterialLibrary) -> Result<Box<dyn Runner>, Error> {
        runner::build(self, library)
    }
}

fn positive(path: &str, v: f64) -> Result<(), Error> {
    if v > 0.0 && v.is_finite() { Ok(()) } else { Err(Error::invalid(path, format!("must be positive, got {v}"))) }
}

fn finite(path: &str, v: f64) -> Result<(), Error> {
    if v.is_finite() { Ok(()) } else { Err(Error::invalid(path, format!("must be finite, got {v}"))) }
}

fn non_negative(path: &str, v: f64) -> Result<(), Error> {
    if v >= 0.0 && v.is_finite() { Ok(()) } else { Err(Error::invalid(path, format!("must be non-negative, got {v}"))) }
}

fn coords(path: &str, v: &[f64], d: usize) -> Result<(), Error> {
    if v.len() != d {
        return Err(Error::invalid(path, format!("needs {d} numbers (the scene's dimension), got {}", v.len())));
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(Error::invalid(path, "every number must be finite"));
    }
    Ok(())
}

fn ramp(path: &str, r: &RampSpec) -> Result<(), Error> {
    if !(r.rise >= 0.0 && r.rise.is_finite()) {
        return Err(Error::invalid(format!("{path}.rise"), format!("must be non-negative, got {}", r.rise)));
    }
    if let Some(h) = r.hold
        && !(h >= 0.0 && h.is_finite())
    {
        return Err(Error::invalid(format!("{path}.hold"), format!("must be non-negative, got {h}")));
    }
    Ok(())
}

/// 1-based line and column of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Where a validated field sits in the text: the span of the deepest part of
/// its path that toml can find (a table, an array element, a key).
/// A parameter error, placed at its field in the file.
fn located(e: Error, text: &str, file: &str) -> Error {
    match e {
        Error::InvalidParameter { path, reason } => {
            let (line, column) = locate(text, &path);
            Error::Scene { file: file.into(), line, column, message: format!("`{path}`: {reason}") }
        }
        other => other,
    }
}

fn locate(text: &str, path: &str) -> (usize, usize) {
    use toml::de::{DeTable, DeValue};
    let Ok(root) = DeTable::parse(text) else { return (0, 0) };
    let mut span = None;
    let mut table: Option<&DeTable<'_>> = Some(root.get_ref());
    for part in path.split('.') {
        let (key, index) = match part.find('[') {
            Some(b) => (&part[..b], part[b + 1..part.len().saturating_sub(1)].parse::<usize>().ok()),
            None => (part, None),
        };
        let Some(t) = table else { break };
        let Some((k, v)) = t.iter().find(|(k, _)| k.get_ref().as_ref() == key) else { break };
        span = Some(k.span());
        let mut cur = v.get_ref();
        if let Some(i) = index {
            match cur {
                DeValue::Array(a) if i < a.len() => {
                    span = Some(a[i].span());
                    cur = a[i].get_ref();
                }
                _ => break,
            }
        }
        table = match cur {
            DeValue::Table(t) => Some(t),
            _ => None,
        };
    }
    span.map_or((0, 0), |s| line_col(text, s.start))
}

#[cfg(test)]
#[cfg(feature = "cli")]
mod tests;
