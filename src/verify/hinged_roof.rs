//! Hinged cylindrical roof under a central point load (Sze, Liu & Lo 2004 §3.8): a shallow
//! shell with a limit point, a minimum and a stable far branch. Quarter model: R = 2540,
//! straight edges 508 long (hinged: translations fixed), curved edges free, half angle 0.1 rad,
//! h = 12.7, E = 3102.75, ν = 0.3; symmetry on x = 0 and y = 0. The model carries a total
//! load of P_max = 3000 (750 on the quarter) at λ = 1.

use super::reference::{Table, SZE_HINGED_ROOF};
use super::VerifyError;
use crate::element::section::{Material, ShellSection};
use crate::model::dofs::{UX, UY, UZ};
use crate::model::mesh::cylindrical_panel;
use crate::model::state::State;
use crate::model::{Model, ModelBuilder};

/// The quarter roof on an n × n mesh and its centre node.
pub fn model(n: usize) -> Result<(Model, usize), VerifyError> {
    let (r, half_length, phi) = (2540.0, 254.0, 0.1);
    let mesh = cylindrical_panel(r, half_length, phi, n, n)?;
    let centre = mesh.nearest_node([0.0, 0.0, r]);
    let section = ShellSection::new(Material { youngs_modulus: 3102.75, poisson_ratio: 0.3, density: 0.0 }, 12.7)?;
    let mut b = ModelBuilder::new(mesh, section);
    let edge_y = r * phi.sin();
    for node in b.mesh().nodes_where(|x| (x[1] - edge_y).abs() < 1e-6) {
        b.fix(node, &[UX, UY, UZ])?;
    }
    for node in b.mesh().nodes_where(|x| x[0].abs() < 1e-9) {
        b.symmetry(node, [1.0, 0.0, 0.0])?;
    }
    for node in b.mesh().nodes_where(|x| x[1].abs() < 1e-9) {
        b.symmetry(node, [0.0, 1.0, 0.0])?;
    }
    b.force(centre, [0.0, 0.0, -750.0])?;
    Ok((b.build()?, centre))
}

/// Downward deflection of the centre, mm.
pub fn centre_deflection(state: &State, centre: usize) -> f64 {
    -state.displacement[centre][UZ]
}

/// The far-branch reference point: (P/P_max, −W_C) of the table's `end` row.
pub fn far_branch_reference() -> Result<(f64, f64), VerifyError> {
    let t = Table::parse(SZE_HINGED_ROOF);
    let row = t
        .rows
        .iter()
        .position(|r| r.get(1).map(String::as_str) == Some("end"))
        .ok_or_else(|| VerifyError::Reference("hinged roof 'end' row".into()))?;
    let lf = t.value(row, "load_fraction").ok_or_else(|| VerifyError::Reference("load_fraction".into()))?;
    let w = t.value(row, "minus_w_center").ok_or_else(|| VerifyError::Reference("minus_w_center".into()))?;
    Ok((lf, w))
}
