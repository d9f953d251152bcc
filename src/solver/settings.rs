//! Solver choice and settings (typed, validated values), and the `[solver]` study parameters
//! they are read from (`param` registry).

use super::dr::{Damping, MassSettings};
use crate::param::{checks, InId, Kind, ParamDef, Params, Scope, Value};
use crate::scene::SceneKind;

/// The solution methods, chosen by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// DR (kinetic damping) to loose tolerances, then Newton; back to DR with tightened
    /// tolerances on a det K sign change or Newton's iteration cap (paper §IV).
    Hybrid,
    /// Dynamic relaxation with kinetic damping to the final tolerances.
    Kinetic,
    /// Dynamic relaxation with adaptive damping to the final tolerances.
    Adaptive,
    /// Plain Newton–Raphson by load control.
    Newton,
    /// Pseudo-transient continuation: shifted Newton steps (K + M/Δτ)Δu = r that must keep
    /// the shifted matrix positive definite and lower the potential (`ptc` module).
    Ptc,
    /// FIRE 2.0 on DR's fictitious mass (`dr::Damping::Fire`): no factorization.
    Fire,
    /// L-BFGS on Π preconditioned by the factor of PTC's shifted tangent, kept for many
    /// steps, with escapes along negative curvature (`quasi_newton` module).
    Lbfgs,
    /// Newton on Π in a trust region of the fictitious mass's norm, with steps of negative
    /// curvature where the inertia shows negative pivots (`trust_region` module).
    TrustRegion,
}

crate::param::spellings!(Method { Hybrid => "hybrid", Kinetic => "kinetic", Adaptive => "adaptive", Newton => "newton", Ptc => "ptc", Fire => "fire", Lbfgs => "lbfgs", TrustRegion => "trust_region" });

impl Method {
    /// True for the methods with Newton phases that a Newton-step policy applies to.
    pub fn has_newton_phases(self) -> bool {
        self == Method::Hybrid
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown method name.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown method '{name}' (expected one of: {known})", name = .0, known = Method::NAMES.join(", "))]
pub struct UnknownMethod(pub String);

impl std::str::FromStr for Method {
    type Err = UnknownMethod;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::from_name(s).ok_or_else(|| UnknownMethod(s.to_string()))
    }
}

/// How a Newton step is applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NewtonStep {
    /// The full step Δu of K Δu = r (the paper's Newton).
    Full,
    /// Backtracking on the total potential Π = W − λFᵀu (Armijo; `newton` module). An
    /// extension, study key `LINE_SEARCH`.
    EnergyLineSearch,
}

/// The iteration of the hybrid's Newton phases (issue 10, item 4: any relaxation pairs with
/// any Newton variant).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NewtonPhase {
    /// Newton–Raphson, K Δu = r, stepping as `HybridSettings::step` says; back to DR on a
    /// det K sign change (paper eq 11) or the iteration cap (the paper's).
    Newton,
    /// The trust-region Newton of method `trust_region` (`trust_region::phase`): every step
    /// lowers Π (ratio test) and steps along negative curvature where K is indefinite, so the
    /// det K sign rule has nothing to guard against; back to DR on the iteration cap, a failure
    /// or (`UnstablePolicy::Reject`) a saddle that no step leaves.
    TrustRegion,
}

// The choices of `NEWTON_PHASE`.
crate::param::spellings!(NewtonPhase { Newton => "newton", TrustRegion => "trust_region" });

/// What the hybrid does when Newton converges to an equilibrium with negative pivots.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnstablePolicy {
    /// Stop there, as the paper's rules do.
    Accept,
    /// Go back to DR with tightened tolerances, until they have shrunk to the final ones
    /// (an extension, on by default; `hybrid` module note).
    Reject,
}

/// When the hybrid may start Newton.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NewtonStart {
    /// Whenever the DR tolerances hold (the paper's rule).
    TolerancesMet,
    /// Once a Newton phase has ended on a det K sign change or an unstable equilibrium, only
    /// from DR states whose tangent is positive definite (the stability gate, on by default
    /// since 0.2.0; `hybrid` module note).
    StabilityGate,
}

