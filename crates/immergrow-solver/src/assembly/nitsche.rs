//! The embedded Dirichlet condition u = g on Γ (see the module docs of [`super`]): the
//! penalty term, Nitsche's consistency and symmetric terms, and the bulk's stress at a
//! surface point (P(F), or P_eff of the projected cell with its cell-wide couplings).

use super::cell_values::{CellValues, PointRule, ShapeValues};
use super::elasticity::ElementArrays;
use super::projected::{non_positive_jacobian, CellCouplings, ProjectedCell};
use super::{DirichletMethod, EmbeddedDirichlet, Evaluation, Problem};
use crate::dilatation::{projected_gradient, PointTerms, Vector9};
use crate::history::StatePoint;
use crate::mapping::Accumulated;
use crate::SolverError;
use immergrow_material::{GrowthLaw, Hyperelastic, Tensor4};
use nalgebra::Matrix3;

/// What the bulk stress at a surface point of a cell is computed from: the cell and, for the
/// projected dilatation, its projected fields and (for the tangent) their couplings.
struct SurfaceBulk<'c> {
    cell: usize,
    projected: Option<&'c ProjectedCell>,
    couplings: Option<&'c CellCouplings>,
}

/// The bulk's stress at a surface point (the flux of Nitsche's consistency term).
struct SurfaceFlux {
    /// First Piola–Kirchhoff stress P (stress).
    stress: Matrix3<f64>,
    /// ∂P/∂F at the point (stress), the cell-wide fields held fixed.
    tangent: Tensor4,
    /// The projected dilatation's dependence on every dof of the cell, with the tangent.
    cell: Option<CellCoupling>,
}

/// δP at a surface point through the cell's projected fields:
/// δP = ∂P/∂J̄ δJ̄(x) + ∂P/∂π δπ(x), δJ̄(x) = Σ_c `d_jbar_dofs`[c] δu_c, likewise for π.
struct CellCoupling {
    /// ∂P/∂J̄ = g_Fj, flattened row by row.
    d_stress_d_jbar: Vector9,
    /// ∂J̄(x)/∂u_c over the element's dofs c.
    d_jbar_dofs: Vec<f64>,
    /// ∂P/∂π = J F⁻ᵀ, flattened row by row.
    d_stress_d_pi: Vector9,
    /// ∂π(x)/∂u_c over the element's dofs c.
    d_pi_dofs: Vec<f64>,
}

/// The penalty of an embedded Dirichlet condition at a surface point.
pub(super) struct DirichletPenalty {
    /// β_h = β E₀ / h_min (stress/length).
    pub(super) beta: f64,
    /// A₀ = A at F = I and t = 0 (stress).
    pub(super) rest_elasticity: Tensor4,
}

/// One surface point of the embedded condition: weight, β_h, normal, the gap u − g and the
/// shape values there.
struct DirichletPoint<'s> {
    w: f64,
    beta: f64,
    normal: [f64; 3],
    gap: [f64; 3],
    shape: &'s ShapeValues,
}

