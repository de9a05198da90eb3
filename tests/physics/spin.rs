//! A free disc (a ball in 3-D) spinning about its centre for a full turn
//! (`mpmsph::cases::spin`): angular momentum is kept, and the stress stays at
//! the centripetal scale ρv², by MPM with the affine transfer and by SPH.

use super::assert_case;
use mpmsph::cases::spin::{STRESS_BOUND, Sph, Turn, scene, spin};
use mpmsph::math::Vector;
use mpmsph::prelude::*;
use mpmsph::scene::Scene;

fn assert_turn(label: &str, t: &Turn) {
    eprintln!(
        "{label}: |ΔJ|/J {:.2e}, stress {:.3} ρv², kinetic energy {:.4} of the start",
        t.angular, t.stress, t.kinetic
    );
    assert!(t.angular < 1e-6, "{label}: angular momentum changed by {:.2e} of itself", t.angular);
    assert!(t.stress < STRESS_BOUND, "{label}: stress {:.3} ρv² above the centripetal bound", t.stress);
    assert!((t.kinetic - 1.0).abs() < 1e-2, "{label}: kinetic energy {:.4} of the start", t.kinetic);
}

/// The validation case (quadratic and cubic B-splines, 2-D and 3-D, and
/// SPH), and the quadratic B-spline at half the cell.
#[test]
fn a_spinning_disc_keeps_its_angular_momentum_for_a_turn() {
    assert_case("spin-disc");
    let t = spin::<2>(&scene(2, 0.05, "quadratic_bspline", Sph::Nowhere, "apic").unwrap(), 1.0).unwrap();
    assert_turn("2-D MPM, quadratic_bspline, cell 0.05", &t);
}

/// A disc half SPH and half MPM under the consistent coupling and the
/// affine transfer (the validation case has it over a full turn with the
/// default hourglass control): its band reads a rigid spin exactly at every
/// angle, so the coupling itself exerts no torque. With hourglass control
/// off, whose viscous force is not central, angular momentum is kept to
/// round-off over half a turn, for both B-splines.
#[test]
fn a_coupled_band_exerts_no_torque_on_a_spinning_disc() {
    for shape in ["quadratic_bspline", "cubic_bspline"] {
        let mut s = scene(2, 0.1, shape, Sph::LeftHalf("consistent"), "apic").unwrap();
        s.effects.hourglass = Some(mpmsph::scene::HourglassSpec::Default(false));
        let t = spin::<2>(&s, 0.5).unwrap();
        eprintln!("2-D coupled, {shape}, no hourglass control: |ΔJ|/J {:.2e}, stress {:.3} ρv²", t.angular, t.stress);
        assert!(t.angular < 1e-9, "{shape}: the band exerts a torque: |ΔJ|/J {:.2e}", t.angular);
    }
}

/// The affine transfer's conditions are named by their scene path, and a
/// run under it continues bit for bit from a checkpoint.
#[test]
fn apic_is_refused_where_it_cannot_run_and_resumes_from_a_checkpoint_exactly() {
    let err = |s: Scene| s.build().err().map(|e| e.to_string()).unwrap_or_default();
    let e = err(scene(2, 0.1, "gimp", Sph::Nowhere, "apic").unwrap());
    assert!(e.contains("numerics.transfer") && e.contains("gimp"), "{e}");
    let mut s = scene(2, 0.1, "quadratic_bspline", Sph::Nowhere, "apic").unwrap();
    s.numerics.integrator = IntegratorKind::Leapfrog;
    let e = err(s);
    assert!(e.contains("numerics.transfer") && e.contains("symplectic-euler"), "{e}");
    let e = err(scene(2, 0.1, "quadratic_bspline", Sph::LeftHalf("blended"), "apic").unwrap());
    assert!(e.contains("numerics.transfer") && e.contains("SPH share"), "{e}");

    let s = scene(2, 0.1, "cubic_bspline", Sph::Nowhere, "apic").unwrap();
    let build = || {
        let mut sim = mpmsph::scene::simulation::<2, _, _>(&s, CubicSpline, s.numerics.shape_function).unwrap();
        sim.set_velocity_field(|x| Vector::<2>::new(-2.0 * x[1], 2.0 * x[0] + 0.3));
        sim
    };
    let mut a = build();
    a.run(30, |_| {}).unwrap();
    let cp = a.checkpoint();
    let mut b = build();
    b.restore(&cp).unwrap();
    a.run(30, |_| {}).unwrap();
    b.run(30, |_| {}).unwrap();
    assert!(a.state().affine.iter().any(|m| m.amax() > 0.0), "the moments are carried");
    assert_eq!(a.state(), b.state(), "the resumed run differs");
}

/// Where a free surface crosses the band (the half-SPH disc) the band
/// solve cannot meet every column condition, but it still meets every row
/// condition: under the affine transfer, whose nominal rows read linear
/// fields exactly, a linear velocity field gives its uniform strain rate at
/// every particle, rim and band included.
#[test]
fn a_band_crossing_a_free_surface_still_reads_linear_fields_exactly() {
    let s = scene(2, 0.1, "cubic_bspline", Sph::LeftHalf("consistent"), "apic").unwrap();
    let mut sim = mpmsph::scene::simulation::<2, _, _>(&s, CubicSpline, s.numerics.shape_function).unwrap();
    let grad = mpmsph::math::Matrix::<2>::new(0.3, -1.1, 0.7, -0.2);
    sim.set_velocity_field(|x| grad * x + Vector::<2>::new(0.4, -0.9));
    let r = sim.rates().unwrap();
    let band = sim.model.band_report().expect("a band");
    let rate = (grad + grad.transpose()) * 0.5;
    let error = r.strain.iter().map(|e| (e - rate).amax()).fold(0.0, f64::max) / rate.amax();
    eprintln!("band residual after the solve {:.2e}; strain-rate error {error:.2e}", band.residual_after);
    assert!(
        band.residual_after > 1e-6,
        "the columns could all be met ({:e}): not the case under test",
        band.residual_after
    );
    assert!(error < 1e-10, "a linear field's strain rate is off by {error:.2e} of itself");
}
