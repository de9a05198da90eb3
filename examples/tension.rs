//! SPH in clear tension (`scenes/hard/tension_{1,2,3}d.toml`) with each cure
//! of the tensile instability, coupled (SPH inside an MPM shell) and pure
//! SPH: prints the book's table (pairing and the interior stress at rest
//! against the load) for the dimension given (default 2). About a minute
//! for the eight runs in 2-D, a second in 1-D, a quarter of an hour in 3-D.
//!
//! `cargo run --release --example tension -- [1|2|3]`

use mpmsph::cases::tension::{Cure, run};
use mpmsph::error::Error;

fn main() -> Result<(), Error> {
    let d = match std::env::args().nth(1) {
        Some(a) => a.parse().map_err(|_| Error::invalid("dimension", format!("expected 1, 2 or 3, got `{a}`")))?,
        None => 2,
    };
    println!("| scheme | cure | nearest neighbour / initial, smallest | interior stress / load | mean |");
    println!("|---|---|---|---|---|");
    for pure_sph in [false, true] {
        for cure in Cure::ALL {
            let r = run(d, cure, pure_sph)?;
            println!(
                "| {} | {} | {:.4}{} | {:.3}–{:.3} | {:.4} |",
                if pure_sph { "pure SPH" } else { "coupled" },
                cure.name(),
                r.nearest_neighbour_ratio,
                r.broke_at.map(|s| format!(" (came apart at step {s})")).unwrap_or_default(),
                r.stress_range.0,
                r.stress_range.1,
                r.stress_mean
            );
        }
    }
    Ok(())
}
