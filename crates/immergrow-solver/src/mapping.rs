//! Geometry mapping: large growth without remeshing (docs/model.md (M54)–(M58)).
//!
//! After a stage of growth the body occupies φ(Ω₀), φ(X) = X + u(X), while the background
//! grid stays where it is. The grown geometry is mapped back onto the grid:
//! - **pre-images** ([`DeformedMesh::preimage`]): for a spatial point x, the reference point X
//!   with X + u_h(X) = x, by Newton on the map of each candidate deformed cell (candidates
//!   from a grid of bins holding the deformed cells' bounding boxes). A point that no deformed
//!   active cell covers is reported as such; [`DeformedMesh::preimage_extended`] then continues
//!   the map of the nearest deformed cell up to `reach` cells beyond it, so that the level set
//!   stays smooth across the edge of the covered region;
//! - **L² projection** of the grown level set (docs/model.md (M56), [`project_level_set`]): find f_new ∈ V_h
//!   with ∫_Ω f_new v = ∫_Ω f̃ v for all v ∈ V_h over the whole grid, f̃(x) = f_old(X(x)) where x
//!   has a pre-image and the outside value elsewhere; with the consistent mass matrix (sparse
//!   Cholesky) or the row-sum lumped one (the fast option, with a larger error);
//! - **state transfer** ([`ReferenceMap::transfer`]): the map from the current reference
//!   configuration back to the original one, X₀(x), carried as a nodal vector field; the
//!   accumulated deformation gradient is F_acc = (∇X₀)⁻¹, the growth is evaluated at X₀, so
//!   residual stresses survive the mapping and the next stage starts from them.

use crate::linear::{CholeskySolver, LinearSolver, Ordering};
use crate::{DofMap, SolverError};
use faer::sparse::{SparseColMat, Triplet};
use immergrow_geometry::DiscreteLevelSet;
use immergrow_mesh::LagrangeSpace;
use nalgebra::Matrix3;
use rayon::prelude::*;

/// Local nodes of a cell at most (Q3: 64).
const MAX_LOCAL_NODES: usize = 64;
/// Newton iterations of a cell-map inversion.
const NEWTON_STEPS: usize = 30;
/// A pre-image with local coordinates within this distance of the unit cell counts as inside.
const CELL_TOLERANCE: f64 = 1e-10;

/// A point's pre-image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Preimage {
    /// Background cell (a deformed active cell) whose map reaches the point.
    pub cell: usize,
    /// Local coordinates in that cell (in [0, 1]³ when covered; outside when extrapolated).
    pub xi: [f64; 3],
    /// Reference position X (length).
    pub position: [f64; 3],
    /// Whether the cell covers the point (false: the cell's map continued beyond the cell).
    pub covered: bool,
}

/// The active cells of a grid moved by a displacement field: x = X + u_h(X).
#[derive(Debug, Clone)]
pub struct DeformedMesh<'a> {
    space: &'a LagrangeSpace<3>,
    cells: Vec<usize>,
    /// Deformed node positions, n_local per cell, cell by cell.
    positions: Vec<[f64; 3]>,
    bins_lo: [f64; 3],
    bin_size: f64,
    bins_per_axis: [usize; 3],
    /// Indices into `cells` per bin.
    bins: Vec<Vec<u32>>,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

