//! Geometry mapping: pre-images of a deformed mesh, L² projection of the grown level set, and
//! the transfer of the map to the original configuration.

mod common;

use immergrow_geometry::{CellRules, DiscreteLevelSet, LevelSet, RuleOptions, Sphere};
use immergrow_mesh::{Grid, LagrangeSpace};
use immergrow_quadrature::Saye;
use immergrow_solver::mapping::{project_level_set, DeformedMesh, MassMatrix, ProjectionOptions, ReferenceMap};
use immergrow_solver::DofMap;

/// The ball R = 0.5 on [0, 1.25]³ with n³ cells, Q`degree`, and the dof vector of u = g(X).
fn deformed_ball(n: usize, degree: usize, g: impl Fn([f64; 3]) -> [f64; 3]) -> (LagrangeSpace<3>, DofMap, Vec<f64>) {
    let grid = Grid::new([0.0; 3], [1.25; 3], [n; 3]).unwrap();
    let space = LagrangeSpace::new(grid.clone(), degree).unwrap();
    let ball = DiscreteLevelSet::interpolate(space.clone(), &Sphere::new([0.0; 3], 0.5).unwrap());
    let options = RuleOptions {
        geometry_degree: degree,
        interior_order: degree + 1,
        surface: false,
    };
    let rules = CellRules::build(&grid, &ball, &Saye::new(degree + 2).unwrap(), options).unwrap();
    let dofs = DofMap::new(&space, &rules, &[]).unwrap();
    let mut u = vec![0.0; dofs.n_dofs()];
    for (rank, &node) in dofs.active_nodes().iter().enumerate() {
        let d = g(space.node_coords(node));
        u[3 * rank..3 * rank + 3].copy_from_slice(&d);
    }
    (space, dofs, u)
}

#[test]
fn preimages_invert_the_deformation_and_report_uncovered_points() {
    // A smooth non-affine deformation, exact in neither Q1 nor Q2: x = X + u_h(X).
    let g = |x: [f64; 3]| {
        [
            0.3 * x[0] + 0.1 * x[1] * x[1],
            0.2 * x[1] + 0.05 * x[0] * x[2],
            0.25 * x[2],
        ]
    };
    for degree in [1, 2] {
        let (space, dofs, u) = deformed_ball(6, degree, g);
        let mesh = DeformedMesh::new(&space, &dofs, &u).unwrap();
        let mut checked = 0;
        for k in 0..200 {
            // Reference points inside active cells (a lattice in the ball), mapped forward.
            let t = k as f64 / 200.0;
            let x_ref = [
                0.45 * t,
                0.4 * (1.0 - t) * (0.3 + 0.7 * t),
                0.35 * (0.5 + 0.5 * (7.0 * t).sin()),
            ];
            let Some(uh) = dofs.displacement_at(&space, &u, x_ref) else {
                continue;
            };
            let x = [x_ref[0] + uh[0], x_ref[1] + uh[1], x_ref[2] + uh[2]];
            let p = mesh.preimage(x).expect("a mapped point of an active cell is covered");
            assert!(p.covered);
            let back = dofs.displacement_at(&space, &u, p.position).unwrap();
            for k in 0..3 {
                // Round-off of Newton on the cell map (tolerance 1e-13 h).
                assert!(
                    (p.position[k] + back[k] - x[k]).abs() < 1e-11,
                    "Q{degree}: {p:?} for {x:?}"
                );
                assert!(
                    (p.position[k] - x_ref[k]).abs() < 1e-10,
                    "Q{degree}: {p:?} vs {x_ref:?}"
                );
            }
            checked += 1;
        }
        assert!(checked > 150);
        // Far outside every deformed cell.
        assert!(mesh.preimage([3.0, 3.0, 3.0]).is_none());
        assert!(mesh.preimage_extended([3.0, 3.0, 3.0], 1.0).is_none());
    }
}

