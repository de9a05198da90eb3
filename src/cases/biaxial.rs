//! Paper §6.1: biaxial (2-D) and triaxial (3-D) compression of a copper
//! square or cube, MPM on the outer shell, SPH inside, from one generic
//! function for every dimension.
//!
//! Analytic state: σ = −1 MPa·I everywhere, no shear; the normal strain is
//! (1 + ν)(1 − 2ν)σ/E = −4.0625e-6 in plane strain and (1 − 2ν)σ/E = −3.125e-6
//! in 3-D.

use crate::cases::bar::{DENSITY, Loading, YOUNG, add_layer_stress, embedded};
use crate::cases::block::{POISSON, copper};
use crate::coupling::Coupling;
use crate::error::Error;
use crate::integrate::IntegratorKind;
use crate::kernel::CubicSpline;
use crate::math::{Dim, Vector};
use crate::scene::{RampSpec, Scene, ShapeSpec, simulation};
use crate::shape::ShapeFn;
use crate::sim::Simulation;
use nalgebra::Const;

/// Applied compressive stress (Pa).
pub const LOAD: f64 = 1.0e6;

/// Geometry and resolution.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct BiaxialSpec {
    /// Edge length (m).
    pub size: f64,
    /// Cell width = SPH support (m).
    pub cell: f64,
    /// Particle spacing (m).
    pub spacing: f64,
    /// Thickness of the MPM shell (m).
    pub shell: f64,
    /// Mass-proportional damping coefficient, in units of 1/transit time.
    pub damping: f64,
}

impl BiaxialSpec {
    /// The paper's plate: 1 m, MPM on the outer 0.2 m, two particles per cell
    /// and axis, at a given cell width.
    pub fn paper(cell: f64) -> Self {
        Self { size: 1.0, cell, spacing: 0.5 * cell, shell: 0.2, damping: 0.5 }
    }
}

/// Analytic normal strain in the idealisation of dimension D.
pub fn strain_analytic<const D: usize>() -> f64 {
    let s = -LOAD / YOUNG;
    match D {
        1 => s,
        2 => (1.0 + POISSON) * (1.0 - 2.0 * POISSON) * s,
        _ => (1.0 - 2.0 * POISSON) * s,
    }
}

/// Time for a dilatational wave to cross the body (s).
pub fn transit_time(spec: &BiaxialSpec) -> f64 {
    let m = copper::<2>();
    spec.size / ((m.lambda + 2.0 * m.mu) / DENSITY).sqrt()
}

/// The 2-D case as a scene file (`scenes/biaxial_2d.toml`).
pub const SCENE_2D: &str = include_str!("../../scenes/biaxial_2d.toml");
/// The 3-D case as a scene file (`scenes/biaxial_3d.toml`).
pub const SCENE_3D: &str = include_str!("../../scenes/biaxial_3d.toml");

/// The case's scene for dimension D (2 or 3: `scenes/biaxial_2d.toml`,
/// `scenes/biaxial_3d.toml`) with the geometry, resolution and damping of
/// `spec`, the loading, integrator, ramp (in transits) and Courant number
/// given; a 1-D "biaxial" case is the bar (`scenes/bar_compression.toml`).
pub fn scene(
    dimension: usize,
    spec: &BiaxialSpec,
    integrator: IntegratorKind,
    loading: Loading,
    ramp_transits: f64,
    courant: f64,
) -> Result<Scene, Error> {
    let mut s = match dimension {
        2 => embedded(SCENE_2D, "scenes/biaxial_2d.toml")?,
        3 => embedded(SCENE_3D, "scenes/biaxial_3d.toml")?,
        d => return Err(Error::invalid("dimension", format!("the biaxial scenes are 2-D and 3-D, not {d}-D"))),
    };
    let d = s.dimension;
    s.grid.cell = spec.cell;
    s.bodies[0].spacing = spec.spacing;
    s.bodies[0].shape = ShapeSpec::Box { lo: vec![0.0; d], hi: vec![spec.size; d] };
    s.regions[0].shape = ShapeSpec::Box { lo: vec![spec.shell; d], hi: vec![spec.size - spec.shell; d] };
    s.effects.damping = Some(spec.damping / transit_time(spec));
    s.numerics.integrator = integrator;
    s.numerics.courant = courant;
    let ramp = RampSpec { rise: ramp_transits * transit_time(spec), hold: None };
    for t in &mut s.traction {
        t.ramp = ramp;
    }
    if loading == Loading::LayerStress {
        add_layer_stress(&mut s, spec.size, spec.spacing, -LOAD, ramp);
    }
    Ok(s)
}