impl<'a> DeformedMesh<'a> {
    /// The active cells of `dofs` moved by the dof vector `u`.
    pub fn new(space: &'a LagrangeSpace<3>, dofs: &DofMap, u: &[f64]) -> Result<Self, SolverError> {
        if u.len() != dofs.n_dofs() {
            return Err(SolverError::LengthMismatch {
                what: "the displacement vector",
                len: u.len(),
                expected: dofs.n_dofs(),
            });
        }
        let nl = space.basis().n_local();
        if nl > MAX_LOCAL_NODES {
            return Err(SolverError::InvalidParameter {
                name: "degree",
                reason: format!("the mapping supports Q1 to Q3 cells, not {nl} nodes per cell"),
            });
        }
        let nodal = dofs.nodal_displacements(u);
        let cells = dofs.active_cells().to_vec();
        let mut positions = Vec::with_capacity(cells.len() * nl);
        let mut nodes = vec![0usize; nl];
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        let mut boxes = Vec::with_capacity(cells.len());
        for &cell in &cells {
            space.cell_nodes(cell, &mut nodes);
            let (mut clo, mut chi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
            for &node in &nodes {
                let x = space.node_coords(node);
                let d = nodal[node];
                let y = [x[0] + d[0], x[1] + d[1], x[2] + d[2]];
                for k in 0..3 {
                    clo[k] = clo[k].min(y[k]);
                    chi[k] = chi[k].max(y[k]);
                }
                positions.push(y);
            }
            // A Q2 or Q3 cell bulges beyond the hull of its nodes: pad its box by a quarter.
            let pad = if space.degree() > 1 { 0.25 } else { 1e-9 };
            for k in 0..3 {
                let e = (chi[k] - clo[k]) * pad + 1e-12;
                clo[k] -= e;
                chi[k] += e;
                lo[k] = lo[k].min(clo[k]);
                hi[k] = hi[k].max(chi[k]);
            }
            boxes.push((clo, chi));
        }
        if cells.is_empty() {
            return Err(SolverError::NoActiveCells {
                context: "no cell to deform",
            });
        }
        if positions.iter().any(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(SolverError::NotFinite {
                what: "the displacement",
            });
        }
        let bin_size = space.grid().cell_size().iter().cloned().fold(f64::INFINITY, f64::min)
            * (boxes
                .iter()
                .map(|(a, b)| (0..3).map(|k| b[k] - a[k]).fold(0.0, f64::max))
                .sum::<f64>()
                / boxes.len() as f64
                / space.grid().cell_size().iter().cloned().fold(f64::INFINITY, f64::min))
            .max(1e-3);
        let bins_per_axis: [usize; 3] =
            std::array::from_fn(|k| (((hi[k] - lo[k]) / bin_size).ceil() as usize).clamp(1, 4096));
        let mut bins = vec![Vec::new(); bins_per_axis.iter().product()];
        let index = |b: [usize; 3]| b[0] + bins_per_axis[0] * (b[1] + bins_per_axis[1] * b[2]);
        for (i, (clo, chi)) in boxes.iter().enumerate() {
            let first: [usize; 3] = std::array::from_fn(|k| {
                (((clo[k] - lo[k]) / bin_size).floor().max(0.0) as usize).min(bins_per_axis[k] - 1)
            });
            let last: [usize; 3] = std::array::from_fn(|k| {
                (((chi[k] - lo[k]) / bin_size).floor().max(0.0) as usize).min(bins_per_axis[k] - 1)
            });
            for bz in first[2]..=last[2] {
                for by in first[1]..=last[1] {
                    for bx in first[0]..=last[0] {
                        bins[index([bx, by, bz])].push(i as u32);
                    }
                }
            }
        }
        Ok(Self {
            space,
            cells,
            positions,
            bins_lo: lo,
            bin_size,
            bins_per_axis,
            bins,
        })
    }

    /// The space the mesh lives on.
    pub fn space(&self) -> &LagrangeSpace<3> {
        self.space
    }

    /// Candidate cells (indices into `cells`) whose padded boxes meet the cube of half-width
    /// `radius` about x, without repeats.
    fn candidates(&self, x: [f64; 3], radius: f64) -> Vec<u32> {
        let mut out = Vec::new();
        let range: [(i64, i64); 3] = std::array::from_fn(|k| {
            let a = ((x[k] - radius - self.bins_lo[k]) / self.bin_size).floor() as i64;
            let b = ((x[k] + radius - self.bins_lo[k]) / self.bin_size).floor() as i64;
            (a.max(0), b.min(self.bins_per_axis[k] as i64 - 1))
        });
        if (0..3).any(|k| range[k].0 > range[k].1) {
            return out;
        }
        for bz in range[2].0..=range[2].1 {
            for by in range[1].0..=range[1].1 {
                for bx in range[0].0..=range[0].1 {
                    let b = bx as usize + self.bins_per_axis[0] * (by as usize + self.bins_per_axis[1] * bz as usize);
                    out.extend_from_slice(&self.bins[b]);
                }
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Newton on the map of deformed cell `i`: ξ with φ(ξ) = x, from the cell centre; `None`
    /// when it does not converge.
    fn invert(&self, i: usize, x: [f64; 3]) -> Option<[f64; 3]> {
        let scale = self.space.grid().cell_size().iter().cloned().fold(0.0, f64::max);
        let mut xi = [0.5; 3];
        for _ in 0..NEWTON_STEPS {
            let (phi, jac) = self.map_at(i, xi);
            let res = sub(phi, x);
            let norm = (res[0] * res[0] + res[1] * res[1] + res[2] * res[2]).sqrt();
            if norm <= 1e-13 * scale {
                return Some(xi);
            }
            let step = jac.lu().solve(&nalgebra::Vector3::new(res[0], res[1], res[2]))?;
            for k in 0..3 {
                xi[k] -= step[k];
            }
            if xi.iter().any(|v| !v.is_finite() || v.abs() > 10.0) {
                return None;
            }
        }
        None
    }

    /// The map of deformed cell `i` and its Jacobian ∂φ/∂ξ at ξ (no allocation: at most
    /// [`MAX_LOCAL_NODES`] local nodes).
    fn map_at(&self, i: usize, xi: [f64; 3]) -> ([f64; 3], Matrix3<f64>) {
        let basis = self.space.basis();
        let nl = basis.n_local();
        let y = &self.positions[i * nl..(i + 1) * nl];
        let mut values = [0.0; MAX_LOCAL_NODES];
        let mut grads = [[0.0; 3]; MAX_LOCAL_NODES];
        basis.values_and_gradients(xi, &mut values[..nl], &mut grads[..nl]);
        let mut phi = [0.0; 3];
        let mut jac = Matrix3::zeros();
        for a in 0..nl {
            for r in 0..3 {
                phi[r] += values[a] * y[a][r];
                for c in 0..3 {
                    jac[(r, c)] += y[a][r] * grads[a][c];
                }
            }
        }
        (phi, jac)
    }

    /// The first-order continuation of the map of cell `i` to x: projected Newton for the
    /// point ξ_c of the unit cell whose image is nearest to x, then one linear step
    /// ξ = ξ_c − (∂φ/∂ξ)⁻¹ (φ(ξ_c) − x) with the Jacobian there (the polynomial map itself is
    /// not continued: extrapolated, a squashed cell's map can fold).
    fn continue_map(&self, i: usize, x: [f64; 3]) -> Option<[f64; 3]> {
        let mut xi = [0.5; 3];
        for _ in 0..NEWTON_STEPS {
            let (phi, jac) = self.map_at(i, xi);
            let step = jac
                .lu()
                .solve(&nalgebra::Vector3::new(phi[0] - x[0], phi[1] - x[1], phi[2] - x[2]))?;
            let next: [f64; 3] = std::array::from_fn(|k| (xi[k] - step[k]).clamp(0.0, 1.0));
            let moved = (0..3).map(|k| (next[k] - xi[k]).abs()).fold(0.0, f64::max);
            xi = next;
            if moved < 1e-12 {
                break;
            }
        }
        let (phi, jac) = self.map_at(i, xi);
        let step = jac
            .lu()
            .solve(&nalgebra::Vector3::new(phi[0] - x[0], phi[1] - x[1], phi[2] - x[2]))?;
        let out: [f64; 3] = std::array::from_fn(|k| xi[k] - step[k]);
        out.iter().all(|v| v.is_finite()).then_some(out)
    }

    fn preimage_from(&self, i: usize, xi: [f64; 3], covered: bool) -> Preimage {
        let cell = self.cells[i];
        Preimage {
            cell,
            xi,
            position: self.space.grid().to_physical(cell, xi),
            covered,
        }
    }

    /// The pre-image of the spatial point x in a deformed active cell that covers it, `None`
    /// when no deformed cell does. Where cells share a face, the first in cell order wins.
    pub fn preimage(&self, x: [f64; 3]) -> Option<Preimage> {
        for i in self.candidates(x, 0.0) {
            if let Some(xi) = self.invert(i as usize, x) {
                if xi
                    .iter()
                    .all(|&v| (-CELL_TOLERANCE..=1.0 + CELL_TOLERANCE).contains(&v))
                {
                    return Some(self.preimage_from(i as usize, xi.map(|v| v.clamp(0.0, 1.0)), true));
                }
            }
        }
        None
    }

    /// As [`DeformedMesh::preimage`], and for an uncovered point the first-order continuation
    /// of the map of the nearest deformed cell (smallest distance of ξ from the unit cell, at
    /// most `reach` cells; see `continue_map`); `None` beyond.
    pub fn preimage_extended(&self, x: [f64; 3], reach: f64) -> Option<Preimage> {
        if let Some(p) = self.preimage(x) {
            return Some(p);
        }
        let h = self.space.grid().cell_size().iter().cloned().fold(0.0, f64::max);
        let mut best: Option<(f64, usize, [f64; 3])> = None;
        for i in self.candidates(x, reach * h * 1.5) {
            if let Some(xi) = self.continue_map(i as usize, x) {
                let outside = xi.iter().map(|&v| (-v).max(v - 1.0).max(0.0)).fold(0.0, f64::max);
                if outside <= reach && best.is_none_or(|(d, _, _)| outside < d) {
                    best = Some((outside, i as usize, xi));
                }
            }
        }
        best.map(|(_, i, xi)| self.preimage_from(i, xi, false))
    }
}

/// Which mass matrix the projection uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum MassMatrix {
    /// The consistent mass matrix M_ij = ∫ N_i N_j, solved by sparse Cholesky (docs/model.md (M56)).
    #[default]
    Consistent,
    /// The row-sum lumped diagonal ∫ N_i: no solve; measured second order for a smooth
    /// level set, with a 4–5 times larger error than the consistent projection.
    Lumped,
}

/// Options of [`project_level_set`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProjectionOptions {
    /// Consistent or lumped.
    pub mass: MassMatrix,
    /// f̃ where no deformed cell reaches (the outside value; negative, in the level set's unit).
    pub outside: f64,
    /// How far (in cells) the nearest cell's map is continued beyond the covered region.
    pub reach: f64,
    /// Gauss points per axis and cell of the right-hand side (and the mass matrix).
    pub order: usize,
}

/// Where the quadrature points of the projection's right-hand side found their value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ProjectionPoints {
    /// Covered by a deformed cell (its pre-image found there).
    pub covered: usize,
    /// Reached by the continued map of the nearest deformed cell (within `reach`).
    pub continued: usize,
    /// Reached by no cell: given the outside value.
    pub outside: usize,
}

impl ProjectionPoints {
    /// The counts as (covered, continued, outside), the order of `summary.json`.
    pub fn as_array(&self) -> [usize; 3] {
        [self.covered, self.continued, self.outside]
    }

