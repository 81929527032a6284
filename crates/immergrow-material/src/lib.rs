//! Constitutive models for finite growth of soft tissue (docs/model.md §2–4, (M1)–(M17) and (M62)–(M63)): hyperelastic laws
//! on the elastic part of the multiplicative split F = Fₑ F_g, growth tensors, growth
//! evolution laws, and the one function assembly calls per quadrature point.
//!
//! - [`hyperelastic`]: the [`Hyperelastic`] trait, ψ(Cₑ), Sₑ = 2∂ψ/∂Cₑ, ℂₑ = 2∂Sₑ/∂Cₑ;
//!   - [`neo_hookean`]: the compressible Neo-Hookean law (docs/model.md (M6));
//!   - [`nearly_incompressible`]: μ/2 (Ī₁ − 3) + κ U(J) for κ/μ up to 10⁴;
//! - [`growth_tensor`]: [`GrowthTensor`] F_g (isotropic, fibre, orthotropic), Cₑ, and the
//!   pull-back of stresses and tangents under an [`EnergyConvention`];
//! - [`growth_law`]: the [`GrowthLaw`] trait and its per-point [`GrowthState`]; prescribed,
//!   stress-driven, strain-driven (fibre) and nutrient-driven laws, implicit Euler with a
//!   local Newton and the consistent sensitivity ∂ϑ/∂C;
//! - [`material_point`]: [`GrowthMaterial`], whose [`GrowthMaterial::material_point`] (or
//!   [`GrowthMaterial::material_point_with_fields`], with coupled scalar fields) returns
//!   P, A = dP/dF (9×9) and the updated state;
//! - [`tensor`]: 9×9 storage of fourth-order tensors, `T_IJKL` at row 3I+J, column 3K+L;
//! - [`error`]: the error type [`MaterialError`].
//!
//! Conventions (one place, repeated on the items): indices of the reference configuration are
//! upper case, of the current configuration lower case; units are the user's: moduli,
//! stresses and energy densities share one stress unit, that of λ and μ (the item docs say
//! "Pa" for it, as if λ and μ were given in Pa);
//! ψ is per unit intermediate volume and W per unit reference volume, W = ψ by default
//! (the paper's) or W = J_g ψ; tension is positive; J = det F = Jₑ J_g with Jₑ = det Fₑ and
//! J_g = det F_g. Jₑ ≤ 0, non-finite input and local Newton failures are returned as errors
//! for which [`MaterialError::calls_for_smaller_step`] is true.
//!
//! ```
//! use immergrow_material::{EnergyConvention, GrowthMaterial, GrowthState, NeoHookean, PrescribedGrowth};
//! use nalgebra::Matrix3;
//!
//! // Neo-Hookean (λ = 2 Pa, μ = 1 Pa) with the growing sphere's ϑ(X) = 1 + 0.3 |X| (docs/model.md §14).
//! let material = GrowthMaterial::new(
//!     NeoHookean::new(2.0, 1.0)?,
//!     PrescribedGrowth::new(|x, t| 1.0 + t * 0.3 * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()),
//!     EnergyConvention::PerReferenceVolume,
//! );
//! let f = Matrix3::new(1.1, 0.05, 0.0, 0.0, 1.05, 0.02, 0.0, 0.0, 1.2);
//! let point = material.material_point(&f, &GrowthState::default(), [0.5, 0.0, 0.0], 1.0, 1.0)?;
//! assert_eq!(point.state.growth_tensor.variables(), &[1.15]);
//! // A_iJkL at row 3i+J, column 3k+L; hyperelastic at fixed growth, so A is symmetric.
//! assert!((point.first_elasticity - point.first_elasticity.transpose()).amax() < 1e-12);
//! # Ok::<(), immergrow_material::MaterialError>(())
//! ```

#![deny(missing_docs)]
// Functions over clippy.toml's too-many-lines-threshold (100) are split when written.
#![warn(clippy::too_many_lines)]
#![warn(missing_docs)]

pub mod error;
pub mod growth_law;
pub mod growth_tensor;
pub mod hyperelastic;
pub mod material_point;
pub mod nearly_incompressible;
pub mod neo_hookean;
pub mod tensor;

pub use error::MaterialError;
pub use growth_law::{
    FibreField, GrowthLaw, GrowthRate, GrowthState, GrowthUpdate, LocalNewton, NutrientDrivenGrowth, PrescribedGrowth,
    StrainDrivenFibreGrowth, StressDrivenGrowth,
};
pub use growth_tensor::{EnergyConvention, GrowthKind, GrowthTensor};
pub use hyperelastic::{FirstElasticityResponse, Hyperelastic, HyperelasticResponse, RestModuli};
pub use material_point::{GrowthMaterial, MaterialPointResponse};
pub use nearly_incompressible::NearlyIncompressibleNeoHookean;
pub use neo_hookean::NeoHookean;
pub use tensor::Tensor4;

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_send_sync<T: Send + Sync + std::fmt::Debug + Clone>() {}

    #[test]
    fn public_types_are_send_sync_debug_and_clone() {
        assert_send_sync::<MaterialError>();
        assert_send_sync::<NeoHookean>();
        assert_send_sync::<NearlyIncompressibleNeoHookean>();
        assert_send_sync::<GrowthTensor>();
        assert_send_sync::<GrowthState>();
        assert_send_sync::<GrowthUpdate>();
        assert_send_sync::<GrowthRate>();
        assert_send_sync::<LocalNewton>();
        assert_send_sync::<PrescribedGrowth>();
        assert_send_sync::<StressDrivenGrowth>();
        assert_send_sync::<StrainDrivenFibreGrowth>();
        assert_send_sync::<NutrientDrivenGrowth>();
        assert_send_sync::<GrowthMaterial<NeoHookean, PrescribedGrowth>>();
        assert_send_sync::<MaterialPointResponse>();
        assert_send_sync::<HyperelasticResponse>();
        assert_send_sync::<FirstElasticityResponse>();
    }
}
