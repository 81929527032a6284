//! Stabilisation, embedded Dirichlet conditions and linear solvers on the eighth ball:
//! patch tests (exact solutions in the finite element space), tangents against finite
//! differences, and agreement of the linear solvers.

mod common;

use common::{eighth_ball, material, radial};

use immergrow_geometry::{CellRules, DiscreteLevelSet, RuleOptions, Sphere};
use immergrow_mesh::{Grid, LagrangeSpace};
use immergrow_quadrature::Saye;
use immergrow_solver::linear::matvec;
use immergrow_solver::ordering::{nested_dissection, nested_dissection_with};
use immergrow_solver::stabilization::GhostPenalty;
use immergrow_solver::{
    AutoSolver, CgSolver, CholeskySolver, Dilatation, DirichletMethod, DofMap, EmbeddedDirichlet, FactorPrecision,
    Factorisation, LinearSolver, LuSolver, Newton, NewtonOptions, Ordering, Problem, SolverError,
};

const SYMMETRY: [&str; 3] = ["x_min", "y_min", "z_min"];

struct Setup {
    space: LagrangeSpace<3>,
    rules: CellRules<3>,
    dofs: DofMap,
}

/// The eighth ball on [0, 1.25]³, n³ cells, nodal level set, optionally with surface and
/// fictitious rules.
fn setup(n: usize, degree: usize, surface: bool, fictitious: bool) -> Setup {
    setup_with_order(n, degree, surface, fictitious, degree + 2)
}

fn setup_with_order(n: usize, degree: usize, surface: bool, fictitious: bool, order: usize) -> Setup {
    let grid = Grid::new([0.0; 3], [1.25; 3], [n; 3]).unwrap();
    let space = LagrangeSpace::new(grid.clone(), degree).unwrap();
    let level_set = DiscreteLevelSet::interpolate(space.clone(), &Sphere::new([0.0; 3], 1.0).unwrap());
    let saye = Saye::new(order).unwrap();
    let options = RuleOptions {
        geometry_degree: degree,
        interior_order: degree + 1,
        surface,
    };
    let mut rules = CellRules::build(&grid, &level_set, &saye, options).unwrap();
    if fictitious {
        rules.build_fictitious(&level_set, &saye, degree).unwrap();
    }
    let dofs = DofMap::new(&space, &rules, &SYMMETRY).unwrap();
    Setup { space, rules, dofs }
}

fn max_nodal_error(s: &Setup, u: &[f64], exact: impl Fn([f64; 3]) -> [f64; 3]) -> f64 {
    let nodal = s.dofs.nodal_displacements(u);
    let mut err = 0.0_f64;
    for &node in s.dofs.active_nodes() {
        let e = exact(s.space.node_coords(node));
        for c in 0..3 {
            err = err.max((nodal[node][c] - e[c]).abs());
        }
    }
    err
}

#[test]
fn constant_growth_is_exact_with_ghost_penalty_and_alpha_method() {
    // ϑ = 1.5 everywhere: u = 0.5 X is stress free; the ghost penalty vanishes on it (jumps of
    // derivatives of a linear field are zero) and the fictitious material is stress free too.
    for degree in [1, 2, 3] {
        let s = setup(4, degree, false, true);
        let mat = material(10.0, 1.0, |_| 1.5);
        let ghost = GhostPenalty::new(&s.space, &s.dofs, &s.rules, 0.1, 1.0).unwrap();
        let options = NewtonOptions {
            load_steps: 2,
            ..Default::default()
        };
        let with_ghost = Problem::new(&s.space, &s.rules, &s.dofs, &mat)
            .unwrap()
            .with_constant_form(&ghost)
            .unwrap();
        let r = Newton::new(&with_ghost, options).run().unwrap();
        let e = max_nodal_error(&s, &r.displacement, |x| [0.5 * x[0], 0.5 * x[1], 0.5 * x[2]]);
        assert!(e < 1e-9, "Q{degree} ghost penalty: {e:e}");
        let with_alpha = Problem::new(&s.space, &s.rules, &s.dofs, &mat)
            .unwrap()
            .with_fictitious_material(1e-4)
            .unwrap();
        let r = Newton::new(&with_alpha, options).run().unwrap();
        let e = max_nodal_error(&s, &r.displacement, |x| [0.5 * x[0], 0.5 * x[1], 0.5 * x[2]]);
        assert!(e < 1e-9, "Q{degree} alpha: {e:e}");
    }
}

