//! The paper's 1-D copper bar (§5): reversibility and compression.
//!
//! Bar on [0, 1] m, copper (ρ = 8960 kg/m³, E = 128 GPa, bar modulus), cell
//! 0.1 m (= SPH support radius h), particle spacing 0.05 m. Methods: pure SPH,
//! pure MPM, and coupled (MPM on [0, 0.3] and [0.7, 1], SPH between).

use crate::bc::{LayerStress, ParticleVelocity, Ramp, Traction};
use crate::coupling::{Consistent, Coupling, Paper};
use crate::error::Error;
use crate::grid::Grid;
use crate::integrate::IntegratorKind;
use crate::kernel::CubicSpline;
use crate::material::LinearElastic;
use crate::math::{Matrix, Vector};
use crate::mpm::NodeVelocity;
use crate::particles::{Scheme, lattice};
use crate::shape::ShapeFn;
use crate::sim::{Simulation, SimulationBuilder};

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
pub fn standard_coupling(method: Method) -> Box<dyn Coupling> {
    match method {
        Method::Sph | Method::Mpm => Box::new(Paper),
        Method::Coupled => Box::new(Consistent),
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
        sim.set_coupling(c);
    }
    Ok(())
}

fn builder<S: ShapeFn<1>>(method: Method, shape: S) -> Result<SimulationBuilder<1, CubicSpline, S>, Error> {
    // One cell of padding: a GIMP point in the end cell reaches L + l_p past its
    // nearest node, so the first outward motion would leave an unpadded grid.
    let grid = Grid::covering(Vector::repeat(-CELL), Vector::repeat(LENGTH + CELL), CELL)?;
    let mut b = SimulationBuilder::new(grid, CubicSpline, shape).coupling_boxed(standard_coupling(method));
    let pts = lattice(Vector::repeat(0.0), Vector::repeat(LENGTH), SPACING);
    b.body(&pts, SPACING, DENSITY, LinearElastic::bar(YOUNG)?, |x| method.scheme_at(x[0]))?;
    Ok(b)
}

/// The reversibility bar: fixed ends (zero nodal velocity at x = 0 and 1 for
/// MPM, the end particles held at rest in SPH), no artificial viscosity,
/// initial velocity 0.01·c·sin(kπx) with k = `mode`, Courant number `courant`.
pub fn reversibility<S: ShapeFn<1>>(
    method: Method,
    shape: S,
    integrator: IntegratorKind,
    mode: u32,
    amplitude: f64,
    courant: f64,
) -> Result<Simulation<1, CubicSpline, S>, Error> {
    let mut b = builder(method, shape)?;
    let end = |x: f64| !(0.5 * SPACING + 1e-9..=LENGTH - 0.5 * SPACING - 1e-9).contains(&x);
    let held = b.particles_where(|x| end(x[0]) && method.scheme_at(x[0]) == Scheme::Sph);
    let end_nodes = b.nodes_where(|x| x[0].abs() < 1e-9 || (x[0] - LENGTH).abs() < 1e-9);
    b.bcs().velocity.push(ParticleVelocity {
        particles: held.clone(),
        velocity: Vector::zeros(),
        ramp: Ramp::over(0.0),
    });
    let b = b.node_velocity(NodeVelocity { nodes: end_nodes, axis: 0, value: 0.0 });
    let mut sim = b.build(integrator, courant)?;
    let v0 = amplitude * wave_speed();
    let k = mode as f64 * std::f64::consts::PI;
    let st = sim.state_mut();
    for p in 0..st.len() {
        st.v[p][0] = if held.contains(&p) { 0.0 } else { v0 * (k * st.x[p][0]).sin() };
    }
    sim.set_courant(courant)?;
    Ok(sim)
}

/// Time for a wave to cross the bar (s).
pub fn transit_time() -> f64 {
    LENGTH / wave_speed()
}

/// Damping coefficient that critically damps the bar's first free–free mode.
pub fn critical_damping() -> f64 {
    2.0 * std::f64::consts::PI * wave_speed() / LENGTH
}

/// The compression bar: free ends, a 1 MPa compressive load at each end ramped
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
    let mut b = builder(method, shape)?;
    let ramp = Ramp::over(ramp_transits * transit_time());
    let left = b.particles_where(|x| x[0] < SPACING);
    let right = b.particles_where(|x| x[0] > LENGTH - SPACING);
    for (parts, n) in [(left, -1.0), (right, 1.0)] {
        b.bcs().tractions.push(Traction { particles: parts, normal: Vector::repeat(n), normal_stress: -LOAD, ramp });
    }
    if loading == Loading::LayerStress {
        let layers = b.particles_where(|x| x[0] < 2.0 * SPACING || x[0] > LENGTH - 2.0 * SPACING);
        b.bcs().layer_stress.push(LayerStress { particles: layers, stress: Matrix::repeat(-LOAD), ramp });
    }
    let b = b.damping(critical_damping());
    b.build(integrator, courant)
}

/// Indices of the interior particles of the compression bar: all but the two
/// outermost layers at each end (the layers the paper's loading prescribes).
pub fn interior(sim: &Simulation<1, CubicSpline, impl ShapeFn<1>>) -> Vec<usize> {
    let x = &sim.state().x;
    (0..x.len()).filter(|&p| x[p][0] > 2.0 * SPACING && x[p][0] < LENGTH - 2.0 * SPACING).collect()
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
    let b = builder(method, shape)?;
    let mut sim = b.build(integrator, courant)?;
    let st = sim.state_mut();
    for p in 0..st.len() {
        st.v[p][0] = v0(st.x[p][0]);
    }
    sim.set_courant(courant)?;
    Ok(sim)
}
