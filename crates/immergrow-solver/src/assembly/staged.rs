//! Staged growth: the accumulated map from the original configuration (see
//! [`Problem::with_reference_map`]) at a point, and the material evaluated through it.

use super::cell_values::ShapeValues;
use super::Problem;
use crate::history::StatePoint;
use crate::mapping::Accumulated;
use crate::SolverError;
use immergrow_material::{GrowthLaw, GrowthState, Hyperelastic, MaterialPointResponse, Tensor4};
use nalgebra::Matrix3;

impl<H, L> Problem<'_, H, L> {
    /// X₀ at the nodes of `cell` when a reference map is set.
    pub(super) fn cell_originals(&self, cell: usize) -> Option<Vec<[f64; 3]>> {
        let map = self.reference?;
        let nodes = self.space.cell_nodes_vec(cell);
        Some(nodes.iter().map(|&n| map.original_positions()[n]).collect())
    }
}

/// X₀ and F_acc at a point of a cell from the cell's nodal X₀ and the shape values there.
pub(super) fn accumulated(cell: usize, x0: &[[f64; 3]], shape: &ShapeValues) -> Result<Accumulated, SolverError> {
    let mut original = [0.0; 3];
    let mut g = Matrix3::zeros();
    for ((xa, na), ga) in x0.iter().zip(&shape.values).zip(&shape.grads) {
        for r in 0..3 {
            original[r] += na * xa[r];
            for c in 0..3 {
                g[(r, c)] += xa[r] * ga[c];
            }
        }
    }
    let f = g.try_inverse().ok_or(SolverError::SingularReferenceMap { cell })?;
    let jacobian = f.determinant();
    Ok(Accumulated {
        original,
        deformation_gradient: f,
        jacobian,
    })
}

impl<H, L> Problem<'_, H, L> {
    /// The values of the coupled fields at the point `x` of `cell` (in `buffer`; empty
    /// without coupled fields): Σ_a N_a c_a with the cell's shape functions at x.
    fn coupled_values_at<'b>(&self, cell: usize, x: [f64; 3], buffer: &'b mut [f64]) -> &'b [f64] {
        let n = self.coupled_fields.len();
        if n == 0 {
            return &buffer[..0];
        }
        let grid = self.space.grid();
        let (lo, hi) = grid.cell_box(cell);
        let xi: [f64; 3] = std::array::from_fn(|a| (x[a] - lo[a]) / (hi[a] - lo[a]));
        for (value, field) in buffer.iter_mut().zip(&self.coupled_fields) {
            *value = field.read(|c| crate::scalar::problem::nodal_value_in(self.space, self.dofs, c, cell, xi));
        }
        &buffer[..n]
    }
}

impl<H: Hyperelastic + Sync, L: GrowthLaw + Sync> Problem<'_, H, L> {
    /// The material's response at deformation gradient `f` and position `x` of `cell`; with
    /// the accumulated map `acc`, at F F_acc and X₀, pulled back to the current reference
    /// configuration (see [`Problem::with_reference_map`]). The growth state starts from the
    /// history at `at` when the problem has one (its trial state is recorded there), from the
    /// point's initial state otherwise; the growth law sees the time t₀ + T·t and T·dt of the
    /// problem's time window.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn material_at(
        &self,
        cell: usize,
        f: &Matrix3<f64>,
        x: [f64; 3],
        acc: Option<&Accumulated>,
        at: StatePoint,
        t: f64,
        dt: f64,
    ) -> Result<MaterialPointResponse, SolverError> {
        let material_error = |source| SolverError::Material { cell, source };
        let (t, dt) = (self.time_offset + self.time_scale * t, self.time_scale * dt);
        let state_at = |x0: [f64; 3]| -> Result<GrowthState, SolverError> {
            let initial = self.initial_state_at(x0).map_err(material_error)?;
            match self.history.and_then(|h| h.committed_at(cell, at)) {
                Some(variables) => Ok(GrowthState::new(
                    initial
                        .growth_tensor
                        .with_variables(&variables)
                        .map_err(material_error)?,
                )),
                None => Ok(initial),
            }
        };
        let record = |resp: &MaterialPointResponse| {
            if let (Some(h), StatePoint::Volume(q)) = (self.history, at) {
                h.record_trial(cell, q, resp.state.growth_tensor.variables(), resp.local_iterations);
            }
        };
        let mut buffer = [0.0; super::MAX_COUPLED_FIELDS];
        let fields = self.coupled_values_at(cell, x, &mut buffer);
        let Some(acc) = acc else {
            let state = state_at(x)?;
            let resp = self
                .material
                .material_point_with_fields(f, &state, fields, x, t, dt)
                .map_err(material_error)?;
            record(&resp);
            return Ok(resp);
        };
        let fa = &acc.deformation_gradient;
        let state = state_at(acc.original)?;
        let mut resp = self
            .material
            .material_point_with_fields(&(f * fa), &state, fields, acc.original, t, dt)
            .map_err(material_error)?;
        record(&resp);
        // Pull back to the current reference configuration (see `with_reference_map`).
        let mut b = Tensor4::zeros();
        for i in 0..3 {
            for jj in 0..3 {
                for m in 0..3 {
                    b[(3 * i + jj, 3 * i + m)] = fa[(jj, m)];
                }
            }
        }
        resp.first_piola_kirchhoff = resp.first_piola_kirchhoff * fa.transpose() / acc.jacobian;
        resp.first_elasticity = b * resp.first_elasticity * b.transpose() / acc.jacobian;
        resp.energy /= acc.jacobian;
        Ok(resp)
    }
}
