//! Spectral condition number of a symmetric positive definite sparse matrix,
//! `κ(K) = λ_max(K) / λ_min(K)`, e.g. to show the effect of stabilisation on the tangent.
//!
//! Both extreme eigenvalues are computed as the *largest* eigenvalue of an operator by the
//! Lanczos method with full reorthogonalisation: λ_max as that of `K`, and λ_min as the
//! inverse of that of `K⁻¹`, applied with one faer sparse Cholesky factorisation `K = LLᵀ`
//! (inverse iteration accelerated by Lanczos). At Lanczos step `m` the largest Ritz value θ
//! of the tridiagonal matrix `T_m` comes with the residual `r = β_m |s_m|` (`s` the unit
//! eigenvector of `T_m`, `s_m` its last entry): ‖A y − θ y‖ = r for the Ritz vector y, so
//! there is an eigenvalue in `[θ − r, θ + r]`, and θ ≤ λ_max(A) (Ritz values interlace). The
//! iteration stops when `r ≤ tolerance · θ`, so both eigenvalues carry a relative error of at
//! most `tolerance` (unless the start vector is orthogonal to the extreme eigenvector to
//! working precision; it is a fixed pseudo-random vector). The sharper error estimate `r²/δ`
//! (δ the gap to the next Ritz value) is deliberately not used: it is too optimistic for the
//! clusters of nearly equal eigenvalues that symmetric geometries produce.
//!
//! Dofs held by constraints (rows and columns zero except a diagonal entry, as the assembler
//! writes them) are excluded by a predicate: the estimate is that of the matrix restricted
//! to the other dofs.
//!
//! Cost: per step one sparse product (λ_max) or one pair of triangular solves (λ_min), plus
//! the reorthogonalisation; memory `n · steps` doubles for the Lanczos basis.

use crate::LinalgError;
use faer::linalg::solvers::Solve;
use faer::sparse::SparseColMatRef;
use faer::{Mat, Side};

/// Stopping criteria of the Lanczos iterations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConditionOptions {
    /// Relative accuracy of each extreme eigenvalue (dimensionless, in (0, 1)).
    pub tolerance: f64,
    /// Maximum number of Lanczos steps per eigenvalue (≥ 1).
    pub max_steps: usize,
}

impl Default for ConditionOptions {
    /// `tolerance = 1e-6`, `max_steps = 300`.
    fn default() -> Self {
        Self {
            tolerance: 1e-6,
            max_steps: 300,
        }
    }
}

/// Extreme eigenvalues and condition number of a symmetric positive definite matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConditionEstimate {
    /// Largest eigenvalue (units of the matrix entries).
    pub lambda_max: f64,
    /// Smallest eigenvalue (units of the matrix entries), > 0.
    pub lambda_min: f64,
    /// `lambda_max / lambda_min` (dimensionless).
    pub condition: f64,
    /// Lanczos steps used for each of the two eigenvalues.
    pub steps: LanczosSteps,
    /// Whether both iterations met the tolerance (otherwise the values are the best estimates
    /// after `max_steps`: `lambda_max` is then a lower bound and `lambda_min` an upper bound,
    /// so `condition` is a lower bound).
    pub converged: bool,
}

/// The Lanczos steps of a [`ConditionEstimate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LanczosSteps {
    /// Steps of the iteration for λ_max (on the matrix).
    pub largest: usize,
    /// Steps of the iteration for λ_min (on the inverse, by solves).
    pub smallest: usize,
}

/// [`estimate_condition_number_with`] with the default [`ConditionOptions`].
pub fn estimate_condition_number(
    k: SparseColMatRef<'_, u32, f64>,
    skip: impl Fn(usize) -> bool,
) -> Result<ConditionEstimate, LinalgError> {
    estimate_condition_number_with(k, skip, &ConditionOptions::default())
}

