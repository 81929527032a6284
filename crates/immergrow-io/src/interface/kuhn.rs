//! Marching tetrahedra on the Kuhn triangulation of a cube.
//!
//! The Kuhn (Freudenthal) triangulation splits the unit cube into six tetrahedra, one per
//! ordering of the axes: the chain (0,0,0) → e_π0 → e_π0 + e_π1 → (1,1,1). Every cube of a
//! lattice split this way cuts each shared face along the same diagonal, so the
//! tetrahedra of neighbouring cubes (and cells) meet face to face and the extracted
//! surface is watertight. All edges of a chain go from a corner to a componentwise larger
//! one.

/// A tetrahedron's corner, given by its position in the chain (0..4).
pub(crate) type Corner = usize;

/// An edge of a tetrahedron, as chain positions `(lower, upper)`, `lower < upper`.
pub(crate) type Edge = (Corner, Corner);

/// The six Kuhn tetrahedra: corner offsets in chain order, and whether the chain order is
/// positively oriented (det(v1 − v0, v2 − v0, v3 − v0) > 0; it is the sign of the axis
/// permutation).
pub(crate) const TETRAHEDRA: [([[usize; 3]; 4], bool); 6] = [
    ([[0, 0, 0], [1, 0, 0], [1, 1, 0], [1, 1, 1]], true),
    ([[0, 0, 0], [1, 0, 0], [1, 0, 1], [1, 1, 1]], false),
    ([[0, 0, 0], [0, 1, 0], [1, 1, 0], [1, 1, 1]], false),
    ([[0, 0, 0], [0, 1, 0], [0, 1, 1], [1, 1, 1]], true),
    ([[0, 0, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1]], true),
    ([[0, 0, 0], [0, 0, 1], [0, 1, 1], [1, 1, 1]], false),
];

/// The triangles of the zero set in a tetrahedron with corner signs `inside` (chain
/// order; true where ψ > 0), each as three edges whose zeros are its vertices, ordered so
/// that the normal (right-hand rule) points from the inside corners to the outside ones,
/// i.e. out of the body. `positive` tells whether the chain order is positively oriented.
pub(crate) fn triangles(inside: [bool; 4], positive: bool) -> Vec<[Edge; 3]> {
    let chain = if positive { [0, 1, 2, 3] } else { [0, 2, 1, 3] };
    let n_inside = inside.iter().filter(|&&s| s).count();
    match n_inside {
        0 | 4 => Vec::new(),
        1 | 3 => {
            // The lone corner a first: triangle (ab, ac, ad) has its normal pointing away
            // from a, which is outwards when a is the inside one.
            let lone_is_inside = n_inside == 1;
            let [a, b, c, d] = front_first(chain, |corner| inside[corner] == lone_is_inside);
            let (ab, ac, ad) = (edge(a, b), edge(a, c), edge(a, d));
            if lone_is_inside {
                vec![[ab, ac, ad]]
            } else {
                vec![[ab, ad, ac]]
            }
        }
        _ => {
            // Inside corners a, b first: the quadrilateral ac, ad, bd, bc has its normal
            // pointing towards c, d.
            let [a, b, c, d] = front_first(chain, |corner| inside[corner]);
            let (ac, ad, bc, bd) = (edge(a, c), edge(a, d), edge(b, c), edge(b, d));
            vec![[ac, ad, bd], [ac, bd, bc]]
        }
    }
}

/// The edge between two corners, lower chain position first.
fn edge(p: Corner, q: Corner) -> Edge {
    (p.min(q), p.max(q))
}

/// The positively oriented corner order `order` rearranged by an even permutation (so
/// still positively oriented) with the corners satisfying `front` first.
fn front_first(order: [Corner; 4], front: impl Fn(Corner) -> bool) -> [Corner; 4] {
    let mut positions = [0; 4];
    let chosen = (0..4).filter(|&i| front(order[i]));
    let others = (0..4).filter(|&i| !front(order[i]));
    for (slot, i) in positions.iter_mut().zip(chosen.chain(others)) {
        *slot = i;
    }
    let inversions = (0..4)
        .flat_map(|i| (i + 1..4).map(move |j| (i, j)))
        .filter(|&(i, j)| positions[i] > positions[j])
        .count();
    if inversions % 2 == 1 {
        // Positions 2 and 3 hold corners of the same group in every case used here.
        positions.swap(2, 3);
    }
    positions.map(|i| order[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|k| a[k] - b[k])
    }
    fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    }
    fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
        (0..3).map(|k| a[k] * b[k]).sum()
    }
    fn as_points(chain: [[usize; 3]; 4]) -> [[f64; 3]; 4] {
        chain.map(|c| c.map(|x| x as f64))
    }

    #[test]
    fn tetrahedra_have_the_stated_orientation_and_fill_the_cube() {
        let mut volume = 0.0;
        for (t, (chain, positive)) in TETRAHEDRA.iter().enumerate() {
            let v = as_points(*chain);
            let det = dot(sub(v[1], v[0]), cross(sub(v[2], v[0]), sub(v[3], v[0])));
            assert_eq!(det > 0.0, *positive, "tetrahedron {t}");
            volume += det.abs() / 6.0;
            for pair in chain.windows(2) {
                assert!(
                    (0..3).all(|k| pair[0][k] <= pair[1][k]),
                    "tetrahedron {t} is not a chain"
                );
            }
        }
        assert!((volume - 1.0).abs() < 1e-15);
    }

    #[test]
    fn every_sign_pattern_gives_outward_triangles() {
        // With ψ linear in the tetrahedron (values ±1 at the corners), the zeros are edge
        // midpoints and the outward direction is −∇ψ: every triangle's normal must have a
        // positive component along it.
        for (t, (chain, positive)) in TETRAHEDRA.iter().enumerate() {
            let v = as_points(*chain);
            for pattern in 0..16u32 {
                let inside: [bool; 4] = std::array::from_fn(|c| pattern & (1 << c) != 0);
                let psi = inside.map(|s| if s { 1.0 } else { -1.0 });
                // Gradient of the linear interpolant: solve via the edge vectors.
                let (e1, e2, e3) = (sub(v[1], v[0]), sub(v[2], v[0]), sub(v[3], v[0]));
                let det = dot(e1, cross(e2, e3));
                let (d1, d2, d3) = (psi[1] - psi[0], psi[2] - psi[0], psi[3] - psi[0]);
                let grad: [f64; 3] = std::array::from_fn(|k| {
                    (d1 * cross(e2, e3)[k] + d2 * cross(e3, e1)[k] + d3 * cross(e1, e2)[k]) / det
                });
                let tris = triangles(inside, *positive);
                let expected = match inside.iter().filter(|&&s| s).count() {
                    0 | 4 => 0,
                    2 => 2,
                    _ => 1,
                };
                assert_eq!(tris.len(), expected);
                for tri in tris {
                    let p = tri.map(|(a, b)| std::array::from_fn::<f64, 3, _>(|k| 0.5 * (v[a][k] + v[b][k])));
                    let n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
                    assert!(
                        dot(n, grad) < 0.0,
                        "tet {t} pattern {pattern:04b}: n {n:?} grad {grad:?}"
                    );
                    for (a, b) in tri {
                        assert_ne!(inside[a], inside[b], "edge must join an inside and an outside corner");
                    }
                }
            }
        }
    }
}
