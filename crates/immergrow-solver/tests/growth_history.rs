//! Growth that evolves (docs/model.md (M12)–(M16)) with a history at the quadrature points:
//! free homogeneous growth is exact in space and first order in time, the assembled tangent
//! of an evolving law is the derivative of the assembled residual, and only converged steps
//! are committed.

mod common;

use common::eighth_ball;
use immergrow_material::{EnergyConvention, GrowthMaterial, GrowthRate, NeoHookean, StressDrivenGrowth};
use immergrow_solver::{GrowthHistory, Newton, NewtonOptions, Predictor, Problem};

const SYMMETRY: [&str; 3] = ["x_min", "y_min", "z_min"];

/// k₀, ϑ_max, γ and p_crit of the tests: with γ = 1 the rate is k(ϑ) = k₀ (ϑ_max − ϑ)/(ϑ_max − 1).
const K0: f64 = 0.5;
const THETA_MAX: f64 = 2.0;
const P_CRIT: f64 = -1.0;

fn stress_driven(gamma: f64) -> GrowthMaterial<NeoHookean, StressDrivenGrowth> {
    GrowthMaterial::new(
        NeoHookean::new(10.0, 1.0).unwrap(),
        StressDrivenGrowth::new(GrowthRate::new(K0, THETA_MAX, gamma).unwrap(), P_CRIT).unwrap(),
        EnergyConvention::PerReferenceVolume,
    )
}

/// The scalar implicit-Euler sequence of ϑ̇ = k(ϑ) |p_crit| (a stress-free point: tr Mₑ = 0)
/// over `steps` equal steps of (0, T], each solved by Newton to round-off.
fn scalar_sequence(end_time: f64, steps: usize, gamma: f64) -> f64 {
    let rate = |theta: f64| K0 * ((THETA_MAX - theta) / (THETA_MAX - 1.0)).powf(gamma);
    let drate =
        |theta: f64| -K0 * gamma / (THETA_MAX - 1.0) * ((THETA_MAX - theta) / (THETA_MAX - 1.0)).powf(gamma - 1.0);
    let dt = end_time / steps as f64;
    let mut theta = 1.0;
    for _ in 0..steps {
        let previous = theta;
        for _ in 0..50 {
            let r = theta - previous - dt * rate(theta) * (-P_CRIT);
            theta -= r / (1.0 - dt * drate(theta) * (-P_CRIT));
        }
    }
    theta
}

/// The grown ϑ at every volume point of a free eighth ball (symmetry planes only) after
/// `steps` time steps over (0, T].
fn free_ball(degree: usize, end_time: f64, steps: usize) -> Vec<f64> {
    let setup = eighth_ball(4, degree, 1.25, &SYMMETRY);
    let material = stress_driven(1.0);
    let history = GrowthHistory::new(&setup.rules, &setup.dofs, 1).unwrap();
    let problem = Problem::new(&setup.space, &setup.rules, &setup.dofs, &material)
        .unwrap()
        .with_growth_history(&history)
        .unwrap()
        .with_time_scale(end_time)
        .unwrap();
    let options = NewtonOptions {
        load_steps: steps,
        predictor: Predictor::None,
        ..NewtonOptions::default()
    };
    let result = Newton::new(&problem, options).run().unwrap();
    assert_eq!(result.cutbacks, 0);
    history.committed()
}

#[test]
fn free_homogeneous_growth_is_the_scalar_implicit_euler_sequence_at_every_point() {
    for degree in [1, 2] {
        let (end_time, steps) = (2.0, 5);
        let expected = scalar_sequence(end_time, steps, 1.0);
        let thetas = free_ball(degree, end_time, steps);
        assert!(!thetas.is_empty());
        let worst = thetas.iter().map(|t| (t - expected).abs()).fold(0.0, f64::max);
        eprintln!(
            "Q{degree}: {} points, ϑ = {expected:.12}, largest deviation {worst:.2e}",
            thetas.len()
        );
        // The body stays stress free up to Newton's tolerance (1e-10 of the force scale), so
        // tr Mₑ ~ 1e-10 and ϑ moves by dt k 1e-10 at most.
        assert!(worst < 1e-10, "Q{degree}: {worst:e}");
    }
}