/// The homogeneous deformation u = A X with a diagonal A (compatible with the symmetry
/// planes) prescribed on the sphere, no growth: the exact solution is u = A X everywhere.
fn homogeneous(x: [f64; 3], t: f64) -> [f64; 3] {
    [0.10 * t * x[0], -0.05 * t * x[1], 0.08 * t * x[2]]
}

fn dirichlet_error(method: DirichletMethod, penalty: f64, degree: usize, order: usize) -> f64 {
    dirichlet_error_with(method, penalty, degree, order, Dilatation::Pointwise)
}

fn dirichlet_error_with(
    method: DirichletMethod,
    penalty: f64,
    degree: usize,
    order: usize,
    dilatation: Dilatation,
) -> f64 {
    let s = setup_with_order(4, degree, true, false, order);
    let mat = material(10.0, 1.0, |_| 1.0);
    let ghost = GhostPenalty::new(&s.space, &s.dofs, &s.rules, 0.1, 1.0).unwrap();
    let problem = Problem::new(&s.space, &s.rules, &s.dofs, &mat)
        .unwrap()
        .with_dilatation(dilatation)
        .with_constant_form(&ghost)
        .unwrap()
        .with_embedded_dirichlet(EmbeddedDirichlet {
            method,
            penalty,
            displacement: &homogeneous,
        })
        .unwrap();
    assert_eq!(problem.is_symmetric(), method == DirichletMethod::Penalty);
    // The initial residual is penalty-dominated (∝ β): converge to round-off.
    let r = Newton::new(
        &problem,
        NewtonOptions {
            load_steps: 1,
            relative_tolerance: 1e-15,
            absolute_tolerance: 0.0,
            ..Default::default()
        },
    )
    .run()
    .unwrap();
    max_nodal_error(&s, &r.displacement, |x| homogeneous(x, 1.0))
}

#[test]
fn nitsche_reproduces_a_homogeneous_deformation() {
    // Nitsche's method is consistent and u = A X is in the space, so the only error left is
    // the discrete divergence theorem ∫_Ω ∇v ≈ ∮ v ⊗ N of the volume and surface rules on the
    // curved Γ_h (P is constant): measured 1.3e-6 (Q1, q = 3), 5.7e-12 (q = 5), 3e-15 (q = 8);
    // Q2: 1.3e-2 (q = 3), 8.6e-6 (q = 5), 1.3e-10 (q = 8), 1.2e-13 (q = 12).
    assert!(dirichlet_error(DirichletMethod::Nitsche, 100.0, 1, 8) < 1e-12);
    assert!(dirichlet_error(DirichletMethod::Nitsche, 100.0, 2, 12) < 1e-11);
    // The quadrature error falls with the order.
    let (q3, q5) = (
        dirichlet_error(DirichletMethod::Nitsche, 100.0, 1, 3),
        dirichlet_error(DirichletMethod::Nitsche, 100.0, 1, 5),
    );
    assert!(q5 < 1e-3 * q3, "{q3:e} {q5:e}");
    // With the projected dilatation the flux is P_eff, which for a homogeneous F (J̄ = J,
    // π = the pressure of F) is P(F): the same patch test holds to the same quadrature error.
    for (degree, order, bound) in [(1, 8, 1e-12), (2, 12, 1e-11)] {
        let e = dirichlet_error_with(DirichletMethod::Nitsche, 100.0, degree, order, Dilatation::Projected);
        assert!(e < bound, "projected Q{degree}: {e:e}");
    }
}

/// The homogeneous field prescribed by Nitsche's method on projected Q2 at λ/μ = `lambda`
/// (β̂ = `penalty`, 6³ cells, q = 4, one load step, at most one cut-back): the largest nodal
/// error, or the solver's failure.
fn projected_nitsche_patch(lambda: f64, penalty: f64) -> Result<f64, String> {
    let s = setup_with_order(6, 2, true, false, 4);
    let mat = material(lambda, 1.0, |_| 1.0);
    let ghost = GhostPenalty::new(&s.space, &s.dofs, &s.rules, 0.1, 1.0).unwrap();
    let problem = Problem::new(&s.space, &s.rules, &s.dofs, &mat)
        .unwrap()
        .with_dilatation(Dilatation::Projected)
        .with_constant_form(&ghost)
        .unwrap()
        .with_embedded_dirichlet(EmbeddedDirichlet {
            method: DirichletMethod::Nitsche,
            penalty,
            displacement: &homogeneous,
        })
        .unwrap();
    let options = NewtonOptions {
        max_cutbacks: 1,
        ..Default::default()
    };
    let r = Newton::new(&problem, options).run().map_err(|e| e.to_string())?;
    if r.cutbacks > 0 {
        return Err(format!("{} cut-backs", r.cutbacks));
    }
    Ok(max_nodal_error(&s, &r.displacement, |x| homogeneous(x, 1.0)))
}

