//! Fourth-order tensors of 3-D continuum mechanics stored as 9×9 matrices, without Voigt
//! notation (no factors of 2, no reordering, minor symmetries are not assumed).
//!
//! Component `T_IJKL` lives at row [`pair_index`]`(I, J) = 3I + J` and column
//! `pair_index(K, L) = 3K + L`; the 3×3 block at rows `3I..3I+3`, columns `3K..3K+3` is
//! the matrix `(J, L) ↦ T_IJKL`. A second-order tensor `M_IJ` is flattened the same way,
//! row by row ([`flatten`]), so that the double contraction `(T : M)_IJ = T_IJKL M_KL` is
//! the matrix–vector product of the 9×9 matrix with the flattened `M`.
//!
//! The first-elasticity tangent `A_iJkL = ∂P_iJ/∂F_kL` is stored this way too, so that the
//! assembly of a finite element reads `K_ab = Σ ∇N_a,J A_iJkL ∇N_b,L` block by block.

use nalgebra::{Matrix3, SMatrix, SVector};

/// A fourth-order tensor in 3-D: `T_IJKL` at row `3I + J`, column `3K + L` (module docs).
pub type Tensor4 = SMatrix<f64, 9, 9>;

/// A second-order tensor flattened row by row: `M_IJ` at index `3I + J`.
pub type Vector9 = SVector<f64, 9>;

/// The row (or column) of the index pair (I, J) in a [`Tensor4`]: `3I + J`.
#[inline]
pub const fn pair_index(i: usize, j: usize) -> usize {
    3 * i + j
}

/// The component `T_IJKL` of a fourth-order tensor.
#[inline]
pub fn component(t: &Tensor4, i: usize, j: usize, k: usize, l: usize) -> f64 {
    t[(pair_index(i, j), pair_index(k, l))]
}

/// `M` flattened row by row: entry `3I + J` is `M_IJ`.
#[inline]
pub fn flatten(m: &Matrix3<f64>) -> Vector9 {
    Vector9::from_fn(|r, _| m[(r / 3, r % 3)])
}

/// The inverse of [`flatten`].
#[inline]
pub fn unflatten(v: &Vector9) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| v[pair_index(i, j)])
}

