//! The [`Hyperelastic`] trait: a strain energy of the elastic right Cauchy–Green tensor Cₑ,
//! its stress and its tangent, all in the intermediate (grown, stress-free) configuration.

use crate::error::MaterialError;
use crate::tensor::{contract_first_and_third, Tensor4};
use nalgebra::Matrix3;
use std::fmt::Debug;

/// Energy, stress and tangent of a hyperelastic law at one Cₑ (or, after a pull-back, at one C).
///
/// Units: `energy` is energy per unit volume (Pa = J/m³, the volume of the configuration the
/// law is written in); `stress` and `tangent` are in Pa.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HyperelasticResponse {
    /// Strain energy density ψ (or W after a pull-back).
    pub energy: f64,
    /// Second Piola–Kirchhoff stress Sₑ = 2 ∂ψ/∂Cₑ (or S = 2 ∂W/∂C), symmetric.
    pub stress: Matrix3<f64>,
    /// Tangent ℂₑ = 2 ∂Sₑ/∂Cₑ = 4 ∂²ψ/∂Cₑ² (or ℂ = 2 ∂S/∂C), with major and minor
    /// symmetries, stored as in [`crate::tensor`].
    pub tangent: Tensor4,
}

/// Energy, first Piola–Kirchhoff stress and first-elasticity tangent at one deformation
/// gradient (Fₑ for the elastic law alone, F after the pull-back by the growth tensor).
///
/// Units as [`HyperelasticResponse`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstElasticityResponse {
    /// Strain energy density ψ (or W).
    pub energy: f64,
    /// First Piola–Kirchhoff stress P = F S (Pₑ = Fₑ Sₑ), not symmetric.
    pub first_piola_kirchhoff: Matrix3<f64>,
    /// First-elasticity tangent A_iJkL = ∂P_iJ/∂F_kL = δ_ik S_JL + F_iM ℂ_MJNL F_kN
    /// (docs/model.md (M10)), stored as in [`crate::tensor`]; major symmetry only.
    pub first_elasticity: Tensor4,
}

/// A hyperelastic law on the elastic part of the deformation: ψ(Cₑ), with
/// Sₑ = 2 ∂ψ/∂Cₑ and ℂₑ = 2 ∂Sₑ/∂Cₑ (docs/model.md (M5)–(M7)).
///
/// Conventions shared by every implementation:
/// - ψ is energy per unit volume of the configuration Cₑ is measured from (the intermediate
///   configuration of growth, or the reference configuration when there is no growth); how
///   it becomes energy per *reference* volume is decided by
///   [`EnergyConvention`](crate::EnergyConvention), not here;
/// - ψ(I) = 0 and Sₑ(I) = 0: the intermediate configuration is stress free;
/// - `c_e` must be a right Cauchy–Green tensor (symmetric positive definite); only its
///   symmetric part is used. det Cₑ ≤ 0 gives [`MaterialError::NonPositiveJacobian`],
///   NaN or infinity [`MaterialError::NonFinite`], never a NaN result.
pub trait Hyperelastic: Debug + Send + Sync {
    /// The strain energy density ψ(Cₑ) in Pa.
    fn energy(&self, c_e: &Matrix3<f64>) -> Result<f64, MaterialError>;

    /// The elastic second Piola–Kirchhoff stress Sₑ = 2 ∂ψ/∂Cₑ in Pa.
    fn stress(&self, c_e: &Matrix3<f64>) -> Result<Matrix3<f64>, MaterialError>;

    /// The elastic tangent ℂₑ = 2 ∂Sₑ/∂Cₑ in Pa.
    fn tangent(&self, c_e: &Matrix3<f64>) -> Result<Tensor4, MaterialError>;

    /// ψ, Sₑ and ℂₑ together, computing the inverse, determinant and logarithms of Cₑ once.
    fn evaluate(&self, c_e: &Matrix3<f64>) -> Result<HyperelasticResponse, MaterialError>;

