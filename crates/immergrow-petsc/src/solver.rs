//! [`PetscSolver`]: PETSc's Krylov methods and preconditioners behind immergrow's
//! [`LinearSolver`] trait.
//!
//! Two ways to use it under `mpirun`, both with the same global b on every rank and the whole
//! solution returned to every rank:
//! - replicated ([`PetscSolver::new`]): every rank passes the same global K; each hands PETSc
//!   its own contiguous range of rows, cut at node boundaries (block size 3);
//! - distributed ([`PetscSolver::distributed`]): every rank passes its own part of K (the
//!   entries of the cells it assembled, in the global numbering; the parts sum to K) and the
//!   row ranges of all ranks. The parts are added into PETSc's matrix (`ADD_VALUES`, entries of
//!   other ranks' rows sent at assembly), preallocated from the row counts summed over ranks.
//!
//! Defaults: CG with GAMG. The near-null space holds the six rigid-body modes built from the
//! node coordinates. Convergence is on the true (unpreconditioned) residual
//! ‖b − K x‖₂ ≤ rtol ‖b‖₂.
//!
//! Inexact Newton: a forcing term η ([`LinearSolver::set_forcing`]) loosens the next solve's
//! tolerance to max(rtol, min(η, `MAX_FORCING`)).
//!
//! The preconditioner is kept across Newton iterations while the solve needs at most
//! `reuse_factor` × (iterations right after a fresh setup) + 5 iterations, both counted per
//! decade of residual reduction (solves to different tolerances compare alike). Past that, the
//! next solve sets it up afresh; when a solve with the kept preconditioner does not converge,
//! it is repeated with a fresh one. Options passed as [`PetscConfig::options`] go into PETSc's
//! options database before `KSPSetFromOptions`, so they override the defaults.

use crate::error::PetscError;
use crate::ffi::{self, PetscInt};
use crate::runtime::{check, clear_option, lock, runtime, set_option, world};
use faer::sparse::SparseColMatRef;
use immergrow_linalg::{Factorisation, LinalgError, LinearSolution, LinearSolver};
use std::ffi::CString;

/// The preconditioner (and with it the Krylov method).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Preconditioner {
    /// CG + PETSc's smoothed-aggregation AMG with the rigid-body near-null space. Default.
    #[default]
    Gamg,
    /// CG + hypre's BoomerAMG (no near-null space; systems-AMG options via `options`).
    Hypre,
    /// A direct solve: MUMPS Cholesky (`preonly`), for symmetric K.
    Mumps,
}

impl Preconditioner {
    /// Name as in the scene (`gamg`, `hypre`, `mumps`).
    pub fn name(self) -> &'static str {
        match self {
            Preconditioner::Gamg => "gamg",
            Preconditioner::Hypre => "hypre",
            Preconditioner::Mumps => "mumps",
        }
    }
}

/// Settings of a [`PetscSolver`].
#[derive(Debug, Clone, PartialEq)]
pub struct PetscConfig {
    /// Preconditioner and Krylov method.
    pub preconditioner: Preconditioner,
    /// Relative tolerance on the true residual. Default 1e-10.
    pub rtol: f64,
    /// Krylov iterations at most. Default 1000.
    pub max_iterations: usize,
    /// Reuse the preconditioner while iterations ≤ `reuse_factor` × fresh + 5 (0: set it up
    /// for every solve). Default 2.
    pub reuse_factor: f64,
    /// PETSc options (names without the leading `-`), applied last.
    pub options: Vec<(String, String)>,
}

impl Default for PetscConfig {
    fn default() -> Self {
        Self {
            preconditioner: Preconditioner::Gamg,
            rtol: 1e-10,
            max_iterations: 1000,
            reuse_factor: 2.0,
            options: Vec::new(),
        }
    }
}

/// How the matrix is filled at set-up.
enum Fill<'a> {
    /// The owned rows' CSR values (replicated K).
    Csr(&'a [f64]),
    /// This rank's part of a distributed K, with the owned rows' preallocation.
    Parts {
        d_nnz: &'a [PetscInt],
        o_nnz: &'a [PetscInt],
        k: SparseColMatRef<'a, u32, f64>,
    },
}

/// The PETSc objects of one matrix size, and the map from K's values to this rank's rows.
struct State {
    n: usize,
    start: usize,
    end: usize,
    mat: ffi::Mat,
    ksp: ffi::KSP,
    b: ffi::Vec,
    x: ffi::Vec,
    scatter: ffi::VecScatter,
    all: ffi::Vec,
    /// CSR of the owned rows: local row pointers and global columns.
    row_ptr: Vec<PetscInt>,
    cols: Vec<PetscInt>,
    /// Position in K's value array of every CSR entry.
    positions: Vec<usize>,
    /// The values of one row at a time (the CSR values are only held during set-up).
    row_values: Vec<f64>,
    /// Iterations per decade of residual reduction of the last solve after a fresh
    /// preconditioner setup.
    fresh_rate: Option<f64>,
    reuse_next: bool,
    /// GMRES + MUMPS LDLᵀ for indefinite systems (created on first need).
    fallback: ffi::KSP,
    /// Systems solved by the fallback.
    fallbacks: usize,
    /// Distributed input: the number of entries of this rank's part of K (the matrix is
    /// refilled by adding the parts; `row_ptr`, `cols` and `positions` stay empty).
    local_entries: Option<usize>,
    /// Distributed input with symmetric parts: columns are added as rows.
    symmetric_parts: bool,
    /// Of them, the last ones in a row.
    consecutive_fallbacks: usize,
    /// A PETSc call failed inside the solve: PETSc's objects may be half set up (and a
    /// collective destroy could hang if another rank did not fail), so they are left alone.
    poisoned: bool,
}

