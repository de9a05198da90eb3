//! The parts of a scene: what each table of a scene file holds.

use super::geometry::ShapeSpec;
use super::yes;
use crate::error::Error;
use crate::integrate::IntegratorKind;
use crate::mpm::{NodalRule, VelocityTransfer};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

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
#[derive(Clone, Debug, PartialEq, Serialize)]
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

/// Read as `layers` when the table has that key and as a shape otherwise,
/// so that an error is the one of the form meant (a missing `count`, an
/// unknown shape), not serde's "no variant of the untagged enum matched".
impl<'de> Deserialize<'de> for SelectSpec {
    fn deserialize<De: serde::Deserializer<'de>>(d: De) -> Result<Self, De::Error> {
        use serde::de::Error as _;
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Layers {
            layers: LayersSpec,
        }
        let value = toml::Value::deserialize(d)?;
        let is_layers = value.as_table().is_some_and(|t| t.contains_key("layers"));
        if is_layers {
            Layers::deserialize(value)
                .map(|l| SelectSpec::Layers { layers: l.layers })
                .map_err(|e| De::Error::custom(format!("{{ layers = {{ axis, side, count }} }}: {}", with_keys(&e))))
        } else {
            ShapeSpec::deserialize(value).map(SelectSpec::Shape).map_err(|e| {
                De::Error::custom(format!(
                    "a shape ({{ box = .. }}, {{ ball = .. }}, ..) or {{ layers = .. }}: {}",
                    with_keys(&e)
                ))
            })
        }
    }
}

/// An error of reading from a value, with the keys it lies under.
fn with_keys(e: &toml::de::Error) -> String {
    e.to_string().trim().replace('\n', " ")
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
        /// How the stress turns with the body (`small_strain` unless named).
        #[serde(default, skip_serializing_if = "StressRate::is_small_strain")]
        stress_rate: StressRate,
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
        /// How the stress turns with the body (`small_strain` unless named).
        #[serde(default, skip_serializing_if = "StressRate::is_small_strain")]
        stress_rate: StressRate,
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
        /// How the stress turns with the body (`small_strain` unless named).
        #[serde(default, skip_serializing_if = "StressRate::is_small_strain")]
        stress_rate: StressRate,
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
    /// own law), looked up by `name` in the [`MaterialLibrary`](super::MaterialLibrary) given to
    /// [`Scene::build_with`](super::Scene::build_with); `mpmsph` itself knows none.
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

    /// The stress rate of an elastic or plastic material (`None` for a
    /// custom one, whose law is its own).
    pub fn stress_rate(&self) -> Option<StressRate> {
        match self {
            MaterialSpec::LinearElastic { stress_rate, .. }
            | MaterialSpec::J2Plastic { stress_rate, .. }
            | MaterialSpec::DruckerPrager { stress_rate, .. } => Some(*stress_rate),
            MaterialSpec::Custom { .. } => None,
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
pub(super) fn probe_elastic(idealisation: Option<Idealisation>) -> crate::material::LinearElastic {
    let probe = match idealisation {
        Some(Idealisation::PlaneStress) => crate::material::LinearElastic::plane_stress(1.0, 0.0),
        _ => crate::material::LinearElastic::solid(1.0, 0.0),
    };
    probe.expect("unit constants are valid")
}

/// How a material's stress follows the body's rotation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StressRate {
    /// σ̇ from the stretching alone: right while rotations stay small; a
    /// stressed body that turns keeps its stress fixed in space.
    #[default]
    SmallStrain,
    /// The Jaumann rate σ̇ = C : D + Wσ − σW ([`crate::material::Jaumann`]):
    /// a stressed body that turns carries its stress with it.
    Jaumann,
}

impl StressRate {
    fn is_small_strain(&self) -> bool {
        *self == StressRate::SmallStrain
    }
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
    /// [`geometry::fill`](super::geometry::fill)); `false` keeps whole cells whose centres are inside.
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
    #[serde(default)]
    pub stress: f64,
    /// Shear stress at full load (Pa): the traction's components along the
    /// face (the one along `normal` must be 0), e.g. a cantilever's tip load.
    #[serde(default)]
    pub shear: Option<Vec<f64>>,
    /// Time factor.
    #[serde(default)]
    pub ramp: RampSpec,
}

/// A viscous (Lysmer–Kuhlemeyer) boundary on the outer faces of the
/// particles in `select`: dashpots matched to their material let waves
/// leave through the face as into an unbounded body (a far field).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViscousBoundarySpec {
    /// The boundary's particles (the outermost layer).
    #[serde(rename = "where")]
    pub select: SelectSpec,
    /// Outward unit normal along a coordinate axis.
    pub normal: Vec<f64>,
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
    /// The components prescribed (0-based axes; all if absent): `[1]` holds
    /// y and lets x slide.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axes: Option<Vec<usize>>,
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
    /// Velocity, or its amplitude with `sine` (m/s); empty with `expression`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub velocity: Vec<f64>,
    /// A standing-wave profile.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sine: Option<SineSpec>,
    /// Instead of `velocity`: each component (m/s) as an expression of the
    /// initial position `x`, `y`, `z` (m), such as `["-2.0 * y", "2.0 * x"]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expression: Option<Vec<String>>,
}

/// A stress the particles start with (summed over the entries that select
/// a particle): uniform, or each component an expression of position.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialStressSpec {
    /// The particles (all if absent).
    #[serde(rename = "where", default, skip_serializing_if = "Option::is_none")]
    pub select: Option<SelectSpec>,
    /// The stress (D rows of D numbers, Pa, tension positive, symmetric);
    /// empty with `expression`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub stress: Vec<Vec<f64>>,
    /// Instead of `stress`: D rows of D expressions of `x`, `y`, `z` (m),
    /// giving Pa; the matrix must be symmetric where it is evaluated.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expression: Option<Vec<Vec<String>>>,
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
    /// Its value (m/s) at full ramp.
    #[serde(default)]
    pub value: f64,
    /// Time factor of the value (none: constant).
    #[serde(default)]
    pub ramp: RampSpec,
}

