//! The three couplings side by side on the 1-D copper bar: energy over 10⁴ and
//! 10⁵ leapfrog steps and its time-step dependence, momentum drift, the patch
//! test (strain rate of a linear field, force under a uniform stress), the
//! damped compression bar and the reversal.
//!
//! `cargo run --release --example coupling_1d [-- --out DIR]`

use mpmsph::cases::coupling::{self as cc, COUPLINGS, DEFAULT};
use mpmsph::output::{Plot, Style, out_dir, write_json};
use mpmsph::prelude::*;
use std::time::Instant;

// ANCHOR: parameters
const SHORT: u64 = 10_000;
const LONG: u64 = 100_000;
const MOMENTUM_STEPS: u64 = 5_000;
// ANCHOR_END: parameters

fn main() -> Result<(), Error> {
    let out = out_dir("out/coupling_1d");
    let mut results = Vec::new();
    let mut plot = Plot::new("Coupled bar, sin(πx) at 1e-4 c, leapfrog, C = 0.1", "step", "|E/E0 - 1|");
    plot.log_y = true;
    println!(
        "{:<11} {:>10} {:>10} {:>7} {:>10} {:>10} {:>10} {:>10} {:>10}",
        "coupling", "E exc 1e4", "E exc 1e5", "C ratio", "momentum", "ghost", "patch", "compress", "reversal"
    );
    for (k, name) in COUPLINGS.into_iter().enumerate() {
        let t0 = Instant::now();
        // ANCHOR: measure
        let exc = cc::energy_excursion(name, 0.1, &[SHORT, LONG])?;
        let exc_half = cc::energy_excursion(name, 0.05, &[2 * SHORT])?[0];
        let momentum = cc::momentum_drift(name, MOMENTUM_STEPS)?;
        let (patch, ghost) = cc::statics(name)?;
        let compression = cc::compression_worst(name)?;
        let reversal = cc::reversal_error(name)?;
        // ANCHOR_END: measure
        let history = cc::energy_history(name, SHORT, 20)?;
        plot = plot.with(name, history.iter().map(|&(s, e)| (s, (e - 1.0).abs().max(1e-12))).collect(), Style::Line, k);
        println!(
            "{:<11} {:>10.3e} {:>10.3e} {:>7.2} {:>10.3e} {:>10.3e} {:>10.3e} {:>10.3e} {:>10.3e}",
            name,
            exc[0],
            exc[1],
            exc[0] / exc_half,
            momentum,
            ghost,
            patch,
            compression,
            reversal
        );
        results.push(serde_json::json!({
            "coupling": name,
            "energy_excursion_1e4": exc[0],
            "energy_excursion_1e5": exc[1],
            "energy_courant_ratio": exc[0] / exc_half,
            "momentum_drift_rel": momentum,
            "ghost_force_max_rel": ghost,
            "strain_rate_patch_error": patch,
            "compression_worst_rel": compression,
            "velocity_error_rel": reversal,
            "default": name == DEFAULT,
            "particles": 20,
            "wall_s": t0.elapsed().as_secs_f64(),
        }));
    }
    plot.draw(&out.join("energy_history.png"))?;
    write_json(&out.join("summary.json"), &serde_json::json!({ "case": "coupling_1d", "results": results }))?;
    println!("results in {}", out.display());
    Ok(())
}
