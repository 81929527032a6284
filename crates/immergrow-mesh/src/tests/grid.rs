use proptest::prelude::*;

use super::{grid_2d, grid_3d, U};
use crate::{Grid, InteriorFace, LOCATE_TOLERANCE};

#[test]
fn accessors_report_the_construction_data() {
    let grid = grid_2d();
    assert_eq!(grid.min(), [-1.0, 0.5]);
    assert_eq!(grid.max(), [2.0, 3.0]);
    assert_eq!(grid.cells_per_axis(), [3, 5]);
    assert_eq!(grid.cell_size(), [1.0, 0.5]);
    assert_eq!(grid.cell_measure(), 0.5);
    assert_eq!(grid.n_cells(), 15);
}

#[test]
fn cell_numbering_is_lexicographic_with_axis_0_fastest() {
    let grid = grid_3d();
    assert_eq!(grid.cell_index([1, 0, 0]), 1);
    assert_eq!(grid.cell_index([0, 1, 0]), 2);
    assert_eq!(grid.cell_index([0, 0, 1]), 6);
    for cell in 0..grid.n_cells() {
        assert_eq!(grid.cell_index(grid.cell_multi_index(cell)), cell);
    }
}

#[test]
fn cell_boxes_tile_the_domain_with_shared_faces_agreeing_exactly() {
    let grid = grid_3d();
    let (lo, hi) = grid.cell_box(0);
    assert_eq!(lo, grid.min());
    assert_eq!(grid.cell_box(grid.n_cells() - 1).1, grid.max());
    for i in 0..3 {
        approx::assert_relative_eq!(hi[i] - lo[i], grid.cell_size()[i], max_relative = 4.0 * U);
    }
    for face in grid.interior_faces() {
        let lower_hi = grid.cell_box(face.lower).1[face.axis];
        let upper_lo = grid.cell_box(face.upper).0[face.axis];
        assert_eq!(lower_hi, upper_lo);
    }
}

#[test]
fn to_physical_maps_reference_corners_to_cell_corners_exactly() {
    let grid = grid_3d();
    for cell in 0..grid.n_cells() {
        let (lo, hi) = grid.cell_box(cell);
        assert_eq!(grid.to_physical(cell, [0.0; 3]), lo);
        assert_eq!(grid.to_physical(cell, [1.0; 3]), hi);
        assert_eq!(grid.to_physical(cell, [1.0, 0.0, 1.0]), [hi[0], lo[1], hi[2]]);
    }
}

/// Round-off bound for recovering `xi` by `locate`: coordinates of magnitude `scale`
/// carry errors of a few ulps, which are amplified by `1 / h` in `xi`.
fn xi_tolerance(scale: f64, h: f64) -> f64 {
    8.0 * U * (scale / h + 1.0)
}

fn check_locate_round_trip<const D: usize>(grid: &Grid<D>, cell: usize, xi: [f64; D]) {
    let x = grid.to_physical(cell, xi);
    let (found, found_xi) = grid.locate(x).expect("point is inside");
    assert_eq!(found, cell, "x = {x:?}");
    let scale = grid
        .min()
        .iter()
        .chain(grid.max().iter())
        .fold(0.0f64, |a, b| a.max(b.abs()));
    for k in 0..D {
        let tol = xi_tolerance(scale, grid.cell_size()[k]);
        assert!((found_xi[k] - xi[k]).abs() <= tol, "{found_xi:?} vs {xi:?}");
    }
}

proptest! {
    #[test]
    fn locate_inverts_to_physical_in_2d(
        cell in 0usize..15, xi in prop::array::uniform2(1e-9f64..1.0 - 1e-9),
    ) {
        check_locate_round_trip(&grid_2d(), cell, xi);
    }

    #[test]
    fn locate_inverts_to_physical_in_3d(
        cell in 0usize..24, xi in prop::array::uniform3(1e-9f64..1.0 - 1e-9),
    ) {
        check_locate_round_trip(&grid_3d(), cell, xi);
    }

    #[test]
    fn locate_inverts_to_physical_far_from_the_origin(
        cell in 0usize..21, xi in prop::array::uniform1(1e-6f64..1.0 - 1e-6),
    ) {
        let grid = Grid::new([1000.0], [1001.0], [21]).expect("valid grid");
        check_locate_round_trip(&grid, cell, xi);
    }

    #[test]
    fn located_point_maps_back_to_itself(x in prop::array::uniform3(-2.0f64..4.0)) {
        let grid = grid_3d();
        let (lo, hi) = (grid.min(), grid.max());
        let x = std::array::from_fn(|k| lo[k] + (x[k] + 2.0) / 6.0 * (hi[k] - lo[k]));
        let (cell, xi) = grid.locate(x).expect("point is inside");
        prop_assert!(xi.iter().all(|t| (0.0..=1.0).contains(t)));
        let back = grid.to_physical(cell, xi);
        for k in 0..3 {
            prop_assert!((back[k] - x[k]).abs() <= 8.0 * U * 4.0);
        }
    }
}

