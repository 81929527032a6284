//! Distributed runs: which cells a process assembles, which rows it owns, and sums over
//! processes.
//!
//! The background grid is cut into z-slabs of whole cell layers, one per process
//! ([`SlabPartition`]). Cells are numbered with axis 0 fastest, so a slab's cells are a
//! contiguous index range, and so are the nodes of its node layers and (the dofs being
//! numbered in node order) its rows. A process classifies the whole grid (cheap), but builds
//! cut-cell quadrature and assembles only its own cells; the global residual, volumes, probes
//! and cell fields are sums of the per-process parts through a [`Communicator`].
//!
//! A ghost-penalty face belongs to the process of its lower cell. It needs no quadrature
//! (only the classification of its two cells, known everywhere), so the "ghost layer" of a
//! slab is its first cell layer above, read-only and only through its nodes.

use crate::{DofMap, SolverError};
use immergrow_geometry::CellKind;
use immergrow_mesh::{Grid, LagrangeSpace};
use std::ops::Range;

pub use immergrow_linalg::Communicator;

/// Weight of a cut cell against an inside cell in [`SlabPartition::balanced`] (its cut
/// quadrature has several times the points of the tensor rule, and it is built as well).
pub const CUT_CELL_WEIGHT: f64 = 3.0;

/// One z-slab of cell layers per process.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SlabPartition {
    /// First cell layer of every process, and the number of layers at the end (size + 1).
    starts: Vec<usize>,
    rank: usize,
    /// Cells per layer (nx · ny).
    layer_cells: usize,
}

impl SlabPartition {
    /// Splits the cell layers of `grid` into `size` slabs of about equal work: inside cells
    /// count 1, cut cells [`CUT_CELL_WEIGHT`], outside cells nothing. Every slab gets at least
    /// one layer, so `size` may not exceed the layers.
    pub fn balanced(grid: &Grid<3>, kinds: &[CellKind], rank: usize, size: usize) -> Result<Self, SolverError> {
        let [nx, ny, nz] = grid.cells_per_axis();
        if kinds.len() != grid.n_cells() {
            return Err(SolverError::Inconsistent(format!(
                "{} cell kinds for {} cells",
                kinds.len(),
                grid.n_cells()
            )));
        }
        if size == 0 || rank >= size {
            return Err(SolverError::InvalidParameter {
                name: "rank",
                reason: format!("rank {rank} of {size} processes"),
            });
        }
        if size > nz {
            return Err(SolverError::InvalidParameter {
                name: "processes",
                reason: format!("{size} processes for {nz} cell layers in z: at most one process per layer"),
            });
        }
        let layer_cells = nx * ny;
        let weight: Vec<f64> = kinds
            .chunks(layer_cells)
            .map(|layer| {
                layer
                    .iter()
                    .map(|k| match k {
                        CellKind::Inside => 1.0,
                        CellKind::Cut => CUT_CELL_WEIGHT,
                        CellKind::Outside => 0.0,
                    })
                    .sum()
            })
            .collect();
        let total: f64 = weight.iter().sum();
        let mut starts = vec![0];
        let mut accumulated = 0.0;
        for (layer, w) in weight.iter().enumerate() {
            let p = starts.len();
            // Slab p starts at `layer` once slabs 0..p hold their share of the work, or when
            // every slab still to come needs one of the layers left.
            let share_reached = accumulated >= total * p as f64 / size as f64;
            let layers_needed = nz - layer == size - p;
            if p < size && layer > starts[p - 1] && (share_reached || layers_needed) {
                starts.push(layer);
            }
            accumulated += w;
        }
        starts.push(nz);
        if starts.windows(2).any(|w| w[0] >= w[1]) {
            return Err(SolverError::Inconsistent(format!("empty slab in {starts:?}")));
        }
        Ok(Self {
            starts,
            rank,
            layer_cells,
        })
    }

