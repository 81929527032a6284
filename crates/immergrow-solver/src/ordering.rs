//! Nested-dissection orderings of a [`DofMap`]'s active dofs: the lattice ordering of
//! [`immergrow_linalg::ordering`] applied to the active nodes' lattice indices.

use immergrow_mesh::LagrangeSpace;

use crate::DofMap;

pub use immergrow_linalg::ordering::LEAF_NODES;

/// The dof permutation `perm[new] = old` of nested dissection for the active nodes of
/// `dofs` on the lattice of `space`.
pub fn nested_dissection(space: &LagrangeSpace<3>, dofs: &DofMap) -> Vec<usize> {
    nested_dissection_with(space, dofs, &[])
}

/// As [`nested_dissection`], with extra node couplings `extra` (pairs of node ranks, both
/// ways) beyond those of the cells.
pub fn nested_dissection_with(space: &LagrangeSpace<3>, dofs: &DofMap, extra: &[(usize, usize)]) -> Vec<usize> {
    let lattice: Vec<[usize; 3]> = dofs
        .active_nodes()
        .iter()
        .map(|&node| space.node_multi_index(node))
        .collect();
    immergrow_linalg::ordering::nested_dissection(&lattice, space.degree(), extra)
}
