//! Cell crossing (`scenes/hard/cell_crossing_{1d,2d,3d}.toml`): a free body in
//! its first mode translating four cells per period, against the same body
//! at rest, with linear hats and GIMP and with both MPM integrators. Prints
//! the book's table (the noise: the stress difference over the amplitude).
//! A few minutes.
//!
//! `cargo run --release --example cell_crossing`

use mpmsph::cases::cell_crossing::{run, scene};
use mpmsph::error::Error;
use mpmsph::integrate::IntegratorKind;
use mpmsph::scene::ShapeFnName;

fn main() -> Result<(), Error> {
    println!("| D | cells | shape | integrator | node-mass cut-off | noise, largest | noise, rms |");
    println!("|---|---|---|---|---|---|---|");
    for (d, levels) in [(1usize, 3), (2, 2), (3, 2)] {
        for l in 0..levels {
            for shape in [ShapeFnName::Linear, ShapeFnName::Gimp] {
                for integrator in [IntegratorKind::PredictorCorrector, IntegratorKind::SymplecticEuler] {
                    // The cut-off only where the one-transfer step needs it.
                    let cutoffs: &[f64] = match (d, shape, integrator) {
                        (2 | 3, ShapeFnName::Linear, IntegratorKind::SymplecticEuler) => &[0.0, 1e-3, 5e-2],
                        _ => &[0.0],
                    };
                    for &cutoff in cutoffs {
                        let f = 2f64.powi(l);
                        let mut s = scene(d, shape)?.refined(f);
                        s.numerics.integrator = integrator;
                        s.numerics.node_mass_cutoff = cutoff;
                        let cells = (1.0 / s.grid.cell).round();
                        let (max, rms) = match run(&s, 10) {
                            Ok(r) => (format!("{:.3}", r.noise_max), format!("{:.4}", r.noise_rms)),
                            Err(e) => (format!("stopped: {e}"), "–".into()),
                        };
                        println!(
                            "| {d} | {cells} | {} | {} | {cutoff} | {max} | {rms} |",
                            shape.name(),
                            integrator.name()
                        );
                    }
                }
            }
        }
    }
    Ok(())
}
