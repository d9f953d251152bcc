//! The rows a case gives the outputs: its summary row (id, scene, every parameter with a
//! column, the metrics, the schema version) and its load path's rows.

use super::case::LevelResult;
use super::grid::Case;
use crate::output::columns::CaseMetrics;
use crate::output::parquet::{Cell, Record, SCHEMA_VERSION};
use crate::param::{Kind, Value};

/// The summary row of a case: id and scene, every parameter with a column (null where it does
/// not apply to the scene), the metrics, and the schema version.
pub fn summary_record(case: &Case, metrics: &CaseMetrics) -> Record {
    let mut row: Record = vec![("case_id".into(), Cell::Str(Some(case.id.clone())))];
    row.extend(parameter_cells(case));
    row.extend(metrics.cells().into_iter().map(|(k, c)| (k.to_string(), c)));
    row.push(("schema_version".into(), Cell::U64(Some(SCHEMA_VERSION))));
    row
}

/// The numeric metric columns, in summary order, without the sizes of the model and the
/// thread count (what varies from seed to seed and is worth a statistic).
pub fn metric_columns() -> Vec<&'static str> {
    crate::output::columns::statistic_columns()
}

/// The scene and every parameter with a column (null where it does not apply to the scene),
/// as in the summary.
pub fn parameter_cells(case: &Case) -> Record {
    let mut row: Record = vec![("scene".into(), Cell::Str(Some(case.scene.name().into())))];
    for (def, v) in case.params.entries() {
        let Some(column) = def.column else { continue };
        let applies = (def.applies)(case.scene);
        let cell = match (def.kind, v) {
            (Kind::Float, Value::Float(x)) => Cell::F64(applies.then_some(*x)),
            (Kind::UInt, Value::UInt(x)) => Cell::U64(applies.then_some(*x)),
            (Kind::Bool, Value::Bool(x)) => Cell::Bool(applies.then_some(*x)),
            (_, v) => Cell::Str(applies.then(|| v.canonical())),
        };
        row.push((column.into(), cell));
    }
    row
}

/// The rows of `path.parquet` of a case: case id, level (0-based), the level's load in the
/// column of the scene's load parameter (`delta_mm`, `load_N`), and the metric columns.
pub fn path_records(case: &Case, path: &[LevelResult]) -> Vec<Record> {
    let column = crate::scene::load_param(case.scene).column.unwrap_or("load");
    path.iter()
        .enumerate()
        .map(|(k, l)| {
            let mut row: Record = vec![
                ("case_id".into(), Cell::Str(Some(case.id.clone()))),
                ("level".into(), Cell::U64(Some(k as u64))),
                (column.into(), Cell::F64(Some(l.load))),
            ];
            row.extend(l.metrics.cells().into_iter().map(|(k, c)| (k.to_string(), c)));
            row
        })
        .collect()
}