#[test]
fn nitsche_holds_a_nearly_incompressible_body() {
    // The penalty is β̂ E₀/h with E₀ = λ + 2μ, so the condition stays coercive as λ grows. The
    // field is in the space; what is left is the discrete divergence theorem's error at q = 4
    // (P is constant), which acts on the deviatoric modes that only μ holds: the error grows at
    // most like λ/μ. From λ/μ = 10 to 1e4 it may therefore grow by 1e3 and no more, and Newton
    // needs no cut-back. (Scaled by μ instead, as earlier versions did, β̂ = 100 μ/E₀, Newton
    // fails at λ/μ = 1e4: examples/nitsche_penalty.rs.)
    let soft = projected_nitsche_patch(10.0, 100.0).unwrap();
    let stiff = projected_nitsche_patch(1e4, 100.0).unwrap();
    assert!(stiff <= 1e3 * soft, "{soft:e} {stiff:e}");
    assert!(soft < 1e-5, "{soft:e}");
}

#[test]
fn penalty_error_falls_with_beta() {
    // The penalty method is not consistent: with q = 8 (quadrature exact enough, see above)
    // the error of the homogeneous deformation is the penalty's alone. The penalty is
    // β E₀/h with E₀ = λ + 2μ = 12 μ here. Measured: 5.8e-4, 1.6e-4, 3.2e-5, 5.2e-6 for
    // β = 1e2, 1e3, 1e4, 1e6: about 1/√β at first, slower at large β (the constraint u = g at
    // every surface point over-determines Q1 cut cells).
    let e: Vec<f64> = [1e2, 1e3, 1e4, 1e6]
        .iter()
        .map(|&b| dirichlet_error(DirichletMethod::Penalty, b, 1, 8))
        .collect();
    eprintln!("penalty errors for β = 1e2, 1e3, 1e4, 1e6: {e:?}");
    assert!(e[0] > 1e-4, "the penalty error should be visible at β = 100: {e:?}");
    assert!(e[1] < e[0] && e[2] < e[1], "{e:?}");
    // Still falling at large β: a factor 5 per factor 100 in β (measured 6).
    assert!(e[3] < e[2] / 5.0, "{e:?}");
}

#[test]
fn nitsche_penalty_and_alpha_tangents_match_finite_differences() {
    for (degree, dilatation) in [
        (1, Dilatation::Pointwise),
        (1, Dilatation::Projected),
        (2, Dilatation::Projected),
    ] {
        nitsche_tangent_check(degree, dilatation);
    }
}

/// The tangent with ghost penalty, α-method and either embedded condition against finite
/// differences; with the projected dilatation Nitsche's flux couples the whole cell.
fn nitsche_tangent_check(degree: usize, dilatation: Dilatation) {
    let s = setup(2, degree, true, true);
    let mat = material(10.0, 1.0, |x| 1.0 + 0.3 * radial(x));
    let ghost = GhostPenalty::new(&s.space, &s.dofs, &s.rules, 0.1, 1.0).unwrap();
    for method in [DirichletMethod::Nitsche, DirichletMethod::Penalty] {
        let problem = Problem::new(&s.space, &s.rules, &s.dofs, &mat)
            .unwrap()
            .with_dilatation(dilatation)
            .with_constant_form(&ghost)
            .unwrap()
            .with_fictitious_material(1e-2)
            .unwrap()
            .with_embedded_dirichlet(EmbeddedDirichlet {
                method,
                penalty: 50.0,
                displacement: &homogeneous,
            })
            .unwrap();
        let n = s.dofs.n_dofs();
        // Constrained dofs stay 0 (their columns are zeroed in the tangent by design).
        let u: Vec<f64> = (0..n)
            .map(|i| {
                if s.dofs.is_constrained(i) {
                    0.0
                } else {
                    1e-2 * (((i * 7919) % 17) as f64 / 17.0 - 0.5)
                }
            })
            .collect();
        let (t, dt) = (0.8, 0.8);
        let rel = common::relative_tangent_error(&problem, &u, t, dt);
        // Central differences: truncation ~ eps² |R'''| and round-off ~ ε_mach |R| / eps,
        // both ≲ 1e-9 relative here; 1e-6 leaves margin.
        assert!(rel <= 1e-6, "Q{degree} {dilatation:?} {method:?}: {rel:e}");
    }
}