    /// ψ, Pₑ = Fₑ Sₑ and Aₑ = ∂Pₑ/∂Fₑ at the elastic deformation gradient Fₑ.
    ///
    /// Jₑ = det Fₑ ≤ 0 gives [`MaterialError::NonPositiveJacobian`]. Implemented through
    /// [`Hyperelastic::first_elasticity_into`].
    fn first_elasticity(&self, f_e: &Matrix3<f64>) -> Result<FirstElasticityResponse, MaterialError> {
        let mut first_elasticity = Tensor4::zeros();
        let (energy, first_piola_kirchhoff) = self.first_elasticity_into(f_e, &mut first_elasticity)?;
        Ok(FirstElasticityResponse {
            energy,
            first_piola_kirchhoff,
            first_elasticity,
        })
    }

    /// [`Hyperelastic::first_elasticity`] writing Aₑ into `tangent` (every entry is
    /// overwritten) and returning (ψ, Pₑ): the form assembly uses, which keeps the 9×9
    /// tangent where it is needed instead of copying it.
    ///
    /// The default pushes [`Hyperelastic::evaluate`] forward,
    /// `Aₑ_iJkL = δ_ik Sₑ_JL + Fₑ_iM ℂₑ_MJNL Fₑ_kN`; laws with a cheaper closed form
    /// override it.
    fn first_elasticity_into(
        &self,
        f_e: &Matrix3<f64>,
        tangent: &mut Tensor4,
    ) -> Result<(f64, Matrix3<f64>), MaterialError> {
        check_elastic_jacobian(f_e)?;
        let response = self.evaluate(&(f_e.transpose() * f_e))?;
        *tangent = contract_first_and_third(&response.tangent, f_e);
        for i in 0..3 {
            let mut block = tangent.fixed_view_mut::<3, 3>(3 * i, 3 * i);
            block += response.stress;
        }
        Ok((response.energy, f_e * response.stress))
    }
}

/// Forwards every method, so that a law can be shared (`&law`) or chosen at run time
/// (`Box<dyn Hyperelastic>`) without losing a closed-form [`Hyperelastic::first_elasticity_into`].
macro_rules! forward_hyperelastic {
    ($($pointer:ty),*) => {$(
        impl<T: Hyperelastic + ?Sized> Hyperelastic for $pointer {
            fn energy(&self, c_e: &Matrix3<f64>) -> Result<f64, MaterialError> {
                (**self).energy(c_e)
            }
            fn stress(&self, c_e: &Matrix3<f64>) -> Result<Matrix3<f64>, MaterialError> {
                (**self).stress(c_e)
            }
            fn tangent(&self, c_e: &Matrix3<f64>) -> Result<Tensor4, MaterialError> {
                (**self).tangent(c_e)
            }
            fn evaluate(&self, c_e: &Matrix3<f64>) -> Result<HyperelasticResponse, MaterialError> {
                (**self).evaluate(c_e)
            }
            fn first_elasticity(&self, f_e: &Matrix3<f64>) -> Result<FirstElasticityResponse, MaterialError> {
                (**self).first_elasticity(f_e)
            }
            fn first_elasticity_into(
                &self,
                f_e: &Matrix3<f64>,
                tangent: &mut Tensor4,
            ) -> Result<(f64, Matrix3<f64>), MaterialError> {
                (**self).first_elasticity_into(f_e, tangent)
            }
        }
    )*};
}

forward_hyperelastic!(&T, Box<T>, std::sync::Arc<T>);

/// The Lamé moduli of a law's linearisation at rest (Fₑ = I), read from its first-elasticity
/// tangent: for an isotropic law A_iJkL(I) = λ δ_iJ δ_kL + μ (δ_ik δ_JL + δ_iL δ_Jk), so
/// λ = A_1122 and μ = A_1212 (docs/model.md (M10)). Units: stress.
///
/// This is how the defaults that depend on the material find its stiffness without knowing
/// the law: the ghost penalty's and the contact penalty's stress scale μ, and the dilatation
/// chosen from λ/μ. For the nearly incompressible law λ = κ − 2μ/3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestModuli {
    /// λ = A_1122 at F = I (stress).
    pub lambda: f64,
    /// μ = A_1212 at F = I, the shear modulus (stress).
    pub mu: f64,
}

