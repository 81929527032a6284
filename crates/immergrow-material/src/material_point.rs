//! The growth material of assembly: an elastic law composed with a growth law (as FEBio
//! composes a growth material), evaluated at one quadrature point.

use crate::error::MaterialError;
use crate::growth_law::{GrowthLaw, GrowthState};
use crate::growth_tensor::{EnergyConvention, GrowthTensor};
use crate::hyperelastic::{FirstElasticityResponse, Hyperelastic, HyperelasticResponse};
use crate::tensor::{double_contraction, flatten, Tensor4};
use nalgebra::Matrix3;

/// What assembly needs from one quadrature point at t_{n+1}.
///
/// Units: `energy` in Pa (J/m³ of *reference* volume, including the factor J_g of
/// [`EnergyConvention::PerIntermediateVolume`]); stresses and tangents in Pa.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MaterialPointResponse {
    /// W, strain energy per unit reference volume.
    pub energy: f64,
    /// The first Piola–Kirchhoff stress P = F S (force per unit reference area).
    pub first_piola_kirchhoff: Matrix3<f64>,
    /// The consistent tangent A = dP/dF, stored as in [`crate::tensor`]:
    /// A_iJkL = δ_ik S_JL + F_iM ℂ_MJNL F_kN at fixed growth (docs/model.md (M10)), plus
    /// (∂P/∂ϑ)_iJ (∂ϑ/∂F)_kL with ∂ϑ/∂F = 2 F ∂ϑ/∂C when ϑ evolves with the deformation.
    pub first_elasticity: Tensor4,
    /// The growth state at t_{n+1}, to be stored when the global step converges.
    pub state: GrowthState,
    /// Jₑ = det Fₑ = J / J_g, the elastic volume ratio.
    pub elastic_jacobian: f64,
    /// The local Newton updates of the growth law at this point ([`crate::GrowthUpdate`]).
    pub local_iterations: usize,
}

/// A growth material: hyperelastic law ψ(Cₑ) on the elastic part of F = Fₑ F_g, growth law
/// for F_g, and the [`EnergyConvention`] that turns ψ into W.
///
/// ```
/// use immergrow_material::{EnergyConvention, GrowthMaterial, GrowthState, NeoHookean, PrescribedGrowth};
/// use nalgebra::Matrix3;
///
/// let material = GrowthMaterial::new(
///     NeoHookean::new(2.0, 1.0).unwrap(),
///     PrescribedGrowth::new(|_x, t| 1.0 + 0.3 * t),
///     EnergyConvention::PerReferenceVolume,
/// );
/// // The patch test: F = F_g = 1.3 I is the stress-free grown state.
/// let point = material
///     .material_point(&(Matrix3::identity() * 1.3), &GrowthState::default(), [0.0; 3], 1.0, 1.0)
///     .unwrap();
/// assert!(point.first_piola_kirchhoff.norm() < 1e-14);
/// assert!((point.state.growth_tensor.jacobian() - 1.3f64.powi(3)).abs() < 1e-14);
/// ```
#[derive(Debug, Clone)]
pub struct GrowthMaterial<H, L> {
    elastic: H,
    growth_law: L,
    convention: EnergyConvention,
}

impl<H: Hyperelastic, L: GrowthLaw> GrowthMaterial<H, L> {
    /// The composition of `elastic`, `growth_law` and `convention`.
    pub fn new(elastic: H, growth_law: L, convention: EnergyConvention) -> Self {
        Self {
            elastic,
            growth_law,
            convention,
        }
    }

    /// The hyperelastic law on the elastic part.
    pub fn elastic(&self) -> &H {
        &self.elastic
    }

    /// The growth law.
    pub fn growth_law(&self) -> &L {
        &self.growth_law
    }

    /// The energy convention.
    pub fn convention(&self) -> EnergyConvention {
        self.convention
    }

