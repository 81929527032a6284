//! The volume term of the hyperelastic body: R_{ai} += w P_iJ ∂_J N_a,
//! K += w ∂_J N_a A_iJkL ∂_L N_b over a volume rule: the body's rule of an active cell
//! (pointwise dilatation) and the fictitious part of a cut cell with the weight factor α
//! (the finite cell α-method, [`Problem::with_fictitious_material`]). Also the element
//! arrays the terms add to.

use super::cell_values::{CellValues, PointRule};
use super::{Evaluation, Problem};
use crate::SolverError;
use immergrow_material::{GrowthLaw, Hyperelastic, Tensor4};
use nalgebra::Matrix3;

/// The element arrays of one cell: residual and, with the tangent, the full matrix and the
/// node blocks b ≥ a of the symmetric volume points (row-major (3 n_local)² each; empty
/// without the tangent).
pub(super) struct ElementArrays {
    pub(super) residual: Vec<f64>,
    pub(super) matrix: Vec<f64>,
    pub(super) upper: Vec<f64>,
}

impl ElementArrays {
    /// Zero arrays for `m` element dofs.
    pub(super) fn new(m: usize, with_tangent: bool) -> Self {
        let square = if with_tangent { m * m } else { 0 };
        Self {
            residual: vec![0.0; m],
            matrix: vec![0.0; square],
            upper: vec![0.0; square],
        }
    }

    /// The arrays as a volume point adds to them.
    pub(super) fn volume(&mut self) -> VolumeOut<'_> {
        VolumeOut {
            residual: &mut self.residual,
            matrix: &mut self.matrix,
            upper: &mut self.upper,
        }
    }

    /// Mirrors the symmetric node blocks into the matrix (see [`fold_upper_blocks`]).
    pub(super) fn fold_upper(&mut self) {
        fold_upper_blocks(&self.upper, &mut self.matrix, self.residual.len());
    }
}

/// The element arrays a volume point adds to: the residual, the full matrix and the node
/// blocks b ≥ a of the symmetric points (row-major (3 n_local)² each).
pub(super) struct VolumeOut<'a> {
    pub(super) residual: &'a mut [f64],
    pub(super) matrix: &'a mut [f64],
    pub(super) upper: &'a mut [f64],
}

impl VolumeOut<'_> {
    /// The same arrays, borrowed again.
    pub(super) fn reborrow(&mut self) -> VolumeOut<'_> {
        VolumeOut {
            residual: &mut *self.residual,
            matrix: &mut *self.matrix,
            upper: &mut *self.upper,
        }
    }
}

impl<H: Hyperelastic + Sync, L: GrowthLaw + Sync> Problem<'_, H, L> {
    /// Adds the pointwise volume term over `rule` (a volume rule of the cell of `values`).
    pub(super) fn add_elasticity(
        &self,
        values: &mut CellValues<'_>,
        rule: &PointRule<'_>,
        eval: Evaluation,
        mut out: VolumeOut<'_>,
    ) -> Result<(), SolverError> {
        let cell = values.cell();
        for q in 0..rule.len() {
            let p = values.reinit_at(rule, q);
            let acc = p.accumulated()?;
            let resp = self.material_at(cell, &p.f, p.x, acc.as_ref(), rule.state_point(q), eval.t, eval.dt)?;
            add_volume_point(
                p.w,
                &p.shape.grads,
                &resp.first_piola_kirchhoff,
                eval.with_tangent.then_some(&resp.first_elasticity),
                out.reborrow(),
            );
        }
        Ok(())
    }
}

/// Adds one volume point: R_{ai} += w P_iJ ∂_J N_a, K += w ∂_J N_a A_iJkL ∂_L N_b.
///
/// With a major-symmetric A (A_iJkL = A_kLiJ, every hyperelastic law; checked to round-off)
/// only the node blocks b ≥ a are computed, into `upper`, to be mirrored by
/// [`fold_upper_blocks`]; otherwise the whole matrix goes into `matrix`.
pub(super) fn add_volume_point(w: f64, grads: &[[f64; 3]], p: &Matrix3<f64>, aa: Option<&Tensor4>, out: VolumeOut<'_>) {
    let VolumeOut {
        residual,
        matrix,
        upper,
    } = out;
    let m = 3 * grads.len();
    for (a, ga) in grads.iter().enumerate() {
        for i in 0..3 {
            residual[3 * a + i] += w * (p[(i, 0)] * ga[0] + p[(i, 1)] * ga[1] + p[(i, 2)] * ga[2]);
        }
    }
    let Some(aa) = aa else { return };
    let symmetric = is_major_symmetric(aa);
    let target: &mut [f64] = if symmetric { upper } else { matrix };
    for (a, ga) in grads.iter().enumerate() {
        let first = if symmetric { a } else { 0 };
        for i in 0..3 {
            // c_kL = w Σ_J ∇N_a,J A_iJkL
            let mut c = [[0.0; 3]; 3];
            for (k, ck) in c.iter_mut().enumerate() {
                for (l, ckl) in ck.iter_mut().enumerate() {
                    *ckl = w * (0..3).map(|j| ga[j] * aa[(3 * i + j, 3 * k + l)]).sum::<f64>();
                }
            }
            let row = (3 * a + i) * m;
            let entries = &mut target[row + 3 * first..row + m];
            for (block, gb) in entries.chunks_exact_mut(3).zip(&grads[first..]) {
                for (entry, ck) in block.iter_mut().zip(&c) {
                    *entry += ck[0] * gb[0] + ck[1] * gb[1] + ck[2] * gb[2];
                }
            }
        }
    }
}

/// Whether A_iJkL = A_kLiJ to round-off (relative 1e-13 of the largest entry).
fn is_major_symmetric(aa: &Tensor4) -> bool {
    let scale = aa.amax();
    (0..9).all(|r| (r + 1..9).all(|s| (aa[(r, s)] - aa[(s, r)]).abs() <= 1e-13 * scale))
}

/// Adds the node blocks b ≥ a of `upper` to `matrix` and their transposes to the blocks
/// b < a (`m` element dofs, three per node).
fn fold_upper_blocks(upper: &[f64], matrix: &mut [f64], m: usize) {
    for r in 0..m {
        for c in 0..m {
            let v = if c / 3 >= r / 3 {
                upper[r * m + c]
            } else {
                upper[c * m + r]
            };
            matrix[r * m + c] += v;
        }
    }
}
