//! The `mpmsph` command: run a scene file, check one, or (with no arguments)
//! run the embedded default scene, the coupled plate with a hole.

use clap::{Parser, Subcommand};
use mpmsph::cases::validate;
use mpmsph::error::Error;
use mpmsph::scene::{self, Runner, Scene};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// `println!` that ignores a closed standard output (`mpmsph check s | head`):
/// the run goes on and writes its files, instead of panicking.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

/// `print!` as [`say!`] is `println!`.
macro_rules! say_part {
    ($($t:tt)*) => {{
        use std::io::Write;
        let _ = write!(std::io::stdout(), $($t)*);
    }};
}

#[derive(Parser)]
#[command(
    name = "mpmsph",
    version,
    about = "Coupled MPM-SPH for elastic solids. With no command: runs the embedded default scene (the coupled plate with a hole)."
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Output folder of the default scene.
    #[arg(long, global = true)]
    out: Option<PathBuf>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, global = true)]
    threads: Option<usize>,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene file: progress bar, VTK time series, pictures, summary.json.
    Run {
        /// The scene (TOML).
        scene: PathBuf,
        /// Write the full state to `checkpoint.bin` every N steps.
        #[arg(long, value_name = "N")]
        checkpoint_every: Option<u64>,
        /// Stop after step N, with a checkpoint there (continue with --resume).
        #[arg(long, value_name = "N")]
        until_step: Option<u64>,
        /// Continue the run whose output folder (and checkpoint.bin) is DIR;
        /// the result is bit for bit that of a run never stopped.
        #[arg(long, value_name = "DIR")]
        resume: Option<PathBuf>,
    },
    /// Validate a scene file without running it, and print what would run.
    Check {
        /// The scene (TOML).
        scene: PathBuf,
    },
    /// Print the default scene as TOML (scenes/plate_hole.toml at 5
    /// particles per radius), a starting point for your own.
    DefaultScene,
    /// List the validation cases.
    Cases,
    /// A study: `accuracy-cost` runs each case at `--levels` resolutions for a
    /// baseline and each choice changed from it (method, shape function,
    /// kernel, integrator) and writes the error, wall time, particle steps
    /// per second, peak memory and observed orders as CSV, markdown and PNG.
    Study {
        /// The study (`accuracy-cost`).
        study: String,
        /// Cases (bar-compression, wave and biaxial-2d if none); also
        /// plate-hole, named only (level 2 takes a quarter of an hour).
        cases: Vec<String>,
        /// Resolution levels, each halving the cell.
        #[arg(long, default_value_t = 4)]
        levels: usize,
        /// Only these configurations (labels as the study prints them, e.g.
        /// `coupled/gimp/cubic/predictor-corrector`; repeat the flag); all
        /// if none.
        #[arg(long = "config")]
        configs: Vec<String>,
    },
    /// Run validation cases (all if none named) against their analytic
    /// references; prints a pass/fail table, exits non-zero on a failure.
    Validate {
        /// Case names (see `mpmsph cases`).
        cases: Vec<String>,
    },
}

fn main() {
    let cli = Cli::parse();
    if let Err(e) = run(cli) {
        eprintln!("mpmsph: {e}");
        // An interrupted run exits as a program stopped by SIGINT does.
        std::process::exit(if matches!(e, Error::Interrupted { .. }) { 130 } else { 1 });
    }
}

/// A flag the first SIGINT or SIGTERM sets, so that a run stops after the
/// step under way with its checkpoint, last frame and summary; a second
/// signal ends the process at once (exit 128 + signal).
fn interrupt_flag() -> Result<Arc<AtomicBool>, Error> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let flag = Arc::new(AtomicBool::new(false));
    for sig in [SIGINT, SIGTERM] {
        let fail = |e: std::io::Error| Error::invalid("signals", format!("cannot handle signal {sig}: {e}"));
        // Registered first, so it sees the flag as the previous signal left it.
        signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, Arc::clone(&flag)).map_err(fail)?;
        signal_hook::flag::register(sig, Arc::clone(&flag)).map_err(fail)?;
    }
    Ok(flag)
}

/// More worker threads than this many per core only cost memory and time.
const MAX_THREADS_PER_CORE: usize = 8;

fn run(cli: Cli) -> Result<(), Error> {
    if let Some(n) = cli.threads {
        let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
        if n == 0 || n > MAX_THREADS_PER_CORE * cores {
            return Err(Error::invalid(
                "--threads",
                format!(
                    "must lie in 1..={} ({MAX_THREADS_PER_CORE} per core, {cores} cores), got {n}",
                    MAX_THREADS_PER_CORE * cores
                ),
            ));
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| Error::invalid("--threads", e.to_string()))?;
    }
    // The whole command on a worker of the pool: every parallel loop of a
    // step is then started from inside the pool instead of being handed to
    // it from outside, which costs a sleep and a wake-up per loop.
    rayon::scope(move |_| command(cli))
}

