//! Paper §6.1: biaxial compression of a 1 m copper plate (plane strain, MPM on
//! the outer 0.2 m, SPH inside) at cell 0.1 m and 0.025 m, and its 3-D twin (a
//! cube under equal compression on all six faces), from the same functions;
//! with the paper's and the default coupling, traction and layer loading.
//!
//! `cargo run --release --example biaxial_compression [-- --out DIR] [--quick]`
//! (`--quick`: the 2-D plate at cell 0.1 m only).

use mpmsph::cases::bar::Loading;
use mpmsph::cases::biaxial::{self, BiaxialSpec};
use mpmsph::output::{Plot, Style, map, vtk, write_json};
use mpmsph::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

// ANCHOR: parameters
const RAMP_TRANSITS: f64 = 5.0;
const RUN_TRANSITS: f64 = 30.0;
const COURANT: f64 = 0.1;
// ANCHOR_END: parameters

fn args() -> (PathBuf, bool) {
    let a: Vec<String> = std::env::args().collect();
    let out = match a.iter().position(|x| x == "--out") {
        Some(i) => PathBuf::from(a.get(i + 1).expect("--out needs a folder")),
        None => PathBuf::from("out/biaxial_compression"),
    };
    (out, a.iter().any(|x| x == "--quick"))
}

struct Case {
    dim: usize,
    cell: f64,
    coupling: &'static str,
    loading: Loading,
}

fn run_case<const D: usize>(c: &Case, out: &Path) -> Result<serde_json::Value, Error>
where
    Const<D>: Dim<D>,
{
    let spec = BiaxialSpec::paper(c.cell);
    let coupling = mpmsph::coupling::by_name::<D, _, _>(c.coupling).expect("known coupling");
    let t0 = Instant::now();
    // ANCHOR: run
    let mut sim = biaxial::build::<D, _>(
        &spec,
        Gimp,
        IntegratorKind::PredictorCorrector,
        c.loading,
        coupling,
        RAMP_TRANSITS,
        COURANT,
    )?;
    let r = biaxial::run(&mut sim, &spec, RUN_TRANSITS)?;
    // ANCHOR_END: run
    let wall = t0.elapsed().as_secs_f64();
    let tag = format!("{D}d_cell{}_{}_{}", c.cell, c.coupling, c.loading.name());
    println!(
        "{:<40} stress {:>9.3e}  shear {:>9.3e}  strain {:>9.3e}  ({} particles, {} steps, {:.1} s)",
        tag,
        r.max_stress_error_rel,
        r.max_shear_rel,
        r.strain_error_rel,
        sim.state().len(),
        sim.step,
        wall
    );
    let st = sim.state();
    if c.loading == Loading::Traction {
        vtk::write_particles(&out.join(format!("particles_{tag}.vtk")), &sim)?;
        vtk::write_grid(&out.join(format!("grid_{tag}.vtk")), &sim)?;
        let ids = biaxial::centre_lines(&st.x, &spec);
        let centre = 0.5 * spec.size;
        let mut plot = Plot::new(
            &format!("{D}-D, cell {} m, {}: centre-line normal stress", c.cell, c.coupling),
            "position along the line [m]",
            "σ_dd / (-1 MPa)",
        );
        for d in 0..D {
            let on: Vec<(f64, f64)> = ids
                .iter()
                .filter(|&&p| (0..D).filter(|&e| e != d).all(|e| (st.x[p][e] - centre).abs() < spec.spacing))
                .map(|&p| (st.x[p][d], st.stress[p][(d, d)] / -biaxial::LOAD))
                .collect();
            let axis = ["x", "y", "z"][d];
            plot = plot.with(
                &format!("σ{axis}{axis} along {axis}"),
                on,
                if d == 0 { Style::Dots } else { Style::Squares },
                d,
            );
        }
        plot = plot.with("analytic", vec![(0.0, 1.0), (spec.size, 1.0)], Style::Line, 2);
        plot.draw(&out.join(format!("centre_lines_{tag}.png")))?;
        map::draw_von_mises(&out.join(format!("von_mises_{tag}.png")), &tag, &sim)?;
    }
    Ok(serde_json::json!({
        "method": "coupled",
        "coupling": c.coupling,
        "dim": D,
        "cell": c.cell,
        "loading": c.loading.name(),
        "max_stress_error_rel": r.max_stress_error_rel,
        "max_shear_rel": r.max_shear_rel,
        "strain_error_rel": r.strain_error_rel,
        "strain_analytic": biaxial::strain_analytic::<D>(),
        "particles": sim.state().len(),
        "steps": sim.step,
        "wall_s": wall,
    }))
}

fn main() -> Result<(), Error> {
    let (out, quick) = args();
    let mut cases = Vec::new();
    for coupling in ["paper", "consistent"] {
        for loading in [Loading::Traction, Loading::LayerStress] {
            cases.push(Case { dim: 2, cell: 0.1, coupling, loading });
        }
        if !quick {
            cases.push(Case { dim: 2, cell: 0.025, coupling, loading: Loading::Traction });
            cases.push(Case { dim: 3, cell: 0.1, coupling, loading: Loading::Traction });
        }
    }
    let mut results = Vec::new();
    for c in &cases {
        results.push(if c.dim == 2 { run_case::<2>(c, &out)? } else { run_case::<3>(c, &out)? });
    }
    write_json(&out.join("summary.json"), &serde_json::json!({ "case": "biaxial_compression", "results": results }))?;
    println!("results in {}", out.display());
    Ok(())
}
