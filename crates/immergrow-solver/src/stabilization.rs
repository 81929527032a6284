//! Ghost penalty for the displacement field on the faces of cut cells (docs/model.md (M32)).
//!
//! Basis functions whose support meets the body only in a sliver of a cut cell carry almost
//! no stiffness and make the tangent arbitrarily ill-conditioned. The ghost penalty couples
//! them to their neighbours by penalising jumps of normal derivatives across the faces of
//! the cut cells (Burman, "Ghost penalty", C. R. Acad. Sci. Paris, Ser. I 348, 2010;
//! Burman & Hansbo, "Fictitious domain finite element methods using cut elements: II. A
//! stabilized Nitsche method", Appl. Numer. Math. 62, 2012). We implement the linear,
//! symmetric positive semi-definite form
//!
//! ```text
//! g(u, v) = γ μ Σ_{F ∈ F_g} Σ_{j=1..p} h_F^(2j−1) / (j!)² ∫_F [∂_n^j u]·[∂_n^j v] dS
//! ```
//!
//! - `p` is the degree of the Lagrange space; `j = 0` is absent because the space is
//!   continuous (the value jump vanishes);
//! - `[w] = w|_upper − w|_lower` is the jump across the face `F` (the sign cancels in the
//!   product), `∂_n^j` the `j`-th derivative along the face normal `e_axis`, applied to each
//!   displacement component (the form is block-diagonal in the component: `[∂_n^j u]·[∂_n^j v]`
//!   is the Euclidean dot product of the jumps of the three components);
//! - `h_F` is the cell size along the face normal (`grid.cell_size()[axis]`);
//! - the weights `h^(2j−1)/(j!)²` are those of a Taylor expansion of a polynomial across the
//!   face (the `j`-th term of the expansion is `h^j ∂_n^j / j!`), scaled so that every term has
//!   the units of `∫ ∇u·∇v dV`, the same as the elastic stiffness divided by `μ`; the same
//!   weighting is used for the ghost penalty in deal.II's step-85 tutorial;
//! - `F_g` are the interior faces of the grid shared by two *active* cells
//!   ([`DofMap::active_cells`]) of which at least one is [`CellKind::Cut`].
//!
//! Units: `μ` is a stress (use the shear modulus of the material), `γ` is dimensionless, so
//! `g(u, u)` is an energy (stress·length³ for displacements in length units) and the matrix
//! `G` has units of stress·length, like the tangent `K`. Adding `G` to `K` (and `G u` to the
//! residual) is consistent in the sense that `G u = 0` for every displacement that is a
//! single polynomial of degree `p` on the two cells of each face.
//!
//! Because the grid is uniform, the scalar matrix of a face depends only on the face axis. It
//! is precomputed once per axis by tensor Gauss–Legendre quadrature with `p + 1` points per
//! tangential direction (exact: the integrand has degree `2p` per tangential direction) on the
//! *patch* of the two cells, i.e. the `(2p+1)(p+1)²` distinct nodes of the lower and the
//! upper cell, local multi-index `m` with `m[axis] ∈ 0..=2p` and `m[b] ∈ 0..=p` otherwise
//! (axis 0 fastest); lower-cell node `a` is patch node `a`, upper-cell node `a` is patch node
//! `a + p e_axis`.
//!
//! Constrained dofs are treated like the assembler does: their rows (and, in the matrix,
//! columns) are skipped, so `G` can be added to the assembled tangent, which already carries
//! 1 on their diagonal.

use crate::assembly::ConstantForm;
use crate::pattern::SparsityPattern;
use crate::{DofMap, SolverError};
use faer::sparse::{SparseColMat, SparseColMatRef, Triplet};
use immergrow_geometry::{CellKind, CellRules};
use immergrow_material::Hyperelastic;
use immergrow_mesh::{InteriorFace, LagrangeSpace, MAX_DEGREE};

