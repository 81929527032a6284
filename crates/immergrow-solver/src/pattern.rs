//! The sparsity pattern of the tangent, computed once per problem.
//!
//! Two dofs couple when their nodes belong to a common active cell, or when an additional
//! form (the ghost penalty, across a face) couples their nodes; couplings are node blocks of
//! 3 × 3. The pattern is stored column-compressed with sorted row indices (faer's layout),
//! so that assembly scatters element matrices straight into the value array without
//! triplets, and the symbolic factorisation is reused for every Newton iteration.

use crate::{DofMap, SolverError};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat, SymbolicSparseColMatRef};
use immergrow_mesh::LagrangeSpace;

/// A column-compressed pattern with sorted row indices.
#[derive(Debug, Clone)]
pub struct SparsityPattern {
    symbolic: SymbolicSparseColMat<u32>,
}

impl SparsityPattern {
    /// The pattern of the cells of `dofs` plus the node couplings `extra` (pairs of node
    /// ranks, coupled both ways).
    pub fn new(
        space: &LagrangeSpace<3>,
        dofs: &DofMap,
        extra: impl IntoIterator<Item = (usize, usize)>,
    ) -> Result<Self, SolverError> {
        Self::for_cells(space, dofs, dofs.active_cells(), extra)
    }

    /// As [`SparsityPattern::new`] with the couplings of the given active cells only (a
    /// process's own cells in a distributed run): the global dof numbering, the entries those
    /// cells touch.
    pub fn for_cells(
        space: &LagrangeSpace<3>,
        dofs: &DofMap,
        cells: &[usize],
        extra: impl IntoIterator<Item = (usize, usize)>,
    ) -> Result<Self, SolverError> {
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
        for list in neighbours.iter_mut() {
            list.sort_unstable();
            list.dedup();
        }
        let n = 3 * n_nodes;
        let mut col_ptr = Vec::with_capacity(n + 1);
        col_ptr.push(0);
        let total: usize = neighbours.iter().map(|l| 9 * l.len()).sum();
        // u32 indices halve the pattern's memory; they hold up to 4.29e9 entries (some 200 GB
        // of factor on a 3D grid, far beyond a direct solve).
        if total > u32::MAX as usize {
            return Err(SolverError::Inconsistent(format!(
                "the tangent has {total} entries, more than 32-bit indices address"
            )));
        }
        let mut row_idx = Vec::with_capacity(total);
        for list in &neighbours {
            for _component in 0..3 {
                for &b in list {
                    let b = 3 * b;
                    row_idx.extend([b, b + 1, b + 2]);
                }
                col_ptr.push(row_idx.len() as u32);
            }
        }
        let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        Ok(Self { symbolic })
    }

    /// Matrix dimension.
    pub fn dim(&self) -> usize {
        self.symbolic.nrows()
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.symbolic.row_idx().len()
    }

    /// Position of entry (row, col) in the value array, `None` outside the pattern.
    #[inline]
    pub fn position(&self, row: usize, col: usize) -> Option<usize> {
        let start = self.symbolic.col_ptr()[col] as usize;
        let rows = &self.symbolic.row_idx()[start..self.symbolic.col_ptr()[col + 1] as usize];
        rows.binary_search(&(row as u32)).ok().map(|k| start + k)
    }

    /// The node block of row node `row_node` and column node `col_node` (node ranks): the
    /// position `base` of entry (3 row_node, 3 col_node) and the length `len` of the columns
    /// of `col_node`, so that entry (3 row_node + i, 3 col_node + k) sits at `base + k len + i`
    /// (every column of a node holds the same node blocks, 3 rows each). `None` outside the
    /// pattern.
    #[inline]
    pub fn node_block(&self, row_node: usize, col_node: usize) -> Option<(usize, usize)> {
        let col_ptr = self.symbolic.col_ptr();
        let start = col_ptr[3 * col_node] as usize;
        let len = col_ptr[3 * col_node + 1] as usize - start;
        let rows = &self.symbolic.row_idx()[start..start + len];
        rows.binary_search(&((3 * row_node) as u32))
            .ok()
            .map(|k| (start + k, len))
    }

    /// The symbolic structure.
    pub fn symbolic(&self) -> SymbolicSparseColMatRef<'_, u32> {
        self.symbolic.as_ref()
    }

    /// The matrix with this pattern and `values` (one per stored entry), borrowed.
    pub fn matrix<'a>(&'a self, values: &'a [f64]) -> Result<SparseColMatRef<'a, u32, f64>, SolverError> {
        if values.len() != self.nnz() {
            return Err(SolverError::LengthMismatch {
                what: "the value array of the pattern",
                len: values.len(),
                expected: self.nnz(),
            });
        }
        Ok(SparseColMatRef::new(self.symbolic.as_ref(), values))
    }
}