fn command(cli: Cli) -> Result<(), Error> {
    match cli.command {
        None => {
            let options = scene::RunOptions { interrupt: Some(interrupt_flag()?), ..Default::default() };
            let s = scene::default_scene();
            let mut r = s.build()?;
            run_scene(&mut *r, cli.out, &options)?;
            default_accuracy(&s, &*r)
        }
        Some(Command::Run { scene, checkpoint_every, until_step, resume }) => {
            let out = match (&resume, cli.out) {
                (Some(r), Some(o)) if *r != o => {
                    return Err(Error::invalid(
                        "--resume",
                        format!("a resumed run writes into its own folder {}, not --out {}", r.display(), o.display()),
                    ));
                }
                (Some(r), _) => Some(r.clone()),
                (None, o) => o,
            };
            let options = scene::RunOptions {
                checkpoint_every,
                until_step,
                resume: resume.is_some(),
                interrupt: Some(interrupt_flag()?),
            };
            let (_, mut runner) = Scene::build_file(&scene)?;
            run_scene(&mut *runner, out, &options)
        }
        Some(Command::Check { scene }) => {
            let (_, r) = Scene::build_file(&scene)?;
            describe(&*r);
            say!("{}: ok", scene.display());
            Ok(())
        }
        Some(Command::DefaultScene) => {
            say_part!("{}", scene::default_scene().to_toml());
            Ok(())
        }
        Some(Command::Cases) => {
            for c in validate::CASES {
                say!("{:<18} {}\n{:<18} full figures: {}", c.name, c.about, "", c.figures);
            }
            Ok(())
        }
        Some(Command::Validate { cases }) => run_validation(&cases),
        Some(Command::Study { study, cases, levels, configs }) => run_study(&study, cases, &configs, levels, cli.out),
    }
}

fn run_study(
    study: &str,
    cases: Vec<String>,
    configs: &[String],
    levels: usize,
    out: Option<PathBuf>,
) -> Result<(), Error> {
    use mpmsph::cases::study;
    if study != "accuracy-cost" {
        return Err(Error::invalid("study", format!("unknown study `{study}` (known: accuracy-cost)")));
    }
    study::report(&cases, configs, levels, &out.unwrap_or_else(|| PathBuf::from("out/accuracy-cost"))).map(|_| ())
}

fn run_validation(names: &[String]) -> Result<(), Error> {
    let cases: Vec<&validate::Case> = if names.is_empty() {
        validate::CASES.iter().collect()
    } else {
        names
            .iter()
            .map(|n| {
                validate::find(n).ok_or_else(|| {
                    let known: Vec<&str> = validate::CASES.iter().map(|c| c.name).collect();
                    Error::invalid("validate", format!("unknown case `{n}` (known: {})", known.join(", ")))
                })
            })
            .collect::<Result<_, _>>()?
    };
    let mut failures = 0;
    for case in cases {
        let t0 = std::time::Instant::now();
        say!("{} — {}", case.name, case.about);
        match (case.run)() {
            Ok(measures) => {
                for m in measures {
                    say!(
                        "  {:<4} {:<70} {:>11.3e}  {}",
                        if m.pass { "pass" } else { "FAIL" },
                        m.quantity,
                        m.value,
                        m.criterion
                    );
                    failures += usize::from(!m.pass);
                }
            }
            Err(e) => {
                say!("  FAIL {e}");
                failures += 1;
            }
        }
        say!("  ({:.1} s)", t0.elapsed().as_secs_f64());
    }
    if failures > 0 {
        return Err(Error::invalid("validate", format!("{failures} check(s) failed")));
    }
    say!("all checks passed");
    Ok(())
}

fn describe(r: &dyn Runner) {
    let s = r.scene();
    let (sph, mpm) = r.scheme_counts();
    let (limit, why) = r.stable_dt();
    say!("scene `{}`, {}-D", s.name, s.dimension);
    say!("  particles: {} ({sph} SPH, {mpm} MPM)", r.particle_count());
    let (origin, dims) = r.grid_layout();
    let list = |v: Vec<String>| v.join(", ");
    say!(
        "  grid: {} nodes ({}), cell {} m, nodes at ({}) + k·cell",
        r.grid_nodes(),
        list(dims.iter().map(|n| n.to_string()).collect()),
        s.grid.cell,
        list(origin.iter().map(|x| format!("{x}")).collect())
    );
    say!("  time step {:.4e} s (stability limit {limit:.4e} s: {why})", r.dt());
    let end = s.run.end_time.unwrap_or(r.total_steps() as f64 * r.dt());
    say!("  steps: {} to t = {end:.4e} s", r.total_steps());
    say!("  active: {}", r.active_effects().join(", "));
    if let Ok(m) = s.memory_estimate() {
        say!("  memory: at most about {:.0} MiB ({})", m.bytes / (1u64 << 20) as f64, m.detail);
    }
}

