//! Newton on the growing eighth ball: constant-growth patch test, quadratic convergence,
//! and convergence towards the radial reference solution.

mod common;

use common::{eighth_ball, material, radial};
use immergrow::benchmarks::growing_sphere::GrowingSphere;
use immergrow_material::EnergyConvention;
use immergrow_solver::stabilization::GhostPenalty;
use immergrow_solver::{
    default_linear_solver, AutoSolver, Dilatation, Factorisation, LoadPosition, Newton, NewtonOptions, Ordering,
    Predictor, Problem, SolverError,
};

const SYMMETRY: [&str; 3] = ["x_min", "y_min", "z_min"];

fn patch(degree: usize) {
    patch_with(degree, Dilatation::Pointwise);
}

fn patch_with(degree: usize, dilatation: Dilatation) {
    let setup = eighth_ball(4, degree, 1.25, &SYMMETRY);
    let mat = material(10.0, 1.0, |_| 1.5);
    let problem = Problem::new(&setup.space, &setup.rules, &setup.dofs, &mat)
        .unwrap()
        .with_dilatation(dilatation);
    // From u = 0 (without stabilisation the predictor leaves the nodes outside the body to
    // round-off; see the predictor's own patch test below).
    let options = NewtonOptions {
        load_steps: 2,
        predictor: Predictor::None,
        ..Default::default()
    };
    let result = Newton::new(&problem, options).run().unwrap();
    let u = setup.dofs.nodal_displacements(&result.displacement);
    let mut max_err = 0.0_f64;
    for &node in setup.dofs.active_nodes() {
        let x = setup.space.node_coords(node);
        for c in 0..3 {
            max_err = max_err.max((u[node][c] - 0.5 * x[c]).abs());
        }
    }
    assert!(
        max_err < 1e-8,
        "Q{degree}: max nodal error {max_err:e}, steps {:?}",
        result.steps
    );
}

#[test]
fn constant_growth_reproduces_scaling_q1() {
    patch(1);
}

#[test]
fn constant_growth_reproduces_scaling_q2() {
    patch(2);
}

/// J is constant, so its projection is exact and F̄ = F: the projected element must pass the
/// same patch test.
#[test]
fn constant_growth_reproduces_scaling_with_projected_dilatation() {
    patch_with(1, Dilatation::Projected);
    patch_with(2, Dilatation::Projected);
}

fn benchmark(n: usize) -> (immergrow_solver::NewtonResult, common::Setup) {
    benchmark_with(n, false)
}

fn benchmark_with(n: usize, extrapolate: bool) -> (immergrow_solver::NewtonResult, common::Setup) {
    let setup = eighth_ball(n, 1, 1.25, &SYMMETRY);
    let mat = material(10.0, 1.0, |x| 1.0 + 0.3 * radial(x));
    let problem = Problem::new(&setup.space, &setup.rules, &setup.dofs, &mat).unwrap();
    // From u = 0, so that there are iterations to see Newton's rate.
    let options = NewtonOptions {
        load_steps: 2,
        relative_tolerance: 1e-12,
        absolute_tolerance: 1e-14,
        extrapolate,
        predictor: Predictor::None,
        ..Default::default()
    };
    (Newton::new(&problem, options).run().unwrap(), setup)
}

#[test]
fn newton_converges_quadratically_on_benchmark() {
    let (result, _) = benchmark(4);
    assert_eq!(result.cutbacks, 0);
    assert_eq!(result.steps.len(), 2);
    for step in &result.steps {
        let r = &step.residuals;
        eprintln!("t = {}: residuals {:?}", step.t, r);
        assert!(r.len() >= 4, "too few iterations to see the rate: {r:?}");
        // The last iterations above the round-off floor: r_{k+1} ≤ C r_k² (C = 100 in the
        // residual's unit⁻¹, r₀ ≈ 1 here) and an observed order log s_{k+1} / log s_k ≥ 1.5,
        // s = r / r₀. (The constant grows as Newton resolves the badly conditioned modes of
        // small cut cells; the tangent itself matches finite differences to 1e-10.)
        let s: Vec<f64> = r.iter().map(|x| x / r[0]).collect();
        let above: Vec<usize> = (1..s.len()).filter(|&k| s[k] > 1e-13).collect();
        assert!(above.len() >= 3, "too few iterations above round-off: {r:?}");
        for &k in &above[above.len() - 2..] {
            assert!(r[k] <= 100.0 * r[k - 1] * r[k - 1], "not quadratic at {k}: {r:?}");
            assert!(s[k].ln() / s[k - 1].ln() >= 1.5, "order below 1.5 at {k}: {s:?}");
        }
        assert!(*s.last().unwrap() <= 1e-12);
    }
}