#[test]
fn linear_solvers_agree_on_the_stabilised_tangent() {
    let s = setup(6, 1, false, false);
    let mat = material(10.0, 1.0, |x| 1.0 + 0.3 * radial(x));
    let ghost = GhostPenalty::new(&s.space, &s.dofs, &s.rules, 0.1, 1.0).unwrap();
    let problem = Problem::new(&s.space, &s.rules, &s.dofs, &mat)
        .unwrap()
        .with_constant_form(&ghost)
        .unwrap();
    let u = vec![0.0; s.dofs.n_dofs()];
    // The tangent at t = 0 is the SPD small-strain stiffness; the right-hand side is the
    // residual of full growth.
    let values = problem.assemble(&u, 0.0, 0.0, true).unwrap().tangent.unwrap();
    let k = problem.matrix(&values).unwrap();
    let b: Vec<f64> = problem.residual(&u, 1.0, 1.0).unwrap().iter().map(|r| -r).collect();
    let nd = nested_dissection_with(&s.space, &s.dofs, problem.extra_couplings());
    let mut sorted = nd.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, (0..s.dofs.n_dofs()).collect::<Vec<_>>(), "not a permutation");
    assert_eq!(nested_dissection(&s.space, &s.dofs).len(), nd.len());
    let mut reference = CholeskySolver::new(Ordering::Amd);
    let x0 = reference.solve(k, &b).unwrap().x;
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut cg = CgSolver {
        relative_tolerance: 1e-12,
        max_iterations: 50_000,
    };
    let solutions = [
        (
            "cholesky nd",
            CholeskySolver::new(Ordering::Custom(nd)).solve(k, &b).unwrap().x,
        ),
        (
            "lblt",
            CholeskySolver::new(Ordering::Amd)
                .solve_indefinite(k, &b)
                .unwrap()
                .unwrap()
                .x,
        ),
        ("lu", LuSolver::default().solve(k, &b).unwrap().x),
        ("cg", cg.solve(k, &b).unwrap().x),
    ];
    for (name, x) in solutions {
        let diff: Vec<f64> = x.iter().zip(&x0).map(|(a, c)| a - c).collect();
        // κ(K + G) ≈ 1e4 (see tests/stabilization.rs): a 1e-12 residual allows ~1e-8.
        assert!(norm(&diff) <= 1e-7 * norm(&x0), "{name}: {:e}", norm(&diff) / norm(&x0));
        let r: Vec<f64> = matvec(k, &x).iter().zip(&b).map(|(a, c)| a - c).collect();
        assert!(
            norm(&r) <= 1e-10 * norm(&b),
            "{name}: residual {:e}",
            norm(&r) / norm(&b)
        );
    }
}

#[test]
fn alpha_and_dirichlet_options_are_checked() {
    let s = setup(2, 1, false, false);
    let mat = material(10.0, 1.0, |_| 1.0);
    let p = Problem::new(&s.space, &s.rules, &s.dofs, &mat).unwrap();
    assert!(
        p.with_fictitious_material(1e-3).is_err(),
        "no fictitious rules were built"
    );
    let p = Problem::new(&s.space, &s.rules, &s.dofs, &mat).unwrap();
    let g = |_: [f64; 3], _: f64| [0.0; 3];
    let err = p
        .with_embedded_dirichlet(EmbeddedDirichlet {
            method: DirichletMethod::Nitsche,
            penalty: 10.0,
            displacement: &g,
        })
        .unwrap_err();
    assert!(err.to_string().contains("surface rules"), "{err}");
    let s = setup(2, 1, true, true);
    for alpha in [0.0, -1.0, 2.0, f64::NAN] {
        let p = Problem::new(&s.space, &s.rules, &s.dofs, &mat).unwrap();
        assert!(p.with_fictitious_material(alpha).is_err(), "alpha = {alpha}");
    }
}

