//! A cantilever under a static tip load, clamped at x = 0: an elastic
//! strip (plane strain, E = 10 MPa, ν = 0.3) of length L = 0.5 m and depth
//! H = 0.1 m, its clamped part x < 0 two cells long. The load is a shear
//! traction τ on the free end, P = τH per unit thickness, raised over one
//! period of the first bending mode and held for two more under
//! mass-proportional damping of half the critical for that mode, so the
//! tip comes to rest at its static deflection. Timoshenko's beam theory
//! gives δ = PL³/(3E′I) + PL/(κGH), with E′ = E/(1 − ν²) in plane strain,
//! I = H³/12 and κ = 5/6; shear is 3 % of it at L/H = 5.
//!
//! The clamp is what the case is about. SPH holds its clamp by prescribing
//! the velocity of the particles in it; MPM, and the coupled beam whose
//! clamp is a region of material points, by holding the grid nodes at
//! x ≤ 0, so the moment reaches the beam only through the coupling.

use crate::error::Error;
use crate::kernel::CubicSpline;
use crate::scene::Scene;

/// Young's modulus (Pa).
pub const E: f64 = 1.0e7;
/// Poisson's ratio.
pub const NU: f64 = 0.3;
/// Density (kg/m³).
pub const RHO: f64 = 1000.0;
/// Free length (m).
pub const LENGTH: f64 = 0.5;
/// Depth (m).
pub const DEPTH: f64 = 0.1;
/// The tip deflection the load gives, of the length (small, so the linear
/// theory holds).
pub const DEFLECTION: f64 = 1e-3;

/// How far pure SPH's tip deflection may be from Timoshenko's at a cell of
/// 0.02 m (5 cells deep): the bound its own discretisation sets for the
/// coupled clamps.
pub const SPH_ERROR_BOUND: f64 = 0.1;

/// Where the schemes are.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Layout {
    /// SPH everywhere, the clamp held by particle velocities.
    Sph,
    /// MPM everywhere, the clamp held by its nodes.
    Mpm,
    /// MPM for x < `mpm_to`, SPH beyond; the clamp held by its nodes. With
    /// `mpm_to = 0` the clamp is MPM and the whole free length SPH.
    Coupled {
        /// The end of the MPM part (m), at most the length.
        mpm_to: f64,
    },
}

/// How the cantilever is discretised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Beam {
    /// Cell (m); two particles per cell and axis.
    pub cell: f64,
    /// The schemes.
    pub layout: Layout,
    /// Periods of the first bending mode the load is held for after its rise.
    pub hold_periods: f64,
}

/// What the run shows.
#[derive(Clone, Copy, Debug)]
pub struct Deflection {
    /// The tip's mean vertical displacement over Timoshenko's, minus one.
    pub error: f64,
    /// The tip's change over the last half period of the hold, of the
    /// deflection: how far from rest it still is.
    pub drift: f64,
    /// Largest |σ| of the free length's particles at the end, over the beam
    /// theory's stress at the root, 6PL/H² (the root's corners concentrate it).
    pub root_stress: f64,
    /// Steps run.
    pub steps: u64,
}

/// Timoshenko's tip deflection for a tip load P per unit thickness.
pub fn timoshenko(p: f64) -> f64 {
    let e = E / (1.0 - NU * NU);
    let g = E / (2.0 * (1.0 + NU));
    let i = DEPTH.powi(3) / 12.0;
    p * LENGTH.powi(3) / (3.0 * e * i) + p * LENGTH / (5.0 / 6.0 * g * DEPTH)
}

/// The tip load per unit thickness that deflects the tip by [`DEFLECTION`].
pub fn load() -> f64 {
    DEFLECTION * LENGTH / timoshenko(1.0)
}

/// Period of the first bending mode (Euler–Bernoulli, s).
pub fn period() -> f64 {
    let e = E / (1.0 - NU * NU);
    let omega = 1.875f64.powi(2) * (e * DEPTH.powi(2) / (12.0 * RHO)).sqrt() / LENGTH.powi(2);
    2.0 * std::f64::consts::PI / omega
}

