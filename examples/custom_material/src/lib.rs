//! A crate that extends mpmsph from outside, with nothing but its public API:
//!
//! - [`Maxwell`], a viscoelastic law mpmsph does not have, in rate form
//!   (`mpmsph::material::Constitutive`), with the scene name `maxwell`
//!   through [`Library`] (`mpmsph::scene::MaterialLibrary`);
//! - [`WendlandC4`], an SPH kernel (`mpmsph::kernel::Kernel`);
//! - [`QuadraticBSpline`], an MPM shape function (`mpmsph::shape::ShapeFn`);
//! - [`Foundation`], an effect (`mpmsph::effect::Effect`): every particle
//!   tied to where it started by a spring, a Winkler foundation;
//! - [`RungeKutta4`], an integrator (`mpmsph::integrate::Integrator`): the
//!   classical fourth-order Runge–Kutta method;
//! - [`Blind`], a coupling (`mpmsph::coupling::ScatterRule`): the paper's
//!   grid rule with SPH's sums blind to material points, the scene name
//!   `blind` through [`Library`].
//!
//! Its tests run mpmsph's material harness on the law and scenes with all
//! three; its example runs a scene file with the law through
//! `mpmsph::scene::execute`, frames and summary included.

use mpmsph::coupling::{CouplingPass, ScatterRule};
use mpmsph::effect::Effect;
use mpmsph::error::Error;
use mpmsph::integrate::{Integrator, System};
use mpmsph::kernel::Kernel;
use mpmsph::material::{Constitutive, LinearElastic};
use mpmsph::math::{Dim, Matrix, Vector};
use mpmsph::particles::Particles;
use mpmsph::scene::{MaterialLibrary, NewBody};
use mpmsph::shape::ShapeFn;
use mpmsph::state::{Rates, State};
use nalgebra::Const;

// ANCHOR: maxwell
/// A Maxwell viscoelastic solid: Hooke's law in series with a dashpot on
/// the deviatoric stress, σ̇ = C : D − dev(σ)/τ, with dev(σ) = σ − (tr σ/D) I
/// in D = 2, 3 (the volume stays elastic) and the whole stress in the 1-D
/// bar, σ̇ = E ε̇ − σ/τ. Under a held stress it creeps at the rate σ/(Eτ);
/// held at a strain, its stress relaxes as e^(−t/τ).
#[derive(Clone, Copy, Debug)]
pub struct Maxwell {
    /// The elastic spring (its idealisation is the law's).
    pub elastic: LinearElastic,
    /// Relaxation time τ = η/E (s).
    pub relaxation_time: f64,
}

impl Maxwell {
    /// A Maxwell solid; τ must be positive.
    pub fn new(elastic: LinearElastic, relaxation_time: f64) -> Result<Self, Error> {
        if !(relaxation_time > 0.0 && relaxation_time.is_finite()) {
            return Err(Error::invalid("material.relaxation_time", format!("must be positive, got {relaxation_time}")));
        }
        Ok(Self { elastic, relaxation_time })
    }
}

impl<const D: usize> Constitutive<D> for Maxwell {
    type History = ();
    fn name(&self) -> &str {
        "maxwell"
    }
    fn stress_rate(&self, stress: &Matrix<D>, vel_grad: &Matrix<D>, _: &()) -> Matrix<D> {
        let spring = <LinearElastic as Constitutive<D>>::stress_rate(&self.elastic, stress, vel_grad, &());
        let relaxing = if D == 1 { *stress } else { stress - Matrix::<D>::identity() * (stress.trace() / D as f64) };
        spring - relaxing / self.relaxation_time
    }
    fn wave_speed(&self, density: f64) -> f64 {
        <LinearElastic as Constitutive<D>>::wave_speed(&self.elastic, density)
    }
    fn shear_wave_speed(&self, density: f64) -> Option<f64> {
        <LinearElastic as Constitutive<D>>::shear_wave_speed(&self.elastic, density)
    }
}
// ANCHOR_END: maxwell

