//! Linear solvers for the Newton systems K Δu = −R, behind the [`LinearSolver`] trait.
//!
//! - [`CholeskySolver`]: faer's sparse LLᵀ (lower triangle read). The symbolic factor (fill
//!   reducing ordering, elimination tree, supernodes) is computed at the first call and
//!   reused while the pattern stays the same; the ordering is AMD or a custom permutation
//!   (the geometric nested dissection of [`crate::ordering`]).
//! - [`LuSolver`]: faer's sparse LU with partial pivoting, for indefinite or nonsymmetric K
//!   (Nitsche), symbolic part reused.
//! - [`CgSolver`]: conjugate gradients with a 3 × 3 node-block Jacobi preconditioner, for
//!   problems whose factor does not fit in memory; K must be SPD.
//! - [`AutoSolver`]: Cholesky with nested dissection; symmetric indefinite LBLᵀ on the same
//!   symbolic factor when Cholesky finds K not SPD, LU if that fails;
//!   CG when the Cholesky factor would exceed a memory budget.
//!
//! Direct solutions are improved by up to [`REFINEMENT_STEPS`] steps of iterative
//! refinement with the same factors (x ← x + K⁻¹(b − K x)), stopped when the correction no
//! longer shrinks: unstabilised small cut cells make K badly conditioned.

use crate::LinalgError;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::perm::Perm;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, IntranodeLbltRef, LltRef, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, NumericLu, SymbolicLu};
use faer::sparse::SparseColMatRef;
use faer::{Conj, MatMut, Side};

/// Maximum number of iterative-refinement steps after the first solve.
pub const REFINEMENT_STEPS: usize = 3;

/// Which method solved a system.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Factorisation {
    /// Sparse Cholesky LLᵀ.
    Cholesky,
    /// Sparse symmetric indefinite LBLᵀ (Bunch–Kaufman pivoting inside supernodes) on the
    /// Cholesky symbolic factor.
    Lblt,
    /// Sparse LU with partial pivoting.
    Lu,
    /// Preconditioned conjugate gradients.
    Cg,
    /// Conjugate gradients preconditioned with the Cholesky factor of an earlier tangent
    /// (see [`AutoSolver::reuse_factor`]).
    ReusedCholesky,
    /// Conjugate gradients preconditioned with a single-precision Cholesky factor of K
    /// (see [`FactorPrecision::Single`]).
    SingleCholesky,
    /// A solver outside this crate (PETSc, through immergrow-petsc).
    External,
}

impl Factorisation {
    /// Lower-case name (`cholesky`, `lu`, `cg`).
    pub fn name(self) -> &'static str {
        match self {
            Factorisation::Cholesky => "cholesky",
            Factorisation::Lblt => "lblt",
            Factorisation::Lu => "lu",
            Factorisation::Cg => "cg",
            Factorisation::ReusedCholesky => "reused_cholesky",
            Factorisation::SingleCholesky => "single_cholesky",
            Factorisation::External => "external",
        }
    }
}

/// The outcome of one linear solve.
#[derive(Debug, Clone)]
pub struct LinearSolution {
    /// The solution x.
    pub x: Vec<f64>,
    /// The method used.
    pub method: Factorisation,
    /// Refinement steps (direct) or CG iterations.
    pub iterations: usize,
}

