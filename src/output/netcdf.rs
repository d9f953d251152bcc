//! `fields/<case_id>.nc`: NetCDF-3 64-bit-offset files written in pure Rust (netcdf3 crate)
//! that `xarray.open_dataset` reads. Dimensions `node`, `element`, `corner` (4), `component`
//! (3); CF `units` and `long_name` on every variable; the case parameters as global attributes.

use super::{atomic_write, OutputError};
use crate::model::state::State;
use crate::model::Model;
use crate::post::wrinkles::ElementStress;
use netcdf3::{DataSet, FileWriter, Version};
use std::path::Path;

fn enc(path: &Path, e: impl std::fmt::Debug) -> OutputError {
    OutputError::Encode { path: path.to_path_buf(), message: format!("{e:?}") }
}

/// Write the final state of a case.
pub fn write_fields(
    path: &Path,
    model: &Model,
    state: &State,
    stresses: &[ElementStress],
    attributes: &[(&str, String)],
) -> Result<(), OutputError> {
    let nn = model.mesh.n_nodes();
    let ne = model.elements.len();
    let mut ds = DataSet::new();
    let d = |r: Result<(), netcdf3::InvalidDataSet>| r.map_err(|e| enc(path, e));
    d(ds.add_fixed_dim("node", nn))?;
    d(ds.add_fixed_dim("element", ne))?;
    d(ds.add_fixed_dim("corner", 4))?;
    d(ds.add_fixed_dim("component", 3))?;
    let node_vars: [(&str, &str, &str); 6] = [
        ("x", "mm", "reference x coordinate"),
        ("y", "mm", "reference y coordinate"),
        ("z", "mm", "reference z coordinate (imperfection included)"),
        ("u_x", "mm", "displacement along x"),
        ("u_y", "mm", "displacement along y"),
        ("u_z", "mm", "displacement along z (out of plane)"),
    ];
    for (name, units, long) in node_vars {
        d(ds.add_var_f64(name, &["node"]))?;
        d(ds.add_var_attr_string(name, "units", units))?;
        d(ds.add_var_attr_string(name, "long_name", long))?;
    }
    d(ds.add_var_f64("director", &["node", "component"]))?;
    d(ds.add_var_attr_string("director", "units", "1"))?;
    d(ds.add_var_attr_string("director", "long_name", "current unit shell director (x, y, z)"))?;
    d(ds.add_var_i32("connectivity", &["element", "corner"]))?;
    d(ds.add_var_attr_string("connectivity", "units", "1"))?;
    d(ds.add_var_attr_string(
        "connectivity",
        "long_name",
        "0-based node indices, counter-clockwise about the director",
    ))?;
    for (name, long) in [
        ("sigma_1", "larger principal membrane stress (2nd Piola-Kirchhoff, element mean)"),
        ("sigma_2", "smaller principal membrane stress (2nd Piola-Kirchhoff, element mean)"),
    ] {
        d(ds.add_var_f64(name, &["element"]))?;
        d(ds.add_var_attr_string(name, "units", "MPa"))?;
        d(ds.add_var_attr_string(name, "long_name", long))?;
    }
    d(ds.add_var_i32("membrane_state", &["element"]))?;
    d(ds.add_var_attr_string("membrane_state", "units", "1"))?;
    d(ds.add_var_attr_string("membrane_state", "long_name", "0 taut (sigma_2 > 0), 1 wrinkled (sigma_2 <= 0 < sigma_1), 2 slack (sigma_1 <= 0); membrane_tf: by the tension-field law's strain criterion"))?;
    d(ds.add_var_f64("wrinkle_direction", &["element"]))?;
    d(ds.add_var_attr_string("wrinkle_direction", "units", "degree"))?;
    d(ds.add_var_attr_string(
        "wrinkle_direction",
        "long_name",
        "direction of sigma_1 (the tension lines, along which wrinkles run) from the x axis, in (-90, 90]",
    ))?;
    d(ds.add_global_attr_string("Conventions", "CF-1.8"))?;
    d(ds.add_global_attr_string("title", "wrinkle: final state of one case"))?;
    d(ds.add_global_attr_string("source", format!("wrinkle {}", env!("CARGO_PKG_VERSION"))))?;
    for (k, v) in attributes {
        d(ds.add_global_attr_string(k, v))?;
    }
    let col = |k: usize| -> Vec<f64> { model.mesh.nodes.iter().map(|x| x[k]).collect() };
    let disp = |k: usize| -> Vec<f64> { state.displacement.iter().map(|u| u[k]).collect() };
    let director: Vec<f64> = state.triads.iter().flat_map(|t| t.v3).collect();
    let conn: Vec<i32> = model.elements.iter().flat_map(|e| e.nodes().map(|n| n as i32)).collect();
    let (s1, s2): (Vec<f64>, Vec<f64>) = if stresses.len() == ne {
        stresses.iter().map(|s| (s.sigma_1, s.sigma_2)).unzip()
    } else {
        (vec![f64::NAN; ne], vec![f64::NAN; ne])
    };
    let direction: Vec<f64> =
        if stresses.len() == ne { stresses.iter().map(|s| s.direction_deg).collect() } else { vec![f64::NAN; ne] };
    let st: Vec<i32> =
        if stresses.len() == ne { stresses.iter().map(|s| s.state as i32).collect() } else { vec![-1; ne] };
    atomic_write(path, |tmp| {
        let mut w = FileWriter::open(tmp).map_err(|e| enc(tmp, e))?;
        w.set_def(&ds, Version::Offset64Bit, 0).map_err(|e| enc(tmp, e))?;
        let f = |w: &mut FileWriter, name: &str, v: &[f64]| w.write_var_f64(name, v).map_err(|e| enc(tmp, e));
        f(&mut w, "x", &col(0))?;
        f(&mut w, "y", &col(1))?;
        f(&mut w, "z", &col(2))?;
        f(&mut w, "u_x", &disp(0))?;
        f(&mut w, "u_y", &disp(1))?;
        f(&mut w, "u_z", &disp(2))?;
        f(&mut w, "director", &director)?;
        w.write_var_i32("connectivity", &conn).map_err(|e| enc(tmp, e))?;
        f(&mut w, "sigma_1", &s1)?;
        f(&mut w, "sigma_2", &s2)?;
        w.write_var_i32("membrane_state", &st).map_err(|e| enc(tmp, e))?;
        f(&mut w, "wrinkle_direction", &direction)?;
        w.close().map_err(|e| enc(tmp, e))
    })
}

