//! The hybrid "improved dynamic relaxation" (paper §IV, Fig. 4; design.md §3.3):
//! 1. R_tol, U_tol ← initial values.
//! 2. DR (kinetic damping) until R ≤ R_tol and U ≤ U_tol.
//! 3. Newton; converged when R ≤ the final tolerance (R only): done.
//! 4. Back to DR when det K changes sign between two Newton iterations (paper eq 11) or Newton
//!    passes its iteration cap; then R_tol ← α R_tol, U_tol ← β U_tol (paper eq 10) and DR
//!    resumes from the configuration (and velocities) at which Newton started.
//! 5. Repeat. Every switch is recorded.
//!
//! Composed, not copied: the DR phases are any [`Relaxation`] (kinetic DR in the paper), the
//! Newton phases are `newton::phase`, the one Newton loop of the crate, with the hybrid's rules,
//! or (`NewtonPhase::TrustRegion`, issue 10, item 4) `trust_region::phase`, the iteration of
//! method `trust_region`. Its steps lower Π and leave saddles along negative curvature, so step
//! 4's det K rule, which guards Newton against heading for an unstable branch, does not apply:
//! it goes back to DR on the iteration cap, a failure, or a saddle no step leaves.
//!
//! Extension (`NewtonStep::EnergyLineSearch`, off by default): each Newton step backtracks on
//! the total potential (`newton::backtrack`); no step lowering it sends it back
//! to DR like the other failures.
//!
//! Extension (`UnstablePolicy::Reject`, on by default): Newton converging to an equilibrium whose
//! tangent has negative pivots also sends the hybrid back to DR. In tension the residual
//! measure is dominated by the in-plane reactions, so the loose tolerance holds before the
//! out-of-plane instability has grown wrinkles, and Newton then finds the flat, unstable
//! equilibrium. Once the DR tolerances have shrunk to the final ones the state is accepted as
//! it is (and reported as unstable).
//!
//! Extension (`NewtonStart::StabilityGate`, on by default): once Newton has left for an unstable branch
//! (det K changed sign) or converged to an unstable equilibrium, met tolerances alone no
//! longer start Newton: the DR state's tangent must also be positive definite. In tension DR
//! first creeps to the flat, unstable equilibrium (R falls below 1e-9 there, 14 negative
//! pivots at the 76 × 40 mesh) and only then do the wrinkles grow; Newton started from there
//! returns to the flat state however tight the tolerances. The check (one tangent, one LDLᵀ)
//! is repeated every `mass.rebuild_interval` DR steps while the tolerances hold. Cases whose
//! Newton phases never fail this way (the sheared sheet) are unchanged.

use super::dr::{DrExit, MassSettings, Relaxation, Tolerances};
use super::executor::Executor;
use super::newton::{phase, PhaseEnd, PhaseRules};
use super::problem::{Counted, Problem};
use super::report::{Outcome, Phase, SwitchReason};
use super::settings::{HybridSettings, NewtonPhase, NewtonStart, UnstablePolicy};
use super::trust_region;
use crate::model::state::State;

pub use super::newton::switching_rule;

/// Tolerances after a return to DR (paper eq 10).
pub fn tightened(tol: Tolerances, alpha: f64, beta: f64) -> Tolerances {
    Tolerances { r_tol: alpha * tol.r_tol, u_tol: beta * tol.u_tol }
}

