//! Geometric multigrid on the structured background grid (docs/solver.md, "Multigrid"):
//! conjugate gradients preconditioned by a V-cycle over the grid coarsened by 2 per axis.
//!
//! - **Hierarchy.** Level 0 is the displacement's active Q1 nodes. The coarse nodes of a level
//!   are the vertices of the grid coarsened by 2 per axis that a fine node interpolates from
//!   (trilinear prolongation P: a fine vertex at an even lattice index per axis takes the
//!   coarse vertex there, one at an odd index the mean of its two neighbours), so the coarse
//!   space reproduces every linear field, the rigid-body modes included. Coarsening stops at
//!   [`MultigridOptions::coarse_dofs`] unknowns, when a cell count per axis is odd or below 4,
//!   or when the coarse grid no longer resolves the body (more than half as many nodes as the
//!   fine level: the interpolation would be nearly rank-deficient).
//! - **Constraints.** A fine dof that a symmetry plane or a fixed face holds has a zero row
//!   in P; a coarse dof is held when the fine dof at its position is (or, where no fine node
//!   sits there, when every fine dof it interpolates to is), and has a zero column in P and a
//!   unit diagonal in its coarse operator.
//! - **Coarse operators** by Galerkin products A_{l+1} = Pᵀ A_l P (faer's sparse products),
//!   which carry the ghost penalty, Nitsche and contact terms of the fine tangent to every
//!   level; the coarsest is factored by Cholesky.
//! - **Smoother.** Chebyshev iteration of degree k on D⁻¹A with D the 3 × 3 node blocks of
//!   A, over [λ_max/range, 1.1 λ_max], λ_max estimated by power iteration from a fixed start
//!   (deterministic); the same polynomial before and after the coarse correction, so the
//!   V-cycle is symmetric and preconditions CG.
//!
//! Q1 and Q2. For Q2 the first coarse level is Q1 on the same grid: the Q2 node lattice is
//! the Q1 lattice of the grid refined once, so the same trilinear prolongation is the exact
//! embedding of Q1 in Q2 (p-multigrid by the h-transfer). Q3 is not there yet.

use crate::{CholeskySolver, DofMap, Factorisation, LinalgError, LinearSolution, LinearSolver, Ordering, SolverError};
use faer::sparse::linalg::matmul::sparse_sparse_matmul;
use faer::sparse::{SparseColMat, SparseColMatRef, SymbolicSparseColMat, Triplet};
use immergrow_mesh::LagrangeSpace;
use rayon::prelude::*;
use std::collections::BTreeMap;

/// CG iterations with kept levels at least before they are rebuilt.
pub const REUSE_MIN_ITERATIONS: usize = 20;

/// The relative residual of the coarsest level's solves inside a V-cycle.
const COARSE_TOLERANCE: f64 = 1e-12;

/// The settings of [`GeometricMultigrid`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MultigridOptions {
    /// Chebyshev degree k of the smoother (applications of A per smoothing). Default 3.
    pub smoothing_degree: usize,
    /// λ_max / λ_min of the interval the smoother damps. Default 15.
    pub smoothing_range: f64,
    /// Coarsening stops at this many unknowns (the coarsest level is factored). Default 3000.
    pub coarse_dofs: usize,
    /// CG iterations at most. Default 500.
    pub max_iterations: usize,
    /// Relative residual ‖b − K x‖/‖b‖ CG stops at (a Newton forcing term may loosen it).
    /// Default 1e-10.
    pub tolerance: f64,
    /// Power iterations of the λ_max estimate. Default 20.
    pub power_iterations: usize,
    /// Keep the levels of a solve to precondition the next systems (Newton's) until they no
    /// longer pay; [`LinearSolver::restart`] drops them. Default true.
    pub reuse_levels: bool,
}

impl MultigridOptions {
    /// The defaults with the smoothing degree measured best for the element degree p: 3 for
    /// Q1, 5 for Q2 (examples/multigrid.rs: Q2 n = 16, 27 → 23 iterations, 4.1 → 3.5 s; Q1
    /// n = 64, 12 → 9 iterations but 3.6 → 4.2 s).
    pub fn for_degree(p: usize) -> Self {
        Self {
            smoothing_degree: if p >= 2 { 5 } else { 3 },
            ..Self::default()
        }
    }
}

