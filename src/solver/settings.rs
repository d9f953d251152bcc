//! Solver choice and settings (typed, validated values; the study layer maps TOML onto them).

use super::dr::MassSettings;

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
}

impl Method {
    /// All methods, in a stable order.
    pub const ALL: [Method; 4] = [Method::Hybrid, Method::Kinetic, Method::Adaptive, Method::Newton];

    /// The method's name in study files and outputs.
    pub fn name(self) -> &'static str {
        match self {
            Method::Hybrid => "hybrid",
            Method::Kinetic => "kinetic",
            Method::Adaptive => "adaptive",
            Method::Newton => "newton",
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown method name.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown method '{0}' (expected one of: hybrid, kinetic, adaptive, newton)")]
pub struct UnknownMethod(pub String);

impl std::str::FromStr for Method {
    type Err = UnknownMethod;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::ALL.iter().copied().find(|m| m.name() == s).ok_or_else(|| UnknownMethod(s.to_string()))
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
    /// Hybrid: initial R_tol of the first DR phase (toggle 1e-5, membranes 1e-7).
    pub r_tol_initial: f64,
    /// Hybrid: initial U_tol of the first DR phase.
    pub u_tol_initial: f64,
    /// Hybrid: R_tol ← α R_tol on every return to DR (paper eq 10).
    pub alpha: f64,
    /// Hybrid: U_tol ← β U_tol on every return to DR (paper eq 10).
    pub beta: f64,
    /// Newton's iteration cap (per Newton phase of the hybrid; per load step of plain Newton).
    pub nr_max_iter: usize,
    /// Budget of DR steps (all DR phases together).
    pub max_steps: usize,
    /// Plain Newton: number of equal load increments from the start state to λ.
    pub load_steps: usize,
    /// Fictitious mass of dynamic relaxation.
    pub mass: MassSettings,
    /// Record every n-th DR step in the history (Newton iterations are all recorded).
    pub history_stride: usize,
    /// Hybrid: when Newton converges to a state whose tangent has negative pivots, go back to
    /// DR (with tightened tolerances) instead of stopping at an unstable equilibrium.
    pub reject_unstable: bool,
    /// Hybrid, once a Newton phase ended on a det K sign change or an unstable equilibrium:
    /// Newton restarts only from DR states whose tangent is positive definite (checked every
    /// `mass.rebuild_interval` DR steps while the tolerances hold; `hybrid` module note).
    pub stability_gate: bool,
    /// Threads evaluating elements inside this one solve (1: the calling thread). A run
    /// property, not a case parameter: results are bit-identical for any value.
    pub threads: usize,
    /// Hybrid: its Newton steps backtrack on the total potential energy
    /// (`Newton::correct_with_line_search`); off by default, as in the paper.
    pub line_search: bool,
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            method: Method::Hybrid,
            r_tol: 1e-10,
            u_tol: 1e-10,
            r_tol_initial: 1e-7,
            u_tol_initial: 1e-7,
            alpha: 0.1,
            beta: 0.1,
            nr_max_iter: 30,
            max_steps: 2_000_000,
            load_steps: 1,
            mass: MassSettings::default(),
            history_stride: 1,
            reject_unstable: true,
            stability_gate: true,
            threads: 1,
            line_search: false,
        }
    }
}