impl<H: Hyperelastic + Sync, L: GrowthLaw + Sync> Problem<'_, H, L> {
    /// Adds the embedded condition over the surface rule of the cell of `values`; with the
    /// projected dilatation, `projected` is the cell's projected data (Nitsche's flux is its
    /// P_eff).
    pub(super) fn add_dirichlet(
        &self,
        condition: &EmbeddedDirichlet<'_>,
        values: &mut CellValues<'_>,
        projected: Option<&ProjectedCell>,
        eval: Evaluation,
        out: &mut ElementArrays,
    ) -> Result<(), SolverError> {
        let cell = values.cell();
        let rule = PointRule::surface(self.rules.surface(cell));
        let h_min = self.h_min();
        let nitsche = condition.method == DirichletMethod::Nitsche;
        // The projected element's cell-wide couplings (through J̄ and π) of the flux.
        let couplings = match (projected, nitsche && eval.with_tangent && !rule.is_empty()) {
            (Some(pc), true) => Some(pc.couplings(out.residual.len())),
            _ => None,
        };
        let bulk = SurfaceBulk {
            cell,
            projected,
            couplings: couplings.as_ref(),
        };
        for q in 0..rule.len() {
            let p = values.reinit_at(&rule, q);
            let acc = p.accumulated()?;
            let penalty = self.dirichlet_penalty(condition, cell, p.x, acc.as_ref(), h_min)?;
            let g = (condition.displacement)(p.x, eval.t);
            let u = p.displacement();
            let gap = [u[0] - g[0], u[1] - g[1], u[2] - g[2]];
            let flux = if nitsche {
                Some(self.surface_flux(&bulk, &p.f, p.x, acc.as_ref(), eval)?)
            } else {
                None
            };
            let point = DirichletPoint {
                w: p.w,
                beta: penalty.beta,
                normal: p.normal,
                gap,
                shape: p.shape,
            };
            add_penalty_point(&point, eval.with_tangent, out);
            if let Some(flux) = &flux {
                add_nitsche_point(&point, flux, &penalty.rest_elasticity, eval.with_tangent, out);
            }
        }
        Ok(())
    }

    /// The smallest cell size h_min (length).
    pub(super) fn h_min(&self) -> f64 {
        self.space
            .grid()
            .cell_size()
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min)
    }

    /// The penalty β E₀ / h_min of an embedded Dirichlet condition at the surface point `x`,
    /// and A₀ = A at F = I. E₀ = max_i A₀_iiii is the material's largest normal stiffness
    /// (λ + 2μ, the P-wave modulus, for an isotropic law; κ + 4μ/3 for the nearly
    /// incompressible one): Nitsche's symmetric term carries A₀, λ included, so a penalty
    /// scaled with μ alone stops being coercive as λ/μ grows.
    pub(super) fn dirichlet_penalty(
        &self,
        condition: &EmbeddedDirichlet<'_>,
        cell: usize,
        x: [f64; 3],
        acc: Option<&Accumulated>,
        h_min: f64,
    ) -> Result<DirichletPenalty, SolverError> {
        let a0 = self
            .material_at(cell, &Matrix3::identity(), x, acc, StatePoint::Cell, 0.0, 0.0)?
            .first_elasticity;
        Ok(DirichletPenalty {
            beta: condition.penalty * normal_stiffness(&a0) / h_min,
            rest_elasticity: a0,
        })
    }

    /// The bulk's stress at the surface point `x` (deformation gradient `f` there), the flux
    /// of Nitsche's consistency term: P(F) for the pointwise element; for the projected
    /// dilatation the cell's P_eff = g_F(F, J̄(x)) + π(x) J F⁻ᵀ, with J̄ and π the cell's
    /// projected fields evaluated at x, and (with the tangent) the derivatives through J̄ and
    /// π, which depend on every dof of the cell (module docs of [`crate::dilatation`]).
    fn surface_flux(
        &self,
        bulk: &SurfaceBulk<'_>,
        f: &Matrix3<f64>,
        x: [f64; 3],
        acc: Option<&Accumulated>,
        eval: Evaluation,
    ) -> Result<SurfaceFlux, SolverError> {
        let cell = bulk.cell;
        let Some(pc) = bulk.projected else {
            let resp = self.material_at(cell, f, x, acc, StatePoint::Cell, eval.t, eval.dt)?;
            return Ok(SurfaceFlux {
                stress: resp.first_piola_kirchhoff,
                tangent: resp.first_elasticity,
                cell: None,
            });
        };
        let n = pc.basis.values(x);
        let (j, j_bar) = (f.determinant(), n.dot(&pc.dilatation));
        if j.is_nan() || j <= 0.0 {
            return Err(non_positive_jacobian(cell, "J", j));
        }
        if j_bar.is_nan() || j_bar <= 0.0 {
            return Err(non_positive_jacobian(cell, "J_bar", j_bar));
        }
        let resp = self.material_at(
            cell,
            &projected_gradient(f, j, j_bar),
            x,
            acc,
            StatePoint::Cell,
            eval.t,
            eval.dt,
        )?;
        let terms = PointTerms::new(
            f,
            j_bar,
            &resp.first_piola_kirchhoff,
            eval.with_tangent.then_some(&resp.first_elasticity),
        );
        let pi = pc.pressure_at(&n);
        let coupling = bulk.couplings.map(|c| cell_coupling(pc, c, &n, &terms));
        Ok(SurfaceFlux {
            stress: terms.effective_stress(pi),
            tangent: terms.effective_tangent(pi),
            cell: coupling,
        })
    }
}

/// The dependence of P_eff at a surface point (basis values `n`, point terms `terms`) on the
/// dofs of the projected cell `pc`: δJ̄(x) = N(x)ᵀ M⁻¹ G δu, δπ(x) = N(x)ᵀ (Lᵀ + S G) δu.
fn cell_coupling(
    pc: &ProjectedCell,
    couplings: &CellCouplings,
    n: &crate::dilatation::ModeVector,
    terms: &PointTerms,
) -> CellCoupling {
    let CellCouplings { g, l, s } = couplings;
    let mn = pc.inverse_mass * n;
    let modes = pc.basis.size();
    let d_jbar_dofs = g.iter().map(|gr| (0..modes).map(|k| mn[k] * gr[k]).sum()).collect();
    let d_pi_dofs = g
        .iter()
        .zip(l)
        .map(|(gr, lr)| {
            (0..modes)
                .map(|k| n[k] * (lr[k] + (0..modes).map(|j| s[(k, j)] * gr[j]).sum::<f64>()))
                .sum()
        })
        .collect();
    CellCoupling {
        d_stress_d_jbar: terms.g_fj,
        d_jbar_dofs,
        d_stress_d_pi: terms.cof * terms.jac,
        d_pi_dofs,
    }
}

