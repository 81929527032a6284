//! One-dimensional Lagrange polynomials on equispaced nodes `j / p` of `[0, 1]`.

/// Largest supported polynomial degree (equispaced interpolation degrades beyond this).
pub const MAX_DEGREE: usize = 8;

/// Capacity of the fixed-size (stack) tables of 1D values.
pub(crate) const MAX_NODES_1D: usize = MAX_DEGREE + 1;

/// Table of one value per 1D node; only the first `degree + 1` entries are meaningful.
pub(crate) type Table1d = [f64; MAX_NODES_1D];

/// The 1D Lagrange basis of degree `p`, written in the scaled variable `s = p t`, where the
/// nodes are the integers `0..=p`: `L_j(t) = w_j prod_{m != j} (s - m)`, `w_j = 1 / prod (j - m)`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Lagrange1d {
    degree: usize,
    weights: Table1d,
}

impl Lagrange1d {
    /// Basis of degree `degree`; the caller guarantees `1 <= degree <= MAX_DEGREE`.
    pub(crate) fn new(degree: usize) -> Self {
        debug_assert!((1..=MAX_DEGREE).contains(&degree));
        let mut weights = [0.0; MAX_NODES_1D];
        for (j, w) in weights.iter_mut().enumerate().take(degree + 1) {
            // Integer products up to 8! are exact in f64, so w_j carries a single rounding.
            let denominator: f64 = (0..=degree).filter(|&m| m != j).map(|m| j as f64 - m as f64).product();
            *w = 1.0 / denominator;
        }
        Self { degree, weights }
    }

    /// Reference coordinate `j / p` of node `j`.
    pub(crate) fn node(&self, j: usize) -> f64 {
        j as f64 / self.degree as f64
    }

    /// Values `L_j(t)` for `j = 0..=p`, written to `values[..=p]`.
    pub(crate) fn values(&self, t: f64, values: &mut Table1d) {
        let (prefix, suffix) = self.partial_products(t);
        for (j, v) in values.iter_mut().enumerate().take(self.degree + 1) {
            *v = self.weights[j] * prefix[j] * suffix[j];
        }
    }

    /// Values `L_j(t)` and derivatives `dL_j/dt` for `j = 0..=p`.
    ///
    /// Uses the product rule on prefix/suffix products, so no division by `t - t_m`
    /// occurs and the result is accurate at the nodes too.
    pub(crate) fn values_and_derivatives(&self, t: f64, values: &mut Table1d, derivatives: &mut Table1d) {
        let n = self.degree + 1;
        let s = self.degree as f64 * t;
        let (prefix, suffix) = self.partial_products(t);
        // d/ds of the prefix and suffix products.
        let mut dprefix = [0.0; MAX_NODES_1D];
        let mut dsuffix = [0.0; MAX_NODES_1D];
        for m in 0..n - 1 {
            dprefix[m + 1] = dprefix[m] * (s - m as f64) + prefix[m];
        }
        for m in (1..n).rev() {
            dsuffix[m - 1] = dsuffix[m] * (s - m as f64) + suffix[m];
        }
        let ds_dt = self.degree as f64;
        for j in 0..n {
            values[j] = self.weights[j] * prefix[j] * suffix[j];
            derivatives[j] = ds_dt * self.weights[j] * (dprefix[j] * suffix[j] + prefix[j] * dsuffix[j]);
        }
    }

    /// `prefix[j] = prod_{m < j} (s - m)` and `suffix[j] = prod_{m > j} (s - m)`, `s = p t`.
    fn partial_products(&self, t: f64) -> (Table1d, Table1d) {
        let n = self.degree + 1;
        let s = self.degree as f64 * t;
        let mut prefix = [1.0; MAX_NODES_1D];
        let mut suffix = [1.0; MAX_NODES_1D];
        for m in 0..n - 1 {
            prefix[m + 1] = prefix[m] * (s - m as f64);
        }
        for m in (1..n).rev() {
            suffix[m - 1] = suffix[m] * (s - m as f64);
        }
        (prefix, suffix)
    }
}
