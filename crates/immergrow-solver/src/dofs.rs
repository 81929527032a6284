//! Active degrees of freedom of an immersed Q1–Q3 displacement field (docs/model.md §8).
//!
//! A node is *active* when it belongs to an active cell, i.e. a cell (inside or cut) whose
//! volume rule holds at least one quadrature point; cut cells whose cut is too small to hold
//! a point are treated like outside cells (their nodes would otherwise carry no stiffness).
//! Active nodes are ranked in ascending global node order and carry the three displacement
//! unknowns `dof = 3·rank + component`. Nodes of outside-only cells have no unknowns.
//!
//! Symmetry constraints (zero normal displacement on box faces, docs/model.md (M18)) are **kept** in
//! the numbering: the constrained dof keeps its index, the assembler writes 1 on its diagonal,
//! zero in its row and column and 0 in its residual, so its Newton update is always 0.

use crate::SolverError;
use immergrow_geometry::CellRules;
use immergrow_mesh::{BoxFace, LagrangeSpace};

/// Marker for "no rank" in [`DofMap::node_rank`].
pub const INACTIVE: usize = usize::MAX;

/// Numbering of the active degrees of freedom and the constrained ones.
#[derive(Debug, Clone)]
pub struct DofMap {
    node_rank: Vec<usize>,
    active_nodes: Vec<usize>,
    active_cells: Vec<usize>,
    constrained: Vec<bool>,
}

impl DofMap {
    /// Numbers the nodes of the active cells of `rules` in `space`, and fixes the normal
    /// component on every active node of the box faces named in `symmetry_faces`
    /// (`"x_min"`, `"y_max"`, ...).
    pub fn new(space: &LagrangeSpace<3>, rules: &CellRules<3>, symmetry_faces: &[&str]) -> Result<Self, SolverError> {
        let grid = space.grid();
        if rules.kinds().len() != grid.n_cells() || rules.grid().cells_per_axis() != grid.cells_per_axis() {
            return Err(SolverError::Inconsistent(
                "the cell rules were built on a different grid than the space".into(),
            ));
        }
        let active_cells: Vec<usize> = rules.active_cells().filter(|&c| !rules.volume(c).is_empty()).collect();
        Self::from_active_cells(space, active_cells, symmetry_faces)
    }

    /// As [`DofMap::new`], with the active cells given (ascending, cells of `space`'s grid):
    /// for a distributed run, where a process has the cut-cell rules of its own cells only and
    /// the cut cells with an empty rule are found by a sum over processes.
    pub fn from_active_cells(
        space: &LagrangeSpace<3>,
        active_cells: Vec<usize>,
        symmetry_faces: &[&str],
    ) -> Result<Self, SolverError> {
        let n_cells = space.grid().n_cells();
        if active_cells.windows(2).any(|w| w[0] >= w[1]) || active_cells.last().is_some_and(|&c| c >= n_cells) {
            return Err(SolverError::Inconsistent(format!(
                "active cells must be ascending cells of the grid (< {n_cells})"
            )));
        }
        let mut is_active = vec![false; space.n_nodes()];
        let mut nodes = vec![0; space.basis().n_local()];
        for &cell in &active_cells {
            space.cell_nodes(cell, &mut nodes);
            for &n in &nodes {
                is_active[n] = true;
            }
        }
        let mut node_rank = vec![INACTIVE; space.n_nodes()];
        let mut active_nodes = Vec::new();
        for (node, _) in is_active.iter().enumerate().filter(|(_, a)| **a) {
            node_rank[node] = active_nodes.len();
            active_nodes.push(node);
        }
        let mut constrained = vec![false; 3 * active_nodes.len()];
        for name in symmetry_faces {
            let face = BoxFace::from_name(name)?.check_dimension(3)?;
            for node in space.face_nodes(face) {
                let rank = node_rank[node];
                if rank != INACTIVE {
                    constrained[3 * rank + face.axis()] = true;
                }
            }
        }
        Ok(Self {
            node_rank,
            active_nodes,
            active_cells,
            constrained,
        })
    }

    /// Fixes every displacement component (zero displacement, clamped) on the active nodes
    /// of the box faces named in `faces`.
    pub fn fix_faces(&mut self, space: &LagrangeSpace<3>, faces: &[&str]) -> Result<(), SolverError> {
        for name in faces {
            let face = BoxFace::from_name(name)?.check_dimension(3)?;
            for node in space.face_nodes(face) {
                let rank = self.node_rank[node];
                if rank != INACTIVE {
                    self.constrained[3 * rank..3 * rank + 3].fill(true);
                }
            }
        }
        Ok(())
    }

    /// Number of unknowns, 3 per active node (constrained ones included).
    pub fn n_dofs(&self) -> usize {
        3 * self.active_nodes.len()
    }

    /// The active cells (non-empty volume rule), ascending.
    pub fn active_cells(&self) -> &[usize] {
        &self.active_cells
    }

    /// Active global nodes, ascending; position = rank.
    pub fn active_nodes(&self) -> &[usize] {
        &self.active_nodes
    }

    /// Rank of a global node, [`INACTIVE`] for nodes without unknowns.
    pub fn node_rank(&self, node: usize) -> usize {
        self.node_rank[node]
    }

