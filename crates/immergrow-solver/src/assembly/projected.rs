//! The projected-dilatation cell (see [`crate::dilatation`]): J̄ and the pressure π projected
//! per cell, the element's residual and tangent, and the tangent applied to a field of
//! gradient increments (for the growth predictor).

use super::cell_values::{CellValues, PointRule};
use super::elasticity::{add_volume_point, VolumeOut};
use super::{Evaluation, Problem};
use crate::dilatation::{projected_gradient, ModeMatrix, ModeVector, PointTerms, ProjectionBasis, Vector9, MODES};
use crate::history::StatePoint;
use crate::mapping::Accumulated;
use crate::SolverError;
use immergrow_material::{GrowthLaw, Hyperelastic, MaterialPointResponse};
use nalgebra::Matrix3;

/// What the projection needs of one volume point of a cell: its position and weight, the
/// shape gradients, a deformation gradient F with its determinant, and the accumulated map
/// of staged growth.
pub(super) struct PointKinematics {
    /// Position X (length).
    pub(super) x: [f64; 3],
    /// Weight in physical volume.
    pub(super) w: f64,
    /// Physical shape gradients.
    pub(super) grads: Vec<[f64; 3]>,
    /// F.
    pub(super) f: Matrix3<f64>,
    /// det F.
    pub(super) jacobian: f64,
    /// X₀ and F_acc (staged growth).
    pub(super) accumulated: Option<Accumulated>,
}

/// One quadrature point of a projected-dilatation cell (see [`crate::dilatation`]).
pub(super) struct ProjectedPoint {
    /// Weight in physical volume.
    pub(super) w: f64,
    /// Physical shape gradients.
    pub(super) grads: Vec<[f64; 3]>,
    /// Projection basis N(X).
    pub(super) n: ModeVector,
    /// The material response at F̄.
    pub(super) response: MaterialPointResponse,
    pub(super) terms: PointTerms,
}

/// A cell of the projected-dilatation element: its points, M⁻¹, and the coefficients of J̄
/// and of the projected pressure π in the basis.
pub(super) struct ProjectedCell {
    pub(super) points: Vec<ProjectedPoint>,
    pub(super) basis: ProjectionBasis,
    pub(super) inverse_mass: ModeMatrix,
    /// Coefficients of J̄.
    pub(super) dilatation: ModeVector,
    /// Coefficients of π.
    pub(super) pressure: ModeVector,
}

/// The cell-coupling factors of a projected cell's tangent (module docs of
/// [`crate::dilatation`]): G and L transposed (`[dof][k]`) and S.
pub(super) struct CellCouplings {
    /// Gᵀ, one row of modes per element dof.
    pub(super) g: Vec<[f64; MODES]>,
    /// Lᵀ, one row of modes per element dof.
    pub(super) l: Vec<[f64; MODES]>,
    /// S.
    pub(super) s: ModeMatrix,
}

/// The error of a non-positive (or NaN) J or J̄ at a point of `cell`.
pub(super) fn non_positive_jacobian(cell: usize, name: &'static str, value: f64) -> SolverError {
    SolverError::Material {
        cell,
        source: immergrow_material::MaterialError::NonPositiveJacobian { name, value },
    }
}

impl ProjectedCell {
    /// π at a point with basis values `n`.
    pub(super) fn pressure_at(&self, n: &ModeVector) -> f64 {
        n.dot(&self.pressure)
    }

    /// P_eff at point `q` (its Cauchy stress is P_eff Fᵀ / J).
    pub(super) fn effective_stress(&self, q: usize) -> Matrix3<f64> {
        let p = &self.points[q];
        p.terms.effective_stress(self.pressure_at(&p.n))
    }

    /// Adds residual and (with `with_tangent`) the tangent of the module docs of
    /// [`crate::dilatation`] to the element arrays.
    pub(super) fn add_to(&self, with_tangent: bool, mut out: VolumeOut<'_>) {
        for (q, p) in self.points.iter().enumerate() {
            let tangent = with_tangent.then(|| p.terms.effective_tangent(self.pressure_at(&p.n)));
            add_volume_point(
                p.w,
                &p.grads,
                &self.effective_stress(q),
                tangent.as_ref(),
                out.reborrow(),
            );
        }
        if !with_tangent || self.points.is_empty() {
            return;
        }
        self.add_cell_couplings(out.matrix, out.residual.len());
    }

