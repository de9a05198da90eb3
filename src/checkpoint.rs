//! Checkpoints: everything that changes during a run, stored exactly, so that
//! a run restored from one continues bit for bit as if it had never stopped.
//!
//! What a checkpoint holds is the [`State`] of every particle, the step, the
//! time and the time step, what the integrator carries between steps (the
//! leapfrog's last acceleration) and each material's history variables. What
//! it does not hold is rebuilt from the scene: the particles' masses and
//! schemes, the grid, and the caches of an adjoint coupling (its shares and
//! band correction), which [`crate::sim::Simulation::restore`] recomputes
//! exactly as the original run did: from the initial state, or, when
//! re-typing has rebuilt them since, from the state they were last rebuilt
//! from, which the checkpoint then holds.
//!
//! The encoding is postcard: f64 values as their 8 bytes, so nothing is
//! rounded on the way.

use crate::error::Error;
use crate::state::State;
use nalgebra::SMatrix;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The time-varying part of a simulation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Dimension of the simulation it came from.
    pub dimension: usize,
    /// Particles.
    pub particles: usize,
    /// Integrator name.
    pub integrator: String,
    /// Completed steps.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Time step (s).
    pub dt: f64,
    /// The particle fields, flattened: position, velocity (D each), density,
    /// stress, strain (D×D each, column-major), stress work.
    pub fields: [Vec<f64>; 6],
    /// What the integrator carries between steps.
    pub integrator_cache: Vec<f64>,
    /// History variables of each body's material, in body order.
    pub histories: Vec<Vec<f64>>,
    /// The fields (as in `fields`) of the state an adjoint coupling's shares
    /// and band correction were last rebuilt from, when re-typing rebuilt
    /// them; `None` when they are still those of the initial state.
    pub coupling_reference: Option<[Vec<f64>; 6]>,
    /// The affine moments Bₚ (D×D each) under the affine transfer; empty
    /// without it.
    pub affine: Vec<f64>,
}

impl Checkpoint {
    /// The fields of `state` in checkpoint form.
    pub fn fields_of<const D: usize>(state: &State<D>) -> [Vec<f64>; 6] {
        [
            flatten(&state.x),
            flatten(&state.v),
            state.density.clone(),
            flatten(&state.stress),
            flatten(&state.strain),
            state.work.clone(),
        ]
    }

    /// Rebuild a state from the fields; refused if the lengths do not fit `D`
    /// and the particle count.
    pub fn state<const D: usize>(&self) -> Result<State<D>, Error> {
        let mut state = self.state_of(&self.fields)?;
        let n = self.affine.len();
        if n != 0 && n != self.particles * D * D {
            return Err(Error::invalid(
                "checkpoint field `affine`",
                format!("{n} numbers for {} particles, 0 or {} expected", self.particles, self.particles * D * D),
            ));
        }
        state.affine = unflatten(&self.affine);
        Ok(state)
    }

    /// The state the adjoint coupling was last rebuilt from, if it was
    /// rebuilt (checked as [`Checkpoint::state`]).
    pub fn coupling_reference<const D: usize>(&self) -> Result<Option<State<D>>, Error> {
        self.coupling_reference.as_ref().map(|f| self.state_of(f)).transpose()
    }

    fn state_of<const D: usize>(&self, fields: &[Vec<f64>; 6]) -> Result<State<D>, Error> {
        let n = self.particles;
        if self.dimension != D {
            return Err(Error::invalid(
                "checkpoint",
                format!("written by a {}-D simulation, not {D}-D", self.dimension),
            ));
        }
        let names = ["x", "v", "density", "stress", "strain", "work"];
        let per = [D, D, 1, D * D, D * D, 1];
        for ((f, name), k) in fields.iter().zip(names).zip(per) {
            if f.len() != n * k {
                return Err(Error::invalid(
                    format!("checkpoint field `{name}`"),
                    format!("{} numbers for {n} particles, {} expected", f.len(), n * k),
                ));
            }
        }
        Ok(State {
            x: unflatten(&fields[0]),
            v: unflatten(&fields[1]),
            density: fields[2].clone(),
            stress: unflatten(&fields[3]),
            strain: unflatten(&fields[4]),
            work: fields[5].clone(),
            affine: Vec::new(),
        })
    }
}

/// Fixed-size vectors or matrices as one list of numbers (column-major).
pub fn flatten<const R: usize, const C: usize>(v: &[SMatrix<f64, R, C>]) -> Vec<f64> {
    v.iter().flat_map(|a| a.iter().copied()).collect()
}

/// The inverse of [`flatten`] (the length must be a multiple of R·C).
pub fn unflatten<const R: usize, const C: usize>(f: &[f64]) -> Vec<SMatrix<f64, R, C>> {
    f.chunks_exact(R * C).map(SMatrix::<f64, R, C>::from_column_slice).collect()
}

/// Encode any serde value exactly (postcard) and write it atomically.
pub fn write<T: Serialize>(path: &Path, value: &T) -> Result<(), Error> {
    let bytes = postcard::to_stdvec(value)
        .map_err(|e| Error::Io { path: path.to_path_buf(), source: std::io::Error::other(e) })?;
    crate::output::write_atomic(path, &bytes)
}

/// Read what [`fn@write`] wrote.
pub fn read<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, Error> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
    postcard::from_bytes(&bytes).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(format!("not a valid checkpoint: {e}")),
    })
}
