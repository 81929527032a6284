//! Load stepping and Newton–Raphson (docs/model.md §12, (M47)–(M53)).
//!
//! The load parameter runs t_k = k / steps, k = 1..steps (growth ϑ(t) = 1 + t (ϑ − 1) is the
//! material's business). In each step Newton solves K Δu = −R with a [`LinearSolver`] and
//! stops when either criterion holds; neither takes its scale from the step's first
//! residual, which a stiff penalty fills with its reaction to the predicted penetration:
//! - the **residual** against the internal force scale: ‖R‖₂ ≤ max(rtol · S, atol), where
//!   S = ‖s‖₂, s_i = Σ_e |R^e_i| sums the magnitudes of the element contributions that
//!   balance in R_i ([`Assembled::force_scale`]; unit stress·length²): R is then
//!   rtol of the forces it is the imbalance of;
//! - the **energy norm of the correction** against that of the step's increment:
//!   ‖Δu_k‖_K ≤ rtol · ‖u_k − u_n‖_K, with ‖Δu_k‖²_K = |Δu_k · R_k| and
//!   ‖d‖²_K = dᵀ K_k d (u_n the last converged state; only where dᵀ K_k d > 0). It weighs a
//!   residual by the compliance K⁻¹: the round-off of a stiff penalty's reaction, which no
//!   residual test can get below, lies in the stiff directions and moves u by nothing. It
//!   also ends the steps of stress-free states (S at round-off) once Δu is round-off.
//!
//! A backtracking line search damps the update u ← u + s Δu: s = 1, ½, ¼, … (at most
//! [`NewtonOptions::line_search_steps`] halvings) until ‖R(u + s Δu)‖₂ ≤ (1 − 10⁻⁴ s) ‖R(u)‖₂
//! or the material accepts the point (a trial with Jₑ ≤ 0 is rejected); when no s is
//! accepted the full step is taken if its residual is finite (Newton may still converge).
//! When the material reports an error that calls for a smaller step (Jₑ ≤ 0, ...) at an
//! accepted point, or Newton does not converge within `max_iterations`, the step is
//! restarted from the last converged state with half the load increment (cut-back), at
//! most `max_cutbacks` times in total; after a sub-step that converged in at most
//! [`EASY_ITERATIONS`] iterations the increment doubles again, never beyond the nominal
//! 1/steps. Every iteration is logged (`log::debug!`).
//!
//! Predictor: with [`NewtonOptions::extrapolate`], a step after the first starts from
//! u_n + (Δt_{n+1}/Δt_n)(u_n − u_{n−1}); with [`Predictor::Growth`] the first step starts
//! from u₀ + Δt₁ u_p/t_p, u_p the growth predictor (the best fit of ∇u to F_g − I at
//! t_p = 1/steps, [`Problem::growth_predictor`](crate::Problem::growth_predictor)). When a predicted attempt fails, Newton is
//! retried from u_n before cutting back.

use crate::linear::{matvec, Factorisation, LinearSolver, MAX_FORCING};
use crate::nonlinear::{Assembled, NonlinearSystem};
use crate::SolverError;

/// Newton and load-stepping options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonOptions {
    /// Number of equal load steps to t = 1 (≥ 1).
    pub load_steps: usize,
    /// Relative tolerance rtol of both convergence criteria (module docs): of the residual
    /// to the internal force scale, and of the correction's energy norm to the step's.
    pub relative_tolerance: f64,
    /// Absolute residual tolerance (stress·length²), for steps that start at equilibrium
    /// with nothing to balance (S and the increment both zero).
    pub absolute_tolerance: f64,
    /// Newton iterations per (sub-)step.
    pub max_iterations: usize,
    /// Total load cut-backs allowed.
    pub max_cutbacks: usize,
    /// Halvings of the line search (0: plain Newton).
    pub line_search_steps: usize,
    /// Start each step from the linear extrapolation of the last two converged states.
    pub extrapolate: bool,
    /// The line search: on ‖R‖ (default) or on the energy along the Newton direction.
    pub line_search: LineSearch,
    /// The first iterate of the first step: u₀ (default) or u₀ plus the growth predictor.
    pub predictor: Predictor,
    /// Inexact Newton (default): iteration k asks the linear solver for the relative
    /// residual η_k = min([`MAX_FORCING`], ‖R_k‖/‖R_0‖) only
    /// ([`LinearSolver::set_forcing`]; direct solves are exact anyway). The error this
    /// leaves in R_{k+1} is η_k ‖R_k‖ = ‖R_k‖²/‖R_0‖, of the order of Newton's own quadratic
    /// term, so the iteration count stays that of exact solves while the CG iterations with
    /// a kept or single-precision factor drop. `false`: every system to 1e-12.
    pub inexact: bool,
}