impl Default for MultigridOptions {
    fn default() -> Self {
        Self {
            smoothing_degree: 3,
            smoothing_range: 15.0,
            coarse_dofs: 3000,
            max_iterations: 500,
            tolerance: 1e-10,
            power_iterations: 20,
            reuse_levels: true,
        }
    }
}

/// The prolongation from one level to the next finer, and what the coarse level holds.
#[derive(Debug)]
struct Transfer {
    /// P (fine dofs × coarse dofs).
    p: SparseColMat<u32, f64>,
    /// Pᵀ.
    r: SparseColMat<u32, f64>,
    /// The coarse dofs held by a constraint.
    held: Vec<usize>,
}

/// One level's operator and smoother.
struct Level {
    a: SparseColMat<u32, f64>,
    /// (D⁻¹) per node, row-major 3 × 3.
    inverse_blocks: Vec<[f64; 9]>,
    lambda_max: f64,
}

/// What the last solve did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MultigridStatistics {
    /// Levels (the fine one included).
    pub levels: usize,
    /// Unknowns of the coarsest level.
    pub coarse_dofs: usize,
    /// CG iterations.
    pub iterations: usize,
    /// The relative residual reached.
    pub relative_residual: f64,
    /// Seconds building the coarse operators and smoothers, and in CG.
    pub setup_seconds: f64,
    /// Seconds in CG.
    pub solve_seconds: f64,
    /// Whether the levels of an earlier system preconditioned this one.
    pub reused: bool,
}

/// CG preconditioned by a geometric V-cycle (see the module documentation), for the
/// tangents of one [`DofMap`] on a Q1 space.
pub struct GeometricMultigrid {
    transfers: Vec<Transfer>,
    /// The lattice index of every node of every level (level l: the grid's vertices at
    /// 2^l times the index).
    lattices: Vec<Vec<[usize; 3]>>,
    options: MultigridOptions,
    coarse: CholeskySolver,
    forcing: Option<f64>,
    statistics: MultigridStatistics,
    /// The levels of the last fresh solve and its iterations ([`MultigridOptions::reuse_levels`]).
    kept: Option<(Vec<Level>, usize)>,
}

impl std::fmt::Debug for GeometricMultigrid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GeometricMultigrid")
            .field("levels", &(self.transfers.len() + 1))
            .field("options", &self.options)
            .finish_non_exhaustive()
    }
}

/// The nodes of one level: lattice indices (ascending in lattice order), the lattice size,
/// and which of their dofs (3 per node) are held.
struct LevelNodes {
    lattice: Vec<[usize; 3]>,
    dims: [usize; 3],
    held: Vec<bool>,
}

impl GeometricMultigrid {
    /// The hierarchy of `dofs` on the Q1 `space`. Errors for another degree.
    pub fn new(space: &LagrangeSpace<3>, dofs: &DofMap, options: MultigridOptions) -> Result<Self, SolverError> {
        if space.degree() > 2 {
            return Err(SolverError::InvalidParameter {
                name: "degree",
                reason: format!(
                    "geometric multigrid works on Q1 and Q2 (p-multigrid from Q3 is not there yet), got Q{}",
                    space.degree()
                ),
            });
        }
        if options.smoothing_degree == 0
            || options.smoothing_range.is_nan()
            || options.smoothing_range <= 1.0
            || options.max_iterations == 0
        {
            return Err(SolverError::InvalidParameter {
                name: "multigrid",
                reason: "the smoothing degree and the iterations must be positive, the range above 1".into(),
            });
        }
        let mut nodes = LevelNodes {
            lattice: dofs.active_nodes().iter().map(|&n| space.node_multi_index(n)).collect(),
            dims: space.nodes_per_axis(),
            held: (0..dofs.n_dofs()).map(|d| dofs.is_constrained(d)).collect(),
        };
        let mut transfers = Vec::new();
        let mut lattices = vec![nodes.lattice.clone()];
        while 3 * nodes.lattice.len() > options.coarse_dofs && nodes.dims.iter().all(|&d| d >= 9 && (d - 1) % 2 == 0) {
            let (transfer, coarse) = coarsen(&nodes)?;
            if 2 * coarse.lattice.len() > nodes.lattice.len() {
                // The coarse grid no longer resolves the body (its nodes are not fewer than
                // half the fine ones): its interpolation would be (nearly) rank-deficient.
                break;
            }
            transfers.push(transfer);
            lattices.push(coarse.lattice.clone());
            nodes = coarse;
        }
        Ok(Self {
            transfers,
            lattices,
            options,
            coarse: CholeskySolver::new(Ordering::Amd),
            forcing: None,
            statistics: MultigridStatistics::default(),
            kept: None,
        })
    }

