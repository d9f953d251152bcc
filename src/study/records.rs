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
    // A mesh scene's file and its bytes' hash (what its nx, ny would be elsewhere).
    let mesh = case.mesh_file.as_ref();
    row.push(("mesh_file".into(), Cell::Str(mesh.map(|m| m.file.display().to_string()))));
    row.push(("mesh_hash".into(), Cell::Str(mesh.map(|m| format!("{:016x}", m.hash)))));
    for (def, v) in case.params.entries() {
        let Some(column) = def.column else { continue };
        let applies = (def.applies)(case.scene);
        let cell = match (def.kind, v) {
            (Kind::Float, Value::Float(x)) => Cell::F64(applies.then_some(*x)),
            (Kind::UInt, Value::UInt(x)) => Cell::U64(applies.then_some(*x)),
            (Kind::Bool, Value::Bool(x)) => Cell::Bool(applies.then_some(*x)),
            // A load path as a list (empty: none given).
            (Kind::Levels, Value::Levels(x)) => Cell::F64s(applies.then(|| x.to_vec())),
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

/// Units (CF; None for text) and long name of a summary column: a parameter's from its
/// declaration, a metric's from `output::columns`, the few others' here.
pub fn describe(column: &str, scene: crate::param::SceneKind) -> (Option<String>, String) {
    use crate::output::columns::{ColumnType, METRICS};
    use crate::output::netcdf::cf_units;
    if let Some(def) = crate::study::registry::registry().into_iter().find(|d| d.column == Some(column)) {
        let units = match def.kind {
            Kind::Choice(_) => None,
            // A path's levels are the scene's load.
            Kind::Levels if std::ptr::eq(def, &crate::scene::PATH) => {
                Some(cf_units(crate::scene::load_param(scene).unit))
            }
            _ => Some(cf_units(def.unit)),
        };
        return (units, def.doc.to_string());
    }
    if let Some(c) = METRICS.iter().find(|c| c.name == column) {
        let units = (c.ty != ColumnType::Str && c.ty != ColumnType::Bool).then(|| cf_units(c.unit));
        return (units, c.doc.to_string());
    }
    // A group's statistics of a metric m: m_mean, m_std, m_ci95 in m's units, m_n a count.
    for (suffix, what) in
        [("_mean", "mean"), ("_std", "standard deviation"), ("_ci95", "half-width of the 95 % interval of the mean")]
    {
        if let Some(m) = column.strip_suffix(suffix).filter(|m| METRICS.iter().any(|c| c.name == *m)) {
            let (units, long) = describe(m, scene);
            return (units, format!("{what} over the group's converged cases of: {long}"));
        }
    }
    if let Some(m) = column.strip_suffix("_n").filter(|m| METRICS.iter().any(|c| c.name == *m)) {
        return (Some("1".into()), format!("converged cases of the group with a value of {m}"));
    }
    let (units, long): (Option<&str>, &str) = match column {
        "case_id" => (None, "the case's identifier: its method and a hash of its parameters"),
        "scene" => (None, "the scene"),
        "level" => (Some("1"), "level of the load path, 0-based"),
        "group" => (None, "the cases equal but for the seed: g- and a hash"),
        "state" => (Some("1"), "the equilibrium within the group, 0 the lowest energy"),
        "schema_version" => (Some("1"), "version of the summary's columns"),
        "mesh_file" => (None, "the mesh file of a mesh scene, as given"),
        "mesh_hash" => (None, "FNV-1a hash of the mesh file's bytes, hexadecimal"),
        // history.parquet
        "step" => (Some("1"), "running iteration over the case's levels"),
        "phase" => (None, "kind of iteration: dr, nr, descent, or level (the start of a level)"),
        "residual" => (Some("1"), "residual measure R, the out-of-balance force relative to the load"),
        "displacement" => (Some("1"), "displacement measure U, the last increment relative to the displacement"),
        "kinetic_energy" => (Some("mJ"), "kinetic energy of dynamic relaxation"),
        "event" => (None, "a phase switch (to_<phase>:<reason>) or a level's start (level:<k>:<load>)"),
        // groups.parquet and states.parquet
        "n_cases" => (Some("1"), "cases"),
        "n_converged" => (Some("1"), "converged cases"),
        "n_states" => (Some("1"), "distinct equilibria among the converged cases"),
        "share_stable" => (Some("1"), "share of the cases on a stable equilibrium"),
        "share_unstable" => (Some("1"), "share of the cases on a saddle (converged_unstable)"),
        "share_not_converged" => (Some("1"), "share of the cases that did not converge"),
        "share" => (Some("1"), "share of the group's converged cases in this state"),
        "crest_counts" => (Some("1"), "the crest counts seen in the group's converged cases"),
        "crest_count_cases" => (Some("1"), "converged cases with each of crest_counts"),
        "energy_above_lowest" => (Some("1"), "strain energy above the group's lowest, relative to it"),
        "representative" => (None, "the case of the state with the lowest energy"),
        "seeds" => (Some("1"), "imperfection seeds of the state's cases"),
        _ => (Some("1"), column),
    };
    (units.map(str::to_string), long.to_string())
}

/// File metadata of a table of these columns: `units` and `long_names`, JSON objects from
/// column name to its CF units (text columns have none) and to its description.
pub fn parquet_metadata<'a>(
    columns: impl Iterator<Item = &'a str>,
    scene: crate::param::SceneKind,
) -> Vec<(String, String)> {
    let (mut units, mut long_names) = (Vec::new(), Vec::new());
    for c in columns {
        let (u, long) = describe(c, scene);
        if let Some(u) = u {
            units.push((c.to_string(), u));
        }
        long_names.push((c.to_string(), long));
    }
    use crate::output::parquet::json_object;
    vec![("units".into(), json_object(&units)), ("long_names".into(), json_object(&long_names))]
}

/// Write a study's table with its columns' units and descriptions (`parquet_metadata`).
pub fn write_table(
    path: &std::path::Path,
    df: &mut polars::prelude::DataFrame,
    scene: crate::param::SceneKind,
) -> Result<(), crate::output::OutputError> {
    let metadata = parquet_metadata(df.get_column_names().into_iter().map(|n| n.as_str()), scene);
    crate::output::parquet::write_with(path, df, metadata)
}

/// The NetCDF name of a summary column: its own, but for two. `mode` is `imperfection_mode`
/// (scipy's NetCDF-3 reader keeps global attributes on its file object, whose own `mode` it
/// would overwrite) and `element` is `element_kind` (`element` is the dimension of the faces).
pub fn netcdf_name(column: &str) -> &str {
    match column {
        "mode" => "imperfection_mode",
        "element" => "element_kind",
        other => other,
    }
}

/// A column of records as a NetCDF variable along the record dimension (its type kept:
/// integers and flags as integers, null as the fill value or NaN).
pub fn case_column(
    name: &str,
    cells: &[&Cell],
    coordinate: bool,
    scene: crate::param::SceneKind,
) -> crate::output::netcdf::CaseColumn {
    use crate::output::netcdf::{CaseColumn, Values, INT_FILL};
    let (units, long_name) = describe(name, scene);
    let int = |v: Option<i64>| v.and_then(|x| i32::try_from(x).ok()).unwrap_or(INT_FILL);
    let values = match cells.first() {
        Some(Cell::Str(_)) | None => Values::Text(
            cells
                .iter()
                .map(|c| match c {
                    Cell::Str(s) => s.clone().unwrap_or_default(),
                    _ => String::new(),
                })
                .collect(),
        ),
        // A list (a load path) as its values separated by spaces.
        Some(Cell::F64s(_) | Cell::U64s(_)) => Values::Text(
            cells
                .iter()
                .map(|c| match c {
                    Cell::F64s(Some(v)) => v.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(" "),
                    Cell::U64s(Some(v)) => v.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(" "),
                    _ => String::new(),
                })
                .collect(),
        ),
        Some(Cell::F64(_)) => Values::F64(
            cells
                .iter()
                .map(|c| match c {
                    Cell::F64(v) => v.unwrap_or(f64::NAN),
                    _ => f64::NAN,
                })
                .collect(),
        ),
        Some(Cell::Bool(_)) => Values::I32(
            cells
                .iter()
                .map(|c| match c {
                    Cell::Bool(v) => int(v.map(i64::from)),
                    _ => INT_FILL,
                })
                .collect(),
        ),
        Some(Cell::U64(_)) => {
            let all: Vec<Option<u64>> = cells
                .iter()
                .map(|c| match c {
                    Cell::U64(v) => *v,
                    _ => None,
                })
                .collect();
            if all.iter().flatten().all(|&x| x < i32::MAX as u64) {
                Values::I32(all.iter().map(|v| int(v.map(|x| x as i64))).collect())
            } else {
                Values::F64(all.iter().map(|v| v.map_or(f64::NAN, |x| x as f64)).collect())
            }
        }
    };
    CaseColumn { name: netcdf_name(name).to_string(), units, long_name, coordinate, values }
}

/// A case's parameters as typed global attributes of its NetCDF files (numbers as numbers, a
/// path as a list, a flag as 0 or 1), the parameters that do not apply to its scene left out,
/// and the case's id, scene, mesh file and outcome, under their `netcdf_name`s.
pub fn netcdf_attributes(case: &Case, outcome: &str) -> Vec<(String, crate::output::netcdf::Attr)> {
    use crate::output::netcdf::Attr;
    let mut attrs = vec![
        ("case_id".to_string(), Attr::Text(case.id.clone())),
        ("scene".to_string(), Attr::Text(case.scene.name().into())),
    ];
    if let Some(m) = &case.mesh_file {
        attrs.push(("mesh_file".into(), Attr::Text(m.file.display().to_string())));
        attrs.push(("mesh_hash".into(), Attr::Text(format!("{:016x}", m.hash))));
    }
    for (def, v) in case.params.entries() {
        let Some(column) = def.column else { continue };
        if !(def.applies)(case.scene) {
            continue;
        }
        let name = netcdf_name(column);
        let value = match v {
            Value::Float(x) => Attr::Floats(vec![*x]),
            Value::UInt(x) => i32::try_from(*x).map_or(Attr::Floats(vec![*x as f64]), Attr::Int),
            Value::Bool(x) => Attr::Int(i32::from(*x)),
            Value::Text(t) => Attr::Text(t.to_string()),
            Value::Levels([]) => continue,
            Value::Levels(l) => Attr::Floats(l.to_vec()),
        };
        attrs.push((name.to_string(), value));
    }
    attrs.push(("outcome".into(), Attr::Text(outcome.to_string())));
    attrs
}