impl NewtonOptions {
    /// The options with [`LineSearch::Auto`] and [`Predictor::Auto`] replaced by what they
    /// mean for a system with (`contact`) or without contact.
    pub fn resolved(self, contact: bool) -> Self {
        let line_search = match (self.line_search, contact) {
            (LineSearch::Auto, true) => LineSearch::Energy,
            (LineSearch::Auto, false) => LineSearch::Residual,
            (chosen, _) => chosen,
        };
        let predictor = match (self.predictor, contact) {
            (Predictor::Auto, true) => Predictor::None,
            (Predictor::Auto, false) => Predictor::Growth,
            (chosen, _) => chosen,
        };
        Self {
            line_search,
            predictor,
            ..self
        }
    }
}

/// How the first load step's Newton iteration starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum Predictor {
    /// [`Predictor::Growth`], unless the system has contact
    /// ([`NonlinearSystem::has_contact`]: the predicted body may start deep inside an
    /// obstacle), then [`Predictor::None`]. Default (the scene's `predictor = "auto"`).
    #[default]
    Auto,
    /// From the initial guess u₀.
    None,
    /// From u₀ + (t₁/t_p) u_p, u_p the growth predictor at t_p = 1/load_steps
    /// ([`Problem::growth_predictor`](crate::Problem::growth_predictor): the displacement whose gradient best fits F_g − I),
    /// so that Newton starts near the grown state, where the tangent is positive definite;
    /// after a cut-back of the first step, and when Newton fails from the predicted state,
    /// from u₀.
    Growth,
}

/// How Newton's update u + s Δu is damped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum LineSearch {
    /// [`LineSearch::Energy`] when the system has contact
    /// ([`NonlinearSystem::has_contact`]), else [`LineSearch::Residual`]. Default (the
    /// scene's `line_search = "auto"`).
    #[default]
    Auto,
    /// Backtracking s = 1, ½, ¼, … until ‖R‖ decreases (see the module docs).
    Residual,
    /// Regula falsi on G(s) = Δu · R(u + s Δu), the energy's derivative along Δu (FEAP,
    /// FEBio); falls back to the residual search when Δu is not a descent direction.
    /// Recommended with contact at large penalties.
    Energy,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            load_steps: 1,
            relative_tolerance: 1e-10,
            absolute_tolerance: 1e-12,
            max_iterations: 25,
            max_cutbacks: 8,
            line_search_steps: 4,
            extrapolate: true,
            line_search: LineSearch::Auto,
            predictor: Predictor::Auto,
            inexact: true,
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
    /// The linear solver used by each iteration.
    pub factorisations: Vec<Factorisation>,
    /// Line-search step length s of each iteration.
    pub step_lengths: Vec<f64>,
    /// Whether the step was accepted by the energy-norm criterion on the correction (not
    /// the residual one).
    pub by_increment: bool,
    /// The internal force scale S at the converged state (stress·length²; see
    /// [`Assembled::force_scale`]): the residual criterion is ‖R‖ ≤ rtol S.
    pub force_scale: f64,
    /// Wall-clock seconds in assembly (residuals and tangents, line search included; the
    /// first step's include the growth predictor's).
    pub assembly_seconds: f64,
    /// Wall-clock seconds in the linear solver (the first step's include the predictor's).
    pub solve_seconds: f64,
    /// Residual sequences of the Newton solves repeated after each multiplier update of an
    /// augmented-Lagrangian step ([`Newton::augmented`]); empty otherwise.
    pub augmentations: Vec<Vec<f64>>,
    /// The change of the coupled fields at each staggered update of the step
    /// ([`NonlinearSystem::couple_step`]); empty without coupled fields.
    pub coupling_changes: Vec<f64>,
    /// Residual sequences of the Newton solves repeated after a staggered update that changed
    /// the coupled fields by more than their tolerance; empty otherwise.
    pub coupled_solves: Vec<Vec<f64>>,
}

impl StepRecord {
    /// Newton iterations performed.
    pub fn iterations(&self) -> usize {
        self.residuals.len() - 1
    }

    /// Newton iterations of the step including those after multiplier updates and after
    /// staggered updates of coupled fields.
    pub fn total_iterations(&self) -> usize {
        let repeated = |solves: &[Vec<f64>]| solves.iter().map(|r| r.len() - 1).sum::<usize>();
        self.iterations() + repeated(&self.augmentations) + repeated(&self.coupled_solves)
    }
}

/// The result of [`Newton::run`].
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

/// Assembly at a trial point: `None` when the material rejects it (calls for a smaller step).
fn try_assemble<S: NonlinearSystem + ?Sized>(
    problem: &S,
    u: &[f64],
    t: f64,
    dt: f64,
    with_tangent: bool,
) -> Result<Option<Assembled>, SolverError> {
    match problem.assemble(u, t, dt, with_tangent) {
        Ok(a) if a.residual.iter().all(|r| r.is_finite()) => Ok(Some(a)),
        Ok(_) => Ok(None),
        Err(e) if e.calls_for_smaller_step() => Ok(None),
        Err(e) => Err(e),
    }
}

