//! Shocks: two halves of a copper bar driven into each other at ±V. The
//! exact solution (physics reference §13.4) has a front leaving the plane of
//! impact at the wave speed c each way and, behind it, the bar at rest under
//! σ = −ρ c V. Without a dissipation of its own a grid scheme rings behind the
//! front; the bulk viscosity of material points must leave the plateau flat
//! to 2 % and the front within 2 cells of c t, at every resolution, for MPM
//! and for a bar half SPH (with its artificial viscosity) and half MPM; and
//! in plane strain, for a strip held laterally.

use mpmsph::prelude::*;
use mpmsph::scene::Scene;

const E: f64 = 1.28e11;
const RHO: f64 = 8960.0;
const V: f64 = 10.0;

/// What a bar shows at t = 0.3 m / c: the plateau's worst stress error (of
/// ρ c V) and worst velocity (of V) over the inner half of the shocked part,
/// and the fronts' worst distance from ±c t, in cells.
struct Riemann {
    stress: f64,
    velocity: f64,
    front_cells: f64,
}

fn scene(cell: f64, coupled: bool, bulk_viscosity: bool) -> Scene {
    let c = (E / RHO).sqrt();
    let regions =
        if coupled { "[[regions]]\nscheme = \"sph\"\nshape = { box = { lo = [-1.0], hi = [0.0] } }\n" } else { "" };
    let effects = match (bulk_viscosity, coupled) {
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
shape_function = "gimp"
integrator = "predictor-corrector"
courant = 0.2
[run]
end_time = {end}
"#,
        spacing = cell / 2.0,
        end = 0.3 / c,
    );
    Scene::from_toml(&text, "riemann.toml").unwrap()
}

fn riemann(cell: f64, coupled: bool, bulk_viscosity: bool) -> Riemann {
    let s = scene(cell, coupled, bulk_viscosity);
    let c = (E / RHO).sqrt();
    let mut sim = mpmsph::scene::simulation::<1, _, _>(&s, CubicSpline, Gimp).unwrap();
    let end = s.run.end_time.unwrap();
    while sim.time + sim.dt() < end {
        sim.advance().unwrap();
    }
    sim.advance_to(end).unwrap();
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
    let front_cells = ((-left - front).abs()).max((right - front).abs()) / cell;
    let label = if coupled { "coupled" } else { "MPM" };
    eprintln!(
        "riemann {label} cell {cell} bulk viscosity {bulk_viscosity}: plateau stress {stress:.2e}, velocity {velocity:.2e}, front {front_cells:.2} cells"
    );
    Riemann { stress, velocity, front_cells }
}

#[test]
fn a_riemann_plateau_is_flat_and_its_front_in_place_with_the_bulk_viscosity() {
    // From 30 cells of travel on (the front at 0.3 m, cells of 1 cm and less).
    for cell in [0.01, 0.005, 0.0025] {
        for coupled in [false, true] {
            let r = riemann(cell, coupled, true);
            assert!(r.stress < 0.02, "cell {cell}, coupled {coupled}: plateau stress off by {:.3}", r.stress);
            assert!(r.front_cells < 2.0, "cell {cell}, coupled {coupled}: front {:.2} cells off", r.front_cells);
            // A pure MPM bar keeps, at the two points beside the plane of
            // impact, the part of the initial jump of velocity that its
            // grid cannot see (FLIP's null space): no force ever acts on
            // it, and it moves nothing (points move with the grid).
            if coupled {
                assert!(r.velocity < 0.02, "cell {cell}: plateau velocity {:.3} V", r.velocity);
            }
        }
    }
    // Without it MPM rings behind the front far beyond the bound.
    let r = riemann(0.01, false, false);
    assert!(r.stress > 0.1, "MPM without the bulk viscosity rings only {:.3}", r.stress);
}

#[test]
fn a_bad_bulk_viscosity_is_refused_naming_its_field() {
    let mut s = scene(0.02, false, true);
    s.effects.bulk_viscosity = Some(mpmsph::mpm::BulkViscosity { linear: -1.0, quadratic: 1.5 });
    let e = mpmsph::scene::simulation::<1, _, _>(&s, CubicSpline, Gimp).err().expect("refused").to_string();
    assert!(e.contains("effects.bulk_viscosity.linear"), "{e}");
    s.effects.bulk_viscosity = Some(mpmsph::mpm::BulkViscosity { linear: 0.0, quadratic: 0.0 });
    let e = mpmsph::scene::simulation::<1, _, _>(&s, CubicSpline, Gimp).err().expect("refused").to_string();
    assert!(e.contains("effects.bulk_viscosity"), "{e}");
    // Named, it is listed among the active effects.
    let runner = scene(0.02, false, true).build().unwrap();
    assert!(runner.active_effects().iter().any(|e| e.starts_with("bulk viscosity")), "{:?}", runner.active_effects());
}

/// The same bar in 2-D, a strip held laterally (uniaxial strain, so the
/// front runs at the dilatational speed c_p and the plateau is −ρ c_p V):
/// the plateau's worst stress error over the inner half of the shocked part.
fn riemann_2d(bulk_viscosity: bool) -> f64 {
    let text = String::from(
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
young = 1.28e11
poisson = 0.3
density = 8960.0
[[bodies]]
material = "copper"
spacing = 0.005
shape = { box = { lo = [-0.5, 0.0], hi = [0.5, 0.1] } }
[[initial_velocity]]
where = { box = { lo = [-1.0, -1.0], hi = [0.0, 1.0] } }
velocity = [10.0, 0.0]
[[initial_velocity]]
where = { box = { lo = [0.0, -1.0], hi = [1.0, 1.0] } }
velocity = [-10.0, 0.0]
[[particle_velocity]]
where = { box = { lo = [-1.0, -1.0], hi = [1.0, 1.0] } }
velocity = [0.0, 0.0]
axes = [1]
[effects]
"#,
    ) + if bulk_viscosity { "bulk_viscosity = {}\n" } else { "" }
        + r#"
[numerics]
shape_function = "gimp"
courant = 0.2
[run]
steps = 1
"#;
    let s = Scene::from_toml(&text, "riemann-2d.toml").unwrap();
    let mut sim = mpmsph::scene::simulation::<2, _, _>(&s, CubicSpline, Gimp).unwrap();
    let cp = (E * 0.7 / (1.3 * 0.4) / RHO).sqrt();
    let end = 0.27 / cp;
    while sim.time + sim.dt() < end {
        sim.advance().unwrap();
    }
    sim.advance_to(end).unwrap();
    let (st, sigma) = (sim.state(), RHO * cp * V);
    let worst = (0..st.len())
        .filter(|&p| st.x[p][0].abs() < 0.5 * cp * sim.time)
        .map(|p| (st.stress[p][(0, 0)] / -sigma - 1.0).abs())
        .fold(0.0, f64::max);
    eprintln!("riemann 2-D MPM cell 0.01 bulk viscosity {bulk_viscosity}: plateau stress {worst:.2e}");
    worst
}

#[test]
fn a_riemann_plateau_in_plane_strain_is_flat_with_the_bulk_viscosity() {
    let with = riemann_2d(true);
    assert!(with < 0.02, "2-D plateau stress off by {with:.3}");
    let without = riemann_2d(false);
    assert!(without > 0.1, "2-D MPM without the bulk viscosity rings only {without:.3}");
}