    /// The levels of the hierarchy, the fine one included.
    pub fn levels(&self) -> usize {
        self.transfers.len() + 1
    }

    /// The prolongation P from level `level` + 1 to level `level` (0 the finest); `None`
    /// beyond the coarsest.
    pub fn prolongation(&self, level: usize) -> Option<SparseColMatRef<'_, u32, f64>> {
        self.transfers.get(level).map(|t| t.p.as_ref())
    }

    /// The lattice indices of the nodes of level `level` (0 the finest; the node of rank r
    /// has dofs 3r, 3r + 1, 3r + 2): the grid's vertex 2^level times the index.
    pub fn level_nodes(&self, level: usize) -> Option<&[[usize; 3]]> {
        self.lattices.get(level).map(Vec::as_slice)
    }

    /// What the last solve did.
    pub fn statistics(&self) -> MultigridStatistics {
        self.statistics
    }

    fn build_levels(&mut self, k: SparseColMatRef<'_, u32, f64>) -> Result<Vec<Level>, LinalgError> {
        // A new coarsest operator: the factor of the last one is not to be reused.
        self.coarse.restart();
        let mut levels = Vec::with_capacity(self.transfers.len() + 1);
        let symbolic = SymbolicSparseColMat::new_checked(
            k.nrows(),
            k.ncols(),
            k.symbolic().col_ptr().to_vec(),
            None,
            k.symbolic().row_idx().to_vec(),
        );
        let mut a = SparseColMat::new(symbolic, k.val().to_vec());
        for transfer in &self.transfers {
            let next = galerkin(a.as_ref(), transfer)?;
            levels.push(Level::new(a, &self.options)?);
            a = next;
        }
        levels.push(Level {
            a,
            inverse_blocks: Vec::new(),
            lambda_max: 0.0,
        });
        Ok(levels)
    }
}

/// z = V-cycle(b) from level `l`: smoothing, the coarse correction (recursively, the
/// coarsest level by Cholesky), smoothing.
fn v_cycle(
    transfers: &[Transfer],
    levels: &[Level],
    coarse: &mut CholeskySolver,
    options: &MultigridOptions,
    l: usize,
    b: &[f64],
) -> Result<Vec<f64>, LinalgError> {
    if l + 1 == levels.len() {
        // The factor of this hierarchy's coarsest operator, kept from its first solve: CG
        // preconditioned by the exact factor stops after one iteration.
        let a = levels[l].a.as_ref();
        if let Some(solution) = coarse.solve_with_kept_factor(a, b, 2, COARSE_TOLERANCE)? {
            return Ok(solution.x);
        }
        return coarse.solve(a, b).map(|s| s.x).map_err(|e| {
            LinalgError::Failed(format!(
                "the coarsest multigrid level ({} unknowns) could not be factored ({e}): a grid that coarse no \
                 longer resolves the body; raise `coarse_dofs`",
                b.len()
            ))
        });
    }
    let level = &levels[l];
    let transfer = &transfers[l];
    let mut x = vec![0.0; b.len()];
    level.smooth(&mut x, b, options);
    let ax = column_dots(level.a.as_ref(), &x);
    let residual: Vec<f64> = b.iter().zip(&ax).map(|(bi, ai)| bi - ai).collect();
    // Pᵀ r and P x as column dot products of P and of Pᵀ: in parallel, each entry by one
    // thread.
    let coarse_b = column_dots(transfer.p.as_ref(), &residual);
    let coarse_x = v_cycle(transfers, levels, coarse, options, l + 1, &coarse_b)?;
    for (xi, ci) in x.iter_mut().zip(column_dots(transfer.r.as_ref(), &coarse_x)) {
        *xi += ci;
    }
    level.smooth(&mut x, b, options);
    Ok(x)
}

