//! External loads at load factor λ = 1: nodal forces (N), nodal moments (N·mm), consistent
//! nodal forces of a uniform load per unit reference area (N/mm²); all scale with λ.

use crate::math::vec3::V3;

/// The load pattern at λ = 1.
#[derive(Clone, Debug, Default)]
pub struct Loads {
    /// (node, global force vector), N.
    pub forces: Vec<(usize, V3)>,
    /// (node, global moment vector), N·mm. Projected on the node's current v₁, v₂: exact for
    /// a moment about a fixed axis that stays in the tangent plane (planar bending).
    pub moments: Vec<(usize, V3)>,
}
