//! The values of one cell at the points of its rules, the role of deal.II's `FEValues`
//! (`NonMatching::FEValues` on the cut cells' volume and surface rules).
//!
//! [`CellValues`] holds a cell's nodal displacements u_a (none for the predictor, which
//! linearises about u = 0) and, with staged growth, its nodal original positions X₀. At a
//! point of a rule ([`PointRule`]) it fills the shape values N_a and physical gradients
//! ∇N_a = ∇̂N_a / h and gives ([`PointValues`]) the position X, the physical weight w, the
//! normal N of a surface rule, F = I + Σ_a u_a ⊗ ∇N_a, and on request u(X) = Σ_a N_a u_a and
//! the accumulated map (X₀, F_acc). Every term — volume elasticity, the projected cell, the
//! α-method, the embedded condition, surface loads, the predictor and the post-processing —
//! reaches its quadrature points through it:
//!
//! ```text
//! let dofs = problem.cell_dofs(cell)?;
//! let mut values = problem.cell_values(cell, &dofs, Some(u));
//! let rule = PointRule::volume(problem.rules.volume(cell));
//! for q in 0..rule.len() {
//!     let p = values.reinit_at(&rule, q);
//!     // p.x, p.w, p.normal, p.shape.values, p.shape.grads, p.f,
//!     // p.displacement(), p.accumulated()?
//! }
//! ```
//!
//! Nothing is stored per rule: each `reinit` evaluates one point into buffers kept for the
//! cell, so a term's loop costs what the sequence written out by hand did.

use super::{staged, Problem};
use crate::mapping::Accumulated;
use crate::SolverError;
use immergrow_geometry::{CellSurfaceRule, CellVolumeRule};
use immergrow_mesh::{Grid, LagrangeBasis};
use nalgebra::Matrix3;

/// Shape function values and physical gradients at one point of a cell.
pub(crate) struct ShapeValues {
    /// N_a, in local node order.
    pub(crate) values: Vec<f64>,
    /// ∇N_a (1/length).
    pub(crate) grads: Vec<[f64; 3]>,
}

impl ShapeValues {
    fn new(n_local: usize) -> Self {
        Self {
            values: vec![0.0; n_local],
            grads: vec![[0.0; 3]; n_local],
        }
    }
}

/// Point (or vector) `q` of a packed array of 3-vectors.
pub(crate) fn point3(packed: &[f64], q: usize) -> [f64; 3] {
    [packed[3 * q], packed[3 * q + 1], packed[3 * q + 2]]
}

/// One point of a rule on a cell, before any field is evaluated there.
#[derive(Debug, Clone, Copy)]
pub(crate) struct QuadraturePoint {
    /// Local coordinates ξ ∈ [0, 1]³.
    pub(crate) xi: [f64; 3],
    /// Position X in the (current) reference configuration (length).
    pub(crate) x: [f64; 3],
    /// Weight in physical measure (length³ on volume rules, length² on surface rules).
    pub(crate) w: f64,
    /// Unit outward normal N of the body on a surface rule; zero on a volume rule.
    pub(crate) normal: [f64; 3],
}

/// The points of one rule of a cell: a volume rule with the factor of its weights, or a
/// surface rule (physical weights) with its normals.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PointRule<'r> {
    points: &'r [f64],
    weights: &'r [f64],
    /// The factor of a volume rule's weights (its scale, times α for the fictitious part);
    /// `None` on a surface rule.
    scale: Option<f64>,
    /// The normals of a surface rule.
    normals: Option<&'r [f64]>,
    /// Whether point q of the rule is the cell's history point q (its volume rule, not the
    /// fictitious part or a surface).
    history: bool,
}

impl<'r> PointRule<'r> {
    /// A volume rule, weights w = scale·ŵ.
    pub(crate) fn volume(rule: CellVolumeRule<'r>) -> Self {
        Self::weighted_volume(rule, None)
    }

    /// A volume rule with its weights multiplied by `factor` (w = (factor·scale)·ŵ), as the
    /// α-method weighs the fictitious part.
    pub(crate) fn weighted_volume(rule: CellVolumeRule<'r>, factor: Option<f64>) -> Self {
        Self {
            points: rule.points,
            weights: rule.weights,
            scale: Some(factor.map_or(rule.scale, |f| f * rule.scale)),
            normals: None,
            history: factor.is_none(),
        }
    }

    /// A surface rule.
    pub(crate) fn surface(rule: CellSurfaceRule<'r>) -> Self {
        Self {
            points: rule.points,
            weights: rule.weights,
            scale: None,
            normals: Some(rule.normals),
            history: false,
        }
    }

    /// Where point `q` takes its growth state from (see [`crate::history`]).
    pub(crate) fn state_point(&self, q: usize) -> crate::history::StatePoint {
        match self.history {
            true => crate::history::StatePoint::Volume(q),
            false => crate::history::StatePoint::Cell,
        }
    }

    /// Number of points.
    pub(crate) fn len(&self) -> usize {
        self.weights.len()
    }

    /// True when the rule has no point.
    pub(crate) fn is_empty(&self) -> bool {
        self.weights.is_empty()
    }

    /// Point `q` on `cell` of `grid`.
    fn point(&self, grid: &Grid<3>, cell: usize, q: usize) -> QuadraturePoint {
        let xi = point3(self.points, q);
        QuadraturePoint {
            xi,
            x: grid.to_physical(cell, xi),
            w: self.scale.map_or(self.weights[q], |scale| scale * self.weights[q]),
            normal: self.normals.map_or([0.0; 3], |normals| point3(normals, q)),
        }
    }
}

