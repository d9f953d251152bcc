//! Running one case: build the scene, solve, measure; the records that go into the outputs.

use super::grid::Case;
use crate::model::state::State;
use crate::model::{Model, ModelError};
pub use crate::output::columns::CaseMetrics;
use crate::output::parquet::{Cell, HistoryRecord, Record, SCHEMA_VERSION};
use crate::param::{Kind, SceneKind, Value};
use crate::post::tension_lines;
use crate::post::wrinkles::{
    central_crests, count_and_wavelength, crest_angle, dominant_wavelength, element_stresses, energy_parts,
    line_profile, prescribed_reaction, prominent_crests, section_profile, wrinkled_fraction, ElementStress,
    SectionLine,
};
use crate::scene::membrane::{Loading, Membrane};
use crate::scene::toggle::Toggle;
use crate::solver::{solve, FactorError, SolveReport};

impl CaseMetrics {
    /// Set the counts and wall time to what a solve spent.
    fn set_spent(&mut self, report: &SolveReport) {
        self.dr_steps = report.dr_steps as u64;
        self.nr_iterations = report.nr_iterations as u64;
        self.descent_iterations = report.descent_iterations as u64;
        self.residual_evals = report.residual_evals as u64;
        self.tangent_evals = report.tangent_evals as u64;
        self.factorizations = report.factorizations as u64;
        self.gate_checks = report.gate_checks as u64;
        self.escapes = report.escapes as u64;
        self.switches = report.switches.len() as u64;
        self.wall_s = report.wall_s;
    }

    /// A row holding only what a solve spent.
    fn spent(report: &SolveReport) -> CaseMetrics {
        let mut row = CaseMetrics::setup_failed();
        row.set_spent(report);
        row
    }
}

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

/// Everything a finished case produces.
#[derive(Clone, Debug)]
pub struct CaseResult {
    /// Summary metrics: the last level's state, the solver's counts and wall time summed over
    /// the levels.
    pub metrics: CaseMetrics,
    /// History rows.
    pub history: Vec<HistoryRecord>,
    /// Model and final state for the field file (None when set-up failed).
    pub fields: Option<(Model, State, Vec<ElementStress>)>,
    /// A case with a load path: one entry per level reached, in order (empty without a path).
    pub path: Vec<LevelResult>,
    /// States every `[output] vtu_stride` steps: (running step over all levels, state, element
    /// stresses).
    pub snapshots: Vec<(u64, State, Vec<ElementStress>)>,
}

/// One level of a load path.
#[derive(Clone, Debug)]
pub struct LevelResult {
    /// The level's δ (mm) or P (N).
    pub load: f64,
    /// What the level measured (its own counts and wall time).
    pub metrics: CaseMetrics,
    /// Its final state.
    pub state: State,
    /// Its element stresses (empty when the state is not finite).
    pub stresses: Vec<ElementStress>,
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
    /// A grid sequence's coarser meshes could not be built or solved.
    #[error("{0}")]
    GridSequence(String),
}

/// A built scene: model, start state and how to measure it.
struct Built {
    model: Model,
    start: State,
    probe: Probe,
}

enum Probe {
    Toggle(Box<crate::scene::toggle::ToggleModel>),
    Membrane {
        nx: usize,
        ny: usize,
        lx: f64,
        ly: f64,
        line: SectionLine,
    },
    /// A mesh file: the section segment and the bounding box (min, max) in x, y.
    Mesh {
        a: [f64; 2],
        b: [f64; 2],
        bounds: ([f64; 2], [f64; 2]),
    },
}

/// Sides (mm) and section line of a membrane scene (None for the toggle): the line
/// y = `section_at` (shear) or x = `section_at` (tension), mid-height / mid-length by default.
pub fn membrane_section(scene: SceneKind, section_at: Option<f64>) -> Option<(f64, f64, SectionLine)> {
    let m = scene.membrane()?;
    let line = match m.loading {
        Loading::Shear => SectionLine::AtY(section_at.unwrap_or(0.5 * m.ly)),
        Loading::Tension => SectionLine::AtX(section_at.unwrap_or(0.5 * m.lx)),
    };
    Some((m.lx, m.ly, line))
}