/// ‖d‖²_K = dᵀ K d, summed over the processes of a distributed run (whose K is each
/// process's part).
fn energy_norm_squared<S: NonlinearSystem + ?Sized>(
    problem: &S,
    k: faer::sparse::SparseColMatRef<'_, u32, f64>,
    d: &[f64],
) -> Result<f64, SolverError> {
    let local = dot(d, &matvec(k, d));
    Ok(problem.sum_over_processes(vec![local])?[0])
}

impl StepRecord {
    /// A step at `t` with increment `dt` before its first iteration.
    fn empty(t: f64, dt: f64) -> Self {
        Self {
            t,
            increment: dt,
            residuals: Vec::new(),
            factorisations: Vec::new(),
            step_lengths: Vec::new(),
            by_increment: false,
            force_scale: 0.0,
            assembly_seconds: 0.0,
            solve_seconds: 0.0,
            augmentations: Vec::new(),
            coupling_changes: Vec::new(),
            coupled_solves: Vec::new(),
        }
    }
}

/// One Newton solve at load t from `u` (the predicted state); `start` is the last converged
/// state u_n, the origin of the step's increment in the energy criterion.
#[allow(clippy::too_many_arguments)]
fn newton_step<S: NonlinearSystem + ?Sized>(
    problem: &S,
    linear: &mut dyn LinearSolver,
    u: &mut Vec<f64>,
    start: &[f64],
    t: f64,
    dt: f64,
    options: &NewtonOptions,
) -> Result<Attempt, SolverError> {
    let mut record = StepRecord::empty(t, dt);
    let clock = std::time::Instant::now();
    let first = try_assemble(problem, u, t, dt, true)?;
    record.assembly_seconds += clock.elapsed().as_secs_f64();
    let Some(mut assembled) = first else {
        return Ok(Attempt::Failed);
    };
    let mut r = norm(&assembled.residual);
    record.residuals.push(r);
    let r0 = r;
    let residual_tolerance =
        |a: &Assembled| (options.relative_tolerance * a.force_scale).max(options.absolute_tolerance);
    log::debug!(
        "t = {t:.6}: Newton 0, |R| = {r:.3e}, force scale {:.3e}",
        assembled.force_scale
    );
    for iteration in 1..=options.max_iterations {
        record.force_scale = assembled.force_scale;
        if r <= residual_tolerance(&assembled) {
            return Ok(Attempt::Converged(record));
        }
        let values = assembled
            .tangent
            .take()
            .ok_or_else(|| SolverError::Inconsistent("tangent missing".into()))?;
        let k = problem.matrix(&values)?;
        let minus_r: Vec<f64> = assembled.residual.iter().map(|x| -x).collect();
        let clock = std::time::Instant::now();
        if options.inexact {
            linear.set_forcing((r / r0).min(MAX_FORCING));
        }
        let solution = linear.solve(k, &minus_r)?;
        record.solve_seconds += clock.elapsed().as_secs_f64();
        // ‖u_k − u_n‖²_K for the energy criterion, while K is at hand.
        let increment: Vec<f64> = u.iter().zip(start).map(|(a, b)| a - b).collect();
        let step_energy = energy_norm_squared(problem, k, &increment)?;
        // The tangent's values are not needed past the solve: freed before the line search
        // assembles the next tangent, so that two are never held at once.
        drop(values);
        let clock = std::time::Instant::now();
        record.factorisations.push(solution.method);
        // An iterative solve leaves round-off-sized values at the constrained dofs (their
        // rows are decoupled, with unit diagonal and zero right-hand side); the residual does
        // not see them, so they are zeroed here rather than left to drift.
        let mut du = solution.x;
        problem.zero_constrained(&mut du);
        // ‖Δu‖_K ≤ rtol ‖u_k − u_n‖_K (module docs); |Δu · R| = Δuᵀ K Δu for an exact solve.
        let correction_energy = dot(&du, &assembled.residual).abs();
        let by_increment = step_energy > 0.0 && correction_energy <= options.relative_tolerance.powi(2) * step_energy;
        let tolerance = residual_tolerance(&assembled);
        let full_step_tangent = !by_increment && !expect_convergence(&record.residuals, tolerance);
        let searched = match options.line_search {
            LineSearch::Energy => {
                energy_line_search(problem, u, &du, &assembled.residual, t, dt, full_step_tangent, options)?
            }
            // Auto was resolved by Newton::run.
            LineSearch::Residual | LineSearch::Auto => None,
        };
        let (trial, next, r_next, s) = match searched {
            Some(found) => found,
            None => match residual_line_search(problem, u, &du, r, t, dt, full_step_tangent, options)? {
                Some(found) => found,
                None => return Ok(Attempt::Failed),
            },
        };
        let du_norm = s * norm(&du);
        *u = trial;
        assembled = next;
        r = r_next;
        record.residuals.push(r);
        record.step_lengths.push(s);
        log::debug!(
            "t = {t:.6}: Newton {iteration}, |R| = {r:.3e} (scale {:.3e}), |du| = {du_norm:.3e}, \
             energy ratio {:.3e}, s = {s}, {} ({} refinement/CG its)",
            assembled.force_scale,
            (correction_energy / step_energy).sqrt(),
            solution.method.name(),
            solution.iterations
        );
        record.force_scale = assembled.force_scale;
        if by_increment || r <= residual_tolerance(&assembled) {
            record.assembly_seconds += clock.elapsed().as_secs_f64();
            record.by_increment = by_increment;
            return Ok(Attempt::Converged(record));
        }
        if assembled.tangent.is_none() {
            assembled = match try_assemble(problem, u, t, dt, true)? {
                Some(a) => a,
                None => return Ok(Attempt::Failed),
            };
        }
        record.assembly_seconds += clock.elapsed().as_secs_f64();
    }
    if r <= residual_tolerance(&assembled) {
        return Ok(Attempt::Converged(record));
    }
    Ok(Attempt::Failed)
}

