//! Total-Lagrangian assembly of the quasi-static balance of momentum (docs/model.md (M18)–(M20), §8–§11).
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
//!
//! # Layout
//! Every term reaches its quadrature points through one type, `CellValues` (the role of
//! deal.II's `FEValues` / `NonMatching::FEValues`): for a cell and one of its rules it gives,
//! per point, X, the weight, the normal (surface rules), the shape values and gradients, F,
//! and on request u and the accumulated map of staged growth. The files hold one term each:
//! - this file: [`Problem`], its builder, the public types;
//! - `driver`: the loops over cells and the composition of an element from its terms;
//! - `cell_values`: `CellValues` and the rules' points;
//! - `elasticity`: the volume term (the body's rule, and the fictitious part of the α-method
//!   with its weight factor);
//! - `projected`: the projected-dilatation cell;
//! - `nitsche`: the embedded Dirichlet condition (Nitsche and penalty);
//! - `surface`: surface loads ([`SurfaceLoad`]: contact, pressure) and the surface points;
//! - `staged`: the accumulated reference map and the material evaluated through it;
//! - `distributed`: a process's part of a distributed problem and the sums over processes;
//! - `postprocess`: cell fields, probes, L² errors;
//! - `predictor`: the growth predictor.
//!
//! The terms are plain methods called in turn by the element (`driver`), not objects behind
//! a common trait: they share per-cell state (the projected cell feeds Nitsche's flux, the
//! symmetric volume blocks are mirrored before the surface terms), which a trait would have
//! to pass through an untyped context.

pub(crate) mod cell_values;
mod distributed;
mod driver;
mod elasticity;
mod nitsche;
mod postprocess;
mod predictor;
mod projected;
mod staged;
mod surface;

pub use postprocess::{CellFields, ProbeValues};
pub use predictor::GrowthPrediction;

use crate::dilatation::Dilatation;
use crate::history::GrowthHistory;
use crate::mapping::ReferenceMap;
use crate::partition::Communicator;
use crate::pattern::SparsityPattern;
use crate::surface_load::SurfaceLoad;
use crate::{DofMap, SolverError};
use faer::sparse::SparseColMatRef;
use immergrow_geometry::CellRules;
use immergrow_material::{GrowthLaw, GrowthMaterial, GrowthState, Hyperelastic};
use immergrow_mesh::LagrangeSpace;

/// Cells per parallel chunk of element computations.
pub const CHUNK_CELLS: usize = 2048;

/// Scalar fields a [`Problem`] couples to its growth law at most.
pub const MAX_COUPLED_FIELDS: usize = 4;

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
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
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
    /// Dimensionless penalty β̂ (the term is β̂ E₀ / h_min, docs/model.md (M34)).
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
    /// The growth state every point starts from before any history (the law's own when
    /// `None`).
    initial_state: Option<GrowthState>,
    /// The committed growth states of an evolving law ([`crate::history`]); `None`: every
    /// evaluation starts from the initial state (prescribed growth).
    history: Option<&'a GrowthHistory>,
    /// Scalar fields the growth law reads at its points
    /// ([`GrowthLaw::update_with_fields`](immergrow_material::GrowthLaw::update_with_fields)),
    /// in the order coupled.
    coupled_fields: Vec<&'a crate::scalar::CoupledField>,
    /// The growth law sees the time t₀ + T·t for the load parameter t (0 and 1: t itself).
    time_offset: f64,
    time_scale: f64,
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

pub use crate::nonlinear::Assembled;

/// What one evaluation of the terms is at: the load parameter t, the increment dt handed to
/// the growth law, and whether the tangent is wanted.
#[derive(Debug, Clone, Copy)]
struct Evaluation {
    t: f64,
    dt: f64,
    with_tangent: bool,
}