fn build(
    params: &crate::param::Params,
    section_at: Option<f64>,
    mesh_file: Option<&crate::scene::mesh_file::MeshScene>,
) -> Result<(Built, f64), CaseError> {
    if let Some(m) = mesh_file {
        let (model, start) = m.build(params)?;
        let bounds = m.bounds();
        let (a, b) = match params.levels(&super::params::SECTION) {
            [x0, y0, x1, y1] => ([*x0, *y0], [*x1, *y1]),
            _ => {
                let y = 0.5 * (bounds.0[1] + bounds.1[1]);
                ([bounds.0[0], y], [bounds.1[0], y])
            }
        };
        return Ok((Built { model, start, probe: Probe::Mesh { a, b, bounds } }, 1.0));
    }
    match Membrane::from_params(params) {
        None => {
            let t = Toggle::from_params(params).build()?;
            let start = State::reference(&t.model);
            // The toggle model carries 1 N: the load factor is P.
            Ok((Built { model: t.model.clone(), start, probe: Probe::Toggle(Box::new(t)) }, crate::scene::load(params)))
        }
        Some(m) => {
            let (model, start) = m.build()?;
            let (lx, ly, line) = membrane_section(params.scene, section_at).expect("a membrane scene");
            Ok((Built { model, start, probe: Probe::Membrane { nx: m.nx, ny: m.ny, lx, ly, line } }, 1.0))
        }
    }
}

/// The history rows of one solve, its steps counted from `offset` (the steps of the earlier
/// levels of a path).
fn history_rows(case_id: &str, report: &SolveReport, offset: u64) -> Vec<HistoryRecord> {
    let mut rows: Vec<HistoryRecord> = report
        .history
        .iter()
        .map(|h| HistoryRecord {
            case_id: case_id.into(),
            step: offset + h.step as u64,
            phase: h.phase.phase_name(),
            residual: h.residual,
            displacement: h.displacement,
            kinetic_energy: h.kinetic_energy,
            event: None,
        })
        .collect();
    for sw in &report.switches {
        let event = format!("to_{}:{}", sw.to.name(), sw.reason.name());
        rows.push(HistoryRecord {
            case_id: case_id.into(),
            step: offset + sw.step as u64,
            phase: sw.to.name(),
            residual: f64::NAN,
            displacement: f64::NAN,
            kinetic_energy: f64::NAN,
            event: Some(event),
        });
    }
    rows.sort_by_key(|r| (r.step, r.event.is_none()));
    rows
}

/// The centre's in-plane state and, for the tension field, the tension line and the wrinkle
/// estimates (`post::tension_lines`), at the mid-point of the section line.
fn in_plane_metrics(
    model: &Model,
    stresses: &[ElementStress],
    (nx, ny, lx, ly): (usize, usize, f64, f64),
    line: SectionLine,
    row: &mut CaseMetrics,
) {
    let (point, line_deg) = match line {
        SectionLine::AtY(y) => ([0.5 * lx, y], 0.0),
        SectionLine::AtX(x) => ([x, 0.5 * ly], 90.0),
    };
    let Some(c) = tension_lines::centre(model, stresses, point, lx.min(ly)) else { return };
    let t = model.section.thickness;
    row.wrinkle_angle_deg = Some(c.direction_deg);
    row.wrinkle_tension_N_per_mm = Some(c.tension);
    row.central_shear_N_per_mm = Some(c.stress[2] * t);
    if model.elements.first().and_then(|e| crate::element::Kernel::tension_field(e)).is_none() {
        return;
    }
    let length = tension_lines::tension_line_length(stresses, nx, ny, lx, ly, point);
    row.tension_line_mm = Some(length);
    let m = &model.section.material;
    let bending = m.youngs_modulus * t.powi(3) / (12.0 * (1.0 - m.poisson_ratio * m.poisson_ratio));
    if let Some(e) = tension_lines::estimates(bending, c.tension, length, c.wrinkling_strain, c.direction_deg, line_deg)
    {
        row.wavelength_estimate_mm = e.wavelength_along_line;
        row.amplitude_estimate_mm = Some(e.amplitude);
    }
}