impl State {
    /// Rows `[start, end)` of an n × n system, no PETSc objects yet, nothing stored.
    fn empty(n: usize, start: usize, end: usize) -> Self {
        Self {
            n,
            start,
            end,
            mat: std::ptr::null_mut(),
            ksp: std::ptr::null_mut(),
            b: std::ptr::null_mut(),
            x: std::ptr::null_mut(),
            scatter: std::ptr::null_mut(),
            all: std::ptr::null_mut(),
            row_ptr: Vec::new(),
            cols: Vec::new(),
            positions: Vec::new(),
            row_values: Vec::new(),
            fresh_rate: None,
            reuse_next: false,
            poisoned: false,
            fallback: std::ptr::null_mut(),
            fallbacks: 0,
            consecutive_fallbacks: 0,
            local_entries: None,
            symmetric_parts: false,
        }
    }
}

/// PETSc as a [`LinearSolver`] (see the module documentation).
pub struct PetscSolver {
    config: PetscConfig,
    /// Coordinates of the nodes, one per 3 dofs (for the rigid-body modes), if given.
    coordinates: Option<Vec<[f64; 3]>>,
    state: Option<State>,
    /// This solver's options prefix (`immergrowN_`).
    prefix: String,
    /// The first row of every rank and n at the end, for distributed input.
    row_starts: Option<Vec<usize>>,
    /// Whether every rank's part of K is symmetric (then its columns are added as rows).
    symmetric_parts: bool,
    /// The forcing term of the next solve ([`LinearSolver::set_forcing`]), if set.
    forcing: Option<f64>,
    /// Krylov iterations of every solve so far.
    pub history: Vec<usize>,
}

/// Indefinite systems in a row after which a [`PetscSolver`] solves with MUMPS directly.
pub const MAX_FALLBACKS: usize = 3;

/// Numbers the solvers' options prefixes.
static SOLVERS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

// SAFETY: the raw PETSc handles are only used under the crate's global lock, so moving the
// solver between threads cannot race.
unsafe impl Send for PetscSolver {}

impl std::fmt::Debug for PetscSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PetscSolver")
            .field("config", &self.config)
            .field("n", &self.state.as_ref().map(|s| s.n))
            .finish_non_exhaustive()
    }
}

fn petsc_int(value: usize, what: &str) -> Result<PetscInt, PetscError> {
    PetscInt::try_from(value).map_err(|_| PetscError::Input(format!("{what} = {value} does not fit PetscInt")))
}

/// The most entries of a row of the CSR `row_ptr`.
fn longest_row(row_ptr: &[PetscInt]) -> usize {
    row_ptr.windows(2).map(|w| (w[1] - w[0]) as usize).max().unwrap_or(0)
}

fn c_string(s: &str) -> CString {
    CString::new(s).expect("literal without NUL")
}

impl PetscSolver {
    /// A solver with `config`, initialising PETSc if needed. `coordinates`: the position of
    /// every node (dofs 3i, 3i+1, 3i+2 belong to node i), for GAMG's rigid-body modes.
    pub fn new(config: PetscConfig, coordinates: Option<Vec<[f64; 3]>>) -> Result<Self, PetscError> {
        if !(config.rtol > 0.0 && config.rtol < 1.0) {
            return Err(PetscError::Input(format!("rtol = {} must lie in (0, 1)", config.rtol)));
        }
        if config.max_iterations == 0 {
            return Err(PetscError::Input("max_iterations must be at least 1".into()));
        }
        if !(config.reuse_factor >= 0.0 && config.reuse_factor.is_finite()) {
            return Err(PetscError::Input(format!(
                "reuse_factor = {} must be a non-negative number",
                config.reuse_factor
            )));
        }
        for (name, value) in &config.options {
            if name.is_empty() || name.starts_with('-') || name.contains(char::is_whitespace) {
                return Err(PetscError::Input(format!(
                    "option name {name:?}: give it without the leading '-' and without spaces"
                )));
            }
            if value.contains('\0') {
                return Err(PetscError::Input(format!("option {name}: value contains NUL")));
            }
        }
        runtime()?;
        let id = SOLVERS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Ok(Self {
            config,
            coordinates,
            state: None,
            prefix: format!("immergrow{id}_"),
            row_starts: None,
            symmetric_parts: false,
            forcing: None,
            history: Vec::new(),
        })
    }

    /// A solver for distributed assembly: every rank passes its own part of K to
    /// [`LinearSolver::solve`] (the parts sum to K) and the same global b. `row_starts`: the
    /// first row of every rank and n at the end (size + 1 entries, ascending, multiples of 3),
    /// the same on every rank. `symmetric`: every part is symmetric (element and face
    /// matrices of a symmetric form), so that a column can be added as a row, which PETSc's
    /// row-wise storage takes several times faster.
    pub fn distributed(
        config: PetscConfig,
        coordinates: Option<Vec<[f64; 3]>>,
        row_starts: Vec<usize>,
        symmetric: bool,
    ) -> Result<Self, PetscError> {
        let mut solver = Self::new(config, coordinates)?;
        let size = runtime()?.size;
        if row_starts.len() != size + 1
            || row_starts[0] != 0
            || row_starts.windows(2).any(|w| w[0] > w[1])
            || row_starts.iter().any(|r| r % 3 != 0)
        {
            return Err(PetscError::Input(format!(
                "row starts {row_starts:?}: {} ascending multiples of 3 from 0 expected",
                size + 1
            )));
        }
        solver.row_starts = Some(row_starts);
        solver.symmetric_parts = symmetric;
        Ok(solver)
    }

