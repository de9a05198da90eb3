//! Patch test across the coupling band, D = 1, 2, 3.
//!
//! A linear velocity field v = G x must give the uniform velocity gradient G:
//! - material points: exactly (to round-off), because interior nodal
//!   velocities are exact weighted averages of a linear field on a symmetric
//!   lattice and Σᵢ xᵢ ⊗ ∇Sᵢₚ = I;
//! - SPH particles: to the lattice accuracy of the kernel's first moment
//!   Σ_b V_b (x_b − xₐ) ⊗ ∇ₐWₐb = I, exact in 1-D for the support-h cubic at
//!   h = 2·spacing and off by a fixed lattice error in 2-D and 3-D, measured here;
//! - the band (particles within one cell of the interface): no worse than either side.

use mpmsph::cases::bar::Method;
use mpmsph::cases::block::{self, BlockSpec};
use mpmsph::prelude::*;

/// Relative lattice error of the support-h cubic spline's first moment at
/// h = 2 spacings: exact in 1-D (round-off, 7e-16 measured); measured 1.222 %
/// in 2-D and 1.676 % in 3-D, where only the 8 (2-D) or 18 (3-D) nearest
/// lattice neighbours fall inside the support. The bounds are the measured
/// figures rounded up by under 3 %, so a regression in the SPH gradient fails.
const SPH_LATTICE_ERROR: [f64; 3] = [1e-12, 0.01255, 0.0172];

fn velocity_gradient<const D: usize>() -> Matrix<D> {
    let mut g = Matrix::<D>::zeros();
    for i in 0..D {
        for j in 0..D {
            g[(i, j)] = 0.3 + 0.7 * i as f64 - 0.45 * j as f64 + if i == j { 1.0 } else { 0.0 };
        }
    }
    g
}

fn patch<const D: usize, S: ShapeFn<D>>(shape: S, cells: usize) -> (f64, f64, f64)
where
    Const<D>: Dim<D>,
{
    let spec = BlockSpec::cells(cells);
    let mut sim = block::free::<D, S>(&spec, Method::Coupled, shape, IntegratorKind::Leapfrog).unwrap();
    // The paper's coupling: the core test; `consistent` has its own (tests/physics/coupling.rs).
    sim.set_coupling(Paper);
    let g = velocity_gradient::<D>();
    let st = sim.state_mut();
    for p in 0..st.len() {
        st.v[p] = g * st.x[p];
    }
    let r = sim.rates().unwrap();
    let gn = g.norm();
    let margin = 2.0 * spec.cell;
    let (mut sph, mut mpm, mut band) = (0.0f64, 0.0f64, 0.0f64);
    let st = sim.state();
    for p in 0..st.len() {
        let x = st.x[p];
        if (0..D).any(|d| x[d] < margin || x[d] > spec.size - margin) {
            continue;
        }
        let err = (r.strain[p] - mpmsph::math::sym(&g)).norm() / gn;
        if (x[0] - spec.interface).abs() < spec.cell {
            band = band.max(err);
        } else if sim.model.particles.scheme[p] == Scheme::Sph {
            sph = sph.max(err);
        } else {
            mpm = mpm.max(err);
        }
    }
    (sph, mpm, band)
}

fn check<const D: usize>(cells: usize)
where
    Const<D>: Dim<D>,
{
    for (name, (sph, mpm, band)) in [("linear", patch::<D, _>(Linear, cells)), ("gimp", patch::<D, _>(Gimp, cells))] {
        eprintln!("D = {D}, {name}: SPH {sph:.3e}, MPM {mpm:.3e}, band {band:.3e}");
        assert!(mpm < 1e-12, "D = {D} {name}: MPM strain-rate error {mpm:e} is not round-off");
        assert!(sph < SPH_LATTICE_ERROR[D - 1], "D = {D} {name}: SPH error {sph:e}");
        assert!(band <= sph.max(mpm) * (1.0 + 1e-9) + 1e-12, "D = {D} {name}: band {band:e} worse than both sides");
    }
}

#[test]
fn linear_velocity_gives_uniform_strain_rate_1d() {
    check::<1>(12);
}

#[test]
fn linear_velocity_gives_uniform_strain_rate_2d() {
    check::<2>(10);
}

#[test]
fn linear_velocity_gives_uniform_strain_rate_3d() {
    check::<3>(8);
}
