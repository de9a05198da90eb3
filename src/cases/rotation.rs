//! Rigid rotation: a free copper square (cube in 3-D) given the velocity of
//! a rigid spin about its centre, undamped. The physical stress is the
//! centripetal one, ρv² at the edge speed v, a fraction v/c of the impact
//! scale ρcv; a discretisation that does not reproduce the rotation's
//! velocity field strains the body instead, up to a fair fraction of ρcv.
//!
//! MPM's mass-weighted nodal velocities are the field at the particles'
//! centroid, which at a free surface is not the node, so a rotation strains
//! the surface layer; least-squares nodal velocities
//! ([`crate::least_squares`]) reproduce it. The coupled body (SPH in one
//! half, MPM in the other, the consistent coupling) needs them too: its
//! grid kinematics and its band correction are built on the nodal rule, and
//! with the mean its band strains at several ρcv.

use crate::cases::bar::{DENSITY, Method};
use crate::cases::block::{self, BlockSpec};
use crate::error::Error;
use crate::integrate::IntegratorKind;
use crate::least_squares::NodalVelocity;
use crate::math::{Dim, Vector};
use crate::shape::ShapeFn;
use nalgebra::Const;

/// Side of the body (m).
pub const SIZE: f64 = 0.6;
/// Edge speed: the speed at the middle of an edge (m/s).
pub const EDGE_SPEED: f64 = 1.0;

/// The impact stress scale ρ c v of the edge speed (Pa), c the bar wave speed.
pub fn stress_scale() -> f64 {
    DENSITY * crate::cases::bar::wave_speed() * EDGE_SPEED
}

/// The centripetal stress scale ρ v² over ρ c v, i.e. v/c.
pub fn centripetal_ratio() -> f64 {
    EDGE_SPEED / crate::cases::bar::wave_speed()
}

/// What a spin measured.
#[derive(Clone, Debug)]
pub struct SpinResult {
    /// Largest |σ| over ρcv after each checkpoint.
    pub stress: Vec<f64>,
    /// |Σ m v| at the end over Σ m |v| (the spin has no net momentum).
    pub momentum_rel: f64,
    /// Largest |E − E₀| / E₀ at the checkpoints (kinetic plus stored).
    pub energy_rel: f64,
}

/// Spin a body of `cells` cells per edge (two points per cell and axis)
/// about the axis through its centre along the last axis (z in 3-D),
/// undamped, Courant 0.2, and measure after each count of `checkpoints`
/// (steps, increasing). `method`: pure MPM, pure SPH, or coupled (SPH for
/// x < half the side, the consistent coupling; see [`Method`]).
pub fn spin<const D: usize, S: ShapeFn<D>>(
    shape: S,
    cells: usize,
    method: Method,
    nodal_velocity: NodalVelocity,
    integrator: IntegratorKind,
    checkpoints: &[u64],
) -> Result<SpinResult, Error>
where
    Const<D>: Dim<D>,
{
    if D < 2 {
        return Err(Error::invalid("dimension", "a rotation needs D ≥ 2"));
    }
    let cell = SIZE / cells as f64;
    // Two cells of padding: the corners swing out by (√2 − 1)/2 of the side
    // over a quarter turn.
    let spec = BlockSpec { size: SIZE, cell, spacing: 0.5 * cell, interface: 0.5 * SIZE, padding: 2.0 };
    let mut sim =
        block::builder::<D, _>(&spec, method, shape)?.nodal_velocity(nodal_velocity).build(integrator, 0.2)?;
    let c = 0.5 * SIZE;
    let omega = EDGE_SPEED / c;
    for p in 0..sim.state().len() {
        let x = sim.state().x[p];
        let mut v = Vector::<D>::zeros();
        v[0] = -omega * (x[1] - c);
        v[1] = omega * (x[0] - c);
        sim.state_mut().v[p] = v;
    }
    sim.set_courant(0.2)?;
    let e0 = sim.diagnostics().energy();
    let (mut done, mut stress, mut energy_rel) = (0, Vec::new(), 0.0f64);
    for &n in checkpoints {
        sim.run(n.saturating_sub(done), |_| {})?;
        done = n.max(done);
        stress.push(sim.state().stress.iter().map(|s| s.amax()).fold(0.0, f64::max) / stress_scale());
        energy_rel = energy_rel.max((sim.diagnostics().energy() / e0 - 1.0).abs());
    }
    let st = sim.state();
    let mass = &sim.model.particles.mass;
    let scale: f64 = (0..st.len()).map(|p| mass[p] * st.v[p].norm()).sum();
    Ok(SpinResult { stress, momentum_rel: sim.diagnostics().momentum.norm() / scale, energy_rel })
}
