//! The projected-dilatation element (F̄ method): the volume ratio J = det F of the
//! displacement element replaced, inside the strain energy, by its L² projection J̄ onto
//! polynomials of one degree less than the displacement, cell by cell.
//!
//! **Why.** A displacement element whose J is free at every quadrature point has to satisfy
//! the volumetric constraint pointwise; when λ/μ is large (soft tissue: 10–10⁴) the
//! discrete solution pays for that with a large error, concentrated at free surfaces (the
//! growing ball at λ/μ = 10 with Q2: 1.4e-4 at the surface against 3e-6 at λ/μ = 1, on the
//! same grid). Projecting J onto P_{k−1} per cell (P0 for Q1: the mean dilatation of
//! Nagtegaal, Parks & Rice; P1 for Q2: the Q2/P1 pair; P2 for Q3) relaxes the constraint to one per
//! pressure mode. It is the energy form of the three-field Hu–Washizu element with the
//! pressure and dilatation condensed cell by cell (Simo, Taylor & Pister 1985).
//!
//! **The discrete energy.** With the cell's body part Ω_c, its quadrature points X_q,
//! weights w_q and the basis N(X) = [1, ξ, η, ζ] with (ξ, η, ζ) = (X − X̄)/h (X̄ the
//! centroid of Ω_c; only the 1 for Q1; for Q3 also the six products ξ², ξη, ξζ, η², ηζ, ζ²):
//!
//! M = Σ_q w_q N_q N_qᵀ,  J̄(X) = N(X)ᵀ M⁻¹ Σ_q w_q N_q J_q,
//! F̄ = (J̄/J)^{1/3} F,  Π = Σ_q w_q W(F̄_q).
//!
//! det F̄ = J̄, the isochoric part of F̄ is that of F. Π is a function of the nodal
//! displacements, so its gradient and Hessian (assembled here) are a consistent residual and
//! a symmetric tangent.
//!
//! **Residual.** With g(F, j) = W((j/det F)^{1/3} F), P̄ = ∂W/∂F̄ at F̄, c = F⁻ᵀ:
//!
//! g_F = (J̄/J)^{1/3} [P̄ − ⅓ (P̄ : F) F⁻ᵀ],  g_j = ⅓ (P̄ : F̄)/J̄ (the pressure of F̄),
//!
//! R = Σ_q w_q Bᵀ_q P_eff,q,  P_eff = g_F + π J F⁻ᵀ,  π = Π_{k−1}(g_j) (projected pressure),
//!
//! B_q the map from nodal displacements to F_q. The Cauchy stress of P_eff is
//! (J̄/J) dev σ(F̄) + π I.
//!
//! **Tangent.** K = Σ_q w_q Bᵀ_q [g_FF + π J (c⊗c − T)] B_q + L G + Gᵀ Lᵀ + Gᵀ S G, with
//! T_{iJkL} = F⁻¹_{Jk} F⁻¹_{Li}, G = Σ_q w_q N_q (J c)ᵀ B_q (the derivative of
//! Σ w N J), L = Σ_q w_q Bᵀ_q g_Fj ⊗ M⁻¹N_q and S = M⁻¹ (Σ_q w_q g_jj N_q N_qᵀ) M⁻¹; the
//! point derivatives g_FF, g_Fj, g_jj are computed per point (`PointTerms`). The last three terms couple all
//! dofs of a cell, which the element matrix does anyway: the sparsity pattern is unchanged.
//!
//! **Tiny cuts.** The projection is an orthogonal projector in the weighted inner product of
//! the cell's points, so J̄ at the points is bounded by J whatever the cut. When the cell's
//! part of the body is so thin that a linear mode is not resolved (a normalised second
//! moment below [`THIN_CUT`]), the cell falls back to the mean (P0); a Q3 cell whose quadratic
//! modes are not resolved (the smallest eigenvalue of its normalised P2 mass matrix below
//! [`THIN_CUT`]) falls back to P1.

use immergrow_material::Tensor4;
use nalgebra::{Matrix3, SMatrix, SVector};

/// A 3×3 tensor flattened row by row (`M_iJ` at `3i + J`), as the rows of [`Tensor4`].
pub(crate) type Vector9 = SVector<f64, 9>;

