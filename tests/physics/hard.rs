//! Hard cases (issue 6): each provokes a known failure of particle methods
//! and asserts what "stable" means for it. See the book's "Hard cases".

use mpmsph::cases::bar::{self, Method};
use mpmsph::prelude::*;

#[test]
fn an_automatic_step_follows_the_velocities_and_a_fixed_one_stops_when_they_make_it_unstable() {
    let courant = 0.2;
    let mut sim = bar::free_vibration(Method::Coupled, Gimp, IntegratorKind::Leapfrog, courant, |_| 0.0).unwrap();
    let (dt0, c) = (sim.dt(), (1.28e11f64 / 8960.0).sqrt());
    // Launch the bar at 0.3 c: the limit ℓ/(c + |v|) falls by 1.3, and the
    // next step follows it.
    for v in &mut sim.state_mut().v {
        v[0] = 0.3 * c;
    }
    sim.advance().unwrap();
    let (limit, _) = sim.model.stable_dt(sim.state());
    assert!((sim.dt() / (courant * limit) - 1.0).abs() < 1e-12, "dt {} vs C × limit {}", sim.dt(), courant * limit);
    assert!((sim.dt() / dt0 - 1.0 / 1.3).abs() < 1e-3, "dt fell by {}", dt0 / sim.dt());
    // Stopped again, the step grows back (beyond the hysteresis of DT_MARGIN²).
    for v in &mut sim.state_mut().v {
        v[0] = 0.0;
    }
    sim.advance().unwrap();
    assert!((sim.dt() / dt0 - 1.0).abs() < 1e-3, "dt back to {} of the first", sim.dt() / dt0);
    // Slow motion (|v| ≪ c) changes nothing: the step stays bit for bit.
    let before = sim.dt();
    for v in &mut sim.state_mut().v {
        v[0] = 1e-3 * c;
    }
    sim.advance().unwrap();
    assert_eq!(sim.dt(), before);

    // A fixed step at 0.9 of the limit is fine at rest and stops the run,
    // naming the step and the limit, once the motion makes it unstable.
    let mut sim = bar::free_vibration(Method::Mpm, Gimp, IntegratorKind::PredictorCorrector, courant, |_| 0.0).unwrap();
    let (limit, _) = sim.model.stable_dt(sim.state());
    sim.set_dt(0.9 * limit).unwrap();
    sim.run(3, |_| {}).unwrap();
    for v in &mut sim.state_mut().v {
        v[0] = 0.5 * c;
    }
    match sim.advance() {
        Err(e @ Error::TimeStepTooLarge { .. }) => {
            let msg = e.to_string();
            assert!(msg.contains("at step 4") && msg.contains("Courant"), "{msg}");
        }
        other => panic!("expected TimeStepTooLarge, got {other:?}"),
    }
    assert_eq!(sim.step, 3, "the refused step was not taken");
}

#[test]
fn undamped_runs_of_a_hundred_thousand_steps_keep_energy_within_the_integrators_known_error() {
    // The free bar in its first mode (plus a drift), 10⁵ steps at Courant
    // 0.1, for each method and integrator. Known errors: the leapfrog's
    // energy oscillates within O((ω₁Δt)²) and does not grow; the
    // predictor–corrector (the explicit midpoint rule) multiplies a mode's
    // energy by 1 + (ωΔt)⁴/4 per step, n(ω₁Δt)⁴/4 after n steps; the
    // symplectic Euler step conserves a modified energy that differs from
    // the true one by O(ω₁Δt), so its error oscillates within ω₁Δt, except
    // in pure MPM, where its update-stress-last transfer loses energy at a
    // rate ∝ Δt (tests/physics/kick.rs): there it may only never gain more
    // than ω₁Δt.
    let steps = 100_000u64;
    let omega1 = std::f64::consts::PI * (1.28e11f64 / 8960.0).sqrt();
    for method in Method::ALL {
        for integrator in
            [IntegratorKind::Leapfrog, IntegratorKind::PredictorCorrector, IntegratorKind::SymplecticEuler]
        {
            let v0 = |x: f64| 0.01 * (std::f64::consts::PI * x).cos() + 0.002;
            let mut sim = bar::free_vibration(method, Gimp, integrator, 0.1, v0).unwrap();
            let d0 = sim.diagnostics();
            let usl = method == Method::Mpm && integrator == IntegratorKind::SymplecticEuler;
            let (mut energy, mut momentum) = (0.0f64, 0.0f64);
            sim.run(steps, |s| {
                if s.step % 100 == 0 {
                    let d = s.diagnostics();
                    let e = d.energy() / d0.energy() - 1.0;
                    energy = energy.max(if usl { e } else { e.abs() });
                    momentum = momentum.max((d.momentum[0] / d0.momentum[0] - 1.0).abs());
                }
            })
            .unwrap();
            let w = omega1 * sim.dt();
            let bound = match integrator {
                IntegratorKind::Leapfrog => w * w,
                IntegratorKind::PredictorCorrector => steps as f64 * w.powi(4) / 4.0,
                IntegratorKind::SymplecticEuler => w,
            };
            eprintln!(
                "{} {}: energy {} {energy:.3e} (bound {bound:.3e}), end {:.3e} of start, momentum {momentum:.3e}",
                method.name(),
                integrator.name(),
                if usl { "rise" } else { "within" },
                sim.diagnostics().energy() / d0.energy()
            );
            assert!(
                energy < bound,
                "{} {}: energy off by {energy:e}, bound {bound:e}",
                method.name(),
                integrator.name()
            );
            // Pure SPH and pure MPM conserve momentum exactly; the consistent
            // coupling does too (its drift is reported above).
            assert!(momentum < 1e-12, "{} {}: momentum drift {momentum:e}", method.name(), integrator.name());
        }
    }
}