/// The ghost-penalty matrix `G` of the displacement field, stored face by face.
///
/// See the [module documentation](self) for the form and the weights.
#[derive(Debug, Clone)]
pub struct GhostPenalty {
    /// The penalised faces `F_g`, ordered by axis and then by lower cell.
    faces: Vec<InteriorFace>,
    /// Node ranks of the patch of every face, `patch_len` per face.
    patch_ranks: Vec<usize>,
    /// Number of patch nodes, `(2p+1)(p+1)²`.
    patch_len: usize,
    /// Per face axis, the patch nodes of the upper cell off the face (`m[axis] > p`).
    upper_only: [Vec<usize>; 3],
    /// Per face axis, the scalar patch matrix (row-major `patch_len²`, including `γ μ`).
    matrices: [Vec<f64>; 3],
    /// Constraint flag of every dof (copied from the [`DofMap`]).
    constrained: Vec<bool>,
    gamma: f64,
    mu: f64,
}

impl GhostPenalty {
    /// The default γ (the scene's `[stabilization] gamma`).
    pub const DEFAULT_GAMMA: f64 = 0.1;

    /// As [`GhostPenalty::new`] with the stress scale taken from the elastic law: μ = A_0101,
    /// the shear stiffness of its first elasticity tensor at F = I (the shear modulus of an
    /// isotropic law: λ δ_iJ δ_kL + μ (δ_ik δ_JL + δ_iL δ_Jk) at F = I gives A_0101 = μ).
    /// Errors as `new` does, and if the law cannot be evaluated at F = I.
    pub fn for_law(
        space: &LagrangeSpace<3>,
        dofs: &DofMap,
        rules: &CellRules<3>,
        gamma: f64,
        law: &impl Hyperelastic,
    ) -> Result<Self, SolverError> {
        let moduli = immergrow_material::RestModuli::of(law).map_err(|e| SolverError::InvalidParameter {
            name: "law",
            reason: format!("no stress scale at F = I: {e}"),
        })?;
        Self::new(space, dofs, rules, gamma, moduli.mu)
    }

    /// Builds the penalty of `space` on the faces `F_g` defined by `rules` and `dofs`, with the
    /// dimensionless parameter `gamma` (γ ≥ 0) and the stress scale `mu` (μ > 0, usually the
    /// shear modulus).
    ///
    /// Errors if a parameter is out of range or not finite, if `rules`, `space` and `dofs`
    /// do not belong together (different grids, a node of an active cell without unknowns), or
    /// if `dofs` was numbered on a space of a different degree in a way that is detected by
    /// missing nodes.
    pub fn new(
        space: &LagrangeSpace<3>,
        dofs: &DofMap,
        rules: &CellRules<3>,
        gamma: f64,
        mu: f64,
    ) -> Result<Self, SolverError> {
        if !(gamma.is_finite() && gamma >= 0.0) {
            return Err(SolverError::InvalidParameter {
                name: "gamma",
                reason: format!("must be finite and non-negative, got {gamma}"),
            });
        }
        if !(mu.is_finite() && mu > 0.0) {
            return Err(SolverError::InvalidParameter {
                name: "mu",
                reason: format!("must be finite and positive, got {mu}"),
            });
        }
        let grid = space.grid();
        if rules.kinds().len() != grid.n_cells() || rules.grid().cells_per_axis() != grid.cells_per_axis() {
            return Err(SolverError::Inconsistent(
                "the cell rules were built on a different grid than the space".into(),
            ));
        }
        let p = space.degree();
        if p > MAX_DEGREE {
            return Err(SolverError::Inconsistent(format!("unsupported degree {p}")));
        }
        let mut active = vec![false; grid.n_cells()];
        for &cell in dofs.active_cells() {
            match active.get_mut(cell) {
                Some(a) => *a = true,
                None => {
                    return Err(SolverError::Inconsistent(format!(
                        "active cell {cell} is not a cell of the grid"
                    )))
                }
            }
        }
        let cut = |cell: usize| rules.kinds()[cell] == CellKind::Cut;
        let faces: Vec<InteriorFace> = grid
            .interior_faces()
            .into_iter()
            .filter(|f| active[f.lower] && active[f.upper] && (cut(f.lower) || cut(f.upper)))
            .collect();

        let patch_len = (2 * p + 1) * (p + 1) * (p + 1);
        let mut patch_ranks = Vec::with_capacity(faces.len() * patch_len);
        for face in &faces {
            let first = grid.cell_multi_index(face.lower).map(|k| k * p);
            for m in patch_multi_indices(p, face.axis) {
                let node = space.node_index([first[0] + m[0], first[1] + m[1], first[2] + m[2]]);
                let rank = dofs.dof(node, 0).map(|d| d / 3).ok_or_else(|| {
                    SolverError::Inconsistent(format!(
                        "node {node} of the face between active cells {} and {} has no unknowns",
                        face.lower, face.upper
                    ))
                })?;
                patch_ranks.push(rank);
            }
        }
        let h = grid.cell_size();
        let matrices = [0, 1, 2].map(|axis| patch_matrix(p, axis, h, gamma * mu));
        let upper_only = [0, 1, 2].map(|axis| {
            patch_multi_indices(p, axis)
                .enumerate()
                .filter(|(_, m)| m[axis] > p)
                .map(|(k, _)| k)
                .collect()
        });
        let constrained = (0..dofs.n_dofs()).map(|d| dofs.is_constrained(d)).collect();
        Ok(Self {
            faces,
            patch_ranks,
            patch_len,
            upper_only,
            matrices,
            constrained,
            gamma,
            mu,
        })
    }

