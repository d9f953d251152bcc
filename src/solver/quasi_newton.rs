//! Method `lbfgs`: limited-memory BFGS on the total potential Π (Nocedal 1980; Nocedal &
//! Wright 2006, alg. 7.4), preconditioned by the LDLᵀ of PTC's shifted tangent K + M/Δτ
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
//! on Π; then the descent goes on. So the method comes to rest only at a stable equilibrium,
//! or reports the saddle after `MAX_ESCAPES` escapes.

use super::descent::{curvature_length, dot, factorize_shifted, lowest_mode, trial};
use super::executor::Executor;
use super::linear::Inertia;
use super::problem::{Counted, Problem};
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
/// Escapes from saddles before the saddle is reported.
const MAX_ESCAPES: usize = 20;
/// The first pseudo-time step Δτ (as PTC).
const INITIAL_STEP: f64 = 1.0;
/// Largest Δτ (as PTC).
const MAX_STEP: f64 = 1e16;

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
pub fn solve<P: Problem>(ev: &mut Counted<P>, r_tol: f64, mass_safety: f64, max_steps: usize, state: &mut State, exec: &mut Executor) {
    state.apply_prescribed(ev.model(), ev.load_factor());
    let n = ev.r().len();
    let mut dtau = INITIAL_STEP;
    let mut mass = vec![0.0; n];
    let mut memory = Memory::default();
    let mut escapes = 0;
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
        if residual <= r_tol {
            match stability(ev, state, &mut mass, mass_safety, dtau) {
                Stability::Stable(inertia) => {
                    exec.report.final_inertia = Some(inertia);
                    exec.report.outcome = Outcome::Converged;
                    return;
                }
                Stability::Failed => {
                    exec.report.outcome = Outcome::Diverged;
                    return;
                }
                Stability::Saddle(inertia, x) => {
                    if escapes == MAX_ESCAPES || !escape(ev, state, &r, &x) {
                        exec.report.final_inertia = Some(inertia);
                        exec.report.outcome = Outcome::Converged;
                        return;
                    }
                    escapes += 1;
                    let a = ev.residual(state);
                    (residual, energy) = (a.residual, a.energy);
                    r = ev.r().to_vec();
                    memory = Memory::default();
                    stale = true;
                    continue;
                }
            }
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
        let potential0 = ev.potential(state, energy);
        let (mut t, mut accepted) = (1.0, None);
        for _ in 0..MAX_TRIALS {
            let tr = trial(ev, state, &p, t);
            if tr.potential <= potential0 + ARMIJO_C1 * t * slope {
                accepted = Some(tr);
                break;
            }
            // Minimiser of the quadratic through Π(0), Π'(0) and Π(t), kept in [0.1 t, 0.5 t].
            let fall = if tr.potential.is_finite() { -slope * t * t / (2.0 * (tr.potential - potential0 - slope * t)) } else { 0.1 * t };
            t = fall.clamp(0.1 * t, 0.5 * t);
        }
        let Some(mut best) = accepted else {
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

enum Stability {
    Stable(Inertia),
    /// Negative pivots, and the direction of the lowest eigenvalue.
    Saddle(Inertia, Vec<f64>),
    Failed,
}

/// Inertia of K at the state and, if it has negative pivots, its direction of negative curvature.
fn stability<P: Problem>(ev: &mut Counted<P>, state: &State, mass: &mut [f64], mass_safety: f64, dtau: f64) -> Stability {
    let a = ev.tangent(state);
    let Ok(inertia) = ev.factorize() else { return Stability::Failed };
    if !a.is_finite() {
        return Stability::Failed;
    }
    if inertia.negative == 0 {
        return Stability::Stable(inertia);
    }
    ev.gerschgorin_mass(mass_safety, mass);
    match lowest_mode(ev, mass, 1.0 / dtau) {
        Some((_, x)) => Stability::Saddle(inertia, x),
        None => Stability::Failed,
    }
}
/// Move the state along ±x (‖x‖_M = 1) while Π falls. x must have negative curvature,
/// λ = xᵀKx < 0 with K the workspace's tangent at the state (an inverse iteration that has not
/// separated the lowest mode may return a direction of positive curvature). The first length is
/// `descent::curvature_length`, halved until Π falls and then doubled while it keeps falling;
/// false when no move lowers Π.
fn escape<P: Problem>(ev: &mut Counted<P>, state: &mut State, r: &[f64], x: &[f64]) -> bool {
    let lambda = dot(x, &ev.tangent_times(x));
    if !(lambda < 0.0) {
        return false;
    }
    let sign = if dot(r, x) >= 0.0 { 1.0 } else { -1.0 };
    let p: Vec<f64> = x.iter().map(|v| sign * v).collect();
    let a = ev.residual(state);
    let potential0 = ev.potential(state, a.energy);
    let mut t = curvature_length(lambda, potential0);
    let mut best = None;
    for _ in 0..MAX_TRIALS {
        let tr = trial(ev, state, &p, t);
        if tr.potential < potential0 {
            best = Some(tr);
            break;
        }
        t *= 0.5;
    }
    let Some(mut best) = best else { return false };
    for _ in 0..30 {
        let tr = trial(ev, state, &p, 2.0 * t);
        if !(tr.potential < best.potential) {
            break;
        }
        best = tr;
        t *= 2.0;
    }
    *state = best.state;
    true
}

