//! Tests of the interface triangulation: the eighth sphere R = 1 in the box [0, 1.25]³
//! (exact area π/2, volume π/6), and a plane that passes through lattice points.

use super::*;
use crate::test_support::TestDir;
use immergrow_geometry::{classify_cells, CellKind, HalfSpace, LevelSet, Sphere};
use immergrow_mesh::LagrangeSpace;
use std::f64::consts::{FRAC_PI_2, PI};

/// Asymptotic convergence rate of the area and volume: both are second order in the
/// sub-lattice spacing h/s (piecewise-linear surface) and, for Q1, in h (the nodal level
/// set's zero set is O(h²) from the sphere). Q2's O(h³) level-set error lies below the
/// triangulation's, so its rate at fixed s is 2 too.
const RATE: f64 = 2.0;
/// Allowed deviation of an observed rate from [`RATE`] (pre-asymptotic terms).
const RATE_SLACK: f64 = 0.2;

/// The cut cells of `level_set` on `grid`, classified with the cell polynomials.
fn cut_cells(grid: &Grid<3>, level_set: &impl LevelSet<3>, degree: usize) -> Vec<usize> {
    let kinds = classify_cells(grid, level_set, degree).unwrap();
    (0..grid.n_cells()).filter(|&c| kinds[c] == CellKind::Cut).collect()
}

/// The nodal Q`degree` level set of the unit sphere about the origin on `n³` cells of
/// [0, 1.25]³, and its interface with `s` sub-intervals per cell.
fn eighth_sphere(degree: usize, n: usize, s: usize) -> (DiscreteLevelSet<3>, TriangleSurface) {
    let grid = Grid::new([0.0; 3], [1.25; 3], [n; 3]).unwrap();
    let space = LagrangeSpace::new(grid.clone(), degree).unwrap();
    let psi = DiscreteLevelSet::interpolate(space, &Sphere::new([0.0; 3], 1.0).unwrap());
    let surface = triangulate_interface(&psi, &cut_cells(&grid, &psi, degree), s).unwrap();
    (psi, surface)
}

/// Observed rates log2(e_k / e_{k+1}) of successive errors, each halving the spacing.
fn rates(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|e| (e[0] / e[1]).abs().log2()).collect()
}

fn assert_rates(what: &str, errors: &[f64]) {
    for rate in rates(errors) {
        assert!(
            (rate - RATE).abs() <= RATE_SLACK,
            "{what}: rate {rate}, errors {errors:?}"
        );
    }
}

fn centroid(surface: &TriangleSurface, t: usize) -> [f64; 3] {
    let [p0, p1, p2] = surface.triangles[t].map(|i| surface.points[i]);
    std::array::from_fn(|k| (p0[k] + p1[k] + p2[k]) / 3.0)
}

/// Every directed edge is used once; every edge is used by two triangles in opposite
/// directions, except edges used once, which must lie on a face of the box [lo, hi].
fn assert_watertight_and_consistently_oriented(surface: &TriangleSurface, lo: [f64; 3], hi: [f64; 3]) {
    let mut directed = std::collections::HashSet::new();
    for tri in &surface.triangles {
        for k in 0..3 {
            let edge = [tri[k], tri[(k + 1) % 3]];
            assert!(
                directed.insert(edge),
                "directed edge {edge:?} used twice: inconsistent orientation"
            );
        }
    }
    let boundary = surface.boundary_edges();
    for [a, b] in &boundary {
        let (pa, pb) = (surface.points[*a], surface.points[*b]);
        let on_face = (0..3).any(|k| (pa[k] == lo[k] && pb[k] == lo[k]) || (pa[k] == hi[k] && pb[k] == hi[k]));
        assert!(on_face, "open edge {pa:?}–{pb:?} inside the box");
    }
    // Directed edges = 3 × triangles; interior edges appear twice, boundary edges once.
    assert_eq!((directed.len() - boundary.len()) % 2, 0);
}

#[test]
fn q1_nodal_sphere_area_and_volume_converge_at_second_order() {
    let (mut area, mut volume) = (Vec::new(), Vec::new());
    for n in [8, 16, 32] {
        let (_, surface) = eighth_sphere(1, n, 2);
        area.push(surface.area() - FRAC_PI_2);
        volume.push(surface.enclosed_volume([0.0; 3]) - PI / 6.0);
    }
    assert_rates("Q1 area", &area);
    assert_rates("Q1 volume", &volume);
}

#[test]
fn q2_nodal_sphere_area_converges_at_second_order_in_the_sub_lattice_spacing() {
    let refine_cells: Vec<f64> = [8, 16, 32]
        .iter()
        .map(|&n| eighth_sphere(2, n, 2).1.area() - FRAC_PI_2)
        .collect();
    assert_rates("Q2 area, h halved", &refine_cells);
    let refine_lattice: Vec<f64> = [2, 4, 8]
        .iter()
        .map(|&s| eighth_sphere(2, 8, s).1.area() - FRAC_PI_2)
        .collect();
    assert_rates("Q2 area, h/s halved at fixed h", &refine_lattice);
}

