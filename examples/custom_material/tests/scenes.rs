//! This crate's law, kernel and effect in mpmsph simulations built from
//! scene files, through the public API only.

use mpmsph::kernel::Kernel;
use mpmsph::math::{Matrix, Vector};
use mpmsph::scene::{self, Scene};
use mpmsph::shape::Gimp;
use mpmsph_custom_material::{Foundation, Library, QuadraticBSpline, RungeKutta4, WendlandC4};
use std::path::Path;

fn crate_scene(name: &str) -> Scene {
    Scene::from_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)).unwrap()
}

/// Interior particles of the 1-D bar on [0, 1]: all but two layers at each end.
fn interior(x: &[Vector<1>]) -> Vec<usize> {
    mpmsph::cases::bar::interior_of(x, mpmsph::cases::bar::SPACING)
}

#[test]
fn the_maxwell_bar_creeps_as_the_closed_form() {
    let s = crate_scene("creep_bar.toml");
    let mut sim = scene::simulation_with::<1, _, _>(&s, mpmsph::kernel::CubicSpline, Gimp, &Library).unwrap();
    let steps = s.run.total_steps(sim.dt());
    sim.run(steps, |_| {}).unwrap();
    let (young, tau) = (1.28e11, 40.0 * 2.6457513110645906e-4);
    let rise = s.traction[0].ramp.rise;
    let load = -s.traction[0].stress;
    // Quasi-static creep after the ramp: ε = −(σ/E)(1 + (t − t_rise/2)/τ).
    let want = -load / young * (1.0 + (sim.time - 0.5 * rise) / tau);
    let st = sim.state();
    let ids = interior(&st.x);
    let worst = ids.iter().map(|&p| (st.strain[p][(0, 0)] / want - 1.0).abs()).fold(0.0, f64::max);
    let stress = ids.iter().map(|&p| (st.stress[p][(0, 0)] / -load - 1.0).abs()).fold(0.0, f64::max);
    eprintln!(
        "creep at {:.4e} s: strain {want:.5e}, worst interior error {worst:.3e}, stress error {stress:.3e}",
        sim.time
    );
    // Four times the elastic strain has crept in; the bar is as close to
    // the closed form as the elastic bar is to −σ/E (1e-3).
    assert!(want / (-load / young) > 3.9);
    assert!(worst < 1e-3 && stress < 1e-3, "strain error {worst:e}, stress error {stress:e}");
}

#[test]
fn this_crates_coupling_runs_from_a_scene_and_keeps_a_translation_unstressed() {
    let s = crate_scene("blind_translation.toml");
    let mut sim = scene::simulation_with::<1, _, _>(&s, mpmsph::kernel::CubicSpline, Gimp, &Library).unwrap();
    assert_eq!(sim.model.coupling_name(), "blind");
    let steps = s.run.total_steps(sim.dt());
    sim.run(steps, |_| {}).unwrap();
    let st = sim.state();
    // ρ c v = 3.4e7 Pa at 1 m/s: a stress of round-off size is none.
    let smax = st.stress.iter().map(|s| s[(0, 0)].abs()).fold(0.0, f64::max);
    let vmax = st.v.iter().map(|v| (v[0] - 1.0).abs()).fold(0.0, f64::max);
    eprintln!("blind coupling, {steps} steps of translation: stress {smax:.3e} Pa, velocity error {vmax:.3e} m/s");
    assert!(smax < 1e-6, "stress {smax:e} Pa under a rigid translation");
    assert!(vmax < 1e-12, "velocity changed by {vmax:e} m/s");
    // The scene runner (frames, summary) takes it too.
    let mut runner = s.build_with(&Library).unwrap();
    runner.advance(3).unwrap();
    // Without the library the name is unknown, and the error lists the built-in ones.
    let e = s.build().err().expect("refused").to_string();
    assert!(e.contains("numerics.coupling") && e.contains("consistent"), "{e}");
}

#[test]
fn an_unknown_law_is_refused_with_the_names_this_library_has() {
    let mut s = crate_scene("creep_bar.toml");
    if let scene::MaterialSpec::Custom { name, .. } = s.materials.get_mut("copper").unwrap() {
        *name = "kelvin".into();
    }
    let e = s.build_with(&Library).err().expect("refused").to_string();
    assert!(e.contains("materials.copper.name") && e.contains("maxwell"), "{e}");
    let mut s = crate_scene("creep_bar.toml");
    if let scene::MaterialSpec::Custom { params, .. } = s.materials.get_mut("copper").unwrap() {
        params.insert("relaxation_time".into(), -1.0);
    }
    let e = s.build_with(&Library).err().expect("refused").to_string();
    assert!(e.contains("materials.copper.relaxation_time"), "{e}");
}

