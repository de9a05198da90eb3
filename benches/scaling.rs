//! How the cost of a step grows with the particle count and the threads: a
//! free, shaken copper block (two points per cell and axis) in D = 1, 2, 3,
//! from about 10³ to 10⁶ particles, for SPH, MPM with linear hats and with
//! GIMP, and the coupled block (SPH below the mid-plane, MPM above), each on
//! 1 thread and on every core. Every configuration is a criterion benchmark;
//! the summary at the end (also written to `target/bench-scaling.md`) gives ns
//! per particle-step, the speed-up on all cores, and the share of each stage
//! of the rate evaluations.
//!
//! `MPMSPH_BENCH_MAX` caps the particle count (default 1e6), e.g.
//! `MPMSPH_BENCH_MAX=1e5 cargo bench --bench scaling`;
//! `MPMSPH_BENCH_INTEGRATOR` picks the integrator by its scene name
//! (default `predictor-corrector`; `symplectic-euler` is the one-evaluation
//! step); `MPMSPH_BENCH_ONLY` keeps the configurations whose name contains
//! it (`2d_coupled`, `3d_mpm-gimp`, `_sph`).

use criterion::{BenchmarkId, Criterion, SamplingMode, Throughput, criterion_main};
use mpmsph::cases::bar::Method;
use mpmsph::cases::block::{self, BlockSpec};
use mpmsph::prelude::*;
use std::fmt::Write as _;
use std::time::{Duration, Instant};

mod common;

/// One method of the sweep: the discretisation and the shape function.
#[derive(Clone, Copy)]
enum Variant {
    Sph,
    MpmLinear,
    MpmGimp,
    Coupled,
}

impl Variant {
    const ALL: [Variant; 4] = [Variant::Sph, Variant::MpmLinear, Variant::MpmGimp, Variant::Coupled];
    fn name(self) -> &'static str {
        match self {
            Variant::Sph => "sph",
            Variant::MpmLinear => "mpm-linear",
            Variant::MpmGimp => "mpm-gimp",
            Variant::Coupled => "coupled",
        }
    }
    fn method(self) -> Method {
        match self {
            Variant::Sph => Method::Sph,
            Variant::MpmLinear | Variant::MpmGimp => Method::Mpm,
            Variant::Coupled => Method::Coupled,
        }
    }
}

/// The integrator `MPMSPH_BENCH_INTEGRATOR` names (predictor–corrector if none).
fn integrator() -> IntegratorKind {
    match std::env::var("MPMSPH_BENCH_INTEGRATOR") {
        Ok(name) => {
            serde::Deserialize::deserialize(serde::de::value::StrDeserializer::<serde::de::value::Error>::new(&name))
                .unwrap_or_else(|e| panic!("MPMSPH_BENCH_INTEGRATOR={name}: {e}"))
        }
        Err(_) => IntegratorKind::PredictorCorrector,
    }
}

/// A shaken block of `cells` cells per edge (the consistent coupling in 1-D
/// and 2-D; in 3-D the paper's, whose one-time band solve would dominate the
/// setup of the large blocks).
fn shaken<const D: usize, S: ShapeFn<D>>(cells: usize, method: Method, shape: S) -> Simulation<D, CubicSpline, S>
where
    Const<D>: Dim<D>,
{
    let spec = BlockSpec::cells(cells);
    let mut sim = block::free::<D, S>(&spec, method, shape, integrator()).unwrap();
    if method == Method::Coupled && D == 3 {
        sim.set_coupling_pass(mpmsph::coupling::by_name("paper").unwrap());
    }
    let st = sim.state_mut();
    for (v, x) in st.v.iter_mut().zip(&st.x) {
        for d in 0..D {
            v[d] = 1.0 * (7.0 * x[(d + 1) % D]).sin();
        }
    }
    sim
}

/// Wall time per particle-step over about 2·10⁶ particle-steps (at least 3
/// steps), after two untimed steps, and the stage shares of the timed steps.
fn measure<const D: usize, S: ShapeFn<D>>(sim: &mut Simulation<D, CubicSpline, S>) -> (f64, Vec<(String, f64)>) {
    sim.run(2, |_| {}).unwrap();
    let before: Vec<(&str, f64)> = sim.model.stage_times().totals().to_vec();
    let n = sim.state().len() as f64;
    let steps = (2e6 / n).clamp(3.0, 200.0) as u64;
    let t0 = Instant::now();
    sim.run(steps, |_| {}).unwrap();
    let wall = t0.elapsed().as_secs_f64();
    let stages = sim
        .model
        .stage_times()
        .totals()
        .iter()
        .map(|(s, t)| {
            let t0 = before.iter().find(|b| b.0 == *s).map_or(0.0, |b| b.1);
            (s.to_string(), (t - t0) / wall)
        })
        .collect();
    (wall * 1e9 / (n * steps as f64), stages)
}

