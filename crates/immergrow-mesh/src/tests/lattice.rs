use crate::lattice::{linear_index, multi_index, LatticeIter};

#[test]
fn lattice_iteration_is_in_increasing_linear_order_axis_0_fastest() {
    let extents = [3, 2, 4];
    let all: Vec<[usize; 3]> = LatticeIter::new(extents).collect();
    assert_eq!(all.len(), 24);
    assert_eq!(all[0], [0, 0, 0]);
    assert_eq!(all[1], [1, 0, 0]);
    assert_eq!(all[3], [0, 1, 0]);
    for (i, &m) in all.iter().enumerate() {
        assert_eq!(linear_index(m, extents), i);
        assert_eq!(multi_index(i, extents), m);
    }
}

#[test]
fn lattice_with_a_zero_extent_is_empty() {
    assert_eq!(LatticeIter::new([3, 0]).count(), 0);
}
