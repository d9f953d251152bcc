//! Element kernels: the MITC4 shell, the finite-rotation kinematics of its nodal triads, and
//! the tension-field membrane law.

pub mod mitc4;
pub mod rotation;
pub mod tension_field;

use crate::model::state::State;
use crate::model::Model;
use crate::param::{checks, InId, Kind, ParamDef, Params, Scope, Value};
use crate::scene::SceneKind;
use crate::vec3::V3;

/// How the four-node shell interpolates its strains.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Formulation {
    /// MITC4 (Dvorkin & Bathe 1984), the paper's element: transverse shear tied at A, B, C, D,
    /// membrane strains at the Gauss points. Locks under twist (design.md §2.1a).
    #[default]
    Mitc4,
    /// MITC4 with the squared bilinear twist taken off the membrane strains (`mitc4::Twist`):
    /// an experimental remedy, measured against the corrugation test (README).
    Mitc4NoTwist,
    /// MITC4 bending and transverse shear with the membrane strains taken at the centre alone
    /// (one-point quadrature) and stabilised against its hourglass modes by their assumed
    /// linear strains (`mitc4::ReducedMembrane`): the twist of a bilinear surface does not
    /// enter the membrane energy, so the element can corrugate across its mesh lines without
    /// stretching (design.md §2.1a; README, corrugation table).
    Mitc4Rm,
    /// The MITC4 membrane part alone with the tension-field law (`tension_field`): no bending,
    /// no transverse shear, no compression. The scenes hold it in its plane (u_z and the
    /// rotations fixed): the in-plane state of a wrinkled sheet, not its wrinkles.
    MembraneTf,
}

/// Default η of the tension-field law, `[element] slack_stiffness`.
pub const DEFAULT_SLACK_STIFFNESS: f64 = 1e-3;

crate::param::spellings!(Formulation { Mitc4 => "mitc4", Mitc4NoTwist => "mitc4_notwist", Mitc4Rm => "mitc4_rm", MembraneTf => "membrane_tf" });

impl Formulation {
    /// The shell formulations (bending and shear), which the shell benchmarks verify.
    pub const SHELLS: [Formulation; 3] = [Formulation::Mitc4, Formulation::Mitc4NoTwist, Formulation::Mitc4Rm];

    /// The tension-field membrane: in-plane, translations only.
    pub fn is_tension_field(self) -> bool {
        self == Formulation::MembraneTf
    }

    /// The formulation a scene gets when its study names none, by measurement (README, "Which
    /// element the membranes need"): the sheared sheet, whose wrinkles cross the mesh lines at
    /// 45°, takes `mitc4_rm`, which does not lock there; the stretched sheet, whose wrinkles
    /// run along them (no locking: the corrugation test's 0° rows are the same for both),
    /// keeps `mitc4`, because the hybrid with `mitc4_rm` stops on the flat saddle at the
    /// paper's 2.5 mm mesh; the toggle keeps the paper's `mitc4`.
    pub fn default_in(scene: SceneKind) -> Formulation {
        match scene {
            // A user's sheet may have its crests across the mesh lines: the element without
            // membrane locking under twist.
            SceneKind::Shear | SceneKind::Mesh => Formulation::Mitc4Rm,
            SceneKind::Tension | SceneKind::Toggle => Formulation::Mitc4,
        }
    }

    /// The formulation of a case.
    pub fn from_params(p: &Params) -> Formulation {
        Formulation::from_name(p.text(&KIND)).unwrap_or_default()
    }
}

/// `[element] kind`.
pub static KIND: ParamDef = ParamDef {
    table: "element",
    key: "kind",
    column: Some("element"),
    kind: Kind::Choice(Formulation::NAMES),
    unit: "",
    doc: "element: mitc4 (the paper's shell), mitc4_notwist (experimental: the bilinear twist taken off the membrane strains), mitc4_rm (one-point membrane quadrature with assumed-strain hourglass stabilisation: no membrane locking under twist) or membrane_tf (tension-field membrane, in-plane, membranes only)",
    // Ids of 0.2.0 (all MITC4) stay what they were; cases that take 0.5.0's default for the
    // sheared sheet (mitc4_rm) carry it in their ids.
    in_id: InId::Unless(Value::Text("mitc4")),
    scope: Scope::Case,
    axis: None,
    range: false,
    default: |scene| Value::Text(Formulation::default_in(scene).name()),
    check: |v, scene| match v {
        Value::Text(name) if *name == Formulation::MembraneTf.name() && scene.membrane().is_none() => Err("membrane_tf is an in-plane membrane: it applies to the built-in membrane scenes (shear, tension), not to the toggle or a mesh file".into()),
        _ => Ok(()),
    },
    applies: checks::every_scene,
    relevant: checks::always,
    label: None,
};