fn hard_scene(name: &str) -> mpmsph::scene::Scene {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/hard").join(name);
    mpmsph::scene::Scene::from_file(&path).unwrap()
}

/// `scenes/hard/impact_{D}d.toml`: 100 m/s into the wall nodes at x ≥ 0.7 m,
/// with and without artificial viscosity.
fn impact<const D: usize>()
where
    Const<D>: Dim<D>,
{
    let mut end_energy = Vec::new();
    for viscosity in [true, false] {
        let mut s = hard_scene(&format!("impact_{D}d.toml"));
        if !viscosity {
            s.effects.artificial_viscosity = None;
        }
        let mut sim = mpmsph::scene::simulation::<D, _, _>(&s, CubicSpline, Gimp).unwrap();
        let e0 = sim.diagnostics().energy();
        let (mut rise, mut xmax, mut vmax) = (0.0f64, 0.0f64, 0.0f64);
        sim.run(s.run.total_steps(sim.dt()), |s| {
            rise = rise.max(s.diagnostics().energy() / e0 - 1.0);
            xmax = s.state().x.iter().map(|x| x[0]).fold(xmax, f64::max);
            vmax = s.state().v.iter().map(|v| v.norm()).fold(vmax, f64::max);
        })
        .unwrap();
        let d = sim.diagnostics();
        let mean_vx = sim.state().v.iter().map(|v| v[0]).sum::<f64>() / sim.state().len() as f64;
        eprintln!(
            "impact {D}-D, viscosity {viscosity}: energy rise ≤ {rise:.2e}, end {:.4} of start, x ≤ {xmax:.4} m, |v| ≤ {vmax:.1} m/s, rebound {mean_vx:.1} m/s",
            d.energy() / e0
        );
        // The wall and the viscosity only take energy out; what is left is the
        // predictor–corrector's own growth over ~205 steps.
        let allowed = if viscosity { 1e-5 } else { 1e-4 };
        assert!(rise < allowed, "{D}-D: energy rose by {rise:e}");
        assert!(xmax < 0.7, "{D}-D: a particle passed the wall: x = {xmax}");
        assert!(vmax < 1.5 * 100.0, "{D}-D: speed reached {vmax} m/s");
        assert!(mean_vx < -20.0, "{D}-D: the block did not bounce back ({mean_vx} m/s)");
        end_energy.push(d.energy() / e0);
    }
    assert!(end_energy[0] < end_energy[1] - 1e-3, "{D}-D: the viscosity took no energy: {end_energy:?}");
}

#[test]
#[ignore = "slow tier: run with `cargo test --release -- --ignored`"]
fn an_impact_on_a_rigid_wall_stays_bounded_loses_energy_and_lets_no_particle_through() {
    impact::<1>();
    impact::<2>();
    impact::<3>();
}