// ANCHOR: library
/// The laws this crate adds to scene files: `model = "custom"`,
/// `name = "maxwell"`, `params = { young, poisson, relaxation_time }`
/// (`poisson` not needed by a 1-D bar).
pub struct Library;

impl MaterialLibrary for Library {
    fn add_body<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
        &self,
        name: &str,
        body: NewBody<'_, D, K, S>,
    ) -> Result<(), Error>
    where
        Const<D>: Dim<D>,
    {
        match name {
            "maxwell" => {
                let young = body.param("young")?;
                let elastic = match D {
                    1 => LinearElastic::bar(young)?,
                    2 => LinearElastic::plane_strain(young, body.param("poisson")?)?,
                    _ => LinearElastic::solid(young, body.param("poisson")?)?,
                };
                let law = Maxwell::new(elastic, body.param("relaxation_time")?)
                    .map_err(|e| e.rebase("material", body.path()))?;
                body.fill_with(law)
            }
            _ => Err(body.unknown(&["maxwell"])),
        }
    }

    fn coupling<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
        &self,
        name: &str,
    ) -> Option<Box<dyn CouplingPass<D, K, S>>> {
        (name == "blind").then(|| mpmsph::coupling::boxed(Blind))
    }

    fn coupling_names(&self) -> &[&str] {
        &["blind"]
    }
}
// ANCHOR_END: library

// ANCHOR: coupling
/// The paper's coupling with SPH's sums blind to material points: an SPH
/// particle's neighbours are SPH particles only, and the grid couples as in
/// the paper (material points, and SPH particles that reach a node a
/// material point activates). A one-way coupling is its rule: these few
/// lines are the whole coupling.
#[derive(Clone, Copy, Debug)]
pub struct Blind;

impl ScatterRule for Blind {
    fn name(&self) -> &'static str {
        "blind"
    }
    fn sph_sees_points(&self) -> bool {
        false
    }
}
// ANCHOR_END: coupling

// ANCHOR: kernel
/// Wendland's C4 kernel in the support-radius convention (W = 0 for r ≥ h):
/// (1 − q)⁵(8q² + 5q + 1) in 1-D, (1 − q)⁶(35q² + 18q + 3) in 2-D and 3-D,
/// q = r/h, normalised to unit integral.
#[derive(Clone, Copy, Debug, Default)]
pub struct WendlandC4;

impl<const D: usize> Kernel<D> for WendlandC4 {
    fn name(&self) -> &'static str {
        "wendland-c4"
    }
    fn support(&self) -> f64 {
        1.0
    }
    fn w(&self, r: f64, h: f64) -> f64 {
        let q = r / h;
        if q >= 1.0 {
            return 0.0;
        }
        let s = 1.0 - q;
        match D {
            1 => 1.5 / h * s.powi(5) * (8.0 * q * q + 5.0 * q + 1.0),
            2 => 3.0 / (std::f64::consts::PI * h * h) * s.powi(6) * (35.0 * q * q + 18.0 * q + 3.0),
            _ => 165.0 / (32.0 * std::f64::consts::PI * h.powi(3)) * s.powi(6) * (35.0 * q * q + 18.0 * q + 3.0),
        }
    }
    fn dw_dr(&self, r: f64, h: f64) -> f64 {
        let q = r / h;
        if q >= 1.0 {
            return 0.0;
        }
        let s = 1.0 - q;
        // d/dq of the polynomials above, then d/dr = (1/h) d/dq.
        match D {
            1 => -1.5 / (h * h) * 14.0 * q * s.powi(4) * (4.0 * q + 1.0),
            2 => -3.0 / (std::f64::consts::PI * h.powi(3)) * 56.0 * q * s.powi(5) * (5.0 * q + 1.0),
            _ => -165.0 / (32.0 * std::f64::consts::PI * h.powi(4)) * 56.0 * q * s.powi(5) * (5.0 * q + 1.0),
        }
    }
}
// ANCHOR_END: kernel