/// A solver of K x = b for a sequence of matrices with one sparsity pattern (the Newton
/// iterations of a problem). Implementations may keep symbolic work between calls; call
/// [`LinearSolver::reset`] when the pattern changes.
pub trait LinearSolver: Send {
    /// Short name (`cholesky`, `lu`, `cg`, `auto`).
    fn name(&self) -> &'static str;
    /// Solves `k x = b`.
    fn solve(&mut self, k: SparseColMatRef<'_, u32, f64>, b: &[f64]) -> Result<LinearSolution, LinalgError>;
    /// Forgets cached symbolic work.
    fn reset(&mut self) {}
    /// Forgets what earlier solves left for later ones (a kept factor, a reused
    /// preconditioner, a method chosen after failures), keeping the symbolic analysis of the
    /// pattern: the next solve depends on its matrix alone. Newton calls it after every
    /// converged load step, where a run may be continued from a checkpoint, so that the
    /// continued run takes the same path bit for bit. Stateless solvers need nothing.
    fn restart(&mut self) {}
    /// An inexact-Newton forcing term η for the next [`LinearSolver::solve`] only: a solver
    /// that iterates may stop once ‖b − K x‖ ≤ η ‖b‖. Implementations clamp η to
    /// [[`REUSE_TOLERANCE`], [`MAX_FORCING`]], so it only loosens their own tolerance up to
    /// [`MAX_FORCING`] and never tightens it; direct solvers ignore it (the default).
    fn set_forcing(&mut self, _eta: f64) {}
}

/// The loosest forcing term [`LinearSolver::set_forcing`] accepts.
pub const MAX_FORCING: f64 = 1e-4;

/// Tasks faer splits the dense kernels of a factorisation and its solves into, whatever the
/// number of threads: the order of the floating-point sums then does not depend on the
/// thread count, and factors and solutions are bitwise the same on 1 thread or many (with
/// faer's default, one task per thread, they differed in the last digits). Eight tasks keep
/// up to eight cores busy.
pub const FACTOR_TASKS: usize = 8;

/// faer's parallelism for factorisations and triangular solves: [`FACTOR_TASKS`] tasks on
/// the current rayon pool.
fn factor_parallelism() -> faer::Par {
    faer::Par::rayon(FACTOR_TASKS)
}

/// η clamped to [[`REUSE_TOLERANCE`], [`MAX_FORCING`]] (NaN gives the tight end).
fn clamp_forcing(eta: f64) -> f64 {
    if eta.is_nan() {
        REUSE_TOLERANCE
    } else {
        eta.clamp(REUSE_TOLERANCE, MAX_FORCING)
    }
}

/// y = K x for a column-major sparse K.
pub fn matvec(k: SparseColMatRef<'_, u32, f64>, x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; k.nrows()];
    let (col_ptr, row_idx, val) = (k.symbolic().col_ptr(), k.symbolic().row_idx(), k.val());
    for (j, xj) in x.iter().enumerate().take(k.ncols()) {
        for p in col_ptr[j] as usize..col_ptr[j + 1] as usize {
            y[row_idx[p] as usize] += val[p] * xj;
        }
    }
    y
}

fn check_sizes(k: SparseColMatRef<'_, u32, f64>, b: &[f64]) -> Result<(), LinalgError> {
    if k.nrows() != b.len() || k.ncols() != b.len() {
        return Err(LinalgError::Inconsistent(format!(
            "matrix is {}×{} but the right-hand side has {} entries",
            k.nrows(),
            k.ncols(),
            b.len()
        )));
    }
    Ok(())
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Solve with `apply` (one application of the factors, in place on an n × 1 view of the
/// vector) plus iterative refinement.
fn refined(
    k: SparseColMatRef<'_, u32, f64>,
    b: &[f64],
    mut apply: impl FnMut(MatMut<'_, f64>),
) -> Option<(Vec<f64>, usize)> {
    let mut apply = |v: &mut [f64]| {
        let n = v.len();
        apply(MatMut::from_column_major_slice_mut(v, n, 1));
    };
    let mut x = b.to_vec();
    apply(&mut x);
    if !x.iter().all(|v| v.is_finite()) {
        return None;
    }
    let mut last = f64::INFINITY;
    let mut steps = 0;
    for _ in 0..REFINEMENT_STEPS {
        let kx = matvec(k, &x);
        let mut d: Vec<f64> = b.iter().zip(&kx).map(|(bi, ki)| bi - ki).collect();
        apply(&mut d);
        let size = norm(&d);
        if !size.is_finite() || size >= last {
            break;
        }
        last = size;
        steps += 1;
        for (xi, di) in x.iter_mut().zip(&d) {
            *xi += di;
        }
        if size <= 1e-15 * norm(&x) {
            break;
        }
    }
    Some((x, steps))
}

/// The iteration from which [`preconditioned_cg`] extrapolates its mean contraction.
const RATE_CHECK_FROM: usize = 3;

/// Conjugate gradients for `k x = b` from x = 0 with the preconditioner `precondition` (in
/// place, z ← M⁻¹ z), stopped on the true residual ‖b − K x‖ ≤ `tolerance` ‖b‖. `None` on
/// non-positive curvature, without convergence in `max_iterations`, or as soon as (from
/// iteration [`RATE_CHECK_FROM`]) the mean contraction ρ = (‖rᵢ‖/‖b‖)^{1/i} so far gives
/// ρ^max_iterations > `tolerance` (the kept factor is too far from K to pay); otherwise x and
/// the iterations.
fn preconditioned_cg(
    k: SparseColMatRef<'_, u32, f64>,
    b: &[f64],
    max_iterations: usize,
    tolerance: f64,
    mut precondition: impl FnMut(&mut [f64]),
) -> Option<(Vec<f64>, usize)> {
    let start = norm(b);
    let target = tolerance * start;
    let mut x = vec![0.0; b.len()];
    let mut r = b.to_vec();
    if start <= target {
        return Some((x, 0));
    }
    let mut z = r.clone();
    precondition(&mut z);
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    for iteration in 1..=max_iterations {
        let kp = matvec(k, &p);
        let curvature = dot(&p, &kp);
        if curvature.is_nan() || curvature <= 0.0 || !rz.is_finite() {
            return None;
        }
        let alpha = rz / curvature;
        for ((xi, ri), (pi, kpi)) in x.iter_mut().zip(r.iter_mut()).zip(p.iter().zip(&kp)) {
            *xi += alpha * pi;
            *ri -= alpha * kpi;
        }
        let residual = norm(&r);
        if residual <= target {
            // Confirm on the true residual (the recursive one drifts).
            let kx = matvec(k, &x);
            let true_residual: Vec<f64> = b.iter().zip(&kx).map(|(bi, ki)| bi - ki).collect();
            if norm(&true_residual) <= target {
                return Some((x, iteration));
            }
            r = true_residual;
        } else if iteration >= RATE_CHECK_FROM {
            // The mean contraction so far, extrapolated: give up early (the caller factors
            // afresh) when it would not reach the target within `max_iterations`.
            let contraction = (residual / start).powf(1.0 / iteration as f64);
            if contraction >= 1.0 || start * contraction.powi(max_iterations as i32) > target {
                return None;
            }
        }
        z.copy_from_slice(&r);
        precondition(&mut z);
        let rz_next = dot(&r, &z);
        let beta = rz_next / rz;
        rz = rz_next;
        for (pi, zi) in p.iter_mut().zip(&z) {
            *pi = zi + beta * *pi;
        }
    }
    None
}

/// What a single-precision factorisation gave.
enum SingleOutcome {
    /// Solved to [`REUSE_TOLERANCE`].
    Solved(LinearSolution),
    /// The f32 factorisation met a non-positive pivot: K is taken as not SPD.
    NotPositive,
    /// The factor exists but CG did not converge with it (K too ill-conditioned for f32).
    Slow,
}

/// Which Cholesky factor a [`CholeskySolver`] holds from its last factorisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum KeptFactor {
    None,
    Double,
    Single,
}

/// The precision of the Cholesky factor (`[solver] factor_precision`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum FactorPrecision {
    /// f64 values; the solve is refined iteratively. Default.
    #[default]
    Double,
    /// f32 values (half the memory of the factor, faster to compute), used as the
    /// preconditioner of CG in f64 to the same 1e-12 relative residual; falls back to f64
    /// when CG does not converge in [`SINGLE_ITERATIONS`].
    Single,
}

/// The fill-reducing ordering of a [`CholeskySolver`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Ordering {
    /// faer's approximate minimum degree.
    Amd,
    /// A permutation `perm[new] = old` (for instance [`crate::ordering::nested_dissection`]).
    Custom(Vec<usize>),
}

/// Sparse Cholesky with a cached symbolic factor (see the module documentation).
#[derive(Debug)]
pub struct CholeskySolver {
    ordering: Ordering,
    symbolic: Option<SymbolicCholesky<u32>>,
    values: Vec<f64>,
    /// The f32 factor values (with [`FactorPrecision::Single`]).
    single: Vec<f32>,
    /// Which factor the last factorisation left.
    kept: KeptFactor,
    /// The precision of new factors.
    pub precision: FactorPrecision,
    /// The relative residual of the next CG solve with a factor ([`LinearSolver::set_forcing`]).
    forcing: f64,
}

impl CholeskySolver {
    /// A solver with the given ordering.
    pub fn new(ordering: Ordering) -> Self {
        Self {
            ordering,
            symbolic: None,
            values: Vec::new(),
            single: Vec::new(),
            kept: KeptFactor::None,
            precision: FactorPrecision::Double,
            forcing: REUSE_TOLERANCE,
        }
    }