/// Run one case. A case that fails to converge is a result (`converged = false`); a case whose
/// model cannot be built is a row with outcome `setup_failed` and the reason in the error.
/// `section_at` moves the membranes' section line (mm; None = the scene's mid-line).
///
/// A case with a load path (`[load] path`) solves its levels in order. Each level starts from
/// the previous level's state plus the difference of the two levels' start states: the
/// homogeneous field of the change in the prescribed edge motion (the imperfection cancels),
/// nothing for the toggle, whose load is a force. A level that ends without converging ends
/// the path there.
pub fn run_case(case: &Case, section_at: Option<f64>) -> (CaseResult, Option<CaseError>) {
    let levels = crate::scene::levels(&case.params);
    let with_path = !case.params.levels(&crate::scene::PATH).is_empty();
    let mut total = CaseMetrics::setup_failed();
    let mut result = CaseResult {
        metrics: total.clone(),
        history: Vec::new(),
        fields: None,
        path: Vec::new(),
        snapshots: Vec::new(),
    };
    let mut carried: Option<(State, State)> = None;
    let mut offset = 0u64;
    let sequence = case.params.usize(&super::params::GRID_SEQUENCE);
    // What the coarse meshes of a grid sequence spent (counts and wall time).
    let mut coarse = CaseMetrics::setup_failed();
    for (k, &level) in levels.iter().enumerate() {
        let params = crate::scene::at_level(&case.params, level);
        let (built, load_factor) = match build(&params, section_at, case.mesh_file.as_deref()) {
            Ok(b) => b,
            Err(e) => return (CaseResult { metrics: if k == 0 { total } else { result.metrics }, ..result }, Some(e)),
        };
        let Built { model, start, probe } = built;
        let mut state = match carried.take() {
            None if k == 0 && sequence > 0 => {
                // The study file refuses the key elsewhere; a case built in code gets an error.
                let sequenced = match probe {
                    Probe::Membrane { nx, ny, .. } => sequenced_start(
                        &params,
                        sequence,
                        (nx, ny),
                        &start,
                        &model,
                        load_factor,
                        &case.solver,
                        &mut coarse,
                    ),
                    _ => Err(CaseError::GridSequence(
                        "[solver] grid_sequence applies to the built-in membranes only".into(),
                    )),
                };
                match sequenced {
                    Ok(s) => s,
                    Err(e) => return (CaseResult { metrics: total, ..result }, Some(e)),
                }
            }
            None => start.clone(),
            Some((previous, previous_start)) => {
                let mut s = previous;
                for ((u, a), b) in s.displacement.iter_mut().zip(&start.displacement).zip(&previous_start.displacement)
                {
                    for i in 0..3 {
                        u[i] += a[i] - b[i];
                    }
                }
                s
            }
        };
        let report = match solve(&model, &case.solver, &mut state, load_factor) {
            Ok(r) => r,
            Err(e) => {
                return (CaseResult { metrics: if k == 0 { total } else { result.metrics }, ..result }, Some(e.into()))
            }
        };
        let mut row = CaseMetrics::setup_failed();
        row.threads = case.solver.threads as u64;
        let stresses = measure(&params, &model, &state, &probe, &report, &mut row);
        if k > 0 {
            result.history.push(HistoryRecord {
                case_id: case.id.clone(),
                step: offset,
                phase: "level",
                residual: f64::NAN,
                displacement: f64::NAN,
                kinetic_energy: f64::NAN,
                event: Some(format!("level:{k}:{level:?}")),
            });
        }
        result.history.extend(history_rows(&case.id, &report, offset));
        for (step, snapshot) in &report.snapshots {
            let stresses = if snapshot.is_finite() { element_stresses(&model, snapshot) } else { Vec::new() };
            result.snapshots.push((offset + *step as u64, snapshot.clone(), stresses));
        }
        offset = result.history.last().map_or(offset, |h| h.step + 1);
        // The summary row: this level's state, the counts and time of every level so far.
        let mut summed = row.clone();
        summed.add_spent(if k > 0 { &total } else { &coarse });
        total = summed;
        if with_path {
            result.path.push(LevelResult {
                load: level,
                metrics: row.clone(),
                state: state.clone(),
                stresses: stresses.clone(),
            });
        }
        let go_on = row.converged && state.is_finite();
        result.metrics = total.clone();
        result.fields = Some((model, state.clone(), stresses));
        if !go_on {
            break;
        }
        carried = Some((state, start));
    }
    (result, None)
}

