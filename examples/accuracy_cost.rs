//! What accuracy costs: the same study as `mpmsph study accuracy-cost`
//! (`mpmsph::cases::study::report`), from a program.
//!
//! `cargo run --release --example accuracy_cost -- [--out DIR] [--levels N] [--config LABEL]... [CASE...]`

use mpmsph::cases::study;
use mpmsph::error::Error;
use mpmsph::output::out_dir;

fn main() -> Result<(), Error> {
    let out = out_dir("out/accuracy_cost");
    let mut args = std::env::args().skip(1);
    let (mut levels, mut cases, mut configs) = (4, Vec::new(), Vec::new());
    while let Some(a) = args.next() {
        match a.as_str() {
            "--levels" => {
                levels = args
                    .next()
                    .and_then(|l| l.parse().ok())
                    .ok_or_else(|| Error::invalid("--levels", "expected a whole number of levels"))?
            }
            "--config" => configs.push(args.next().ok_or_else(|| Error::invalid("--config", "expected a label"))?),
            "--out" => {
                args.next(); // read by out_dir
            }
            c => cases.push(c.to_string()),
        }
    }
    study::report(&cases, &configs, levels, &out).map(|_| ())
}