/// Most projection modes of a cell: the 10 of P2.
pub(crate) const MODES: usize = 10;

/// Coefficients or values of the projection modes (entries beyond the basis size are zero).
pub(crate) type ModeVector = SVector<f64, MODES>;

/// A matrix on the projection modes.
pub(crate) type ModeMatrix = SMatrix<f64, MODES, MODES>;

/// How the volume ratio J = det F enters the strain energy (scene key `[mesh] dilatation`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Dilatation {
    /// J at every quadrature point: the standard displacement element.
    #[default]
    Pointwise,
    /// J replaced by its L² projection onto polynomials of degree min(k − 1, 2) over the
    /// cell's part of the body (P0 for Q1, P1 for Q2, P2 for Q3); see the module docs.
    Projected,
}

impl Dilatation {
    /// The scene name: `pointwise` or `projected`.
    pub fn name(self) -> &'static str {
        match self {
            Dilatation::Pointwise => "pointwise",
            Dilatation::Projected => "projected",
        }
    }
}

/// Smallest normalised second moment (of (X − X̄)/h over the cell's body part) for which a
/// cell keeps its linear projection modes; below it the cell uses the mean only.
pub const THIN_CUT: f64 = 1e-10;

/// The projection basis of one cell: N(X) = [1, ξ, η, ζ, ξ², ξη, ξζ, η², ηζ, ζ²] with
/// (ξ, η, ζ) = (X − X̄)/h and `size` entries used (1, 4 or 10: P0, P1, P2); unused entries
/// are zero, and the mass matrix carries 1 on their diagonal so that it stays invertible and
/// they decouple.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ProjectionBasis {
    size: usize,
    centre: [f64; 3],
    inv_h: [f64; 3],
}

impl ProjectionBasis {
    /// The basis of degree `degree` (0, 1 or 2) for points `x` with weights `w` (a cell's
    /// body part), cell size `h`; falls back to a lower degree for thin cuts (see
    /// [`THIN_CUT`]).
    pub(crate) fn new(degree: usize, x: &[[f64; 3]], w: &[f64], h: [f64; 3]) -> Self {
        let volume: f64 = w.iter().sum();
        let mut centre = [0.0; 3];
        for (xq, wq) in x.iter().zip(w) {
            for k in 0..3 {
                centre[k] += wq * xq[k];
            }
        }
        if volume > 0.0 {
            centre.iter_mut().for_each(|c| *c /= volume);
        }
        let inv_h = [1.0 / h[0], 1.0 / h[1], 1.0 / h[2]];
        let mut basis = Self { size: 1, centre, inv_h };
        if degree >= 1 && volume > 0.0 {
            basis.size = 4;
            // Normalised second moments Σ w (X − X̄)(X − X̄)ᵀ / (V h²).
            let mut s = Matrix3::<f64>::zeros();
            for (xq, wq) in x.iter().zip(w) {
                let n = basis.values(*xq);
                for a in 0..3 {
                    for b in 0..3 {
                        s[(a, b)] += wq * n[a + 1] * n[b + 1] / volume;
                    }
                }
            }
            let smallest = s.symmetric_eigenvalues().min();
            if smallest.is_nan() || smallest <= THIN_CUT {
                basis.size = 1;
            }
        }
        if degree >= 2 && basis.size == 4 {
            // The quadratic modes are resolved when the normalised mass matrix of all ten is
            // well away from singular.
            basis.size = MODES;
            let mut m = ModeMatrix::zeros();
            for (xq, wq) in x.iter().zip(w) {
                let n = basis.values(*xq);
                m += n * n.transpose() * (*wq / volume);
            }
            let smallest = m.symmetric_eigenvalues().min();
            if smallest.is_nan() || smallest <= THIN_CUT {
                basis.size = 4;
            }
        }
        basis
    }

    /// Number of basis functions in use (1, 4 or 10).
    pub(crate) fn size(&self) -> usize {
        self.size
    }

