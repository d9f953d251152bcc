//! `summary.parquet` and `history.parquet` through polars (zstd-compressed Parquet).

use super::{atomic_write, OutputError};
use crate::study::case::{HistoryOut, SummaryRow};
use polars::prelude::*;
use std::path::Path;

fn encode_err(path: &Path, e: impl std::fmt::Display) -> OutputError {
    OutputError::Encode { path: path.to_path_buf(), message: e.to_string() }
}

/// The summary rows as a data frame (column order: design.md §5.3 first, extensions after).
pub fn summary_frame(rows: &[SummaryRow]) -> PolarsResult<DataFrame> {
    macro_rules! col {
        ($name:literal, $f:expr) => {
            Column::new($name.into(), rows.iter().map($f).collect::<Vec<_>>())
        };
    }
    let cols = vec![
        col!("case_id", |r: &SummaryRow| r.case_id.clone()),
        col!("scene", |r: &SummaryRow| r.scene.clone()),
        col!("method", |r: &SummaryRow| r.method.clone()),
        col!("delta_mm", |r: &SummaryRow| r.delta_mm),
        col!("load_N", |r: &SummaryRow| r.load_N),
        col!("thickness_mm", |r: &SummaryRow| r.thickness_mm),
        col!("seed", |r: &SummaryRow| r.seed),
        col!("amplitude", |r: &SummaryRow| r.amplitude),
        col!("alpha", |r: &SummaryRow| r.alpha),
        col!("beta", |r: &SummaryRow| r.beta),
        col!("nx", |r: &SummaryRow| r.nx),
        col!("ny", |r: &SummaryRow| r.ny),
        col!("n_elements", |r: &SummaryRow| r.n_elements),
        col!("n_dofs", |r: &SummaryRow| r.n_dofs),
        col!("converged", |r: &SummaryRow| r.converged),
        col!("outcome", |r: &SummaryRow| r.outcome.clone()),
        col!("dr_steps", |r: &SummaryRow| r.dr_steps),
        col!("nr_iterations", |r: &SummaryRow| r.nr_iterations),
        col!("residual_evals", |r: &SummaryRow| r.residual_evals),
        col!("factorizations", |r: &SummaryRow| r.factorizations),
        col!("gate_checks", |r: &SummaryRow| r.gate_checks),
        col!("switches", |r: &SummaryRow| r.switches),
        col!("negative_pivots", |r: &SummaryRow| r.negative_pivots),
        col!("residual", |r: &SummaryRow| r.residual),
        col!("wall_s", |r: &SummaryRow| r.wall_s),
        col!("max_abs_w_mm", |r: &SummaryRow| r.max_abs_w_mm),
        col!("wrinkle_count", |r: &SummaryRow| r.wrinkle_count),
        col!("wavelength_mm", |r: &SummaryRow| r.wavelength_mm),
        col!("strain_energy_mJ", |r: &SummaryRow| r.strain_energy_mJ),
        col!("apex_deflection_mm", |r: &SummaryRow| r.apex_deflection_mm),
        col!("wrinkled_fraction", |r: &SummaryRow| r.wrinkled_fraction),
        col!("unstable", |r: &SummaryRow| r.unstable),
        col!("tangent_evals", |r: &SummaryRow| r.tangent_evals),
        col!("threads", |r: &SummaryRow| r.threads),
        col!("line_search", |r: &SummaryRow| r.line_search),
        col!("E_MPa", |r: &SummaryRow| r.E_MPa),
        col!("nu", |r: &SummaryRow| r.nu),
        col!("mode", |r: &SummaryRow| r.mode.clone()),
        col!("antisymmetric_mm", |r: &SummaryRow| r.antisymmetric_mm),
        col!("r_tol_initial", |r: &SummaryRow| r.r_tol_initial),
        col!("u_tol_initial", |r: &SummaryRow| r.u_tol_initial),
        col!("r_tol", |r: &SummaryRow| r.r_tol),
        col!("u_tol", |r: &SummaryRow| r.u_tol),
        col!("nr_max_iter", |r: &SummaryRow| r.nr_max_iter),
        col!("max_steps", |r: &SummaryRow| r.max_steps),
    ];
    DataFrame::new(rows.len(), cols)
}

/// The history rows as a data frame.
pub fn history_frame(rows: &[HistoryOut]) -> PolarsResult<DataFrame> {
    let cols = vec![
        Column::new("case_id".into(), rows.iter().map(|r| r.case_id.clone()).collect::<Vec<_>>()),
        Column::new("step".into(), rows.iter().map(|r| r.step).collect::<Vec<_>>()),
        Column::new("phase".into(), rows.iter().map(|r| r.phase).collect::<Vec<_>>()),
        Column::new("residual".into(), rows.iter().map(|r| r.residual).collect::<Vec<_>>()),
        Column::new("displacement".into(), rows.iter().map(|r| r.displacement).collect::<Vec<_>>()),
        Column::new("kinetic_energy".into(), rows.iter().map(|r| r.kinetic_energy).collect::<Vec<_>>()),
        Column::new("event".into(), rows.iter().map(|r| r.event.clone()).collect::<Vec<_>>()),
    ];
    DataFrame::new(rows.len(), cols)
}

/// Write a frame to Parquet atomically.
pub fn write(path: &Path, df: &mut DataFrame) -> Result<(), OutputError> {
    atomic_write(path, |tmp| {
        let mut file = std::fs::File::create(tmp).map_err(|e| OutputError::Io { path: tmp.to_path_buf(), message: e.to_string() })?;
        ParquetWriter::new(&mut file).with_compression(ParquetCompression::Zstd(None)).finish(df).map_err(|e| encode_err(tmp, e))?;
        file.sync_all().map_err(|e| OutputError::Io { path: tmp.to_path_buf(), message: e.to_string() })
    })
}

/// Read a Parquet file.
pub fn read(path: &Path) -> Result<DataFrame, OutputError> {
    let file = std::fs::File::open(path).map_err(|e| OutputError::Io { path: path.to_path_buf(), message: e.to_string() })?;
    ParquetReader::new(file).finish().map_err(|e| encode_err(path, e))
}

/// Stack frames of the same schema.
pub fn concat(frames: Vec<DataFrame>) -> PolarsResult<Option<DataFrame>> {
    let mut it = frames.into_iter();
    let Some(mut first) = it.next() else { return Ok(None) };
    for f in it {
        first.vstack_mut(&f)?;
    }
    first.rechunk_mut();
    Ok(Some(first))
}