/// Whether the next Newton residual is expected below `tolerance`, so that the full step is
/// assembled without its tangent: with quadratic convergence r_{k+1} ≈ M r_k², M estimated
/// from the last two residuals (M ≈ r_k / r_{k−1}²), and a margin of 100. A wrong guess
/// costs one residual assembly (the tangent is assembled after all); the iterates are the
/// same either way.
fn expect_convergence(residuals: &[f64], tolerance: f64) -> bool {
    let [.., previous, last] = residuals else {
        return false;
    };
    if previous.is_nan() || *previous <= 0.0 {
        return false;
    }
    let predicted = last * (last / previous).powi(2);
    100.0 * predicted <= tolerance
}

/// A trial point of a line search: u + s Δu, its assembly, ‖R‖ and s.
type Trial = (Vec<f64>, Assembled, f64, f64);

/// Backtracking on ‖R‖ (see the module docs); `None` when no trial could be assembled.
#[allow(clippy::too_many_arguments)]
fn residual_line_search<S: NonlinearSystem + ?Sized>(
    problem: &S,
    u: &[f64],
    du: &[f64],
    r: f64,
    t: f64,
    dt: f64,
    full_step_tangent: bool,
    options: &NewtonOptions,
) -> Result<Option<Trial>, SolverError> {
    let mut s = 1.0;
    let mut full_step = None;
    for halving in 0..=options.line_search_steps {
        let trial: Vec<f64> = u.iter().zip(du).map(|(ui, di)| ui + s * di).collect();
        // The full step is assembled with the tangent (it is usually accepted), unless Newton
        // expects it to converge.
        let candidate = try_assemble(problem, &trial, t, dt, halving == 0 && full_step_tangent)?;
        if let Some(c) = candidate {
            let rc = norm(&c.residual);
            if rc <= (1.0 - 1e-4 * s) * r {
                return Ok(Some((trial, c, rc, s)));
            }
            if halving == 0 {
                full_step = Some((trial, c, rc, s));
            }
        }
        s *= 0.5;
    }
    Ok(full_step)
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The energy line search: along Δu, G(s) = Δu · R(u + s Δu) is the derivative of the
/// potential energy (for a hyperelastic problem with conservative loads such as penalty
/// contact), G(0) = −Δu · K Δu < 0 for a positive definite K. The full step is taken when
/// |G(1)| ≤ η |G(0)| (η = [`ENERGY_LINE_SEARCH_RATIO`]) or G(1) < 0 (the energy still
/// decreases); otherwise the root of G in (0, 1) is bracketed and approached by the Illinois
/// variant of regula falsi, at most `line_search_steps` evaluations. Overshooting into an
/// obstacle raises the penalty energy steeply, so this search keeps Newton from the
/// active-set cycling that ‖R‖ backtracking allows at large penalties. `None` (fall back to
/// the residual search) when Δu is not a descent direction or no trial could be assembled.
#[allow(clippy::too_many_arguments)]
fn energy_line_search<S: NonlinearSystem + ?Sized>(
    problem: &S,
    u: &[f64],
    du: &[f64],
    residual: &[f64],
    t: f64,
    dt: f64,
    full_step_tangent: bool,
    options: &NewtonOptions,
) -> Result<Option<Trial>, SolverError> {
    let g0 = dot(du, residual);
    if g0.is_nan() || g0 >= 0.0 {
        return Ok(None);
    }
    let at = |s: f64, with_tangent: bool| -> Result<Option<(Vec<f64>, Assembled, f64)>, SolverError> {
        let trial: Vec<f64> = u.iter().zip(du).map(|(ui, di)| ui + s * di).collect();
        Ok(try_assemble(problem, &trial, t, dt, with_tangent)?.map(|a| {
            let g = dot(du, &a.residual);
            (trial, a, g)
        }))
    };
    // The full step, halved while the material rejects it.
    let mut s = 1.0;
    let mut evaluated = None;
    for _ in 0..=options.line_search_steps {
        if let Some(found) = at(s, s == 1.0 && full_step_tangent)? {
            evaluated = Some(found);
            break;
        }
        s *= 0.5;
    }
    let Some((trial, assembled, g1)) = evaluated else {
        return Ok(None);
    };
    if g1 <= ENERGY_LINE_SEARCH_RATIO * g0.abs() {
        let r = norm(&assembled.residual);
        return Ok(Some((trial, assembled, r, s)));
    }
    // Bracket [a, b] with G(a) < 0 < G(b).
    let (mut a, mut ga) = (0.0, g0);
    let (mut b, mut gb) = (s, g1);
    let mut best = (trial, assembled, g1, s);
    let mut side = 0i8;
    for k in 0..ENERGY_LINE_SEARCH_STEPS.max(options.line_search_steps) {
        // Regula falsi (Illinois), with a bisection every third step: G is only piecewise
        // smooth (kinks where contact points switch), where regula falsi alone stalls.
        let c = if k % 3 == 2 {
            0.5 * (a + b)
        } else {
            (b - gb * (b - a) / (gb - ga)).clamp(a + 0.05 * (b - a), b - 0.05 * (b - a))
        };
        let Some((trial, assembled, gc)) = at(c, false)? else {
            b = c;
            continue;
        };
        let done = gc.abs() <= ENERGY_LINE_SEARCH_RATIO * g0.abs();
        best = (trial, assembled, gc, c);
        if done {
            break;
        }
        if gc > 0.0 {
            b = c;
            gb = gc;
            if side == 1 {
                ga *= 0.5;
            }
            side = 1;
        } else {
            a = c;
            ga = gc;
            if side == -1 {
                gb *= 0.5;
            }
            side = -1;
        }
    }
    let (trial, assembled, _, s) = best;
    let r = norm(&assembled.residual);
    Ok(Some((trial, assembled, r, s)))
}

/// Newton iterations up to which a converged cut-back sub-step counts as easy: the next
/// increment is then doubled (up to the nominal 1/steps).
pub const EASY_ITERATIONS: usize = 4;

/// η of the energy line search: accept s when |G(s)| ≤ η |G(0)|.
pub const ENERGY_LINE_SEARCH_RATIO: f64 = 0.5;

/// Evaluations of the energy line search inside the bracket at least.
pub const ENERGY_LINE_SEARCH_STEPS: usize = 10;

/// The default linear solver of `system` ([`NonlinearSystem::default_linear_solver`]; for a
/// [`Problem`](crate::Problem): [`AutoSolver`](crate::AutoSolver) with nested dissection when the tangent is
/// symmetric, LU otherwise).
pub fn default_linear_solver<S: NonlinearSystem + ?Sized>(system: &S) -> Box<dyn LinearSolver> {
    system.default_linear_solver()
}

/// A load stepping to run: Newton with load steps, cut-backs and, on request, an
/// augmented-Lagrangian loop (see the module documentation), on any [`NonlinearSystem`]
/// (a [`Problem`](crate::Problem), a coupled field, a system of one's own). The one way to
/// solve one; what is not set takes its default:
///
/// ```text
/// let result = Newton::new(&problem, options).run()?;            // from u = 0, t = 0 to 1
/// let result = Newton::new(&problem, options)
///     .initial_guess(u0)                    // default: u = 0
///     .linear_solver(linear.as_mut())       // default: default_linear_solver(&problem)
///     .observer(&mut |record, u, position| { … })   // after every converged (sub-)step
///     .augmented(&mut |u| uzawa.update(&problem, u)) // multiplier updates (contact)
///     .run()?;
/// let rest = Newton::new(&problem, options).resume(u, position).run()?; // from a checkpoint
/// ```
///
/// After every converged step the linear solver is [restarted](LinearSolver::restart), so
/// that the rest of a run depends on u and the position alone: a run resumed from any
/// converged step takes the same path, bit for bit, as the one that went through it.
pub struct Newton<'r, S: NonlinearSystem + ?Sized> {
    problem: &'r S,
    options: NewtonOptions,
    start: Option<(Vec<f64>, LoadPosition)>,
    linear: Option<&'r mut dyn LinearSolver>,
    observer: Option<StepObserver<'r>>,
    augmentation: Option<Augmentation<'r>>,
}