#[test]
fn free_homogeneous_growth_converges_at_first_order_in_the_time_step() {
    // γ = 1: ϑ̇ = a (ϑ_max − ϑ), a = k₀ |p_crit| / (ϑ_max − 1), ϑ(T) = ϑ_max − (ϑ_max − 1) e^{−aT}.
    let end_time = 2.0;
    let a = K0 * (-P_CRIT) / (THETA_MAX - 1.0);
    let exact = THETA_MAX - (THETA_MAX - 1.0) * (-a * end_time).exp();
    let mut errors = Vec::new();
    for steps in [2, 4, 8, 16] {
        let thetas = free_ball(1, end_time, steps);
        let error = (thetas[0] - exact).abs();
        eprintln!("N = {steps:>2}: ϑ(T) = {:.10}, error {error:.3e}", thetas[0]);
        errors.push(error);
    }
    for w in errors.windows(2) {
        let rate = (w[0] / w[1]).log2();
        // Implicit Euler is first order; its error constant changes with dt at these coarse
        // steps, so the rate is asserted from 0.8 on.
        assert!(rate > 0.8 && rate < 1.2, "rate {rate}");
    }
}

/// A dof vector of small pseudo-random displacements (zero where constrained).
fn perturbation(problem: &Problem<'_, NeoHookean, StressDrivenGrowth>, size: f64) -> Vec<f64> {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    (0..problem.dofs.n_dofs())
        .map(|d| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            if problem.dofs.is_constrained(d) {
                0.0
            } else {
                size * ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5)
            }
        })
        .collect()
}

#[test]
fn the_tangent_of_an_evolving_law_is_the_derivative_of_the_residual_on_cut_cells() {
    for degree in [1, 2] {
        let setup = eighth_ball(3, degree, 1.25, &SYMMETRY);
        assert!(!setup.rules.cut_cells().is_empty());
        for gamma in [1.0, 2.0] {
            let material = stress_driven(gamma);
            let history = GrowthHistory::new(&setup.rules, &setup.dofs, 1).unwrap();
            // A committed state that differs from point to point.
            let committed: Vec<f64> = (0..history.n_points())
                .map(|p| 1.0 + 0.2 * ((p * 7919) % 101) as f64 / 101.0)
                .collect();
            history.restore(&committed).unwrap();
            let problem = Problem::new(&setup.space, &setup.rules, &setup.dofs, &material)
                .unwrap()
                .with_growth_history(&history)
                .unwrap();
            let u = perturbation(&problem, 0.05);
            let error = common::relative_tangent_error(&problem, &u, 0.8, 0.4);
            eprintln!("Q{degree}, γ = {gamma}: relative tangent error {error:.2e}");
            // Central differences with step 1e-6: truncation ~1e-12, round-off ~1e-10, and the
            // local Newton's tolerance 1e-12 on its residual gives at most 1e-12/1e-6.
            assert!(error < 1e-5, "Q{degree}, γ = {gamma}: {error:e}");
            assert_eq!(history.committed(), committed, "evaluations commit nothing");
        }
    }
}

#[test]
fn only_a_converged_step_is_committed() {
    let setup = eighth_ball(3, 1, 1.25, &SYMMETRY);
    let material = stress_driven(1.0);
    let history = GrowthHistory::new(&setup.rules, &setup.dofs, 1).unwrap();
    assert!(history.memory_bytes() >= 16 * history.n_points());
    let problem = Problem::new(&setup.space, &setup.rules, &setup.dofs, &material)
        .unwrap()
        .with_growth_history(&history)
        .unwrap();
    let u = perturbation(&problem, 0.05);
    // Evaluations (as Newton's iterations and line searches make them) leave it untouched.
    problem.assemble(&u, 0.5, 0.5, true).unwrap();
    assert!(history.committed().iter().all(|v| v.is_nan()));
    // A commit takes the state at the u it is given, not at the last evaluation.
    let zero = vec![0.0; u.len()];
    problem.commit_growth(&zero, 0.5, 0.5).unwrap();
    let at_rest = history.committed();
    history.restore(&vec![f64::NAN; history.n_points()]).unwrap();
    problem.commit_growth(&u, 0.5, 0.5).unwrap();
    let at_u = history.committed();
    history.restore(&vec![f64::NAN; history.n_points()]).unwrap();
    problem.assemble(&u, 0.5, 0.5, false).unwrap();
    problem.commit_growth(&zero, 0.5, 0.5).unwrap();
    assert_eq!(
        history.committed(),
        at_rest,
        "the state at the committed u, bit for bit"
    );
    assert_ne!(at_rest, at_u);
    // At u = 0 the grown body is compressed (Fₑ = I/ϑ, tr Mₑ < 0): it grows less than the
    // stress-free point of the scalar sequence, but it grows.
    let free = scalar_sequence(0.5, 1, 1.0);
    assert!(at_rest.iter().all(|&t| t > 1.0 && t < free), "{:?}", &at_rest[..3]);
    // A history of other cells is refused.
    let other = eighth_ball(4, 1, 1.25, &SYMMETRY);
    let foreign = GrowthHistory::new(&other.rules, &other.dofs, 1).unwrap();
    let refused = Problem::new(&setup.space, &setup.rules, &setup.dofs, &material)
        .unwrap()
        .with_growth_history(&foreign);
    assert!(refused.is_err());
}

