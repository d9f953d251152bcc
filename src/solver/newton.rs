//! Full Newton–Raphson on K Δu = r with the sparse LDLᵀ of `linear` (design.md §3.2); the
//! inertia of every factorization is recorded, its parity is the sign of det K (paper eq 11).
//!
//! One Newton iteration loop ([`phase`]) serves plain Newton (`solver::solve`, method
//! `newton`), the hybrid's Newton phases and the [`Newton`] driver of the verification set;
//! what differs between them is stated in [`PhaseRules`] and [`NewtonStep`].

use super::executor::{Executor, Stop};
use super::linear::{FactorError, Inertia};
use super::problem::{Counted, Problem, Shell};
use super::report::{Outcome, Phase, SwitchReason};
use super::settings::{Budget, NewtonStep};
use crate::model::state::State;
use crate::model::Model;

/// Newton settings of the [`Newton`] driver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonSettings {
    /// Converged when R ≤ r_tol (R only, as in the paper).
    pub r_tol: f64,
    /// Iteration cap per load step (paper: 30).
    pub max_iter: usize,
}

impl Default for NewtonSettings {
    fn default() -> Self {
        NewtonSettings { r_tol: 1e-10, max_iter: 30 }
    }
}

/// Armijo constant c₁ of the energy line search: accept t when Π(t) ≤ Π(0) + c₁ t Π'(0).
const ARMIJO_C1: f64 = 1e-4;
/// Halvings of the step before the line search gives up.
const MAX_HALVINGS: usize = 12;

/// The rules of one Newton phase, checked after each factorization in this order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhaseRules {
    /// Converged when R ≤ r_tol.
    pub r_tol: f64,
    /// Leave after this many iterations of the phase.
    pub max_iterations: usize,
    /// Leave when det K changes sign between two iterations (the hybrid, paper eq 11).
    pub leave_on_sign_change: bool,
    /// Leave instead of converging when the tangent has negative pivots (the hybrid's
    /// `UnstablePolicy::Reject`, while its tolerances are not yet the final ones).
    pub reject_unstable: bool,
    /// How each step is applied.
    pub step: NewtonStep,
}

/// How a Newton phase ended.
#[derive(Clone, Debug, PartialEq)]
pub enum PhaseEnd {
    /// R ≤ r_tol; the inertia of the tangent there.
    Converged(Inertia),
    /// A rule or a failure ended it.
    Left(SwitchReason),
    /// The factorization failed (also `Left(FactorizationFailed)` for the hybrid).
    FactorizationFailed(FactorError),
    /// A budget of the solve ended it.
    Stopped(Stop),
}

impl PhaseEnd {
    /// As a reason to leave for DR (the hybrid).
    pub fn reason(&self) -> Option<SwitchReason> {
        match self {
            PhaseEnd::Left(r) => Some(*r),
            PhaseEnd::FactorizationFailed(_) => Some(SwitchReason::FactorizationFailed),
            PhaseEnd::Converged(_) | PhaseEnd::Stopped(_) => None,
        }
    }

    /// As the outcome of a solve that ends with this phase (plain Newton).
    pub fn outcome(&self) -> Outcome {
        match self {
            PhaseEnd::Converged(_) => Outcome::Converged,
            PhaseEnd::FactorizationFailed(e) => Outcome::FactorizationFailed(e.clone()),
            PhaseEnd::Stopped(stop) => (*stop).into(),
            PhaseEnd::Left(SwitchReason::IterationCap) => Outcome::IterationCap,
            PhaseEnd::Left(_) => Outcome::Diverged,
        }
    }
}

