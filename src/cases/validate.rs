//! The validation suite: each case runs at a size that finishes in about a
//! minute and compares its result with the analytic reference and the
//! target. The tests assert these same checks and `mpmsph validate` prints
//! them as a table, so the two cannot disagree.

use crate::cases::bar::{self, Loading, Method};
use crate::cases::biaxial::{self, BiaxialSpec};
use crate::cases::plate_hole::{self, Resolution, SCF_HOWLAND};
use crate::coupling::Consistent;
use crate::error::Error;
use crate::integrate::IntegratorKind;
use crate::shape::{Gimp, Linear};

/// One measured quantity against its target.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Measure {
    /// What was measured (with the variant it belongs to).
    pub quantity: String,
    /// The measured value.
    pub value: f64,
    /// The criterion as text (`≤ 1e-3`, `≥ 3.5`).
    pub criterion: String,
    /// Whether the value meets it.
    pub pass: bool,
}

impl Measure {
    fn at_most(quantity: impl Into<String>, value: f64, limit: f64) -> Self {
        Self { quantity: quantity.into(), value, criterion: format!("≤ {limit:e}"), pass: value <= limit }
    }
    fn at_least(quantity: impl Into<String>, value: f64, limit: f64) -> Self {
        Self { quantity: quantity.into(), value, criterion: format!("≥ {limit}"), pass: value >= limit }
    }
}

/// A validation case.
pub struct Case {
    /// Name on the command line.
    pub name: &'static str,
    /// What it checks, against what.
    pub about: &'static str,
    /// How to get the full figures (an example, or the scene to run).
    pub figures: &'static str,
    /// Run it.
    pub run: fn() -> Result<Vec<Measure>, Error>,
}

/// Every case, in the order `mpmsph validate` runs them.
pub const CASES: &[Case] = &[
    Case {
        name: "bar-compression",
        about: "1-D bar under 1 MPa, SPH / MPM / coupled, traction and the paper's layer loading: interior strain against -σ/E",
        figures: "cargo run --release --example bar_compression_1d",
        run: bar_compression,
    },
    Case {
        name: "bar-plastic",
        about: "1-D bar, J2 plasticity (yield 0.6 MPa, H = E/10) under 1 MPa, SPH / MPM / coupled: interior strain against the closed-form elastic-plastic strain, stress against the load",
        figures: "cargo run --release -- run scenes/bar_plastic.toml",
        run: bar_plastic,
    },
    Case {
        name: "bar-reversibility",
        about: "1-D bar vibrating, leapfrog run forward and back: initial velocity and energy recovered",
        figures: "cargo run --release --example bar_reversibility_1d",
        run: bar_reversibility,
    },
    Case {
        name: "bar-second-order",
        about: "1-D bar, predictor-corrector: error ratio when the step is halved (4 for second order)",
        figures: "cargo run --release --example bar_reversibility_1d",
        run: bar_second_order,
    },
    Case {
        name: "biaxial-2d",
        about: "2-D plate under 1 MPa on every edge (cell 0.1 m): stress, shear and strain on the centre lines",
        figures: "cargo run --release --example biaxial_compression",
        run: biaxial_2d,
    },
    Case {
        name: "biaxial-plastic-2d",
        about: "2-D plane-strain square past yield, J2 (metal) and Drucker–Prager (soil), coupled: out-of-plane stress and in-plane strain against the closed form",
        figures: "cargo run --release -- run scenes/biaxial_plastic_2d.toml",
        run: biaxial_plastic_2d,
    },
    Case {
        name: "biaxial-3d",
        about: "3-D cube under 1 MPa on every face (cell 0.125 m): stress, shear and strain on the centre lines",
        figures: "cargo run --release --example biaxial_compression",
        run: biaxial_3d,
    },
    Case {
        name: "spin-disc",
        about: "free disc (3-D ball) spinning a full turn, MPM with APIC (quadratic, cubic B-splines), SPH, and half of each (consistent coupling, APIC): angular momentum, stress against the centripetal scale ρv², kinetic energy",
        figures: "cargo test --release --test physics spin -- --nocapture",
        run: spin_disc,
    },
    Case {
        name: "shock-1d",
        about: "two halves of a bar driven into each other (Riemann problem), MPM (FLIP, APIC) and coupled, bulk viscosity: plateau stress against ρcV, front against ct",
        figures: "cargo test --release --test physics shock -- --nocapture",
        run: shock_1d,
    },
    Case {
        name: "band-reflection",
        about: "1-D copper bar, a cos⁴ pulse 10 and 20 cells wide at half height crossing the band each way, default coupling: what comes back (of V) under 1 % at ten cells, falling at least at second order",
        figures: "cargo test --release --test physics reflection -- --nocapture",
        run: band_reflection,
    },
    Case {
        name: "vibration",
        about: "free bar in its first mode at 1 % strain for five periods, SPH in the middle (coupled) and everywhere, 1-D and 2-D, default SPH: no energy growth, no pairing, the mode kept",
        figures: "cargo test --release --test physics vibrat -- --ignored --nocapture",
        run: vibration,
    },
    Case {
        name: "cantilever",
        about: "SPH cantilever (L/H = 5) under a static tip load, clamped by SPH's held particles or by held MPM nodes, whole or with an MPM root: tip deflection against Timoshenko within pure SPH's own error, at rest, root finite",
        figures: "cargo test --release --test physics cantilever -- --ignored --nocapture",
        run: cantilever,
    },
    Case {
        name: "plate-hole",
        about: "plate with a hole in tension, 10 particles per radius: SCF against Howland's 3.14, no step at the band",
        figures: "cargo run --release --example plate_with_hole_2d",
        run: plate_hole_coarse,
    },
];