    /// Options set before the user's (which override them). GAMG's smoother stays Chebyshev
    /// on Jacobi, but its interval reaches 1.5 × the estimated largest eigenvalue instead of
    /// 1.1 ×. The default estimate is too tight for cut-cell tangents: on the benchmark's Q2
    /// projected tangent the preconditioner comes out indefinite and CG stops. Symmetric SOR
    /// (`mg_levels_ksp_type = richardson`, `mg_levels_pc_type = sor`) halves the iterations
    /// there on one rank, but meets zero pivots on coarse levels on two.
    fn default_options(&self) -> Vec<(String, String)> {
        match self.config.preconditioner {
            Preconditioner::Gamg => vec![("mg_levels_ksp_chebyshev_esteig".into(), "0,0.05,0,1.5".into())],
            _ => Vec::new(),
        }
    }

    /// The rows `[start, end)` this rank owns of an n × n system: nodes split evenly.
    pub fn owned_rows(n: usize, rank: usize, size: usize) -> (usize, usize) {
        let nodes = n / 3;
        let cut = |r: usize| 3 * (r * nodes / size);
        (cut(rank), if rank + 1 == size { n } else { cut(rank + 1) })
    }

    fn setup(&self, k: SparseColMatRef<'_, u32, f64>) -> Result<State, PetscError> {
        let n = k.nrows();
        if n == 0 || n % 3 != 0 || k.ncols() != n {
            return Err(PetscError::Input(format!(
                "K is {} × {}: a square system of 3 dofs per node is expected",
                k.nrows(),
                k.ncols()
            )));
        }
        let rt = runtime()?;
        if let Some(row_starts) = &self.row_starts {
            return self.setup_distributed(k, row_starts, rt.rank, rt.size);
        }
        let (start, end) = Self::owned_rows(n, rt.rank, rt.size);
        let n_petsc = petsc_int(n, "the number of unknowns")?;
        let local = petsc_int(end - start, "the number of local rows")?;
        // CSR of the owned rows, scanning the columns in order (so columns come sorted).
        let col_ptr = k.col_ptr();
        let row_idx = k.row_idx();
        let mut counts = vec![0usize; end - start];
        for &r in row_idx {
            let r = r as usize;
            if r >= n {
                return Err(PetscError::Input(format!("row index {r} ≥ n = {n}")));
            }
            if (start..end).contains(&r) {
                counts[r - start] += 1;
            }
        }
        let mut row_ptr = Vec::with_capacity(end - start + 1);
        row_ptr.push(0usize);
        for c in &counts {
            row_ptr.push(row_ptr.last().copied().unwrap_or(0) + c);
        }
        let nnz = *row_ptr.last().unwrap_or(&0);
        petsc_int(nnz, "the number of local entries")?;
        let mut next: Vec<usize> = row_ptr[..end - start].to_vec();
        let mut cols = vec![0 as PetscInt; nnz];
        let mut positions = vec![0usize; nnz];
        for j in 0..n {
            let column = col_ptr[j] as usize..col_ptr[j + 1] as usize;
            for (pos, &r) in row_idx.iter().enumerate().take(column.end).skip(column.start) {
                let r = r as usize;
                if (start..end).contains(&r) {
                    let slot = next[r - start];
                    cols[slot] = j as PetscInt;
                    positions[slot] = pos;
                    next[r - start] += 1;
                }
            }
        }
        let row_ptr: Vec<PetscInt> = row_ptr.iter().map(|&p| p as PetscInt).collect();
        let values: Vec<f64> = positions.iter().map(|&p| k.val()[p]).collect();
        let longest = longest_row(&row_ptr);
        let comm = world();
        let mut state = State {
            row_ptr,
            cols,
            positions,
            row_values: Vec::with_capacity(longest),
            ..State::empty(n, start, end)
        };
        // SAFETY: sizes and indices validated above; every handle is created before use and
        // destroyed in `destroy` (also when a step fails), under the lock held by the caller.
        let built = unsafe { self.create_objects(&mut state, Fill::Csr(&values), comm, local, n_petsc) };
        if let Err(e) = built {
            Self::destroy(&mut state);
            return Err(e);
        }
        Ok(state)
    }

