//! What Newton's load stepping needs of a problem: the [`NonlinearSystem`] trait.
//!
//! [`Newton`](crate::Newton) solves R(u; t) = 0 for t from 0 to 1 (load steps, cut-backs,
//! line searches, the convergence criteria of docs/model.md (M45)–(M47)) on any system that
//! assembles its residual and tangent on a fixed sparsity pattern; the finite element
//! [`Problem`] is one, a coupled field or a downstream crate's own operator
//! is another (the role of MFEM's `Operator` under its `NewtonSolver`). Only the first three
//! methods are required; the rest default to a single process without constraints, growth
//! predictor or warnings, solved by LU.

use crate::{AutoSolver, GrowthPrediction, LinearSolver, LuSolver, Ordering, Problem, SolverError};
use faer::sparse::SparseColMatRef;
use immergrow_material::{GrowthLaw, Hyperelastic};

/// The residual of a system at one state, with its tangent if asked for.
#[derive(Debug, Clone)]
pub struct Assembled {
    /// The residual, one entry per dof (zero at constrained dofs).
    pub residual: Vec<f64>,
    /// The internal force scale S = ‖s‖₂, s_i = Σ_e |R^e_i| over every term's element
    /// contributions to the unconstrained dof i (the constant form's row (G u)_i counted as
    /// one contribution), unit stress·length²: the size of the forces that balance in R, the
    /// scale of Newton's residual criterion ‖R‖ ≤ rtol S. A system of another kind gives the
    /// size of the terms that balance in its R, in R's units.
    pub force_scale: f64,
    /// The tangent dR/du as values on the system's pattern (for a [`Problem`]
    /// [`Problem::pattern`](crate::Problem::pattern); 1 on the diagonal of constrained dofs,
    /// 0 elsewhere in their rows and columns), if requested.
    pub tangent: Option<Vec<f64>>,
}

/// A nonlinear system R(u; t) = 0 with a load parameter t ∈ [0, 1], as Newton sees it.
pub trait NonlinearSystem: Sync {
    /// The number of unknowns (the length of u and R).
    fn n_dofs(&self) -> usize;

    /// R(u; t) and, if `with_tangent`, dR/du as values on the pattern of
    /// [`NonlinearSystem::matrix`]. `dt` is the step's increment of t, for terms whose state
    /// evolves over the step. A state the system rejects but that a smaller step may avoid
    /// is an error for which [`SolverError::calls_for_smaller_step`] holds (Newton then
    /// backtracks or cuts the step); a non-finite residual is treated the same way.
    fn assemble(&self, u: &[f64], t: f64, dt: f64, with_tangent: bool) -> Result<Assembled, SolverError>;

    /// The tangent matrix of the tangent `values` of [`Assembled::tangent`], borrowed.
    fn matrix<'m>(&'m self, values: &'m [f64]) -> Result<SparseColMatRef<'m, u32, f64>, SolverError>;

    /// Sets the entries of a correction at dofs that constraints hold to zero (an iterative
    /// solve leaves round-off there). Default: no constrained dofs.
    fn zero_constrained(&self, _du: &mut [f64]) {}

    /// The element-wise sum over the processes of a distributed run of values each process
    /// computed for its part. Default: one process, `local` itself.
    fn sum_over_processes(&self, local: Vec<f64>) -> Result<Vec<f64>, SolverError> {
        Ok(local)
    }

    /// A prediction of u at t for the first step from the start (solved with `linear`), or
    /// `None` to start from the initial guess. Default: none.
    fn first_step_prediction(
        &self,
        _t: f64,
        _linear: &mut dyn LinearSolver,
    ) -> Result<Option<GrowthPrediction>, SolverError> {
        Ok(None)
    }

    /// The linear solver Newton uses when it is given none. Default: LU (any nonsingular
    /// tangent).
    fn default_linear_solver(&self) -> Box<dyn LinearSolver> {
        Box::new(LuSolver::default())
    }

    /// Whether terms of the system switch on and off with the state (contact): then
    /// [`LineSearch::Auto`](crate::LineSearch::Auto) takes the energy line search and
    /// [`Predictor::Auto`](crate::Predictor::Auto) no first-step prediction. Default: false.
    fn has_contact(&self) -> bool {
        false
    }

    /// Called once before a run from the start, to warn (log) of what the set-up leaves
    /// free. Default: nothing.
    fn warn_before_run(&self) {}

    /// Called by Newton when the step ending at load `t` (increment `dt`) has converged at
    /// `u`, before its observer: the point to make state that evolves with the steps (the
    /// growth history) permanent. A step that fails commits nothing, so a cut-back starts
    /// again from the last committed state. Default: nothing.
    fn commit_step(&self, u: &[f64], t: f64, dt: f64) -> Result<(), SolverError> {
        let _ = (u, t, dt);
        Ok(())
    }

