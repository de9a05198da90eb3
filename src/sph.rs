//! SPH rates for elastic solids (Gray, Monaghan & Swift 2001; paper eqs 2.5–2.9).
//!
//! For every particle `a` advanced by SPH, summing over all neighbours `b`
//! (SPH particles and material points alike, which is half of the coupling):
//! - continuity (2.5): dρₐ/dt = Σ m_b (vₐ − v_b)·∇ₐWₐb;
//! - momentum (2.6): dvₐ/dt = Σ m_b (σₐ/ρₐ² + σ_b/ρ_b² − Πₐb I)·∇ₐWₐb;
//! - velocity gradient (2.9, difference form): Lₐ = Σ (m_b/ρ_b)(v_b − vₐ) ⊗ ∇ₐWₐb,
//!   whose symmetric part is the strain rate.
//!
//! Extra pair terms (artificial viscosity; later artificial stress) are a type
//! parameter: a scene that does not name one runs a loop with no trace of it.

use crate::kernel::Kernel;
use crate::math::{Matrix, Vector};
use crate::neighbors::NeighborList;
use rayon::prelude::*;

/// What a pair term sees of one interacting pair (a, b).
#[derive(Clone, Copy, Debug)]
pub struct Pair<const D: usize> {
    /// xₐ − x_b.
    pub x_ab: Vector<D>,
    /// vₐ − v_b.
    pub v_ab: Vector<D>,
    /// |xₐ − x_b|.
    pub r: f64,
    /// ∇ₐWₐb.
    pub grad_w: Vector<D>,
    /// Mass of b.
    pub m_b: f64,
    /// Densities of a and b.
    pub rho_a: f64,
    /// Density of b.
    pub rho_b: f64,
    /// Wave speeds of a and b.
    pub c_a: f64,
    /// Wave speed of b.
    pub c_b: f64,
    /// Support radius h.
    pub h: f64,
    /// Index of a.
    pub a: usize,
    /// Index of b.
    pub b: usize,
}

/// An extra acceleration contributed by each pair inside the SPH neighbour loop.
pub trait PairTerm<const D: usize>: Sync {
    /// Contribution to dvₐ/dt from neighbour b.
    fn accel(&self, pair: &Pair<D>) -> Vector<D>;
}

/// No extra pair term: compiles to nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoPairTerm;

impl<const D: usize> PairTerm<D> for NoPairTerm {
    #[inline(always)]
    fn accel(&self, _: &Pair<D>) -> Vector<D> {
        Vector::zeros()
    }
}

/// Monaghan artificial viscosity (eqs 2.7–2.8), entering the momentum equation as
/// −m_b Πₐb ∇ₐWₐb (the dissipative sign; the paper's OCR shows "+").
///
/// Πₐb = (−α c̄ μ + β μ²)/ρ̄ for approaching pairs (vₐb·xₐb < 0), else 0, with
/// μ = ℓ vₐb·xₐb / (r² + ε ℓ²). The length ℓ is the smoothing length of
/// Monaghan's convention, half the support radius (ℓ = h/2), so the usual α, β
/// keep their meaning.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ArtificialViscosity {
    /// Linear (bulk) coefficient α.
    pub alpha: f64,
    /// Quadratic (von Neumann–Richtmyer) coefficient β.
    pub beta: f64,
    /// Singularity guard ε (η² with η = 0.1).
    pub eps: f64,
}

impl Default for ArtificialViscosity {
    fn default() -> Self {
        Self { alpha: 1.0, beta: 1.0, eps: 0.01 }
    }
}

impl<const D: usize> PairTerm<D> for ArtificialViscosity {
    #[inline(always)]
    fn accel(&self, p: &Pair<D>) -> Vector<D> {
        let vx = p.v_ab.dot(&p.x_ab);
        if vx >= 0.0 {
            return Vector::zeros();
        }
        let l = 0.5 * p.h;
        let mu = l * vx / (p.r * p.r + self.eps * l * l);
        let c = 0.5 * (p.c_a + p.c_b);
        let rho = 0.5 * (p.rho_a + p.rho_b);
        let pi = (-self.alpha * c * mu + self.beta * mu * mu) / rho;
        p.grad_w * (-p.m_b * pi)
    }
}

/// Two pair terms applied together.
impl<const D: usize, A: PairTerm<D>, B: PairTerm<D>> PairTerm<D> for (A, B) {
    #[inline(always)]
    fn accel(&self, p: &Pair<D>) -> Vector<D> {
        self.0.accel(p) + self.1.accel(p)
    }
}

