//! The sheared sheet as a tension field (Mansfield; Wong & Pellegrino 2006, Part II): in the
//! wrinkled centre the stress is uniaxial along tension lines at 45°, σ₁ = E γ/2 with
//! γ = δ/H, so the shear resultant is N_xy = σ₁ t/2 = (1 + ν)/2 · G γ t, against G γ t for a
//! taut flat sheet. The paper's sheet (380 × 128 × 0.025 mm Kapton, δ = 3 mm) on 8 mm
//! elements, solved by Newton; the centre as in `post::tension_lines`.

use super::{Row, VerifyError};
use crate::element::ElementKind;
use crate::post::tension_lines::centre;
use crate::post::wrinkles::element_stresses;
use crate::scene::membrane::Membrane;
use crate::solver::{solve, Method, SolverSettings};

/// The central N_xy and the direction of the tension lines.
pub fn rows(formulation: ElementKind) -> Result<Vec<Row>, VerifyError> {
    let m = Membrane { nx: 48, ny: 16, element_kind: formulation, ..Membrane::shear() };
    let (model, mut state) = m.build()?;
    let report =
        solve(&model, &SolverSettings { method: Method::Newton, ..SolverSettings::default() }, &mut state, 1.0)?;
    let b = "sheared sheet tension field (Mansfield), 48 x 16";
    let c = if report.converged() {
        centre(&model, &element_stresses(&model, &state), [0.5 * m.lx, 0.5 * m.ly], m.lx.min(m.ly))
    } else {
        None
    };
    let (shear, angle) = c.map_or((f64::NAN, f64::NAN), |c| (c.stress[2] * m.thickness, c.direction_deg));
    let g = m.material.youngs_modulus / (2.0 * (1.0 + m.material.poisson_ratio));
    let expect = 0.5 * (1.0 + m.material.poisson_ratio) * g * m.delta / m.ly * m.thickness;
    Ok(vec![
        Row::relative(b, "central N_xy = (1 + nu)/2 G gamma t (N/mm)", expect, shear, 0.02),
        Row::scaled(b, "tension lines at 45 deg (deviation in degrees)", 45.0, angle, 1.0, 1.5),
    ])
}
