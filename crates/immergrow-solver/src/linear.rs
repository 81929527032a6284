//! Sparse direct solution of K x = b: faer's sparse Cholesky (LLᵀ, lower triangle read),
//! with sparse LU (partial pivoting) as the fallback when K is not numerically SPD.
//! Unstabilised cut cells make K badly conditioned, so the solution is improved by up to
//! [`REFINEMENT_STEPS`] steps of iterative refinement with the same factors
//! (x ← x + K⁻¹(b − K x)), stopped when the correction no longer shrinks.

use crate::SolverError;
use faer::linalg::solvers::Solve;
use faer::sparse::SparseColMat;
use faer::{Mat, Side};

/// Maximum number of iterative-refinement steps after the first solve.
pub const REFINEMENT_STEPS: usize = 3;

/// Which factorisation solved the system.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Factorisation {
    /// Sparse Cholesky LLᵀ.
    Cholesky,
    /// Sparse LU with partial pivoting.
    Lu,
}

/// y = K x for a column-major sparse K.
pub fn matvec(k: &SparseColMat<usize, f64>, x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; k.nrows()];
    let (col_ptr, row_idx, val) = (k.col_ptr(), k.row_idx(), k.val());
    for (j, xj) in x.iter().enumerate().take(k.ncols()) {
        for p in col_ptr[j]..col_ptr[j + 1] {
            y[row_idx[p]] += val[p] * xj;
        }
    }
    y
}

fn to_mat(b: &[f64]) -> Mat<f64> {
    Mat::<f64>::from_fn(b.len(), 1, |i, _| b[i])
}

fn to_vec(x: &Mat<f64>) -> Vec<f64> {
    (0..x.nrows()).map(|i| x[(i, 0)]).collect()
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Solve with `apply` (one application of the factors) plus iterative refinement.
fn refined(k: &SparseColMat<usize, f64>, b: &[f64], apply: impl Fn(&mut Mat<f64>)) -> Option<Vec<f64>> {
    let mut x = to_mat(b);
    apply(&mut x);
    let mut x = to_vec(&x);
    if !x.iter().all(|v| v.is_finite()) {
        return None;
    }
    let mut last = f64::INFINITY;
    for _ in 0..REFINEMENT_STEPS {
        let kx = matvec(k, &x);
        let r: Vec<f64> = b.iter().zip(&kx).map(|(bi, ki)| bi - ki).collect();
        let mut d = to_mat(&r);
        apply(&mut d);
        let d = to_vec(&d);
        let size = norm(&d);
        if !size.is_finite() || size >= last {
            break;
        }
        last = size;
        for (xi, di) in x.iter_mut().zip(&d) {
            *xi += di;
        }
        if size <= 1e-15 * norm(&x) {
            break;
        }
    }
    Some(x)
}

/// Solves `k x = b` and returns x and the factorisation used. Errors if both fail or the
/// solution is not finite.
pub fn solve_direct(k: &SparseColMat<usize, f64>, b: &[f64]) -> Result<(Vec<f64>, Factorisation), SolverError> {
    if k.nrows() != b.len() || k.ncols() != b.len() {
        return Err(SolverError::Inconsistent(
            "matrix and right-hand side sizes differ".into(),
        ));
    }
    if let Ok(llt) = k.sp_cholesky(Side::Lower) {
        if let Some(x) = refined(k, b, |x| llt.solve_in_place(x.as_mut())) {
            return Ok((x, Factorisation::Cholesky));
        }
    }
    let lu = k.sp_lu().map_err(|e| SolverError::LinearSolver(format!("{e:?}")))?;
    refined(k, b, |x| lu.solve_in_place(x.as_mut()))
        .map(|x| (x, Factorisation::Lu))
        .ok_or_else(|| SolverError::LinearSolver("LU solution is not finite (singular tangent)".into()))
}
