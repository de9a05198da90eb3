//! What accuracy costs: `mpmsph study accuracy-cost`. Each case is run at
//! `levels` resolutions (the cell and the spacing halved each time) for a
//! baseline configuration and for each choice changed one at a time from it
//! (method, shape function, kernel, integrator, hourglass control), recording the error against
//! the analytic reference, the wall time, particle steps per second and the
//! peak memory; [`orders`] gives the observed order of convergence.
//!
//! Cases: `bar-compression` (worst interior strain against −σ/E), `wave`
//! (the free bar's first mode after one period, velocity against the
//! initial one: the dispersion error), `biaxial-2d` (strain on the centre
//! lines against the plane-strain value), and, when named, `plate-hole` (the
//! paper's plate with a hole from 5 particles per radius, its stress
//! concentration against Howland's 3.14; each level costs about 8× the one
//! before: seconds, a minute and a half, a quarter of an hour, two hours).

use crate::cases::bar::{self, Loading, Method};
use crate::cases::biaxial::{self, BiaxialSpec};
use crate::cases::plate_hole::{self, Resolution};
use crate::error::Error;
use crate::integrate::IntegratorKind;
use crate::kernel::{CubicSpline, Kernel, WendlandC2};
use crate::math::Dim;
use crate::mpm::VelocityTransfer;
use crate::scene::{InitialVelocitySpec, KernelName, Scene, ShapeFnName, SineSpec, simulation};
use crate::shape::ShapeFn;
use crate::sim::Simulation;
use crate::state::State;
use nalgebra::Const;
use std::time::Instant;

/// The cases of the study when none is named.
pub const CASES: [&str; 3] = ["bar-compression", "wave", "biaxial-2d"];
/// Every case the study knows (the plate only when named: it is dear).
pub const KNOWN: [&str; 4] = ["bar-compression", "wave", "biaxial-2d", "plate-hole"];

/// One configuration: what a user chooses.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Config {
    /// SPH, MPM or coupled.
    pub method: Method,
    /// MPM shape function.
    pub shape: ShapeFnName,
    /// SPH kernel.
    pub kernel: KernelName,
    /// Integrator.
    pub integrator: IntegratorKind,
    /// Hourglass control of SPH pairs, on by default ([`crate::coupling::adjoint::Hourglass::DEFAULT`]);
    /// `false` turns it off.
    pub hourglass: bool,
    /// How material points take their velocity from the grid.
    pub transfer: VelocityTransfer,
}

impl Config {
    /// The baseline: coupled (consistent), GIMP, cubic spline, predictor–corrector.
    pub const BASELINE: Config = Config {
        method: Method::Coupled,
        shape: ShapeFnName::Gimp,
        kernel: KernelName::CubicSpline,
        integrator: IntegratorKind::PredictorCorrector,
        hourglass: true,
        transfer: VelocityTransfer::Flip,
    };

    /// The baseline and each choice changed from it, one at a time.
    pub fn sweep() -> Vec<Config> {
        let b = Self::BASELINE;
        vec![
            b,
            Config { method: Method::Sph, ..b },
            Config { method: Method::Mpm, ..b },
            Config { shape: ShapeFnName::Linear, ..b },
            Config { kernel: KernelName::WendlandC2, ..b },
            Config { integrator: IntegratorKind::Leapfrog, ..b },
            Config { integrator: IntegratorKind::SymplecticEuler, ..b },
            // The one-transfer MPM step (update stress last), the fast choice.
            Config { method: Method::Mpm, integrator: IntegratorKind::SymplecticEuler, ..b },
            Config { hourglass: false, ..b },
            // B-splines: with FLIP in the default step, and with the affine
            // transfer in the one it needs.
            Config { shape: ShapeFnName::QuadraticBspline, ..b },
            Config { shape: ShapeFnName::CubicBspline, ..b },
            Config { method: Method::Mpm, shape: ShapeFnName::QuadraticBspline, ..b },
            Config { method: Method::Mpm, shape: ShapeFnName::CubicBspline, ..b },
            Config {
                method: Method::Mpm,
                shape: ShapeFnName::QuadraticBspline,
                integrator: IntegratorKind::SymplecticEuler,
                transfer: VelocityTransfer::Apic,
                ..b
            },
            Config {
                method: Method::Mpm,
                shape: ShapeFnName::CubicBspline,
                integrator: IntegratorKind::SymplecticEuler,
                transfer: VelocityTransfer::Apic,
                ..b
            },
        ]
    }

