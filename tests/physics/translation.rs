//! Rigid translation through both regions, D = 1, 2, 3: a block moving at a
//! constant velocity has no strain rate, so its stress must stay zero to
//! round-off and its velocity must not change. Round-off here means a stress
//! below 1e-12 of the impact stress scale ρ c |u| of that velocity.

use mpmsph::cases::bar::Method;
use mpmsph::cases::block::{self, BlockSpec};
use mpmsph::prelude::*;

/// Set every velocity to `u`, move the block one and a half cells (every
/// material point crosses a node line) and assert its stress stayed at
/// round-off and its velocity unchanged; returns the initial positions.
fn move_rigidly<const D: usize, S: ShapeFn<D>>(
    sim: &mut Simulation<D, CubicSpline, S>,
    spec: &BlockSpec,
    u: Vector<D>,
    label: &str,
) -> Vec<Vector<D>>
where
    Const<D>: Dim<D>,
{
    for v in sim.state_mut().v.iter_mut() {
        *v = u;
    }
    sim.set_courant(0.2).unwrap();
    let x0 = sim.state().x.clone();
    let steps = (1.5 * spec.cell / (u.norm() * sim.dt())).ceil() as u64;
    sim.run(steps, |_| {}).unwrap();
    let rho_c_u = 8960.0 * 3779.6 * u.norm();
    let st = sim.state();
    let smax = st.stress.iter().map(|s| s.amax()).fold(0.0, f64::max);
    let dv = st.v.iter().map(|v| (v - u).norm()).fold(0.0, f64::max);
    eprintln!(
        "D = {D}{label}: {steps} steps, max |σ| / ρc|u| = {:.3e}, max |Δv|/|u| = {:.3e}",
        smax / rho_c_u,
        dv / u.norm()
    );
    assert!(smax < 1e-12 * rho_c_u, "stress {smax:e} Pa is not round-off");
    assert!(dv < 1e-12 * u.norm(), "velocity changed by {dv:e}");
    x0
}

fn translate<const D: usize>()
where
    Const<D>: Dim<D>,
{
    let mut spec = BlockSpec::cells(6);
    spec.padding = 3.0;
    let mut sim = block::free::<D, _>(&spec, Method::Coupled, Gimp, IntegratorKind::PredictorCorrector).unwrap();
    // The paper's coupling: the core test; `consistent` has its own (tests/physics/coupling.rs).
    sim.set_coupling(Paper);
    let mut u = Vector::<D>::zeros();
    for d in 0..D {
        u[d] = 150.0 * (1.0 - 0.3 * d as f64);
    }
    move_rigidly(&mut sim, &spec, u, "");
}

/// The same block translating out of an SPH half into an MPM half with
/// re-typing under `coupling`: the particles that cross the plane become
/// material points (each keeps its state), and stress and velocity stay as
/// they were.
/// The 6-cell block, SPH for x below its middle, re-typed by that plane.
fn retyped_block<const D: usize>(
    coupling: impl Coupling<D>,
    integrator: IntegratorKind,
) -> (Simulation<D, CubicSpline, Gimp>, BlockSpec)
where
    Const<D>: Dim<D>,
{
    let mut spec = BlockSpec::cells(6);
    spec.padding = 3.0;
    let plane = spec.interface;
    let side = move |x: &Vector<D>| if x[0] < plane { Scheme::Sph } else { Scheme::Mpm };
    let sim = block::builder_with::<D, _>(&spec, Gimp, side)
        .unwrap()
        .coupling(coupling)
        .retype(Box::new(side))
        .build(integrator, 0.2)
        .unwrap();
    (sim, spec)
}

