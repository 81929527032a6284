//! The assembly of a scalar field on the immersed grid (docs/model.md §15): the volume
//! terms of a [`ScalarLaw`] on the body's cell rules, its surface condition (Nitsche,
//! penalty or Robin) on the cut cells' surface rules, and the ghost penalty or the α-method.

use super::law::{row_sum_bound, ScalarLaw, ScalarPoint, SurfaceTerms};
use crate::assembly::cell_values::{CellValues, PointRule, PointValues};
use crate::nonlinear::{Assembled, NonlinearSystem};
use crate::pattern::SparsityPattern;
use crate::{
    AutoSolver, DirichletMethod, DofMap, GhostPenalty, LineSearch, LinearSolver, LuSolver, Newton, NewtonOptions,
    NewtonResult, Ordering, Predictor, SolverError,
};
use faer::sparse::SparseColMatRef;
use immergrow_geometry::CellRules;
use immergrow_mesh::LagrangeSpace;
use nalgebra::Vector3;
use rayon::prelude::*;
use std::sync::{Mutex, PoisonError};

/// Cells per parallel chunk.
const CHUNK_CELLS: usize = 2048;

/// A scalar field c with one unknown per active node of the displacement's [`DofMap`]
/// (unknown = node rank), on the same space, cells and rules, with the physics of a
/// [`ScalarLaw`]. Its residual at a configuration u (a displacement dof vector of the
/// `DofMap`, or none for the reference configuration) is, with the shape functions N_a,
///
/// ```text
/// R_a = Σ_vol w (q·∇N_a + s N_a)                                     volume terms
///     + Σ_Γ w [−(q·N) N_a − d_a (c − g) + β (c − g) N_a]            Dirichlet c = g (Nitsche)
///     + Σ_Γ w h (c − c_far) N_a                                       Robin
///     + (G c)_a                                                       ghost penalty
/// ```
///
/// with d_a = N·(∂q/∂∇c ∇N_a) and β = β̂ k/h_min, k the row-sum bound of ∂q/∂∇c at the
/// point (the penalty method keeps only the β term). The field is solved by Newton
/// ([`ScalarProblem::solve`]); a linear law converges in one iteration.
pub struct ScalarProblem<'a> {
    space: &'a LagrangeSpace<3>,
    rules: &'a CellRules<3>,
    dofs: &'a DofMap,
    law: &'a dyn ScalarLaw,
    method: DirichletMethod,
    penalty: f64,
    alpha: Option<f64>,
    ghost: Option<GhostPenalty>,
    /// Positions in the pattern's values and values of the ghost penalty's entries.
    ghost_entries: Vec<(usize, f64)>,
    /// The node couplings of the ghost penalty beyond the cells' (for the ordering).
    couplings: Vec<(usize, usize)>,
    pattern: SparsityPattern,
    newton: NewtonOptions,
    /// The linear solver of [`ScalarProblem::solve`], made at the first solve and kept, so
    /// that the ordering and the symbolic factor are computed once for the pattern (it is
    /// restarted before every solve: no factor of an earlier system carries over).
    linear: Mutex<Option<Box<dyn LinearSolver>>>,
}

impl std::fmt::Debug for ScalarProblem<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ScalarProblem")
            .field("unknowns", &self.n_dofs())
            .field("law", &self.law)
            .field("method", &self.method)
            .field("penalty", &self.penalty)
            .field("alpha", &self.alpha)
            .field("ghost_faces", &self.ghost.as_ref().map(GhostPenalty::faces))
            .finish_non_exhaustive()
    }
}

/// A solved scalar field.
#[derive(Debug, Clone)]
pub struct ScalarSolution {
    /// c at the active nodes, by node rank.
    pub values: Vec<f64>,
    /// Newton's record (one step; its residuals are the nonlinear convergence).
    pub newton: NewtonResult,
}

impl<'a> ScalarProblem<'a> {
    /// The default dimensionless penalty β̂ of the embedded Dirichlet condition (the same as
    /// the displacement's, docs/scenes.md).
    pub const DEFAULT_PENALTY: f64 = 100.0;