    /// A short label: `coupled/gimp/cubic_spline/predictor-corrector`.
    pub fn label(&self) -> String {
        let kernel = match self.kernel {
            KernelName::CubicSpline => "cubic",
            KernelName::WendlandC2 => "wendland-c2",
        };
        let hg = if self.hourglass { "" } else { "-hourglass" };
        let apic = if self.transfer == VelocityTransfer::Apic { "+apic" } else { "" };
        format!("{}/{}/{kernel}/{}{hg}{apic}", self.method.name(), self.shape.name(), self.integrator.name())
    }
}

/// One run of the study.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Row {
    /// Case name.
    pub case: String,
    /// Configuration label ([`Config::label`]).
    pub config: String,
    /// Resolution level (0 the coarsest; each level halves the cell).
    pub level: usize,
    /// Cell width (m).
    pub cell: f64,
    /// Particles.
    pub particles: usize,
    /// Steps taken.
    pub steps: u64,
    /// Error against the analytic reference (relative).
    pub error: f64,
    /// Wall time of the run (s), building excluded.
    pub wall_s: f64,
    /// Particle steps per second.
    pub particle_steps_per_s: f64,
    /// Peak resident memory of the process during the run (MiB; NaN where
    /// the system does not say).
    pub peak_mib: f64,
}

/// The scene of a case at level 0 with a configuration applied.
fn scene(case: &str, c: &Config) -> Result<Scene, Error> {
    let mut s = match case {
        "bar-compression" => bar::compression_scene(c.method, c.integrator, Loading::Traction, 5.0, 0.1)?,
        "wave" => {
            let mut s = bar::compression_scene(c.method, c.integrator, Loading::Traction, 5.0, 0.1)?;
            s.traction.clear();
            s.effects.damping = None;
            // The free–free first mode, v = A cos(πx/L), A = 1e-4 c.
            s.initial_velocity = vec![InitialVelocitySpec {
                select: None,
                velocity: vec![1e-4 * (bar::YOUNG / bar::DENSITY).sqrt()],
                sine: Some(SineSpec { axis: 0, wavenumber: std::f64::consts::PI, phase: 0.5 * std::f64::consts::PI }),
                expression: None,
            }];
            s.run.end_time = Some(2.0 * bar::LENGTH / (bar::YOUNG / bar::DENSITY).sqrt());
            s
        }
        "biaxial-2d" => {
            let spec = BiaxialSpec::paper(0.2);
            let mut s = biaxial::scene(2, &spec, c.integrator, Loading::Traction, 5.0, 0.1)?;
            s.run.end_time = Some(30.0 * biaxial::transit_time(&spec));
            bar::with_method(s, c.method)
        }
        "plate-hole" => bar::with_method(plate_hole::scene(Resolution::Demo), c.method),
        other => return Err(Error::invalid("study case", format!("unknown case `{other}` (known: {KNOWN:?})"))),
    };
    s.numerics.shape_function = c.shape;
    s.numerics.kernel = c.kernel;
    s.numerics.transfer = c.transfer;
    if !c.hourglass {
        s.effects.hourglass = Some(crate::scene::HourglassSpec::Default(false));
    }
    Ok(s)
}

/// Reset the process's peak resident memory (Linux: `/proc/self/clear_refs`).
fn reset_peak() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// Peak resident memory since the last reset (MiB), NaN if unknown.
fn peak_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// Run `sim` to the scene's end and measure the case's error.
fn measure<const D: usize, K: Kernel<D>, S: ShapeFn<D>>(
    case: &str,
    scene: &Scene,
    mut sim: Simulation<D, K, S>,
) -> Result<(usize, u64, f64, f64), Error> {
    let v0: Vec<f64> = sim.state().v.iter().map(|v| v[0]).collect();
    let steps = scene.run.total_steps(sim.dt());
    let t0 = Instant::now();
    sim.run(steps, |_| {})?;
    let wall = t0.elapsed().as_secs_f64();
    let st = sim.state();
    let spacing = scene.bodies[0].spacing;
    let error = match case {
        "bar-compression" => bar::interior_of(&st.x, spacing)
            .iter()
            .map(|&p| (st.strain[p][(0, 0)] / bar::STRAIN_ANALYTIC - 1.0).abs())
            .fold(0.0, f64::max),
        "wave" => {
            // One period later the mode is back where it started.
            let amp = v0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            st.v.iter().zip(&v0).map(|(v, v0)| (v[0] - v0).abs()).fold(0.0, f64::max) / amp
        }
        "plate-hole" => {
            // The plate is 2-D: its state and reference are the D = 2 ones.
            let not_2d = || Error::invalid("study case", "the plate with a hole is 2-D");
            let st2 = (st as &dyn std::any::Any).downcast_ref::<State<2>>().ok_or_else(not_2d)?;
            let reference = (&sim.model.reference as &dyn std::any::Any)
                .downcast_ref::<Vec<crate::math::Vector<2>>>()
                .ok_or_else(not_2d)?;
            let spec = plate_hole::PlateSpec::of(scene)?;
            plate_hole::measure_state(st2, &sim.model.particles.scheme, reference, &spec).scf_error_rel
        }
        _ => {
            let spec = BiaxialSpec::paper(scene.grid.cell);
            let ids = biaxial::centre_lines(&st.x, &spec);
            let eps = biaxial::strain_analytic::<D>();
            ids.iter()
                .flat_map(|&p| (0..D).map(move |d| (p, d)))
                .map(|(p, d)| (st.strain[p][(d, d)] / eps - 1.0).abs())
                .fold(0.0, f64::max)
        }
    };
    Ok((st.len(), steps, error, wall))
}

