//! Total-Lagrangian assembly of the quasi-static balance of momentum (MATH.md §4, §6).
//!
//! With Q1–Q3 shape functions N_a on the background grid and the nodal displacements u_a,
//! at every quadrature point X of the volume rule of an active cell (physical weight
//! w = scale·ŵ, unit length³):
//! - F = I + Σ_a u_a ⊗ ∇N_a, with physical gradients ∇N_a = ∇̂N_a / h (h: cell size per axis);
//! - residual R_{a i} = Σ_qp w P_iJ(F) ∂N_a/∂X_J (unit stress·length²);
//! - tangent K_{(a i)(b k)} = Σ_qp w ∂N_a/∂X_J A_iJkL ∂N_b/∂X_L, A = ∂P/∂F (stress·length).
//!
//! Optional terms, each only where it applies (a problem without them assembles none):
//! - **finite cell α-method** ([`Problem::with_fictitious_material`]): the fictitious part
//!   of every cut cell (its Outside-phase rule) is integrated with the same material and
//!   weight α·w (Parvizian, Düster & Rank 2007);
//! - **a constant form** ([`Problem::with_constant_form`]), for the ghost penalty: a linear
//!   form with constant matrix G adds G u to R and G to K, and its couplings to the pattern;
//! - **embedded Dirichlet condition** u = g on Γ = {ψ = 0} ([`Problem::with_embedded_dirichlet`]),
//!   with the surface rules of the cut cells (reference normal N out of the body, weight w_Γ):
//!   penalty: R_{ai} += w_Γ β_h (u − g)_i N_a with β_h = β E₀ / h_min;
//!   Nitsche: additionally R_{ai} −= w_Γ (P N)_i N_a + w_Γ (A₀ : (e_i ⊗ ∇N_a)) N · (u − g),
//!   where A₀ is the material's elasticity at F = I and t = 0 and E₀ = max_i A₀_{iiii} its
//!   largest normal stiffness (λ + 2μ for an isotropic law). P is the bulk's stress: the
//!   material's P(F) for the pointwise element, P_eff with the cell's projected J̄ and π for
//!   the projected dilatation (whose tangent then couples the whole cell). The symmetric term
//!   uses A₀ rather than A(F): it multiplies u − g, which vanishes for the exact solution, so
//!   consistency is kept and no second derivative of P is needed; the tangent is then not
//!   symmetric (LU is used);
//! - **surface loads** ([`Problem::with_surface_load`]): a traction t on Γ₀ per unit reference
//!   area (contact, pressure; see [`crate::surface_load`]): R_{ai} −= w_Γ t_i N_a.
//!
//! Parallelism: rayon over chunks of [`CHUNK_CELLS`] active cells; the element vectors and
//! matrices of a chunk are scattered sequentially in cell order into the residual and into
//! the value array of the cached [`SparsityPattern`], so results are bitwise independent of
//! the thread count, and peak memory holds one chunk of element matrices.

mod predictor;
pub use predictor::GrowthPrediction;

use crate::dilatation::{
    projected_gradient, Dilatation, ModeMatrix, ModeVector, PointTerms, ProjectionBasis, Vector9, MODES,
};
use crate::mapping::{Accumulated, ReferenceMap};
use crate::partition::{Communicator, SlabPartition};
use crate::pattern::SparsityPattern;
use crate::surface_load::{SurfaceLoad, SurfacePoint};
use crate::{DofMap, SolverError};
use faer::sparse::SparseColMatRef;
use immergrow_geometry::CellRules;
use immergrow_material::{GrowthLaw, GrowthMaterial, GrowthState, Hyperelastic, MaterialPointResponse, Tensor4};
use immergrow_mesh::LagrangeSpace;
use nalgebra::Matrix3;
use rayon::prelude::*;

/// Cells per parallel chunk of element computations.
pub const CHUNK_CELLS: usize = 2048;

/// A form linear in u with a constant, symmetric matrix G (the ghost penalty).
pub trait ConstantForm: Sync {
    /// residual += G u on the rows that are not constrained.
    fn add_residual(&self, u: &[f64], residual: &mut [f64]);
    /// Calls `f(row, col, value)` for every entry of G outside constrained rows and columns
    /// (entries may repeat; they are summed).
    fn for_each_entry(&self, f: &mut dyn FnMut(usize, usize, f64));

    /// Calls `f(a, b)` for pairs of node ranks whose dofs G couples, each pair beyond those
    /// of a common cell of the problem at least once in one of its two orders (the pattern
    /// adds both). Derived from [`ConstantForm::for_each_entry`] unless a form knows better.
    fn for_each_coupling(&self, f: &mut dyn FnMut(usize, usize)) {
        let mut last = None;
        self.for_each_entry(&mut |r, c, _| {
            let pair = (r / 3, c / 3);
            if last != Some(pair) {
                last = Some(pair);
                f(pair.0, pair.1);
            }
        });
    }

    /// Adds G to `values` on `pattern`; errors with the first entry (row, col) outside it.
    /// Derived from [`ConstantForm::for_each_entry`] unless a form knows better.
    fn add_to_values(&self, pattern: &SparsityPattern, values: &mut [f64]) -> Result<(), (usize, usize)> {
        let mut outside = None;
        self.for_each_entry(&mut |r, c, v| match pattern.position(r, c) {
            Some(pos) => values[pos] += v,
            None => {
                outside.get_or_insert((r, c));
            }
        });
        outside.map_or(Ok(()), Err)
    }
}

/// How an embedded Dirichlet condition is imposed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DirichletMethod {
    /// Symmetric-in-the-limit Nitsche method (consistent).
    Nitsche,
    /// Pure penalty (error O(1/β)).
    Penalty,
}

/// The prescribed displacement g(X, t) on an embedded surface (length).
pub type SurfaceDisplacement<'a> = &'a (dyn Fn([f64; 3], f64) -> [f64; 3] + Sync);

/// An embedded Dirichlet condition u = g on the zero level set.
#[derive(Clone, Copy)]
pub struct EmbeddedDirichlet<'a> {
    /// Nitsche or penalty.
    pub method: DirichletMethod,
    /// Dimensionless penalty β (the term is β μ₀ / h_min).
    pub penalty: f64,
    /// g(X, t), at load parameter t.
    pub displacement: SurfaceDisplacement<'a>,
}

impl std::fmt::Debug for EmbeddedDirichlet<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EmbeddedDirichlet")
            .field("method", &self.method)
            .field("penalty", &self.penalty)
            .finish_non_exhaustive()
    }
}

/// Everything assembly needs: the borrowed discretisation and material, the optional terms
/// and the sparsity pattern (computed once, in [`Problem::new`] and when a term adds
/// couplings).
pub struct Problem<'a, H, L> {
    /// The displacement space (Q1, Q2 or Q3) on the background grid.
    pub space: &'a LagrangeSpace<3>,
    /// Classification and quadrature rules of the cells.
    pub rules: &'a CellRules<3>,
    /// Active dofs and constraints.
    pub dofs: &'a DofMap,
    /// The growth material.
    pub material: &'a GrowthMaterial<H, L>,
    alpha: Option<f64>,
    constant: Option<&'a dyn ConstantForm>,
    /// Positions in the pattern's value array and values of the constant form's entries.
    constant_entries: Vec<(usize, f64)>,
    /// Node-rank couplings of the constant form (for the ordering).
    couplings: Vec<(usize, usize)>,
    dirichlet: Option<EmbeddedDirichlet<'a>>,
    surface_loads: Vec<&'a dyn SurfaceLoad>,
    /// The map back to the original configuration (staged growth), if any.
    reference: Option<&'a ReferenceMap>,
    /// Global index of the first surface point of each active cell (prefix sums; one more
    /// entry than active cells), empty without surface rules.
    surface_offsets: Vec<usize>,
    /// The growth state every point starts each evaluation from (no history is stored).
    initial_state: GrowthState,
    /// Pointwise or projected J (see [`crate::dilatation`]).
    dilatation: Dilatation,
    pattern: SparsityPattern,
    /// The cells this process assembles, when not all active cells (a distributed run).
    own_cells: Option<Vec<usize>>,
    /// The processes whose parts are summed (a distributed run).
    comm: Option<&'a dyn Communicator>,
    /// The constrained dofs whose unit diagonal this process sets (those whose first active
    /// cell it owns), when not all.
    own_constrained: Option<Vec<usize>>,
}

impl<H, L> std::fmt::Debug for Problem<'_, H, L> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Problem")
            .field("dofs", &self.dofs.n_dofs())
            .field("alpha", &self.alpha)
            .field("constant_form", &self.constant.is_some())
            .field("dirichlet", &self.dirichlet)
            .field("surface_loads", &self.surface_loads.len())
            .field("dilatation", &self.dilatation)
            .field("nnz", &self.pattern.nnz())
            .finish_non_exhaustive()
    }
}

/// Output of [`Problem::assemble`].
#[derive(Debug, Clone)]
pub struct Assembled {
    /// The residual, one entry per dof (zero at constrained dofs).
    pub residual: Vec<f64>,
    /// The internal force scale S = ‖s‖₂, s_i = Σ_e |R^e_i| over every term's element
    /// contributions to the unconstrained dof i (the constant form's row (G u)_i counted as
    /// one contribution), unit stress·length²: the size of the forces that balance in R, the
    /// scale of Newton's residual criterion ‖R‖ ≤ rtol S.
    pub force_scale: f64,
    /// The tangent dR/du as values on [`Problem::pattern`] (1 on the diagonal of
    /// constrained dofs, 0 elsewhere in their rows and columns), if requested.
    pub tangent: Option<Vec<f64>>,
}