    /// N(X); entries beyond [`ProjectionBasis::size`] are zero.
    pub(crate) fn values(&self, x: [f64; 3]) -> ModeVector {
        let mut n = ModeVector::zeros();
        n[0] = 1.0;
        if self.size >= 4 {
            let xi = [0, 1, 2].map(|k| (x[k] - self.centre[k]) * self.inv_h[k]);
            n[1] = xi[0];
            n[2] = xi[1];
            n[3] = xi[2];
            if self.size == MODES {
                n[4] = xi[0] * xi[0];
                n[5] = xi[0] * xi[1];
                n[6] = xi[0] * xi[2];
                n[7] = xi[1] * xi[1];
                n[8] = xi[1] * xi[2];
                n[9] = xi[2] * xi[2];
            }
        }
        n
    }

    /// The inverse mass matrix M⁻¹ of the points, or `None` if it is singular (no volume).
    pub(crate) fn inverse_mass(&self, x: &[[f64; 3]], w: &[f64]) -> Option<ModeMatrix> {
        let mut m = ModeMatrix::zeros();
        for (xq, wq) in x.iter().zip(w) {
            let n = self.values(*xq);
            m += n * n.transpose() * *wq;
        }
        for a in self.size..MODES {
            m[(a, a)] = 1.0;
        }
        m.cholesky().map(|c| c.inverse())
    }
}

/// F̄ = (J̄/J)^{1/3} F.
pub(crate) fn projected_gradient(f: &Matrix3<f64>, j: f64, j_bar: f64) -> Matrix3<f64> {
    f * (j_bar / j).cbrt()
}

/// The derivatives, at one point, of g(F, j) = W(F̄), F̄ = (j/det F)^{1/3} F, from the
/// material response at F̄ (P̄ = ∂W/∂F̄ and, for the tangent, Ā = ∂²W/∂F̄²); 9-vectors and
/// 9×9 matrices flattened row by row as [`Tensor4`].
#[derive(Debug, Clone)]
pub(crate) struct PointTerms {
    /// ∂g/∂F.
    pub g_f: Vector9,
    /// ∂g/∂j = ⅓ (P̄ : F̄)/J̄.
    pub g_j: f64,
    /// ∂²g/∂F² (only with a tangent).
    pub g_ff: Tensor4,
    /// ∂²g/∂F∂j.
    pub g_fj: Vector9,
    /// ∂²g/∂j².
    pub g_jj: f64,
    /// J = det F.
    pub jac: f64,
    /// F⁻ᵀ flattened.
    pub cof: Vector9,
    /// T_{iJkL} = F⁻¹_{Jk} F⁻¹_{Li} = −∂(F⁻ᵀ)_{iJ}/∂F_{kL} (only with a tangent).
    pub t: Tensor4,
}

impl PointTerms {
    /// The terms at F with projected volume ratio `j_bar`; `p_bar`, `a_bar` from the material
    /// at F̄ = [`projected_gradient`]. Without `a_bar` the second derivatives are zero.
    pub(crate) fn new(f: &Matrix3<f64>, j_bar: f64, p_bar: &Matrix3<f64>, a_bar: Option<&Tensor4>) -> Self {
        let jac = f.determinant();
        let alpha = (j_bar / jac).cbrt();
        let f_inv = f.try_inverse().unwrap_or_else(Matrix3::zeros);
        let flat = |m: &Matrix3<f64>| Vector9::from_fn(|r, _| m[(r / 3, r % 3)]);
        let fv = flat(f);
        let cof = flat(&f_inv.transpose());
        let pv = flat(p_bar);
        let p_f = pv.dot(&fv); // P̄ : F
        let g_f = (pv - cof * (p_f / 3.0)) * alpha;
        let g_j = alpha * p_f / (3.0 * j_bar);
        let Some(aa) = a_bar else {
            return Self {
                g_f,
                g_j,
                g_ff: Tensor4::zeros(),
                g_fj: Vector9::zeros(),
                g_jj: 0.0,
                jac,
                cof,
                t: Tensor4::zeros(),
            };
        };
        let t = Tensor4::from_fn(|r, s| {
            let (i, jj) = (r / 3, r % 3);
            let (k, l) = (s / 3, s % 3);
            f_inv[(jj, k)] * f_inv[(l, i)]
        });
        // D = ∂F̄/∂F = α (I − ⅓ F ⊗ F⁻ᵀ); e = ∂F̄/∂j = F̄ / (3 J̄).
        let d = (Tensor4::identity() - fv * cof.transpose() / 3.0) * alpha;
        let e = fv * (alpha / (3.0 * j_bar));
        let ad = aa * d;
        let ae = aa * e;
        let g_ff = d.transpose() * ad - (pv * cof.transpose() + cof * pv.transpose()) * (alpha / 3.0)
            + cof * cof.transpose() * (alpha * p_f / 9.0)
            + t * (alpha * p_f / 3.0);
        let g_fj = d.transpose() * ae + g_f / (3.0 * j_bar);
        let g_jj = e.dot(&ae) - 2.0 * alpha * p_f / (9.0 * j_bar * j_bar);
        Self {
            g_f,
            g_j,
            g_ff,
            g_fj,
            g_jj,
            jac,
            cof,
            t,
        }
    }