/// Build the compressed body of [`scene`]: traction −1 MPa on the outer
/// face of every boundary particle layer (or the paper's stress on the two
/// outer layers plus the balancing traction), ramped over `ramp_transits`,
/// with damping `spec.damping`/T, and `coupling`.
pub fn build<const D: usize, S: ShapeFn<D>>(
    spec: &BiaxialSpec,
    shape: S,
    integrator: IntegratorKind,
    loading: Loading,
    coupling: Box<dyn Coupling>,
    ramp_transits: f64,
    courant: f64,
) -> Result<Simulation<D, CubicSpline, S>, Error>
where
    Const<D>: Dim<D>,
{
    let mut sim = simulation(&scene(D, spec, integrator, loading, ramp_transits, courant)?, CubicSpline, shape)?;
    sim.set_coupling(coupling);
    Ok(sim)
}

/// Errors along the centre lines.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct BiaxialResult {
    /// Largest |σ_dd / (−1 MPa) − 1| over the normal components of every
    /// particle on the centre lines.
    pub max_stress_error_rel: f64,
    /// Largest |σ_ij| (i ≠ j) on the centre lines, over 1 MPa.
    pub max_shear_rel: f64,
    /// Largest |ε_dd / ε_analytic − 1| on the centre lines (particles with a
    /// prescribed stress excluded).
    pub strain_error_rel: f64,
    /// Particles on the centre lines.
    pub line_particles: usize,
}

/// Particles on the centre lines: for each axis, the particles whose other
/// coordinates are nearest the centre (the rows straddling it).
pub fn centre_lines<const D: usize>(x: &[Vector<D>], spec: &BiaxialSpec) -> Vec<usize> {
    let c = 0.5 * spec.size;
    let near = |v: f64| (v - c).abs() < 0.5 * spec.spacing + 1e-9 * spec.size;
    (0..x.len()).filter(|&p| (0..D).filter(|&d| !near(x[p][d])).count() <= 1).collect()
}

/// Measure the centre-line errors.
pub fn measure<const D: usize, S: ShapeFn<D>>(
    sim: &Simulation<D, CubicSpline, S>,
    spec: &BiaxialSpec,
) -> BiaxialResult {
    let st = sim.state();
    let ids = centre_lines(&st.x, spec);
    let eps = strain_analytic::<D>();
    // Particles whose stress is prescribed (the paper's loaded layers) carry no
    // meaningful integrated strain; their stress is still checked.
    let mut prescribed = vec![false; st.len()];
    for ls in &sim.model.bcs.layer_stress {
        for &p in &ls.particles {
            prescribed[p] = true;
        }
    }
    let (mut s, mut sh, mut e) = (0.0f64, 0.0f64, 0.0f64);
    for &p in &ids {
        for i in 0..D {
            s = s.max((st.stress[p][(i, i)] / -LOAD - 1.0).abs());
            if !prescribed[p] {
                e = e.max((st.strain[p][(i, i)] / eps - 1.0).abs());
            }
            for j in 0..D {
                if i != j {
                    sh = sh.max(st.stress[p][(i, j)].abs() / LOAD);
                }
            }
        }
    }
    BiaxialResult { max_stress_error_rel: s, max_shear_rel: sh, strain_error_rel: e, line_particles: ids.len() }
}

/// Run for `transits` wave transits and measure.
pub fn run<const D: usize, S: ShapeFn<D>>(
    sim: &mut Simulation<D, CubicSpline, S>,
    spec: &BiaxialSpec,
    transits: f64,
) -> Result<BiaxialResult, Error> {
    let steps = (transits * transit_time(spec) / sim.dt()).ceil() as u64;
    sim.run(steps, |_| {})?;
    Ok(measure(sim, spec))
}