impl<'r, S: NonlinearSystem + ?Sized> Newton<'r, S> {
    /// Newton on `problem` with `options`, from u = 0 at t = 0, with the
    /// [`default_linear_solver`], no observer and no augmentation.
    pub fn new(problem: &'r S, options: NewtonOptions) -> Self {
        Self {
            problem,
            options,
            start: None,
            linear: None,
            observer: None,
            augmentation: None,
        }
    }

    /// Starts at t = 0 from the dof vector `u0` (one entry per dof of the problem's
    /// [`DofMap`](crate::DofMap)) instead of u = 0.
    pub fn initial_guess(mut self, u0: Vec<f64>) -> Self {
        let position = LoadPosition::start(&self.options);
        self.start = Some((u0, position));
        self
    }

    /// Continues a load stepping from the state `u` at `position`, the last converged step
    /// of an earlier run (a checkpoint holds both). The growth predictor applies only at the
    /// start.
    pub fn resume(mut self, u: Vec<f64>, position: LoadPosition) -> Self {
        self.start = Some((u, position));
        self
    }

    /// Solves the linear systems with `linear` instead of the [`default_linear_solver`].
    pub fn linear_solver(mut self, linear: &'r mut dyn LinearSolver) -> Self {
        self.linear = Some(linear);
        self
    }

