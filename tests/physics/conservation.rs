//! Energy and momentum ledgers of the couplings on the 1-D bar
//! (conservative-coupling issue), and the hourglass control of the odd–even
//! SPH mode.
//!
//! - Energy: leapfrog, 10⁻⁴ c sin(πx). A conservative coupling keeps the
//!   excursion bounded (the maximum over 10⁵ steps within 1 % of the maximum
//!   over 10⁴, and over 3·10⁵ within 1 % of 10⁵: a maximum over a longer
//!   window can never be smaller, and the paper coupling's grows eightfold
//!   from 10⁴ to 10⁵) and O(Δt²) (≥ 3.5× smaller at half the Courant number
//!   over the same physical time).
//! - Momentum: zero-mean asymmetric velocity, free bar: drift ≤ 1e-10 of Σm|v|.

use mpmsph::cases::bar::{self, Method};
use mpmsph::cases::coupling as cc;
use mpmsph::coupling::adjoint::Hourglass;
use mpmsph::prelude::*;

#[test]
fn conservative_couplings_keep_energy_bounded_and_second_order() {
    for name in ["consistent", "blended"] {
        let exc = cc::energy_excursion(name, 0.1, &[10_000, 100_000, 300_000]).unwrap();
        let half = cc::energy_excursion(name, 0.05, &[20_000]).unwrap()[0];
        eprintln!(
            "{name}: 1e4 {:.4e}, 1e5 {:.4e}, 3e5 {:.4e}, Courant ratio {:.2}",
            exc[0],
            exc[1],
            exc[2],
            exc[0] / half
        );
        assert!(exc[1] <= 1.01 * exc[0], "{name}: excursion grew from {:e} to {:e}", exc[0], exc[1]);
        assert!(exc[2] <= 1.01 * exc[1], "{name}: excursion grew from {:e} to {:e}", exc[1], exc[2]);
        assert!(exc[0] / half >= 3.5, "{name}: ratio {:.2}", exc[0] / half);
    }
}

#[test]
fn paper_coupling_energy_grows_independently_of_the_step() {
    let exc = cc::energy_excursion("paper", 0.1, &[10_000, 100_000]).unwrap();
    let half = cc::energy_excursion("paper", 0.05, &[20_000]).unwrap()[0];
    eprintln!("paper: 1e4 {:.3e}, 1e5 {:.3e}, ratio {:.3}", exc[0], exc[1], exc[0] / half);
    assert!(exc[1] > 2.0 * exc[0], "the paper coupling is expected not to conserve energy");
    assert!((exc[0] / half - 1.0).abs() < 0.1, "its drift is a property of the coupling, not of Δt");
}

#[test]
fn conservative_couplings_conserve_momentum() {
    for name in ["consistent", "blended"] {
        let d = cc::momentum_drift(name, 5000).unwrap();
        eprintln!("{name}: momentum drift {d:.3e}");
        assert!(d <= 1e-10, "{name}: drift {d:e}");
    }
}

#[test]
fn every_coupling_reverses() {
    for name in cc::COUPLINGS {
        let e = cc::reversal_error(name).unwrap();
        eprintln!("{name}: reversal {e:.2e}");
        assert!(e < 1e-8, "{name}: {e:e}");
    }
}

/// The odd–even mode vₚ = (−1)ᵖ has no SPH strain rate at h = 2·spacing. In a
/// held-end SPH bar with adjoint forces its energy is conserved (nothing
/// resists or damps it: a mechanism); hourglass control removes it, while a
/// linear velocity field still feels no hourglass force at all.
#[test]
fn hourglass_control_removes_the_odd_even_mode_and_keeps_the_patch_test() {
    let mut energies = Vec::new();
    for hg in [None, Some(Hourglass { coefficient: 0.1, stiffness: 0.0 })] {
        let mut sim = bar::reversibility(Method::Sph, Gimp, IntegratorKind::Leapfrog, 1, 0.0, 0.1).unwrap();
        sim.set_coupling(Consistent);
        sim.model.hourglass = hg;
        let n = sim.state().len();
        for (p, v) in sim.state_mut().v.iter_mut().enumerate() {
            v[0] = if p == 0 || p == n - 1 {
                0.0
            } else if p % 2 == 0 {
                1.0
            } else {
                -1.0
            };
        }
        let e0 = sim.diagnostics().energy();
        sim.run(400, |_| {}).unwrap();
        energies.push(sim.diagnostics().energy() / e0);
    }
    eprintln!("odd-even mode energy after 400 steps: without {:.4}, with {:.2e}", energies[0], energies[1]);
    assert!((energies[0] - 1.0).abs() < 1e-3, "without control the mode must keep its energy");
    assert!(energies[1] < 0.02, "hourglass control must remove the mode");

    // Patch test with the control on: linear velocity, zero stress → no force.
    let mut sim = bar::free_vibration(Method::Coupled, Gimp, IntegratorKind::Leapfrog, 0.1, |x| 2.0 * x - 0.3).unwrap();
    sim.model.hourglass = Some(Hourglass { coefficient: 0.1, stiffness: 0.0 });
    let r = sim.rates().unwrap();
    let worst = r.v.iter().map(|a| a.norm()).fold(0.0, f64::max);
    assert!(worst < 1e-9, "hourglass force {worst:e} m/s² on a linear field");
    let (patch, ghost) = cc::statics("consistent").unwrap();
    assert!(patch < 1e-12 && ghost < 1e-10);
}

/// The one-way pass of a free body of one scheme (pure SPH or pure MPM) is
/// a sum of equal and opposite pair or node forces, so its total force is
/// zero for any velocities and stresses: Σ m a = 0 to round-off, in D = 2, 3.
fn one_way_total_force<const D: usize>(method: Method) -> f64
where
    Const<D>: Dim<D>,
{
    let spec = mpmsph::cases::block::BlockSpec::cells(6);
    let mut sim = mpmsph::cases::block::free::<D, _>(&spec, method, Gimp, IntegratorKind::PredictorCorrector).unwrap();
    sim.set_coupling(Paper);
    let st = sim.state_mut();
    for (p, (v, s)) in st.v.iter_mut().zip(st.stress.iter_mut()).enumerate() {
        let f = |k: usize| ((p * 7 + k * 13) as f64 * 0.37).sin();
        *v = Vector::from_fn(|d, _| f(d));
        let a = Matrix::<D>::from_fn(|r, c| f(10 + r * D + c));
        *s = (a + a.transpose()) * 1e6;
    }
    let r = sim.rates().unwrap();
    let mass = &sim.model.particles.mass;
    let total: Vector<D> = r.v.iter().zip(mass).map(|(a, m)| a * *m).sum();
    let scale: f64 = r.v.iter().zip(mass).map(|(a, m)| a.norm() * m).sum();
    total.norm() / scale
}

#[test]
fn the_one_way_pass_of_a_free_body_exerts_no_net_force() {
    for method in [Method::Sph, Method::Mpm] {
        let (r2, r3) = (one_way_total_force::<2>(method), one_way_total_force::<3>(method));
        eprintln!("{}: |Σ m a| / Σ m |a| = {r2:.2e} (2-D), {r3:.2e} (3-D)", method.name());
        assert!(r2 < 1e-13 && r3 < 1e-13, "{}: {r2:e} (2-D), {r3:e} (3-D)", method.name());
    }
}