fn translate_retyped<const D: usize>(coupling: impl Coupling<D>)
where
    Const<D>: Dim<D>,
{
    let coupling_name = coupling.name();
    let (mut sim, spec) = retyped_block::<D>(coupling, IntegratorKind::PredictorCorrector);
    let plane = spec.interface;
    let mut u = Vector::<D>::zeros();
    u[0] = 150.0;
    let label = format!(", re-typed, {}", coupling_name);
    let x0 = move_rigidly(&mut sim, &spec, u, &label);
    let st = sim.state();
    let crossed = (0..st.len()).filter(|&p| x0[p][0] < plane && st.x[p][0] >= plane).count();
    let now_mpm = sim.model.particles.scheme.iter().filter(|&&s| s == Scheme::Mpm).count();
    let was_mpm = x0.iter().filter(|x| x[0] >= plane).count();
    eprintln!("D = {D}{label}: {} switches ({crossed} crossed)", sim.retyped());
    assert!(crossed > 0 && sim.retyped() == crossed as u64, "{} switches, {crossed} crossed", sim.retyped());
    assert_eq!(now_mpm, was_mpm + crossed);
}

#[test]
fn particles_crossing_into_the_grid_region_switch_scheme_without_a_jump_1d_2d_3d() {
    translate_retyped::<1>(Paper);
    translate_retyped::<2>(Paper);
    translate_retyped::<3>(Paper);
    // The consistent coupling rebuilds its shares and band correction on
    // every step that switches a particle.
    translate_retyped::<1>(Consistent);
    translate_retyped::<2>(Consistent);
}

/// A re-typed run of the consistent coupling stopped after its band was
/// rebuilt continues bit for bit from its checkpoint (which then carries the
/// state the band was rebuilt from).
#[test]
fn a_retyped_consistent_run_resumes_bit_for_bit_after_a_band_rebuild() {
    let u = Vector::<2>::new(150.0, 40.0);
    let start = |sim: &mut Simulation<2, CubicSpline, Gimp>| {
        for v in sim.state_mut().v.iter_mut() {
            *v = u;
        }
    };
    let (mut whole, _) = retyped_block::<2>(Consistent, IntegratorKind::Leapfrog);
    start(&mut whole);
    let mut checkpoint = None;
    let mut switched_before = 0;
    for _ in 0..450 {
        whole.advance().unwrap();
        if whole.step == 300 {
            switched_before = whole.retyped();
            checkpoint = Some(whole.checkpoint());
        }
    }
    let cp = checkpoint.unwrap();
    assert!(switched_before > 0 && whole.retyped() > switched_before, "{switched_before} then {}", whole.retyped());
    assert!(cp.coupling_reference.is_some(), "the checkpoint does not carry the rebuilt band's state");
    let (mut resumed, _) = retyped_block::<2>(Consistent, IntegratorKind::Leapfrog);
    resumed.restore(&cp).unwrap();
    resumed.run(150, |_| {}).unwrap();
    assert_eq!(resumed.state(), whole.state(), "the resumed run left the uninterrupted one");
}

/// A run that changes its coupling between steps (the paper's, then the
/// consistent one, whose band correction is then built from the moved
/// block) and is checkpointed after the change resumes bit for bit when the
/// resumed program builds it with the new coupling.
#[test]
fn a_run_resumes_bit_for_bit_after_a_change_of_coupling() {
    let mut spec = BlockSpec::cells(6);
    spec.padding = 3.0;
    let build = || block::free::<2, _>(&spec, Method::Coupled, Gimp, IntegratorKind::Leapfrog).unwrap();
    let u = Vector::<2>::new(150.0, 40.0);
    let mut whole = build();
    whole.set_coupling(Paper);
    for v in whole.state_mut().v.iter_mut() {
        *v = u;
    }
    whole.run(100, |_| {}).unwrap();
    whole.set_coupling(Consistent);
    whole.run(100, |_| {}).unwrap();
    let cp = whole.checkpoint();
    assert!(cp.coupling_reference.is_some(), "the checkpoint does not carry the state the band was built from");
    whole.run(100, |_| {}).unwrap();
    let mut resumed = build();
    resumed.set_coupling(Consistent);
    resumed.restore(&cp).unwrap();
    resumed.run(100, |_| {}).unwrap();
    assert_eq!(resumed.state(), whole.state(), "the resumed run left the uninterrupted one");
}

#[test]
fn rigid_translation_keeps_zero_stress_1d() {
    translate::<1>();
}

#[test]
fn rigid_translation_keeps_zero_stress_2d() {
    translate::<2>();
}