/// One process's assembly: the residual, the per-dof sums of |contributions| (see
/// [`Assembled::force_scale`]) and the tangent values.
struct LocalAssembly {
    residual: Vec<f64>,
    magnitudes: Vec<f64>,
    tangent: Option<Vec<f64>>,
}

/// ‖v‖₂.
fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// The element contribution of one cell.
struct Element {
    dofs: Vec<usize>,
    residual: Vec<f64>,
    /// Row-major (3 n_local)², present when the tangent was requested.
    matrix: Vec<f64>,
}

/// Shape gradients, F, det F and the accumulated map at one point of a cell.
type PointGradient = (Vec<[f64; 3]>, Matrix3<f64>, f64, Option<Accumulated>);

/// One quadrature point of a projected-dilatation cell (see [`crate::dilatation`]).
struct ProjectedPoint {
    /// Weight in physical volume.
    w: f64,
    /// Physical shape gradients.
    grads: Vec<[f64; 3]>,
    /// Projection basis N(X).
    n: ModeVector,
    /// The material response at F̄.
    response: MaterialPointResponse,
    terms: PointTerms,
}

/// A cell of the projected-dilatation element: its points, M⁻¹, and the coefficients of J̄
/// and of the projected pressure π in the basis.
struct ProjectedCell {
    points: Vec<ProjectedPoint>,
    basis: ProjectionBasis,
    inverse_mass: ModeMatrix,
    /// Coefficients of J̄.
    dilatation: ModeVector,
    /// Coefficients of π.
    pressure: ModeVector,
}

/// What the bulk stress at a surface point of a cell is computed from: the cell and, for the
/// projected dilatation, its projected fields and (for the tangent) their couplings.
struct SurfaceBulk<'c> {
    cell: usize,
    projected: Option<&'c ProjectedCell>,
    couplings: Option<&'c Couplings>,
}

/// G and L transposed (`[dof][k]`) and S of a projected cell (see [`ProjectedCell::couplings`]).
type Couplings = (Vec<[f64; MODES]>, Vec<[f64; MODES]>, ModeMatrix);

/// The bulk's stress at a surface point (the flux of Nitsche's consistency term).
struct SurfaceFlux {
    /// First Piola–Kirchhoff stress P (stress).
    stress: Matrix3<f64>,
    /// ∂P/∂F at the point (stress), the cell-wide fields held fixed.
    tangent: Tensor4,
    /// The projected dilatation's dependence on every dof of the cell, with the tangent.
    cell: Option<CellCoupling>,
}

/// δP at a surface point through the cell's projected fields:
/// δP = ∂P/∂J̄ δJ̄(x) + ∂P/∂π δπ(x), δJ̄(x) = Σ_c `d_jbar_dofs`[c] δu_c, likewise for π.
struct CellCoupling {
    /// ∂P/∂J̄ = g_Fj, flattened row by row.
    d_stress_d_jbar: Vector9,
    /// ∂J̄(x)/∂u_c over the element's dofs c.
    d_jbar_dofs: Vec<f64>,
    /// ∂P/∂π = J F⁻ᵀ, flattened row by row.
    d_stress_d_pi: Vector9,
    /// ∂π(x)/∂u_c over the element's dofs c.
    d_pi_dofs: Vec<f64>,
}

impl ProjectedCell {
    /// π at a point with basis values `n`.
    fn pressure_at(&self, n: &ModeVector) -> f64 {
        n.dot(&self.pressure)
    }

    /// P_eff at point `q` (its Cauchy stress is P_eff Fᵀ / J).
    fn effective_stress(&self, q: usize) -> Matrix3<f64> {
        let p = &self.points[q];
        p.terms.effective_stress(self.pressure_at(&p.n))
    }

    /// Adds residual and (with `with_tangent`) the tangent of the module docs of
    /// [`crate::dilatation`] to the element arrays.
    fn add_to(&self, with_tangent: bool, residual: &mut [f64], matrix: &mut [f64], upper: &mut [f64]) {
        for (q, p) in self.points.iter().enumerate() {
            let tangent = with_tangent.then(|| p.terms.effective_tangent(self.pressure_at(&p.n)));
            add_volume_point(
                p.w,
                &p.grads,
                &self.effective_stress(q),
                tangent.as_ref(),
                VolumeOut {
                    residual: &mut *residual,
                    matrix: &mut *matrix,
                    upper: &mut *upper,
                },
            );
        }
        if !with_tangent || self.points.is_empty() {
            return;
        }
        let m = residual.len();
        let modes = self.basis.size();
        let (g, l, s) = self.couplings(m);
        for r in 0..m {
            // (Gᵀ S)_r
            let mut gs = [0.0; MODES];
            for (k, gsk) in gs.iter_mut().enumerate().take(modes) {
                *gsk = (0..modes).map(|j| g[r][j] * s[(j, k)]).sum();
            }
            let row = &mut matrix[r * m..(r + 1) * m];
            for c in 0..m {
                let mut v = 0.0;
                for k in 0..modes {
                    v += l[r][k] * g[c][k] + g[r][k] * l[c][k] + gs[k] * g[c][k];
                }
                row[c] += v;
            }
        }
    }
}

impl ProjectedCell {
    /// The cell-coupling factors of the tangent (module docs of [`crate::dilatation`]) for
    /// `m` element dofs: G and L transposed (`[dof][k]`) and S.
    fn couplings(&self, m: usize) -> Couplings {
        let mut g = vec![[0.0; MODES]; m];
        let mut l = vec![[0.0; MODES]; m];
        let mut h = ModeMatrix::zeros();
        let mut buf = vec![0.0; m];
        for p in &self.points {
            let y = p.terms.cof * p.terms.jac;
            transposed_gradient_map(&p.grads, y.as_slice(), &mut buf);
            let mn = self.inverse_mass * p.n;
            for (gr, bv) in g.iter_mut().zip(&buf) {
                for (gk, nk) in gr.iter_mut().zip(p.n.iter()) {
                    *gk += p.w * nk * bv;
                }
            }
            transposed_gradient_map(&p.grads, p.terms.g_fj.as_slice(), &mut buf);
            for (lr, bv) in l.iter_mut().zip(&buf) {
                for (lk, mk) in lr.iter_mut().zip(mn.iter()) {
                    *lk += p.w * bv * mk;
                }
            }
            h += p.n * p.n.transpose() * (p.w * p.terms.g_jj);
        }
        (g, l, self.inverse_mass * h * self.inverse_mass)
    }

    /// The tangent applied to a field of gradient increments δF_q at the cell's points
    /// (`increments[q]`, flattened row by row) instead of to nodal displacements:
    /// Σ_q w_q Bᵀ_q A_eff,q δF_q + L (G δF) + Gᵀ (Lᵀ δF) + Gᵀ S (G δF), with
    /// (G δF)_k = Σ_q w_q N_q,k J_q c_q : δF_q and (Lᵀ δF)_k = Σ_q w_q (g_Fj,q : δF_q)(M⁻¹N_q)_k.
    /// For δF_q = B_q u it is the element tangent times u. Needs the tangent terms.
    fn tangent_action(&self, increments: &[Vector9], m: usize) -> Vec<f64> {
        let mut out = vec![0.0; m];
        let mut g_df = ModeVector::zeros();
        let mut l_df = ModeVector::zeros();
        let mut buf = vec![0.0; m];
        for (p, df) in self.points.iter().zip(increments) {
            let a = p.terms.effective_tangent(self.pressure_at(&p.n));
            let stress = a * df;
            transposed_gradient_map(&p.grads, stress.as_slice(), &mut buf);
            for (o, b) in out.iter_mut().zip(&buf) {
                *o += p.w * b;
            }
            g_df += p.n * (p.w * p.terms.jac * p.terms.cof.dot(df));
            l_df += self.inverse_mass * p.n * (p.w * p.terms.g_fj.dot(df));
        }
        let (g, l, s) = self.couplings(m);
        let s_g_df = s * g_df;
        for (r, o) in out.iter_mut().enumerate() {
            for k in 0..self.basis.size() {
                *o += l[r][k] * g_df[k] + g[r][k] * l_df[k] + g[r][k] * s_g_df[k];
            }
        }
        out
    }
}

/// Bᵀ y for a flattened 3×3 y: (Bᵀ y)_{3a+i} = Σ_J y_{iJ} ∂_J N_a.
fn transposed_gradient_map(grads: &[[f64; 3]], y: &[f64], out: &mut [f64]) {
    for (a, ga) in grads.iter().enumerate() {
        for i in 0..3 {
            out[3 * a + i] = y[3 * i] * ga[0] + y[3 * i + 1] * ga[1] + y[3 * i + 2] * ga[2];
        }
    }
}

/// Shape function values and physical gradients at one point of a cell.
struct Shape {
    values: Vec<f64>,
    grads: Vec<[f64; 3]>,
}

/// The solution at one point (see [`Problem::probe`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbeValues {
    /// Background cell holding the point.
    pub cell: usize,
    /// Displacement u (length).
    pub displacement: [f64; 3],
    /// Growth variable ϑ.
    pub theta: f64,
    /// Cauchy stress σ (stress).
    pub cauchy_stress: [[f64; 3]; 3],
    /// J = det F.
    pub jacobian: f64,
}

/// Values of a [`ProbeValues`] packed for a sum over processes: found flag, cell,
/// displacement, ϑ, σ, J.
const PROBE_VALUES: usize = 16;

impl ProbeValues {
    fn to_array(self) -> Vec<f64> {
        let mut v = vec![1.0, self.cell as f64];
        v.extend(self.displacement);
        v.push(self.theta);
        v.extend(self.cauchy_stress.iter().flatten());
        v.push(self.jacobian);
        v
    }

