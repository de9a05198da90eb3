//! The `mpmsph` command. Until the scene-file interface exists it runs the
//! paper's 1-D compression bar with the default coupling and prints the
//! interior strain against the analytic −σ/E; `--help` says where the
//! validation examples are.

use mpmsph::cases::bar::{self, Loading, Method};
use mpmsph::prelude::*;

fn main() {
    if std::env::args().any(|a| a == "--help" || a == "-h") {
        println!(
            "mpmsph: coupled MPM-SPH for elastic solids.\n\
             With no arguments: the 1-D copper bar under 1 MPa compression (coupled, default coupling).\n\
             Validation runs: cargo run --release --example <bar_compression_1d | bar_reversibility_1d |\n\
             coupling_1d | biaxial_compression | plate_with_hole_2d>"
        );
        return;
    }
    let run = || -> Result<bar::CompressionResult, Error> {
        let mut sim =
            bar::compression(Method::Coupled, Gimp, IntegratorKind::PredictorCorrector, Loading::Traction, 5.0, 0.1)?;
        bar::run_compression(&mut sim, 40.0)
    };
    match run() {
        Ok(r) => println!(
            "coupled bar, consistent coupling: interior strain {:.6e} (analytic {:.6e}), mean error {:.2e}, worst particle {:.2e}, {} steps",
            r.strain,
            bar::STRAIN_ANALYTIC,
            r.rel_error,
            r.rel_error_worst,
            r.steps
        ),
        Err(e) => {
            eprintln!("mpmsph: {e}");
            std::process::exit(1);
        }
    }
}
