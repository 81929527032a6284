//! Geometric multigrid (docs/solver.md, "Multigrid"): the prolongation reproduces linear
//! fields (the rigid-body modes), the solution is the direct one to the CG tolerance, the
//! iteration count does not grow with the refinement, and Newton with it converges to the
//! direct solver's state.

mod common;

use common::{eighth_ball, material, radial};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use immergrow_solver::stabilization::GhostPenalty;
use immergrow_solver::{GeometricMultigrid, LinearSolver, MultigridOptions, Newton, NewtonOptions, Problem};

const SYMMETRY: [&str; 3] = ["x_min", "y_min", "z_min"];

/// The growing sphere's first system on Q`degree`, n³ cells, the ghost penalty on: the
/// tangent at u = 0 and growth load parameter `t` (t = 0: at rest, SPD), and the load
/// b = −R(0) of the grown state (t = 1).
struct FirstSystem {
    setup: common::Setup,
    k: SparseColMat<u32, f64>,
    b: Vec<f64>,
}

fn first_system(n: usize, degree: usize, t: f64) -> FirstSystem {
    let setup = eighth_ball(n, degree, 1.25, &SYMMETRY);
    let material = material(10.0, 1.0, |x| 1.0 + 0.3 * radial(x));
    let ghost = GhostPenalty::new(&setup.space, &setup.dofs, &setup.rules, 0.1, 1.0).unwrap();
    let problem = Problem::new(&setup.space, &setup.rules, &setup.dofs, &material)
        .unwrap()
        .with_constant_form(&ghost)
        .unwrap();
    let u = vec![0.0; setup.dofs.n_dofs()];
    let values = problem.assemble(&u, t, t, true).unwrap().tangent.unwrap();
    let k = problem.matrix(&values).unwrap();
    let symbolic = SymbolicSparseColMat::new_checked(
        k.nrows(),
        k.ncols(),
        k.symbolic().col_ptr().to_vec(),
        None,
        k.symbolic().row_idx().to_vec(),
    );
    let k = SparseColMat::new(symbolic, values);
    let b = problem.residual(&u, 1.0, 1.0).unwrap().iter().map(|r| -r).collect();
    drop(problem);
    FirstSystem { setup, k, b }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// P of every level maps a linear field u(X) = a + B X on the coarse nodes to the same field
/// on the fine nodes, exactly (trilinear interpolation is exact on linears): rigid
/// translations and rotations are in every coarse space. No constraints, so no row is cut.
#[test]
fn the_prolongation_reproduces_linear_fields() {
    let setup = eighth_ball(16, 1, 1.25, &[]);
    let options = MultigridOptions {
        coarse_dofs: 10,
        ..MultigridOptions::default()
    };
    let multigrid = GeometricMultigrid::new(&setup.space, &setup.dofs, options).unwrap();
    assert!(multigrid.levels() >= 3, "{} levels", multigrid.levels());
    let (a, b) = ([0.3, -0.2, 0.1], [[0.5, -1.0, 0.25], [1.0, 0.1, -0.3], [0.2, 0.4, 0.6]]);
    let field =
        |x: [f64; 3]| -> [f64; 3] { std::array::from_fn(|i| a[i] + b[i][0] * x[0] + b[i][1] * x[1] + b[i][2] * x[2]) };
    // Level l's node of lattice index m sits at the grid vertex 2^l m.
    let h = 1.25 / 16.0;
    let position = |level: usize, m: [usize; 3]| m.map(|k| (k << level) as f64 * h);
    for level in 0..multigrid.levels() - 1 {
        let p = multigrid.prolongation(level).unwrap();
        let coarse_nodes = multigrid.level_nodes(level + 1).unwrap();
        let fine_nodes = multigrid.level_nodes(level).unwrap();
        let coarse: Vec<f64> = coarse_nodes
            .iter()
            .flat_map(|&m| field(position(level + 1, m)))
            .collect();
        let fine = immergrow_solver::linear::matvec(p, &coarse);
        let worst = fine_nodes
            .iter()
            .enumerate()
            .flat_map(|(i, &m)| {
                let exact = field(position(level, m));
                (0..3).map(move |c| (3 * i + c, exact[c]))
            })
            .map(|(d, exact)| (fine[d] - exact).abs())
            .fold(0.0, f64::max);
        // Sums of at most 8 terms of size ≲ 2: a few ulp.
        assert!(worst < 1e-14, "level {level}: {worst:e}");
    }
}

/// The first system of the growing sphere (K at rest, the grown state's load), the ghost
/// penalty on, Q`degree` on n = `ns` cells with coarsening to `coarse_dofs`: multigrid CG
/// meets its contract on the true residual, ‖b − K x‖ ≤ 1e-10 ‖b‖ (computed here, not CG's
/// recursive residual), and is exactly zero at the held dofs; returns the iterations. (The
/// state Newton reaches with it is compared with the direct solver's below.)
fn iterations_to_the_residual(degree: usize, ns: &[usize], coarse_dofs: usize) -> Vec<usize> {
    let mut iterations = Vec::new();
    for &n in ns {
        let FirstSystem { setup, k, b } = first_system(n, degree, 0.0);
        let k = k.as_ref();
        let options = MultigridOptions {
            coarse_dofs,
            ..MultigridOptions::for_degree(degree)
        };
        let mut multigrid = GeometricMultigrid::new(&setup.space, &setup.dofs, options).unwrap();
        assert!(
            multigrid.levels() >= 2,
            "Q{degree} n = {n}: {} levels",
            multigrid.levels()
        );
        let x = multigrid.solve(k, &b).unwrap().x;
        let kx = immergrow_solver::linear::matvec(k, &x);
        let r: Vec<f64> = b.iter().zip(&kx).map(|(bi, ki)| bi - ki).collect();
        assert!(
            norm(&r) <= 1e-10 * norm(&b),
            "Q{degree} n = {n}: residual {:e}",
            norm(&r) / norm(&b)
        );
        for (d, xd) in x.iter().enumerate() {
            if setup.dofs.is_constrained(d) {
                assert_eq!(*xd, 0.0, "held dof {d}");
            }
        }
        iterations.push(multigrid.statistics().iterations);
    }
    iterations
}

/// Q1: the iterations do not grow from n = 16 to 32 (the V-cycle's h-independence: at most 2
/// more; docs/solver.md has n = 8 … 128 and the solutions against Cholesky).
#[test]
fn multigrid_cg_meets_its_residual_with_bounded_iterations() {
    let iterations = iterations_to_the_residual(1, &[16, 32], MultigridOptions::default().coarse_dofs);
    assert!(iterations[1] <= iterations[0] + 2, "iterations {iterations:?}");
}

/// Q2 through its Q1 level (p-multigrid): the same, from n = 8 (Q2 → Q1) to 16 (Q2 → Q1 →
/// Q1 on n = 8).
#[test]
fn q2_multigrid_meets_its_residual_with_bounded_iterations() {
    let iterations = iterations_to_the_residual(2, &[8, 16], MultigridOptions::default().coarse_dofs);
    assert!(iterations[1] <= iterations[0] + 3, "iterations {iterations:?}");
}

/// Newton on the growing sphere with the multigrid solver (inexact: the forcing terms)
/// reaches the direct solver's state to Newton's tolerance.
#[test]
fn newton_with_multigrid_reaches_the_direct_solution() {
    let setup = eighth_ball(16, 1, 1.25, &SYMMETRY);
    let material = material(10.0, 1.0, |x| 1.0 + 0.3 * radial(x));
    let ghost = GhostPenalty::new(&setup.space, &setup.dofs, &setup.rules, 0.1, 1.0).unwrap();
    let problem = Problem::new(&setup.space, &setup.rules, &setup.dofs, &material)
        .unwrap()
        .with_constant_form(&ghost)
        .unwrap();
    let options = NewtonOptions {
        load_steps: 2,
        ..NewtonOptions::default()
    };
    let direct = Newton::new(&problem, options).run().unwrap();
    let mut multigrid = GeometricMultigrid::new(&setup.space, &setup.dofs, MultigridOptions::default()).unwrap();
    let iterative = Newton::new(&problem, options)
        .linear_solver(&mut multigrid)
        .run()
        .unwrap();
    let scale = direct.displacement.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let worst = direct
        .displacement
        .iter()
        .zip(&iterative.displacement)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    // Both stop at ‖R‖ ≤ 1e-10 S; the states differ by that residual over the stiffness.
    assert!(worst < 1e-7 * scale, "{worst:e} of {scale:e}");
}

#[test]
fn multigrid_refuses_q3() {
    let setup = eighth_ball(4, 3, 1.25, &SYMMETRY);
    assert!(GeometricMultigrid::new(&setup.space, &setup.dofs, MultigridOptions::default()).is_err());
}

/// The solve does not depend on the number of threads, bit for bit (every parallel product
/// computes each entry on one thread).
#[test]
fn multigrid_is_bitwise_the_same_on_1_and_2_threads() {
    let FirstSystem { setup, k, b } = first_system(16, 1, 0.0);
    let k = k.as_ref();
    let solve = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut multigrid =
                GeometricMultigrid::new(&setup.space, &setup.dofs, MultigridOptions::default()).unwrap();
            multigrid.solve(k, &b).unwrap().x
        })
    };
    assert_eq!(solve(1), solve(2));
}

