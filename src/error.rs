//! The one error type of the library: every variant carries the data a user
//! needs to find the problem (a parameter path, a step and particle, a file).

use std::path::PathBuf;

/// Everything that can go wrong in building or running a simulation.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A parameter is outside its allowed range.
    #[error("invalid parameter `{path}`: {reason}")]
    InvalidParameter {
        /// Where the parameter lives (e.g. `material.poisson`).
        path: String,
        /// What is wrong and what is allowed.
        reason: String,
    },
    /// The requested time step is above the explicit stability limit.
    #[error("time step {dt:.4e} s exceeds the stability limit {limit:.4e} s ({why})")]
    TimeStepTooLarge {
        /// Requested step (s).
        dt: f64,
        /// Largest stable step (s).
        limit: f64,
        /// Length and wave speed the limit was computed from.
        why: String,
    },
    /// The automatic time step fell to where a step no longer advances the
    /// run (zero, non-finite, or lost against the time in round-off).
    #[error(
        "the time step fell to {dt:e} s at step {step}, where it no longer advances the run ({why}): the motion ran away"
    )]
    TimeStepCollapsed {
        /// Step at which it was found.
        step: u64,
        /// The step it fell to (s).
        dt: f64,
        /// Length and wave speed the step came from.
        why: String,
    },
    /// A field became NaN or infinite.
    #[error("non-finite {field} at step {step}, particle {particle} (t = {time:.6e} s)")]
    NonFinite {
        /// Step at which it was found.
        step: u64,
        /// Simulated time (s).
        time: f64,
        /// The particle's global id (the lowest of those that went non-finite).
        particle: usize,
        /// Field name (`x`, `v`, `density`, `stress`, ...).
        field: &'static str,
    },
    /// A material point's shape-function support left the grid.
    #[error("particle {particle} at {position:?} has support outside the grid (step {step})")]
    ParticleOutsideGrid {
        /// Step at which it was found.
        step: u64,
        /// The particle's global id.
        particle: usize,
        /// Its position.
        position: Vec<f64>,
    },
    /// Reading or writing a file failed.
    #[error("i/o error on {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A checkpoint file is not one this build can resume from: another
    /// format, truncated, extended or corrupted.
    #[error("checkpoint {path}: {reason}")]
    Checkpoint {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// The run was interrupted (SIGINT or SIGTERM) and stopped after a
    /// whole step, with its checkpoint written.
    #[error("interrupted after step {step}; resume with --resume {}", out.display())]
    Interrupted {
        /// The last completed step.
        step: u64,
        /// The output folder holding the checkpoint.
        out: PathBuf,
    },
    /// A scene file is malformed or names something impossible.
    #[error("{file}:{line}:{column}: {message}")]
    Scene {
        /// The scene file.
        file: String,
        /// 1-based line (0 if unknown).
        line: usize,
        /// 1-based column (0 if unknown).
        column: usize,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// Drawing a plot failed.
    #[error("plotting {path} failed: {reason}")]
    Plot {
        /// The file.
        path: PathBuf,
        /// The cause.
        reason: String,
    },
}

impl Error {
    /// The same error, a particle found outside the grid placed at `step`
    /// (the model finds it without knowing the step it is on).
    pub fn at_step(self, step: u64) -> Self {
        match self {
            Error::ParticleOutsideGrid { particle, position, .. } => {
                Error::ParticleOutsideGrid { step, particle, position }
            }
            e => e,
        }
    }

    /// Shorthand for [`Error::InvalidParameter`].
    pub fn invalid(path: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::InvalidParameter { path: path.into(), reason: reason.into() }
    }

    /// The same error with a parameter path under `from` moved under `to`
    /// (a model constructor's `material.cohesion` becomes the scene's
    /// `materials.sand.cohesion`); other errors unchanged.
    pub fn rebase(self, from: &str, to: &str) -> Self {
        match self {
            Error::InvalidParameter { path, reason } => {
                let path = match path.strip_prefix(from) {
                    Some(rest) => format!("{to}{rest}"),
                    None => path,
                };
                Error::InvalidParameter { path, reason }
            }
            e => e,
        }
    }
}
