//! The growth history at the quadrature points (docs/model.md (M15)): what an evolving growth
//! law remembers between load or time steps.
//!
//! Every volume point of every active cell (inside and cut cells alike, the points of
//! `CellRules::volume`) holds the growth variables ϑ of its state at the last converged step,
//! addressed by (cell, point). Only the variables are stored, one f64 per variable and point
//! (structure of arrays): the rest of a state, the growth directions, is the law's
//! [`GrowthLaw::initial_state`](immergrow_material::GrowthLaw::initial_state) at the point,
//! which evolution does not change. A point that has not yet converged a step holds no value
//! and starts from that initial state.
//!
//! Assembly evaluates the law from the committed state at every point and writes the
//! resulting trial state beside it; nothing is committed until the global step converges
//! ([`Problem::commit_growth`](crate::Problem::commit_growth), called through
//! [`NonlinearSystem::commit_step`](crate::NonlinearSystem::commit_step) by Newton). A
//! cut-back therefore restores the committed states by doing nothing. Cells are assembled in
//! parallel, each point by one thread, so the trial values are the same whatever the thread
//! count.
//!
//! Prescribed growth needs none of this: a [`Problem`](crate::Problem) without a history
//! evaluates every point from its initial state and allocates nothing.

use crate::{DofMap, SolverError};
use immergrow_geometry::CellRules;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::RwLock;

/// The committed and trial growth variables of every volume point of the active cells.
#[derive(Debug)]
pub struct GrowthHistory {
    /// The active cells, ascending (those of the dofs it was built for).
    cells: Vec<usize>,
    /// Index of the first point of each active cell; one more entry than cells.
    offsets: Vec<usize>,
    /// Growth variables per point (1 for isotropic and fibre growth, 3 for orthotropic).
    variables: usize,
    /// ϑ at the last converged step, `variables` per point; NaN: not yet converged (the
    /// initial state).
    committed: RwLock<Vec<f64>>,
    /// ϑ of the latest evaluation at each point (f64 bits).
    trial: Vec<AtomicU64>,
    /// The most local Newton updates of one point, and the points whose update failed, in
    /// the evaluations since the last commit.
    trial_local_max: AtomicUsize,
    trial_failures: AtomicUsize,
    /// The same over the last committed step.
    step_local_max: AtomicUsize,
    step_failures: AtomicUsize,
}

/// The local Newton statistics of a converged step: the most updates one point needed at the
/// converged state, and the evaluations of the step's attempts (Newton iterations and line
/// search trials) that a material point could not complete: a local Newton that did not
/// converge, an element inverted at a trial state. Both are independent of the thread count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LocalNewtonStatistics {
    /// The largest local iteration count of a point at the converged state.
    pub max_iterations: usize,
    /// Evaluations (assemblies) that a material point could not complete.
    pub failures: usize,
}

/// Where a material evaluation takes its growth state from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StatePoint {
    /// Volume point `q` of the cell's rule: its own history.
    Volume(usize),
    /// Any other point (a surface point, a probe, the fictitious part of a cut cell): the
    /// mean of the cell's committed states, which is the state itself for homogeneous growth.
    Cell,
}

impl GrowthHistory {
    /// An empty history (every point at its initial state) for the active cells of `dofs`
    /// and the volume rules of `rules`, with `variables` growth variables per point (the
    /// length of the law's `initial_state(X).growth_tensor.variables()`).
    pub fn new(rules: &CellRules<3>, dofs: &DofMap, variables: usize) -> Result<Self, SolverError> {
        if variables == 0 || variables > 3 {
            return Err(SolverError::InvalidParameter {
                name: "variables",
                reason: format!("a growth tensor has 1 to 3 growth variables, not {variables}"),
            });
        }
        let cells = dofs.active_cells().to_vec();
        let mut offsets = Vec::with_capacity(cells.len() + 1);
        offsets.push(0);
        for &cell in &cells {
            offsets.push(offsets.last().copied().unwrap_or(0) + rules.volume(cell).len());
        }
        let n = offsets.last().copied().unwrap_or(0) * variables;
        Ok(Self {
            cells,
            offsets,
            variables,
            committed: RwLock::new(vec![f64::NAN; n]),
            trial: (0..n).map(|_| AtomicU64::new(f64::NAN.to_bits())).collect(),
            trial_local_max: AtomicUsize::new(0),
            trial_failures: AtomicUsize::new(0),
            step_local_max: AtomicUsize::new(0),
            step_failures: AtomicUsize::new(0),
        })
    }

    /// The number of points.
    pub fn n_points(&self) -> usize {
        self.offsets.last().copied().unwrap_or(0)
    }

    /// Growth variables per point.
    pub fn variables(&self) -> usize {
        self.variables
    }

    /// The active cells, ascending, whose volume points the history holds.
    pub fn cells(&self) -> &[usize] {
        &self.cells
    }

    /// The index of the first point of the `position`-th active cell.
    pub(crate) fn first_point(&self, position: usize) -> usize {
        self.offsets[position]
    }

    /// Bytes held: committed and trial values.
    pub fn memory_bytes(&self) -> usize {
        2 * self.n_points() * self.variables * std::mem::size_of::<f64>()
            + self.offsets.len() * std::mem::size_of::<usize>()
            + self.cells.len() * std::mem::size_of::<usize>()
    }