/// The start of a case solved by nested iteration (`[solver] grid_sequence = n`; grid
/// sequencing, Briggs, Henson & McCormick 2000, "A multigrid tutorial", §3): the case is
/// solved on its nx × ny mesh halved n times (integer division), each finer mesh started from
/// the coarser equilibrium (`interpolated_start`). Why: most of a descent's steps go into the
/// wrinkle pattern's slow rearrangement, which a coarse mesh does at a fraction of the cost,
/// and the next coarser mesh's pattern is close to the fine one (2 mm against 1 mm: 15.7
/// against 15.4 mm central spacing, README). Every mesh gets the case's imperfection (on its
/// own nodes, from the same seed) and the fine mesh solves its own equilibrium: the result is
/// an equilibrium of the case's model, reached from another start. Each mesh's solve has the
/// case's budgets (`max_wall_s` each); what the coarse solves spent is added to `spent`.
#[allow(clippy::too_many_arguments)]
fn sequenced_start(
    params: &crate::param::Params,
    halvings: usize,
    (nx, ny): (usize, usize),
    fine_start: &State,
    fine: &Model,
    load_factor: f64,
    solver: &crate::solver::SolverSettings,
    spent: &mut CaseMetrics,
) -> Result<State, CaseError> {
    let meshes: Vec<(usize, usize)> = (1..=halvings).rev().map(|k| (nx >> k, ny >> k)).collect();
    if let Some(&(cx, cy)) = meshes.first().filter(|(cx, cy)| *cx < 1 || *cy < 1) {
        return Err(CaseError::GridSequence(format!("[solver] grid_sequence = {halvings} halves the {nx} x {ny} mesh to {cx} x {cy}: fewer than one element along a side")));
    }
    let mut previous: Option<(State, (usize, usize))> = None;
    // The coarse solves' states along the way are not written (the ParaView series is the
    // case's own mesh's), so they are not kept.
    let solver = &crate::solver::SolverSettings { snapshot_stride: 0, ..*solver };
    for (cx, cy) in meshes {
        let mut q = params.clone();
        q.set(&crate::scene::NX, Value::UInt(cx as u64));
        q.set(&crate::scene::NY, Value::UInt(cy as u64));
        let (Built { model, start, .. }, lf) = build(&q, None, None)?;
        let mut state = interpolated_start(previous.as_ref(), &start, &model, (cx, cy), lf);
        let report = solve(&model, solver, &mut state, lf)?;
        spent.add_spent(&CaseMetrics::spent(&report));
        if !state.is_finite() {
            return Err(CaseError::GridSequence(format!("[solver] grid_sequence: the solve on the coarser {cx} x {cy} mesh ended {} with a state that is not finite", report.outcome.name())));
        }
        previous = Some((state, (cx, cy)));
    }
    Ok(interpolated_start(previous.as_ref(), fine_start, fine, (nx, ny), load_factor))
}

/// A mesh's start from a coarser mesh's state (None: its own start): interpolated bilinearly
/// (`membrane::interpolate_grid`), with the mesh's own constrained DOFs
/// (`State::take_constrained`) and prescribed edge motion.
fn interpolated_start(
    coarser: Option<&(State, (usize, usize))>,
    start: &State,
    model: &Model,
    mesh: (usize, usize),
    load_factor: f64,
) -> State {
    let mut state = start.clone();
    if let Some((from, from_mesh)) = coarser {
        crate::scene::membrane::interpolate_grid(from, *from_mesh, &mut state, mesh);
        state.take_constrained(model, start);
        state.apply_prescribed(model, load_factor);
    }
    state
}

/// The out-of-plane metrics of a sheet from its current z and a section profile; the crest
/// angle over the middle half of the box (min, max) in x and in y.
fn wrinkle_metrics(
    model: &Model,
    state: &State,
    z: &[f64],
    profile: &[(f64, f64)],
    (lo, hi): ([f64; 2], [f64; 2]),
    row: &mut CaseMetrics,
) {
    row.max_abs_w_mm = Some(z.iter().fold(0.0, |m: f64, w| m.max(w.abs())));
    let (count, wavelength) = count_and_wavelength(profile);
    row.wrinkle_count = Some(count as u64);
    row.wavelength_mm = wavelength;
    row.crest_count = Some(prominent_crests(profile, 0.05).len() as u64);
    let central = central_crests(profile);
    row.crest_count_central = Some(central.count as u64);
    row.crest_spacing_central_mm = central.spacing;
    row.central_amplitude_mm = central.amplitude;
    row.dominant_wavelength_mm = dominant_wavelength(profile);
    let (cx, cy, qx, qy) =
        (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.25 * (hi[0] - lo[0]), 0.25 * (hi[1] - lo[1]));
    row.crest_angle_deg = crest_angle(model, state, |c| (c[0] - cx).abs() <= qx && (c[1] - cy).abs() <= qy);
}

