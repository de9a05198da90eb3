//! Paper §6.1: biaxial (2-D) and triaxial (3-D) compression of a copper
//! square or cube, MPM on the outer shell, SPH inside, from one generic
//! function for every dimension.
//!
//! Analytic state: σ = −1 MPa·I everywhere, no shear; the normal strain is
//! (1 + ν)(1 − 2ν)σ/E = −4.0625e-6 in plane strain and (1 − 2ν)σ/E = −3.125e-6
//! in 3-D.

use crate::cases::bar::{DENSITY, Loading, YOUNG, add_layer_stress, embedded};
use crate::cases::block::{POISSON, copper};
use crate::coupling::CouplingPass;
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
    coupling: Box<dyn CouplingPass<D, CubicSpline, S>>,
    ramp_transits: f64,
    courant: f64,
) -> Result<Simulation<D, CubicSpline, S>, Error>
where
    Const<D>: Dim<D>,
{
    let mut sim = simulation(&scene(D, spec, integrator, loading, ramp_transits, courant)?, CubicSpline, shape)?;
    sim.set_coupling_pass(coupling);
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

/// The plastic 2-D case as a scene file (`scenes/biaxial_plastic_2d.toml`).
pub const PLASTIC_SCENE_2D: &str = include_str!("../../scenes/biaxial_plastic_2d.toml");

/// The plastic 2-D case's scene with its body made of `material` (`metal`,
/// J2, or `soil`, Drucker–Prager).
pub fn plastic_scene(material: &str) -> Result<Scene, Error> {
    let mut s = embedded(PLASTIC_SCENE_2D, "scenes/biaxial_plastic_2d.toml")?;
    if !s.materials.contains_key(material) {
        return Err(Error::invalid("material", format!("the plastic biaxial scene has no material `{material}`")));
    }
    s.bodies[0].material = material.into();
    Ok(s)
}

/// Closed form of a plane-strain square under equal biaxial compression p
/// (σ_xx = σ_yy = −p at rest), for the body's plastic law.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct PlasticReference {
    /// Out-of-plane stress σ_zz (Pa).
    pub stress_zz: f64,
    /// In-plane normal strain ε_xx = ε_yy.
    pub strain: f64,
    /// Plastic ε_zz.
    pub plastic_zz: f64,
}

/// The closed form for the scene's body material under its traction p: the
/// stress is −p in the plane, and ε_zz = 0 makes σ_zz = −2νp − E ε^p_zz. The
/// flow is out of the plane and deviatoric (J2; Drucker–Prager with ψ = 0),
/// ε^p_xx = ε^p_yy = −ε^p_zz/2, and with linear hardening the yield
/// condition is linear in ε^p_zz: ε^p_zz = f_el / (E + H) for J2 (f_el =
/// p(1 − 2ν) − σ_y) and f_el / (E(1/√3 + η/3) + √3ξ²H) for Drucker–Prager
/// (f_el = (1/√3 + η/3) σ_zz,el + p(1/√3 − 2η/3) − ξc). Zero if f_el ≤ 0.
pub fn plastic_reference(scene: &Scene) -> Result<PlasticReference, Error> {
    use crate::scene::MaterialSpec;
    let p = -scene.traction[0].stress;
    let sqrt3 = 3f64.sqrt();
    let (young, poisson, plastic_zz) = match &scene.materials[&scene.bodies[0].material] {
        MaterialSpec::J2Plastic { young, poisson, yield_stress, hardening, .. } => {
            let f_el = p * (1.0 - 2.0 * poisson) - yield_stress;
            (*young, *poisson, f_el.max(0.0) / (young + hardening))
        }
        MaterialSpec::DruckerPrager {
            young, poisson, cohesion, friction_angle, dilatancy_angle, hardening, ..
        } => {
            if *dilatancy_angle != 0.0 {
                return Err(Error::invalid("dilatancy_angle", "the closed form is for ψ = 0 (deviatoric flow)"));
            }
            let el = crate::material::LinearElastic::plane_strain(*young, *poisson)?;
            let m = crate::material::DruckerPrager::new(el, *cohesion, *friction_angle, 0.0, *hardening)?;
            let a = 1.0 / sqrt3 + m.eta / 3.0;
            let f_el = a * (-2.0 * poisson * p) + p * (1.0 / sqrt3 - 2.0 * m.eta / 3.0) - m.xi * cohesion;
            (*young, *poisson, f_el.max(0.0) / (young * a + sqrt3 * m.xi * m.xi * hardening))
        }
        _ => {
            return Err(Error::invalid(
                "materials",
                "the plastic biaxial case needs a j2_plastic or drucker_prager body",
            ));
        }
    };
    let stress_zz = -2.0 * poisson * p - young * plastic_zz;
    let strain = (-p - poisson * (-p + stress_zz)) / young - 0.5 * plastic_zz;
    Ok(PlasticReference { stress_zz, strain, plastic_zz })
}

/// Errors of a settled plastic square along its centre lines.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct PlasticResult {
    /// The elastic part of [`BiaxialResult`] (in-plane stress, shear); its
    /// strain error is against the elastic strain, so not used.
    pub elastic: BiaxialResult,
    /// Largest |σ_zz / σ_zz,ref − 1| on the centre lines.
    pub stress_zz_error_rel: f64,
    /// Largest |ε_dd / ε_ref − 1| on the centre lines.
    pub strain_error_rel: f64,
}

/// Run the plastic scene to its end time and measure against [`plastic_reference`].
pub fn run_plastic(scene: &Scene) -> Result<(PlasticResult, PlasticReference), Error> {
    let want = plastic_reference(scene)?;
    let mut sim = simulation::<2, _, _>(scene, CubicSpline, crate::shape::Gimp)?;
    sim.run(scene.run.total_steps(sim.dt()), |_| {})?;
    let spec = BiaxialSpec::paper(scene.grid.cell);
    let st = sim.state();
    let ids = centre_lines(&st.x, &spec);
    let szz = sim.model.out_of_plane_stress(st);
    let zz = ids.iter().map(|&p| (szz[p] / want.stress_zz - 1.0).abs()).fold(0.0, f64::max);
    let strain = ids
        .iter()
        .flat_map(|&p| (0..2).map(move |d| (p, d)))
        .map(|(p, d)| (st.strain[p][(d, d)] / want.strain - 1.0).abs())
        .fold(0.0, f64::max);
    Ok((PlasticResult { elastic: measure(&sim, &spec), stress_zz_error_rel: zz, strain_error_rel: strain }, want))
}