/// A cell's nodal fields and the shape values at its current point (see the module docs).
pub(crate) struct CellValues<'a> {
    grid: &'a Grid<3>,
    basis: &'a LagrangeBasis<3>,
    cell: usize,
    /// u_a at the cell's nodes; empty for u = 0 (then F = I).
    displacements: Vec<[f64; 3]>,
    /// X₀ at the cell's nodes (staged growth).
    originals: Option<Vec<[f64; 3]>>,
    shape: ShapeValues,
}

impl<'a> CellValues<'a> {
    /// The values of `cell` of `space` with the nodal displacements `displacements` (empty
    /// for u = 0) and no accumulated map: for fields other than the displacement (a scalar
    /// field at the configuration u).
    pub(crate) fn on_space(
        space: &'a immergrow_mesh::LagrangeSpace<3>,
        cell: usize,
        displacements: Vec<[f64; 3]>,
    ) -> Self {
        Self {
            grid: space.grid(),
            basis: space.basis(),
            cell,
            displacements,
            originals: None,
            shape: ShapeValues::new(space.basis().n_local()),
        }
    }

    /// The cell.
    pub(crate) fn cell(&self) -> usize {
        self.cell
    }

    /// The values at `point` of this cell.
    pub(crate) fn reinit(&mut self, point: QuadraturePoint) -> PointValues<'_> {
        let h = self.grid.cell_size();
        self.basis
            .values_and_gradients(point.xi, &mut self.shape.values, &mut self.shape.grads);
        for g in self.shape.grads.iter_mut() {
            for (gj, hj) in g.iter_mut().zip(h) {
                *gj /= hj;
            }
        }
        let f = deformation_gradient(&self.displacements, &self.shape.grads);
        PointValues {
            x: point.x,
            w: point.w,
            normal: point.normal,
            shape: &self.shape,
            f,
            displacements: &self.displacements,
            originals: self.originals.as_deref(),
            cell: self.cell,
        }
    }

    /// The values at point `q` of `rule` (a rule of this cell).
    pub(crate) fn reinit_at(&mut self, rule: &PointRule<'_>, q: usize) -> PointValues<'_> {
        let point = rule.point(self.grid, self.cell, q);
        self.reinit(point)
    }
}

/// F = I + Σ_a u_a ⊗ ∇N_a.
fn deformation_gradient(displacements: &[[f64; 3]], grads: &[[f64; 3]]) -> Matrix3<f64> {
    let mut f = Matrix3::identity();
    for (ua, ga) in displacements.iter().zip(grads) {
        for i in 0..3 {
            for j in 0..3 {
                f[(i, j)] += ua[i] * ga[j];
            }
        }
    }
    f
}

/// The values at one point of a cell (see [`CellValues::reinit`]).
pub(crate) struct PointValues<'v> {
    /// Position X (length).
    pub(crate) x: [f64; 3],
    /// Physical weight (0 for a single point, as probed).
    pub(crate) w: f64,
    /// Unit outward normal of a surface rule; zero on a volume rule.
    pub(crate) normal: [f64; 3],
    /// N_a and ∇N_a.
    pub(crate) shape: &'v ShapeValues,
    /// F = I + ∇u.
    pub(crate) f: Matrix3<f64>,
    displacements: &'v [[f64; 3]],
    originals: Option<&'v [[f64; 3]]>,
    cell: usize,
}

impl PointValues<'_> {
    /// u = Σ_a N_a u_a (length).
    pub(crate) fn displacement(&self) -> [f64; 3] {
        let mut displacement = [0.0; 3];
        for (ua, na) in self.displacements.iter().zip(&self.shape.values) {
            for k in 0..3 {
                displacement[k] += na * ua[k];
            }
        }
        displacement
    }

    /// X₀ and F_acc of staged growth (`None` without a reference map); fails where the map
    /// to the original configuration is singular.
    pub(crate) fn accumulated(&self) -> Result<Option<Accumulated>, SolverError> {
        match self.originals {
            Some(x0) => staged::accumulated(self.cell, x0, self.shape).map(Some),
            None => Ok(None),
        }
    }
}

impl<'a, H, L> Problem<'a, H, L> {
    /// The dofs of `cell`: three per node, in local node order. Fails for a node without a
    /// rank (not active).
    pub(crate) fn cell_dofs(&self, cell: usize) -> Result<Vec<usize>, SolverError> {
        let nodes = self.space.cell_nodes_vec(cell);
        let mut dofs = Vec::with_capacity(3 * nodes.len());
        for &node in &nodes {
            let rank = self.dofs.node_rank(node);
            if rank == crate::dofs::INACTIVE {
                return Err(SolverError::Inconsistent(format!(
                    "node {node} of active cell {cell} has no rank"
                )));
            }
            dofs.extend([3 * rank, 3 * rank + 1, 3 * rank + 2]);
        }
        Ok(dofs)
    }

    /// The values of `cell` with the displacement `u` at its `dofs` (from
    /// [`Problem::cell_dofs`]); `None` for u = 0.
    pub(crate) fn cell_values(&self, cell: usize, dofs: &[usize], u: Option<&[f64]>) -> CellValues<'a> {
        let displacements = u.map_or_else(Vec::new, |u| {
            dofs.chunks_exact(3).map(|d| [u[d[0]], u[d[1]], u[d[2]]]).collect()
        });
        CellValues {
            grid: self.space.grid(),
            basis: self.space.basis(),
            cell,
            displacements,
            originals: self.cell_originals(cell),
            shape: ShapeValues::new(self.space.basis().n_local()),
        }
    }
}