// ANCHOR: shape
/// The quadratic B-spline of MPM (Steffen, Kirby & Berzins 2008): C¹,
/// support 1.5 cells, whatever the particle's size; q = |x_p − x_i|/dx,
/// N = 3/4 − q² for q < ½ and (3/2 − q)²/2 for ½ ≤ q < 3/2.
#[derive(Clone, Copy, Debug, Default)]
pub struct QuadraticBSpline;

impl<const D: usize> ShapeFn<D> for QuadraticBSpline {
    fn name(&self) -> &'static str {
        "quadratic-b-spline"
    }
    fn radius(&self, dx: f64, _lp: f64) -> f64 {
        1.5 * dx
    }
    fn weight_1d(&self, xi: f64, dx: f64, _lp: f64) -> (f64, f64) {
        let q = xi.abs() / dx;
        if q < 0.5 {
            (0.75 - q * q, -2.0 * xi / (dx * dx))
        } else if q < 1.5 {
            (0.5 * (1.5 - q).powi(2), -xi.signum() * (1.5 - q) / dx)
        } else {
            (0.0, 0.0)
        }
    }
}
// ANCHOR_END: shape

// ANCHOR: effect
/// A Winkler foundation: every particle is pulled back to its initial
/// position by a spring per unit mass, dv/dt −= ω² (x − X). A body moving
/// rigidly on it oscillates at ω, with no strain.
pub struct Foundation<const D: usize> {
    /// Angular frequency ω of the rigid oscillation (rad/s).
    pub omega: f64,
    /// The anchor points X (the particles' initial positions).
    pub anchors: Vec<Vector<D>>,
}

impl<const D: usize> Effect<D> for Foundation<D> {
    fn name(&self) -> &str {
        "winkler foundation"
    }
    fn accelerate(&self, _t: f64, state: &State<D>, _: &Particles<D>, accel: &mut [Vector<D>]) {
        let k = self.omega * self.omega;
        for ((a, x), x0) in accel.iter_mut().zip(&state.x).zip(&self.anchors) {
            *a -= (x - x0) * k;
        }
    }
}
// ANCHOR_END: effect

// ANCHOR: integrator
/// The classical fourth-order Runge–Kutta method: four rate evaluations per
/// step, y⁽ⁿ⁺¹⁾ = yⁿ + Δt/6 (k₁ + 2k₂ + 2k₃ + k₄), the constraints applied
/// at every stage as mpmsph's own integrators do.
#[derive(Debug, Default)]
pub struct RungeKutta4<const D: usize> {
    y0: State<D>,
    k: Rates<D>,
    sum: Rates<D>,
}

impl<const D: usize> Integrator<D> for RungeKutta4<D> {
    fn name(&self) -> &'static str {
        "runge-kutta-4"
    }
    fn step(&mut self, sys: &mut dyn System<D>, state: &mut State<D>, t: f64, dt: f64) -> Result<(), Error> {
        let n = state.len();
        if self.k.x.len() != n {
            self.k = Rates::zeros(n);
        }
        self.y0.clone_from(state);
        sys.rates(state, t, &mut self.k)?;
        self.sum.clone_from(&self.k);
        // k₂ and k₃ at the half step from the previous stage, k₄ at the end.
        for (stage, weight) in [(0.5, 2.0), (0.5, 2.0), (1.0, 1.0)] {
            state.set_axpy(&self.y0, stage * dt, &self.k);
            sys.constrain(state, t + stage * dt);
            sys.rates(state, t + stage * dt, &mut self.k)?;
            self.sum.add_scaled(weight, &self.k);
        }
        state.set_axpy(&self.y0, dt / 6.0, &self.sum);
        sys.constrain(state, t + dt);
        Ok(())
    }
    fn last_evaluations(&self) -> usize {
        4
    }
}
// ANCHOR_END: integrator
