//! Cantilever strips of Sze, Liu & Lo (2004): §3.1 end shear and §3.2 roll-up by an end moment.

use super::reference::{Table, SZE_END_MOMENT, SZE_END_SHEAR};
use super::{load_steps, tight_newton, Row, VerifyError};
use crate::element::section::{Material, ShellSection};
use crate::model::mesh::rectangle;
use crate::model::state::State;
use crate::model::{Model, ModelBuilder};
use crate::solver::Newton;

/// A clamped strip along x (length `l`, width 1, thickness 0.1, E = 1.2e6, ν = 0), nx × 1,
/// loaded at x = l by a total force `force` and a total moment `moment`, split over the two
/// tip nodes. Returns the model and the tip node indices.
pub fn strip(
    l: f64,
    nx: usize,
    force: [f64; 3],
    moment: [f64; 3],
    formulation: crate::element::ElementKind,
) -> Result<(Model, [usize; 2]), VerifyError> {
    let mesh = rectangle(l, 1.0, nx, 1)?;
    let section = ShellSection::new(Material { youngs_modulus: 1.2e6, poisson_ratio: 0.0, density: 0.0 }, 0.1)?;
    let mut b = ModelBuilder::new(mesh, section);
    b.element_kind(formulation);
    for n in b.mesh().nodes_where(|x| x[0].abs() < 1e-12) {
        b.clamp(n)?;
    }
    let tips = b.mesh().nodes_where(|x| (x[0] - l).abs() < 1e-12);
    let tip = [tips[0], tips[1]];
    for &n in &tip {
        b.force(n, force.map(|f| 0.5 * f))?;
        b.moment(n, moment.map(|m| 0.5 * m))?;
    }
    Ok((b.build()?, tip))
}

/// Mean tip displacement (−u, w).
fn tip_displacement(state: &State, tip: &[usize; 2]) -> (f64, f64) {
    let u = 0.5 * (state.displacement[tip[0]][0] + state.displacement[tip[1]][0]);
    let w = 0.5 * (state.displacement[tip[0]][2] + state.displacement[tip[1]][2]);
    (-u, w)
}

/// Walk the table's load fractions with `substeps` Newton steps per 0.25 and record the tip.
fn walk(
    model: &Model,
    tip: &[usize; 2],
    fractions: &[f64],
    substeps: usize,
) -> Result<Vec<(f64, f64, f64)>, VerifyError> {
    let mut newton = Newton::new(model, tight_newton())?;
    let mut state = State::reference(model);
    let mut out = Vec::new();
    let steps = load_steps(substeps * 4);
    newton
        .solve_path(&mut state, &steps, 6, |lambda, s, _| {
            if fractions.iter().any(|f| (f - lambda).abs() < 1e-12) {
                let (u, w) = tip_displacement(s, tip);
                out.push((lambda, u, w));
            }
        })
        .map_err(|(load_factor, report)| VerifyError::NotConverged { load_factor, report: Box::new(report) })?;
    Ok(out)
}

/// §3.1: L = 10, P_max = 4 (PL²/EI = 4); tip −u and w against the reference table, 2 %.
pub fn end_shear(formulation: crate::element::ElementKind) -> Result<Vec<Row>, VerifyError> {
    let t = Table::parse(SZE_END_SHEAR);
    let (model, tip) = strip(10.0, 16, [0.0, 0.0, 4.0], [0.0; 3], formulation)?;
    let fractions: Vec<f64> = (0..t.rows.len()).filter_map(|r| t.value(r, "load_fraction")).collect();
    let got = walk(&model, &tip, &fractions, 4)?;
    let mut rows = Vec::new();
    for (r, &(lambda, u, w)) in got.iter().enumerate() {
        let ru = t.value(r, "minus_u_tip").ok_or_else(|| VerifyError::Reference("minus_u_tip".into()))?;
        let rw = t.value(r, "w_tip").ok_or_else(|| VerifyError::Reference("w_tip".into()))?;
        rows.push(Row::relative(
            "cantilever end shear (Sze 3.1)",
            &format!("tip -u at P/Pmax = {lambda} (16x1)"),
            ru,
            u,
            0.02,
        ));
        rows.push(Row::relative(
            "cantilever end shear (Sze 3.1)",
            &format!("tip w at P/Pmax = {lambda} (16x1)"),
            rw,
            w,
            0.02,
        ));
    }
    Ok(rows)
}

