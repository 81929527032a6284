use crate::{BoxFace, MeshError};

#[test]
fn face_names_parse_to_axis_and_side() {
    let expected = [
        ("x_min", BoxFace::Min(0)),
        ("x_max", BoxFace::Max(0)),
        ("y_min", BoxFace::Min(1)),
        ("y_max", BoxFace::Max(1)),
        ("z_min", BoxFace::Min(2)),
        ("z_max", BoxFace::Max(2)),
    ];
    for (name, face) in expected {
        assert_eq!(BoxFace::from_name(name), Ok(face));
        assert_eq!(face.to_string(), name);
    }
    assert_eq!(BoxFace::Max(1).axis(), 1);
    assert_eq!(BoxFace::Min(2).side(), 0);
    assert_eq!(BoxFace::Max(0).side(), 1);
    assert_eq!(BoxFace::Max(3).to_string(), "axis3_max");
}

#[test]
fn faces_are_checked_against_the_dimension() {
    assert_eq!(BoxFace::Max(1).check_dimension(2), Ok(BoxFace::Max(1)));
    let err = BoxFace::Min(2).check_dimension(2).unwrap_err();
    assert_eq!(
        err,
        MeshError::FaceAxisOutOfRange {
            face: "z_min".to_owned(),
            axis: 2,
            dim: 2
        }
    );
    assert!(err.to_string().contains("z_min"));
}