    /// The PETSc objects for this rank's part `k` of a distributed K: the owned rows
    /// preallocated from the per-row counts of diagonal-block and off-diagonal-block entries
    /// summed over the ranks (an upper bound where parts overlap, as at slab boundaries).
    fn setup_distributed(
        &self,
        k: SparseColMatRef<'_, u32, f64>,
        row_starts: &[usize],
        rank: usize,
        size: usize,
    ) -> Result<State, PetscError> {
        let n = k.nrows();
        if row_starts.len() != size + 1 || row_starts[size] != n {
            return Err(PetscError::Input(format!(
                "row starts {row_starts:?} for {n} rows on {size} ranks"
            )));
        }
        let (start, end) = (row_starts[rank], row_starts[rank + 1]);
        let n_petsc = petsc_int(n, "the number of unknowns")?;
        let local = petsc_int(end - start, "the number of local rows")?;
        let owner = |r: usize| row_starts.partition_point(|&s| s <= r) - 1;
        let mut counts = vec![0.0; 2 * n];
        let (col_ptr, row_idx) = (k.col_ptr(), k.row_idx());
        for j in 0..n {
            for &r in &row_idx[col_ptr[j] as usize..col_ptr[j + 1] as usize] {
                let r = r as usize;
                let q = owner(r);
                let diagonal_block = (row_starts[q]..row_starts[q + 1]).contains(&j);
                counts[2 * r + usize::from(!diagonal_block)] += 1.0;
            }
        }
        crate::communicator::sum_unlocked(size, &mut counts)?;
        let owned = end - start;
        let d_nnz: Vec<PetscInt> = (start..end)
            .map(|r| (counts[2 * r] as usize).min(owned) as PetscInt)
            .collect();
        let o_nnz: Vec<PetscInt> = (start..end)
            .map(|r| (counts[2 * r + 1] as usize).min(n - owned) as PetscInt)
            .collect();
        drop(counts);
        let mut state = State {
            local_entries: Some(k.val().len()),
            symmetric_parts: self.symmetric_parts,
            ..State::empty(n, start, end)
        };
        let fill = Fill::Parts {
            d_nnz: &d_nnz,
            o_nnz: &o_nnz,
            k,
        };
        // SAFETY: sizes validated above, row indices of k are below n (faer checks them);
        // handles destroyed in `destroy` on failure, under the lock held by the caller.
        let built = unsafe { self.create_objects(&mut state, fill, world(), local, n_petsc) };
        if let Err(e) = built {
            Self::destroy(&mut state);
            return Err(e);
        }
        Ok(state)
    }

    /// Adds this rank's part of K into the matrix, column by column (as rows when the part is
    /// `symmetric`), and assembles it.
    ///
    /// # Safety
    /// The caller holds the lock; `mat` is preallocated for the sum of the parts.
    unsafe fn add_part(mat: ffi::Mat, k: SparseColMatRef<'_, u32, f64>, symmetric: bool) -> Result<(), PetscError> {
        let (col_ptr, row_idx, val) = (k.col_ptr(), k.row_idx(), k.val());
        let mut rows: Vec<PetscInt> = Vec::new();
        for j in 0..k.ncols() {
            let range = col_ptr[j] as usize..col_ptr[j + 1] as usize;
            if range.is_empty() {
                continue;
            }
            rows.clear();
            rows.extend(row_idx[range.clone()].iter().map(|&r| r as PetscInt));
            let col = j as PetscInt;
            let m = rows.len() as PetscInt;
            let code = if symmetric {
                // Row j of a symmetric part is its column j.
                ffi::MatSetValues(mat, 1, &col, m, rows.as_ptr(), val[range].as_ptr(), ffi::ADD_VALUES)
            } else {
                ffi::MatSetValues(mat, m, rows.as_ptr(), 1, &col, val[range].as_ptr(), ffi::ADD_VALUES)
            };
            check(code, "MatSetValues")?;
        }
        check(ffi::MatAssemblyBegin(mat, ffi::MAT_FINAL_ASSEMBLY), "MatAssemblyBegin")?;
        check(ffi::MatAssemblyEnd(mat, ffi::MAT_FINAL_ASSEMBLY), "MatAssemblyEnd")
    }

    /// Creates matrix, vectors, scatter and KSP of `state`.
    ///
    /// # Safety
    /// The caller holds the lock; sizes and indices of `state` are validated.
    unsafe fn create_objects(
        &self,
        state: &mut State,
        fill: Fill<'_>,
        comm: ffi::MPI_Comm,
        local: PetscInt,
        n_petsc: PetscInt,
    ) -> Result<(), PetscError> {
        Self::create_matrix(state, fill, comm, local, n_petsc)?;
        self.create_vectors(state, comm, local, n_petsc)?;
        self.create_ksp(state, comm)
    }

    /// The AIJ matrix of `state`, preallocated and filled.
    ///
    /// # Safety
    /// As [`Self::create_objects`].
    unsafe fn create_matrix(
        state: &mut State,
        fill: Fill<'_>,
        comm: ffi::MPI_Comm,
        local: PetscInt,
        n_petsc: PetscInt,
    ) -> Result<(), PetscError> {
        check(ffi::MatCreate(comm, &mut state.mat), "MatCreate")?;
        check(
            ffi::MatSetSizes(state.mat, local, local, n_petsc, n_petsc),
            "MatSetSizes",
        )?;
        check(ffi::MatSetType(state.mat, c_string("aij").as_ptr()), "MatSetType")?;
        check(ffi::MatSetBlockSize(state.mat, 3), "MatSetBlockSize")?;
        match fill {
            Fill::Csr(values) => {
                // One of the two applies (sequential or MPI AIJ); each sets values and
                // assembles.
                check(
                    ffi::MatSeqAIJSetPreallocationCSR(
                        state.mat,
                        state.row_ptr.as_ptr(),
                        state.cols.as_ptr(),
                        values.as_ptr(),
                    ),
                    "MatSeqAIJSetPreallocationCSR",
                )?;
                check(
                    ffi::MatMPIAIJSetPreallocationCSR(
                        state.mat,
                        state.row_ptr.as_ptr(),
                        state.cols.as_ptr(),
                        values.as_ptr(),
                    ),
                    "MatMPIAIJSetPreallocationCSR",
                )?;
            }
            Fill::Parts { d_nnz, o_nnz, k } => {
                // One of the two applies; on one rank the off-diagonal block is empty.
                check(
                    ffi::MatSeqAIJSetPreallocation(state.mat, 0, d_nnz.as_ptr()),
                    "MatSeqAIJSetPreallocation",
                )?;
                check(
                    ffi::MatMPIAIJSetPreallocation(state.mat, 0, d_nnz.as_ptr(), 0, o_nnz.as_ptr()),
                    "MatMPIAIJSetPreallocation",
                )?;
                Self::add_part(state.mat, k, state.symmetric_parts)?;
            }
        }
        Ok(())
    }

