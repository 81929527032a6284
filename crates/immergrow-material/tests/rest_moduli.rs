//! The Lamé moduli read from a law's tangent at rest, which the defaults that depend on the
//! material (ghost and contact penalty scales, the dilatation chosen from λ/μ) use.

use immergrow_material::{MaterialError, NearlyIncompressibleNeoHookean, NeoHookean, RestModuli};

#[test]
fn the_tangent_at_rest_gives_the_lame_moduli() {
    // Neo-Hookean: S(I) = 0 and ℂ(I) = λ I⊗I + 2μ 𝕀 are evaluated without round-off.
    for (lambda, mu) in [(10.0, 1.0), (1000.0, 1.0), (3.0, 1.0), (10.0, 0.3), (0.5, 2.0e3)] {
        let r = RestModuli::of(&NeoHookean::new(lambda, mu).unwrap()).unwrap();
        assert_eq!((r.lambda, r.mu), (lambda, mu));
    }
    // Nearly incompressible: λ = κ − 2μ/3, to a few ulp of κ.
    for (mu, kappa) in [(1.0, 50.0), (0.7, 7.0e3)] {
        let r = RestModuli::of(&NearlyIncompressibleNeoHookean::new(mu, kappa).unwrap()).unwrap();
        assert!(
            (r.lambda - (kappa - 2.0 * mu / 3.0)).abs() <= 8.0 * f64::EPSILON * kappa,
            "{r:?}"
        );
        assert!((r.mu - mu).abs() <= 8.0 * f64::EPSILON * kappa, "{r:?}");
    }
}

/// A law with no shear stiffness at rest: no stress scale for the penalties.
#[derive(Debug)]
struct Inert;

impl immergrow_material::Hyperelastic for Inert {
    fn energy(&self, _: &nalgebra::Matrix3<f64>) -> Result<f64, MaterialError> {
        Ok(0.0)
    }
    fn stress(&self, _: &nalgebra::Matrix3<f64>) -> Result<nalgebra::Matrix3<f64>, MaterialError> {
        Ok(nalgebra::Matrix3::zeros())
    }
    fn tangent(&self, _: &nalgebra::Matrix3<f64>) -> Result<immergrow_material::Tensor4, MaterialError> {
        Ok(immergrow_material::Tensor4::zeros())
    }
    fn evaluate(&self, c: &nalgebra::Matrix3<f64>) -> Result<immergrow_material::HyperelasticResponse, MaterialError> {
        Ok(immergrow_material::HyperelasticResponse {
            energy: 0.0,
            stress: self.stress(c)?,
            tangent: self.tangent(c)?,
        })
    }
}

#[test]
fn a_law_without_shear_stiffness_is_an_error_naming_mu() {
    let e = RestModuli::of(&Inert).unwrap_err();
    assert!(e.to_string().contains("mu"), "{e}");
}
