//! Total-Lagrangian assembly of the quasi-static balance of momentum (MATH.md §4, §6).
//!
//! With Q1/Q2 shape functions N_a on the background grid and the nodal displacements u_a,
//! at every quadrature point X of the volume rule of an active cell (physical weight
//! w = scale·ŵ, unit length³):
//! - F = I + Σ_a u_a ⊗ ∇N_a, with physical gradients ∇N_a = ∇̂N_a / h (h: cell size per axis);
//! - residual R_{a i} = Σ_qp w P_iJ(F) ∂N_a/∂X_J (unit stress·length²);
//! - tangent K_{(a i)(b k)} = Σ_qp w ∂N_a/∂X_J A_iJkL ∂N_b/∂X_L, A = ∂P/∂F (stress·length).
//!
//! Growth enters only through the material: `t` (the load parameter) is passed as the
//! material's time, so `PrescribedGrowth::new(|x, t| 1 + t (ϑ(x) − 1))` realises the load
//! steps of MATH.md §4. The growth state at every point is `GrowthState::default()` (no
//! history; enough for prescribed growth).
//!
//! Parallelism: rayon over the active cells; the per-cell element vectors and matrices are
//! collected in cell order and summed sequentially, so results are bitwise independent of the
//! thread count. The sparse tangent is rebuilt from triplets on every call (faer sums
//! duplicates); the pattern is not cached yet.

use crate::{DofMap, SolverError};
use faer::sparse::{SparseColMat, Triplet};
use immergrow_geometry::CellRules;
use immergrow_material::{GrowthLaw, GrowthMaterial, GrowthState, Hyperelastic};
use immergrow_mesh::LagrangeSpace;
use nalgebra::Matrix3;
use rayon::prelude::*;

/// Everything assembly needs, borrowed.
#[derive(Debug)]
pub struct Problem<'a, H, L> {
    /// The displacement space (Q1 or Q2) on the background grid.
    pub space: &'a LagrangeSpace<3>,
    /// Classification and quadrature rules of the cells.
    pub rules: &'a CellRules<3>,
    /// Active dofs and constraints.
    pub dofs: &'a DofMap,
    /// The growth material.
    pub material: &'a GrowthMaterial<H, L>,
}

impl<H, L> Clone for Problem<'_, H, L> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<H, L> Copy for Problem<'_, H, L> {}

/// Output of [`assemble`].
#[derive(Debug, Clone)]
pub struct Assembled {
    /// The residual, one entry per dof (zero at constrained dofs).
    pub residual: Vec<f64>,
    /// The tangent dR/du (1 on the diagonal of constrained dofs), if requested.
    pub tangent: Option<SparseColMat<usize, f64>>,
}

/// The element contribution of one cell.
struct Element {
    dofs: Vec<usize>,
    residual: Vec<f64>,
    /// Row-major (3 n_local)², present when the tangent was requested.
    matrix: Vec<f64>,
}

