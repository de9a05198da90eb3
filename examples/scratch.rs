//! scratch
use mpmsph::cases::bar::Loading;
use mpmsph::cases::biaxial::{self, BiaxialSpec};
use mpmsph::prelude::*;
use std::time::Instant;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cell: f64 = args[1].parse().unwrap();
    let transits: f64 = args[2].parse().unwrap();
    let dim: usize = args[3].parse().unwrap();
    let spec = BiaxialSpec::paper(cell);
    for c in ["paper", "consistent"] {
        for loading in [Loading::Traction, Loading::LayerStress] {
            let t0 = Instant::now();
            if dim == 2 {
                let mut sim = biaxial::build::<2, _>(
                    &spec,
                    Gimp,
                    IntegratorKind::PredictorCorrector,
                    loading,
                    mpmsph::coupling::by_name(c).unwrap(),
                    5.0,
                    0.1,
                )
                .unwrap();
                let r = biaxial::run(&mut sim, &spec, transits).unwrap();
                println!(
                    "{c} {loading:?} 2-D: {r:?} n={} steps={} {:.1}s",
                    sim.state().len(),
                    sim.step,
                    t0.elapsed().as_secs_f64()
                );
            } else {
                let mut sim = biaxial::build::<3, _>(
                    &spec,
                    Gimp,
                    IntegratorKind::PredictorCorrector,
                    loading,
                    mpmsph::coupling::by_name(c).unwrap(),
                    5.0,
                    0.1,
                )
                .unwrap();
                let r = biaxial::run(&mut sim, &spec, transits).unwrap();
                println!(
                    "{c} {loading:?} 3-D: {r:?} n={} steps={} {:.1}s",
                    sim.state().len(),
                    sim.step,
                    t0.elapsed().as_secs_f64()
                );
            }
        }
    }
}