    fn add(&mut self, other: ProjectionPoints) {
        self.covered += other.covered;
        self.continued += other.continued;
        self.outside += other.outside;
    }
}

/// The result of [`project_level_set`].
#[derive(Debug, Clone)]
pub struct Projection {
    /// The new level set on the same space.
    pub level_set: DiscreteLevelSet<3>,
    /// Where the quadrature points of the right-hand side found their value.
    pub points: ProjectionPoints,
}

/// Tensor Gauss points (local coordinates) and weights (summing to 1) on the unit cell.
fn unit_cell_gauss(order: usize) -> Vec<([f64; 3], f64)> {
    let rule = immergrow_quadrature::gauss::gauss_legendre(order);
    let mut out = Vec::new();
    for (k, wk) in rule.nodes.iter().zip(&rule.weights) {
        for (j, wj) in rule.nodes.iter().zip(&rule.weights) {
            for (i, wi) in rule.nodes.iter().zip(&rule.weights) {
                out.push(([*i, *j, *k], wi * wj * wk));
            }
        }
    }
    out
}

/// The L² projection (docs/model.md (M56)) of the level set carried by the deformation onto the background
/// grid: f̃(x) = `old(X(x))` at the pre-image X (reference position) where there is one (or the
/// continued map reaches), `options.outside` elsewhere. Integrates over every cell of the grid.
pub fn project_level_set(
    deformed: &DeformedMesh<'_>,
    old: &(dyn Fn([f64; 3]) -> f64 + Sync),
    options: &ProjectionOptions,
) -> Result<Projection, SolverError> {
    if !(options.outside.is_finite() && options.reach >= 0.0 && options.order >= 1) {
        return Err(SolverError::InvalidParameter {
            name: "projection",
            reason: format!(
                "outside value must be finite, reach ≥ 0 and order ≥ 1 (got {}, {}, {})",
                options.outside, options.reach, options.order
            ),
        });
    }
    let space = deformed.space;
    let grid = space.grid();
    let nl = space.basis().n_local();
    let gauss = unit_cell_gauss(options.order);
    let measure = grid.cell_measure();
    // Per cell: local right-hand side, local mass matrix is the same for every cell.
    let per_cell: Vec<(Vec<f64>, ProjectionPoints)> = (0..grid.n_cells())
        .into_par_iter()
        .map(|cell| {
            let mut values = vec![0.0; nl];
            let mut b = vec![0.0; nl];
            let mut counts = ProjectionPoints::default();
            for &(xi, w) in &gauss {
                let x = grid.to_physical(cell, xi);
                let f = match deformed.preimage_extended(x, options.reach) {
                    Some(p) => {
                        if p.covered {
                            counts.covered += 1;
                        } else {
                            counts.continued += 1;
                        }
                        old(p.position)
                    }
                    None => {
                        counts.outside += 1;
                        options.outside
                    }
                };
                space.basis().values(xi, &mut values);
                for a in 0..nl {
                    b[a] += w * measure * values[a] * f;
                }
            }
            (b, counts)
        })
        .collect();
    let n = space.n_nodes();
    let mut rhs = vec![0.0; n];
    let mut points = ProjectionPoints::default();
    let mut nodes = vec![0usize; nl];
    for (cell, (b, counts)) in per_cell.iter().enumerate() {
        space.cell_nodes(cell, &mut nodes);
        for (a, &node) in nodes.iter().enumerate() {
            rhs[node] += b[a];
        }
        points.add(*counts);
    }
    // The element mass matrix of the unit cell, scaled by the cell measure.
    let mut local_mass = vec![0.0; nl * nl];
    let mut values = vec![0.0; nl];
    for &(xi, w) in &unit_cell_gauss(space.degree() + 1) {
        space.basis().values(xi, &mut values);
        for a in 0..nl {
            for b in 0..nl {
                local_mass[a * nl + b] += w * measure * values[a] * values[b];
            }
        }
    }
    let coeffs = match options.mass {
        MassMatrix::Lumped => {
            let mut diag = vec![0.0; n];
            for cell in 0..grid.n_cells() {
                space.cell_nodes(cell, &mut nodes);
                for (a, &node) in nodes.iter().enumerate() {
                    diag[node] += (0..nl).map(|b| local_mass[a * nl + b]).sum::<f64>();
                }
            }
            rhs.iter().zip(&diag).map(|(b, d)| b / d).collect()
        }
        MassMatrix::Consistent => {
            let mut triplets = Vec::with_capacity(grid.n_cells() * nl * nl);
            for cell in 0..grid.n_cells() {
                space.cell_nodes(cell, &mut nodes);
                for (a, &ra) in nodes.iter().enumerate() {
                    for (b, &cb) in nodes.iter().enumerate() {
                        triplets.push(Triplet::new(ra as u32, cb as u32, local_mass[a * nl + b]));
                    }
                }
            }
            let m = SparseColMat::<u32, f64>::try_new_from_triplets(n, n, &triplets)
                .map_err(|e| SolverError::Sparse(format!("{e:?}")))?;
            let mut cholesky = CholeskySolver::new(Ordering::Amd);
            cholesky.solve(m.as_ref(), &rhs)?.x
        }
    };
    let level_set = DiscreteLevelSet::from_coefficients(space.clone(), coeffs)
        .map_err(|e| SolverError::Inconsistent(format!("projected level set: {e}")))?;
    Ok(Projection { level_set, points })
}

/// The map X₀(x) from the current reference configuration back to the original one, as a
/// nodal vector field on the displacement space (identity at the start). The accumulated
/// deformation gradient from the original configuration is F_acc = (∂X₀/∂x)⁻¹.
#[derive(Debug, Clone)]
pub struct ReferenceMap {
    space: LagrangeSpace<3>,
    original: Vec<[f64; 3]>,
}

/// X₀ and F_acc at one point (see [`ReferenceMap::at`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accumulated {
    /// Original position X₀ (length).
    pub original: [f64; 3],
    /// F_acc = ∂x/∂X₀, from the original to the current reference configuration.
    pub deformation_gradient: Matrix3<f64>,
    /// det F_acc.
    pub jacobian: f64,
}