/// The dyadic product `(A ⊗ B)_IJKL = A_IJ B_KL`.
#[inline]
pub fn dyadic_product(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Tensor4 {
    flatten(a) * flatten(b).transpose()
}

/// The symmetrised product `(A ⊙ A)_IJKL = ½ (A_IK A_JL + A_IL A_JK)`.
///
/// With `A = Cₑ⁻¹` this is the tensor 𝕀 of docs/model.md (M7), −∂Cₑ⁻¹/∂Cₑ on symmetric tensors.
pub fn symmetric_product(a: &Matrix3<f64>) -> Tensor4 {
    Tensor4::from_fn(|r, c| {
        let (i, j, k, l) = (r / 3, r % 3, c / 3, c % 3);
        0.5 * (a[(i, k)] * a[(j, l)] + a[(i, l)] * a[(j, k)])
    })
}

/// The right double contraction `(T : M)_IJ = T_IJKL M_KL`.
#[inline]
pub fn double_contraction(t: &Tensor4, m: &Matrix3<f64>) -> Matrix3<f64> {
    unflatten(&(t * flatten(m)))
}

/// The left double contraction `(M : T)_KL = M_IJ T_IJKL`.
#[inline]
pub fn left_double_contraction(m: &Matrix3<f64>, t: &Tensor4) -> Matrix3<f64> {
    unflatten(&(t.tr_mul(&flatten(m))))
}

/// Contraction of the first and third indices with `M`: `out_iJkL = M_iA M_kC T_AJCL`.
///
/// With `M = F` this is the push-forward of ℂ in `A = δ_ik S_JL + F_iM ℂ_MJNL F_kN`
/// (docs/model.md (M10)); with `M = F_g⁻¹` it is half of the pull-back of ℂₑ.
pub fn contract_first_and_third(t: &Tensor4, m: &Matrix3<f64>) -> Tensor4 {
    // Two passes of 243 multiply–adds each instead of one of 729.
    let mut half = Tensor4::zeros();
    for col in 0..9 {
        for i in 0..3 {
            for j in 0..3 {
                half[(pair_index(i, j), col)] = (0..3).map(|a| m[(i, a)] * t[(pair_index(a, j), col)]).sum();
            }
        }
    }
    let mut out = Tensor4::zeros();
    for k in 0..3 {
        for l in 0..3 {
            let col = pair_index(k, l);
            for row in 0..9 {
                out[(row, col)] = (0..3).map(|c| m[(k, c)] * half[(row, pair_index(c, l))]).sum();
            }
        }
    }
    out
}

/// Contraction of the second and fourth indices with `M`: `out_iJkL = M_JB M_LD T_iBkD`.
///
/// With `M = F_g⁻¹` this pulls the elastic first-elasticity tangent Aₑ back to A
/// (`P = Pₑ F_g⁻ᵀ`), and is the other half of the pull-back of ℂₑ.
pub fn contract_second_and_fourth(t: &Tensor4, m: &Matrix3<f64>) -> Tensor4 {
    let mut out = Tensor4::zeros();
    for i in 0..3 {
        for k in 0..3 {
            let block = t.fixed_view::<3, 3>(3 * i, 3 * k);
            out.fixed_view_mut::<3, 3>(3 * i, 3 * k)
                .copy_from(&(m * block * m.transpose()));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn sample(seed: f64) -> Tensor4 {
        Tensor4::from_fn(|r, c| (seed * (r as f64 + 1.3) * (c as f64 + 0.7)).sin())
    }

    fn m3(seed: f64) -> Matrix3<f64> {
        Matrix3::from_fn(|i, j| (seed * (i as f64 + 2.1) + j as f64).cos())
    }

    #[test]
    fn flatten_is_row_major_and_inverts() {
        let m = m3(0.3);
        let v = flatten(&m);
        assert_eq!(v[pair_index(1, 2)], m[(1, 2)]);
        assert_eq!(unflatten(&v), m);
    }

    #[test]
    fn contractions_match_their_index_definitions() {
        let (t, m) = (sample(0.37), m3(0.8));
        let first = contract_first_and_third(&t, &m);
        let second = contract_second_and_fourth(&t, &m);
        for (i, j, k, l) in (0..81).map(|n| (n / 27, (n / 9) % 3, (n / 3) % 3, n % 3)) {
            let mut e1 = 0.0;
            let mut e2 = 0.0;
            for a in 0..3 {
                for c in 0..3 {
                    e1 += m[(i, a)] * m[(k, c)] * component(&t, a, j, c, l);
                    e2 += m[(j, a)] * m[(l, c)] * component(&t, i, a, k, c);
                }
            }
            assert_relative_eq!(component(&first, i, j, k, l), e1, epsilon = 1e-13);
            assert_relative_eq!(component(&second, i, j, k, l), e2, epsilon = 1e-13);
        }
    }

    #[test]
    fn double_contractions_sum_over_the_right_pairs() {
        let (t, m) = (sample(0.21), m3(1.7));
        let right = double_contraction(&t, &m);
        let left = left_double_contraction(&m, &t);
        for i in 0..3 {
            for j in 0..3 {
                let (mut r, mut l) = (0.0, 0.0);
                for k in 0..3 {
                    for q in 0..3 {
                        r += component(&t, i, j, k, q) * m[(k, q)];
                        l += m[(k, q)] * component(&t, k, q, i, j);
                    }
                }
                assert_relative_eq!(right[(i, j)], r, epsilon = 1e-13);
                assert_relative_eq!(left[(i, j)], l, epsilon = 1e-13);
            }
        }
    }

    #[test]
    fn symmetric_product_of_identity_is_the_symmetric_identity() {
        let s = symmetric_product(&Matrix3::identity());
        let m = m3(0.4);
        let sym = 0.5 * (m + m.transpose());
        assert_relative_eq!(double_contraction(&s, &m), sym, epsilon = 1e-15);
    }
}