/// The largest normal stiffness max_i A_iiii of an elasticity tensor (stress): λ + 2μ for
/// an isotropic law at F = I.
fn normal_stiffness(a: &Tensor4) -> f64 {
    (0..3).map(|i| a[(4 * i, 4 * i)]).fold(f64::NEG_INFINITY, f64::max)
}

/// Adds the penalty term of one surface point: R_{ai} += w β_h (u − g)_i N_a and its tangent.
fn add_penalty_point(point: &DirichletPoint<'_>, with_tangent: bool, out: &mut ElementArrays) {
    let DirichletPoint {
        w, beta, gap, shape, ..
    } = *point;
    let m = out.residual.len();
    for (a, &na) in shape.values.iter().enumerate() {
        for (i, gi) in gap.iter().enumerate() {
            out.residual[3 * a + i] += w * beta * gi * na;
        }
    }
    if with_tangent {
        for (a, &na) in shape.values.iter().enumerate() {
            for (b, &nb) in shape.values.iter().enumerate() {
                for i in 0..3 {
                    out.matrix[(3 * a + i) * m + 3 * b + i] += w * beta * na * nb;
                }
            }
        }
    }
}

/// Adds Nitsche's consistency and symmetric terms of one surface point (see the module
/// docs), with the bulk's `flux` there and A₀.
fn add_nitsche_point(
    point: &DirichletPoint<'_>,
    flux: &SurfaceFlux,
    a0: &Tensor4,
    with_tangent: bool,
    out: &mut ElementArrays,
) {
    let DirichletPoint {
        w, normal, gap, shape, ..
    } = *point;
    let m = out.residual.len();
    let p = flux.stress;
    // t0[a][i][k] = Σ_{J,L} A0_{kL iJ} ∂_J N_a N_L: traction of the test field e_i N_a, component k.
    let mut t0 = vec![[[0.0; 3]; 3]; shape.values.len()];
    for (a, ga) in shape.grads.iter().enumerate() {
        for i in 0..3 {
            for k in 0..3 {
                let mut s = 0.0;
                for l in 0..3 {
                    for j in 0..3 {
                        s += a0[(3 * k + l, 3 * i + j)] * ga[j] * normal[l];
                    }
                }
                t0[a][i][k] = s;
            }
        }
    }
    for (a, &na) in shape.values.iter().enumerate() {
        for i in 0..3 {
            let pn = p[(i, 0)] * normal[0] + p[(i, 1)] * normal[1] + p[(i, 2)] * normal[2];
            let sym: f64 = (0..3).map(|k| t0[a][i][k] * gap[k]).sum();
            out.residual[3 * a + i] -= w * (pn * na + sym);
        }
    }
    if !with_tangent {
        return;
    }
    let aa = &flux.tangent;
    for (a, &na) in shape.values.iter().enumerate() {
        for i in 0..3 {
            let row = (3 * a + i) * m;
            for (b, (&nb, gb)) in shape.values.iter().zip(&shape.grads).enumerate() {
                for k in 0..3 {
                    // consistency: N_a Σ_{J,L} A_iJkL N_J ∂_L N_b
                    let mut c = 0.0;
                    for j in 0..3 {
                        for l in 0..3 {
                            c += aa[(3 * i + j, 3 * k + l)] * normal[j] * gb[l];
                        }
                    }
                    out.matrix[row + 3 * b + k] -= w * (na * c + nb * t0[a][i][k]);
                }
            }
        }
    }
    if let Some(coupling) = &flux.cell {
        add_flux_coupling(point, coupling, &mut out.matrix);
    }
}

/// Adds the consistency term's dependence on the projected cell's fields:
/// (∂P/∂J̄ N)_i and (∂P/∂π N)_i times the cell-wide derivatives of J̄(x) and π(x).
fn add_flux_coupling(point: &DirichletPoint<'_>, coupling: &CellCoupling, matrix: &mut [f64]) {
    let DirichletPoint { w, normal, shape, .. } = *point;
    let m = 3 * shape.values.len();
    let along_normal =
        |v: &Vector9, i: usize| v[3 * i] * normal[0] + v[3 * i + 1] * normal[1] + v[3 * i + 2] * normal[2];
    for (a, &na) in shape.values.iter().enumerate() {
        for i in 0..3 {
            let (dj, dp) = (
                along_normal(&coupling.d_stress_d_jbar, i),
                along_normal(&coupling.d_stress_d_pi, i),
            );
            let row = &mut matrix[(3 * a + i) * m..(3 * a + i + 1) * m];
            for ((entry, jc), pc) in row.iter_mut().zip(&coupling.d_jbar_dofs).zip(&coupling.d_pi_dofs) {
                *entry -= w * na * (dj * jc + dp * pc);
            }
        }
    }
}