impl Level {
    fn new(a: SparseColMat<u32, f64>, options: &MultigridOptions) -> Result<Self, LinalgError> {
        let inverse_blocks = inverse_node_blocks(a.as_ref())?;
        let mut level = Self {
            a,
            inverse_blocks,
            lambda_max: 0.0,
        };
        level.lambda_max = level.estimate_lambda_max(options.power_iterations);
        Ok(level)
    }

    /// z = D⁻¹ r (node by node, in parallel).
    fn precondition(&self, r: &[f64]) -> Vec<f64> {
        let mut z = vec![0.0; r.len()];
        z.par_chunks_mut(3)
            .zip(r.par_chunks(3))
            .zip(self.inverse_blocks.par_iter())
            .with_min_len(1024)
            .for_each(|((zi, ri), block)| {
                for row in 0..3 {
                    zi[row] = (0..3).map(|c| block[3 * row + c] * ri[c]).sum();
                }
            });
        z
    }

    /// λ_max of D⁻¹A by power iteration from a fixed start.
    fn estimate_lambda_max(&self, iterations: usize) -> f64 {
        let n = self.a.nrows();
        let mut v: Vec<f64> = (0..n).map(|i| 1.0 + ((i * 7919) % 97) as f64 / 97.0).collect();
        let mut lambda = 1.0;
        for _ in 0..iterations.max(1) {
            let w = self.precondition(&column_dots(self.a.as_ref(), &v));
            let norm_v = norm(&v);
            let norm_w = norm(&w);
            if !(norm_w > 0.0 && norm_w.is_finite()) {
                break;
            }
            lambda = norm_w / norm_v;
            v = w.iter().map(|x| x / norm_w).collect();
        }
        lambda
    }

    /// Chebyshev iteration of the options' degree on D⁻¹A x = D⁻¹b over
    /// [λ_max/range, 1.1 λ_max] (Saad, "Iterative methods for sparse linear systems",
    /// Algorithm 12.1), from `x`.
    fn smooth(&self, x: &mut [f64], b: &[f64], options: &MultigridOptions) {
        let upper = 1.1 * self.lambda_max;
        let lower = self.lambda_max / options.smoothing_range;
        let theta = 0.5 * (upper + lower);
        let delta = 0.5 * (upper - lower);
        let sigma = theta / delta;
        let mut rho = 1.0 / sigma;
        let residual = |x: &[f64]| -> Vec<f64> {
            let ax = column_dots(self.a.as_ref(), x);
            b.iter().zip(&ax).map(|(bi, ai)| bi - ai).collect()
        };
        let mut d: Vec<f64> = self.precondition(&residual(x)).iter().map(|z| z / theta).collect();
        for (xi, di) in x.iter_mut().zip(&d) {
            *xi += di;
        }
        for _ in 1..options.smoothing_degree {
            let rho_next = 1.0 / (2.0 * sigma - rho);
            let z = self.precondition(&residual(x));
            for ((di, zi), xi) in d.iter_mut().zip(&z).zip(x.iter_mut()) {
                *di = rho_next * rho * *di + 2.0 * rho_next / delta * zi;
                *xi += *di;
            }
            rho = rho_next;
        }
    }
}

