//! Running one case: build the scene, solve, measure; the rows that go into the outputs.

use super::grid::{Case, SceneKind};
use crate::model::section::Material;
use crate::model::state::State;
use crate::model::{Model, ModelError};
use crate::post::wrinkles::{count_and_wavelength, element_stresses, section_profile, wrinkled_fraction, ElementStress, SectionLine};
use crate::scene::membrane::{Loading, Membrane, KAPTON};
use crate::scene::toggle::Toggle;
use crate::solver::{solve, FactorError, SolveReport};

/// One row of `summary.parquet` (design.md §5.3). Units in the field names; a metric that does
/// not apply to the scene is `None` (null), not zero.
#[derive(Clone, Debug, PartialEq)]
#[allow(non_snake_case)]
pub struct SummaryRow {
    /// Stable case id.
    pub case_id: String,
    /// Scene name.
    pub scene: String,
    /// Method name.
    pub method: String,
    /// Prescribed edge displacement δ, mm (membranes).
    pub delta_mm: Option<f64>,
    /// Apex load P, N (toggle).
    pub load_N: Option<f64>,
    /// Thickness, mm.
    pub thickness_mm: f64,
    /// Young's modulus, MPa.
    pub E_MPa: f64,
    /// Poisson's ratio.
    pub nu: f64,
    /// Imperfection seed.
    pub seed: u64,
    /// Imperfection amplitude / thickness.
    pub amplitude: f64,
    /// Imperfection mode.
    pub mode: String,
    /// Toggle antisymmetric imperfection, mm.
    pub antisymmetric_mm: Option<f64>,
    /// Hybrid α.
    pub alpha: f64,
    /// Hybrid β.
    pub beta: f64,
    /// Hybrid initial R_tol.
    pub r_tol_initial: f64,
    /// Hybrid initial U_tol.
    pub u_tol_initial: f64,
    /// Final R tolerance.
    pub r_tol: f64,
    /// Final U tolerance.
    pub u_tol: f64,
    /// Newton iteration cap.
    pub nr_max_iter: u64,
    /// DR step budget.
    pub max_steps: u64,
    /// Elements along x (toggle: per member).
    pub nx: u64,
    /// Elements along y.
    pub ny: u64,
    /// Number of elements.
    pub n_elements: u64,
    /// Number of free DOFs.
    pub n_dofs: u64,
    /// Converged to the final tolerances.
    pub converged: bool,
    /// Outcome name (converged, converged_unstable, step_budget, iteration_cap, diverged,
    /// factorization_failed, setup_failed).
    pub outcome: String,
    /// Converged but the final tangent has negative pivots.
    pub unstable: Option<bool>,
    /// DR steps.
    pub dr_steps: u64,
    /// Newton iterations.
    pub nr_iterations: u64,
    /// Internal-force evaluations.
    pub residual_evals: u64,
    /// Tangent assemblies.
    pub tangent_evals: u64,
    /// Hybrid: energy line search in the Newton phases.
    pub line_search: bool,
    /// Threads that evaluated elements inside this case (`--threads-per-case`); `wall_s` is
    /// measured with them.
    pub threads: u64,
    /// LDLᵀ factorizations.
    pub factorizations: u64,
    /// Hybrid: stability-gate checks (included in `factorizations`).
    pub gate_checks: u64,
    /// Phase switches of the hybrid.
    pub switches: u64,
    /// Negative pivots of the final tangent (null when it could not be factorized).
    pub negative_pivots: Option<u64>,
    /// Last residual measure R.
    pub residual: f64,
    /// Wall time of the solve, s.
    pub wall_s: f64,
    /// Largest |z| of the deformed sheet, mm (membranes).
    pub max_abs_w_mm: Option<f64>,
    /// Crests along the section line (membranes).
    pub wrinkle_count: Option<u64>,
    /// Wavelength along the section line, mm (membranes, ≥ 2 crests).
    pub wavelength_mm: Option<f64>,
    /// Wrinkled share of the area (membranes).
    pub wrinkled_fraction: Option<f64>,
    /// Strain energy, mJ (= N·mm).
    pub strain_energy_mJ: Option<f64>,
    /// Apex deflection, downward positive, mm (toggle).
    pub apex_deflection_mm: Option<f64>,
}