/// One Newton phase from `state` at the workspace's load factor: tangent, LDLᵀ, the rules,
/// then a step, until a rule ends it. Every iteration is recorded in the executor.
pub fn phase<P: Problem>(ev: &mut Counted<P>, state: &mut State, rules: &PhaseRules, exec: &mut Executor) -> PhaseEnd {
    let mut previous_sign: Option<i8> = None;
    let mut iteration = 0;
    loop {
        if let Err(stop) = exec.check_clock() {
            return PhaseEnd::Stopped(stop);
        }
        let a = ev.tangent(state);
        exec.report.residual = a.residual;
        exec.report.strain_energy = a.energy;
        if !a.is_finite() {
            return PhaseEnd::Left(SwitchReason::Diverged);
        }
        let inertia = match ev.factorize() {
            Ok(i) => i,
            Err(e) => return PhaseEnd::FactorizationFailed(e),
        };
        if a.residual <= rules.r_tol {
            if rules.reject_unstable && inertia.negative > 0 {
                return PhaseEnd::Left(SwitchReason::UnstableEquilibrium);
            }
            return PhaseEnd::Converged(inertia);
        }
        if let Some(reason) = switching_rule(
            iteration,
            rules.max_iterations,
            previous_sign.filter(|_| rules.leave_on_sign_change),
            inertia.det_sign(),
        ) {
            return PhaseEnd::Left(reason);
        }
        previous_sign = Some(inertia.det_sign());
        let u = match rules.step {
            NewtonStep::Full => {
                ev.newton_increment();
                ev.apply_increment(state, 1.0)
            }
            NewtonStep::EnergyLineSearch => match backtrack(ev, state, a.energy) {
                Some(step) => step.displacement,
                None => return PhaseEnd::Left(SwitchReason::LineSearchFailed),
            },
        };
        iteration += 1;
        exec.nr_iteration(a.residual, u, state);
        if !state.is_finite() {
            return PhaseEnd::Left(SwitchReason::Diverged);
        }
    }
}

/// The switching rule of the hybrid's step 4 (paper §IV): `iteration` counts the Newton
/// iterations already taken in this phase, `previous_sign` is det K's sign at the previous
/// iteration (None: nothing to compare with). Some(reason) to leave Newton.
pub fn switching_rule(iteration: usize, cap: usize, previous_sign: Option<i8>, sign: i8) -> Option<SwitchReason> {
    if previous_sign.is_some_and(|p| p != sign) {
        Some(SwitchReason::DetSignChange)
    } else if iteration >= cap {
        Some(SwitchReason::IterationCap)
    } else {
        None
    }
}

/// What the energy line search did with one Newton step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineSearchStep {
    /// U = ‖tΔu‖²/‖u‖² of the step taken.
    pub displacement: f64,
    /// Accepted step length t.
    pub step: f64,
}

/// Newton step with an energy line search (an extension of design.md §3.2, off by default),
/// after `factorize`. Δu solves K Δu = r; along uₜ = u ⊕ tΔu the total potential
/// Π = W − λFᵀu (dead nodal forces) has Π'(0) = −rᵀΔu, negative when K is positive definite.
/// Then t = 1, ½, ¼, … is tried until the Armijo condition holds. When Π'(0) ≥ 0 (K
/// indefinite: Δu is not a descent direction), or the model carries nodal moments (which turn
/// with the triads and have no potential here), the full step is taken as in plain Newton.
/// Returns None when no step length up to 2⁻¹² decreases Π; the state is then unchanged.
pub fn backtrack<P: Problem>(ev: &mut Counted<P>, state: &mut State, energy: f64) -> Option<LineSearchStep> {
    let rhs = ev.r().to_vec();
    let slope = -ev.newton_increment().iter().zip(&rhs).map(|(d, r)| d * r).sum::<f64>();
    if slope >= 0.0 || !ev.model().loads.moments.is_empty() {
        return Some(LineSearchStep { displacement: ev.apply_increment(state, 1.0), step: 1.0 });
    }
    let potential0 = ev.potential(state, energy);
    let mut t = 1.0;
    for _ in 0..=MAX_HALVINGS {
        let mut trial = state.clone();
        let displacement = ev.apply_increment(&mut trial, t);
        let w = ev.energy(&trial);
        let potential = ev.potential(&trial, w);
        if potential.is_finite() && potential <= potential0 + ARMIJO_C1 * t * slope {
            *state = trial;
            return Some(LineSearchStep { displacement, step: t });
        }
        t *= 0.5;
    }
    None
}

/// Result of one Newton solve at a fixed load factor (the [`Newton`] driver).
#[derive(Clone, Debug, PartialEq)]
pub struct NewtonReport {
    /// Why it stopped.
    pub outcome: Outcome,
    /// Per-iteration (residual R before, displacement U of the step), then the last
    /// evaluation with U = NaN.
    pub history: Vec<(f64, f64)>,
    /// Number of LDLᵀ factorizations.
    pub factorizations: usize,
    /// Inertia of the tangent at the final state (converged solves).
    pub final_inertia: Option<Inertia>,
    /// Strain energy at the final state, N·mm.
    pub strain_energy: f64,
    /// Last residual measure R.
    pub residual: f64,
}

