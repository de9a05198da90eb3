//! Paper §5.2: the free copper bar under a 1 MPa compressive load at both ends,
//! ramped, held and damped to rest; interior strain against −σ/E = −7.8125e-6,
//! for SPH, MPM and coupled, with the traction loading and the paper's
//! layer-stress loading.
//!
//! `cargo run --release --example bar_compression_1d [-- --out DIR]`

use mpmsph::cases::bar::{self, Loading};
use mpmsph::output::{Plot, Style, out_dir, write_csv, write_json};
use mpmsph::prelude::*;
use std::time::Instant;

// ANCHOR: parameters
const COURANT: f64 = 0.1;
const RAMP_TRANSITS: f64 = 5.0; // load ramp, in wave transits of the bar
const RUN_TRANSITS: f64 = 40.0; // ramp + hold, damped to rest
// ANCHOR_END: parameters

fn main() -> Result<(), Error> {
    let out = out_dir("out/bar_compression_1d");
    let mut results = Vec::new();
    println!(
        "{:<19} {:<20} {:<13} {:>14} {:>11} {:>11}",
        "method", "integrator", "loading", "strain", "rel err", "worst rel"
    );
    for (method, coupling) in bar::VARIANTS {
        let label = bar::variant_label(method, coupling);
        for integ in [IntegratorKind::PredictorCorrector, IntegratorKind::Leapfrog] {
            for loading in [Loading::Traction, Loading::LayerStress] {
                // ANCHOR: run
                let mut sim = bar::compression(method, Gimp, integ, loading, RAMP_TRANSITS, COURANT)?;
                bar::apply_variant(&mut sim, coupling)?;
                let t0 = Instant::now();
                let r = bar::run_compression(&mut sim, RUN_TRANSITS)?;
                // ANCHOR_END: run
                let wall = t0.elapsed().as_secs_f64();
                println!(
                    "{:<19} {:<20} {:<13} {:>14.6e} {:>11.3e} {:>11.3e}",
                    label,
                    integ.name(),
                    loading.name(),
                    r.strain,
                    r.rel_error,
                    r.rel_error_worst
                );
                let st = sim.state();
                let tag = format!("{label}_{}_{}", integ.name(), loading.name());
                let rows: Vec<Vec<String>> = (0..st.len())
                    .map(|p| {
                        vec![
                            format!("{:.6}", st.x[p][0]),
                            format!("{:.10e}", st.v[p][0]),
                            format!("{:.10e}", st.stress[p][(0, 0)]),
                            format!("{:.10e}", st.strain[p][(0, 0)]),
                            sim.model.particles.scheme[p].name().to_string(),
                        ]
                    })
                    .collect();
                write_csv(&out.join(format!("profile_{tag}.csv")), &["x", "v", "stress", "strain", "scheme"], &rows)?;
                if integ == IntegratorKind::PredictorCorrector {
                    let pick = |s: Scheme, f: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
                        (0..st.len())
                            .filter(|&p| sim.model.particles.scheme[p] == s)
                            .map(|p| (st.x[p][0], f(p)))
                            .collect()
                    };
                    let ends = [(0.0, 0.0), (1.0, 0.0)];
                    let line = |v: f64| ends.iter().map(|(x, _)| (*x, v)).collect::<Vec<_>>();
                    Plot::new(
                        &format!("{} bar, {} loading: final strain", method.name(), loading.name()),
                        "x [m]",
                        "strain",
                    )
                    .with("analytic", line(bar::STRAIN_ANALYTIC), Style::Line, 2)
                    .with("SPH", pick(Scheme::Sph, &|p| st.strain[p][(0, 0)]), Style::Dots, 0)
                    .with("MPM", pick(Scheme::Mpm, &|p| st.strain[p][(0, 0)]), Style::Squares, 1)
                    .draw(&out.join(format!("strain_{tag}.png")))?;
                    Plot::new(
                        &format!("{} bar, {} loading: final stress", method.name(), loading.name()),
                        "x [m]",
                        "stress [Pa]",
                    )
                    .with("analytic", line(-bar::LOAD), Style::Line, 2)
                    .with("SPH", pick(Scheme::Sph, &|p| st.stress[p][(0, 0)]), Style::Dots, 0)
                    .with("MPM", pick(Scheme::Mpm, &|p| st.stress[p][(0, 0)]), Style::Squares, 1)
                    .draw(&out.join(format!("stress_{tag}.png")))?;
                }
                results.push(serde_json::json!({
                    "method": method.name(),
                    "coupling": coupling,
                    "integrator": integ.name(),
                    "loading": loading.name(),
                    "strain": r.strain,
                    "strain_worst": r.strain_worst,
                    "strain_analytic": bar::STRAIN_ANALYTIC,
                    "rel_error": r.rel_error,
                    "rel_error_worst": r.rel_error_worst,
                    "particles": st.len(),
                    "steps": r.steps,
                    "wall_s": wall,
                }));
            }
        }
    }
    write_json(&out.join("summary.json"), &serde_json::json!({ "case": "bar_compression_1d", "results": results }))?;
    println!("results in {}", out.display());
    Ok(())
}
