//! Element kernels: the MITC4 shell, the finite-rotation kinematics of its nodal triads, and
//! the tension-field membrane law.

pub mod mitc4;
pub mod section;
pub mod tension_field;

use crate::math::vec3::V3;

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
}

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

#[cfg(test)]
mod tests;
