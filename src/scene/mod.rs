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

mod build;
pub mod execute;
mod expression;
pub mod geometry;
mod library;
mod runner;
mod spec;
mod validate;

pub use build::{MAX_STEPS, MemoryEstimate, simulation, simulation_with};
pub use execute::{RunOptions, RunSummary, execute};
pub use geometry::{ShapeSpec, Solid};
pub use library::{BuiltinMaterials, MaterialLibrary, NewBody};
pub use runner::{MAX_GRID_NODES, MAX_PARTICLES, Runner, StepReport, runner};
pub use spec::*;

use crate::error::Error;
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
    /// Viscous boundaries: faces through which waves leave.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub viscous_boundary: Vec<ViscousBoundarySpec>,
    /// Prescribed nodal velocity components.
    #[serde(default)]
    pub node_velocity: Vec<NodeVelocitySpec>,
    /// Initial velocities (summed, then overridden by the prescribed ones).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub initial_velocity: Vec<InitialVelocitySpec>,
    /// Initial stresses (summed).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub initial_stress: Vec<InitialStressSpec>,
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
pub(super) fn yes() -> bool {
    true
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
            let at = e.span().map_or(0, |s| s.start);
            let (line, col) = line_col(text, at);
            let message = number_expected(e.message(), text, line)
                .unwrap_or_else(|| format!("`{}`: {}", field_at(text, line), e.message().trim()));
            Error::Scene { file: file.into(), line, column: col, message }
        })
    }

    /// Read, parse and build a scene file; an error found only when building
    /// (a selection that selects nothing, overlapping bodies, a body off the
    /// grid, a time step above the limit) is located in the file too.
    pub fn build_file(path: &std::path::Path) -> Result<(Self, Box<dyn Runner>), Error> {
        let text = read_text(path)?;
        let file = path.display().to_string();
        // Validated once, by the build.
        let scene = Self::parse(&text, &file)?;
        let runner = scene.build().map_err(|e| located(e, &text, &file))?;
        Ok((scene, runner))
    }

    /// Read and parse a scene file.
    pub fn from_file(path: &std::path::Path) -> Result<Self, Error> {
        let text = read_text(path)?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// The scene as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scene always serialises")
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
            1 => build::particle_bounds::<1>(self),
            2 => build::particle_bounds::<2>(self),
            _ => build::particle_bounds::<3>(self),
        }
    }

    /// The memory a run of the scene needs, estimated from its bodies'
    /// bounding boxes and its grid before anything is allocated; building
    /// refuses a scene whose estimate is above the memory the machine has
    /// available.
    pub fn memory_estimate(&self) -> Result<MemoryEstimate, Error> {
        self.validate()?;
        match self.dimension {
            1 => build::memory_estimate::<1>(self),
            2 => build::memory_estimate::<2>(self),
            _ => build::memory_estimate::<3>(self),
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

/// Largest scene file read (bytes): scenes are a few kilobytes, and a
/// device or a mistaken path must not be read without bound.
pub const MAX_SCENE_BYTES: u64 = 1 << 24;

/// The text of a scene file, at most [`MAX_SCENE_BYTES`] of UTF-8.
fn read_text(path: &std::path::Path) -> Result<String, Error> {
    use std::io::Read;
    let io = |source| Error::Io { path: path.to_path_buf(), source };
    let mut bytes = Vec::new();
    std::fs::File::open(path).map_err(io)?.take(MAX_SCENE_BYTES + 1).read_to_end(&mut bytes).map_err(io)?;
    let file = path.display().to_string();
    if bytes.len() as u64 > MAX_SCENE_BYTES {
        return Err(Error::Scene {
            file,
            line: 0,
            column: 0,
            message: format!("larger than a scene may be ({MAX_SCENE_BYTES} bytes)"),
        });
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let valid = std::str::from_utf8(&e.as_bytes()[..at]).unwrap_or("");
        let (line, column) = line_col(valid, at);
        let field = field_at(valid, line);
        Error::Scene { file, line, column, message: format!("`{field}`: not UTF-8 text (byte {at})") }
    })
}

/// 1-based line and column of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// The field at `line`: the table header above it (with the index of each
/// array of tables it is in: `bodies[1].shape`) and the key on the line;
/// `(top level)` above every header and key.
fn field_at(text: &str, line: usize) -> String {
    let field = header_and_key(text, line);
    if field.is_empty() { "(top level)".into() } else { field }
}

fn header_and_key(text: &str, line: usize) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let upto = &lines[..line.min(lines.len())];
    let header = |l: &str| -> Option<(bool, String)> {
        let l = l.trim();
        let array = l.starts_with("[[");
        let name = l.strip_prefix('[')?.trim_start_matches('[').split(']').next()?.trim();
        Some((array, name.split('.').map(str::trim).collect::<Vec<_>>().join(".")))
    };
    let Some(at) = upto.iter().rposition(|l| header(l).is_some()) else {
        return key_of(lines.get(line.wrapping_sub(1)).copied()).unwrap_or_default();
    };
    let (_, name) = header(upto[at]).expect("a header");
    // Each prefix that is an array of tables gets the index of its element:
    // the `[[prefix]]` headers since the last header of the array it is in.
    let parts: Vec<&str> = name.split('.').collect();
    let mut path = String::new();
    let mut since = 0;
    for k in 1..=parts.len() {
        let prefix = parts[..k].join(".");
        if !path.is_empty() {
            path.push('.');
        }
        path.push_str(parts[k - 1]);
        let elements: Vec<usize> =
            (since..=at).filter(|&i| header(upto[i]).is_some_and(|(arr, n)| arr && n == prefix)).collect();
        if let Some(&last) = elements.last() {
            path.push_str(&format!("[{}]", elements.len() - 1));
            since = last;
        }
    }
    match key_of(lines.get(line.wrapping_sub(1)).copied()) {
        Some(k) if line - 1 != at => format!("{path}.{k}"),
        _ => path,
    }
}

/// The key of a `key = value` line.
fn key_of(line: Option<&str>) -> Option<String> {
    let (k, _) = line?.split_once('=')?;
    let k = k.trim();
    (!k.is_empty() && !k.starts_with('[')).then(|| k.to_string())
}

/// toml's word for a value it cannot read as a number ("invalid float,
/// expected `nan`") made plain: the key on that line, and that a number is
/// expected there.
fn number_expected(message: &str, text: &str, line: usize) -> Option<String> {
    if !message.contains("float") {
        return None;
    }
    let (_, value) = text.lines().nth(line.checked_sub(1)?)?.split_once('=')?;
    let value = value.split('#').next().unwrap_or("").trim();
    Some(format!("`{}` needs a number (such as 0.1, 2e11 or -3), got `{value}`", field_at(text, line)))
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
