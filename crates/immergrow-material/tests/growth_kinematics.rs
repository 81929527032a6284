//! The grown material at prescribed growth: stress-free intermediate configuration, the
//! energy-convention switch, and the assembly function against the fixed-growth response.

mod common;

use common::*;
use immergrow_material::{
    EnergyConvention, GrowthMaterial, GrowthState, GrowthTensor, Hyperelastic, NearlyIncompressibleNeoHookean,
    NeoHookean, PrescribedGrowth,
};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;

/// At F = F_g (Fₑ = I) W, P and S vanish to round-off, which is relative to the largest
/// modulus `stiffness` (ε λ from ln Jₑ ≈ ε).
fn stress_free_at_grown_state<H: Hyperelastic + Clone>(
    elastic: H,
    stiffness: f64,
    growth: &GrowthTensor,
) -> Result<(), TestCaseError> {
    let tolerance = 1e-13 * stiffness;
    for convention in [
        EnergyConvention::PerReferenceVolume,
        EnergyConvention::PerIntermediateVolume,
    ] {
        let m = GrowthMaterial::new(elastic.clone(), PrescribedGrowth::new(|_, _| 1.0), convention);
        let f = growth.tensor(); // Fₑ = I
        let response = m.fixed_growth_response(&f, growth).unwrap();
        prop_assert!(response.energy.abs() < tolerance);
        prop_assert!(
            response.first_piola_kirchhoff.amax() < tolerance,
            "P = {}",
            response.first_piola_kirchhoff
        );
        let reference = m.reference_response(&(f.transpose() * f), growth).unwrap();
        prop_assert!(reference.stress.amax() < tolerance, "S = {}", reference.stress);
    }
    Ok(())
}

proptest! {
    #[test]
    fn grown_state_without_elastic_deformation_is_stress_free(
        mu in 0.1..10.0, ratio in 0.0..1e3, growth in any_growth(),
    ) {
        stress_free_at_grown_state(NeoHookean::new(ratio * mu, mu).unwrap(), (1.0 + ratio) * mu, &growth)?;
        stress_free_at_grown_state(NearlyIncompressibleNeoHookean::new(mu, (1.0 + ratio) * mu).unwrap(), (1.0 + ratio) * mu, &growth)?;
    }

    #[test]
    fn energy_per_intermediate_volume_scales_everything_by_the_growth_jacobian(
        mu in 0.1..10.0, lambda in 0.0..20.0, growth in any_growth(), r in rotation(), u in stretch(0.7, 1.4),
    ) {
        let elastic = NeoHookean::new(lambda, mu).unwrap();
        let reference = GrowthMaterial::new(elastic, PrescribedGrowth::new(|_, _| 1.0), EnergyConvention::PerReferenceVolume);
        let intermediate = GrowthMaterial::new(elastic, PrescribedGrowth::new(|_, _| 1.0), EnergyConvention::PerIntermediateVolume);
        let f = grown_deformation(&r, &u, &growth);
        let c = f.transpose() * f;
        let j_g = growth.jacobian();
        let (s_ref, s_int) = (reference.reference_response(&c, &growth).unwrap(), intermediate.reference_response(&c, &growth).unwrap());
        prop_assert!((s_int.energy - j_g * s_ref.energy).abs() <= 1e-13 * s_int.energy.abs().max(1e-3));
        prop_assert!(relative_error(&s_int.stress, &(s_ref.stress * j_g)) < 1e-14);
        prop_assert!(relative_error(&s_int.tangent, &(s_ref.tangent * j_g)) < 1e-14);
        let (p_ref, p_int) = (reference.fixed_growth_response(&f, &growth).unwrap(), intermediate.fixed_growth_response(&f, &growth).unwrap());
        prop_assert!(relative_error(&p_int.first_piola_kirchhoff, &(p_ref.first_piola_kirchhoff * j_g)) < 1e-14);
        prop_assert!(relative_error(&p_int.first_elasticity, &(p_ref.first_elasticity * j_g)) < 1e-14);
    }

    #[test]
    fn assembly_with_prescribed_growth_is_the_response_at_the_prescribed_theta(
        mu in 0.1..10.0, lambda in 0.0..20.0, r in rotation(), u in stretch(0.7, 1.4),
        x in prop::array::uniform3(-1.0..1.0), t in 0.0..1.0, d0 in direction(), fibre in any::<bool>(),
    ) {
        let field = |x: [f64; 3], t: f64| 1.0 + t * 0.3 * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        let m = GrowthMaterial::new(NeoHookean::new(lambda, mu).unwrap(), PrescribedGrowth::new(field), EnergyConvention::PerReferenceVolume);
        let state_n = if fibre {
            GrowthState::new(GrowthTensor::transversely_isotropic(1.0, d0).unwrap())
        } else {
            GrowthState::default()
        };
        let expected_growth = state_n.growth_tensor.with_variables(&[field(x, t)]).unwrap();
        let f = grown_deformation(&r, &u, &expected_growth);
        let point = m.material_point(&f, &state_n, x, t, 0.1).unwrap();
        let fixed = m.fixed_growth_response(&f, &expected_growth).unwrap();
        prop_assert_eq!(point.state.growth_tensor, expected_growth);
        prop_assert_eq!(point.first_piola_kirchhoff, fixed.first_piola_kirchhoff);
        prop_assert_eq!(point.first_elasticity, fixed.first_elasticity);
        prop_assert!((point.elastic_jacobian - u.determinant()).abs() < 1e-12);
        prop_assert!((point.elastic_jacobian * expected_growth.jacobian() - f.determinant()).abs() < 1e-12 * f.determinant());
    }
}

