//! scratch
use mpmsph::cases::plate_hole::{self, PlateSpec, Resolution};
use mpmsph::prelude::*;
use std::time::Instant;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let res = Resolution::parse(&args[1]).unwrap();
    let coupling = &args[2];
    let transits: f64 = args[3].parse().unwrap();
    let courant: f64 = args[4].parse().unwrap();
    let art = args.get(5).map(|s| s == "as").unwrap_or(false);
    let mut spec = PlateSpec::paper(res);
    if let Some(d) = args.get(6) {
        spec.damping = d.parse().unwrap();
    }
    if let Some(m) = args.get(7) {
        spec.sph_box = match m.as_str() {
            "mpm" => (0.0, 0.0),
            "sph" => (-1.0, 2.0),
            _ => spec.sph_box,
        };
    }
    let t0 = Instant::now();
    let mut sim = plate_hole::build(
        &spec,
        mpmsph::coupling::by_name(coupling).unwrap(),
        art.then(ArtificialStress::default),
        IntegratorKind::PredictorCorrector,
        courant,
    )
    .unwrap();
    if let Some(h) = args.get(8) {
        let k: f64 = h.parse().unwrap();
        sim.model.hourglass = Some(mpmsph::adjoint::Hourglass { coefficient: 0.0, stiffness: k });
    }
    let r = plate_hole::run(&mut sim, &spec, transits).unwrap();
    println!("{} particles, {} steps, {:.1}s: {:?}", sim.state().len(), sim.step, t0.elapsed().as_secs_f64(), r);
    for (x, v, k) in r.midline.iter().step_by(1) {
        if *x > 0.05 {
            print!("({:.4} {:.3} {:.3}) ", x, v, k);
        }
    }
    println!();
}