/// The hybrid's switching rules (paper §IV) and their extensions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HybridSettings {
    /// Initial R_tol of the first DR phase (toggle 1e-5, membranes 1e-7).
    pub r_tol_initial: f64,
    /// Initial U_tol of the first DR phase.
    pub u_tol_initial: f64,
    /// R_tol ← α R_tol on every return to DR (paper eq 10).
    pub alpha: f64,
    /// U_tol ← β U_tol on every return to DR (paper eq 10).
    pub beta: f64,
    /// Damping of the DR phases (kinetic in the paper).
    pub relaxation: Damping,
    /// The Newton phases' iteration.
    pub newton: NewtonPhase,
    /// How the Newton phases step (`NewtonPhase::Newton`).
    pub step: NewtonStep,
    /// Newton converging to a saddle.
    pub unstable: UnstablePolicy,
    /// When Newton may start.
    pub start: NewtonStart,
}

impl Default for HybridSettings {
    fn default() -> Self {
        HybridSettings {
            r_tol_initial: 1e-7,
            u_tol_initial: 1e-7,
            alpha: 0.1,
            beta: 0.1,
            relaxation: Damping::Kinetic,
            newton: NewtonPhase::Newton,
            step: NewtonStep::Full,
            unstable: UnstablePolicy::Reject,
            start: NewtonStart::StabilityGate,
        }
    }
}

/// Budgets that end a solve (every method counts against all of them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Budget {
    /// DR steps, all DR phases together (DR methods and the hybrid); PTC steps (`ptc`).
    pub max_steps: usize,
    /// Newton iterations per Newton phase (the hybrid) or per load step (plain Newton).
    pub max_iterations: usize,
    /// Wall-clock limit of the whole solve, s (∞: none).
    pub max_wall_s: f64,
}

impl Default for Budget {
    fn default() -> Self {
        Budget { max_steps: 2_000_000, max_iterations: 30, max_wall_s: f64::INFINITY }
    }
}

/// Settings shared by all methods (each uses the ones that apply to it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverSettings {
    /// Which method.
    pub method: Method,
    /// Final tolerance on R (paper: 1e-10 for all methods).
    pub r_tol: f64,
    /// Final tolerance on U (DR methods).
    pub u_tol: f64,
    /// The hybrid's rules.
    pub hybrid: HybridSettings,
    /// Step, iteration and time budgets.
    pub budget: Budget,
    /// Plain Newton: number of equal load increments from the start state to λ.
    pub load_steps: usize,
    /// Fictitious mass of dynamic relaxation.
    pub mass: MassSettings,
    /// Record every n-th DR step in the history (Newton iterations are all recorded).
    pub history_stride: usize,
    /// Keep the state every n-th step for the ParaView series (0: none; `[output] vtu_stride`).
    pub snapshot_stride: usize,
    /// Threads evaluating elements inside this one solve (1: the calling thread). A run
    /// property, not a case parameter: results are bit-identical for any value.
    pub threads: usize,
    /// How `ptc` sets its pseudo-time step.
    pub ptc_controller: PtcController,
}

/// How pseudo-transient continuation sets Δτ after a step (`ptc` module; issue 10, item 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PtcController {
    /// By the ratio ρ of the actual to the predicted decrease of Π: ×4 for ρ > 0.75, ×2 for
    /// ρ > 0.25, kept otherwise (the default).
    Ratio,
    /// ×2 after every step that lowers Π (issue 10's prototype).
    Doubling,
    /// Switched evolution relaxation (Mulder & van Leer 1985): Δτ ×‖r_old‖/‖r_new‖.
    Ser,
}

// The choices of `PTC_CONTROLLER`.
crate::param::spellings!(PtcController { Ratio => "ratio", Doubling => "doubling", Ser => "ser" });

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            method: Method::Hybrid,
            r_tol: 1e-10,
            u_tol: 1e-10,
            hybrid: HybridSettings::default(),
            budget: Budget::default(),
            load_steps: 1,
            mass: MassSettings::default(),
            history_stride: 1,
            snapshot_stride: 0,
            threads: 1,
            ptc_controller: PtcController::Ratio,
        }
    }
}

