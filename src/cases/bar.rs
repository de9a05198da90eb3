//! The paper's 1-D copper bar (§5): reversibility and compression.
//!
//! Bar on [0, 1] m, copper (ρ = 8960 kg/m³, E = 128 GPa, bar modulus), cell
//! 0.1 m (= SPH support radius h), particle spacing 0.05 m. Methods: pure SPH,
//! pure MPM, and coupled (MPM on [0, 0.3] and [0.7, 1], SPH between).

use crate::coupling::{self, Consistent, CouplingPass, Paper};
use crate::error::Error;
use crate::integrate::IntegratorKind;
use crate::kernel::{CubicSpline, Kernel};
use crate::particles::Scheme;
use crate::scene::{
    LayerStressSpec, LayersSpec, ParticleVelocitySpec, RampSpec, Scene, SchemeName, SelectSpec, ShapeSpec, Side,
    simulation,
};
use crate::shape::ShapeFn;
use crate::sim::Simulation;

/// Density of copper (kg/m³).
pub const DENSITY: f64 = 8960.0;
/// Young's modulus of copper (Pa).
pub const YOUNG: f64 = 1.28e11;
/// Bar length (m).
pub const LENGTH: f64 = 1.0;
/// Cell width = SPH support radius (m).
pub const CELL: f64 = 0.1;
/// Particle spacing (m).
pub const SPACING: f64 = 0.05;
/// Applied compressive stress (Pa).
pub const LOAD: f64 = 1.0e6;
/// Analytic static strain −σ/E.
pub const STRAIN_ANALYTIC: f64 = -LOAD / YOUNG;

/// Bar wave speed √(E/ρ) (m/s).
pub fn wave_speed() -> f64 {
    (YOUNG / DENSITY).sqrt()
}

/// Which discretisation covers the bar.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// SPH everywhere.
    Sph,
    /// MPM everywhere.
    Mpm,
    /// MPM on [0, 0.3] and [0.7, 1], SPH between.
    Coupled,
}

impl Method {
    /// All three.
    pub const ALL: [Method; 3] = [Method::Sph, Method::Mpm, Method::Coupled];
    /// Name as in result files.
    pub fn name(self) -> &'static str {
        match self {
            Method::Sph => "sph",
            Method::Mpm => "mpm",
            Method::Coupled => "coupled",
        }
    }
    /// Scheme of a particle at `x`.
    pub fn scheme_at(self, x: f64) -> Scheme {
        match self {
            Method::Sph => Scheme::Sph,
            Method::Mpm => Scheme::Mpm,
            Method::Coupled if !(0.3..0.7).contains(&x) => Scheme::Mpm,
            Method::Coupled => Scheme::Sph,
        }
    }
}

/// How the compressive load is applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Loading {
    /// A traction on the outer face of the end particles (eq. 3.5).
    Traction,
    /// The paper's: stress prescribed on the two outermost layers at each end,
    /// plus the balancing traction on the outer face.
    LayerStress,
}

impl Loading {
    /// Name as in result files.
    pub fn name(self) -> &'static str {
        match self {
            Loading::Traction => "traction",
            Loading::LayerStress => "layer-stress",
        }
    }
}

/// The coupling a method uses here: for the pure methods the one-way `paper`
/// path, which is plain Gray–Monaghan SPH or plain MPM when only one scheme is
/// present; for the coupled bar the library default (`consistent`).
/// [`Simulation::set_coupling`] switches it before the first step.
pub fn standard_coupling<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    method: Method,
) -> Box<dyn CouplingPass<D, K, S>> {
    match method {
        Method::Sph | Method::Mpm => coupling::boxed(Paper),
        Method::Coupled => coupling::boxed(Consistent),
    }
}

/// The variants the 1-D examples report: each pure method, and the coupled bar
/// with the paper's coupling and with the default one.
pub const VARIANTS: [(Method, Option<&str>); 4] =
    [(Method::Sph, None), (Method::Mpm, None), (Method::Coupled, Some("paper")), (Method::Coupled, Some("consistent"))];

/// Label of a variant in tables and file names: `sph`, `mpm`, `coupled-paper`, ...
pub fn variant_label(method: Method, coupling: Option<&str>) -> String {
    match coupling {
        Some(c) => format!("{}-{c}", method.name()),
        None => method.name().to_string(),
    }
}