    /// Keeps the faces whose lower cell lies in this process's slab of `partition`: the
    /// part of a distributed run's penalty this process assembles (every face belongs to
    /// exactly one process, and needs only the classification of its cells, known to all).
    pub fn restricted_to(mut self, partition: &crate::SlabPartition) -> Self {
        let n = self.patch_len;
        let mut kept_ranks = Vec::with_capacity(self.patch_ranks.len());
        let mut kept_faces = Vec::with_capacity(self.faces.len());
        for (face, ranks) in self.faces.iter().zip(self.patch_ranks.chunks_exact(n)) {
            if partition.owns_cell(face.lower) {
                kept_faces.push(*face);
                kept_ranks.extend_from_slice(ranks);
            }
        }
        self.faces = kept_faces;
        self.patch_ranks = kept_ranks;
        self
    }

    /// Number of penalised faces `|F_g|`.
    pub fn faces(&self) -> usize {
        self.faces.len()
    }

    /// The penalised faces `F_g`, ordered by axis and then by lower cell.
    pub fn penalised_faces(&self) -> &[InteriorFace] {
        &self.faces
    }

    /// The dimensionless penalty parameter γ.
    pub fn gamma(&self) -> f64 {
        self.gamma
    }

    /// The stress scale μ.
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// Number of dofs of the [`DofMap`] the penalty was built with.
    pub fn n_dofs(&self) -> usize {
        self.constrained.len()
    }

    /// `r += G u` on every unconstrained row (constrained rows are left untouched, as in the
    /// assembled residual); `u` and `r` are dof vectors (displacement in length units, `r` in
    /// force units = stress·length²).
    ///
    /// Errors if `u` or `r` does not have [`GhostPenalty::n_dofs`] entries.
    pub fn add_to_residual(&self, u: &[f64], r: &mut [f64]) -> Result<(), SolverError> {
        self.check_len("the displacement vector", u.len())?;
        self.check_len("the residual vector", r.len())?;
        let np = self.patch_len;
        for (face, ranks) in self.faces.iter().zip(self.patch_ranks.chunks_exact(np)) {
            let m = &self.matrices[face.axis];
            for c in 0..3 {
                for (row, &ra) in m.chunks_exact(np).zip(ranks) {
                    let dof = 3 * ra + c;
                    if self.constrained[dof] {
                        continue;
                    }
                    r[dof] += row.iter().zip(ranks).map(|(g, &rb)| g * u[3 * rb + c]).sum::<f64>();
                }
            }
        }
        Ok(())
    }

    /// The penalty energy `½ uᵀ G u = ½ g(u, u)` over all dofs (constrained ones included;
    /// they are zero in a Newton iterate), in energy units (stress·length³).
    ///
    /// Errors if `u` does not have [`GhostPenalty::n_dofs`] entries.
    pub fn energy(&self, u: &[f64]) -> Result<f64, SolverError> {
        self.check_len("the displacement vector", u.len())?;
        let np = self.patch_len;
        let mut energy = 0.0;
        for (face, ranks) in self.faces.iter().zip(self.patch_ranks.chunks_exact(np)) {
            let m = &self.matrices[face.axis];
            for c in 0..3 {
                let ue: Vec<f64> = ranks.iter().map(|&r| u[3 * r + c]).collect();
                for (row, ua) in m.chunks_exact(np).zip(&ue) {
                    energy += ua * row.iter().zip(&ue).map(|(g, ub)| g * ub).sum::<f64>();
                }
            }
        }
        Ok(0.5 * energy)
    }

