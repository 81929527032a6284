//! Box bodies whose faces lie on node planes of the grid: the surface on such a face must be
//! integrated once, by the cells on the body's side (the cells on the other side hold no
//! volume and have no unknowns). With every face flat and on a grid plane, the active cells
//! are exactly the cells of the box and every quadrature is exact, so homogeneous states are
//! reproduced to round-off: an embedded Dirichlet condition (Nitsche; penalty to O(1/β)) and
//! penalty contact against a rigid plane on a lower and on an upper face.

mod common;

use immergrow_contact::{ContactLaw, ContactMethod, PlaneObstacle};
use immergrow_geometry::{AxisBox, CellRules, DiscreteLevelSet, LevelSet, RuleOptions};
use immergrow_material::GrowthState;
use immergrow_mesh::{Grid, LagrangeSpace};
use immergrow_quadrature::Saye;
use immergrow_solver::{
    default_linear_solver, ContactTerm, DirichletMethod, DofMap, EmbeddedDirichlet, Newton, NewtonOptions, Problem,
};
use nalgebra::{Matrix3, Vector3};

struct Setup {
    space: LagrangeSpace<3>,
    rules: CellRules<3>,
    dofs: DofMap,
}

/// The unit cube with 4³ cells (h = 0.25), Q`degree`, the body by nodal interpolation of
/// `body`, Saye q = degree + 2, surface rules.
fn setup(degree: usize, body: &impl LevelSet<3>, symmetry: &[&str]) -> Setup {
    let grid = Grid::new([0.0; 3], [1.0; 3], [4; 3]).unwrap();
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

/// max over active nodes and components of |u_h − u_exact|.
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

/// A full (non-symmetric) displacement gradient G: u = t G X.
const G: [[f64; 3]; 3] = [[0.10, 0.02, -0.03], [0.04, -0.05, 0.01], [-0.02, 0.03, 0.08]];

fn homogeneous(x: [f64; 3], t: f64) -> [f64; 3] {
    std::array::from_fn(|i| t * (0..3).map(|j| G[i][j] * x[j]).sum::<f64>())
}

/// The box [0.25, 0.75]³ (its six faces on node planes, three lower and three upper faces of
/// the cells inside), no growth, u = g(X) = G X prescribed on all of Γ: the exact solution is
/// u = G X. Returns the largest nodal error and the active cells.
fn dirichlet_error(method: DirichletMethod, penalty: f64, degree: usize) -> (f64, usize) {
    let body = AxisBox::new([0.25; 3], [0.75; 3]).unwrap();
    let s = setup(degree, &body, &[]);
    let mat = common::material(10.0, 1.0, |_| 1.0);
    let problem = Problem::new(&s.space, &s.rules, &s.dofs, &mat)
        .unwrap()
        .with_embedded_dirichlet(EmbeddedDirichlet {
            method,
            penalty,
            displacement: &homogeneous,
        })
        .unwrap();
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
    let error = max_nodal_error(&s, &r.displacement, |x| homogeneous(x, 1.0));
    (error, s.dofs.active_cells().len())
}

#[test]
fn nitsche_reproduces_a_homogeneous_deformation_on_a_box_with_faces_on_node_planes() {
    // Nitsche's method is consistent and u = G X is in the space; on the cells of the box the
    // volume rules (full Gauss rules) and the surface rules (Gauss rules on the flat faces)
    // integrate the constant stress exactly, so only round-off remains: the tangent's
    // condition number (β μ/h against the stiffness of an O(1) body, ≲ 1e4 on these 8
    // cells) times ε ≈ 1e-16 times |u| ≈ 0.1 is ~1e-13. Losing the three lower faces (or the
    // edges and corners) leaves them traction-free and gives errors of order |G| |X| ≈ 1e-2.
    for degree in [1, 2] {
        let (error, active) = dirichlet_error(DirichletMethod::Nitsche, 100.0, degree);
        eprintln!("Q{degree} Nitsche: max nodal error {error:e}");
        assert_eq!(active, 8, "Q{degree}: only the cells of the box hold volume");
        assert!(error < 1e-12, "Q{degree}: max nodal error {error:e}");
    }
}

#[test]
fn penalty_error_on_a_box_with_faces_on_node_planes_falls_like_one_over_beta() {
    // The penalty method is not consistent (it drops the traction term), so u = G X is
    // reproduced only to O(1/β): on Γ the condition P N + β (μ/h) (u − g) = 0 holds instead
    // of u = g. With the exact quadrature here (every face on a grid plane) and u − g = 0 at
    // the Gauss points of the faces meaning u = g on the faces, the limit β → ∞ is the exact
    // solution and the error is first order in 1/β: a factor 100 in β divides it by 100
    // (allowed: 50). A face lost to an empty cell keeps an O(1) error whatever β.
    for degree in [1, 2] {
        let e: Vec<f64> = [1e3, 1e5]
            .iter()
            .map(|&b| dirichlet_error(DirichletMethod::Penalty, b, degree).0)
            .collect();
        eprintln!("Q{degree} penalty errors at β = 1e3, 1e5: {e:?}");
        assert!(e[1] < e[0] / 50.0, "Q{degree}: not first order in 1/β: {e:?}");
        // Size: |u − g| ≈ |P N| h/(β μ) with |P N| ≲ 2μ|G| + λ|tr G| ≈ 1.5, i.e. ≈ 4e-6 at
        // β = 1e5 (within a small factor through the body).
        assert!(e[1] < 1e-5, "Q{degree}: {e:?}");
    }
}

/// Exact homogeneous state F = diag(a, a, c) of a box with free lateral faces, one end held
/// by a symmetry plane, the other in penalty contact with a rigid plane: P_xx(a, c) = 0 and
/// P_zz(a, c) = −β ⟨δ(c)⟩ (per reference area), δ the penetration. Solved by a 2 × 2 Newton
/// on the material law alone.
fn homogeneous_state(mat: &common::Material, beta: f64, penetration: impl Fn(f64) -> f64) -> (f64, f64) {
    let p = |a: f64, c: f64| {
        let f = Matrix3::from_diagonal(&Vector3::new(a, a, c));
        mat.material_point(&f, &GrowthState::default(), [0.1, 0.1, 0.1], 1.0, 1.0)
            .unwrap()
            .first_piola_kirchhoff
    };
    let residual = |a: f64, c: f64| {
        let pp = p(a, c);
        [pp[(0, 0)], pp[(2, 2)] / beta + penetration(c).max(0.0)]
    };
    let (mut a, mut c) = (1.05, 1.05);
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

/// Which face of the box meets the obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
enum ContactFace {
    /// The box [0, 0.5]² × [0.5, 1], held at z = 1, grows down onto the plane z = 0.48: its
    /// bottom z = 0.5 is the *lower* face of the cells inside.
    Lower,
    /// The box [0, 0.5]³, held at z = 0, grows up against the plane z = 0.52: its top
    /// z = 0.5 is the *upper* face of the cells inside.
    Upper,
}

struct ContactRun {
    max_node_error: f64,
    penetration: f64,
    exact_penetration: f64,
    force: [f64; 3],
    active_points: usize,
}

fn grown_into_a_plane(degree: usize, face: ContactFace) -> ContactRun {
    // The lateral faces x = 0.5 and y = 0.5 lie on node planes too (upper faces, free).
    let (body, symmetry, plane, normal) = match face {
        ContactFace::Lower => (
            AxisBox::new([-1.0, -1.0, 0.5], [0.5, 0.5, 2.0]).unwrap(),
            ["x_min", "y_min", "z_max"],
            0.48,
            [0.0, 0.0, 1.0], // the obstacle z < 0.48
        ),
        ContactFace::Upper => (
            AxisBox::new([-1.0; 3], [0.5; 3]).unwrap(),
            ["x_min", "y_min", "z_min"],
            0.52,
            [0.0, 0.0, -1.0], // the obstacle z > 0.52
        ),
    };
    let s = setup(degree, &body, &symmetry);
    let mat = common::material(10.0, 1.0, |_| 1.2);
    let penalty = 400.0; // β̂ = 100 with μ = 1, h = 0.25
    let obstacle = PlaneObstacle::new([0.0, 0.0, plane], normal).unwrap();
    let contact = ContactTerm::new(
        vec![Box::new(obstacle)],
        ContactLaw::new(penalty, ContactMethod::Penalty).unwrap(),
    );
    let problem = Problem::new(&s.space, &s.rules, &s.dofs, &mat)
        .unwrap()
        .with_surface_load(&contact)
        .unwrap();
    let options = NewtonOptions {
        load_steps: 2,
        relative_tolerance: 1e-10,
        ..NewtonOptions::default()
    };
    let mut linear = default_linear_solver(&problem);
    let result = Newton::new(&problem, options)
        .linear_solver(linear.as_mut())
        .run()
        .unwrap();
    // Held end Z_h, contact end Z_c (reference): z(Z_c) = Z_h + c (Z_c − Z_h).
    let (held, end) = match face {
        ContactFace::Lower => (1.0, 0.5),
        ContactFace::Upper => (0.0, 0.5),
    };
    let penetration = |c: f64| match face {
        ContactFace::Lower => plane - (held + c * (end - held)),
        ContactFace::Upper => held + c * (end - held) - plane,
    };
    let (a, c) = homogeneous_state(&mat, penalty, penetration);
    let u = &result.displacement;
    let mut max_node_error = 0.0_f64;
    for (rank, &node) in s.dofs.active_nodes().iter().enumerate() {
        let x = s.space.node_coords(node);
        let expected = [(a - 1.0) * x[0], (a - 1.0) * x[1], (c - 1.0) * (x[2] - held)];
        for k in 0..3 {
            max_node_error = max_node_error.max((u[3 * rank + k] - expected[k]).abs());
        }
    }
    let report = contact.report(&problem, u).unwrap();
    ContactRun {
        max_node_error,
        penetration: report.max_penetration,
        exact_penetration: penetration(c),
        force: report.force,
        active_points: report.active_points,
    }
}

#[test]
fn growth_into_a_plane_on_a_lower_and_an_upper_face_is_the_exact_homogeneous_state() {
    // Free growth (ϑ = 1.2, stretch 1.2^(1/3) ≈ 1.0627) would move the contact end by
    // 0.031 beyond the plane; the penalty contact stops it at penetration δ with
    // P_zz = −β δ. Every quadrature is exact, so the state is exact up to the round-off of
    // a converged Newton (relative tolerance 1e-10) on O(1) data. The total force on the
    // body is β δ A along the obstacle's outward normal, A = 0.25 the reference area of the
    // contact face.
    let penalty = 400.0;
    for degree in [1, 2] {
        for face in [ContactFace::Lower, ContactFace::Upper] {
            let run = grown_into_a_plane(degree, face);
            let case = format!("Q{degree} {face:?}");
            eprintln!(
                "{case}: penetration {:.6e} (exact {:.6e}), node error {:.2e}, force {:?}",
                run.penetration, run.exact_penetration, run.max_node_error, run.force
            );
            assert!(run.exact_penetration > 1e-4, "{case}: the test must exercise contact");
            assert!(run.max_node_error < 1e-9, "{case}: node error {:e}", run.max_node_error);
            assert!((run.penetration - run.exact_penetration).abs() < 1e-9, "{case}");
            let f = run.force;
            let expected = penalty * run.exact_penetration * 0.25 * if face == ContactFace::Lower { 1.0 } else { -1.0 };
            assert!(f[0].abs() < 1e-9 && f[1].abs() < 1e-9, "{case}: {f:?}");
            assert!(
                (f[2] - expected).abs() < 1e-8 * expected.abs(),
                "{case}: force {f:?} vs {expected}"
            );
            assert!(run.active_points > 0, "{case}");
        }
    }
}