/// Apply a variant's coupling to a freshly built simulation.
pub fn apply_variant<S: ShapeFn<1>>(
    sim: &mut Simulation<1, CubicSpline, S>,
    coupling: Option<&str>,
) -> Result<(), Error> {
    if let Some(name) = coupling {
        let c = crate::coupling::by_name(name)
            .ok_or_else(|| Error::invalid("coupling", format!("unknown coupling `{name}`")))?;
        sim.set_coupling_pass(c);
    }
    Ok(())
}

/// The elastic–plastic compression bar as a scene file (`scenes/bar_plastic.toml`).
pub const PLASTIC_SCENE: &str = include_str!("../../scenes/bar_plastic.toml");

/// The elastic–plastic bar's scene for a method (`scenes/bar_plastic.toml` edited).
pub fn plastic_scene(method: Method) -> Result<Scene, Error> {
    Ok(with_method(embedded(PLASTIC_SCENE, "scenes/bar_plastic.toml")?, method))
}

/// The closed-form strain of the elastic–plastic bar at rest under its
/// load: −(σ_y/E + (|σ| − σ_y)/E_t), E_t = EH/(E + H), from the scene's
/// material and traction.
pub fn plastic_strain_analytic(scene: &Scene) -> Result<f64, Error> {
    let Some(crate::scene::MaterialSpec::J2Plastic { young, yield_stress, hardening, .. }) =
        scene.materials.values().next()
    else {
        return Err(Error::invalid("materials", "the plastic bar needs a j2_plastic material"));
    };
    let m = crate::material::J2Plastic::new(crate::material::LinearElastic::bar(*young)?, *yield_stress, *hardening)?;
    let load = scene.traction.first().map(|t| t.stress).unwrap_or(0.0);
    // Uniaxial: the closed-form curve inverted for the stress at rest.
    let e = *young;
    let et = e * hardening / (e + hardening);
    let strain = if load.abs() <= *yield_stress {
        load / e
    } else {
        load.signum() * (yield_stress / e + (load.abs() - yield_stress) / et)
    };
    debug_assert!((m.uniaxial_stress(strain) - load).abs() <= 1e-9 * load.abs());
    Ok(strain)
}

/// The compression bar as a scene file (`scenes/bar_compression.toml`).
pub const COMPRESSION_SCENE: &str = include_str!("../../scenes/bar_compression.toml");
/// The reversibility bar as a scene file (`scenes/bar_reversibility.toml`).
pub const REVERSIBILITY_SCENE: &str = include_str!("../../scenes/bar_reversibility.toml");

/// Parse an embedded scene.
pub(crate) fn embedded(text: &str, name: &str) -> Result<Scene, Error> {
    Scene::from_toml(text, name)
}

/// A method as an edit of a bar scene: the pure methods drop the regions
/// and use the one-way `paper` path (plain SPH or plain MPM when only one
/// scheme is present); the coupled bar keeps the file's regions and coupling.
pub(crate) fn with_method(mut scene: Scene, method: Method) -> Scene {
    let pure = |s: &mut Scene, scheme| {
        s.regions.clear();
        s.default_scheme = scheme;
        s.numerics.coupling = "paper".into();
    };
    match method {
        Method::Sph => pure(&mut scene, SchemeName::Sph),
        Method::Mpm => pure(&mut scene, SchemeName::Mpm),
        Method::Coupled => {}
    }
    scene
}

/// An embedded bar scene with a method, integrator and Courant number.
fn edited(text: &str, name: &str, method: Method, integrator: IntegratorKind, courant: f64) -> Result<Scene, Error> {
    let mut s = with_method(embedded(text, name)?, method);
    s.numerics.integrator = integrator;
    s.numerics.courant = courant;
    Ok(s)
}

/// The paper's loading as a scene edit: the stress `stress`·I prescribed on
/// the two outermost particle layers of every face of the box [0, size]^D
/// (on top of the balancing tractions the scene has).
pub(crate) fn add_layer_stress(scene: &mut Scene, size: f64, spacing: f64, stress: f64, ramp: RampSpec) {
    let d = scene.dimension;
    let inner = ShapeSpec::Box { lo: vec![2.0 * spacing; d], hi: vec![size - 2.0 * spacing; d] };
    let outer = ShapeSpec::Box { lo: vec![0.0; d], hi: vec![size; d] };
    scene.layer_stress.push(LayerStressSpec {
        select: SelectSpec::Shape(ShapeSpec::Difference { base: Box::new(outer), minus: vec![inner] }),
        stress: (0..d).map(|i| (0..d).map(|j| if i == j { stress } else { 0.0 }).collect()).collect(),
        ramp,
    });
}

