//! Scordelis–Lo roof (MacNeal & Harder 1985), linear.

use super::reference::{Table, MACNEAL_HARDER};
use super::{tight_newton, Row, VerifyError};
use crate::element::section::{Material, ShellSection};
use crate::model::dofs::{UY, UZ};
use crate::model::mesh::cylindrical_panel;
use crate::model::state::State;
use crate::model::ModelBuilder;
use crate::solver::Newton;

/// Quarter model n × n: R = 25, L = 50, h = 0.25, E = 4.32e8, ν = 0, half angle 40°, self
/// weight 90 per unit area; rigid diaphragm at x = 0 (u_y = u_z = 0), symmetry at x = L/2 and
/// at the crown. Returns the downward displacement at the mid-side of the free edge.
pub fn midside_deflection(n: usize, formulation: crate::element::ElementKind) -> Result<f64, VerifyError> {
    let (r, l, phi) = (25.0, 50.0, 40f64.to_radians());
    let mesh = cylindrical_panel(r, l / 2.0, phi, n, n)?;
    let section = ShellSection::new(Material { youngs_modulus: 4.32e8, poisson_ratio: 0.0, density: 0.0 }, 0.25)?;
    let target = [l / 2.0, r * phi.sin(), r * phi.cos()];
    let point = mesh.nearest_node(target);
    let mut b = ModelBuilder::new(mesh, section);
    b.element_kind(formulation);
    for node in b.mesh().nodes_where(|x| x[0].abs() < 1e-9) {
        b.fix(node, &[UY, UZ])?;
    }
    for node in b.mesh().nodes_where(|x| (x[0] - l / 2.0).abs() < 1e-9) {
        b.symmetry(node, [1.0, 0.0, 0.0])?;
    }
    for node in b.mesh().nodes_where(|x| x[1].abs() < 1e-9) {
        b.symmetry(node, [0.0, 1.0, 0.0])?;
    }
    b.surface_load([0.0, 0.0, -90.0])?;
    let model = b.build()?;
    let mut newton = Newton::new(&model, tight_newton())?;
    let mut state = State::reference(&model);
    newton.linear_step(&mut state, 1.0).map_err(|e| VerifyError::Reference(format!("linear solve: {e}")))?;
    Ok(-state.displacement[point][2])
}

/// The roof at 16 × 16 against 0.3024, 2 %.
pub fn scordelis_lo(formulation: crate::element::ElementKind) -> Result<Vec<Row>, VerifyError> {
    let t = Table::parse(MACNEAL_HARDER);
    let r = t.find("scordelis_lo_roof").ok_or_else(|| VerifyError::Reference("scordelis_lo_roof".into()))?;
    let reference = t.value(r, "reference").ok_or_else(|| VerifyError::Reference("reference".into()))?;
    let w = midside_deflection(16, formulation)?;
    Ok(vec![Row::relative(
        "Scordelis-Lo roof (MacNeal-Harder)",
        "vertical displacement, mid-side of free edge (16x16)",
        reference,
        w,
        0.02,
    )])
}
