//! Contact with rigid obstacles: tangent, an exact homogeneous confined growth, the
//! augmented Lagrangian, and the extremes (never touching, starting in contact, huge β).

mod common;

use immergrow_contact::{ContactLaw, ContactMethod, Obstacle, PlaneObstacle, SphereObstacle};
use immergrow_geometry::{CellRules, DiscreteLevelSet, HalfSpace, RuleOptions, Sphere};
use immergrow_material::GrowthState;
use immergrow_mesh::{Grid, LagrangeSpace};
use immergrow_quadrature::Saye;
use immergrow_solver::{
    default_linear_solver, ContactTerm, DofMap, LineSearch, Newton, NewtonOptions, NonlinearSystem, Predictor, Problem,
    SolverError,
};
use nalgebra::Matrix3;

struct Setup {
    space: LagrangeSpace<3>,
    rules: CellRules<3>,
    dofs: DofMap,
}

fn setup(grid: Grid<3>, degree: usize, body: &impl immergrow_geometry::LevelSet<3>, symmetry: &[&str]) -> Setup {
    let space = LagrangeSpace::new(grid.clone(), degree).unwrap();
    let level_set = DiscreteLevelSet::interpolate(space.clone(), body);
    let options = RuleOptions {
        geometry_degree: degree,
        interior_order: degree + 1,
        surface: true,
    };
    let rules = CellRules::build(&grid, &level_set, &Saye::new(degree + 2).unwrap(), options).unwrap();
    let dofs = DofMap::new(&space, &rules, symmetry).unwrap();
    Setup { space, rules, dofs }
}

fn pseudo_random(n: usize, scale: f64) -> Vec<f64> {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    (0..n)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            scale * ((state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0)
        })
        .collect()
}

#[test]
fn contact_tangent_matches_finite_differences() {
    // The eighth ball against a plane (z > 0.85) and a curved obstacle (a ball reaching
    // 0.1 into the body at the pole (1, 0, 0)): the curvature term is exercised.
    let grid = Grid::new([0.0; 3], [1.25; 3], [2; 3]).unwrap();
    for degree in [1, 2] {
        let s = setup(grid.clone(), degree, &Sphere::new([0.0; 3], 1.0).unwrap(), &[]);
        let mat = common::material(10.0, 1.0, |x| 1.0 + 0.3 * common::radial(x));
        let obstacles = || -> Vec<Box<dyn Obstacle>> {
            vec![
                Box::new(PlaneObstacle::new([0.0, 0.0, 0.85], [0.0, 0.0, -1.0]).unwrap()),
                Box::new(SphereObstacle::new([1.5, 0.0, 0.0], 0.6).unwrap()),
            ]
        };
        for method in [ContactMethod::Penalty, ContactMethod::AugmentedLagrangian] {
            let contact = ContactTerm::new(obstacles(), ContactLaw::new(50.0, method).unwrap());
            let problem = Problem::new(&s.space, &s.rules, &s.dofs, &mat)
                .unwrap()
                .with_surface_load(&contact)
                .unwrap();
            let u = pseudo_random(s.dofs.n_dofs(), 1e-2);
            if method == ContactMethod::AugmentedLagrangian {
                // Non-zero multipliers, some at points that do not penetrate.
                contact.update_multipliers(&problem, &vec![0.0; u.len()]).unwrap();
                assert!(contact.multipliers().iter().any(|&l| l > 0.0));
            }
            let report = contact.report(&problem, &u).unwrap();
            assert!(report.active_points > 0, "the test must exercise contact");
            let rel = common::relative_tangent_error(&problem, &u, 0.7, 0.7);
            eprintln!(
                "Q{degree} {method:?}: {} active points, relative tangent error {rel:e}",
                report.active_points
            );
            assert!(rel <= 1e-6, "Q{degree} {method:?}: relative tangent error {rel:e}");
        }
    }
}