fn run_dim<const D: usize>(case: &str, scene: &Scene) -> Result<(usize, u64, f64, f64), Error>
where
    Const<D>: Dim<D>,
{
    let shape = scene.numerics.shape_function;
    match scene.numerics.kernel {
        KernelName::CubicSpline => measure(case, scene, simulation::<D, _, _>(scene, CubicSpline, shape)?),
        KernelName::WendlandC2 => measure(case, scene, simulation::<D, _, _>(scene, WendlandC2, shape)?),
    }
}

/// Run one case, configuration and level.
pub fn run(case: &str, config: &Config, level: usize) -> Result<Row, Error> {
    let s = scene(case, config)?.refined(f64::powi(2.0, level as i32));
    reset_peak();
    let (particles, steps, error, wall) = match s.dimension {
        1 => run_dim::<1>(case, &s)?,
        _ => run_dim::<2>(case, &s)?,
    };
    Ok(Row {
        case: case.into(),
        config: config.label(),
        level,
        cell: s.grid.cell,
        particles,
        steps,
        error,
        wall_s: wall,
        particle_steps_per_s: particles as f64 * steps as f64 / wall,
        peak_mib: peak_mib(),
    })
}

/// The configurations of [`Config::sweep`] whose labels are named in
/// `labels` (all of them if it is empty); an unknown label is an error that
/// lists the known ones.
pub fn select(labels: &[String]) -> Result<Vec<Config>, Error> {
    let sweep = Config::sweep();
    if labels.is_empty() {
        return Ok(sweep);
    }
    let known: Vec<String> = sweep.iter().map(Config::label).collect();
    if let Some(l) = labels.iter().find(|l| !known.contains(l)) {
        return Err(Error::invalid("--config", format!("unknown configuration `{l}` (known: {})", known.join(", "))));
    }
    Ok(sweep.into_iter().filter(|c| labels.contains(&c.label())).collect())
}

/// The whole study: every case × `configs` × `levels` levels, calling `each`
/// after every run.
pub fn accuracy_cost(
    cases: &[String],
    configs: &[Config],
    levels: usize,
    mut each: impl FnMut(&Row),
) -> Result<Vec<Row>, Error> {
    let mut rows = Vec::new();
    for case in cases {
        for &config in configs {
            for level in 0..levels {
                let row = run(case, &config, level)?;
                each(&row);
                rows.push(row);
            }
        }
    }
    Ok(rows)
}

/// Observed order of convergence of each case and configuration: the
/// least-squares slope of log(error) against log(cell) over its levels.
pub fn orders(rows: &[Row]) -> Vec<(String, String, f64)> {
    let mut out: Vec<(String, String, f64)> = Vec::new();
    for r in rows {
        if out.iter().any(|(c, k, _)| *c == r.case && *k == r.config) {
            continue;
        }
        let pts: Vec<(f64, f64)> = rows
            .iter()
            .filter(|q| q.case == r.case && q.config == r.config && q.error > 0.0)
            .map(|q| (q.cell.ln(), q.error.ln()))
            .collect();
        let n = pts.len() as f64;
        let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
        let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
        let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
        out.push((r.case.clone(), r.config.clone(), if sxx > 0.0 { sxy / sxx } else { f64::NAN }));
    }
    out
}

