//! mpmsph's material harness on this crate's Maxwell solid, as any crate
//! runs it on its own law: stress relaxation and loading at a constant rate
//! against their closed forms, the elastic limit for times short against τ,
//! an elastic volume, and no stress from a rigid rotation.

use mpmsph::material::{LinearElastic, harness};
use mpmsph::math::Matrix;
use mpmsph_custom_material::Maxwell;

const E: f64 = 1.28e11;
const NU: f64 = 0.3;
const TAU: f64 = 1.0e-2;

#[test]
fn a_strained_bar_relaxes_as_the_closed_form() {
    let m = Maxwell::new(LinearElastic::bar(E).unwrap(), TAU).unwrap();
    // Strain at rate r for τ, then hold: σ = E r τ (1 − e^(−t/τ)), then
    // σ(τ) e^(−(t − τ)/τ).
    let r = 1e-3;
    let path = harness::drive::<1, _>(&m, |t| Matrix::<1>::repeat(if t < TAU { r } else { 0.0 }), 3.0 * TAU, 1500);
    let peak = E * r * TAU * (1.0 - (-1.0f64).exp());
    let worst = path
        .iter()
        .map(|p| {
            let want = if p.time <= TAU {
                E * r * TAU * (1.0 - (-p.time / TAU).exp())
            } else {
                peak * (-(p.time - TAU) / TAU).exp()
            };
            (p.stress[(0, 0)] - want).abs() / peak
        })
        .fold(0.0, f64::max);
    // The midpoint rule's error at Δt = τ/500: ~(Δt/τ)²/12 per unit time.
    assert!(worst < 1e-5, "largest deviation from the closed form: {worst:e} of the peak");
}

#[test]
fn for_times_short_against_tau_it_is_hooke_and_its_volume_stays_elastic() {
    let el = LinearElastic::solid(E, NU).unwrap();
    let m = Maxwell::new(el, TAU).unwrap();
    let l = |t: f64| Matrix::<3>::new(1.0, 0.2 * t, 0.0, 0.2 * t, -0.4, 0.1, 0.0, 0.1, 0.3);
    // Over t = τ/1000 the dashpot takes at most σ t/τ: 1e-3 of the stress.
    let t = TAU / 1000.0;
    let scale = E * t;
    let d = harness::max_difference::<3, _, _>(&m, &el, l, t, 100, scale);
    assert!(d > 0.0 && d < 1e-3, "difference from Hooke over τ/1000: {d:e} of E ε");
    // An isotropic strain makes a pressure that does not relax.
    let iso =
        harness::drive::<3, _>(&m, |s| Matrix::<3>::identity() * if s < TAU { 1e-3 } else { 0.0 }, 5.0 * TAU, 500);
    let k = E / (3.0 * (1.0 - 2.0 * NU));
    let last = iso.last().unwrap();
    assert!((last.stress[(0, 0)] / (3.0 * k * 1e-3 * TAU) - 1.0).abs() < 1e-12, "{}", last.stress);
    assert!(last.stress[(0, 1)].abs() < 1e-3);
}

#[test]
fn a_rigid_rotation_makes_no_stress_and_bad_constants_are_refused() {
    let el = LinearElastic::plane_strain(E, NU).unwrap();
    let m = Maxwell::new(el, TAU).unwrap();
    assert_eq!(harness::rigid_rotation_stress::<2, _>(&m, 10.0, 1.0, E * 1e-3), 0.0);
    let m3 = Maxwell::new(LinearElastic::solid(E, NU).unwrap(), TAU).unwrap();
    assert_eq!(harness::rigid_rotation_stress::<3, _>(&m3, 10.0, 1.0, E * 1e-3), 0.0);
    assert!(Maxwell::new(el, 0.0).is_err());
    assert!(Maxwell::new(el, f64::NAN).is_err());
    // A rate law gives no tangent of a rate-independent step; the harness says so.
    let s = harness::drive::<2, _>(&m, |_| Matrix::<2>::identity(), 1e-6, 1);
    assert!(harness::tangent_error(&m, &s[1], &Matrix::<2>::identity(), 1e-9).is_none());
}
