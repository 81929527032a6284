//! The growth predictor: a first iterate near the grown state.
//!
//! At u = 0 a body that grows by F_g is held at its reference shape: Fₑ = F_g⁻¹, a
//! compression whose geometric stiffness (of the order of the stress, λ ln Jₑ) exceeds the
//! shear stiffness μ. The tangent there is indefinite, Newton needs the symmetric indefinite
//! factorisation (several times the cost of Cholesky) and extra iterations to leave that
//! region. The predictor instead starts from the linearisation about the stress-free grown
//! state F = F_g (where P = 0): P(I + ∇u) ≈ A_g : (I + ∇u − F_g), A_g = ∂P/∂F at F_g, so
//!
//! find u ∈ V_h (the problem's constraints):
//!     ∫_Ω ∇v : A_g : ∇u dV + g(u, v) + β E₀/h ∫_Γ_D u·v dA
//!     = ∫_Ω ∇v : A_g : (F_g(X, t) − I) dV + β E₀/h ∫_Γ_D g_D·v dA   for all v,
//!
//! with the problem's ghost penalty g, the finite cell's fictitious part with its factor α,
//! and an embedded Dirichlet condition by penalty whatever its method (E₀ = max_i A₀_iiii at F = I, the
//! penalty scale of docs/model.md (M34)). For constant isotropic growth ϑ with symmetry planes it
//! gives u = (ϑ − 1) X, the exact solution; for a graded ϑ(X) it is the small-strain
//! solution of the grown body, which leaves Newton only the finite-strain correction, with
//! positive definite tangents close to this system's matrix (so that a kept factor of it
//! preconditions them).
//!
//! With the projected dilatation the same linearisation is taken of the projected element:
//! its tangent evaluated at the point field F_q = F_g(X_q), and on the right-hand side that
//! tangent applied to the point field F_g − I, minus the element's internal force at F_g
//! (nonzero only where J_g is not in the projection space P_{k−1}). The predictor's matrix
//! is then the Newton tangent's own element, so its kept factor preconditions Newton's first
//! systems, and it is not locked for nearly incompressible materials.

use super::cell_values::{CellValues, PointRule};
use super::elasticity::{add_volume_point, ElementArrays, VolumeOut};
use super::projected::PointKinematics;
use super::{EmbeddedDirichlet, Evaluation, Problem};
use crate::dilatation::{Dilatation, Vector9};
use crate::history::StatePoint;
use crate::linear::LinearSolver;
use crate::SolverError;
use immergrow_material::{GrowthLaw, Hyperelastic};
use nalgebra::Matrix3;
use rayon::prelude::*;

/// The growth predictor's displacement and what it cost.
#[derive(Debug, Clone)]
pub struct GrowthPrediction {
    /// The dof vector u_p.
    pub displacement: Vec<f64>,
    /// Wall-clock seconds assembling its system.
    pub assembly_seconds: f64,
    /// Wall-clock seconds in the linear solver.
    pub solve_seconds: f64,
}

/// The element system of the predictor: dofs, right-hand side and row-major matrix.
struct PredictorElement {
    dofs: Vec<usize>,
    rhs: Vec<f64>,
    matrix: Vec<f64>,
}

