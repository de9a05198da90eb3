//! From a [`Scene`] to a running simulation: the dimension and kernel are
//! chosen at run time and fixed in the types from there on, so the time loop
//! is the same monomorphised code a hand-written program gets; the shape
//! function is a [`ShapeFnName`], one branch per stencil.

use super::build::simulation_hooked;
use super::library::{Hooked, Hooks};
use super::{KernelName, MaterialLibrary, RunSpec, Scene, ShapeFnName};
use crate::error::Error;
use crate::kernel::{CubicSpline, Kernel, WendlandC2};
use crate::math::{Dim, Vector};
use crate::particles::Scheme;
use crate::shape::ShapeFn;
use crate::sim::Simulation;
use nalgebra::Const;
use std::path::Path;

/// Most particles a scene body may have (its bounding box over the spacing):
/// far more than fits in this machine's memory, so a mistyped spacing gets
/// an error instead of an allocation failure.
pub const MAX_PARTICLES: f64 = 2e8;
/// Most grid nodes a scene may have, for the same reason.
pub const MAX_GRID_NODES: f64 = 2e8;

/// A scene's simulation, whatever its dimension, kernel and shape function.
pub trait Runner {
    /// The scene it was built from.
    fn scene(&self) -> &Scene;
    /// Particles in all.
    fn particle_count(&self) -> usize;
    /// Particles advanced by SPH and by MPM.
    fn scheme_counts(&self) -> (usize, usize);
    /// Grid nodes.
    fn grid_nodes(&self) -> usize;
    /// The grid's node 0 (its lowest corner, m) and nodes per axis: node
    /// k = (k₀, k₁, …) lies at origin + k·cell.
    fn grid_layout(&self) -> (Vec<f64>, Vec<usize>);
    /// The time step (s).
    fn dt(&self) -> f64;
    /// The stability limit of the time step now (s), and what sets it.
    fn stable_dt(&self) -> (f64, String);
    /// Simulated time (s).
    fn time(&self) -> f64;
    /// Completed steps.
    fn step(&self) -> u64;
    /// Steps the scene's run asks for in all.
    fn total_steps(&self) -> u64;
    /// The effects that are computed (everything else is not).
    fn active_effects(&self) -> Vec<String>;
    /// Take `n` steps.
    fn advance(&mut self, n: u64) -> Result<(), Error>;
    /// Everything that changes during the run (see [`crate::checkpoint`]).
    fn checkpoint(&self) -> crate::checkpoint::Checkpoint;
    /// Continue from a checkpoint (on a freshly built runner of the same scene).
    fn restore(&mut self, cp: &crate::checkpoint::Checkpoint) -> Result<(), Error>;
    /// Kinetic energy, stress work and momentum now.
    fn report(&self) -> StepReport;
    /// Reorder particle storage at random within each body
    /// ([`crate::sim::Simulation::shuffle`]); the results do not change.
    fn shuffle(&mut self, seed: u64) -> Result<(), Error>;
    /// Write the particles as VTK (XML for `.vtu`).
    fn write_vtk(&self, path: &Path) -> Result<(), Error>;
    /// Draw the von Mises stress of the particles (2-D scenes only; `Ok(false)` otherwise).
    fn draw_von_mises(&self, path: &Path) -> Result<bool, Error>;
    /// Wall time of each stage of the rate evaluations so far (s).
    fn stage_times(&self) -> Vec<(String, f64)>;
    /// What the latest band correction solve achieved, for a coupling that
    /// has one and once it has been solved.
    fn band_report(&self) -> Option<crate::coupling::adjoint::CorrectionReport>;
    /// Sample a probe line now: a CSV header and one row per point.
    fn probe(&self, spec: &super::ProbeSpec) -> (Vec<String>, Vec<Vec<String>>);
}

/// Energies and momentum of a state.
#[derive(Clone, Debug, serde::Serialize)]
pub struct StepReport {
    /// Completed steps.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Kinetic energy (J).
    pub kinetic: f64,
    /// Stress work (J).
    pub internal: f64,
    /// Momentum (kg m/s).
    pub momentum: Vec<f64>,
    /// Angular momentum about the origin (kg m²/s): none in 1-D, J_z in
    /// 2-D, (J_x, J_y, J_z) in 3-D.
    pub angular_momentum: Vec<f64>,
}

struct SceneSim<const D: usize, K: Kernel<D>, S: ShapeFn<D>> {
    scene: Scene,
    sim: Simulation<D, K, S>,
    total: u64,
    /// The step `total` was counted with.
    total_dt: f64,
}

impl<const D: usize, K: Kernel<D>, S: ShapeFn<D>> SceneSim<D, K, S> {
    /// After the step size has followed the stability limit, the steps
    /// still to take to the scene's end time are counted again.
    fn recount(&mut self) {
        if self.sim.dt() != self.total_dt {
            self.total_dt = self.sim.dt();
            if self.scene.run.steps.is_none() {
                let rest = RunSpec { end_time: self.scene.run.end_time.map(|t| t - self.sim.time), steps: None };
                self.total = self.sim.step + rest.total_steps(self.total_dt);
            }
        }
    }
}