impl ReferenceMap {
    /// The identity: the current reference configuration is the original one.
    pub fn identity(space: &LagrangeSpace<3>) -> Self {
        Self {
            space: space.clone(),
            original: (0..space.n_nodes()).map(|n| space.node_coords(n)).collect(),
        }
    }

    /// The map with the original positions X₀ of the nodes of `space` (length), e.g. as a
    /// checkpoint stored them ([`ReferenceMap::original_positions`]).
    pub fn from_original_positions(space: &LagrangeSpace<3>, original: Vec<[f64; 3]>) -> Result<Self, SolverError> {
        if original.len() != space.n_nodes() || original.iter().flatten().any(|c| !c.is_finite()) {
            return Err(SolverError::Inconsistent(format!(
                "the reference map needs a finite original position for each of the {} nodes, {} given",
                space.n_nodes(),
                original.len()
            )));
        }
        Ok(Self {
            space: space.clone(),
            original,
        })
    }

    /// The space of the nodal field.
    pub fn space(&self) -> &LagrangeSpace<3> {
        &self.space
    }

    /// X₀ at every node (length).
    pub fn original_positions(&self) -> &[[f64; 3]] {
        &self.original
    }

    /// X₀ and F_acc at local coordinates `xi` of `cell`. Fails where ∂X₀/∂x is singular.
    pub fn at(&self, cell: usize, xi: [f64; 3]) -> Result<Accumulated, SolverError> {
        let nl = self.space.basis().n_local();
        let mut nodes = vec![0usize; nl];
        let mut values = vec![0.0; nl];
        let mut grads = vec![[0.0; 3]; nl];
        self.space.cell_nodes(cell, &mut nodes);
        self.space.basis().values_and_gradients(xi, &mut values, &mut grads);
        let h = self.space.grid().cell_size();
        let mut original = [0.0; 3];
        let mut g = Matrix3::zeros();
        for (a, &node) in nodes.iter().enumerate() {
            let x0 = self.original[node];
            for r in 0..3 {
                original[r] += values[a] * x0[r];
                for c in 0..3 {
                    g[(r, c)] += x0[r] * grads[a][c] / h[c];
                }
            }
        }
        let f = g.try_inverse().ok_or(SolverError::SingularReferenceMap { cell })?;
        Ok(Accumulated {
            original,
            deformation_gradient: f,
            jacobian: f.determinant(),
        })
    }

