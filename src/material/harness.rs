//! A material test harness for any [`Constitutive`] law, this crate's or
//! another's: a single-point driver that integrates the law along a
//! prescribed velocity-gradient path exactly as the solver does (stress
//! rate through the step, then the return mapping), and the checks every
//! law should pass.
//!
//! ```
//! use mpmsph::material::{LinearElastic, harness};
//! use mpmsph::math::Matrix;
//! let m = LinearElastic::bar(1.28e11).unwrap();
//! // Uniaxial strain rate 1/s for 1e-5 s: ε = 1e-5, σ = E ε.
//! let path = harness::drive::<1, _>(&m, |_| Matrix::<1>::repeat(1.0), 1e-5, 100);
//! let last = path.last().unwrap();
//! assert!((last.stress[(0, 0)] - 1.28e6).abs() < 1e-3);
//! ```

use super::{Constitutive, strain_rate};
use crate::math::Matrix;

/// One state along a driven path.
#[derive(Clone, Debug)]
pub struct PointState<const D: usize, H> {
    /// Time (s).
    pub time: f64,
    /// Total small strain ∫ sym(L) dt.
    pub strain: Matrix<D>,
    /// Stress (Pa).
    pub stress: Matrix<D>,
    /// History variables.
    pub history: H,
}

/// Integrate `model` from zero stress and default history along the
/// velocity gradient `l(t)` over [0, `t_end`] in `steps` equal steps:
/// the stress rate at L(t + Δt/2) through the step (midpoint rule), then the
/// return mapping, as in the solver.
/// Returns the start and every step.
pub fn drive<const D: usize, M: Constitutive<D>>(
    model: &M,
    l: impl Fn(f64) -> Matrix<D>,
    t_end: f64,
    steps: usize,
) -> Vec<PointState<D, M::History>> {
    drive_from(model, Matrix::zeros(), l, t_end, steps)
}

/// [`drive`] from an initial stress `stress0`. Each step is the midpoint
/// rule (the rate at the half-step stress), second order, so a stress
/// turned by an objective rate is followed to O(Δt²).
pub fn drive_from<const D: usize, M: Constitutive<D>>(
    model: &M,
    stress0: Matrix<D>,
    l: impl Fn(f64) -> Matrix<D>,
    t_end: f64,
    steps: usize,
) -> Vec<PointState<D, M::History>> {
    let dt = t_end / steps as f64;
    let mut s = PointState { time: 0.0, strain: Matrix::zeros(), stress: stress0, history: M::History::default() };
    let mut out = vec![s.clone()];
    for k in 0..steps {
        step(model, &mut s, &l((k as f64 + 0.5) * dt), dt);
        s.time = (k + 1) as f64 * dt;
        out.push(s.clone());
    }
    out
}

/// One step of the driver: the stress rate at the half-step stress with the
/// velocity gradient `l` for `dt`, then the return mapping.
pub fn step<const D: usize, M: Constitutive<D>>(model: &M, s: &mut PointState<D, M::History>, l: &Matrix<D>, dt: f64) {
    let half = s.stress + model.stress_rate(&s.stress, l, &s.history) * (0.5 * dt);
    s.stress += model.stress_rate(&half, l, &s.history) * dt;
    model.project(&mut s.stress, &mut s.history);
    s.strain += strain_rate(l) * dt;
}

/// How far the law's [`Constitutive::tangent`] at `state` is from the
/// finite difference (σ(ε + h dε) − σ(ε))/h of one driver step with the
/// strain increment h·`dstrain`, relative to the largest component of the
/// tangent's dσ; `None` if the law gives no tangent. One-sided, because on
/// a yield surface the response to dε and −dε differ (loading and
/// unloading): the error is O(h), so pick h a small fraction of the strain
/// to yield (the round-off part is ~1e-16 σ/(E h)).
pub fn tangent_error<const D: usize, M: Constitutive<D>>(
    model: &M,
    state: &PointState<D, M::History>,
    dstrain: &Matrix<D>,
    h: f64,
) -> Option<f64> {
    let d = model.tangent(&state.stress, &state.history, dstrain)?;
    let mut moved = state.clone();
    step(model, &mut moved, dstrain, h);
    let fd = (moved.stress - state.stress) / h;
    Some((fd - d).amax() / d.amax())
}

/// Largest stress a rigid rotation (a constant skew velocity gradient with
/// `rate` rad/s for `angle` radians) produces from zero stress, over `scale`:
/// zero for a law that sees only the strain rate.
pub fn rigid_rotation_stress<const D: usize, M: Constitutive<D>>(model: &M, rate: f64, angle: f64, scale: f64) -> f64 {
    let mut w = Matrix::<D>::zeros();
    if D >= 2 {
        w[(0, 1)] = rate;
        w[(1, 0)] = -rate;
    }
    if D == 3 {
        w[(1, 2)] = 0.5 * rate;
        w[(2, 1)] = -0.5 * rate;
    }
    drive(model, |_| w, angle / rate, 200).iter().map(|p| p.stress.amax()).fold(0.0, f64::max) / scale
}

/// Largest difference, over `scale`, between two laws driven along the same
/// path (for the small-strain limit: a law against linear elasticity below
/// its yield).
pub fn max_difference<const D: usize, A: Constitutive<D>, B: Constitutive<D>>(
    a: &A,
    b: &B,
    l: impl Fn(f64) -> Matrix<D> + Copy,
    t_end: f64,
    steps: usize,
    scale: f64,
) -> f64 {
    let (pa, pb) = (drive(a, l, t_end, steps), drive(b, l, t_end, steps));
    pa.iter().zip(&pb).map(|(x, y)| (x.stress - y.stress).amax()).fold(0.0, f64::max) / scale
}

/// Largest value of `f(stress, history)` (a yield function) along a driven
/// path, over `scale`: at most round-off for a return mapping that stays on
/// or inside its surface.
pub fn max_yield_violation<const D: usize, M: Constitutive<D>>(
    model: &M,
    l: impl Fn(f64) -> Matrix<D>,
    t_end: f64,
    steps: usize,
    f: impl Fn(&Matrix<D>, &M::History) -> f64,
    scale: f64,
) -> f64 {
    drive(model, l, t_end, steps).iter().map(|p| f(&p.stress, &p.history)).fold(f64::NEG_INFINITY, f64::max) / scale
}