/// Fields read back from a `fields/<case_id>.nc` file.
#[derive(Clone, Debug, PartialEq)]
pub struct Fields {
    /// Reference coordinates per node, mm.
    pub x: Vec<[f64; 3]>,
    /// Displacements per node, mm.
    pub u: Vec<[f64; 3]>,
    /// Element connectivity (0-based).
    pub connectivity: Vec<[usize; 4]>,
    /// Per element: σ₁, σ₂ (MPa), wrinkle direction (degrees; NaN in files written before it
    /// existed), membrane state.
    pub sigma_1: Vec<f64>,
    /// See `sigma_1`.
    pub sigma_2: Vec<f64>,
    /// See `sigma_1`.
    pub wrinkle_direction: Vec<f64>,
    /// See `sigma_1`.
    pub membrane_state: Vec<i32>,
}

/// Read the geometry and displacement fields of a case file.
pub fn read_fields(path: &Path) -> Result<Fields, OutputError> {
    let mut r = netcdf3::FileReader::open(path).map_err(|e| enc(path, e))?;
    let mut f64s = |name: &str| -> Result<Vec<f64>, OutputError> {
        r.read_var(name).map_err(|e| enc(path, e))?.get_f64_into().map_err(|_| enc(path, format!("{name} is not f64")))
    };
    let (x, y, z) = (f64s("x")?, f64s("y")?, f64s("z")?);
    let (ux, uy, uz) = (f64s("u_x")?, f64s("u_y")?, f64s("u_z")?);
    let (sigma_1, sigma_2) = (f64s("sigma_1")?, f64s("sigma_2")?);
    let wrinkle_direction = f64s("wrinkle_direction").unwrap_or_else(|_| vec![f64::NAN; sigma_1.len()]);
    let mut i32s = |name: &str| -> Result<Vec<i32>, OutputError> {
        r.read_var(name).map_err(|e| enc(path, e))?.get_i32_into().map_err(|_| enc(path, format!("{name} is not i32")))
    };
    let conn = i32s("connectivity")?;
    let membrane_state = i32s("membrane_state")?;
    Ok(Fields {
        x: (0..x.len()).map(|i| [x[i], y[i], z[i]]).collect(),
        u: (0..ux.len()).map(|i| [ux[i], uy[i], uz[i]]).collect(),
        connectivity: conn
            .chunks_exact(4)
            .map(|c| [c[0] as usize, c[1] as usize, c[2] as usize, c[3] as usize])
            .collect(),
        sigma_1,
        sigma_2,
        wrinkle_direction,
        membrane_state,
    })
}