/// Energy parts, the moved edge's reaction along x and the wrinkled share of a sheet.
fn sheet_metrics(model: &Model, state: &State, stresses: &[ElementStress], row: &mut CaseMetrics) {
    let parts = energy_parts(model, state);
    row.membrane_energy_mJ = Some(parts[0]);
    row.bending_energy_mJ = Some(parts[1]);
    row.edge_reaction_N = Some(prescribed_reaction(model, state, crate::model::dofs::UX));
    row.wrinkled_fraction = Some(wrinkled_fraction(stresses));
}

/// Measure a solved state into `row`; returns the element stresses (empty when the state is
/// not finite).
fn measure(
    params: &crate::param::Params,
    model: &Model,
    state: &State,
    probe: &Probe,
    report: &SolveReport,
    row: &mut CaseMetrics,
) -> Vec<ElementStress> {
    row.n_elements = model.elements.len() as u64;
    row.n_dofs = model.dofs.n_free() as u64;
    row.converged = report.converged();
    // A converged state whose tangent has negative pivots is an equilibrium, but not a stable
    // one: an outcome of its own.
    row.outcome = if report.converged_unstable() { "converged_unstable".into() } else { report.outcome.name().into() };
    row.unstable = report.converged().then(|| report.converged_unstable());
    row.set_spent(report);
    row.negative_pivots = report.final_inertia.map(|i| i.negative as u64);
    row.residual = report.residual;
    row.strain_energy_mJ = report.strain_energy.is_finite().then_some(report.strain_energy);
    let finite = state.is_finite();
    let stresses = if finite { element_stresses(model, state) } else { Vec::new() };
    match probe {
        Probe::Toggle(t) => row.apex_deflection_mm = finite.then(|| t.apex_deflection(state)),
        Probe::Membrane { nx, ny, lx, ly, line } if finite => {
            // The tension field is flat: it has no w to measure (its estimates stand instead).
            if !crate::scene::elements::is_tension_field(params) {
                let z: Vec<f64> = (0..model.mesh.n_nodes()).map(|n| state.position(model, n)[2]).collect();
                wrinkle_metrics(
                    model,
                    state,
                    &z,
                    &section_profile(&z, *nx, *ny, *lx, *ly, *line),
                    ([0.0, 0.0], [*lx, *ly]),
                    row,
                );
            }
            sheet_metrics(model, state, &stresses, row);
            in_plane_metrics(model, &stresses, (*nx, *ny, *lx, *ly), *line, row);
            if params.scene == SceneKind::Tension {
                let (t, nu, strain) =
                    (model.section.thickness, model.section.material.poisson_ratio, crate::scene::load(params) / lx);
                row.cerda_mahadevan_mm = (strain > 0.0).then(|| {
                    (2.0 * std::f64::consts::PI * lx * t).sqrt() / (3.0 * (1.0 - nu * nu) * strain).powf(0.25)
                });
            }
        }
        Probe::Mesh { a, b, bounds } if finite => {
            let z: Vec<f64> = (0..model.mesh.n_nodes()).map(|n| state.position(model, n)[2]).collect();
            wrinkle_metrics(model, state, &z, &line_profile(model, &z, *a, *b), *bounds, row);
            sheet_metrics(model, state, &stresses, row);
            let side = (bounds.1[0] - bounds.0[0]).min(bounds.1[1] - bounds.0[1]);
            if let Some(c) = tension_lines::centre(model, &stresses, [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])], side) {
                row.wrinkle_angle_deg = Some(c.direction_deg);
                row.wrinkle_tension_N_per_mm = Some(c.tension);
                row.central_shear_N_per_mm = Some(c.stress[2] * model.section.thickness);
            }
        }
        Probe::Membrane { .. } | Probe::Mesh { .. } => {}
    }
    stresses
}
