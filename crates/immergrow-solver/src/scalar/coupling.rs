//! A scalar field coupled to the mechanics by a staggered scheme (docs/model.md (M67)):
//! per step, the field at the configuration of the last converged step, then the
//! mechanics with the field held fixed, optionally iterated to a tolerance.

use super::problem::ScalarProblem;
use crate::nonlinear::{Assembled, CouplingUpdate, NonlinearSystem};
use crate::{GrowthPrediction, LinearSolver, SolverError};
use faer::sparse::SparseColMatRef;
use std::sync::{Mutex, PoisonError, RwLock};
use std::time::Instant;

/// The nodal values of a scalar field that the mechanics reads at its points
/// ([`Problem::with_coupled_field`](crate::Problem::with_coupled_field)), one per active node
/// (by node rank), replaced between solves.
#[derive(Debug, Default)]
pub struct CoupledField {
    values: RwLock<Vec<f64>>,
}

impl CoupledField {
    /// The field with initial values (one per active node).
    pub fn new(values: Vec<f64>) -> Self {
        Self {
            values: RwLock::new(values),
        }
    }

    /// Replaces the values.
    pub fn set(&self, values: Vec<f64>) {
        *self.values.write().unwrap_or_else(PoisonError::into_inner) = values;
    }

    /// A copy of the values.
    pub fn values(&self) -> Vec<f64> {
        self.read(<[f64]>::to_vec)
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.read(<[f64]>::len)
    }

    /// True without values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `f` of the values.
    pub fn read<R>(&self, f: impl FnOnce(&[f64]) -> R) -> R {
        f(&self.values.read().unwrap_or_else(PoisonError::into_inner))
    }
}

/// How the staggered scheme iterates within a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaggeredOptions {
    /// Re-solve the field at the converged configuration and the mechanics with it until the
    /// field changes by less than `tolerance`; `false`: one field solve per step, at the
    /// configuration of the last converged step (explicit in the coupling).
    pub iterate: bool,
    /// The tolerance of max |Δc| / max |c| (dimensionless).
    pub tolerance: f64,
    /// Field updates per step at most (the step is kept, with a warning, when the tolerance
    /// is not met by then).
    pub max_iterations: usize,
}

impl Default for StaggeredOptions {
    fn default() -> Self {
        Self {
            iterate: true,
            tolerance: 1e-6,
            max_iterations: 20,
        }
    }
}

/// What the field solves of a run cost and did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FieldStatistics {
    /// Field solves.
    pub solves: usize,
    /// Wall-clock seconds in them (assembly and linear solves).
    pub seconds: f64,
    /// Newton iterations of each solve.
    pub newton_iterations: Vec<usize>,
    /// The residuals of the last solve.
    pub last_residuals: Vec<f64>,
}

#[derive(Debug, Default)]
struct StaggeredState {
    /// The configuration the field was last solved at.
    solved_at: Option<Vec<f64>>,
    /// Field updates of the current step.
    updates: usize,
    statistics: FieldStatistics,
}

/// The mechanics `S` with a scalar field solved in a staggered scheme: a
/// [`NonlinearSystem`] that delegates to the mechanics and solves the field in
/// [`NonlinearSystem::begin_step`] (at the last converged configuration) and, when iterating,
/// in [`NonlinearSystem::couple_step`] (at the converged one). The mechanics reads the field
/// through the [`CoupledField`] `values` when `feeds_back` (a nutrient-driven growth law);
/// otherwise the field is solved at every converged step for its own sake.
pub struct Staggered<'p, 'a, S: ?Sized> {
    mechanics: &'p S,
    field: &'p ScalarProblem<'a>,
    values: &'p CoupledField,
    feeds_back: bool,
    options: StaggeredOptions,
    /// The initial guess of every solve (the values `values` held at construction): a fixed
    /// guess makes the field a function of the configuration alone, so that a run resumed
    /// from a checkpoint solves it bit for bit as the uninterrupted run did.
    start: Vec<f64>,
    state: Mutex<StaggeredState>,
}

impl<'p, 'a, S: NonlinearSystem + ?Sized> Staggered<'p, 'a, S> {
    /// The scheme; `values` holds the field's initial values, the initial guess of every
    /// solve.
    pub fn new(
        mechanics: &'p S,
        field: &'p ScalarProblem<'a>,
        values: &'p CoupledField,
        feeds_back: bool,
        options: StaggeredOptions,
    ) -> Result<Self, SolverError> {
        if values.len() != field.n_dofs() {
            return Err(SolverError::LengthMismatch {
                what: "the coupled field",
                len: values.len(),
                expected: field.n_dofs(),
            });
        }
        if !(options.tolerance.is_finite() && options.tolerance > 0.0) || options.max_iterations == 0 {
            return Err(SolverError::InvalidParameter {
                name: "coupling",
                reason: format!(
                    "the tolerance must be positive and the iterations at least 1, got {} and {}",
                    options.tolerance, options.max_iterations
                ),
            });
        }
        Ok(Self {
            mechanics,
            field,
            values,
            feeds_back,
            options,
            start: values.values(),
            state: Mutex::new(StaggeredState::default()),
        })
    }

