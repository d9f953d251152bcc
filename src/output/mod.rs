//! Outputs (design.md §5.3): Parquet summaries and histories, NetCDF fields; every file is
//! written to a temporary name in the same folder and renamed, so a killed run leaves only
//! whole files.

pub mod charts;
pub mod columns;
pub mod netcdf;
pub mod parquet;
pub mod vtu;

use std::path::{Path, PathBuf};

/// An output that could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// File-system error.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// Encoder error (Parquet or NetCDF).
    #[error("{path}: {message}")]
    Encode {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

/// The temporary sibling a file is written to before it is renamed into place.
pub fn temporary_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// True for the name of a temporary file of `temporary_path` (a killed run's leftover).
pub fn is_temporary(name: &str) -> bool {
    name.starts_with('.')
        && name.rsplit_once(".tmp-").is_some_and(|(_, pid)| !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()))
}

/// Write a file atomically: `write` fills the temporary path, which is then renamed.
pub fn atomic_write(path: &Path, write: impl FnOnce(&Path) -> Result<(), OutputError>) -> Result<(), OutputError> {
    let tmp = temporary_path(path);
    let result = write(&tmp).and_then(|()| {
        std::fs::rename(&tmp, path).map_err(|e| OutputError::Io { path: path.to_path_buf(), message: e.to_string() })
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Write text atomically.
pub fn atomic_write_text(path: &Path, text: &str) -> Result<(), OutputError> {
    atomic_write(path, |tmp| {
        std::fs::write(tmp, text).map_err(|e| OutputError::Io { path: tmp.to_path_buf(), message: e.to_string() })
    })
}