    /// The assembly function: at deformation gradient `f` (t_{n+1}), state `state_n` (t_n),
    /// reference position `x`, time `t` = t_{n+1} and step `dt`, update the growth state and
    /// return W, P, A = dP/dF (consistent with the growth update) and the new state.
    ///
    /// Order of work: F finite and J = det F > 0 are checked (so Jₑ = J/J_g > 0), the growth
    /// law updates ϑ from C = FᵀF, then Fₑ = F F_g⁻¹ gives Pₑ and Aₑ, which are pulled back,
    /// P = f Pₑ F_g⁻ᵀ, A = f Aₑ_iBkD F_g⁻¹_JB F_g⁻¹_LD (f = 1 or J_g), and finally the
    /// growth-evolution term (∂P/∂ϑ) ⊗ (2 F ∂ϑ/∂C) is added. Every failure is an error value,
    /// never a NaN: see [`MaterialError::calls_for_smaller_step`].
    ///
    /// This is [`GrowthMaterial::material_point_with_fields`] without coupled fields (a law
    /// that needs one returns [`MaterialError::MissingField`]).
    #[inline]
    pub fn material_point(
        &self,
        f: &Matrix3<f64>,
        state_n: &GrowthState,
        x: [f64; 3],
        t: f64,
        dt: f64,
    ) -> Result<MaterialPointResponse, MaterialError> {
        self.material_point_with_fields(f, state_n, &[], x, t, dt)
    }

    /// [`GrowthMaterial::material_point`] with the values at the point of the scalar fields
    /// the problem couples to the mechanics (`fields`, in the order they were coupled, e.g. a
    /// nutrient concentration), which reach the growth law through
    /// [`GrowthLaw::update_with_fields`]. The fields are held fixed over the step (staggered
    /// coupling), so A has no term in them.
    pub fn material_point_with_fields(
        &self,
        f: &Matrix3<f64>,
        state_n: &GrowthState,
        fields: &[f64],
        x: [f64; 3],
        t: f64,
        dt: f64,
    ) -> Result<MaterialPointResponse, MaterialError> {
        let j = check_deformation(f)?;
        let update =
            self.growth_law
                .update_with_fields(&self.elastic, &(f.transpose() * f), state_n, fields, x, t, dt)?;
        let growth = update.state.growth_tensor;
        // The 9×9 tangent is the bulk of the work and of the memory traffic: it is written
        // once, by the elastic law, straight into the value returned (filling `out` in place
        // rather than building a response and wrapping it in `Ok` saves copying it), and
        // pulled back where it lies.
        let mut out = Ok(MaterialPointResponse {
            energy: 0.0,
            first_piola_kirchhoff: Matrix3::zeros(),
            first_elasticity: Tensor4::zeros(),
            state: update.state,
            elastic_jacobian: j / growth.jacobian(),
            local_iterations: update.local_iterations,
        });
        if let Ok(response) = &mut out {
            self.complete(f, update.dtheta_dc, response)?;
        }
        out
    }

    /// Fills W, P and A of `response`, whose state holds the updated growth tensor.
    fn complete(
        &self,
        f: &Matrix3<f64>,
        dtheta_dc: Option<Matrix3<f64>>,
        response: &mut MaterialPointResponse,
    ) -> Result<(), MaterialError> {
        let growth = response.state.growth_tensor;
        let (psi, p_e) = self
            .elastic
            .first_elasticity_into(&growth.elastic_deformation(f), &mut response.first_elasticity)?;
        let evolution = dtheta_dc.map(|dtheta_dc| {
            let dp_dtheta = self.stress_growth_sensitivity(f, &growth, &response.first_elasticity, &p_e);
            (dp_dtheta, f * dtheta_dc * 2.0)
        });
        response.energy = psi * self.convention.volume_factor(growth.jacobian());
        response.first_piola_kirchhoff = growth.pull_back_first_piola_kirchhoff(&p_e, self.convention);
        growth.pull_back_first_elasticity_in_place(&mut response.first_elasticity, self.convention);
        if let Some((dp_dtheta, dtheta_df)) = evolution {
            response.first_elasticity += flatten(&dp_dtheta) * flatten(&dtheta_df).transpose();
        }
        check_finite(response)
    }

