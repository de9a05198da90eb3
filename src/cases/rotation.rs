//! Rigid rotation: a free copper square (cube in 3-D) given the velocity of
//! a rigid spin about its centre, undamped. The physical stress is the
//! centripetal one, ρv² at the edge speed v, a fraction v/c of the impact
//! scale ρcv; a discretisation that does not reproduce the rotation's
//! velocity field strains the body instead, up to a fair fraction of ρcv.
//!
//! MPM's mass-weighted nodal velocities are the field at the particles'
//! centroid, which at a free surface is not the node, so a rotation strains
//! the surface layer; least-squares nodal velocities
//! ([`crate::mpm::least_squares`]) reproduce it. The coupled body (SPH in one
//! half, MPM in the other, the consistent coupling) needs them too: its
//! grid kinematics and its band correction are built on the nodal rule, and
//! with the mean its band strains at several ρcv.

use crate::cases::bar::{DENSITY, Method};
use crate::cases::block::{self, BlockSpec};
use crate::error::Error;
use crate::integrate::IntegratorKind;
use crate::math::{Dim, Vector};
use crate::mpm::NodalRule;
use crate::particles::Scheme;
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
    /// Scheme changes made by re-typing (0 without it).
    pub retyped: u64,
    /// Steps on which re-typing changed a scheme (with an adjoint coupling,
    /// each one rebuilt the shares and the band correction).
    pub retype_steps: u64,
}

/// A spin: the body, how it is discretised, how fast it turns.
#[derive(Clone, Copy, Debug)]
pub struct Spin {
    /// Cells per edge (two points per cell and axis).
    pub cells: usize,
    /// Pure MPM, pure SPH, or coupled (SPH for x < half the side, the
    /// consistent coupling; see [`Method`]).
    pub method: Method,
    /// How the grid forms nodal velocities.
    pub nodal_velocity: NodalRule,
    /// Time integrator.
    pub integrator: IntegratorKind,
    /// Speed at the middle of an edge (m/s); [`EDGE_SPEED`] by default.
    pub edge_speed: f64,
    /// Coupled only: fix the regions in space (SPH for x below
    /// `interface`) and re-type particles as the body turns through them.
    pub retype: bool,
    /// Coupled only: the plane x = `interface` × side between the SPH and
    /// the MPM region (0.5, through the centre, by default).
    pub interface: f64,
    /// SPH's default hourglass control ([`crate::coupling::adjoint::Hourglass::DEFAULT`]);
    /// off by default here, since the case measures what the transfers
    /// themselves keep, energy among it, and the control dissipates.
    pub hourglass: bool,
}

impl Spin {
    /// A spin at [`EDGE_SPEED`], without re-typing.
    pub fn new(cells: usize, method: Method, nodal_velocity: NodalRule, integrator: IntegratorKind) -> Self {
        Self {
            cells,
            method,
            nodal_velocity,
            integrator,
            edge_speed: EDGE_SPEED,
            retype: false,
            interface: 0.5,
            hourglass: false,
        }
    }

    /// ρv² over ρcv at this spin's edge speed, i.e. v/c.
    pub fn centripetal_ratio(&self) -> f64 {
        self.edge_speed / crate::cases::bar::wave_speed()
    }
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
    nodal_velocity: NodalRule,
    integrator: IntegratorKind,
    checkpoints: &[u64],
) -> Result<SpinResult, Error>
where
    Const<D>: Dim<D>,
{
    spin_with::<D, S>(shape, &Spin::new(cells, method, nodal_velocity, integrator), checkpoints)
}

/// [`spin`] with every parameter of a [`Spin`]; stresses are still over the
/// ρcv of the edge speed.
pub fn spin_with<const D: usize, S: ShapeFn<D>>(shape: S, spec: &Spin, checkpoints: &[u64]) -> Result<SpinResult, Error>
where
    Const<D>: Dim<D>,
{
    if D < 2 {
        return Err(Error::invalid("dimension", "a rotation needs D ≥ 2"));
    }
    if spec.retype && spec.method != Method::Coupled {
        return Err(Error::invalid("retype", "re-typing a spin needs the coupled body (two regions)"));
    }
    let cell = SIZE / spec.cells as f64;
    // Two cells of padding: the corners swing out by (√2 − 1)/2 of the side
    // over a quarter turn.
    let block = BlockSpec { size: SIZE, cell, spacing: 0.5 * cell, interface: spec.interface * SIZE, padding: 2.0 };
    let mut b = block::builder::<D, _>(&block, spec.method, shape)?.nodal_velocity(spec.nodal_velocity);
    if !spec.hourglass {
        b = b.no_hourglass();
    }
    if spec.retype {
        let plane = block.interface;
        b = b.retype(Box::new(move |x: &Vector<D>| if x[0] < plane { Scheme::Sph } else { Scheme::Mpm }));
    }
    let mut sim = b.build(spec.integrator, 0.2)?;
    let c = 0.5 * SIZE;
    let omega = spec.edge_speed / c;
    for p in 0..sim.state().len() {
        let x = sim.state().x[p];
        let mut v = Vector::<D>::zeros();
        v[0] = -omega * (x[1] - c);
        v[1] = omega * (x[0] - c);
        sim.state_mut().v[p] = v;
    }
    sim.set_courant(0.2)?;
    let scale = DENSITY * crate::cases::bar::wave_speed() * spec.edge_speed;
    let e0 = sim.diagnostics().energy();
    let (mut done, mut stress, mut energy_rel) = (0, Vec::new(), 0.0f64);
    let (mut last, mut retype_steps) = (0, 0);
    for &n in checkpoints {
        sim.run(n.saturating_sub(done), |s| {
            if s.retyped() != last {
                retype_steps += 1;
                last = s.retyped();
            }
        })?;
        done = n.max(done);
        stress.push(sim.state().stress.iter().map(|s| s.amax()).fold(0.0, f64::max) / scale);
        energy_rel = energy_rel.max((sim.diagnostics().energy() / e0 - 1.0).abs());
    }
    let st = sim.state();
    let mass = &sim.model.particles.mass;
    let total: f64 = (0..st.len()).map(|p| mass[p] * st.v[p].norm()).sum();
    Ok(SpinResult {
        stress,
        momentum_rel: sim.diagnostics().momentum.norm() / total,
        energy_rel,
        retyped: sim.retyped(),
        retype_steps,
    })
}