    /// `None` when no process found the point (flag 0).
    fn from_array(v: &[f64]) -> Option<Self> {
        if v[0] == 0.0 {
            return None;
        }
        let mut cauchy_stress = [[0.0; 3]; 3];
        for (r, row) in cauchy_stress.iter_mut().enumerate() {
            row.copy_from_slice(&v[6 + 3 * r..9 + 3 * r]);
        }
        Some(Self {
            cell: v[1] as usize,
            displacement: [v[2], v[3], v[4]],
            theta: v[5],
            cauchy_stress,
            jacobian: v[15],
        })
    }
}

/// Values of a [`CellFields`] packed for a sum over processes (all but the cell index).
const CELL_FIELD_VALUES: usize = 16;

impl CellFields {
    fn to_array(self) -> [f64; CELL_FIELD_VALUES] {
        let mut v = [0.0; CELL_FIELD_VALUES];
        v[0] = self.volume;
        v[1] = self.deformed_volume;
        v[2] = self.theta;
        v[3..12].copy_from_slice(&self.cauchy_stress);
        v[12] = self.von_mises;
        v[13] = self.jacobian;
        v[14] = self.growth_jacobian;
        v[15] = self.elastic_jacobian;
        v
    }

    fn from_array(cell: usize, v: &[f64]) -> Self {
        let mut cauchy_stress = [0.0; 9];
        cauchy_stress.copy_from_slice(&v[3..12]);
        Self {
            cell,
            volume: v[0],
            deformed_volume: v[1],
            theta: v[2],
            cauchy_stress,
            von_mises: v[12],
            jacobian: v[13],
            growth_jacobian: v[14],
            elastic_jacobian: v[15],
        }
    }
}

/// Cell averages of the output fields (see docs/output.md), over the body's quadrature points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellFields {
    /// Background cell index.
    pub cell: usize,
    /// Volume of cell ∩ body (length³).
    pub volume: f64,
    /// Deformed volume ∫ J dV (length³).
    pub deformed_volume: f64,
    /// Growth variable ϑ (first growth variable).
    pub theta: f64,
    /// Cauchy stress σ = P Fᵀ / J (stress), row-major.
    pub cauchy_stress: [f64; 9],
    /// von Mises stress √(3/2 s:s), s = dev σ (stress).
    pub von_mises: f64,
    /// J = det F.
    pub jacobian: f64,
    /// J_g = det F_g.
    pub growth_jacobian: f64,
    /// Jₑ = J / J_g.
    pub elastic_jacobian: f64,
}

impl<'a, H: Hyperelastic + Sync, L: GrowthLaw + Sync> Problem<'a, H, L> {
    /// The plain problem (no stabilisation, no embedded condition) and its pattern.
    pub fn new(
        space: &'a LagrangeSpace<3>,
        rules: &'a CellRules<3>,
        dofs: &'a DofMap,
        material: &'a GrowthMaterial<H, L>,
    ) -> Result<Self, SolverError> {
        let pattern = SparsityPattern::new(space, dofs, std::iter::empty())?;
        Self::with_pattern(space, rules, dofs, material, pattern)
    }

    fn with_pattern(
        space: &'a LagrangeSpace<3>,
        rules: &'a CellRules<3>,
        dofs: &'a DofMap,
        material: &'a GrowthMaterial<H, L>,
        pattern: SparsityPattern,
    ) -> Result<Self, SolverError> {
        let surface_offsets = if rules.has_surface() {
            let mut offsets = Vec::with_capacity(dofs.active_cells().len() + 1);
            offsets.push(0);
            for &cell in dofs.active_cells() {
                offsets.push(offsets.last().copied().unwrap_or(0) + rules.surface(cell).len());
            }
            offsets
        } else {
            Vec::new()
        };
        Ok(Self {
            space,
            rules,
            dofs,
            material,
            alpha: None,
            constant: None,
            constant_entries: Vec::new(),
            couplings: Vec::new(),
            dirichlet: None,
            surface_loads: Vec::new(),
            reference: None,
            surface_offsets,
            initial_state: GrowthState::default(),
            dilatation: Dilatation::Pointwise,
            pattern,
            own_cells: None,
            comm: None,
            own_constrained: None,
        })
    }

    /// The part of a distributed problem assembled by one process: the active cells of the
    /// process's slab in `partition` (its pattern holds only their couplings). Residuals, the growth predictor's
    /// right-hand side, cell fields, probes and L² errors are then summed over the processes
    /// of `comm` (every process gets the whole vector), while the tangent holds only this
    /// process's contributions, in the global numbering, to be summed by a distributed linear
    /// solver. A failure on one process is a failure on all.
    ///
    /// A constant form added later ([`Problem::with_constant_form`]) must hold this process's
    /// part only; surface loads and staged growth (a reference map) are not supported in a
    /// distributed run.
    pub fn new_partitioned(
        space: &'a LagrangeSpace<3>,
        rules: &'a CellRules<3>,
        dofs: &'a DofMap,
        material: &'a GrowthMaterial<H, L>,
        partition: &SlabPartition,
        comm: &'a dyn Communicator,
    ) -> Result<Self, SolverError> {
        let empty = SparsityPattern::for_cells(space, dofs, &[], std::iter::empty())?;
        Self::with_pattern(space, rules, dofs, material, empty)?.partitioned(partition, comm)
    }

    fn partitioned(mut self, partition: &SlabPartition, comm: &'a dyn Communicator) -> Result<Self, SolverError> {
        if partition.size() != comm.size() || partition.rank() != comm.rank() {
            return Err(SolverError::Inconsistent(format!(
                "partition of rank {} of {} used on rank {} of {}",
                partition.rank(),
                partition.size(),
                comm.rank(),
                comm.size()
            )));
        }
        let cells: Vec<usize> = self
            .dofs
            .active_cells()
            .iter()
            .copied()
            .filter(|&c| partition.owns_cell(c))
            .collect();
        // The unit diagonal of a constrained dof is set once: by the process of the first
        // active cell holding its node.
        let mut first_cell = vec![usize::MAX; self.dofs.active_nodes().len()];
        let mut nodes = vec![0; self.space.basis().n_local()];
        for &cell in self.dofs.active_cells() {
            self.space.cell_nodes(cell, &mut nodes);
            for &node in &nodes {
                let rank = self.dofs.node_rank(node);
                if let Some(first) = first_cell.get_mut(rank).filter(|f| **f == usize::MAX) {
                    *first = cell;
                }
            }
        }
        let constrained: Vec<usize> = (0..self.dofs.n_dofs())
            .filter(|&d| self.dofs.is_constrained(d) && partition.owns_cell(first_cell[d / 3]))
            .collect();
        self.pattern = SparsityPattern::for_cells(self.space, self.dofs, &cells, std::iter::empty())?;
        if !self.surface_offsets.is_empty() {
            self.surface_offsets = std::iter::once(0)
                .chain(cells.iter().scan(0, |sum, &cell| {
                    *sum += self.rules.surface(cell).len();
                    Some(*sum)
                }))
                .collect();
        }
        self.own_cells = Some(cells);
        self.own_constrained = Some(constrained);
        self.comm = Some(comm);
        Ok(self)
    }

    /// The active cells this problem assembles: all, or a process's own in a distributed run
    /// ([`Problem::new_partitioned`]).
    pub fn cells(&self) -> &[usize] {
        self.own_cells.as_deref().unwrap_or(self.dofs.active_cells())
    }