/// The compression bar's scene for a method, loading, integrator, ramp
/// (in wave transits) and Courant number: `scenes/bar_compression.toml`
/// edited.
pub fn compression_scene(
    method: Method,
    integrator: IntegratorKind,
    loading: Loading,
    ramp_transits: f64,
    courant: f64,
) -> Result<Scene, Error> {
    let mut s = edited(COMPRESSION_SCENE, "scenes/bar_compression.toml", method, integrator, courant)?;
    let ramp = RampSpec { rise: ramp_transits * transit_time(), hold: None };
    for t in &mut s.traction {
        t.ramp = ramp;
    }
    if loading == Loading::LayerStress {
        add_layer_stress(&mut s, LENGTH, SPACING, -LOAD, ramp);
    }
    Ok(s)
}

/// The reversibility bar's scene for a method, integrator, mode, amplitude
/// (of the velocity, over the wave speed) and Courant number:
/// `scenes/bar_reversibility.toml` edited. In pure SPH the end particles
/// are held at rest (there are no grid nodes to hold).
pub fn reversibility_scene(
    method: Method,
    integrator: IntegratorKind,
    mode: u32,
    amplitude: f64,
    courant: f64,
) -> Result<Scene, Error> {
    let mut s = edited(REVERSIBILITY_SCENE, "scenes/bar_reversibility.toml", method, integrator, courant)?;
    for v in &mut s.initial_velocity {
        v.velocity = vec![amplitude * wave_speed()];
        if let Some(sine) = &mut v.sine {
            sine.wavenumber = mode as f64 * std::f64::consts::PI;
        }
    }
    if method == Method::Sph {
        // SPH reads no node: its ends are held by their particles instead.
        s.node_velocity.clear();
        for side in [Side::Min, Side::Max] {
            s.particle_velocity.push(ParticleVelocitySpec {
                select: SelectSpec::Layers { layers: LayersSpec { axis: 0, side, count: 1 } },
                velocity: vec![0.0],
                ramp: RampSpec::default(),
                axes: None,
            });
        }
    }
    Ok(s)
}

/// The reversibility bar (`scenes/bar_reversibility.toml`): fixed ends,
/// no artificial viscosity, initial velocity `amplitude`·c·sin(kπx) with
/// k = `mode`, Courant number `courant`.
pub fn reversibility<S: ShapeFn<1>>(
    method: Method,
    shape: S,
    integrator: IntegratorKind,
    mode: u32,
    amplitude: f64,
    courant: f64,
) -> Result<Simulation<1, CubicSpline, S>, Error> {
    simulation(&reversibility_scene(method, integrator, mode, amplitude, courant)?, CubicSpline, shape)
}

/// Time for a wave to cross the bar (s).
pub fn transit_time() -> f64 {
    LENGTH / wave_speed()
}

/// Damping coefficient that critically damps the bar's first free–free mode.
pub fn critical_damping() -> f64 {
    2.0 * std::f64::consts::PI * wave_speed() / LENGTH
}

/// The compression bar (`scenes/bar_compression.toml`): free ends, a 1 MPa compressive load at each end ramped
/// over `ramp_transits` wave transits and held, with mass-proportional damping
/// that critically damps the first mode.
pub fn compression<S: ShapeFn<1>>(
    method: Method,
    shape: S,
    integrator: IntegratorKind,
    loading: Loading,
    ramp_transits: f64,
    courant: f64,
) -> Result<Simulation<1, CubicSpline, S>, Error> {
    simulation(&compression_scene(method, integrator, loading, ramp_transits, courant)?, CubicSpline, shape)
}

/// Indices of the interior particles of the compression bar: all but the two
/// outermost layers at each end (the layers the paper's loading prescribes).
pub fn interior(sim: &Simulation<1, CubicSpline, impl ShapeFn<1>>) -> Vec<usize> {
    interior_of(&sim.state().x, SPACING)
}

/// [`interior`] of positions on a lattice of any `spacing` (a refined bar),
/// along the first axis.
pub fn interior_of<const D: usize>(x: &[crate::math::Vector<D>], spacing: f64) -> Vec<usize> {
    (0..x.len()).filter(|&p| x[p][0] > 2.0 * spacing && x[p][0] < LENGTH - 2.0 * spacing).collect()
}

