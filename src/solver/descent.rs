//! Pieces shared by the methods that descend the total potential Π = W − λFᵀu with shifted
//! factorizations (`quasi_newton`, `trust_region`, `ptc`): an iteration's tangent, trial
//! states, the positive definite shift K + M/Δτ (PTC's, `ptc` module) and the lengths and
//! norms of their steps. How a descent ends, at a stable state or by escaping a saddle, is
//! `saddle`'s.

use super::newton::PhaseEnd;
use super::problem::{Counted, Evaluation, Problem};
use super::report::{SolveReport, SwitchReason};
use crate::model::state::State;

/// Indefinite shifts in a row before a method gives up (Δτ has then shrunk by 4⁶⁰).
pub const MAX_REJECTIONS: usize = 60;
/// The start of an iteration of a method that assembles the tangent at every step (PTC, the
/// trust region): K, r, R and W at the state, R and W into the report. Err when the evaluation
/// is not finite (`PhaseEnd::Left(Diverged)`); `PhaseEnd::outcome` is then the solve's outcome.
/// (The executor has checked the clock before the iteration.)
pub fn tangent_iteration<P: Problem>(
    ev: &mut Counted<P>,
    state: &State,
    report: &mut SolveReport,
) -> Result<Evaluation, PhaseEnd> {
    let a = ev.tangent(state);
    report.residual = a.residual;
    report.strain_energy = a.energy;
    if !a.is_finite() {
        return Err(PhaseEnd::Left(SwitchReason::Diverged));
    }
    Ok(a)
}

/// The first length t of a step along a direction z (‖z‖_M = 1) of negative curvature
/// λ = zᵀKz < 0: the one whose predicted decrease ½|λ|t² is 1e-6 of |Π|; a search or the ratio
/// test then sizes it.
pub fn curvature_length(lambda: f64, potential: f64) -> f64 {
    (2e-6 * potential.abs().max(f64::MIN_POSITIVE) / -lambda).sqrt()
}

/// aᵀb.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// ‖x‖_M = (Σ Mᵢ xᵢ²)^½, the norm of DR's fictitious mass.
pub fn mass_norm(mass: &[f64], x: &[f64]) -> f64 {
    x.iter().zip(mass).map(|(x, m)| m * x * x).sum::<f64>().sqrt()
}

/// A trial state: the state moved by t·p, its potential (∞ if not finite), R and W.
pub struct Trial {
    /// The moved state.
    pub state: State,
    /// Π at it.
    pub potential: f64,
    /// R at it.
    pub residual: f64,
    /// W at it.
    pub energy: f64,
}

/// Evaluate the state moved by t·p (one residual evaluation; the workspace's r is the trial's).
pub fn trial<P: Problem>(ev: &mut Counted<P>, state: &State, p: &[f64], t: f64) -> Trial {
    let mut s = state.clone();
    s.apply_increment(ev.model(), p, t);
    let a = ev.residual(&s);
    let potential = if s.is_finite() && a.is_finite() { ev.potential(&s, a.energy) } else { f64::INFINITY };
    Trial { state: s, potential, residual: a.residual, energy: a.energy }
}

/// Whether K + σM (K the last assembled tangent) is positive definite (`definite_with_shift`:
/// LLᵀ, which gives up at the first pivot ≤ 0); when true its factor is in the workspace.
pub fn definite<P: Problem>(ev: &mut Counted<P>, mass: &[f64], sigma: f64) -> bool {
    matches!(ev.definite_with_shift(mass, sigma), Ok(true))
}

/// Tangent at the state, M from it (Gerschgorin, `Counted::gerschgorin_mass`) and the LLᵀ of
/// K + M/Δτ, Δτ quartered until it is positive definite; false when no shift is.
pub fn factorize_shifted<P: Problem>(
    ev: &mut Counted<P>,
    state: &State,
    mass: &mut [f64],
    mass_safety: f64,
    dtau: &mut f64,
) -> bool {
    let a = ev.tangent(state);
    if !a.is_finite() {
        return false;
    }
    ev.gerschgorin_mass(mass_safety, mass);
    for _ in 0..MAX_REJECTIONS {
        if definite(ev, mass, 1.0 / *dtau) {
            return true;
        }
        *dtau /= 4.0;
    }
    false
}
