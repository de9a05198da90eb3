//! The material harness on J2 and Drucker–Prager plasticity, through the
//! public API only (as a downstream crate would run it on its own law): the
//! closed-form uniaxial bar and pure-shear curves, elastic unloading and
//! isotropic hardening on reversal, the apex return, the return mapping on
//! the yield surface, plane strain against the 3-D law, the tangents against
//! finite differences, the small-strain (elastic) limit, and no stress from a
//! rigid rotation.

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

// ---- Drucker–Prager, plane strain against 3-D, and the tangents ----

use mpmsph::material::{Constitutive, DruckerPrager};

const C0: f64 = 1.0e7;

fn dp<const D: usize>(el: LinearElastic, phi: f64, psi: f64, h: f64) -> DruckerPrager {
    let _ = D;
    DruckerPrager::new(el, C0, phi, psi, h).unwrap()
}

/// A path that loads, turns and reverses every in-plane component (and
/// tension, to reach the apex), and its 3-D embedding with no zz rate.
fn wild2(t: f64) -> Matrix<2> {
    let (a, b) = ((40.0 * t).sin(), (23.0 * t).cos());
    Matrix::<2>::new(a + 0.3, 0.4 * b, 0.4 * b, -0.3 * a + b)
}
fn embed3(l: Matrix<2>) -> Matrix<3> {
    Matrix::<3>::new(l[(0, 0)], l[(0, 1)], 0.0, l[(1, 0)], l[(1, 1)], 0.0, 0.0, 0.0, 0.0)
}
fn wild3(t: f64) -> Matrix<3> {
    let (a, b) = ((40.0 * t).sin(), (23.0 * t).cos());
    Matrix::<3>::new(a + 0.2, 0.3 * b, -0.2, 0.3 * b, -0.5 * a + b, 0.1 * a, -0.2, 0.1 * a, 0.7 * b)
}

#[test]
fn the_drucker_prager_bar_yields_at_its_closed_form_stresses_and_hardens_as_predicted() {
    let hard = 2.0e9;
    let m = dp::<1>(LinearElastic::bar(E).unwrap(), 30.0, 10.0, hard);
    let (st, sc) = m.uniaxial_yield();
    // φ = 30°: compression is stronger than tension, σc/σt = (1/√3 + η/3)/(1/√3 − η/3).
    assert!(sc > 2.0 * st, "σt {st:e}, σc {sc:e}");
    for (sign, sy) in [(1.0, st), (-1.0, sc)] {
        let ey = sy / E;
        let path = harness::drive::<1, _>(&m, |_| Matrix::<1>::repeat(sign), 5.0 * ey, 500);
        // Closed form past yield: dσ/dε = E ξ²H / (E a b + ξ²H), a = ∂f/∂σ, b = ∂g/∂σ.
        let s3 = sign / 3f64.sqrt();
        let (a, b) = (s3 + m.eta / 3.0, s3 + m.eta_bar / 3.0);
        let et = E * m.xi * m.xi * hard / (E * a * b + m.xi * m.xi * hard);
        let worst = path
            .iter()
            .map(|p| {
                let e = p.strain[(0, 0)];
                let want = if e.abs() <= ey { E * e } else { sign * (sy + et * (e.abs() - ey)) };
                (p.stress[(0, 0)] - want).abs() / sy
            })
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "side {sign}: largest deviation from the closed form {worst:e} σy");
    }
}