    /// Computes (or returns the cached) symbolic factor for the pattern of `k`.
    pub fn symbolic(&mut self, k: SparseColMatRef<'_, u32, f64>) -> Result<&SymbolicCholesky<u32>, LinalgError> {
        let stale = self.symbolic.as_ref().is_some_and(|s| s.nrows() != k.nrows());
        if self.symbolic.is_none() || stale {
            let n = k.nrows();
            let symbolic = match &self.ordering {
                Ordering::Amd => factorize_symbolic_cholesky(
                    k.symbolic(),
                    Side::Lower,
                    SymmetricOrdering::Amd,
                    CholeskySymbolicParams::default(),
                ),
                Ordering::Custom(perm) => {
                    if perm.len() != n {
                        return Err(LinalgError::Inconsistent(format!(
                            "ordering has {} entries, the matrix {} rows",
                            perm.len(),
                            n
                        )));
                    }
                    // n fits u32: the matrix has u32 indices.
                    let mut inverse = vec![u32::MAX; n];
                    for (new, &old) in perm.iter().enumerate() {
                        if old >= n || inverse[old] != u32::MAX {
                            return Err(LinalgError::Inconsistent("ordering is not a permutation".into()));
                        }
                        inverse[old] = new as u32;
                    }
                    let forward: Box<[u32]> = perm.iter().map(|&old| old as u32).collect();
                    let p = Perm::new_checked(forward, inverse.into_boxed_slice(), n);
                    factorize_symbolic_cholesky(
                        k.symbolic(),
                        Side::Lower,
                        SymmetricOrdering::Custom(p.as_ref()),
                        CholeskySymbolicParams::default(),
                    )
                }
            }
            .map_err(|e| LinalgError::Failed(format!("symbolic Cholesky: {e:?}")))?;
            self.symbolic = Some(symbolic);
        }
        Ok(self.symbolic.as_ref().expect("just computed"))
    }