/// The case of a name.
pub fn find(name: &str) -> Option<&'static Case> {
    CASES.iter().find(|c| c.name == name)
}

fn bar_compression() -> Result<Vec<Measure>, Error> {
    let mut out = Vec::new();
    for loading in [Loading::Traction, Loading::LayerStress] {
        for (m, c) in bar::VARIANTS {
            let mut sim = bar::compression(m, Gimp, IntegratorKind::PredictorCorrector, loading, 5.0, 0.1)?;
            bar::apply_variant(&mut sim, c)?;
            let r = bar::run_compression(&mut sim, 40.0)?;
            out.push(Measure::at_most(
                format!("{} {}: worst interior strain error", bar::variant_label(m, c), loading.name()),
                r.rel_error_worst,
                1e-3,
            ));
        }
    }
    let mut sim =
        bar::compression(Method::Mpm, Linear, IntegratorKind::PredictorCorrector, Loading::Traction, 5.0, 0.1)?;
    let r = bar::run_compression(&mut sim, 40.0)?;
    out.push(Measure::at_most("MPM linear hats traction: worst interior strain error", r.rel_error_worst, 1e-3));
    Ok(out)
}

fn bar_plastic() -> Result<Vec<Measure>, Error> {
    let mut out = Vec::new();
    for m in Method::ALL {
        let scene = bar::plastic_scene(m)?;
        let want = bar::plastic_strain_analytic(&scene)?;
        let load = scene.traction[0].stress;
        let mut sim = crate::scene::simulation(&scene, crate::kernel::CubicSpline, Gimp)?;
        sim.run(scene.run.total_steps(sim.dt()), |_| {})?;
        let st = sim.state();
        let ids = bar::interior(&sim);
        let strain = ids.iter().map(|&p| (st.strain[p][(0, 0)] / want - 1.0).abs()).fold(0.0, f64::max);
        let stress = ids.iter().map(|&p| (st.stress[p][(0, 0)] / load - 1.0).abs()).fold(0.0, f64::max);
        // At rest the stress is the load everywhere (statically determinate):
        // 2e-3 (pure SPH settles 1.1e-3 off, five times its elastic bar: the
        // particles yield by different amounts, and uncorrected SPH is not
        // exact on the spacing that leaves). The strain target is that
        // stress target seen through the plastic tangent, (σ/E_t)/ε times it.
        let et = {
            let crate::scene::MaterialSpec::J2Plastic { young, hardening, .. } = scene.materials["copper"] else {
                unreachable!("the plastic scene's material")
            };
            young * hardening / (young + hardening)
        };
        let stress_target = 2e-3;
        let strain_target = stress_target * (load / et / want).abs();
        out.push(Measure::at_most(
            format!("{}: worst interior strain error (plastic)", m.name()),
            strain,
            strain_target,
        ));
        out.push(Measure::at_most(format!("{}: worst interior stress error", m.name()), stress, stress_target));
    }
    Ok(out)
}

