//! Load stepping and Newton–Raphson (MATH.md §4).
//!
//! The load parameter runs t_k = k / steps, k = 1..steps (growth ϑ(t) = 1 + t (ϑ − 1) is the
//! material's business). In each step Newton solves K Δu = −R with the direct solver and
//! stops when ‖R‖₂ ≤ max(rtol · ‖R₀‖₂, atol), R₀ the residual at the start of the step
//! (unit of R: stress·length²). When the material reports an error that calls for a smaller
//! step (Jₑ ≤ 0, ...), or Newton does not converge within `max_iterations`, the step is
//! restarted from the last converged state with half the load increment (simple cut-back),
//! at most `max_cutbacks` times in total; after a successful sub-step the increment is not
//! increased again beyond the nominal 1/steps.

use crate::linear::{solve_direct, Factorisation};
use crate::{Problem, SolverError};
use immergrow_material::{GrowthLaw, Hyperelastic};

/// Newton and load-stepping options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonOptions {
    /// Number of equal load steps to t = 1 (≥ 1).
    pub load_steps: usize,
    /// Relative residual tolerance (to the step's initial residual).
    pub relative_tolerance: f64,
    /// Absolute residual tolerance (stress·length²), for steps that start near equilibrium.
    pub absolute_tolerance: f64,
    /// Newton iterations per (sub-)step.
    pub max_iterations: usize,
    /// Total load cut-backs allowed.
    pub max_cutbacks: usize,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            load_steps: 1,
            relative_tolerance: 1e-10,
            absolute_tolerance: 1e-12,
            max_iterations: 25,
            max_cutbacks: 8,
        }
    }
}

/// The record of one converged (sub-)step.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRecord {
    /// Load parameter reached.
    pub t: f64,
    /// Load increment of this step.
    pub increment: f64,
    /// ‖R‖₂ before each Newton iteration and after the last (length = iterations + 1).
    pub residuals: Vec<f64>,
    /// The factorisation used by each iteration.
    pub factorisations: Vec<Factorisation>,
}

impl StepRecord {
    /// Newton iterations performed.
    pub fn iterations(&self) -> usize {
        self.residuals.len() - 1
    }
}

/// The result of [`solve`].
#[derive(Debug, Clone)]
pub struct NewtonResult {
    /// The dof vector at t = 1.
    pub displacement: Vec<f64>,
    /// Converged steps in order (sub-steps after cut-backs included).
    pub steps: Vec<StepRecord>,
    /// Cut-backs used.
    pub cutbacks: usize,
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Outcome of one Newton attempt.
enum Attempt {
    Converged(StepRecord),
    Failed,
}

fn newton_step<H: Hyperelastic + Sync, L: GrowthLaw + Sync>(
    problem: &Problem<'_, H, L>,
    u: &mut [f64],
    t: f64,
    dt: f64,
    options: &NewtonOptions,
) -> Result<Attempt, SolverError> {
    let mut residuals = Vec::new();
    let mut factorisations = Vec::new();
    let mut r0 = None;
    for iteration in 0..=options.max_iterations {
        let assembled = match problem.assemble(u, t, dt, true) {
            Ok(a) => a,
            Err(e) if e.calls_for_smaller_step() => return Ok(Attempt::Failed),
            Err(e) => return Err(e),
        };
        let r = norm(&assembled.residual);
        if !r.is_finite() {
            return Ok(Attempt::Failed);
        }
        residuals.push(r);
        let r0 = *r0.get_or_insert(r);
        if r <= (options.relative_tolerance * r0).max(options.absolute_tolerance) {
            return Ok(Attempt::Converged(StepRecord {
                t,
                increment: dt,
                residuals,
                factorisations,
            }));
        }
        if iteration == options.max_iterations {
            break;
        }
        let k = assembled
            .tangent
            .ok_or_else(|| SolverError::Inconsistent("tangent missing".into()))?;
        let minus_r: Vec<f64> = assembled.residual.iter().map(|x| -x).collect();
        let (du, fact) = solve_direct(&k, &minus_r)?;
        factorisations.push(fact);
        for (ui, di) in u.iter_mut().zip(&du) {
            *ui += di;
        }
    }
    Ok(Attempt::Failed)
}

/// Solves the problem from u = 0 at t = 0 to t = 1 (see the module documentation).
pub fn solve<H: Hyperelastic + Sync, L: GrowthLaw + Sync>(
    problem: &Problem<'_, H, L>,
    options: &NewtonOptions,
) -> Result<NewtonResult, SolverError> {
    solve_from(problem, vec![0.0; problem.dofs.n_dofs()], options)
}

/// As [`solve`], from the initial guess `u0` at t = 0.
pub fn solve_from<H: Hyperelastic + Sync, L: GrowthLaw + Sync>(
    problem: &Problem<'_, H, L>,
    u0: Vec<f64>,
    options: &NewtonOptions,
) -> Result<NewtonResult, SolverError> {
    if options.load_steps == 0 {
        return Err(SolverError::InvalidParameter {
            name: "load_steps",
            reason: "at least one load step is needed".into(),
        });
    }
    if !(options.relative_tolerance >= 0.0 && options.absolute_tolerance >= 0.0) {
        return Err(SolverError::InvalidParameter {
            name: "tolerance",
            reason: "tolerances must be non-negative numbers".into(),
        });
    }
    if u0.len() != problem.dofs.n_dofs() {
        return Err(SolverError::Inconsistent("initial guess has the wrong length".into()));
    }
    let nominal = 1.0 / options.load_steps as f64;
    let mut u = u0;
    let mut t = 0.0_f64;
    let mut k = 0usize; // nominal steps completed
    let mut increment = nominal;
    let mut steps = Vec::new();
    let mut cutbacks = 0;
    while k < options.load_steps {
        let target_nominal = (k + 1) as f64 / options.load_steps as f64;
        let t_next = if t + increment >= target_nominal - 1e-14 {
            target_nominal
        } else {
            t + increment
        };
        let dt = t_next - t;
        let mut trial = u.clone();
        match newton_step(problem, &mut trial, t_next, dt, options)? {
            Attempt::Converged(record) => {
                u = trial;
                t = t_next;
                steps.push(record);
                if t_next == target_nominal {
                    k += 1;
                    increment = nominal;
                }
            }
            Attempt::Failed => {
                if cutbacks == options.max_cutbacks {
                    return Err(SolverError::NotConverged {
                        t: t_next,
                        increment: dt,
                        cutbacks,
                    });
                }
                cutbacks += 1;
                increment = dt / 2.0;
            }
        }
    }
    Ok(NewtonResult {
        displacement: u,
        steps,
        cutbacks,
    })
}
