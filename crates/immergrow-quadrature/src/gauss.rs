//! Gauss–Legendre quadrature rules on the unit interval `[0,1]`.
//!
//! Rules are computed once per number of points and cached for the lifetime of the
//! program, so [`gauss_legendre`] is cheap to call in inner loops.
//!
//! The nodes are the roots of the Legendre polynomial `P_n(x)`, found by Newton's method
//! on the three-term recurrence started from Tricomi's asymptotic approximation. To keep
//! full relative precision for the nodes close to the ends of `[0,1]`, the recurrence is
//! evaluated in the shifted variable `y = 1 - x` (the distance to the end point), so a node
//! `t = y/2` near 0 is as accurate relative to its size as a node near `1/2`.

use std::collections::HashMap;
use std::sync::{Mutex, OnceLock, PoisonError};

/// Rules with at most this many points live in a lock-free table.
const TABLE_SIZE: usize = 128;

/// Newton iterations per node before giving up (convergence takes about 3–6).
const MAX_NEWTON_ITERATIONS: usize = 64;

/// A quadrature rule on `[0,1]`: `∫₀¹ g ≈ Σ weights[i] · g(nodes[i])`.
#[derive(Clone, Debug, PartialEq)]
pub struct GaussRule {
    /// Nodes in `(0,1)`, strictly ascending.
    pub nodes: Vec<f64>,
    /// Positive weights, one per node, summing to 1.
    pub weights: Vec<f64>,
}

impl GaussRule {
    /// Computes the `n`-point Gauss–Legendre rule on `[0,1]` afresh (no caching);
    /// `n = 0` gives the empty rule. Cost `O(n²)`. Prefer [`gauss_legendre`].
    pub fn compute(n: usize) -> Self {
        let half = n / 2;
        let mut lower = Vec::with_capacity(half);
        for k in 1..=half {
            let y = legendre_root_shifted(n, k);
            lower.push((0.5 * y, half_weight(n, y)));
        }
        let middle = (n % 2 == 1).then(|| (0.5, half_weight(n, 1.0)));

        let mut nodes = Vec::with_capacity(n);
        let mut weights = Vec::with_capacity(n);
        for &(t, w) in &lower {
            nodes.push(t);
            weights.push(w);
        }
        if let Some((t, w)) = middle {
            nodes.push(t);
            weights.push(w);
        }
        for &(t, w) in lower.iter().rev() {
            nodes.push(1.0 - t);
            weights.push(w);
        }
        Self { nodes, weights }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the rule has no points (`n = 0`).
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }
}

/// The Gauss–Legendre rule with `n` points on `[0,1]` (nodes ascending, weights summing
/// to 1); exact for polynomials of degree `≤ 2n − 1`. `n = 0` gives the empty rule.
///
/// Rules are cached: the first call for a given `n` computes it (cost `O(n²)`), later calls
/// return the same reference. Rules with `n ≤ 128` sit in a lock-free table; larger ones in
/// a map behind a mutex (each distinct large `n` is computed and kept once).
pub fn gauss_legendre(n: usize) -> &'static GaussRule {
    static TABLE: [OnceLock<GaussRule>; TABLE_SIZE + 1] = [const { OnceLock::new() }; TABLE_SIZE + 1];
    match TABLE.get(n) {
        Some(cell) => cell.get_or_init(|| GaussRule::compute(n)),
        None => large_rule(n),
    }
}

/// Cached rule for `n > TABLE_SIZE`; each rule is allocated once and kept forever.
fn large_rule(n: usize) -> &'static GaussRule {
    static LARGE: OnceLock<Mutex<HashMap<usize, &'static GaussRule>>> = OnceLock::new();
    let map = LARGE.get_or_init(|| Mutex::new(HashMap::new()));
    let mut guard = map.lock().unwrap_or_else(PoisonError::into_inner);
    guard
        .entry(n)
        .or_insert_with(|| Box::leak(Box::new(GaussRule::compute(n))))
}

/// `(P_n(x), P_n(x) − P_{n−1}(x))` at `x = 1 − y`, for `n ≥ 1`.
///
/// With `D_k = P_k − P_{k−1}` the Legendre recurrence
/// `(k+1) P_{k+1} = (2k+1) x P_k − k P_{k−1}` becomes
/// `D_{k+1} = (k D_k − (2k+1) y P_k) / (k+1)`, `P_{k+1} = P_k + D_{k+1}`,
/// which keeps relative accuracy in `y` near the end point `x = 1`.
fn legendre_shifted(n: usize, y: f64) -> (f64, f64) {
    debug_assert!(n >= 1);
    let mut p = 1.0 - y;
    let mut d = -y;
    for k in 1..n {
        let kf = k as f64;
        d = (kf * d - (2.0 * kf + 1.0) * y * p) / (kf + 1.0);
        p += d;
    }
    (p, d)
}