/// Effects a scene may name. Each one left out is not computed at all (the
/// SPH loop is compiled without the pair terms not named, and a stage whose
/// effect is absent is not run), except hourglass control, which SPH under
/// an adjoint coupling has unless the scene turns it off.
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
    /// Bulk viscosity of material points against the ringing of shock
    /// fronts (`{}` for the default coefficients).
    #[serde(default)]
    pub bulk_viscosity: Option<crate::mpm::BulkViscosity>,
    /// Mass-proportional damping dv/dt −= c v, c in 1/s.
    #[serde(default)]
    pub damping: Option<f64>,
    /// Graded absorbing layers inside faces of the bodies: damping that
    /// rises smoothly towards the face, so waves die in the layer.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub absorbing_layer: Vec<AbsorbingLayerSpec>,
    /// Hourglass control of SPH pairs (adjoint couplings only). Left out,
    /// an adjoint coupling applies its default to SPH particles; `false`
    /// turns it off.
    #[serde(default)]
    pub hourglass: Option<HourglassSpec>,
}

/// A graded absorbing layer ([`crate::effect::AbsorbingLayer`]): `width`
/// metres inside the bodies' face on `side` along `axis`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AbsorbingLayerSpec {
    /// The axis the face is normal to (0-based).
    pub axis: usize,
    /// Which face.
    pub side: Side,
    /// The layer's width (m); a few wavelengths of the waves to absorb.
    pub width: f64,
    /// The damping at the face (1/s); by default the one that damps the
    /// fastest wave to 1 % through the layer and back.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strength: Option<f64>,
}

/// `effects.hourglass`: `true` (the default, [`Hourglass::DEFAULT`]),
/// `false` (none), or `{ coefficient, stiffness }`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HourglassSpec {
    /// `true` or `false`.
    Default(bool),
    /// These coefficients.
    Custom(Hourglass),
}

use crate::coupling::adjoint::Hourglass;

impl Serialize for HourglassSpec {
    fn serialize<Se: serde::Serializer>(&self, s: Se) -> Result<Se::Ok, Se::Error> {
        match self {
            HourglassSpec::Default(on) => s.serialize_bool(*on),
            HourglassSpec::Custom(h) => h.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for HourglassSpec {
    fn deserialize<De: serde::Deserializer<'de>>(d: De) -> Result<Self, De::Error> {
        use serde::de::Error as _;
        match toml::Value::deserialize(d)? {
            toml::Value::Boolean(on) => Ok(HourglassSpec::Default(on)),
            v @ toml::Value::Table(_) => Hourglass::deserialize(v)
                .map(HourglassSpec::Custom)
                .map_err(|e| De::Error::custom(format!("{{ coefficient, stiffness }}: {}", with_keys(&e)))),
            other => Err(De::Error::custom(format!(
                "expected `true`, `false` or {{ coefficient, stiffness }}, got a {}",
                other.type_str()
            ))),
        }
    }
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

pub use crate::shape::ShapeFnName;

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
    /// How material points take their velocity from the grid: `flip`
    /// (default) or `apic`, the affine transfer that keeps angular momentum
    /// (B-spline shape functions, the symplectic Euler step; see
    /// [`crate::mpm::affine`]).
    #[serde(default, skip_serializing_if = "is_flip")]
    pub transfer: VelocityTransfer,
}

fn is_flip(t: &VelocityTransfer) -> bool {
    *t == VelocityTransfer::Flip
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
            transfer: VelocityTransfer::Flip,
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
    /// Values sampled along lines at the end of the run (or every few
    /// steps), one CSV each.
    #[serde(default)]
    pub probe: Vec<ProbeSpec>,
    /// Write `history.csv`: the body sums (energies, momentum, angular
    /// momentum) every this many steps and at the last one; none if absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub history_every: Option<u64>,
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
    /// Sample every this many steps (and at the last one) instead of only
    /// at the end: the CSV then starts with `step` and `time` columns.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub every: Option<u64>,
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
