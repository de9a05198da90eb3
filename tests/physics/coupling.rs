//! The couplings' static consistency in D = 1, 2 and 3, for a straight band and a
//! circular one (an SPH disc inside an MPM block).
//!
//! With forces the exact adjoint of the strain rates, two facts make a
//! coupling consistent, and both are asserted at round-off for `consistent`:
//! a linear velocity field gives its uniform strain rate at every interior
//! particle, and a uniform stress gives no force on any interior particle
//! (≤ 1e-10 σ₀A, A = spacing^(D−1)). "Interior" means at least one operator
//! reach, 2(dx + l_p), from the free surface of the block, where forces are
//! legitimately the boundary traction. The other couplings' figures are
//! asserted as the known facts they are (paper: no ghost force but not
//! conservative; blended: ghost forces in the band).

use mpmsph::cases::bar::{self, Loading, Method};
use mpmsph::cases::block::{self, BlockSpec};
use mpmsph::prelude::*;

const SIGMA0: f64 = 1e6;

/// (largest interior strain-rate error / |G|, largest interior force / σ₀A).
fn consistency<const D: usize>(sim: &mut Simulation<D, CubicSpline, Gimp>, size: f64) -> (f64, f64) {
    let reach = 2.0 * (0.1 + 0.025);
    let x: Vec<Vector<D>> = sim.state().x.clone();
    let interior: Vec<bool> = x.iter().map(|x| (0..D).all(|d| x[d] > reach && x[d] < size - reach)).collect();
    let mut g = Matrix::<D>::zeros();
    for i in 0..D {
        for j in 0..D {
            g[(i, j)] = 1.0 + 0.5 * i as f64 - 0.7 * j as f64;
        }
    }
    for (v, x) in sim.state_mut().v.iter_mut().zip(&x) {
        *v = g * x;
    }
    let r = sim.rates().unwrap();
    let target = mpmsph::math::sym(&g);
    let patch =
        (0..x.len()).filter(|&p| interior[p]).map(|p| (r.strain[p] - target).norm() / g.norm()).fold(0.0, f64::max);
    let st = sim.state_mut();
    for p in 0..x.len() {
        st.v[p] = Vector::zeros();
        st.stress[p] = Matrix::identity() * (-SIGMA0);
    }
    let r = sim.rates().unwrap();
    let area = 0.05f64.powi(D as i32 - 1);
    let ghost = (0..x.len())
        .filter(|&p| interior[p])
        .map(|p| (r.v[p] * sim.model.particles.mass[p]).norm() / (SIGMA0 * area))
        .fold(0.0, f64::max);
    (patch, ghost)
}

fn bar_1d(coupling: impl Coupling<1>) -> (f64, f64) {
    let mut sim = bar::free_vibration(Method::Coupled, Gimp, IntegratorKind::Leapfrog, 0.1, |_| 0.0).unwrap();
    sim.set_coupling(coupling);
    consistency(&mut sim, bar::LENGTH)
}

fn straight_2d(coupling: impl Coupling<2>) -> (f64, f64) {
    let spec = BlockSpec::cells(10);
    let mut sim = block::free::<2, _>(&spec, Method::Coupled, Gimp, IntegratorKind::Leapfrog).unwrap();
    sim.set_coupling(coupling);
    consistency(&mut sim, spec.size)
}

fn circular_2d(coupling: impl Coupling<2>) -> (f64, f64) {
    let spec = BlockSpec::cells(12);
    let c = Vector::<2>::repeat(0.5 * spec.size);
    let b = block::builder_with(&spec, Gimp, |x| if (x - c).norm() < 0.3 { Scheme::Sph } else { Scheme::Mpm }).unwrap();
    let mut sim = b.coupling(Consistent).build(IntegratorKind::Leapfrog, 0.1).unwrap();
    sim.set_coupling(coupling);
    consistency(&mut sim, spec.size)
}

#[test]
fn consistent_coupling_passes_the_patch_test_1d() {
    let (patch, ghost) = bar_1d(Consistent);
    eprintln!("1-D consistent: patch {patch:.2e}, ghost {ghost:.2e}");
    assert!(patch < 1e-12, "strain-rate error {patch:e}");
    assert!(ghost < 1e-10, "ghost force {ghost:e} σ₀A");
}

