//! What an effect costs, and that an effect a scene does not name costs
//! nothing: one predictor–corrector step of a shaken 2-D SPH block (the
//! scheme whose pair loop the effects enter) with
//! - no effect: the loop compiled without any pair term;
//! - artificial viscosity with α = β = 0: the same loop with the term in it,
//!   computing zeros (what "switched off" would cost if it were a flag);
//! - artificial viscosity (α = β = 1), artificial stress, damping.
//!
//! The summary prints ns per particle-step of each.

use criterion::{Criterion, criterion_main};
use mpmsph::cases::bar::Method;
use mpmsph::cases::block::{self, BlockSpec};
use mpmsph::prelude::*;
use std::time::Instant;

mod common;

fn block(effect: &str) -> Simulation<2, CubicSpline, Gimp> {
    let spec = BlockSpec::cells(32);
    let mut sim = block::free::<2, _>(&spec, Method::Sph, Gimp, IntegratorKind::PredictorCorrector).unwrap();
    let m = &mut sim.model;
    match effect {
        "none" => {}
        "viscosity-zero" => m.viscosity = Some(ArtificialViscosity { alpha: 0.0, beta: 0.0, eps: 0.01 }),
        "viscosity" => m.viscosity = Some(ArtificialViscosity::default()),
        "artificial-stress" => m.artificial_stress = Some(ArtificialStress::default()),
        "damping" => m.damping = Some(1.0),
        _ => unreachable!(),
    }
    let st = sim.state_mut();
    for (v, x) in st.v.iter_mut().zip(&st.x) {
        v[0] = (7.0 * x[1]).sin();
        v[1] = (7.0 * x[0]).sin();
    }
    sim
}

fn effects(c: &mut Criterion) {
    let names = ["none", "viscosity-zero", "viscosity", "artificial-stress", "damping"];
    let mut group = c.benchmark_group("effects_sph_2d");
    group.sample_size(20);
    let mut summary = Vec::new();
    for name in names {
        let mut sim = block(name);
        let n = sim.state().len();
        let initial = sim.state().clone();
        group.bench_function(name, |b| b.iter_custom(|iters| common::timed_steps(&mut sim, &initial, iters, 50)));
        let mut sim = block(name);
        let steps = 200;
        let t0 = Instant::now();
        sim.run(steps, |_| {}).unwrap();
        summary.push((name, t0.elapsed().as_secs_f64() * 1e9 / (n as f64 * steps as f64), n));
    }
    group.finish();
    println!("\nSPH block step by effect, {} threads:", rayon::current_num_threads());
    let base = summary[0].1;
    for (name, ns, n) in summary {
        println!(
            "  {name:<18} {n} particles: {ns:>7.0} ns/particle-step ({:+.1} % vs none)",
            100.0 * (ns / base - 1.0)
        );
    }
}

// The macro generates an undocumented public function.
#[allow(missing_docs)]
mod group {
    criterion::criterion_group!(benches, super::effects);
}
criterion_main!(group::benches);