/// Box body {z < H} on [0, 1]³ (its top cuts the cells; the other faces are the grid's),
/// symmetry on x = 0, y = 0, z = 0, constant ϑ, rigid plane z > Z0 on top. The exact state is
/// homogeneous, F = diag(a, a, c), with the lateral faces free, P_xx(a, c) = 0, and the top
/// in penalty contact, P_zz(a, c) = −β ⟨c H − Z0⟩ (per reference area). Solved here by a
/// 2 × 2 Newton on the material law alone.
fn homogeneous_state(mat: &common::Material, h_top: f64, z0: f64, beta: Option<f64>) -> (f64, f64) {
    let p = |a: f64, c: f64| {
        let f = Matrix3::from_diagonal(&nalgebra::Vector3::new(a, a, c));
        mat.material_point(&f, &GrowthState::default(), [0.1, 0.1, 0.1], 1.0, 1.0)
            .unwrap()
            .first_piola_kirchhoff
    };
    // Unknowns (a, c); residuals P_xx and P_zz/β + ⟨cH − Z0⟩ (or c H − Z0 for β = ∞).
    let residual = |a: f64, c: f64| {
        let pp = p(a, c);
        let contact = match beta {
            Some(b) => pp[(2, 2)] / b + (c * h_top - z0).max(0.0),
            None => c * h_top - z0,
        };
        [pp[(0, 0)], contact]
    };
    let (mut a, mut c) = (1.1, z0 / h_top);
    for _ in 0..50 {
        let r = residual(a, c);
        let e = 1e-7;
        let (ra, rc) = (residual(a + e, c), residual(a, c + e));
        let j = [
            [(ra[0] - r[0]) / e, (rc[0] - r[0]) / e],
            [(ra[1] - r[1]) / e, (rc[1] - r[1]) / e],
        ];
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        let da = -(j[1][1] * r[0] - j[0][1] * r[1]) / det;
        let dc = -(-j[1][0] * r[0] + j[0][0] * r[1]) / det;
        a += da;
        c += dc;
        if da.abs() + dc.abs() < 1e-15 {
            break;
        }
    }
    let r = residual(a, c);
    assert!(
        r[0].abs() < 1e-12 && r[1].abs() < 1e-12,
        "hand solution not converged: {r:?}"
    );
    (a, c)
}

struct Confined {
    max_node_error: f64,
    penetration: f64,
    report: immergrow_solver::ContactReport,
    iterations: Vec<usize>,
}

fn confined_growth(
    degree: usize,
    z0: f64,
    penalty: f64,
    method: ContactMethod,
    tolerance: f64,
    relative_tolerance: f64,
) -> (Confined, (f64, f64)) {
    let h_top = 0.6;
    let grid = Grid::new([0.0; 3], [1.0; 3], [4; 3]).unwrap();
    let body = HalfSpace::<3>::new([0.0, 0.0, h_top], [0.0, 0.0, 1.0]).unwrap();
    let s = setup(grid, degree, &body, &["x_min", "y_min", "z_min"]);
    let mat = common::material(10.0, 1.0, |_| 1.2);
    let plane = PlaneObstacle::new([0.0, 0.0, z0], [0.0, 0.0, -1.0]).unwrap();
    let contact = ContactTerm::new(vec![Box::new(plane)], ContactLaw::new(penalty, method).unwrap());
    let problem = Problem::new(&s.space, &s.rules, &s.dofs, &mat)
        .unwrap()
        .with_surface_load(&contact)
        .unwrap();
    let options = NewtonOptions {
        load_steps: 2,
        relative_tolerance,
        ..NewtonOptions::default()
    };
    let mut linear = default_linear_solver(&problem);
    let mut updates = 0;
    let mut update = |u: &[f64]| {
        let report = contact.report(&problem, u)?;
        if report.max_penetration <= tolerance || updates == 30 {
            return Ok(false);
        }
        updates += 1;
        contact.update_multipliers(&problem, u)?;
        Ok(true)
    };
    let result = Newton::new(&problem, options)
        .linear_solver(linear.as_mut())
        .augmented(&mut update)
        .run()
        .unwrap();
    let u = &result.displacement;
    let exact = homogeneous_state(&mat, h_top, z0, (method == ContactMethod::Penalty).then_some(penalty));
    let (a, c) = exact;
    let mut max_node_error = 0.0_f64;
    for (rank, &node) in s.dofs.active_nodes().iter().enumerate() {
        let x = s.space.node_coords(node);
        let expected = [(a - 1.0) * x[0], (a - 1.0) * x[1], (c - 1.0) * x[2]];
        for k in 0..3 {
            max_node_error = max_node_error.max((u[3 * rank + k] - expected[k]).abs());
        }
    }
    let report = contact.report(&problem, u).unwrap();
    let iterations = result.steps.iter().map(|r| r.total_iterations()).collect();
    (
        Confined {
            max_node_error,
            penetration: report.max_penetration,
            report,
            iterations,
        },
        exact,
    )
}