    /// The right-hand side and solution vectors, the scatter of the solution to every rank,
    /// and GAMG's rigid-body modes.
    ///
    /// # Safety
    /// As [`Self::create_objects`]; the matrix exists.
    unsafe fn create_vectors(
        &self,
        state: &mut State,
        comm: ffi::MPI_Comm,
        local: PetscInt,
        n_petsc: PetscInt,
    ) -> Result<(), PetscError> {
        check(ffi::VecCreateMPI(comm, local, n_petsc, &mut state.b), "VecCreateMPI")?;
        check(ffi::VecCreateMPI(comm, local, n_petsc, &mut state.x), "VecCreateMPI")?;
        check(
            ffi::VecScatterCreateToAll(state.x, &mut state.scatter, &mut state.all),
            "VecScatterCreateToAll",
        )?;
        if self.config.preconditioner == Preconditioner::Gamg {
            if let Some(coordinates) = &self.coordinates {
                self.set_rigid_body_modes(state, coordinates)?;
            }
        }
        Ok(())
    }

    /// The KSP with its preconditioner, tolerances and options.
    ///
    /// # Safety
    /// As [`Self::create_objects`]; the matrix exists.
    unsafe fn create_ksp(&self, state: &mut State, comm: ffi::MPI_Comm) -> Result<(), PetscError> {
        check(ffi::KSPCreate(comm, &mut state.ksp), "KSPCreate")?;
        check(ffi::KSPSetOperators(state.ksp, state.mat, state.mat), "KSPSetOperators")?;
        let mut pc = std::ptr::null_mut();
        check(ffi::KSPGetPC(state.ksp, &mut pc), "KSPGetPC")?;
        match self.config.preconditioner {
            Preconditioner::Gamg | Preconditioner::Hypre => {
                check(ffi::KSPSetType(state.ksp, c_string("cg").as_ptr()), "KSPSetType")?;
                check(
                    ffi::PCSetType(pc, c_string(self.config.preconditioner.name()).as_ptr()),
                    "PCSetType",
                )?;
                check(
                    ffi::KSPSetNormType(state.ksp, ffi::KSP_NORM_UNPRECONDITIONED),
                    "KSPSetNormType",
                )?;
            }
            Preconditioner::Mumps => {
                // GMRES around the factorisation: one iteration with a fresh factor, a few
                // with a kept one, and the true residual checked either way (K may be
                // indefinite: MUMPS factors LDLᵀ).
                check(ffi::KSPSetType(state.ksp, c_string("gmres").as_ptr()), "KSPSetType")?;
                check(
                    ffi::KSPSetNormType(state.ksp, ffi::KSP_NORM_UNPRECONDITIONED),
                    "KSPSetNormType",
                )?;
                check(ffi::KSPSetPCSide(state.ksp, ffi::PC_RIGHT), "KSPSetPCSide")?;
                check(ffi::PCSetType(pc, c_string("cholesky").as_ptr()), "PCSetType")?;
                check(
                    ffi::PCFactorSetMatSolverType(pc, c_string("mumps").as_ptr()),
                    "PCFactorSetMatSolverType",
                )?;
            }
        }
        check(
            ffi::KSPSetTolerances(
                state.ksp,
                self.config.rtol,
                0.0,
                ffi::PETSC_DEFAULT_REAL,
                petsc_int(self.config.max_iterations, "max_iterations")?,
            ),
            "KSPSetTolerances",
        )?;
        // The options live in PETSc's global database, under this solver's own prefix so
        // that they reach only its KSP (and the level solvers GAMG creates at setup,
        // which inherit the prefix); they are cleared when the solver is dropped.
        let prefix = c_string(&self.prefix);
        check(
            ffi::KSPSetOptionsPrefix(state.ksp, prefix.as_ptr()),
            "KSPSetOptionsPrefix",
        )?;
        for (name, value) in self.default_options().iter().chain(&self.config.options) {
            set_option(&format!("{}{name}", self.prefix), value)?;
        }
        check(ffi::KSPSetFromOptions(state.ksp), "KSPSetFromOptions")
    }

