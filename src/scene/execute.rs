//! Running a scene to its end and writing what it asks for: VTK frames and
//! their `.pvd` collection, a von Mises picture, `summary.json`.
//!
//! Every file is written atomically (temporary name, then rename), and the
//! collection is rewritten after each frame, so a run stopped at any point
//! leaves only complete files that ParaView can open.

use super::{Runner, StepReport};
use crate::error::Error;
use crate::output::{vtk, write_csv, write_json};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What a finished run wrote and measured.
#[derive(Clone, Debug, serde::Serialize)]
pub struct RunSummary {
    /// Scene name.
    pub scene: String,
    /// Dimension.
    pub dimension: usize,
    /// Particles advanced by SPH.
    pub sph_particles: usize,
    /// Particles advanced by MPM.
    pub mpm_particles: usize,
    /// Grid nodes.
    pub grid_nodes: usize,
    /// Effects computed.
    pub active_effects: Vec<String>,
    /// Time step (s).
    pub dt: f64,
    /// The state at the start.
    pub start: StepReport,
    /// The state at the end.
    pub end: StepReport,
    /// Wall time (s).
    pub wall_s: f64,
    /// Particle steps per second.
    pub particle_steps_per_s: f64,
    /// Wall time of each stage of the rate evaluations (s), in the order
    /// they run; the rest of the wall time is the integrator and output.
    pub stages: Vec<(String, f64)>,
    /// Files written, relative to the output folder.
    pub files: Vec<String>,
}

/// Run `runner` to the end of its scene, writing into `out`, and calling
/// `progress(step, total)` every few steps.
pub fn execute(runner: &mut dyn Runner, out: &Path, mut progress: impl FnMut(u64, u64)) -> Result<RunSummary, Error> {
    std::fs::create_dir_all(out).map_err(|source| Error::Io { path: out.to_path_buf(), source })?;
    let total = runner.total_steps();
    let every = runner.scene().output.vtk_every;
    let start = runner.report();
    let mut frames: Vec<(f64, String)> = Vec::new();
    let mut files = Vec::new();
    let write_frame = |r: &dyn Runner, frames: &mut Vec<(f64, String)>| -> Result<(), Error> {
        let name = format!("particles_{:06}.vtu", r.step());
        r.write_vtk(&out.join(&name))?;
        frames.push((r.time(), name));
        vtk::write_collection(&out.join("particles.pvd"), frames)
    };
    if every.is_some() {
        write_frame(runner, &mut frames)?;
    }
    let t0 = Instant::now();
    // Steps between progress calls: often enough to watch, rarely enough to
    // cost nothing; a chunk never passes the next frame.
    let chunk = (total / 200).max(1);
    while runner.step() < total {
        let to_frame = every.map_or(u64::MAX, |k| k - runner.step() % k);
        let n = chunk.min(to_frame).min(total - runner.step());
        runner.advance(n)?;
        progress(runner.step(), total);
        if let Some(k) = every
            && (runner.step().is_multiple_of(k) || runner.step() == total)
        {
            write_frame(runner, &mut frames)?;
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    if !frames.is_empty() {
        files.push("particles.pvd".to_string());
        files.extend(frames.iter().map(|f| f.1.clone()));
    }
    if runner.scene().output.von_mises_png && runner.draw_von_mises(&out.join("von_mises.png"))? {
        files.push("von_mises.png".into());
    }
    for probe in &runner.scene().output.probe {
        let (header, rows) = runner.probe(probe);
        let name = format!("probe_{}.csv", probe.name);
        let header: Vec<&str> = header.iter().map(String::as_str).collect();
        write_csv(&out.join(&name), &header, &rows)?;
        files.push(name);
    }
    let (sph, mpm) = runner.scheme_counts();
    let taken = total - start.step;
    files.push("summary.json".into());
    let summary = RunSummary {
        scene: runner.scene().name.clone(),
        dimension: runner.scene().dimension,
        sph_particles: sph,
        mpm_particles: mpm,
        grid_nodes: runner.grid_nodes(),
        active_effects: runner.active_effects(),
        dt: runner.dt(),
        start,
        end: runner.report(),
        wall_s: wall,
        stages: runner.stage_times(),
        particle_steps_per_s: taken as f64 * runner.particle_count() as f64 / wall.max(1e-9),
        files,
    };
    write_json(&out.join("summary.json"), &summary)?;
    Ok(summary)
}

/// The folder a scene's results go to by default: `out/<scene name>`.
pub fn default_out(runner: &dyn Runner) -> PathBuf {
    PathBuf::from("out").join(&runner.scene().name)
}