/// `scenes/hard/stiff_contrast_{D}d.toml`: ν = 0.49 rubber beside copper
/// (in 1-D a bar, where ν plays no part), 1 MPa ramped on the copper end, the
/// rubber end held, damped. Bounded means: finite, and the energy in the body
/// never more than the work the load has done on it (the damping only
/// removes; the held end does no work).
fn stiff_contrast<const D: usize>()
where
    Const<D>: Dim<D>,
{
    let s = hard_scene(&format!("stiff_contrast_{D}d.toml"));
    let mut sim = mpmsph::scene::simulation::<D, _, _>(&s, CubicSpline, Gimp).unwrap();
    let t = &s.traction[0];
    let loaded: Vec<usize> = (0..sim.state().len()).filter(|&p| sim.state().x[p][0] > 0.95).collect();
    // Face area per loaded particle (unit thickness in 2-D, unit section in 1-D).
    let face = s.bodies[1].spacing.powi(D as i32 - 1);
    let force = |time: f64| {
        let r = if time < t.ramp.rise { 0.5 * (1.0 - (std::f64::consts::PI * time / t.ramp.rise).cos()) } else { 1.0 };
        t.stress * r * face // along +x (normal [1, 0]); compressive: negative
    };
    let power = |sim: &Simulation<D, CubicSpline, Gimp>| {
        loaded.iter().map(|&p| force(sim.time) * sim.state().v[p][0]).sum::<f64>()
    };
    let (mut work, mut p_prev, mut worst) = (0.0f64, power(&sim), 0.0f64);
    let dt0 = sim.dt();
    sim.run(s.run.total_steps(sim.dt()), |s| {
        let p = power(s);
        work += 0.5 * (p + p_prev) * s.dt();
        p_prev = p;
        worst = worst.max(s.diagnostics().energy() - work);
    })
    .unwrap();
    let vmax = sim.state().v.iter().map(|v| v.norm()).fold(0.0, f64::max);
    eprintln!(
        "stiff contrast {D}-D: work {work:.3e} J, energy − work ≤ {worst:.3e} J, |v| ≤ {vmax:.3} m/s, dt {dt0:.3e} s"
    );
    assert!(work > 0.0, "{D}-D: the load did no work");
    // 1e-3 of the work: the trapezoidal rule on the power and the integrator.
    assert!(worst < 1e-3 * work, "{D}-D: the body holds {worst:e} J more than the load gave it ({work:e} J)");
    // The step follows copper, the stiffest wave: a bar's √(E/ρ) in 1-D, the
    // dilatational speed in 2-D (plane strain) and 3-D.
    let c = if D == 1 { (1.28e11f64 / 8960.0).sqrt() } else { (1.28e11 * 0.7 / (1.3 * 0.4) / 8960.0f64).sqrt() };
    assert!((dt0 / (0.2 * 0.05 / c) - 1.0).abs() < 1e-3, "{D}-D: dt {dt0:e}");
}

#[test]
#[ignore = "slow tier: run with `cargo test --release -- --ignored`"]
fn a_block_of_two_materials_a_thousand_fold_apart_one_nearly_incompressible_stays_bounded() {
    stiff_contrast::<1>();
    stiff_contrast::<2>();
    stiff_contrast::<3>();
}