    /// The partition of a single process (everything).
    pub fn single(grid: &Grid<3>) -> Self {
        let [nx, ny, nz] = grid.cells_per_axis();
        Self {
            starts: vec![0, nz],
            rank: 0,
            layer_cells: nx * ny,
        }
    }

    /// This process.
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// The number of processes.
    pub fn size(&self) -> usize {
        self.starts.len() - 1
    }

    /// The cell layers (z index) of process `rank`.
    pub fn layers_of(&self, rank: usize) -> Range<usize> {
        self.starts[rank]..self.starts[rank + 1]
    }

    /// The cell indices of this process's slab.
    pub fn cells(&self) -> Range<usize> {
        let l = self.layers_of(self.rank);
        l.start * self.layer_cells..l.end * self.layer_cells
    }

    /// Whether `cell` lies in this process's slab.
    pub fn owns_cell(&self, cell: usize) -> bool {
        self.cells().contains(&cell)
    }

    /// The rows (dofs) of process `rank`: those of the active nodes of its node layers
    /// `[p·k₀, p·k₁)` (the last process also takes the top layer), a contiguous range since
    /// dofs follow the node order.
    pub fn rows_of(&self, rank: usize, space: &LagrangeSpace<3>, dofs: &DofMap) -> Range<usize> {
        let [nnx, nny, _] = space.nodes_per_axis();
        let p = space.degree();
        let first_node = |layer: usize| {
            if layer == self.starts[self.size()] {
                space.n_nodes()
            } else {
                layer * p * nnx * nny
            }
        };
        let first_dof = |node: usize| 3 * dofs.active_nodes().partition_point(|&n| n < node);
        let l = self.layers_of(rank);
        first_dof(first_node(l.start))..first_dof(first_node(l.end))
    }

    /// The first row of every process and the number of rows at the end (size + 1 entries).
    pub fn row_starts(&self, space: &LagrangeSpace<3>, dofs: &DofMap) -> Vec<usize> {
        let mut starts: Vec<usize> = (0..self.size()).map(|r| self.rows_of(r, space, dofs).start).collect();
        starts.push(dofs.n_dofs());
        starts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(grid: &Grid<3>, inside: impl Fn([usize; 3]) -> CellKind) -> Vec<CellKind> {
        (0..grid.n_cells()).map(|c| inside(grid.cell_multi_index(c))).collect()
    }

    #[test]
    fn slabs_cover_the_layers_and_balance_the_work() {
        let grid = Grid::new([0.0; 3], [1.0; 3], [4, 4, 10]).unwrap();
        // Work only in layers 0..6: a uniform block.
        let k = kinds(&grid, |m| if m[2] < 6 { CellKind::Inside } else { CellKind::Outside });
        for size in 1..=4 {
            let parts: Vec<SlabPartition> = (0..size)
                .map(|r| SlabPartition::balanced(&grid, &k, r, size).unwrap())
                .collect();
            let mut covered = vec![0; grid.n_cells()];
            for p in &parts {
                for c in p.cells() {
                    covered[c] += 1;
                }
            }
            assert!(covered.iter().all(|&c| c == 1), "size {size}: every cell in one slab");
            // Balanced within one layer of work (16 cells).
            let work: Vec<usize> = parts
                .iter()
                .map(|p| p.cells().filter(|&c| k[c] == CellKind::Inside).count())
                .collect();
            let ideal = 96.0 / size as f64;
            assert!(
                work.iter().all(|&w| (w as f64 - ideal).abs() <= 16.0),
                "size {size}: {work:?}"
            );
        }
    }

    #[test]
    fn too_many_processes_are_an_error() {
        let grid = Grid::new([0.0; 3], [1.0; 3], [2, 2, 3]).unwrap();
        let k = vec![CellKind::Inside; grid.n_cells()];
        assert!(SlabPartition::balanced(&grid, &k, 0, 3).is_ok());
        assert!(SlabPartition::balanced(&grid, &k, 0, 4).is_err());
        assert!(SlabPartition::balanced(&grid, &k, 2, 2).is_err());
    }
}
