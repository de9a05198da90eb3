//! Shocks: two halves of a copper bar driven into each other at ±V. The
//! exact solution (physics reference §13.4) has a front leaving the plane of
//! impact at the wave speed c each way and, behind it, the bar at rest under
//! σ = −ρ c V. Without a dissipation of its own a grid scheme rings behind
//! the front; the bulk viscosity of material points
//! ([`crate::mpm::bulk_viscosity`]) damps it.

use crate::error::Error;
use crate::kernel::CubicSpline;
use crate::scene::Scene;

/// Young's modulus (Pa).
pub const E: f64 = 1.28e11;
/// Density (kg/m³).
pub const RHO: f64 = 8960.0;
/// Impact speed of each half (m/s).
pub const V: f64 = 10.0;

/// How the bar is discretised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bar {
    /// Cell (m); two points per cell.
    pub cell: f64,
    /// The left half SPH (with its artificial viscosity) under the
    /// consistent coupling; pure MPM otherwise.
    pub coupled: bool,
    /// The bulk viscosity of material points (default coefficients).
    pub bulk_viscosity: bool,
    /// Shape function, transfer and step.
    pub numerics: Numerics,
}

/// The shape function, velocity transfer and step of a bar.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Numerics {
    /// GIMP, FLIP, the predictor–corrector (the defaults).
    Gimp,
    /// GIMP, FLIP, symplectic Euler.
    GimpSymplecticEuler,
    /// The quadratic B-spline, the affine transfer, symplectic Euler (pure
    /// MPM only).
    Apic,
}

impl Numerics {
    fn toml(self) -> &'static str {
        match self {
            Numerics::Gimp => "shape_function = \"gimp\"\nintegrator = \"predictor-corrector\"",
            Numerics::GimpSymplecticEuler => "shape_function = \"gimp\"\nintegrator = \"symplectic-euler\"",
            Numerics::Apic => {
                "shape_function = \"quadratic_bspline\"\nintegrator = \"symplectic-euler\"\ntransfer = \"apic\""
            }
        }
    }
}

/// What a bar shows at t = 0.3 m / c (0.27 m / c_p in 2-D).
#[derive(Clone, Copy, Debug)]
pub struct Riemann {
    /// The plateau's worst stress error over the inner half of the
    /// shocked part, of ρ c V.
    pub stress: f64,
    /// Its worst velocity, of V.
    pub velocity: f64,
    /// The fronts' worst distance from ±c t, in cells (1-D only).
    pub front_cells: f64,
}

/// The 1-D bar's scene: 1 m long, centred on the plane of impact.
pub fn scene(bar: &Bar) -> Result<Scene, Error> {
    let c = (E / RHO).sqrt();
    let regions =
        if bar.coupled { "[[regions]]\nscheme = \"sph\"\nshape = { box = { lo = [-1.0], hi = [0.0] } }\n" } else { "" };
    let effects = match (bar.bulk_viscosity, bar.coupled) {
        (true, true) => "bulk_viscosity = {}\nartificial_viscosity = { alpha = 1.0, beta = 1.0, eps = 0.01 }",
        (true, false) => "bulk_viscosity = {}",
        (false, true) => "artificial_viscosity = { alpha = 1.0, beta = 1.0, eps = 0.01 }",
        (false, false) => "",
    };
    let text = format!(
        r#"
name = "riemann"
dimension = 1
default_scheme = "mpm"
[grid]
cell = {cell}
lo = [-0.7]
hi = [0.7]
[materials.copper]
model = "linear_elastic"
young = {E}
density = {RHO}
[[bodies]]
material = "copper"
spacing = {spacing}
shape = {{ box = {{ lo = [-0.5], hi = [0.5] }} }}
{regions}
[[initial_velocity]]
where = {{ box = {{ lo = [-1.0], hi = [0.0] }} }}
velocity = [{V}]
[[initial_velocity]]
where = {{ box = {{ lo = [0.0], hi = [1.0] }} }}
velocity = [-{V}]
[effects]
{effects}
[numerics]
{numerics}
courant = 0.2
[run]
end_time = {end}
"#,
        cell = bar.cell,
        spacing = bar.cell / 2.0,
        numerics = bar.numerics.toml(),
        end = 0.3 / c,
    );
    Scene::from_toml(&text, "riemann.toml")
}

