use proptest::prelude::*;

use super::{grid_2d, grid_3d, U};
use crate::lattice::LatticeIter;
use crate::{BoxFace, Grid, LagrangeSpace};

fn space<const D: usize>(grid: Grid<D>, p: usize) -> LagrangeSpace<D> {
    LagrangeSpace::new(grid, p).expect("valid degree")
}

#[test]
fn node_lattice_has_p_n_plus_one_nodes_per_axis() {
    let space = space(grid_3d(), 2); // cells [2, 3, 4]
    assert_eq!(space.degree(), 2);
    assert_eq!(space.basis().degree(), 2);
    assert_eq!(space.grid(), &grid_3d());
    assert_eq!(space.nodes_per_axis(), [5, 7, 9]);
    assert_eq!(space.n_nodes(), 5 * 7 * 9);
    for node in 0..space.n_nodes() {
        assert_eq!(space.node_index(space.node_multi_index(node)), node);
    }
    assert_eq!(space.node_index([1, 0, 0]), 1);
    assert_eq!(space.node_index([0, 1, 0]), 5);
}

#[test]
fn node_coordinates_span_the_box_on_a_uniform_lattice() {
    let space = space(grid_2d(), 2); // h = [1, 0.5] so spacing [0.5, 0.25]
    assert_eq!(space.node_coords(0), [-1.0, 0.5]);
    assert_eq!(space.node_coords(space.n_nodes() - 1), [2.0, 3.0]);
    assert_eq!(space.node_coords(space.node_index([3, 5])), [0.5, 1.75]);
}

fn check_cell_nodes_match_local_nodes<const D: usize>(space: &LagrangeSpace<D>) {
    let grid = space.grid();
    let mut nodes = vec![0; space.basis().n_local()];
    for cell in 0..grid.n_cells() {
        space.cell_nodes(cell, &mut nodes);
        assert_eq!(space.cell_nodes_vec(cell), nodes);
        for (a, &node) in nodes.iter().enumerate() {
            let expected = grid.to_physical(cell, space.basis().local_node(a));
            assert_eq!(space.node_coords(node), expected, "cell {cell}, local {a}");
        }
    }
}

#[test]
fn cell_nodes_are_consistent_with_node_coordinates() {
    for p in 1..=3 {
        check_cell_nodes_match_local_nodes(&space(grid_2d(), p));
        check_cell_nodes_match_local_nodes(&space(grid_3d(), p));
        check_cell_nodes_match_local_nodes(&space(Grid::new([0.1], [0.7], [7]).unwrap(), p));
    }
}

#[test]
fn adjacent_cells_share_exactly_the_nodes_of_their_common_face() {
    let p = 2;
    let space = space(grid_3d(), p);
    for face in space.grid().interior_faces() {
        let lower = space.cell_nodes_vec(face.lower);
        let upper = space.cell_nodes_vec(face.upper);
        let shared = lower.iter().filter(|n| upper.contains(n)).count();
        assert_eq!(shared, (p + 1) * (p + 1));
    }
}

fn check_face_nodes<const D: usize>(space: &LagrangeSpace<D>) {
    let grid = space.grid();
    for axis in 0..D {
        for face in [BoxFace::Min(axis), BoxFace::Max(axis)] {
            let nodes = space.face_nodes(face);
            let expected_len: usize = (0..D)
                .filter(|&b| b != axis)
                .map(|b| space.nodes_per_axis()[b])
                .product();
            assert_eq!(nodes.len(), expected_len, "{face}");
            assert!(nodes.windows(2).all(|w| w[0] < w[1]), "sorted, unique");
            let plane = if face.side() == 0 {
                grid.min()[axis]
            } else {
                grid.max()[axis]
            };
            assert!(nodes.iter().all(|&n| space.node_coords(n)[axis] == plane));
            let on_plane = (0..space.n_nodes())
                .filter(|&n| space.node_coords(n)[axis] == plane)
                .count();
            assert_eq!(on_plane, expected_len, "every node on the face is listed");
        }
    }
}

