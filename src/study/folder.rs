//! A study's output folder: its layout, who owns it, and the lock that keeps two runs out of
//! each other's way.
//!
//! ```text
//! study.toml                     resolved study
//! summary.parquet                one row per case (this run's selection)
//! history.parquet                convergence histories
//! report.md, plots/*.png         tables and figures (see `report`)
//! path.parquet                   one row per level of every case with a load path
//! fields/<case_id>.nc            final fields (NetCDF-3, 64-bit offset)
//! fields/<case_id>.path.nc       every level of a load path (record dimension `level`)
//! vtu/                           ParaView files, only with [output] vtu = true
//! cases/<case_id>.summary.parquet, cases/<case_id>.history.parquet, cases/<case_id>.path.parquet
//!                                per-case results; the summary file is written last and marks
//!                                the case complete for --resume
//! .lock                          the process id of the run or merge writing here
//! ```
//!
//! A folder belongs to the study named in its `study.toml`: a run of another study into it is
//! refused unless forced (its summary would be overwritten and its cases left beside). While a
//! run or a merge writes a folder it holds `.lock`; a second one is refused while that process
//! lives, and a lock whose process is gone (a killed run) is taken over. Temporary files
//! (`output::temporary_path`, `.NAME.tmp-PID`) are removed only when their process is gone.

use super::StudyError;
use crate::output::OutputError;
use std::path::{Path, PathBuf};

/// `<folder>/<id><suffix>`: where a case's files are.
fn case_file(out: &Path, folder: &str, id: &str, suffix: &str) -> PathBuf {
    out.join(folder).join(format!("{id}{suffix}"))
}

/// `cases/<id>.summary.parquet`, the case's completion marker.
pub fn summary_file(out: &Path, id: &str) -> PathBuf {
    case_file(out, "cases", id, ".summary.parquet")
}

/// `cases/<id>.history.parquet`.
pub fn history_file(out: &Path, id: &str) -> PathBuf {
    case_file(out, "cases", id, ".history.parquet")
}

/// `cases/<id>.path.parquet`.
pub fn path_file(out: &Path, id: &str) -> PathBuf {
    case_file(out, "cases", id, ".path.parquet")
}

/// `fields/<id>.path.nc`.
pub fn path_fields_file(out: &Path, id: &str) -> PathBuf {
    case_file(out, "fields", id, ".path.nc")
}

/// `fields/<id>.nc`.
pub fn fields_file(out: &Path, id: &str) -> PathBuf {
    case_file(out, "fields", id, ".nc")
}

/// `vtu/<id>.vtu`.
pub fn vtu_file(out: &Path, id: &str) -> PathBuf {
    case_file(out, "vtu", id, ".vtu")
}

/// Whether the process `pid` is alive (Linux: /proc). Elsewhere, without /proc, every other
/// process counts as alive: nothing of another run is removed, and a stale lock names its file.
pub fn process_alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    let proc = Path::new("/proc");
    !proc.join("self").exists() || proc.join(pid.to_string()).exists()
}

/// The lock of an output folder, held while a run or a merge writes it; released on drop.
#[derive(Debug)]
pub struct Lock {
    path: PathBuf,
}

impl Lock {
    /// Take `out/.lock`, or refuse while another live process holds it.
    pub fn take(out: &Path) -> Result<Lock, StudyError> {
        let path = out.join(".lock");
        for _ in 0..2 {
            match std::fs::OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(mut f) => {
                    use std::io::Write;
                    writeln!(f, "{}", std::process::id()).map_err(|e| unwritable(out, e))?;
                    return Ok(Lock { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let holder = std::fs::read_to_string(&path).ok().and_then(|t| t.trim().parse::<u32>().ok());
                    match holder {
                        Some(pid) if process_alive(pid) => {
                            return Err(StudyError::Unwritable {
                                path: out.to_path_buf(),
                                message: format!("another run or merge (process {pid}) is writing here; wait for it, or remove {} if no such process runs", path.display()),
                            })
                        }
                        // Its process is gone (a killed run): take it over.
                        _ => std::fs::remove_file(&path).map_err(|e| unwritable(out, e))?,
                    }
                }
                Err(e) => return Err(unwritable(out, e)),
            }
        }
        Err(StudyError::Unwritable { path: out.to_path_buf(), message: format!("could not take {}", path.display()) })
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

fn unwritable(dir: &Path, e: impl std::fmt::Display) -> StudyError {
    StudyError::Unwritable { path: dir.to_path_buf(), message: e.to_string() }
}

/// The study a folder holds: the `name` of its `study.toml` (None: no study yet).
fn owner(out: &Path) -> Option<String> {
    let text = std::fs::read_to_string(out.join("study.toml")).ok()?;
    let doc: toml::Table = toml::from_str(&text).ok()?;
    doc.get("name").and_then(|v| v.as_str()).map(str::to_string)
}

/// Refuse a folder that holds another study's outputs, unless `force`.
pub fn check_owner(out: &Path, name: &str, force: bool) -> Result<(), StudyError> {
    match owner(out) {
        Some(other) if other != name && !force => Err(StudyError::Unwritable {
            path: out.to_path_buf(),
            message: format!("it holds the outputs of study '{other}', not '{name}': choose another --out, or give --force to write this study there (its summary is replaced, its cases stay beside)"),
        }),
        _ => Ok(()),
    }
}

/// Create the output folders (`vtu/` only when it is to be written) and prove each one
/// writable, before anything is solved; remove the temporary files that a run no longer
/// alive left behind.
pub fn prepare(out: &Path, vtu: bool) -> Result<(), StudyError> {
    let mut dirs = vec![out.to_path_buf(), out.join("fields"), out.join("cases"), out.join("plots")];
    if vtu {
        dirs.push(out.join("vtu"));
    }
    for dir in dirs {
        std::fs::create_dir_all(&dir).map_err(|e| unwritable(&dir, e))?;
        let probe = dir.join(format!(".write-probe-{}", std::process::id()));
        std::fs::write(&probe, b"ok").map_err(|e| unwritable(&dir, e))?;
        let _ = std::fs::remove_file(&probe);
        if let Ok(entries) = std::fs::read_dir(&dir) {
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if crate::output::temporary_owner(&name).is_some_and(|pid| !process_alive(pid)) {
                    let _ = std::fs::remove_file(e.path());
                }
            }
        }
    }
    Ok(())
}

/// Copy a file into place atomically (nothing when it does not exist or is the same file).
pub fn copy(from: &Path, to: &Path) -> Result<(), StudyError> {
    if from.is_file() && from != to {
        crate::output::atomic_write(to, |tmp| {
            std::fs::copy(from, tmp)
                .map(|_| ())
                .map_err(|e| OutputError::Io { path: from.to_path_buf(), message: e.to_string() })
        })?;
    }
    Ok(())
}