impl LinearSolver for GeometricMultigrid {
    fn name(&self) -> &'static str {
        "multigrid"
    }

    /// CG with the V-cycle to the relative residual max(tolerance, forcing). With
    /// [`MultigridOptions::reuse_levels`] the coarse operators, smoothers and coarse factor of
    /// the last system precondition this one first; they are rebuilt when CG with them does
    /// not converge within twice the iterations of the fresh solve they were built for (at
    /// least [`REUSE_MIN_ITERATIONS`]).
    fn solve(&mut self, k: SparseColMatRef<'_, u32, f64>, b: &[f64]) -> Result<LinearSolution, LinalgError> {
        let start = std::time::Instant::now();
        let tolerance = self
            .forcing
            .take()
            .map_or(self.options.tolerance, |eta| eta.max(self.options.tolerance));
        if let Some((levels, fresh_iterations)) = self.kept.take() {
            let limit = (2 * fresh_iterations).max(REUSE_MIN_ITERATIONS);
            let outcome = pcg(self, &levels, k, b, tolerance, limit)?;
            if let Some((x, iterations, relative)) = outcome {
                self.statistics = MultigridStatistics {
                    levels: levels.len(),
                    coarse_dofs: levels.last().map_or(0, |l| l.a.nrows()),
                    iterations,
                    relative_residual: relative,
                    setup_seconds: 0.0,
                    solve_seconds: start.elapsed().as_secs_f64(),
                    reused: true,
                };
                self.kept = Some((levels, fresh_iterations));
                return Ok(solution(x, iterations));
            }
        }
        let levels = self.build_levels(k)?;
        let setup_seconds = start.elapsed().as_secs_f64();
        let max_iterations = self.options.max_iterations;
        let (x, iterations, relative) = pcg(self, &levels, k, b, tolerance, max_iterations)?.ok_or_else(|| {
            LinalgError::Failed(format!(
                "multigrid CG did not reach {tolerance:e} in {max_iterations} iterations"
            ))
        })?;
        self.statistics = MultigridStatistics {
            levels: levels.len(),
            coarse_dofs: levels.last().map_or(0, |l| l.a.nrows()),
            iterations,
            relative_residual: relative,
            setup_seconds,
            solve_seconds: start.elapsed().as_secs_f64() - setup_seconds,
            reused: false,
        };
        if self.options.reuse_levels {
            self.kept = Some((levels, iterations));
        }
        Ok(solution(x, iterations))
    }

    /// Forgets the kept levels and coarse factor: the next solve depends on its matrix alone
    /// (Newton calls it after every converged step, so that a resumed run is bitwise the
    /// uninterrupted one).
    fn restart(&mut self) {
        self.kept = None;
        self.coarse.restart();
    }

    fn reset(&mut self) {
        self.kept = None;
        self.coarse.reset();
    }

    fn set_forcing(&mut self, eta: f64) {
        self.forcing = Some(eta.min(crate::linear::MAX_FORCING));
    }
}

/// CG for `k x = b` from 0 preconditioned by the V-cycle of `levels`, to the true relative
/// residual `tolerance` within `max_iterations`: (x, iterations, relative residual), or
/// `None` without convergence. Non-positive curvature (K not SPD) is an error.
fn pcg(
    multigrid: &mut GeometricMultigrid,
    levels: &[Level],
    k: SparseColMatRef<'_, u32, f64>,
    b: &[f64],
    tolerance: f64,
    max_iterations: usize,
) -> Result<Option<(Vec<f64>, usize, f64)>, LinalgError> {
    let b_norm = norm(b);
    let mut x = vec![0.0; b.len()];
    if b_norm == 0.0 {
        return Ok(Some((x, 0, 0.0)));
    }
    let GeometricMultigrid {
        transfers,
        coarse,
        options,
        ..
    } = multigrid;
    let mut r = b.to_vec();
    let mut z = v_cycle(transfers, levels, coarse, options, 0, &r)?;
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    for iteration in 1..=max_iterations {
        let kp = column_dots(k, &p);
        let curvature = dot(&p, &kp);
        if !(curvature > 0.0 && curvature.is_finite()) {
            return Err(LinalgError::Failed(format!(
                "multigrid CG: non-positive curvature {curvature:e} at iteration {iteration} (the tangent is not SPD)"
            )));
        }
        let alpha = rz / curvature;
        for ((xi, ri), (pi, kpi)) in x.iter_mut().zip(r.iter_mut()).zip(p.iter().zip(&kp)) {
            *xi += alpha * pi;
            *ri -= alpha * kpi;
        }
        let mut relative = norm(&r) / b_norm;
        if relative <= tolerance {
            // Confirm on the true residual (the recursive one drifts).
            let kx = matvec(k, &x);
            r = b.iter().zip(&kx).map(|(bi, ki)| bi - ki).collect();
            relative = norm(&r) / b_norm;
            if relative <= tolerance {
                return Ok(Some((x, iteration, relative)));
            }
        }
        z = v_cycle(transfers, levels, coarse, options, 0, &r)?;
        let rz_next = dot(&r, &z);
        let beta = rz_next / rz;
        rz = rz_next;
        for (pi, zi) in p.iter_mut().zip(&z) {
            *pi = zi + beta * *pi;
        }
    }
    Ok(None)
}

fn solution(x: Vec<f64>, iterations: usize) -> LinearSolution {
    LinearSolution {
        x,
        method: Factorisation::Cg,
        iterations,
    }
}