#[test]
fn points_on_interior_faces_belong_to_the_upper_cell() {
    let grid = grid_2d();
    for face in grid.interior_faces() {
        let (lo, hi) = grid.cell_box(face.upper);
        let mut x = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
        x[face.axis] = lo[face.axis];
        let (cell, xi) = grid.locate(x).expect("inside");
        assert_eq!(cell, face.upper);
        assert_eq!(xi[face.axis], 0.0);
    }
}

#[test]
fn interior_vertices_belong_to_the_upper_cell_on_every_axis() {
    let grid = grid_3d();
    let (lo, _) = grid.cell_box(grid.cell_index([1, 2, 3]));
    assert_eq!(grid.locate(lo), Some((grid.cell_index([1, 2, 3]), [0.0; 3])));
}

#[test]
fn box_corners_and_max_faces_belong_to_boundary_cells() {
    let grid = grid_3d();
    let last = grid.n_cells() - 1;
    assert_eq!(grid.locate(grid.min()), Some((0, [0.0; 3])));
    assert_eq!(grid.locate(grid.max()), Some((last, [1.0; 3])));
    let [x0, y0, _] = grid.min();
    let [x1, y1, z1] = grid.max();
    let (cell, xi) = grid.locate([x1, y0, z1]).expect("corner is inside");
    assert_eq!(grid.cell_multi_index(cell), [1, 0, 3]);
    assert_eq!(xi, [1.0, 0.0, 1.0]);
    let (cell, xi) = grid.locate([x0, 0.5 * (y0 + y1), z1]).expect("face is inside");
    assert_eq!(grid.cell_multi_index(cell)[2], 3);
    assert_eq!(xi[2], 1.0);
}

#[test]
fn points_slightly_outside_are_clamped_onto_the_box() {
    let grid = grid_2d();
    let extent = [3.0, 2.5];
    let nudge = 0.5 * LOCATE_TOLERANCE;
    let below = [-1.0 - nudge * extent[0], 0.5 - nudge * extent[1]];
    assert_eq!(grid.locate(below), Some((0, [0.0, 0.0])));
    let above = [2.0 + nudge * extent[0], 1.25];
    let (cell, xi) = grid.locate(above).expect("within tolerance");
    assert_eq!(grid.cell_multi_index(cell), [2, 1]);
    assert_eq!(xi, [1.0, 0.5]);
}

#[test]
fn points_far_outside_or_not_finite_are_not_located() {
    let grid = grid_2d();
    let extent = 3.0;
    assert_eq!(grid.locate([2.0 + 10.0 * LOCATE_TOLERANCE * extent, 1.0]), None);
    assert_eq!(grid.locate([-1.5, 1.0]), None);
    assert_eq!(grid.locate([0.0, 3.5]), None);
    assert_eq!(grid.locate([f64::NAN, 1.0]), None);
    assert_eq!(grid.locate([0.0, f64::INFINITY]), None);
}

#[test]
fn neighbours_are_across_the_requested_face() {
    let grid = grid_3d();
    let cell = grid.cell_index([1, 1, 2]);
    assert_eq!(grid.neighbour(cell, 0, 0), Some(grid.cell_index([0, 1, 2])));
    assert_eq!(grid.neighbour(cell, 0, 1), None);
    assert_eq!(grid.neighbour(cell, 1, 0), Some(grid.cell_index([1, 0, 2])));
    assert_eq!(grid.neighbour(cell, 1, 1), Some(grid.cell_index([1, 2, 2])));
    assert_eq!(grid.neighbour(cell, 2, 1), Some(grid.cell_index([1, 1, 3])));
    assert_eq!(grid.neighbour(0, 2, 0), None);
}