    /// The field's solves so far.
    pub fn statistics(&self) -> FieldStatistics {
        self.lock().statistics.clone()
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, StaggeredState> {
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Solves the field at `u` from the fixed initial guess; returns max |Δc| / max |c| of
    /// the change from the current values.
    fn solve_at(&self, u: &[f64]) -> Result<f64, SolverError> {
        let start = Instant::now();
        let old = self.values.values();
        let solution = self.field.solve(Some(u), Some(self.start.clone()))?;
        let scale = solution.values.iter().fold(0.0f64, |m, c| m.max(c.abs()));
        let change = solution
            .values
            .iter()
            .zip(&old)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        let mut state = self.lock();
        let residuals = solution
            .newton
            .steps
            .first()
            .map(|s| s.residuals.clone())
            .unwrap_or_default();
        state.statistics.solves += 1;
        state.statistics.seconds += start.elapsed().as_secs_f64();
        state
            .statistics
            .newton_iterations
            .push(residuals.len().saturating_sub(1));
        state.statistics.last_residuals = residuals;
        state.solved_at = Some(u.to_vec());
        drop(state);
        self.values.set(solution.values);
        Ok(if scale > 0.0 { change / scale } else { change })
    }
}

impl<S: NonlinearSystem + ?Sized> NonlinearSystem for Staggered<'_, '_, S> {
    fn n_dofs(&self) -> usize {
        self.mechanics.n_dofs()
    }

    fn assemble(&self, u: &[f64], t: f64, dt: f64, with_tangent: bool) -> Result<Assembled, SolverError> {
        self.mechanics.assemble(u, t, dt, with_tangent)
    }

    fn matrix<'m>(&'m self, values: &'m [f64]) -> Result<SparseColMatRef<'m, u32, f64>, SolverError> {
        self.mechanics.matrix(values)
    }

    fn zero_constrained(&self, du: &mut [f64]) {
        self.mechanics.zero_constrained(du);
    }

    fn sum_over_processes(&self, local: Vec<f64>) -> Result<Vec<f64>, SolverError> {
        self.mechanics.sum_over_processes(local)
    }

    fn first_step_prediction(
        &self,
        t: f64,
        linear: &mut dyn LinearSolver,
    ) -> Result<Option<GrowthPrediction>, SolverError> {
        self.mechanics.first_step_prediction(t, linear)
    }

    fn default_linear_solver(&self) -> Box<dyn LinearSolver> {
        self.mechanics.default_linear_solver()
    }

    fn has_contact(&self) -> bool {
        self.mechanics.has_contact()
    }

    fn warn_before_run(&self) {
        self.mechanics.warn_before_run();
    }

    fn commit_step(&self, u: &[f64], t: f64, dt: f64) -> Result<(), SolverError> {
        self.mechanics.commit_step(u, t, dt)
    }

    /// The field at the last converged configuration `u` (not solved again when it was
    /// already solved there: a cut-back retries from the same u); nothing for a field the
    /// mechanics does not read (it is solved after the step).
    fn begin_step(&self, u: &[f64], t: f64, dt: f64) -> Result<(), SolverError> {
        self.mechanics.begin_step(u, t, dt)?;
        let solved = {
            let mut state = self.lock();
            state.updates = 0;
            state.solved_at.as_deref() == Some(u)
        };
        if self.feeds_back && !solved {
            self.solve_at(u)?;
        }
        Ok(())
    }

    /// Iterating: the field at the converged `u`, and the step again while it changes by
    /// more than the tolerance. A field the mechanics does not read is solved at `u` once
    /// (its values then belong to the step's configuration). Not iterating: nothing (the
    /// field stays the one the step used).
    fn couple_step(&self, u: &[f64], t: f64, dt: f64) -> Result<Option<CouplingUpdate>, SolverError> {
        if let Some(inner) = self.mechanics.couple_step(u, t, dt)? {
            if inner.again {
                return Ok(Some(inner));
            }
        }
        if self.feeds_back && !self.options.iterate {
            return Ok(None);
        }
        let change = self.solve_at(u)?;
        if !self.feeds_back {
            return Ok(Some(CouplingUpdate { change, again: false }));
        }
        let updates = {
            let mut state = self.lock();
            state.updates += 1;
            state.updates
        };
        let converged = change <= self.options.tolerance;
        if !converged && updates >= self.options.max_iterations {
            log::warn!(
                "t = {t:.6}: the staggered coupling changed the field by {change:.3e} after {updates} updates \
                 (tolerance {:.1e}); keeping the step",
                self.options.tolerance
            );
        }
        Ok(Some(CouplingUpdate {
            change,
            again: !converged && updates < self.options.max_iterations,
        }))
    }
}