    /// Calls `observer(record, u, position)` after every converged (sub-)step.
    pub fn observer(mut self, observer: StepObserver<'r>) -> Self {
        self.observer = Some(observer);
        self
    }

    /// An augmented-Lagrangian loop in every step: after Newton has converged, `update(u)`
    /// is called; while it returns true (it updated the multipliers and their tolerance is
    /// not met) Newton is repeated at the same load from the last solution. The repeated
    /// solves' residuals are in [`StepRecord::augmentations`]. The update decides when to
    /// stop (tolerance, maximum number of updates, as
    /// [`UzawaLoop::update`](crate::UzawaLoop::update) does); if a repeated solve fails, the
    /// last converged state of the step is kept (logged as a warning).
    pub fn augmented(mut self, update: Augmentation<'r>) -> Self {
        self.augmentation = Some(update);
        self
    }

    /// Runs the load stepping to t = 1.
    pub fn run(self) -> Result<NewtonResult, SolverError> {
        let Self {
            problem,
            options,
            start,
            linear,
            observer,
            augmentation,
        } = self;
        if start.is_none() {
            problem.warn_before_run();
        }
        let options = options.resolved(problem.has_contact());
        let (u, position) = start.unwrap_or_else(|| (vec![0.0; problem.n_dofs()], LoadPosition::start(&options)));
        let mut default_linear;
        let linear = match linear {
            Some(linear) => linear,
            None => {
                default_linear = problem.default_linear_solver();
                default_linear.as_mut()
            }
        };
        let mut ignore = |_: &StepRecord, _: &[f64], _: &LoadPosition| {};
        let observer = match observer {
            Some(observer) => observer,
            None => &mut ignore,
        };
        load_stepping(problem, u, position, &options, linear, observer, augmentation)
    }
}

/// Where a load stepping stands after a converged (sub-)step: everything that decides the
/// rest of it, so that [`Newton::resume`] continues exactly as the uninterrupted run
/// does (a checkpoint holds it together with u).
#[derive(Debug, Clone, PartialEq)]
pub struct LoadPosition {
    /// Load parameter reached, in [0, 1].
    pub t: f64,
    /// Nominal steps completed (k of t_k = k / steps).
    pub completed: usize,
    /// The next load increment: 1/steps, or less after a cut-back.
    pub increment: f64,
    /// Cut-backs used so far.
    pub cutbacks: usize,
    /// The converged state before the last step and that step's increment, for the linear
    /// extrapolation of the next step's first iterate; `None` at the start.
    pub previous: Option<(Vec<f64>, f64)>,
}

impl LoadPosition {
    /// The start of a load stepping with `options`: t = 0, nothing done.
    pub fn start(options: &NewtonOptions) -> Self {
        Self {
            t: 0.0,
            completed: 0,
            increment: 1.0 / options.load_steps.max(1) as f64,
            cutbacks: 0,
            previous: None,
        }
    }

    /// Whether this is the start (the growth predictor applies only there).
    pub fn is_start(&self) -> bool {
        self.t == 0.0 && self.previous.is_none()
    }
}

/// What is called after every converged (sub-)step: the step's record, u and the position
/// reached.
pub type StepObserver<'f> = &'f mut dyn FnMut(&StepRecord, &[f64], &LoadPosition);

