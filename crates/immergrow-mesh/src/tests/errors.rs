use crate::{BoxFace, Grid, LagrangeBasis, LagrangeSpace, MeshError, MAX_DEGREE};

#[test]
fn grid_rejects_min_not_below_max_and_names_the_values() {
    let err = Grid::new([0.0, 3.5], [1.0, 3.5], [1, 1]).unwrap_err();
    assert_eq!(
        err,
        MeshError::InvalidBounds {
            axis: 1,
            min: 3.5,
            max: 3.5
        }
    );
    assert!(err.to_string().contains("axis 1"));
    assert!(err.to_string().contains("3.5"));
    assert!(Grid::new([2.0], [1.0], [1]).is_err());
}

#[test]
fn grid_rejects_non_finite_bounds() {
    let nan = Grid::new([f64::NAN, 0.0], [1.0, 1.0], [1, 1]).unwrap_err();
    assert!(matches!(nan, MeshError::InvalidBounds { axis: 0, .. }));
    assert!(nan.to_string().contains("NaN"));
    assert!(Grid::new([0.0], [f64::INFINITY], [1]).is_err());
    assert!(Grid::new([f64::NEG_INFINITY], [0.0], [1]).is_err());
}

#[test]
fn grid_rejects_an_extent_that_overflows() {
    let err = Grid::new([-f64::MAX], [f64::MAX], [1]).unwrap_err();
    assert!(matches!(err, MeshError::InvalidBounds { axis: 0, .. }));
}

#[test]
fn grid_rejects_zero_cells_and_names_the_axis() {
    let err = Grid::new([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [2, 2, 0]).unwrap_err();
    assert_eq!(err, MeshError::ZeroCells { axis: 2 });
    assert!(err.to_string().contains("axis 2"));
}

#[test]
fn grid_rejects_cells_too_small_to_resolve() {
    let err = Grid::new([1e16], [1e16 + 4.0], [8]).unwrap_err();
    assert!(matches!(err, MeshError::CellsTooSmall { axis: 0, .. }));
    assert!(err.to_string().contains("0.5"));
}

#[test]
fn grid_rejects_a_cell_count_that_overflows() {
    let err = Grid::new([-1.0, -1.0], [1.0, 1.0], [1 << 40, 1 << 40]).unwrap_err();
    assert!(matches!(err, MeshError::TooManyCells { .. }));
}

#[test]
fn grid_rejects_dimension_zero() {
    assert_eq!(Grid::<0>::new([], [], []), Err(MeshError::ZeroDimension));
    assert_eq!(LagrangeBasis::<0>::new(1), Err(MeshError::ZeroDimension));
}

#[test]
fn basis_rejects_degree_zero_and_too_high_degrees() {
    let err = LagrangeBasis::<2>::new(0).unwrap_err();
    assert_eq!(
        err,
        MeshError::InvalidDegree {
            degree: 0,
            max: MAX_DEGREE
        }
    );
    assert!(err.to_string().contains("degree 0"));
    assert!(LagrangeBasis::<2>::new(MAX_DEGREE + 1).is_err());
    assert!(LagrangeBasis::<2>::new(MAX_DEGREE).is_ok());
}

#[test]
fn space_rejects_degree_zero() {
    let grid = Grid::new([0.0], [1.0], [3]).expect("valid grid");
    assert!(matches!(
        LagrangeSpace::new(grid, 0),
        Err(MeshError::InvalidDegree { degree: 0, .. })
    ));
}

#[test]
fn space_rejects_a_node_count_that_overflows() {
    // 2^62 cells fit in usize, but (3 * 2^31 + 1)^2 nodes do not.
    let grid = Grid::new([-1.0, -1.0], [1.0, 1.0], [1 << 31, 1 << 31]).expect("valid grid");
    assert!(matches!(
        LagrangeSpace::new(grid, 3),
        Err(MeshError::TooManyNodes { .. })
    ));
}

#[test]
fn unknown_face_names_are_rejected_with_the_name() {
    for bad in ["", "x", "xmin", "w_min", "x_mid", "X_MIN", "x_min "] {
        let err = BoxFace::from_name(bad).unwrap_err();
        assert_eq!(err, MeshError::UnknownFaceName { name: bad.to_owned() });
    }
    assert!(BoxFace::from_name("x_mid")
        .unwrap_err()
        .to_string()
        .contains("\"x_mid\""));
}
