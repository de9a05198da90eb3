//! The stability map: for each method (SPH, MPM, coupled) and integrator
//! (predictor–corrector, leapfrog, symplectic Euler), the largest Courant number at which the
//! free 1-D bar and the free 2-D block vibrate for 20 transits without their
//! energy growing past 1.5×, by bisection (`mpmsph::cases::stability`).
//! Writes `stability_map.csv`, `stability_map.md` and `stability_map.png`.
//!
//! `cargo run --release --example stability_map -- [--out DIR] [--quick]`
//! (`--quick`: the 1-D bar only, four halvings).

use mpmsph::cases::bar::Method;
use mpmsph::cases::stability::largest_stable_courant;
use mpmsph::error::Error;
use mpmsph::integrate::IntegratorKind;
use mpmsph::output::{Plot, Style, out_dir, write_csv};
use std::time::Instant;

fn main() -> Result<(), Error> {
    let out = out_dir("out/stability_map");
    let quick = std::env::args().any(|a| a == "--quick");
    let (dims, iterations): (&[usize], usize) = if quick { (&[1], 4) } else { (&[1, 2], 7) };
    let mut rows = Vec::new();
    let mut md = String::from(
        "| D | method | integrator | largest stable Courant number | trials | time (s) |\n|---|---|---|---|---|---|\n",
    );
    let mut plot =
        Plot::new("Largest stable Courant number (20 transits, energy < 1.5 E0)", "dimension", "Courant number");
    let mut series = 0;
    for method in Method::ALL {
        for integrator in
            [IntegratorKind::PredictorCorrector, IntegratorKind::Leapfrog, IntegratorKind::SymplecticEuler]
        {
            let mut pts = Vec::new();
            for &d in dims {
                let t0 = Instant::now();
                let p = largest_stable_courant(d, method, integrator, iterations)?;
                let secs = t0.elapsed().as_secs_f64();
                let shown = if p.stable_at_max {
                    format!("≥ {:.3} (the largest allowed)", p.courant)
                } else {
                    format!("{:.3}", p.courant)
                };
                println!("{d}-D {:<8} {:<20} {shown} ({} trials, {secs:.1} s)", p.method, p.integrator, p.trials);
                md.push_str(&format!(
                    "| {d} | {} | {} | {shown} | {} | {secs:.1} |\n",
                    p.method, p.integrator, p.trials
                ));
                rows.push(vec![
                    d.to_string(),
                    p.method.into(),
                    p.integrator.into(),
                    format!("{}", p.courant),
                    p.stable_at_max.to_string(),
                    p.trials.to_string(),
                ]);
                pts.push((d as f64, p.courant));
            }
            let style = match integrator {
                IntegratorKind::Leapfrog => Style::Squares,
                IntegratorKind::PredictorCorrector => Style::Dots,
                IntegratorKind::SymplecticEuler => Style::Line,
            };
            plot = plot.with(&format!("{} {}", method.name(), integrator.name()), pts, style, series);
            series += 1;
        }
    }
    write_csv(
        &out.join("stability_map.csv"),
        &["dimension", "method", "integrator", "courant", "stable_at_max", "trials"],
        &rows,
    )?;
    mpmsph::output::write_atomic(&out.join("stability_map.md"), md.as_bytes())?;
    plot.draw(&out.join("stability_map.png"))?;
    println!("stability map in {}", out.display());
    Ok(())
}
