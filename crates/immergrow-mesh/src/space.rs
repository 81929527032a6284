//! Continuous `Q_p` Lagrange finite-element space on a [`Grid`].

use crate::lattice::{checked_product, linear_index, multi_index, LatticeIter};
use crate::{BoxFace, Grid, LagrangeBasis, MeshError};

/// Continuous tensor-product Lagrange space of degree `p` on a grid.
///
/// The global nodes form a lattice of `p * cells[a] + 1` nodes per axis, numbered
/// lexicographically with axis 0 fastest. Global node `m` (multi-index) lies in cell
/// `k = m / p` at local index `m - k p` (the last node of an axis belongs to the last cell),
/// and its coordinates are computed exactly as [`Grid::to_physical`] of the corresponding
/// [`LagrangeBasis::local_node`], so both agree bit for bit from every adjacent cell.
#[derive(Debug, Clone, PartialEq)]
pub struct LagrangeSpace<const D: usize> {
    grid: Grid<D>,
    basis: LagrangeBasis<D>,
    nodes_per_axis: [usize; D],
    n_nodes: usize,
}

impl<const D: usize> LagrangeSpace<D> {
    /// Space of degree `degree` on `grid`.
    ///
    /// Errors as [`LagrangeBasis::new`] for a bad degree, or if the node count overflows `usize`.
    pub fn new(grid: Grid<D>, degree: usize) -> Result<Self, MeshError> {
        let basis = LagrangeBasis::new(degree)?;
        let too_many = || MeshError::TooManyNodes {
            nodes_per_axis: grid
                .cells_per_axis()
                .iter()
                .map(|&n| n.saturating_mul(degree).saturating_add(1))
                .collect(),
        };
        let mut nodes_per_axis = [0; D];
        for (nodes, &cells) in nodes_per_axis.iter_mut().zip(grid.cells_per_axis().iter()) {
            *nodes = cells
                .checked_mul(degree)
                .and_then(|n| n.checked_add(1))
                .ok_or_else(too_many)?;
        }
        let n_nodes = checked_product(nodes_per_axis).ok_or_else(too_many)?;
        Ok(Self {
            grid,
            basis,
            nodes_per_axis,
            n_nodes,
        })
    }

    /// The underlying grid.
    pub fn grid(&self) -> &Grid<D> {
        &self.grid
    }

    /// The reference basis used on every cell.
    pub fn basis(&self) -> &LagrangeBasis<D> {
        &self.basis
    }

    /// Polynomial degree `p`.
    pub fn degree(&self) -> usize {
        self.basis.degree()
    }

    /// Total number of global nodes (degrees of freedom of a scalar field).
    pub fn n_nodes(&self) -> usize {
        self.n_nodes
    }

    /// Nodes per axis, `p * cells[a] + 1`.
    pub fn nodes_per_axis(&self) -> [usize; D] {
        self.nodes_per_axis
    }

    /// Multi-index of global node `node` (axis 0 fastest).
    ///
    /// Precondition: `node < n_nodes()` (checked in debug builds).
    pub fn node_multi_index(&self, node: usize) -> [usize; D] {
        debug_assert!(node < self.n_nodes, "node {node} out of range");
        multi_index(node, self.nodes_per_axis)
    }

    /// Linear index of the global node with multi-index `multi`.
    ///
    /// Precondition: `multi[a] < nodes_per_axis()[a]` (checked in debug builds).
    pub fn node_index(&self, multi: [usize; D]) -> usize {
        debug_assert!(
            multi.iter().zip(self.nodes_per_axis.iter()).all(|(m, n)| m < n),
            "node multi-index {multi:?} out of range {:?}",
            self.nodes_per_axis
        );
        linear_index(multi, self.nodes_per_axis)
    }

    /// Physical coordinates of global node `node`.
    ///
    /// Precondition: `node < n_nodes()` (checked in debug builds).
    pub fn node_coords(&self, node: usize) -> [f64; D] {
        let p = self.degree();
        let cells = self.grid.cells_per_axis();
        let node_multi = self.node_multi_index(node);
        let mut cell_multi = [0; D];
        let mut local_multi = [0; D];
        for axis in 0..D {
            cell_multi[axis] = (node_multi[axis] / p).min(cells[axis] - 1);
            local_multi[axis] = node_multi[axis] - cell_multi[axis] * p;
        }
        let xi = local_multi.map(|j| j as f64 / p as f64);
        self.grid.to_physical(self.grid.cell_index(cell_multi), xi)
    }

    /// Writes the global nodes of cell `cell` into `out`, in the basis' local node order,
    /// so that local basis function `a` on the cell is global function `out[a]`.
    ///
    /// `out.len()` must equal [`LagrangeBasis::n_local`] (checked in debug builds).
    /// Precondition: `cell < grid().n_cells()` (checked in debug builds). Does not allocate.
    pub fn cell_nodes(&self, cell: usize, out: &mut [usize]) {
        debug_assert_eq!(out.len(), self.basis.n_local(), "buffer has wrong length");
        let p = self.degree();
        let first = self.grid.cell_multi_index(cell).map(|k| k * p);
        for (node, local) in out.iter_mut().zip(LatticeIter::new([p + 1; D])) {
            let mut multi = first;
            for (m, l) in multi.iter_mut().zip(local.iter()) {
                *m += l;
            }
            *node = linear_index(multi, self.nodes_per_axis);
        }
    }

    /// Global nodes of cell `cell` as a new vector (see [`LagrangeSpace::cell_nodes`]).
    pub fn cell_nodes_vec(&self, cell: usize) -> Vec<usize> {
        let mut nodes = vec![0; self.basis.n_local()];
        self.cell_nodes(cell, &mut nodes);
        nodes
    }

    /// All global nodes on the box face `face`, sorted ascending.
    ///
    /// There are `prod_{b != axis} nodes_per_axis[b]` of them. A face whose axis is not
    /// below `D` has no nodes (empty vector); see [`BoxFace::check_dimension`].
    pub fn face_nodes(&self, face: BoxFace) -> Vec<usize> {
        let axis = face.axis();
        if axis >= D {
            return Vec::new();
        }
        let fixed = match face {
            BoxFace::Min(_) => 0,
            BoxFace::Max(_) => self.nodes_per_axis[axis] - 1,
        };
        let mut extents = self.nodes_per_axis;
        extents[axis] = 1;
        LatticeIter::new(extents)
            .map(|mut multi| {
                multi[axis] = fixed;
                linear_index(multi, self.nodes_per_axis)
            })
            .collect()
    }

    /// Cells whose closure contains global node `node` (the support of its basis
    /// function), sorted ascending: 1 to `2^D` cells. Empty if `node >= n_nodes()`.
    pub fn node_cells(&self, node: usize) -> Vec<usize> {
        if node >= self.n_nodes {
            return Vec::new();
        }
        let p = self.degree();
        let cells = self.grid.cells_per_axis();
        let node_multi = self.node_multi_index(node);
        // Per axis: the first candidate cell and how many (1 or 2) cells touch the node.
        let mut first = [0; D];
        let mut count = [1; D];
        for axis in 0..D {
            let k = node_multi[axis] / p;
            let on_face = node_multi[axis] == k * p;
            first[axis] = if on_face { k.saturating_sub(1) } else { k };
            let last = if on_face { k.min(cells[axis] - 1) } else { k };
            count[axis] = last + 1 - first[axis];
        }
        LatticeIter::new(count)
            .map(|offset| {
                let mut multi = first;
                for (m, o) in multi.iter_mut().zip(offset.iter()) {
                    *m += o;
                }
                self.grid.cell_index(multi)
            })
            .collect()
    }
}