/// The parents of fine lattice index `m` on one axis with their weights.
fn parents_on_axis(m: usize) -> [(usize, f64); 2] {
    if m % 2 == 0 {
        [(m / 2, 1.0), (usize::MAX, 0.0)]
    } else {
        [((m - 1) / 2, 0.5), (m.div_ceil(2), 0.5)]
    }
}

/// The trilinear parents of a fine lattice index with their weights (1, 2, 4 or 8).
fn parents(m: [usize; 3]) -> Vec<([usize; 3], f64)> {
    let axes = m.map(parents_on_axis);
    let mut out = Vec::with_capacity(8);
    for &(i, wi) in &axes[0] {
        for &(j, wj) in &axes[1] {
            for &(k, wk) in &axes[2] {
                if wi > 0.0 && wj > 0.0 && wk > 0.0 {
                    out.push(([i, j, k], wi * wj * wk));
                }
            }
        }
    }
    out
}

/// The next coarser level of `fine` and the transfer to it.
fn coarsen(fine: &LevelNodes) -> Result<(Transfer, LevelNodes), SolverError> {
    let dims = fine.dims.map(|d| (d - 1) / 2 + 1);
    // Coarse nodes in lattice order (z slowest), ranked.
    let key = |m: [usize; 3]| (m[2], m[1], m[0]);
    let mut rank: BTreeMap<(usize, usize, usize), usize> = BTreeMap::new();
    let fine_parents: Vec<Vec<([usize; 3], f64)>> = fine.lattice.iter().map(|&m| parents(m)).collect();
    for list in &fine_parents {
        for (c, _) in list {
            rank.entry(key(*c)).or_insert(0);
        }
    }
    let lattice: Vec<[usize; 3]> = rank.keys().map(|&(z, y, x)| [x, y, z]).collect();
    for (r, value) in rank.values_mut().enumerate() {
        *value = r;
    }
    // A coarse dof is held where the fine dof at its position is; without a fine node there,
    // where every fine dof it interpolates to is.
    let fine_rank: BTreeMap<(usize, usize, usize), usize> =
        fine.lattice.iter().enumerate().map(|(i, &m)| (key(m), i)).collect();
    let mut held = vec![true; 3 * lattice.len()];
    let mut colocated = vec![false; lattice.len()];
    for (j, c) in lattice.iter().enumerate() {
        if let Some(&i) = fine_rank.get(&key(c.map(|x| 2 * x))) {
            colocated[j] = true;
            for comp in 0..3 {
                held[3 * j + comp] = fine.held[3 * i + comp];
            }
        }
    }
    for (i, list) in fine_parents.iter().enumerate() {
        for (c, _) in list {
            let j = rank[&key(*c)];
            if !colocated[j] {
                for comp in 0..3 {
                    held[3 * j + comp] &= fine.held[3 * i + comp];
                }
            }
        }
    }
    let mut p_triplets = Vec::new();
    for (i, list) in fine_parents.iter().enumerate() {
        for (c, w) in list {
            let j = rank[&key(*c)];
            for comp in 0..3 {
                if !fine.held[3 * i + comp] && !held[3 * j + comp] {
                    p_triplets.push(((3 * i + comp) as u32, (3 * j + comp) as u32, *w));
                }
            }
        }
    }
    let (n_fine, n_coarse) = (3 * fine.lattice.len(), 3 * lattice.len());
    let sparse = |e: faer::sparse::CreationError| SolverError::Sparse(format!("{e:?}"));
    let p = SparseColMat::try_new_from_triplets(
        n_fine,
        n_coarse,
        &p_triplets
            .iter()
            .map(|&(r, c, w)| Triplet::new(r, c, w))
            .collect::<Vec<_>>(),
    )
    .map_err(sparse)?;
    let r = SparseColMat::try_new_from_triplets(
        n_coarse,
        n_fine,
        &p_triplets
            .iter()
            .map(|&(r, c, w)| Triplet::new(c, r, w))
            .collect::<Vec<_>>(),
    )
    .map_err(sparse)?;
    let held_dofs = held.iter().enumerate().filter(|(_, h)| **h).map(|(d, _)| d).collect();
    Ok((Transfer { p, r, held: held_dofs }, LevelNodes { lattice, dims, held }))
}

