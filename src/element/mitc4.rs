//! MITC4 (Dvorkin & Bathe 1984), the paper's element (`[element] kind = "mitc4"`): the shell
//! core (`shell`) with the St. Venant–Kirchhoff membrane S = C E at the 2×2 Gauss points. It
//! locks under twist: a diagonal corrugation of a bilinear quad stretches its membrane
//! (design.md §2.1a).

use super::section::ShellSection;
use super::shell::{sym3_mul, GaussData, Membrane, Shell, ShellElement, Stiffness};
use crate::math::vec3::{dot, V3};

/// The St. Venant–Kirchhoff membrane at the Gauss points: n = D_m ê, W_g = ½ êᵀ D_m ê.
#[derive(Clone, Copy, Debug)]
pub struct SaintVenantKirchhoff;

impl Membrane for SaintVenantKirchhoff {
    type Current = ();

    #[inline(always)]
    fn current(&self, _: &[V3; 4], _: &[V3; 4]) {}

    #[inline(always)]
    fn resultant(&self, gp: &GaussData, e: [f64; 3]) -> (f64, [f64; 3]) {
        let n = sym3_mul(&gp.dm, e);
        (dot(e, n), n)
    }

    #[inline(always)]
    fn stiffness(&self, gp: &GaussData, e: [f64; 3], _: Stiffness) -> ([f64; 3], [f64; 6]) {
        (sym3_mul(&gp.dm, e), gp.dm)
    }
}

/// A MITC4 element.
pub type Mitc4 = ShellElement<SaintVenantKirchhoff>;

impl Mitc4 {
    /// Precompute the element from its reference nodes (mm) and unit directors.
    pub fn new(nodes: [usize; 4], x: [V3; 4], d: [V3; 4], section: &ShellSection) -> Result<Mitc4, String> {
        Ok(ShellElement { shell: Shell::new(nodes, x, d, section)?, membrane: SaintVenantKirchhoff })
    }
}