#[test]
fn confined_growth_is_the_exact_homogeneous_state() {
    // Free growth would lift the top from 0.6 to 0.72; the plane at 0.66 stops it. Then a
    // plane at 0.5 below the top: the body starts in contact and is pushed down.
    for (degree, z0) in [(1, 0.66), (2, 0.66), (1, 0.5)] {
        let penalty = 400.0; // β̂ = 100 with μ = 1, h = 0.25
        let (run, (a, c)) = confined_growth(degree, z0, penalty, ContactMethod::Penalty, f64::INFINITY, 1e-10);
        let delta = c * 0.6 - z0;
        eprintln!(
            "Q{degree}, Z0 = {z0}: a = {a:.12}, c = {c:.12}, penetration {delta:.6e} (FE {:.6e}), node error {:.2e}, iterations {:?}",
            run.penetration, run.max_node_error, run.iterations
        );
        // Round-off of a converged Newton (tolerance 1e-10 relative) on O(1) data.
        assert!(run.max_node_error < 1e-9, "node error {:e}", run.max_node_error);
        assert!((run.penetration - delta).abs() < 1e-9);
        // Total force: −p A e_z with A = 1 the reference top area, p = β δ.
        let f = run.report.force;
        assert!(f[0].abs() < 1e-9 && f[1].abs() < 1e-9, "{f:?}");
        assert!(
            (f[2] + penalty * delta).abs() < 1e-8 * penalty * delta.max(1e-3),
            "{f:?} vs {}",
            -penalty * delta
        );
        assert_eq!(run.report.active_points, run.report.points.len());
        // The nominal pressure is the force per reference area, p = β δ = −P_zz; the Cauchy
        // pressure is per current area: with F = diag(a, a, c) and N = e_z, da/dA = a², so
        // p/a² = −σ_zz (σ = P Fᵀ/J).
        for point in &run.report.points {
            assert!((point.nominal_pressure - penalty * delta).abs() < 1e-8 * penalty * delta.max(1e-3));
            assert!(
                (point.cauchy_pressure - penalty * delta / (a * a)).abs() < 1e-8 * penalty * delta.max(1e-3),
                "{point:?}"
            );
        }
        assert!((run.report.max_cauchy_pressure * a * a - run.report.max_nominal_pressure).abs() < 1e-9);
    }
}

#[test]
fn augmented_lagrangian_reaches_the_penetration_tolerance() {
    let (run, (a, c)) = confined_growth(1, 0.66, 40.0, ContactMethod::AugmentedLagrangian, 1e-8, 1e-10);
    eprintln!(
        "AL: penetration {:.3e}, node error {:.2e} against the exact constraint (a = {a}, c = {c}), iterations {:?}",
        run.penetration, run.max_node_error, run.iterations
    );
    assert!(run.penetration <= 1e-8);
    // The exact constrained state c H = Z0, up to the remaining penetration (strain ~ 1e-8/0.6).
    assert!(run.max_node_error < 1e-7, "{:e}", run.max_node_error);
    // The pure penalty with the same β penetrates far more.
    let (plain, _) = confined_growth(1, 0.66, 40.0, ContactMethod::Penalty, f64::INFINITY, 1e-10);
    assert!(plain.penetration > 1e-3, "{:e}", plain.penetration);
}