    /// Whether the history was built for `dofs` and the volume rules of `rules`.
    pub(crate) fn check_layout(&self, rules: &CellRules<3>, dofs: &DofMap) -> Result<(), SolverError> {
        let same = self.cells == dofs.active_cells()
            && self
                .cells
                .iter()
                .zip(self.offsets.windows(2))
                .all(|(&c, w)| rules.volume(c).len() == w[1] - w[0]);
        if same {
            Ok(())
        } else {
            Err(SolverError::Inconsistent(
                "the growth history was built for other active cells or other volume rules".into(),
            ))
        }
    }

    /// The index of the first variable of point `q` of `cell`.
    fn index(&self, cell: usize, q: usize) -> Option<usize> {
        let position = self.cells.binary_search(&cell).ok()?;
        let point = self.offsets[position] + q;
        (point < self.offsets[position + 1]).then_some(point * self.variables)
    }

    /// The committed variables of point `at` of `cell`, `None` at the initial state.
    pub(crate) fn committed_at(&self, cell: usize, at: StatePoint) -> Option<Vec<f64>> {
        let committed = self.committed.read().unwrap_or_else(|e| e.into_inner());
        let v = self.variables;
        let values = match at {
            StatePoint::Volume(q) => {
                let i = self.index(cell, q)?;
                committed[i..i + v].to_vec()
            }
            StatePoint::Cell => {
                let position = self.cells.binary_search(&cell).ok()?;
                let (start, end) = (self.offsets[position], self.offsets[position + 1]);
                if start == end {
                    return None;
                }
                // The mean over the points that have a state (a point without a pre-image
                // after a transfer has none).
                let mut mean = vec![0.0; v];
                let mut count = 0usize;
                for point in start..end {
                    let values = &committed[point * v..point * v + v];
                    if values.iter().all(|x| x.is_finite()) {
                        count += 1;
                        for (m, value) in mean.iter_mut().zip(values) {
                            *m += value;
                        }
                    }
                }
                if count == 0 {
                    return None;
                }
                mean.iter_mut().for_each(|m| *m /= count as f64);
                mean
            }
        };
        values.iter().all(|x| x.is_finite()).then_some(values)
    }

    /// Records the trial variables of volume point `q` of `cell` (a later evaluation
    /// overwrites them) and the local Newton updates they took (what the commit reports is
    /// the largest count of its own evaluation, at the converged state).
    pub(crate) fn record_trial(&self, cell: usize, q: usize, values: &[f64], local_iterations: usize) {
        self.trial_local_max.fetch_max(local_iterations, Ordering::Relaxed);
        if let Some(i) = self.index(cell, q) {
            for (slot, value) in self.trial[i..i + self.variables].iter().zip(values) {
                slot.store(value.to_bits(), Ordering::Relaxed);
            }
        }
    }

    /// Counts an evaluation (an assembly) that a material point could not complete.
    pub(crate) fn record_failure(&self) {
        self.trial_failures.fetch_add(1, Ordering::Relaxed);
    }

    /// Before the commit's own evaluation: its local Newton counts start afresh.
    pub(crate) fn begin_commit(&self) {
        self.trial_local_max.store(0, Ordering::Relaxed);
    }

    /// Every point back at its initial state (a new run from t = 0).
    pub fn reset(&self) {
        let mut committed = self.committed.write().unwrap_or_else(|e| e.into_inner());
        committed.iter_mut().for_each(|v| *v = f64::NAN);
        self.trial_failures.store(0, Ordering::Relaxed);
    }

    /// The local Newton statistics of the last committed step.
    pub fn step_statistics(&self) -> LocalNewtonStatistics {
        LocalNewtonStatistics {
            max_iterations: self.step_local_max.load(Ordering::Relaxed),
            failures: self.step_failures.load(Ordering::Relaxed),
        }
    }

    /// Makes the latest trial values the committed ones (after a converged step whose state
    /// was evaluated last), and the statistics since the last commit the step's.
    pub(crate) fn commit(&self) {
        self.step_local_max
            .store(self.trial_local_max.swap(0, Ordering::Relaxed), Ordering::Relaxed);
        self.step_failures
            .store(self.trial_failures.swap(0, Ordering::Relaxed), Ordering::Relaxed);
        let mut committed = self.committed.write().unwrap_or_else(|e| e.into_inner());
        for (c, t) in committed.iter_mut().zip(&self.trial) {
            *c = f64::from_bits(t.load(Ordering::Relaxed));
        }
    }

    /// The committed variables of every point, in (cell, point) order, NaN where a point is
    /// at its initial state: for a checkpoint or output.
    pub fn committed(&self) -> Vec<f64> {
        self.committed.read().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// Restores committed variables written by [`GrowthHistory::committed`] (resuming a
    /// run). Errors if their number does not fit.
    pub fn restore(&self, values: &[f64]) -> Result<(), SolverError> {
        let mut committed = self.committed.write().unwrap_or_else(|e| e.into_inner());
        if values.len() != committed.len() {
            return Err(SolverError::LengthMismatch {
                what: "growth history",
                len: values.len(),
                expected: committed.len(),
            });
        }
        committed.copy_from_slice(values);
        Ok(())
    }

    /// min, mean and max over the points of the first committed variable (ϑ), counting
    /// points at their initial state as `initial`.
    pub fn theta_range(&self, initial: f64) -> [f64; 3] {
        let committed = self.committed.read().unwrap_or_else(|e| e.into_inner());
        let (mut lo, mut hi, mut sum) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
        let n = self.n_points();
        for p in 0..n {
            let value = committed[p * self.variables];
            let theta = if value.is_finite() { value } else { initial };
            lo = lo.min(theta);
            hi = hi.max(theta);
            sum += theta;
        }
        [lo, if n == 0 { f64::NAN } else { sum / n as f64 }, hi]
    }
}