#[test]
fn drucker_prager_pure_shear_without_dilatancy_keeps_p_zero_and_follows_the_closed_form() {
    let hard = 1.0e9;
    let mu = E / (2.0 * (1.0 + NU));
    let m3 = dp::<3>(LinearElastic::solid(E, NU).unwrap(), 25.0, 0.0, hard);
    let m2 = dp::<2>(LinearElastic::plane_strain(E, NU).unwrap(), 25.0, 0.0, hard);
    let xi = m3.xi;
    // √J₂ = τ = 2μ(ε12 − γ/2) and τ = ξ(c0 + Hξγ): γ = (2με12 − ξc0)/(μ + ξ²H).
    let tau = |e12: f64| {
        let g = ((2.0 * mu * e12 - xi * C0) / (mu + xi * xi * hard)).max(0.0);
        if g == 0.0 { 2.0 * mu * e12 } else { xi * (C0 + hard * xi * g) }
    };
    let t_end = 4.0 * xi * C0 / (2.0 * mu);
    let mut l3 = Matrix::<3>::zeros();
    l3[(0, 1)] = 1.0;
    l3[(1, 0)] = 1.0;
    let p3 = harness::drive::<3, _>(&m3, |_| l3, t_end, 400);
    let p2 = harness::drive::<2, _>(&m2, |_| Matrix::<2>::new(0.0, 1.0, 1.0, 0.0), t_end, 400);
    for (a, b) in p3.iter().zip(&p2) {
        let want = tau(a.strain[(0, 1)]);
        assert!((a.stress[(0, 1)] - want).abs() < 1e-10 * C0, "3-D: {} vs {want}", a.stress[(0, 1)]);
        assert!((b.stress[(0, 1)] - want).abs() < 1e-10 * C0, "plane strain: {} vs {want}", b.stress[(0, 1)]);
        assert!(a.stress.trace().abs() < 1e-6 && b.stress.trace().abs() < 1e-6, "p moved without dilatancy");
    }
    assert!(p3.last().unwrap().history[0] > C0 / E, "the path went well past yield");
}

#[test]
fn drucker_prager_pulled_apart_returns_to_the_apex() {
    // Isotropic extension: the stress climbs the hydrostatic axis to the apex
    // p = ξc/η and stays there (perfect plasticity), with no deviator.
    let m = dp::<3>(LinearElastic::solid(E, NU).unwrap(), 30.0, 30.0, 0.0);
    let apex = m.xi * C0 / m.eta;
    let k = E / (3.0 * (1.0 - 2.0 * NU));
    let l = Matrix::<3>::identity();
    let path = harness::drive::<3, _>(&m, |_| l, 3.0 * apex / (3.0 * k), 300);
    let last = path.last().unwrap();
    assert!(
        (last.stress.trace() / 3.0 - apex).abs() < 1e-12 * apex,
        "p = {:e}, apex {apex:e}",
        last.stress.trace() / 3.0
    );
    let dev = last.stress - Matrix::<3>::identity() * (last.stress.trace() / 3.0);
    assert!(dev.amax() < 1e-12 * apex);
    // And a deviatoric trial stress beyond the apex lands there too.
    let mut s = Matrix::<3>::identity() * (2.0 * apex);
    s[(0, 1)] = 0.1 * apex;
    s[(1, 0)] = 0.1 * apex;
    let mut h = [0.0; 2];
    <DruckerPrager as Constitutive<3>>::project(&m, &mut s, &mut h);
    assert!((s - Matrix::<3>::identity() * apex).amax() < 1e-12 * apex, "{s}");
}