/// Radial displacement at the probe X = (1, 0, 0), evaluated in the finite element field.
fn probe(result: &immergrow_solver::NewtonResult, setup: &common::Setup) -> f64 {
    setup
        .dofs
        .displacement_at(&setup.space, &result.displacement, [1.0, 0.0, 0.0])
        .expect("(1, 0, 0) lies in an active cell")[0]
}

#[test]
fn probe_displacement_converges_to_radial_reference_q1() {
    let reference = GrowingSphere::paper(10.0, 1.0, EnergyConvention::PerReferenceVolume)
        .unwrap()
        .solve(1e-12)
        .unwrap()
        .displacement(1.0);
    let (r4, s4) = benchmark(4);
    let (r8, s8) = benchmark(8);
    let e4 = (probe(&r4, &s4) - reference).abs();
    let e8 = (probe(&r8, &s8) - reference).abs();
    eprintln!("u_r(1): reference {reference}, error n=4 {e4:e}, n=8 {e8:e}");
    assert!(e8 < e4, "error did not decrease: {e4:e} -> {e8:e}");
}

#[test]
fn extrapolation_predictor_saves_iterations_and_keeps_the_solution() {
    let (plain, _) = benchmark_with(4, false);
    let (predicted, _) = benchmark_with(4, true);
    assert_eq!(plain.steps[0].iterations(), predicted.steps[0].iterations());
    assert!(
        predicted.steps[1].iterations() < plain.steps[1].iterations(),
        "{:?} vs {:?}",
        predicted.steps[1].residuals,
        plain.steps[1].residuals
    );
    // Both converged to 1e-12 relative residual: the solutions agree to far below the
    // displacement scale (|u| ~ 0.2).
    let diff = plain
        .displacement
        .iter()
        .zip(&predicted.displacement)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(diff < 1e-9, "solutions differ by {diff:e}");
}

/// For constant growth the stress-free state u = (ϑ − 1) X is compatible, so the growth
/// predictor (the small-strain solution about it) is that state exactly, and Newton has
/// nothing left to do. With the projected dilatation J_g is constant, so J̄ = J_g, the
/// internal force at F_g vanishes and the predictor's right-hand side is its tangent applied
/// to F_g − I = ∇((ϑ − 1)X): exactness checks that action against the assembled tangent.
#[test]
fn growth_predictor_is_exact_for_constant_growth() {
    for (degree, dilatation) in [1, 2]
        .into_iter()
        .flat_map(|d| [(d, Dilatation::Pointwise), (d, Dilatation::Projected)])
        .chain([(3, Dilatation::Pointwise), (3, Dilatation::Projected)])
    {
        let setup = eighth_ball(4, degree, 1.25, &SYMMETRY);
        let mat = material(10.0, 1.0, |_| 1.5);
        // Stabilised as in use: without it, Q2 nodes whose support barely meets the body are
        // determined only to the (huge) condition number times round-off.
        let ghost = GhostPenalty::new(&setup.space, &setup.dofs, &setup.rules, 0.1, 1.0).unwrap();
        let problem = Problem::new(&setup.space, &setup.rules, &setup.dofs, &mat)
            .unwrap()
            .with_constant_form(&ghost)
            .unwrap()
            .with_dilatation(dilatation);
        let mut linear = default_linear_solver(&problem);
        let up = problem
            .growth_predictor(1.0, linear.as_mut())
            .unwrap()
            .unwrap()
            .displacement;
        let u = setup.dofs.nodal_displacements(&up);
        let mut max_err = 0.0_f64;
        for &node in setup.dofs.active_nodes() {
            let x = setup.space.node_coords(node);
            for c in 0..3 {
                max_err = max_err.max((u[node][c] - 0.5 * x[c]).abs());
            }
        }
        // One linear solve of a stabilised system (condition number ≲ 1e6): round-off far
        // below 1e-8.
        assert!(max_err < 1e-8, "Q{degree} {dilatation:?}: predictor off by {max_err:e}");
        let options = NewtonOptions {
            predictor: Predictor::Growth,
            ..Default::default()
        };
        let result = Newton::new(&problem, options).run().unwrap();
        assert!(
            result.steps[0].iterations() <= 1,
            "Q{degree} {dilatation:?}: {:?}",
            result.steps[0].residuals
        );
    }
}

