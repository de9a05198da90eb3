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
//! rounded on the way. The file frames it with a mark, a format version,
//! its length and a CRC-32, so a truncated, extended or corrupted file is
//! refused instead of resuming a different run.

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

/// The first bytes of every checkpoint file.
pub const MAGIC: &[u8; 8] = b"MPMSPHCP";
/// The checkpoint format this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;
/// Magic, version and payload length.
const HEADER: usize = 8 + 4 + 8;

/// Encode any serde value exactly (postcard) and write it atomically, framed
/// as magic, format version, payload length, payload and the CRC-32 of all
/// that precedes it: [`read`] then refuses a file that is another format,
/// truncated, extended or has any byte changed.
pub fn write<T: Serialize>(path: &Path, value: &T) -> Result<(), Error> {
    let payload = postcard::to_stdvec(value).map_err(|e| bad(path, format!("cannot be encoded: {e}")))?;
    crate::output::write_atomic(path, &frame(&payload))
}

/// The payload framed as [`fn@write`] stores it.
fn frame(payload: &[u8]) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(HEADER + payload.len() + 4);
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    bytes.extend_from_slice(payload);
    let crc = crc32fast::hash(&bytes);
    bytes.extend_from_slice(&crc.to_le_bytes());
    bytes
}

/// The payload of a framed file, or what is wrong with it.
fn unframe(bytes: &[u8]) -> Result<&[u8], String> {
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err("not an mpmsph checkpoint (its first bytes are not the checkpoint mark)".into());
    }
    if bytes.len() < HEADER + 4 {
        return Err(format!("truncated: {} bytes, shorter than a checkpoint's header", bytes.len()));
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if version != FORMAT_VERSION {
        return Err(format!(
            "format version {version}; this mpmsph reads version {FORMAT_VERSION} (resume with the build that wrote it)"
        ));
    }
    let len = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
    let want = (HEADER as u64 + 4).saturating_add(len);
    let have = bytes.len() as u64;
    if have < want {
        return Err(format!("truncated: {have} bytes of {want}"));
    }
    if have > want {
        return Err(format!("{} bytes after its end ({want} bytes): appended to or overwritten", have - want));
    }
    let (body, tail) = bytes.split_at(bytes.len() - 4);
    let stored = u32::from_le_bytes(tail.try_into().expect("4 bytes"));
    let crc = crc32fast::hash(body);
    if crc != stored {
        return Err(format!("corrupted: CRC-32 {crc:08x} of its contents, {stored:08x} stored"));
    }
    Ok(&body[HEADER..])
}

fn bad(path: &Path, reason: String) -> Error {
    Error::Checkpoint { path: path.to_path_buf(), reason }
}

/// Read what [`fn@write`] wrote, refusing a file of another format, a
/// truncated, extended or corrupted one, each with what is wrong.
pub fn read<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, Error> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
    let payload = unframe(&bytes).map_err(|r| bad(path, r))?;
    match postcard::take_from_bytes(payload) {
        Ok((value, [])) => Ok(value),
        Ok((_, rest)) => Err(bad(path, format!("{} bytes left over after its contents", rest.len()))),
        Err(e) => Err(bad(path, format!("its contents do not decode: {e}"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_single_byte_change_truncation_and_extension_is_refused() {
        let dir = std::env::temp_dir().join(format!("mpmsph-cp-{}", std::process::id()));
        let path = dir.join("cp.bin");
        let value: (Vec<f64>, String) = ((0..40).map(|i| i as f64 * 0.37).collect(), "scene".into());
        write(&path, &value).unwrap();
        assert_eq!(read::<(Vec<f64>, String)>(&path).unwrap(), value);
        let good = std::fs::read(&path).unwrap();
        for i in 0..good.len() {
            for flip in [0x01u8, 0x80, 0xff] {
                let mut b = good.clone();
                b[i] ^= flip;
                assert!(unframe(&b).is_err(), "byte {i} xor {flip:#x} accepted");
            }
        }
        for cut in 0..good.len() {
            assert!(unframe(&good[..cut]).is_err(), "cut at {cut} accepted");
        }
        let mut longer = good.clone();
        longer.push(0);
        assert!(unframe(&longer).unwrap_err().contains("after its end"));
        let mut other = good.clone();
        other[8] = 9;
        assert!(unframe(&other).unwrap_err().contains("format version 9"));
        std::fs::remove_dir_all(&dir).ok();
    }
}