/// Estimates the extreme eigenvalues and `κ = λ_max/λ_min` of the symmetric positive definite
/// matrix `k` restricted to the dofs `i` with `!skip(i)`.
///
/// `k` must be symmetric with both triangles stored (the products use all entries, the
/// Cholesky factorisation reads the lower triangle). Skipped dofs must be decoupled: every
/// off-diagonal entry in their rows and columns must be zero.
///
/// Errors if `k` is not square, has non-finite entries, couples a skipped dof, if no dof is
/// left, if the options are out of range, or (as [`LinalgError::Failed`]) if `k` is
/// not numerically positive definite: Cholesky fails or an eigenvalue estimate is not
/// positive, i.e. `k` is singular or indefinite.
pub fn estimate_condition_number_with(
    k: SparseColMatRef<'_, u32, f64>,
    skip: impl Fn(usize) -> bool,
    options: &ConditionOptions,
) -> Result<ConditionEstimate, LinalgError> {
    if !(options.tolerance > 0.0 && options.tolerance < 1.0) {
        return Err(LinalgError::InvalidParameter {
            name: "tolerance",
            reason: format!("must be in (0, 1), got {}", options.tolerance),
        });
    }
    if options.max_steps == 0 {
        return Err(LinalgError::InvalidParameter {
            name: "max_steps",
            reason: "must be at least 1".into(),
        });
    }
    let n = k.nrows();
    if k.ncols() != n {
        return Err(LinalgError::Inconsistent(format!(
            "matrix is {}×{}, a square matrix is required",
            n,
            k.ncols()
        )));
    }
    let free: Vec<bool> = (0..n).map(|i| !skip(i)).collect();
    for t in k.triplet_iter() {
        if !t.val.is_finite() {
            return Err(LinalgError::Inconsistent(format!(
                "matrix entry ({}, {}) is not finite",
                t.row, t.col
            )));
        }
        if t.row != t.col && *t.val != 0.0 && !(free[t.row] && free[t.col]) {
            return Err(LinalgError::Inconsistent(format!(
                "skipped dof is coupled by the entry ({}, {})",
                t.row, t.col
            )));
        }
    }
    let n_free = free.iter().filter(|f| **f).count();
    if n_free == 0 {
        return Err(LinalgError::Inconsistent("no dof is left to estimate".into()));
    }

    let top = largest_eigenvalue(&free, n_free, options, |x, y| {
        y.iter_mut().for_each(|v| *v = 0.0);
        for t in k.triplet_iter() {
            y[t.row] += t.val * x[t.col];
        }
    });
    if !(top.value > 0.0 && top.value.is_finite()) {
        return Err(LinalgError::Failed(format!(
            "largest eigenvalue estimate {} is not positive: the matrix is not positive definite",
            top.value
        )));
    }

    let llt = k.sp_cholesky(Side::Lower).map_err(|e| {
        LinalgError::Failed(format!(
            "Cholesky factorisation failed ({e:?}): the matrix is singular or indefinite"
        ))
    })?;
    let mut buffer = Mat::<f64>::zeros(n, 1);
    let inverse_top = largest_eigenvalue(&free, n_free, options, |x, y| {
        for (i, &xi) in x.iter().enumerate() {
            buffer[(i, 0)] = xi;
        }
        llt.solve_in_place(buffer.as_mut());
        for (i, yi) in y.iter_mut().enumerate() {
            *yi = buffer[(i, 0)];
        }
    });
    if !(inverse_top.value > 0.0 && inverse_top.value.is_finite()) {
        return Err(LinalgError::Failed(format!(
            "largest eigenvalue estimate {} of the inverse is not positive and finite: the matrix is \
             singular or indefinite",
            inverse_top.value
        )));
    }
    let lambda_min = 1.0 / inverse_top.value;
    Ok(ConditionEstimate {
        lambda_max: top.value,
        lambda_min,
        condition: top.value / lambda_min,
        steps: LanczosSteps {
            largest: top.steps,
            smallest: inverse_top.steps,
        },
        converged: top.converged && inverse_top.converged,
    })
}

/// Result of one Lanczos run.
struct Extreme {
    value: f64,
    steps: usize,
    converged: bool,
}

/// Largest eigenvalue of the symmetric operator `apply(x, y): y = A x` on the subspace of the
/// `free` entries (zero elsewhere), by Lanczos with full reorthogonalisation.
fn largest_eigenvalue(
    free: &[bool],
    n_free: usize,
    options: &ConditionOptions,
    mut apply: impl FnMut(&[f64], &mut [f64]),
) -> Extreme {
    let n = free.len();
    let max_steps = options.max_steps.min(n_free);
    let mut basis: Vec<Vec<f64>> = Vec::with_capacity(max_steps);
    let mut alpha = Vec::with_capacity(max_steps);
    let mut beta: Vec<f64> = Vec::with_capacity(max_steps);
    let mut q = start_vector(free);
    let mut w = vec![0.0; n];
    let mut theta = 0.0;
    for step in 1..=max_steps {
        apply(&q, &mut w);
        for (wi, &f) in w.iter_mut().zip(free) {
            if !f {
                *wi = 0.0;
            }
        }
        let a = dot(&q, &w);
        alpha.push(a);
        basis.push(std::mem::take(&mut q));
        // Three-term recurrence, then two passes of Gram–Schmidt against the whole basis.
        let last = basis.len() - 1;
        axpy(-a, &basis[last], &mut w);
        if let Some(&b) = beta.last() {
            axpy(-b, &basis[last - 1], &mut w);
        }
        for _ in 0..2 {
            for v in &basis {
                let c = dot(v, &w);
                axpy(-c, v, &mut w);
            }
        }
        let b = norm(&w);
        let ritz = largest_ritz_pair(&alpha, &beta);
        theta = ritz.value;
        let residual = b * ritz.last_component.abs();
        // Exact on an invariant subspace (b ≈ 0) or on the whole free space.
        let exhausted = step == n_free || b <= f64::EPSILON * theta.abs().max(f64::MIN_POSITIVE);
        if residual <= options.tolerance * theta.abs() || exhausted || !b.is_finite() {
            return Extreme {
                value: theta,
                steps: step,
                converged: b.is_finite(),
            };
        }
        beta.push(b);
        q = w.iter().map(|wi| wi / b).collect();
    }
    Extreme {
        value: theta,
        steps: max_steps,
        converged: false,
    }
}