    /// Adds the cell-wide part L G + Gᵀ Lᵀ + Gᵀ S G of the tangent to the row-major `matrix`
    /// of `m` element dofs.
    fn add_cell_couplings(&self, matrix: &mut [f64], m: usize) {
        let modes = self.basis.size();
        let CellCouplings { g, l, s } = self.couplings(m);
        for r in 0..m {
            // (Gᵀ S)_r
            let mut gs = [0.0; MODES];
            for (k, gsk) in gs.iter_mut().enumerate().take(modes) {
                *gsk = (0..modes).map(|j| g[r][j] * s[(j, k)]).sum();
            }
            let row = &mut matrix[r * m..(r + 1) * m];
            for c in 0..m {
                let mut v = 0.0;
                for k in 0..modes {
                    v += l[r][k] * g[c][k] + g[r][k] * l[c][k] + gs[k] * g[c][k];
                }
                row[c] += v;
            }
        }
    }

    /// The cell-coupling factors of the tangent (module docs of [`crate::dilatation`]) for
    /// `m` element dofs.
    pub(super) fn couplings(&self, m: usize) -> CellCouplings {
        let mut g = vec![[0.0; MODES]; m];
        let mut l = vec![[0.0; MODES]; m];
        let mut h = ModeMatrix::zeros();
        let mut buf = vec![0.0; m];
        for p in &self.points {
            let y = p.terms.cof * p.terms.jac;
            transposed_gradient_map(&p.grads, y.as_slice(), &mut buf);
            let mn = self.inverse_mass * p.n;
            for (gr, bv) in g.iter_mut().zip(&buf) {
                for (gk, nk) in gr.iter_mut().zip(p.n.iter()) {
                    *gk += p.w * nk * bv;
                }
            }
            transposed_gradient_map(&p.grads, p.terms.g_fj.as_slice(), &mut buf);
            for (lr, bv) in l.iter_mut().zip(&buf) {
                for (lk, mk) in lr.iter_mut().zip(mn.iter()) {
                    *lk += p.w * bv * mk;
                }
            }
            h += p.n * p.n.transpose() * (p.w * p.terms.g_jj);
        }
        CellCouplings {
            g,
            l,
            s: self.inverse_mass * h * self.inverse_mass,
        }
    }

    /// The tangent applied to a field of gradient increments δF_q at the cell's points
    /// (`increments[q]`, flattened row by row) instead of to nodal displacements:
    /// Σ_q w_q Bᵀ_q A_eff,q δF_q + L (G δF) + Gᵀ (Lᵀ δF) + Gᵀ S (G δF), with
    /// (G δF)_k = Σ_q w_q N_q,k J_q c_q : δF_q and (Lᵀ δF)_k = Σ_q w_q (g_Fj,q : δF_q)(M⁻¹N_q)_k.
    /// For δF_q = B_q u it is the element tangent times u. Needs the tangent terms.
    pub(super) fn tangent_action(&self, increments: &[Vector9], m: usize) -> Vec<f64> {
        let mut out = vec![0.0; m];
        let mut g_df = ModeVector::zeros();
        let mut l_df = ModeVector::zeros();
        let mut buf = vec![0.0; m];
        for (p, df) in self.points.iter().zip(increments) {
            let a = p.terms.effective_tangent(self.pressure_at(&p.n));
            let stress = a * df;
            transposed_gradient_map(&p.grads, stress.as_slice(), &mut buf);
            for (o, b) in out.iter_mut().zip(&buf) {
                *o += p.w * b;
            }
            g_df += p.n * (p.w * p.terms.jac * p.terms.cof.dot(df));
            l_df += self.inverse_mass * p.n * (p.w * p.terms.g_fj.dot(df));
        }
        let CellCouplings { g, l, s } = self.couplings(m);
        let s_g_df = s * g_df;
        for (r, o) in out.iter_mut().enumerate() {
            for k in 0..self.basis.size() {
                *o += l[r][k] * g_df[k] + g[r][k] * l_df[k] + g[r][k] * s_g_df[k];
            }
        }
        out
    }
}

