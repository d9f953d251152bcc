//! Solvers of the discrete equilibrium r(u) = λF − Q(u) = 0 on the free DOFs.
//!
//! One seam: every method takes a model, settings, a state and a load factor, and returns a
//! [`SolveReport`]. Inside, a method evaluates the problem only through the case's one
//! workspace ([`Counted`], which counts every evaluation), and takes its steps under one
//! [`Executor`] (step budget, wall-clock limit, sampled history, switches). DR is a
//! [`dr::Relaxation`]; every Newton iteration runs in `newton::phase`; the hybrid composes the
//! two. Adding a method is one file and one arm of [`Method`] and [`solve`].

pub mod criteria;
pub mod descent;
pub mod dr;
pub mod executor;
pub mod hybrid;
pub mod linear;
pub mod newton;
pub mod params;
pub mod problem;
pub mod ptc;
pub mod quasi_newton;
pub mod report;
pub mod settings;
pub mod trust_region;

pub use executor::{Executor, Stop};
pub use linear::{FactorError, Inertia, SparseLdlt};
pub use newton::{Newton, NewtonReport, NewtonSettings};
pub use problem::{Counted, Counts, Evaluation, Problem, Shell};
pub use report::{HistoryRow, Outcome, Phase, SolveReport, Switch, SwitchReason};
pub use settings::{
    Budget, HybridSettings, Method, NewtonPhase, NewtonStart, NewtonStep, PtcController, SolverSettings, UnstablePolicy,
};

use crate::model::state::State;
use crate::model::Model;
use dr::{Damping, DrExit, DynamicRelaxation, Relaxation, Tolerances};
use newton::{phase, PhaseRules};

/// Why a solver could not be set up (non-convergence is not an error: see `Outcome`).
#[derive(Debug, thiserror::Error)]
pub enum SolverError {
    /// The symbolic analysis of the tangent's pattern failed.
    #[error(transparent)]
    Factor(#[from] FactorError),
    /// The element threads could not be started.
    #[error("could not start {threads} element threads: {message}")]
    Threads {
        /// Threads asked for.
        threads: usize,
        /// The operating system's reason.
        message: String,
    },
}

/// Solve at load factor λ from `state` (updated in place) with the method of `settings`.
/// The final state's tangent is factorized once more so the report carries its inertia.
pub fn solve(
    model: &Model,
    settings: &SolverSettings,
    state: &mut State,
    load_factor: f64,
) -> Result<SolveReport, SolverError> {
    let t0 = std::time::Instant::now();
    let shell = Shell::new(model, settings.threads)
        .map_err(|e| SolverError::Threads { threads: settings.threads, message: e.to_string() })?;
    let mut ev = Counted::new(shell, load_factor)?;
    let mut exec = Executor::new(&settings.budget, settings.history_stride).with_snapshots(settings.snapshot_stride);
    let final_tol = Tolerances { r_tol: settings.r_tol, u_tol: settings.u_tol };
    match settings.method {
        Method::Hybrid => {
            let mut dr = DynamicRelaxation::new(model, settings.hybrid.relaxation, settings.mass);
            hybrid::solve(
                &mut ev,
                &mut dr,
                &settings.hybrid,
                final_tol,
                settings.budget.max_iterations,
                &settings.mass,
                state,
                &mut exec,
            );
        }
        Method::Kinetic => relax(
            &mut ev,
            &mut DynamicRelaxation::new(model, Damping::Kinetic, settings.mass),
            final_tol,
            state,
            &mut exec,
        ),
        Method::Adaptive => relax(
            &mut ev,
            &mut DynamicRelaxation::new(model, Damping::Adaptive, settings.mass),
            final_tol,
            state,
            &mut exec,
        ),
        Method::Newton => load_control(settings, &mut ev, state, &mut exec),
        Method::Fire => relax(
            &mut ev,
            &mut DynamicRelaxation::new(model, Damping::Fire, settings.mass),
            final_tol,
            state,
            &mut exec,
        ),
        Method::Ptc => ptc::solve(
            &mut ev,
            settings.r_tol,
            settings.mass.safety,
            settings.budget.max_steps,
            settings.ptc_controller,
            state,
            &mut exec,
        ),
        Method::Lbfgs => quasi_newton::solve(
            &mut ev,
            settings.r_tol,
            settings.mass.safety,
            settings.budget.max_steps,
            state,
            &mut exec,
        ),
        Method::TrustRegion => trust_region::solve(
            &mut ev,
            settings.r_tol,
            settings.mass.safety,
            settings.budget.max_steps,
            state,
            &mut exec,
        ),
    }
    if exec.report.converged() && exec.report.final_inertia.is_none() {
        let a = ev.tangent(state);
        exec.report.strain_energy = a.energy;
        exec.report.final_inertia = if a.is_finite() { ev.factorize().ok() } else { None };
    }
    let mut report = exec.report;
    report.residual_evals = ev.counts.residual_evals;
    report.tangent_evals = ev.counts.tangent_evals;
    report.factorizations = ev.counts.factorizations;
    report.wall_s = t0.elapsed().as_secs_f64();
    Ok(report)
}

/// A relaxation alone to the final tolerances.
fn relax<P: Problem, R: Relaxation>(
    ev: &mut Counted<P>,
    relaxation: &mut R,
    tol: Tolerances,
    state: &mut State,
    exec: &mut Executor,
) {
    exec.report.outcome = match relaxation.relax(ev, state, tol, usize::MAX, exec) {
        DrExit::Met => Outcome::Converged,
        DrExit::PhaseLimit => unreachable!("an unlimited phase"),
        DrExit::Stopped(stop) => stop.into(),
        DrExit::Diverged => Outcome::Diverged,
    };
}

/// Plain Newton by load control: `load_steps` equal increments from the start state to λ, no
/// cut-back; the first increment that fails ends the solve with its outcome.
fn load_control<P: Problem>(settings: &SolverSettings, ev: &mut Counted<P>, state: &mut State, exec: &mut Executor) {
    let load_factor = ev.load_factor();
    let n = settings.load_steps.max(1);
    let rules = PhaseRules {
        r_tol: settings.r_tol,
        max_iterations: settings.budget.max_iterations,
        leave_on_sign_change: false,
        reject_unstable: false,
        step: NewtonStep::Full,
    };
    for i in 1..=n {
        let lambda = load_factor * i as f64 / n as f64;
        ev.set_load_factor(lambda);
        state.apply_prescribed(ev.model(), lambda);
        let end = phase(ev, state, &rules, exec);
        exec.report.outcome = end.outcome();
        if exec.report.outcome != Outcome::Converged {
            return;
        }
    }
}