/// The levels of one system precondition the next (Newton's next tangent) while CG with them
/// converges, to the same true residual; `restart` drops them, so the next solve is fresh and
/// equal, bit for bit, to a first solve of the same system.
#[test]
fn kept_levels_precondition_the_next_system_until_restart() {
    let FirstSystem { setup, k: first, b } = first_system(16, 1, 0.0);
    // The next system: the tangent at a small growth (t = 0.1), as a Newton step sees it.
    let second = first_system(16, 1, 0.1).k;
    let mut multigrid = GeometricMultigrid::new(&setup.space, &setup.dofs, MultigridOptions::default()).unwrap();
    multigrid.solve(first.as_ref(), &b).unwrap();
    assert!(!multigrid.statistics().reused);
    let k2 = second.as_ref();
    let x = multigrid.solve(k2, &b).unwrap().x;
    assert!(multigrid.statistics().reused, "{:?}", multigrid.statistics());
    let kx = immergrow_solver::linear::matvec(k2, &x);
    let r: Vec<f64> = b.iter().zip(&kx).map(|(bi, ki)| bi - ki).collect();
    assert!(norm(&r) <= 1e-10 * norm(&b));
    multigrid.restart();
    let again = multigrid.solve(k2, &b).unwrap().x;
    assert!(!multigrid.statistics().reused);
    let mut fresh = GeometricMultigrid::new(&setup.space, &setup.dofs, MultigridOptions::default()).unwrap();
    assert_eq!(again, fresh.solve(k2, &b).unwrap().x);
}
