//! The assembled tangent against central finite differences of the assembled residual.

mod common;

use common::{eighth_ball, material, radial};
use immergrow_solver::{Dilatation, Problem};

fn check(degree: usize) {
    check_with(degree, Dilatation::Pointwise);
}

fn check_with(degree: usize, dilatation: Dilatation) {
    let setup = eighth_ball(2, degree, 1.25, &[]);
    let mat = material(10.0, 1.0, |x| 1.0 + 0.3 * radial(x));
    let problem = Problem::new(&setup.space, &setup.rules, &setup.dofs, &mat)
        .unwrap()
        .with_dilatation(dilatation);
    let n = setup.dofs.n_dofs();
    // Deterministic pseudo-random u of size 1e-2.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let u: Vec<f64> = (0..n)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            1e-2 * ((state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0)
        })
        .collect();
    let (t, dt) = (0.7, 0.7);
    let rel = common::relative_tangent_error(&problem, &u, t, dt);
    eprintln!("Q{degree} {dilatation:?}: relative tangent error {rel:e}");
    assert!(rel <= 1e-6, "Q{degree} {dilatation:?}: relative tangent error {rel:e}");
}

#[test]
fn projected_dilatation_tangent_matches_finite_differences_q1() {
    check_with(1, Dilatation::Projected);
}

#[test]
fn projected_dilatation_tangent_matches_finite_differences_q2() {
    check_with(2, Dilatation::Projected);
}

#[test]
fn tangent_matches_finite_differences_q1() {
    check(1);
}

#[test]
fn tangent_matches_finite_differences_q2() {
    check(2);
}

#[test]
fn tangent_matches_finite_differences_q3() {
    check(3);
}

#[test]
fn projected_dilatation_tangent_matches_finite_differences_q3() {
    check_with(3, Dilatation::Projected);
}

#[test]
fn assembly_is_independent_of_thread_count() {
    let setup = eighth_ball(3, 2, 1.25, &["x_min", "y_min", "z_min"]);
    let mat = material(10.0, 1.0, |x| 1.0 + 0.3 * radial(x));
    let problem = Problem::new(&setup.space, &setup.rules, &setup.dofs, &mat).unwrap();
    let u: Vec<f64> = (0..setup.dofs.n_dofs())
        .map(|i| 1e-3 * ((i * 7919) % 13) as f64)
        .collect();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| problem.assemble(&u, 1.0, 1.0, true).unwrap())
    };
    let (a, b) = (run(1), run(4));
    assert_eq!(a.residual, b.residual);
    assert_eq!(a.tangent.unwrap(), b.tangent.unwrap());
}

#[test]
fn symmetry_constraints_and_errors() {
    let setup = eighth_ball(2, 1, 1.25, &["x_min"]);
    // Q1 on 2³ cells: every node of x = 0 is active (the ball covers the face's lower corner
    // cells, and those cells hold all 9 face nodes).
    let face_nodes = setup
        .space
        .face_nodes(immergrow_mesh::BoxFace::from_name("x_min").unwrap());
    let active_on_face = face_nodes.iter().filter(|&&n| setup.dofs.dof(n, 0).is_some()).count();
    assert_eq!(setup.dofs.n_constrained(), active_on_face);
    for &n in &face_nodes {
        if let Some(d) = setup.dofs.dof(n, 0) {
            assert!(setup.dofs.is_constrained(d));
            assert!(!setup.dofs.is_constrained(d + 1));
        }
    }
    assert!(immergrow_solver::DofMap::new(&setup.space, &setup.rules, &["w_min"]).is_err());
    let mat = material(10.0, 1.0, |_| 1.2);
    let problem = Problem::new(&setup.space, &setup.rules, &setup.dofs, &mat).unwrap();
    assert!(problem.assemble(&[0.0; 3], 1.0, 1.0, false).is_err());
    // u = −2 X gives F = −I, J = −1 < 0: an error that calls for a smaller step.
    let mut folded = vec![0.0; setup.dofs.n_dofs()];
    for (rank, &node) in setup.dofs.active_nodes().iter().enumerate() {
        let x = setup.space.node_coords(node);
        for c in 0..3 {
            folded[3 * rank + c] = -2.0 * x[c];
        }
    }
    let err = problem.assemble(&folded, 1.0, 1.0, false).unwrap_err();
    assert!(err.calls_for_smaller_step(), "{err}");
}