impl SolverSettings {
    /// The settings of a case.
    pub fn from_params(p: &Params) -> SolverSettings {
        let method = p.text(&METHOD).parse().unwrap_or(Method::Hybrid);
        let step = if p.bool(&LINE_SEARCH) { NewtonStep::EnergyLineSearch } else { NewtonStep::Full };
        let d = SolverSettings::default();
        SolverSettings {
            method,
            r_tol: p.f64(&R_TOL),
            u_tol: p.f64(&U_TOL),
            hybrid: HybridSettings {
                r_tol_initial: p.f64(&R_TOL_INITIAL),
                u_tol_initial: p.f64(&U_TOL_INITIAL),
                alpha: p.f64(&ALPHA),
                beta: p.f64(&BETA),
                step,
                relaxation: Damping::from_name(p.text(&RELAXATION)).unwrap_or(Damping::Kinetic),
                newton: NewtonPhase::from_name(p.text(&NEWTON_PHASE)).unwrap_or(NewtonPhase::Newton),
                ..d.hybrid
            },
            budget: Budget {
                max_steps: p.usize(&MAX_STEPS),
                max_iterations: p.usize(&NR_MAX_ITER),
                max_wall_s: p.f64(&MAX_WALL_S),
            },
            history_stride: p.usize(&HISTORY_STRIDE),
            snapshot_stride: p.usize(&VTU_STRIDE),
            ptc_controller: PtcController::from_name(p.text(&PTC_CONTROLLER)).unwrap_or(PtcController::Ratio),
            ..d
        }
    }
}

/// The hybrid's initial tolerances per scene (design.md §3.3): toggle 1e-5, membranes 1e-7.
fn initial_tolerance(scene: SceneKind) -> Value {
    Value::Float(if scene.is_membrane() { 1e-7 } else { 1e-5 })
}

fn positive_or_infinite(v: &Value, _: SceneKind) -> Result<(), String> {
    let x = checks::float(v);
    if x > 0.0 && !x.is_nan() {
        Ok(())
    } else {
        Err(format!("must be > 0 s (inf: no limit), got {x}"))
    }
}

/// Solution method.
pub static METHOD: ParamDef = ParamDef {
    table: "solver",
    key: "method",
    column: Some("method"),
    kind: Kind::Choice(Method::NAMES),
    unit: "",
    doc: "hybrid (the paper's improved DR), kinetic or adaptive DR, plain Newton, ptc (pseudo-transient continuation), fire (FIRE 2.0), lbfgs (L-BFGS preconditioned by the shifted tangent's factor) or trust_region (trust-region Newton with negative curvature)",
    in_id: InId::Always,
    scope: Scope::Case,
    axis: None,
    range: false,
    // The race winner (issue 10, item 7; README "Every method with the sheared sheet's
    // default element"): stable on every raced case, energy at or below kinetic DR's.
    default: |_| Value::Text(Method::Lbfgs.name()),
    check: checks::any,
    applies: checks::every_scene,
    relevant: checks::always,
    label: None,
};

/// α of paper eq 10.
pub static ALPHA: ParamDef = ParamDef {
    key: "alpha",
    column: Some("alpha"),
    kind: Kind::Float,
    doc: "hybrid: R_tol <- alpha R_tol on every return to DR (paper eq 10), in (0, 1]",
    default: |_| Value::Float(HybridSettings::default().alpha),
    check: checks::fraction,
    ..METHOD
};

/// β of paper eq 10.
pub static BETA: ParamDef = ParamDef {
    key: "beta",
    column: Some("beta"),
    doc: "hybrid: U_tol <- beta U_tol on every return to DR (paper eq 10), in (0, 1]",
    default: |_| Value::Float(HybridSettings::default().beta),
    ..ALPHA
};

/// Initial R_tol of the hybrid.
pub static R_TOL_INITIAL: ParamDef = ParamDef {
    key: "r_tol_initial",
    column: Some("r_tol_initial"),
    doc: "hybrid: R_tol of the first DR phase (toggle 1e-5, membranes 1e-7)",
    default: initial_tolerance,
    check: checks::tolerance,
    ..ALPHA
};

/// Initial U_tol of the hybrid.
pub static U_TOL_INITIAL: ParamDef = ParamDef {
    key: "u_tol_initial",
    column: Some("u_tol_initial"),
    doc: "hybrid: U_tol of the first DR phase (as r_tol_initial)",
    ..R_TOL_INITIAL
};

/// Final R tolerance.
pub static R_TOL: ParamDef = ParamDef {
    key: "r_tol",
    column: Some("r_tol"),
    doc: "final tolerance on R = |r|^2/|F|^2 (paper eqs 6-7)",
    default: |_| Value::Float(SolverSettings::default().r_tol),
    ..R_TOL_INITIAL
};

/// Final U tolerance.
pub static U_TOL: ParamDef = ParamDef {
    key: "u_tol",
    column: Some("u_tol"),
    doc: "final tolerance on U = |du|^2/|u|^2 (paper eq 5; DR methods)",
    default: |_| Value::Float(SolverSettings::default().u_tol),
    ..R_TOL_INITIAL
};