    /// Calls `f(row, col, value)` for every face contribution `G_{row col}` (duplicates are to
    /// be summed), skipping constrained rows and columns; units stress·length. The order is
    /// deterministic: faces in order, then component, then patch row and column.
    pub fn for_each_entry(&self, mut f: impl FnMut(usize, usize, f64)) {
        let np = self.patch_len;
        for (face, ranks) in self.faces.iter().zip(self.patch_ranks.chunks_exact(np)) {
            let m = &self.matrices[face.axis];
            for c in 0..3 {
                for (row, &ra) in m.chunks_exact(np).zip(ranks) {
                    let dr = 3 * ra + c;
                    if self.constrained[dr] {
                        continue;
                    }
                    for (&g, &rb) in row.iter().zip(ranks) {
                        let dc = 3 * rb + c;
                        if !self.constrained[dc] {
                            f(dr, dc, g);
                        }
                    }
                }
            }
        }
    }

    /// The entries of [`GhostPenalty::for_each_entry`] as faer triplets (duplicates to be
    /// summed, as `SparseColMat::try_new_from_triplets` does).
    pub fn triplets(&self) -> Vec<Triplet<u32, u32, f64>> {
        let mut out = Vec::with_capacity(self.faces.len() * 3 * self.patch_len * self.patch_len);
        self.for_each_entry(|r, c, v| out.push(Triplet::new(r as u32, c as u32, v)));
        out
    }

    /// The sparse matrix `G` alone (constrained rows and columns are zero; no unit diagonal).
    pub fn matrix(&self) -> Result<SparseColMat<u32, f64>, SolverError> {
        let n = self.n_dofs();
        SparseColMat::try_new_from_triplets(n, n, &self.triplets()).map_err(|e| SolverError::Sparse(format!("{e:?}")))
    }

    /// `K + G` as a new matrix, for an assembled tangent `k` of the same dof numbering (whose
    /// constrained rows and columns already hold the unit diagonal). Assembling with
    /// [`Problem::with_constant_form`](crate::Problem::with_constant_form) gives the same sum
    /// on the problem's cached pattern.
    ///
    /// Errors if `k` is not `n_dofs × n_dofs` or the sparse matrix cannot be built.
    pub fn add_to_matrix(&self, k: SparseColMatRef<'_, u32, f64>) -> Result<SparseColMat<u32, f64>, SolverError> {
        let n = self.n_dofs();
        if k.nrows() != n || k.ncols() != n {
            return Err(SolverError::Inconsistent(format!(
                "matrix is {}×{}, {n}×{n} expected",
                k.nrows(),
                k.ncols()
            )));
        }
        let mut triplets: Vec<Triplet<u32, u32, f64>> = k
            .triplet_iter()
            .map(|t| Triplet::new(t.row as u32, t.col as u32, *t.val))
            .collect();
        self.for_each_entry(|r, c, v| triplets.push(Triplet::new(r as u32, c as u32, v)));
        SparseColMat::try_new_from_triplets(n, n, &triplets).map_err(|e| SolverError::Sparse(format!("{e:?}")))
    }

    /// The penalty of one scalar field on the same faces, `r += G_s c` with G_s the scalar
    /// patch matrix (γ times the penalty's scale): for a field with one unknown per active
    /// node, numbered by node rank (`c` and `r` have one entry per active node). The scale is
    /// the field's own (a diffusivity for a concentration); constraints of the displacement
    /// do not apply.
    pub fn add_scalar_residual(&self, c: &[f64], r: &mut [f64]) {
        let np = self.patch_len;
        for (face, ranks) in self.faces.iter().zip(self.patch_ranks.chunks_exact(np)) {
            let m = &self.matrices[face.axis];
            for (row, &ra) in m.chunks_exact(np).zip(ranks) {
                r[ra] += row.iter().zip(ranks).map(|(g, &rb)| g * c[rb]).sum::<f64>();
            }
        }
    }

