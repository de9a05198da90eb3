//! What accuracy costs: the same study as `mpmsph study accuracy-cost`
//! (`mpmsph::cases::study`), from a program.
//!
//! `cargo run --release --example accuracy_cost -- [--out DIR] [--levels N] [CASE...]`

use mpmsph::cases::study;
use mpmsph::error::Error;
use mpmsph::output::out_dir;

fn main() -> Result<(), Error> {
    let out = out_dir("out/accuracy_cost");
    let mut args = std::env::args().skip(1);
    let (mut levels, mut cases) = (4, Vec::new());
    while let Some(a) = args.next() {
        match a.as_str() {
            "--levels" => levels = args.next().and_then(|l| l.parse().ok()).expect("--levels N"),
            "--out" => {
                args.next();
            }
            c => cases.push(c.to_string()),
        }
    }
    if cases.is_empty() {
        cases = study::CASES.iter().map(|c| c.to_string()).collect();
    }
    let rows = study::accuracy_cost(&cases, levels, |r| {
        println!("{:<16} {:<46} cell {:<8} error {:.3e} wall {:.3} s", r.case, r.config, r.cell, r.error, r.wall_s);
    })?;
    for (case, config, p) in study::orders(&rows) {
        println!("{case:<16} {config:<46} observed order {p:.2}");
    }
    let files = study::write(&rows, &out)?;
    println!("wrote {} in {}", files.join(", "), out.display());
    Ok(())
}
