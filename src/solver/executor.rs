//! The loop owner of a solve (style: argmin's executor): the step budget, the wall-clock
//! limit, the sampled history and the recorded switches live here, so every method gets them
//! the same way. Methods call `dr_step` / `nr_iteration` after each step and `check` before it.

use super::report::{HistoryRow, Phase, SolveReport, Switch, SwitchReason};
use super::settings::Budget;
use crate::model::state::State;
use std::time::Instant;

/// A budget that ends the solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// `max_steps` DR steps have been taken.
    StepBudget,
    /// `max_wall_s` has passed.
    WallClock,
}

impl From<Stop> for super::report::Outcome {
    fn from(stop: Stop) -> Self {
        match stop {
            Stop::StepBudget => super::report::Outcome::StepBudget,
            Stop::WallClock => super::report::Outcome::WallClock,
        }
    }
}

/// Budgets, history and switches of one solve, and the report they fill.
#[derive(Debug)]
pub struct Executor {
    /// The report being filled.
    pub report: SolveReport,
    max_steps: usize,
    deadline: Option<Instant>,
    sample_every: usize,
    /// Keep the state every this many steps (0: never; `[output] vtu_stride`).
    snapshot_every: usize,
    started: Instant,
}

impl Executor {
    /// Start the clock; `history_stride` samples the DR steps of the history.
    pub fn new(budget: &Budget, history_stride: usize) -> Executor {
        let started = Instant::now();
        // A limit too large for `Instant` is no limit.
        let deadline =
            std::time::Duration::try_from_secs_f64(budget.max_wall_s).ok().and_then(|d| started.checked_add(d));
        Executor {
            report: SolveReport::new(),
            max_steps: budget.max_steps,
            deadline,
            sample_every: history_stride.max(1),
            snapshot_every: 0,
            started,
        }
    }

    /// Keep a copy of the state every `stride` steps (DR steps and Newton iterations counted
    /// together) in the report's `snapshots`; 0 keeps none.
    pub fn with_snapshots(mut self, stride: usize) -> Executor {
        self.snapshot_every = stride;
        self
    }

    fn snapshot(&mut self, state: &State) {
        if self.snapshot_every > 0 && self.step().is_multiple_of(self.snapshot_every) {
            self.report.snapshots.push((self.step(), state.clone()));
        }
    }

    /// Whether another DR step may be taken.
    pub fn check_dr(&self) -> Result<(), Stop> {
        if self.report.dr_steps >= self.max_steps {
            return Err(Stop::StepBudget);
        }
        self.check_clock()
    }

    /// Whether the wall-clock limit still holds.
    pub fn check_clock(&self) -> Result<(), Stop> {
        match self.deadline {
            Some(d) if Instant::now() >= d => Err(Stop::WallClock),
            _ => Ok(()),
        }
    }

    /// The running step count over both phases.
    pub fn step(&self) -> usize {
        self.report.dr_steps + self.report.nr_iterations
    }

    /// Count a DR step that led to `state`; record it when it falls on the history stride.
    pub fn dr_step(&mut self, residual: f64, displacement: f64, kinetic_energy: f64, state: &State) {
        self.report.dr_steps += 1;
        if self.report.dr_steps.is_multiple_of(self.sample_every) {
            self.report.history.push(HistoryRow {
                step: self.step(),
                phase: Phase::Dr,
                residual,
                displacement,
                kinetic_energy,
            });
        }
        self.snapshot(state);
    }

    /// Count and record a Newton iteration that led to `state`.
    pub fn nr_iteration(&mut self, residual: f64, displacement: f64, state: &State) {
        self.report.nr_iterations += 1;
        self.report.displacement = displacement;
        self.report.history.push(HistoryRow {
            step: self.step(),
            phase: Phase::Nr,
            residual,
            displacement,
            kinetic_energy: 0.0,
        });
        self.snapshot(state);
    }

    /// Record a phase switch of the hybrid (the tolerances in force after it).
    pub fn switch(&mut self, to: Phase, reason: SwitchReason, r_tol: f64, u_tol: f64) {
        let step = self.step();
        self.report.switches.push(Switch { step, to, reason, r_tol, u_tol });
    }

    /// Seconds since the solve started.
    pub fn elapsed_s(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }
}