pub(super) fn build(scene: &Scene, lib: &impl MaterialLibrary) -> Result<Box<dyn Runner>, Error> {
    let hooks = &Hooked(lib);
    use KernelName::{CubicSpline as C, WendlandC2 as W};
    match (scene.dimension, scene.numerics.kernel) {
        (1, C) => runner_1_cubic(scene, hooks),
        (1, W) => runner_1_wendland(scene, hooks),
        (2, C) => runner_2_cubic(scene, hooks),
        (2, W) => runner_2_wendland(scene, hooks),
        (_, C) => runner_3_cubic(scene, hooks),
        (_, W) => runner_3_wendland(scene, hooks),
    }
}

/// One entry per dimension and kernel, the shape function chosen at run
/// time ([`ShapeFnName`] is one). They are not generic, so the solver
/// behind them is compiled here once: a program calling [`build`] with its
/// own library compiles only the match above and the library's forwarding.
macro_rules! entries {
    ($($name:ident: $d:literal, $k:ident;)*) => {
        $(
            fn $name(scene: &Scene, lib: &dyn Hooks<$d, $k, ShapeFnName>) -> Result<Box<dyn Runner>, Error> {
                let shape = scene.numerics.shape_function;
                Ok(runner(scene, simulation_hooked(scene, $k, shape, lib)?))
            }
        )*
    };
}

entries! {
    runner_1_cubic: 1, CubicSpline;
    runner_1_wendland: 1, WendlandC2;
    runner_2_cubic: 2, CubicSpline;
    runner_2_wendland: 2, WendlandC2;
    runner_3_cubic: 3, CubicSpline;
    runner_3_wendland: 3, WendlandC2;
}

/// A [`Runner`] (for [`super::execute()`]: frames, checkpoints, summary) around
/// a simulation built from `scene` and then changed by the program: a kernel
/// or shape function of its own, effects added ([`Simulation::add_effect`]).
/// The scene is still what its run, output and checkpoints follow.
pub fn runner<const D: usize, K: Kernel<D> + 'static, S: ShapeFn<D> + 'static>(
    scene: &Scene,
    sim: Simulation<D, K, S>,
) -> Box<dyn Runner>
where
    Const<D>: Dim<D>,
{
    let total = scene.run.total_steps(sim.dt());
    Box::new(SceneSim { scene: scene.clone(), total_dt: sim.dt(), sim, total })
}

