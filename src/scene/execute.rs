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
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// What a run wrote and measured.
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
    /// The step this run started from (0, or a checkpoint's step).
    pub resumed_from: u64,
    /// The state at the start.
    pub start: StepReport,
    /// The state at the end (the last finite one if the run failed).
    pub end: StepReport,
    /// Why the run stopped before the scene's end, if it did: the error, or
    /// the step it was asked to stop at.
    pub stopped: Option<String>,
    /// Wall time (s).
    pub wall_s: f64,
    /// Particle steps per second.
    pub particle_steps_per_s: f64,
    /// Wall time of each stage of the steps (s), in the order they first
    /// ran: the rate evaluations' stages and the integrator's own work; the
    /// rest of the wall time is output.
    pub stages: Vec<(String, f64)>,
    /// What the band correction's solve achieved (couplings with a band
    /// correction): its largest scaled misfit `residual_after` is round-off
    /// when every condition is met, and above [`BAND_MISFIT_WARNING`] the
    /// band exerts ghost forces of that relative size.
    pub band: Option<crate::coupling::adjoint::CorrectionReport>,
    /// Files written, relative to the output folder.
    pub files: Vec<String>,
}

/// The band correction's scaled misfit above which a run warns: its
/// conditions are met to round-off (1e-12 or less) wherever they can all
/// be met.
pub const BAND_MISFIT_WARNING: f64 = 1e-6;

/// How a run is driven, beyond what its scene says.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Write `checkpoint.bin` every this many steps (replacing the last one).
    pub checkpoint_every: Option<u64>,
    /// Stop after this step, writing a checkpoint there to resume from.
    pub until_step: Option<u64>,
    /// Continue from the `checkpoint.bin` in the output folder; the frames
    /// written before it stay in the `.pvd` collection.
    pub resume: bool,
    /// Set (by a signal handler) to stop the run after the step under way:
    /// it then writes a checkpoint, the frame of that step and the summary,
    /// and returns [`Error::Interrupted`].
    pub interrupt: Option<Arc<AtomicBool>>,
}

/// The checkpoint file of a scene run: the simulation's state plus what the
/// run had written, and the physics of the scene it belongs to.
#[derive(serde::Serialize, serde::Deserialize)]
struct RunCheckpoint {
    /// [`physics_of`] the scene.
    physics: String,
    frames: Vec<(f64, String)>,
    series: Series,
    sim: crate::checkpoint::Checkpoint,
}

/// The rows of the time series a run writes so far: each probe's (empty
/// for a probe sampled only at the end) and the history's.
#[derive(Clone, Default, serde::Serialize, serde::Deserialize)]
struct Series {
    probes: Vec<Vec<Vec<String>>>,
    history: Vec<Vec<String>>,
}

impl Series {
    /// Append the samples due at this step: those whose interval divides
    /// it, and every one at `last`.
    fn sample(&mut self, r: &dyn Runner, last: bool) {
        let out = &r.scene().output;
        let due = |k: Option<u64>| k.is_some_and(|k| last || r.step().is_multiple_of(k));
        self.probes.resize(out.probe.len(), Vec::new());
        let at = [r.step().to_string(), format!("{:e}", r.time())];
        for (p, rows) in out.probe.iter().zip(&mut self.probes) {
            // A sample is taken once per step, even if asked again at the end.
            let fresh = rows.last().is_none_or(|row| row[0] != at[0]);
            if due(p.every) && fresh {
                rows.extend(r.probe(p).1.into_iter().map(|row| at.iter().cloned().chain(row).collect()));
            }
        }
        let fresh = self.history.last().is_none_or(|row| row[0] != at[0]);
        if due(out.history_every) && fresh {
            let s = r.report();
            let mut row = at.to_vec();
            row.extend(
                [s.kinetic, s.internal].iter().chain(&s.momentum).chain(&s.angular_momentum).map(|v| format!("{v:e}")),
            );
            self.history.push(row);
        }
    }
}

