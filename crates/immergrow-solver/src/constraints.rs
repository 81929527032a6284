//! What a problem leaves unconstrained, checked when Newton starts ([`crate::Newton::run`]
//! logs a warning for each):
//!
//! - **free rigid-body motions**: the six rigid modes r(X) = a + ω × (X − X_c) restricted to
//!   the constrained dofs (symmetry planes, fixed faces). A combination of them that vanishes
//!   on every constrained dof moves the body without strain, so the tangent is singular there
//!   (only a surface displacement condition or a load with stiffness holds it);
//! - **clipped bodies**: a face of the grid box that the body fills (an inside cell touches
//!   it) where the normal displacement is free (no symmetry plane, no fixed face). There the body is cut off by the grid and its cut face
//!   is traction-free, which is rarely what a user meant. Only inside cells are looked at, so
//!   a body that crosses a face inside cut cells alone is not reported.

use crate::DofMap;
use immergrow_geometry::{CellKind, CellRules};
use immergrow_mesh::{BoxFace, LagrangeSpace};
use nalgebra::{Matrix6, SymmetricEigen};

/// Relative size below which an eigenvalue of the constrained modes' Gram matrix counts as
/// zero: round-off of sums over the constrained dofs of O(1) terms.
const RANK_TOLERANCE: f64 = 1e-10;

/// The number (0..=6) of independent rigid-body motions that no constrained dof of `dofs`
/// stops.
pub fn free_rigid_body_modes(space: &LagrangeSpace<3>, dofs: &DofMap) -> usize {
    let nodes = dofs.active_nodes();
    if nodes.is_empty() {
        return 0;
    }
    // Modes about the centroid, rotations scaled by the extent, so the Gram matrix is O(1).
    let mut centre = [0.0; 3];
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for &node in nodes {
        let x = space.node_coords(node);
        for k in 0..3 {
            centre[k] += x[k] / nodes.len() as f64;
            lo[k] = lo[k].min(x[k]);
            hi[k] = hi[k].max(x[k]);
        }
    }
    let extent = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    let mut gram = Matrix6::<f64>::zeros();
    let mut rows = 0usize;
    for (rank, &node) in nodes.iter().enumerate() {
        let x = space.node_coords(node);
        let d = [
            (x[0] - centre[0]) / extent,
            (x[1] - centre[1]) / extent,
            (x[2] - centre[2]) / extent,
        ];
        for c in 0..3 {
            if !dofs.is_constrained(3 * rank + c) {
                continue;
            }
            // Component c of the translations e_j and of the rotations e_j × d.
            let mut row = [0.0; 6];
            row[c] = 1.0;
            for j in 0..3 {
                let mut e = [0.0; 3];
                e[j] = 1.0;
                let cross = [
                    e[1] * d[2] - e[2] * d[1],
                    e[2] * d[0] - e[0] * d[2],
                    e[0] * d[1] - e[1] * d[0],
                ];
                row[3 + j] = cross[c];
            }
            for a in 0..6 {
                for b in 0..6 {
                    gram[(a, b)] += row[a] * row[b];
                }
            }
            rows += 1;
        }
    }
    if rows == 0 {
        return 6;
    }
    let eigen = SymmetricEigen::new(gram);
    let largest = eigen.eigenvalues.amax();
    eigen
        .eigenvalues
        .iter()
        .filter(|&&l| l <= RANK_TOLERANCE * largest)
        .count()
}

/// The faces of the grid box (`"x_min"`, …) that an inside cell of `rules` touches while the
/// normal displacement is free there (no symmetry plane, no fixed face): there the body is
/// clipped by the grid, traction-free.
pub fn clipped_faces(space: &LagrangeSpace<3>, rules: &CellRules<3>, dofs: &DofMap) -> Vec<&'static str> {
    const NAMES: [&str; 6] = ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"];
    let grid = space.grid();
    let cells = grid.cells_per_axis();
    let mut filled = [false; 6];
    for (cell, kind) in rules.kinds().iter().enumerate() {
        if *kind != CellKind::Inside {
            continue;
        }
        let m = grid.cell_multi_index(cell);
        for axis in 0..3 {
            filled[2 * axis] |= m[axis] == 0;
            filled[2 * axis + 1] |= m[axis] + 1 == cells[axis];
        }
    }
    let mut clipped = Vec::new();
    for (f, name) in NAMES.iter().enumerate() {
        if !filled[f] {
            continue;
        }
        let face = if f % 2 == 0 {
            BoxFace::Min(f / 2)
        } else {
            BoxFace::Max(f / 2)
        };
        // A symmetry plane or a fixed face constrains the normal component at every active
        // node of the face (other faces' planes only at their common edge).
        let held = space
            .face_nodes(face)
            .into_iter()
            .filter_map(|node| dofs.dof(node, face.axis()))
            .all(|dof| dofs.is_constrained(dof));
        if !held {
            clipped.push(*name);
        }
    }
    clipped
}
