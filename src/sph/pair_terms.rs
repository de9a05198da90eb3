//! The terms an SPH pair adds beyond the stress divergence: artificial
//! viscosity (Monaghan), artificial stress against the tensile instability
//! (Gray, Monaghan & Swift 2001), and pairs of them. Each is a type the pair
//! loop is compiled with, so a term a scene does not name costs nothing.

use crate::kernel::Kernel;
use crate::math::{Matrix, Vector};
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
