//! Nested iteration (`[solver] grid_sequence = n`; grid sequencing, Briggs, Henson & McCormick
//! 2000, "A multigrid tutorial", §3): a case solved first on coarser meshes of its sheet.

use super::build::CaseError;
use super::build::{build, Built};
use crate::model::state::State;
use crate::model::Model;
use crate::output::columns::CaseMetrics;
use crate::param::Value;
use crate::solver::solve;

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
pub(super) fn sequenced_start(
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