    /// The field of `law` on the active cells of `dofs` (with `rules` and `space` of the
    /// displacement), Nitsche with [`ScalarProblem::DEFAULT_PENALTY`], no stabilisation.
    pub fn new(
        space: &'a LagrangeSpace<3>,
        rules: &'a CellRules<3>,
        dofs: &'a DofMap,
        law: &'a dyn ScalarLaw,
    ) -> Result<Self, SolverError> {
        if rules.kinds().len() != space.grid().n_cells() {
            return Err(SolverError::Inconsistent(
                "the cell rules were built on a different grid than the space".into(),
            ));
        }
        if dofs.active_cells().is_empty() {
            return Err(SolverError::NoActiveCells {
                context: "the scalar field's body",
            });
        }
        let pattern = crate::pattern::scalar_for_dofs(space, dofs, std::iter::empty())?;
        Ok(Self {
            space,
            rules,
            dofs,
            law,
            method: DirichletMethod::Nitsche,
            penalty: Self::DEFAULT_PENALTY,
            alpha: None,
            ghost: None,
            ghost_entries: Vec::new(),
            couplings: Vec::new(),
            pattern,
            newton: NewtonOptions {
                load_steps: 1,
                predictor: Predictor::None,
                extrapolate: false,
                line_search: LineSearch::Residual,
                ..NewtonOptions::default()
            },
            linear: Mutex::new(None),
        })
    }

    /// Imposes a Dirichlet condition of the law by `method` with the dimensionless penalty
    /// β̂ > 0.
    pub fn with_dirichlet_method(self, method: DirichletMethod, penalty: f64) -> Result<Self, SolverError> {
        if !(penalty.is_finite() && penalty > 0.0) {
            return Err(SolverError::InvalidParameter {
                name: "penalty",
                reason: format!("must be finite and positive, got {penalty}"),
            });
        }
        Ok(Self {
            method,
            penalty,
            ..self
        })
    }

    /// The ghost penalty γ k Σ_F Σ_j h^(2j−1)/(j!)² ∫_F \[∂ⁿʲc\]\[∂ⁿʲv\] on the faces of the cut
    /// cells, k = [`ScalarLaw::stiffness_scale`] at the smallest cell size (docs/model.md (M66),
    /// the displacement's form for one component).
    pub fn with_ghost_penalty(mut self, gamma: f64) -> Result<Self, SolverError> {
        let scale = self.law.stiffness_scale(self.h_min());
        let ghost = GhostPenalty::new(self.space, self.dofs, self.rules, gamma, scale)?;
        let mut extra = Vec::new();
        ghost.for_each_scalar_entry(|a, b, _| extra.push((a, b)));
        extra.sort_unstable();
        extra.dedup();
        self.pattern = crate::pattern::scalar_for_dofs(self.space, self.dofs, extra.iter().copied())?;
        let mut entries = Vec::new();
        let mut missing = None;
        ghost.for_each_scalar_entry(|a, b, g| match self.pattern.position(a, b) {
            Some(pos) => entries.push((pos, g)),
            None => {
                missing.get_or_insert((a, b));
            }
        });
        if let Some((row, col)) = missing {
            return Err(SolverError::OutsidePattern {
                row,
                col,
                hint: " (the scalar ghost penalty)",
            });
        }
        self.ghost_entries = entries;
        self.ghost = Some(ghost);
        self.couplings = extra;
        Ok(self)
    }

    /// The finite cell α-method instead: the fictitious part of every cut cell with the
    /// law's terms weighted by α ∈ (0, 1] (needs rules built with the fictitious part).
    pub fn with_fictitious_material(self, alpha: f64) -> Result<Self, SolverError> {
        if !(alpha > 0.0 && alpha <= 1.0) {
            return Err(SolverError::InvalidParameter {
                name: "alpha",
                reason: format!("must lie in (0, 1], got {alpha}"),
            });
        }
        if !self.rules.has_fictitious() {
            return Err(SolverError::MissingRules {
                term: "the α-method of the scalar field",
                rules: "the fictitious part of the cut cells",
            });
        }
        Ok(Self {
            alpha: Some(alpha),
            ..self
        })
    }

    /// Newton's options for [`ScalarProblem::solve`] (default: one step, residual line
    /// search, relative tolerance 1e-10 of the terms' scale).
    pub fn with_newton(self, newton: NewtonOptions) -> Self {
        Self {
            newton: NewtonOptions {
                load_steps: 1,
                ..newton
            },
            ..self
        }
    }

    /// Number of unknowns (active nodes).
    pub fn n_dofs(&self) -> usize {
        self.dofs.active_nodes().len()
    }