    /// The processes of a distributed run, if it is one.
    pub fn communicator(&self) -> Option<&'a dyn Communicator> {
        self.comm
    }

    /// The constrained dofs whose unit diagonal this process sets.
    fn constrained_diagonal(&self) -> Box<dyn Iterator<Item = usize> + '_> {
        match &self.own_constrained {
            Some(list) => Box::new(list.iter().copied()),
            None => Box::new((0..self.dofs.n_dofs()).filter(|&d| self.dofs.is_constrained(d))),
        }
    }

    /// Sums a process's part `local` (of `len` entries) over the processes of a distributed
    /// run, and passes it through otherwise. A failure on any process fails every process
    /// (with its own error, or [`SolverError::OtherProcess`]), so that all take the same path.
    pub(crate) fn sum_over_processes(
        &self,
        local: Result<Vec<f64>, SolverError>,
        len: usize,
    ) -> Result<Vec<f64>, SolverError> {
        let Some(comm) = self.comm else { return local };
        let (mut values, error) = match local {
            Ok(v) if v.len() == len => (v, None),
            Ok(v) => (
                vec![0.0; len],
                Some(SolverError::Inconsistent(format!(
                    "{} entries to sum, {len} expected",
                    v.len()
                ))),
            ),
            Err(e) => (vec![0.0; len], Some(e)),
        };
        let smaller_step = error.as_ref().is_some_and(|e| e.calls_for_smaller_step());
        values.push(f64::from(u8::from(smaller_step)));
        values.push(f64::from(u8::from(error.is_some() && !smaller_step)));
        comm.sum(&mut values)?;
        let hard = values.pop().unwrap_or(0.0) > 0.0;
        let smaller = values.pop().unwrap_or(0.0) > 0.0;
        match error {
            // Its own error, unless it asks for a smaller step where another process failed hard.
            Some(e) if !hard || !e.calls_for_smaller_step() => Err(e),
            _ if hard => Err(SolverError::OtherProcess { smaller_step: false }),
            _ if smaller => Err(SolverError::OtherProcess { smaller_step: true }),
            _ => Ok(values),
        }
    }

    /// Uses the projected-dilatation element (J replaced by its L² projection onto
    /// P_{min(k−1, 2)} per cell, [`crate::dilatation`]) or the standard pointwise one (the
    /// default). The finite cell's fictitious part, when present, stays pointwise.
    pub fn with_dilatation(mut self, dilatation: Dilatation) -> Self {
        self.dilatation = dilatation;
        self
    }

    /// The treatment of J (see [`Problem::with_dilatation`]).
    pub fn dilatation(&self) -> Dilatation {
        self.dilatation
    }

    /// Adds the finite cell α-method: the fictitious part of the cut cells with weight α
    /// (0 < α ≤ 1; typically 1e-4 … 1e-8). The rules need
    /// [`CellRules::build_fictitious`](immergrow_geometry::CellRules::build_fictitious).
    pub fn with_fictitious_material(mut self, alpha: f64) -> Result<Self, SolverError> {
        if !(alpha > 0.0 && alpha <= 1.0) {
            return Err(SolverError::InvalidParameter {
                name: "alpha",
                reason: format!("must lie in (0, 1], got {alpha}"),
            });
        }
        if !self.rules.has_fictitious() {
            return Err(SolverError::Inconsistent(
                "the α-method needs the fictitious-part rules (CellRules::build_fictitious)".into(),
            ));
        }
        self.alpha = Some(alpha);
        Ok(self)
    }

    /// Adds a constant linear form (the ghost penalty) and extends the pattern by its
    /// couplings.
    pub fn with_constant_form(mut self, form: &'a dyn ConstantForm) -> Result<Self, SolverError> {
        // Couplings first, then the entries summed per pattern position: the form's entries
        // repeat for every face that shares a dof pair, and a list of them all would outweigh
        // the tangent itself.
        let mut couplings = Vec::new();
        form.for_each_coupling(&mut |a, b| couplings.push((a.min(b), a.max(b))));
        couplings.sort_unstable();
        couplings.dedup();
        self.pattern = SparsityPattern::for_cells(self.space, self.dofs, self.cells(), couplings.iter().copied())?;
        let mut summed = vec![0.0; self.pattern.nnz()];
        form.add_to_values(&self.pattern, &mut summed).map_err(|(r, c)| {
            let hint = if self.comm.is_some() {
                " (in a distributed run, restrict the ghost penalty to this process's faces: \
                 GhostPenalty::restricted_to)"
            } else {
                ""
            };
            SolverError::Inconsistent(format!("constant-form entry ({r}, {c}) outside the pattern{hint}"))
        })?;
        let positioned: Vec<(usize, f64)> = summed
            .iter()
            .enumerate()
            .filter(|(_, v)| **v != 0.0)
            .map(|(pos, v)| (pos, *v))
            .collect();
        drop(summed);
        log::debug!(
            "constant form: {} pattern positions of {}",
            positioned.len(),
            self.pattern.nnz()
        );
        self.constant = Some(form);
        self.constant_entries = positioned;
        couplings.retain(|(a, b)| a != b);
        self.couplings = couplings;
        Ok(self)
    }

    /// Adds u = g on the zero level set by Nitsche's method or by penalty (β > 0). The rules
    /// need surface rules.
    pub fn with_embedded_dirichlet(mut self, condition: EmbeddedDirichlet<'a>) -> Result<Self, SolverError> {
        if !(condition.penalty > 0.0 && condition.penalty.is_finite()) {
            return Err(SolverError::InvalidParameter {
                name: "penalty",
                reason: format!("must be a positive number, got {}", condition.penalty),
            });
        }
        if !self.rules.has_surface() {
            return Err(SolverError::Inconsistent(
                "an embedded Dirichlet condition needs surface rules (RuleOptions::surface)".into(),
            ));
        }
        self.dirichlet = Some(condition);
        Ok(self)
    }

    /// Adds a traction on the embedded surface (contact, follower pressure, ...); several loads
    /// add up. The rules need surface rules. The loads' couplings stay within cells, so the
    /// pattern is kept.
    pub fn with_surface_load(mut self, load: &'a dyn SurfaceLoad) -> Result<Self, SolverError> {
        if self.comm.is_some() {
            return Err(SolverError::Inconsistent(
                "surface loads are not supported in a distributed run".into(),
            ));
        }
        if !self.rules.has_surface() {
            return Err(SolverError::Inconsistent(
                "a surface load needs surface rules (RuleOptions::surface)".into(),
            ));
        }
        self.surface_loads.push(load);
        Ok(self)
    }

    /// Continues from an earlier stage (MATH.md §7): the current reference configuration was
    /// reached from the original one with the accumulated deformation gradient
    /// F_acc = (∂X₀/∂x)⁻¹ of `map` (on the same space). Every material point is then evaluated
    /// at F_total = F F_acc and at its original position X₀ (for the growth field), with the
    /// energy per current reference volume W(F F_acc)/J_acc: P = P_total F_accᵀ / J_acc and
    /// A_iJkL = A_total_iMkN F_acc_JM F_acc_LN / J_acc. Cell fields and probes report the
    /// total J and the Cauchy stress of F_total.
    pub fn with_reference_map(mut self, map: &'a ReferenceMap) -> Result<Self, SolverError> {
        if self.comm.is_some() {
            return Err(SolverError::Inconsistent(
                "staged growth (a reference map) is not supported in a distributed run".into(),
            ));
        }
        if map.space().n_nodes() != self.space.n_nodes() || map.space().degree() != self.space.degree() {
            return Err(SolverError::Inconsistent(
                "the reference map lives on another space than the displacement".into(),
            ));
        }
        self.reference = Some(map);
        Ok(self)
    }

    /// X₀ at the nodes of `cell` when a reference map is set.
    fn cell_originals(&self, cell: usize) -> Option<Vec<[f64; 3]>> {
        let map = self.reference?;
        let nodes = self.space.cell_nodes_vec(cell);
        Some(nodes.iter().map(|&n| map.original_positions()[n]).collect())
    }

    /// X₀ and F_acc at a point of a cell from the cell's nodal X₀ and the shape gradients.
    fn accumulated(
        &self,
        cell: usize,
        originals: Option<&[[f64; 3]]>,
        shape: &Shape,
    ) -> Result<Option<Accumulated>, SolverError> {
        let Some(x0) = originals else { return Ok(None) };
        let mut original = [0.0; 3];
        let mut g = Matrix3::zeros();
        for ((xa, na), ga) in x0.iter().zip(&shape.values).zip(&shape.grads) {
            for r in 0..3 {
                original[r] += na * xa[r];
                for c in 0..3 {
                    g[(r, c)] += xa[r] * ga[c];
                }
            }
        }
        let f = g.try_inverse().ok_or_else(|| {
            SolverError::Inconsistent(format!(
                "the map to the original configuration is singular in cell {cell}"
            ))
        })?;
        let jacobian = f.determinant();
        Ok(Some(Accumulated {
            original,
            deformation_gradient: f,
            jacobian,
        }))
    }

    /// Number of points of the surface rules over the active cells (0 without surface
    /// rules): the range of [`SurfacePoint::index`].
    pub fn n_surface_points(&self) -> usize {
        self.surface_offsets.last().copied().unwrap_or(0)
    }

    /// Every point of the embedded surface with the solution `u` there, in index order.
    pub fn surface_points(&self, u: &[f64]) -> Result<Vec<SurfacePoint>, SolverError> {
        if self.surface_offsets.is_empty() {
            return Ok(Vec::new());
        }
        let per_cell: Vec<Vec<SurfacePoint>> = self
            .cells()
            .par_iter()
            .enumerate()
            .map(|(active, &cell)| {
                let (_, ue) = self.cell_dofs(cell, u)?;
                let nl = self.space.basis().n_local();
                let mut shape = Shape {
                    values: vec![0.0; nl],
                    grads: vec![[0.0; 3]; nl],
                };
                let surface = self.rules.surface(cell);
                Ok((0..surface.len())
                    .map(|q| self.surface_point(cell, self.surface_offsets[active] + q, q, &ue, &mut shape))
                    .collect())
            })
            .collect::<Result<_, SolverError>>()?;
        Ok(per_cell.into_iter().flatten().collect())
    }

    /// The penalty β E₀ / h_min of an embedded Dirichlet condition at the surface point `x`,
    /// and A₀ = A at F = I. E₀ = max_i A₀_iiii is the material's largest normal stiffness
    /// (λ + 2μ, the P-wave modulus, for an isotropic law; κ + 4μ/3 for the nearly
    /// incompressible one): Nitsche's symmetric term carries A₀, λ included, so a penalty
    /// scaled with μ alone stops being coercive as λ/μ grows.
    fn dirichlet_penalty(
        &self,
        condition: &EmbeddedDirichlet<'_>,
        cell: usize,
        x: [f64; 3],
        acc: Option<&Accumulated>,
        h_min: f64,
    ) -> Result<(f64, Tensor4), SolverError> {
        let a0 = self
            .point(cell, &Matrix3::identity(), x, acc, 0.0, 0.0)?
            .first_elasticity;
        Ok((condition.penalty * normal_stiffness(&a0) / h_min, a0))
    }

    /// Surface point `q` of `cell` (global index `index`); fills `shape` at it.
    fn surface_point(&self, cell: usize, index: usize, q: usize, ue: &[[f64; 3]], shape: &mut Shape) -> SurfacePoint {
        let surface = self.rules.surface(cell);
        let xi = point3(surface.points, q);
        self.shape(xi, shape);
        let mut displacement = [0.0; 3];
        for (ua, na) in ue.iter().zip(&shape.values) {
            for k in 0..3 {
                displacement[k] += na * ua[k];
            }
        }
        SurfacePoint {
            index,
            cell,
            position: self.space.grid().to_physical(cell, xi),
            normal: [
                surface.normals[3 * q],
                surface.normals[3 * q + 1],
                surface.normals[3 * q + 2],
            ],
            weight: surface.weights[q],
            displacement,
            deformation_gradient: Self::deformation_gradient(ue, &shape.grads),
        }
    }

    /// Node-rank pairs (a ≤ b, sorted) coupled by the constant form (ghost penalty): every
    /// pair it couples beyond those of a common cell is among them, each in one order; pairs
    /// within a cell may or may not be.
    pub fn extra_couplings(&self) -> &[(usize, usize)] {
        &self.couplings
    }

    /// The growth state from which every point's growth law starts (default: isotropic,
    /// ϑ = 1). A fibre or orthotropic growth tensor given here fixes the growth directions,
    /// e.g. `GrowthState::new(GrowthTensor::transversely_isotropic(1.0, fibre)?)` for growth
    /// along a uniform fibre d₀ with a prescribed ϑ.
    pub fn with_initial_growth_state(mut self, state: GrowthState) -> Self {
        self.initial_state = state;
        self
    }

    /// The sparsity pattern of the tangent.
    pub fn pattern(&self) -> &SparsityPattern {
        &self.pattern
    }

    /// The tangent as a matrix borrowing `values` (from [`Assembled::tangent`]).
    pub fn matrix<'m>(&'m self, values: &'m [f64]) -> Result<SparseColMatRef<'m, u32, f64>, SolverError> {
        self.pattern.matrix(values)
    }

    /// Whether the tangent is symmetric (false with Nitsche's method).
    pub fn is_symmetric(&self) -> bool {
        !matches!(self.dirichlet, Some(d) if d.method == DirichletMethod::Nitsche)
            && self.surface_loads.iter().all(|load| load.is_symmetric())
    }

    /// Assembles residual (and tangent when `with_tangent`) at the dof vector `u` and load
    /// parameter `t` ∈ [0, 1]; `dt` is the load increment handed to the growth law.
    ///
    /// In a distributed run the residual is the sum over the processes and the tangent this
    /// process's part (see [`Problem::new_partitioned`]).
    pub fn assemble(&self, u: &[f64], t: f64, dt: f64, with_tangent: bool) -> Result<Assembled, SolverError> {
        let local = self.assemble_local(u, t, dt, with_tangent);
        if self.comm.is_none() {
            return local.map(|a| Assembled {
                force_scale: norm(&a.magnitudes),
                residual: a.residual,
                tangent: a.tangent,
            });
        }
        // The residual and the per-dof sums of |contributions| summed in one call.
        let n = self.dofs.n_dofs();
        let (packed, tangent) = match local {
            Ok(a) => {
                let mut packed = a.residual;
                packed.extend(a.magnitudes);
                (Ok(packed), a.tangent)
            }
            Err(e) => (Err(e), None),
        };
        let mut packed = self.sum_over_processes(packed, 2 * n)?;
        let magnitudes = packed.split_off(n);
        Ok(Assembled {
            residual: packed,
            force_scale: norm(&magnitudes),
            tangent,
        })
    }

    fn assemble_local(&self, u: &[f64], t: f64, dt: f64, with_tangent: bool) -> Result<LocalAssembly, SolverError> {
        let n = self.dofs.n_dofs();
        if u.len() != n {
            return Err(SolverError::Inconsistent(format!(
                "displacement vector has {} entries, {} dofs expected",
                u.len(),
                n
            )));
        }
        let mut residual = vec![0.0; n];
        let mut magnitudes = vec![0.0; n];
        let mut values = if with_tangent {
            vec![0.0; self.pattern.nnz()]
        } else {
            Vec::new()
        };
        for (c, chunk) in self.cells().chunks(CHUNK_CELLS).enumerate() {
            let elements: Vec<Element> = chunk
                .par_iter()
                .enumerate()
                .map(|(i, &cell)| self.element(cell, c * CHUNK_CELLS + i, u, t, dt, with_tangent))
                .collect::<Result<_, _>>()?;
            for e in &elements {
                self.scatter(e, &mut residual, &mut magnitudes, &mut values, with_tangent)?;
            }
        }
        if let Some(form) = self.constant {
            let mut gu = vec![0.0; n];
            form.add_residual(u, &mut gu);
            for ((r, m), g) in residual.iter_mut().zip(&mut magnitudes).zip(&gu) {
                *r += g;
                *m += g.abs();
            }
            if with_tangent {
                for &(pos, v) in &self.constant_entries {
                    values[pos] += v;
                }
            }
        }
        if with_tangent {
            for d in self.constrained_diagonal() {
                let pos = self.pattern.position(d, d).expect("diagonal is in the pattern");
                values[pos] = 1.0;
            }
        }
        Ok(LocalAssembly {
            residual,
            magnitudes,
            tangent: with_tangent.then_some(values),
        })
    }

    /// Residual only (see [`Problem::assemble`]).
    pub fn residual(&self, u: &[f64], t: f64, dt: f64) -> Result<Vec<f64>, SolverError> {
        Ok(self.assemble(u, t, dt, false)?.residual)
    }

    fn scatter(
        &self,
        e: &Element,
        residual: &mut [f64],
        magnitudes: &mut [f64],
        values: &mut [f64],
        with_tangent: bool,
    ) -> Result<(), SolverError> {
        let m = e.dofs.len();
        for (r, &dr) in e.dofs.iter().enumerate() {
            if !self.dofs.is_constrained(dr) {
                residual[dr] += e.residual[r];
                magnitudes[dr] += e.residual[r].abs();
            }
        }
        if !with_tangent {
            return Ok(());
        }
        // Node block by node block (the element's dofs are the three of each of its nodes in
        // turn): one pattern search per pair of nodes.
        let free: Vec<bool> = e.dofs.iter().map(|&d| !self.dofs.is_constrained(d)).collect();
        for b in 0..m / 3 {
            let col_node = e.dofs[3 * b] / 3;
            for a in 0..m / 3 {
                let row_node = e.dofs[3 * a] / 3;
                let (base, len) = self.pattern.node_block(row_node, col_node).ok_or_else(|| {
                    SolverError::Inconsistent(format!("node block ({row_node}, {col_node}) outside the pattern"))
                })?;
                for k in 0..3 {
                    if !free[3 * b + k] {
                        continue;
                    }
                    let column = base + k * len;
                    for i in 0..3 {
                        if free[3 * a + i] {
                            values[column + i] += e.matrix[(3 * a + i) * m + 3 * b + k];
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// Dofs and nodal displacements of a cell.
    fn cell_dofs(&self, cell: usize, u: &[f64]) -> Result<(Vec<usize>, Vec<[f64; 3]>), SolverError> {
        let nodes = self.space.cell_nodes_vec(cell);
        let mut dofs = Vec::with_capacity(3 * nodes.len());
        let mut ue = Vec::with_capacity(nodes.len());
        for &node in &nodes {
            let rank = self.dofs.node_rank(node);
            if rank == crate::dofs::INACTIVE {
                return Err(SolverError::Inconsistent(format!(
                    "node {node} of active cell {cell} has no rank"
                )));
            }
            dofs.extend([3 * rank, 3 * rank + 1, 3 * rank + 2]);
            ue.push([u[3 * rank], u[3 * rank + 1], u[3 * rank + 2]]);
        }
        Ok((dofs, ue))
    }

    fn shape(&self, xi: [f64; 3], out: &mut Shape) {
        let h = self.space.grid().cell_size();
        self.space
            .basis()
            .values_and_gradients(xi, &mut out.values, &mut out.grads);
        for g in out.grads.iter_mut() {
            for (gj, hj) in g.iter_mut().zip(h) {
                *gj /= hj;
            }
        }
    }

    fn deformation_gradient(ue: &[[f64; 3]], grads: &[[f64; 3]]) -> Matrix3<f64> {
        let mut f = Matrix3::identity();
        for (ua, ga) in ue.iter().zip(grads) {
            for i in 0..3 {
                for j in 0..3 {
                    f[(i, j)] += ua[i] * ga[j];
                }
            }
        }
        f
    }

    fn point(
        &self,
        cell: usize,
        f: &Matrix3<f64>,
        x: [f64; 3],
        acc: Option<&Accumulated>,
        t: f64,
        dt: f64,
    ) -> Result<MaterialPointResponse, SolverError> {
        let Some(acc) = acc else {
            return self
                .material
                .material_point(f, &self.initial_state, x, t, dt)
                .map_err(|source| SolverError::Material { cell, source });
        };
        let fa = &acc.deformation_gradient;
        let mut resp = self
            .material
            .material_point(&(f * fa), &self.initial_state, acc.original, t, dt)
            .map_err(|source| SolverError::Material { cell, source })?;
        // Pull back to the current reference configuration (see `with_reference_map`).
        let mut b = Tensor4::zeros();
        for i in 0..3 {
            for jj in 0..3 {
                for m in 0..3 {
                    b[(3 * i + jj, 3 * i + m)] = fa[(jj, m)];
                }
            }
        }
        resp.first_piola_kirchhoff = resp.first_piola_kirchhoff * fa.transpose() / acc.jacobian;
        resp.first_elasticity = b * resp.first_elasticity * b.transpose() / acc.jacobian;
        resp.energy /= acc.jacobian;
        Ok(resp)
    }

    /// The projected-dilatation data of a cell from its volume rule (two passes: J̄, then
    /// the material at F̄); the tangent terms only `with_tangent`.
    fn projected_cell(
        &self,
        cell: usize,
        ue: &[[f64; 3]],
        originals: Option<&[[f64; 3]]>,
        t: f64,
        dt: f64,
        with_tangent: bool,
    ) -> Result<ProjectedCell, SolverError> {
        let nl = self.space.basis().n_local();
        let grid = self.space.grid();
        let rule = self.rules.volume(cell);
        let nq = rule.weights.len();
        let mut shape = Shape {
            values: vec![0.0; nl],
            grads: vec![[0.0; 3]; nl],
        };
        let mut xs = Vec::with_capacity(nq);
        let mut ws = Vec::with_capacity(nq);
        let mut first = Vec::with_capacity(nq);
        for (q, &w_ref) in rule.weights.iter().enumerate() {
            let xi = point3(rule.points, q);
            self.shape(xi, &mut shape);
            let f = Self::deformation_gradient(ue, &shape.grads);
            let j = f.determinant();
            if j.is_nan() || j <= 0.0 {
                return Err(SolverError::Material {
                    cell,
                    source: immergrow_material::MaterialError::NonPositiveJacobian { name: "J", value: j },
                });
            }
            let acc = self.accumulated(cell, originals, &shape)?;
            xs.push(grid.to_physical(cell, xi));
            ws.push(rule.scale * w_ref);
            first.push((shape.grads.clone(), f, j, acc));
        }
        self.projected_cell_at(cell, &xs, &ws, first, t, dt, with_tangent)
    }

    /// The projected-dilatation data of a cell from its volume points (physical `xs`,
    /// weights `ws`) with, per point, the shape gradients, a deformation gradient F with its
    /// determinant, and the accumulated map of staged growth.
    #[allow(clippy::too_many_arguments)]
    fn projected_cell_at(
        &self,
        cell: usize,
        xs: &[[f64; 3]],
        ws: &[f64],
        first: Vec<PointGradient>,
        t: f64,
        dt: f64,
        with_tangent: bool,
    ) -> Result<ProjectedCell, SolverError> {
        let grid = self.space.grid();
        let nq = ws.len();
        let degree = self.space.degree().saturating_sub(1).min(2);
        let basis = ProjectionBasis::new(degree, xs, ws, grid.cell_size());
        let inverse_mass = basis.inverse_mass(xs, ws).unwrap_or_else(ModeMatrix::zeros);
        let mut moment = ModeVector::zeros();
        for (q, x) in xs.iter().enumerate() {
            moment += basis.values(*x) * (ws[q] * first[q].2);
        }
        let coefficients = inverse_mass * moment;
        let mut points = Vec::with_capacity(nq);
        let mut pressure_moment = ModeVector::zeros();
        for (q, (grads, f, j, acc)) in first.into_iter().enumerate() {
            let n = basis.values(xs[q]);
            let j_bar = n.dot(&coefficients);
            if j_bar.is_nan() || j_bar <= 0.0 {
                return Err(SolverError::Material {
                    cell,
                    source: immergrow_material::MaterialError::NonPositiveJacobian {
                        name: "J_bar",
                        value: j_bar,
                    },
                });
            }
            let f_bar = projected_gradient(&f, j, j_bar);
            let response = self.point(cell, &f_bar, xs[q], acc.as_ref(), t, dt)?;
            let terms = PointTerms::new(
                &f,
                j_bar,
                &response.first_piola_kirchhoff,
                with_tangent.then_some(&response.first_elasticity),
            );
            pressure_moment += n * (ws[q] * terms.g_j);
            points.push(ProjectedPoint {
                w: ws[q],
                grads,
                n,
                response,
                terms,
            });
        }
        Ok(ProjectedCell {
            points,
            basis,
            inverse_mass,
            dilatation: coefficients,
            pressure: inverse_mass * pressure_moment,
        })
    }

    /// The bulk's stress at the surface point `x` (deformation gradient `f` there), the flux
    /// of Nitsche's consistency term: P(F) for the pointwise element; for the projected
    /// dilatation the cell's P_eff = g_F(F, J̄(x)) + π(x) J F⁻ᵀ, with J̄ and π the cell's
    /// projected fields evaluated at x, and (with the tangent) the derivatives through J̄ and
    /// π, which depend on every dof of the cell (module docs of [`crate::dilatation`]).
    #[allow(clippy::too_many_arguments)]
    fn surface_flux(
        &self,
        bulk: &SurfaceBulk<'_>,
        f: &Matrix3<f64>,
        x: [f64; 3],
        acc: Option<&Accumulated>,
        t: f64,
        dt: f64,
        with_tangent: bool,
    ) -> Result<SurfaceFlux, SolverError> {
        let cell = bulk.cell;
        let Some(pc) = bulk.projected else {
            let resp = self.point(cell, f, x, acc, t, dt)?;
            return Ok(SurfaceFlux {
                stress: resp.first_piola_kirchhoff,
                tangent: resp.first_elasticity,
                cell: None,
            });
        };
        let n = pc.basis.values(x);
        let (j, j_bar) = (f.determinant(), n.dot(&pc.dilatation));
        if j.is_nan() || j <= 0.0 || j_bar.is_nan() || j_bar <= 0.0 {
            return Err(SolverError::Material {
                cell,
                source: immergrow_material::MaterialError::NonPositiveJacobian {
                    name: if j.is_nan() || j <= 0.0 { "J" } else { "J_bar" },
                    value: if j.is_nan() || j <= 0.0 { j } else { j_bar },
                },
            });
        }
        let resp = self.point(cell, &projected_gradient(f, j, j_bar), x, acc, t, dt)?;
        let terms = PointTerms::new(
            f,
            j_bar,
            &resp.first_piola_kirchhoff,
            with_tangent.then_some(&resp.first_elasticity),
        );
        let pi = pc.pressure_at(&n);
        let coupling = bulk.couplings.map(|(g, l, s)| {
            // δJ̄(x) = N(x)ᵀ M⁻¹ G δu, δπ(x) = N(x)ᵀ (Lᵀ + S G) δu.
            let mn = pc.inverse_mass * n;
            let modes = pc.basis.size();
            let d_jbar_dofs = g.iter().map(|gr| (0..modes).map(|k| mn[k] * gr[k]).sum()).collect();
            let d_pi_dofs = g
                .iter()
                .zip(l)
                .map(|(gr, lr)| {
                    (0..modes)
                        .map(|k| n[k] * (lr[k] + (0..modes).map(|j| s[(k, j)] * gr[j]).sum::<f64>()))
                        .sum()
                })
                .collect();
            CellCoupling {
                d_stress_d_jbar: terms.g_fj,
                d_jbar_dofs,
                d_stress_d_pi: terms.cof * terms.jac,
                d_pi_dofs,
            }
        });
        Ok(SurfaceFlux {
            stress: terms.effective_stress(pi),
            tangent: terms.effective_tangent(pi),
            cell: coupling,
        })
    }

    fn element(
        &self,
        cell: usize,
        active: usize,
        u: &[f64],
        t: f64,
        dt: f64,
        with_tangent: bool,
    ) -> Result<Element, SolverError> {
        let nl = self.space.basis().n_local();
        let (dofs, ue) = self.cell_dofs(cell, u)?;
        let m = 3 * nl;
        let mut residual = vec![0.0; m];
        let mut matrix = if with_tangent { vec![0.0; m * m] } else { Vec::new() };
        let mut upper = if with_tangent { vec![0.0; m * m] } else { Vec::new() };
        let mut shape = Shape {
            values: vec![0.0; nl],
            grads: vec![[0.0; 3]; nl],
        };
        let grid = self.space.grid();
        let originals = self.cell_originals(cell);
        let mut volume_part = |points: &[f64],
                               weights: &[f64],
                               scale: f64,
                               residual: &mut [f64],
                               matrix: &mut [f64],
                               upper: &mut [f64]|
         -> Result<(), SolverError> {
            for (q, &w_ref) in weights.iter().enumerate() {
                let xi = point3(points, q);
                let w = scale * w_ref;
                self.shape(xi, &mut shape);
                let f = Self::deformation_gradient(&ue, &shape.grads);
                let acc = self.accumulated(cell, originals.as_deref(), &shape)?;
                let resp = self.point(cell, &f, grid.to_physical(cell, xi), acc.as_ref(), t, dt)?;
                add_volume_point(
                    w,
                    &shape.grads,
                    &resp.first_piola_kirchhoff,
                    with_tangent.then_some(&resp.first_elasticity),
                    VolumeOut {
                        residual: &mut *residual,
                        matrix: &mut *matrix,
                        upper: &mut *upper,
                    },
                );
            }
            Ok(())
        };
        let rule = self.rules.volume(cell);
        let projected = match self.dilatation {
            Dilatation::Pointwise => {
                volume_part(
                    rule.points,
                    rule.weights,
                    rule.scale,
                    &mut residual,
                    &mut matrix,
                    &mut upper,
                )?;
                None
            }
            Dilatation::Projected => {
                let projected = self.projected_cell(cell, &ue, originals.as_deref(), t, dt, with_tangent)?;
                projected.add_to(with_tangent, &mut residual, &mut matrix, &mut upper);
                Some(projected)
            }
        };
        if let Some(alpha) = self.alpha {
            let fict = self.rules.fictitious_volume(cell);
            volume_part(
                fict.points,
                fict.weights,
                alpha * fict.scale,
                &mut residual,
                &mut matrix,
                &mut upper,
            )?;
        }
        if with_tangent {
            fold_upper_blocks(&upper, &mut matrix, m);
        }
        if let Some(condition) = self.dirichlet {
            let surface = self.rules.surface(cell);
            let h_min = grid.cell_size().iter().cloned().fold(f64::INFINITY, f64::min);
            let nitsche = condition.method == DirichletMethod::Nitsche;
            // The projected element's cell-wide couplings (through J̄ and π) of the flux.
            let couplings = match (&projected, nitsche && with_tangent && !surface.is_empty()) {
                (Some(pc), true) => Some(pc.couplings(m)),
                _ => None,
            };
            for (q, &w) in surface.weights.iter().enumerate() {
                let xi = point3(surface.points, q);
                let normal = point3(surface.normals, q);
                self.shape(xi, &mut shape);
                let x = grid.to_physical(cell, xi);
                let f = Self::deformation_gradient(&ue, &shape.grads);
                let acc = self.accumulated(cell, originals.as_deref(), &shape)?;
                let (beta, a0) = self.dirichlet_penalty(&condition, cell, x, acc.as_ref(), h_min)?;
                let g = (condition.displacement)(x, t);
                let mut gap = [0.0; 3];
                for (ua, na) in ue.iter().zip(&shape.values) {
                    for k in 0..3 {
                        gap[k] += na * ua[k];
                    }
                }
                for k in 0..3 {
                    gap[k] -= g[k];
                }
                let flux = if nitsche {
                    let bulk = SurfaceBulk {
                        cell,
                        projected: projected.as_ref(),
                        couplings: couplings.as_ref(),
                    };
                    Some(self.surface_flux(&bulk, &f, x, acc.as_ref(), t, dt, with_tangent)?)
                } else {
                    None
                };
                add_surface_point(
                    w,
                    beta,
                    normal,
                    gap,
                    &shape,
                    flux.as_ref().map(|flux| (flux, &a0)),
                    with_tangent,
                    &mut residual,
                    &mut matrix,
                );
            }
        }
        if !self.surface_loads.is_empty() {
            for q in 0..self.rules.surface(cell).len() {
                let point = self.surface_point(cell, self.surface_offsets[active] + q, q, &ue, &mut shape);
                for load in &self.surface_loads {
                    if let Some(traction) = load.traction(&point, t)? {
                        add_surface_traction(
                            point.weight,
                            &traction,
                            &shape,
                            with_tangent,
                            &mut residual,
                            &mut matrix,
                        );
                    }
                }
            }
        }
        Ok(Element { dofs, residual, matrix })
    }

    /// The finite element displacement gradient-based fields averaged over each active cell
    /// (see [`CellFields`]), at the dof vector `u` and load parameter `t`.
    pub fn cell_fields(&self, u: &[f64], t: f64) -> Result<Vec<CellFields>, SolverError> {
        let local = self.cell_fields_local(u, t);
        if self.comm.is_none() {
            return local;
        }
        // Every active cell's fields, from the process that owns it.
        let active = self.dofs.active_cells();
        let packed = local.map(|fields| {
            let mut packed = vec![0.0; CELL_FIELD_VALUES * active.len()];
            for f in fields {
                let i = active.partition_point(|&c| c < f.cell);
                packed[CELL_FIELD_VALUES * i..CELL_FIELD_VALUES * (i + 1)].copy_from_slice(&f.to_array());
            }
            packed
        });
        let packed = self.sum_over_processes(packed, CELL_FIELD_VALUES * active.len())?;
        Ok(active
            .iter()
            .zip(packed.chunks_exact(CELL_FIELD_VALUES))
            .map(|(&cell, v)| CellFields::from_array(cell, v))
            .collect())
    }

    fn cell_fields_local(&self, u: &[f64], t: f64) -> Result<Vec<CellFields>, SolverError> {
        let nl = self.space.basis().n_local();
        let grid = self.space.grid();
        self.cells()
            .par_iter()
            .map(|&cell| {
                let (_, ue) = self.cell_dofs(cell, u)?;
                let mut shape = Shape {
                    values: vec![0.0; nl],
                    grads: vec![[0.0; 3]; nl],
                };
                let rule = self.rules.volume(cell);
                let originals = self.cell_originals(cell);
                let mut out = CellFields {
                    cell,
                    volume: 0.0,
                    deformed_volume: 0.0,
                    theta: 0.0,
                    cauchy_stress: [0.0; 9],
                    von_mises: 0.0,
                    jacobian: 0.0,
                    growth_jacobian: 0.0,
                    elastic_jacobian: 0.0,
                };
                let projected = match self.dilatation {
                    Dilatation::Projected => {
                        Some(self.projected_cell(cell, &ue, originals.as_deref(), t, 0.0, false)?)
                    }
                    Dilatation::Pointwise => None,
                };
                for (q, &w_ref) in rule.weights.iter().enumerate() {
                    let xi = point3(rule.points, q);
                    let w = rule.scale * w_ref;
                    self.shape(xi, &mut shape);
                    let f = Self::deformation_gradient(&ue, &shape.grads);
                    let acc = self.accumulated(cell, originals.as_deref(), &shape)?;
                    let j = f.determinant();
                    let j_total = j * acc.map_or(1.0, |a| a.jacobian);
                    let (resp, p) = match &projected {
                        Some(pc) => (pc.points[q].response, pc.effective_stress(q)),
                        None => {
                            let resp = self.point(cell, &f, grid.to_physical(cell, xi), acc.as_ref(), t, 0.0)?;
                            let p = resp.first_piola_kirchhoff;
                            (resp, p)
                        }
                    };
                    let sigma = p * f.transpose() / j;
                    let s = sigma - Matrix3::identity() * (sigma.trace() / 3.0);
                    out.volume += w;
                    out.deformed_volume += w * j;
                    out.theta += w * resp.state.growth_tensor.variables().first().copied().unwrap_or(1.0);
                    for r in 0..3 {
                        for c in 0..3 {
                            out.cauchy_stress[3 * r + c] += w * sigma[(r, c)];
                        }
                    }
                    out.von_mises += w * (1.5 * s.component_mul(&s).sum()).sqrt();
                    out.jacobian += w * j_total;
                    out.growth_jacobian += w * resp.state.growth_tensor.jacobian();
                    out.elastic_jacobian += w * resp.elastic_jacobian;
                }
                if out.volume > 0.0 {
                    let v = out.volume;
                    out.theta /= v;
                    out.cauchy_stress.iter_mut().for_each(|s| *s /= v);
                    out.von_mises /= v;
                    out.jacobian /= v;
                    out.growth_jacobian /= v;
                    out.elastic_jacobian /= v;
                }
                Ok(out)
            })
            .collect()
    }

    /// Displacement, ϑ and Cauchy stress of the finite element solution at the reference
    /// point `x` (load parameter `t`); `None` when `x` is outside the grid or its cell is
    /// not active. Whether `x` lies in the body is the caller's question (level set). On a
    /// face shared with an inactive cell, the active cell is used ([`DofMap::locate_active`]);
    /// the stress is that of the first active cell found.
    pub fn probe(&self, u: &[f64], t: f64, x: [f64; 3]) -> Result<Option<ProbeValues>, SolverError> {
        self.probe_within(u, t, x, 0.0)
    }

    /// As [`Problem::probe`], with the cell located by [`DofMap::locate_active_within`]: for a
    /// material point carried by a mapping to within `reach` cells of the active cells.
    pub fn probe_within(&self, u: &[f64], t: f64, x: [f64; 3], reach: f64) -> Result<Option<ProbeValues>, SolverError> {
        let local = self.probe_local(u, t, x, reach);
        if self.comm.is_none() {
            return local;
        }
        // From the process that owns the cell (one cell is found, the same everywhere).
        let packed = local.map(|found| found.map_or_else(|| vec![0.0; PROBE_VALUES], |p| p.to_array()));
        let packed = self.sum_over_processes(packed, PROBE_VALUES)?;
        Ok(ProbeValues::from_array(&packed))
    }

    fn probe_local(&self, u: &[f64], t: f64, x: [f64; 3], reach: f64) -> Result<Option<ProbeValues>, SolverError> {
        let Some((cell, xi)) = self.dofs.locate_active_within(self.space, x, reach) else {
            return Ok(None);
        };
        if self.own_cells.is_some() && self.cells().binary_search(&cell).is_err() {
            return Ok(None);
        }
        let nl = self.space.basis().n_local();
        let (_, ue) = self.cell_dofs(cell, u)?;
        let mut shape = Shape {
            values: vec![0.0; nl],
            grads: vec![[0.0; 3]; nl],
        };
        self.shape(xi, &mut shape);
        let mut displacement = [0.0; 3];
        for (ua, na) in ue.iter().zip(&shape.values) {
            for k in 0..3 {
                displacement[k] += na * ua[k];
            }
        }
        let f = Self::deformation_gradient(&ue, &shape.grads);
        let originals = self.cell_originals(cell);
        let acc = self.accumulated(cell, originals.as_deref(), &shape)?;
        let (resp, p) = match self.dilatation {
            Dilatation::Pointwise => {
                let resp = self.point(cell, &f, x, acc.as_ref(), t, 0.0)?;
                let p = resp.first_piola_kirchhoff;
                (resp, p)
            }
            Dilatation::Projected => {
                let pc = self.projected_cell(cell, &ue, originals.as_deref(), t, 0.0, false)?;
                let n = pc.basis.values(x);
                let (j, j_bar) = (f.determinant(), n.dot(&pc.dilatation));
                let resp = self.point(cell, &projected_gradient(&f, j, j_bar), x, acc.as_ref(), t, 0.0)?;
                let terms = PointTerms::new(&f, j_bar, &resp.first_piola_kirchhoff, None);
                let p = terms.effective_stress(pc.pressure_at(&n));
                (resp, p)
            }
        };
        let sigma = p * f.transpose() / f.determinant();
        let mut cauchy_stress = [[0.0; 3]; 3];
        for (r, row) in cauchy_stress.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = sigma[(r, c)];
            }
        }
        Ok(Some(ProbeValues {
            cell,
            displacement,
            theta: resp.state.growth_tensor.variables().first().copied().unwrap_or(1.0),
            cauchy_stress,
            jacobian: f.determinant() * acc.map_or(1.0, |a| a.jacobian),
        }))
    }

    /// ∫_body |u_h − u_ref|² dV and ∫_body |u_ref|² dV with the problem's volume rules
    /// (length⁵): the squared L² error against a reference displacement.
    pub fn l2_error_squared(
        &self,
        u: &[f64],
        reference: &(dyn Fn([f64; 3]) -> [f64; 3] + Sync),
    ) -> Result<(f64, f64), SolverError> {
        let nl = self.space.basis().n_local();
        let grid = self.space.grid();
        let parts: Result<Vec<(f64, f64)>, SolverError> = self
            .cells()
            .par_iter()
            .map(|&cell| {
                let (_, ue) = self.cell_dofs(cell, u)?;
                let mut values = vec![0.0; nl];
                let rule = self.rules.volume(cell);
                let (mut err, mut norm) = (0.0, 0.0);
                for (q, &w_ref) in rule.weights.iter().enumerate() {
                    let xi = point3(rule.points, q);
                    self.space.basis().values(xi, &mut values);
                    let r = reference(grid.to_physical(cell, xi));
                    for k in 0..3 {
                        let uh: f64 = ue.iter().zip(&values).map(|(ua, na)| ua[k] * na).sum();
                        err += rule.scale * w_ref * (uh - r[k]).powi(2);
                        norm += rule.scale * w_ref * r[k].powi(2);
                    }
                }
                Ok((err, norm))
            })
            .collect();
        let sums = parts.map(|parts| {
            let (e, n) = parts.iter().fold((0.0, 0.0), |(a, b), (c, d)| (a + c, b + d));
            vec![e, n]
        });
        let sums = self.sum_over_processes(sums, 2)?;
        Ok((sums[0], sums[1]))
    }
}

/// The largest normal stiffness max_i A_iiii of an elasticity tensor (stress): λ + 2μ for
/// an isotropic law at F = I.
fn normal_stiffness(a: &Tensor4) -> f64 {
    (0..3).map(|i| a[(4 * i, 4 * i)]).fold(f64::NEG_INFINITY, f64::max)
}

/// Point (or vector) `q` of a packed array of 3-vectors.
fn point3(packed: &[f64], q: usize) -> [f64; 3] {
    [packed[3 * q], packed[3 * q + 1], packed[3 * q + 2]]
}

/// Adds one volume point: R_{ai} += w P_iJ ∂_J N_a, K += w ∂_J N_a A_iJkL ∂_L N_b.
///
/// With a major-symmetric A (A_iJkL = A_kLiJ, every hyperelastic law; checked to round-off)
/// only the node blocks b ≥ a are computed, into `upper`, to be mirrored by
/// [`fold_upper_blocks`]; otherwise the whole matrix goes into `matrix`.
fn add_volume_point(w: f64, grads: &[[f64; 3]], p: &Matrix3<f64>, aa: Option<&Tensor4>, out: VolumeOut<'_>) {
    let VolumeOut {
        residual,
        matrix,
        upper,
    } = out;
    let m = 3 * grads.len();
    for (a, ga) in grads.iter().enumerate() {
        for i in 0..3 {
            residual[3 * a + i] += w * (p[(i, 0)] * ga[0] + p[(i, 1)] * ga[1] + p[(i, 2)] * ga[2]);
        }
    }
    let Some(aa) = aa else { return };
    let symmetric = is_major_symmetric(aa);
    let target: &mut [f64] = if symmetric { upper } else { matrix };
    for (a, ga) in grads.iter().enumerate() {
        let first = if symmetric { a } else { 0 };
        for i in 0..3 {
            // c_kL = w Σ_J ∇N_a,J A_iJkL
            let mut c = [[0.0; 3]; 3];
            for (k, ck) in c.iter_mut().enumerate() {
                for (l, ckl) in ck.iter_mut().enumerate() {
                    *ckl = w * (0..3).map(|j| ga[j] * aa[(3 * i + j, 3 * k + l)]).sum::<f64>();
                }
            }
            let row = (3 * a + i) * m;
            let entries = &mut target[row + 3 * first..row + m];
            for (block, gb) in entries.chunks_exact_mut(3).zip(&grads[first..]) {
                for (entry, ck) in block.iter_mut().zip(&c) {
                    *entry += ck[0] * gb[0] + ck[1] * gb[1] + ck[2] * gb[2];
                }
            }
        }
    }
}

/// The element arrays a volume point adds to: the residual, the full matrix and the node
/// blocks b ≥ a of the symmetric points (row-major (3 n_local)² each).
struct VolumeOut<'a> {
    residual: &'a mut [f64],
    matrix: &'a mut [f64],
    upper: &'a mut [f64],
}

/// Whether A_iJkL = A_kLiJ to round-off (relative 1e-13 of the largest entry).
fn is_major_symmetric(aa: &Tensor4) -> bool {
    let scale = aa.amax();
    (0..9).all(|r| (r + 1..9).all(|s| (aa[(r, s)] - aa[(s, r)]).abs() <= 1e-13 * scale))
}

/// Adds the node blocks b ≥ a of `upper` to `matrix` and their transposes to the blocks
/// b < a (`m` element dofs, three per node).
fn fold_upper_blocks(upper: &[f64], matrix: &mut [f64], m: usize) {
    for r in 0..m {
        for c in 0..m {
            let v = if c / 3 >= r / 3 {
                upper[r * m + c]
            } else {
                upper[c * m + r]
            };
            matrix[r * m + c] += v;
        }
    }
}

/// Adds one surface point of the embedded Dirichlet condition (see the module docs).
/// `nitsche` carries the bulk's stress at the point and A₀.
#[allow(clippy::too_many_arguments)]
fn add_surface_point(
    w: f64,
    beta: f64,
    normal: [f64; 3],
    gap: [f64; 3],
    shape: &Shape,
    nitsche: Option<(&SurfaceFlux, &Tensor4)>,
    with_tangent: bool,
    residual: &mut [f64],
    matrix: &mut [f64],
) {
    let nl = shape.values.len();
    let m = 3 * nl;
    // Penalty.
    for (a, &na) in shape.values.iter().enumerate() {
        for i in 0..3 {
            residual[3 * a + i] += w * beta * gap[i] * na;
        }
    }
    if with_tangent {
        for (a, &na) in shape.values.iter().enumerate() {
            for (b, &nb) in shape.values.iter().enumerate() {
                for i in 0..3 {
                    matrix[(3 * a + i) * m + 3 * b + i] += w * beta * na * nb;
                }
            }
        }
    }
    let Some((flux, a0)) = nitsche else { return };
    let p = flux.stress;
    let aa = &flux.tangent;
    // t0[a][i][k] = Σ_{J,L} A0_{kL iJ} ∂_J N_a N_L: traction of the test field e_i N_a, component k.
    let mut t0 = vec![[[0.0; 3]; 3]; nl];
    for (a, ga) in shape.grads.iter().enumerate() {
        for i in 0..3 {
            for k in 0..3 {
                let mut s = 0.0;
                for l in 0..3 {
                    for j in 0..3 {
                        s += a0[(3 * k + l, 3 * i + j)] * ga[j] * normal[l];
                    }
                }
                t0[a][i][k] = s;
            }
        }
    }
    for (a, &na) in shape.values.iter().enumerate() {
        for i in 0..3 {
            let pn = p[(i, 0)] * normal[0] + p[(i, 1)] * normal[1] + p[(i, 2)] * normal[2];
            let sym: f64 = (0..3).map(|k| t0[a][i][k] * gap[k]).sum();
            residual[3 * a + i] -= w * (pn * na + sym);
        }
    }
    if !with_tangent {
        return;
    }
    for (a, &na) in shape.values.iter().enumerate() {
        for i in 0..3 {
            let row = (3 * a + i) * m;
            for (b, (&nb, gb)) in shape.values.iter().zip(&shape.grads).enumerate() {
                for k in 0..3 {
                    // consistency: N_a Σ_{J,L} A_iJkL N_J ∂_L N_b
                    let mut c = 0.0;
                    for j in 0..3 {
                        for l in 0..3 {
                            c += aa[(3 * i + j, 3 * k + l)] * normal[j] * gb[l];
                        }
                    }
                    matrix[row + 3 * b + k] -= w * (na * c + nb * t0[a][i][k]);
                }
            }
        }
    }
    if let Some(coupling) = &flux.cell {
        // (∂P/∂J̄ N)_i and (∂P/∂π N)_i times the cell-wide derivatives of J̄(x) and π(x).
        let along_normal =
            |v: &Vector9, i: usize| v[3 * i] * normal[0] + v[3 * i + 1] * normal[1] + v[3 * i + 2] * normal[2];
        for (a, &na) in shape.values.iter().enumerate() {
            for i in 0..3 {
                let (dj, dp) = (
                    along_normal(&coupling.d_stress_d_jbar, i),
                    along_normal(&coupling.d_stress_d_pi, i),
                );
                let row = &mut matrix[(3 * a + i) * m..(3 * a + i + 1) * m];
                for ((entry, jc), pc) in row.iter_mut().zip(&coupling.d_jbar_dofs).zip(&coupling.d_pi_dofs) {
                    *entry -= w * na * (dj * jc + dp * pc);
                }
            }
        }
    }
}

/// Adds one point of a surface load: R_{ai} −= w t_i N_a and its tangent (see
/// [`crate::surface_load`]).
fn add_surface_traction(
    w: f64,
    load: &crate::surface_load::SurfaceTraction,
    shape: &Shape,
    with_tangent: bool,
    residual: &mut [f64],
    matrix: &mut [f64],
) {
    let m = 3 * shape.values.len();
    for (a, &na) in shape.values.iter().enumerate() {
        for i in 0..3 {
            residual[3 * a + i] -= w * load.traction[i] * na;
        }
    }
    if !with_tangent {
        return;
    }
    for (a, &na) in shape.values.iter().enumerate() {
        for i in 0..3 {
            let row = (3 * a + i) * m;
            for (b, (&nb, gb)) in shape.values.iter().zip(&shape.grads).enumerate() {
                for k in 0..3 {
                    let mut d = load.d_displacement[i][k] * nb;
                    if let Some(dg) = &load.d_gradient {
                        d += dg[i][3 * k] * gb[0] + dg[i][3 * k + 1] * gb[1] + dg[i][3 * k + 2] * gb[2];
                    }
                    matrix[row + 3 * b + k] -= w * na * d;
                }
            }
        }
    }
}
