//! The block sparsity pattern of a tangent with a fixed number of dofs per node: three for a
//! displacement, one for a scalar field.
//!
//! Couplings are node blocks of d × d (d dofs per node): node b couples to node a when b is
//! one of a's neighbours. The pattern is stored column-compressed with sorted row indices (faer's
//! layout), so that assembly scatters element matrices straight into the value array without
//! triplets, and the symbolic factorisation is reused for every Newton iteration. Indices
//! are 32-bit.

use crate::LinalgError;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat, SymbolicSparseColMatRef};

/// A column-compressed pattern of d × d node blocks (d = 3 or 1 dofs per node) with sorted
/// row indices.
#[derive(Debug, Clone)]
pub struct SparsityPattern {
    symbolic: SymbolicSparseColMat<u32>,
    /// Dofs per node, d.
    block: usize,
}

impl SparsityPattern {
    /// The pattern in which node `a` couples to the nodes `neighbours[a]` (node ranks; the
    /// lists need not be sorted, and may repeat). The dofs of node a are 3a, 3a + 1, 3a + 2.
    /// A symmetric pattern needs symmetric lists; the caller decides.
    pub fn from_node_neighbours(neighbours: Vec<Vec<u32>>) -> Result<Self, LinalgError> {
        Self::from_node_neighbours_with_block(neighbours, 3)
    }

    /// As [`SparsityPattern::from_node_neighbours`] for a scalar field: one dof per node, dof
    /// a of node a.
    pub fn from_scalar_neighbours(neighbours: Vec<Vec<u32>>) -> Result<Self, LinalgError> {
        Self::from_node_neighbours_with_block(neighbours, 1)
    }

    /// As [`SparsityPattern::from_node_neighbours`] with `block` dofs per node (dofs
    /// block·a … block·a + block − 1 of node a); `block` ≥ 1.
    pub fn from_node_neighbours_with_block(mut neighbours: Vec<Vec<u32>>, block: usize) -> Result<Self, LinalgError> {
        if block == 0 {
            return Err(LinalgError::Inconsistent("a node block needs at least one dof".into()));
        }
        let n_nodes = neighbours.len();
        for (a, list) in neighbours.iter_mut().enumerate() {
            list.sort_unstable();
            list.dedup();
            if let Some(&b) = list.last().filter(|&&b| b as usize >= n_nodes) {
                return Err(LinalgError::Inconsistent(format!(
                    "node {a} couples to node {b}, beyond the {n_nodes} nodes"
                )));
            }
        }
        let n = block * n_nodes;
        let total: usize = neighbours.iter().map(|l| block * block * l.len()).sum();
        // u32 indices halve the pattern's memory; they hold up to 4.29e9 entries (some 200 GB
        // of factor on a 3D grid, far beyond a direct solve).
        if total > u32::MAX as usize || n > u32::MAX as usize {
            return Err(LinalgError::Inconsistent(format!(
                "the tangent has {total} entries, more than 32-bit indices address"
            )));
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        col_ptr.push(0);
        let mut row_idx = Vec::with_capacity(total);
        for list in &neighbours {
            for _component in 0..block {
                for &b in list {
                    let b = block as u32 * b;
                    row_idx.extend((0..block as u32).map(|k| b + k));
                }
                col_ptr.push(row_idx.len() as u32);
            }
        }
        let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        Ok(Self { symbolic, block })
    }

    /// Dofs per node (3 for a displacement, 1 for a scalar field).
    pub fn block(&self) -> usize {
        self.block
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
    /// position `base` of entry (d row_node, d col_node) and the length `len` of the columns
    /// of `col_node`, so that entry (d row_node + i, d col_node + k) sits at `base + k len + i`
    /// (every column of a node holds the same node blocks, d rows each; d = [`Self::block`]).
    /// `None` outside the pattern.
    #[inline]
    pub fn node_block(&self, row_node: usize, col_node: usize) -> Option<(usize, usize)> {
        let d = self.block;
        let col_ptr = self.symbolic.col_ptr();
        let start = col_ptr[d * col_node] as usize;
        let len = col_ptr[d * col_node + 1] as usize - start;
        let rows = &self.symbolic.row_idx()[start..start + len];
        rows.binary_search(&((d * row_node) as u32))
            .ok()
            .map(|k| (start + k, len))
    }

    /// The symbolic structure.
    pub fn symbolic(&self) -> SymbolicSparseColMatRef<'_, u32> {
        self.symbolic.as_ref()
    }

    /// The matrix with this pattern and `values` (one per stored entry), borrowed.
    pub fn matrix<'a>(&'a self, values: &'a [f64]) -> Result<SparseColMatRef<'a, u32, f64>, LinalgError> {
        if values.len() != self.nnz() {
            return Err(LinalgError::LengthMismatch {
                what: "the value array of the pattern",
                len: values.len(),
                expected: self.nnz(),
            });
        }
        Ok(SparseColMatRef::new(self.symbolic.as_ref(), values))
    }
}
