//! Evolving growth: the consistent tangent of the material point against finite differences
//! of the updated stress (state update inside), quadratic convergence of the local Newton,
//! saturation, thresholds, and failure reporting.

mod common;

use common::*;
use immergrow_material::{
    EnergyConvention, GrowthLaw, GrowthMaterial, GrowthRate, GrowthState, GrowthTensor, Hyperelastic, LocalNewton,
    MaterialError, NearlyIncompressibleNeoHookean, NeoHookean, StrainDrivenFibreGrowth, StressDrivenGrowth,
};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;

/// Tight enough that the local solution error (≤ tolerance) divided by the FD step stays
/// far below the FD tolerance: 1e-13 / 1e-6 = 1e-7.
fn tight_newton() -> LocalNewton {
    LocalNewton::new(1e-13, 50).unwrap()
}

fn convention() -> impl Strategy<Value = EnergyConvention> {
    prop_oneof![
        Just(EnergyConvention::PerReferenceVolume),
        Just(EnergyConvention::PerIntermediateVolume)
    ]
}

/// A = dP/dF of the material point (growth update inside) against central differences of
/// the P it returns, from the same state at t_n.
fn check_consistent_tangent<H: Hyperelastic, L: GrowthLaw>(
    m: &GrowthMaterial<H, L>,
    f: &Matrix3<f64>,
    state_n: &GrowthState,
    dt: f64,
) -> Result<(), TestCaseError> {
    let point = m.material_point(f, state_n, [0.0; 3], 1.0, dt).unwrap();
    prop_assert!(
        point.state.growth_tensor.variables()[0] > state_n.growth_tensor.variables()[0],
        "no growth"
    );
    let fd = fd_first_elasticity(
        |f| {
            m.material_point(f, state_n, [0.0; 3], 1.0, dt)
                .unwrap()
                .first_piola_kirchhoff
        },
        f,
    );
    let error = relative_error(&fd, &point.first_elasticity);
    prop_assert!(error <= FD_TOLERANCE, "A vs FD of updated P: relative error {error:e}");
    Ok(())
}

/// The residual sequence of a Newton iteration shrinks quadratically: r_{k+1} ≤ K r_k²
/// for every step above the round-off floor.
fn assert_quadratic(history: &[f64], bound: f64) {
    assert!(history.len() >= 4, "too few iterations to judge: {history:?}");
    for w in history.windows(2).filter(|w| w[1] > 1e-14) {
        assert!(w[1] <= bound * w[0] * w[0], "not quadratic: {history:?}");
    }
    assert!(history.last().unwrap() <= &1e-12, "{history:?}");
}