/// Result of a compression run.
#[derive(Clone, Debug, serde::Serialize)]
pub struct CompressionResult {
    /// Mean integrated strain of the interior particles.
    pub strain: f64,
    /// Worst interior particle's strain.
    pub strain_worst: f64,
    /// Relative error of the mean.
    pub rel_error: f64,
    /// Relative error of the worst particle.
    pub rel_error_worst: f64,
    /// Steps taken.
    pub steps: u64,
}

/// Run a compression bar to rest and measure the interior strain.
pub fn run_compression(
    sim: &mut Simulation<1, CubicSpline, impl ShapeFn<1>>,
    duration_transits: f64,
) -> Result<CompressionResult, Error> {
    let steps = (duration_transits * transit_time() / sim.dt()).ceil() as u64;
    sim.run(steps, |_| {})?;
    let ids = interior(sim);
    let st = sim.state();
    let strains: Vec<f64> = ids.iter().map(|&p| st.strain[p][(0, 0)]).collect();
    let mean = strains.iter().sum::<f64>() / strains.len() as f64;
    let worst = strains
        .iter()
        .copied()
        .fold(STRAIN_ANALYTIC, |w, e| if (e - STRAIN_ANALYTIC).abs() > (w - STRAIN_ANALYTIC).abs() { e } else { w });
    let rel = |e: f64| ((e - STRAIN_ANALYTIC) / STRAIN_ANALYTIC).abs();
    Ok(CompressionResult {
        strain: mean,
        strain_worst: worst,
        rel_error: rel(mean),
        rel_error_worst: rel(worst),
        steps,
    })
}

/// Result of a reversibility run.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ReversibilityResult {
    /// ‖v_end + v₀‖ / ‖v₀‖.
    pub velocity_error_rel: f64,
    /// |E_end − E₀| / E₀.
    pub energy_drift_rel: f64,
    /// max_t |E(t) − E₀| / E₀.
    pub energy_excursion_rel: f64,
    /// (step, E/E₀) history.
    #[serde(skip)]
    pub energy_history: Vec<(f64, f64)>,
    /// Initial velocities.
    #[serde(skip)]
    pub v0: Vec<f64>,
    /// Final velocities.
    #[serde(skip)]
    pub v_end: Vec<f64>,
}

/// Run `steps` steps, reverse every velocity, run `steps` more.
pub fn run_reversal(
    sim: &mut Simulation<1, CubicSpline, impl ShapeFn<1>>,
    steps: u64,
) -> Result<ReversibilityResult, Error> {
    let v0: Vec<f64> = sim.state().v.iter().map(|v| v[0]).collect();
    let e0 = sim.diagnostics().energy();
    let mut hist = vec![(0.0, 1.0)];
    let mut exc: f64 = 0.0;
    let mut observe = |s: &Simulation<1, CubicSpline, _>| {
        let e = s.diagnostics().energy();
        exc = exc.max(((e - e0) / e0).abs());
        hist.push((s.step as f64, e / e0));
    };
    sim.run(steps, &mut observe)?;
    for v in sim.state_mut().v.iter_mut() {
        *v = -*v;
    }
    sim.run(steps, &mut observe)?;
    let v_end: Vec<f64> = sim.state().v.iter().map(|v| v[0]).collect();
    let num: f64 = v_end.iter().zip(&v0).map(|(a, b)| (a + b).powi(2)).sum::<f64>().sqrt();
    let den: f64 = v0.iter().map(|b| b * b).sum::<f64>().sqrt();
    let e_end = sim.diagnostics().energy();
    Ok(ReversibilityResult {
        velocity_error_rel: num / den,
        energy_drift_rel: ((e_end - e0) / e0).abs(),
        energy_excursion_rel: exc,
        energy_history: hist,
        v0,
        v_end,
    })
}

/// A free bar (no boundary conditions) with initial velocity `v0(x)`, for the
/// momentum and energy ledgers.
pub fn free_vibration<S: ShapeFn<1>>(
    method: Method,
    shape: S,
    integrator: IntegratorKind,
    courant: f64,
    v0: impl Fn(f64) -> f64,
) -> Result<Simulation<1, CubicSpline, S>, Error> {
    let mut scene = reversibility_scene(method, integrator, 1, 0.0, courant)?;
    scene.initial_velocity.clear();
    scene.node_velocity.clear();
    scene.particle_velocity.clear();
    let mut sim = simulation(&scene, CubicSpline, shape)?;
    let st = sim.state_mut();
    for p in 0..st.len() {
        st.v[p][0] = v0(st.x[p][0]);
    }
    sim.set_courant(courant)?;
    Ok(sim)
}
