//! The compressible Neo-Hookean law of the paper (docs/model.md (M6), (M7)).

use crate::error::{require_positive, MaterialError};
use crate::hyperelastic::{check_volume_ratio, ElasticInvariants, Hyperelastic, HyperelasticResponse};
use crate::tensor::{dyadic_product, symmetric_product, Tensor4};
use nalgebra::Matrix3;

/// The compressible Neo-Hookean law (docs/model.md (M6), (M7)), on the elastic part of the deformation:
///
/// ψ(Cₑ) = λ/8 ln²(I₃) + μ/2 (I₁ − 3 − ln I₃),  I₁ = tr Cₑ, I₃ = det Cₑ = Jₑ²,
///
/// Sₑ = μ (I − Cₑ⁻¹) + λ ln(Jₑ) Cₑ⁻¹,
///
/// ℂₑ = λ Cₑ⁻¹⊗Cₑ⁻¹ + 2 (μ − λ ln Jₑ) 𝕀,  𝕀_ABCD = ½ (Cₑ⁻¹_AC Cₑ⁻¹_BD + Cₑ⁻¹_AD Cₑ⁻¹_BC).
///
/// λ and μ are the Lamé constants of the linearisation at Cₑ = I, in Pa; ψ is energy per unit
/// volume of the intermediate configuration (see [`crate::EnergyConvention`]).
///
/// ```
/// use immergrow_material::{Hyperelastic, NeoHookean};
/// use nalgebra::Matrix3;
///
/// let law = NeoHookean::new(2.0, 1.0).unwrap(); // λ = 2 Pa, μ = 1 Pa
/// let s = law.stress(&Matrix3::identity()).unwrap();
/// assert!(s.norm() < 1e-15); // the intermediate configuration is stress free
/// assert!(NeoHookean::new(-1.0, 1.0).is_err()); // λ ≤ −2μ/3: negative bulk modulus
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeoHookean {
    lambda: f64,
    mu: f64,
}

impl NeoHookean {
    /// The law with Lamé constants λ (`lambda`) and μ (`mu`), in Pa.
    ///
    /// Requires μ > 0 and λ > −2μ/3 (a positive bulk modulus κ = λ + 2μ/3), both finite;
    /// otherwise [`MaterialError::InvalidParameter`] naming the parameter.
    pub fn new(lambda: f64, mu: f64) -> Result<Self, MaterialError> {
        let mu = require_positive("mu", mu)?;
        let bound = -2.0 * mu / 3.0;
        if !(lambda.is_finite() && lambda > bound) {
            return Err(MaterialError::InvalidParameter {
                name: "lambda",
                value: lambda,
                requirement: format!("finite and greater than -2 mu / 3 = {bound}"),
            });
        }
        Ok(Self { lambda, mu })
    }

    /// The first Lamé constant λ in Pa.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    /// The shear modulus μ in Pa.
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// The bulk modulus of the linearisation at Cₑ = I, κ = λ + 2μ/3, in Pa.
    pub fn bulk_modulus(&self) -> f64 {
        self.lambda + 2.0 * self.mu / 3.0
    }

    /// ψ from the invariants: λ/8 ln²I₃ = λ/2 ln²Jₑ, ln I₃ = 2 ln Jₑ.
    fn energy_of(&self, inv: &ElasticInvariants) -> f64 {
        0.5 * self.lambda * inv.ln_j * inv.ln_j + 0.5 * self.mu * (inv.i1 - 3.0 - 2.0 * inv.ln_j)
    }

    fn stress_of(&self, inv: &ElasticInvariants) -> Matrix3<f64> {
        Matrix3::identity() * self.mu + inv.c_inv * (self.lambda * inv.ln_j - self.mu)
    }

    fn tangent_of(&self, inv: &ElasticInvariants) -> Tensor4 {
        dyadic_product(&inv.c_inv, &inv.c_inv) * self.lambda
            + symmetric_product(&inv.c_inv) * (2.0 * (self.mu - self.lambda * inv.ln_j))
    }
}

