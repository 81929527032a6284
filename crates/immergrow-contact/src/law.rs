//! The pointwise frictionless contact law (docs/model.md (M43)–(M45)).
//!
//! At a point X of the body's surface, displaced to x = X + u, the normal gap is
//! g_N = d(x). With penalty β (stress/length) and a multiplier λ ≥ 0 (stress; λ = 0 for
//! the pure penalty method), the contact pressure is
//!
//!   p = ⟨λ − β g_N⟩ = max(λ − β g_N, 0),
//!
//! and the traction on the body, per unit **reference** area (the surface rules integrate
//! over the reference surface Γ₀), is t = p ∇d: it pushes the body away from the obstacle.
//! For λ = 0 this is the variation of the penalty energy Π = ½ β ∫_Γ₀ ⟨−g_N⟩² dA, so the
//! virtual work of contact is −∫_Γ₀ t · δu dA = δΠ. Its derivative with respect to x (and so
//! to u) is
//!
//!   ∂t/∂x = −β ∇d ⊗ ∇d + p ∇∇d   where p > 0, and 0 elsewhere,
//!
//! symmetric; the second term is the curvature term of curved obstacles.
//!
//! Augmented Lagrangian (Uzawa): after Newton has converged for fixed λ, λ ← p at every point
//! and Newton is repeated, until the largest penetration ⟨−g_N⟩ is below a tolerance; each
//! update removes most of the penetration without raising β.

use crate::error::{check_positive, ContactError};
use crate::obstacle::ObstacleGeometry;

/// How the non-penetration condition g_N ≥ 0 is enforced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum ContactMethod {
    /// Pure penalty: the penetration is ≈ p/β.
    Penalty,
    /// Penalty with Uzawa updates of the multipliers between Newton solves.
    AugmentedLagrangian,
}

impl ContactMethod {
    /// The scene name: `penalty` or `augmented_lagrangian`.
    pub fn name(self) -> &'static str {
        match self {
            ContactMethod::Penalty => "penalty",
            ContactMethod::AugmentedLagrangian => "augmented_lagrangian",
        }
    }
}

/// The contact law: a penalty β and a method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactLaw {
    penalty: f64,
    method: ContactMethod,
}

/// The contact state at one surface point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactResponse {
    /// Normal gap g_N = d(x) (length); negative when the point penetrates.
    pub gap: f64,
    /// Contact pressure p = ⟨λ − β g_N⟩ ≥ 0 (stress).
    pub pressure: f64,
    /// Traction on the body per unit reference area, t = p ∇d (stress).
    pub traction: [f64; 3],
    /// ∂t/∂x (stress/length), symmetric.
    pub stiffness: [[f64; 3]; 3],
}

impl ContactResponse {
    /// Whether the point carries pressure.
    pub fn is_active(&self) -> bool {
        self.pressure > 0.0
    }
}

/// The default dimensionless penalty β̂ of [`ContactLaw::scaled`], and of a scene's
/// `[contact] penalty`.
pub const DEFAULT_PENALTY_SCALE: f64 = 100.0;

impl ContactLaw {
    /// A law with the dimensionless penalty β̂ > 0: β = β̂ μ / h (stress/length), with μ > 0
    /// the shear modulus (stress) and h > 0 the smallest cell size (length). μ/h is the
    /// stiffness of one cell layer of the body, so that β̂ means the same on every grid and for
    /// every material; a scene's `[contact] penalty` is β̂ (docs/contact.md).
    pub fn scaled(beta_hat: f64, mu: f64, h: f64, method: ContactMethod) -> Result<Self, ContactError> {
        let beta_hat = check_positive("penalty", beta_hat)?;
        let mu = check_positive("shear modulus", mu)?;
        let h = check_positive("cell size", h)?;
        Self::new(beta_hat * mu / h, method)
    }

    /// A law with penalty β > 0 (stress/length).
    pub fn new(penalty: f64, method: ContactMethod) -> Result<Self, ContactError> {
        Ok(Self {
            penalty: check_positive("penalty", penalty)?,
            method,
        })
    }

    /// The penalty β (stress/length).
    pub fn penalty(&self) -> f64 {
        self.penalty
    }

    /// The method.
    pub fn method(&self) -> ContactMethod {
        self.method
    }

    /// The response at a point with obstacle geometry `geometry` (at x = X + u) and
    /// multiplier λ (ignored by the pure penalty method).
    pub fn response(&self, geometry: &ObstacleGeometry, multiplier: f64) -> ContactResponse {
        let lambda = match self.method {
            ContactMethod::Penalty => 0.0,
            ContactMethod::AugmentedLagrangian => multiplier.max(0.0),
        };
        let gap = geometry.distance;
        let trial = lambda - self.penalty * gap;
        if trial <= 0.0 {
            return ContactResponse {
                gap,
                pressure: 0.0,
                traction: [0.0; 3],
                stiffness: [[0.0; 3]; 3],
            };
        }
        let n = geometry.gradient;
        let mut stiffness = [[0.0; 3]; 3];
        for (i, row) in stiffness.iter_mut().enumerate() {
            for (j, k) in row.iter_mut().enumerate() {
                *k = -self.penalty * n[i] * n[j] + trial * geometry.hessian[i][j];
            }
        }
        ContactResponse {
            gap,
            pressure: trial,
            traction: n.map(|c| trial * c),
            stiffness,
        }
    }

    /// The Uzawa update λ ← ⟨λ − β g_N⟩ of one multiplier (stress).
    pub fn updated_multiplier(&self, multiplier: f64, gap: f64) -> f64 {
        (multiplier.max(0.0) - self.penalty * gap).max(0.0)
    }
}
