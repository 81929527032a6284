//! The sparsity pattern of the tangent of a [`DofMap`], computed once per problem.
//!
//! Two dofs couple when their nodes belong to a common active cell, or when an additional
//! form (the ghost penalty, across a face) couples their nodes; the pattern is the
//! [`SparsityPattern`] of 3 × 3 node blocks of [`immergrow_linalg`].

use crate::{DofMap, SolverError};
use immergrow_mesh::LagrangeSpace;

pub use immergrow_linalg::SparsityPattern;

/// The pattern of the cells of `dofs` plus the node couplings `extra` (pairs of node
/// ranks, coupled both ways).
pub fn for_dofs(
    space: &LagrangeSpace<3>,
    dofs: &DofMap,
    extra: impl IntoIterator<Item = (usize, usize)>,
) -> Result<SparsityPattern, SolverError> {
    for_cells(space, dofs, dofs.active_cells(), extra)
}

/// As [`for_dofs`] with the couplings of the given active cells only (a process's own cells
/// in a distributed run): the global dof numbering, the entries those cells touch.
pub fn for_cells(
    space: &LagrangeSpace<3>,
    dofs: &DofMap,
    cells: &[usize],
    extra: impl IntoIterator<Item = (usize, usize)>,
) -> Result<SparsityPattern, SolverError> {
    Ok(SparsityPattern::from_node_neighbours(node_neighbours(
        space, dofs, cells, extra,
    )?)?)
}

/// The pattern of a scalar field with one unknown per active node of `dofs` (numbered by
/// node rank): the couplings of its active cells plus the node couplings `extra`.
pub fn scalar_for_dofs(
    space: &LagrangeSpace<3>,
    dofs: &DofMap,
    extra: impl IntoIterator<Item = (usize, usize)>,
) -> Result<SparsityPattern, SolverError> {
    Ok(SparsityPattern::from_scalar_neighbours(node_neighbours(
        space,
        dofs,
        dofs.active_cells(),
        extra,
    )?)?)
}

/// The node ranks each active node couples to through `cells` and `extra`.
fn node_neighbours(
    space: &LagrangeSpace<3>,
    dofs: &DofMap,
    cells: &[usize],
    extra: impl IntoIterator<Item = (usize, usize)>,
) -> Result<Vec<Vec<u32>>, SolverError> {
    let n_nodes = dofs.active_nodes().len();
    let mut neighbours: Vec<Vec<u32>> = vec![Vec::new(); n_nodes];
    let mut nodes = vec![0; space.basis().n_local()];
    let mut ranks = Vec::with_capacity(nodes.len());
    for &cell in cells {
        space.cell_nodes(cell, &mut nodes);
        ranks.clear();
        for &node in &nodes {
            let r = dofs.node_rank(node);
            if r == crate::dofs::INACTIVE {
                return Err(SolverError::Inconsistent(format!(
                    "node {node} of active cell {cell} has no rank"
                )));
            }
            ranks.push(r as u32);
        }
        for &a in &ranks {
            neighbours[a as usize].extend_from_slice(&ranks);
        }
    }
    for (a, b) in extra {
        if a >= n_nodes || b >= n_nodes {
            return Err(SolverError::Inconsistent(format!(
                "coupling ({a}, {b}) names a node rank beyond {n_nodes}"
            )));
        }
        neighbours[a].push(b as u32);
        neighbours[b].push(a as u32);
    }
    Ok(neighbours)
}
