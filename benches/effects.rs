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
        "damping" => m.effects.push(Box::new(mpmsph::effect::Damping(1.0))),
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

/// The same shaken SPH block as a scene file: built through the scene
/// path, stepped through the `Runner` trait object.
const BLOCK_SCENE: &str = r#"
name = "sph-block"
dimension = 2
default_scheme = "sph"
[grid]
cell = 0.1
pad_cells = 1.0
[materials.copper]
model = "linear_elastic"
young = 1.28e11
poisson = 0.3
density = 8960.0
[[bodies]]
material = "copper"
spacing = 0.05
shape = { box = { lo = [0.0, 0.0], hi = [3.2, 3.2] } }
[[initial_velocity]]
velocity = [1.0, 0.0]
sine = { axis = 1, wavenumber = 7.0 }
[[initial_velocity]]
velocity = [0.0, 1.0]
sine = { axis = 0, wavenumber = 7.0 }
[numerics]
coupling = "paper"
integrator = "predictor-corrector"
courant = 0.1
[run]
steps = 1000000
"#;

/// A scene costs what the code it describes costs: the block above, built
/// from the file, against the same block built in code (no effects in
/// either).
fn scene_vs_builder(c: &mut Criterion) {
    let scene = mpmsph::scene::Scene::from_toml(BLOCK_SCENE, "sph-block.toml").unwrap();
    let mut group = c.benchmark_group("scene_vs_builder_sph_2d");
    group.sample_size(20);
    let mut sim = block("none");
    let n = sim.state().len();
    let initial = sim.state().clone();
    group.bench_function("builder", |b| b.iter_custom(|iters| common::timed_steps(&mut sim, &initial, iters, 50)));
    let mut runner = scene.build().unwrap();
    assert_eq!(runner.particle_count(), n);
    // Rebuilt every 50 steps (untimed), as the builder's block is restarted.
    group.bench_function("scene", |b| {
        b.iter_custom(|iters| {
            let mut total = std::time::Duration::ZERO;
            for k in 0..iters {
                if k % 50 == 0 {
                    runner = scene.build().unwrap();
                }
                let t0 = Instant::now();
                runner.advance(1).unwrap();
                total += t0.elapsed();
            }
            total
        })
    });
    group.finish();
    let steps = 200;
    let mut sim = block("none");
    let t0 = Instant::now();
    sim.run(steps, |_| {}).unwrap();
    let builder = t0.elapsed().as_secs_f64() * 1e9 / (n as f64 * steps as f64);
    let mut runner = scene.build().unwrap();
    let t0 = Instant::now();
    runner.advance(steps).unwrap();
    let from_scene = t0.elapsed().as_secs_f64() * 1e9 / (n as f64 * steps as f64);
    println!(
        "\nSPH block ({n} particles, no effects), {} threads: builder {builder:.0} ns/particle-step, scene {from_scene:.0} ({:+.1} %)",
        rayon::current_num_threads(),
        100.0 * (from_scene / builder - 1.0)
    );
}

// The macro generates an undocumented public function.
#[allow(missing_docs)]
mod group {
    criterion::criterion_group!(benches, super::effects, super::scene_vs_builder);
}
criterion_main!(group::benches);
