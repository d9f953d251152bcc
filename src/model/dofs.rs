//! Degrees of freedom: five per node — translations u_x, u_y, u_z (mm) and the rotations
//! α about v₁ and β about v₂ (rad) of the node's current triad — each free, fixed or
//! prescribed.

/// Local DOF index within a node.
pub const UX: usize = 0;
/// Local DOF index of u_y.
pub const UY: usize = 1;
/// Local DOF index of u_z.
pub const UZ: usize = 2;
/// Local DOF index of the rotation α about v₁.
pub const ROT1: usize = 3;
/// Local DOF index of the rotation β about v₂.
pub const ROT2: usize = 4;
/// DOFs per node.
pub const DOFS_PER_NODE: usize = 5;

/// What one DOF does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Dof {
    /// Unknown, with its equation number.
    Free(usize),
    /// Held at zero.
    Fixed,
    /// Translation held at `value × load factor` (mm).
    Prescribed(f64),
}

/// The DOF map: one `Dof` per (node, local DOF) and the number of equations.
#[derive(Clone, Debug)]
pub struct DofMap {
    dofs: Vec<[Dof; DOFS_PER_NODE]>,
    n_free: usize,
    prescribed_motion: bool,
    /// Per node, the first equation number at or after it (n_nodes + 1 entries): the free
    /// DOFs of nodes a..b are the equations first[a]..first[b].
    first: Vec<usize>,
}

impl DofMap {
    /// Number equations in node order over the given per-node DOF kinds (Free numbers ignored).
    pub(crate) fn number(mut dofs: Vec<[Dof; DOFS_PER_NODE]>) -> DofMap {
        let mut n = 0;
        let mut first = Vec::with_capacity(dofs.len() + 1);
        for node in dofs.iter_mut() {
            first.push(n);
            for d in node.iter_mut() {
                if let Dof::Free(_) = d {
                    *d = Dof::Free(n);
                    n += 1;
                }
            }
        }
        first.push(n);
        let prescribed_motion = dofs.iter().flatten().any(|d| matches!(d, Dof::Prescribed(v) if *v != 0.0));
        DofMap { dofs, n_free: n, prescribed_motion, first }
    }

    /// The same map with `local` of each listed node prescribed at its value (mm at λ = 1).
    pub fn with_prescribed(&self, local: usize, values: &[(usize, f64)]) -> DofMap {
        let mut dofs = self.dofs.clone();
        for &(node, value) in values {
            dofs[node][local] = Dof::Prescribed(value);
        }
        DofMap::number(dofs)
    }

    /// Number of free DOFs (equations).
    pub fn n_free(&self) -> usize {
        self.n_free
    }

    /// The DOF of a node.
    #[inline]
    pub fn dof(&self, node: usize, local: usize) -> Dof {
        self.dofs[node][local]
    }

    /// Equation number of a node's DOF, if free.
    #[inline]
    pub fn equation(&self, node: usize, local: usize) -> Option<usize> {
        match self.dofs[node][local] {
            Dof::Free(e) => Some(e),
            _ => None,
        }
    }

    /// The equation numbers of a node's DOFs (None where not free). A node whose DOFs are all
    /// free, as nearly every node of a sheet is, has the equations first[n] + k, read from
    /// `first` alone: the nodal passes of a step need not read the node's `Dof`s.
    #[inline]
    pub fn node_equations(&self, node: usize) -> [Option<usize>; DOFS_PER_NODE] {
        let e0 = self.first[node];
        if self.first[node + 1] - e0 == DOFS_PER_NODE {
            std::array::from_fn(|k| Some(e0 + k))
        } else {
            std::array::from_fn(|k| self.equation(node, k))
        }
    }

    /// The equations of the free DOFs of nodes `nodes` (equations are numbered node by node).
    pub fn equations(&self, nodes: std::ops::Range<usize>) -> std::ops::Range<usize> {
        self.first[nodes.start]..self.first[nodes.end]
    }

    /// An equation-ordered vector cut into the pieces of a nodal pass: per range of
    /// `crate::parallel::NODE_PIECE` nodes, its entries for those nodes' free DOFs.
    pub fn node_pieces<'a, T>(&self, mut v: &'a mut [T]) -> Vec<(std::ops::Range<usize>, &'a mut [T])> {
        crate::parallel::ranges(self.n_nodes(), crate::parallel::NODE_PIECE)
            .map(|nodes| {
                let (head, tail) = std::mem::take(&mut v).split_at_mut(self.equations(nodes.clone()).len());
                v = tail;
                (nodes, head)
            })
            .collect()
    }

    /// True when some DOF is prescribed to a non-zero value (displacement control).
    pub fn has_prescribed_motion(&self) -> bool {
        self.prescribed_motion
    }

    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.dofs.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_nodes_equations_read_from_the_numbering_are_its_dofs_equations() {
        // Nodes with every DOF free, none, and each mix of fixed and prescribed DOFs, in an
        // order where a fully free node follows and precedes constrained ones.
        let f = Dof::Free(0);
        let kinds = vec![
            [f; DOFS_PER_NODE],
            [Dof::Fixed, f, Dof::Prescribed(2.0), f, f],
            [f; DOFS_PER_NODE],
            [Dof::Fixed; DOFS_PER_NODE],
            [f, f, f, f, Dof::Fixed],
            [f; DOFS_PER_NODE],
            [Dof::Prescribed(0.0), f, f, f, f],
        ];
        let map = DofMap::number(kinds);
        // Free DOFs per node: 5, 3, 5, 0, 4, 5, 4.
        assert_eq!(map.n_free(), 26);
        for n in 0..map.n_nodes() {
            let expected: Vec<_> = (0..DOFS_PER_NODE).map(|k| map.equation(n, k)).collect();
            assert_eq!(map.node_equations(n).to_vec(), expected, "node {n}");
        }
    }
}
