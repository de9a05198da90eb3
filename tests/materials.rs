//! The material harness on J2 plasticity, through the public API only (as a
//! downstream crate would run it on its own law): the closed-form uniaxial
//! bar and pure-shear curves, elastic unloading and isotropic hardening on
//! reversal, the return mapping on the yield surface, the small-strain
//! (elastic) limit, and no stress from a rigid rotation.

use mpmsph::material::{J2Plastic, LinearElastic, harness};
use mpmsph::math::Matrix;

const E: f64 = 1.28e11;
const NU: f64 = 0.3;
const SY: f64 = 2.0e8;
const H: f64 = 1.0e10;

#[test]
fn the_bar_follows_the_closed_form_elastic_plastic_curve() {
    let m = J2Plastic::new(LinearElastic::bar(E).unwrap(), SY, H).unwrap();
    let ey = SY / E;
    // Monotonic loading to 6 yield strains at a constant rate, 600 steps.
    let path = harness::drive::<1, _>(&m, |_| Matrix::<1>::repeat(1.0), 6.0 * ey, 600);
    let worst =
        path.iter().map(|p| (p.stress[(0, 0)] - m.uniaxial_stress(p.strain[(0, 0)])).abs() / SY).fold(0.0, f64::max);
    assert!(worst < 1e-12, "largest deviation from the closed form: {worst:e} σy");
    let last = path.last().unwrap();
    let et = E * H / (E + H);
    assert!((last.stress[(0, 0)] - (SY + et * 5.0 * ey)).abs() < 1e-9 * SY);
    // Unloading is elastic, and with isotropic hardening the reverse yield
    // sets in at −(σy + H ē_p).
    let (s_top, ep_top) = (last.stress[(0, 0)], last.history[0]);
    let back =
        harness::drive::<1, _>(&m, |t| Matrix::<1>::repeat(if t < 6.0 * ey { 1.0 } else { -1.0 }), 12.0 * ey, 1200);
    let first_reverse_yield = back
        .windows(2)
        .skip(600)
        .find(|w| w[1].history[0] > w[0].history[0] + 1e-15)
        .map(|w| w[0].stress[(0, 0)])
        .expect("the bar yields in reverse");
    let expected = -(SY + H * ep_top);
    assert!(
        (first_reverse_yield - expected).abs() < E * ey / 100.0 + 1e-9 * SY,
        "reverse yield at {first_reverse_yield:e}, expected {expected:e} (top {s_top:e})"
    );
}

#[test]
fn pure_shear_follows_the_closed_form_in_3d_and_plane_strain() {
    let mu = E / (2.0 * (1.0 + NU));
    // Closed form: τ = 2μ ε12 below τy = σy/√3; above,
    // ē_p = (2√3 μ ε12 − σy)/(3μ + H) and τ = (σy + H ē_p)/√3.
    let tau = |e12: f64| {
        let ep = ((2.0 * 3f64.sqrt() * mu * e12 - SY) / (3.0 * mu + H)).max(0.0);
        if ep == 0.0 { 2.0 * mu * e12 } else { (SY + H * ep) / 3f64.sqrt() }
    };
    let t_end = 4.0 * SY / (2.0 * 3f64.sqrt() * mu);
    let m3 = J2Plastic::new(LinearElastic::solid(E, NU).unwrap(), SY, H).unwrap();
    let mut l3 = Matrix::<3>::zeros();
    l3[(0, 1)] = 1.0;
    l3[(1, 0)] = 1.0;
    let m2 = J2Plastic::new(LinearElastic::plane_strain(E, NU).unwrap(), SY, H).unwrap();
    let l2 = Matrix::<2>::new(0.0, 1.0, 1.0, 0.0);
    let p3 = harness::drive::<3, _>(&m3, |_| l3, t_end, 400);
    let p2 = harness::drive::<2, _>(&m2, |_| l2, t_end, 400);
    for (a, b) in p3.iter().zip(&p2) {
        let want = tau(a.strain[(0, 1)]);
        assert!((a.stress[(0, 1)] - want).abs() < 1e-10 * SY, "3-D: {} vs {want}", a.stress[(0, 1)]);
        assert!((b.stress[(0, 1)] - want).abs() < 1e-10 * SY, "plane strain: {} vs {want}", b.stress[(0, 1)]);
    }
    assert!(p3.last().unwrap().history[0] > 1.0 * SY / E, "the path went well past yield");
}

