//! What a problem leaves unconstrained: free rigid-body motions counted from the constrained
//! dofs, and grid faces the body fills with nothing constrained on them.

mod common;

use common::eighth_ball;
use immergrow_solver::constraints::{clipped_faces, free_rigid_body_modes};

/// Each symmetry plane x_a = 0 stops the translation along a and the rotations about the two
/// other axes; three planes stop all six motions. Fixing a face stops all six.
#[test]
fn rigid_motions_left_free_by_symmetry_planes_and_fixed_faces() {
    for (faces, free) in [
        (&[][..], 6),
        (&["x_min"][..], 3),
        (&["x_min", "y_min"][..], 1),
        (&["x_min", "y_min", "z_min"][..], 0),
    ] {
        for degree in [1, 2] {
            let s = eighth_ball(4, degree, 1.25, faces);
            assert_eq!(free_rigid_body_modes(&s.space, &s.dofs), free, "{faces:?}, Q{degree}");
        }
    }
    let mut s = eighth_ball(4, 1, 1.25, &[]);
    s.dofs.fix_faces(&s.space, &["x_min"]).unwrap();
    assert_eq!(free_rigid_body_modes(&s.space, &s.dofs), 0);
}

/// The ball of radius 1 on [0, l]³: on l = 1.25 it fills only the symmetry faces (held); on
/// l = 0.9 it also fills the three upper faces, where nothing is constrained (clipped).
#[test]
fn faces_the_body_fills_without_a_constraint_are_clipped() {
    let symmetry = ["x_min", "y_min", "z_min"];
    let s = eighth_ball(6, 1, 1.25, &symmetry);
    assert!(clipped_faces(&s.space, &s.rules, &s.dofs).is_empty());
    let s = eighth_ball(6, 1, 0.9, &symmetry);
    assert_eq!(clipped_faces(&s.space, &s.rules, &s.dofs), ["x_max", "y_max", "z_max"]);
    // Without the symmetry planes the lower faces are free too.
    let s = eighth_ball(6, 1, 1.25, &[]);
    assert_eq!(clipped_faces(&s.space, &s.rules, &s.dofs), ["x_min", "y_min", "z_min"]);
}