    /// Number of stored values of the factor L (computes the symbolic factor if needed).
    pub fn factor_nnz(&mut self, k: SparseColMatRef<'_, u32, f64>) -> Result<usize, LinalgError> {
        Ok(self.symbolic(k)?.len_val())
    }

    /// Factors and solves; `Ok(None)` when K is not numerically SPD.
    fn try_solve(
        &mut self,
        k: SparseColMatRef<'_, u32, f64>,
        b: &[f64],
    ) -> Result<Option<LinearSolution>, LinalgError> {
        check_sizes(k, b)?;
        if self.precision == FactorPrecision::Single {
            match self.try_solve_single(k, b)? {
                SingleOutcome::Solved(x) => return Ok(Some(x)),
                SingleOutcome::NotPositive => {
                    // A non-positive pivot in f32 of K/max|K| is, but for a K within f32
                    // round-off of singular, a non-positive pivot in f64 too: LBLᵀ rather
                    // than a second failed factorisation.
                    log::debug!("single-precision Cholesky met a non-positive pivot: K taken as not SPD");
                    self.single = Vec::new();
                    return Ok(None);
                }
                SingleOutcome::Slow => {
                    log::debug!("single-precision Cholesky did not serve: factoring in double precision");
                    self.single = Vec::new();
                }
            }
        }
        self.symbolic(k)?;
        let symbolic = self.symbolic.as_ref().expect("computed above");
        let par = factor_parallelism();
        self.values.resize(symbolic.len_val(), 0.0);
        let mut buffer = MemBuffer::try_new(symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()))
            .map_err(|_| LinalgError::Failed("out of memory for the Cholesky workspace".into()))?;
        let factor = symbolic.factorize_numeric_llt::<f64>(
            &mut self.values,
            k,
            Side::Lower,
            Default::default(),
            par,
            MemStack::new(&mut buffer),
            Default::default(),
        );
        let Ok(llt) = factor else {
            self.kept = KeptFactor::None;
            return Ok(None);
        };
        self.kept = KeptFactor::Double;
        let mut solve_buffer = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, par));
        let apply = |m: MatMut<'_, f64>| {
            LltRef::<'_, u32, f64>::solve_in_place_with_conj(&llt, Conj::No, m, par, MemStack::new(&mut solve_buffer));
        };
        Ok(refined(k, b, apply).map(|(x, iterations)| LinearSolution {
            x,
            method: Factorisation::Cholesky,
            iterations,
        }))
    }
}