impl<const D: usize, K: Kernel<D>, S: ShapeFn<D>> Runner for SceneSim<D, K, S>
where
    Const<D>: Dim<D>,
{
    fn scene(&self) -> &Scene {
        &self.scene
    }
    fn particle_count(&self) -> usize {
        self.sim.state().len()
    }
    fn scheme_counts(&self) -> (usize, usize) {
        let p = &self.sim.model.particles;
        (p.count(Scheme::Sph), p.count(Scheme::Mpm))
    }
    fn grid_nodes(&self) -> usize {
        self.sim.model.grid.num_nodes()
    }
    fn grid_layout(&self) -> (Vec<f64>, Vec<usize>) {
        let g = &self.sim.model.grid;
        (g.origin.iter().copied().collect(), g.dims.to_vec())
    }
    fn dt(&self) -> f64 {
        self.sim.dt()
    }
    fn stable_dt(&self) -> (f64, String) {
        self.sim.model.stable_dt(self.sim.state())
    }
    fn time(&self) -> f64 {
        self.sim.time
    }
    fn step(&self) -> u64 {
        self.sim.step
    }
    fn total_steps(&self) -> u64 {
        self.total
    }
    fn active_effects(&self) -> Vec<String> {
        let m = &self.sim.model;
        let mut v = Vec::new();
        let (sph, mpm) = self.scheme_counts();
        if sph > 0 {
            v.push(format!("sph ({} kernel)", m.kernel.name()));
        }
        if mpm > 0 {
            let apic = if m.transfer() == crate::mpm::VelocityTransfer::Apic { ", apic transfer" } else { "" };
            v.push(format!("mpm ({} shape, {} nodal velocities{apic})", m.shape.name(), m.nodal_rule().name()));
        }
        if sph > 0 && mpm > 0 {
            v.push(format!("coupling `{}`", m.coupling_name()));
        }
        if m.viscosity.is_some() {
            v.push("artificial viscosity".into());
        }
        if let Some(bv) = &m.bulk_viscosity {
            v.push(format!("bulk viscosity of material points (C₁ {}, C₂ {})", bv.linear, bv.quadratic));
        }
        if m.artificial_stress.is_some() {
            v.push("artificial stress".into());
        }
        if let Some(h) = &m.hourglass {
            v.push(format!(
                "hourglass control of SPH pairs (coefficient {}, stiffness {})",
                h.coefficient, h.stiffness
            ));
        }
        v.extend(m.effects.iter().map(|e| e.name().to_string()));
        let bcs = &m.bcs;
        for (n, what) in [
            (bcs.tractions.len(), "traction"),
            (bcs.layer_stress.len(), "layer stress"),
            (bcs.velocity.len(), "particle velocity"),
            (bcs.viscous.len(), "viscous boundary"),
            (m.node_bcs.len(), "node velocity"),
        ] {
            if n > 0 {
                v.push(format!("{what} ×{n}"));
            }
        }
        v
    }
    fn advance(&mut self, n: u64) -> Result<(), Error> {
        // The last step of a run to an end time ends on it.
        let end = self.scene.run.end_time.filter(|_| self.scene.run.steps.is_none());
        for _ in 0..n {
            let last = self.sim.step + 1 >= self.total;
            let res = match end {
                Some(t) if last && t > self.sim.time && t - self.sim.time < self.sim.dt() => self.sim.advance_to(t),
                _ => self.sim.advance(),
            };
            self.recount();
            res?;
        }
        Ok(())
    }
    fn checkpoint(&self) -> crate::checkpoint::Checkpoint {
        self.sim.checkpoint()
    }
    fn restore(&mut self, cp: &crate::checkpoint::Checkpoint) -> Result<(), Error> {
        self.sim.restore(cp)?;
        self.recount();
        Ok(())
    }
    fn report(&self) -> StepReport {
        let d = self.sim.diagnostics();
        StepReport {
            step: self.sim.step,
            time: self.sim.time,
            kinetic: d.kinetic,
            internal: d.internal,
            momentum: d.momentum.iter().copied().collect(),
            angular_momentum: match D {
                2 => vec![d.angular_momentum[(0, 1)]],
                3 => vec![d.angular_momentum[(1, 2)], d.angular_momentum[(2, 0)], d.angular_momentum[(0, 1)]],
                _ => Vec::new(),
            },
        }
    }
    fn shuffle(&mut self, seed: u64) -> Result<(), Error> {
        self.sim.shuffle(seed)
    }
    fn write_vtk(&self, path: &Path) -> Result<(), Error> {
        crate::output::vtk::write_particles(path, &self.sim)
    }
    fn probe(&self, spec: &super::ProbeSpec) -> (Vec<String>, Vec<Vec<String>>) {
        let (st, particles) = (self.sim.state(), &self.sim.model.particles);
        let fields: Vec<super::ProbeField> =
            spec.fields.iter().map(|f| super::ProbeField::parse(f, D).expect("validated probe field")).collect();
        let vm = fields.contains(&super::ProbeField::VonMises).then(|| self.sim.model.von_mises(st));
        let from = Vector::<D>::from_column_slice(&spec.from);
        let to = Vector::<D>::from_column_slice(&spec.to);
        let axes = ["x", "y", "z"];
        let mut header = vec!["s".to_string()];
        header.extend((0..D).map(|d| axes[d].to_string()));
        header.extend(["particle".to_string(), "distance".to_string()]);
        header.extend(spec.fields.iter().cloned());
        let rows = (0..spec.points)
            .map(|k| {
                let s = k as f64 / (spec.points - 1) as f64;
                let x = from + (to - from) * s;
                // Nearest particle (the lowest id of a tie): a linear scan,
                // once per point at the end of a run.
                let (p, dist) = particles
                    .in_id_order()
                    .map(|p| (p, (st.x[p] - x).norm()))
                    .fold((0, f64::INFINITY), |b, c| if c.1 < b.1 { c } else { b });
                let mut row = vec![format!("{:.6e}", s * (to - from).norm())];
                row.extend((0..D).map(|d| format!("{:.6e}", x[d])));
                row.extend([particles.ids()[p].to_string(), format!("{dist:.3e}")]);
                row.extend(fields.iter().map(|f| {
                    let v = match *f {
                        super::ProbeField::Stress(i, j) => st.stress[p][(i, j)],
                        super::ProbeField::Strain(i, j) => st.strain[p][(i, j)],
                        super::ProbeField::Velocity(i) => st.v[p][i],
                        super::ProbeField::Displacement(i) => st.x[p][i] - self.sim.model.reference[p][i],
                        super::ProbeField::VonMises => vm.as_ref().expect("computed above")[p],
                        super::ProbeField::Density => st.density[p],
                        super::ProbeField::Scheme => match particles.scheme[p] {
                            Scheme::Sph => 0.0,
                            Scheme::Mpm => 1.0,
                        },
                    };
                    format!("{v:.9e}")
                }));
                row
            })
            .collect();
        (header, rows)
    }
    fn stage_times(&self) -> Vec<(String, f64)> {
        self.sim.model.stage_times().totals().iter().map(|(n, t)| (n.to_string(), *t)).collect()
    }
    fn band_report(&self) -> Option<crate::coupling::adjoint::CorrectionReport> {
        self.sim.model.band_report()
    }
    #[cfg(feature = "cli")]
    fn draw_von_mises(&self, path: &Path) -> Result<bool, Error> {
        crate::output::map::draw_von_mises(path, &self.scene.name, &self.sim)
    }
    #[cfg(not(feature = "cli"))]
    fn draw_von_mises(&self, _path: &Path) -> Result<bool, Error> {
        Ok(false)
    }
}