impl<H: Hyperelastic + Sync, L: GrowthLaw + Sync> Problem<'_, H, L> {
    /// The growth predictor at load parameter `t` (see the module documentation of
    /// `assembly::predictor`), solved with `linear`; `None` for a problem with a reference map
    /// (a later stage of staged growth, which starts from the mapped state instead).
    pub fn growth_predictor(
        &self,
        t: f64,
        linear: &mut dyn LinearSolver,
    ) -> Result<Option<GrowthPrediction>, SolverError> {
        if self.reference.is_some() {
            return Ok(None);
        }
        let clock = std::time::Instant::now();
        let n = self.dofs.n_dofs();
        let (rhs, values) = match self.predictor_system(t) {
            Ok((rhs, values)) => (Ok(rhs), values),
            Err(e) => (Err(e), Vec::new()),
        };
        let rhs = self.sum_over_processes(rhs, n)?;
        let k = self.matrix(&values)?;
        let assembly_seconds = clock.elapsed().as_secs_f64();
        let clock = std::time::Instant::now();
        let solution = linear.solve(k, &rhs)?;
        let solve_seconds = clock.elapsed().as_secs_f64();
        log::debug!(
            "growth predictor at t = {t}: {} ({} refinement/CG its)",
            solution.method.name(),
            solution.iterations
        );
        // Exactly zero at the constrained dofs, also after an iterative solve.
        let mut displacement = solution.x;
        for (d, value) in displacement.iter_mut().enumerate() {
            if self.dofs.is_constrained(d) {
                *value = 0.0;
            }
        }
        Ok(Some(GrowthPrediction {
            displacement,
            assembly_seconds,
            solve_seconds,
        }))
    }

    /// This process's part of the predictor's right-hand side and matrix values.
    fn predictor_system(&self, t: f64) -> Result<(Vec<f64>, Vec<f64>), SolverError> {
        let n = self.dofs.n_dofs();
        let mut rhs = vec![0.0; n];
        let mut values = vec![0.0; self.pattern.nnz()];
        for chunk in self.cells().chunks(super::CHUNK_CELLS) {
            let elements: Vec<PredictorElement> = chunk
                .par_iter()
                .map(|&cell| self.predictor_element(cell, t))
                .collect::<Result<_, _>>()?;
            for e in &elements {
                self.scatter_predictor(e, &mut rhs, &mut values)?;
            }
        }
        for &(pos, v) in &self.constant_entries {
            values[pos] += v;
        }
        self.set_constrained_diagonal(&mut values);
        Ok((rhs, values))
    }

    /// Adds a predictor element to the right-hand side and the pattern's values (rows and
    /// columns of unconstrained dofs only).
    fn scatter_predictor(&self, e: &PredictorElement, rhs: &mut [f64], values: &mut [f64]) -> Result<(), SolverError> {
        let m = e.dofs.len();
        for (r, &dr) in e.dofs.iter().enumerate() {
            if self.dofs.is_constrained(dr) {
                continue;
            }
            rhs[dr] += e.rhs[r];
            for (c, &dc) in e.dofs.iter().enumerate() {
                if self.dofs.is_constrained(dc) {
                    continue;
                }
                let pos = self.pattern.position(dr, dc).ok_or(SolverError::OutsidePattern {
                    row: dr,
                    col: dc,
                    hint: " (the growth predictor)",
                })?;
                values[pos] += e.matrix[r * m + c];
            }
        }
        Ok(())
    }

    /// The predictor's element of `cell`: the volume term (pointwise or projected), the
    /// α-method's fictitious part and the embedded condition by penalty.
    fn predictor_element(&self, cell: usize, t: f64) -> Result<PredictorElement, SolverError> {
        let dofs = self.cell_dofs(cell)?;
        let mut values = self.cell_values(cell, &dofs, None);
        let mut out = ElementArrays::new(dofs.len(), true);
        match self.dilatation {
            Dilatation::Pointwise => {
                let rule = PointRule::volume(self.rules.volume(cell));
                self.add_predictor_volume(&mut values, &rule, t, out.volume())?;
            }
            Dilatation::Projected => self.projected_predictor(&mut values, t, out.volume())?,
        }
        if let Some(alpha) = self.alpha {
            let rule = PointRule::weighted_volume(self.rules.fictitious_volume(cell), Some(alpha));
            self.add_predictor_volume(&mut values, &rule, t, out.volume())?;
        }
        out.fold_upper();
        if let Some(condition) = &self.dirichlet {
            self.add_predictor_penalty(condition, &mut values, t, &mut out)?;
        }
        Ok(PredictorElement {
            dofs,
            rhs: out.residual,
            matrix: out.matrix,
        })
    }

    /// F_g at the position `x` of `cell` and load parameter `t`.
    fn growth_at(&self, cell: usize, x: [f64; 3], t: f64) -> Result<Matrix3<f64>, SolverError> {
        Ok(self
            .material_at(cell, &Matrix3::identity(), x, None, StatePoint::Cell, t, t)?
            .state
            .growth_tensor
            .tensor())
    }

    /// The pointwise volume term linearised about F = F_g over `rule`: K += w ∇N_a A_g ∇N_b,
    /// rhs += w (A_g : (F_g − I)) ∇N_a.
    fn add_predictor_volume(
        &self,
        values: &mut CellValues<'_>,
        rule: &PointRule<'_>,
        t: f64,
        mut out: VolumeOut<'_>,
    ) -> Result<(), SolverError> {
        let cell = values.cell();
        let identity = Matrix3::identity();
        for q in 0..rule.len() {
            let p = values.reinit_at(rule, q);
            let growth = self.growth_at(cell, p.x, t)?;
            let grown = self.material_at(cell, &growth, p.x, None, StatePoint::Cell, t, t)?;
            let a = &grown.first_elasticity;
            let target = growth - identity;
            let mut stress = Matrix3::zeros();
            for i in 0..3 {
                for j in 0..3 {
                    for k in 0..3 {
                        for l in 0..3 {
                            stress[(i, j)] += a[(3 * i + j, 3 * k + l)] * target[(k, l)];
                        }
                    }
                }
            }
            add_volume_point(p.w, &p.shape.grads, &stress, Some(a), out.reborrow());
        }
        Ok(())
    }

    /// The embedded condition by penalty over the surface rule of the cell of `values`:
    /// K += w β_h N_a N_b, rhs += w β_h g N_a.
    fn add_predictor_penalty(
        &self,
        condition: &EmbeddedDirichlet<'_>,
        values: &mut CellValues<'_>,
        t: f64,
        out: &mut ElementArrays,
    ) -> Result<(), SolverError> {
        let cell = values.cell();
        let m = out.residual.len();
        let rule = PointRule::surface(self.rules.surface(cell));
        let h_min = self.h_min();
        for q in 0..rule.len() {
            let p = values.reinit_at(&rule, q);
            let beta = self.dirichlet_penalty(condition, cell, p.x, None, h_min)?.beta;
            let g = (condition.displacement)(p.x, t);
            let w = p.w;
            for (a, na) in p.shape.values.iter().enumerate() {
                for (i, gi) in g.iter().enumerate() {
                    out.residual[3 * a + i] += w * beta * na * gi;
                }
                for (b, nb) in p.shape.values.iter().enumerate() {
                    for i in 0..3 {
                        out.matrix[(3 * a + i) * m + 3 * b + i] += w * beta * na * nb;
                    }
                }
            }
        }
        Ok(())
    }

    /// The projected-dilatation element linearised about F = F_g at the cell's volume points
    /// (module docs): K_e from the element's tangent at that point field, and the right-hand
    /// side K·(F_g − I) − R(F_g), the tangent applied to the point field F_g − I minus the
    /// internal force there (zero where J_g is in the projection space, as for constant
    /// growth, where the system is then solved by u = (ϑ − 1)X).
    fn projected_predictor(&self, values: &mut CellValues<'_>, t: f64, out: VolumeOut<'_>) -> Result<(), SolverError> {
        let cell = values.cell();
        let rule = PointRule::volume(self.rules.volume(cell));
        let identity = Matrix3::identity();
        let (mut points, mut increments) = (Vec::with_capacity(rule.len()), Vec::with_capacity(rule.len()));
        for q in 0..rule.len() {
            let p = values.reinit_at(&rule, q);
            let growth = self.growth_at(cell, p.x, t)?;
            points.push(PointKinematics {
                x: p.x,
                w: p.w,
                grads: p.shape.grads.clone(),
                f: growth,
                jacobian: growth.determinant(),
                accumulated: None,
            });
            let target = growth - identity;
            increments.push(Vector9::from_fn(|r, _| target[(r / 3, r % 3)]));
        }
        let eval = Evaluation {
            t,
            dt: t,
            with_tangent: true,
        };
        let projected = self.projected_cell_from(cell, points, eval)?;
        let VolumeOut {
            residual: rhs,
            matrix,
            upper,
        } = out;
        let mut internal = vec![0.0; rhs.len()];
        projected.add_to(
            true,
            VolumeOut {
                residual: &mut internal,
                matrix,
                upper,
            },
        );
        let action = projected.tangent_action(&increments, rhs.len());
        for ((r, a), f) in rhs.iter_mut().zip(&action).zip(&internal) {
            *r += a - f;
        }
        Ok(())
    }
}