/// Pᵀ A P with a unit diagonal at the held coarse dofs (whose columns and rows are empty).
fn galerkin(a: SparseColMatRef<'_, u32, f64>, transfer: &Transfer) -> Result<SparseColMat<u32, f64>, LinalgError> {
    let failed = |e: faer::sparse::FaerError| LinalgError::Failed(format!("Galerkin product: {e:?}"));
    // Each column of a product is computed by one task: the result does not depend on the
    // thread count.
    let par = faer::Par::rayon(0);
    let ap = sparse_sparse_matmul(a, transfer.p.as_ref(), 1.0, par).map_err(failed)?;
    let rap = sparse_sparse_matmul(transfer.r.as_ref(), ap.as_ref(), 1.0, par).map_err(failed)?;
    if transfer.held.is_empty() {
        return Ok(rap);
    }
    let n = rap.nrows();
    let (col_ptr, row_idx, values) = (rap.symbolic().col_ptr(), rap.symbolic().row_idx(), rap.val());
    let mut is_held = vec![false; n];
    for &d in &transfer.held {
        is_held[d] = true;
    }
    let mut new_ptr = Vec::with_capacity(n + 1);
    let mut new_rows = Vec::with_capacity(row_idx.len() + transfer.held.len());
    let mut new_values = Vec::with_capacity(row_idx.len() + transfer.held.len());
    new_ptr.push(0u32);
    for (col, held) in is_held.iter().enumerate() {
        let range = col_ptr[col] as usize..col_ptr[col + 1] as usize;
        if *held {
            // The column is empty: P has no entry in it.
            new_rows.push(col as u32);
            new_values.push(1.0);
        } else {
            new_rows.extend_from_slice(&row_idx[range.clone()]);
            new_values.extend_from_slice(&values[range]);
        }
        new_ptr.push(new_rows.len() as u32);
    }
    let symbolic = SymbolicSparseColMat::new_checked(n, n, new_ptr, None, new_rows);
    Ok(SparseColMat::new(symbolic, new_values))
}

/// The inverses of the 3 × 3 node blocks of `a` (row-major).
fn inverse_node_blocks(a: SparseColMatRef<'_, u32, f64>) -> Result<Vec<[f64; 9]>, LinalgError> {
    let n = a.nrows();
    if n % 3 != 0 {
        return Err(LinalgError::Inconsistent(format!("{n} unknowns are not 3 per node")));
    }
    let mut blocks = vec![[0.0; 9]; n / 3];
    let (col_ptr, row_idx, values) = (a.symbolic().col_ptr(), a.symbolic().row_idx(), a.val());
    for col in 0..n {
        for p in col_ptr[col] as usize..col_ptr[col + 1] as usize {
            let row = row_idx[p] as usize;
            if row / 3 == col / 3 {
                blocks[col / 3][3 * (row % 3) + col % 3] = values[p];
            }
        }
    }
    blocks
        .iter()
        .enumerate()
        .map(|(node, b)| {
            nalgebra::Matrix3::from_row_slice(b)
                .try_inverse()
                .map(|inv| {
                    let mut out = [0.0; 9];
                    for r in 0..3 {
                        for c in 0..3 {
                            out[3 * r + c] = inv[(r, c)];
                        }
                    }
                    out
                })
                .ok_or_else(|| LinalgError::Failed(format!("the diagonal block of node {node} is singular")))
        })
        .collect()
}

fn matvec(a: SparseColMatRef<'_, u32, f64>, x: &[f64]) -> Vec<f64> {
    crate::linear::matvec(a, x)
}

/// Aᵀ x: the dot product of every column of `a` with `x`, in parallel (each entry by one
/// thread, so the result does not depend on the thread count); A x for a symmetric `a`.
fn column_dots(a: SparseColMatRef<'_, u32, f64>, x: &[f64]) -> Vec<f64> {
    let (col_ptr, row_idx, values) = (a.symbolic().col_ptr(), a.symbolic().row_idx(), a.val());
    (0..a.ncols())
        .into_par_iter()
        .with_min_len(4096)
        .map(|j| {
            let range = col_ptr[j] as usize..col_ptr[j + 1] as usize;
            row_idx[range.clone()]
                .iter()
                .zip(&values[range])
                .map(|(&i, v)| v * x[i as usize])
                .sum()
        })
        .collect()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(v: &[f64]) -> f64 {
    dot(v, v).sqrt()
}
