//! Cost of one full time step (predictor–corrector, two rate evaluations) of a
//! free copper block, for each method, in 2-D and 3-D at a few particle counts.
//! Criterion reports throughput in particle-steps per second; the summary at
//! the end prints ns per particle-step.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_main};
use mpmsph::cases::bar::Method;
use mpmsph::cases::block::{self, BlockSpec};
use mpmsph::prelude::*;
use std::time::Instant;

mod common;

fn shaken<const D: usize>(cells: usize, method: Method, coupling: &str) -> Simulation<D, CubicSpline, Gimp>
where
    Const<D>: Dim<D>,
{
    let spec = BlockSpec::cells(cells);
    let mut sim = block::free::<D, _>(&spec, method, Gimp, IntegratorKind::PredictorCorrector).unwrap();
    sim.set_coupling_pass(mpmsph::coupling::by_name(coupling).unwrap());
    let st = sim.state_mut();
    for (v, x) in st.v.iter_mut().zip(&st.x) {
        for d in 0..D {
            v[d] = 1.0 * (7.0 * x[(d + 1) % D]).sin();
        }
    }
    sim
}

fn ns_per_particle_step<const D: usize>(sim: &mut Simulation<D, CubicSpline, Gimp>) -> f64 {
    let n = sim.state().len() as f64;
    let steps = (2e6 / n).clamp(5.0, 200.0) as u64;
    let t0 = Instant::now();
    sim.run(steps, |_| {}).unwrap();
    t0.elapsed().as_secs_f64() * 1e9 / (n * steps as f64)
}

fn bench_dim<const D: usize>(c: &mut Criterion, sizes: &[usize], couplings: &[&str], summary: &mut Vec<String>)
where
    Const<D>: Dim<D>,
{
    let mut group = c.benchmark_group(format!("step_{D}d"));
    group.sample_size(10);
    for &cells in sizes {
        let variants = [(Method::Sph, "paper"), (Method::Mpm, "paper")]
            .into_iter()
            .chain(couplings.iter().map(|&c| (Method::Coupled, c)));
        for (method, coupling) in variants {
            let label =
                if method == Method::Coupled { format!("coupled-{coupling}") } else { method.name().to_string() };
            let mut sim = shaken::<D>(cells, method, coupling);
            let n = sim.state().len();
            group.throughput(Throughput::Elements(n as u64));
            let initial = sim.state().clone();
            group.bench_with_input(BenchmarkId::new(&label, n), &n, |b, _| {
                b.iter_custom(|iters| common::timed_steps(&mut sim, &initial, iters, 100))
            });
            let mut sim = shaken::<D>(cells, method, coupling);
            summary.push(format!(
                "{D}-D {:<19} {n:>7} particles: {:>8.0} ns/particle-step",
                label,
                ns_per_particle_step(&mut sim)
            ));
        }
    }
    group.finish();
}

fn steps(c: &mut Criterion) {
    let mut summary = Vec::new();
    // The consistent coupling's one-time band correction is skipped in 3-D here
    // (its setup cost, not the step, dominates at these sizes).
    bench_dim::<2>(c, &[8, 16, 32], &["paper", "consistent"], &mut summary);
    bench_dim::<3>(c, &[6, 10], &["paper"], &mut summary);
    println!("\nFull predictor-corrector step, {} threads:", rayon::current_num_threads());
    for s in summary {
        println!("  {s}");
    }
}

// The macro generates an undocumented public function.
#[allow(missing_docs)]
mod group {
    criterion::criterion_group!(benches, super::steps);
}
criterion_main!(group::benches);