/// `scenes/hard/small_mass_{D}d.toml`: the block's outer points reach the
/// next node line by 1e-4 m (nodal masses ~1e-8 of full ones), and a lone
/// point sits in a cell of its own; undamped, leapfrog. Against the same
/// block on the lattice (no tail-touched nodes): the same energy error (the
/// leapfrog's bounded O((ωΔt)²) oscillation at Courant 0.2) and speeds.
fn small_mass<const D: usize>()
where
    Const<D>: Dim<D>,
{
    let run = |shifted: bool| {
        let mut s = hard_scene(&format!("small_mass_{D}d.toml"));
        s.numerics.integrator = IntegratorKind::Leapfrog;
        if !shifted {
            s.bodies[0].shape = mpmsph::scene::ShapeSpec::Box { lo: vec![0.2; D], hi: vec![0.6; D] };
        }
        let mut sim = mpmsph::scene::simulation::<D, _, _>(&s, CubicSpline, Gimp).unwrap();
        let lone = sim.state().len() - 1;
        let v_lone = sim.state().v[lone];
        let e0 = sim.diagnostics().energy();
        let (mut de, mut vmax) = (0.0f64, 0.0f64);
        sim.run(s.run.total_steps(sim.dt()), |s| {
            de = de.max((s.diagnostics().energy() / e0 - 1.0).abs());
            vmax = s.state().v.iter().map(|v| v.norm()).fold(vmax, f64::max);
        })
        .unwrap();
        let lone_dv = (sim.state().v[lone] - v_lone).norm() / v_lone.norm();
        (de, vmax, lone_dv, sim.state().stress[lone].amax())
    };
    let (de, vmax, lone_dv, lone_stress) = run(true);
    let (de_ref, vmax_ref, _, _) = run(false);
    eprintln!(
        "small mass {D}-D: energy {de:.3e} (on the lattice {de_ref:.3e}), |v| ≤ {vmax:.4} ({vmax_ref:.4}), lone point Δv {lone_dv:.1e}, σ {lone_stress:.1e}"
    );
    // The lattice block is the reference; the absolute guard is the
    // leapfrog's oscillation at Courant 0.2 with room (7.8e-4 in 2-D, 1.1e-3
    // for the 1-D bar, whose fastest mode sits closer to the limit).
    assert!(
        de < 2e-3 && (de - de_ref).abs() < 0.05 * de_ref,
        "{D}-D: energy error {de:e} against {de_ref:e} on the lattice"
    );
    assert!((vmax / vmax_ref - 1.0).abs() < 0.02, "{D}-D: largest speed {vmax} against {vmax_ref}");
    // The lone point moves rigidly: nothing acts on it.
    assert!(lone_dv < 1e-12 && lone_stress < 1e-6, "{D}-D: lone point: Δv/v {lone_dv:e}, stress {lone_stress:e} Pa");
}

#[test]
#[ignore = "slow tier: run with `cargo test --release -- --ignored`"]
fn nodes_reached_by_the_tail_of_a_shape_function_and_a_lone_point_cause_no_blow_up() {
    small_mass::<1>();
    small_mass::<2>();
    small_mass::<3>();
}

#[test]
fn the_symplectic_integrators_are_stable_to_the_largest_courant_number_and_the_predictor_corrector_is_not() {
    use mpmsph::cases::stability::is_stable;
    // The symplectic leapfrog is stable while ω_max Δt ≤ 2, which the
    // Courant limit ℓ/(c + |v|) keeps; the explicit midpoint rule multiplies
    // a mode's energy by 1 + (ωΔt)⁴/4 per step, so undamped SPH, whose
    // fastest modes reach ωΔt ~ 2C, grows past 1.5× within 20 transits at
    // C = 1 and stays bounded at the default C = 0.2.
    // The symplectic Euler step is symplectic too, with the same limit.
    for method in Method::ALL {
        for integrator in [IntegratorKind::Leapfrog, IntegratorKind::SymplecticEuler] {
            assert!(is_stable(1, method, integrator, 1.0).unwrap(), "{} {} at C = 1", method.name(), integrator.name());
        }
    }
    assert!(!is_stable(1, Method::Sph, IntegratorKind::PredictorCorrector, 1.0).unwrap());
    assert!(is_stable(1, Method::Sph, IntegratorKind::PredictorCorrector, 0.2).unwrap());
}

#[test]
fn the_free_wave_is_right_in_sph_and_the_coupled_one_converges_with_the_default_hourglass_control() {
    use mpmsph::cases::study::{Config, run};
    // The free bar's first mode after one period (`mpmsph study
    // accuracy-cost wave`). Pure SPH, on its regular lattice, is within
    // 1e-4 of the amplitude at every resolution (7e-7 to 5e-5 measured).
    let sph = Config { method: Method::Sph, ..Config::BASELINE };
    let e: Vec<f64> = (0..4).map(|l| run("wave", &sph, l).unwrap().error).collect();
    eprintln!("wave, SPH: {e:?}");
    assert!(e.iter().all(|&x| x < 1e-4), "SPH wave errors {e:?}");
    // The coupled bar with hourglass control turned off: the band excites
    // the zero-energy odd–even mode and the error grows with the
    // resolution; with the default control the error falls.
    let off = Config { hourglass: false, ..Config::BASELINE };
    let bare: Vec<f64> = (1..4).map(|l| run("wave", &off, l).unwrap().error).collect();
    let held: Vec<f64> = (1..4).map(|l| run("wave", &Config::BASELINE, l).unwrap().error).collect();
    eprintln!("wave, coupled: bare {bare:?}, with hourglass control {held:?}");
    assert!(bare[2] > bare[0], "the bare coupled wave should not converge: {bare:?}");
    assert!(held[2] < 0.25 * held[0] && held[2] < 1e-2, "with hourglass control: {held:?}");
}

