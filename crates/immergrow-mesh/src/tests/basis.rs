use proptest::prelude::*;

use super::U;
use crate::lattice::LatticeIter;
use crate::{LagrangeBasis, MAX_DEGREE};

fn make_basis<const D: usize>(p: usize) -> LagrangeBasis<D> {
    LagrangeBasis::new(p).expect("valid degree")
}

/// A priori bound for the error of a sum of `n` computed terms, each a product of at most
/// `depth` rounded factors: `(depth + n) u sum |term|`, with a safety factor 2.
fn sum_bound(n: usize, depth: usize, abs_sum: f64) -> f64 {
    2.0 * (depth + n) as f64 * U * abs_sum
}

/// Rounded operations per tensor-product value: `p + 2` per 1D factor, `D` products.
fn depth<const D: usize>(p: usize) -> usize {
    D * (2 * p + 4)
}

fn check_partition_of_unity<const D: usize>(p: usize, xi: [f64; D]) {
    let basis = make_basis::<D>(p);
    let n = basis.n_local();
    let mut values = vec![0.0; n];
    let mut grads = vec![[0.0; D]; n];
    basis.values_and_gradients(xi, &mut values, &mut grads);
    let abs_sum: f64 = values.iter().map(|v| v.abs()).sum();
    let sum: f64 = values.iter().sum();
    assert!((sum - 1.0).abs() <= sum_bound(n, depth::<D>(p), abs_sum), "sum = {sum}");
    for k in 0..D {
        let abs_sum: f64 = grads.iter().map(|g| g[k].abs()).sum();
        let sum: f64 = grads.iter().map(|g| g[k]).sum();
        assert!(
            sum.abs() <= sum_bound(n, depth::<D>(p) + 2 * p, abs_sum),
            "gradient sum {k} = {sum}"
        );
    }
}

/// `xi^e = prod_k xi_k^{e_k}`.
fn monomial<const D: usize>(e: [usize; D], xi: [f64; D]) -> f64 {
    (0..D).map(|k| xi[k].powi(e[k] as i32)).product()
}

fn check_monomials_are_reproduced<const D: usize>(p: usize, xi: [f64; D]) {
    let basis = make_basis::<D>(p);
    let n = basis.n_local();
    let mut values = vec![0.0; n];
    basis.values(xi, &mut values);
    let abs_sum: f64 = values.iter().map(|v| v.abs()).sum();
    for e in LatticeIter::new([p + 1; D]) {
        let interpolant: f64 = (0..n).map(|a| monomial(e, basis.local_node(a)) * values[a]).sum();
        // Monomials are bounded by 1 on the reference cell; nodal values and the exact
        // value each add at most 2 p D rounding errors.
        let tol = sum_bound(n, depth::<D>(p) + 4 * p * D, abs_sum);
        let exact = monomial(e, xi);
        assert!(
            (interpolant - exact).abs() <= tol,
            "e = {e:?}: {interpolant} vs {exact}"
        );
    }
}

fn check_gradients_match_central_differences<const D: usize>(p: usize, xi: [f64; D]) {
    let basis = make_basis::<D>(p);
    let n = basis.n_local();
    let mut grads = vec![[0.0; D]; n];
    basis.gradients(xi, &mut grads);
    let step = 1e-6;
    let (mut plus, mut minus) = (vec![0.0; n], vec![0.0; n]);
    for k in 0..D {
        let (mut xp, mut xm) = (xi, xi);
        xp[k] += step;
        xm[k] -= step;
        basis.values(xp, &mut plus);
        basis.values(xm, &mut minus);
        for a in 0..n {
            let fd = (plus[a] - minus[a]) / (2.0 * step);
            assert!((grads[a][k] - fd).abs() <= 1e-7, "a = {a}, k = {k}");
        }
    }
}

fn check_kronecker_property<const D: usize>(p: usize) {
    let basis = make_basis::<D>(p);
    let n = basis.n_local();
    let mut values = vec![0.0; n];
    for b in 0..n {
        basis.values(basis.local_node(b), &mut values);
        for (a, &v) in values.iter().enumerate() {
            let expected = if a == b { 1.0 } else { 0.0 };
            // At a node `s = p (j / p)` is `j` up to one rounding; the rest is products.
            let tol = 4.0 * (depth::<D>(p) + 2 * p * D * MAX_DEGREE) as f64 * U;
            assert!((v - expected).abs() <= tol, "N_{a}(node {b}) = {v}");
        }
    }
}