/// The checks of [`load_stepping`]'s arguments: options, the initial guess and the position.
fn check_start<S: NonlinearSystem + ?Sized>(
    problem: &S,
    u0: &[f64],
    position: &LoadPosition,
    options: &NewtonOptions,
) -> Result<(), SolverError> {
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
    if u0.len() != problem.n_dofs() {
        return Err(SolverError::LengthMismatch {
            what: "the initial guess",
            len: u0.len(),
            expected: problem.n_dofs(),
        });
    }
    let consistent = position.t.is_finite()
        && (0.0..=1.0).contains(&position.t)
        && position.completed <= options.load_steps
        && position.increment > 0.0
        && position
            .previous
            .as_ref()
            .is_none_or(|(p, dt)| p.len() == u0.len() && *dt > 0.0);
    if !consistent {
        return Err(SolverError::InvalidParameter {
            name: "position",
            reason: format!("the load position does not fit the options or the problem: {position:?}"),
        });
    }
    Ok(())
}

/// A converged step at `(t_next, dt)` from the state `u` made final: in turn, the
/// staggered update of coupled fields ([`NonlinearSystem::couple_step`]) and, when there is
/// an `update`, the augmented-Lagrangian loop; while either changes what the step solves,
/// Newton again from `trial` (the repeated solves' residuals go to `record.coupled_solves`
/// and `record.augmentations`; a failed repeat keeps the last converged `trial`); then
/// [`NonlinearSystem::commit_step`] at `trial`.
#[allow(clippy::too_many_arguments)]
fn complete_step<S: NonlinearSystem + ?Sized>(
    problem: &S,
    linear: &mut dyn LinearSolver,
    options: &NewtonOptions,
    mut update: Option<&mut Augmentation<'_>>,
    trial: &mut Vec<f64>,
    u: &[f64],
    (t_next, dt): (f64, f64),
    record: &mut StepRecord,
) -> Result<(), SolverError> {
    loop {
        let coupled = problem.couple_step(trial, t_next, dt)?;
        if let Some(change) = coupled {
            record.coupling_changes.push(change.change);
        }
        let repeat = if coupled.is_some_and(|c| c.again) {
            Repeat::Coupled
        } else if let Some(update) = update.as_mut() {
            match update(trial)? {
                true => Repeat::Augmented,
                false => break,
            }
        } else {
            break;
        };
        let mut again = trial.clone();
        match newton_step(problem, linear, &mut again, u, t_next, dt, options)? {
            Attempt::Converged(r) => {
                record.assembly_seconds += r.assembly_seconds;
                record.solve_seconds += r.solve_seconds;
                record.factorisations.extend(r.factorisations);
                record.step_lengths.extend(r.step_lengths);
                match repeat {
                    Repeat::Coupled => record.coupled_solves.push(r.residuals),
                    Repeat::Augmented => record.augmentations.push(r.residuals),
                }
                *trial = again;
            }
            Attempt::Failed => {
                log::warn!(
                    "t = {t_next:.6}: Newton failed after {}; keeping the last converged state of the step",
                    match repeat {
                        Repeat::Coupled => "a staggered update of the coupled fields",
                        Repeat::Augmented => "a multiplier update",
                    }
                );
                break;
            }
        }
    }
    problem.commit_step(trial, t_next, dt)
}

/// Why a converged step is solved again.
#[derive(Debug, Clone, Copy)]
enum Repeat {
    /// A staggered update changed the coupled fields.
    Coupled,
    /// A multiplier update.
    Augmented,
}

/// A multiplier update between Newton solves: called with the converged u of a step, it
/// updates the problem's multipliers and returns whether the step must be solved again.
pub type Augmentation<'f> = &'f mut dyn FnMut(&[f64]) -> Result<bool, SolverError>;

/// The growth predictor's rate of displacement for the first load step, and what it cost.
struct PredictorRate {
    /// du/dt (length per unit load parameter), per dof.
    rate: Vec<f64>,
    /// The predictor's (assembly, solve) seconds, added to the first converged step's.
    seconds: Option<(f64, f64)>,
}

/// The growth predictor's rate du/dt over the first nominal step `nominal`; none with
/// `Predictor::None` or when the problem has no growth to predict.
fn predictor_rate<S: NonlinearSystem + ?Sized>(
    problem: &S,
    options: &NewtonOptions,
    linear: &mut dyn LinearSolver,
    nominal: f64,
) -> Result<Option<PredictorRate>, SolverError> {
    if options.predictor != Predictor::Growth {
        return Ok(None);
    }
    Ok(problem.first_step_prediction(nominal, linear)?.map(|p| PredictorRate {
        rate: p.displacement.iter().map(|v| v / nominal).collect(),
        seconds: Some((p.assembly_seconds, p.solve_seconds)),
    }))
}

/// The first Newton iterate of a step of length `dt` from the converged `u`, and whether it
/// was predicted: the linear extrapolation from the last two converged states (`previous`,
/// with its step length) when `extrapolate` is set, else on the first step the growth
/// predictor's `rate`, else `u` itself.
fn first_iterate(
    u: &[f64],
    previous: Option<&(Vec<f64>, f64)>,
    rate: Option<&[f64]>,
    dt: f64,
    extrapolate: bool,
) -> (Vec<f64>, bool) {
    match (previous, extrapolate, rate) {
        (Some((u_prev, dt_prev)), true, _) => {
            let f = dt / dt_prev;
            (u.iter().zip(u_prev).map(|(a, b)| a + f * (a - b)).collect(), true)
        }
        (None, _, Some(rate)) => (u.iter().zip(rate).map(|(a, v)| a + dt * v).collect(), true),
        _ => (u.to_vec(), false),
    }
}