    /// Calls `f(row, col, value)` for every face contribution of the scalar penalty of
    /// [`GhostPenalty::add_scalar_residual`] (node ranks; duplicates are to be summed).
    pub fn for_each_scalar_entry(&self, mut f: impl FnMut(usize, usize, f64)) {
        let np = self.patch_len;
        for (face, ranks) in self.faces.iter().zip(self.patch_ranks.chunks_exact(np)) {
            let m = &self.matrices[face.axis];
            for (row, &ra) in m.chunks_exact(np).zip(ranks) {
                for (&g, &rb) in row.iter().zip(ranks) {
                    f(ra, rb, g);
                }
            }
        }
    }

    fn check_len(&self, what: &'static str, len: usize) -> Result<(), SolverError> {
        if len == self.n_dofs() {
            Ok(())
        } else {
            Err(SolverError::LengthMismatch {
                what,
                len,
                expected: self.n_dofs(),
            })
        }
    }
}

/// The ghost penalty as the assembler's constant form: `R += G u`, `K += G`
/// ([`Problem::with_constant_form`](crate::Problem::with_constant_form)).
impl ConstantForm for GhostPenalty {
    /// [`GhostPenalty::add_to_residual`]; vectors of the wrong length (a penalty built for
    /// another [`DofMap`]) are left untouched, which the assembler rules out by checking `u`
    /// against its own dof map and the entries of `G` against its pattern.
    fn add_residual(&self, u: &[f64], residual: &mut [f64]) {
        // The only error is a length mismatch, for which nothing is added.
        let _ = self.add_to_residual(u, residual);
    }

    fn for_each_entry(&self, f: &mut dyn FnMut(usize, usize, f64)) {
        GhostPenalty::for_each_entry(self, f);
    }

    /// Per face, every pair with a node of the upper cell that is not on the face and with
    /// a component free at both nodes (the entries of [`GhostPenalty::for_each_entry`]): the
    /// pairs within the lower cell are those of a cell the problem assembles (in a
    /// distributed run the face belongs to the process of its lower cell, see
    /// [`GhostPenalty::restricted_to`]), but the upper cell may belong to another process.
    fn for_each_coupling(&self, f: &mut dyn FnMut(usize, usize)) {
        let np = self.patch_len;
        let free = |r: usize, k: usize| !self.constrained[3 * r + k];
        for (face, ranks) in self.faces.iter().zip(self.patch_ranks.chunks_exact(np)) {
            for &a in &self.upper_only[face.axis] {
                let ra = ranks[a];
                for &rb in ranks {
                    if (0..3).any(|k| free(ra, k) && free(rb, k)) {
                        f(ra, rb);
                    }
                }
            }
        }
    }

    /// Node pair by node pair: one pattern search per pair, the three (equal) component
    /// entries from the node block.
    fn add_to_values(&self, pattern: &SparsityPattern, values: &mut [f64]) -> Result<(), (usize, usize)> {
        let np = self.patch_len;
        for (face, ranks) in self.faces.iter().zip(self.patch_ranks.chunks_exact(np)) {
            let m = &self.matrices[face.axis];
            for (row, &ra) in m.chunks_exact(np).zip(ranks) {
                for (&g, &rb) in row.iter().zip(ranks) {
                    let free = [0, 1, 2].map(|k| !self.constrained[3 * ra + k] && !self.constrained[3 * rb + k]);
                    let Some(first) = free.iter().position(|&f| f) else {
                        continue;
                    };
                    let (base, len) = pattern.node_block(ra, rb).ok_or((3 * ra + first, 3 * rb + first))?;
                    for (k, _) in free.iter().enumerate().filter(|(_, &f)| f) {
                        values[base + k * len + k] += g;
                    }
                }
            }
        }
        Ok(())
    }
}

/// Patch multi-indices (axis 0 fastest): `m[axis] ∈ 0..=2p`, `m[b] ∈ 0..=p` for `b ≠ axis`.
fn patch_multi_indices(p: usize, axis: usize) -> impl Iterator<Item = [usize; 3]> {
    let mut extent = [p + 1; 3];
    extent[axis] = 2 * p + 1;
    (0..extent[2]).flat_map(move |k| (0..extent[1]).flat_map(move |j| (0..extent[0]).map(move |i| [i, j, k])))
}

