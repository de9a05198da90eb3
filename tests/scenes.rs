//! Running scenes: a run stopped at a checkpoint and resumed is bit for bit
//! the run that never stopped, the thread count changes no bit, and a run
//! that goes non-finite keeps what it wrote and writes its last finite state.

mod common;

use mpmsph::integrate::IntegratorKind;
use mpmsph::scene::{self, RunOptions, Scene};
use std::path::{Path, PathBuf};

/// The default scene (coupled plate with a hole, 5 particles per radius),
/// cut to `steps` steps with a frame every 20.
fn short_scene(steps: u64, integrator: IntegratorKind) -> Scene {
    let mut s = scene::default_scene();
    s.run.end_time = None;
    s.run.steps = Some(steps);
    s.output.vtk_every = Some(20);
    s.output.von_mises_png = false;
    s.numerics.integrator = integrator;
    // Velocity-dependent forces make the leapfrog's cached acceleration
    // matter: recomputing it on resume would change the next step.
    s.effects.artificial_viscosity = Some(mpmsph::sph::ArtificialViscosity::default());
    s
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mpmsph-scenes-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run(scene: &Scene, out: &Path, options: &RunOptions) -> Result<scene::RunSummary, mpmsph::error::Error> {
    let mut r = scene.build()?;
    scene::execute(&mut *r, out, options, |_, _| {})
}

#[test]
fn a_resumed_run_is_bit_for_bit_the_uninterrupted_one() {
    for integrator in [IntegratorKind::Leapfrog, IntegratorKind::PredictorCorrector] {
        let scene = short_scene(60, integrator);
        let (a, b) = (dir(&format!("whole-{}", integrator.name())), dir(&format!("parts-{}", integrator.name())));
        let whole = run(&scene, &a, &RunOptions::default()).unwrap();
        // Stopped at step 30 (checkpoints at 20 and 30), then resumed.
        let first = RunOptions { checkpoint_every: Some(20), until_step: Some(30), ..Default::default() };
        let part = run(&scene, &b, &first).unwrap();
        assert_eq!(part.end.step, 30);
        assert!(part.stopped.as_deref().is_some_and(|s| s.contains("step 30")), "{:?}", part.stopped);
        let rest = run(&scene, &b, &RunOptions { resume: true, ..Default::default() }).unwrap();
        assert_eq!(rest.resumed_from, 30);
        assert!(rest.stopped.is_none());
        let name = integrator.name();
        assert_eq!(whole.end.kinetic.to_bits(), rest.end.kinetic.to_bits(), "{name}: kinetic energy");
        assert_eq!(whole.end.internal.to_bits(), rest.end.internal.to_bits(), "{name}: stress work");
        for frame in ["particles_000040.vtu", "particles_000060.vtu"] {
            let (x, y) = (std::fs::read(a.join(frame)).unwrap(), std::fs::read(b.join(frame)).unwrap());
            assert!(x == y, "{name}: {frame} differs between the whole and the resumed run");
        }
        // The resumed run's collection lists the frames of both parts, and
        // the frame of the step the first part was asked to stop at.
        let pvd = std::fs::read_to_string(b.join("particles.pvd")).unwrap();
        for f in [0, 20, 30, 40, 60] {
            assert!(pvd.contains(&format!("particles_{f:06}.vtu")), "{pvd}");
        }
        // A checkpoint is refused by a scene with other physics...
        let mut other = scene.clone();
        other.effects.damping = Some(1.0);
        let e = run(&other, &b, &RunOptions { resume: true, ..Default::default() }).unwrap_err();
        assert!(e.to_string().contains("other bodies, materials"), "{e}");
        // ... and taken by one that differs in its name, length or output only.
        if integrator == IntegratorKind::Leapfrog {
            let mut renamed = scene.clone();
            renamed.name = "another-name".into();
            renamed.output.vtk_every = Some(7);
            renamed.run.steps = Some(70);
            run(&scene, &b, &first).unwrap();
            let longer = run(&renamed, &b, &RunOptions { resume: true, ..Default::default() }).unwrap();
            assert_eq!((longer.resumed_from, longer.end.step), (30, 70));
        }
        std::fs::remove_dir_all(&a).ok();
        std::fs::remove_dir_all(&b).ok();
    }
}

/// An interrupt (the flag a SIGINT handler sets) stops the run after the
/// step under way with a checkpoint, that step's frame and a summary that
/// says so; resumed, it ends bit for bit where the uninterrupted run does.
#[test]
fn an_interrupted_run_stops_after_a_whole_step_and_resumes_exactly() {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};
    let scene = short_scene(60, IntegratorKind::PredictorCorrector);
    let (a, b) = (dir("interrupt-whole"), dir("interrupt-parts"));
    let whole = run(&scene, &a, &RunOptions::default()).unwrap();
    let flag = Arc::new(AtomicBool::new(false));
    let options = RunOptions { interrupt: Some(Arc::clone(&flag)), ..Default::default() };
    let mut r = scene.build().unwrap();
    let e = scene::execute(&mut *r, &b, &options, |step, _| {
        if step == 27 {
            flag.store(true, Ordering::Relaxed);
        }
    })
    .unwrap_err();
    assert!(matches!(e, mpmsph::error::Error::Interrupted { step: 27, .. }), "{e}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(b.join("summary.json")).unwrap()).unwrap();
    assert!(summary["stopped"].as_str().is_some_and(|s| s.contains("interrupted")), "{summary}");
    assert_eq!(summary["end"]["step"].as_u64(), Some(27));
    assert!(b.join("particles_000027.vtu").exists() && b.join("checkpoint.bin").exists());
    let rest = run(&scene, &b, &RunOptions { resume: true, ..Default::default() }).unwrap();
    assert_eq!((rest.resumed_from, rest.end.step), (27, 60));
    assert_eq!(whole.end.kinetic.to_bits(), rest.end.kinetic.to_bits());
    let frame = "particles_000060.vtu";
    assert!(std::fs::read(a.join(frame)).unwrap() == std::fs::read(b.join(frame)).unwrap(), "{frame} differs");
    std::fs::remove_dir_all(&a).ok();
    std::fs::remove_dir_all(&b).ok();
}

#[test]
fn a_scene_gives_the_same_bits_on_one_thread_and_on_two() {
    let scene = {
        let mut s = short_scene(20, IntegratorKind::Leapfrog);
        s.effects.artificial_stress = Some(mpmsph::sph::ArtificialStress::default());
        s
    };
    let frames: Vec<Vec<u8>> = [1, 2]
        .iter()
        .map(|&n| {
            let out = dir(&format!("threads-{n}"));
            let pool = rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap();
            pool.install(|| run(&scene, &out, &RunOptions::default())).unwrap();
            let bytes = std::fs::read(out.join("particles_000020.vtu")).unwrap();
            std::fs::remove_dir_all(&out).ok();
            bytes
        })
        .collect();
    assert!(frames[0] == frames[1], "1 and 2 threads wrote different frames");
}

#[test]
fn a_run_that_goes_non_finite_keeps_its_frames_and_writes_the_last_finite_state() {
    // Courant 1 (the largest a scene may ask for) with no dissipation is
    // beyond what the predictor-corrector survives on this plate (0.3 is
    // stable, 0.4 is not): a mode grows until a field is non-finite.
    let mut scene = short_scene(4000, IntegratorKind::PredictorCorrector);
    scene.numerics.courant = 1.0;
    scene.effects.artificial_viscosity = None;
    scene.effects.damping = None;
    scene.output.vtk_every = Some(100);
    let out = dir("blow-up");
    let e = run(&scene, &out, &RunOptions::default()).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("non-finite") && msg.contains("particle"), "{msg}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let step = summary["end"]["step"].as_u64().unwrap();
    assert!(summary["stopped"].as_str().unwrap().contains("non-finite"));
    let last = out.join(format!("particles_{step:06}_last_finite.vtu"));
    let text = std::fs::read(&last).unwrap();
    assert!(!text.is_empty());
    let pvd = std::fs::read_to_string(out.join("particles.pvd")).unwrap();
    assert!(pvd.contains(&format!("particles_{step:06}_last_finite.vtu")) && pvd.contains("particles_000000.vtu"));
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn a_resumed_plastic_run_carries_the_material_history() {
    // The elastic-plastic bar yields during its load ramp: a checkpoint that
    // lost the plastic strains would resume a different bar.
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/bar_plastic.toml");
    let mut scene = Scene::from_file(Path::new(path)).unwrap();
    scene.run.end_time = None;
    scene.run.steps = Some(4000);
    scene.output.vtk_every = Some(2000);
    scene.output.probe.clear();
    let (a, b) = (dir("plastic-whole"), dir("plastic-parts"));
    run(&scene, &a, &RunOptions::default()).unwrap();
    run(&scene, &b, &RunOptions { checkpoint_every: Some(1500), until_step: Some(1500), ..Default::default() })
        .unwrap();
    run(&scene, &b, &RunOptions { resume: true, ..Default::default() }).unwrap();
    let frame = "particles_004000.vtu";
    assert!(std::fs::read(a.join(frame)).unwrap() == std::fs::read(b.join(frame)).unwrap(), "{frame} differs");
    std::fs::remove_dir_all(&a).ok();
    std::fs::remove_dir_all(&b).ok();
}

/// A 1-D rock column on a held base under gravity, `scheme` everywhere
/// (or `coupled`: SPH on 0.3 < x < 0.7, MPM around it),
/// with the geostatic initial stress σ(x) = −ρg(L − x).
fn column(scheme: &str) -> Scene {
    let stress = "[[initial_stress]]\nexpression = [[\"-2000.0 * 9.81 * (1.0 - x)\"]]\n";
    // The base holds the column through the grid in MPM (its nodes carry the
    // reaction), through its lowest particle layers in SPH.
    let (scheme, region) = match scheme {
        "coupled" => ("mpm", "[[regions]]\nscheme = \"sph\"\nshape = { box = { lo = [0.3], hi = [0.7] } }\n"),
        s => (s, ""),
    };
    let base = if scheme == "mpm" {
        "[[node_velocity]]\nwhere = { box = { lo = [-0.2], hi = [0.01] } }\naxis = 0\nvalue = 0.0\n"
    } else {
        "[[particle_velocity]]\nwhere = { layers = { axis = 0, side = \"min\", count = 2 } }\nvelocity = [0.0]\n"
    };
    let text = format!(
        r#"
name = "column"
dimension = 1
default_scheme = "{scheme}"
[grid]
cell = 0.05
lo = [-0.1]
hi = [1.2]
[materials.rock]
model = "linear_elastic"
young = 1.0e7
poisson = 0.0
density = 2000.0
[[bodies]]
material = "rock"
spacing = 0.025
shape = {{ box = {{ lo = [0.0], hi = [1.0] }} }}
{region}
{base}
{stress}
[effects]
gravity = [-9.81]
[numerics]
courant = 0.2
[run]
end_time = 0.0141
"#
    );
    Scene::from_toml(&text, "column.toml").unwrap()
}

/// Initial stress as an expression of position: a column that starts in
/// its geostatic equilibrium σ' + ρg = 0 stays at rest, where one that
/// starts unstressed falls into its first mode (a quarter period, T/4 =
/// L/c = 14.1 ms, is when it moves fastest).
#[test]
fn a_geostatic_initial_stress_holds_a_column_at_rest() {
    // Kinetic energy at the end, prestressed over unstressed.
    let compare = |label: &str, held: &Scene| {
        let mut free = held.clone();
        free.initial_stress.clear();
        let (dir_a, dir_b) = (dir(&format!("column-free-{label}")), dir(&format!("column-held-{label}")));
        let free = run(&free, &dir_a, &RunOptions::default()).unwrap();
        let held = run(held, &dir_b, &RunOptions::default()).unwrap();
        let ratio = held.end.kinetic / free.end.kinetic;
        println!(
            "{label}: kinetic energy at T/4 {:.3e} J prestressed, {:.3e} J not (ratio {ratio:.2e})",
            held.end.kinetic, free.end.kinetic
        );
        assert!(free.end.kinetic > 0.0 && ratio < 1e-4, "{label}: ratio {ratio:.3e}");
        std::fs::remove_dir_all(&dir_a).ok();
        std::fs::remove_dir_all(&dir_b).ok();
    };
    for scheme in ["mpm", "sph", "coupled"] {
        compare(scheme, &column(scheme));
    }
    // In 2-D, `scenes/geostatic_2d.toml`: a coupled column on a held base
    // between rollers, σ_xx = K₀σ_yy.
    compare(
        "2-D",
        &Scene::from_file(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/geostatic_2d.toml"))).unwrap(),
    );
}

/// Initial velocity as an expression: a rigid rotation v = ω × x is given
/// to every particle exactly; a bad expression is refused at its field when
/// the scene is read, and a non-finite value at the particle where it is.
#[test]
fn initial_velocity_and_stress_expressions_are_exact_and_checked() {
    use mpmsph::kernel::CubicSpline;
    let base = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/biaxial_2d.toml")).unwrap();
    let spin = format!("{base}\n[[initial_velocity]]\nexpression = [\"-3.0 * (y - 0.5)\", \"3.0 * (x - 0.5)\"]\n");
    let scene = Scene::from_toml(&spin, "spin.toml").unwrap();
    let sim = mpmsph::scene::simulation::<2, _, _>(&scene, CubicSpline, scene.numerics.shape_function).unwrap();
    let st = sim.state();
    for (x, v) in st.x.iter().zip(&st.v) {
        let want = [-3.0 * (x[1] - 0.5), 3.0 * (x[0] - 0.5)];
        assert!((v[0] - want[0]).abs() <= 1e-14 && (v[1] - want[1]).abs() <= 1e-14, "{v:?} at {x:?}");
    }
    let refuse = |extra: &str| Scene::from_toml(&format!("{base}\n{extra}"), "bad.toml").unwrap_err().to_string();
    let e = refuse("[[initial_velocity]]\nexpression = [\"2.0 * omega\", \"0.0\"]\n");
    assert!(e.contains("`initial_velocity[0].expression[0]`") && e.contains("`omega`"), "{e}");
    let e = refuse("[[initial_velocity]]\nexpression = [\"2.0 * (x\", \"0.0\"]\n");
    assert!(e.contains("`initial_velocity[0].expression[0]`"), "{e}");
    let e = refuse("[[initial_velocity]]\nexpression = [\"x\"]\n");
    assert!(e.contains("needs 2 expressions"), "{e}");
    let e = refuse("[[initial_stress]]\nstress = [[1.0, 2.0], [3.0, 4.0]]\n");
    assert!(e.contains("`initial_stress[0].stress`") && e.contains("symmetric"), "{e}");
    let log = format!("{base}\n[[initial_velocity]]\nexpression = [\"log(x - 0.5)\", \"0.0\"]\n");
    let e = Scene::from_toml(&log, "log.toml").unwrap().build().err().unwrap().to_string();
    assert!(e.contains("`initial_velocity[0].expression[0]`") && e.contains("NaN at ("), "{e}");
    let shear = format!("{base}\n[[initial_stress]]\nexpression = [[\"0.0\", \"x\"], [\"y\", \"0.0\"]]\n");
    let e = Scene::from_toml(&shear, "shear.toml").unwrap().build().err().unwrap().to_string();
    assert!(e.contains("`initial_stress[0].expression`") && e.contains("not symmetric at ("), "{e}");
}

/// Time series: `history.csv` every 10 steps and a probe every 20, on a
/// free coupled block translating at (1, 0.5) m/s. A rigid translation
/// keeps the momentum, the kinetic energy and the angular momentum about
/// the origin, and moves each probed particle by v·t; the series survive a
/// stop and resume unchanged.
#[test]
fn history_and_probe_series_follow_a_rigid_translation_through_a_resume() {
    let mut scene =
        Scene::from_file(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/biaxial_2d.toml"))).unwrap();
    scene.traction.clear();
    scene.effects = Default::default();
    scene.run = scene::RunSpec { end_time: None, steps: Some(60) };
    scene.output.vtk_every = None;
    scene.output.history_every = Some(10);
    scene.output.probe[0].every = Some(20);
    scene.output.probe[0].fields.push("displacement_x".into());
    scene.output.von_mises_png = false;
    scene.initial_velocity = Scene::from_toml(
        &format!("{}\n[[initial_velocity]]\nexpression = [\"1.0\", \"0.5\"]\n", scene.to_toml()),
        "v.toml",
    )
    .unwrap()
    .initial_velocity;
    let (a, b) = (dir("series-whole"), dir("series-parts"));
    run(&scene, &a, &RunOptions::default()).unwrap();
    run(&scene, &b, &RunOptions { until_step: Some(25), ..Default::default() }).unwrap();
    run(&scene, &b, &RunOptions { resume: true, ..Default::default() }).unwrap();
    // The resumed series is the whole one plus the sample of the step it
    // stopped at (as its frame is).
    for f in ["history.csv", &format!("probe_{}.csv", scene.output.probe[0].name)] {
        let whole = std::fs::read_to_string(a.join(f)).unwrap();
        let parts = std::fs::read_to_string(b.join(f)).unwrap();
        let kept: Vec<&str> = parts.lines().filter(|l| !l.starts_with("25,")).collect();
        assert_eq!(whole.lines().collect::<Vec<_>>(), kept, "{f} differs after a resume");
        assert!(parts.lines().any(|l| l.starts_with("25,")), "{f}: no sample at the stop");
    }
    let csv = |f: &str| -> Vec<Vec<f64>> {
        std::fs::read_to_string(a.join(f))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect()
    };
    let history = csv("history.csv");
    let steps: Vec<f64> = history.iter().map(|r| r[0]).collect();
    assert_eq!(steps, [0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0]);
    for r in &history {
        // kinetic, momentum x, y, angular momentum z against the first row.
        for (c, what) in [(2, "kinetic energy"), (4, "momentum x"), (5, "momentum y"), (6, "angular momentum")] {
            let (v, v0) = (r[c], history[0][c]);
            assert!((v - v0).abs() <= 1e-12 * v0.abs().max(1e-300), "{what} at step {}: {v:e} against {v0:e}", r[0]);
        }
    }
    let probe = csv(&format!("probe_{}.csv", scene.output.probe[0].name));
    let header = std::fs::read_to_string(a.join(format!("probe_{}.csv", scene.output.probe[0].name))).unwrap();
    let header: Vec<&str> = header.lines().next().unwrap().split(',').collect();
    assert_eq!(&header[..2], ["step", "time"]);
    let rows_per_sample = scene.output.probe[0].points;
    assert_eq!(probe.len(), 4 * rows_per_sample, "samples at steps 0, 20, 40, 60");
    let ux = header.iter().position(|h| *h == "displacement_x").unwrap();
    for r in &probe {
        assert!((r[ux] - r[1]).abs() <= 1e-12, "displacement {} at t = {}", r[ux], r[1]);
    }
    std::fs::remove_dir_all(&a).ok();
    std::fs::remove_dir_all(&b).ok();
}

/// `scenes/far_field_2d.toml`: waves from a bump at the centre of a coupled
/// plate leave through its viscous edges. By 0.5 ms (the fronts passed the
/// edges at 0.11 ms) the plate keeps under 15 % of the energy it was given
/// (9 % measured; free edges keep 63 % even at 1 ms), and the dashpots,
/// which act on each edge as on its mirror image, leave the momentum at
/// zero.
#[test]
fn waves_leave_a_plate_through_its_viscous_edges() {
    use mpmsph::kernel::CubicSpline;
    let mut scene =
        Scene::from_file(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/far_field_2d.toml"))).unwrap();
    scene.run.end_time = Some(5.0e-4);
    let mut sim = mpmsph::scene::simulation::<2, _, _>(&scene, CubicSpline, scene.numerics.shape_function).unwrap();
    let e0 = sim.diagnostics().energy();
    let steps = scene.run.total_steps(sim.dt());
    sim.run(steps, |_| {}).unwrap();
    let d = sim.diagnostics();
    let left = d.energy() / e0;
    // Against the momentum scale √(2ME) of the bump (M = 8,960 kg).
    let p = d.momentum.norm() / (2.0 * 8960.0 * e0).sqrt();
    eprintln!("far field: {left:.3} of the energy left at {:.2e} s, momentum {p:.1e} of √(2ME)", sim.time);
    assert!(left < 0.15, "{left:.3} of the energy is still in the plate");
    assert!(p < 1e-9, "momentum {p:e}");
}

/// Every sample scene, coarsened towards 100 particles in 1-D, 20² in 2-D
/// and 6³ in 3-D, cut to `steps` steps.
fn sample_scenes(steps: u64) -> Vec<(String, Scene)> {
    common::coarse_samples([100.0, 400.0, 216.0])
        .into_iter()
        .map(|(name, mut small)| {
            small.run.end_time = None;
            small.run.steps = Some(steps);
            small.output.von_mises_png = false;
            (name, small)
        })
        .collect()
}

/// The bytes of a runner's frame now.
fn frame(r: &dyn scene::Runner, at: &Path) -> Vec<u8> {
    r.write_vtk(at).unwrap();
    let bytes = std::fs::read(at).unwrap();
    std::fs::remove_file(at).ok();
    bytes
}

/// Storage order changes no bit: on every sample scene, a run whose
/// particles were shuffled within their bodies before the first step, or
/// after some steps (so the integrator cache, material history, coupling
/// shares and band correction move too), writes the frame and the energies
/// of the run stored as built; a checkpoint of the shuffled run resumes in
/// a fresh runner to the same frame.
#[test]
fn shuffled_particle_storage_gives_the_same_bits_on_every_scene() {
    let out = dir("shuffled");
    std::fs::create_dir_all(&out).unwrap();
    let at = out.join("frame.vtu");
    let (half, steps) = (12, 24);
    for (name, scene) in sample_scenes(steps) {
        let mut plain = scene.build().unwrap();
        plain.advance(steps).unwrap();
        let (want, energy) = (frame(&*plain, &at), plain.report());
        let mut first = scene.build().unwrap();
        first.shuffle(7).unwrap();
        first.advance(steps).unwrap();
        assert!(frame(&*first, &at) == want, "{name}: shuffled before the first step, the frame differs");
        let e = first.report();
        assert_eq!(
            (e.kinetic.to_bits(), e.internal.to_bits()),
            (energy.kinetic.to_bits(), energy.internal.to_bits()),
            "{name}: energies"
        );
        let mut later = scene.build().unwrap();
        later.advance(half).unwrap();
        later.shuffle(11).unwrap();
        let cp = later.checkpoint();
        later.advance(steps - half).unwrap();
        assert!(frame(&*later, &at) == want, "{name}: shuffled at step {half}, the frame differs");
        let mut resumed = scene.build().unwrap();
        resumed.restore(&cp).unwrap();
        resumed.advance(steps - half).unwrap();
        assert!(frame(&*resumed, &at) == want, "{name}: resumed from a shuffled run, the frame differs");
    }
    std::fs::remove_dir_all(&out).ok();
}

/// The run summary says how well the band correction met its conditions:
/// to round-off when the MPM shell of the biaxial square is two cells
/// thick, and only to above the warning threshold when it is one particle
/// layer thick (the band then reaches through the shell, and its patch
/// test and zero ghost force cannot all hold).
#[test]
fn the_summary_reports_how_well_the_band_correction_met_its_conditions() {
    use mpmsph::scene::ShapeSpec;
    let base = Scene::from_file(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/biaxial_2d.toml"))).unwrap();
    let misfit = |shell: f64| {
        let mut s = base.clone();
        s.run.end_time = None;
        s.run.steps = Some(1);
        s.output.vtk_every = None;
        s.output.von_mises_png = false;
        s.regions[0].shape = ShapeSpec::Box { lo: vec![shell; 2], hi: vec![1.0 - shell; 2] };
        let out = dir(&format!("band-{shell}"));
        let summary = run(&s, &out, &RunOptions::default()).unwrap();
        std::fs::remove_dir_all(&out).ok();
        let band = summary.band.expect("the consistent coupling reports its band correction");
        eprintln!("MPM shell {shell} m: misfit {:.1e} → {:.1e}", band.residual_before, band.residual_after);
        band.residual_after
    };
    assert!(misfit(0.2) < 1e-12);
    assert!(misfit(0.05) > scene::execute::BAND_MISFIT_WARNING);
}