#[test]
fn fixed_faces_clamp_every_component_and_the_solution_respects_them() {
    // The ball R = 1 on [0, 0.9]³: the face x = 0.9 cuts the body and is clamped.
    let grid = Grid::new([0.0; 3], [0.9; 3], [4; 3]).unwrap();
    let space = LagrangeSpace::new(grid.clone(), 1).unwrap();
    let level_set = DiscreteLevelSet::interpolate(space.clone(), &Sphere::new([0.0; 3], 1.0).unwrap());
    let options = RuleOptions {
        geometry_degree: 1,
        interior_order: 2,
        surface: false,
    };
    let rules = CellRules::build(&grid, &level_set, &Saye::new(3).unwrap(), options).unwrap();
    let mut dofs = DofMap::new(&space, &rules, &SYMMETRY).unwrap();
    let before = dofs.n_constrained();
    dofs.fix_faces(&space, &["x_max"]).unwrap();
    let face = space.face_nodes(immergrow_mesh::BoxFace::from_name("x_max").unwrap());
    let mut clamped = 0;
    for &node in &face {
        if let Some(d) = dofs.dof(node, 0) {
            assert!((0..3).all(|c| dofs.is_constrained(d + c)));
            clamped += 1;
        }
    }
    assert!(clamped > 0 && dofs.n_constrained() > before);
    assert!(dofs.fix_faces(&space, &["x_mux"]).is_err());
    let mat = material(10.0, 1.0, |_| 1.3);
    let problem = Problem::new(&space, &rules, &dofs, &mat).unwrap();
    let r = Newton::new(
        &problem,
        NewtonOptions {
            load_steps: 2,
            ..Default::default()
        },
    )
    .run()
    .unwrap();
    for &node in &face {
        if let Some(d) = dofs.dof(node, 0) {
            assert!((0..3).all(|c| r.displacement[d + c] == 0.0));
        }
    }
    // Growth against the clamp is not the free expansion u = 0.3 X (which the same problem
    // without the clamp reproduces: constant_growth_is_exact_with_ghost_penalty_and_alpha_method).
    let u = dofs.displacement_at(&space, &r.displacement, [0.45, 0.0, 0.0]).unwrap();
    assert!((u[0] - 0.3 * 0.45).abs() > 0.1 * 0.3 * 0.45, "{u:?}");
    // Every step converged by one of Newton's criteria.
    assert!(r
        .steps
        .iter()
        .all(|s| s.by_increment || *s.residuals.last().unwrap() <= 1e-10 * s.force_scale));
}

#[test]
fn newton_with_a_kept_factor_skips_factorisations_and_keeps_the_solution() {
    let s = setup(6, 2, false, false);
    let mat = material(10.0, 1.0, |x| 1.0 + 0.3 * radial(x));
    let ghost = GhostPenalty::new(&s.space, &s.dofs, &s.rules, 0.1, 1.0).unwrap();
    let problem = Problem::new(&s.space, &s.rules, &s.dofs, &mat)
        .unwrap()
        .with_constant_form(&ghost)
        .unwrap();
    let options = NewtonOptions {
        load_steps: 2,
        ..Default::default()
    };
    let ordering = || Ordering::Custom(nested_dissection_with(&s.space, &s.dofs, problem.extra_couplings()));
    let mut plain = AutoSolver::new(ordering());
    let reference = Newton::new(&problem, options).linear_solver(&mut plain).run().unwrap();
    let mut kept = AutoSolver::new(ordering());
    kept.reuse_factor = true;
    let result = Newton::new(&problem, options).linear_solver(&mut kept).run().unwrap();
    let used: Vec<Factorisation> = result.steps.iter().flat_map(|st| st.factorisations.clone()).collect();
    let factored = used.iter().filter(|&&f| f == Factorisation::Cholesky).count();
    assert!(
        used.contains(&Factorisation::ReusedCholesky) && factored < used.len(),
        "methods {used:?}"
    );
    // The linear solves meet 1e-12 relative residuals: Newton takes the same path and stops
    // at the same tolerance (1e-10 relative), so the solutions agree to about that level.
    for (a, b) in reference.steps.iter().zip(&result.steps) {
        assert_eq!(
            a.residuals.len(),
            b.residuals.len(),
            "{:?} vs {:?}",
            a.residuals,
            b.residuals
        );
    }
    let diff = reference
        .displacement
        .iter()
        .zip(&result.displacement)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let size = reference.displacement.iter().map(|a| a.abs()).fold(0.0, f64::max);
    assert!(diff <= 1e-9 * size, "max difference {diff:e} of {size:e}");
}

