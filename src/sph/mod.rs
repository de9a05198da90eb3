//! SPH rates for elastic solids (Gray, Monaghan & Swift 2001; paper eqs 2.5–2.9).
//!
//! For every particle `a` advanced by SPH, summing over all neighbours `b`
//! (SPH particles and material points alike, which is half of the coupling):
//! - continuity (2.5): dρₐ/dt = Σ m_b (vₐ − v_b)·∇ₐWₐb;
//! - momentum (2.6): dvₐ/dt = Σ m_b (σₐ/ρₐ² + σ_b/ρ_b² − Πₐb I)·∇ₐWₐb;
//! - velocity gradient (2.9, difference form): Lₐ = Σ (m_b/ρ_b)(v_b − vₐ) ⊗ ∇ₐWₐb,
//!   whose symmetric part is the strain rate.
//!
//! Extra pair terms (artificial viscosity, artificial stress: [`pair_terms`]) are a type
//! parameter: a scene that does not name one runs a loop with no trace of it.

pub mod neighbors;
pub mod pair_terms;

pub use pair_terms::{
    ArtificialStress, ArtificialStressTerm, ArtificialViscosity, NoPairTerm, Pair, PairTerm, TensionTensors,
};

use crate::kernel::Kernel;
use crate::math::{Matrix, Vector};
use neighbors::NeighborList;
use rayon::prelude::*;

/// Read-only inputs of the SPH pass.
///
/// The per-particle quotients (σ/ρ², m/ρ) come in ready-made: a pair loop
/// would otherwise divide by ρ_b twice per pair, once per listed neighbour.
pub struct SphInput<'a, const D: usize> {
    /// Positions.
    pub x: &'a [Vector<D>],
    /// Velocities.
    pub v: &'a [Vector<D>],
    /// Densities.
    pub density: &'a [f64],
    /// σ/ρ² of every particle (read by the force sums only; the velocity
    /// sums alone may pass an empty slice).
    pub stress_over_rho2: &'a [Matrix<D>],
    /// Masses.
    pub mass: &'a [f64],
    /// Volumes m/ρ.
    pub volume: &'a [f64],
    /// Wave speeds (used by pair terms).
    pub wave_speed: &'a [f64],
    /// Which particles take SPH rates.
    pub active: &'a [bool],
    /// Neighbour candidates of the active particles (Verlet rows; the pass
    /// keeps the pairs closer than `h` itself, see
    /// [`NeighborList::build_candidates`]).
    pub neighbors: &'a NeighborList,
    /// Support radius.
    pub h: f64,
}

/// σ/ρ² of every particle, for [`SphInput::stress_over_rho2`].
pub fn stress_over_rho2<const D: usize>(stress: &[Matrix<D>], density: &[f64], out: &mut [Matrix<D>]) {
    out.par_iter_mut().enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(|(p, s)| {
        *s = stress[p] / (density[p] * density[p]);
    });
}

/// Outputs of the SPH pass (written only for active particles).
pub struct SphOutput<'a, const D: usize> {
    /// dv/dt.
    pub accel: &'a mut [Vector<D>],
    /// dρ/dt.
    pub drho: &'a mut [f64],
    /// Velocity gradient L.
    pub vel_grad: &'a mut [Matrix<D>],
}

/// Evaluate the SPH rates of every active particle (gather: each particle sums
/// over its own ordered neighbour list, so results do not depend on threads).
pub fn rates<const D: usize, K: Kernel<D>, P: PairTerm<D>>(
    kernel: &K,
    pair_term: &P,
    inp: &SphInput<'_, D>,
    out: SphOutput<'_, D>,
) {
    pass::<D, K, P, true>(kernel, pair_term, inp, out);
}

/// The velocity-dependent rates alone (dρ/dt and the velocity gradient, from
/// `inp.v`), leaving `out.accel` untouched: the second half of a kick-first
/// step, after the accelerations have kicked the velocities.
pub fn kinematics<const D: usize, K: Kernel<D>>(kernel: &K, inp: &SphInput<'_, D>, out: SphOutput<'_, D>) {
    pass::<D, K, NoPairTerm, false>(kernel, &NoPairTerm, inp, out);
}