proptest! {
    #[test]
    fn stress_driven_growth_tangent_is_consistent(
        mu in 0.2..3.0, lambda in 0.0..10.0, theta_n in 1.0..1.8, fibre in any::<bool>(), d0 in direction(),
        convention in convention(), r in rotation(), u in stretch(1.05, 1.4), dt in 0.01..0.5, gamma in 0.5..3.0,
    ) {
        let growth_n = if fibre {
            GrowthTensor::transversely_isotropic(theta_n, d0).unwrap()
        } else {
            GrowthTensor::isotropic(theta_n).unwrap()
        };
        let law = StressDrivenGrowth::new(GrowthRate::new(1.0, 2.5, gamma).unwrap(), 0.0).unwrap().with_local_newton(tight_newton());
        let m = GrowthMaterial::new(NeoHookean::new(lambda, mu).unwrap(), law, convention);
        check_consistent_tangent(&m, &grown_deformation(&r, &u, &growth_n), &GrowthState::new(growth_n), dt)?;
    }

    #[test]
    fn stress_driven_growth_tangent_is_consistent_for_the_nearly_incompressible_law(
        mu in 0.2..3.0, ratio in 1.0..50.0, theta_n in 1.0..1.8, r in rotation(), u in stretch(1.02, 1.2), dt in 0.01..0.2,
    ) {
        let growth_n = GrowthTensor::isotropic(theta_n).unwrap();
        let law = StressDrivenGrowth::new(GrowthRate::new(0.1, 2.5, 2.0).unwrap(), 0.0).unwrap().with_local_newton(tight_newton());
        let m = GrowthMaterial::new(NearlyIncompressibleNeoHookean::new(mu, ratio * mu).unwrap(), law, EnergyConvention::PerReferenceVolume);
        let u = if u.determinant() < 1.01 { u * 1.01 } else { u }; // volumetric tension: φ > 0
        check_consistent_tangent(&m, &grown_deformation(&r, &u, &growth_n), &GrowthState::new(growth_n), dt)?;
    }

    #[test]
    fn fibre_growth_tangent_is_consistent(
        mu in 0.2..3.0, lambda in 0.0..10.0, theta_n in 1.0..1.8, d0 in direction(), convention in convention(),
        r in rotation(), u in stretch(1.05, 1.4), dt in 0.01..1.0, gamma in 0.5..3.0,
    ) {
        let growth_n = GrowthTensor::transversely_isotropic(theta_n, d0).unwrap();
        let law = StrainDrivenFibreGrowth::new(GrowthRate::new(1.0, 2.5, gamma).unwrap(), 1.0).unwrap().with_local_newton(tight_newton());
        let m = GrowthMaterial::new(NeoHookean::new(lambda, mu).unwrap(), law, convention);
        check_consistent_tangent(&m, &grown_deformation(&r, &u, &growth_n), &GrowthState::new(growth_n), dt)?;
    }

    #[test]
    fn growth_stays_between_the_old_value_and_saturation_for_any_step(
        theta_n in 0.8..2.0, s in 0.5..2.0, dt in 0.0..1e3, r in rotation(),
    ) {
        let rate = GrowthRate::new(2.0, 2.0, 2.0).unwrap();
        let elastic = NeoHookean::new(1.0, 1.0).unwrap();
        let c = {
            let f: Matrix3<f64> = r * s;
            f.transpose() * f
        };
        let state_n = GrowthState::new(GrowthTensor::isotropic(theta_n).unwrap());
        let update = StressDrivenGrowth::new(rate, 0.0).unwrap().update(&elastic, &c, &state_n, [0.0; 3], 0.0, dt).unwrap();
        let theta = update.state.growth_tensor.variables()[0];
        prop_assert!(theta >= theta_n);
        prop_assert!(theta <= 2.0_f64.max(theta_n));
    }

    #[test]
    fn growth_laws_are_objective(
        theta_n in 1.0..1.5, d0 in direction(), r in rotation(), u in stretch(1.05, 1.4), q in rotation(),
    ) {
        let growth_n = GrowthTensor::transversely_isotropic(theta_n, d0).unwrap();
        let f = grown_deformation(&r, &u, &growth_n);
        let rate = GrowthRate::new(1.0, 2.5, 2.0).unwrap();
        let stress_driven = GrowthMaterial::new(NeoHookean::new(1.0, 1.0).unwrap(), StressDrivenGrowth::new(rate, 0.0).unwrap(), EnergyConvention::PerReferenceVolume);
        let fibre = GrowthMaterial::new(NeoHookean::new(1.0, 1.0).unwrap(), StrainDrivenFibreGrowth::new(rate, 1.0).unwrap(), EnergyConvention::PerReferenceVolume);
        let state = GrowthState::new(growth_n);
        let (a, b) = (stress_driven.material_point(&f, &state, [0.0; 3], 1.0, 0.1).unwrap(), stress_driven.material_point(&(q * f), &state, [0.0; 3], 1.0, 0.1).unwrap());
        prop_assert!((a.state.growth_tensor.variables()[0] - b.state.growth_tensor.variables()[0]).abs() < 1e-12);
        prop_assert!(relative_error(&b.first_piola_kirchhoff, &(q * a.first_piola_kirchhoff)) < 1e-11);
        let (a, b) = (fibre.material_point(&f, &state, [0.0; 3], 1.0, 0.1).unwrap(), fibre.material_point(&(q * f), &state, [0.0; 3], 1.0, 0.1).unwrap());
        prop_assert!((a.state.growth_tensor.variables()[0] - b.state.growth_tensor.variables()[0]).abs() < 1e-12);
        prop_assert!((a.energy - b.energy).abs() < 1e-12 * a.energy.abs().max(1e-3));
    }
}