#[test]
fn a_kept_factor_is_not_used_for_a_matrix_it_cannot_precondition() {
    let s = setup(4, 1, false, false);
    let mat = material(10.0, 1.0, |x| 1.0 + 0.3 * radial(x));
    let problem = Problem::new(&s.space, &s.rules, &s.dofs, &mat).unwrap();
    let u = vec![0.0; s.dofs.n_dofs()];
    let values = problem.assemble(&u, 0.0, 0.0, true).unwrap().tangent.unwrap();
    let k = problem.matrix(&values).unwrap();
    let b: Vec<f64> = problem.residual(&u, 1.0, 1.0).unwrap().iter().map(|r| -r).collect();
    let mut solver = CholeskySolver::new(Ordering::Amd);
    assert!(
        solver.solve_with_kept_factor(k, &b, 10, 1e-12).unwrap().is_none(),
        "no factor yet"
    );
    let x = solver.solve(k, &b).unwrap().x;
    // The same matrix: the kept factor is exact, one iteration.
    let again = solver.solve_with_kept_factor(k, &b, 10, 1e-12).unwrap().unwrap();
    assert_eq!(again.method, Factorisation::ReusedCholesky);
    assert!(again.iterations <= 2, "{} iterations", again.iterations);
    let diff = x.iter().zip(&again.x).map(|(a, c)| (a - c).abs()).fold(0.0, f64::max);
    let size = x.iter().map(|a| a.abs()).fold(0.0, f64::max);
    assert!(diff <= 1e-10 * size);
    // −K is negative definite: CG meets negative curvature at once and declines.
    let negated: Vec<f64> = values.iter().map(|v| -v).collect();
    let minus_k = problem.matrix(&negated).unwrap();
    assert!(solver.solve_with_kept_factor(minus_k, &b, 10, 1e-12).unwrap().is_none());
}