/// Tricomi's approximation of the `k`-th root (`k = 1` closest to `x = 1`) of `P_n`,
/// returned as `y = 1 − x`.
fn initial_guess_shifted(n: usize, k: usize) -> f64 {
    let nf = n as f64;
    let theta = std::f64::consts::PI * (4.0 * k as f64 - 1.0) / (4.0 * nf + 2.0);
    let shrink = (nf - 1.0) / (8.0 * nf * nf * nf);
    let half_sin = (0.5 * theta).sin();
    // 1 − (1 − shrink) cos θ, written without cancellation.
    2.0 * half_sin * half_sin + shrink * theta.cos()
}

/// The `k`-th root (`1 ≤ k ≤ n/2`) of `P_n`, as `y = 1 − x ∈ (0, 1)`, by Newton's method.
fn legendre_root_shifted(n: usize, k: usize) -> f64 {
    let mut y = initial_guess_shifted(n, k);
    for _ in 0..MAX_NEWTON_ITERATIONS {
        let step = newton_step_shifted(n, y);
        y -= step;
        if step.abs() <= 4.0 * f64::EPSILON * y.abs() {
            break;
        }
    }
    y
}

/// Newton step `g(y)/g'(y)` for `g(y) = P_n(1 − y)`, using
/// `(1 − x²) P_n'(x) = n (P_{n−1} − x P_n)` and `1 − x² = y (2 − y)`.
fn newton_step_shifted(n: usize, y: f64) -> f64 {
    let (p, d) = legendre_shifted(n, y);
    let dg = n as f64 * (d - y * p) / (y * (2.0 - y));
    p / dg
}

/// Weight on `[0,1]` of the node at `x = 1 − y`, i.e. half of `2 / ((1 − x²) P_n'(x)²)`,
/// computed from the Christoffel function `w = 1 / Σ_{j<n} (2j+1) P_j(x)²` (a sum of
/// positive terms, more accurate than the derivative formula), with the shifted recurrence.
fn half_weight(n: usize, y: f64) -> f64 {
    let mut p = 1.0;
    let mut d = 0.0;
    let mut sum = 1.0;
    for j in 1..n {
        let jf = j as f64;
        d = if j == 1 {
            -y
        } else {
            ((jf - 1.0) * d - (2.0 * jf - 1.0) * y * p) / jf
        };
        p += d;
        sum += (2.0 * jf + 1.0) * p * p;
    }
    1.0 / sum
}

#[cfg(test)]
mod tests {
    use super::*;

    fn integrate(rule: &GaussRule, g: impl Fn(f64) -> f64) -> f64 {
        rule.nodes.iter().zip(&rule.weights).map(|(&x, &w)| w * g(x)).sum()
    }

    /// Closed-form rule on [-1,1] mapped to [0,1]: x ↦ (1+x)/2, w ↦ w/2.
    fn mapped(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
        points.iter().map(|&(x, w)| (0.5 * (1.0 + x), 0.5 * w)).collect()
    }

    fn assert_matches(n: usize, expected: &[(f64, f64)]) {
        let rule = gauss_legendre(n);
        assert_eq!(rule.len(), n);
        for (i, &(x, w)) in expected.iter().enumerate() {
            assert!((rule.nodes[i] - x).abs() <= 4.0 * f64::EPSILON, "n={n} node {i}");
            assert!((rule.weights[i] - w).abs() <= 4.0 * f64::EPSILON, "n={n} weight {i}");
        }
    }

    #[test]
    fn zero_points_give_the_empty_rule() {
        let rule = gauss_legendre(0);
        assert!(rule.is_empty());
        assert!(rule.weights.is_empty());
    }

    #[test]
    fn rules_with_one_to_five_points_match_closed_forms() {
        let s = f64::sqrt;
        assert_matches(1, &mapped(&[(0.0, 2.0)]));
        assert_matches(2, &mapped(&[(-1.0 / s(3.0), 1.0), (1.0 / s(3.0), 1.0)]));
        assert_matches(
            3,
            &mapped(&[(-s(0.6), 5.0 / 9.0), (0.0, 8.0 / 9.0), (s(0.6), 5.0 / 9.0)]),
        );
        let a = s(3.0 / 7.0 + 2.0 / 7.0 * s(1.2));
        let b = s(3.0 / 7.0 - 2.0 / 7.0 * s(1.2));
        let wa = (18.0 - s(30.0)) / 36.0;
        let wb = (18.0 + s(30.0)) / 36.0;
        assert_matches(4, &mapped(&[(-a, wa), (-b, wb), (b, wb), (a, wa)]));
        let a = s(5.0 + 2.0 * s(10.0 / 7.0)) / 3.0;
        let b = s(5.0 - 2.0 * s(10.0 / 7.0)) / 3.0;
        let wa = (322.0 - 13.0 * s(70.0)) / 900.0;
        let wb = (322.0 + 13.0 * s(70.0)) / 900.0;
        let w0 = 128.0 / 225.0;
        assert_matches(5, &mapped(&[(-a, wa), (-b, wb), (0.0, w0), (b, wb), (a, wa)]));
    }

