//! Vibration through tension: a free copper bar (1 m, ν = 0) in its first
//! axial mode, v = V cos(πX/L) at t = 0 with V = 0.01 c, so every half
//! period its middle goes from 1 % compression to 1 % tension. With ν = 0
//! the mode is the 1-D bar's in every dimension (no lateral stress, so the
//! lateral surfaces stay free of traction): period T = 2L/c, and after
//! whole periods the velocity is V cos(πX/L) again. SPH's tensile
//! instability shows as the energy growing and the particles pairing; the
//! default hourglass control of SPH pairs is what should prevent it.

use crate::cases::bar::{DENSITY as RHO, YOUNG as E};
use crate::error::Error;
use crate::kernel::CubicSpline;
use crate::math::Dim;
use crate::particles::Scheme;
use crate::scene::Scene;
use crate::sph::neighbors::nearest_neighbour_ratio;
use nalgebra::Const;

/// Strain amplitude of the mode.
pub const STRAIN: f64 = 0.01;
/// Periods run.
pub const PERIODS: f64 = 5.0;

/// How the bar is discretised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bar {
    /// 1, 2 or 3; in 2-D and 3-D the bar is four cells thick.
    pub dimension: usize,
    /// Cell (m); two particles per cell and axis.
    pub cell: f64,
    /// SPH everywhere; otherwise SPH for 0.3 m < x < 0.7 m, MPM at the ends.
    pub pure_sph: bool,
    /// The default hourglass control (`false`: turned off).
    pub hourglass: bool,
}

/// What the run shows.
#[derive(Clone, Copy, Debug)]
pub struct Vibration {
    /// Largest energy over the run, of the initial energy, minus one.
    pub energy_growth: f64,
    /// Energy at the end, of the initial energy.
    pub energy_end: f64,
    /// Mass-weighted RMS velocity error at the end against V cos(πX/L), of
    /// the mode's RMS velocity.
    pub velocity_error: f64,
    /// Smallest SPH nearest-neighbour distance over its initial value.
    pub nearest_neighbour_ratio: f64,
    /// The step the run broke down at, if it did (non-finite, or a particle
    /// thrown off the grid).
    pub broke_at: Option<u64>,
}

/// The bar's scene.
pub fn scene(bar: &Bar) -> Result<Scene, Error> {
    let d = bar.dimension;
    if !(1..=3).contains(&d) {
        return Err(Error::invalid("dimension", format!("the vibrating bar is 1-, 2- or 3-D, got {d}")));
    }
    let c = (E / RHO).sqrt();
    let thick = 4.0 * bar.cell;
    let list = |x: f64, rest: f64| super::coordinates(d, x, rest);
    let (idealisation, poisson) = if d == 1 { ("idealisation = \"bar\"", "") } else { ("", "poisson = 0.0") };
    let regions = if bar.pure_sph {
        String::new()
    } else {
        format!(
            "[[regions]]\nscheme = \"sph\"\nshape = {{ box = {{ lo = {}, hi = {} }} }}\n",
            list(0.3, -1.0),
            list(0.7, 2.0)
        )
    };
    let velocity = list(STRAIN * c, 0.0);
    let text = format!(
        r#"
name = "vibration-{d}d"
dimension = {d}
default_scheme = "{scheme}"
[grid]
cell = {cell:?}
pad_cells = 2.0
[materials.copper]
model = "linear_elastic"
young = {E:?}
density = {RHO:?}
{poisson}
{idealisation}
[[bodies]]
material = "copper"
spacing = {spacing:?}
shape = {{ box = {{ lo = {lo}, hi = {hi} }} }}
{regions}
[[initial_velocity]]
velocity = {velocity}
sine = {{ axis = 0, wavenumber = {k:?}, phase = {phase:?} }}
{hourglass}
[run]
end_time = {end:?}
"#,
        scheme = if bar.pure_sph { "sph" } else { "mpm" },
        cell = bar.cell,
        spacing = bar.cell / 2.0,
        lo = list(0.0, 0.0),
        hi = list(1.0, thick),
        k = std::f64::consts::PI,
        phase = 0.5 * std::f64::consts::PI,
        hourglass = if bar.hourglass { "" } else { "[effects]\nhourglass = false" },
        end = PERIODS * 2.0 / c,
    );
    Scene::from_toml(&text, "vibration.toml")
}

/// Run the bar for [`PERIODS`] periods, landing on the end time.
pub fn run(bar: &Bar) -> Result<Vibration, Error> {
    let s = scene(bar)?;
    match bar.dimension {
        1 => run_with::<1>(&s),
        2 => run_with::<2>(&s),
        _ => run_with::<3>(&s),
    }
}

fn run_with<const D: usize>(s: &Scene) -> Result<Vibration, Error>
where
    Const<D>: Dim<D>,
{
    let mut sim = crate::scene::simulation::<D, _, _>(s, CubicSpline, s.numerics.shape_function)?;
    let x0 = sim.state().x.clone();
    let sph: Vec<bool> = sim.model.particles.scheme.iter().map(|&s| s == Scheme::Sph).collect();
    let h = sim.model.grid.dx;
    let e0 = sim.diagnostics().energy();
    let end = s.run.end_time.unwrap_or(0.0);
    let (mut growth, mut nearest, mut broke_at) = (f64::NEG_INFINITY, f64::INFINITY, None);
    let mut n = 0u64;
    while sim.time < end {
        let step = if sim.time + sim.dt() < end { sim.advance() } else { sim.advance_to(end) };
        if step.is_err() {
            // An instability ends in a non-finite state or a particle thrown
            // off the grid: that is the case's result, not an error.
            broke_at = Some(sim.step + 1);
            break;
        }
        growth = growth.max(sim.diagnostics().energy() / e0 - 1.0);
        n += 1;
        if n.is_multiple_of(50) {
            nearest = nearest.min(nearest_neighbour_ratio(&sim.state().x, &x0, &sph, h));
        }
    }
    nearest = nearest.min(nearest_neighbour_ratio(&sim.state().x, &x0, &sph, h));
    let st = sim.state();
    let mass = &sim.model.particles.mass;
    let v = STRAIN * (E / RHO).sqrt();
    let (mut err, mut norm) = (0.0, 0.0);
    for p in 0..st.len() {
        let exact = v * (std::f64::consts::PI * x0[p][0]).cos();
        let mut e2 = (st.v[p][0] - exact).powi(2);
        for k in 1..D {
            e2 += st.v[p][k].powi(2);
        }
        err += mass[p] * e2;
        norm += mass[p] * exact * exact;
    }
    Ok(Vibration {
        energy_growth: growth,
        energy_end: sim.diagnostics().energy() / e0,
        velocity_error: (err / norm).sqrt(),
        nearest_neighbour_ratio: nearest,
        broke_at,
    })
}