impl CholeskySolver {
    /// Solves `k x = b` by conjugate gradients preconditioned with the factor kept from the
    /// last successful [`LinearSolver::solve`] (of an earlier, nearby K, or of K itself in
    /// single precision), to the true residual ‖b − K x‖ ≤ `tolerance` ‖b‖ within
    /// `max_iterations`. `Ok(None)` when there is no factor, CG meets a direction of
    /// non-positive curvature (K not SPD) or does not reach the tolerance: the caller factors
    /// K instead.
    pub fn solve_with_kept_factor(
        &mut self,
        k: SparseColMatRef<'_, u32, f64>,
        b: &[f64],
        max_iterations: usize,
        tolerance: f64,
    ) -> Result<Option<LinearSolution>, LinalgError> {
        check_sizes(k, b)?;
        let stale = self.symbolic.as_ref().is_none_or(|s| s.nrows() != k.nrows());
        if self.kept == KeptFactor::None || stale {
            return Ok(None);
        }
        let symbolic = self.symbolic.as_ref().expect("checked above");
        let par = factor_parallelism();
        let x = match self.kept {
            KeptFactor::Double => {
                let llt = LltRef::<'_, u32, f64>::new(symbolic, &self.values);
                let mut buffer = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, par));
                preconditioned_cg(k, b, max_iterations, tolerance, |v: &mut [f64]| {
                    let n = v.len();
                    llt.solve_in_place_with_conj(
                        Conj::No,
                        MatMut::from_column_major_slice_mut(v, n, 1),
                        par,
                        MemStack::new(&mut buffer),
                    );
                })
            }
            KeptFactor::Single => {
                let llt = LltRef::<'_, u32, f32>::new(symbolic, &self.single);
                let mut buffer = MemBuffer::new(symbolic.solve_in_place_scratch::<f32>(1, par));
                let mut v32 = vec![0.0f32; b.len()];
                preconditioned_cg(k, b, max_iterations, tolerance, |v: &mut [f64]| {
                    // Scaled to unit size, so that f32 neither overflows nor underflows.
                    let size = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                    if size == 0.0 || !size.is_finite() {
                        return;
                    }
                    for (a, x) in v32.iter_mut().zip(v.iter()) {
                        *a = (x / size) as f32;
                    }
                    let n = v32.len();
                    llt.solve_in_place_with_conj(
                        Conj::No,
                        MatMut::from_column_major_slice_mut(&mut v32, n, 1),
                        par,
                        MemStack::new(&mut buffer),
                    );
                    for (x, a) in v.iter_mut().zip(&v32) {
                        *x = f64::from(*a) * size;
                    }
                })
            }
            KeptFactor::None => None,
        };
        Ok(x.map(|(x, iterations)| LinearSolution {
            x,
            method: Factorisation::ReusedCholesky,
            iterations,
        }))
    }

    /// Factors K in single precision (f32 values: half the factor's memory) and solves by CG
    /// in double precision preconditioned with it. [`SingleOutcome::NotPositive`] when the f32
    /// factorisation meets a non-positive pivot (the caller treats K as not SPD),
    /// [`SingleOutcome::Slow`] when CG does not reach [`REUSE_TOLERANCE`] in
    /// [`SINGLE_ITERATIONS`] (K too ill-conditioned for f32: the caller factors in double
    /// precision).
    fn try_solve_single(&mut self, k: SparseColMatRef<'_, u32, f64>, b: &[f64]) -> Result<SingleOutcome, LinalgError> {
        self.symbolic(k)?;
        let symbolic = self.symbolic.as_ref().expect("computed above");
        let par = factor_parallelism();
        // Values scaled by the largest entry, so that f32 holds them whatever the units; the
        // factor is then of K / size, a scaling CG absorbs.
        let size = k.val().iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if !(size.is_finite() && size > 0.0) {
            return Ok(SingleOutcome::Slow);
        }
        let values32: Vec<f32> = k.val().iter().map(|v| (v / size) as f32).collect();
        let k32 = SparseColMatRef::new(k.symbolic(), &values32);
        // A double factor left by an earlier fallback is dropped before the single one is
        // allocated, so that the two are never held at once.
        self.values = Vec::new();
        self.kept = KeptFactor::None;
        self.single.resize(symbolic.len_val(), 0.0);
        log::debug!(
            "f32 LLT scratch {} bytes, solve scratch {} bytes",
            symbolic
                .factorize_numeric_llt_scratch::<f32>(par, Default::default())
                .size_bytes(),
            symbolic.solve_in_place_scratch::<f32>(1, par).size_bytes()
        );
        let mut buffer = MemBuffer::try_new(symbolic.factorize_numeric_llt_scratch::<f32>(par, Default::default()))
            .map_err(|_| LinalgError::Failed("out of memory for the Cholesky workspace".into()))?;
        let factor = symbolic.factorize_numeric_llt::<f32>(
            &mut self.single,
            k32,
            Side::Lower,
            Default::default(),
            par,
            MemStack::new(&mut buffer),
            Default::default(),
        );
        let failed = factor.is_err();
        drop(values32);
        if failed {
            self.kept = KeptFactor::None;
            return Ok(SingleOutcome::NotPositive);
        }
        self.kept = KeptFactor::Single;
        let solution = self.solve_with_kept_factor(k, b, SINGLE_ITERATIONS, self.forcing)?;
        Ok(match solution {
            Some(s) => SingleOutcome::Solved(LinearSolution {
                method: Factorisation::SingleCholesky,
                ..s
            }),
            None => SingleOutcome::Slow,
        })
    }

    /// Factors K = P L B Lᵀ Pᵀ (symmetric indefinite, the same symbolic factor) and solves;
    /// `Ok(None)` when the solution is not finite (singular K).
    pub fn solve_indefinite(
        &mut self,
        k: SparseColMatRef<'_, u32, f64>,
        b: &[f64],
    ) -> Result<Option<LinearSolution>, LinalgError> {
        check_sizes(k, b)?;
        self.symbolic(k)?;
        let symbolic = self.symbolic.as_ref().expect("computed above");
        let n = k.nrows();
        let par = factor_parallelism();
        self.values.resize(symbolic.len_val(), 0.0);
        self.kept = KeptFactor::None;
        let mut subdiag = vec![0.0; n];
        let mut forward = vec![0u32; n];
        let mut inverse = vec![0u32; n];
        let mut buffer =
            MemBuffer::try_new(symbolic.factorize_numeric_intranode_lblt_scratch::<f64>(par, Default::default()))
                .map_err(|_| LinalgError::Failed("out of memory for the LBLᵀ workspace".into()))?;
        let lblt = symbolic.factorize_numeric_intranode_lblt::<f64>(
            &mut self.values,
            &mut subdiag,
            &mut forward,
            &mut inverse,
            k,
            Side::Lower,
            par,
            MemStack::new(&mut buffer),
            Default::default(),
        );
        let mut solve_buffer = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, par));
        let apply = |m: MatMut<'_, f64>| {
            IntranodeLbltRef::<'_, u32, f64>::solve_in_place_with_conj(
                &lblt,
                Conj::No,
                m,
                par,
                MemStack::new(&mut solve_buffer),
            );
        };
        Ok(refined(k, b, apply).map(|(x, iterations)| LinearSolution {
            x,
            method: Factorisation::Lblt,
            iterations,
        }))
    }
}