    /// The law.
    pub fn law(&self) -> &'a dyn ScalarLaw {
        self.law
    }

    /// The space, the rules and the dofs the field lives on.
    pub fn discretisation(&self) -> (&'a LagrangeSpace<3>, &'a CellRules<3>, &'a DofMap) {
        (self.space, self.rules, self.dofs)
    }

    /// The pattern of the tangent (one unknown per node).
    pub fn pattern(&self) -> &SparsityPattern {
        &self.pattern
    }

    fn h_min(&self) -> f64 {
        self.space
            .grid()
            .cell_size()
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min)
    }

    /// The field at the configuration `configuration` as a [`NonlinearSystem`] for
    /// [`Newton`] (t and dt are not used: the field is quasi-static).
    pub fn at<'s>(&'s self, configuration: Option<&'s [f64]>) -> ScalarSystem<'s, 'a> {
        ScalarSystem {
            problem: self,
            configuration,
        }
    }

    /// Solves R(c) = 0 at `configuration` by Newton from `initial` (default c = 0), with a
    /// Cholesky factor in nested-dissection order (LU for a non-symmetric law).
    pub fn solve(
        &self,
        configuration: Option<&[f64]>,
        initial: Option<Vec<f64>>,
    ) -> Result<ScalarSolution, SolverError> {
        let system = self.at(configuration);
        let mut kept = self.linear.lock().unwrap_or_else(PoisonError::into_inner);
        let linear = kept.get_or_insert_with(|| system.default_linear_solver());
        linear.restart();
        let mut newton = Newton::new(&system, self.newton).linear_solver(linear.as_mut());
        if let Some(c0) = initial {
            newton = newton.initial_guess(c0);
        }
        let newton = newton.run()?;
        drop(kept);
        Ok(ScalarSolution {
            values: newton.displacement.clone(),
            newton,
        })
    }

    /// R(c) and, if `with_tangent`, dR/dc on [`ScalarProblem::pattern`], at `configuration`.
    pub fn assemble(
        &self,
        c: &[f64],
        configuration: Option<&[f64]>,
        with_tangent: bool,
    ) -> Result<Assembled, SolverError> {
        let n = self.n_dofs();
        if c.len() != n {
            return Err(SolverError::LengthMismatch {
                what: "the scalar field",
                len: c.len(),
                expected: n,
            });
        }
        if let Some(u) = configuration {
            if u.len() != self.dofs.n_dofs() {
                return Err(SolverError::LengthMismatch {
                    what: "the configuration of the scalar field",
                    len: u.len(),
                    expected: self.dofs.n_dofs(),
                });
            }
        }
        let mut residual = vec![0.0; n];
        let mut magnitudes = vec![0.0; n];
        let mut values = if with_tangent {
            vec![0.0; self.pattern.nnz()]
        } else {
            Vec::new()
        };
        for chunk in self.dofs.active_cells().chunks(CHUNK_CELLS) {
            let elements: Vec<ScalarElement> = chunk
                .par_iter()
                .map(|&cell| self.element(cell, c, configuration, with_tangent))
                .collect::<Result<_, _>>()?;
            for e in &elements {
                self.scatter(e, &mut residual, &mut magnitudes, &mut values)?;
            }
        }
        if let Some(ghost) = &self.ghost {
            let mut gc = vec![0.0; n];
            ghost.add_scalar_residual(c, &mut gc);
            for ((r, m), g) in residual.iter_mut().zip(&mut magnitudes).zip(&gc) {
                *r += g;
                *m += g.abs();
            }
            if with_tangent {
                for &(pos, g) in &self.ghost_entries {
                    values[pos] += g;
                }
            }
        }
        if residual.iter().any(|r| !r.is_finite()) {
            return Err(SolverError::NotFinite {
                what: "the scalar field's residual",
            });
        }
        Ok(Assembled {
            force_scale: magnitudes.iter().map(|m| m * m).sum::<f64>().sqrt(),
            residual,
            tangent: with_tangent.then_some(values),
        })
    }

    fn scatter(
        &self,
        e: &ScalarElement,
        residual: &mut [f64],
        magnitudes: &mut [f64],
        values: &mut [f64],
    ) -> Result<(), SolverError> {
        for (&ra, &r) in e.ranks.iter().zip(&e.residual) {
            residual[ra] += r;
            magnitudes[ra] += r.abs();
        }
        if e.matrix.is_empty() {
            return Ok(());
        }
        let m = e.ranks.len();
        for (b, &rb) in e.ranks.iter().enumerate() {
            for (a, &ra) in e.ranks.iter().enumerate() {
                let (pos, _) = self.pattern.node_block(ra, rb).ok_or(SolverError::OutsidePattern {
                    row: ra,
                    col: rb,
                    hint: " (a scalar element)",
                })?;
                values[pos] += e.matrix[a * m + b];
            }
        }
        Ok(())
    }

    /// The element of `cell`: volume terms (and the α-weighted fictitious part), then the
    /// surface condition.
    fn element(
        &self,
        cell: usize,
        c: &[f64],
        configuration: Option<&[f64]>,
        with_tangent: bool,
    ) -> Result<ScalarElement, SolverError> {
        let nodes = self.space.cell_nodes_vec(cell);
        let ranks: Vec<usize> = nodes
            .iter()
            .map(|&node| match self.dofs.node_rank(node) {
                crate::dofs::INACTIVE => Err(SolverError::Inconsistent(format!(
                    "node {node} of active cell {cell} has no rank"
                ))),
                rank => Ok(rank),
            })
            .collect::<Result<_, _>>()?;
        let displacements = configuration.map_or_else(Vec::new, |u| {
            ranks.iter().map(|&r| [u[3 * r], u[3 * r + 1], u[3 * r + 2]]).collect()
        });
        let nodal: Vec<f64> = ranks.iter().map(|&r| c[r]).collect();
        let mut values = CellValues::on_space(self.space, cell, displacements);
        let n = ranks.len();
        let mut e = ScalarElement {
            residual: vec![0.0; n],
            matrix: if with_tangent { vec![0.0; n * n] } else { Vec::new() },
            ranks,
        };
        self.add_volume(&mut values, &PointRule::volume(self.rules.volume(cell)), &nodal, &mut e)?;
        if let Some(alpha) = self.alpha {
            let rule = PointRule::weighted_volume(self.rules.fictitious_volume(cell), Some(alpha));
            self.add_volume(&mut values, &rule, &nodal, &mut e)?;
        }
        if self.rules.has_surface() {
            self.add_surface(&mut values, &nodal, &mut e)?;
        }
        Ok(e)
    }

    fn add_volume(
        &self,
        values: &mut CellValues<'_>,
        rule: &PointRule<'_>,
        nodal: &[f64],
        e: &mut ScalarElement,
    ) -> Result<(), SolverError> {
        let n = nodal.len();
        let with_tangent = !e.matrix.is_empty();
        for q in 0..rule.len() {
            let p = values.reinit_at(rule, q);
            let point = scalar_point(&p, nodal);
            let terms = self.law.volume(&point)?;
            let grads = &p.shape.grads;
            let shape = &p.shape.values;
            for a in 0..n {
                let ga = Vector3::from(grads[a]);
                e.residual[a] += p.w * (terms.flux.dot(&ga) + terms.source * shape[a]);
            }
            if with_tangent {
                for b in 0..n {
                    let gb = Vector3::from(grads[b]);
                    let dq = terms.flux_gradient * gb + terms.flux_value * shape[b];
                    let ds = terms.source_value * shape[b];
                    for a in 0..n {
                        let ga = Vector3::from(grads[a]);
                        e.matrix[a * n + b] += p.w * (dq.dot(&ga) + ds * shape[a]);
                    }
                }
            }
        }
        Ok(())
    }

    fn add_surface(
        &self,
        values: &mut CellValues<'_>,
        nodal: &[f64],
        e: &mut ScalarElement,
    ) -> Result<(), SolverError> {
        let rule = PointRule::surface(self.rules.surface(values.cell()));
        let n = nodal.len();
        let with_tangent = !e.matrix.is_empty();
        let h_min = self.h_min();
        for q in 0..rule.len() {
            let p = values.reinit_at(&rule, q);
            let point = scalar_point(&p, nodal);
            let shape = &p.shape.values;
            match self.law.surface(&point, p.normal)? {
                SurfaceTerms::Natural => {}
                SurfaceTerms::Robin { coefficient, far_value } => {
                    let wh = p.w * coefficient;
                    for a in 0..n {
                        e.residual[a] += wh * (point.value - far_value) * shape[a];
                        if with_tangent {
                            for b in 0..n {
                                e.matrix[a * n + b] += wh * shape[a] * shape[b];
                            }
                        }
                    }
                }
                SurfaceTerms::Dirichlet { value } => {
                    let terms = self.law.volume(&point)?;
                    let beta = self.penalty * row_sum_bound(&terms.flux_gradient) / h_min;
                    let gap = point.value - value;
                    let normal = Vector3::from(p.normal);
                    let nitsche = self.method == DirichletMethod::Nitsche;
                    // d_a = N·(∂q/∂∇c ∇N_a): the flux of shape function a through the surface.
                    let kn = terms.flux_gradient.transpose() * normal;
                    let d: Vec<f64> = p.shape.grads.iter().map(|g| kn.dot(&Vector3::from(*g))).collect();
                    let qn = terms.flux.dot(&normal);
                    let qc = terms.flux_value.dot(&normal);
                    for a in 0..n {
                        let mut r = beta * gap * shape[a];
                        if nitsche {
                            r -= qn * shape[a] + d[a] * gap;
                        }
                        e.residual[a] += p.w * r;
                        if with_tangent {
                            for b in 0..n {
                                let mut k = beta * shape[a] * shape[b];
                                if nitsche {
                                    k -= (d[b] + qc * shape[b]) * shape[a] + d[a] * shape[b];
                                }
                                e.matrix[a * n + b] += p.w * k;
                            }
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// c(X) at the physical point `x` (an active cell containing it, as
    /// [`DofMap::locate_active`]); `None` outside the active cells.
    pub fn value_at(&self, c: &[f64], x: [f64; 3]) -> Option<f64> {
        let (cell, xi) = self.dofs.locate_active(self.space, x)?;
        Some(nodal_value_in(self.space, self.dofs, c, cell, xi))
    }

    /// The L² error ‖c − c_exact‖ and the norm ‖c_exact‖ over the body (its volume rules).
    pub fn l2_error(&self, c: &[f64], exact: impl Fn([f64; 3]) -> f64 + Sync) -> (f64, f64) {
        let sums: Vec<(f64, f64)> = self
            .dofs
            .active_cells()
            .par_iter()
            .map(|&cell| {
                let mut values = CellValues::on_space(self.space, cell, Vec::new());
                let rule = PointRule::volume(self.rules.volume(cell));
                let nodes = self.space.cell_nodes_vec(cell);
                let nodal: Vec<f64> = nodes.iter().map(|&node| c[self.dofs.node_rank(node)]).collect();
                let mut sum = (0.0, 0.0);
                for q in 0..rule.len() {
                    let p = values.reinit_at(&rule, q);
                    let ch: f64 = nodal.iter().zip(&p.shape.values).map(|(ca, na)| ca * na).sum();
                    let ce = exact(p.x);
                    sum.0 += p.w * (ch - ce) * (ch - ce);
                    sum.1 += p.w * ce * ce;
                }
                sum
            })
            .collect();
        let (e, n) = sums.iter().fold((0.0, 0.0), |acc, s| (acc.0 + s.0, acc.1 + s.1));
        (e.sqrt(), n.sqrt())
    }
}

/// The range of a field over the body and where it falls below a threshold
/// ([`ScalarProblem::statistics`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldRange {
    /// The smallest c at the volume points of the body.
    pub min: f64,
    /// The largest c there.
    pub max: f64,
    /// The current volume ∫ J dV₀ of the points where c < the threshold (length³).
    pub volume_below: f64,
}

impl ScalarProblem<'_> {
    /// The values of c at the volume points of every active cell, with their weights
    /// (reference measure) and J of `configuration`, in active-cell order: what
    /// [`ScalarProblem::statistics`] and [`ScalarProblem::cell_means`] sum.
    fn point_values(&self, c: &[f64], configuration: Option<&[f64]>) -> Vec<Vec<(f64, f64, f64)>> {
        self.dofs
            .active_cells()
            .par_iter()
            .map(|&cell| {
                let nodes = self.space.cell_nodes_vec(cell);
                let ranks: Vec<usize> = nodes.iter().map(|&n| self.dofs.node_rank(n)).collect();
                let displacements = configuration.map_or_else(Vec::new, |u| {
                    ranks.iter().map(|&r| [u[3 * r], u[3 * r + 1], u[3 * r + 2]]).collect()
                });
                let nodal: Vec<f64> = ranks.iter().map(|&r| c[r]).collect();
                let mut values = CellValues::on_space(self.space, cell, displacements);
                let rule = PointRule::volume(self.rules.volume(cell));
                (0..rule.len())
                    .map(|q| {
                        let p = values.reinit_at(&rule, q);
                        let ch: f64 = nodal.iter().zip(&p.shape.values).map(|(ca, na)| ca * na).sum();
                        (ch, p.w, p.f.determinant())
                    })
                    .collect()
            })
            .collect()
    }

    /// The range of c over the body's volume points and the current volume where
    /// c < `threshold`, at `configuration`.
    pub fn statistics(&self, c: &[f64], configuration: Option<&[f64]>, threshold: f64) -> FieldRange {
        let mut range = FieldRange {
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            volume_below: 0.0,
        };
        for (value, w, j) in self.point_values(c, configuration).into_iter().flatten() {
            range.min = range.min.min(value);
            range.max = range.max.max(value);
            if value < threshold {
                range.volume_below += w * j;
            }
        }
        range
    }

    /// The mean of c over the volume points of every active cell (weighted), in
    /// active-cell order.
    pub fn cell_means(&self, c: &[f64]) -> Vec<f64> {
        self.point_values(c, None)
            .into_iter()
            .map(|points| {
                let (sum, weight) = points
                    .iter()
                    .fold((0.0, 0.0), |acc, (v, w, _)| (acc.0 + v * w, acc.1 + w));
                if weight > 0.0 {
                    sum / weight
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// c of every global node of the space (0 at nodes without an unknown), for output.
    pub fn nodal_values(&self, c: &[f64]) -> Vec<f64> {
        (0..self.space.n_nodes())
            .map(|node| match self.dofs.node_rank(node) {
                crate::dofs::INACTIVE => 0.0,
                rank => c[rank],
            })
            .collect()
    }
}

/// c at local coordinates `xi` of active `cell` from the nodal values `c` (by node rank).
pub(crate) fn nodal_value_in(space: &LagrangeSpace<3>, dofs: &DofMap, c: &[f64], cell: usize, xi: [f64; 3]) -> f64 {
    let mut shape = vec![0.0; space.basis().n_local()];
    space.basis().values(xi, &mut shape);
    space
        .cell_nodes_vec(cell)
        .iter()
        .zip(&shape)
        .map(|(&node, na)| na * c[dofs.node_rank(node)])
        .sum()
}

/// The field's point: c = Σ N_a c_a and ∇₀c = Σ c_a ∇N_a at the values' point.
fn scalar_point(p: &PointValues<'_>, nodal: &[f64]) -> ScalarPoint {
    let mut value = 0.0;
    let mut gradient = Vector3::zeros();
    for ((ca, na), ga) in nodal.iter().zip(&p.shape.values).zip(&p.shape.grads) {
        value += ca * na;
        gradient += Vector3::from(*ga) * *ca;
    }
    ScalarPoint {
        x: p.x,
        value,
        gradient,
        deformation: p.f,
    }
}

/// One cell's contribution.
struct ScalarElement {
    ranks: Vec<usize>,
    residual: Vec<f64>,
    /// Row-major n², empty without tangent.
    matrix: Vec<f64>,
}

/// A [`ScalarProblem`] at one configuration, as Newton sees it.
pub struct ScalarSystem<'s, 'a> {
    problem: &'s ScalarProblem<'a>,
    configuration: Option<&'s [f64]>,
}

impl NonlinearSystem for ScalarSystem<'_, '_> {
    fn n_dofs(&self) -> usize {
        self.problem.n_dofs()
    }

    fn assemble(&self, c: &[f64], _t: f64, _dt: f64, with_tangent: bool) -> Result<Assembled, SolverError> {
        self.problem.assemble(c, self.configuration, with_tangent)
    }

    fn matrix<'m>(&'m self, values: &'m [f64]) -> Result<SparseColMatRef<'m, u32, f64>, SolverError> {
        Ok(self.problem.pattern.matrix(values)?)
    }

    /// Cholesky in the nested-dissection order of the nodes, separators that cut the ghost
    /// penalty's couplings too (a fresh f64 factor per system), LU for a non-symmetric law.
    fn default_linear_solver(&self) -> Box<dyn LinearSolver> {
        if !self.problem.law.is_symmetric() {
            return Box::new(LuSolver::default());
        }
        let p = self.problem;
        let perm: Vec<usize> = crate::ordering::nested_dissection_with(p.space, p.dofs, &p.couplings)
            .chunks_exact(3)
            .map(|d| d[0] / 3)
            .collect();
        Box::new(AutoSolver::new(Ordering::Custom(perm)))
    }
}
