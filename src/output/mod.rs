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

/// The process id in the name of a temporary file of `temporary_path` (None: not one).
pub fn temporary_owner(name: &str) -> Option<u32> {
    if !name.starts_with('.') {
        return None;
    }
    let (_, pid) = name.rsplit_once(".tmp-")?;
    (!pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit())).then(|| pid.parse().ok()).flatten()
}

/// True for the name of a temporary file of `temporary_path`.
pub fn is_temporary(name: &str) -> bool {
    temporary_owner(name).is_some()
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

/// An I/O error on a file, in words: the file and the operating system's reason.
pub fn io_error(path: &Path, e: &std::io::Error) -> OutputError {
    OutputError::Io { path: path.to_path_buf(), message: e.to_string() }
}

/// Write bytes atomically, the write and its flush to disk checked.
pub fn atomic_write_bytes(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    atomic_write(path, |tmp| {
        use std::io::Write;
        let mut f = std::fs::File::create(tmp).map_err(|e| io_error(tmp, &e))?;
        f.write_all(bytes).map_err(|e| io_error(tmp, &e))?;
        f.sync_all().map_err(|e| io_error(tmp, &e))
    })
}

/// Write text atomically.
pub fn atomic_write_text(path: &Path, text: &str) -> Result<(), OutputError> {
    atomic_write_bytes(path, text.as_bytes())
}
