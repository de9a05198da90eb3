//! Rigid rotation of a free MPM square (and cube) with mass-weighted and
//! least-squares nodal velocities (linear hats; GIMP with the mean only),
//! each integrator:
//! prints the book's table, the largest stress over ρcv after 2,500, 5,000
//! and 10,000 steps, against the centripetal scale ρv² = (v/c) ρcv. About a
//! minute and a half.
//!
//! `cargo run --release --example rotation`

use mpmsph::cases::rotation::{SpinResult, centripetal_ratio, spin};
use mpmsph::error::Error;
use mpmsph::integrate::IntegratorKind;
use mpmsph::least_squares::NodalVelocity;
use mpmsph::shape::{Gimp, Linear};

fn row(label: String, r: Result<SpinResult, Error>) {
    match r {
        Ok(r) => println!(
            "| {label} | {} | {:.1e} | {:.1e} |",
            r.stress.iter().map(|s| format!("{s:.2e}")).collect::<Vec<_>>().join(" / "),
            r.energy_rel,
            r.momentum_rel
        ),
        Err(e) => println!("| {label} | stopped: {e} |"),
    }
}

fn main() {
    println!("ρv²/ρcv = {:.2e}", centripetal_ratio());
    println!(
        "| D, shape, nodal velocity, integrator | largest |σ| / ρcv after 2,500 / 5,000 / 10,000 steps | energy error | net momentum |"
    );
    println!("|---|---|---|---|");
    let steps = [2500, 5000, 10000];
    for integrator in [IntegratorKind::Leapfrog, IntegratorKind::SymplecticEuler, IntegratorKind::PredictorCorrector] {
        for nv in [NodalVelocity::MassWeighted, NodalVelocity::LeastSquares] {
            let name = |shape: &str| format!("2, {shape}, {nv:?}, {}", integrator.name());
            row(name("linear"), spin::<2, _>(Linear, 6, nv, integrator, &steps));
            if nv == NodalVelocity::MassWeighted {
                // Least squares refuses GIMP (see mpmsph::least_squares).
                row(name("GIMP"), spin::<2, _>(Gimp, 6, nv, integrator, &steps));
            }
        }
    }
    for nv in [NodalVelocity::MassWeighted, NodalVelocity::LeastSquares] {
        row(format!("3, linear, {nv:?}, leapfrog"), spin::<3, _>(Linear, 6, nv, IntegratorKind::Leapfrog, &steps));
    }
}
