//! A time step allocates nothing: after the first steps have sized every
//! work buffer, stepping SPH, MPM and coupled blocks (both integrators, and
//! the consistent coupling's adjoint path) makes no heap allocation at all.
//! Counted by a global allocator in this test binary alone (one test, so no
//! other thread allocates while it counts).

use mpmsph::cases::bar::Method;
use mpmsph::cases::block::{self, BlockSpec};
use mpmsph::prelude::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator, only counting the calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by 20 steps of a block shaken at `speed` after 10
/// warm-up steps, and whether the neighbour search ran in them.
fn allocations_per_run<const D: usize>(
    method: Method,
    integrator: IntegratorKind,
    coupling: &str,
    speed: f64,
) -> (usize, bool)
where
    Const<D>: Dim<D>,
{
    let spec = BlockSpec::cells(6);
    let mut sim = block::free::<D, _>(&spec, method, Gimp, integrator).unwrap();
    sim.set_coupling_pass(mpmsph::coupling::by_name(coupling).unwrap());
    let st = sim.state_mut();
    for (v, x) in st.v.iter_mut().zip(&st.x) {
        for d in 0..D {
            v[d] = speed * (7.0 * x[(d + 1) % D]).sin();
        }
    }
    sim.run(10, |_| {}).unwrap();
    let searches = sim.model.neighbour_searches();
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    sim.run(20, |_| {}).unwrap();
    let n = ALLOCATIONS.load(Ordering::Relaxed) - before;
    (n, sim.model.neighbour_searches() > searches)
}

#[test]
fn stepping_allocates_nothing() {
    // A single-threaded pool: rayon's own job queue may allocate when tasks
    // are stolen, which is the scheduler's business, not a step's.
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    pool.install(|| {
        for integrator in
            [IntegratorKind::PredictorCorrector, IntegratorKind::Leapfrog, IntegratorKind::SymplecticEuler]
        {
            for (method, coupling) in [
                (Method::Sph, "paper"),
                (Method::Mpm, "paper"),
                (Method::Coupled, "paper"),
                (Method::Coupled, "consistent"),
            ] {
                for d in [1, 2] {
                    // 0.3 m/s keeps the Verlet rows; 300 m/s moves particles
                    // past the skin, so the cell search reruns inside the steps.
                    for speed in [0.3, 300.0] {
                        let (n, searched) = match d {
                            1 => allocations_per_run::<1>(method, integrator, coupling, speed),
                            _ => allocations_per_run::<2>(method, integrator, coupling, speed),
                        };
                        assert_eq!(
                            n,
                            0,
                            "{method:?} ({coupling}), {}, {d}-D at {speed} m/s: allocations in 20 steps",
                            integrator.name()
                        );
                        if method != Method::Mpm && speed > 1.0 {
                            assert!(searched, "{method:?} {d}-D at {speed} m/s: the search was meant to rerun");
                        }
                    }
                }
            }
        }
    });
}