fn bar_reversibility() -> Result<Vec<Measure>, Error> {
    let mut out = Vec::new();
    for (method, coupling) in bar::VARIANTS {
        for mode in [10, 1] {
            let mut sim = bar::reversibility(method, Gimp, IntegratorKind::Leapfrog, mode, 0.01, 0.1)?;
            bar::apply_variant(&mut sim, coupling)?;
            let r = bar::run_reversal(&mut sim, 500)?;
            let label = format!("{} sin({mode}πx)", bar::variant_label(method, coupling));
            out.push(Measure::at_most(format!("{label}: velocity error after reversal"), r.velocity_error_rel, 1e-8));
            out.push(Measure::at_most(format!("{label}: energy drift"), r.energy_drift_rel, 1e-8));
        }
    }
    Ok(out)
}

fn bar_second_order() -> Result<Vec<Measure>, Error> {
    let velocity_at = |method: Method, coupling: Option<&str>, courant: f64, time: f64| -> Result<Vec<f64>, Error> {
        let mut sim = bar::reversibility(method, Gimp, IntegratorKind::PredictorCorrector, 1, 1e-3, courant)?;
        bar::apply_variant(&mut sim, coupling)?;
        let steps = (time / sim.dt()).round() as u64;
        // Land exactly on `time`: the step is adjusted down, never up.
        sim.set_dt(time / steps as f64)?;
        sim.run(steps, |_| {})?;
        Ok(sim.state().v.iter().map(|v| v[0]).collect())
    };
    let mut out = Vec::new();
    for (method, coupling) in bar::VARIANTS {
        let time = 0.6 * bar::transit_time();
        let reference = velocity_at(method, coupling, 0.0125, time)?;
        let norm = reference.iter().map(|b| b * b).sum::<f64>().sqrt();
        let err = |c: f64| -> Result<f64, Error> {
            let v = velocity_at(method, coupling, c, time)?;
            Ok(v.iter().zip(&reference).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt() / norm)
        };
        let ratio = err(0.2)? / err(0.1)?;
        out.push(Measure::at_least(
            format!("{}: error ratio C = 0.2 / C = 0.1", bar::variant_label(method, coupling)),
            ratio,
            3.5,
        ));
    }
    Ok(out)
}

fn biaxial_measures(r: &biaxial::BiaxialResult, what: &str) -> Vec<Measure> {
    vec![
        Measure::at_most(format!("{what}: normal stress error"), r.max_stress_error_rel, 5e-3),
        Measure::at_most(format!("{what}: shear / 1 MPa"), r.max_shear_rel, 5e-3),
        Measure::at_most(format!("{what}: strain error"), r.strain_error_rel, 5e-3),
    ]
}

fn biaxial_2d() -> Result<Vec<Measure>, Error> {
    let spec = BiaxialSpec::paper(0.1);
    let mut out = Vec::new();
    for loading in [Loading::Traction, Loading::LayerStress] {
        let mut sim = biaxial::build::<2, _>(
            &spec,
            Gimp,
            IntegratorKind::PredictorCorrector,
            loading,
            crate::coupling::boxed(Consistent),
            5.0,
            0.1,
        )?;
        // The layer loading relaxes more slowly (prescribed-stress layers carry
        // mass but no stiffness): 1.2 % after 30 transits, 0.8 % after 60,
        // 0.38 % after 120 (strain 0.63 %); traction: 8.4e-4 from 30 transits on.
        let transits = if loading == Loading::LayerStress { 240.0 } else { 30.0 };
        let r = biaxial::run(&mut sim, &spec, transits)?;
        out.extend(biaxial_measures(&r, &format!("2-D {}", loading.name())));
    }
    Ok(out)
}