#[test]
fn a_single_precision_factor_preconditions_cg_to_the_double_precision_solution() {
    let s = setup(6, 2, false, false);
    let mat = material(10.0, 1.0, |x| 1.0 + 0.3 * radial(x));
    let ghost = GhostPenalty::new(&s.space, &s.dofs, &s.rules, 0.1, 1.0).unwrap();
    let problem = Problem::new(&s.space, &s.rules, &s.dofs, &mat)
        .unwrap()
        .with_constant_form(&ghost)
        .unwrap();
    let u = vec![0.0; s.dofs.n_dofs()];
    let values = problem.assemble(&u, 0.0, 0.0, true).unwrap().tangent.unwrap();
    let k = problem.matrix(&values).unwrap();
    let b: Vec<f64> = problem.residual(&u, 1.0, 1.0).unwrap().iter().map(|r| -r).collect();
    let exact = CholeskySolver::new(Ordering::Amd).solve(k, &b).unwrap().x;
    let mut single = CholeskySolver::new(Ordering::Amd);
    single.precision = FactorPrecision::Single;
    let x = single.solve(k, &b).unwrap();
    assert_eq!(x.method, Factorisation::SingleCholesky);
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let r: Vec<f64> = matvec(k, &x.x).iter().zip(&b).map(|(a, c)| a - c).collect();
    // CG stops at ‖r‖ ≤ 1e-12 ‖b‖ (REUSE_TOLERANCE); κ(K) ≈ 1e5 turns that into ~1e-7.
    assert!(norm(&r) <= 1e-12 * norm(&b), "residual {:e}", norm(&r) / norm(&b));
    let diff: Vec<f64> = x.x.iter().zip(&exact).map(|(a, c)| a - c).collect();
    assert!(norm(&diff) <= 1e-7 * norm(&exact), "{:e}", norm(&diff) / norm(&exact));
    // f32 carries ~7 digits, so CG needs a few iterations rather than one.
    assert!(x.iterations > 1 && x.iterations <= 30, "{} iterations", x.iterations);
    // Newton with it takes the same path as with the double factor.
    let options = NewtonOptions {
        load_steps: 2,
        ..Default::default()
    };
    let ordering = || Ordering::Custom(nested_dissection_with(&s.space, &s.dofs, problem.extra_couplings()));
    let reference = Newton::new(&problem, options)
        .initial_guess(u.clone())
        .linear_solver(&mut AutoSolver::new(ordering()))
        .run()
        .unwrap();
    let mut auto = AutoSolver::new(ordering()).with_factor_precision(FactorPrecision::Single);
    auto.reuse_factor = true;
    let result = Newton::new(&problem, options)
        .initial_guess(u)
        .linear_solver(&mut auto)
        .run()
        .unwrap();
    for (a, b) in reference.steps.iter().zip(&result.steps) {
        assert_eq!(
            a.residuals.len(),
            b.residuals.len(),
            "{:?} vs {:?}",
            a.residuals,
            b.residuals
        );
    }
    let used: Vec<Factorisation> = result.steps.iter().flat_map(|st| st.factorisations.clone()).collect();
    assert!(used.contains(&Factorisation::SingleCholesky), "methods {used:?}");
    // −K is not SPD: the f32 factorisation fails, the f64 one too, and the solver says so,
    // as it does in double precision.
    let negated: Vec<f64> = values.iter().map(|v| -v).collect();
    let minus_k = problem.matrix(&negated).unwrap();
    let mut single = CholeskySolver::new(Ordering::Amd);
    single.precision = FactorPrecision::Single;
    assert!(single.solve(minus_k, &b).is_err());
    // The automatic solver then takes LBLᵀ in f64 and still solves −K x = b.
    let mut auto = AutoSolver::new(Ordering::Amd).with_factor_precision(FactorPrecision::Single);
    let y = auto.solve(minus_k, &b).unwrap();
    assert_eq!(y.method, Factorisation::Lblt);
    let diff: Vec<f64> = y.x.iter().zip(&exact).map(|(a, c)| a + c).collect();
    assert!(norm(&diff) <= 1e-7 * norm(&exact), "{:e}", norm(&diff) / norm(&exact));
}

/// A fibre given by the growth law (`PrescribedGrowth::with_fibre`) is the fibre given as the
/// problem's initial state: bitwise the same solution for a uniform fibre; a law without a
/// fibre grows isotropically, and a zero fibre is an error at the point that names it.
#[test]
fn a_fibre_of_the_growth_law_is_the_fibre_of_the_initial_state() {
    use immergrow_material::{
        EnergyConvention, GrowthMaterial, GrowthState, GrowthTensor, MaterialError, NeoHookean, PrescribedGrowth,
    };
    let s = eighth_ball(3, 1, 1.25, &["x_min", "y_min", "z_min"]);
    let theta = |_: [f64; 3], t: f64| 1.0 + 0.4 * t;
    let solve = |law: PrescribedGrowth, state: Option<GrowthState>| {
        let material = GrowthMaterial::new(
            NeoHookean::new(10.0, 1.0).unwrap(),
            law,
            EnergyConvention::PerReferenceVolume,
        );
        let mut problem = Problem::new(&s.space, &s.rules, &s.dofs, &material).unwrap();
        if let Some(state) = state {
            problem = problem.with_initial_growth_state(state);
        }
        Newton::new(&problem, NewtonOptions::default())
            .run()
            .map(|r| r.displacement)
    };
    let fibre = GrowthState::new(GrowthTensor::transversely_isotropic(1.0, [0.0, 0.0, 1.0].into()).unwrap());
    let by_state = solve(PrescribedGrowth::new(theta), Some(fibre)).unwrap();
    let by_law = solve(PrescribedGrowth::new(theta).with_fibre(|_| [0.0, 0.0, 2.0]), None).unwrap();
    assert_eq!(by_state, by_law);
    let isotropic = solve(PrescribedGrowth::new(theta), None).unwrap();
    assert_ne!(isotropic, by_law);
    let err = solve(PrescribedGrowth::new(theta).with_fibre(|_| [0.0; 3]), None).unwrap_err();
    assert!(
        matches!(
            err,
            SolverError::Material {
                source: MaterialError::NotUnitDirection { .. },
                ..
            }
        ),
        "{err:?}"
    );
}