#[test]
fn local_newton_of_stress_driven_growth_converges_quadratically() {
    let elastic = NeoHookean::new(2.0, 1.0).unwrap();
    let newton = LocalNewton::new(1e-14, 30).unwrap();
    for (growth, stretch, dt) in [
        (GrowthTensor::isotropic(1.0).unwrap(), 1.3, 0.5),
        (GrowthTensor::isotropic(1.2).unwrap(), 1.6, 2.0),
        (
            GrowthTensor::transversely_isotropic(1.0, Vector3::new(0.0, 0.6, 0.8)).unwrap(),
            1.25,
            1.0,
        ),
    ] {
        let law = StressDrivenGrowth::new(GrowthRate::new(1.0, 3.0, 2.0).unwrap(), 0.0)
            .unwrap()
            .with_local_newton(newton);
        let f = Matrix3::identity() * stretch;
        let history = law
            .residual_history(&elastic, &(f.transpose() * f), &GrowthState::new(growth), dt)
            .unwrap();
        assert_quadratic(&history, 10.0);
    }
}

#[test]
fn local_newton_of_fibre_growth_converges_quadratically() {
    let d0 = Vector3::new(1.0, 0.0, 0.0);
    let law = StrainDrivenFibreGrowth::new(GrowthRate::new(2.0, 3.0, 3.0).unwrap(), 1.0)
        .unwrap()
        .with_local_newton(LocalNewton::new(1e-14, 30).unwrap());
    for (stretch, dt) in [(1.5, 1.0), (2.0, 2.0), (1.2, 5.0)] {
        let f = Matrix3::from_diagonal(&Vector3::new(stretch, 1.0, 1.0));
        let state = GrowthState::new(GrowthTensor::transversely_isotropic(1.0, d0).unwrap());
        let history = law.residual_history(&(f.transpose() * f), &state, dt).unwrap();
        assert_quadratic(&history, 10.0);
    }
}

#[test]
fn no_growth_below_the_threshold() {
    let elastic = NeoHookean::new(2.0, 1.0).unwrap();
    let rate = GrowthRate::new(1.0, 2.0, 2.0).unwrap();
    let state = GrowthState::default();
    // Compression: tr Mₑ < 0 = p_crit.
    let c = Matrix3::identity() * 0.81;
    let update = StressDrivenGrowth::new(rate, 0.0)
        .unwrap()
        .update(&elastic, &c, &state, [0.0; 3], 1.0, 1.0)
        .unwrap();
    assert_eq!(update.state, state);
    assert!(update.dtheta_dc.is_none());
    // Fibre shorter than λ_crit.
    let fibre_state = GrowthState::new(GrowthTensor::transversely_isotropic(1.0, Vector3::z()).unwrap());
    let update = StrainDrivenFibreGrowth::new(rate, 1.1)
        .unwrap()
        .update(&elastic, &(Matrix3::identity() * 1.1), &fibre_state, [0.0; 3], 1.0, 1.0)
        .unwrap();
    assert_eq!(update.state, fibre_state);
}

#[test]
fn stress_free_grown_state_does_not_grow_further_for_both_laws() {
    // Fₑ = I: tr Mₑ = 0 < p_crit, λₑ = 1 < λ_crit; P = 0 and the state is unchanged.
    let rate = GrowthRate::new(1.0, 2.0, 2.0).unwrap();
    let growth = GrowthTensor::transversely_isotropic(1.4, Vector3::new(0.0, 0.6, 0.8)).unwrap();
    let state = GrowthState::new(growth);
    for elastic in [
        Box::new(NeoHookean::new(3.0, 1.0).unwrap()) as Box<dyn Hyperelastic>,
        Box::new(NearlyIncompressibleNeoHookean::new(1.0, 100.0).unwrap()),
    ] {
        let stress = GrowthMaterial::new(
            &*elastic,
            StressDrivenGrowth::new(rate, 0.01).unwrap(),
            EnergyConvention::PerReferenceVolume,
        );
        let point = stress
            .material_point(&growth.tensor(), &state, [0.0; 3], 1.0, 1.0)
            .unwrap();
        assert!(point.first_piola_kirchhoff.amax() < 1e-13);
        assert_eq!(point.state, state);
        let fibre = GrowthMaterial::new(
            &*elastic,
            StrainDrivenFibreGrowth::new(rate, 1.01).unwrap(),
            EnergyConvention::PerReferenceVolume,
        );
        let point = fibre
            .material_point(&growth.tensor(), &state, [0.0; 3], 1.0, 1.0)
            .unwrap();
        assert!(point.first_piola_kirchhoff.amax() < 1e-13);
        assert_eq!(point.state, state);
    }
}

