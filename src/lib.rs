//! # mpmsph
//!
//! Coupled Material Point Method (MPM) and Smoothed Particle Hydrodynamics (SPH)
//! for small-strain elastic solids, after Raymond, Jones & Williams (2016),
//! "A strategy to couple the material point method (MPM) and smoothed particle
//! hydrodynamics (SPH) computational techniques".
//!
//! Every particle carries its full state (mass, volume, density, velocity,
//! stress, strain); a coupling is just "which scheme updates this particle".
//! The SPH support radius equals the MPM cell width, so both discretisations see
//! the same resolution and the transition band is one cell wide.
//!
//! - One code path for every dimension: everything is generic over `const D: usize`
//!   ([`math::Vector`], [`math::Matrix`]); D = 1, 2, 3 run the same functions.
//! - Pluggable [`kernel::Kernel`], [`shape::ShapeFn`], [`material::Constitutive`],
//!   [`effect::Effect`], [`coupling::Coupling`] and [`integrate::Integrator`], all implementable
//!   from another crate.
//! - Structure-of-arrays particle data, rayon-parallel gathers, results that do
//!   not depend on the thread count.
//!
//! ```
//! use mpmsph::prelude::*;
//! // A 1-D copper bar, MPM at the ends and SPH in the middle.
//! let grid = Grid::<1>::covering(Vector::repeat(0.0), Vector::repeat(1.0), 0.1).unwrap();
//! let mut b = SimulationBuilder::new(grid, CubicSpline, Gimp);
//! let pts = lattice(Vector::repeat(0.0), Vector::repeat(1.0), 0.05);
//! let mat = LinearElastic::bar(1.28e11).unwrap();
//! b.body(&pts, 0.05, 8960.0, mat, |x| if x[0] < 0.3 || x[0] > 0.7 { Scheme::Mpm } else { Scheme::Sph })
//!     .unwrap();
//! let mut sim = b.build(IntegratorKind::Leapfrog, 0.1).unwrap();
//! sim.run(10, |_| {}).unwrap();
//! assert!(sim.diagnostics().kinetic.abs() < 1e-20);
//! ```
#![deny(missing_docs)]

/// Smallest number of items a rayon task is given: below it, splitting costs
/// more than the work (and small cases then run on one thread).
pub const PAR_MIN_LEN: usize = 256;

pub mod bc;
#[cfg(feature = "cli")]
pub mod cases;
pub mod checkpoint;
pub mod coupling;
pub mod effect;
pub mod error;
pub mod exact_sum;
pub mod grid;
pub mod integrate;
pub mod kernel;
pub mod material;
pub mod math;
pub mod mpm;
pub mod output;
pub mod particles;
pub mod scene;
pub mod shape;
pub mod sim;
pub mod sph;
pub mod state;

/// The names most programs need.
pub mod prelude {
    pub use crate::bc::{LayerStress, ParticleVelocity, Ramp, Traction};
    pub use crate::coupling::{Blended, Consistent, Coupling, Paper, ScatterRule, Uncoupled};
    pub use crate::effect::Effect;
    pub use crate::error::Error;
    pub use crate::grid::Grid;
    pub use crate::integrate::{Integrator, IntegratorKind, Leapfrog, PredictorCorrector, SymplecticEuler, System};
    pub use crate::kernel::{CubicSpline, Kernel, WendlandC2};
    pub use crate::material::{Constitutive, LinearElastic};
    pub use crate::math::{Dim, Matrix, Vector};
    pub use crate::mpm::NodeVelocity;
    pub use crate::particles::{Aabb, Ball, Region, Scheme, lattice};
    pub use crate::shape::{Gimp, Linear, ShapeFn};
    pub use crate::sim::{Simulation, SimulationBuilder};
    pub use crate::sph::{ArtificialStress, ArtificialViscosity};
    pub use crate::state::{Rates, State};
    pub use nalgebra::Const;
}