/// The history's CSV header in `d` dimensions.
fn history_header(d: usize) -> Vec<String> {
    let axes = ["x", "y", "z"];
    let mut h: Vec<String> = ["step", "time", "kinetic", "stress_work"].map(String::from).to_vec();
    h.extend((0..d).map(|a| format!("momentum_{}", axes[a])));
    h.extend(match d {
        2 => vec!["angular_momentum_z".to_string()],
        3 => axes.iter().map(|a| format!("angular_momentum_{a}")).collect(),
        _ => vec![],
    });
    h
}

/// What a checkpoint must agree on with the scene that resumes it: all
/// but the name, the run's length and the output, which change no step.
fn physics_of(scene: &super::Scene) -> String {
    let mut s = scene.clone();
    s.name = String::new();
    s.run = super::RunSpec { end_time: None, steps: None };
    s.output = Default::default();
    s.to_toml()
}

/// Name of the checkpoint file in an output folder.
pub const CHECKPOINT: &str = "checkpoint.bin";

/// Run `runner` to the end of its scene, writing into `out`, and calling
/// `progress(step, total)` every few steps.
///
/// If a step goes non-finite, the run stops: the frames written so far
/// stay, the last finite state is written as one more frame
/// (`particles_<step>_last_finite.vtu`) and `summary.json` says what
/// happened; the error (step, particle, field) is returned.
pub fn execute(
    runner: &mut dyn Runner,
    out: &Path,
    options: &RunOptions,
    mut progress: impl FnMut(u64, u64),
) -> Result<RunSummary, Error> {
    if options.checkpoint_every == Some(0) {
        return Err(Error::invalid("--checkpoint-every", "must be at least 1"));
    }
    std::fs::create_dir_all(out).map_err(|source| Error::Io { path: out.to_path_buf(), source })?;
    let total = runner.total_steps();
    let every = runner.scene().output.vtk_every;
    let physics = physics_of(runner.scene());
    let mut frames: Vec<(f64, String)> = Vec::new();
    let mut series = Series::default();
    if !options.resume {
        // A checkpoint left by an earlier run in this folder is not this run's.
        let _ = std::fs::remove_file(out.join(CHECKPOINT));
    }
    if options.resume {
        let path = out.join(CHECKPOINT);
        let cp: RunCheckpoint = crate::checkpoint::read(&path)?;
        if cp.physics != physics {
            return Err(Error::invalid(
                "--resume",
                format!(
                    "{} was written by a scene with other bodies, materials, conditions, effects or numerics than the one given",
                    path.display()
                ),
            ));
        }
        runner.restore(&cp.sim)?;
        frames = cp.frames;
        series = cp.series;
    }
    let start = runner.report();
    progress(runner.step(), total);
    let mut last_frame = None;
    let mut write_frame = |r: &dyn Runner, frames: &mut Vec<(f64, String)>, suffix: &str| -> Result<(), Error> {
        if suffix.is_empty() && last_frame == Some(r.step()) {
            return Ok(());
        }
        let name = format!("particles_{:06}{suffix}.vtu", r.step());
        r.write_vtk(&out.join(&name))?;
        frames.push((r.time(), name));
        last_frame = Some(r.step());
        vtk::write_collection(&out.join("particles.pvd"), frames)
    };
    if every.is_some() && !options.resume {
        write_frame(runner, &mut frames, "")?;
    }
    if !options.resume {
        series.sample(runner, false);
    }
    let intervals: Vec<u64> = {
        let o = &runner.scene().output;
        o.probe.iter().filter_map(|p| p.every).chain(o.history_every).collect()
    };
    let save = |r: &dyn Runner, frames: &[(f64, String)], series: &Series| {
        let cp = RunCheckpoint {
            physics: physics.clone(),
            frames: frames.to_vec(),
            series: series.clone(),
            sim: r.checkpoint(),
        };
        crate::checkpoint::write(&out.join(CHECKPOINT), &cp)
    };
    let interrupted = || options.interrupt.as_ref().is_some_and(|f| f.load(Ordering::Relaxed));
    let t0 = Instant::now();
    // Steps between progress calls: often enough to watch, rarely enough to
    // cost nothing; a chunk never passes the next frame or checkpoint, and
    // is one step when a signal may ask to stop after the step under way.
    let chunk = if options.interrupt.is_some() { 1 } else { (total / 200).max(1) };
    let next = |step: u64, k: Option<u64>| k.map_or(u64::MAX, |k| k - step % k);
    let mut stopped = None;
    // The total is counted again each time: a step that follows the
    // stability limit changes the steps left to the end time.
    let (mut total, mut stop);
    loop {
        total = runner.total_steps();
        stop = options.until_step.map_or(total, |u| u.min(total));
        if runner.step() >= stop {
            break;
        }
        let step = runner.step();
        let sampled = intervals.iter().map(|&k| next(step, Some(k))).min().unwrap_or(u64::MAX);
        let n = chunk.min(next(step, every)).min(next(step, options.checkpoint_every)).min(sampled).min(stop - step);
        if let Err(e) = runner.advance(n) {
            write_frame(runner, &mut frames, "_last_finite")?;
            series.sample(runner, true);
            stopped = Some(e.to_string());
            finish(runner, out, start, &frames, &series, t0, stopped)?;
            return Err(e);
        }
        progress(runner.step(), total);
        let step = runner.step();
        let interrupt = step < total && interrupted();
        series.sample(runner, step == total || step == stop || interrupt);
        // Frames at every k-th step, the last one, the one a run is asked
        // to stop at and the one it is interrupted at.
        if every.is_some_and(|k| step.is_multiple_of(k) || step == total || step == stop || interrupt) {
            write_frame(runner, &mut frames, "")?;
        }
        let at_checkpoint = options.checkpoint_every.is_some_and(|k| step.is_multiple_of(k));
        if step < total && (at_checkpoint || step == stop || interrupt) {
            save(runner, &frames, &series)?;
        }
        if interrupt {
            let e = Error::Interrupted { step, out: out.to_path_buf() };
            finish(runner, out, start, &frames, &series, t0, Some(format!("interrupted: {e}")))?;
            return Err(e);
        }
    }
    if runner.step() < total {
        stopped = Some(format!("asked to stop at step {stop}; resume from {}", out.join(CHECKPOINT).display()));
    }
    finish(runner, out, start, &frames, &series, t0, stopped)
}