fn biaxial_plastic_2d() -> Result<Vec<Measure>, Error> {
    let mut out = Vec::new();
    for material in ["metal", "soil"] {
        let scene = biaxial::plastic_scene(material)?;
        let (r, _) = biaxial::run_plastic(&scene)?;
        let what = format!("2-D {material}");
        out.push(Measure::at_most(format!("{what}: normal stress error"), r.elastic.max_stress_error_rel, 5e-3));
        out.push(Measure::at_most(format!("{what}: shear / 1 MPa"), r.elastic.max_shear_rel, 5e-3));
        out.push(Measure::at_most(format!("{what}: out-of-plane stress error"), r.stress_zz_error_rel, 5e-3));
        out.push(Measure::at_most(format!("{what}: strain error (plastic)"), r.strain_error_rel, 5e-3));
    }
    Ok(out)
}

fn biaxial_3d() -> Result<Vec<Measure>, Error> {
    let mut spec = BiaxialSpec::paper(0.125);
    spec.shell = 0.25;
    let mut sim = biaxial::build::<3, _>(
        &spec,
        Gimp,
        IntegratorKind::PredictorCorrector,
        Loading::Traction,
        crate::coupling::boxed(Consistent),
        5.0,
        0.1,
    )?;
    let r = biaxial::run(&mut sim, &spec, 30.0)?;
    Ok(biaxial_measures(&r, "3-D traction"))
}

fn plate_hole_coarse() -> Result<Vec<Measure>, Error> {
    let scene = plate_hole::scene(Resolution::Coarse);
    let mut sim = plate_hole::build(&scene)?;
    let r = plate_hole::run(&mut sim, &scene)?;
    Ok(vec![
        Measure::at_most("SCF: |SCF / 3.14 − 1|", (r.scf / SCF_HOWLAND - 1.0).abs(), 0.05),
        Measure::at_most("band jump ratio (both sides of the hole)", r.band_jump_ratio, 2.0),
    ])
}

fn spin_disc() -> Result<Vec<Measure>, Error> {
    use crate::cases::spin::{self, STRESS_BOUND, Sph};
    let mut out = Vec::new();
    let runs: [(&str, usize, f64, &str, Sph, &str); 5] = [
        ("2-D MPM quadratic B-spline APIC", 2, 0.1, "quadratic_bspline", Sph::Nowhere, "apic"),
        ("2-D MPM cubic B-spline APIC", 2, 0.1, "cubic_bspline", Sph::Nowhere, "apic"),
        ("3-D MPM quadratic B-spline APIC", 3, 0.2, "quadratic_bspline", Sph::Nowhere, "apic"),
        ("2-D SPH", 2, 0.1, "gimp", Sph::Everywhere, "flip"),
        ("2-D coupled (SPH x < 0) cubic B-spline APIC", 2, 0.1, "cubic_bspline", Sph::LeftHalf("consistent"), "apic"),
    ];
    for (label, d, cell, shape, sph, transfer) in runs {
        let scene = spin::scene(d, cell, shape, sph, transfer)?;
        let t = if d == 3 { spin::spin::<3>(&scene, 1.0)? } else { spin::spin::<2>(&scene, 1.0)? };
        out.push(Measure::at_most(format!("{label}: |ΔJ|/J over a turn"), t.angular, 1e-6));
        out.push(Measure::at_most(format!("{label}: largest |σ| / ρv²"), t.stress, STRESS_BOUND));
        // The transfers keep a rigid spin exactly; the symplectic Euler
        // step's own energy error is what remains.
        out.push(Measure::at_most(format!("{label}: kinetic energy change"), (t.kinetic - 1.0).abs(), 1e-2));
    }
    Ok(out)
}