/// Run the 1-D bar to its end time, landing on it.
pub fn riemann(bar: &Bar) -> Result<Riemann, Error> {
    let s = scene(bar)?;
    let c = (E / RHO).sqrt();
    let mut sim = crate::scene::simulation::<1, _, _>(&s, CubicSpline, s.numerics.shape_function)?;
    let end = s.run.end_time.unwrap_or(0.0);
    while sim.time + sim.dt() < end {
        sim.advance()?;
    }
    sim.advance_to(end)?;
    let (st, front) = (sim.state(), c * sim.time);
    let sigma = RHO * c * V;
    let (mut stress, mut velocity) = (0.0f64, 0.0f64);
    let (mut left, mut right) = (0.0f64, 0.0f64);
    for p in 0..st.len() {
        let x = st.x[p][0];
        if x.abs() < 0.5 * front {
            stress = stress.max((st.stress[p][(0, 0)] / -sigma - 1.0).abs());
            velocity = velocity.max(st.v[p][0].abs() / V);
        }
        // The fronts: the outermost points compressed to half the plateau.
        if st.stress[p][(0, 0)] < -0.5 * sigma {
            left = left.min(x);
            right = right.max(x);
        }
    }
    let front_cells = ((-left - front).abs()).max((right - front).abs()) / bar.cell;
    Ok(Riemann { stress, velocity, front_cells })
}

/// The same bar in 2-D, a strip 0.1 m wide held laterally (uniaxial strain,
/// so the front runs at the dilatational speed c_p and the plateau is
/// −ρ c_p V), pure MPM, cell 0.01 m.
pub fn riemann_2d(bulk_viscosity: bool, numerics: Numerics) -> Result<Riemann, Error> {
    let apic = numerics == Numerics::Apic;
    let text = format!(
        r#"
name = "riemann-2d"
dimension = 2
default_scheme = "mpm"
[grid]
cell = 0.01
lo = [-0.7, -0.05]
hi = [0.7, 0.15]
[materials.copper]
model = "linear_elastic"
young = {E}
poisson = 0.3
density = {RHO}
[[bodies]]
material = "copper"
spacing = 0.005
shape = {{ box = {{ lo = [-0.5, 0.0], hi = [0.5, 0.1] }} }}
[[initial_velocity]]
where = {{ box = {{ lo = [-1.0, -1.0], hi = [0.0, 1.0] }} }}
velocity = [{V}, 0.0]
[[initial_velocity]]
where = {{ box = {{ lo = [0.0, -1.0], hi = [1.0, 1.0] }} }}
velocity = [-{V}, 0.0]
{hold}
[effects]
{effects}
[numerics]
{numerics}
courant = 0.2
[run]
steps = 1
"#,
        effects = if bulk_viscosity { "bulk_viscosity = {}" } else { "" },
        // The affine transfer holds the strip by its nodes (it cannot hold
        // points), the others by its points.
        hold = if apic {
            "[[node_velocity]]\nwhere = { box = { lo = [-1.0, -1.0], hi = [1.0, 1.0] } }\naxis = 1\nvalue = 0.0"
        } else {
            "[[particle_velocity]]\nwhere = { box = { lo = [-1.0, -1.0], hi = [1.0, 1.0] } }\nvelocity = [0.0, 0.0]\naxes = [1]"
        },
        numerics = numerics.toml(),
    );
    let s = Scene::from_toml(&text, "riemann-2d.toml")?;
    let mut sim = crate::scene::simulation::<2, _, _>(&s, CubicSpline, s.numerics.shape_function)?;
    let cp = (E * 0.7 / (1.3 * 0.4) / RHO).sqrt();
    let end = 0.27 / cp;
    while sim.time + sim.dt() < end {
        sim.advance()?;
    }
    sim.advance_to(end)?;
    let (st, sigma) = (sim.state(), RHO * cp * V);
    let (mut stress, mut velocity) = (0.0f64, 0.0f64);
    for p in 0..st.len() {
        if st.x[p][0].abs() < 0.5 * cp * sim.time {
            stress = stress.max((st.stress[p][(0, 0)] / -sigma - 1.0).abs());
            velocity = velocity.max(st.v[p][0].abs() / V);
        }
    }
    Ok(Riemann { stress, velocity, front_cells: f64::NAN })
}