    /// The local stress P_eff = g_F + π J F⁻ᵀ with projected pressure `pi`.
    pub(crate) fn effective_stress(&self, pi: f64) -> Matrix3<f64> {
        let v = self.g_f + self.cof * (pi * self.jac);
        Matrix3::from_fn(|i, j| v[3 * i + j])
    }

    /// The local tangent g_FF + π J (c ⊗ c − T).
    pub(crate) fn effective_tangent(&self, pi: f64) -> Tensor4 {
        self.g_ff + (self.cof * self.cof.transpose() - self.t) * (pi * self.jac)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A compressible Neo-Hookean W(F) with its P and A by hand (λ = 10, μ = 1).
    fn law(f: &Matrix3<f64>) -> (f64, Matrix3<f64>, Tensor4) {
        let (lambda, mu) = (10.0, 1.0);
        let j = f.determinant();
        let fit = f.try_inverse().unwrap().transpose();
        let w = mu / 2.0 * ((f.transpose() * f).trace() - 3.0) - mu * j.ln() + lambda / 2.0 * j.ln().powi(2);
        let p = (f - fit) * mu + fit * (lambda * j.ln());
        let finv = f.try_inverse().unwrap();
        let a = Tensor4::from_fn(|r, s| {
            let (i, jj) = (r / 3, r % 3);
            let (k, l) = (s / 3, s % 3);
            let id = if i == k && jj == l { mu } else { 0.0 };
            id + lambda * fit[(i, jj)] * fit[(k, l)] + (mu - lambda * j.ln()) * finv[(jj, k)] * finv[(l, i)]
        });
        (w, p, a)
    }

    fn g(f: &Matrix3<f64>, j_bar: f64) -> f64 {
        law(&projected_gradient(f, f.determinant(), j_bar)).0
    }

    fn terms(f: &Matrix3<f64>, j_bar: f64) -> PointTerms {
        let (_, p, a) = law(&projected_gradient(f, f.determinant(), j_bar));
        PointTerms::new(f, j_bar, &p, Some(&a))
    }

    #[test]
    fn point_terms_match_finite_differences() {
        let f = Matrix3::new(1.1, 0.05, -0.02, 0.03, 0.95, 0.04, -0.01, 0.02, 1.05);
        let j_bar = 1.07;
        let pt = terms(&f, j_bar);
        let h = 1e-6;
        let bump = |r: usize, s: f64| {
            let mut m = f;
            m[(r / 3, r % 3)] += s;
            m
        };
        for r in 0..9 {
            let fd = (g(&bump(r, h), j_bar) - g(&bump(r, -h), j_bar)) / (2.0 * h);
            assert!((fd - pt.g_f[r]).abs() < 1e-8, "g_F[{r}]: {fd} vs {}", pt.g_f[r]);
            let fd_j = (terms(&bump(r, h), j_bar).g_j - terms(&bump(r, -h), j_bar).g_j) / (2.0 * h);
            assert!((fd_j - pt.g_fj[r]).abs() < 1e-7, "g_Fj[{r}]");
            let col = (terms(&bump(r, h), j_bar).g_f - terms(&bump(r, -h), j_bar).g_f) / (2.0 * h);
            for s in 0..9 {
                assert!((col[s] - pt.g_ff[(s, r)]).abs() < 1e-7, "g_FF[{s},{r}]");
            }
        }
        let fd = (g(&f, j_bar + h) - g(&f, j_bar - h)) / (2.0 * h);
        assert!((fd - pt.g_j).abs() < 1e-8);
        let fd = (terms(&f, j_bar + h).g_j - terms(&f, j_bar - h).g_j) / (2.0 * h);
        assert!((fd - pt.g_jj).abs() < 1e-7);
        let fd = (terms(&f, j_bar + h).g_f - terms(&f, j_bar - h).g_f) / (2.0 * h);
        assert!((fd - pt.g_fj).norm() < 1e-7);
        // T = −∂F⁻ᵀ/∂F.
        for r in 0..9 {
            let col = (terms(&bump(r, h), j_bar).cof - terms(&bump(r, -h), j_bar).cof) / (2.0 * h);
            for s in 0..9 {
                assert!((col[s] + pt.t[(s, r)]).abs() < 1e-8);
            }
        }
    }

    #[test]
    fn unprojected_point_gives_the_material_stress() {
        // J̄ = J and π = g_j: P_eff = P(F), the Cauchy stress is that of the material.
        let f = Matrix3::new(1.1, 0.05, -0.02, 0.03, 0.95, 0.04, -0.01, 0.02, 1.05);
        let (_, p, _) = law(&f);
        let pt = terms(&f, f.determinant());
        assert!((pt.effective_stress(pt.g_j) - p).norm() < 1e-13);
    }

    #[test]
    fn thin_cuts_fall_back_to_the_mean() {
        let h = [0.1; 3];
        let w = [0.25; 4];
        // A slab of thickness 1e-7 h in z.
        let x = [[0.0, 0.0, 0.0], [0.1, 0.0, 1e-8], [0.0, 0.1, 0.0], [0.1, 0.1, 1e-8]];
        assert_eq!(ProjectionBasis::new(1, &x, &w, h).size(), 1);
        let x = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.05], [0.0, 0.1, 0.1], [0.1, 0.1, 0.0]];
        let basis = ProjectionBasis::new(1, &x, &w, h);
        assert_eq!(basis.size(), 4);
        assert!(basis.inverse_mass(&x, &w).is_some());
        assert_eq!(ProjectionBasis::new(0, &x, &w, h).size(), 1);
    }

    #[test]
    fn quadratic_modes_need_a_resolved_cut() {
        let h = [0.1; 3];
        // A 3³ tensor rule with positive weights on the whole cell: P2 is resolved.
        let g = [
            0.5 - 0.5 / 3f64.sqrt() * 1.5f64.sqrt(),
            0.5,
            0.5 + 0.5 / 3f64.sqrt() * 1.5f64.sqrt(),
        ];
        let gw = [5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0];
        let mut x = Vec::new();
        let mut w = Vec::new();
        for (a, wa) in g.iter().zip(gw) {
            for (b, wb) in g.iter().zip(gw) {
                for (c, wc) in g.iter().zip(gw) {
                    x.push([0.1 * a, 0.1 * b, 0.1 * c]);
                    w.push(wa * wb * wc * 1e-3);
                }
            }
        }
        let basis = ProjectionBasis::new(2, &x, &w, h);
        assert_eq!(basis.size(), MODES);
        let m_inv = basis.inverse_mass(&x, &w).unwrap();
        // The projection reproduces a quadratic exactly.
        let f = |p: [f64; 3]| 1.0 + 2.0 * p[0] - p[1] * p[2] * 30.0 + 40.0 * p[0] * p[0];
        let mut moment = ModeVector::zeros();
        for (xq, wq) in x.iter().zip(&w) {
            moment += basis.values(*xq) * (wq * f(*xq));
        }
        let c = m_inv * moment;
        for xq in &x {
            assert!((basis.values(*xq).dot(&c) - f(*xq)).abs() < 1e-10);
        }
        // Two points per axis (a 2³ rule) cannot carry ξ² and ζ² independently of 1: P1.
        let x2: Vec<[f64; 3]> = (0..8)
            .map(|i| [0.1 * (i & 1) as f64, 0.1 * ((i >> 1) & 1) as f64, 0.1 * (i >> 2) as f64])
            .collect();
        let w2 = [1.25e-4; 8];
        assert_eq!(ProjectionBasis::new(2, &x2, &w2, h).size(), 4);
        assert_eq!(ProjectionBasis::new(1, &x, &w, h).size(), 4);
    }
}