/// One row of `history.parquet`.
#[derive(Clone, Debug, PartialEq)]
pub struct HistoryOut {
    /// Case id.
    pub case_id: String,
    /// Running step.
    pub step: u64,
    /// dr or nr.
    pub phase: &'static str,
    /// R.
    pub residual: f64,
    /// U.
    pub displacement: f64,
    /// Kinetic energy, N·mm.
    pub kinetic_energy: f64,
    /// Switch event at this step (`to_nr:tolerances_met`, `to_dr:det_sign_change`, …).
    pub event: Option<String>,
}

/// Everything a finished case produces.
#[derive(Clone, Debug)]
pub struct CaseResult {
    /// Summary row.
    pub summary: SummaryRow,
    /// History rows.
    pub history: Vec<HistoryOut>,
    /// Model and final state for the field file (None when set-up failed).
    pub fields: Option<(Model, State, Vec<ElementStress>)>,
}

/// Why a case could not even start.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    /// The scene's model could not be built.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Symbolic factorization failed.
    #[error(transparent)]
    Factor(#[from] FactorError),
    /// The solver could not be set up.
    #[error(transparent)]
    Solver(#[from] crate::solver::SolverError),
}

/// A built scene: model, start state and how to measure it.
struct Built {
    model: Model,
    start: State,
    probe: Probe,
}

enum Probe {
    Toggle(crate::scene::toggle::ToggleModel),
    Membrane { nx: usize, ny: usize, lx: f64, ly: f64, line: SectionLine },
}

/// Sides (mm) and section line of a membrane scene (None for the toggle): the line
/// y = `section_at` (shear) or x = `section_at` (tension), mid-height / mid-length by default.
pub fn membrane_section(scene: SceneKind, section_at: Option<f64>) -> Option<(f64, f64, SectionLine)> {
    let m = match scene {
        SceneKind::Toggle => return None,
        SceneKind::Shear => Membrane::shear(),
        SceneKind::Tension => Membrane::tension(),
    };
    let line = match m.loading {
        Loading::Shear => SectionLine::AtY(section_at.unwrap_or(0.5 * m.ly)),
        Loading::Tension => SectionLine::AtX(section_at.unwrap_or(0.5 * m.lx)),
    };
    Some((m.lx, m.ly, line))
}

fn build(case: &Case, section_at: Option<f64>) -> Result<(Built, f64), CaseError> {
    let material = Material { youngs_modulus: case.youngs_modulus, poisson_ratio: case.poisson_ratio, density: KAPTON.density };
    match case.scene {
        SceneKind::Toggle => {
            let t = Toggle { thickness: case.thickness, material, nx: case.nx, ny: case.ny, antisymmetric_imperfection: case.antisymmetric, ..Toggle::default() }.build()?;
            let start = State::reference(&t.model);
            // The toggle model carries 1 N: the load factor is P.
            Ok((Built { model: t.model.clone(), start, probe: Probe::Toggle(t) }, case.load))
        }
        SceneKind::Shear | SceneKind::Tension => {
            let base = if case.scene == SceneKind::Shear { Membrane::shear() } else { Membrane::tension() };
            let m = Membrane { thickness: case.thickness, material, nx: case.nx, ny: case.ny, delta: case.load, imperfection: case.imperfection, ..base };
            let (model, start) = m.build()?;
            let (lx, ly, line) = membrane_section(case.scene, section_at).expect("a membrane scene");
            Ok((Built { model, start, probe: Probe::Membrane { nx: m.nx, ny: m.ny, lx, ly, line } }, 1.0))
        }
    }
}

fn base_row(case: &Case) -> SummaryRow {
    let s = &case.solver;
    let toggle = case.scene == SceneKind::Toggle;
    SummaryRow {
        case_id: case.id.clone(),
        scene: case.scene.name().into(),
        method: s.method.name().into(),
        delta_mm: (!toggle).then_some(case.load),
        load_N: toggle.then_some(case.load),
        thickness_mm: case.thickness,
        E_MPa: case.youngs_modulus,
        nu: case.poisson_ratio,
        seed: case.imperfection.seed,
        amplitude: case.imperfection.amplitude,
        mode: case.imperfection.mode.name().into(),
        antisymmetric_mm: toggle.then_some(case.antisymmetric),
        alpha: s.alpha,
        beta: s.beta,
        r_tol_initial: s.r_tol_initial,
        u_tol_initial: s.u_tol_initial,
        r_tol: s.r_tol,
        u_tol: s.u_tol,
        nr_max_iter: s.nr_max_iter as u64,
        max_steps: s.max_steps as u64,
        nx: case.nx as u64,
        ny: case.ny as u64,
        n_elements: 0,
        n_dofs: 0,
        converged: false,
        outcome: "setup_failed".into(),
        unstable: None,
        dr_steps: 0,
        nr_iterations: 0,
        residual_evals: 0,
        tangent_evals: 0,
        threads: 1,
        line_search: case.solver.line_search,
        factorizations: 0,
        gate_checks: 0,
        switches: 0,
        negative_pivots: None,
        residual: f64::NAN,
        wall_s: 0.0,
        max_abs_w_mm: None,
        wrinkle_count: None,
        wavelength_mm: None,
        wrinkled_fraction: None,
        strain_energy_mJ: None,
        apex_deflection_mm: None,
    }
}

fn history_rows(case_id: &str, report: &SolveReport) -> Vec<HistoryOut> {
    let mut rows: Vec<HistoryOut> = report
        .history
        .iter()
        .map(|h| HistoryOut { case_id: case_id.into(), step: h.step as u64, phase: h.phase.name(), residual: h.residual, displacement: h.displacement, kinetic_energy: h.kinetic_energy, event: None })
        .collect();
    for sw in &report.switches {
        let event = format!("to_{}:{}", sw.to.name(), sw.reason.name());
        rows.push(HistoryOut { case_id: case_id.into(), step: sw.step as u64, phase: sw.to.name(), residual: f64::NAN, displacement: f64::NAN, kinetic_energy: f64::NAN, event: Some(event) });
    }
    rows.sort_by_key(|r| (r.step, r.event.is_none()));
    rows
}

/// Run one case. A case that fails to converge is a result (`converged = false`); a case whose
/// model cannot be built is a row with outcome `setup_failed` and the reason in the error.
/// `section_at` moves the membranes' section line (mm; None = the scene's mid-line).
pub fn run_case(case: &Case, section_at: Option<f64>) -> (CaseResult, Option<CaseError>) {
    let mut row = base_row(case);
    let (built, load_factor) = match build(case, section_at) {
        Ok(b) => b,
        Err(e) => return (CaseResult { summary: row, history: Vec::new(), fields: None }, Some(e)),
    };
    let Built { model, start, probe } = built;
    let mut state = start;
    row.n_elements = model.elements.len() as u64;
    row.n_dofs = model.dofs.n_free() as u64;
    let report = match solve(&model, &case.solver, &mut state, load_factor) {
        Ok(r) => r,
        Err(e) => return (CaseResult { summary: row, history: Vec::new(), fields: None }, Some(e.into())),
    };
    row.converged = report.converged();
    // A converged state whose tangent has negative pivots is an equilibrium, but not a stable
    // one: an outcome of its own.
    row.outcome = if report.converged_unstable() { "converged_unstable".into() } else { report.outcome.name().into() };
    row.unstable = report.converged().then(|| report.converged_unstable());
    row.dr_steps = report.dr_steps as u64;
    row.nr_iterations = report.nr_iterations as u64;
    row.residual_evals = report.residual_evals as u64;
    row.tangent_evals = report.tangent_evals as u64;
    row.threads = case.solver.threads as u64;
    row.factorizations = report.factorizations as u64;
    row.gate_checks = report.gate_checks as u64;
    row.switches = report.switches.len() as u64;
    row.negative_pivots = report.final_inertia.map(|i| i.negative as u64);
    row.residual = report.residual;
    row.wall_s = report.wall_s;
    row.strain_energy_mJ = report.strain_energy.is_finite().then_some(report.strain_energy);
    let finite = state.is_finite();
    let stresses = if finite { element_stresses(&model, &state) } else { Vec::new() };
    match &probe {
        Probe::Toggle(t) => row.apex_deflection_mm = finite.then(|| t.apex_deflection(&state)),
        Probe::Membrane { nx, ny, lx, ly, line } if finite => {
            let z: Vec<f64> = (0..model.mesh.n_nodes()).map(|n| state.position(&model, n)[2]).collect();
            row.max_abs_w_mm = Some(z.iter().fold(0.0, |m: f64, w| m.max(w.abs())));
            let profile = section_profile(&z, *nx, *ny, *lx, *ly, *line);
            let (count, wavelength) = count_and_wavelength(&profile);
            row.wrinkle_count = Some(count as u64);
            row.wavelength_mm = wavelength;
            row.wrinkled_fraction = Some(wrinkled_fraction(&stresses));
        }
        Probe::Membrane { .. } => {}
    }
    let history = history_rows(&case.id, &report);
    (CaseResult { summary: row, history, fields: Some((model, state, stresses)) }, None)
}