impl LinearSolver for CholeskySolver {
    fn name(&self) -> &'static str {
        "cholesky"
    }
    fn solve(&mut self, k: SparseColMatRef<'_, u32, f64>, b: &[f64]) -> Result<LinearSolution, LinalgError> {
        let solved = self.try_solve(k, b);
        self.forcing = REUSE_TOLERANCE;
        solved?.ok_or_else(|| {
            LinalgError::Failed("Cholesky failed: the tangent is not symmetric positive definite".into())
        })
    }
    fn reset(&mut self) {
        self.symbolic = None;
        self.kept = KeptFactor::None;
    }
    fn restart(&mut self) {
        self.kept = KeptFactor::None;
    }
    /// Applies to the CG iterations with a single-precision factor; a double factor is
    /// used as a direct solve.
    fn set_forcing(&mut self, eta: f64) {
        self.forcing = clamp_forcing(eta);
    }
}

/// Sparse LU with partial pivoting, symbolic part reused.
#[derive(Debug, Default)]
pub struct LuSolver {
    symbolic: Option<SymbolicLu<u32>>,
}

impl LinearSolver for LuSolver {
    fn name(&self) -> &'static str {
        "lu"
    }
    fn solve(&mut self, k: SparseColMatRef<'_, u32, f64>, b: &[f64]) -> Result<LinearSolution, LinalgError> {
        check_sizes(k, b)?;
        if self.symbolic.is_none() {
            self.symbolic = Some(
                factorize_symbolic_lu(k.symbolic(), Default::default())
                    .map_err(|e| LinalgError::Failed(format!("symbolic LU: {e:?}")))?,
            );
        }
        let symbolic = self.symbolic.as_ref().expect("computed above");
        let par = factor_parallelism();
        let mut numeric = NumericLu::new();
        let mut buffer = MemBuffer::try_new(symbolic.factorize_numeric_lu_scratch::<f64>(par, Default::default()))
            .map_err(|_| LinalgError::Failed("out of memory for the LU workspace".into()))?;
        let lu = symbolic
            .factorize_numeric_lu(&mut numeric, k, par, MemStack::new(&mut buffer), Default::default())
            .map_err(|e| LinalgError::Failed(format!("LU: {e:?}")))?;
        let mut solve_buffer = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, par));
        let apply =
            |m: MatMut<'_, f64>| lu.solve_in_place_with_conj(Conj::No, m, par, MemStack::new(&mut solve_buffer));
        refined(k, b, apply)
            .map(|(x, iterations)| LinearSolution {
                x,
                method: Factorisation::Lu,
                iterations,
            })
            .ok_or_else(|| LinalgError::Failed("LU solution is not finite (singular tangent)".into()))
    }
    fn reset(&mut self) {
        self.symbolic = None;
    }
}

/// Conjugate gradients with a 3 × 3 node-block Jacobi preconditioner.
///
/// Stops when ‖b − K x‖₂ ≤ `relative_tolerance` ‖b‖₂; fails after `max_iterations`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CgSolver {
    /// Relative residual tolerance.
    pub relative_tolerance: f64,
    /// Iteration limit.
    pub max_iterations: usize,
}

impl Default for CgSolver {
    fn default() -> Self {
        Self {
            relative_tolerance: 1e-12,
            max_iterations: 20_000,
        }
    }
}

/// Inverses of the 3 × 3 diagonal blocks of K (node blocks), row-major.
fn block_jacobi(k: SparseColMatRef<'_, u32, f64>) -> Result<Vec<[f64; 9]>, LinalgError> {
    let n = k.nrows();
    if n % 3 != 0 {
        return Err(LinalgError::Inconsistent("block Jacobi needs 3 dofs per node".into()));
    }
    let mut blocks = vec![[0.0; 9]; n / 3];
    let (col_ptr, row_idx, val) = (k.symbolic().col_ptr(), k.symbolic().row_idx(), k.val());
    for j in 0..n {
        for p in col_ptr[j] as usize..col_ptr[j + 1] as usize {
            let i = row_idx[p] as usize;
            if i / 3 == j / 3 {
                blocks[j / 3][3 * (i % 3) + j % 3] = val[p];
            }
        }
    }
    for (node, b) in blocks.iter_mut().enumerate() {
        let m = nalgebra::Matrix3::from_row_slice(b.as_slice());
        let inv = m.try_inverse().ok_or_else(|| {
            LinalgError::Failed(format!(
                "block Jacobi: the diagonal block of node rank {node} is singular"
            ))
        })?;
        for r in 0..3 {
            for c in 0..3 {
                b[3 * r + c] = inv[(r, c)];
            }
        }
    }
    Ok(blocks)
}

