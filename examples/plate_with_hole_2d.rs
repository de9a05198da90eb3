//! Paper §6.2: a copper plate with a central hole (d/W = 0.2, plane stress),
//! SPH around the hole and MPM outside, pulled by its top and bottom layers,
//! against Howland's stress concentration 3.14 and the Kirsch midline profile;
//! with and without artificial stress.
//!
//! `cargo run --release --example plate_with_hole_2d [-- --out DIR] [--resolution demo|coarse|default|fine]`
//!
//! The plate is `scenes/plate_hole.toml`, refined to the resolution asked for.

use mpmsph::cases::plate_hole::{self, PlateSpec, Resolution};
use mpmsph::output::{Plot, Style, map, vtk, write_csv, write_json};
use mpmsph::prelude::*;
use mpmsph::scene::Scene;
use std::path::PathBuf;
use std::time::Instant;

fn main() -> Result<(), Error> {
    let a: Vec<String> = std::env::args().collect();
    let out = match a.iter().position(|x| x == "--out") {
        Some(i) => PathBuf::from(a.get(i + 1).expect("--out needs a folder")),
        None => PathBuf::from("out/plate_with_hole_2d"),
    };
    let res = match a.iter().position(|x| x == "--resolution") {
        Some(i) => Resolution::parse(a.get(i + 1).map(String::as_str).unwrap_or(""))
            .ok_or_else(|| Error::invalid("--resolution", "expected demo, coarse, default or fine"))?,
        None => Resolution::Default,
    };
    let base: Scene = plate_hole::scene(res);
    let spec = PlateSpec::of(&base)?;
    let mut results = Vec::new();
    let mut profile =
        Plot::new(&format!("Midline σyy / S, {} particles per radius", res.per_radius()), "x [m]", "σyy / S");
    let xc = spec.centre()[0];
    let a_r = spec.radius;
    for sign in [-1.0, 1.0] {
        let kirsch: Vec<(f64, f64)> = (0..200)
            .map(|k| xc + sign * (a_r + (0.5 * spec.width - a_r) * k as f64 / 199.0))
            .map(|x| (x, plate_hole::kirsch(a_r, (x - xc).abs())))
            .collect();
        let label = if sign < 0.0 { "Kirsch (infinite plate)" } else { "Kirsch, right side" };
        profile = profile.with(label, kirsch, Style::Line, 2);
    }
    profile = profile.with(
        "Howland edge value 3.14",
        vec![(xc - a_r, plate_hole::SCF_HOWLAND), (xc + a_r, plate_hole::SCF_HOWLAND)],
        Style::Squares,
        5,
    );
    for (k, (coupling, art)) in
        [("consistent", false), ("consistent", true), ("paper", false), ("paper", true)].into_iter().enumerate()
    {
        let label = format!("{coupling}{}", if art { "+artificial-stress" } else { "" });
        let t0 = Instant::now();
        // ANCHOR: run
        // The scene of scenes/plate_hole.toml at this resolution, with the
        // coupling and the effects of this variant.
        let mut scene = base.clone();
        scene.numerics.coupling = coupling.to_string();
        scene.effects.artificial_stress = art.then(ArtificialStress::default);
        let mut sim = plate_hole::build(&scene)?;
        let r = plate_hole::run(&mut sim, &scene);
        // ANCHOR_END: run
        // A variant that goes unstable is a result to report, not a reason
        // to stop the others.
        let r = match r {
            Err(e @ Error::NonFinite { .. }) => {
                println!("{label:<32} UNSTABLE: {e}");
                results.push(serde_json::json!({
                    "coupling": coupling,
                    "artificial_stress": art,
                    "resolution": res.name(),
                    "unstable": e.to_string(),
                }));
                continue;
            }
            other => other?,
        };
        let wall = t0.elapsed().as_secs_f64();
        println!(
            "{label:<32} SCF {:.3} ({:+.1} %), nearest particle {:.3}, band jump {:.2}, Kirsch r≥1.5a {:.1} %, min NN {:.3} ({} particles, {} steps, {:.0} s)",
            r.scf,
            100.0 * (r.scf / plate_hole::SCF_HOWLAND - 1.0),
            r.scf_nearest_particle,
            r.band_jump_ratio,
            100.0 * r.kirsch_midline_error_rel,
            r.min_neighbor_distance_rel,
            sim.state().len(),
            sim.step,
            wall
        );
        profile =
            profile.with(&label, r.midline.iter().map(|&(x, v, _)| (x, v)).collect(), Style::Dots, [0, 1, 3, 4][k]);
        let rows: Vec<Vec<String>> = r
            .midline
            .iter()
            .map(|&(x, v, kk)| {
                vec![format!("{x:.6}"), format!("{v:.6}"), format!("{kk:.6}"), format!("{:.4e}", (v - kk) / kk)]
            })
            .collect();
        write_csv(&out.join(format!("midline_{label}.csv")), &["x", "sigma_yy_over_S", "kirsch", "rel_error"], &rows)?;
        if k == 0 {
            map::draw_von_mises(&out.join("von_mises.png"), &label, &sim)?;
            vtk::write_particles(&out.join("particles.vtk"), &sim)?;
            vtk::write_grid(&out.join("grid.vtk"), &sim)?;
        }
        results.push(serde_json::json!({
            "method": "coupled",
            "dim": 2,
            "coupling": coupling,
            "artificial_stress": art,
            "resolution": res.name(),
            "particles_per_radius": res.per_radius(),
            "nominal_stress": r.nominal_stress,
            "nominal_stress_method": "mean σyy over the full particle row nearest y = W/4",
            "scf": r.scf,
            "scf_reference": r.scf_reference,
            "scf_error_rel": r.scf_error_rel,
            "scf_nearest_particle": r.scf_nearest_particle,
            "band_jump_ratio": r.band_jump_ratio,
            "kirsch_midline_error_rel": r.kirsch_midline_error_rel,
            "min_neighbor_distance_rel": r.min_neighbor_distance_rel,
            "particles": sim.state().len(),
            "steps": sim.step,
            "wall_s": wall,
        }));
    }
    profile.draw(&out.join("midline.png"))?;
    write_json(
        &out.join("summary.json"),
        &serde_json::json!({ "case": "plate_with_hole_2d", "resolution": res.name(), "results": results }),
    )?;
    println!("results in {}", out.display());
    Ok(())
}