/// Newton driver with its workspace, for the verification set and direct use: plain Newton
/// at given load factors, load paths with cut-backs, and the linear response.
#[derive(Debug)]
pub struct Newton<'m> {
    /// Settings.
    pub settings: NewtonSettings,
    /// The workspace (its counts span every call).
    pub ev: Counted<Shell<'m>>,
}

impl<'m> Newton<'m> {
    /// Build the pattern and the symbolic factorization for a model.
    pub fn new(model: &'m Model, settings: NewtonSettings) -> Result<Newton<'m>, FactorError> {
        let shell = Shell::new(model, 1).map_err(|e| FactorError::Symbolic(e.to_string()))?;
        Ok(Newton { settings, ev: Counted::new(shell, 1.0)? })
    }

    /// Solve at load factor λ from `state` (updated in place); prescribed DOFs are set to λ·value.
    pub fn solve(&mut self, state: &mut State, load_factor: f64) -> NewtonReport {
        self.ev.set_load_factor(load_factor);
        state.apply_prescribed(self.ev.model(), load_factor);
        let before = self.ev.counts.factorizations;
        let mut exec = Executor::new(&Budget::default(), 1);
        let rules = PhaseRules {
            r_tol: self.settings.r_tol,
            max_iterations: self.settings.max_iter,
            leave_on_sign_change: false,
            reject_unstable: false,
            step: NewtonStep::Full,
        };
        let end = phase(&mut self.ev, state, &rules, &mut exec);
        let r = exec.report;
        let mut history: Vec<(f64, f64)> =
            r.history.iter().filter(|h| h.phase == Phase::Nr).map(|h| (h.residual, h.displacement)).collect();
        history.push((r.residual, f64::NAN));
        NewtonReport {
            outcome: end.outcome(),
            history,
            factorizations: self.ev.counts.factorizations - before,
            final_inertia: match end {
                PhaseEnd::Converged(i) => Some(i),
                _ => None,
            },
            strain_energy: r.strain_energy,
            residual: r.residual,
        }
    }

    /// One linear step K(state) Δu = λF − Q(state) applied to the state: the linear response
    /// when `state` is the reference configuration.
    pub fn linear_step(&mut self, state: &mut State, load_factor: f64) -> Result<Inertia, Outcome> {
        self.ev.set_load_factor(load_factor);
        state.apply_prescribed(self.ev.model(), load_factor);
        self.ev.tangent(state);
        let inertia = self.ev.factorize().map_err(Outcome::FactorizationFailed)?;
        self.ev.newton_increment();
        self.ev.apply_increment(state, 1.0);
        if state.is_finite() {
            Ok(inertia)
        } else {
            Err(Outcome::Diverged)
        }
    }

    /// Walk the load factors in order, warm-starting each from the previous equilibrium; a
    /// step that fails is retried from the last equilibrium in halves (at most `max_cutbacks`
    /// times). `observe` sees every requested load factor's converged state.
    pub fn solve_path(
        &mut self,
        state: &mut State,
        load_factors: &[f64],
        max_cutbacks: usize,
        mut observe: impl FnMut(f64, &State, &NewtonReport),
    ) -> Result<Vec<NewtonReport>, (f64, NewtonReport)> {
        let mut reports = Vec::new();
        let mut lambda = 0.0;
        for &target in load_factors {
            let mut cuts = 0;
            loop {
                let n_sub = 1usize << cuts;
                let step = (target - lambda) / n_sub as f64;
                let mut trial = state.clone();
                let mut failed = None;
                for i in 1..=n_sub {
                    let sub = lambda + step * i as f64;
                    let rep = self.solve(&mut trial, sub);
                    let ok = rep.outcome == Outcome::Converged;
                    reports.push(rep);
                    if !ok {
                        failed = Some(sub);
                        break;
                    }
                }
                match failed {
                    None => {
                        *state = trial;
                        lambda = target;
                        observe(target, state, reports.last().expect("at least one sub-step"));
                        break;
                    }
                    Some(at) if cuts >= max_cutbacks => {
                        return Err((at, reports.pop().expect("failed step has a report")));
                    }
                    Some(_) => cuts += 1,
                }
            }
        }
        Ok(reports)
    }
}
