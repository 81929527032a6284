//! Stress, tangent and first elasticity of the grown hyperelastic material against central
//! finite differences, their symmetries, and objectivity, for both elastic laws, the three
//! growth tensors and both energy conventions (random F = R U F_g with det F > 0, ϑ in [0.5, 3]).

mod common;

use common::*;
use immergrow_material::tensor::component;
use immergrow_material::{
    EnergyConvention, GrowthMaterial, GrowthTensor, Hyperelastic, NearlyIncompressibleNeoHookean, NeoHookean,
    PrescribedGrowth,
};
use nalgebra::Matrix3;
use proptest::prelude::*;

fn material<H: Hyperelastic>(elastic: H, convention: EnergyConvention) -> GrowthMaterial<H, PrescribedGrowth> {
    GrowthMaterial::new(elastic, PrescribedGrowth::new(|_, _| 1.0), convention)
}

fn neo_hookean() -> impl Strategy<Value = NeoHookean> {
    (0.1..10.0, -0.6..20.0).prop_map(|(mu, ratio)| NeoHookean::new(ratio * mu, mu).unwrap())
}

fn nearly_incompressible() -> impl Strategy<Value = NearlyIncompressibleNeoHookean> {
    (0.1..10.0, 1.0..100.0).prop_map(|(mu, ratio)| NearlyIncompressibleNeoHookean::new(mu, ratio * mu).unwrap())
}

fn convention() -> impl Strategy<Value = EnergyConvention> {
    prop_oneof![
        Just(EnergyConvention::PerReferenceVolume),
        Just(EnergyConvention::PerIntermediateVolume)
    ]
}

/// S = 2 ∂W/∂C, ℂ = 2 ∂S/∂C and A = ∂P/∂F, each against central differences.
fn check_derivatives<H: Hyperelastic>(
    m: &GrowthMaterial<H, PrescribedGrowth>,
    f: &Matrix3<f64>,
    growth: &GrowthTensor,
) -> Result<(), TestCaseError> {
    let c = f.transpose() * f;
    let exact = m.reference_response(&c, growth).unwrap();
    let fd_s = fd_stress(|c| m.reference_response(c, growth).unwrap().energy, &c);
    // S vanishes at Fₑ = I, where the difference of W is pure round-off, O(ε ψ/h) ≈ 1e-10 μ;
    // stresses below that of a 0.1 % strain are measured against that stress instead.
    let e_s = relative_error_above(&fd_s, &exact.stress, 1e-3 * exact.tangent.amax());
    prop_assert!(e_s <= FD_TOLERANCE, "S vs FD of W: relative error {e_s:e}");
    let fd_c = fd_tangent(|c| m.reference_response(c, growth).unwrap().stress, &c);
    let e_c = relative_error(&fd_c, &exact.tangent);
    prop_assert!(e_c <= FD_TOLERANCE, "C vs FD of S: relative error {e_c:e}");
    let first = m.fixed_growth_response(f, growth).unwrap();
    let fd_a = fd_first_elasticity(|f| m.fixed_growth_response(f, growth).unwrap().first_piola_kirchhoff, f);
    let e_a = relative_error(&fd_a, &first.first_elasticity);
    prop_assert!(e_a <= FD_TOLERANCE, "A vs FD of P: relative error {e_a:e}");
    // The two routes to the same state agree to round-off, P = F S and W the same. Round-off
    // is relative to the stiffness (κ ε near J = 1), so A sets the scale.
    let scale = first.first_piola_kirchhoff.amax() + first.first_elasticity.amax();
    let e_p = (first.first_piola_kirchhoff - f * exact.stress).amax() / scale;
    prop_assert!(e_p < 1e-13, "P vs F S: {e_p:e}");
    prop_assert!((first.energy - exact.energy).abs() <= 1e-12 * exact.energy.abs().max(1.0));
    Ok(())
}

/// Major and minor symmetries of ℂ, major symmetry of A (hyperelastic at fixed growth).
fn check_symmetries<H: Hyperelastic>(
    m: &GrowthMaterial<H, PrescribedGrowth>,
    f: &Matrix3<f64>,
    growth: &GrowthTensor,
) -> Result<(), TestCaseError> {
    let tangent = m.reference_response(&(f.transpose() * f), growth).unwrap().tangent;
    let scale = tangent.amax();
    prop_assert!(
        (tangent - tangent.transpose()).amax() <= 1e-13 * scale,
        "major symmetry of C"
    );
    for (a, b, c, d) in (0..81).map(|n| (n / 27, (n / 9) % 3, (n / 3) % 3, n % 3)) {
        let v = component(&tangent, a, b, c, d);
        prop_assert!(
            (v - component(&tangent, b, a, c, d)).abs() <= 1e-13 * scale,
            "minor symmetry AB"
        );
        prop_assert!(
            (v - component(&tangent, a, b, d, c)).abs() <= 1e-13 * scale,
            "minor symmetry CD"
        );
    }
    let a = m.fixed_growth_response(f, growth).unwrap().first_elasticity;
    prop_assert!((a - a.transpose()).amax() <= 1e-13 * a.amax(), "major symmetry of A");
    Ok(())
}