impl LinearSolver for CgSolver {
    fn name(&self) -> &'static str {
        "cg"
    }
    fn solve(&mut self, k: SparseColMatRef<'_, u32, f64>, b: &[f64]) -> Result<LinearSolution, LinalgError> {
        check_sizes(k, b)?;
        let blocks = block_jacobi(k)?;
        let precondition = |r: &[f64]| -> Vec<f64> {
            let mut z = vec![0.0; r.len()];
            for (node, m) in blocks.iter().enumerate() {
                for i in 0..3 {
                    z[3 * node + i] = (0..3).map(|j| m[3 * i + j] * r[3 * node + j]).sum();
                }
            }
            z
        };
        let b_norm = norm(b);
        let mut x = vec![0.0; b.len()];
        if b_norm == 0.0 {
            return Ok(LinearSolution {
                x,
                method: Factorisation::Cg,
                iterations: 0,
            });
        }
        let mut r = b.to_vec();
        let mut z = precondition(&r);
        let mut p = z.clone();
        let mut rz = dot(&r, &z);
        for iteration in 1..=self.max_iterations {
            let kp = matvec(k, &p);
            let pkp = dot(&p, &kp);
            if pkp.is_nan() || pkp <= 0.0 {
                return Err(LinalgError::Failed(format!(
                    "CG breakdown at iteration {iteration}: the tangent is not positive definite"
                )));
            }
            let alpha = rz / pkp;
            for i in 0..x.len() {
                x[i] += alpha * p[i];
                r[i] -= alpha * kp[i];
            }
            if norm(&r) <= self.relative_tolerance * b_norm {
                return Ok(LinearSolution {
                    x,
                    method: Factorisation::Cg,
                    iterations: iteration,
                });
            }
            z = precondition(&r);
            let rz_next = dot(&r, &z);
            let beta = rz_next / rz;
            rz = rz_next;
            for i in 0..p.len() {
                p[i] = z[i] + beta * p[i];
            }
        }
        Err(LinalgError::Failed(format!(
            "CG did not reach the relative residual {:e} in {} iterations",
            self.relative_tolerance, self.max_iterations
        )))
    }
}

/// The default: Cholesky (with the given ordering); LBLᵀ (then LU) for a system whose K is found not SPD
/// (growth puts the body under compression, and the geometric stiffness can make the first
/// tangents of a load step indefinite), and LU for good after [`MAX_CHOLESKY_FAILURES`]
/// consecutive failures; CG when the Cholesky factor would need more than `memory_budget` bytes.
#[derive(Debug)]
pub struct AutoSolver {
    cholesky: CholeskySolver,
    lu: LuSolver,
    cg: CgSolver,
    /// Bytes the Cholesky factor may use before CG is chosen instead.
    pub memory_budget: usize,
    /// Keep the Cholesky factor between calls and first try CG preconditioned with it (at
    /// most [`REUSE_ITERATIONS`] iterations to [`REUSE_TOLERANCE`]); factor only when that
    /// fails. Newton's tangents change little from one iteration to the next, so the kept
    /// factor is an almost exact preconditioner and most solves skip the factorisation.
    pub reuse_factor: bool,
    choice: Option<Factorisation>,
    cholesky_failures: usize,
}

/// Most CG iterations with a kept factor before [`AutoSolver`] factors afresh.
pub const REUSE_ITERATIONS: usize = 12;

/// Relative true residual ‖b − K x‖/‖b‖ that CG with a kept factor must reach: far below
/// what Newton needs for its quadratic convergence (an inexact Newton forcing term).
pub const REUSE_TOLERANCE: f64 = 1e-12;

/// Most CG iterations preconditioned with a fresh single-precision factor before the
/// system is factored in double precision.
pub const SINGLE_ITERATIONS: usize = 30;

/// Consecutive Cholesky failures after which [`AutoSolver`] stays with LU.
pub const MAX_CHOLESKY_FAILURES: usize = 3;

impl AutoSolver {
    /// An automatic solver with the Cholesky ordering `ordering` and a memory budget of
    /// 8 GiB for the factor.
    pub fn new(ordering: Ordering) -> Self {
        Self {
            cholesky: CholeskySolver::new(ordering),
            lu: LuSolver::default(),
            cg: CgSolver::default(),
            memory_budget: 8 << 30,
            reuse_factor: false,
            choice: None,
            cholesky_failures: 0,
        }
    }

    /// Whether [`AutoSolver::recommended`] keeps the factor between Newton systems (the
    /// scene's `[solver] reuse_factor` default): the same Newton path with about half the
    /// factorisations on the growing sphere (docs/benchmarks.md).
    pub const RECOMMENDED_REUSE_FACTOR: bool = true;

    /// The factor precision of [`AutoSolver::recommended`] (the scene's
    /// `[solver] factor_precision` default): an f32 factor preconditioning CG in f64 to the
    /// same 1e-12 residual, faster and half the memory (docs/benchmarks.md).
    pub const RECOMMENDED_PRECISION: FactorPrecision = FactorPrecision::Single;

