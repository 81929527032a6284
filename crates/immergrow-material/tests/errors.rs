//! Bad parameters and bad states are error values a caller can match, never panics or NaN.

use immergrow_material::{
    EnergyConvention, GrowthMaterial, GrowthRate, GrowthState, GrowthTensor, Hyperelastic, LocalNewton, MaterialError,
    NearlyIncompressibleNeoHookean, NeoHookean, PrescribedGrowth, StrainDrivenFibreGrowth, StressDrivenGrowth,
};
use nalgebra::{Matrix3, Vector3};

fn invalid(result: Result<impl std::fmt::Debug, MaterialError>, parameter: &str) {
    match result {
        Err(e @ MaterialError::InvalidParameter { name, .. }) => {
            assert_eq!(name, parameter);
            assert!(!e.calls_for_smaller_step());
            assert!(e.to_string().contains(parameter), "{e}");
        }
        other => panic!("expected InvalidParameter for {parameter}, got {other:?}"),
    }
}

#[test]
fn bad_elastic_parameters_are_errors_naming_the_parameter() {
    invalid(NeoHookean::new(1.0, 0.0), "mu");
    invalid(NeoHookean::new(1.0, -1.0), "mu");
    invalid(NeoHookean::new(1.0, f64::NAN), "mu");
    invalid(NeoHookean::new(-2.0 / 3.0, 1.0), "lambda"); // bulk modulus exactly zero
    invalid(NeoHookean::new(f64::INFINITY, 1.0), "lambda");
    invalid(NearlyIncompressibleNeoHookean::new(-1.0, 1.0), "mu");
    invalid(NearlyIncompressibleNeoHookean::new(1.0, 0.0), "kappa");
    invalid(NearlyIncompressibleNeoHookean::new(1.0, f64::NAN), "kappa");
}

#[test]
fn bad_growth_parameters_are_errors_naming_the_parameter() {
    invalid(GrowthTensor::isotropic(0.0), "theta");
    invalid(GrowthTensor::isotropic(-1.2), "theta");
    invalid(GrowthTensor::transversely_isotropic(f64::NAN, Vector3::z()), "theta");
    invalid(GrowthRate::new(0.0, 2.0, 1.0), "k0");
    invalid(GrowthRate::new(1.0, 1.0, 1.0), "theta_max");
    invalid(GrowthRate::new(1.0, 2.0, -1.0), "gamma");
    let rate = GrowthRate::new(1.0, 2.0, 2.0).unwrap();
    invalid(StressDrivenGrowth::new(rate, f64::NAN), "p_crit");
    invalid(StrainDrivenFibreGrowth::new(rate, 0.0), "lambda_crit");
    invalid(LocalNewton::new(-1e-12, 10), "tolerance");
    invalid(LocalNewton::new(1e-12, 0), "max_iterations");
    assert!(matches!(
        GrowthTensor::transversely_isotropic(1.0, Vector3::new(0.0, 0.0, 1.1)),
        Err(MaterialError::NotUnitDirection { name: "d0", .. })
    ));
    let skew = [Vector3::x(), Vector3::new(0.1, 1.0, 0.0).normalize(), Vector3::z()];
    assert!(matches!(
        GrowthTensor::orthotropic([1.0; 3], skew),
        Err(MaterialError::NonOrthonormalFrame { .. })
    ));
}

#[test]
fn negative_time_step_is_an_error() {
    let law = StressDrivenGrowth::new(GrowthRate::new(1.0, 2.0, 2.0).unwrap(), 0.0).unwrap();
    let m = GrowthMaterial::new(
        NeoHookean::new(1.0, 1.0).unwrap(),
        law,
        EnergyConvention::PerReferenceVolume,
    );
    let result = m.material_point(
        &(Matrix3::identity() * 1.2),
        &GrowthState::default(),
        [0.0; 3],
        1.0,
        -0.1,
    );
    invalid(result, "dt");
}

#[test]
fn prescribed_field_with_non_positive_theta_is_an_error() {
    let m = GrowthMaterial::new(
        NeoHookean::new(1.0, 1.0).unwrap(),
        PrescribedGrowth::new(|x, _| x[0]),
        EnergyConvention::PerReferenceVolume,
    );
    let result = m.material_point(
        &Matrix3::identity(),
        &GrowthState::default(),
        [-0.5, 0.0, 0.0],
        1.0,
        1.0,
    );
    invalid(result, "theta");
}

#[test]
fn inverted_elements_are_errors_that_call_for_a_smaller_step() {
    let m = GrowthMaterial::new(
        NeoHookean::new(1.0, 1.0).unwrap(),
        PrescribedGrowth::new(|_, _| 1.2),
        EnergyConvention::PerReferenceVolume,
    );
    let reflection = Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, 1.0));
    for f in [
        reflection,
        Matrix3::zeros(),
        Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0)),
    ] {
        let err = m
            .material_point(&f, &GrowthState::default(), [0.0; 3], 1.0, 1.0)
            .unwrap_err();
        assert!(
            matches!(err, MaterialError::NonPositiveJacobian { name: "J", .. }),
            "{err}"
        );
        assert!(err.calls_for_smaller_step());
    }
}

#[test]
fn elastic_laws_reject_non_positive_elastic_volume() {
    // A reflection has det Cₑ = 1 > 0 but Jₑ = −1: only the Fₑ entry points can see it.
    let reflection = Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, 1.0));
    let laws: [Box<dyn Hyperelastic>; 2] = [
        Box::new(NeoHookean::new(1.0, 1.0).unwrap()),
        Box::new(NearlyIncompressibleNeoHookean::new(1.0, 1e4).unwrap()),
    ];
    for law in &laws {
        let err = law.first_elasticity(&reflection).unwrap_err();
        assert!(
            matches!(err, MaterialError::NonPositiveJacobian { name: "J_e", .. }),
            "{err}"
        );
        let singular = Matrix3::from_diagonal(&Vector3::new(1.0, 0.0, 1.0));
        assert!(matches!(
            law.stress(&singular),
            Err(MaterialError::NonPositiveJacobian { .. })
        ));
        assert!(matches!(
            law.evaluate(&-Matrix3::identity()),
            Err(MaterialError::NonPositiveJacobian { .. })
        ));
        assert!(matches!(
            law.energy(&-Matrix3::identity()),
            Err(MaterialError::NonPositiveJacobian { .. })
        ));
        assert!(matches!(
            law.tangent(&singular),
            Err(MaterialError::NonPositiveJacobian { .. })
        ));
    }
}

#[test]
fn non_finite_input_is_an_error_not_a_nan() {
    let m = GrowthMaterial::new(
        NeoHookean::new(1.0, 1.0).unwrap(),
        PrescribedGrowth::new(|_, _| 1.0),
        EnergyConvention::PerReferenceVolume,
    );
    for bad in [f64::NAN, f64::INFINITY] {
        let mut f = Matrix3::identity();
        f[(1, 2)] = bad;
        let err = m
            .material_point(&f, &GrowthState::default(), [0.0; 3], 1.0, 1.0)
            .unwrap_err();
        assert_eq!(err, MaterialError::NonFinite { quantity: "F" });
        assert!(err.calls_for_smaller_step());
        let law = NeoHookean::new(1.0, 1.0).unwrap();
        assert!(matches!(law.stress(&f), Err(MaterialError::NonFinite { .. })));
        assert!(law.first_elasticity(&f).is_err());
    }
}