/// Graded growth: from u = 0 the compressed body's tangent is indefinite (LBLᵀ); from the
/// predictor every tangent is positive definite (Cholesky), Newton needs fewer iterations
/// and reaches the same solution.
#[test]
fn growth_predictor_avoids_indefinite_tangents_and_keeps_the_solution() {
    let setup = eighth_ball(4, 1, 1.25, &SYMMETRY);
    let mat = material(10.0, 1.0, |x| 1.0 + 0.3 * radial(x));
    let problem = Problem::new(&setup.space, &setup.rules, &setup.dofs, &mat).unwrap();
    let run = |predictor| {
        let options = NewtonOptions {
            relative_tolerance: 1e-12,
            absolute_tolerance: 1e-14,
            predictor,
            ..Default::default()
        };
        // A plain f64 factor per Newton system (no reuse, no f32 factor): each factorisation
        // tells whether that tangent is positive definite (Cholesky) or not (LBLᵀ).
        let mut linear = AutoSolver::new(Ordering::Amd);
        Newton::new(&problem, options).linear_solver(&mut linear).run().unwrap()
    };
    let plain = run(Predictor::None);
    let predicted = run(Predictor::Growth);
    eprintln!(
        "from 0: {:?} {:?}\nfrom the predictor: {:?} {:?}",
        plain.steps[0].residuals,
        plain.steps[0].factorisations,
        predicted.steps[0].residuals,
        predicted.steps[0].factorisations
    );
    assert_eq!(plain.steps[0].factorisations[0], Factorisation::Lblt);
    assert!(predicted.steps[0]
        .factorisations
        .iter()
        .all(|f| *f == Factorisation::Cholesky));
    assert!(predicted.steps[0].iterations() < plain.steps[0].iterations());
    let diff = plain
        .displacement
        .iter()
        .zip(&predicted.displacement)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(diff < 1e-9, "solutions differ by {diff:e}");
}

/// Wrong lengths are typed errors that say what and how long, before any work.
#[test]
fn vectors_of_the_wrong_length_are_typed_errors() {
    let setup = eighth_ball(2, 1, 1.25, &SYMMETRY);
    let mat = material(10.0, 1.0, |_| 1.5);
    let problem = Problem::new(&setup.space, &setup.rules, &setup.dofs, &mat).unwrap();
    let n = setup.dofs.n_dofs();
    let options = NewtonOptions::default();
    let err = Newton::new(&problem, options)
        .initial_guess(vec![0.0; n + 1])
        .run()
        .unwrap_err();
    assert!(
        matches!(err, SolverError::LengthMismatch { what: "the initial guess", len, expected } if len == n + 1 && expected == n),
        "{err:?}"
    );
    let err = problem.residual(&vec![0.0; n - 1], 1.0, 1.0).unwrap_err();
    assert!(
        matches!(err, SolverError::LengthMismatch { len, expected, .. } if len == n - 1 && expected == n),
        "{err:?}"
    );
    // Resuming from a position that does not fit the options is refused by name.
    let beyond = LoadPosition {
        completed: options.load_steps + 1,
        ..LoadPosition::start(&options)
    };
    let err = Newton::new(&problem, options)
        .resume(vec![0.0; n], beyond)
        .run()
        .unwrap_err();
    assert!(
        matches!(err, SolverError::InvalidParameter { name: "position", .. }),
        "{err:?}"
    );
}