/// Write what a run ends with (pictures, probes, `summary.json`).
fn finish(
    runner: &dyn Runner,
    out: &Path,
    start: StepReport,
    frames: &[(f64, String)],
    series: &Series,
    t0: Instant,
    stopped: Option<String>,
) -> Result<RunSummary, Error> {
    let wall = t0.elapsed().as_secs_f64();
    let mut files = Vec::new();
    if !frames.is_empty() {
        files.push("particles.pvd".to_string());
        files.extend(frames.iter().map(|f| f.1.clone()));
    }
    if runner.scene().output.von_mises_png && runner.draw_von_mises(&out.join("von_mises.png"))? {
        files.push("von_mises.png".into());
    }
    for (i, probe) in runner.scene().output.probe.iter().enumerate() {
        let (mut header, mut rows) = runner.probe(probe);
        if probe.every.is_some() {
            header.splice(0..0, ["step".to_string(), "time".to_string()]);
            rows = series.probes.get(i).cloned().unwrap_or_default();
        }
        let name = format!("probe_{}.csv", probe.name);
        let header: Vec<&str> = header.iter().map(String::as_str).collect();
        write_csv(&out.join(&name), &header, &rows)?;
        files.push(name);
    }
    if runner.scene().output.history_every.is_some() {
        let header = history_header(runner.scene().dimension);
        let header: Vec<&str> = header.iter().map(String::as_str).collect();
        write_csv(&out.join("history.csv"), &header, &series.history)?;
        files.push("history.csv".into());
    }
    if out.join(CHECKPOINT).exists() {
        files.push(CHECKPOINT.into());
    }
    let (sph, mpm) = runner.scheme_counts();
    let taken = runner.step() - start.step;
    files.push("summary.json".into());
    let summary = RunSummary {
        scene: runner.scene().name.clone(),
        dimension: runner.scene().dimension,
        sph_particles: sph,
        mpm_particles: mpm,
        grid_nodes: runner.grid_nodes(),
        active_effects: runner.active_effects(),
        dt: runner.dt(),
        resumed_from: start.step,
        start,
        end: runner.report(),
        stopped,
        wall_s: wall,
        stages: runner.stage_times(),
        band: runner.band_report(),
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