impl<H: Hyperelastic + Sync, L: GrowthLaw + Sync> Problem<'_, H, L> {
    /// Assembles residual (and tangent when `with_tangent`) at the dof vector `u` and load
    /// parameter `t` ∈ [0, 1]; `dt` is the load increment handed to the growth law.
    pub fn assemble(&self, u: &[f64], t: f64, dt: f64, with_tangent: bool) -> Result<Assembled, SolverError> {
        let n = self.dofs.n_dofs();
        if u.len() != n {
            return Err(SolverError::Inconsistent(format!(
                "displacement vector has {} entries, {} dofs expected",
                u.len(),
                n
            )));
        }
        let elements: Vec<Element> = self
            .dofs
            .active_cells()
            .par_iter()
            .map(|&cell| self.element(cell, u, t, dt, with_tangent))
            .collect::<Result<_, _>>()?;

        let mut residual = vec![0.0; n];
        let mut triplets = Vec::new();
        for e in &elements {
            let m = e.dofs.len();
            for (r, &dr) in e.dofs.iter().enumerate() {
                if self.dofs.is_constrained(dr) {
                    continue;
                }
                residual[dr] += e.residual[r];
                if with_tangent {
                    for (c, &dc) in e.dofs.iter().enumerate() {
                        if !self.dofs.is_constrained(dc) {
                            triplets.push(Triplet::new(dr, dc, e.matrix[r * m + c]));
                        }
                    }
                }
            }
        }
        let tangent = if with_tangent {
            triplets.extend(
                (0..n)
                    .filter(|&d| self.dofs.is_constrained(d))
                    .map(|d| Triplet::new(d, d, 1.0)),
            );
            Some(
                SparseColMat::try_new_from_triplets(n, n, &triplets)
                    .map_err(|e| SolverError::Sparse(format!("{e:?}")))?,
            )
        } else {
            None
        };
        Ok(Assembled { residual, tangent })
    }

    /// Residual only (see [`Problem::assemble`]).
    pub fn residual(&self, u: &[f64], t: f64, dt: f64) -> Result<Vec<f64>, SolverError> {
        Ok(self.assemble(u, t, dt, false)?.residual)
    }

    fn element(&self, cell: usize, u: &[f64], t: f64, dt: f64, with_tangent: bool) -> Result<Element, SolverError> {
        let space = self.space;
        let basis = space.basis();
        let grid = space.grid();
        let nl = basis.n_local();
        let h = grid.cell_size();
        let nodes = space.cell_nodes_vec(cell);
        let mut dofs = Vec::with_capacity(3 * nl);
        let mut ue = Vec::with_capacity(nl);
        for &node in &nodes {
            let rank = self.dofs.node_rank(node);
            if rank == crate::dofs::INACTIVE {
                return Err(SolverError::Inconsistent(format!(
                    "node {node} of active cell {cell} has no rank"
                )));
            }
            dofs.extend([3 * rank, 3 * rank + 1, 3 * rank + 2]);
            ue.push([u[3 * rank], u[3 * rank + 1], u[3 * rank + 2]]);
        }
        let m = 3 * nl;
        let mut residual = vec![0.0; m];
        let mut matrix = if with_tangent { vec![0.0; m * m] } else { Vec::new() };
        let mut values = vec![0.0; nl];
        let mut grads = vec![[0.0; 3]; nl];
        let rule = self.rules.volume(cell);
        for (q, &w_ref) in rule.weights.iter().enumerate() {
            let xi = [rule.points[3 * q], rule.points[3 * q + 1], rule.points[3 * q + 2]];
            let w = rule.scale * w_ref;
            basis.values_and_gradients(xi, &mut values, &mut grads);
            for g in grads.iter_mut() {
                for (gj, hj) in g.iter_mut().zip(h) {
                    *gj /= hj;
                }
            }
            let mut f = Matrix3::identity();
            for (ua, ga) in ue.iter().zip(&grads) {
                for i in 0..3 {
                    for j in 0..3 {
                        f[(i, j)] += ua[i] * ga[j];
                    }
                }
            }
            let x = grid.to_physical(cell, xi);
            let resp = self
                .material
                .material_point(&f, &GrowthState::default(), x, t, dt)
                .map_err(|source| SolverError::Material { cell, source })?;
            let p = resp.first_piola_kirchhoff;
            for (a, ga) in grads.iter().enumerate() {
                for i in 0..3 {
                    residual[3 * a + i] += w * (p[(i, 0)] * ga[0] + p[(i, 1)] * ga[1] + p[(i, 2)] * ga[2]);
                }
            }
            if with_tangent {
                let aa = &resp.first_elasticity;
                for (a, ga) in grads.iter().enumerate() {
                    for i in 0..3 {
                        // c_kL = Σ_J ∇N_a,J A_iJkL
                        let mut c = [[0.0; 3]; 3];
                        for (k, ck) in c.iter_mut().enumerate() {
                            for (l, ckl) in ck.iter_mut().enumerate() {
                                *ckl = (0..3).map(|j| ga[j] * aa[(3 * i + j, 3 * k + l)]).sum::<f64>();
                            }
                        }
                        let row = (3 * a + i) * m;
                        for (b, gb) in grads.iter().enumerate() {
                            for (k, ck) in c.iter().enumerate() {
                                matrix[row + 3 * b + k] += w * (ck[0] * gb[0] + ck[1] * gb[1] + ck[2] * gb[2]);
                            }
                        }
                    }
                }
            }
        }
        Ok(Element { dofs, residual, matrix })
    }
}
