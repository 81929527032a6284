//! What a scalar field's physics gives at a point: the [`ScalarLaw`] trait and its point
//! types (docs/model.md §15).

use crate::SolverError;
use nalgebra::{Matrix3, Vector3};
use std::fmt::Debug;

/// A point of a scalar field's rule, as the law sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScalarPoint {
    /// Reference position X (length).
    pub x: [f64; 3],
    /// The field's value c(X) (the field's units).
    pub value: f64,
    /// Its reference gradient ∇₀c (field units per length).
    pub gradient: Vector3<f64>,
    /// The deformation gradient F = I + ∇₀u of the configuration the field is solved on
    /// (the identity on the reference configuration).
    pub deformation: Matrix3<f64>,
}

/// A law's volume terms at a point: the weak form is
/// ∫ q·∇₀v + s v dV₀ = ∫_Γ₀ (q·N) v dA₀, the strong form ∇₀·q = s.
///
/// For nutrient transport q = D J C⁻¹ ∇₀c (the reference-configuration conductive term, the
/// negative of Fick's flux pulled back) and s = J r(c) (uptake per unit reference volume).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VolumeTerms {
    /// q (field units · length/time for a concentration: per unit reference area).
    pub flux: Vector3<f64>,
    /// ∂q/∂(∇₀c).
    pub flux_gradient: Matrix3<f64>,
    /// ∂q/∂c.
    pub flux_value: Vector3<f64>,
    /// s (field units per time: per unit reference volume).
    pub source: f64,
    /// ∂s/∂c.
    pub source_value: f64,
}

/// The condition a law sets at a point of the body's surface Γ₀ = {ψ = 0}.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SurfaceTerms {
    /// q·N = 0 (no exchange).
    Natural,
    /// c = `value`, imposed weakly by the problem's Dirichlet method (Nitsche or penalty).
    Dirichlet {
        /// The prescribed value (field units).
        value: f64,
    },
    /// An exchange q·N = −h (c − c_far) per unit reference area: the term
    /// ∫_Γ₀ h (c − c_far) v dA₀ of the residual. h already carries the area change of the
    /// configuration (a current coefficient κ gives h = κ J |F⁻ᵀN|).
    Robin {
        /// h (length/time for a concentration), ≥ 0.
        coefficient: f64,
        /// c_far (field units).
        far_value: f64,
    },
}

/// The physics of a scalar field on the body: the extension point for a field of one's own
/// (a temperature, a morphogen) on the immersed grid, assembled by
/// [`ScalarProblem`](super::ScalarProblem) with the displacement's cell rules, ghost penalty
/// and embedded conditions. Nutrient transport is one ([`super::NutrientTransport`]).
pub trait ScalarLaw: Debug + Send + Sync {
    /// q and s with their derivatives at a volume point.
    fn volume(&self, point: &ScalarPoint) -> Result<VolumeTerms, SolverError>;

    /// The condition at a surface point with the unit outward reference normal `normal`.
    fn surface(&self, point: &ScalarPoint, normal: [f64; 3]) -> Result<SurfaceTerms, SolverError>;

    /// The scale of ∂q/∂∇₀c + h² ∂s/∂c at rest (q's units per unit ∇₀c; a diffusivity),
    /// at cell size `h` (length): the ghost penalty's scale (docs/model.md (M66)), which then
    /// weighs the gradient jumps like the operator weighs ∇c·∇v and, on cells of size h, the
    /// uptake.
    fn stiffness_scale(&self, h: f64) -> f64;

    /// Whether the tangent is symmetric (Cholesky can solve it). Default: true.
    fn is_symmetric(&self) -> bool {
        true
    }
}

/// A bound of the largest eigenvalue of a matrix: the largest absolute row sum
/// (Gershgorin), for Nitsche's penalty β̂ k / h.
pub(crate) fn row_sum_bound(k: &Matrix3<f64>) -> f64 {
    (0..3)
        .map(|i| (0..3).map(|j| k[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}