/// One value of a per-case variable of `write_ensemble`.
#[derive(Clone, Debug, PartialEq)]
pub enum CaseValue {
    /// A number (NaN for null).
    Number(f64),
    /// A text.
    Text(String),
}

impl CaseValue {
    /// A summary cell as a value (nulls as NaN or "", booleans as 0 / 1).
    pub fn of(cell: &super::parquet::Cell) -> CaseValue {
        use super::parquet::Cell;
        match cell {
            Cell::Str(v) => CaseValue::Text(v.clone().unwrap_or_default()),
            Cell::F64(v) => CaseValue::Number(v.unwrap_or(f64::NAN)),
            Cell::U64(v) => CaseValue::Number(v.map_or(f64::NAN, |x| x as f64)),
            Cell::Bool(v) => CaseValue::Number(v.map_or(f64::NAN, |x| if x { 1.0 } else { 0.0 })),
        }
    }
}

/// A per-case variable of `write_ensemble`: a coordinate along `case` (the parameters) or a
/// data variable (the results).
#[derive(Clone, Debug, PartialEq)]
pub struct CaseColumn {
    /// Variable name (the summary column's).
    pub name: String,
    /// CF units ("1" when dimensionless).
    pub units: String,
    /// A coordinate of every field variable (listed in their `coordinates` attribute).
    pub coordinate: bool,
    /// One value per case.
    pub values: Vec<CaseValue>,
}

impl Fields {
    /// The fields of a state (what `write_fields` stores and `read_fields` returns).
    pub fn of(model: &Model, state: &State, stresses: &[ElementStress]) -> Fields {
        let ne = model.elements.len();
        let have = stresses.len() == ne;
        let per = |g: &dyn Fn(&ElementStress) -> f64| -> Vec<f64> {
            if have {
                stresses.iter().map(g).collect()
            } else {
                vec![f64::NAN; ne]
            }
        };
        Fields {
            x: model.mesh.nodes.clone(),
            u: state.displacement.clone(),
            connectivity: model.elements.iter().map(|e| e.nodes()).collect(),
            sigma_1: per(&|s| s.sigma_1),
            sigma_2: per(&|s| s.sigma_2),
            wrinkle_direction: per(&|s| s.direction_deg),
            membrane_state: if have { stresses.iter().map(|s| s.state as i32).collect() } else { vec![-1; ne] },
        }
    }
}