#[test]
fn local_newton_failure_is_an_error_with_the_residual() {
    let law = StressDrivenGrowth::new(GrowthRate::new(1.0, 3.0, 2.0).unwrap(), 0.0)
        .unwrap()
        .with_local_newton(LocalNewton::new(1e-15, 1).unwrap());
    let m = GrowthMaterial::new(
        NeoHookean::new(2.0, 1.0).unwrap(),
        law,
        EnergyConvention::PerReferenceVolume,
    );
    let err = m
        .material_point(
            &(Matrix3::identity() * 1.5),
            &GrowthState::default(),
            [0.0; 3],
            1.0,
            1.0,
        )
        .unwrap_err();
    match err {
        MaterialError::LocalNewtonDiverged {
            iterations,
            residual,
            theta,
        } => {
            assert_eq!(iterations, 1);
            assert!(residual > 1e-15 && residual.is_finite());
            assert!(theta > 1.0 && theta < 3.0);
        }
        other => panic!("unexpected error {other}"),
    }
    assert!(err.calls_for_smaller_step());
    assert!(err.to_string().contains("residual"));
}

#[test]
fn evolving_laws_reject_growth_tensors_they_cannot_evolve() {
    let rate = GrowthRate::new(1.0, 2.0, 2.0).unwrap();
    let elastic = NeoHookean::new(1.0, 1.0).unwrap();
    let c = Matrix3::identity() * 1.5;
    let frame = [Vector3::x(), Vector3::y(), Vector3::z()];
    let orthotropic = GrowthState::new(GrowthTensor::orthotropic([1.0; 3], frame).unwrap());
    let err = StressDrivenGrowth::new(rate, 0.0)
        .unwrap()
        .update(&elastic, &c, &orthotropic, [0.0; 3], 1.0, 1.0)
        .unwrap_err();
    assert!(
        matches!(
            err,
            MaterialError::IncompatibleGrowthTensor {
                found: "orthotropic",
                ..
            }
        ),
        "{err}"
    );
    let err = StrainDrivenFibreGrowth::new(rate, 1.0)
        .unwrap()
        .update(&elastic, &c, &GrowthState::default(), [0.0; 3], 1.0, 1.0)
        .unwrap_err();
    assert!(
        matches!(err, MaterialError::IncompatibleGrowthTensor { found: "isotropic", .. }),
        "{err}"
    );
}

/// Circumferential fibres d₀(X) = (−X₂, X₁, 0)/|·| with the strain-driven law: at X = (1, 0, 0)
/// the fibre is e₂. Stretched along e₂ beyond λ_crit the point grows along e₂; stretched
/// along e₁ it does not grow, where the same stretch along a uniform e₁ fibre would. The
/// update is the law's own from the same state, bit for bit, and a zero fibre is refused at
/// its point.
#[test]
fn a_fibre_field_gives_each_point_its_own_fibre_for_an_evolving_law() {
    let law = StrainDrivenFibreGrowth::new(GrowthRate::new(1.0, 2.5, 2.0).unwrap(), 1.0)
        .unwrap()
        .with_local_newton(tight_newton());
    let circumferential = immergrow_material::FibreField::new(law, |x| [-x[1], x[0], 0.0]);
    let elastic = NeoHookean::new(1.0, 1.0).unwrap();
    let x = [1.0, 0.0, 0.0];
    let state = circumferential.initial_state(x).unwrap();
    let d0 = state.growth_tensor.fibre().unwrap();
    assert!((d0 - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-15, "fibre {d0:?}");
    assert_eq!(state.growth_tensor.variables(), &[1.0]);
    let stretch = |axis: usize| {
        let mut c = Matrix3::identity();
        c[(axis, axis)] = 1.2_f64.powi(2);
        c
    };
    let theta = |update: &immergrow_material::GrowthUpdate| update.state.growth_tensor.variables()[0];
    let along = circumferential
        .update(&elastic, &stretch(1), &state, x, 0.1, 0.1)
        .unwrap();
    let across = circumferential
        .update(&elastic, &stretch(0), &state, x, 0.1, 0.1)
        .unwrap();
    assert!(theta(&along) > 1.0, "no growth along the fibre: {}", theta(&along));
    assert_eq!(theta(&across), 1.0, "growth across the fibre");
    let direct = law.update(&elastic, &stretch(1), &state, x, 0.1, 0.1).unwrap();
    assert_eq!(theta(&direct), theta(&along));
    // The isotropic law's default initial state has no fibre at all.
    assert!(law.initial_state(x).unwrap().growth_tensor.fibre().is_none());
    assert!(matches!(
        circumferential.initial_state([0.0, 0.0, 0.5]),
        Err(MaterialError::NotUnitDirection { .. })
    ));
}