    #[test]
    fn rules_integrate_monomials_up_to_degree_2n_minus_1_exactly() {
        for n in 1..=64 {
            let rule = gauss_legendre(n);
            for k in 0..2 * n {
                let exact = 1.0 / (k as f64 + 1.0);
                let approx = integrate(rule, |x| x.powi(k as i32));
                let rel = (approx - exact).abs() / exact;
                assert!(rel < 2e-14, "n={n} k={k} rel={rel:e}");
            }
        }
    }

    #[test]
    fn error_for_degree_2n_matches_the_gauss_remainder_formula() {
        // ∫₀¹ x^{2n} − Q_n(x^{2n}) = (n!)⁴ / ((2n+1) ((2n)!)²).
        let factorial = |m: usize| (1..=m).map(|i| i as f64).product::<f64>();
        for n in 1..=8 {
            let k = 2 * n;
            let exact = 1.0 / (k as f64 + 1.0);
            let approx = integrate(gauss_legendre(n), |x| x.powi(k as i32));
            let remainder = factorial(n).powi(4) / ((k as f64 + 1.0) * factorial(k).powi(2));
            let rel = ((exact - approx) - remainder).abs() / remainder;
            assert!(rel < 1e-3, "n={n} rel={rel:e}");
        }
    }

    #[test]
    fn nodes_are_symmetric_ascending_and_weights_positive_summing_to_one() {
        for n in (1..=200).chain([255, 300]) {
            let rule = gauss_legendre(n);
            assert_eq!(rule.len(), n);
            assert!(rule.nodes.windows(2).all(|w| w[0] < w[1]), "n={n}");
            assert!(rule.nodes.iter().all(|&x| x > 0.0 && x < 1.0), "n={n}");
            assert!(rule.weights.iter().all(|&w| w > 0.0), "n={n}");
            for i in 0..n {
                let j = n - 1 - i;
                assert!((rule.nodes[i] + rule.nodes[j] - 1.0).abs() <= f64::EPSILON);
                assert_eq!(rule.weights[i], rule.weights[j]);
            }
            let sum: f64 = rule.weights.iter().sum();
            assert!((sum - 1.0).abs() < 1e-14 * (n as f64).sqrt().max(1.0), "n={n}");
        }
    }

    #[test]
    fn smallest_node_has_full_relative_accuracy() {
        // The Newton correction at the smallest node, computed in the shifted variable,
        // is at round-off level relative to the node itself.
        for n in [8, 32, 64, 100] {
            let y = 2.0 * gauss_legendre(n).nodes[0];
            let step = newton_step_shifted(n, y);
            assert!(step.abs() <= 8.0 * f64::EPSILON * y, "n={n} step={step:e} y={y:e}");
        }
    }

    #[test]
    fn shifted_recurrence_matches_the_standard_recurrence() {
        fn standard(n: usize, x: f64) -> (f64, f64) {
            let (mut prev, mut cur) = (1.0, x);
            for k in 1..n {
                let kf = k as f64;
                let next = ((2.0 * kf + 1.0) * x * cur - kf * prev) / (kf + 1.0);
                prev = cur;
                cur = next;
            }
            (cur, cur - prev)
        }
        for n in [1, 2, 5, 17, 64] {
            for i in 0..=20 {
                let y = i as f64 / 20.0;
                let (p, d) = legendre_shifted(n, y);
                let (ps, ds) = standard(n, 1.0 - y);
                assert!((p - ps).abs() < 1e-13 && (d - ds).abs() < 1e-13, "n={n} y={y}");
            }
        }
    }

    #[test]
    fn large_rules_are_cached_and_consistent() {
        let a = gauss_legendre(300);
        let b = gauss_legendre(300);
        assert!(std::ptr::eq(a, b));
        assert_eq!(*a, GaussRule::compute(300));
        let exact = 1.0 / 400.0;
        let approx = integrate(a, |x| x.powi(399));
        assert!((approx - exact).abs() < 1e-13 * exact.max(1e-3));
    }

    #[test]
    fn weights_agree_with_the_derivative_formula() {
        for n in [3, 16, 64] {
            let rule = gauss_legendre(n);
            // The lower half (t ≤ 1/2) carries y = 2t exactly; the rest is symmetric.
            for (&t, &w) in rule.nodes.iter().zip(&rule.weights).take(n.div_ceil(2)) {
                let y = 2.0 * t;
                let x = 1.0 - y;
                let (p, d) = legendre_shifted(n, y);
                let dp = n as f64 * (y * p - d) / (y * (2.0 - y));
                let w_ref = 1.0 / ((1.0 - x * x) * dp * dp);
                assert!((w - w_ref).abs() < 1e-13 * w_ref, "n={n} t={t}");
            }
        }
    }

    #[test]
    fn small_rules_are_cached() {
        assert!(std::ptr::eq(gauss_legendre(7), gauss_legendre(7)));
    }
}