    /// The dof of `component` (0..3) of a global node, `None` for inactive nodes.
    pub fn dof(&self, node: usize, component: usize) -> Option<usize> {
        let rank = *self.node_rank.get(node)?;
        (rank != INACTIVE && component < 3).then(|| 3 * rank + component)
    }

    /// Whether a dof is fixed to zero by a symmetry constraint.
    pub fn is_constrained(&self, dof: usize) -> bool {
        self.constrained[dof]
    }

    /// Sets the constrained dofs of `v` (a dof vector) to zero: an iterative solve leaves
    /// round-off-sized values there, which the residual does not see.
    pub fn zero_constrained(&self, v: &mut [f64]) {
        for (value, &constrained) in v.iter_mut().zip(&self.constrained) {
            if constrained {
                *value = 0.0;
            }
        }
    }

    /// Number of constrained dofs.
    pub fn n_constrained(&self) -> usize {
        self.constrained.iter().filter(|c| **c).count()
    }

    /// The displacement of every global node from the dof vector `u` (zero on inactive nodes).
    pub fn nodal_displacements(&self, u: &[f64]) -> Vec<[f64; 3]> {
        self.node_rank
            .iter()
            .map(|&r| {
                if r == INACTIVE {
                    [0.0; 3]
                } else {
                    [u[3 * r], u[3 * r + 1], u[3 * r + 2]]
                }
            })
            .collect()
    }

    /// An active cell containing the physical point `x` and the local coordinates of `x` in
    /// it: on a face, edge or node shared with inactive cells, the active one is chosen (the
    /// displacement is continuous, so any active cell gives the same value). `None` when no
    /// cell containing `x` is active.
    pub fn locate_active(&self, space: &LagrangeSpace<3>, x: [f64; 3]) -> Option<(usize, [f64; 3])> {
        space
            .grid()
            .cells_containing(x)
            .into_iter()
            .find(|(cell, _)| self.active_cells.binary_search(cell).is_ok())
    }

    /// As [`DofMap::locate_active`], and where no active cell contains `x`, the active cell
    /// nearest to it among the neighbours of the cell holding it, if its box is within `reach`
    /// cells (× the largest cell size) of `x`; the local coordinates then lie outside
    /// [0, 1]³ by at most `reach` (an extrapolation of that cell's polynomials). For material
    /// points that a mapping carried to within its projection error of the body.
    pub fn locate_active_within(&self, space: &LagrangeSpace<3>, x: [f64; 3], reach: f64) -> Option<(usize, [f64; 3])> {
        if let Some(found) = self.locate_active(space, x) {
            return Some(found);
        }
        let grid = space.grid();
        let (home, _) = grid.locate(x)?;
        let centre = grid.cell_multi_index(home);
        let counts = grid.cells_per_axis();
        let h = grid.cell_size().iter().cloned().fold(0.0, f64::max);
        let mut best: Option<(f64, usize)> = None;
        for offset in 0..27usize {
            let shift = [offset % 3, (offset / 3) % 3, offset / 9];
            let mut multi = [0usize; 3];
            let mut inside = true;
            for a in 0..3 {
                match (centre[a] + shift[a]).checked_sub(1) {
                    Some(m) if m < counts[a] => multi[a] = m,
                    _ => inside = false,
                }
            }
            if !inside {
                continue;
            }
            let cell = grid.cell_index(multi);
            if self.active_cells.binary_search(&cell).is_err() {
                continue;
            }
            let (lo, hi) = grid.cell_box(cell);
            let distance = (0..3)
                .map(|a| (lo[a] - x[a]).max(x[a] - hi[a]).max(0.0).powi(2))
                .sum::<f64>()
                .sqrt();
            if distance <= reach * h && best.is_none_or(|(d, _)| distance < d) {
                best = Some((distance, cell));
            }
        }
        let (_, cell) = best?;
        let (lo, hi) = grid.cell_box(cell);
        Some((cell, std::array::from_fn(|a| (x[a] - lo[a]) / (hi[a] - lo[a]))))
    }

    /// The finite element displacement at the physical point `x` from the dof vector `u`;
    /// `None` when no active cell contains `x` (see [`DofMap::locate_active`]).
    pub fn displacement_at(&self, space: &LagrangeSpace<3>, u: &[f64], x: [f64; 3]) -> Option<[f64; 3]> {
        self.displacement_within(space, u, x, 0.0)
    }

    /// As [`DofMap::displacement_at`], located by [`DofMap::locate_active_within`].
    pub fn displacement_within(
        &self,
        space: &LagrangeSpace<3>,
        u: &[f64],
        x: [f64; 3],
        reach: f64,
    ) -> Option<[f64; 3]> {
        let (cell, xi) = self.locate_active_within(space, x, reach)?;
        let mut values = vec![0.0; space.basis().n_local()];
        space.basis().values(xi, &mut values);
        let mut out = [0.0; 3];
        for (&node, &n) in space.cell_nodes_vec(cell).iter().zip(&values) {
            let rank = *self.node_rank.get(node)?;
            if rank == INACTIVE || u.len() < 3 * rank + 3 {
                return None;
            }
            for (c, o) in out.iter_mut().enumerate() {
                *o += n * u[3 * rank + c];
            }
        }
        Some(out)
    }
}
