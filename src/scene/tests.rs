//! Scene parsing and building: defaults, errors with positions, the default scene.

use super::*;
use crate::cases::plate_hole::SCENE as PLATE;

#[test]
fn default_scene_builds_with_the_regions_it_names() {
    let scene = default_scene();
    let sim = scene.build().unwrap();
    let (sph, mpm) = sim.scheme_counts();
    assert!(sph > 0 && mpm > 0, "sph {sph}, mpm {mpm}");
    assert!(sim.active_effects().iter().any(|e| e == "damping"));
    assert!(!sim.active_effects().iter().any(|e| e.contains("viscosity")));
    // 12 transits of 50 spacings each (5 particles per radius), at 0.2
    // spacings per step.
    let expected = 12.0 * 50.0 / 0.2;
    assert!((sim.total_steps() as f64 / expected - 1.0).abs() < 0.01, "{}", sim.total_steps());
}

#[test]
fn scene_round_trips_through_toml() {
    let scene = default_scene();
    let again = Scene::from_toml(&scene.to_toml(), "again.toml").unwrap();
    assert_eq!(scene, again);
}

fn err(text: &str) -> String {
    Scene::from_toml(text, "bad.toml").unwrap_err().to_string()
}

#[test]
fn errors_name_file_line_column_and_field() {
    // An unknown key, on line 3.
    let e = err("dimension = 2\n[grid]\ncel = 0.1\nlo = [0.0, 0.0]\nhi = [1.0, 1.0]\n");
    assert!(e.starts_with("bad.toml:3:"), "{e}");
    assert!(e.contains("cel"), "{e}");
    // A value out of range, found after parsing, still located.
    let text = PLATE.replace("poisson = 0.3", "poisson = 0.7");
    let e = err(&text);
    assert!(e.contains("materials.copper.poisson") && e.contains("(-1, 0.5)"), "{e}");
    let line = text.lines().position(|l| l.starts_with("poisson = 0.7")).unwrap() + 1;
    assert!(e.starts_with(&format!("bad.toml:{line}:1:")), "{e} (key on line {line})");
    // A wrong type.
    let text = PLATE.replace("spacing = 0.0005", "spacing = \"fine\"");
    let line = text.lines().position(|l| l.starts_with("spacing = \"fine\"")).unwrap() + 1;
    let e = err(&text);
    assert!(e.starts_with(&format!("bad.toml:{line}:11:")) && e.contains("expected f64"), "{e}");
    // A value that is not a number, as a Python script may write one.
    let text = PLATE.replace("spacing = 0.0005", "spacing = np.float64(0.0005)");
    let line = text.lines().position(|l| l.starts_with("spacing = np.float64")).unwrap() + 1;
    let e = err(&text);
    assert!(e.starts_with(&format!("bad.toml:{line}:")), "{e}");
    assert!(
        e.contains("`bodies[0].spacing`") && e.contains("needs a number") && e.contains("np.float64(0.0005)"),
        "{e}"
    );
    // An unknown name: couplings are looked up when building (a program's
    // library may add its own), and the error is still located.
    let text = PLATE.replace("coupling = \"consistent\"", "coupling = \"magic\"");
    let dir = std::env::temp_dir().join(format!("mpmsph-bad-coupling-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.toml");
    std::fs::write(&file, &text).unwrap();
    let e = Scene::build_file(&file).err().expect("an unknown coupling is refused").to_string();
    let line = text.lines().position(|l| l.starts_with("coupling = \"magic\"")).unwrap() + 1;
    assert!(e.contains("numerics.coupling") && e.contains("allowed: consistent"), "{e}");
    assert!(e.contains(&format!("bad.toml:{line}:")), "{e} (key on line {line})");
    std::fs::remove_dir_all(&dir).unwrap();
    let e = err(&PLATE.replace("integrator = \"predictor-corrector\"", "integrator = \"rk4\""));
    assert!(e.contains("rk4") && e.contains("leapfrog"), "{e}");
}

#[test]
fn plastic_constants_are_checked_by_their_models_and_named_by_their_scene_path() {
    let scene = crate::cases::biaxial::PLASTIC_SCENE_2D;
    let e = err(&scene.replace("friction_angle = 5.0", "friction_angle = 95.0"));
    assert!(e.contains("materials.soil.friction_angle") && e.contains("[0, 90)"), "{e}");
    let e = err(&scene.replace("dilatancy_angle = 0.0", "dilatancy_angle = 10.0"));
    assert!(e.contains("materials.soil.dilatancy_angle"), "{e}");
    let e = err(&scene.replace("yield_stress = 5.0e4", "yield_stress = -5.0e4"));
    assert!(e.contains("materials.metal.yield_stress"), "{e}");
    let e = err(&scene.replace("hardening = 1.28e9", "hardening = 1.28e9\nidealisation = \"plane_stress\""));
    assert!(e.contains("materials.metal.idealisation") && e.contains("plane stress"), "{e}");
}

#[test]
fn layers_select_the_same_rows_at_every_resolution() {
    for factor in [1.0, 2.0] {
        let scene = default_scene().refined(factor);
        let dp = scene.bodies[0].spacing;
        // Two layers top and bottom of a square plate W/dp particles wide.
        let per_row = (0.1 / dp).round() as usize;
        let s = crate::scene::simulation::<2, _, _>(&scene, crate::kernel::CubicSpline, crate::shape::Gimp).unwrap();
        let n: usize = s.model.bcs.velocity.iter().map(|v| v.particles.len()).sum();
        assert_eq!(n, 4 * per_row, "spacing {dp}");
    }
}

#[test]
fn probe_fields_are_checked_against_the_dimension() {
    assert_eq!(ProbeField::parse("stress_xy", 2), Some(ProbeField::Stress(0, 1)));
    assert_eq!(ProbeField::parse("displacement_z", 3), Some(ProbeField::Displacement(2)));
    assert_eq!(ProbeField::parse("stress_zz", 2), None);
    assert_eq!(ProbeField::parse("stress_x", 2), None);
    let e = err(&PLATE.replace("\"stress_xx\"", "\"stress_zz\""));
    assert!(e.contains("output.probe[0].fields") && e.contains("stress_zz"), "{e}");
}

#[test]
fn impossible_scenes_are_refused_when_built() {
    let base = default_scene();
    // A step above the stability limit.
    let mut s = base.clone();
    s.numerics.dt = Some(1e-3);
    let e = s.build().err().unwrap().to_string();
    assert!(e.contains("numerics.dt") && e.contains("stability limit"), "{e}");
    // A selection that selects nothing.
    let mut s = base.clone();
    s.particle_velocity[0].select = SelectSpec::Shape(ShapeSpec::Box { lo: vec![5.0, 5.0], hi: vec![6.0, 6.0] });
    let e = s.build().err().unwrap().to_string();
    assert!(e.contains("particle_velocity[0].where") && e.contains("no particles"), "{e}");
    // A body partly outside the grid.
    let mut s = base.clone();
    s.grid.lo = Some(vec![0.0, 0.0]);
    s.grid.hi = Some(vec![0.05, 0.05]);
    s.grid.pad_cells = None;
    let e = s.build().err().unwrap().to_string();
    assert!(e.contains("bodies[0]") && e.contains("outside the grid"), "{e}");
    // Two bodies in the same place.
    let mut s = base.clone();
    s.bodies.push(s.bodies[0].clone());
    let e = s.build().err().unwrap().to_string();
    assert!(e.contains("bodies[1]") && e.contains("overlaps bodies[0]"), "{e}");
    // A shear traction with a component along its normal.
    let mut s = base.clone();
    let select = s.particle_velocity[0].select.clone();
    let ramp = RampSpec::default();
    s.traction.push(TractionSpec { select, normal: vec![0.0, 1.0], stress: 0.0, shear: Some(vec![1.0, 2.0]), ramp });
    let e = s.build().err().unwrap().to_string();
    assert!(e.contains("traction[0].shear") && e.contains("along the normal"), "{e}");
    // Coordinates of the wrong dimension.
    let mut s = base;
    s.effects.gravity = Some(vec![0.0, -9.8, 0.0]);
    let e = s.build().err().unwrap().to_string();
    assert!(e.contains("effects.gravity") && e.contains("2 numbers"), "{e}");
}

#[test]
fn a_node_mass_cutoff_is_a_fraction_of_the_lightest_particle_and_out_of_range_is_refused() {
    let text = crate::cases::cell_crossing::SCENE_2D.replace("dt = 1.2e-6", "dt = 1.2e-6\nnode_mass_cutoff = 1.5");
    let e = err(&text);
    assert!(e.contains("numerics.node_mass_cutoff") && e.contains("[0, 1)"), "{e}");
    let mut scene = Scene::from_toml(crate::cases::cell_crossing::SCENE_2D, "cc.toml").unwrap();
    scene.numerics.node_mass_cutoff = 0.05;
    let sim = super::simulation::<2, _, _>(&scene, crate::kernel::CubicSpline, crate::shape::Linear).unwrap();
    let lightest = sim.model.particles.mass.iter().copied().fold(f64::INFINITY, f64::min);
    assert!((sim.model.mass_cutoff / lightest - 0.05).abs() < 1e-12, "{} kg", sim.model.mass_cutoff);
}

#[test]
fn least_squares_nodal_velocities_are_refused_with_gimp_and_named_by_their_scene_path() {
    let text =
        crate::cases::cell_crossing::SCENE_2D.replace("dt = 1.2e-6", "dt = 1.2e-6\nnodal_velocity = \"least_squares\"");
    let scene = Scene::from_toml(&text, "cc.toml").unwrap();
    assert_eq!(scene.numerics.nodal_velocity, NodalRule::LeastSquares);
    let e = scene.build().err().map(|e| e.to_string()).unwrap_or_default();
    assert!(e.contains("numerics.nodal_velocity") && e.contains("gimp"), "{e}");
    let linear = text.replace("shape_function = \"gimp\"", "shape_function = \"linear\"");
    assert!(Scene::from_toml(&linear, "cc.toml").unwrap().build().is_ok());
    let e = err(&text.replace("\"least_squares\"", "\"fitted\""));
    assert!(e.contains("fitted") && e.contains("least_squares"), "{e}");
}

#[test]
fn a_scene_that_retypes_switches_the_particles_that_cross_into_another_region() {
    let text = include_str!("../../scenes/hard/through_regions_2d.toml");
    // The scene's one-way coupling, and the consistent one, which rebuilds
    // its shares and band correction on every step that switches a particle.
    for coupling in ["paper", "consistent"] {
        let text = text.replace("coupling = \"paper\"", &format!("coupling = \"{coupling}\""));
        let scene = Scene::from_toml(&text, "through_regions_2d.toml").unwrap();
        let mut sim = super::simulation::<2, _, _>(&scene, crate::kernel::CubicSpline, crate::shape::Gimp).unwrap();
        let x0 = sim.state().x.clone();
        let steps = scene.run.total_steps(sim.dt());
        sim.run(steps, |_| {}).unwrap();
        let crossed = (0..x0.len()).filter(|&p| x0[p][0] < 0.3 && sim.state().x[p][0] >= 0.3).count();
        assert!(
            crossed > 0 && sim.retyped() == crossed as u64,
            "{coupling}: {} switches, {crossed} crossed",
            sim.retyped()
        );
        let smax = sim.state().stress.iter().map(|s| s.amax()).fold(0.0, f64::max);
        assert!(smax < 1e-12 * 8960.0 * 3779.6 * 150.0, "{coupling}: stress {smax:e}");
    }
    // Re-typing without regions is refused.
    let no_regions = text
        .lines()
        .filter(|l| {
            !l.starts_with("[[regions]]")
                && !l.starts_with("scheme =")
                && !l.starts_with("shape = { box = { lo = [-10.0")
        })
        .collect::<Vec<_>>()
        .join("\n");
    let e = err(&no_regions);
    assert!(e.contains("retype") && e.contains("region"), "{e}");
}

#[test]
fn the_default_scene_is_the_plate_file_at_the_demo_resolution() {
    use crate::cases::plate_hole::{Resolution, scene};
    assert_eq!(super::default_scene(), scene(Resolution::Demo));
}

#[test]
fn a_run_to_an_end_time_ends_on_it_and_one_by_steps_on_its_last_step() {
    let mut s = Scene::from_toml(crate::cases::bar::COMPRESSION_SCENE, "bar.toml").unwrap();
    let dt = s.build().unwrap().dt();
    // 10.37 steps: ten of the scene's step and a last one of 0.37.
    let end = 10.37 * dt;
    s.run.end_time = Some(end);
    s.run.steps = None;
    let mut r = s.build().unwrap();
    assert_eq!(r.total_steps(), 11);
    while r.step() < r.total_steps() {
        r.advance(1).unwrap();
    }
    assert_eq!((r.step(), r.time()), (11, end), "the last step lands on the end time");
    assert_eq!(r.dt(), dt, "and the step size stays");
    s.run.end_time = None;
    s.run.steps = Some(11);
    let mut r = s.build().unwrap();
    r.advance(11).unwrap();
    assert!((r.time() / (11.0 * dt) - 1.0).abs() < 1e-12, "a run by steps takes whole steps");
}

#[test]
fn a_sliding_grip_holds_one_component_and_lets_the_body_slide() {
    let text = |axes: &str| {
        format!(
            r#"
dimension = 2
default_scheme = "mpm"
[grid]
cell = 0.1
pad_cells = 2.0
[materials.steel]
model = "linear_elastic"
young = 2.0e11
poisson = 0.3
density = 7850.0
[[bodies]]
material = "steel"
spacing = 0.05
shape = {{ box = {{ lo = [0.0, 0.0], hi = [1.0, 0.5] }} }}
[[particle_velocity]]
where = {{ layers = {{ axis = 1, side = "min", count = 1 }} }}
velocity = [0.0, 0.0]
{axes}
[[initial_velocity]]
velocity = [1.0, 0.0]
[run]
steps = 60
"#
        )
    };
    let run = |axes: &str| {
        let scene = Scene::from_toml(&text(axes), "grip.toml").unwrap();
        let mut sim = super::simulation::<2, _, _>(&scene, crate::kernel::CubicSpline, crate::shape::Gimp).unwrap();
        sim.run(60, |_| {}).unwrap();
        let st = sim.state();
        let dv = st.v.iter().map(|v| (v - crate::math::Vector::<2>::new(1.0, 0.0)).amax()).fold(0.0, f64::max);
        let s = st.stress.iter().map(|s| s.amax()).fold(0.0, f64::max);
        (dv, s)
    };
    // Holding y only: the body slides at 1 m/s along its grip, unstrained
    // (ρ c v = 4e7 Pa).
    let (dv, s) = run("axes = [1]");
    assert!(dv < 1e-12 && s < 1e-3, "sliding grip: velocity error {dv:e}, stress {s:e} Pa");
    // Holding both components stops the layer: the body shears.
    let (dv, s) = run("");
    assert!(dv > 0.1 && s > 1e5, "a full grip holds the layer: velocity change {dv:e}, stress {s:e} Pa");
    let e = Scene::from_toml(&text("axes = [2]"), "grip.toml").unwrap_err().to_string();
    assert!(e.contains("particle_velocity[0].axes") && e.contains("below 2"), "{e}");
}

#[test]
fn hourglass_control_is_on_by_default_for_sph_under_an_adjoint_coupling_and_can_be_turned_off() {
    use crate::coupling::adjoint::Hourglass;
    let build = |text: &str| {
        crate::scene::simulation::<2, _, _>(
            &Scene::from_toml(text, "s.toml").unwrap(),
            crate::kernel::CubicSpline,
            crate::shape::Gimp,
        )
        .map(|s| s.model.hourglass)
    };
    assert_eq!(build(PLATE).unwrap(), Some(Hourglass::DEFAULT));
    let off = PLATE.replace("[effects]", "[effects]\nhourglass = false");
    assert_eq!(build(&off).unwrap(), None);
    let custom = PLATE.replace("[effects]", "[effects]\nhourglass = { coefficient = 0.2, stiffness = 0.0 }");
    assert_eq!(build(&custom).unwrap(), Some(Hourglass { coefficient: 0.2, stiffness: 0.0 }));
    let s = Scene::from_toml(&custom, "s.toml").unwrap();
    assert_eq!(Scene::from_toml(&s.to_toml(), "again.toml").unwrap(), s);
    // The paper's coupling has none, and refuses one asked for by name.
    let paper = PLATE.replace("coupling = \"consistent\"", "coupling = \"paper\"");
    assert_eq!(build(&paper).unwrap(), None);
    let e = build(&paper.replace("[effects]", "[effects]\nhourglass = true")).map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("effects.hourglass") && e.contains("adjoint"), "{e}");
    // Pure MPM: no SPH pair to control.
    let mpm = PLATE.replace("scheme = \"sph\"", "scheme = \"mpm\"");
    assert_eq!(build(&mpm).unwrap(), None);
    let e = err(&PLATE.replace("[effects]", "[effects]\nhourglass = 1"));
    assert!(e.contains("effects.hourglass") && e.contains("`true`, `false`"), "{e}");
    let e = err(&PLATE.replace("[effects]", "[effects]\nhourglass = { coefficient = 0.1 }"));
    assert!(e.contains("effects.hourglass") && e.contains("stiffness"), "{e}");
}