    /// The solver a simulation gets when it asks for none: [`AutoSolver::new`] with
    /// [`AutoSolver::RECOMMENDED_REUSE_FACTOR`] and [`AutoSolver::RECOMMENDED_PRECISION`],
    /// the settings of a scene that writes no `[solver]`.
    pub fn recommended(ordering: Ordering) -> Self {
        let mut solver = Self::new(ordering).with_factor_precision(Self::RECOMMENDED_PRECISION);
        solver.reuse_factor = Self::RECOMMENDED_REUSE_FACTOR;
        solver
    }

    /// Sets the precision of the Cholesky factor ([`FactorPrecision`]).
    pub fn with_factor_precision(mut self, precision: FactorPrecision) -> Self {
        self.cholesky.precision = precision;
        self
    }

    /// The method chosen so far (`None` before the first solve).
    pub fn choice(&self) -> Option<Factorisation> {
        self.choice
    }
}

impl AutoSolver {
    /// LBLᵀ, and LU when LBLᵀ gives no finite solution or leaves a residual above 1e-8 ‖b‖.
    fn indefinite(&mut self, k: SparseColMatRef<'_, u32, f64>, b: &[f64]) -> Result<LinearSolution, LinalgError> {
        if let Some(x) = self.cholesky.solve_indefinite(k, b)? {
            let r: Vec<f64> = matvec(k, &x.x).iter().zip(b).map(|(a, c)| a - c).collect();
            if norm(&r) <= 1e-8 * norm(b) {
                return Ok(x);
            }
            log::debug!("LBLᵀ residual {:.2e} of |b| = {:.2e}: LU", norm(&r), norm(b));
        }
        self.lu.solve(k, b)
    }
}

impl AutoSolver {
    /// One solve at the forcing term set for it.
    fn solve_once(&mut self, k: SparseColMatRef<'_, u32, f64>, b: &[f64]) -> Result<LinearSolution, LinalgError> {
        if self.choice.is_none() {
            let factor_nnz = self.cholesky.factor_nnz(k)?;
            log::debug!(
                "{} unknowns, {} stored entries of K, {} of the Cholesky factor L",
                k.nrows(),
                k.compute_nnz(),
                factor_nnz
            );
            let bytes = factor_nnz * std::mem::size_of::<f64>();
            self.choice = Some(if bytes > self.memory_budget {
                log::info!("Cholesky factor would need {bytes} bytes: using CG");
                Factorisation::Cg
            } else {
                Factorisation::Cholesky
            });
        }
        if self.reuse_factor && self.choice == Some(Factorisation::Cholesky) {
            if let Some(x) = self
                .cholesky
                .solve_with_kept_factor(k, b, REUSE_ITERATIONS, self.cholesky.forcing)?
            {
                log::debug!("CG with the kept Cholesky factor: {} iterations", x.iterations);
                return Ok(x);
            }
            log::debug!("CG with the kept Cholesky factor did not converge: factoring");
        }
        match self.choice {
            Some(Factorisation::Cholesky) => match self.cholesky.try_solve(k, b)? {
                Some(x) => {
                    self.cholesky_failures = 0;
                    Ok(x)
                }
                None => {
                    self.cholesky_failures += 1;
                    if self.cholesky_failures >= MAX_CHOLESKY_FAILURES {
                        log::info!("tangent not SPD {MAX_CHOLESKY_FAILURES} times in a row: LBLᵀ from now on");
                        self.choice = Some(Factorisation::Lblt);
                    } else {
                        log::debug!("tangent is not SPD: LBLᵀ for this system");
                    }
                    self.indefinite(k, b)
                }
            },
            Some(Factorisation::Lblt) => self.indefinite(k, b),
            Some(Factorisation::Lu) => self.lu.solve(k, b),
            _ => {
                let mut cg = self.cg;
                cg.relative_tolerance = cg.relative_tolerance.max(self.cholesky.forcing);
                cg.solve(k, b)
            }
        }
    }
}

impl LinearSolver for AutoSolver {
    fn name(&self) -> &'static str {
        "auto"
    }
    fn solve(&mut self, k: SparseColMatRef<'_, u32, f64>, b: &[f64]) -> Result<LinearSolution, LinalgError> {
        let solved = self.solve_once(k, b);
        self.cholesky.forcing = REUSE_TOLERANCE;
        solved
    }
    fn reset(&mut self) {
        self.cholesky.reset();
        self.lu.reset();
        self.choice = None;
    }
    fn restart(&mut self) {
        self.cholesky.restart();
        self.choice = None;
        self.cholesky_failures = 0;
    }
    /// Applies to CG with the kept or a single-precision factor, and to plain CG.
    fn set_forcing(&mut self, eta: f64) {
        self.cholesky.set_forcing(eta);
    }
}

/// Solves `k x = b` once with a fresh [`AutoSolver`] (AMD ordering).
pub fn solve_direct(k: SparseColMatRef<'_, u32, f64>, b: &[f64]) -> Result<(Vec<f64>, Factorisation), LinalgError> {
    let s = AutoSolver::new(Ordering::Amd).solve(k, b)?;
    Ok((s.x, s.method))
}