#[test]
fn face_nodes_are_all_nodes_on_the_box_face() {
    for p in 1..=2 {
        let square = Grid::new([0.0; 2], [1.0; 2], [4; 2]).unwrap();
        let cube = Grid::new([0.0; 3], [1.0; 3], [3; 3]).unwrap();
        assert_eq!(space(square.clone(), p).face_nodes(BoxFace::Max(1)).len(), 4 * p + 1);
        assert_eq!(
            space(cube.clone(), p).face_nodes(BoxFace::Min(2)).len(),
            (3 * p + 1).pow(2)
        );
        check_face_nodes(&space(square, p));
        check_face_nodes(&space(cube, p));
        check_face_nodes(&space(grid_3d(), p));
    }
}

#[test]
fn face_of_a_missing_axis_has_no_nodes() {
    assert!(space(grid_2d(), 1).face_nodes(BoxFace::Max(2)).is_empty());
}

fn check_node_cells_invert_cell_nodes<const D: usize>(space: &LagrangeSpace<D>) {
    let mut expected = vec![Vec::new(); space.n_nodes()];
    for cell in 0..space.grid().n_cells() {
        for node in space.cell_nodes_vec(cell) {
            expected[node].push(cell);
        }
    }
    for (node, cells) in expected.iter().enumerate() {
        assert_eq!(&space.node_cells(node), cells, "node {node}");
    }
}

#[test]
fn node_cells_are_the_cells_whose_closure_holds_the_node() {
    for p in 1..=3 {
        check_node_cells_invert_cell_nodes(&space(grid_2d(), p));
        check_node_cells_invert_cell_nodes(&space(grid_3d(), p));
    }
    let s = space(grid_3d(), 1);
    assert_eq!(s.node_cells(s.node_index([1, 1, 1])).len(), 8);
    assert_eq!(s.node_cells(0), vec![0]);
    assert!(s.node_cells(s.n_nodes()).is_empty());
}

/// Interpolates the physical monomial `x^e` with nodal values and evaluates it at `x`.
fn check_physical_monomial_reproduction<const D: usize>(space: &LagrangeSpace<D>, x: [f64; D]) {
    let (cell, xi) = space.grid().locate(x).expect("inside");
    let basis = space.basis();
    let mut values = vec![0.0; basis.n_local()];
    basis.values(xi, &mut values);
    let nodes = space.cell_nodes_vec(cell);
    let monomial = |e: [usize; D], y: [f64; D]| -> f64 { (0..D).map(|k| y[k].powi(e[k] as i32)).product() };
    let scale = space
        .grid()
        .min()
        .iter()
        .chain(space.grid().max().iter())
        .fold(1.0f64, |a, b| a.max(b.abs()));
    let abs_sum: f64 = values.iter().map(|v| v.abs()).sum();
    for e in LatticeIter::new([space.degree() + 1; D]) {
        let total: usize = e.iter().sum();
        let u: f64 = nodes
            .iter()
            .zip(&values)
            .map(|(&n, &v)| monomial(e, space.node_coords(n)) * v)
            .sum();
        // |x^e| <= scale^total; the computed `xi` is off by O(u scale / h), which the
        // derivative of the monomial amplifies by at most total * scale^(total-1) * h.
        let magnitude = scale.powi(total as i32);
        let tol = 64.0 * (D * (total + 8) + values.len()) as f64 * U * magnitude * abs_sum;
        let exact = monomial(e, x);
        assert!((u - exact).abs() <= tol, "e = {e:?}: {u} vs {exact}, tol {tol}");
    }
}

proptest! {
    #[test]
    fn space_interpolation_reproduces_physical_monomials_in_2d(
        p in 1usize..=2, t in prop::array::uniform2(0.0f64..=1.0),
    ) {
        let s = space(grid_2d(), p);
        let x = [-1.0 + 3.0 * t[0], 0.5 + 2.5 * t[1]];
        check_physical_monomial_reproduction(&s, x);
    }

    #[test]
    fn space_interpolation_reproduces_physical_monomials_in_3d(
        p in 1usize..=2, t in prop::array::uniform3(0.0f64..=1.0),
    ) {
        let s = space(grid_3d(), p);
        let x = [0.25 + t[0], -2.0 + 2.0 * t[1], 1.0 + 3.0 * t[2]];
        check_physical_monomial_reproduction(&s, x);
    }
}