impl Hyperelastic for NeoHookean {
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

    /// Closed form of the push-forward, with f = Fₑ⁻ᵀ (so Fₑ Cₑ⁻¹ = f, Fₑ Cₑ⁻¹ Fₑᵀ = I):
    ///
    /// Pₑ = μ (Fₑ − f) + λ ln(Jₑ) f,
    /// Aₑ_iJkL = μ δ_ik δ_JL + λ f_iJ f_kL + (μ − λ ln Jₑ) f_iL f_kJ.
    #[inline]
    fn first_elasticity_into(
        &self,
        f_e: &Matrix3<f64>,
        tangent: &mut Tensor4,
    ) -> Result<(f64, Matrix3<f64>), MaterialError> {
        // f = Fₑ⁻ᵀ = cof(Fₑ)/Jₑ; the rows of the cofactor matrix are cross products of rows,
        // and Jₑ = r₀ · cof₀. A NaN or infinite entry of Fₑ makes Jₑ NaN or infinite, so
        // checking Jₑ alone rejects every non-finite input.
        let (r0, r1, r2) = (f_e.row(0).transpose(), f_e.row(1).transpose(), f_e.row(2).transpose());
        let cofactor = [r1.cross(&r2), r2.cross(&r0), r0.cross(&r1)];
        let j_e = check_volume_ratio(r0.dot(&cofactor[0]))?;
        let ln_j = j_e.ln();
        let inv_j = 1.0 / j_e;
        let f = Matrix3::from_rows(&cofactor.map(|c| (c * inv_j).transpose()));
        let (lambda, mu) = (self.lambda, self.mu);
        let m = mu - lambda * ln_j;
        for k in 0..3 {
            for l in 0..3 {
                let col = 3 * k + l;
                let lf_kl = lambda * f[(k, l)];
                for i in 0..3 {
                    let mf_il = m * f[(i, l)];
                    for j in 0..3 {
                        tangent[(3 * i + j, col)] = lf_kl * f[(i, j)] + mf_il * f[(k, j)];
                    }
                }
                tangent[(col, col)] += mu;
            }
        }
        let energy = 0.5 * lambda * ln_j * ln_j + 0.5 * mu * (f_e.norm_squared() - 3.0 - 2.0 * ln_j);
        Ok((energy, (f_e - f) * mu + f * (lambda * ln_j)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stretched() -> Matrix3<f64> {
        Matrix3::new(1.1, 0.2, -0.05, 0.03, 0.9, 0.1, -0.1, 0.15, 1.25)
    }

    #[test]
    fn closed_form_first_elasticity_equals_the_generic_push_forward() {
        let law = NeoHookean::new(3.0, 0.7).unwrap();
        let f = stretched();
        let closed = law.first_elasticity(&f).unwrap();
        let generic = {
            let c = f.transpose() * f;
            let r = law.evaluate(&c).unwrap();
            let mut a = crate::tensor::contract_first_and_third(&r.tangent, &f);
            for i in 0..3 {
                let mut b = a.fixed_view_mut::<3, 3>(3 * i, 3 * i);
                b += r.stress;
            }
            (r.energy, f * r.stress, a)
        };
        assert!((closed.energy - generic.0).abs() < 1e-13);
        assert!((closed.first_piola_kirchhoff - generic.1).norm() < 1e-13);
        assert!((closed.first_elasticity - generic.2).amax() < 1e-12 * generic.2.amax());
    }

    #[test]
    fn lame_constants_are_validated() {
        assert!(NeoHookean::new(1.0, 0.0).is_err());
        assert!(NeoHookean::new(f64::NAN, 1.0).is_err());
        assert!(NeoHookean::new(-0.5, 1.0).is_ok()); // −2μ/3 < λ < 0 is admissible
        let err = NeoHookean::new(-0.7, 1.0).unwrap_err();
        assert!(err.to_string().contains("lambda = -0.7"), "{err}");
    }
}