#[test]
fn stiff_penalties_reach_the_exact_state_with_the_default_tolerance() {
    // β̂ = 1e4 … 1e10 (β = β̂ μ/h, h = 0.25): the penetration is p/β, down to 1e-11. The
    // residual at the start of a step is β × the predicted penetration (1e9 at β̂ = 1e10),
    // so a tolerance relative to it stopped Newton far too early; the criteria of the
    // default options take their scale from the balanced forces and the energy norm. The
    // state is then exact to the round-off of a converged Newton on O(1) data, whatever
    // the conditioning κ ~ β h/μ (up to 1e10 here).
    let rtol = NewtonOptions::default().relative_tolerance;
    for beta_hat in [1e4, 1e6, 1e8, 1e10] {
        let penalty = beta_hat * 1.0 / 0.25;
        let (run, (_, c)) = confined_growth(1, 0.66, penalty, ContactMethod::Penalty, f64::INFINITY, rtol);
        eprintln!(
            "β̂ = {beta_hat:e}: penetration {:.3e} (exact {:.3e}), node error {:.2e}, iterations {:?}",
            run.penetration,
            c * 0.6 - 0.66,
            run.max_node_error,
            run.iterations
        );
        assert!(run.report.force.iter().all(|f| f.is_finite()));
        assert!(
            run.max_node_error < 1e-9,
            "β̂ = {beta_hat:e}: node error {:e}",
            run.max_node_error
        );
        assert!((run.penetration - (c * 0.6 - 0.66)).abs() < 1e-9);
    }
}

#[test]
fn an_obstacle_that_never_touches_assembles_nothing() {
    let grid = Grid::new([0.0; 3], [1.25; 3], [3; 3]).unwrap();
    let s = setup(
        grid,
        1,
        &Sphere::new([0.0; 3], 1.0).unwrap(),
        &["x_min", "y_min", "z_min"],
    );
    let mat = common::material(10.0, 1.0, |x| 1.0 + 0.3 * common::radial(x));
    let far = PlaneObstacle::new([0.0, 0.0, 5.0], [0.0, 0.0, -1.0]).unwrap();
    let contact = ContactTerm::new(
        vec![Box::new(far)],
        ContactLaw::new(1e4, ContactMethod::Penalty).unwrap(),
    );
    let plain = Problem::new(&s.space, &s.rules, &s.dofs, &mat).unwrap();
    let with_contact = Problem::new(&s.space, &s.rules, &s.dofs, &mat)
        .unwrap()
        .with_surface_load(&contact)
        .unwrap();
    // The automatic settings differ with a contact term (energy line search, no growth
    // predictor); the comparison needs the same Newton path, so both are fixed.
    assert!(!plain.has_contact() && with_contact.has_contact());
    assert_eq!(
        NewtonOptions::default().resolved(true),
        NewtonOptions {
            line_search: LineSearch::Energy,
            predictor: Predictor::None,
            ..NewtonOptions::default()
        }
    );
    let options = NewtonOptions {
        line_search: LineSearch::Residual,
        predictor: Predictor::None,
        ..NewtonOptions::default()
    };
    let run = |p: &Problem<'_, _, _>| {
        let mut linear = default_linear_solver(p);
        Newton::new(p, options).linear_solver(linear.as_mut()).run().unwrap()
    };
    let (a, b) = (run(&plain), run(&with_contact));
    assert_eq!(
        a.displacement, b.displacement,
        "a far obstacle must change nothing, bit for bit"
    );
    let report = contact.report(&with_contact, &b.displacement).unwrap();
    assert_eq!(report.active_points, 0);
    assert_eq!(report.force, [0.0; 3]);
    assert_eq!(report.max_penetration, 0.0);
}

#[test]
fn surface_load_needs_surface_rules() {
    let grid = Grid::new([0.0; 3], [1.25; 3], [2; 3]).unwrap();
    let s = common::eighth_ball(2, 1, 1.25, &[]);
    let _ = grid;
    let mat = common::material(10.0, 1.0, |_| 1.0);
    let contact = ContactTerm::new(
        vec![Box::new(PlaneObstacle::new([0.0; 3], [0.0, 0.0, -1.0]).unwrap())],
        ContactLaw::new(1.0, ContactMethod::Penalty).unwrap(),
    );
    let err = Problem::new(&s.space, &s.rules, &s.dofs, &mat)
        .unwrap()
        .with_surface_load(&contact)
        .unwrap_err();
    assert!(
        matches!(
            err,
            SolverError::MissingRules {
                term: "a surface load",
                ..
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("surface rules"), "{err}");
}