/// What the default scene's resolution gives: the stress concentration at
/// the hole's edge against Howland's, measured on the final state.
fn default_accuracy(s: &Scene, r: &dyn Runner) -> Result<(), Error> {
    use mpmsph::cases::plate_hole;
    let spec = plate_hole::PlateSpec::of(s)?;
    let mut sim = plate_hole::build(s)?;
    sim.restore(&r.checkpoint())?;
    let m = plate_hole::measure(&sim, &spec);
    say!(
        "accuracy: stress concentration {:.2} against Howland's {:.2}, {:.1} % off at {:.0} particles per hole radius",
        m.scf,
        m.scf_reference,
        100.0 * m.scf_error_rel,
        spec.radius / spec.spacing
    );
    say!("  (it falls with refinement: scenes/plate_hole.toml has 20, see the book's 2-D validation)");
    Ok(())
}

fn run_scene(r: &mut dyn Runner, out: Option<PathBuf>, options: &scene::RunOptions) -> Result<(), Error> {
    describe(r);
    let out = out.unwrap_or_else(|| scene::execute::default_out(r));
    let bar = indicatif::ProgressBar::new(r.total_steps());
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} steps  {msg}  {per_sec}  ETA {eta}")
            .expect("valid progress template"),
    );
    let dt = r.dt();
    let summary = scene::execute(r, &out, options, |step, _| {
        bar.set_position(step);
        bar.set_message(format!("t = {:.3e} s", step as f64 * dt));
    });
    bar.finish_and_clear();
    let summary = summary.inspect_err(|e| {
        if matches!(e, Error::NonFinite { .. } | Error::ParticleOutsideGrid { .. } | Error::TimeStepCollapsed { .. }) {
            eprintln!("the frames written so far and the last finite state are in {}", out.display())
        }
        if matches!(e, Error::Interrupted { .. }) {
            eprintln!("the frames written so far, the summary and the checkpoint are in {}", out.display())
        }
    })?;
    if let Some(why) = &summary.stopped {
        say!("stopped: {why}");
    }
    say!(
        "done: {} steps in {:.1} s ({:.0} ns per particle-step); kinetic energy {:.3e} J, stress work {:.3e} J",
        r.step(),
        summary.wall_s,
        1e9 / summary.particle_steps_per_s.max(1e-30),
        summary.end.kinetic,
        summary.end.internal
    );
    if let Some(band) = &summary.band {
        say!(
            "band correction: {} particles, {} corrected entries, {} conditions met to {:.1e} ({} iterations)",
            band.band,
            band.entries,
            band.constraints,
            band.residual_after,
            band.iterations
        );
        if band.residual_after > scene::execute::BAND_MISFIT_WARNING {
            eprintln!(
                "warning: the band correction could not meet all its conditions (largest scaled misfit {:.1e}, \
                 {:.1e} before it): the coupling band fails the patch test there and a uniform stress exerts \
                 ghost forces on it. A layer thinner than the band (an MPM shell one particle layer thick, a \
                 narrow SPH region) does this; thicken it (book: Couplings, Choosing)",
                band.residual_after, band.residual_before
            );
        }
    }
    say!("time by stage:");
    for (stage, t) in &summary.stages {
        say!("  {stage:<36} {:>8.2} s  {:>5.1} %", t, 100.0 * t / summary.wall_s.max(1e-30));
    }
    let rest = summary.wall_s - summary.stages.iter().map(|s| s.1).sum::<f64>();
    say!("  {:<36} {:>8.2} s  {:>5.1} %", "output and set-up", rest, 100.0 * rest / summary.wall_s.max(1e-30));
    print_files(&out, &summary.files);
    Ok(())
}

fn print_files(out: &Path, files: &[String]) {
    say!("results in {}:", out.display());
    let frames = files.iter().filter(|f| f.ends_with(".vtu")).count();
    for f in files.iter().filter(|f| !f.ends_with(".vtu")) {
        let what = match f.as_str() {
            "particles.pvd" => format!("  (ParaView: open this; {frames} frames)"),
            "von_mises.png" => "  (picture of the final von Mises stress)".into(),
            "summary.json" => "  (figures of the run)".into(),
            f if f.starts_with("probe_") => "  (values along a probe line)".into(),
            "history.csv" => "  (energies and momenta over time)".into(),
            _ => String::new(),
        };
        say!("  {}{what}", out.join(f).display());
    }
}