#[test]
fn constant_growth_patch_test_x_equals_theta_x_is_stress_free() {
    // docs/model.md §14: constant ϑ has the exact stress-free solution x = ϑ X.
    let m = GrowthMaterial::new(
        NeoHookean::new(1.0, 1.0).unwrap(),
        PrescribedGrowth::new(|_, t| 1.0 + 0.5 * t),
        EnergyConvention::PerReferenceVolume,
    );
    for t in [0.25, 0.5, 1.0] {
        let f = Matrix3::identity() * (1.0 + 0.5 * t);
        let point = m
            .material_point(&f, &GrowthState::default(), [0.3, 0.2, 0.1], t, 0.25)
            .unwrap();
        assert!(point.first_piola_kirchhoff.amax() < 1e-14);
        assert!((point.elastic_jacobian - 1.0).abs() < 1e-14);
    }
}

#[test]
fn prescribed_orthotropic_growth_sets_three_stretches_along_the_frame() {
    let frame = [Vector3::x(), Vector3::y(), Vector3::z()];
    let state = GrowthState::new(GrowthTensor::orthotropic([1.0; 3], frame).unwrap());
    let law = PrescribedGrowth::orthotropic(|x, t| [1.0 + t * x[0], 1.2, 0.9]);
    let m = GrowthMaterial::new(
        NeoHookean::new(1.0, 1.0).unwrap(),
        law,
        EnergyConvention::PerReferenceVolume,
    );
    let f = Matrix3::from_diagonal(&Vector3::new(1.5, 1.2, 0.9));
    let point = m.material_point(&f, &state, [0.5, 0.0, 0.0], 1.0, 1.0).unwrap();
    assert_eq!(point.state.growth_tensor.variables(), &[1.5, 1.2, 0.9]);
    assert!(point.first_piola_kirchhoff.amax() < 1e-14);
    assert!((point.first_elasticity - point.first_elasticity.transpose()).amax() < 1e-14);
    // A scalar field cannot drive an orthotropic tensor, nor a stretch field an isotropic one.
    let scalar = GrowthMaterial::new(
        NeoHookean::new(1.0, 1.0).unwrap(),
        PrescribedGrowth::new(|_, _| 1.1),
        EnergyConvention::PerReferenceVolume,
    );
    assert!(scalar.material_point(&f, &state, [0.0; 3], 1.0, 1.0).is_err());
    assert!(m
        .material_point(&f, &GrowthState::default(), [0.0; 3], 1.0, 1.0)
        .is_err());
}