impl<'a, H: Hyperelastic + Sync, L: GrowthLaw + Sync> Problem<'a, H, L> {
    /// The plain problem (no stabilisation, no embedded condition) and its pattern.
    pub fn new(
        space: &'a LagrangeSpace<3>,
        rules: &'a CellRules<3>,
        dofs: &'a DofMap,
        material: &'a GrowthMaterial<H, L>,
    ) -> Result<Self, SolverError> {
        let pattern = crate::pattern::for_dofs(space, dofs, std::iter::empty())?;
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
            initial_state: None,
            history: None,
            coupled_fields: Vec::new(),
            time_offset: 0.0,
            time_scale: 1.0,
            dilatation: Dilatation::Pointwise,
            pattern,
            own_cells: None,
            comm: None,
            own_constrained: None,
        })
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
            return Err(SolverError::MissingRules {
                term: "the α-method",
                rules: "the fictitious-part rules (CellRules::build_fictitious)",
            });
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
        self.pattern = crate::pattern::for_cells(self.space, self.dofs, self.cells(), couplings.iter().copied())?;
        let mut summed = vec![0.0; self.pattern.nnz()];
        form.add_to_values(&self.pattern, &mut summed).map_err(|(r, c)| {
            let hint = if self.comm.is_some() {
                " (in a distributed run, restrict the ghost penalty to this process's faces: \
                 GhostPenalty::restricted_to)"
            } else {
                ""
            };
            SolverError::OutsidePattern { row: r, col: c, hint }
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

    /// Whether an embedded Dirichlet condition ([`Problem::with_embedded_dirichlet`]) holds
    /// the body.
    pub fn has_embedded_dirichlet(&self) -> bool {
        self.dirichlet.is_some()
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
            return Err(SolverError::MissingRules {
                term: "an embedded Dirichlet condition",
                rules: "surface rules (RuleOptions::surface)",
            });
        }
        self.dirichlet = Some(condition);
        Ok(self)
    }

    /// Adds a traction on the embedded surface (contact, follower pressure, ...); several loads
    /// add up. The rules need surface rules. The loads' couplings stay within cells, so the
    /// pattern is kept.
    pub fn with_surface_load(mut self, load: &'a dyn SurfaceLoad) -> Result<Self, SolverError> {
        if self.comm.is_some() {
            return Err(SolverError::NotDistributed {
                feature: "a surface load",
            });
        }
        if !self.rules.has_surface() {
            return Err(SolverError::MissingRules {
                term: "a surface load",
                rules: "surface rules (RuleOptions::surface)",
            });
        }
        self.surface_loads.push(load);
        Ok(self)
    }

    /// Continues from an earlier stage (docs/model.md (M57), (M58)): the current reference configuration was
    /// reached from the original one with the accumulated deformation gradient
    /// F_acc = (∂X₀/∂x)⁻¹ of `map` (on the same space). Every material point is then evaluated
    /// at F_total = F F_acc and at its original position X₀ (for the growth field), with the
    /// energy per current reference volume W(F F_acc)/J_acc: P = P_total F_accᵀ / J_acc and
    /// A_iJkL = A_total_iMkN F_acc_JM F_acc_LN / J_acc. Cell fields and probes report the
    /// total J and the Cauchy stress of F_total.
    pub fn with_reference_map(mut self, map: &'a ReferenceMap) -> Result<Self, SolverError> {
        if self.comm.is_some() {
            return Err(SolverError::NotDistributed {
                feature: "staged growth (a reference map)",
            });
        }
        if map.space().n_nodes() != self.space.n_nodes() || map.space().degree() != self.space.degree() {
            return Err(SolverError::Inconsistent(
                "the reference map lives on another space than the displacement".into(),
            ));
        }
        self.reference = Some(map);
        Ok(self)
    }

    /// Node-rank pairs (a ≤ b, sorted) coupled by the constant form (ghost penalty): every
    /// pair it couples beyond those of a common cell is among them, each in one order; pairs
    /// within a cell may or may not be.
    pub fn extra_couplings(&self) -> &[(usize, usize)] {
        &self.couplings
    }

    /// Stores the growth state of every volume point in `history` between steps, for a
    /// growth law with an evolution equation (docs/model.md (M15)): each evaluation starts
    /// from the committed states, and [`NonlinearSystem::commit_step`](crate::NonlinearSystem::commit_step)
    /// commits the converged ones. Without it, every evaluation starts from the initial state,
    /// which is right for prescribed growth only. The growth predictor is not used with a
    /// history (its stress-free grown state is that of prescribed growth).
    ///
    /// Errors if `history` was built for other active cells or volume rules.
    pub fn with_growth_history(mut self, history: &'a GrowthHistory) -> Result<Self, SolverError> {
        if self.comm.is_some() {
            return Err(SolverError::NotDistributed {
                feature: "a growth history (evolving growth)",
            });
        }
        history.check_layout(self.rules, self.dofs)?;
        self.history = Some(history);
        Ok(self)
    }

    /// Couples a scalar field (one value per active node, by node rank, on this problem's
    /// space) to the growth law: at every point the law's
    /// [`update_with_fields`](immergrow_material::GrowthLaw::update_with_fields) gets the
    /// values of the coupled fields there, this one at index = the number coupled before.
    ///
    /// Errors if `field` does not have one value per active node.
    pub fn with_coupled_field(mut self, field: &'a crate::scalar::CoupledField) -> Result<Self, SolverError> {
        let expected = self.dofs.active_nodes().len();
        if field.len() != expected {
            return Err(SolverError::LengthMismatch {
                what: "the coupled field",
                len: field.len(),
                expected,
            });
        }
        if self.coupled_fields.len() == MAX_COUPLED_FIELDS {
            return Err(SolverError::InvalidParameter {
                name: "coupled fields",
                reason: format!("at most {MAX_COUPLED_FIELDS} fields can be coupled"),
            });
        }
        self.coupled_fields.push(field);
        Ok(self)
    }

    /// The growth law's time for the load parameter t ∈ [0, 1]: T·t, and T·dt for a step dt
    /// (T > 0, in the law's time unit): a run over the physical time (0, T]. Default 1.
    pub fn with_time_scale(mut self, end_time: f64) -> Result<Self, SolverError> {
        if !(end_time.is_finite() && end_time > 0.0) {
            return Err(SolverError::InvalidParameter {
                name: "end_time",
                reason: format!("must be a positive number, got {end_time}"),
            });
        }
        self.time_scale = end_time;
        Ok(self)
    }

    /// The growth law's time for the load parameter t ∈ [0, 1]: `start` + `length`·t, and
    /// `length`·dt for a step dt: a stage of staged growth covering (start, start + length]
    /// of the run's time.
    pub fn with_time_window(mut self, start: f64, length: f64) -> Result<Self, SolverError> {
        if !start.is_finite() || start < 0.0 {
            return Err(SolverError::InvalidParameter {
                name: "start",
                reason: format!("must be a non-negative number, got {start}"),
            });
        }
        self = self.with_time_scale(length)?;
        self.time_offset = start;
        Ok(self)
    }

    /// The growth history, if the problem has one.
    pub fn growth_history(&self) -> Option<&'a GrowthHistory> {
        self.history
    }

    /// Commits the growth states at the converged `u` of the step ending at load `t` with
    /// increment `dt`: one residual evaluation, which records every point's trial state, then
    /// the commit. Nothing without a history.
    pub fn commit_growth(&self, u: &[f64], t: f64, dt: f64) -> Result<(), SolverError> {
        let Some(history) = self.history else { return Ok(()) };
        history.begin_commit();
        self.assemble_local(
            u,
            Evaluation {
                t,
                dt,
                with_tangent: false,
            },
        )?;
        history.commit();
        Ok(())
    }

    /// The growth state from which every point's growth law starts, the same at every point,
    /// instead of the law's own [`GrowthLaw::initial_state`] (isotropic unless the law says
    /// otherwise, e.g. `PrescribedGrowth::with_fibre`). A fibre or orthotropic growth tensor
    /// given here fixes the growth directions, e.g.
    /// `GrowthState::new(GrowthTensor::transversely_isotropic(1.0, fibre)?)` for growth along
    /// a uniform fibre d₀ with a prescribed ϑ.
    pub fn with_initial_growth_state(mut self, state: GrowthState) -> Self {
        self.initial_state = Some(state);
        self
    }

    /// The state the growth law starts from at the (original) reference position `x`.
    pub(super) fn initial_state_at(&self, x: [f64; 3]) -> Result<GrowthState, immergrow_material::MaterialError> {
        match self.initial_state {
            Some(state) => Ok(state),
            None => self.material.growth_law().initial_state(x),
        }
    }

    /// The sparsity pattern of the tangent.
    pub fn pattern(&self) -> &SparsityPattern {
        &self.pattern
    }

    /// The tangent as a matrix borrowing `values` (from [`Assembled::tangent`]).
    pub fn matrix<'m>(&'m self, values: &'m [f64]) -> Result<SparseColMatRef<'m, u32, f64>, SolverError> {
        Ok(self.pattern.matrix(values)?)
    }

    /// Whether a surface load is contact ([`SurfaceLoad::is_contact`]).
    pub fn has_contact_load(&self) -> bool {
        self.surface_loads.iter().any(|load| load.is_contact())
    }

    /// Whether the tangent is symmetric (false with Nitsche's method).
    pub fn is_symmetric(&self) -> bool {
        !matches!(self.dirichlet, Some(d) if d.method == DirichletMethod::Nitsche)
            && self.surface_loads.iter().all(|load| load.is_symmetric())
    }
}
