//! Rigid rotation of a free MPM square (and cube) with mass-weighted and
//! least-squares nodal velocities (linear hats; GIMP with the mean only),
//! each integrator, and of the coupled square (SPH half, MPM half, the
//! consistent coupling): prints the book's table, the largest stress over
//! ρcv after 2,500, 5,000 and 10,000 steps, against the centripetal scale
//! ρv² = (v/c) ρcv; and the coupled square re-typed as it turns through
//! regions fixed in space (6 and 12 cells). About nine minutes.
//!
//! `cargo run --release --example rotation`

use mpmsph::cases::bar::Method;
use mpmsph::cases::rotation::{Spin, SpinResult, centripetal_ratio, spin, spin_with};
use mpmsph::error::Error;
use mpmsph::integrate::IntegratorKind;
use mpmsph::mpm::NodalRule;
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
        for nv in [NodalRule::MassWeighted, NodalRule::LeastSquares] {
            let name = |shape: &str| format!("2, {shape}, {nv:?}, {}", integrator.name());
            row(name("linear"), spin::<2, _>(Linear, 6, Method::Mpm, nv, integrator, &steps));
            if nv == NodalRule::MassWeighted {
                // Least squares refuses GIMP (see mpmsph::mpm::least_squares).
                row(name("GIMP"), spin::<2, _>(Gimp, 6, Method::Mpm, nv, integrator, &steps));
            }
            row(name("linear, coupled"), spin::<2, _>(Linear, 6, Method::Coupled, nv, integrator, &steps));
        }
    }
    // The coupled square turning through regions fixed in space, re-typed:
    // the plane 0.012 m right of the centre, so points cross it early.
    for cells in [6, 12] {
        let mut s = Spin::new(cells, Method::Coupled, NodalRule::LeastSquares, IntegratorKind::Leapfrog);
        s.retype = true;
        s.interface = 0.52;
        let r = spin_with::<2, _>(Linear, &s, &steps);
        if let Ok(r) = &r {
            println!("({cells} cells, re-typed: {} switches on {} steps)", r.retyped, r.retype_steps);
        }
        row(format!("2, linear, LeastSquares, leapfrog, coupled, re-typed, {cells} cells"), r);
    }
    for nv in [NodalRule::MassWeighted, NodalRule::LeastSquares] {
        for method in [Method::Mpm, Method::Coupled] {
            let label = format!("3, linear, {nv:?}, leapfrog, {}", method.name());
            row(label, spin::<3, _>(Linear, 6, method, nv, IntegratorKind::Leapfrog, &steps));
        }
    }
}
