//! Cell crossing (`scenes/hard/cell_crossing_{1d,2d,3d}.toml`): a free
//! body vibrating in its first mode while it translates several cells.
//!
//! Galilean invariance gives the reference without an analytic solution: the
//! stress of the translating body must be the stress of the same body
//! vibrating at rest, particle by particle and step by step (same step, same
//! initial lattice). At rest no material point leaves its cell; translating,
//! every one crosses node lines, where a linear hat's gradient jumps from
//! +1/h to −1/h and the point's internal force at the node flips sign in one
//! step. GIMP's gradient is continuous across a node (it ramps over the
//! point's width), so the same motion leaves only the smooth error of the
//! moving discretisation. The case measures the difference.

use super::bar::embedded;
use crate::error::Error;
use crate::kernel::CubicSpline;
use crate::math::{Dim, Matrix};
use crate::scene::{Scene, ShapeFnName, simulation};
use crate::shape::ShapeFn;
use nalgebra::Const;

/// The 1-D case as a scene file.
pub const SCENE_1D: &str = include_str!("../../scenes/hard/cell_crossing_1d.toml");
/// The 2-D case as a scene file.
pub const SCENE_2D: &str = include_str!("../../scenes/hard/cell_crossing_2d.toml");
/// The 3-D case as a scene file.
pub const SCENE_3D: &str = include_str!("../../scenes/hard/cell_crossing_3d.toml");

/// What a pair of runs (at rest, translating) measured.
#[derive(Clone, Copy, Debug)]
pub struct CrossingResult {
    /// Largest stress difference between the two runs, any particle, any
    /// component, any sampled step, over the stress amplitude of the run at
    /// rest.
    pub noise_max: f64,
    /// Root mean square of the particles' largest component difference over
    /// the amplitude, averaged over the sampled steps.
    pub noise_rms: f64,
    /// Largest stress magnitude of the run at rest (Pa).
    pub stress_amplitude: f64,
    /// Node lines each point crossed along x (translation over the cell).
    pub cells_crossed: f64,
    /// Steps of each run.
    pub steps: u64,
}

/// The case's scene in `dimension` 1, 2 or 3 with a shape function.
pub fn scene(dimension: usize, shape: ShapeFnName) -> Result<Scene, Error> {
    let mut s = match dimension {
        1 => embedded(SCENE_1D, "scenes/hard/cell_crossing_1d.toml")?,
        2 => embedded(SCENE_2D, "scenes/hard/cell_crossing_2d.toml")?,
        3 => embedded(SCENE_3D, "scenes/hard/cell_crossing_3d.toml")?,
        d => return Err(Error::invalid("cell crossing", format!("defined for D = 1, 2 and 3, got {d}"))),
    };
    s.numerics.shape_function = shape;
    Ok(s)
}

/// The scene's translation: its last initial velocity without a profile.
fn translation(scene: &Scene) -> Result<usize, Error> {
    scene
        .initial_velocity
        .iter()
        .rposition(|v| v.sine.is_none())
        .ok_or_else(|| Error::invalid("initial_velocity", "the cell-crossing case needs a uniform translation entry"))
}

/// Run the scene and its copy at rest, sampling every `every` steps.
pub fn run(scene: &Scene, every: u64) -> Result<CrossingResult, Error> {
    let shape = scene.numerics.shape_function;
    match scene.dimension {
        1 => run_with::<1, _>(scene, shape, every),
        2 => run_with::<2, _>(scene, shape, every),
        3 => run_with::<3, _>(scene, shape, every),
        d => Err(Error::invalid("dimension", format!("the cell-crossing case is 1-, 2- or 3-D, got {d}"))),
    }
}

fn run_with<const D: usize, S: ShapeFn<D>>(scene: &Scene, shape: S, every: u64) -> Result<CrossingResult, Error>
where
    Const<D>: Dim<D>,
{
    let every = every.max(1);
    let mut rest = scene.clone();
    let moving = rest.initial_velocity.remove(translation(scene)?);
    // The stress history of the run at rest, sampled.
    let sample = |s: &Scene| -> Result<(Vec<Vec<Matrix<D>>>, u64, f64), Error> {
        let mut sim = simulation::<D, _, _>(s, CubicSpline, shape)?;
        let steps = s.run.total_steps(sim.dt());
        let mut out = Vec::new();
        sim.run(steps, |sim| {
            if sim.step % every == 0 {
                out.push(sim.state().stress.clone());
            }
        })?;
        Ok((out, steps, sim.dt()))
    };
    let (at_rest, steps, dt) = sample(&rest)?;
    let (translating, ..) = sample(scene)?;
    let amplitude = at_rest.iter().flatten().map(|s| s.amax()).fold(0.0, f64::max);
    let (mut worst, mut rms_sum) = (0.0f64, 0.0);
    for (a, b) in at_rest.iter().zip(&translating) {
        let d: Vec<f64> = a.iter().zip(b).map(|(a, b)| (a - b).amax() / amplitude).collect();
        worst = worst.max(d.iter().copied().fold(0.0, f64::max));
        rms_sum += (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
    }
    Ok(CrossingResult {
        noise_max: worst,
        noise_rms: rms_sum / at_rest.len().max(1) as f64,
        stress_amplitude: amplitude,
        cells_crossed: moving.velocity[0] * dt * steps as f64 / scene.grid.cell,
        steps,
    })
}