/// Elements along the roll-up strip. Interpolating the director linearly between nodes gives
/// an element turned by θₑ the bending energy 2EI sin²(θₑ/2)/Lₑ, so equilibrium is
/// M = EI sin θₑ / Lₑ instead of EI θₑ / Lₑ: the strip over-rotates by θₑ²/6. At 16 × 1
/// (θₑ = 22.5° at M_max) that is 2.8 % of 2π and the tip misses the closed circle by 2.7 % of L
/// (measured: −u = 11.67 instead of 12); the error falls 4× per mesh doubling (32 × 1: 0.70 %,
/// 48 × 1: 0.33 %, 64 × 1: 0.21 % of L), so 48 × 1 is the coarsest mesh inside 0.5 % of L.
pub const ROLL_UP_NX: usize = 48;

/// The roll-up strip of Sze §3.2: length L = 12, EI (E = 1.2e6, b = 1, h = 0.1), and the
/// moment M_max = 2πEI/L that closes it into a circle.
fn roll_up_strip() -> (f64, f64, f64) {
    let l = 12.0;
    let ei = 1.2e6 * 1.0 * 0.1f64.powi(3) / 12.0;
    (l, ei, 2.0 * std::f64::consts::PI * ei / l)
}

/// How far the tip of the rolled-up strip (M = M_max) misses the closed circle on `nx`
/// elements, as a fraction of L: |L − (−u_tip)| / L (the exact −u is L there).
pub fn roll_up_closing_error(nx: usize, formulation: crate::element::ElementKind) -> Result<f64, VerifyError> {
    let (l, _, m_max) = roll_up_strip();
    let (model, tip) = strip(l, nx, [0.0; 3], [0.0, -m_max, 0.0], formulation)?;
    let got = walk(&model, &tip, &[1.0], 8)?;
    let (_, u, _) = got.last().ok_or_else(|| VerifyError::Reference("the walk did not reach M_max".into()))?;
    Ok((l - u).abs() / l)
}

/// §3.2: L = 12, M_max = 2πEI/L closes the strip into a circle; tip −u and w against the exact
/// elastica −u = L − ρ sin(L/ρ), w = ρ(1 − cos(L/ρ)), ρ = EI/M; error / L ≤ 0.5 %, 48 × 1.
pub fn roll_up(formulation: crate::element::ElementKind) -> Result<Vec<Row>, VerifyError> {
    let t = Table::parse(SZE_END_MOMENT);
    let (l, ei, m_max) = roll_up_strip();
    // A moment about −y bends the strip upward (+z).
    let (model, tip) = strip(l, ROLL_UP_NX, [0.0; 3], [0.0, -m_max, 0.0], formulation)?;
    let fractions: Vec<f64> = (0..t.rows.len()).filter_map(|r| t.value(r, "load_fraction")).collect();
    let got = walk(&model, &tip, &fractions, 8)?;
    let mut rows = Vec::new();
    for &(lambda, u, w) in &got {
        let rho = ei / (lambda * m_max);
        let (eu, ew) = (l - rho * (l / rho).sin(), rho * (1.0 - (l / rho).cos()));
        rows.push(Row::scaled(
            "cantilever roll-up (Sze 3.2)",
            &format!("tip -u at M/Mmax = {lambda} ({ROLL_UP_NX}x1, error / L)"),
            eu,
            u,
            l,
            0.005,
        ));
        rows.push(Row::scaled(
            "cantilever roll-up (Sze 3.2)",
            &format!("tip w at M/Mmax = {lambda} ({ROLL_UP_NX}x1, error / L)"),
            ew,
            w,
            l,
            0.005,
        ));
    }
    // The table's exact columns agree with the closed form (guards the benchmark definition).
    for r in 0..t.rows.len() {
        let lambda = t.value(r, "load_fraction").ok_or_else(|| VerifyError::Reference("load_fraction".into()))?;
        let rho = ei / (lambda * m_max);
        let exact_u = l - rho * (l / rho).sin();
        let tab = t.value(r, "minus_u_tip_exact").ok_or_else(|| VerifyError::Reference("minus_u_tip_exact".into()))?;
        if (exact_u - tab).abs() > 2e-3 {
            return Err(VerifyError::Reference(format!(
                "exact -u {exact_u} differs from the table's {tab} at {lambda}"
            )));
        }
    }
    Ok(rows)
}
