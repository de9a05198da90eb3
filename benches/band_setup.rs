//! What the consistent coupling's one-time band set-up costs against the
//! step it serves: a copper block [0, 1]^D with SPH in its central box
//! [0.2, 0.8]^D and MPM around it (GIMP, cubic-spline kernel, two particles
//! per cell and axis, predictor–corrector), from about 10⁴ to 10⁶ particles
//! in 2-D and 1,000 in 3-D. For each size it prints the band's
//! figures (particles in it, corrected entries, constraints, iterations,
//! the largest scaled residual), the set-up's wall time, a step's, and the
//! set-up in steps. One run of each, timed by the wall clock (seconds-long
//! runs, not a criterion sample); the table also goes to
//! `target/bench-band-setup.md`.
//!
//! `MPMSPH_BENCH_MAX` caps the particle count (default 1e6), e.g.
//! `MPMSPH_BENCH_MAX=2e5 cargo bench --bench band_setup`.

use mpmsph::prelude::*;
use std::fmt::Write as _;
use std::time::Instant;

/// One row of the table.
fn measure<const D: usize>(dp: f64) -> Result<String, Error>
where
    Const<D>: Dim<D>,
{
    let lo = Vector::<D>::zeros();
    let hi = Vector::<D>::repeat(1.0);
    let pad = Vector::<D>::repeat(0.1);
    let grid = Grid::<D>::covering(lo - pad, hi + pad, 2.0 * dp)?;
    let mut b = SimulationBuilder::new(grid, CubicSpline, Gimp);
    let points = lattice(lo, hi, dp);
    let n = points.len();
    let material = LinearElastic::plane_strain(1.28e11, 0.3)?; // in 3-D: isotropic
    let inner = |x: &Vector<D>| x.iter().all(|&c| (c - 0.5).abs() < 0.3);
    b.body(&points, dp, 8960.0, material, |x| if inner(x) { Scheme::Sph } else { Scheme::Mpm })?;
    let mut sim = b.build(IntegratorKind::PredictorCorrector, 0.2)?;
    let t = Instant::now();
    sim.rates()?;
    let first = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let steps = 5;
    for _ in 0..steps {
        sim.advance()?;
    }
    let step = t.elapsed().as_secs_f64() / steps as f64;
    // A step is two evaluations: the set-up is the first one's excess.
    let setup = (first - 0.5 * step).max(0.0);
    let r = sim.model.band_report().unwrap_or_default();
    Ok(format!(
        "| {D} | {n} | {} | {} | {} | {} | {:.1e} | {setup:.2} | {:.4} | {:.0} |",
        r.band,
        r.entries,
        r.constraints,
        r.iterations,
        r.residual_after,
        step,
        setup / step
    ))
}

fn main() -> Result<(), Error> {
    let max: f64 = std::env::var("MPMSPH_BENCH_MAX").ok().and_then(|v| v.parse().ok()).unwrap_or(1e6);
    let mut table = String::from(
        "| D | particles | in the band | entries | constraints | iterations | residual | set-up (s) | step (s) | set-up in steps |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let rows: Vec<(usize, f64)> = [(2, 0.01), (2, 0.005), (2, 0.0025), (2, 0.001), (3, 0.1)]
        .into_iter()
        .filter(|&(d, dp)| (1.0 / dp + 1.0f64).powi(d as i32) <= max)
        .collect();
    for (d, dp) in rows {
        let row = if d == 2 { measure::<2>(dp)? } else { measure::<3>(dp)? };
        println!("{row}");
        writeln!(table, "{row}").ok();
    }
    println!("\n{table}");
    let _ = std::fs::write(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench-band-setup.md"), &table);
    Ok(())
}