/// Volume of {f > 0} on the grid of `level_set` (Saye, order degree + 2).
fn body_volume(level_set: &DiscreteLevelSet<3>) -> f64 {
    let space = level_set.space();
    let options = RuleOptions {
        geometry_degree: space.degree(),
        interior_order: space.degree() + 1,
        surface: false,
    };
    CellRules::build(
        space.grid(),
        level_set,
        &Saye::new(space.degree() + 2).unwrap(),
        options,
    )
    .unwrap()
    .total_volume()
}

#[test]
fn compatible_growth_maps_the_ball_onto_the_grown_ball_at_second_order() {
    // u = (ϑ − 1) X with ϑ = 2: the ball R = 0.5 becomes the ball of radius 1 (an eighth in
    // the box). Theory: the projected zero level set is O(h^{p+1}) from the exact sphere
    // (consistent mass); the volume error is measured and must fall at rate ≥ 1.8 for Q1.
    let exact = std::f64::consts::PI / 6.0;
    let mut errors = Vec::new();
    for n in [8, 16] {
        let (space, dofs, u) = deformed_ball(n, 1, |x| x);
        let mesh = DeformedMesh::new(&space, &dofs, &u).unwrap();
        let old = DiscreteLevelSet::interpolate(space.clone(), &Sphere::new([0.0; 3], 0.5).unwrap());
        let h = 1.25 / n as f64;
        let options = ProjectionOptions {
            mass: MassMatrix::Consistent,
            outside: -3.0 * h,
            reach: 2.0,
            order: 3,
        };
        let projected = project_level_set(&mesh, &|x| old.value(x), &options).unwrap();
        let e = (body_volume(&projected.level_set) - exact).abs() / exact;
        eprintln!("n = {n}: relative volume error {e:.3e}, points {:?}", projected.points);
        errors.push(e);
        // The map to the original configuration: X₀ = x / 2, F_acc = 2 I.
        let transferred = ReferenceMap::identity(&space).transfer(&mesh, 2.0).unwrap();
        let map = &transferred.map;
        let acc = map
            .at(space.grid().locate([0.3, 0.2, 0.1]).unwrap().0, [0.5; 3])
            .unwrap();
        for r in 0..3 {
            for c in 0..3 {
                let expected = if r == c { 2.0 } else { 0.0 };
                assert!(
                    (acc.deformation_gradient[(r, c)] - expected).abs() < 1e-10,
                    "{acc:?} {transferred:?}"
                );
            }
        }
        assert!((acc.jacobian - 8.0).abs() < 1e-9);
    }
    let rate = (errors[0] / errors[1]).log2();
    assert!(rate > 1.8, "volume error rate {rate}: {errors:?}");
}

#[test]
fn lumped_projection_is_less_accurate_than_the_consistent_one() {
    let (space, dofs, u) = deformed_ball(8, 1, |x| x);
    let mesh = DeformedMesh::new(&space, &dofs, &u).unwrap();
    let old = DiscreteLevelSet::interpolate(space.clone(), &Sphere::new([0.0; 3], 0.5).unwrap());
    let options = |mass| ProjectionOptions {
        mass,
        outside: -3.0 * 1.25 / 8.0,
        reach: 2.0,
        order: 3,
    };
    let consistent = project_level_set(&mesh, &|x| old.value(x), &options(MassMatrix::Consistent)).unwrap();
    let lumped = project_level_set(&mesh, &|x| old.value(x), &options(MassMatrix::Lumped)).unwrap();
    // Both give the body; row-sum lumping adds a smoothing error O(h² |∇²f|) (|∇²f| ~ 1/r for
    // the distance to a sphere): it must stay within h of the exact radius on the x axis,
    // and the consistent projection (exact here on the axis) within 1 %.
    let radius = |ls: &DiscreteLevelSet<3>| {
        let (mut lo, mut hi) = (0.5, 1.2);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if ls.value([mid, 0.0, 0.0]) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    };
    let (rc, rl) = (radius(&consistent.level_set), radius(&lumped.level_set));
    eprintln!("radius on the x axis: consistent {rc}, lumped {rl}");
    assert!((rc - 1.0).abs() < 0.01, "{rc}");
    assert!((rl - 1.0).abs() < 1.25 / 8.0, "{rl}");
}
