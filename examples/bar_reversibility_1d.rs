//! Paper §5.1: run the fixed-end copper bar 500 steps, reverse every velocity,
//! run 500 more, and compare with −v₀; for SPH, MPM and coupled, both
//! integrators, and the modes sin(10πx) (grid-invisible) and sin(πx).
//!
//! `cargo run --release --example bar_reversibility_1d [-- --out DIR]`

use mpmsph::cases::bar;
use mpmsph::output::{Plot, Style, out_dir, write_csv, write_json};
use mpmsph::prelude::*;
use std::time::Instant;

// ANCHOR: parameters
const STEPS: u64 = 500;
const COURANT: f64 = 0.1;
const AMPLITUDE: f64 = 0.01; // v₀ = 0.01 c
const MODES: [u32; 2] = [10, 1];
// ANCHOR_END: parameters

fn main() -> Result<(), Error> {
    let out = out_dir("out/bar_reversibility_1d");
    let mut results = Vec::new();
    let mut energy_plot = Plot::new("Energy during forward run and reversal (sin πx)", "step", "E / E0");
    println!(
        "{:<19} {:<20} {:>5} {:>14} {:>14} {:>14}",
        "method", "integrator", "mode", "v error", "E drift", "E excursion"
    );
    for (mi, (method, coupling)) in bar::VARIANTS.into_iter().enumerate() {
        let label = bar::variant_label(method, coupling);
        for integ in [IntegratorKind::Leapfrog, IntegratorKind::PredictorCorrector] {
            for mode in MODES {
                // ANCHOR: run
                let mut sim = bar::reversibility(method, Gimp, integ, mode, AMPLITUDE, COURANT)?;
                bar::apply_variant(&mut sim, coupling)?;
                let t0 = Instant::now();
                let r = bar::run_reversal(&mut sim, STEPS)?;
                // ANCHOR_END: run
                let wall = t0.elapsed().as_secs_f64();
                println!(
                    "{:<19} {:<20} {:>5} {:>14.3e} {:>14.3e} {:>14.3e}",
                    label,
                    integ.name(),
                    mode,
                    r.velocity_error_rel,
                    r.energy_drift_rel,
                    r.energy_excursion_rel
                );
                let tag = format!("{label}_{}_mode{mode}", integ.name());
                let rows: Vec<Vec<String>> = (0..r.v0.len())
                    .map(|p| {
                        let st = sim.state();
                        vec![
                            format!("{:.6}", st.x[p][0]),
                            format!("{:.10e}", r.v0[p]),
                            format!("{:.10e}", r.v_end[p]),
                            format!("{:.10e}", st.stress[p][(0, 0)]),
                            format!("{:.10e}", st.strain[p][(0, 0)]),
                            sim.model.particles.scheme[p].name().to_string(),
                        ]
                    })
                    .collect();
                write_csv(
                    &out.join(format!("profile_{tag}.csv")),
                    &["x", "v0", "v_end", "stress", "strain", "scheme"],
                    &rows,
                )?;
                if integ == IntegratorKind::Leapfrog {
                    let x: Vec<f64> = sim.state().x.iter().map(|x| x[0]).collect();
                    Plot::new(
                        &format!("{} bar, sin({}πx): velocity after reversal", method.name(), mode),
                        "x [m]",
                        "v [m/s]",
                    )
                    .with("-v0", x.iter().zip(&r.v0).map(|(x, v)| (*x, -v)).collect(), Style::Line, 2)
                    .with("v_end", x.iter().zip(&r.v_end).map(|(x, v)| (*x, *v)).collect(), Style::Dots, 0)
                    .draw(&out.join(format!("velocity_{tag}.png")))?;
                    if mode == 1 {
                        energy_plot = energy_plot.with(method.name(), r.energy_history.clone(), Style::Line, mi);
                    }
                }
                results.push(serde_json::json!({
                    "method": method.name(),
                    "coupling": coupling,
                    "integrator": integ.name(),
                    "mode": format!("sin({mode}πx)"),
                    "velocity_error_rel": r.velocity_error_rel,
                    "energy_drift_rel": r.energy_drift_rel,
                    "energy_excursion_rel": r.energy_excursion_rel,
                    "particles": sim.state().len(),
                    "steps": 2 * STEPS,
                    "wall_s": wall,
                }));
            }
        }
    }
    energy_plot.draw(&out.join("energy_history.png"))?;
    write_json(&out.join("summary.json"), &serde_json::json!({ "case": "bar_reversibility_1d", "results": results }))?;
    println!("results in {}", out.display());
    Ok(())
}