/// ∫W dV by a radial midpoint rule, and ∇W against central differences.
fn kernel_checks<const D: usize>() -> (f64, f64) {
    let (k, h, n) = (WendlandC4, 0.37, 100_000);
    let dr = h / n as f64;
    let integral: f64 = (0..n)
        .map(|i| {
            let r = (i as f64 + 0.5) * dr;
            let shell = [2.0, 2.0 * std::f64::consts::PI * r, 4.0 * std::f64::consts::PI * r * r][D - 1];
            <WendlandC4 as Kernel<D>>::w(&k, r, h) * shell * dr
        })
        .sum();
    let worst = (1..50)
        .map(|i| {
            let r = i as f64 / 50.0 * h;
            let e = 1e-6 * h;
            let fd =
                (<WendlandC4 as Kernel<D>>::w(&k, r + e, h) - <WendlandC4 as Kernel<D>>::w(&k, r - e, h)) / (2.0 * e);
            (fd - <WendlandC4 as Kernel<D>>::dw_dr(&k, r, h)).abs() * h.powi(D as i32 + 1)
        })
        .fold(0.0, f64::max);
    (integral, worst)
}

#[test]
fn the_wendland_c4_kernel_is_normalised_and_its_derivative_is_right() {
    for (d, (integral, worst)) in [(1, kernel_checks::<1>()), (2, kernel_checks::<2>()), (3, kernel_checks::<3>())] {
        assert!((integral - 1.0).abs() < 1e-8, "{d}-D: ∫W = {integral}");
        assert!(worst < 1e-7, "{d}-D: dW/dr off finite differences by {worst:e} (in units of h^-(D+1))");
    }
}

#[test]
fn the_compression_bar_with_the_wendland_kernel_settles_at_minus_sigma_over_e() {
    let s = Scene::from_toml(mpmsph::cases::bar::COMPRESSION_SCENE, "bar_compression.toml").unwrap();
    let mut sim = scene::simulation::<1, _, _>(&s, WendlandC4, Gimp).unwrap();
    sim.run(s.run.total_steps(sim.dt()), |_| {}).unwrap();
    let want = mpmsph::cases::bar::STRAIN_ANALYTIC;
    let st = sim.state();
    let worst = interior(&st.x).iter().map(|&p| (st.strain[p][(0, 0)] / want - 1.0).abs()).fold(0.0, f64::max);
    eprintln!("Wendland C4 bar: worst interior strain error {worst:.3e}");
    // The bar case's target for the built-in kernels.
    assert!(worst < 1e-3, "worst interior strain error {worst:e}");
}

#[test]
fn a_block_on_the_foundation_oscillates_rigidly_at_omega_without_strain() {
    let s = crate_scene("foundation_block.toml");
    let mut sim = scene::simulation::<2, _, _>(&s, WendlandC4, Gimp).unwrap();
    let omega = 2.0 * std::f64::consts::PI * 200.0;
    let anchors = sim.state().x.clone();
    sim.add_effect(Foundation { omega, anchors: anchors.clone() });
    let v0 = Vector::<2>::new(s.initial_velocity[0].velocity[0], s.initial_velocity[0].velocity[1]);
    let steps = s.run.total_steps(sim.dt());
    sim.run(steps, |_| {}).unwrap();
    // x − X = (v0/ω) sin ωt for every particle. The predictor–corrector
    // (Heun's method on this oscillator) lags in phase by (ωΔt)²/6 per
    // radian: the error after ωt radians is (ωΔt)² ωt / 6 of the amplitude.
    let t = sim.time;
    let want = v0 * ((omega * t).sin() / omega);
    let st = sim.state();
    let amp = v0.norm() / omega;
    let worst = st.x.iter().zip(&anchors).map(|(x, x0)| (x - x0 - want).norm() / amp).fold(0.0, f64::max);
    let c = 4385.3; // plane-strain dilatational wave speed of the copper
    let stress = st.stress.iter().map(Matrix::amax).fold(0.0, f64::max) / (8960.0 * c * v0.norm());
    eprintln!(
        "foundation: {} steps to t = {t:.4e} s, displacement error {worst:.3e} of the amplitude, stress {stress:.3e} of ρcv",
        steps
    );
    let bound = 1.1 * (omega * sim.dt()).powi(2) * omega * t / 6.0;
    assert!(worst < bound, "displacement error {worst:e} of the amplitude (bound {bound:e})");
    assert!(stress < 1e-9, "a rigid motion made stress: {stress:e} of ρcv");
    assert!(scene::runner(&s, sim).active_effects().iter().any(|e| e == "winkler foundation"));
}

/// Largest |x − X − (v0/ω) sin ωt| over the amplitude after 1.5 periods of
/// a block on a foundation of frequency `hz`, at a Courant number, with
/// mpmsph's predictor–corrector or this crate's Runge–Kutta method.
fn foundation_error(hz: f64, courant: f64, rk4: bool) -> f64 {
    let mut s = crate_scene("foundation_block.toml");
    s.numerics.courant = courant;
    let mut sim = scene::simulation::<2, _, _>(&s, WendlandC4, Gimp).unwrap();
    if rk4 {
        sim.set_integrator(Box::new(RungeKutta4::default()));
    }
    let omega = 2.0 * std::f64::consts::PI * hz;
    let anchors = sim.state().x.clone();
    sim.add_effect(Foundation { omega, anchors: anchors.clone() });
    let steps = (1.5 / hz / sim.dt()).round() as u64;
    sim.run(steps, |_| {}).unwrap();
    let v0 = Vector::<2>::new(s.initial_velocity[0].velocity[0], s.initial_velocity[0].velocity[1]);
    let want = v0 * ((omega * sim.time).sin() / omega);
    let amp = v0.norm() / omega;
    sim.state().x.iter().zip(&anchors).map(|(x, x0)| (x - x0 - want).norm() / amp).fold(0.0, f64::max)
}