/// The builder's defaults are those of an explicit call: u = 0, the default linear solver.
#[test]
fn the_builder_defaults_are_the_explicit_settings() {
    let setup = eighth_ball(3, 1, 1.25, &SYMMETRY);
    let mat = material(10.0, 1.0, |x| 1.0 + 0.2 * x[0]);
    let problem = Problem::new(&setup.space, &setup.rules, &setup.dofs, &mat).unwrap();
    let options = NewtonOptions::default();
    let implicit = Newton::new(&problem, options).run().unwrap();
    let mut linear = default_linear_solver(&problem);
    let mut observed = 0;
    let explicit = Newton::new(&problem, options)
        .initial_guess(vec![0.0; setup.dofs.n_dofs()])
        .linear_solver(linear.as_mut())
        .observer(&mut |_, _, _| observed += 1)
        .run()
        .unwrap();
    assert_eq!(implicit.displacement, explicit.displacement);
    assert_eq!(observed, explicit.steps.len());
}

/// The growth predictor on the constant-growth patch. It gives u = (ϑ − 1) X up to
/// round-off, so Newton stops at once. Without stabilisation, the values at nodes outside the
/// body, whose basis functions reach it only in slivers, are fixed only to round-off times the
/// condition number. The field in the body is exact to round-off anyway: measured 7.8e-14 in
/// the body, against 2.9e-3 at the node (1.25, 0.3125, 0.625), r = 1.43. With the ghost
/// penalty every nodal value is exact. The patch tests above therefore run without the
/// predictor (Newton from u = 0 happens to fix those nodes too). This test takes the
/// predictor, checks the field in the body without stabilisation, and checks every node with
/// the ghost penalty.
#[test]
fn the_growth_predictor_solves_the_patch_in_the_body_and_with_the_ghost_penalty_at_every_node() {
    let setup = eighth_ball(4, 2, 1.25, &SYMMETRY);
    let mat = material(10.0, 1.0, |_| 1.5);
    let options = NewtonOptions {
        load_steps: 2,
        predictor: Predictor::Growth,
        ..Default::default()
    };
    let plain = Problem::new(&setup.space, &setup.rules, &setup.dofs, &mat).unwrap();
    let result = Newton::new(&plain, options).run().unwrap();
    assert!(
        result.steps.iter().all(|s| s.iterations() == 0),
        "the predictor was not exact"
    );
    let mut inside = 0.0_f64;
    for i in 0..20 {
        for j in 0..20 {
            for k in 0..20 {
                let x = [i as f64 * 0.05, j as f64 * 0.05, k as f64 * 0.05];
                if x.iter().map(|v| v * v).sum::<f64>() < 0.998 {
                    let v = setup
                        .dofs
                        .displacement_at(&setup.space, &result.displacement, x)
                        .unwrap();
                    inside = (0..3).map(|c| (v[c] - 0.5 * x[c]).abs()).fold(inside, f64::max);
                }
            }
        }
    }
    // Round-off of u = 0.5 X (size 0.5) through the solves of an unstabilised tangent.
    assert!(inside < 1e-10, "field error {inside:e} in the body");
    let ghost = GhostPenalty::new(&setup.space, &setup.dofs, &setup.rules, 0.1, 1.0).unwrap();
    let stabilised = Problem::new(&setup.space, &setup.rules, &setup.dofs, &mat)
        .unwrap()
        .with_constant_form(&ghost)
        .unwrap();
    let result = Newton::new(&stabilised, options).run().unwrap();
    let u = setup.dofs.nodal_displacements(&result.displacement);
    let nodal = setup
        .dofs
        .active_nodes()
        .iter()
        .flat_map(|&node| {
            let x = setup.space.node_coords(node);
            (0..3).map(move |c| (node, x, c))
        })
        .map(|(node, x, c)| (u[node][c] - 0.5 * x[c]).abs())
        .fold(0.0_f64, f64::max);
    assert!(nodal < 1e-8, "nodal error {nodal:e} with the ghost penalty");
}