fn shock_1d() -> Result<Vec<Measure>, Error> {
    use crate::cases::shock::{self, Bar, Numerics};
    let mut out = Vec::new();
    for (coupled, numerics) in [(false, Numerics::Gimp), (true, Numerics::Gimp), (false, Numerics::Apic)] {
        let bar = Bar { cell: 0.005, coupled, bulk_viscosity: true, numerics };
        let r = shock::riemann(&bar)?;
        let label = match (coupled, numerics) {
            (true, _) => "coupled",
            (false, Numerics::Apic) => "MPM APIC",
            _ => "MPM",
        };
        out.push(Measure::at_most(format!("{label}: plateau stress error (of ρcV)"), r.stress, 0.02));
        out.push(Measure::at_most(format!("{label}: front position error (cells)"), r.front_cells, 2.0));
        // FLIP keeps, at the two points beside the plane of impact, the
        // part of the initial jump its grid cannot see.
        if coupled || numerics == Numerics::Apic {
            out.push(Measure::at_most(format!("{label}: plateau velocity (of V)"), r.velocity, 0.02));
        }
    }
    Ok(out)
}

fn band_reflection() -> Result<Vec<Measure>, Error> {
    use crate::cases::reflection::{Crossing, Pulse, run};
    let mut out = Vec::new();
    for (crossing, label) in [(Crossing::MpmToSph, "MPM → SPH"), (Crossing::SphToMpm, "SPH → MPM")] {
        let at = |width_cells| run(&Pulse { crossing, coupling: "consistent", cell: 0.01, width_cells });
        let (ten, twenty) = (at(10.0)?.reflected, at(20.0)?.reflected);
        out.push(Measure::at_most(format!("{label}: reflected, 10 cells (of V)"), ten, 0.01));
        out.push(Measure::at_least(format!("{label}: reflection 10 cells / 20 cells"), ten / twenty, 4.0));
    }
    Ok(out)
}

fn cantilever() -> Result<Vec<Measure>, Error> {
    use crate::cases::cantilever::{Beam, Layout, SPH_ERROR_BOUND, run};
    let cell = 0.02;
    let sph = run(&Beam { cell, layout: Layout::Sph, hold_periods: 2.0 })?;
    let mut out =
        vec![Measure::at_most("SPH: tip deflection error against Timoshenko", sph.error.abs(), SPH_ERROR_BOUND)];
    for (label, mpm_to) in [("MPM clamp", 0.0), ("MPM clamp and root 0.1 m", 0.1)] {
        let r = run(&Beam { cell, layout: Layout::Coupled { mpm_to }, hold_periods: 2.0 })?;
        out.push(Measure::at_most(
            format!("{label}: tip deflection error (bound: SPH's)"),
            r.error.abs(),
            sph.error.abs() * (1.0 + 1e-6),
        ));
        out.push(Measure::at_most(format!("{label}: tip drift over the last half period"), r.drift, 1e-2));
        // Finite and of the beam's scale: the clamp's corners concentrate
        // the root stress, but not beyond twice the beam's.
        out.push(Measure::at_most(format!("{label}: largest stress over 6PL/H²"), r.root_stress, 2.0));
    }
    Ok(out)
}

fn vibration() -> Result<Vec<Measure>, Error> {
    use crate::cases::vibration::{Bar, run};
    let mut out = Vec::new();
    for (dimension, cell) in [(1, 0.005), (2, 0.02)] {
        for pure_sph in [false, true] {
            let r = run(&Bar { dimension, cell, pure_sph, hourglass: true })?;
            let label = format!("{dimension}-D {}", if pure_sph { "SPH" } else { "coupled" });
            if let Some(step) = r.broke_at {
                return Err(Error::invalid("vibration", format!("{label}: the bar broke down at step {step}")));
            }
            out.push(Measure::at_most(format!("{label}: largest energy gain"), r.energy_growth, 1e-4));
            out.push(Measure::at_most(format!("{label}: energy lost"), 1.0 - r.energy_end, 1e-2));
            out.push(Measure::at_least(
                format!("{label}: nearest neighbour / initial"),
                r.nearest_neighbour_ratio,
                0.9,
            ));
            out.push(Measure::at_most(format!("{label}: velocity error after 5 periods"), r.velocity_error, 0.1));
        }
    }
    Ok(out)
}