struct Row {
    dim: usize,
    variant: &'static str,
    particles: usize,
    threads: usize,
    ns: f64,
    stages: Vec<(String, f64)>,
}

fn run_variant<const D: usize, S: ShapeFn<D>>(
    c: &mut Criterion,
    cells: usize,
    v: Variant,
    shape: S,
    pools: &[(usize, rayon::ThreadPool)],
    rows: &mut Vec<Row>,
) where
    Const<D>: Dim<D>,
{
    let name = format!("scaling_{D}d_{}", v.name());
    if std::env::var("MPMSPH_BENCH_ONLY").is_ok_and(|only| !name.contains(&only)) {
        return;
    }
    let mut group = c.benchmark_group(name);
    // Flat sampling: ten samples of equal length, so a 10⁶-particle step
    // (about a second) costs ten steps, not criterion's linear ramp of 55.
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for (threads, pool) in pools {
        let mut sim = shaken::<D, S>(cells, v.method(), shape);
        let n = sim.state().len();
        let initial = sim.state().clone();
        group.throughput(Throughput::Elements(n as u64));
        group.bench_with_input(BenchmarkId::new(format!("{threads}t"), n), &n, |b, _| {
            b.iter_custom(|iters| pool.install(|| common::timed_steps(&mut sim, &initial, iters, 50)))
        });
        let mut sim = shaken::<D, S>(cells, v.method(), shape);
        let (ns, stages) = pool.install(|| measure(&mut sim));
        rows.push(Row { dim: D, variant: v.name(), particles: n, threads: *threads, ns, stages });
    }
    group.finish();
}

fn dim<const D: usize>(c: &mut Criterion, max: f64, pools: &[(usize, rayon::ThreadPool)], rows: &mut Vec<Row>)
where
    Const<D>: Dim<D>,
{
    for target in [1e3, 1e4, 1e5, 1e6] {
        if target > max {
            continue;
        }
        // (2·cells)^D points.
        let cells = (0.5 * f64::powf(target, 1.0 / D as f64)).round().max(1.0) as usize;
        for v in Variant::ALL {
            match v {
                Variant::MpmLinear => run_variant::<D, _>(c, cells, v, Linear, pools, rows),
                _ => run_variant::<D, _>(c, cells, v, Gimp, pools, rows),
            }
        }
    }
}

fn report(rows: &[Row]) -> String {
    let cores = rows.iter().map(|r| r.threads).max().unwrap_or(1);
    let mut s = format!(
        "| D | method | particles | ns/particle-step, 1 thread | {cores} threads | speed-up | largest stages (1 thread) |\n|---|---|---|---|---|---|---|\n"
    );
    for r in rows.iter().filter(|r| r.threads == 1) {
        let many = rows
            .iter()
            .find(|q| q.dim == r.dim && q.variant == r.variant && q.particles == r.particles && q.threads == cores);
        let mut stages = r.stages.clone();
        stages.sort_by(|a, b| b.1.total_cmp(&a.1));
        let top: Vec<String> = stages.iter().take(3).map(|(n, f)| format!("{n} {:.0} %", 100.0 * f)).collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.0} | {} | {} | {} |",
            r.dim,
            r.variant,
            r.particles,
            r.ns,
            many.map_or("—".into(), |m| format!("{:.0}", m.ns)),
            many.map_or("—".into(), |m| format!("{:.2}×", r.ns / m.ns)),
            top.join(", ")
        );
    }
    s
}

fn scaling(c: &mut Criterion) {
    let max = std::env::var("MPMSPH_BENCH_MAX").ok().and_then(|s| s.parse::<f64>().ok()).unwrap_or(1e6);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let pools: Vec<(usize, rayon::ThreadPool)> = [1, cores]
        .into_iter()
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .map(|t| (t, rayon::ThreadPoolBuilder::new().num_threads(t).build().unwrap()))
        .collect();
    let mut rows = Vec::new();
    dim::<1>(c, max, &pools, &mut rows);
    dim::<2>(c, max, &pools, &mut rows);
    dim::<3>(c, max, &pools, &mut rows);
    let table = report(&rows);
    println!("\nOne {} step of a shaken block:\n{table}", integrator().name());
    let _ = std::fs::write("target/bench-scaling.md", &table);
}

// The macro generates an undocumented public function.
#[allow(missing_docs)]
mod group {
    criterion::criterion_group!(benches, super::scaling);
}
criterion_main!(group::benches);
