//! What a case will cost before it is solved (issue 31, item 5): its model's size
//! (`scene::size`) and a rough estimate of its solve time.
//!
//! The estimate is t ≈ a (N/10⁴)^b s for N free DOFs, a and b fitted to the `lbfgs` times
//! of each kind of model measured on this project's 2-core VM (2026-12-20/21, one case per
//! core), times the method's factor against `lbfgs` from the method races on the same
//! machine, times the levels of a load path. It is meant to tell minutes from hours: expect the
//! measured time within a factor of 2–3 (the descent's path, the pattern the sheet settles on
//! and the machine's load all move it).

use super::grid::Case;
use crate::param::SceneKind;
use crate::scene::ModelSize;
use crate::solver::Method;

/// One kind of model's rate: t ≈ a (N/10⁴)^b s with `lbfgs`.
#[derive(Clone, Copy, Debug)]
struct Rate {
    a: f64,
    b: f64,
}

/// The shells on the sheared sheet and on mesh files (`mitc4_rm`, δ = 3 mm, 0.10.0 on an idle
/// machine: 4.9 s at 14 880 DOFs, 480 s at 241 935; 2 mm, 60 165 DOFs: 39.7 s against 48.7
/// predicted).
const SHEAR: Rate = Rate { a: 2.55, b: 1.644 };
/// The shells on the stretched sheet (`mitc4`, δ = 25 mm: 9.5 s at 61 155 DOFs, 50.8 s at
/// 243 915; 0.10.0's race).
const TENSION: Rate = Rate { a: 1.06, b: 1.21 };
/// The tension-field membrane with `newton` (2026-12-21, one job, idle: the sheared sheet 0.65 s
/// at 5 952 DOFs, 13.6 s at 96 774).
const TENSION_FIELD: Rate = Rate { a: 1.14, b: 1.09 };
/// The toggle (tens of elements): a fraction of a second whatever the method.
const TOGGLE_SECONDS: f64 = 0.05;

/// A method's time against `lbfgs`'s on the same case (0.10.0's races on this machine, the
/// sheared sheet at 2 mm and the stretched sheet at 1.25 mm, geometric means rounded; for
/// `membrane_tf` newton is the reference and lbfgs about 20 times slower).
fn factor(method: Method, tension_field: bool) -> f64 {
    match (method, tension_field) {
        (Method::Newton, true) => 1.0,
        (Method::Ptc, true) => 1.3,
        (_, true) => 20.0,
        (Method::Lbfgs, false) => 1.0,
        (Method::Kinetic | Method::Fire, false) => 1.6,
        (Method::Hybrid, false) => 2.4,
        (Method::Ptc | Method::TrustRegion, false) => 3.8,
        // Thousands of times as many steps as kinetic DR (the paper's Table 3).
        (Method::Adaptive, false) => 100.0,
        // One factorization per iteration from the flat start; often no convergence.
        (Method::Newton, false) => 0.5,
    }
}

/// A case's size and estimated solve time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cost {
    /// The model's size.
    pub size: ModelSize,
    /// Estimated wall time of the case, s.
    pub seconds: f64,
}

/// The size and estimated time of a case (module note).
pub fn estimate(case: &Case) -> Cost {
    let size = crate::scene::size(&case.params, case.mesh_file.as_deref());
    let tension_field = crate::scene::elements::is_tension_field(&case.params);
    let rate = match (case.scene, tension_field) {
        (_, true) => Some(TENSION_FIELD),
        (SceneKind::Toggle, _) => None,
        (SceneKind::Tension, _) => Some(TENSION),
        (SceneKind::Shear | SceneKind::Mesh, _) => Some(SHEAR),
    };
    let levels = crate::scene::levels(&case.params).len() as f64;
    let one = match rate {
        None => TOGGLE_SECONDS,
        Some(r) => r.a * (size.dofs as f64 / 1e4).powf(r.b) * factor(case.solver.method, tension_field),
    };
    Cost { size, seconds: one * levels }
}

/// Seconds as a short duration: "40 s", "12 min", "3.5 h".
pub fn duration(seconds: f64) -> String {
    match seconds {
        s if s < 90.0 => format!("{s:.0} s"),
        s if s < 5400.0 => format!("{:.0} min", s / 60.0),
        s => format!("{:.1} h", s / 3600.0),
    }
}