/// Default ε_hg of `mitc4_rm`, `[element] hourglass_stiffness`.
pub const DEFAULT_HOURGLASS_STIFFNESS: f64 = 0.01;

/// The formulations' own constants: the `[element]` keys other than `kind`, each relevant to
/// one formulation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElementConstants {
    /// η of the tension-field law (`membrane_tf`; `tension_field`).
    pub slack_stiffness: f64,
    /// ε_hg of the one-point membrane (`mitc4_rm`; `mitc4::ReducedMembrane`).
    pub hourglass_stiffness: f64,
}

impl Default for ElementConstants {
    fn default() -> Self {
        ElementConstants { slack_stiffness: DEFAULT_SLACK_STIFFNESS, hourglass_stiffness: DEFAULT_HOURGLASS_STIFFNESS }
    }
}

impl ElementConstants {
    /// The constants of a case.
    pub fn from_params(p: &Params) -> ElementConstants {
        ElementConstants { slack_stiffness: p.f64(&SLACK_STIFFNESS), hourglass_stiffness: p.f64(&HOURGLASS_STIFFNESS) }
    }
}

/// Whether a case uses the one-point membrane.
pub fn is_reduced_membrane(p: &Params) -> bool {
    Formulation::from_params(p) == Formulation::Mitc4Rm
}

/// Whether a case uses the tension-field membrane.
pub fn is_tension_field(p: &Params) -> bool {
    Formulation::from_params(p).is_tension_field()
}

/// `[element] slack_stiffness`: η of the tension-field law.
pub static SLACK_STIFFNESS: ParamDef = ParamDef {
    table: "element",
    key: "slack_stiffness",
    column: Some("slack_stiffness"),
    kind: Kind::Float,
    unit: "",
    doc: "tension-field law: the stiffness left to slack and wrinkled directions, as a fraction eta of the elastic one (membrane_tf only)",
    in_id: InId::IfNotDefault,
    scope: Scope::Case,
    axis: None,
    range: false,
    default: |_| Value::Float(DEFAULT_SLACK_STIFFNESS),
    check: |v, _| match v {
        Value::Float(x) if x.is_finite() && *x >= 0.0 && *x < 1.0 => Ok(()),
        v => Err(format!("must be a finite fraction in [0, 1), got {}", v.canonical())),
    },
    applies: |s| s.membrane().is_some(),
    relevant: is_tension_field,
    label: None,
};

/// `[element] hourglass_stiffness`: ε_hg of `mitc4_rm`.
pub static HOURGLASS_STIFFNESS: ParamDef = ParamDef {
    table: "element",
    key: "hourglass_stiffness",
    column: Some("hourglass_stiffness"),
    kind: Kind::Float,
    unit: "",
    doc: "mitc4_rm: stiffness of the membrane hourglass modes, as a fraction of the assumed-strain (in-plane bending) stiffness (mitc4_rm only)",
    in_id: InId::IfNotDefault,
    scope: Scope::Case,
    axis: None,
    range: false,
    default: |_| Value::Float(DEFAULT_HOURGLASS_STIFFNESS),
    check: |v, _| match v {
        Value::Float(x) if x.is_finite() && *x > 0.0 && *x <= 1.0 => Ok(()),
        v => Err(format!("must be a finite fraction in (0, 1], got {}", v.canonical())),
    },
    applies: checks::every_scene,
    relevant: is_reduced_membrane,
    label: None,
};

/// The element parameters, in registry order.
pub static PARAMS: &[&ParamDef] = &[&KIND, &SLACK_STIFFNESS, &HOURGLASS_STIFFNESS];

/// Current kinematics of one element's four nodes, gathered by the caller into a stack value.
#[derive(Clone, Copy, Debug, Default)]
pub struct ElementKinematics {
    /// Current positions xₖ = Xₖ + uₖ, mm.
    pub x: [V3; 4],
    /// Current directors dₖ = v₃ₖ.
    pub d: [V3; 4],
    /// Current v₁ₖ (axis of α).
    pub v1: [V3; 4],
    /// Current v₂ₖ (axis of β).
    pub v2: [V3; 4],
}

impl ElementKinematics {
    /// Gather the element's nodes from a state.
    #[inline]
    pub fn gather(model: &Model, state: &State, nodes: &[usize; 4]) -> ElementKinematics {
        let mut k = ElementKinematics::default();
        for (c, &n) in nodes.iter().enumerate() {
            let x0 = model.mesh.nodes[n];
            let u = state.displacement[n];
            k.x[c] = [x0[0] + u[0], x0[1] + u[1], x0[2] + u[2]];
            let t = &state.triads[n];
            k.d[c] = t.v3;
            k.v1[c] = t.v1;
            k.v2[c] = t.v2;
        }
        k
    }
}

#[cfg(test)]
mod tests;