/// `scenes/hard/tension_{D}d.toml`: 1 GPa tension on every end, edge or
/// face, support at three spacings, SPH inside an MPM shell (or, with
/// `pure_sph`, SPH everywhere). Pairing: the
/// smallest nearest-neighbour distance over its initial value, `paired` the
/// bound an uncured run must fall below. The elastic solution is the load
/// itself, uniform; the traction is per initial area, so at these strains
/// (3.6e-3 in 2-D) the Cauchy stress is a few 1e-3 lower, and the band adds
/// its own few 1e-3: 2 % bounds the SPH interior's stress.
fn tension(d: usize, pure_sph: bool, cures: &[mpmsph::cases::tension::Cure], paired: f64) {
    use mpmsph::cases::tension::{Cure, PAIRED, run};
    for &cure in cures {
        let r = run(d, cure, pure_sph).unwrap();
        eprintln!(
            "tension {d}-D{}, {}: nearest neighbour ≥ {:.4} of initial, interior stress {:.4}..{:.4} (mean {:.4}) of the load{}",
            if pure_sph { " (pure SPH)" } else { "" },
            cure.name(),
            r.nearest_neighbour_ratio,
            r.stress_range.0,
            r.stress_range.1,
            r.stress_mean,
            r.broke_at.map(|s| format!(", came apart at step {s}")).unwrap_or_default()
        );
        match cure {
            // The instability is there to be cured, and the measure sees it.
            Cure::None => {
                assert!(r.nearest_neighbour_ratio < paired, "{d}-D: no pairing: {}", r.nearest_neighbour_ratio)
            }
            // Monaghan's form keeps the spacing but biases the stress (its
            // f = 1 at rest acts as a (1 − ε) softening at surfaces and the
            // band): only the spacing is asserted, the bias is reported.
            Cure::ArtificialStress => {
                assert!(r.nearest_neighbour_ratio > PAIRED, "{d}-D: {}", r.nearest_neighbour_ratio)
            }
            Cure::VanishingArtificialStress | Cure::Hourglass => {
                assert!(r.broke_at.is_none(), "{d}-D, {}: came apart", cure.name());
                assert!(
                    r.nearest_neighbour_ratio > PAIRED,
                    "{d}-D, {}: pairing {}",
                    cure.name(),
                    r.nearest_neighbour_ratio
                );
                assert!(r.stress_error() < 0.02, "{d}-D, {}: stress off by {:.3e}", cure.name(), r.stress_error());
            }
        }
    }
}

#[test]
#[ignore = "slow tier: run with `cargo test --release -- --ignored`"]
fn sph_in_clear_tension_pairs_without_a_cure_and_keeps_its_spacing_and_the_elastic_stress_with_one() {
    tension(2, false, &mpmsph::cases::tension::Cure::ALL, 0.5);
}

#[test]
fn a_bar_in_clear_tension_pairs_without_a_cure_and_keeps_its_spacing_and_the_elastic_stress_with_one() {
    use mpmsph::cases::tension::Cure;
    tension(1, false, &Cure::ALL, 0.5);
    tension(1, true, &Cure::ALL, 0.5);
}

// The cube, for time: pairing in pure SPH (33 s), the cure in the coupled
// cube (160 s, a third of it the band solve), as two tests that run side by
// side. The other cures are in the book (`--example tension -- 3`): in 3-D
// only hourglass control keeps the coupled interior within 2 %.
#[test]
#[ignore = "slow tier: run with `cargo test --release -- --ignored`"]
fn a_cube_of_pure_sph_in_clear_tension_pairs_without_a_cure() {
    tension(3, true, &[mpmsph::cases::tension::Cure::None], 0.5);
}

#[test]
#[ignore = "slow tier: run with `cargo test --release -- --ignored`"]
fn a_coupled_cube_in_clear_tension_keeps_its_spacing_and_the_elastic_stress_with_hourglass_control() {
    tension(3, false, &[mpmsph::cases::tension::Cure::Hourglass], 0.5);
}