#[test]
fn every_return_mapping_stays_on_its_surface_and_plane_strain_is_the_3d_law_with_no_zz_strain() {
    let j3 = J2Plastic::new(LinearElastic::solid(E, NU).unwrap(), SY, H).unwrap();
    let j2 = J2Plastic::new(LinearElastic::plane_strain(E, NU).unwrap(), SY, H).unwrap();
    for (phi, psi, hard) in [(30.0, 30.0, 0.0), (30.0, 10.0, 5.0e9), (0.0, 0.0, 1.0e9)] {
        let d3 = dp::<3>(LinearElastic::solid(E, NU).unwrap(), phi, psi, hard);
        let d2 = dp::<2>(LinearElastic::plane_strain(E, NU).unwrap(), phi, psi, hard);
        let t_end = 0.002;
        let v3 = harness::max_yield_violation::<3, _>(&d3, wild3, t_end, 2000, |s, h| d3.yield_function(s, h), C0);
        let v2 = harness::max_yield_violation::<2, _>(&d2, wild2, t_end, 2000, |s, h| d2.yield_function(s, h), C0);
        assert!(v3 < 1e-12 && v2 < 1e-12, "φ {phi} ψ {psi}: largest f/c after the return: 3-D {v3:e}, 2-D {v2:e}");
        let (a, b) = (
            harness::drive::<2, _>(&d2, wild2, t_end, 2000),
            harness::drive::<3, _>(&d3, |t| embed3(wild2(t)), t_end, 2000),
        );
        assert!(b.last().unwrap().history[0] > 0.0, "φ {phi}: the path yielded");
        let worst = a
            .iter()
            .zip(&b)
            .map(|(x, y)| {
                let zz = <DruckerPrager as Constitutive<2>>::out_of_plane_stress(&d2, &x.stress, &x.history);
                let in_plane = (0..2)
                    .flat_map(|i| (0..2).map(move |j| (i, j)))
                    .map(|(i, j)| (x.stress[(i, j)] - y.stress[(i, j)]).abs());
                in_plane.fold((zz - y.stress[(2, 2)]).abs(), f64::max)
            })
            .fold(0.0, f64::max);
        assert!(worst < 1e-6 * C0, "φ {phi}: plane strain differs from 3-D by {worst:e} Pa");
    }
    let (a, b) =
        (harness::drive::<2, _>(&j2, wild2, 0.01, 2000), harness::drive::<3, _>(&j3, |t| embed3(wild2(t)), 0.01, 2000));
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| {
            let zz = <J2Plastic as Constitutive<2>>::out_of_plane_stress(&j2, &x.stress, &x.history);
            (x.stress[(0, 0)] - y.stress[(0, 0)])
                .abs()
                .max((x.stress[(0, 1)] - y.stress[(0, 1)]).abs())
                .max((zz - y.stress[(2, 2)]).abs())
        })
        .fold(0.0, f64::max);
    assert!(b.last().unwrap().history[0] > 0.0);
    assert!(worst < 1e-6 * SY, "J2: plane strain differs from 3-D by {worst:e} Pa");
}

// ANCHOR: tangent_check
/// The tangent against finite differences at every plastic state of a path
/// and in several directions: loading ones take the plastic branch,
/// unloading ones the elastic.
fn check_tangent<const D: usize, M: Constitutive<D>>(
    m: &M,
    l: impl Fn(f64) -> Matrix<D>,
    t_end: f64,
    strain_to_yield: f64,
    plastic: impl Fn(&M::History) -> f64,
) -> (f64, usize) {
    let path = harness::drive::<D, _>(m, &l, t_end, 400);
    let mut dirs = vec![Matrix::<D>::identity()];
    for k in 0..4 {
        dirs.push(mpmsph::math::sym(&l(0.37 * k as f64 * t_end)));
        dirs.push(-mpmsph::math::sym(&l(0.21 * k as f64 * t_end + 1e-4)));
    }
    let (mut worst, mut plastic_states) = (0.0f64, 0);
    for w in path.windows(2) {
        if plastic(&w[1].history) <= plastic(&w[0].history) {
            continue;
        }
        // Near a cone's apex the normal turns within a distance |s| of it, so
        // the step must be small against |s| too, and a difference of stresses
        // ~p/|s| times larger than the step loses digits: states closer to the
        // apex than 1 % of the yield scale are skipped (the apex itself, |s| = 0,
        // where the tangent is the exact one-sided one, is kept).
        let s = &w[1].stress;
        let full = mpmsph::math::full_stress(s, m.out_of_plane_stress(s, &w[1].history));
        let dev = (full - nalgebra::Matrix3::identity() * (full.trace() / 3.0)).norm();
        let scale = E * strain_to_yield;
        if dev > 1e-9 * scale && dev < 1e-2 * scale {
            continue;
        }
        plastic_states += 1;
        let h = 1e-7 * strain_to_yield * (dev / scale).clamp(1e-2, 1.0);
        for d in &dirs {
            let d = d / d.amax();
            let err = harness::tangent_error(m, &w[1], &d, h).expect("the law gives a tangent");
            worst = worst.max(err);
        }
    }
    (worst, plastic_states)
}
// ANCHOR_END: tangent_check

