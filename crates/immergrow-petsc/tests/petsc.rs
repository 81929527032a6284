//! PETSc on one rank against faer's direct solver, on the stabilised tangent of the eighth
//! ball (Q1 and Q2), and PETSc's errors as `Result`s.

use immergrow_geometry::{CellRules, DiscreteLevelSet, RuleOptions, Sphere};
use immergrow_material::{EnergyConvention, GrowthMaterial, NeoHookean, PrescribedGrowth};
use immergrow_mesh::{Grid, LagrangeSpace};
use immergrow_petsc::{runtime, PetscConfig, PetscError, PetscSolver, Preconditioner};
use immergrow_quadrature::Saye;
use immergrow_solver::linear::matvec;
use immergrow_solver::stabilization::GhostPenalty;
use immergrow_solver::{solve_direct, DofMap, LinearSolver, Problem};

struct System {
    values: Vec<f64>,
    problem_n: usize,
    coordinates: Vec<[f64; 3]>,
    rhs: Vec<f64>,
}

/// The tangent of the ungrown eighth ball at u = 0 (SPD: symmetry planes remove the rigid
/// modes) with ghost penalty, and the residual of graded growth as right-hand side.
fn with_system<T>(
    degree: usize,
    lambda: f64,
    f: impl FnOnce(&System, faer::sparse::SparseColMatRef<'_, u32, f64>) -> T,
) -> T {
    let grid = Grid::new([0.0; 3], [1.25; 3], [4; 3]).unwrap();
    let space = LagrangeSpace::new(grid.clone(), degree).unwrap();
    let ball = DiscreteLevelSet::interpolate(space.clone(), &Sphere::new([0.0; 3], 1.0).unwrap());
    let options = RuleOptions {
        geometry_degree: degree,
        interior_order: degree + 1,
        surface: false,
    };
    let rules = CellRules::build(&grid, &ball, &Saye::new(degree + 2).unwrap(), options).unwrap();
    let dofs = DofMap::new(&space, &rules, &["x_min", "y_min", "z_min"]).unwrap();
    let material = GrowthMaterial::new(
        NeoHookean::new(lambda, 1.0).unwrap(),
        PrescribedGrowth::new(|x: [f64; 3], t| 1.0 + t * 0.3 * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()),
        EnergyConvention::PerReferenceVolume,
    );
    let ghost = GhostPenalty::new(&space, &dofs, &rules, 0.1, 1.0).unwrap();
    let problem = Problem::new(&space, &rules, &dofs, &material)
        .unwrap()
        .with_constant_form(&ghost)
        .unwrap();
    let u = vec![0.0; dofs.n_dofs()];
    let values = problem.assemble(&u, 0.0, 0.0, true).unwrap().tangent.unwrap();
    let rhs: Vec<f64> = problem.residual(&u, 1.0, 1.0).unwrap().iter().map(|r| -r).collect();
    let coordinates = dofs.active_nodes().iter().map(|&n| space.node_coords(n)).collect();
    let system = System {
        problem_n: dofs.n_dofs(),
        values,
        coordinates,
        rhs,
    };
    let k = problem.matrix(&system.values).unwrap();
    f(&system, k)
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[test]
fn petsc_on_one_rank_matches_the_direct_solver() {
    let rt = runtime().unwrap();
    assert_eq!(rt.size, 1, "run this test without mpirun");
    assert_eq!((rt.version.0, rt.version.1), (3, 18));
    for degree in [1, 2] {
        for preconditioner in [Preconditioner::Gamg, Preconditioner::Hypre, Preconditioner::Mumps] {
            with_system(degree, 10.0, |s, k| {
                let (direct, _) = solve_direct(k, &s.rhs).unwrap();
                let config = PetscConfig {
                    preconditioner,
                    rtol: 1e-10,
                    ..Default::default()
                };
                let mut petsc = PetscSolver::new(config, Some(s.coordinates.clone())).unwrap();
                // Twice: the second solve keeps the preconditioner.
                for _ in 0..2 {
                    let x = petsc.solve(k, &s.rhs).unwrap().x;
                    assert_eq!(x.len(), s.problem_n);
                    let r: Vec<f64> = matvec(k, &x).iter().zip(&s.rhs).map(|(a, b)| b - a).collect();
                    let rel = norm(&r) / norm(&s.rhs);
                    // CG stops on the true residual at rtol (a direct solve: round-off).
                    assert!(rel <= 1.01e-10, "Q{degree} {preconditioner:?}: residual {rel:e}");
                    let diff: Vec<f64> = x.iter().zip(&direct).map(|(a, b)| a - b).collect();
                    let err = norm(&diff) / norm(&direct);
                    // ‖x − x*‖/‖x*‖ ≤ κ ‖r‖/‖b‖, κ ≲ 1e4 for this stabilised system.
                    assert!(err < 1e-6, "Q{degree} {preconditioner:?}: differs from faer by {err:e}");
                }
                eprintln!("Q{degree} {preconditioner:?}: iterations {:?}", petsc.history);
                if preconditioner == Preconditioner::Gamg {
                    assert!(petsc.history.iter().all(|&i| i < 200), "{:?}", petsc.history);
                }
            });
        }
    }
}

#[test]
fn bad_petsc_input_is_an_error_naming_it() {
    let bad_option = PetscConfig {
        options: vec![("ksp_type".into(), "no_such_method".into())],
        ..Default::default()
    };
    let err = with_system(1, 10.0, |s, k| {
        let mut petsc = PetscSolver::new(bad_option, Some(s.coordinates.clone())).unwrap();
        petsc.solve(k, &s.rhs).unwrap_err().to_string()
    });
    assert!(err.contains("no_such_method"), "{err}");
    let leading_dash = PetscConfig {
        options: vec![("-pc_type".into(), "jacobi".into())],
        ..Default::default()
    };
    let err = PetscSolver::new(leading_dash, None).unwrap_err();
    assert!(
        matches!(err, PetscError::Input(_)) && err.to_string().contains("-pc_type"),
        "{err}"
    );
    let err = PetscSolver::new(
        PetscConfig {
            rtol: 0.0,
            ..Default::default()
        },
        None,
    )
    .unwrap_err();
    assert!(err.to_string().contains("rtol"), "{err}");
    // Wrong number of coordinates: caught before PETSc sees them.
    let err = with_system(1, 10.0, |s, k| {
        let mut petsc = PetscSolver::new(PetscConfig::default(), Some(vec![[0.0; 3]; 2])).unwrap();
        petsc.solve(k, &s.rhs).unwrap_err().to_string()
    });
    assert!(err.contains("coordinates"), "{err}");
}

/// An indefinite K (K − ½ diag K: Jacobi-scaled eigenvalues below ½ turn negative) stops
/// CG; the system is then solved by MUMPS's LDLᵀ, to the same true residual.
#[test]
fn an_indefinite_system_falls_back_to_mumps() {
    with_system(1, 10.0, |s, k| {
        let mut shifted = s.values.clone();
        for j in 0..k.ncols() {
            let (start, end) = (k.col_ptr()[j] as usize, k.col_ptr()[j + 1] as usize);
            for (value, &row) in shifted[start..end].iter_mut().zip(&k.row_idx()[start..end]) {
                if row as usize == j {
                    *value *= 0.5;
                }
            }
        }
        let minus_k = faer::sparse::SparseColMatRef::new(k.symbolic(), &shifted);
        let mut petsc = PetscSolver::new(PetscConfig::default(), Some(s.coordinates.clone())).unwrap();
        let x = petsc.solve(minus_k, &s.rhs).unwrap().x;
        assert_eq!(petsc.fallbacks(), 1);
        let r: Vec<f64> = matvec(minus_k, &x).iter().zip(&s.rhs).map(|(a, b)| b - a).collect();
        let rel = norm(&r) / norm(&s.rhs);
        assert!(rel <= 1.01e-10, "residual {rel:e}");
    });
}

/// The forcing term loosens one solve to η (true residual ≤ η ‖b‖, in fewer iterations) and
/// never tightens rtol; the next solve without it is back at rtol.
#[test]
fn the_forcing_term_loosens_one_solve() {
    with_system(1, 10.0, |s, k| {
        let mut petsc = PetscSolver::new(PetscConfig::default(), Some(s.coordinates.clone())).unwrap();
        let relative = |x: &[f64]| {
            let r: Vec<f64> = matvec(k, x).iter().zip(&s.rhs).map(|(a, b)| b - a).collect();
            norm(&r) / norm(&s.rhs)
        };
        let tight = petsc.solve(k, &s.rhs).unwrap();
        assert!(relative(&tight.x) <= 1.01e-10);
        petsc.set_forcing(1e-3);
        let loose = petsc.solve(k, &s.rhs).unwrap();
        // η is clamped to MAX_FORCING = 1e-4.
        let rel = relative(&loose.x);
        assert!(rel <= 1.01e-4 && rel > 1e-10, "forced solve: residual {rel:e}");
        assert!(loose.iterations < tight.iterations, "{:?}", petsc.history);
        // A forcing below rtol does not tighten it (a fresh set-up: 1e-10 as before).
        petsc.set_forcing(1e-14);
        let again = petsc.solve(k, &s.rhs).unwrap();
        assert!(relative(&again.x) <= 1.01e-10);
        let after = petsc.solve(k, &s.rhs).unwrap();
        assert!(relative(&after.x) <= 1.01e-10, "forcing lasts one solve");
    });
}
