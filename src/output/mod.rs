//! Result files: JSON summaries, CSV tables and (with the `cli` feature)
//! PNG plots.
//!
//! Every file is written to a temporary name in the same folder and renamed
//! into place, so an interrupted run never leaves a half-written file behind.

#[cfg(feature = "cli")]
pub mod map;
#[cfg(feature = "cli")]
mod plot;
pub mod vtk;

#[cfg(feature = "cli")]
pub use plot::{Plot, Series, Style};

use crate::error::Error;
use std::path::{Path, PathBuf};

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io { path: path.to_path_buf(), source }
}

/// The temporary name a file is written under before it is renamed into place;
/// it keeps the extension (plot encoders pick the format from it).
pub(crate) fn temp_name(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".tmp-{}-{name}", std::process::id()))
}

/// A file being written under its temporary name: renamed into place by
/// [`TempFile::commit`], removed if dropped before (an error on the way, a
/// full disk), so a failed write leaves neither a partial file nor its
/// temporary.
pub(crate) struct TempFile {
    tmp: PathBuf,
    done: bool,
}

impl TempFile {
    /// The temporary for `path`, its folder created.
    pub(crate) fn new(path: &Path) -> Result<Self, Error> {
        if let Some(dir) = path.parent()
            && !dir.as_os_str().is_empty()
        {
            std::fs::create_dir_all(dir).map_err(io(dir))?;
        }
        Ok(TempFile { tmp: temp_name(path), done: false })
    }

    /// Where to write.
    pub(crate) fn path(&self) -> &Path {
        &self.tmp
    }

    /// Rename the written temporary to `path`.
    pub(crate) fn commit(mut self, path: &Path) -> Result<(), Error> {
        std::fs::rename(&self.tmp, path).map_err(io(path))?;
        self.done = true;
        Ok(())
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// The output folder of an example: the argument after `--out`, or `default`.
pub fn out_dir(default: &str) -> PathBuf {
    let args: Vec<String> = std::env::args().collect();
    match args.iter().position(|a| a == "--out").and_then(|i| args.get(i + 1)) {
        Some(dir) => PathBuf::from(dir),
        None => PathBuf::from(default),
    }
}

/// Write `bytes` to `path` atomically (temporary file, then rename); on
/// failure neither the file nor its temporary is left.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let tmp = TempFile::new(path)?;
    std::fs::write(tmp.path(), bytes).map_err(io(path))?;
    tmp.commit(path)
}

/// Write a value as pretty JSON, atomically.
pub fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<(), Error> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| Error::Io { path: path.to_path_buf(), source: std::io::Error::other(e) })?;
    write_atomic(path, text.as_bytes())
}

/// Write a CSV table (header plus rows of numbers or strings), atomically.
pub fn write_csv(path: &Path, header: &[&str], rows: &[Vec<String>]) -> Result<(), Error> {
    let mut s = header.join(",");
    s.push('\n');
    for r in rows {
        s.push_str(&r.join(","));
        s.push('\n');
    }
    write_atomic(path, s.as_bytes())
}