/// Run the hybrid from `state`: any relaxation `relaxation` for the DR phases, Newton phases
/// as `settings.newton` and `settings.step` say, to the final tolerances `r_tol`, `u_tol`;
/// `max_iterations` caps each Newton phase. The stability gate is checked every
/// `mass.rebuild_interval` DR steps; the trust region's norm is M with `mass.safety`. The
/// outcome, the final inertia (when it converged through Newton) and every switch go into the
/// executor's report.
#[allow(clippy::too_many_arguments)]
pub fn solve<P: Problem, R: Relaxation>(
    ev: &mut Counted<P>,
    relaxation: &mut R,
    settings: &HybridSettings,
    final_tol: Tolerances,
    max_iterations: usize,
    mass: &MassSettings,
    state: &mut State,
    exec: &mut Executor,
) {
    let mut tol = Tolerances { r_tol: settings.r_tol_initial, u_tol: settings.u_tol_initial };
    let mut gate_open = false;
    let gate_interval = mass.rebuild_interval.max(1);
    loop {
        match relaxation.relax(ev, state, tol, usize::MAX, exec) {
            DrExit::Met => {}
            DrExit::PhaseLimit => unreachable!("an unlimited phase"),
            DrExit::Stopped(stop) => return exec.report.outcome = stop.into(),
            DrExit::Diverged => return exec.report.outcome = Outcome::Diverged,
        }
        if exec.report.residual <= final_tol.r_tol {
            // DR alone reached the final tolerance (tolerances tightened that far).
            return exec.report.outcome = Outcome::Converged;
        }
        if gate_open && tol.r_tol > final_tol.r_tol {
            // Stability gate (see the module note): Newton only from a DR state whose tangent
            // is positive definite; otherwise `gate_interval` more DR steps, then check again.
            exec.report.gate_checks += 1;
            let a = ev.tangent(state);
            let definite = a.is_finite() && matches!(ev.factorize(), Ok(i) if i.negative == 0);
            if !definite {
                let free_run = Tolerances { r_tol: 0.0, u_tol: 0.0 };
                match relaxation.relax(ev, state, free_run, gate_interval, exec) {
                    DrExit::Diverged => return exec.report.outcome = Outcome::Diverged,
                    DrExit::Stopped(stop) => return exec.report.outcome = stop.into(),
                    DrExit::Met | DrExit::PhaseLimit => {}
                }
                continue;
            }
        }
        exec.switch(Phase::Nr, SwitchReason::TolerancesMet, tol.r_tol, tol.u_tol);
        // Where DR resumes after a Newton phase that fails (paper step 4); a trust-region
        // phase's own last state instead (below).
        let restart = (settings.newton == NewtonPhase::Newton).then(|| (state.clone(), relaxation.velocity().to_vec()));
        let reject_unstable = settings.unstable == UnstablePolicy::Reject && tol.r_tol > final_tol.r_tol;
        let end = match settings.newton {
            NewtonPhase::Newton => {
                let rules = PhaseRules {
                    r_tol: final_tol.r_tol,
                    max_iterations,
                    leave_on_sign_change: true,
                    reject_unstable,
                    step: settings.step,
                };
                phase(ev, state, &rules, exec)
            }
            NewtonPhase::TrustRegion => {
                // From a state that met DR's tolerances: Newton's step first (σ = 0), the
                // ratio test then sizes the region.
                let rules = trust_region::PhaseRules {
                    r_tol: final_tol.r_tol,
                    max_iterations,
                    reject_unstable,
                    initial_shift: 0.0,
                    mass_safety: mass.safety,
                };
                trust_region::phase(ev, state, &rules, exec)
            }
        };
        let reason = match end {
            PhaseEnd::Converged(inertia) => {
                exec.report.final_inertia = Some(inertia);
                return exec.report.outcome = Outcome::Converged;
            }
            PhaseEnd::Stopped(stop) => return exec.report.outcome = stop.into(),
            other => other.reason().expect("a phase that neither converged nor stopped left"),
        };
        if settings.start == NewtonStart::StabilityGate
            && matches!(reason, SwitchReason::UnstableEquilibrium | SwitchReason::DetSignChange)
        {
            gate_open = true;
        }
        match restart {
            Some((start, velocity)) => {
                *state = start;
                relaxation.set_velocity(&velocity);
            }
            // Every step the trust region took lowered Π: DR goes on from its last state, at
            // rest (the velocities belonged to the configuration it left).
            None => relaxation.set_velocity(&vec![0.0; relaxation.velocity().len()]),
        }
        tol = tightened(tol, settings.alpha, settings.beta);
        exec.switch(Phase::Dr, reason, tol.r_tol, tol.u_tol);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_det_sign_change_sends_the_hybrid_back_to_dr() {
        assert_eq!(switching_rule(3, 30, Some(1), -1), Some(SwitchReason::DetSignChange));
        assert_eq!(switching_rule(3, 30, Some(-1), 1), Some(SwitchReason::DetSignChange));
        assert_eq!(switching_rule(3, 30, Some(-1), -1), None);
        // The first iteration of a phase has nothing to compare with.
        assert_eq!(switching_rule(0, 30, None, -1), None);
    }

    #[test]
    fn an_exceeded_iteration_cap_sends_the_hybrid_back_to_dr() {
        assert_eq!(switching_rule(30, 30, Some(1), 1), Some(SwitchReason::IterationCap));
        assert_eq!(switching_rule(29, 30, Some(1), 1), None);
    }

    #[test]
    fn tolerances_shrink_by_alpha_and_beta() {
        let t = tightened(Tolerances { r_tol: 1e-5, u_tol: 1e-6 }, 0.1, 0.5);
        assert!((t.r_tol - 1e-6).abs() < 1e-21 && (t.u_tol - 5e-7).abs() < 1e-21);
    }
}