/// Newton's iteration cap.
pub static NR_MAX_ITER: ParamDef = ParamDef {
    key: "nr_max_iter",
    column: Some("nr_max_iter"),
    kind: Kind::UInt,
    doc: "Newton iterations per Newton phase (hybrid) or per load step (newton)",
    default: |_| Value::UInt(Budget::default().max_iterations as u64),
    check: checks::at_least_one,
    ..METHOD
};

/// DR step budget.
pub static MAX_STEPS: ParamDef = ParamDef {
    key: "max_steps",
    column: Some("max_steps"),
    doc: "DR steps, all DR phases together (kinetic, adaptive, hybrid)",
    default: |_| Value::UInt(Budget::default().max_steps as u64),
    ..NR_MAX_ITER
};

/// Energy line search in the hybrid's Newton phases.
pub static LINE_SEARCH: ParamDef = ParamDef {
    key: "line_search",
    column: Some("line_search"),
    kind: Kind::Bool,
    doc: "hybrid: backtrack every Newton step on the total potential (an extension; off as in the paper)",
    in_id: InId::IfNotDefault,
    default: |_| Value::Bool(false),
    // Newton's phases only: where the Newton phase is relevant and is Newton's.
    relevant: |p| (NEWTON_PHASE.relevant)(p) && p.text(&NEWTON_PHASE) == NewtonPhase::Newton.name(),
    label: Some("line search"),
    ..METHOD
};

/// The iteration of the hybrid's Newton phases (issue 10, item 4).
pub static NEWTON_PHASE: ParamDef = ParamDef {
    key: "newton_phase",
    column: Some("newton_phase"),
    kind: Kind::Choice(NewtonPhase::NAMES),
    doc: "hybrid: the iteration of its Newton phases, newton (K du = r, the paper's; back to DR on a det K sign change or nr_max_iter) or trust_region (method trust_region's steps, which lower the potential and leave saddles; back to DR after nr_max_iter)",
    in_id: InId::IfNotDefault,
    default: |_| Value::Text(NewtonPhase::Newton.name()),
    relevant: |p| p.text(&METHOD).parse::<Method>().is_ok_and(Method::has_newton_phases),
    label: Some("newton"),
    ..METHOD
};

/// The hybrid's DR phases (issue 10, item 4: the hybrid composed of any relaxation and any
/// Newton phase, `NEWTON_PHASE`; kinetic as in the paper).
pub static RELAXATION: ParamDef = ParamDef {
    key: "relaxation",
    column: Some("relaxation"),
    kind: Kind::Choice(Damping::NAMES),
    doc: "hybrid: the damping of its DR phases, kinetic (the paper's), adaptive or fire",
    in_id: InId::IfNotDefault,
    default: |_| Value::Text(Damping::Kinetic.name()),
    relevant: |p| p.text(&METHOD) == Method::Hybrid.name(),
    label: Some("relaxation"),
    ..METHOD
};

/// PTC's step controller (issue 10, item 1: the controllers measured against each other).
pub static PTC_CONTROLLER: ParamDef = ParamDef {
    key: "ptc_controller",
    column: Some("ptc_controller"),
    kind: Kind::Choice(PtcController::NAMES),
    doc: "ptc: how the pseudo-time step grows, ratio (by actual over predicted decrease of the potential, the default), doubling (x2 per step, issue 10's prototype) or ser (switched evolution relaxation, x|r_old|/|r_new|)",
    in_id: InId::IfNotDefault,
    default: |_| Value::Text(PtcController::Ratio.name()),
    relevant: |p| p.text(&METHOD) == Method::Ptc.name(),
    label: Some("controller"),
    ..METHOD
};

/// Wall-clock limit per case.
pub static MAX_WALL_S: ParamDef = ParamDef {
    key: "max_wall_s",
    column: Some("max_wall_s"),
    kind: Kind::Float,
    unit: "s",
    doc: "wall-clock limit of one case's solve, s (inf: none); ends it with outcome wall_clock",
    in_id: InId::IfNotDefault,
    default: |_| Value::Float(f64::INFINITY),
    check: positive_or_infinite,
    ..METHOD
};

fn grid_sequence_check(v: &Value, _: SceneKind) -> Result<(), String> {
    match v {
        Value::UInt(n) if *n > MAX_GRID_SEQUENCE => {
            Err(format!("must be at most {MAX_GRID_SEQUENCE} (halvings of the mesh), got {n}"))
        }
        _ => Ok(()),
    }
}