    /// The six rigid-body modes of the owned nodes as GAMG's near-null space.
    ///
    /// # Safety
    /// `state.mat` must be a valid matrix; the caller holds the lock.
    unsafe fn set_rigid_body_modes(&self, state: &State, coordinates: &[[f64; 3]]) -> Result<(), PetscError> {
        if coordinates.len() * 3 != state.n {
            return Err(PetscError::Input(format!(
                "{} node coordinates for {} unknowns",
                coordinates.len(),
                state.n
            )));
        }
        let local = petsc_int(state.end - state.start, "the number of local rows")?;
        let mut v: ffi::Vec = std::ptr::null_mut();
        check(
            ffi::VecCreateMPI(world(), local, petsc_int(state.n, "n")?, &mut v),
            "VecCreateMPI",
        )?;
        let filled = (|| {
            check(ffi::VecSetBlockSize(v, 3), "VecSetBlockSize")?;
            let mut a: *mut f64 = std::ptr::null_mut();
            check(ffi::VecGetArray(v, &mut a), "VecGetArray")?;
            // SAFETY: PETSc's array of the `local` owned entries.
            let slice = std::slice::from_raw_parts_mut(a, state.end - state.start);
            for (i, value) in slice.iter_mut().enumerate() {
                let dof = state.start + i;
                *value = coordinates[dof / 3][dof % 3];
            }
            check(ffi::VecRestoreArray(v, &mut a), "VecRestoreArray")?;
            let mut space: ffi::MatNullSpace = std::ptr::null_mut();
            check(
                ffi::MatNullSpaceCreateRigidBody(v, &mut space),
                "MatNullSpaceCreateRigidBody",
            )?;
            let set = check(ffi::MatSetNearNullSpace(state.mat, space), "MatSetNearNullSpace");
            check(ffi::MatNullSpaceDestroy(&mut space), "MatNullSpaceDestroy")?;
            set
        })();
        check(ffi::VecDestroy(&mut v), "VecDestroy")?;
        filled
    }

    /// Copies K's values for the owned rows into the PETSc matrix (same pattern).
    ///
    /// # Safety
    /// The caller holds the lock; `state` was set up for K's pattern.
    unsafe fn update_matrix(state: &mut State, k: SparseColMatRef<'_, u32, f64>) -> Result<(), PetscError> {
        if state.local_entries.is_some() {
            check(ffi::MatZeroEntries(state.mat), "MatZeroEntries")?;
            let clock = std::time::Instant::now();
            let added = Self::add_part(state.mat, k, state.symmetric_parts);
            log::debug!("PETSc: K's parts added in {:.2} s", clock.elapsed().as_secs_f64());
            return added;
        }
        let val = k.val();
        for local_row in 0..state.end - state.start {
            let (a, b) = (state.row_ptr[local_row] as usize, state.row_ptr[local_row + 1] as usize);
            state.row_values.clear();
            state.row_values.extend(state.positions[a..b].iter().map(|&p| val[p]));
            let row = (state.start + local_row) as PetscInt;
            check(
                ffi::MatSetValues(
                    state.mat,
                    1,
                    &row,
                    (b - a) as PetscInt,
                    state.cols[a..b].as_ptr(),
                    state.row_values.as_ptr(),
                    ffi::INSERT_VALUES,
                ),
                "MatSetValues",
            )?;
        }
        check(
            ffi::MatAssemblyBegin(state.mat, ffi::MAT_FINAL_ASSEMBLY),
            "MatAssemblyBegin",
        )?;
        check(
            ffi::MatAssemblyEnd(state.mat, ffi::MAT_FINAL_ASSEMBLY),
            "MatAssemblyEnd",
        )
    }

    /// One KSP solve with the current matrix; (x on every rank, iterations, reason, residual).
    ///
    /// # Safety
    /// The caller holds the lock; `state` is set up.
    unsafe fn ksp_solve(
        state: &mut State,
        ksp: ffi::KSP,
        b: &[f64],
        reuse: bool,
        tolerance: Option<(f64, usize)>,
    ) -> Result<(Vec<f64>, usize, i32, f64), PetscError> {
        if let Some((rtol, max_iterations)) = tolerance {
            check(
                ffi::KSPSetTolerances(
                    ksp,
                    rtol,
                    0.0,
                    ffi::PETSC_DEFAULT_REAL,
                    petsc_int(max_iterations, "max_iterations")?,
                ),
                "KSPSetTolerances",
            )?;
        }
        let mut a: *mut f64 = std::ptr::null_mut();
        check(ffi::VecGetArray(state.b, &mut a), "VecGetArray")?;
        // SAFETY: the owned part of b, `end − start` entries.
        std::slice::from_raw_parts_mut(a, state.end - state.start).copy_from_slice(&b[state.start..state.end]);
        check(ffi::VecRestoreArray(state.b, &mut a), "VecRestoreArray")?;
        let flag = if reuse { ffi::PETSC_TRUE } else { ffi::PETSC_FALSE };
        check(ffi::KSPSetReusePreconditioner(ksp, flag), "KSPSetReusePreconditioner")?;
        check(ffi::KSPSolve(ksp, state.b, state.x), "KSPSolve")?;
        let mut its: PetscInt = 0;
        let mut reason = 0;
        let mut residual = 0.0;
        check(ffi::KSPGetIterationNumber(ksp, &mut its), "KSPGetIterationNumber")?;
        check(ffi::KSPGetConvergedReason(ksp, &mut reason), "KSPGetConvergedReason")?;
        check(ffi::KSPGetResidualNorm(ksp, &mut residual), "KSPGetResidualNorm")?;
        check(
            ffi::VecScatterBegin(
                state.scatter,
                state.x,
                state.all,
                ffi::INSERT_VALUES,
                ffi::SCATTER_FORWARD,
            ),
            "VecScatterBegin",
        )?;
        check(
            ffi::VecScatterEnd(
                state.scatter,
                state.x,
                state.all,
                ffi::INSERT_VALUES,
                ffi::SCATTER_FORWARD,
            ),
            "VecScatterEnd",
        )?;
        let mut r: *const f64 = std::ptr::null();
        check(ffi::VecGetArrayRead(state.all, &mut r), "VecGetArrayRead")?;
        // SAFETY: the gathered vector holds all n entries on every rank.
        let x = std::slice::from_raw_parts(r, state.n).to_vec();
        check(ffi::VecRestoreArrayRead(state.all, &mut r), "VecRestoreArrayRead")?;
        Ok((x, its.max(0) as usize, reason, residual))
    }