impl RestModuli {
    /// The moduli of `law` at F = I. Errors if the law cannot be evaluated there, or if μ is
    /// not positive and finite (no law the solver can stabilise).
    pub fn of(law: &(impl Hyperelastic + ?Sized)) -> Result<Self, MaterialError> {
        let at_rest = law.first_elasticity(&Matrix3::identity())?;
        // Row 3i + J, column 3k + L (crate::tensor's layout).
        let a = &at_rest.first_elasticity;
        let moduli = Self {
            lambda: a[(0, 4)],
            mu: a[(1, 1)],
        };
        if !(moduli.mu.is_finite() && moduli.mu > 0.0) {
            return Err(MaterialError::InvalidParameter {
                name: "mu (A_1212 of the tangent at rest)",
                value: moduli.mu,
                requirement: "positive and finite".into(),
            });
        }
        if !moduli.lambda.is_finite() {
            return Err(MaterialError::NonFinite {
                quantity: "lambda (A_1122 of the tangent at rest)",
            });
        }
        Ok(moduli)
    }

    /// λ/μ, the measure of compressibility the dilatation default is chosen by.
    pub fn lambda_over_mu(&self) -> f64 {
        self.lambda / self.mu
    }
}

/// Jₑ = det Fₑ after checking Fₑ is finite and Jₑ > 0.
pub(crate) fn check_elastic_jacobian(f_e: &Matrix3<f64>) -> Result<f64, MaterialError> {
    if !f_e.iter().all(|v| v.is_finite()) {
        return Err(MaterialError::NonFinite { quantity: "F_e" });
    }
    check_volume_ratio(f_e.determinant())
}

/// `j_e` itself after checking it is a positive, finite elastic volume ratio Jₑ.
#[inline]
pub(crate) fn check_volume_ratio(j_e: f64) -> Result<f64, MaterialError> {
    if j_e <= 0.0 {
        Err(MaterialError::NonPositiveJacobian {
            name: "J_e",
            value: j_e,
        })
    } else if !j_e.is_finite() {
        Err(MaterialError::NonFinite { quantity: "J_e" })
    } else {
        Ok(j_e)
    }
}

/// What every isotropic law needs of Cₑ: its inverse, I₁ = tr Cₑ, I₃ = det Cₑ = Jₑ² and ln Jₑ.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ElasticInvariants {
    /// Cₑ⁻¹, exactly symmetric.
    pub c_inv: Matrix3<f64>,
    /// I₁ = tr Cₑ.
    pub i1: f64,
    /// I₃ = det Cₑ = Jₑ².
    pub i3: f64,
    /// ln Jₑ = ½ ln I₃.
    pub ln_j: f64,
}

impl ElasticInvariants {
    /// The invariants of the symmetric part of `c_e`; errors for non-finite entries and
    /// det Cₑ ≤ 0.
    pub fn of(c_e: &Matrix3<f64>) -> Result<Self, MaterialError> {
        if !c_e.iter().all(|v| v.is_finite()) {
            return Err(MaterialError::NonFinite { quantity: "C_e" });
        }
        let (a, d, f) = (c_e[(0, 0)], c_e[(1, 1)], c_e[(2, 2)]);
        let b = 0.5 * (c_e[(0, 1)] + c_e[(1, 0)]);
        let c = 0.5 * (c_e[(0, 2)] + c_e[(2, 0)]);
        let e = 0.5 * (c_e[(1, 2)] + c_e[(2, 1)]);
        // Cofactors of the symmetric matrix [[a b c] [b d e] [c e f]].
        let (k00, k01, k02) = (d * f - e * e, c * e - b * f, b * e - c * d);
        let (k11, k12, k22) = (a * f - c * c, b * c - a * e, a * d - b * b);
        let i3 = a * k00 + b * k01 + c * k02;
        if i3 <= 0.0 {
            return Err(MaterialError::NonPositiveJacobian {
                name: "det C_e",
                value: i3,
            });
        }
        if !i3.is_finite() {
            return Err(MaterialError::NonFinite { quantity: "det C_e" });
        }
        let s = 1.0 / i3;
        let c_inv = Matrix3::new(k00, k01, k02, k01, k11, k12, k02, k12, k22) * s;
        Ok(Self {
            c_inv,
            i1: a + d + f,
            i3,
            ln_j: 0.5 * i3.ln(),
        })
    }
}