/// The cantilever's scene.
pub fn scene(beam: &Beam) -> Result<Scene, Error> {
    let cell = beam.cell;
    let clamp = 2.0 * cell;
    let (scheme, regions, hold) = match beam.layout {
        Layout::Sph => (
            "sph",
            String::new(),
            "[[particle_velocity]]\nwhere = { box = { lo = [-1.0, -1.0], hi = [0.0, 1.0] } }\nvelocity = [0.0, 0.0]\n"
                .to_string(),
        ),
        Layout::Mpm => ("mpm", String::new(), node_clamp()),
        Layout::Coupled { mpm_to } => {
            if !(0.0..=LENGTH).contains(&mpm_to) {
                return Err(Error::invalid("mpm_to", format!("must lie in [0, {LENGTH}] m, got {mpm_to}")));
            }
            (
                "mpm",
                format!(
                    "[[regions]]\nscheme = \"sph\"\nshape = {{ box = {{ lo = [{mpm_to:?}, -1.0], hi = [2.0, 1.0] }} }}\n"
                ),
                node_clamp(),
            )
        }
    };
    let t1 = period();
    let omega = 2.0 * std::f64::consts::PI / t1;
    let text = format!(
        r#"
name = "cantilever"
dimension = 2
default_scheme = "{scheme}"
[grid]
cell = {cell:?}
lo = [{xlo:?}, {ylo:?}]
hi = [{xhi:?}, {yhi:?}]
[materials.strip]
model = "linear_elastic"
young = {E:?}
poisson = {NU:?}
density = {RHO:?}
[[bodies]]
material = "strip"
spacing = {spacing:?}
shape = {{ box = {{ lo = [{clamp_lo:?}, 0.0], hi = [{LENGTH:?}, {DEPTH:?}] }} }}
{regions}
{hold}
[[traction]]
where = {{ layers = {{ axis = 0, side = "max", count = 1 }} }}
normal = [1.0, 0.0]
shear = [0.0, {tau:?}]
ramp = {{ rise = {t1:?} }}
[effects]
damping = {omega:?}
[run]
end_time = {end:?}
"#,
        spacing = cell / 2.0,
        xlo = -clamp - 2.0 * cell,
        ylo = -2.0 * cell,
        xhi = LENGTH + 2.0 * cell,
        yhi = DEPTH + 2.0 * cell,
        clamp_lo = -clamp,
        tau = -load() / DEPTH,
        end = (1.0 + beam.hold_periods) * t1,
    );
    Scene::from_toml(&text, "cantilever.toml")
}

/// Both components of every node at x ≤ 0 held at rest.
fn node_clamp() -> String {
    (0..2)
        .map(|axis| {
            format!("[[node_velocity]]\nwhere = {{ box = {{ lo = [-1.0, -1.0], hi = [1e-9, 1.0] }} }}\naxis = {axis}\nvalue = 0.0\n")
        })
        .collect()
}

/// Load the cantilever and let it come to rest.
pub fn run(beam: &Beam) -> Result<Deflection, Error> {
    run_scene(beam, &scene(beam)?)
}

/// [`run`] on the beam's scene `s` as edited by the caller (its numerics or
/// effects; its geometry must stay the beam's).
pub fn run_scene(beam: &Beam, s: &Scene) -> Result<Deflection, Error> {
    let mut sim = crate::scene::simulation::<2, _, _>(s, CubicSpline, s.numerics.shape_function)?;
    let x0 = sim.state().x.clone();
    let dp = beam.cell / 2.0;
    let tip: Vec<usize> = (0..x0.len()).filter(|&p| x0[p][0] > LENGTH - dp).collect();
    let tip_deflection = |sim: &crate::sim::Simulation<2, CubicSpline, crate::shape::ShapeFnName>| {
        tip.iter().map(|&p| sim.state().x[p][1] - x0[p][1]).sum::<f64>() / tip.len() as f64
    };
    let end = s.run.end_time.unwrap_or(0.0);
    let half = end - 0.5 * period();
    let mut at_half = None;
    while sim.time < end {
        if sim.time + sim.dt() < end {
            sim.advance()?
        } else {
            sim.advance_to(end)?
        };
        if at_half.is_none() && sim.time >= half {
            at_half = Some(tip_deflection(&sim));
        }
    }
    let delta = tip_deflection(&sim);
    let exact = -DEFLECTION * LENGTH;
    let root = 6.0 * load() * LENGTH / (DEPTH * DEPTH);
    let st = sim.state();
    let root_stress = (0..st.len()).filter(|&p| x0[p][0] > 0.0).map(|p| st.stress[p].amax()).fold(0.0, f64::max) / root;
    Ok(Deflection {
        error: delta / exact - 1.0,
        drift: ((delta - at_half.unwrap_or(delta)) / exact).abs(),
        root_stress,
        steps: sim.step,
    })
}