/// The scalar patch matrix of a face normal to `axis` (row-major), including the factor
/// `scale = γ μ`: `M_ab = scale Σ_j h^(2j−1)/(j!)² ∫_F J_j(φ_a) J_j(φ_b) dS` with
/// `J_j(φ) = ∂_n^j φ|_upper − ∂_n^j φ|_lower` on the face, by (p+1)² Gauss points.
fn patch_matrix(p: usize, axis: usize, h: [f64; 3], scale: f64) -> Vec<f64> {
    let (t1, t2) = match axis {
        0 => (1, 2),
        1 => (0, 2),
        _ => (0, 1),
    };
    let mut extent = [p + 1; 3];
    extent[axis] = 2 * p + 1;
    let np = extent.iter().product::<usize>();
    let patch_index = |m: [usize; 3]| m[0] + extent[0] * (m[1] + extent[1] * m[2]);
    let basis = Lagrange1dExact::new(p);
    let (points, weights) = gauss_legendre_unit(p + 1);
    let hn = h[axis];
    let mut matrix = vec![0.0; np * np];
    let mut jump = vec![0.0; np];
    for (&x1, &w1) in points.iter().zip(&weights) {
        for (&x2, &w2) in points.iter().zip(&weights) {
            let area_weight = w1 * w2 * h[t1] * h[t2];
            let v1 = basis.values(x1);
            let v2 = basis.values(x2);
            for j in 1..=p {
                // d^j/dx_n^j = h^(−j) d^j/dξ^j; the lower cell sees the face at ξ = 1,
                // the upper one at ξ = 0.
                let inv_hj = hn.powi(-(j as i32));
                let d_lower = basis.derivatives_at_end(j, 1);
                let d_upper = basis.derivatives_at_end(j, 0);
                jump.iter_mut().for_each(|x| *x = 0.0);
                for (a2, &v2a) in v2.iter().enumerate() {
                    for (a1, &v1a) in v1.iter().enumerate() {
                        let tangential = v1a * v2a;
                        for an in 0..=p {
                            let mut m = [0; 3];
                            m[t1] = a1;
                            m[t2] = a2;
                            m[axis] = an;
                            jump[patch_index(m)] -= inv_hj * d_lower[an] * tangential;
                            m[axis] = an + p;
                            jump[patch_index(m)] += inv_hj * d_upper[an] * tangential;
                        }
                    }
                }
                let factorial: f64 = (1..=j).map(|k| k as f64).product();
                let weight = scale * hn.powi(2 * j as i32 - 1) / (factorial * factorial) * area_weight;
                for (row, &ja) in matrix.chunks_exact_mut(np).zip(&jump) {
                    if ja != 0.0 {
                        for (mab, &jb) in row.iter_mut().zip(&jump) {
                            *mab += weight * ja * jb;
                        }
                    }
                }
            }
        }
    }
    symmetrise(&mut matrix, np);
    matrix
}

/// Replaces a square row-major matrix by its symmetric part, so that `G` is symmetric to the
/// last bit whatever the summation order.
fn symmetrise(matrix: &mut [f64], n: usize) {
    for a in 0..n {
        for b in a + 1..n {
            let mean = 0.5 * (matrix[a * n + b] + matrix[b * n + a]);
            matrix[a * n + b] = mean;
            matrix[b * n + a] = mean;
        }
    }
}

/// The 1-D Lagrange basis on the equispaced nodes `i/p` of `[0, 1]` (the node order of
/// `immergrow_mesh::LagrangeBasis`), with derivatives of every order at the end points.
///
/// Written in `s = p t`, where the nodes are the integers `0..=p`:
/// `L_i(s) = Π_{m≠i} (s − m)/(i − m)`, stored as monomial coefficients in `s`.
struct Lagrange1dExact {
    degree: usize,
    /// `coeffs[i][k]`: coefficient of `s^k` in `L_i`.
    coeffs: Vec<Vec<f64>>,
}

impl Lagrange1dExact {
    fn new(degree: usize) -> Self {
        let coeffs = (0..=degree)
            .map(|i| {
                let mut c = vec![1.0];
                let mut denominator = 1.0;
                for m in (0..=degree).filter(|&m| m != i) {
                    // c(s) ← c(s) (s − m)
                    let mut next = vec![0.0; c.len() + 1];
                    for (k, &ck) in c.iter().enumerate() {
                        next[k + 1] += ck;
                        next[k] -= m as f64 * ck;
                    }
                    c = next;
                    denominator *= i as f64 - m as f64;
                }
                c.iter().map(|ck| ck / denominator).collect()
            })
            .collect();
        Self { degree, coeffs }
    }

