//! ParaView output (issue 12, item 4): `vtu/<case_id>.vtu`, the final state of a case as a VTK
//! XML unstructured grid (ASCII), and `cases.pvd`, a collection of every case's file, which
//! ParaView opens as one series (the case index as its "time"). A case with a load path also
//! writes `vtu/<case_id>/level_<k>.vtu` and `vtu/<case_id>.pvd` (the level index as time, its
//! load in the data set's name).
//!
//! Points are the reference positions; point data `u` (mm, vector: Warp By Vector gives the
//! deformed sheet), `w` (current z, mm) and `director`; cell data `sigma_1`, `sigma_2` (MPa),
//! `membrane_state` (0 taut, 1 wrinkled, 2 slack) and `wrinkle_direction` (degrees from x).
//! Quads are VTK cell type 9.

use super::{atomic_write_text, OutputError};
use crate::model::state::State;
use crate::model::Model;
use crate::post::wrinkles::ElementStress;
use std::fmt::Write as _;
use std::path::Path;

/// VTK's cell type of a four-node quadrilateral.
const VTK_QUAD: u8 = 9;

fn array(out: &mut String, ty: &str, name: &str, components: usize, values: impl Iterator<Item = String>) {
    let _ = write!(out, "        <DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{components}\" format=\"ascii\">\n          ");
    for (i, v) in values.enumerate() {
        if i > 0 {
            out.push(if i % 12 == 0 { '\n' } else { ' ' });
        }
        out.push_str(&v);
    }
    out.push_str("\n        </DataArray>\n");
}

/// Floats in shortest round-trip form; NaN as VTK reads it.
fn f(x: f64) -> String {
    if x.is_finite() {
        format!("{x:?}")
    } else {
        "nan".into()
    }
}

/// Write the final state of a case.
pub fn write_case(path: &Path, model: &Model, state: &State, stresses: &[ElementStress]) -> Result<(), OutputError> {
    let (nn, ne) = (model.mesh.n_nodes(), model.elements.len());
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <UnstructuredGrid>\n");
    let _ = writeln!(s, "    <Piece NumberOfPoints=\"{nn}\" NumberOfCells=\"{ne}\">");
    s.push_str("      <PointData Vectors=\"u\" Scalars=\"w\">\n");
    array(&mut s, "Float64", "u", 3, state.displacement.iter().flat_map(|u| [u[0], u[1], u[2]]).map(f));
    array(&mut s, "Float64", "w", 1, (0..nn).map(|n| f(state.position(model, n)[2])));
    array(&mut s, "Float64", "director", 3, state.triads.iter().flat_map(|t| t.v3).map(f));
    s.push_str("      </PointData>\n      <CellData Scalars=\"membrane_state\">\n");
    let have = stresses.len() == ne;
    let cell = |g: &dyn Fn(&ElementStress) -> f64| -> Vec<String> {
        if have {
            stresses.iter().map(|e| f(g(e))).collect()
        } else {
            vec!["nan".into(); ne]
        }
    };
    array(&mut s, "Float64", "sigma_1", 1, cell(&|e| e.sigma_1).into_iter());
    array(&mut s, "Float64", "sigma_2", 1, cell(&|e| e.sigma_2).into_iter());
    array(
        &mut s,
        "Int32",
        "membrane_state",
        1,
        (0..ne).map(|i| if have { (stresses[i].state as i32).to_string() } else { "-1".into() }),
    );
    array(&mut s, "Float64", "wrinkle_direction", 1, cell(&|e| e.direction_deg).into_iter());
    s.push_str("      </CellData>\n      <Points>\n");
    array(&mut s, "Float64", "reference", 3, model.mesh.nodes.iter().flat_map(|x| *x).map(f));
    s.push_str("      </Points>\n      <Cells>\n");
    array(&mut s, "Int64", "connectivity", 1, model.elements.iter().flat_map(|e| e.nodes()).map(|n| n.to_string()));
    array(&mut s, "Int64", "offsets", 1, (1..=ne).map(|i| (4 * i).to_string()));
    array(&mut s, "UInt8", "types", 1, (0..ne).map(|_| VTK_QUAD.to_string()));
    s.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    atomic_write_text(path, &s)
}

/// Write `cases.pvd`: the files `vtu/<id>.vtu` of `ids` that exist, in order, as one series.
pub fn write_collection(out: &Path, ids: &[String]) -> Result<(), OutputError> {
    let present: Vec<(f64, String, String)> = ids
        .iter()
        .map(|id| (format!("vtu/{id}.vtu"), id))
        .filter(|(rel, _)| out.join(rel).is_file())
        .enumerate()
        .map(|(k, (rel, id))| (k as f64, rel, id.clone()))
        .collect();
    write_pvd(&out.join("cases.pvd"), &present)
}

/// Write a ParaView collection: (timestep, file relative to the .pvd, name) per data set.
pub fn write_pvd(path: &Path, series: &[(f64, String, String)]) -> Result<(), OutputError> {
    let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n  <Collection>\n");
    for (t, rel, name) in series {
        let _ = writeln!(s, "    <DataSet timestep=\"{t}\" group=\"\" part=\"0\" file=\"{rel}\" name=\"{name}\"/>");
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    atomic_write_text(path, &s)
}