    /// W, P and A at a *given* growth tensor (no growth update, no evolution term): the
    /// hyperelastic response of the grown material to `f`.
    pub fn fixed_growth_response(
        &self,
        f: &Matrix3<f64>,
        growth: &GrowthTensor,
    ) -> Result<FirstElasticityResponse, MaterialError> {
        check_deformation(f)?;
        let mut first_elasticity = Tensor4::zeros();
        let (psi, p_e) = self
            .elastic
            .first_elasticity_into(&growth.elastic_deformation(f), &mut first_elasticity)?;
        growth.pull_back_first_elasticity_in_place(&mut first_elasticity, self.convention);
        Ok(FirstElasticityResponse {
            energy: psi * self.convention.volume_factor(growth.jacobian()),
            first_piola_kirchhoff: growth.pull_back_first_piola_kirchhoff(&p_e, self.convention),
            first_elasticity,
        })
    }

    /// W(C), S = 2 ∂W/∂C and ℂ = 2 ∂S/∂C in the reference configuration at a given growth
    /// tensor (docs/model.md (M9)): W = f ψ(Cₑ), S = f F_g⁻¹ Sₑ F_g⁻ᵀ, ℂ = f (F_g⁻¹)⁴ ℂₑ, f = 1 or J_g.
    pub fn reference_response(
        &self,
        c: &Matrix3<f64>,
        growth: &GrowthTensor,
    ) -> Result<HyperelasticResponse, MaterialError> {
        let elastic = self.elastic.evaluate(&growth.elastic_right_cauchy_green(c))?;
        Ok(HyperelasticResponse {
            energy: elastic.energy * self.convention.volume_factor(growth.jacobian()),
            stress: growth.pull_back_stress(&elastic.stress, self.convention),
            tangent: growth.pull_back_tangent(&elastic.tangent, self.convention),
        })
    }

    /// ∂P/∂ϑ at fixed F for growth variable 0, from the elastic Aₑ and Pₑ, with G = F_g⁻¹ and
    /// G′ = −G (∂F_g/∂ϑ) G: P = f Pₑ(F G) Gᵀ gives ∂P/∂ϑ = f ((Aₑ : F G′) Gᵀ + Pₑ G′ᵀ) + f′ Pₑ Gᵀ,
    /// where f′/f = ∂J_g/∂ϑ / J_g = tr(G ∂F_g/∂ϑ) per intermediate volume and f′ = 0 per
    /// reference volume.
    fn stress_growth_sensitivity(
        &self,
        f: &Matrix3<f64>,
        growth: &GrowthTensor,
        a_e: &Tensor4,
        p_e: &Matrix3<f64>,
    ) -> Matrix3<f64> {
        let g = growth.inverse();
        let dfg = growth.first_derivative();
        let dg = -(g * dfg * g);
        let dp_e = double_contraction(a_e, &(f * dg));
        let mut dp = dp_e * g.transpose() + p_e * dg.transpose();
        if self.convention == EnergyConvention::PerIntermediateVolume {
            dp += p_e * g.transpose() * (g * dfg).trace();
        }
        dp * self.convention.volume_factor(growth.jacobian())
    }
}

/// J = det F, after checking F is finite and J > 0 (then Jₑ = J/J_g > 0 too).
#[inline]
fn check_deformation(f: &Matrix3<f64>) -> Result<f64, MaterialError> {
    if !all_finite(f.as_slice()) {
        return Err(MaterialError::NonFinite { quantity: "F" });
    }
    let j = f.determinant();
    if j <= 0.0 || !j.is_finite() {
        return Err(MaterialError::NonPositiveJacobian { name: "J", value: j });
    }
    Ok(j)
}

/// No NaN or infinity leaves a material point silently (overflow at extreme states).
#[inline]
fn check_finite(response: &MaterialPointResponse) -> Result<(), MaterialError> {
    let finite = response.energy.is_finite()
        && all_finite(response.first_piola_kirchhoff.as_slice())
        && all_finite(response.first_elasticity.as_slice());
    if finite {
        Ok(())
    } else {
        Err(MaterialError::NonFinite {
            quantity: "material point response",
        })
    }
}

