//! The block pattern and the lattice nested dissection, on their own (no finite elements).

use immergrow_linalg::ordering::nested_dissection;
use immergrow_linalg::{LinalgError, SparsityPattern};
use proptest::prelude::*;

/// Random symmetric couplings among `n` nodes (each node coupled to itself).
fn couplings(n: usize, pairs: &[(usize, usize)]) -> Vec<Vec<u32>> {
    let mut lists: Vec<Vec<u32>> = (0..n).map(|a| vec![a as u32]).collect();
    for &(a, b) in pairs {
        let (a, b) = (a % n, b % n);
        lists[a].push(b as u32);
        lists[b].push(a as u32);
    }
    lists
}

proptest! {
    /// Every listed node pair is a 3 × 3 block at the position `node_block` gives, every other
    /// pair is absent, and the entry count is 9 per distinct pair.
    #[test]
    fn blocks_are_where_the_couplings_say(n in 1usize..12, pairs in prop::collection::vec((0usize..64, 0usize..64), 0..40)) {
        let lists = couplings(n, &pairs);
        let pattern = SparsityPattern::from_node_neighbours(lists.clone()).unwrap();
        prop_assert_eq!(pattern.dim(), 3 * n);
        let mut distinct = 0;
        for a in 0..n {
            for (b, list) in lists.iter().enumerate() {
                let coupled = list.contains(&(a as u32));
                match pattern.node_block(a, b) {
                    Some((base, len)) => {
                        prop_assert!(coupled, "block ({}, {}) not asked for", a, b);
                        distinct += 1;
                        for i in 0..3 {
                            for k in 0..3 {
                                prop_assert_eq!(pattern.position(3 * a + i, 3 * b + k), Some(base + k * len + i));
                            }
                        }
                    }
                    None => {
                        prop_assert!(!coupled, "block ({}, {}) missing", a, b);
                        prop_assert_eq!(pattern.position(3 * a, 3 * b + 2), None);
                    }
                }
            }
        }
        prop_assert_eq!(pattern.nnz(), 9 * distinct);
    }
}

#[test]
fn a_neighbour_beyond_the_nodes_and_a_wrong_value_array_are_errors() {
    let beyond = SparsityPattern::from_node_neighbours(vec![vec![0, 2], vec![1]]);
    assert!(matches!(beyond, Err(LinalgError::Inconsistent(ref m)) if m.contains("node 2")));
    let pattern = SparsityPattern::from_node_neighbours(vec![vec![0, 1], vec![0, 1]]).unwrap();
    assert_eq!(pattern.nnz(), 36);
    assert!(matches!(
        pattern.matrix(&[0.0; 35]),
        Err(LinalgError::LengthMismatch {
            len: 35,
            expected: 36,
            ..
        })
    ));
    assert!(pattern.matrix(&[0.0; 36]).is_ok());
}

/// The full lattice of m³ nodes (p = 1, axis 0 fastest).
fn lattice(m: usize) -> Vec<[usize; 3]> {
    (0..m * m * m).map(|i| [i % m, (i / m) % m, i / (m * m)]).collect()
}

/// Node ranks in the order of a dof permutation (checking that each node's three dofs stay
/// consecutive).
fn node_order(perm: &[usize]) -> Vec<usize> {
    perm.chunks(3)
        .map(|c| {
            assert_eq!([c[1], c[2]], [c[0] + 1, c[0] + 2], "a node's dofs are split: {c:?}");
            assert_eq!(c[0] % 3, 0);
            c[0] / 3
        })
        .collect()
}

/// Nested dissection of a 9³ lattice: a permutation of the dofs; the first split is the
/// plane x = 4 (longest axis, the first of equals), numbered last; the halves before it are
/// x < 4, then x > 4, so no cell (nodes within 1 of each other per axis) couples them.
#[test]
fn the_separator_plane_is_numbered_last_and_separates_the_halves() {
    let nodes = lattice(9);
    let perm = nested_dissection(&nodes, 1, &[]);
    let mut sorted = perm.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, (0..3 * nodes.len()).collect::<Vec<_>>());
    let order = node_order(&perm);
    let x: Vec<usize> = order.iter().map(|&r| nodes[r][0]).collect();
    let separator = 81;
    assert!(
        x[x.len() - separator..].iter().all(|&v| v == 4),
        "the last 81 nodes are not the plane x = 4"
    );
    let halves = &x[..x.len() - separator];
    let n_left = halves.iter().take_while(|&&v| v < 4).count();
    assert_eq!(n_left, 4 * 81);
    assert!(halves[n_left..].iter().all(|&v| v > 4));
}

/// An extra coupling across the separator (as the ghost penalty makes) moves the right-hand
/// node into the separator, so that the halves stay uncoupled.
#[test]
fn extra_couplings_across_the_plane_join_the_separator() {
    let nodes = lattice(9);
    let rank = |p: [usize; 3]| nodes.iter().position(|&q| q == p).unwrap();
    let (left, right) = (rank([2, 3, 3]), rank([6, 3, 3]));
    let order = node_order(&nested_dissection(&nodes, 1, &[(left, right)]));
    let separator = &order[order.len() - 82..];
    assert!(
        separator.contains(&right),
        "the coupled right node is not in the separator"
    );
    assert!(!separator.contains(&left));
}
