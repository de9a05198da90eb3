//! What the benches share: timing `iters` steps of a simulation that is put
//! back to its initial state every `restart` steps, so the timed steps never
//! depend on how long criterion decides to run.

use mpmsph::prelude::*;
use std::hint::black_box;
use std::time::{Duration, Instant};

/// Wall time of `iters` steps, restarting from `initial` every `restart` steps
/// (the restarts are not timed).
pub fn timed_steps<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    sim: &mut Simulation<D, K, S>,
    initial: &State<D>,
    iters: u64,
    restart: u64,
) -> Duration {
    let mut total = Duration::ZERO;
    for k in 0..iters {
        if k % restart == 0 {
            sim.state_mut().clone_from(initial);
        }
        let t0 = Instant::now();
        sim.advance().unwrap();
        total += t0.elapsed();
        black_box(sim.state().x[0]);
    }
    total
}
