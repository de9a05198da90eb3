//! A coupling written outside the crate, as a downstream crate writes one:
//! a one-way coupling is nothing but its [`ScatterRule`], so a rule with the
//! paper's answers must give the paper's bits, and any rule must leave a
//! rigidly translating body unstressed.

use mpmsph::cases::bar::Method;
use mpmsph::cases::block::{self, BlockSpec};
use mpmsph::particles::Scheme;
use mpmsph::prelude::*;

/// The paper's rule, restated here.
#[derive(Clone, Copy)]
struct MyPaper;

impl ScatterRule for MyPaper {
    fn name(&self) -> &'static str {
        "my-paper"
    }
    fn scatters(&self, scheme: Scheme, touches_active_node: bool) -> bool {
        scheme == Scheme::Mpm || touches_active_node
    }
}

// ANCHOR: blind
/// The paper's grid rule, with SPH sums blind to material points.
#[derive(Clone, Copy)]
struct Blind;

impl ScatterRule for Blind {
    fn name(&self) -> &'static str {
        "blind"
    }
    fn sph_sees_points(&self) -> bool {
        false
    }
}
// ANCHOR_END: blind

/// The coupled 2-D block under `coupling`, from a smooth velocity field, after 20 steps.
fn run(coupling: impl Coupling<2>, velocity: impl Fn(&Vector<2>) -> Vector<2>) -> State<2> {
    let spec = BlockSpec::cells(12);
    let mut sim = block::free::<2, _>(&spec, Method::Coupled, Gimp, IntegratorKind::PredictorCorrector).unwrap();
    sim.set_coupling(coupling);
    let st = sim.state_mut();
    for (v, x) in st.v.iter_mut().zip(&st.x) {
        *v = velocity(x);
    }
    sim.run(20, |_| {}).unwrap();
    sim.state().clone()
}

#[test]
fn a_rule_with_the_papers_answers_is_the_paper_coupling() {
    let field = |x: &Vector<2>| Vector::<2>::new((5.0 * x[1]).sin(), (3.0 * x[0]).cos());
    assert_eq!(run(MyPaper, field), run(Paper, field), "a one-way coupling is its rule");
}

#[test]
fn a_downstream_rule_leaves_a_translating_body_unstressed() {
    let v0 = Vector::<2>::new(1.0, -0.5);
    let st = run(Blind, |_| v0);
    let smax = st.stress.iter().map(|s| s.amax()).fold(0.0, f64::max);
    // ρ c |v| of the block's material is ~1e7 Pa per m/s: round-off only.
    assert!(smax < 1e-6, "stress {smax:e} Pa under a rigid translation");
    let vmax = st.v.iter().map(|v| (v - v0).amax()).fold(0.0, f64::max);
    assert!(vmax < 1e-12, "velocity changed by {vmax:e} m/s");
}