    /// GMRES (right-preconditioned, true residual) around a MUMPS LDLᵀ of `state.mat`.
    ///
    /// # Safety
    /// The caller holds the lock; `state.mat` is assembled.
    unsafe fn create_fallback(state: &mut State, rtol: f64, max_iterations: usize) -> Result<(), PetscError> {
        check(ffi::KSPCreate(world(), &mut state.fallback), "KSPCreate")?;
        let ksp = state.fallback;
        check(ffi::KSPSetOperators(ksp, state.mat, state.mat), "KSPSetOperators")?;
        check(ffi::KSPSetType(ksp, c_string("gmres").as_ptr()), "KSPSetType")?;
        check(ffi::KSPSetPCSide(ksp, ffi::PC_RIGHT), "KSPSetPCSide")?;
        check(
            ffi::KSPSetNormType(ksp, ffi::KSP_NORM_UNPRECONDITIONED),
            "KSPSetNormType",
        )?;
        let mut pc = std::ptr::null_mut();
        check(ffi::KSPGetPC(ksp, &mut pc), "KSPGetPC")?;
        check(ffi::PCSetType(pc, c_string("cholesky").as_ptr()), "PCSetType")?;
        check(
            ffi::PCFactorSetMatSolverType(pc, c_string("mumps").as_ptr()),
            "PCFactorSetMatSolverType",
        )?;
        check(
            ffi::KSPSetTolerances(
                ksp,
                rtol,
                0.0,
                ffi::PETSC_DEFAULT_REAL,
                petsc_int(max_iterations, "max_iterations")?,
            ),
            "KSPSetTolerances",
        )
    }

    /// Systems so far that CG could not solve (indefinite) and MUMPS did.
    pub fn fallbacks(&self) -> usize {
        self.state.as_ref().map_or(0, |s| s.fallbacks)
    }

    /// Destroys the PETSc objects (skipped once PETSc is finalised).
    fn destroy(state: &mut State) {
        let mut finalized = ffi::PETSC_FALSE;
        if state.poisoned {
            log::warn!("PETSc objects of a failed solve are not destroyed");
            return;
        }
        // SAFETY: handles created in `setup` (null ones are ignored by PETSc's destroyers).
        unsafe {
            if ffi::PetscFinalized(&mut finalized) != 0 || finalized == ffi::PETSC_TRUE {
                return;
            }
            ffi::KSPDestroy(&mut state.ksp);
            ffi::KSPDestroy(&mut state.fallback);
            ffi::MatDestroy(&mut state.mat);
            ffi::VecScatterDestroy(&mut state.scatter);
            ffi::VecDestroy(&mut state.all);
            ffi::VecDestroy(&mut state.b);
            ffi::VecDestroy(&mut state.x);
        }
    }

    /// The matrix `k` in the kept PETSc objects when its pattern fits them (collectively
    /// decided), or in objects set up afresh; returns whether they are new.
    ///
    /// # Safety
    /// The caller holds the lock.
    unsafe fn matrix_in_place(&mut self, k: SparseColMatRef<'_, u32, f64>) -> Result<bool, PetscError> {
        let fits = self.state.as_ref().is_some_and(|s| {
            s.n == k.nrows()
                && match s.local_entries {
                    Some(entries) => entries == k.val().len(),
                    None => s.positions.iter().all(|&p| p < k.val().len()),
                }
        });
        // Every rank must take the same branch (set-up and update are collective).
        let fits = match (&self.row_starts, self.state.as_ref()) {
            (Some(starts), Some(_)) => {
                let size = starts.len() - 1;
                let mut all = [f64::from(u8::from(fits))];
                crate::communicator::sum_unlocked(size, &mut all)?;
                all[0] == size as f64
            }
            _ => fits,
        };
        Ok(if fits {
            let state = self.state.as_mut().expect("checked");
            // SAFETY: under the lock, same pattern.
            unsafe { Self::update_matrix(state, k)? };
            false
        } else {
            if let Some(mut old) = self.state.take() {
                Self::destroy(&mut old);
            }
            self.state = Some(self.setup(k)?);
            true
        })
    }