/// W(QF) = W(F) and P(QF) = Q P(F) for a rotation Q.
fn check_objectivity<H: Hyperelastic>(
    m: &GrowthMaterial<H, PrescribedGrowth>,
    f: &Matrix3<f64>,
    q: &Matrix3<f64>,
    growth: &GrowthTensor,
) -> Result<(), TestCaseError> {
    let plain = m.fixed_growth_response(f, growth).unwrap();
    let rotated = m.fixed_growth_response(&(q * f), growth).unwrap();
    // W is a sum of terms of size about |A| |F|² (μ tr C, λ ln²J, times J_g), each carrying a
    // relative round-off of a few ε; near Fₑ = I they cancel to a far smaller W, so the bound is
    // absolute in that scale (100 ε of it), not relative to W.
    let scale = plain.first_elasticity.amax() * f.norm_squared();
    let de = (rotated.energy - plain.energy).abs();
    prop_assert!(
        de <= 100.0 * f64::EPSILON * scale,
        "W(QF) - W(F) = {de:e}, scale {scale:e}"
    );
    prop_assert!(relative_error(&rotated.first_piola_kirchhoff, &(q * plain.first_piola_kirchhoff)) <= 1e-11);
    Ok(())
}

proptest! {
    #[test]
    fn neo_hookean_stress_tangent_and_first_elasticity_match_finite_differences(
        elastic in neo_hookean(), growth in any_growth(), convention in convention(),
        r in rotation(), u in stretch(0.7, 1.4),
    ) {
        check_derivatives(&material(elastic, convention), &grown_deformation(&r, &u, &growth), &growth)?;
    }

    #[test]
    fn nearly_incompressible_stress_tangent_and_first_elasticity_match_finite_differences(
        elastic in nearly_incompressible(), growth in any_growth(), convention in convention(),
        r in rotation(), u in stretch(0.7, 1.4),
    ) {
        check_derivatives(&material(elastic, convention), &grown_deformation(&r, &u, &growth), &growth)?;
    }

    #[test]
    fn derivatives_hold_for_deformations_unrelated_to_growth(
        elastic in neo_hookean(), growth in any_growth(), r in rotation(), u in stretch(0.6, 1.6),
    ) {
        // F = R U alone: with ϑ = 3 the elastic part is strongly compressed.
        check_derivatives(&material(elastic, EnergyConvention::PerReferenceVolume), &(r * u), &growth)?;
    }

    #[test]
    fn tangents_have_major_and_minor_symmetries(
        neo in neo_hookean(), split in nearly_incompressible(), growth in any_growth(),
        r in rotation(), u in stretch(0.7, 1.4),
    ) {
        let f = grown_deformation(&r, &u, &growth);
        check_symmetries(&material(neo, EnergyConvention::PerReferenceVolume), &f, &growth)?;
        check_symmetries(&material(split, EnergyConvention::PerIntermediateVolume), &f, &growth)?;
    }

    #[test]
    fn energy_and_stress_are_objective(
        neo in neo_hookean(), split in nearly_incompressible(), growth in any_growth(),
        r in rotation(), u in stretch(0.7, 1.4), q in rotation(),
    ) {
        let f = grown_deformation(&r, &u, &growth);
        check_objectivity(&material(neo, EnergyConvention::PerReferenceVolume), &f, &q, &growth)?;
        check_objectivity(&material(split, EnergyConvention::PerReferenceVolume), &f, &q, &growth)?;
    }

    #[test]
    fn nearly_incompressible_law_stays_accurate_at_kappa_over_mu_1e4(
        mu in 0.1..10.0, growth in any_growth(), r in rotation(), u in stretch(0.8, 1.25),
        isochoric in any::<bool>(),
    ) {
        let elastic = NearlyIncompressibleNeoHookean::new(mu, 1e4 * mu).unwrap();
        // Half the cases are exactly isochoric in the elastic part (det U = 1), where the
        // volumetric stress vanishes and the shear part is all there is.
        let u = if isochoric { u / u.determinant().cbrt() } else { u };
        let m = material(elastic, EnergyConvention::PerReferenceVolume);
        let f = grown_deformation(&r, &u, &growth);
        let response = m.fixed_growth_response(&f, &growth).unwrap();
        prop_assert!(response.first_piola_kirchhoff.iter().all(|v| v.is_finite()));
        prop_assert!(response.first_elasticity.iter().all(|v| v.is_finite()));
        // Tolerance relative to the largest entry, as everywhere (module docs of `common`).
        check_derivatives(&m, &f, &growth)?;
    }
}

#[test]
fn nearly_incompressible_shear_tangent_is_resolved_next_to_a_large_bulk_modulus() {
    // Simple shear of the grown state: the shear entries A_0101 ~ μ must be right even
    // though the largest entries are ~κ = 1e4 μ.
    let elastic = NearlyIncompressibleNeoHookean::new(1.0, 1e4).unwrap();
    let m = material(elastic, EnergyConvention::PerReferenceVolume);
    let growth = GrowthTensor::isotropic(1.5).unwrap();
    let shear = Matrix3::new(1.0, 0.3, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    let f = shear * growth.tensor();
    let a = m.fixed_growth_response(&f, &growth).unwrap().first_elasticity;
    let fd = fd_first_elasticity(
        |f| m.fixed_growth_response(f, &growth).unwrap().first_piola_kirchhoff,
        &f,
    );
    let shear_entry = component(&a, 0, 1, 0, 1);
    assert!(shear_entry.abs() < 10.0, "A_0101 = {shear_entry}");
    // κ-sized round-off (~ε κ / h ≈ 2e-6) against a μ-sized entry: still 1e-5 accurate.
    assert!((component(&fd, 0, 1, 0, 1) - shear_entry).abs() < 1e-5 * shear_entry.abs().max(1.0));
}
