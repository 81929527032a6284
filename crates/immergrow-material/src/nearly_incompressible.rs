//! A nearly incompressible Neo-Hookean law with a volumetric–isochoric split, for soft
//! tissue whose bulk modulus exceeds its shear modulus by 10³–10⁴.

use crate::error::{require_positive, MaterialError};
use crate::hyperelastic::{ElasticInvariants, Hyperelastic, HyperelasticResponse};
use crate::tensor::{dyadic_product, symmetric_product, Tensor4};
use nalgebra::Matrix3;

/// The nearly incompressible Neo-Hookean law
///
/// ψ(Cₑ) = μ/2 (Ī₁ − 3) + κ U(Jₑ),  Ī₁ = Jₑ^(−2/3) I₁,  U(J) = (J² − 1)/4 − ln(J)/2.
///
/// **Choice of U.** U(J) = ¼ (J² − 1 − 2 ln J) (Simo & Taylor 1982) is convex, has
/// U(1) = U′(1) = 0 and U″(1) = 1, so κ is the bulk modulus of the linearisation, and it
/// grows without bound both as J → 0 and as J → ∞; its pressure κ J U′(J) = κ (J² − 1)/2 is
/// a polynomial in J, so neither stress nor tangent loses accuracy when κ/μ reaches 10⁴.
///
/// With p̃ = κ (Jₑ² − 1)/2 and C⁻¹ = Cₑ⁻¹:
///
/// Sₑ = μ Jₑ^(−2/3) (I − I₁/3 C⁻¹) + p̃ C⁻¹,
///
/// ℂₑ = −2μ/3 Jₑ^(−2/3) (I⊗C⁻¹ + C⁻¹⊗I) + 2μ/9 Ī₁ C⁻¹⊗C⁻¹ + 2μ/3 Ī₁ 𝕀
///      + κ Jₑ² C⁻¹⊗C⁻¹ − κ (Jₑ² − 1) 𝕀,
///
/// with 𝕀 as in [`NeoHookean`](crate::NeoHookean). At Cₑ = I the tangent equals that of the
/// compressible law with λ = κ − 2μ/3. μ and κ in Pa; ψ per unit intermediate volume.
///
/// ```
/// use immergrow_material::{Hyperelastic, NearlyIncompressibleNeoHookean};
/// use nalgebra::Matrix3;
///
/// let law = NearlyIncompressibleNeoHookean::new(1.0, 1.0e4).unwrap(); // κ/μ = 10⁴
/// let c_e = Matrix3::from_diagonal(&nalgebra::Vector3::new(1.02, 0.99, 0.995));
/// let s = law.stress(&c_e).unwrap();
/// assert!(s.iter().all(|v| v.is_finite()));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearlyIncompressibleNeoHookean {
    mu: f64,
    kappa: f64,
}

impl NearlyIncompressibleNeoHookean {
    /// The law with shear modulus μ (`mu`) and bulk modulus κ (`kappa`), in Pa; both must be
    /// positive and finite, otherwise [`MaterialError::InvalidParameter`] naming it.
    pub fn new(mu: f64, kappa: f64) -> Result<Self, MaterialError> {
        Ok(Self {
            mu: require_positive("mu", mu)?,
            kappa: require_positive("kappa", kappa)?,
        })
    }

    /// The shear modulus μ in Pa.
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// The bulk modulus κ in Pa.
    pub fn kappa(&self) -> f64 {
        self.kappa
    }

    fn energy_of(&self, inv: &ElasticInvariants) -> f64 {
        let i1_bar = inv.i1 * inv.i3.cbrt().recip();
        // U(J) = ((J² − 1) − 2 ln J)/4, J² = I₃.
        0.5 * self.mu * (i1_bar - 3.0) + 0.25 * self.kappa * ((inv.i3 - 1.0) - 2.0 * inv.ln_j)
    }

    fn stress_of(&self, inv: &ElasticInvariants) -> Matrix3<f64> {
        let j23 = inv.i3.cbrt().recip(); // Jₑ^(−2/3) = I₃^(−1/3)
        let pressure = 0.5 * self.kappa * (inv.i3 - 1.0);
        Matrix3::identity() * (self.mu * j23) + inv.c_inv * (pressure - self.mu * j23 * inv.i1 / 3.0)
    }

    fn tangent_of(&self, inv: &ElasticInvariants) -> Tensor4 {
        let j23 = inv.i3.cbrt().recip();
        let i1_bar = inv.i1 * j23;
        let identity = Matrix3::identity();
        let (mu, kappa) = (self.mu, self.kappa);
        let cross = dyadic_product(&identity, &inv.c_inv);
        (cross + cross.transpose()) * (-2.0 * mu / 3.0 * j23)
            + dyadic_product(&inv.c_inv, &inv.c_inv) * (2.0 * mu / 9.0 * i1_bar + kappa * inv.i3)
            + symmetric_product(&inv.c_inv) * (2.0 * mu / 3.0 * i1_bar - kappa * (inv.i3 - 1.0))
    }
}

impl Hyperelastic for NearlyIncompressibleNeoHookean {
    fn energy(&self, c_e: &Matrix3<f64>) -> Result<f64, MaterialError> {
        Ok(self.energy_of(&ElasticInvariants::of(c_e)?))
    }

    fn stress(&self, c_e: &Matrix3<f64>) -> Result<Matrix3<f64>, MaterialError> {
        Ok(self.stress_of(&ElasticInvariants::of(c_e)?))
    }

    fn tangent(&self, c_e: &Matrix3<f64>) -> Result<Tensor4, MaterialError> {
        Ok(self.tangent_of(&ElasticInvariants::of(c_e)?))
    }

    fn evaluate(&self, c_e: &Matrix3<f64>) -> Result<HyperelasticResponse, MaterialError> {
        let inv = ElasticInvariants::of(c_e)?;
        Ok(HyperelasticResponse {
            energy: self.energy_of(&inv),
            stress: self.stress_of(&inv),
            tangent: self.tangent_of(&inv),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::NeoHookean;

    #[test]
    fn linearisation_at_identity_equals_the_compressible_law() {
        let (mu, kappa) = (0.8, 5.0);
        let split = NearlyIncompressibleNeoHookean::new(mu, kappa).unwrap();
        let compressible = NeoHookean::new(kappa - 2.0 * mu / 3.0, mu).unwrap();
        let identity = Matrix3::identity();
        let difference = split.tangent(&identity).unwrap() - compressible.tangent(&identity).unwrap();
        assert!(difference.amax() < 1e-14);
        assert_eq!(split.energy(&identity).unwrap(), 0.0);
    }

    #[test]
    fn isochoric_stress_is_deviatoric() {
        // Cₑ : S_iso = 0, so tr(Mₑ) = Cₑ : Sₑ = 3 p̃ is the volumetric part alone.
        let law = NearlyIncompressibleNeoHookean::new(1.3, 7.0).unwrap();
        let c = Matrix3::new(1.3, 0.1, 0.0, 0.1, 0.8, -0.2, 0.0, -0.2, 1.1);
        let j2 = c.determinant();
        let mandel_trace = (c * law.stress(&c).unwrap()).trace();
        assert!((mandel_trace - 1.5 * 7.0 * (j2 - 1.0)).abs() < 1e-12);
    }

    #[test]
    fn moduli_are_validated() {
        assert!(NearlyIncompressibleNeoHookean::new(0.0, 1.0).is_err());
        let err = NearlyIncompressibleNeoHookean::new(1.0, -3.0).unwrap_err();
        assert!(err.to_string().contains("kappa = -3"), "{err}");
    }
}