#[test]
fn a_local_newton_failure_cuts_the_step_and_the_shorter_steps_are_exact() {
    use immergrow_material::LocalNewton;
    // At most 3 local updates: the one step over (0, 2] is too long for the local Newton,
    // so Newton halves it until the points converge.
    let setup = eighth_ball(3, 1, 1.25, &SYMMETRY);
    let law = StressDrivenGrowth::new(GrowthRate::new(K0, THETA_MAX, 2.0).unwrap(), P_CRIT)
        .unwrap()
        .with_local_newton(LocalNewton::new(1e-12, 3).unwrap());
    let material = GrowthMaterial::new(
        NeoHookean::new(10.0, 1.0).unwrap(),
        law,
        EnergyConvention::PerReferenceVolume,
    );
    let history = GrowthHistory::new(&setup.rules, &setup.dofs, 1).unwrap();
    let problem = Problem::new(&setup.space, &setup.rules, &setup.dofs, &material)
        .unwrap()
        .with_growth_history(&history)
        .unwrap()
        .with_time_scale(2.0)
        .unwrap();
    // The increment grows back after easy sub-steps and is cut again: a budget for that.
    let options = NewtonOptions {
        load_steps: 1,
        max_cutbacks: 64,
        predictor: Predictor::None,
        ..NewtonOptions::default()
    };
    let mut failures = Vec::new();
    let result = Newton::new(&problem, options)
        .observer(&mut |_, _, _| failures.push(history.step_statistics()))
        .run()
        .unwrap();
    let dts: Vec<f64> = result.steps.iter().map(|s| 2.0 * s.increment).collect();
    eprintln!(
        "{} cut-backs, {} steps of {:.4} to {:.4}, {} failed evaluations",
        result.cutbacks,
        dts.len(),
        dts.iter().cloned().fold(f64::INFINITY, f64::min),
        dts.iter().cloned().fold(0.0, f64::max),
        failures.iter().map(|s| s.failures).sum::<usize>()
    );
    assert!(result.cutbacks > 0);
    // Every cut-back follows an evaluation a point could not complete.
    let failed: usize = failures.iter().map(|s| s.failures).sum();
    assert!(
        failed >= result.cutbacks,
        "{failed} failed evaluations, {} cut-backs",
        result.cutbacks
    );
    // Free growth: every point grows in every step, within the 3 updates allowed.
    assert!(
        failures.iter().all(|s| (1..=3).contains(&s.max_iterations)),
        "{failures:?}"
    );
    // The scalar implicit Euler over the steps actually taken, γ = 2.
    let rate = |theta: f64| K0 * ((THETA_MAX - theta) / (THETA_MAX - 1.0)).powi(2);
    let drate = |theta: f64| -2.0 * K0 / (THETA_MAX - 1.0) * ((THETA_MAX - theta) / (THETA_MAX - 1.0));
    let mut theta = 1.0_f64;
    for step in &result.steps {
        let (previous, dt) = (theta, 2.0 * step.increment);
        for _ in 0..50 {
            let r = theta - previous - dt * rate(theta) * (-P_CRIT);
            theta -= r / (1.0 - dt * drate(theta) * (-P_CRIT));
        }
    }
    let worst = history
        .committed()
        .iter()
        .map(|t| (t - theta).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-10, "{worst:e}");
}