fn load_stepping<S: NonlinearSystem + ?Sized>(
    problem: &S,
    u0: Vec<f64>,
    position: LoadPosition,
    options: &NewtonOptions,
    linear: &mut dyn LinearSolver,
    observer: StepObserver<'_>,
    mut augment: Option<Augmentation<'_>>,
) -> Result<NewtonResult, SolverError> {
    check_start(problem, &u0, &position, options)?;
    let nominal = 1.0 / options.load_steps as f64;
    let starting = position.is_start();
    let LoadPosition {
        mut t,
        completed: mut k,
        mut increment,
        mut cutbacks,
        mut previous,
    } = position;
    let mut u = u0;
    let mut steps = Vec::new();
    let mut just_cut = false;
    // The predictor's rate du/dt (for the first step only); its cost is added to the first
    // converged step's assembly and solve seconds.
    let mut predictor = starting
        .then(|| predictor_rate(problem, options, linear, nominal))
        .transpose()?
        .flatten();
    while k < options.load_steps {
        let target_nominal = (k + 1) as f64 / options.load_steps as f64;
        let t_next = if t + increment >= target_nominal - 1e-14 {
            target_nominal
        } else {
            t + increment
        };
        let dt = t_next - t;
        problem.begin_step(&u, t_next, dt)?;
        let (mut trial, predicted) = if just_cut {
            (u.clone(), false)
        } else {
            first_iterate(
                &u,
                previous.as_ref(),
                predictor.as_ref().map(|p| p.rate.as_slice()),
                dt,
                options.extrapolate,
            )
        };
        let mut outcome = newton_step(problem, linear, &mut trial, &u, t_next, dt, options)?;
        if matches!(outcome, Attempt::Failed) && predicted {
            log::debug!("Newton from the predicted state failed: retrying from the last state");
            trial = u.clone();
            outcome = newton_step(problem, linear, &mut trial, &u, t_next, dt, options)?;
        }
        match outcome {
            Attempt::Converged(mut record) => {
                let augment = augment.as_mut();
                complete_step(
                    problem,
                    linear,
                    options,
                    augment,
                    &mut trial,
                    &u,
                    (t_next, dt),
                    &mut record,
                )?;
                if let Some((assembly, solve)) = predictor.as_mut().and_then(|p| p.seconds.take()) {
                    record.assembly_seconds += assembly;
                    record.solve_seconds += solve;
                }
                previous = Some((std::mem::replace(&mut u, trial), dt));
                just_cut = false;
                t = t_next;
                if t_next == target_nominal {
                    k += 1;
                    increment = nominal;
                } else if record.total_iterations() <= EASY_ITERATIONS {
                    // A cut-back sub-step that converged easily: the load can take bigger
                    // steps again (a failure halves it once more, within the cut-back budget).
                    increment = (2.0 * increment).min(nominal);
                }
                // What a kept factor or preconditioner carried over would differ in a run
                // continued from here: the next step starts from u and the position alone.
                linear.restart();
                let reached = LoadPosition {
                    t,
                    completed: k,
                    increment,
                    cutbacks,
                    previous: previous.clone(),
                };
                observer(&record, &u, &reached);
                steps.push(record);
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
                just_cut = true;
                log::info!("Newton failed at t = {t_next:.6}: cutting the load increment to {increment:.3e}");
            }
        }
    }
    Ok(NewtonResult {
        displacement: u,
        steps,
        cutbacks,
    })
}

#[cfg(test)]
mod tests {
    use super::expect_convergence;

    /// The benchmark's residuals (Q2, n = 19): after 1.6e-5 a tangent is still needed (the
    /// model predicts 2e-10 against a tolerance of 4.5e-13); after 5.7e-10 it predicts 7e-19.
    #[test]
    fn convergence_is_expected_only_once_the_quadratic_model_says_so() {
        let tolerance = 1e-10 * 4.47e-3;
        assert!(!expect_convergence(&[4.47e-3], tolerance));
        assert!(!expect_convergence(&[4.47e-3, 1.6e-5], tolerance));
        assert!(expect_convergence(&[4.47e-3, 1.6e-5, 5.68e-10], tolerance));
        // Linear convergence (ratio 0.1) is never mistaken for the last step.
        assert!(!expect_convergence(&[1e-9, 1e-10], tolerance));
        assert!(!expect_convergence(&[0.0, 0.0], tolerance));
    }
}