    fn solve_petsc(&mut self, k: SparseColMatRef<'_, u32, f64>, b: &[f64]) -> Result<LinearSolution, PetscError> {
        if b.len() != k.nrows() {
            return Err(PetscError::Input(format!(
                "b has {} entries, K {} rows",
                b.len(),
                k.nrows()
            )));
        }
        if !b.iter().all(|v| v.is_finite()) {
            return Err(PetscError::Input("b has a non-finite entry".into()));
        }
        // The forcing term loosens this solve only (up to MAX_FORCING), never tightens it.
        let rtol = self
            .forcing
            .take()
            .map_or(self.config.rtol, |eta| eta.max(self.config.rtol));
        let tolerance = Some((rtol, self.config.max_iterations));
        // Iterations are compared per decade of residual reduction, so that solves to
        // different tolerances judge the kept preconditioner alike.
        let decades = (-rtol.log10()).max(1.0);
        let _guard = lock();
        // SAFETY: under the lock.
        let fresh = unsafe { self.matrix_in_place(k)? };
        let state = self.state.as_mut().expect("set above");
        if state.consecutive_fallbacks >= MAX_FALLBACKS && self.config.preconditioner != Preconditioner::Mumps {
            // Indefinite tangents in a row: MUMPS straight away, as AutoSolver stays with LBLᵀ.
            // SAFETY: under the lock; the fallback exists after a fallback.
            let solved = unsafe { Self::ksp_solve(state, state.fallback, b, false, None) };
            let (x, iterations, reason, residual) = solved.inspect_err(|_| state.poisoned = true)?;
            if reason < 0 {
                return Err(PetscError::Diverged {
                    reason,
                    iterations,
                    residual,
                });
            }
            log::debug!("PETSc mumps (after {MAX_FALLBACKS} indefinite systems): {iterations} iterations");
            self.history.push(iterations);
            return Ok(LinearSolution {
                x,
                method: Factorisation::External,
                iterations,
            });
        }
        let mut reuse = !fresh && state.reuse_next && self.config.reuse_factor > 0.0;
        // SAFETY: under the lock.
        let solved = unsafe { Self::ksp_solve(state, state.ksp, b, reuse, tolerance) };
        let (mut x, mut iterations, mut reason, mut residual) = solved.inspect_err(|_| state.poisoned = true)?;
        if reuse && reason < 0 {
            log::debug!("PETSc: no convergence with the kept preconditioner (reason {reason}): setting it up afresh");
            // SAFETY: as above.
            let solved = unsafe { Self::ksp_solve(state, state.ksp, b, false, tolerance) };
            (x, iterations, reason, residual) = solved.inspect_err(|_| state.poisoned = true)?;
            state.fresh_rate = Some(iterations as f64 / decades);
            reuse = false;
        } else if !reuse {
            state.fresh_rate = Some(iterations as f64 / decades);
        }
        // CG meets an indefinite K (or preconditioner): growth under near incompressibility
        // passes through such tangents. That system is solved by MUMPS's LDLᵀ instead, as
        // the direct default goes to LBLᵀ.
        const INDEFINITE_PC: i32 = -8;
        const INDEFINITE_MAT: i32 = -10;
        if (reason == INDEFINITE_PC || reason == INDEFINITE_MAT) && self.config.preconditioner != Preconditioner::Mumps
        {
            log::debug!("PETSc: K or its preconditioner is indefinite (reason {reason}): MUMPS LDLᵀ for this system");
            // SAFETY: under the lock; the fallback KSP is created on the same matrix.
            let solved = unsafe {
                if state.fallback.is_null() {
                    Self::create_fallback(state, self.config.rtol, self.config.max_iterations)
                        .inspect_err(|_| state.poisoned = true)?;
                }
                Self::ksp_solve(state, state.fallback, b, false, None)
            };
            (x, iterations, reason, residual) = solved.inspect_err(|_| state.poisoned = true)?;
            state.fallbacks += 1;
            state.consecutive_fallbacks += 1;
            if reason >= 0 {
                log::debug!("PETSc mumps: {iterations} iterations (reason {reason}, residual {residual:.3e})");
                self.history.push(iterations);
                return Ok(LinearSolution {
                    x,
                    method: Factorisation::External,
                    iterations,
                });
            }
        } else {
            state.consecutive_fallbacks = 0;
        }
        if reason < 0 {
            return Err(PetscError::Diverged {
                reason,
                iterations,
                residual,
            });
        }
        let limit = state
            .fresh_rate
            .map_or(usize::MAX, |f| (self.config.reuse_factor * f * decades) as usize + 5);
        state.reuse_next = iterations <= limit;
        log::debug!(
            "PETSc {}: {iterations} iterations to rtol {rtol:.1e} (reason {reason}, residual {residual:.3e}, preconditioner {})",
            self.config.preconditioner.name(),
            if reuse { "kept" } else { "set up" }
        );
        self.history.push(iterations);
        Ok(LinearSolution {
            x,
            method: Factorisation::External,
            iterations,
        })
    }
}

impl LinearSolver for PetscSolver {
    fn name(&self) -> &'static str {
        "petsc"
    }
    fn solve(&mut self, k: SparseColMatRef<'_, u32, f64>, b: &[f64]) -> Result<LinearSolution, LinalgError> {
        Ok(self.solve_petsc(k, b)?)
    }
    fn set_forcing(&mut self, eta: f64) {
        self.forcing = (!eta.is_nan()).then(|| eta.min(immergrow_linalg::linear::MAX_FORCING));
    }
    fn reset(&mut self) {
        let _guard = lock();
        if let Some(mut old) = self.state.take() {
            Self::destroy(&mut old);
        }
    }
    /// The next solve sets its preconditioner up afresh and measures its own iterations (the
    /// matrix, its layout and the fallback's objects are kept).
    fn restart(&mut self) {
        if let Some(state) = self.state.as_mut() {
            state.reuse_next = false;
            state.fresh_rate = None;
            state.consecutive_fallbacks = 0;
        }
    }
}

impl Drop for PetscSolver {
    fn drop(&mut self) {
        let _guard = lock();
        if let Some(mut old) = self.state.take() {
            Self::destroy(&mut old);
        }
        for (name, _) in self.default_options().iter().chain(&self.config.options) {
            clear_option(&format!("{}{name}", self.prefix));
        }
    }
}
