//! Method `lbfgs`: limited-memory BFGS on the total potential Π (Nocedal 1980; Nocedal &
//! Wright 2006, alg. 7.4), preconditioned by the LLᵀ of PTC's shifted tangent K + M/Δτ
//! (`ptc` module; M is DR's fictitious mass). It keeps a factorization for many steps.
//!
//! Why: PTC takes one factorization per step and a third of them are rejected; a residual
//! evaluation costs 1/30 (95 × 32) to 1/50 (2 mm) of a tangent and factorization. Any positive
//! definite H₀ makes p = H r a descent direction of Π (∇Π = −r), so a stale shifted factor
//! still serves: the L-BFGS pairs (s, y = r_old − r_new) correct it for the curvature met
//! since, and a line search on Π (Armijo, c₁ = 1e-4, backtracking by safeguarded quadratic
//! interpolation; doubling while Π falls almost linearly along p) sets the step. The factor is
//! renewed at the current state when the line search fails, after `MAX_BACKTRACKS`
//! backtracked searches in a row, after `LENGTHENED_REFACTOR` lengthened steps (Δτ ×16: the
//! shift is too large) or after `MAX_LAG` steps (Δτ ×4 if none backtracked); a failure or an
//! indefinite shift quarters Δτ, as in PTC.
//!
//! At R ≤ r_tol the unshifted tangent is factorized: with no negative pivot the state is a
//! stable equilibrium and the solve ends. Otherwise the direction of negative curvature is
//! found by inverse iteration with the smallest positive definite shift tried, x ← (K + σM)⁻¹Mx
//! (whose dominant eigenvalue 1/(λ_min + σ) belongs to K's lowest eigenpair, λ_min < 0), and
//! the state moves along ±x (the sign that does not raise Π to first order) by a doubling search
//! on Π; then the descent goes on (after a saddle found again beside the last one, until it is
//! at rest: `descent::EndGame`). So the method comes to rest only at a stable equilibrium, or
//! reports the saddle after `descent::MAX_ESCAPES` escapes (`descent::settle`).

use super::descent::{dot, factorize_shifted, settle, trial, EndGame};
use super::executor::Executor;
use super::problem::{Counted, Problem};
use super::ptc::{INITIAL_STEP, MAX_STEP};
use super::report::Outcome;
use crate::model::state::State;
use std::collections::VecDeque;

/// Pairs kept (Nocedal & Wright: 3–20 are usual).
const MEMORY: usize = 10;
/// Steps on one factorization before it is renewed.
const MAX_LAG: usize = 40;
/// Lengthened steps on one factorization before it is renewed with Δτ ×16 (its shift is then
/// too large: the steps are too short).
const LENGTHENED_REFACTOR: usize = 5;
/// Backtracked line searches in a row before the factorization is renewed.
const MAX_BACKTRACKS: usize = 4;
/// Armijo's sufficient-decrease constant.
const ARMIJO_C1: f64 = 1e-4;
/// Trial steps of one line search before it fails.
const MAX_TRIALS: usize = 12;
/// Doublings of an accepted full step while Π keeps falling almost linearly.
const MAX_DOUBLINGS: usize = 6;

/// The L-BFGS memory of (s, y, 1/yᵀs).
#[derive(Default)]
struct Memory {
    pairs: VecDeque<(Vec<f64>, Vec<f64>, f64)>,
}

impl Memory {
    /// Keep a pair when it has positive curvature (yᵀs > 0; BFGS stays positive definite).
    fn push(&mut self, s: Vec<f64>, y: Vec<f64>) {
        let ys = dot(&y, &s);
        if !(ys > 1e-12 * dot(&y, &y).sqrt() * dot(&s, &s).sqrt()) {
            return;
        }
        if self.pairs.len() == MEMORY {
            self.pairs.pop_front();
        }
        self.pairs.push_back((s, y, 1.0 / ys));
    }

    /// p = H r by the two-loop recursion, H₀ = the factorized shifted tangent's inverse.
    fn direction<P: Problem>(&self, ev: &mut Counted<P>, r: &[f64]) -> Vec<f64> {
        let mut q = r.to_vec();
        let mut alpha = vec![0.0; self.pairs.len()];
        for (i, (s, y, rho)) in self.pairs.iter().enumerate().rev() {
            alpha[i] = rho * dot(s, &q);
            q.iter_mut().zip(y).for_each(|(q, y)| *q -= alpha[i] * y);
        }
        let mut z = ev.solve_with(&q).to_vec();
        for (i, (s, y, rho)) in self.pairs.iter().enumerate() {
            let beta = rho * dot(y, &z);
            z.iter_mut().zip(s).for_each(|(z, s)| *z += (alpha[i] - beta) * s);
        }
        z
    }
}

