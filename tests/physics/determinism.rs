//! The same simulation gives bit-identical numbers on 1 thread and on 4:
//! every parallel loop is a gather into its own output, neighbour lists come
//! from a stable sort, and particle-to-grid sums run in particle order.

use mpmsph::cases::bar::Method;
use mpmsph::cases::block::{self, BlockSpec};
use mpmsph::prelude::*;

fn run(threads: usize, coupling: &'static str, integrator: IntegratorKind) -> State<2> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let spec = BlockSpec::cells(20);
        let mut sim = block::free::<2, _>(&spec, Method::Coupled, Gimp, integrator).unwrap();
        sim.set_coupling_pass(mpmsph::coupling::by_name(coupling).unwrap());
        let st = sim.state_mut();
        for (v, x) in st.v.iter_mut().zip(&st.x) {
            *v = Vector::<2>::new((5.0 * x[1]).sin(), (3.0 * x[0]).cos());
        }
        sim.run(20, |_| {}).unwrap();
        sim.state().clone()
    })
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    for integrator in [IntegratorKind::PredictorCorrector, IntegratorKind::SymplecticEuler] {
        for coupling in ["paper", "consistent"] {
            let (a, b) = (run(1, coupling, integrator), run(4, coupling, integrator));
            assert_eq!(a, b, "{coupling}, {}: 1 and 4 threads differ", integrator.name());
        }
    }
}
