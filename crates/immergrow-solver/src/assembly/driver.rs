//! The driver loops: assembly over the cells in parallel chunks, the scatter into the
//! residual and the pattern's values, and the element of one cell as the sum of its terms.

use super::cell_values::PointRule;
use super::elasticity::ElementArrays;
use super::{Assembled, Evaluation, Problem, CHUNK_CELLS};
use crate::dilatation::Dilatation;
use crate::SolverError;
use immergrow_material::{GrowthLaw, Hyperelastic};
use rayon::prelude::*;

/// One process's assembly: the residual, the per-dof sums of |contributions| (see
/// [`Assembled::force_scale`]) and the tangent values.
pub(super) struct LocalAssembly {
    pub(super) residual: Vec<f64>,
    pub(super) magnitudes: Vec<f64>,
    pub(super) tangent: Option<Vec<f64>>,
}

/// ‖v‖₂.
pub(super) fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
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
    ///
    /// In a distributed run the residual is the sum over the processes and the tangent this
    /// process's part (see [`Problem::new_partitioned`]).
    pub fn assemble(&self, u: &[f64], t: f64, dt: f64, with_tangent: bool) -> Result<Assembled, SolverError> {
        let local = self.assemble_local(u, Evaluation { t, dt, with_tangent });
        if let (Some(history), Err(SolverError::Material { .. })) = (self.history, &local) {
            history.record_failure();
        }
        if self.comm.is_none() {
            return local.map(|a| Assembled {
                force_scale: norm(&a.magnitudes),
                residual: a.residual,
                tangent: a.tangent,
            });
        }
        self.sum_assembly(local)
    }

    /// Residual only (see [`Problem::assemble`]).
    pub fn residual(&self, u: &[f64], t: f64, dt: f64) -> Result<Vec<f64>, SolverError> {
        Ok(self.assemble(u, t, dt, false)?.residual)
    }

    pub(super) fn assemble_local(&self, u: &[f64], eval: Evaluation) -> Result<LocalAssembly, SolverError> {
        let n = self.dofs.n_dofs();
        if u.len() != n {
            return Err(SolverError::LengthMismatch {
                what: "the displacement vector",
                len: u.len(),
                expected: n,
            });
        }
        let with_tangent = eval.with_tangent;
        let mut residual = vec![0.0; n];
        let mut magnitudes = vec![0.0; n];
        let mut values = if with_tangent {
            vec![0.0; self.pattern.nnz()]
        } else {
            Vec::new()
        };
        for (c, chunk) in self.cells().chunks(CHUNK_CELLS).enumerate() {
            let elements: Vec<Element> = chunk
                .par_iter()
                .enumerate()
                .map(|(i, &cell)| self.element(cell, c * CHUNK_CELLS + i, u, eval))
                .collect::<Result<_, _>>()?;
            for e in &elements {
                self.scatter(e, &mut residual, &mut magnitudes, &mut values, with_tangent)?;
            }
        }
        if let Some(form) = self.constant {
            let mut gu = vec![0.0; n];
            form.add_residual(u, &mut gu);
            for ((r, m), g) in residual.iter_mut().zip(&mut magnitudes).zip(&gu) {
                *r += g;
                *m += g.abs();
            }
            if with_tangent {
                for &(pos, v) in &self.constant_entries {
                    values[pos] += v;
                }
            }
        }
        if with_tangent {
            self.set_constrained_diagonal(&mut values);
        }
        Ok(LocalAssembly {
            residual,
            magnitudes,
            tangent: with_tangent.then_some(values),
        })
    }

    /// Sets the unit diagonal of the constrained dofs this process owns in `values`.
    pub(super) fn set_constrained_diagonal(&self, values: &mut [f64]) {
        for d in self.constrained_diagonal() {
            let pos = self.pattern.position(d, d).expect("diagonal is in the pattern");
            values[pos] = 1.0;
        }
    }

    fn scatter(
        &self,
        e: &Element,
        residual: &mut [f64],
        magnitudes: &mut [f64],
        values: &mut [f64],
        with_tangent: bool,
    ) -> Result<(), SolverError> {
        let m = e.dofs.len();
        for (r, &dr) in e.dofs.iter().enumerate() {
            if !self.dofs.is_constrained(dr) {
                residual[dr] += e.residual[r];
                magnitudes[dr] += e.residual[r].abs();
            }
        }
        if !with_tangent {
            return Ok(());
        }
        // Node block by node block (the element's dofs are the three of each of its nodes in
        // turn): one pattern search per pair of nodes.
        let free: Vec<bool> = e.dofs.iter().map(|&d| !self.dofs.is_constrained(d)).collect();
        for b in 0..m / 3 {
            let col_node = e.dofs[3 * b] / 3;
            for a in 0..m / 3 {
                let row_node = e.dofs[3 * a] / 3;
                let (base, len) =
                    self.pattern
                        .node_block(row_node, col_node)
                        .ok_or_else(|| SolverError::OutsidePattern {
                            row: 3 * row_node,
                            col: 3 * col_node,
                            hint: " (a node block of an element)",
                        })?;
                for k in 0..3 {
                    if !free[3 * b + k] {
                        continue;
                    }
                    let column = base + k * len;
                    for i in 0..3 {
                        if free[3 * a + i] {
                            values[column + i] += e.matrix[(3 * a + i) * m + 3 * b + k];
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// The element of `cell`, the `active`-th of [`Problem::cells`], at the dof vector `u`:
    /// the volume term (pointwise or projected), the α-method's fictitious part, the
    /// embedded condition and the surface loads, in this order.
    fn element(&self, cell: usize, active: usize, u: &[f64], eval: Evaluation) -> Result<Element, SolverError> {
        let dofs = self.cell_dofs(cell)?;
        let mut values = self.cell_values(cell, &dofs, Some(u));
        let mut out = ElementArrays::new(dofs.len(), eval.with_tangent);
        let projected = match self.dilatation {
            Dilatation::Pointwise => {
                let rule = PointRule::volume(self.rules.volume(cell));
                self.add_elasticity(&mut values, &rule, eval, out.volume())?;
                None
            }
            Dilatation::Projected => {
                let projected = self.projected_cell(&mut values, eval)?;
                projected.add_to(eval.with_tangent, out.volume());
                Some(projected)
            }
        };
        if let Some(alpha) = self.alpha {
            let rule = PointRule::weighted_volume(self.rules.fictitious_volume(cell), Some(alpha));
            self.add_elasticity(&mut values, &rule, eval, out.volume())?;
        }
        if eval.with_tangent {
            out.fold_upper();
        }
        if let Some(condition) = &self.dirichlet {
            self.add_dirichlet(condition, &mut values, projected.as_ref(), eval, &mut out)?;
        }
        if !self.surface_loads.is_empty() {
            self.add_surface_loads(&mut values, active, eval, &mut out)?;
        }
        Ok(Element {
            dofs,
            residual: out.residual,
            matrix: out.matrix,
        })
    }
}
