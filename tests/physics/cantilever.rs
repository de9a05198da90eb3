//! A clamp made of held grid nodes holds an SPH body (`mpmsph::cases::cantilever`):
//! it transmits the bending moment of a cantilever as SPH's own clamp of
//! held particles does, and the tip deflects as beam theory says.

use super::assert_case;
use mpmsph::prelude::*;
use mpmsph::scene::Scene;

/// A strip of length 0.5 m and depth 0.1 m (in every axis but x), clamped
/// over x < 0 and loaded on its free end by a shear traction (an axial one
/// in 1-D): the clamp's particles held by `particle_velocity` under pure SPH,
/// or material points held by their nodes with SPH beyond x = 0.
fn clamped<const D: usize>(cell: f64, nodes: bool) -> Scene
where
    nalgebra::Const<D>: mpmsph::math::Dim<D>,
{
    let list = |x: f64, rest: f64| mpmsph::cases::coordinates(D, x, rest);
    let clamp = if nodes {
        let mut s = "[[regions]]\nscheme = \"sph\"\nshape = { box = { lo = ".to_string();
        s += &format!("{}, hi = {} }} }}\n", list(0.0, -1.0), list(2.0, 2.0));
        for axis in 0..D {
            s += &format!(
                "[[node_velocity]]\nwhere = {{ box = {{ lo = {}, hi = {} }} }}\naxis = {axis}\nvalue = 0.0\n",
                list(-1.0, -1.0),
                list(1e-9, 2.0)
            );
        }
        s
    } else {
        format!(
            "[[particle_velocity]]\nwhere = {{ box = {{ lo = {}, hi = {} }} }}\nvelocity = {}\n",
            list(-1.0, -1.0),
            list(0.0, 2.0),
            list(0.0, 0.0)
        )
    };
    let (normal, load) = if D == 1 { ("stress = -1.0e4", "") } else { ("stress = 0.0", ", -1.0e3") };
    let shear = if D == 1 { String::new() } else { format!("shear = [0.0{load}{}]", ", 0.0".repeat(D - 2)) };
    let text = format!(
        r#"
name = "clamped"
dimension = {D}
default_scheme = "{scheme}"
[grid]
cell = {cell:?}
lo = {lo}
hi = {hi}
[materials.strip]
model = "linear_elastic"
young = 1.0e7
poisson = 0.3
density = 1000.0
{ideal}
[[bodies]]
material = "strip"
spacing = {spacing:?}
shape = {{ box = {{ lo = {blo}, hi = {bhi} }} }}
{clamp}
[[traction]]
where = {{ layers = {{ axis = 0, side = "max", count = 1 }} }}
normal = {n}
{normal}
{shear}
ramp = {{ rise = 0.01 }}
[run]
steps = 1
"#,
        scheme = if nodes { "mpm" } else { "sph" },
        lo = list(-4.0 * cell, -2.0 * cell),
        hi = list(0.5 + 2.0 * cell, 0.1 + 2.0 * cell),
        ideal = if D == 1 { "idealisation = \"bar\"" } else { "" },
        spacing = cell / 2.0,
        blo = list(-2.0 * cell, 0.0),
        bhi = list(0.5, 0.1),
        n = list(1.0, 0.0),
    );
    Scene::from_toml(&text, "clamped.toml").unwrap()
}

/// The free length's displacements after `steps` steps.
fn displacements<const D: usize>(cell: f64, nodes: bool, steps: u64) -> Vec<f64>
where
    nalgebra::Const<D>: mpmsph::math::Dim<D>,
{
    let s = clamped::<D>(cell, nodes);
    let mut sim = mpmsph::scene::simulation::<D, _, _>(&s, CubicSpline, s.numerics.shape_function).unwrap();
    let x0 = sim.state().x.clone();
    sim.run(steps, |_| {}).unwrap();
    let x = &sim.state().x;
    let x0 = &x0;
    (0..x.len()).filter(|&p| x0[p][0] > 0.0).flat_map(|p| (0..D).map(move |k| x[p][k] - x0[p][k])).collect()
}

/// Material points every node of which is held are a rigid clamp; beside
/// SPH particles they take SPH rows, so they hold the body exactly as SPH's
/// held particles do: the free length moves the same, to round-off, in 1-,
/// 2- and 3-D.
/// (Before, their grid rows read only held nodes, so they never strained:
/// the clamp carried no stress and held the body like a hinge.)
#[test]
fn a_clamp_of_held_nodes_holds_an_sph_body_as_held_sph_particles_do() {
    fn check<const D: usize>(cell: f64, steps: u64)
    where
        nalgebra::Const<D>: mpmsph::math::Dim<D>,
    {
        let sph = displacements::<D>(cell, false, steps);
        let nodes = displacements::<D>(cell, true, steps);
        assert_eq!(sph.len(), nodes.len());
        let scale = sph.iter().fold(0.0f64, |a, u| a.max(u.abs()));
        let diff = sph.iter().zip(&nodes).fold(0.0f64, |a, (s, n)| a.max((s - n).abs()));
        eprintln!("{D}-D: largest displacement {scale:.3e} m, largest difference {diff:.3e} m");
        assert!(scale > 0.0, "{D}-D: the load moved nothing");
        assert!(diff <= 1e-9 * scale, "{D}-D: the node clamp differs from SPH's by {:.2e} of the motion", diff / scale);
    }
    check::<1>(0.02, 2000);
    check::<2>(0.02, 1500);
    check::<3>(0.05, 300);
}

/// The validation case: tip deflection against Timoshenko at cell 0.02 m
/// (5 cells deep), within pure SPH's own error, at rest after the load's
/// hold, for the node clamp whole and with an MPM root.
#[test]
#[ignore = "slow: three cantilevers of 25,700 steps (about 2 minutes)"]
fn a_cantilever_held_by_an_mpm_clamp_deflects_as_beam_theory_says() {
    assert_case("cantilever");
}