/// Write `accuracy_cost.csv`, `accuracy_cost.md` (the runs and the observed
/// orders) and, per case, `<case>_error_vs_time.png` and
/// `<case>_error_vs_cell.png` into `out`; returns the files written.
pub fn write(rows: &[Row], out: &std::path::Path) -> Result<Vec<String>, Error> {
    use crate::output::{Plot, Style, write_atomic, write_csv};
    let mut files = Vec::new();
    let table: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                r.case.clone(),
                r.config.clone(),
                r.level.to_string(),
                format!("{}", r.cell),
                r.particles.to_string(),
                r.steps.to_string(),
                format!("{:e}", r.error),
                format!("{}", r.wall_s),
                format!("{}", r.particle_steps_per_s),
                format!("{}", r.peak_mib),
            ]
        })
        .collect();
    let header = [
        "case",
        "config",
        "level",
        "cell",
        "particles",
        "steps",
        "error",
        "wall_s",
        "particle_steps_per_s",
        "peak_mib",
    ];
    write_csv(&out.join("accuracy_cost.csv"), &header, &table)?;
    files.push("accuracy_cost.csv".to_string());
    let ords = orders(rows);
    let mut md = String::from(
        "| case | configuration | cell (m) | particles | error | wall (s) | particle steps/s | peak (MiB) |\n|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        md.push_str(&format!(
            "| {} | {} | {} | {} | {:.2e} | {:.3} | {:.2e} | {:.0} |\n",
            r.case, r.config, r.cell, r.particles, r.error, r.wall_s, r.particle_steps_per_s, r.peak_mib
        ));
    }
    md.push_str("\n| case | configuration | observed order |\n|---|---|---|\n");
    for (case, config, p) in &ords {
        md.push_str(&format!("| {case} | {config} | {p:.2} |\n"));
    }
    write_atomic(&out.join("accuracy_cost.md"), md.as_bytes())?;
    files.push("accuracy_cost.md".to_string());
    let mut cases: Vec<&str> = rows.iter().map(|r| r.case.as_str()).collect();
    cases.dedup();
    for case in cases {
        let mut vs_time = Plot::new(&format!("{case}: error against wall time"), "log10 wall time (s)", "error");
        let mut vs_cell = Plot::new(&format!("{case}: error against resolution"), "log10 cell (m)", "error");
        vs_time.log_y = true;
        vs_cell.log_y = true;
        for (k, (c, config, p)) in ords.iter().filter(|o| o.0 == case).enumerate() {
            let mine: Vec<&Row> =
                rows.iter().filter(|r| r.case == *c && r.config == *config && r.error > 0.0).collect();
            vs_time = vs_time.with(config, mine.iter().map(|r| (r.wall_s.log10(), r.error)).collect(), Style::Line, k);
            let label = format!("{config} (slope {p:.2})");
            vs_cell = vs_cell.with(&label, mine.iter().map(|r| (r.cell.log10(), r.error)).collect(), Style::Line, k);
        }
        for (plot, name) in [(vs_time, "error_vs_time"), (vs_cell, "error_vs_cell")] {
            let file = format!("{case}_{name}.png");
            plot.draw(&out.join(&file))?;
            files.push(file);
        }
    }
    Ok(files)
}

/// The study as the command and the example run it: check the cases
/// (all of [`CASES`] if none), the configuration labels (all of
/// [`Config::sweep`] if none, see [`select`]) and `levels` (at least 2, for
/// an order) before anything is written, print every run and the observed
/// orders, and [`write()`] the tables and plots into `out`.
pub fn report(cases: &[String], configs: &[String], levels: usize, out: &std::path::Path) -> Result<Vec<Row>, Error> {
    if levels < 2 {
        return Err(Error::invalid(
            "--levels",
            format!("an order of convergence needs at least 2 levels, got {levels}"),
        ));
    }
    let cases: Vec<String> =
        if cases.is_empty() { CASES.iter().map(|c| c.to_string()).collect() } else { cases.to_vec() };
    if let Some(c) = cases.iter().find(|c| !KNOWN.contains(&c.as_str())) {
        return Err(Error::invalid("study case", format!("unknown case `{c}` (known: {KNOWN:?})")));
    }
    let configs = select(configs)?;
    std::fs::create_dir_all(out).map_err(|source| Error::Io { path: out.to_path_buf(), source })?;
    println!(
        "{:<16} {:<48} {:>9} {:>9} {:>10} {:>9} {:>11}",
        "case", "configuration", "cell", "particles", "error", "wall (s)", "p-steps/s"
    );
    let rows = accuracy_cost(&cases, &configs, levels, |r| {
        println!(
            "{:<16} {:<48} {:>9.4} {:>9} {:>10.3e} {:>9.3} {:>11.3e}",
            r.case, r.config, r.cell, r.particles, r.error, r.wall_s, r.particle_steps_per_s
        );
    })?;
    for (case, config, p) in orders(&rows) {
        println!("{case:<16} {config:<48} observed order {p:.2}");
    }
    let files = write(&rows, out)?;
    println!("wrote {} in {}", files.join(", "), out.display());
    Ok(rows)
}