/// Monaghan–Gray artificial stress against the SPH tensile instability
/// (Monaghan 2000; Gray, Monaghan & Swift 2001; physics reference §10.1).
///
/// Each particle's stress is rotated to principal axes; every principal
/// tension σ̄ > 0 gives R̄ = −ε σ̄/ρ² (compression gives nothing), rotated back
/// to Rₐ. The pair adds m_b fⁿ (Rₐ + R_b)·∇ₐWₐb with f = W(r)/W(Δp), Δp the
/// initial spacing: a short-range repulsion between particles in tension that
/// stops them pairing up. Momentum-conserving (antisymmetric in a, b).
///
/// Δp is each pair's initial local spacing, the smaller of its two
/// particles' initial nearest-neighbour distances (capped at the lattice
/// spacing): on a regular lattice that is the lattice spacing of Monaghan's
/// form; where the initial arrangement is irregular (cells cut by a curved
/// surface) it keeps f = 1 at the start instead of the f⁴ ≈ 40 a global Δp
/// gives a pair starting 0.6 Δp apart, which made the term unstable there.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ArtificialStress {
    /// ε (0.3 for solids).
    pub epsilon: f64,
    /// Exponent n (4).
    pub exponent: i32,
    /// Use fⁿ − f₀ⁿ instead of fⁿ, f₀ = W(|Xₐ − X_b|)/W(Δp) from the pair's
    /// initial positions: the term then vanishes for every pair in the
    /// initial arrangement (and is O(strain) in a uniformly stretched one)
    /// instead of acting there as a (1 − ε) softening of the tension at free
    /// and loaded surfaces; the part that grows as two particles close in,
    /// which is what resists pairing, is Monaghan's.
    #[serde(default)]
    pub vanish_at_rest: bool,
}

impl Default for ArtificialStress {
    fn default() -> Self {
        Self { epsilon: 0.3, exponent: 4, vanish_at_rest: false }
    }
}

impl ArtificialStress {
    /// The pair factor fⁿ, or fⁿ − f₀ⁿ (see [`ArtificialStress::vanish_at_rest`]),
    /// for W(r), W at the pair's initial distance (called only in that form)
    /// and the pair's 1/W(Δp) (a reciprocal, so a pair multiplies).
    #[inline]
    pub fn factor(&self, w: f64, w_initial: impl FnOnce() -> f64, inv_w_dp: f64) -> f64 {
        let f = (w * inv_w_dp).powi(self.exponent);
        if self.vanish_at_rest { f - (w_initial() * inv_w_dp).powi(self.exponent) } else { f }
    }

    /// Rₐ = −ε σ₊/ρ² of one particle, given the positive part σ₊ of a
    /// symmetric tensor (its principal tensions, [`crate::math::Dim::positive_part`]).
    pub fn tensor<const D: usize>(
        &self,
        stress: &Matrix<D>,
        density: f64,
        positive_part: fn(&Matrix<D>) -> Matrix<D>,
    ) -> Matrix<D> {
        positive_part(stress) * (-self.epsilon / (density * density))
    }
}

/// Rₐ of every particle with an SPH share, kept by the coupling that runs
/// the SPH sums.
#[derive(Default)]
pub struct TensionTensors<const D: usize> {
    /// Rₐ (zero for a particle without an SPH share).
    pub r: Vec<Matrix<D>>,
    /// Whether Rₐ is non-zero.
    pub tension: Vec<bool>,
}

impl<const D: usize> TensionTensors<D> {
    /// Rₐ of the particles with an SPH share (`alpha[p] > 0`) at `stress`
    /// and `density`.
    pub fn compute(
        &mut self,
        params: ArtificialStress,
        alpha: &[f64],
        stress: &[Matrix<D>],
        density: &[f64],
        positive_part: fn(&Matrix<D>) -> Matrix<D>,
    ) {
        let n = alpha.len();
        self.r.resize(n, Matrix::zeros());
        self.tension.resize(n, false);
        self.r.par_iter_mut().zip(self.tension.par_iter_mut()).enumerate().with_min_len(crate::PAR_MIN_LEN).for_each(
            |(p, (r, tension))| {
                *r =
                    if alpha[p] > 0.0 { params.tensor(&stress[p], density[p], positive_part) } else { Matrix::zeros() };
                *tension = r.iter().any(|c| *c != 0.0);
            },
        );
    }
}

/// The artificial-stress pair term with its per-particle tensors.
pub struct ArtificialStressTerm<'a, const D: usize, K: Kernel<D>> {
    /// Rₐ of every particle.
    pub r: &'a [Matrix<D>],
    /// Whether Rₐ has a non-zero entry (a pair of two particles without one
    /// skips the kernel value and the factor).
    pub tension: &'a [bool],
    /// The kernel, for W(r).
    pub kernel: K,
    /// 1/W(Δpₐ, h) of every particle, Δpₐ its initial local spacing; a pair
    /// uses the smaller of its two values (the closer initial spacing).
    pub inv_w_dp: &'a [f64],
    /// ε, n and the form of the factor.
    pub params: ArtificialStress,
    /// Initial positions X (read only when the factor vanishes at rest).
    pub reference: &'a [Vector<D>],
}

impl<const D: usize, K: Kernel<D>> PairTerm<D> for ArtificialStressTerm<'_, D, K> {
    #[inline(always)]
    fn accel(&self, p: &Pair<D>) -> Vector<D> {
        if !(self.tension[p.a] || self.tension[p.b]) {
            return Vector::zeros();
        }
        let w0 = || self.kernel.w((self.reference[p.a] - self.reference[p.b]).norm(), p.h);
        let f = self.params.factor(self.kernel.w(p.r, p.h), w0, self.inv_w_dp[p.a].min(self.inv_w_dp[p.b]));
        (self.r[p.a] + self.r[p.b]) * p.grad_w * (p.m_b * f)
    }
}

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
        nl.build(&x, &[true, true], &[true, true], 0.1);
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