    /// Called by Newton before every attempt of the step ending at load `t` (increment
    /// `dt`) from the converged state `u`: the point to solve fields coupled to the system at
    /// the configuration u (a staggered scheme). Default: nothing.
    fn begin_step(&self, u: &[f64], t: f64, dt: f64) -> Result<(), SolverError> {
        let _ = (u, t, dt);
        Ok(())
    }

    /// Called by Newton when the step ending at `t` has converged at `u` (before the
    /// augmented-Lagrangian update and the commit): updates the coupled fields at u and
    /// reports their change and whether the step must be solved again with them (the
    /// staggered iteration), or `None` without coupled fields. Default: `None`.
    fn couple_step(&self, u: &[f64], t: f64, dt: f64) -> Result<Option<CouplingUpdate>, SolverError> {
        let _ = (u, t, dt);
        Ok(None)
    }
}

/// What a staggered update of coupled fields did ([`NonlinearSystem::couple_step`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CouplingUpdate {
    /// The change of the fields, relative (the system's measure; for a nutrient
    /// max |Δc| / max |c|).
    pub change: f64,
    /// Whether the step is to be solved again with the updated fields.
    pub again: bool,
}

/// The finite element problem as a nonlinear system: its assembly, pattern, constraints,
/// process sums and growth predictor.
impl<H: Hyperelastic + Sync, L: GrowthLaw + Sync> NonlinearSystem for Problem<'_, H, L> {
    fn n_dofs(&self) -> usize {
        self.dofs.n_dofs()
    }

    fn assemble(&self, u: &[f64], t: f64, dt: f64, with_tangent: bool) -> Result<Assembled, SolverError> {
        Problem::assemble(self, u, t, dt, with_tangent)
    }

    fn matrix<'m>(&'m self, values: &'m [f64]) -> Result<SparseColMatRef<'m, u32, f64>, SolverError> {
        Problem::matrix(self, values)
    }

    fn zero_constrained(&self, du: &mut [f64]) {
        self.dofs.zero_constrained(du);
    }

    fn sum_over_processes(&self, local: Vec<f64>) -> Result<Vec<f64>, SolverError> {
        let len = local.len();
        Problem::sum_over_processes(self, Ok(local), len)
    }

    /// A contact surface load ([`SurfaceLoad::is_contact`](crate::SurfaceLoad::is_contact)).
    fn has_contact(&self) -> bool {
        self.has_contact_load()
    }

    /// The growth predictor; none with a growth history (an evolving law has no prescribed
    /// stress-free state to predict from).
    fn first_step_prediction(
        &self,
        t: f64,
        linear: &mut dyn LinearSolver,
    ) -> Result<Option<GrowthPrediction>, SolverError> {
        if self.growth_history().is_some() {
            return Ok(None);
        }
        self.growth_predictor(t, linear)
    }

    /// Commits the growth history at the converged state ([`Problem::commit_growth`]).
    fn commit_step(&self, u: &[f64], t: f64, dt: f64) -> Result<(), SolverError> {
        self.commit_growth(u, t, dt)
    }

    /// [`AutoSolver::recommended`] (factor reuse, an f32 factor refined by CG: a scene's
    /// defaults) with nested dissection when the tangent is symmetric, LU otherwise.
    fn default_linear_solver(&self) -> Box<dyn LinearSolver> {
        if self.is_symmetric() {
            Box::new(AutoSolver::recommended(Ordering::Custom(
                crate::ordering::nested_dissection_with(self.space, self.dofs, self.extra_couplings()),
            )))
        } else {
            Box::new(LuSolver::default())
        }
    }

    /// Warns of what the problem leaves free ([`crate::constraints`]): rigid-body motions that
    /// neither a constrained dof nor an embedded displacement condition stops, and grid faces
    /// that the body fills with nothing constrained on them.
    fn warn_before_run(&self) {
        if !self.has_embedded_dirichlet() {
            let free = crate::constraints::free_rigid_body_modes(self.space, self.dofs);
            if free > 0 {
                log::warn!(
                    "{free} rigid-body motion(s) are held by no constraint (symmetry plane, fixed face or \
                     surface displacement): the tangent is singular along them unless a load holds them"
                );
            }
        }
        let clipped = crate::constraints::clipped_faces(self.space, self.rules, self.dofs);
        if !clipped.is_empty() {
            log::warn!(
                "the body fills the grid up to the face(s) {} with nothing constrained there: if it \
                 extends beyond the grid it is clipped, and the cut face is traction-free",
                clipped.join(", ")
            );
        }
    }
}