proptest! {
    #[test]
    fn partition_of_unity_holds_for_q1_and_q2_in_2d(
        p in 1usize..=2, xi in prop::array::uniform2(0.0f64..=1.0),
    ) {
        check_partition_of_unity(p, xi);
    }

    #[test]
    fn partition_of_unity_holds_for_q1_and_q2_in_3d(
        p in 1usize..=2, xi in prop::array::uniform3(0.0f64..=1.0),
    ) {
        check_partition_of_unity(p, xi);
    }

    #[test]
    fn partition_of_unity_holds_for_higher_degrees(
        p in 3usize..=MAX_DEGREE, xi in prop::array::uniform2(0.0f64..=1.0),
    ) {
        check_partition_of_unity(p, xi);
    }

    #[test]
    fn monomials_up_to_degree_p_per_axis_are_reproduced_in_2d(
        p in 1usize..=2, xi in prop::array::uniform2(0.0f64..=1.0),
    ) {
        check_monomials_are_reproduced(p, xi);
    }

    #[test]
    fn monomials_up_to_degree_p_per_axis_are_reproduced_in_3d(
        p in 1usize..=2, xi in prop::array::uniform3(0.0f64..=1.0),
    ) {
        check_monomials_are_reproduced(p, xi);
    }

    #[test]
    fn monomials_are_reproduced_in_1d_for_all_degrees(
        p in 1usize..=MAX_DEGREE, xi in prop::array::uniform1(0.0f64..=1.0),
    ) {
        check_monomials_are_reproduced(p, xi);
    }

    #[test]
    fn gradients_match_central_differences_in_2d(
        p in 1usize..=3, xi in prop::array::uniform2(0.0f64..=1.0),
    ) {
        check_gradients_match_central_differences(p, xi);
    }

    #[test]
    fn gradients_match_central_differences_in_3d(
        p in 1usize..=2, xi in prop::array::uniform3(0.0f64..=1.0),
    ) {
        check_gradients_match_central_differences(p, xi);
    }

    #[test]
    fn separate_and_combined_evaluation_agree_exactly(
        p in 1usize..=3, xi in prop::array::uniform3(0.0f64..=1.0),
    ) {
        let basis = make_basis::<3>(p);
        let n = basis.n_local();
        let (mut v1, mut v2) = (vec![0.0; n], vec![0.0; n]);
        let (mut g1, mut g2) = (vec![[0.0; 3]; n], vec![[0.0; 3]; n]);
        basis.values(xi, &mut v1);
        basis.gradients(xi, &mut g1);
        basis.values_and_gradients(xi, &mut v2, &mut g2);
        prop_assert_eq!(v1, v2);
        prop_assert_eq!(g1, g2);
    }
}

#[test]
fn kronecker_property_holds_at_the_nodes() {
    for p in 1..=MAX_DEGREE {
        check_kronecker_property::<1>(p);
        check_kronecker_property::<2>(p);
    }
    for p in 1..=3 {
        check_kronecker_property::<3>(p);
    }
}

#[test]
fn local_nodes_are_equispaced_and_lexicographic_with_axis_0_fastest() {
    let basis = make_basis::<2>(2);
    assert_eq!(basis.degree(), 2);
    assert_eq!(basis.n_local(), 9);
    assert_eq!(basis.local_node(0), [0.0, 0.0]);
    assert_eq!(basis.local_node(1), [0.5, 0.0]);
    assert_eq!(basis.local_node(3), [0.0, 0.5]);
    assert_eq!(basis.local_node(8), [1.0, 1.0]);
    assert_eq!(basis.local_multi_index(5), [2, 1]);
    assert_eq!(make_basis::<3>(1).n_local(), 8);
    assert_eq!(make_basis::<3>(2).n_local(), 27);
}

#[test]
fn q1_basis_is_bilinear() {
    let basis = make_basis::<2>(1);
    let xi = [0.25, 0.75];
    let mut values = [0.0; 4];
    let mut grads = [[0.0; 2]; 4];
    basis.values_and_gradients(xi, &mut values, &mut grads);
    assert_eq!(values, [0.75 * 0.25, 0.25 * 0.25, 0.75 * 0.75, 0.25 * 0.75]);
    assert_eq!(grads[0], [-0.25, -0.75]);
    assert_eq!(grads[3], [0.75, 0.25]);
}
