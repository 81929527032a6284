//! Shared strategies and central finite differences for the integration tests.
//!
//! Step and tolerance: central differences with step h have truncation error
//! h²/6 · |f‴| and round-off error ≈ ε |f| / h (ε = 2.2e-16). With h = 1e-6 and every
//! quantity of order one relative to its derivative (stretches in [0.7, 1.4], ϑ in [0.5, 3],
//! moduli scaled out by measuring relative to the largest entry), the truncation part is
//! ~1e-13 and the round-off part ~1e-10, both well below the required 1e-6, which leaves
//! three orders of magnitude for the larger third derivatives of strongly compressed states.
#![allow(dead_code)]

use immergrow_material::tensor::{pair_index, Tensor4};
use immergrow_material::GrowthTensor;
use nalgebra::{Matrix3, Rotation3, Vector3};
use proptest::prelude::*;
use std::f64::consts::PI;

/// Finite-difference step (see module docs).
pub const H: f64 = 1e-6;
/// Required relative accuracy of every finite-difference comparison.
pub const FD_TOLERANCE: f64 = 1e-6;

/// A rotation from a random axis-angle vector.
pub fn rotation() -> impl Strategy<Value = Matrix3<f64>> {
    prop::array::uniform3(-PI..PI).prop_map(|a| Rotation3::from_scaled_axis(Vector3::from(a)).into_inner())
}

/// A symmetric positive definite stretch U = Q diag(s) Qᵀ with principal stretches in [lo, hi].
pub fn stretch(lo: f64, hi: f64) -> impl Strategy<Value = Matrix3<f64>> {
    (rotation(), prop::array::uniform3(lo..hi))
        .prop_map(|(q, s)| q * Matrix3::from_diagonal(&Vector3::from(s)) * q.transpose())
}

/// A unit direction.
pub fn direction() -> impl Strategy<Value = Vector3<f64>> {
    rotation().prop_map(|q| q * Vector3::new(0.0, 0.0, 1.0))
}

/// Isotropic growth with ϑ ∈ [0.5, 3].
pub fn isotropic_growth() -> impl Strategy<Value = GrowthTensor> {
    (0.5..3.0).prop_map(|t| GrowthTensor::isotropic(t).unwrap())
}

/// Fibre growth with ϑ ∈ [0.5, 3] along a random direction.
pub fn fibre_growth() -> impl Strategy<Value = GrowthTensor> {
    (0.5..3.0, direction()).prop_map(|(t, d)| GrowthTensor::transversely_isotropic(t, d).unwrap())
}

/// Orthotropic growth with ϑₐ ∈ [0.5, 3] in a random frame.
pub fn orthotropic_growth() -> impl Strategy<Value = GrowthTensor> {
    (prop::array::uniform3(0.5..3.0), rotation()).prop_map(|(t, q)| {
        GrowthTensor::orthotropic(t, [q.column(0).into(), q.column(1).into(), q.column(2).into()]).unwrap()
    })
}

/// Any of the three growth tensors.
pub fn any_growth() -> impl Strategy<Value = GrowthTensor> {
    prop_oneof![isotropic_growth(), fibre_growth(), orthotropic_growth()]
}

/// F = R U F_g: a random rotation and stretch of the grown configuration, det F > 0, so that
/// Fₑ = R U stays in a physiological range whatever ϑ is.
pub fn grown_deformation(r: &Matrix3<f64>, u: &Matrix3<f64>, growth: &GrowthTensor) -> Matrix3<f64> {
    r * u * growth.tensor()
}

/// The symmetric unit perturbation sym(E_AB) = ½ (e_A⊗e_B + e_B⊗e_A).
pub fn symmetric_unit(a: usize, b: usize) -> Matrix3<f64> {
    let mut e = Matrix3::zeros();
    e[(a, b)] += 0.5;
    e[(b, a)] += 0.5;
    e
}

/// S_AB ≈ 2 [W(C + h sym E_AB) − W(C − h sym E_AB)] / (2h): the factor 2 of S = 2 ∂W/∂C,
/// and the symmetric perturbation because W is a function of symmetric C only.
pub fn fd_stress(energy: impl Fn(&Matrix3<f64>) -> f64, c: &Matrix3<f64>) -> Matrix3<f64> {
    Matrix3::from_fn(|a, b| {
        let e = symmetric_unit(a, b) * H;
        2.0 * (energy(&(c + e)) - energy(&(c - e))) / (2.0 * H)
    })
}

/// ℂ_ABCD ≈ 2 [S(C + h sym E_CD) − S(C − h sym E_CD)]_AB / (2h).
pub fn fd_tangent(stress: impl Fn(&Matrix3<f64>) -> Matrix3<f64>, c: &Matrix3<f64>) -> Tensor4 {
    let mut t = Tensor4::zeros();
    for k in 0..3 {
        for l in 0..3 {
            let e = symmetric_unit(k, l) * H;
            let ds = (stress(&(c + e)) - stress(&(c - e))) * (2.0 / (2.0 * H));
            for i in 0..3 {
                for j in 0..3 {
                    t[(pair_index(i, j), pair_index(k, l))] = ds[(i, j)];
                }
            }
        }
    }
    t
}

/// A_iJkL ≈ [P(F + h E_kL) − P(F − h E_kL)]_iJ / (2h).
pub fn fd_first_elasticity(stress: impl Fn(&Matrix3<f64>) -> Matrix3<f64>, f: &Matrix3<f64>) -> Tensor4 {
    let mut t = Tensor4::zeros();
    for k in 0..3 {
        for l in 0..3 {
            let mut e = Matrix3::zeros();
            e[(k, l)] = H;
            let dp = (stress(&(f + e)) - stress(&(f - e))) / (2.0 * H);
            for i in 0..3 {
                for j in 0..3 {
                    t[(pair_index(i, j), pair_index(k, l))] = dp[(i, j)];
                }
            }
        }
    }
    t
}

/// max |a − b| / max |b|: the error relative to the largest entry of the exact value.
pub fn relative_error<const R: usize, const C: usize>(
    approx: &nalgebra::SMatrix<f64, R, C>,
    exact: &nalgebra::SMatrix<f64, R, C>,
) -> f64 {
    relative_error_above(approx, exact, 0.0)
}

/// max |a − b| / max(max |b|, `floor`): as [`relative_error`], for quantities that vanish at
/// some states (the stress at Fₑ = I), where `floor` is the smallest scale worth resolving.
pub fn relative_error_above<const R: usize, const C: usize>(
    approx: &nalgebra::SMatrix<f64, R, C>,
    exact: &nalgebra::SMatrix<f64, R, C>,
    floor: f64,
) -> f64 {
    (approx - exact).amax() / exact.amax().max(floor)
}