#[test]
fn every_tangent_matches_finite_differences() {
    let ey = SY / E;
    let cases: Vec<(&str, f64, usize)> = vec![
        {
            let m = J2Plastic::new(LinearElastic::bar(E).unwrap(), SY, H).unwrap();
            let (w, n) = check_tangent::<1, _>(&m, |t| Matrix::<1>::repeat((300.0 * t).cos()), 0.02, ey, |h| h[0]);
            ("J2 bar", w, n)
        },
        {
            let m = J2Plastic::new(LinearElastic::plane_strain(E, NU).unwrap(), SY, H).unwrap();
            let (w, n) = check_tangent::<2, _>(&m, wild2, 0.01, ey, |h| h[0]);
            ("J2 plane strain", w, n)
        },
        {
            let m = J2Plastic::new(LinearElastic::solid(E, NU).unwrap(), SY, H).unwrap();
            let (w, n) = check_tangent::<3, _>(&m, wild3, 0.01, ey, |h| h[0]);
            ("J2 3-D", w, n)
        },
        {
            let m = dp::<1>(LinearElastic::bar(E).unwrap(), 30.0, 10.0, H);
            let (w, n) =
                check_tangent::<1, _>(&m, |t| Matrix::<1>::repeat((3000.0 * t).cos()), 0.002, C0 / E, |h| h[0]);
            ("DP bar", w, n)
        },
        {
            let m = dp::<2>(LinearElastic::plane_strain(E, NU).unwrap(), 30.0, 10.0, H);
            let (w, n) =
                check_tangent::<2, _>(&m, |t| wild2(t) - Matrix::<2>::identity() * 0.8, 0.002, C0 / E, |h| h[0]);
            ("DP plane strain, cone", w, n)
        },
        {
            let m = dp::<2>(LinearElastic::plane_strain(E, NU).unwrap(), 30.0, 10.0, H);
            let (w, n) = check_tangent::<2, _>(&m, wild2, 0.002, C0 / E, |h| h[0]);
            ("DP plane strain, apex", w, n)
        },
        {
            let m = dp::<3>(LinearElastic::solid(E, NU).unwrap(), 30.0, 10.0, H);
            let (w, n) =
                check_tangent::<3, _>(&m, |t| wild3(t) - Matrix::<3>::identity() * 0.8, 0.002, C0 / E, |h| h[0]);
            ("DP 3-D, cone", w, n)
        },
        {
            let m = dp::<3>(LinearElastic::solid(E, NU).unwrap(), 30.0, 10.0, H);
            let (w, n) = check_tangent::<3, _>(&m, wild3, 0.002, C0 / E, |h| h[0]);
            ("DP 3-D, apex", w, n)
        },
    ];
    for (name, worst, n) in cases {
        println!("{name}: tangent vs finite differences {worst:.2e} over {n} plastic states");
        assert!(n >= 20, "{name}: only {n} plastic states on the path");
        assert!(worst < 1e-5, "{name}: tangent vs finite differences {worst:e} (over {n} plastic states)");
    }
}

#[test]
fn drucker_prager_below_yield_is_hooke_makes_no_stress_from_rotation_and_refuses_bad_constants() {
    let el = LinearElastic::solid(E, NU).unwrap();
    let m = dp::<3>(el, 30.0, 10.0, H);
    let l = |t: f64| Matrix::<3>::new(-1.0, 0.2 * t, 0.0, 0.2 * t, -0.4, 0.1, 0.0, 0.1, -0.3);
    // Compressive strains of ~1e-6: far inside the cone.
    assert_eq!(harness::max_difference::<3, _, _>(&m, &el, l, 1e-6, 100, C0), 0.0);
    assert_eq!(harness::rigid_rotation_stress::<3, _>(&m, 10.0, 1.0, C0), 0.0);
    assert!(DruckerPrager::new(el, -1.0, 30.0, 0.0, 0.0).is_err());
    assert!(DruckerPrager::new(el, C0, 90.0, 0.0, 0.0).is_err());
    assert!(DruckerPrager::new(el, C0, 30.0, 40.0, 0.0).is_err());
    assert!(DruckerPrager::new(el, C0, 30.0, 0.0, f64::NAN).is_err());
    assert!(DruckerPrager::new(LinearElastic::plane_stress(E, NU).unwrap(), C0, 30.0, 0.0, 0.0).is_err());
}
