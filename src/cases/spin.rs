//! A free disc (a ball in 3-D) spinning about its centre for whole turns.
//! Angular momentum is a conservation law of the continuum, and the only
//! stress a rigid spin needs is the centripetal one, of order ρv² at the rim
//! speed v: a spinning disc's largest static stress is
//! (3 − 2ν)/(8(1 − ν)) ρω²R² = 0.43 ρv² in plane strain (0.41 in plane
//! stress), and started without it the disc breathes up to about twice that.

use crate::error::Error;
use crate::kernel::CubicSpline;
use crate::math::{Dim, Vector};
use crate::scene::Scene;
use nalgebra::Const;

/// Density (kg/m³).
pub const DENSITY: f64 = 1000.0;
/// Radius (m).
pub const RADIUS: f64 = 0.5;
/// Rim speed (m/s), a fiftieth of the wave speed.
pub const RIM: f64 = 1.0;
/// The centripetal scale bounds the stress: twice the static peak,
/// 0.86 ρv², plus discretisation, below ρv² (in units of ρv²).
pub const STRESS_BOUND: f64 = 1.0;

/// Where SPH advances the disc.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Sph {
    /// Pure MPM.
    Nowhere,
    /// Pure SPH.
    Everywhere,
    /// SPH for x < 0, MPM beyond, under the named coupling.
    LeftHalf(&'static str),
}

/// The disc's scene: rubber (E = 2 MPa, ν = 0.3, Jaumann rate) of radius
/// [`RADIUS`], cells of `cell`, two points per cell and axis, the shape
/// function `shape` and velocity transfer `transfer` by their scene names,
/// symplectic Euler at Courant 0.2.
pub fn scene(d: usize, cell: f64, shape: &str, sph: Sph, transfer: &str) -> Result<Scene, Error> {
    let v = |x: f64| vec![x; d];
    let (scheme, region, coupling) = match sph {
        Sph::Nowhere => ("mpm", String::new(), "consistent"),
        Sph::Everywhere => ("sph", String::new(), "consistent"),
        Sph::LeftHalf(c) => {
            let mut hi = v(2.0);
            hi[0] = 0.0;
            (
                "mpm",
                format!("[[regions]]\nscheme = \"sph\"\nshape = {{ box = {{ lo = {:?}, hi = {hi:?} }} }}", v(-2.0)),
                c,
            )
        }
    };
    let text = format!(
        r#"
name = "disc"
dimension = {d}
default_scheme = "{scheme}"
[grid]
cell = {cell}
lo = {lo:?}
hi = {hi:?}
[materials.rubber]
model = "linear_elastic"
young = 2.0e6
poisson = 0.3
density = {DENSITY}
stress_rate = "jaumann"
[[bodies]]
material = "rubber"
spacing = {spacing}
shape = {{ ball = {{ centre = {c:?}, radius = {RADIUS} }} }}
{region}
[numerics]
coupling = "{coupling}"
shape_function = "{shape}"
integrator = "symplectic-euler"
transfer = "{transfer}"
[run]
steps = 1
"#,
        spacing = 0.5 * cell,
        lo = v(-RADIUS - 3.0 * cell),
        hi = v(RADIUS + 3.0 * cell),
        c = v(0.0),
    );
    Scene::from_toml(&text, "disc.toml")
}

/// What a spin measured.
#[derive(Clone, Copy, Debug)]
pub struct Turn {
    /// Largest |J − J₀| / J₀ over the run (J about the disc's axis).
    pub angular: f64,
    /// Largest |σ| over ρv².
    pub stress: f64,
    /// Kinetic energy at the end over the start.
    pub kinetic: f64,
}

/// Spin the disc of `scene` at rim speed [`RIM`] about the last axis (z in
/// 3-D) and follow it for `turns` turns, measuring every 50 steps.
pub fn spin<const D: usize>(scene: &Scene, turns: f64) -> Result<Turn, Error>
where
    Const<D>: Dim<D>,
{
    let mut sim = crate::scene::simulation::<D, _, _>(scene, CubicSpline, scene.numerics.shape_function)?;
    let omega = RIM / RADIUS;
    sim.set_velocity_field(|x| {
        let mut v = Vector::<D>::zeros();
        v[0] = -omega * x[1];
        v[1] = omega * x[0];
        v
    });
    sim.set_courant(0.2)?;
    let d0 = sim.diagnostics();
    let j0 = d0.angular_momentum[(0, 1)];
    let steps = (turns * 2.0 * std::f64::consts::PI / omega / sim.dt()).ceil() as u64;
    let (mut angular, mut stress) = (0.0f64, 0.0f64);
    for k in 0..steps {
        sim.advance()?;
        if k % 50 == 49 || k + 1 == steps {
            let d = sim.diagnostics();
            angular = angular.max((d.angular_momentum[(0, 1)] / j0 - 1.0).abs());
            stress = stress.max(sim.state().stress.iter().map(|s| s.amax()).fold(0.0, f64::max));
        }
    }
    Ok(Turn { angular, stress: stress / (DENSITY * RIM * RIM), kinetic: sim.diagnostics().kinetic / d0.kinetic })
}