/// The fields of several cases on one mesh in one file (`fields.nc`): record dimension `case`,
/// the reference x, y and the connectivity once, z, u and the element fields per case, and
/// `columns` along `case`. The cases' field files are read one at a time through `load`, so
/// memory holds one case.
pub fn write_ensemble(
    path: &Path,
    columns: &[CaseColumn],
    cases: usize,
    load: impl FnMut(usize) -> Result<Fields, OutputError>,
) -> Result<(), OutputError> {
    write_records(path, ("case", "final states of the cases of one mesh"), columns, cases, load)
}

/// The levels of one case's load path in one file (`fields/<case_id>.path.nc`): as
/// `write_ensemble`, with record dimension `level`.
pub fn write_path(path: &Path, columns: &[CaseColumn], levels: &[Fields]) -> Result<(), OutputError> {
    write_records(path, ("level", "the states of one case along its load path"), columns, levels.len(), |i| {
        Ok(levels[i].clone())
    })
}

/// Records of fields on one mesh: `record` names the record dimension and the title.
fn write_records(
    path: &Path,
    (record, title): (&str, &str),
    columns: &[CaseColumn],
    cases: usize,
    mut load: impl FnMut(usize) -> Result<Fields, OutputError>,
) -> Result<(), OutputError> {
    let first = load(0)?;
    let (nn, ne) = (first.x.len(), first.connectivity.len());
    let nchar = columns
        .iter()
        .flat_map(|c| c.values.iter())
        .map(|v| match v {
            CaseValue::Text(t) => t.len(),
            CaseValue::Number(_) => 0,
        })
        .max()
        .unwrap_or(0)
        .max(1);
    let mut ds = DataSet::new();
    let d = |r: Result<(), netcdf3::InvalidDataSet>| r.map_err(|e| enc(path, e));
    d(ds.set_unlimited_dim(record, cases))?;
    d(ds.add_fixed_dim("node", nn))?;
    d(ds.add_fixed_dim("element", ne))?;
    d(ds.add_fixed_dim("corner", 4))?;
    d(ds.add_fixed_dim("nchar", nchar))?;
    let coordinates: Vec<&str> = columns.iter().filter(|c| c.coordinate).map(|c| c.name.as_str()).collect();
    let coordinates = coordinates.join(" ");
    for (name, units, long) in [("x", "mm", "reference x coordinate"), ("y", "mm", "reference y coordinate")] {
        d(ds.add_var_f64(name, &["node"]))?;
        d(ds.add_var_attr_string(name, "units", units))?;
        d(ds.add_var_attr_string(name, "long_name", long))?;
    }
    d(ds.add_var_i32("connectivity", &["element", "corner"]))?;
    d(ds.add_var_attr_string(
        "connectivity",
        "long_name",
        "0-based node indices, counter-clockwise about the director",
    ))?;
    let node_vars = [
        ("z", "mm", "reference z coordinate (imperfection included)"),
        ("u_x", "mm", "displacement along x"),
        ("u_y", "mm", "displacement along y"),
        ("u_z", "mm", "displacement along z (out of plane)"),
    ];
    let element_vars = [
        ("sigma_1", "MPa", "larger principal membrane stress (2nd Piola-Kirchhoff, element mean)"),
        ("sigma_2", "MPa", "smaller principal membrane stress (2nd Piola-Kirchhoff, element mean)"),
        ("wrinkle_direction", "degree", "direction of sigma_1 from the x axis, in (-90, 90]"),
    ];
    for (name, units, long) in node_vars {
        d(ds.add_var_f64(name, &[record, "node"]))?;
        d(ds.add_var_attr_string(name, "units", units))?;
        d(ds.add_var_attr_string(name, "long_name", long))?;
        d(ds.add_var_attr_string(name, "coordinates", &coordinates))?;
    }
    for (name, units, long) in element_vars {
        d(ds.add_var_f64(name, &[record, "element"]))?;
        d(ds.add_var_attr_string(name, "units", units))?;
        d(ds.add_var_attr_string(name, "long_name", long))?;
        d(ds.add_var_attr_string(name, "coordinates", &coordinates))?;
    }
    d(ds.add_var_i32("membrane_state", &[record, "element"]))?;
    d(ds.add_var_attr_string("membrane_state", "long_name", "0 taut, 1 wrinkled, 2 slack (as in the per-case files)"))?;
    d(ds.add_var_attr_string("membrane_state", "coordinates", &coordinates))?;
    for c in columns {
        match c.values.first() {
            Some(CaseValue::Text(_)) => {
                d(ds.add_var_u8(&c.name, &[record, "nchar"]))?;
                // CF: xarray decodes the character array to str.
                d(ds.add_var_attr_string(&c.name, "_Encoding", "utf-8"))?;
            }
            _ => d(ds.add_var_f64(&c.name, &[record]))?,
        }
        d(ds.add_var_attr_string(&c.name, "units", &c.units))?;
    }
    d(ds.add_global_attr_string("Conventions", "CF-1.8"))?;
    d(ds.add_global_attr_string("title", format!("wrinkle: {title}")))?;
    d(ds.add_global_attr_string("source", format!("wrinkle {}", env!("CARGO_PKG_VERSION"))))?;
    atomic_write(path, |tmp| {
        let mut w = FileWriter::open(tmp).map_err(|e| enc(tmp, e))?;
        w.set_def(&ds, Version::Offset64Bit, 0).map_err(|e| enc(tmp, e))?;
        let xs: Vec<f64> = first.x.iter().map(|p| p[0]).collect();
        let ys: Vec<f64> = first.x.iter().map(|p| p[1]).collect();
        w.write_var_f64("x", &xs).map_err(|e| enc(tmp, e))?;
        w.write_var_f64("y", &ys).map_err(|e| enc(tmp, e))?;
        let conn: Vec<i32> = first.connectivity.iter().flat_map(|c| c.map(|n| n as i32)).collect();
        w.write_var_i32("connectivity", &conn).map_err(|e| enc(tmp, e))?;
        // The first case was read for the sizes: write it without reading it again.
        let mut fields = Some(first);
        for i in 0..cases {
            let f = match fields.take() {
                Some(f) => f,
                None => load(i)?,
            };
            if f.x.len() != nn || f.connectivity.len() != ne {
                return Err(enc(
                    tmp,
                    format!(
                        "case {i} has {} nodes and {} elements, the first {nn} and {ne}: one file holds one mesh",
                        f.x.len(),
                        f.connectivity.len()
                    ),
                ));
            }
            let rec =
                |w: &mut FileWriter, name: &str, v: &[f64]| w.write_record_f64(name, i, v).map_err(|e| enc(tmp, e));
            rec(&mut w, "z", &f.x.iter().map(|p| p[2]).collect::<Vec<_>>())?;
            for (k, name) in ["u_x", "u_y", "u_z"].iter().enumerate() {
                rec(&mut w, name, &f.u.iter().map(|u| u[k]).collect::<Vec<_>>())?;
            }
            rec(&mut w, "sigma_1", &f.sigma_1)?;
            rec(&mut w, "sigma_2", &f.sigma_2)?;
            rec(&mut w, "wrinkle_direction", &f.wrinkle_direction)?;
            w.write_record_i32("membrane_state", i, &f.membrane_state).map_err(|e| enc(tmp, e))?;
            for c in columns {
                match &c.values[i] {
                    CaseValue::Number(x) => rec(&mut w, &c.name, &[*x])?,
                    CaseValue::Text(t) => {
                        let mut bytes = t.as_bytes().to_vec();
                        bytes.resize(nchar, 0);
                        w.write_record_u8(&c.name, i, &bytes).map_err(|e| enc(tmp, e))?;
                    }
                }
            }
        }
        w.close().map_err(|e| enc(tmp, e))
    })
}