#[test]
fn sphere_interface_is_watertight_on_the_zero_set_and_outward() {
    for degree in [1, 2] {
        let (psi, surface) = eighth_sphere(degree, 8, 3);
        assert!(surface.n_triangles() > 1000);
        assert_eq!(surface.cell_of_point.len(), surface.points.len());
        for (p, &cell) in surface.points.iter().zip(&surface.cell_of_point) {
            assert!(
                psi.value(*p).abs() <= 1e-12,
                "Q{degree}: ψ({p:?}) = {:e}",
                psi.value(*p)
            );
            let (lo, hi) = psi.space().grid().cell_box(cell);
            assert!(
                (0..3).all(|k| lo[k] <= p[k] && p[k] <= hi[k]),
                "vertex outside its cell"
            );
        }
        assert_watertight_and_consistently_oriented(&surface, [0.0; 3], [1.25; 3]);
        assert!(
            !surface.boundary_edges().is_empty(),
            "the eighth sphere ends on the symmetry planes"
        );
        for t in 0..surface.n_triangles() {
            let (n, x) = (surface.area_vector(t), centroid(&surface, t));
            assert!(dot(n, x) > 0.0, "Q{degree}: triangle {t} points inwards");
        }
    }
}

#[test]
fn plane_through_lattice_points_is_triangulated_exactly() {
    // The body x + y < 1 in the unit cube; the plane passes through lattice points, where
    // ψ is zero up to round-off, and touches some cells only along an edge.
    let grid = Grid::new([0.0; 3], [1.0; 3], [4; 3]).unwrap();
    let plane = HalfSpace::new([0.5, 0.5, 0.0], [1.0, 1.0, 0.0]).unwrap();
    let cut = cut_cells(&grid, &plane, 1);
    let surface = triangulate_interface_with(&grid, &cut, 2, |cell| {
        let (lo, hi) = grid.cell_box(cell);
        plane.restrict(lo, hi, 1)
    })
    .unwrap();
    assert!((surface.area() - 2f64.sqrt()).abs() < 1e-13, "{}", surface.area());
    // Cones from the origin: height 1/√2 over the area √2.
    assert!((surface.enclosed_volume([0.0; 3]) - 1.0 / 3.0).abs() < 1e-13);
    for p in &surface.points {
        assert!((p[0] + p[1] - 1.0).abs() < 1e-15, "{p:?}");
    }
    assert_watertight_and_consistently_oriented(&surface, [0.0; 3], [1.0; 3]);
    for t in 0..surface.n_triangles() {
        let n = surface.area_vector(t);
        assert!(n[0] >= 0.0 && n[1] >= 0.0 && n[2].abs() < 1e-15, "{n:?}");
    }
}

#[test]
fn surface_is_written_as_poly_data_with_its_cells() {
    let dir = TestDir::new("interface");
    let (_, surface) = eighth_sphere(1, 4, 2);
    surface.to_poly_data().unwrap().write(dir.path().join("s.vtp")).unwrap();
    let root = dir.parse("s.vtp");
    let piece = root.child("PolyData").child("Piece");
    assert_eq!(piece.count("NumberOfPoints"), surface.points.len());
    assert_eq!(piece.count("NumberOfPolys"), surface.n_triangles());
    let cells = piece.child("PointData").array(BACKGROUND_CELL_FIELD).numbers();
    assert!(cells.iter().zip(&surface.cell_of_point).all(|(a, &b)| *a == b as f64));
}

#[test]
fn bad_arguments_are_errors_naming_the_cell_or_parameter() {
    let grid = Grid::new([0.0; 3], [1.0; 3], [2; 3]).unwrap();
    let poly = |_| Ok(Bernstein::constant(3, 1.0));
    for s in [0, MAX_SUBDIVISIONS + 1] {
        let e = triangulate_interface_with(&grid, &[0], s, poly).unwrap_err();
        assert!(
            matches!(
                e,
                IoError::InvalidParameter {
                    name: "subdivisions",
                    ..
                }
            ),
            "{e}"
        );
    }
    let e = triangulate_interface_with(&grid, &[8], 2, poly).unwrap_err();
    assert!(matches!(e, IoError::BackgroundCell { cell: 8, .. }), "{e}");
    let e = triangulate_interface_with(&grid, &[1, 1], 2, poly).unwrap_err();
    assert!(matches!(e, IoError::BackgroundCell { cell: 1, .. }), "{e}");
    let flat = |_| Ok(Bernstein::constant(2, 1.0));
    let e = triangulate_interface_with(&grid, &[3], 2, flat).unwrap_err();
    assert!(matches!(e, IoError::Polynomial { cell: 3, .. }), "{e}");
    let failing = |cell| {
        Err(GeometryError::InvalidParameter {
            name: "test",
            reason: format!("no polynomial for {cell}"),
        })
    };
    let e = triangulate_interface_with(&grid, &[5], 2, failing).unwrap_err();
    assert!(e.to_string().contains("cell 5"), "{e}");
    // One-signed cells have no interface.
    assert_eq!(
        triangulate_interface_with(&grid, &[0, 1], 2, poly)
            .unwrap()
            .n_triangles(),
        0
    );
}