#[test]
fn rigid_translation_keeps_zero_stress_3d() {
    translate::<3>();
}

/// A free square (cube) spun rigidly, undamped: the physical stress is the
/// centripetal one, ρv² = (v/c) ρcv at the edge speed v; a dynamic start from
/// zero stress overshoots it at most twice. Mass-weighted nodal velocities
/// strain the free surfaces of a rotation (the field at the centroid of a
/// surface node's points is not the field at the node); least squares does
/// not, and keeps momentum.
fn spin_stays_centripetal<const D: usize>(steps: &[u64])
where
    Const<D>: Dim<D>,
{
    use mpmsph::cases::rotation::{centripetal_ratio, spin};
    use mpmsph::mpm::NodalRule::{LeastSquares, MassWeighted};
    let bound = 2.0 * centripetal_ratio();
    let integrators: &[IntegratorKind] =
        if D == 2 { &[IntegratorKind::Leapfrog, IntegratorKind::SymplecticEuler] } else { &[IntegratorKind::Leapfrog] };
    for &integrator in integrators {
        // Pure MPM, and the coupled body (SPH half, MPM half, consistent
        // coupling), whose grid kinematics and band correction use the fit.
        for method in [Method::Mpm, Method::Coupled] {
            let r = spin::<D, _>(Linear, 6, method, LeastSquares, integrator, steps).unwrap();
            let label = format!("{} {}", method.name(), integrator.name());
            eprintln!("spin D = {D}, {label}, linear, least squares: {r:?} (bound {bound:.2e})");
            assert!(r.stress.iter().all(|&s| s < bound), "{label}: {r:?}");
            assert!(r.momentum_rel < 1e-12, "{label}: momentum {:e}", r.momentum_rel);
            // The fit's forces are its exact adjoint: the leapfrog keeps the
            // energy of this nearly rigid motion to far below its ~1e-6 bound.
            if integrator == IntegratorKind::Leapfrog {
                assert!(r.energy_rel < 1e-8, "{label}: energy {:e}", r.energy_rel);
            }
        }
    }
    for method in [Method::Mpm, Method::Coupled] {
        let mean = spin::<D, _>(Linear, 6, method, MassWeighted, IntegratorKind::Leapfrog, &steps[..1]).unwrap();
        eprintln!("spin D = {D}, {}, linear, mass-weighted, leapfrog: {mean:?}", method.name());
        assert!(mean.stress[0] > 50.0 * bound, "{}: the mean strains nothing: {mean:?}", method.name());
    }
}

#[test]
fn rigid_rotation_keeps_the_centripetal_stress_with_least_squares_nodal_velocities_2d() {
    spin_stays_centripetal::<2>(&[2500, 5000, 10000]);
    // GIMP's support reaches past the cell: refused, with the reason.
    let e = mpmsph::cases::rotation::spin::<2, _>(
        Gimp,
        6,
        Method::Mpm,
        mpmsph::mpm::NodalRule::LeastSquares,
        IntegratorKind::Leapfrog,
        &[1],
    )
    .unwrap_err();
    assert!(e.to_string().contains("support is the cell"), "{e}");
}

/// The coupled square turning through regions fixed in space: SPH for x
/// below a plane 0.012 m right of the centre, so that points cross it within
/// the first degrees of turn (the rotation itself holds only a few degrees,
/// see the book). Under the consistent coupling every step that switches a
/// particle rebuilds the band from the rotated configuration; the stress
/// stays within the centripetal overshoot 2ρv², the leapfrog keeps the
/// energy and momentum stays at round-off. (At 6 cells the band covers
/// over 100 of the 144 points, its rebuilt constraints cannot all be met,
/// misfit 1.5e-3 to 2.2e-3, and the square strains to 13 ρv² over the
/// same turn.)
#[test]
#[ignore = "slow tier: run with `cargo test --release -- --ignored`"]
fn a_square_turning_through_fixed_regions_switches_scheme_at_the_centripetal_stress() {
    use mpmsph::cases::rotation::{Spin, spin_with};
    let mut spin = Spin::new(12, Method::Coupled, mpmsph::mpm::NodalRule::LeastSquares, IntegratorKind::Leapfrog);
    spin.retype = true;
    spin.interface = 0.52;
    let r = spin_with::<2, _>(Linear, &spin, &[2500, 5000, 7500, 10000]).unwrap();
    let bound = 2.0 * spin.centripetal_ratio();
    eprintln!("re-typed spin: {r:?} (bound {bound:.2e})");
    assert!(r.retyped >= 5 && r.retype_steps >= 5, "too few switches to test: {r:?}");
    assert!(r.stress.iter().all(|&s| s < bound), "{r:?}");
    assert!(r.momentum_rel < 1e-12, "momentum {:e}", r.momentum_rel);
    assert!(r.energy_rel < 1e-8, "energy {:e}", r.energy_rel);
}