/// One gather loop for both: the force sums are compiled in or out.
fn pass<const D: usize, K: Kernel<D>, P: PairTerm<D>, const FORCES: bool>(
    kernel: &K,
    pair_term: &P,
    inp: &SphInput<'_, D>,
    out: SphOutput<'_, D>,
) {
    out.accel
        .par_iter_mut()
        .zip(out.drho.par_iter_mut().zip(out.vel_grad.par_iter_mut()))
        .enumerate()
        .with_min_len(crate::PAR_MIN_LEN)
        .for_each(|(a, (acc, (drho, l)))| {
            if !inp.active[a] {
                return;
            }
            let rho_a = inp.density[a];
            let sa = if FORCES { inp.stress_over_rho2[a] } else { Matrix::zeros() };
            let (xa, va) = (inp.x[a], inp.v[a]);
            let mut f = Vector::<D>::zeros();
            let mut dr = 0.0;
            let mut grad = Matrix::<D>::zeros();
            let h2 = inp.h * inp.h;
            for &b in inp.neighbors.candidates(a) {
                let b = b as usize;
                let x_ab = xa - inp.x[b];
                let r2 = x_ab.norm_squared();
                if r2 >= h2 {
                    continue;
                }
                let r = r2.sqrt();
                let gw = kernel.grad_w_at(&x_ab, r, inp.h);
                let v_ab = va - inp.v[b];
                let m_b = inp.mass[b];
                dr += m_b * v_ab.dot(&gw);
                grad -= (v_ab * gw.transpose()) * inp.volume[b];
                if !FORCES {
                    continue;
                }
                f += (sa + inp.stress_over_rho2[b]) * gw * m_b;
                let pair = Pair {
                    x_ab,
                    v_ab,
                    r,
                    grad_w: gw,
                    m_b,
                    rho_a,
                    rho_b: inp.density[b],
                    c_a: inp.wave_speed[a],
                    c_b: inp.wave_speed[b],
                    h: inp.h,
                    a,
                    b,
                };
                f += pair_term.accel(&pair);
            }
            if FORCES {
                *acc = f;
            }
            *drho = dr;
            *l = grad;
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::CubicSpline;

    /// Two particles approaching head-on: the viscous acceleration opposes the
    /// relative velocity, so it removes kinetic energy.
    #[test]
    fn artificial_viscosity_dissipates() {
        let x = [Vector::<2>::new(0.0, 0.0), Vector::<2>::new(0.05, 0.01)];
        let v = [Vector::<2>::new(10.0, 0.0), Vector::<2>::new(-10.0, 0.0)];
        let mut nl = NeighborList::default();
        nl.build(&x, &[true, true], &[true, true], 0.1, None);
        let inp = SphInput {
            x: &x,
            v: &v,
            density: &[1000.0; 2],
            stress_over_rho2: &[Matrix::zeros(); 2],
            mass: &[2.5; 2],
            volume: &[2.5e-3; 2],
            wave_speed: &[100.0; 2],
            active: &[true, true],
            neighbors: &nl,
            h: 0.1,
        };
        let mut acc = [Vector::<2>::zeros(); 2];
        let mut drho = [0.0; 2];
        let mut l = [Matrix::<2>::zeros(); 2];
        rates(
            &CubicSpline,
            &ArtificialViscosity::default(),
            &inp,
            SphOutput { accel: &mut acc, drho: &mut drho, vel_grad: &mut l },
        );
        let power: f64 = (0..2).map(|i| 2.5 * acc[i].dot(&v[i])).sum();
        assert!(power < 0.0, "viscous power {power} must be negative");
        // Equal and opposite: momentum is conserved by the pair term.
        assert!((acc[0] + acc[1]).norm() < 1e-12 * acc[0].norm());
    }
}