    /// The map for the deformed configuration: at every node y of the grid,
    /// X₀_new(y) = X₀(X(y)) with X(y) the (continued, up to `reach` cells) pre-image; a node
    /// no cell reaches keeps its own position (it lies far outside the body and is never
    /// used). Returns the map with the number of nodes reached by continuation and not at all.
    pub fn transfer(&self, deformed: &DeformedMesh<'_>, reach: f64) -> Result<Transferred, SolverError> {
        let space = &self.space;
        let results: Vec<Result<([f64; 3], u8), SolverError>> = (0..space.n_nodes())
            .into_par_iter()
            .map(|node| {
                let y = space.node_coords(node);
                match deformed.preimage_extended(y, reach) {
                    Some(p) => Ok((self.at(p.cell, p.xi)?.original, if p.covered { 0 } else { 1 })),
                    None => Ok((y, 2)),
                }
            })
            .collect();
        let mut original = Vec::with_capacity(results.len());
        let mut counts = [0usize; 2];
        for r in results {
            let (x0, kind) = r?;
            if kind > 0 {
                counts[kind as usize - 1] += 1;
            }
            original.push(x0);
        }
        Ok(Transferred {
            map: ReferenceMap {
                space: space.clone(),
                original,
            },
            nodes_continued: counts[0],
            nodes_outside: counts[1],
        })
    }
}

