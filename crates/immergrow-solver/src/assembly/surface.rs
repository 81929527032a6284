//! Surface loads on the embedded surface Γ₀ ([`SurfaceLoad`](crate::surface_load::SurfaceLoad): contact, pressure, ...):
//! R_{ai} −= w t_i N_a and its tangent (see [`crate::surface_load`]), and the surface points
//! with the solution there.

use super::cell_values::{CellValues, PointRule, PointValues, ShapeValues};
use super::elasticity::ElementArrays;
use super::{Evaluation, Problem};
use crate::surface_load::{SurfacePoint, SurfaceTraction};
use crate::SolverError;
use immergrow_material::{GrowthLaw, Hyperelastic};
use rayon::prelude::*;

impl<H: Hyperelastic + Sync, L: GrowthLaw + Sync> Problem<'_, H, L> {
    /// Number of points of the surface rules over the active cells (0 without surface
    /// rules): the range of [`SurfacePoint::index`].
    pub fn n_surface_points(&self) -> usize {
        self.surface_offsets.last().copied().unwrap_or(0)
    }

    /// Every point of the embedded surface with the solution `u` there, in index order.
    pub fn surface_points(&self, u: &[f64]) -> Result<Vec<SurfacePoint>, SolverError> {
        if self.surface_offsets.is_empty() {
            return Ok(Vec::new());
        }
        let per_cell: Vec<Vec<SurfacePoint>> = self
            .cells()
            .par_iter()
            .enumerate()
            .map(|(active, &cell)| {
                let dofs = self.cell_dofs(cell)?;
                let mut values = self.cell_values(cell, &dofs, Some(u));
                let rule = PointRule::surface(self.rules.surface(cell));
                let first = self.surface_offsets[active];
                Ok((0..rule.len())
                    .map(|q| surface_point(&values.reinit_at(&rule, q), cell, first + q))
                    .collect())
            })
            .collect::<Result<_, SolverError>>()?;
        Ok(per_cell.into_iter().flatten().collect())
    }

    /// Adds the surface loads over the surface rule of the cell of `values`, the `active`-th
    /// of [`Problem::cells`].
    pub(super) fn add_surface_loads(
        &self,
        values: &mut CellValues<'_>,
        active: usize,
        eval: Evaluation,
        out: &mut ElementArrays,
    ) -> Result<(), SolverError> {
        let cell = values.cell();
        let rule = PointRule::surface(self.rules.surface(cell));
        for q in 0..rule.len() {
            let p = values.reinit_at(&rule, q);
            let point = surface_point(&p, cell, self.surface_offsets[active] + q);
            for load in &self.surface_loads {
                if let Some(traction) = load.traction(&point, eval.t)? {
                    add_surface_traction(point.weight, &traction, p.shape, eval.with_tangent, out);
                }
            }
        }
        Ok(())
    }
}

/// The surface point of global index `index` at the values `p` of a surface rule of `cell`.
fn surface_point(p: &PointValues<'_>, cell: usize, index: usize) -> SurfacePoint {
    SurfacePoint {
        index,
        cell,
        position: p.x,
        normal: p.normal,
        weight: p.w,
        displacement: p.displacement(),
        deformation_gradient: p.f,
    }
}

/// Adds one point of a surface load: R_{ai} −= w t_i N_a and its tangent (see
/// [`crate::surface_load`]).
fn add_surface_traction(
    w: f64,
    load: &SurfaceTraction,
    shape: &ShapeValues,
    with_tangent: bool,
    out: &mut ElementArrays,
) {
    let m = 3 * shape.values.len();
    for (a, &na) in shape.values.iter().enumerate() {
        for i in 0..3 {
            out.residual[3 * a + i] -= w * load.traction[i] * na;
        }
    }
    if !with_tangent {
        return;
    }
    for (a, &na) in shape.values.iter().enumerate() {
        for i in 0..3 {
            let row = (3 * a + i) * m;
            for (b, (&nb, gb)) in shape.values.iter().zip(&shape.grads).enumerate() {
                for k in 0..3 {
                    let mut d = load.d_displacement[i][k] * nb;
                    if let Some(dg) = &load.d_gradient {
                        d += dg[i][3 * k] * gb[0] + dg[i][3 * k + 1] * gb[1] + dg[i][3 * k + 2] * gb[2];
                    }
                    out.matrix[row + 3 * b + k] -= w * na * d;
                }
            }
        }
    }
}