#[test]
fn consistent_coupling_passes_the_patch_test_2d_straight_band() {
    let (patch, ghost) = straight_2d(Consistent);
    eprintln!("2-D straight consistent: patch {patch:.2e}, ghost {ghost:.2e}");
    assert!(patch < 1e-12, "strain-rate error {patch:e}");
    assert!(ghost < 1e-10, "ghost force {ghost:e} σ₀A");
}

#[test]
fn consistent_coupling_passes_the_patch_test_2d_circular_band() {
    let (patch, ghost) = circular_2d(Consistent);
    eprintln!("2-D circular consistent: patch {patch:.2e}, ghost {ghost:.2e}");
    assert!(patch < 1e-12, "strain-rate error {patch:e}");
    assert!(ghost < 1e-10, "ghost force {ghost:e} σ₀A");
}

/// The blended coupling is conservative but not consistent: the prototype's
/// 7.8 % ghost force in the 1-D band is reproduced, so this is a fact about it,
/// not a tolerance.
#[test]
fn blended_coupling_has_ghost_forces_paper_coupling_has_none() {
    let (_, ghost) = bar_1d(Blended);
    eprintln!("1-D blended ghost {ghost:.3e}");
    assert!((ghost - 0.078125).abs() < 1e-6, "blended ghost force {ghost}");
    let (patch, ghost) = bar_1d(Paper);
    assert!(patch < 1e-12 && ghost < 1e-10, "paper: patch {patch:e}, ghost {ghost:e}");
}

#[test]
fn consistent_compression_is_exact_at_every_interior_particle() {
    let mut sim =
        bar::compression(Method::Coupled, Gimp, IntegratorKind::PredictorCorrector, Loading::Traction, 5.0, 0.1)
            .unwrap();
    sim.set_coupling(Consistent);
    let r = bar::run_compression(&mut sim, 40.0).unwrap();
    eprintln!("consistent compression: worst {:.3e}", r.rel_error_worst);
    assert!(r.rel_error_worst < 1e-3, "worst interior particle {:.3e}", r.rel_error_worst);
}

#[test]
fn consistent_coupling_passes_the_patch_test_3d_straight_band() {
    let spec = BlockSpec::cells(8);
    let mut sim = block::free::<3, _>(&spec, Method::Coupled, Gimp, IntegratorKind::Leapfrog).unwrap();
    sim.set_coupling(Consistent);
    let (patch, ghost) = consistency(&mut sim, spec.size);
    eprintln!("3-D straight consistent: patch {patch:.2e}, ghost {ghost:.2e}");
    assert!(patch < 1e-12, "strain-rate error {patch:e}");
    assert!(ghost < 1e-10, "ghost force {ghost:e} σ₀A");
}

/// The band correction's rows (linear exactness) and columns (the discrete
/// divergence theorem against each scheme's own boundary term) are met to
/// round-off after the solve, where the nominal operator misses them, in
/// D = 1, 2, 3.
fn band_residuals<const D: usize>() -> (f64, f64)
where
    Const<D>: Dim<D>,
{
    let spec = BlockSpec::cells(6);
    let mut sim = block::free::<D, _>(&spec, Method::Coupled, Gimp, IntegratorKind::Leapfrog).unwrap();
    sim.set_coupling(Consistent);
    sim.rates().unwrap();
    let r = sim.model.band_report().expect("a consistent coupled block has a band");
    assert!(r.band > 0 && r.constraints > 0, "{r:?}");
    (r.residual_before, r.residual_after)
}

#[test]
fn the_band_correction_meets_its_row_and_column_conditions() {
    for (d, (before, after)) in [(1, band_residuals::<1>()), (2, band_residuals::<2>()), (3, band_residuals::<3>())] {
        eprintln!("D = {d}: scaled constraint violation {before:.2e} before, {after:.2e} after");
        assert!(before > 1e-6, "D = {d}: the nominal operator already met the conditions ({before:e})");
        assert!(after < 1e-10, "D = {d}: {after:e} after the solve");
    }
}