#[test]
#[ignore = "slow tier: run with `cargo test --release -- --ignored`"]
fn points_crossing_cells_in_3d_keep_gimp_under_the_2d_bound_at_the_same_cell() {
    // `scenes/hard/cell_crossing_3d.toml`: the block of the 2-D case in 3-D,
    // at 20 cells along x (level 0) and 40 (level 1, the 2-D case's cell),
    // crossing node lines along all three axes. At the 2-D case's cell GIMP
    // stays under the 2-D bound (15 % largest, 3 % rms), and its noise falls
    // at first order; linear hats with the one-transfer step need the
    // node-mass cut-off there too.
    use mpmsph::cases::cell_crossing::{run, scene};
    use mpmsph::scene::ShapeFnName::{Gimp, Linear};
    let level = |shape, l: i32, integrator: IntegratorKind, cutoff: f64| {
        let mut s = scene(3, shape).unwrap().refined(2f64.powi(l));
        s.numerics.integrator = integrator;
        s.numerics.node_mass_cutoff = cutoff;
        let r = run(&s, 10).unwrap();
        eprintln!(
            "cell crossing D = 3, {shape:?}, level {l}, {}, cut-off {cutoff}: noise max {:.3e}, rms {:.3e} ({:.1} cells crossed)",
            integrator.name(),
            r.noise_max,
            r.noise_rms,
            r.cells_crossed
        );
        r
    };
    let (pc, se) = (IntegratorKind::PredictorCorrector, IntegratorKind::SymplecticEuler);
    let coarse = level(Gimp, 0, se, 0.0);
    let fine = level(Gimp, 1, se, 0.0);
    assert!(fine.noise_max < 0.15 && fine.noise_rms < 0.03, "3-D GIMP at 40 cells: {fine:?}");
    assert!(fine.noise_rms < coarse.noise_rms / 1.7, "3-D GIMP noise does not fall: {coarse:?} -> {fine:?}");
    let lin_pc = level(Linear, 0, pc, 0.0);
    let lin_se = level(Linear, 0, se, 0.0);
    let lin_cut = level(Linear, 0, se, 0.05);
    assert!(lin_se.noise_max > 10.0 * lin_pc.noise_max, "no blow-up of linear hats, one transfer: {lin_se:?}");
    assert!(lin_cut.noise_max < 1.5 * lin_pc.noise_max, "cut-off: {lin_cut:?} vs {lin_pc:?}");
    assert!(coarse.noise_rms < lin_cut.noise_rms, "GIMP not quieter: {coarse:?} vs {lin_cut:?}");
}