    /// `L_i(t)` for `i = 0..=p`.
    fn values(&self, t: f64) -> Vec<f64> {
        let s = self.degree as f64 * t;
        self.coeffs
            .iter()
            .map(|c| c.iter().rev().fold(0.0, |acc, ck| acc * s + ck))
            .collect()
    }

    /// `d^j L_i / dt^j` at `t = end` (0 or 1) for `i = 0..=p`.
    fn derivatives_at_end(&self, j: usize, end: usize) -> Vec<f64> {
        let p = self.degree as f64;
        let s = if end == 0 { 0.0 } else { p };
        self.coeffs
            .iter()
            .map(|c| {
                // d^j s^k/ds^j = k!/(k−j)! s^(k−j); dt = ds/p.
                let d_ds: f64 = c
                    .iter()
                    .enumerate()
                    .skip(j)
                    .map(|(k, ck)| {
                        let falling: f64 = (k - j + 1..=k).map(|x| x as f64).product();
                        ck * falling * s.powi((k - j) as i32)
                    })
                    .sum();
                d_ds * p.powi(j as i32)
            })
            .collect()
    }
}

/// Gauss–Legendre rule with `n ≥ 1` points on `[0, 1]` (points ascending, weights summing
/// to 1), by Newton's method on the Legendre three-term recurrence; exact for degree `2n − 1`.
fn gauss_legendre_unit(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut points = vec![0.0; n];
    let mut weights = vec![0.0; n];
    for k in 0..n {
        // Root k of P_n on [−1, 1], descending from near 1 (Tricomi's first guess).
        let mut x = (std::f64::consts::PI * (k as f64 + 0.75) / (n as f64 + 0.5)).cos();
        for _ in 0..100 {
            let (value, d) = legendre_with_derivative(n, x);
            let step = value / d;
            x -= step;
            if step.abs() <= 4.0 * f64::EPSILON {
                break;
            }
        }
        let (_, d) = legendre_with_derivative(n, x);
        // Mapped from [−1, 1] (weights 2/((1 − x²) P_n'²)) to [0, 1].
        points[n - 1 - k] = 0.5 * (x + 1.0);
        weights[n - 1 - k] = 1.0 / ((1.0 - x * x) * d * d);
    }
    (points, weights)
}

/// `(P_n(x), P_n'(x))` by the three-term recurrence.
fn legendre_with_derivative(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    for k in 2..=n {
        let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
        p0 = p1;
        p1 = p2;
    }
    if n == 0 {
        return (1.0, 0.0);
    }
    let d = n as f64 * (x * p1 - p0) / (x * x - 1.0);
    (p1, d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use immergrow_mesh::LagrangeBasis;

    #[test]
    fn gauss_rule_integrates_degree_2n_minus_1() {
        for n in 1..=9 {
            let (x, w) = gauss_legendre_unit(n);
            for k in 0..2 * n {
                let integral: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(k as i32)).sum();
                let exact = 1.0 / (k as f64 + 1.0);
                assert!(
                    (integral - exact).abs() < 1e-14,
                    "n = {n}, degree {k}: {integral} vs {exact}"
                );
            }
        }
    }

    #[test]
    fn one_d_basis_matches_the_mesh_basis() {
        for p in 1..=4 {
            let basis = LagrangeBasis::<1>::new(p).unwrap();
            let exact = Lagrange1dExact::new(p);
            for end in 0..2 {
                let mut values = vec![0.0; p + 1];
                let mut grads = vec![[0.0]; p + 1];
                basis.values_and_gradients([end as f64], &mut values, &mut grads);
                let mine = exact.values(end as f64);
                let d1 = exact.derivatives_at_end(1, end);
                for i in 0..=p {
                    assert!((mine[i] - values[i]).abs() < 1e-13);
                    assert!((d1[i] - grads[i][0]).abs() < 1e-11, "p {p} end {end} i {i}");
                }
                // The p-th derivative of L_i is the constant p! w_i p^p (leading coefficient).
                let dp0 = exact.derivatives_at_end(p, 0);
                let dp1 = exact.derivatives_at_end(p, 1);
                for i in 0..=p {
                    assert!((dp0[i] - dp1[i]).abs() < 1e-9 * dp0[i].abs().max(1.0));
                }
            }
        }
    }
}