/// A [`ReferenceMap`] carried through a deformation ([`ReferenceMap::transfer`]).
#[derive(Debug, Clone)]
pub struct Transferred {
    /// The map for the deformed configuration.
    pub map: ReferenceMap,
    /// Grid nodes whose original position came from a continued pre-image.
    pub nodes_continued: usize,
    /// Grid nodes no deformed cell reaches (they keep their own position).
    pub nodes_outside: usize,
}

/// The state a staged growth continues from after one stage (see [`next_stage`]).
#[derive(Debug, Clone)]
pub struct NextStage {
    /// The grown body on the background grid (the projection of the carried level set).
    pub level_set: DiscreteLevelSet<3>,
    /// The map from the grown body's reference configuration to the original one.
    pub map: ReferenceMap,
    /// Where the quadrature points of the projection found their value.
    pub points: ProjectionPoints,
    /// Grid nodes whose original position came from a continued map.
    pub nodes_continued: usize,
    /// Grid nodes no deformed cell reaches (far outside the body; not used).
    pub nodes_outside: usize,
}

/// One stage of a staged growth to the next (docs/mapping.md): the body `level_set` of the
/// stage, deformed by its solution `u`, projected back onto the grid
/// ([`project_level_set`]), and the stage's `map` to the original configuration carried
/// through the deformation ([`ReferenceMap::transfer`], continued `options.reach` cells).
pub fn next_stage(
    space: &LagrangeSpace<3>,
    dofs: &DofMap,
    u: &[f64],
    level_set: &(dyn Fn([f64; 3]) -> f64 + Sync),
    map: &ReferenceMap,
    options: &ProjectionOptions,
) -> Result<NextStage, SolverError> {
    let deformed = DeformedMesh::new(space, dofs, u)?;
    let projection = project_level_set(&deformed, level_set, options)?;
    let Transferred {
        map,
        nodes_continued,
        nodes_outside,
    } = map.transfer(&deformed, options.reach)?;
    Ok(NextStage {
        level_set: projection.level_set,
        map,
        points: projection.points,
        nodes_continued,
        nodes_outside,
    })
}