#[test]
fn neighbour_rejects_bad_axis_side_or_cell() {
    let grid = grid_3d();
    assert_eq!(grid.neighbour(0, 3, 1), None);
    assert_eq!(grid.neighbour(0, 0, 2), None);
    assert_eq!(grid.neighbour(grid.n_cells(), 0, 0), None);
}

#[test]
fn interior_faces_are_counted_once_per_axis_and_match_neighbours() {
    let grid = grid_3d(); // cells [2, 3, 4]
    let faces = grid.interior_faces();
    let expected = 3 * 4 + 2 * 2 * 4 + 2 * 3 * 3;
    assert_eq!(faces.len(), expected);
    assert_eq!(grid.n_interior_faces(), expected);
    for &InteriorFace { axis, lower, upper } in &faces {
        assert_eq!(grid.neighbour(lower, axis, 1), Some(upper));
        assert_eq!(grid.neighbour(upper, axis, 0), Some(lower));
    }
    let neighbour_count: usize = (0..grid.n_cells())
        .flat_map(|c| (0..3).flat_map(move |a| (0..2).map(move |s| (c, a, s))))
        .filter(|&(c, a, s)| grid.neighbour(c, a, s).is_some())
        .count();
    assert_eq!(neighbour_count, 2 * expected);
    let mut unique = faces.clone();
    unique.sort_by_key(|f| (f.axis, f.lower));
    unique.dedup();
    assert_eq!(unique.len(), faces.len());
}

#[test]
fn one_dimensional_grid_works() {
    let grid = Grid::new([0.0], [1.0], [4]).expect("valid grid");
    assert_eq!(grid.locate([0.5]), Some((2, [0.0])));
    assert_eq!(grid.interior_faces().len(), 3);
    assert_eq!(grid.neighbour(3, 0, 1), None);
}

#[test]
fn single_cell_grid_has_no_interior_faces() {
    let grid = Grid::new([0.0, 0.0], [1.0, 1.0], [1, 1]).expect("valid grid");
    assert!(grid.interior_faces().is_empty());
    assert_eq!(grid.locate([1.0, 0.0]), Some((0, [1.0, 0.0])));
}

#[test]
fn face_membership_uses_the_face_coordinates_of_cell_box_exactly() {
    // h = 0.1 is inexact: the face between cells 2 and 3 is at 3 * 0.1 = 0.30000000000000004,
    // so the literal 0.3 lies just below it, in cell 2.
    let grid = Grid::new([0.0], [1.0], [10]).expect("valid grid");
    let face = grid.cell_box(3).0[0];
    assert_eq!(grid.locate([face]), Some((3, [0.0])));
    let (cell, xi) = grid.locate([0.3]).expect("inside");
    assert_eq!(cell, 2);
    assert!((xi[0] - 1.0).abs() <= 8.0 * U * 10.0);
}

#[test]
fn cells_containing_a_node_a_face_point_and_an_interior_point() {
    let grid = Grid::new([0.0; 3], [1.0; 3], [4; 3]).unwrap();
    // An interior node belongs to 8 cells, each seeing it at a corner.
    let at_node = grid.cells_containing([0.5, 0.25, 0.75]);
    assert_eq!(at_node.len(), 8);
    for (cell, xi) in &at_node {
        assert_eq!(grid.to_physical(*cell, *xi), [0.5, 0.25, 0.75]);
        assert!(xi.iter().all(|t| *t == 0.0 || *t == 1.0));
    }
    let mut cells: Vec<usize> = at_node.iter().map(|c| c.0).collect();
    cells.sort_unstable();
    cells.dedup();
    assert_eq!(cells.len(), 8);
    // A point on one interior face: 2 cells; inside a cell: 1; on the box corner: 1.
    assert_eq!(grid.cells_containing([0.5, 0.3, 0.6]).len(), 2);
    assert_eq!(grid.cells_containing([0.1, 0.3, 0.6]).len(), 1);
    assert_eq!(grid.cells_containing([0.0, 0.0, 0.0]).len(), 1);
    assert!(grid.cells_containing([2.0, 0.0, 0.0]).is_empty());
    // The first is always locate's cell.
    assert_eq!(
        grid.cells_containing([0.5, 0.3, 0.6])[0],
        grid.locate([0.5, 0.3, 0.6]).unwrap()
    );
}