#[test]
#[ignore = "slow tier: run with `cargo test --release -- --ignored`"]
fn rigid_rotation_keeps_the_centripetal_stress_with_least_squares_nodal_velocities_3d() {
    spin_stays_centripetal::<3>(&[2500]);
}

/// A block all of whose grid nodes are driven at v(t) = V·ramp(t) along x:
/// the ramp's rate is the nodes' acceleration, so every material point
/// accelerates with them (v_p = v(t)), moves with them (x_p − X_p = ∫v dt)
/// and stays unstressed. Returns the worst velocity and displacement errors
/// relative to V and to ∫v dt.
fn driven_by_every_node<const D: usize>() -> (f64, f64, f64)
where
    Const<D>: Dim<D>,
{
    let (dp, speed) = (0.05, 2.0);
    let grid = Grid::<D>::covering(Vector::repeat(-0.3), Vector::repeat(1.3), 2.0 * dp).unwrap();
    let mut b = SimulationBuilder::new(grid, CubicSpline, Gimp);
    let pts = lattice(Vector::repeat(0.0), Vector::repeat(1.0), dp);
    b.body(&pts, dp, 8960.0, LinearElastic::bar(1.28e11).unwrap(), |_| Scheme::Mpm).unwrap();
    let nodes = b.nodes_where(|_| true);
    let rise = 2e-4;
    let ramp = Ramp::over(rise);
    let mut sim = b
        .node_velocity(NodeVelocity { nodes, axis: 0, value: speed, ramp })
        .build(IntegratorKind::PredictorCorrector, 0.2)
        .unwrap();
    let x0 = sim.state().x.clone();
    // ∫ of the half-cosine rise: t/2 − sin(πt/T) T/(2π) during it.
    let travelled = |t: f64| {
        let w = std::f64::consts::PI / rise;
        speed * if t < rise { 0.5 * t - (w * t).sin() / (2.0 * w) } else { t - 0.5 * rise }
    };
    let (mut dv, mut dx, mut stress) = (0.0f64, 0.0f64, 0.0f64);
    while sim.time < 2.0 * rise {
        sim.advance().unwrap();
        let (st, t) = (sim.state(), sim.time);
        for p in 0..st.len() {
            dv = dv.max((st.v[p][0] - speed * ramp.value(t)).abs() / speed);
            dx = dx.max(((st.x[p][0] - x0[p][0]) - travelled(t)).abs() / travelled(2.0 * rise));
            stress = stress.max(st.stress[p].amax());
        }
    }
    (dv, dx, stress)
}

#[test]
fn particles_follow_nodes_driven_by_a_ramped_velocity_in_every_dimension() {
    for (d, (dv, dx, stress)) in
        [driven_by_every_node::<1>(), driven_by_every_node::<2>(), driven_by_every_node::<3>()].into_iter().enumerate()
    {
        eprintln!("{}-D: velocity {dv:.2e}, displacement {dx:.2e}, stress {stress:.2e} Pa", d + 1);
        // Second-order time integration of a ramp resolved by ~100 steps.
        assert!(dv < 1e-4 && dx < 1e-4, "{}-D: velocity error {dv:e}, displacement error {dx:e}", d + 1);
        // ρ c V = 6.8e7 Pa: a rigid motion strains nothing.
        assert!(stress < 1e-6, "{}-D: stress {stress:e} Pa", d + 1);
    }
}