#[test]
fn the_return_mapping_stays_on_the_yield_surface() {
    // A path that loads, turns and reverses in every component.
    let l3 = |t: f64| {
        let (a, b) = ((40.0 * t).sin(), (23.0 * t).cos());
        Matrix::<3>::new(a, 0.3 * b, -0.2, 0.3 * b, -0.5 * a + b, 0.1 * a, -0.2, 0.1 * a, 0.7 * b)
    };
    let l2 = |t: f64| {
        let (a, b) = ((40.0 * t).sin(), (23.0 * t).cos());
        Matrix::<2>::new(a, 0.4 * b, 0.4 * b, -0.3 * a + b)
    };
    let t_end = 0.01;
    let m3 = J2Plastic::new(LinearElastic::solid(E, NU).unwrap(), SY, H).unwrap();
    let m2 = J2Plastic::new(LinearElastic::plane_strain(E, NU).unwrap(), SY, H).unwrap();
    let v3 = harness::max_yield_violation::<3, _>(&m3, l3, t_end, 2000, |s, h| m3.yield_function(s, h), SY);
    let v2 = harness::max_yield_violation::<2, _>(&m2, l2, t_end, 2000, |s, h| m2.yield_function(s, h), SY);
    assert!(v3 < 1e-12 && v2 < 1e-12, "largest f/σy after the return: 3-D {v3:e}, plane strain {v2:e}");
    // And the path did reach the surface (f/σy = 0 there, not just inside).
    let p = harness::drive::<3, _>(&m3, l3, t_end, 2000);
    assert!(p.last().unwrap().history[0] > 0.0);
}

#[test]
fn below_yield_it_is_linear_elasticity_and_a_rigid_rotation_makes_no_stress() {
    let el = LinearElastic::solid(E, NU).unwrap();
    let m = J2Plastic::new(el, SY, H).unwrap();
    let l = |t: f64| Matrix::<3>::new(1.0, 0.2 * t, 0.0, 0.2 * t, -0.4, 0.1, 0.0, 0.1, 0.3);
    // 1e-4 s at these rates stays far below yield (strain ~1e-4, σ ~ 2e7).
    let d = harness::max_difference::<3, _, _>(&m, &el, l, 1e-4, 100, SY);
    assert_eq!(d, 0.0, "below yield the J2 law must be Hooke's law exactly");
    let r3 = harness::rigid_rotation_stress::<3, _>(&m, 10.0, 1.0, SY);
    let r2 = harness::rigid_rotation_stress::<2, _>(
        &J2Plastic::new(LinearElastic::plane_strain(E, NU).unwrap(), SY, H).unwrap(),
        10.0,
        1.0,
        SY,
    );
    assert!(r3 == 0.0 && r2 == 0.0, "a rigid rotation made stress: {r3:e}, {r2:e}");
}

#[test]
fn bad_plastic_constants_are_refused() {
    let el = LinearElastic::solid(E, NU).unwrap();
    assert!(J2Plastic::new(el, -1.0, H).is_err());
    assert!(J2Plastic::new(el, SY, -1.0).is_err());
    assert!(J2Plastic::new(LinearElastic::plane_stress(E, NU).unwrap(), SY, H).is_err());
}

#[test]
fn with_the_jaumann_rate_a_rigidly_spinning_pre_stress_turns_with_the_body() {
    use mpmsph::material::Jaumann;
    let el = LinearElastic::plane_strain(E, NU).unwrap();
    let (omega, angle) = (10.0, 1.0f64);
    let w = Matrix::<2>::new(0.0, omega, -omega, 0.0);
    let s0 = Matrix::<2>::new(1.0e8, 3.0e7, 3.0e7, -5.0e7);
    // σ̇ = Wσ − σW integrates to R σ₀ Rᵀ with R = exp(W t).
    let (c, s) = (angle.cos(), angle.sin());
    let r = Matrix::<2>::new(c, s, -s, c);
    let exact = r * s0 * r.transpose();
    let turned = harness::drive_from::<2, _>(&Jaumann(el), s0, |_| w, angle / omega, 2000);
    let last = turned.last().unwrap().stress;
    let err = (last - exact).amax() / s0.amax();
    assert!(err < 1e-6, "Jaumann: {err:e} from R σ₀ Rᵀ");
    // Invariants stay: trace and determinant.
    assert!((last.trace() - s0.trace()).abs() < 1e-6 * s0.amax());
    assert!((last.determinant() / s0.determinant() - 1.0).abs() < 1e-6);
    // Without it the stress does not turn (off by the rotation itself).
    let fixed = harness::drive_from::<2, _>(&el, s0, |_| w, angle / omega, 2000);
    let off = (fixed.last().unwrap().stress - exact).amax() / s0.amax();
    assert!(off > 0.1, "a non-objective rate should not follow the rotation ({off})");
    // And from zero stress a rigid rotation still makes none.
    assert_eq!(harness::rigid_rotation_stress::<2, _>(&Jaumann(el), omega, angle, SY), 0.0);
}