/// Most halvings `grid_sequence` takes (2⁶ = 64 times coarser along each side).
const MAX_GRID_SEQUENCE: u64 = 6;

/// Nested iteration (grid sequencing): the case is solved first on its mesh coarsened n times
/// by 2 along each side, and each finer mesh starts from the coarser state, interpolated
/// (`study::case`, `scene::membrane::interpolate_grid`).
pub static GRID_SEQUENCE: ParamDef = ParamDef {
    key: "grid_sequence",
    column: Some("grid_sequence"),
    kind: Kind::UInt,
    doc: "membranes: solve first on the mesh with nx, ny halved n times and start each finer mesh from the coarser state, interpolated (0: no; counts and wall_s include every mesh)",
    in_id: InId::IfNotDefault,
    default: |_| Value::UInt(0),
    check: grid_sequence_check,
    applies: |s| s.membrane().is_some(),
    label: Some("grid sequence"),
    ..METHOD
};

/// History sampling.
pub static HISTORY_STRIDE: ParamDef = ParamDef {
    key: "history_stride",
    column: None,
    kind: Kind::UInt,
    doc: "record every n-th DR step in history.parquet (Newton iterations are all recorded)",
    in_id: InId::Never,
    scope: Scope::Study,
    default: |_| Value::UInt(1),
    check: checks::at_least_one,
    ..METHOD
};

/// States along the solve for ParaView: declared here, in `[output]`, because the solver keeps
/// them (`Executor::with_snapshots`); the runner writes them.
pub static VTU_STRIDE: ParamDef = ParamDef {
    table: "output",
    key: "vtu_stride",
    doc: "with vtu = true: also write the state every n-th step (DR steps and Newton iterations) as vtu/<case_id>.steps.pvd; 0: none",
    default: |_| Value::UInt(0),
    check: checks::any,
    ..HISTORY_STRIDE
};

/// The `[solver]` parameters, in registry order (and `[output] vtu_stride`).
pub static PARAMS: &[&ParamDef] = &[
    &METHOD,
    &ALPHA,
    &BETA,
    &R_TOL_INITIAL,
    &U_TOL_INITIAL,
    &R_TOL,
    &U_TOL,
    &NR_MAX_ITER,
    &MAX_STEPS,
    &NEWTON_PHASE,
    &LINE_SEARCH,
    &MAX_WALL_S,
    &HISTORY_STRIDE,
    &VTU_STRIDE,
    &RELAXATION,
    &PTC_CONTROLLER,
    &GRID_SEQUENCE,
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_solver_choice_a_study_spells_selects_that_variant() {
        // What a study spells must reach the settings: every spelling of `relaxation`,
        // `newton_phase` and `ptc_controller` selects its own variant through `from_params`
        // (a key read into the wrong field, or not read, fails), the defaults are the paper's
        // kinetic DR and Newton and the ratio controller, and each spelling names one variant.
        let mut p = Params::defaults(SceneKind::Shear);
        p.set(&METHOD, Value::Text(Method::Hybrid.name()));
        let d = SolverSettings::from_params(&p);
        assert_eq!(
            (d.hybrid.relaxation, d.hybrid.newton, d.ptc_controller),
            (Damping::Kinetic, NewtonPhase::Newton, PtcController::Ratio)
        );
        for v in Damping::ALL {
            p.set(&RELAXATION, Value::Text(v.name()));
            assert_eq!(SolverSettings::from_params(&p).hybrid.relaxation, v);
        }
        for v in NewtonPhase::ALL {
            p.set(&NEWTON_PHASE, Value::Text(v.name()));
            assert_eq!(SolverSettings::from_params(&p).hybrid.newton, v);
        }
        p.set(&METHOD, Value::Text(Method::Ptc.name()));
        for v in PtcController::ALL {
            p.set(&PTC_CONTROLLER, Value::Text(v.name()));
            assert_eq!(SolverSettings::from_params(&p).ptc_controller, v);
        }
        for (i, m) in Method::ALL.into_iter().enumerate() {
            assert_eq!((Method::NAMES[i], Method::from_name(m.name())), (m.name(), Some(m)));
        }
        assert_eq!(NewtonPhase::from_name("levenberg"), None);
        let unknown = "magic".parse::<Method>().unwrap_err().to_string();
        assert!(Method::NAMES.iter().all(|n| unknown.contains(n)), "{unknown}");
    }
}
