//! SPH in clear tension (`scenes/hard/tension_2d.toml`) with each cure of the
//! tensile instability, coupled (SPH inside an MPM shell) and pure SPH:
//! prints the book's table (pairing and the stress at rest against the
//! load). About a minute for the eight runs.
//!
//! `cargo run --release --example tension_2d`

use mpmsph::cases::tension::{Cure, run};
use mpmsph::error::Error;

fn main() -> Result<(), Error> {
    println!("| scheme | cure | nearest neighbour / initial, smallest | central stress / load | mean |");
    println!("|---|---|---|---|---|");
    for pure_sph in [false, true] {
        for cure in Cure::ALL {
            let r = run(cure, pure_sph)?;
            println!(
                "| {} | {} | {:.4} | {:.3}–{:.3} | {:.4} |",
                if pure_sph { "pure SPH" } else { "coupled" },
                cure.name(),
                r.nearest_neighbour_ratio,
                r.stress_range.0,
                r.stress_range.1,
                r.stress_mean
            );
        }
    }
    Ok(())
}