#[test]
fn a_runge_kutta_integrator_from_outside_converges_at_fourth_order() {
    // A 10 kHz foundation makes ωΔt ≈ 0.07 at Courant 0.1: large enough for
    // the error to stand well above round-off at both step sizes.
    let (coarse, fine) = (foundation_error(1.0e4, 0.1, true), foundation_error(1.0e4, 0.05, true));
    let order = (coarse / fine).log2();
    let pc = foundation_error(1.0e4, 0.1, false);
    eprintln!("RK4: error {coarse:.3e} -> {fine:.3e} (order {order:.2}); predictor-corrector {pc:.3e}");
    assert!((order - 4.0).abs() < 0.3, "observed order {order}");
    assert!(coarse < 1e-3 * pc, "RK4 {coarse:e} against the predictor-corrector {pc:e}");
}

#[test]
fn the_quadratic_b_spline_is_a_partition_of_unity_and_settles_the_mpm_bar_at_minus_sigma_over_e() {
    use mpmsph::shape::ShapeFn;
    // Σ N = 1 and Σ N′ = 0 wherever the particle is, and N′ is the derivative of N.
    let (dx, k) = (0.1, QuadraticBSpline);
    for i in 0..200 {
        let x = 0.3 + i as f64 * 0.0013;
        let nodes = (0..10).map(|n| x - n as f64 * dx);
        let (sum, dsum) = nodes.clone().fold((0.0, 0.0), |(s, d), xi| {
            let (w, dw) = <QuadraticBSpline as ShapeFn<1>>::weight_1d(&k, xi, dx, 0.0);
            (s + w, d + dw)
        });
        assert!((sum - 1.0).abs() < 1e-14 && dsum.abs() < 1e-12, "at {x}: ΣN = {sum}, ΣN′ = {dsum}");
        for xi in nodes {
            let e = 1e-7;
            let fd = (<QuadraticBSpline as ShapeFn<1>>::weight_1d(&k, xi + e, dx, 0.0).0
                - <QuadraticBSpline as ShapeFn<1>>::weight_1d(&k, xi - e, dx, 0.0).0)
                / (2.0 * e);
            assert!((fd - <QuadraticBSpline as ShapeFn<1>>::weight_1d(&k, xi, dx, 0.0).1).abs() < 1e-6);
        }
    }
    // The compression bar as pure MPM with the B-spline (two cells of padding
    // for its wider support).
    let mut s = mpmsph::cases::bar::compression_scene(
        mpmsph::cases::bar::Method::Mpm,
        mpmsph::integrate::IntegratorKind::PredictorCorrector,
        mpmsph::cases::bar::Loading::Traction,
        5.0,
        0.1,
    )
    .unwrap();
    s.grid.pad_cells = Some(2.0);
    let mut sim = scene::simulation::<1, _, _>(&s, mpmsph::kernel::CubicSpline, QuadraticBSpline).unwrap();
    sim.run(s.run.total_steps(sim.dt()), |_| {}).unwrap();
    let want = mpmsph::cases::bar::STRAIN_ANALYTIC;
    let st = sim.state();
    let worst = interior(&st.x).iter().map(|&p| (st.strain[p][(0, 0)] / want - 1.0).abs()).fold(0.0, f64::max);
    let ids = interior(&st.x);
    let mean = ids.iter().map(|&p| st.strain[p][(0, 0)]).sum::<f64>() / ids.len() as f64 / want - 1.0;
    let inner = ids
        .iter()
        .filter(|&&p| st.x[p][0] > 0.3 && st.x[p][0] < 0.7)
        .map(|&p| (st.strain[p][(0, 0)] / want - 1.0).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "B-spline MPM bar: worst interior strain error {worst:.3e}, beyond 3 cells of the ends {inner:.3e}, mean {mean:.3e}"
    );
    // Not the 1e-3 of GIMP: a B-spline node near a free end has part of its
    // support outside the body, and the spline's gradient kinks at cell
    // centres, between a cell's two points, so the two-point quadrature is not
    // exact there. The error lives within its 1.5-cell support of the ends
    // (0.93 % at the second particle) and is 0.13 % beyond 3 cells;
    // the mean strain, set by the load, is within 1e-3.
    assert!(mean.abs() < 1e-3, "mean interior strain error {mean:e}");
    assert!(worst < 1e-2 && inner < 2e-3, "worst interior strain error {worst:e}, inner {inner:e}");
}