/// Run L-BFGS from `state` to a stable equilibrium with R ≤ r_tol; accepted steps are counted
/// as the report's Newton iterations, bounded by `max_steps`.
pub fn solve<P: Problem>(
    ev: &mut Counted<P>,
    r_tol: f64,
    mass_safety: f64,
    max_steps: usize,
    state: &mut State,
    exec: &mut Executor,
) {
    state.apply_prescribed(ev.model(), ev.load_factor());
    let n = ev.r().len();
    let mut dtau = INITIAL_STEP;
    let mut mass = vec![0.0; n];
    let mut memory = Memory::default();
    let mut end = EndGame::default();
    let a = ev.residual(state);
    let (mut residual, mut energy) = (a.residual, a.energy);
    let mut r = ev.r().to_vec();
    let mut stale = true;
    let (mut lag, mut backtracks, mut lengthened) = (0, 0, 0usize);
    loop {
        if let Err(stop) = exec.check_clock() {
            exec.report.outcome = stop.into();
            return;
        }
        exec.report.residual = residual;
        exec.report.strain_energy = energy;
        if !residual.is_finite() || !energy.is_finite() {
            exec.report.outcome = Outcome::Diverged;
            return;
        }
        let potential0 = ev.potential(state, energy);
        if end.due(residual, r_tol, potential0) {
            // `settle` works on the state's tangent (the last evaluation was a residual).
            if !ev.tangent(state).is_finite() {
                exec.report.outcome = Outcome::Diverged;
                return;
            }
            if settle(ev, state, &r, &mut mass, mass_safety, dtau, &mut end, exec) {
                return;
            }
            // Escaped from a saddle: descend again from the moved state.
            let a = ev.residual(state);
            (residual, energy) = (a.residual, a.energy);
            r = ev.r().to_vec();
            memory = Memory::default();
            stale = true;
            continue;
        }
        if exec.report.nr_iterations >= max_steps {
            exec.report.outcome = Outcome::StepBudget;
            return;
        }
        if stale {
            if lengthened >= LENGTHENED_REFACTOR {
                dtau = (dtau * 16.0).min(MAX_STEP);
            } else if lag >= MAX_LAG && backtracks == 0 {
                dtau = (dtau * 4.0).min(MAX_STEP);
            }
            if !factorize_shifted(ev, state, &mut mass, mass_safety, &mut dtau) {
                exec.report.outcome = Outcome::Diverged;
                return;
            }
            // The tangent evaluation overwrote r with the same state's r.
            memory = Memory::default();
            (stale, lag, backtracks, lengthened) = (false, 0, 0, 0);
        }
        let p = memory.direction(ev, &r);
        let slope = -dot(&r, &p);
        if !(slope < 0.0) {
            // H lost positive definiteness to round-off: start again from the factor alone.
            dtau /= 4.0;
            stale = true;
            continue;
        }
        let (mut t, mut accepted) = (1.0, None);
        for _ in 0..MAX_TRIALS {
            let tr = trial(ev, state, &p, t);
            if tr.potential <= potential0 + ARMIJO_C1 * t * slope {
                accepted = Some(tr);
                break;
            }
            // Minimiser of the quadratic through Π(0), Π'(0) and Π(t), kept in [0.1 t, 0.5 t].
            let fall = if tr.potential.is_finite() {
                -slope * t * t / (2.0 * (tr.potential - potential0 - slope * t))
            } else {
                0.1 * t
            };
            t = fall.clamp(0.1 * t, 0.5 * t);
        }
        let Some(mut best) = accepted else {
            if end.rests(residual, r_tol) {
                continue;
            }
            dtau /= 4.0;
            stale = true;
            continue;
        };
        let mut r_best = ev.r().to_vec();
        if t == 1.0 {
            // Π fell by nearly the linear prediction: the step is short (a soft or negative
            // curvature direction); double it while Π keeps falling.
            let mut tt = 1.0;
            let mut lengthened_now = false;
            for _ in 0..MAX_DOUBLINGS {
                if best.potential - potential0 > 0.5 * tt * slope {
                    break;
                }
                tt *= 2.0;
                let tr = trial(ev, state, &p, tt);
                if !(tr.potential < best.potential) {
                    break;
                }
                best = tr;
                t = tt;
                r_best = ev.r().to_vec();
                lengthened_now = true;
            }
            lengthened += usize::from(lengthened_now);
        } else {
            backtracks += 1;
        }
        let s: Vec<f64> = p.iter().map(|p| t * p).collect();
        let y: Vec<f64> = r.iter().zip(&r_best).map(|(a, b)| a - b).collect();
        let u = ev.displacement_measure(&s, &best.state);
        end.stepped(potential0 - best.potential);
        memory.push(s, y);
        *state = best.state;
        (residual, energy, r) = (best.residual, best.energy, r_best);
        exec.nr_iteration(residual, u, state);
        lag += 1;
        if t >= 1.0 {
            backtracks = 0;
        }
        if backtracks >= MAX_BACKTRACKS || lag >= MAX_LAG || lengthened >= LENGTHENED_REFACTOR {
            stale = true;
        }
    }
}