#[test]
#[ignore = "slow tier: run with `cargo test --release -- --ignored`"]
fn points_crossing_cells_make_linear_hats_noisy_at_every_resolution_and_gimp_quiet_and_converging() {
    // `scenes/hard/cell_crossing_{1d,2d}.toml`: the first mode of a free body
    // (strain 1e-3) translating four cells per period, against the same body
    // vibrating at rest (Galilean invariance: the stresses must agree). The
    // noise is the largest stress difference over the stress amplitude.
    use mpmsph::cases::cell_crossing::{run, scene};
    use mpmsph::scene::ShapeFnName::{Gimp, Linear};
    let level = |d: usize, shape, l: i32, integrator, cutoff: f64| {
        let f = 2f64.powi(l);
        let mut s = scene(d, shape).unwrap().refined(f);
        s.numerics.integrator = integrator;
        s.numerics.node_mass_cutoff = cutoff;
        let r = run(&s, 10);
        if let Ok(r) = &r {
            eprintln!(
                "cell crossing D = {d}, {shape:?}, level {l}, {}: noise max {:.3e}, rms {:.3e} ({:.1} cells crossed)",
                integrator.name(),
                r.noise_max,
                r.noise_rms,
                r.cells_crossed
            );
        }
        r
    };
    let pc = IntegratorKind::PredictorCorrector;
    // 1-D, three levels: linear hats' noise does not fall with the cell (a
    // point's force at a node flips sign as it crosses, at any resolution);
    // GIMP's stays under 3 % and falls at first order.
    let lin: Vec<_> = (0..3).map(|l| level(1, Linear, l, pc, 0.0).unwrap()).collect();
    let gimp: Vec<_> = (0..3).map(|l| level(1, Gimp, l, pc, 0.0).unwrap()).collect();
    assert!(lin.iter().all(|r| r.noise_max > 0.1), "linear hats are quiet: {lin:?}");
    assert!(lin[2].noise_rms >= lin[0].noise_rms, "linear hats' noise converges: {lin:?}");
    assert!(gimp[0].noise_max < 0.03, "GIMP noise {:.3e} at 40 cells", gimp[0].noise_max);
    for w in gimp.windows(2) {
        assert!(w[1].noise_rms < w[0].noise_rms / 1.7, "GIMP noise does not fall: {gimp:?}");
    }
    for (l, g) in lin.iter().zip(&gimp) {
        assert!(g.noise_rms < l.noise_rms / 3.0, "GIMP not quieter: {g:?} vs {l:?}");
    }
    // 2-D, 40 × 20 cells, crossing in x and y: GIMP under 15 % (max) and 3 %
    // (rms) with either integrator. Linear hats with the one-transfer step
    // blow up (a node just reached has mass ∝ S and force ∝ 1/h, so its
    // kicked velocity ∝ 1/S): the run must stop with an error, not carry on;
    // a node-mass cut-off of 5 % brings them back to the predictor–corrector's noise.
    let se = IntegratorKind::SymplecticEuler;
    for integrator in [pc, se] {
        let g = level(2, Gimp, 0, integrator, 0.0).unwrap();
        assert!(g.noise_max < 0.15 && g.noise_rms < 0.03, "2-D GIMP, {}: {g:?}", integrator.name());
    }
    match level(2, Linear, 0, se, 0.0) {
        Err(e) => {
            eprintln!("cell crossing D = 2, linear, symplectic-euler: stopped: {e}");
            assert!(e.to_string().contains("at step"), "{e}");
        }
        Ok(r) => panic!("linear hats with the one-transfer step carried on through the blow-up: {r:?}"),
    }
    let lin_pc = level(2, Linear, 0, pc, 0.0).unwrap();
    let lin_se = level(2, Linear, 0, se, 0.05).unwrap();
    assert!(lin_se.noise_max < 1.5 * lin_pc.noise_max, "cut-off: {lin_se:?} vs {lin_pc:?}");
}

/// `mpmsph::cases::vibration`: the free bar's first mode at 1 % strain,
/// five periods, SPH in its middle (coupled) or everywhere. With the
/// default hourglass control of SPH pairs the energy may only fall (the
/// control and the predictor–corrector dissipate a little) and the
/// particles keep their spacing, at every resolution; turned off, the
/// tensile instability pairs the particles (nearest neighbour below 0.9 of
/// its initial distance) or the energy grows by 10 %, or the run breaks down.
fn vibration(dimension: usize, cells: &[f64], stable: bool) {
    use mpmsph::cases::vibration::{Bar, run};
    for &cell in cells {
        for pure_sph in [false, true] {
            let bar = Bar { dimension, cell, pure_sph, hourglass: stable };
            let r = run(&bar).unwrap();
            eprintln!("vibration {bar:?}: {r:?}");
            if stable {
                assert!(r.broke_at.is_none(), "{bar:?}: {r:?}");
                assert!(r.energy_growth < 1e-4, "{bar:?}: energy grew: {r:?}");
                assert!(r.energy_end > 0.99, "{bar:?}: too much dissipation: {r:?}");
                assert!(r.nearest_neighbour_ratio > 0.9, "{bar:?}: pairing: {r:?}");
                assert!(r.velocity_error < 0.1, "{bar:?}: not the mode: {r:?}");
            } else {
                let unstable = r.broke_at.is_some() || r.energy_growth > 0.1 || r.nearest_neighbour_ratio < 0.9;
                assert!(unstable, "{bar:?}: no instability: {r:?}");
            }
        }
    }
}

#[test]
fn a_bar_vibrating_through_tension_keeps_its_energy_and_spacing_at_every_resolution() {
    vibration(1, &[0.02, 0.01, 0.005], true);
    vibration(1, &[0.005], false);
}

#[test]
#[ignore = "slow tier: run with `cargo test --release -- --ignored`"]
fn a_strip_vibrating_through_tension_keeps_its_energy_and_spacing() {
    vibration(2, &[0.02, 0.01], true);
    vibration(2, &[0.01], false);
}

#[test]
#[ignore = "slow tier: run with `cargo test --release -- --ignored`"]
fn a_beam_vibrating_through_tension_keeps_its_energy_and_spacing() {
    vibration(3, &[0.05], true);
    vibration(3, &[0.05], false);
}