/// Bᵀ y for a flattened 3×3 y: (Bᵀ y)_{3a+i} = Σ_J y_{iJ} ∂_J N_a.
fn transposed_gradient_map(grads: &[[f64; 3]], y: &[f64], out: &mut [f64]) {
    for (a, ga) in grads.iter().enumerate() {
        for i in 0..3 {
            out[3 * a + i] = y[3 * i] * ga[0] + y[3 * i + 1] * ga[1] + y[3 * i + 2] * ga[2];
        }
    }
}

impl<H: Hyperelastic + Sync, L: GrowthLaw + Sync> Problem<'_, H, L> {
    /// The projected-dilatation data of the cell of `values` from its volume rule (two
    /// passes: J̄, then the material at F̄); the tangent terms only with the tangent.
    pub(super) fn projected_cell(
        &self,
        values: &mut CellValues<'_>,
        eval: Evaluation,
    ) -> Result<ProjectedCell, SolverError> {
        let cell = values.cell();
        let rule = PointRule::volume(self.rules.volume(cell));
        let mut points = Vec::with_capacity(rule.len());
        for q in 0..rule.len() {
            let p = values.reinit_at(&rule, q);
            let j = p.f.determinant();
            if j.is_nan() || j <= 0.0 {
                return Err(non_positive_jacobian(cell, "J", j));
            }
            let accumulated = p.accumulated()?;
            points.push(PointKinematics {
                x: p.x,
                w: p.w,
                grads: p.shape.grads.clone(),
                f: p.f,
                jacobian: j,
                accumulated,
            });
        }
        self.projected_cell_from(cell, points, eval)
    }

    /// The projected-dilatation data of `cell` from the kinematics at its volume points.
    pub(super) fn projected_cell_from(
        &self,
        cell: usize,
        first: Vec<PointKinematics>,
        eval: Evaluation,
    ) -> Result<ProjectedCell, SolverError> {
        let xs: Vec<[f64; 3]> = first.iter().map(|p| p.x).collect();
        let ws: Vec<f64> = first.iter().map(|p| p.w).collect();
        let degree = self.space.degree().saturating_sub(1).min(2);
        let basis = ProjectionBasis::new(degree, &xs, &ws, self.space.grid().cell_size());
        let inverse_mass = basis.inverse_mass(&xs, &ws).unwrap_or_else(ModeMatrix::zeros);
        let mut moment = ModeVector::zeros();
        for p in &first {
            moment += basis.values(p.x) * (p.w * p.jacobian);
        }
        let coefficients = inverse_mass * moment;
        let mut points = Vec::with_capacity(first.len());
        let mut pressure_moment = ModeVector::zeros();
        for (q, p) in first.into_iter().enumerate() {
            let n = basis.values(p.x);
            let j_bar = n.dot(&coefficients);
            if j_bar.is_nan() || j_bar <= 0.0 {
                return Err(non_positive_jacobian(cell, "J_bar", j_bar));
            }
            let f_bar = projected_gradient(&p.f, p.jacobian, j_bar);
            let response = self.material_at(
                cell,
                &f_bar,
                p.x,
                p.accumulated.as_ref(),
                StatePoint::Volume(q),
                eval.t,
                eval.dt,
            )?;
            let terms = PointTerms::new(
                &p.f,
                j_bar,
                &response.first_piola_kirchhoff,
                eval.with_tangent.then_some(&response.first_elasticity),
            );
            pressure_moment += n * (p.w * terms.g_j);
            points.push(ProjectedPoint {
                w: p.w,
                grads: p.grads,
                n,
                response,
                terms,
            });
        }
        Ok(ProjectedCell {
            points,
            basis,
            inverse_mass,
            dilatation: coefficients,
            pressure: inverse_mass * pressure_moment,
        })
    }
}