/// A deterministic pseudo-random unit vector (xorshift), zero on the non-free entries.
fn start_vector(free: &[bool]) -> Vec<f64> {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut v: Vec<f64> = free
        .iter()
        .map(|&f| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let x = (state >> 11) as f64 / (1u64 << 53) as f64 + 0.5;
            if f {
                x
            } else {
                0.0
            }
        })
        .collect();
    let s = norm(&v);
    v.iter_mut().for_each(|x| *x /= s);
    v
}

/// The largest eigenvalue of the symmetric tridiagonal `T` (diagonal `alpha`, off-diagonal
/// `beta`, `beta.len() = alpha.len() − 1`) and the last entry of its unit eigenvector.
struct RitzPair {
    value: f64,
    last_component: f64,
}

fn largest_ritz_pair(alpha: &[f64], beta: &[f64]) -> RitzPair {
    let m = alpha.len();
    if m == 1 {
        return RitzPair {
            value: alpha[0],
            last_component: 1.0,
        };
    }
    // Gershgorin bounds of the spectrum.
    let radius = |i: usize| {
        let left = if i > 0 { beta[i - 1].abs() } else { 0.0 };
        let right = if i + 1 < m { beta[i].abs() } else { 0.0 };
        left + right
    };
    let lower = (0..m).map(|i| alpha[i] - radius(i)).fold(f64::INFINITY, f64::min);
    let upper = (0..m).map(|i| alpha[i] + radius(i)).fold(f64::NEG_INFINITY, f64::max);
    let spread = (upper - lower).max(upper.abs().max(lower.abs())).max(f64::MIN_POSITIVE);
    let (lo, hi) = (lower - 1e-3 * spread, upper + 1e-3 * spread);
    let value = bisect(alpha, beta, m, lo, hi);
    // Inverse iteration at σ = value ≥ every eigenvalue (Sturm count m there): T − σI is
    // negative definite up to round-off, so LDLᵀ without pivoting is stable.
    let d = pivots(alpha, beta, value);
    let mut y = vec![1.0; m];
    for _ in 0..3 {
        // Solve L D Lᵀ x = y, L unit lower bidiagonal with l_k = β_k / d_k.
        for k in 1..m {
            y[k] -= beta[k - 1] / d[k - 1] * y[k - 1];
        }
        y[m - 1] /= d[m - 1];
        for k in (0..m - 1).rev() {
            y[k] = y[k] / d[k] - beta[k] / d[k] * y[k + 1];
        }
        let s = norm(&y);
        if !(s.is_finite() && s > 0.0) {
            break;
        }
        y.iter_mut().for_each(|v| *v /= s);
    }
    RitzPair {
        value,
        last_component: y[m - 1],
    }
}

/// Smallest `x` in `[lo, hi]` (to round-off) with at least `count` eigenvalues of `T` below
/// `x`, i.e. the `count`-th smallest eigenvalue from above.
fn bisect(alpha: &[f64], beta: &[f64], count: usize, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if sturm_count(alpha, beta, mid) >= count {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// Pivots `d_k` of the LDLᵀ factorisation of `T − x I` (zero pivots nudged off zero).
fn pivots(alpha: &[f64], beta: &[f64], x: f64) -> Vec<f64> {
    let mut d = Vec::with_capacity(alpha.len());
    for (k, &a) in alpha.iter().enumerate() {
        let mut dk = a - x;
        if k > 0 {
            dk -= beta[k - 1] * beta[k - 1] / d[k - 1];
        }
        if dk == 0.0 {
            dk = -f64::EPSILON * (a.abs() + x.abs()).max(f64::MIN_POSITIVE);
        }
        d.push(dk);
    }
    d
}

/// Number of eigenvalues of `T` below `x` (negative pivots of `T − x I`, Sturm's theorem).
fn sturm_count(alpha: &[f64], beta: &[f64], x: f64) -> usize {
    pivots(alpha, beta, x).iter().filter(|d| **d < 0.0).count()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}