/// True when no value is NaN or infinite, by a branch-free integer reduction: the exponent
/// bits of a non-finite f64 are all ones, and adding one unit of the exponent's lowest bit
/// then carries into the sign bit. (`Iterator::all` stops early and does not vectorise.)
#[inline]
fn all_finite(values: &[f64]) -> bool {
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    const EXPONENT_UNIT: u64 = 1 << 52;
    const CARRY: u64 = 1 << 63;
    values
        .iter()
        .fold(0, |acc, v| acc | ((v.to_bits() & EXPONENT) + EXPONENT_UNIT))
        & CARRY
        == 0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::growth_law::{GrowthRate, NutrientDrivenGrowth, StressDrivenGrowth};
    use crate::neo_hookean::NeoHookean;

    /// Every float of `point`, as bits.
    fn bits(point: &MaterialPointResponse) -> Vec<u64> {
        let growth = point.state.growth_tensor;
        std::iter::once(&point.energy)
            .chain(point.first_piola_kirchhoff.iter())
            .chain(point.first_elasticity.iter())
            .chain(growth.tensor().iter())
            .chain(growth.variables())
            .chain(std::iter::once(&point.elastic_jacobian))
            .map(|v| v.to_bits())
            .collect()
    }

    #[test]
    fn material_point_is_material_point_with_no_fields_bit_for_bit() {
        let law = StressDrivenGrowth::new(GrowthRate::new(1.0, 2.0, 2.0).unwrap(), 0.05).unwrap();
        let f = Matrix3::new(1.2, 0.05, 0.0, 0.0, 1.1, 0.02, 0.01, 0.0, 1.15);
        for convention in [
            EnergyConvention::PerReferenceVolume,
            EnergyConvention::PerIntermediateVolume,
        ] {
            let material = GrowthMaterial::new(NeoHookean::new(2.0, 1.0).unwrap(), law, convention);
            let state = GrowthState::default();
            let point = material.material_point(&f, &state, [0.1, 0.2, 0.3], 1.0, 0.3).unwrap();
            let with_fields = material
                .material_point_with_fields(&f, &state, &[], [0.1, 0.2, 0.3], 1.0, 0.3)
                .unwrap();
            assert_eq!(bits(&point), bits(&with_fields));
            assert_eq!(point.local_iterations, with_fields.local_iterations);
            // It grew, so the evolution term of A was part of the comparison.
            assert!(point.state.growth_tensor.variables()[0] > 1.0 && point.local_iterations > 0);
        }
    }

    #[test]
    fn coupled_fields_reach_the_growth_law_which_adds_no_evolution_term() {
        let law = NutrientDrivenGrowth::new(GrowthRate::new(1.0, 2.0, 2.0).unwrap(), 1.0, 0.2, 0.1).unwrap();
        let material = GrowthMaterial::new(
            NeoHookean::new(2.0, 1.0).unwrap(),
            law,
            EnergyConvention::PerReferenceVolume,
        );
        let f = Matrix3::new(1.2, 0.05, 0.0, 0.0, 1.1, 0.02, 0.01, 0.0, 1.15);
        let state = GrowthState::default();
        assert!(matches!(
            material.material_point(&f, &state, [0.0; 3], 1.0, 0.3),
            Err(MaterialError::MissingField { given: 0, .. })
        ));
        let point = material
            .material_point_with_fields(&f, &state, &[0.9], [0.0; 3], 1.0, 0.3)
            .unwrap();
        assert!(point.state.growth_tensor.variables()[0] > 1.0);
        // ϑ does not depend on C in the step: A is the tangent at fixed (grown) growth.
        let fixed = material.fixed_growth_response(&f, &point.state.growth_tensor).unwrap();
        assert_eq!(point.first_elasticity, fixed.first_elasticity);
        assert_eq!(point.first_piola_kirchhoff, fixed.first_piola_kirchhoff);
    }

    #[test]
    fn all_finite_rejects_nan_and_infinities_only() {
        assert!(all_finite(&[
            0.0,
            -0.0,
            1.0,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            1e-310
        ]));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -f64::NAN] {
            assert!(!all_finite(&[1.0, bad, 2.0]), "{bad}");
        }
    }
}
