//! Tensor-product Lagrange basis on the reference cell `[0,1]^D`.

use crate::lagrange1d::{Lagrange1d, Table1d, MAX_DEGREE, MAX_NODES_1D};
use crate::lattice::{checked_product, multi_index, LatticeIter};
use crate::MeshError;

/// Tensor-product Lagrange basis `Q_p` on the reference cell `[0,1]^D` with equispaced
/// nodes `j / p` per axis, for degrees `1 <= p <=` [`MAX_DEGREE`].
///
/// Local node `a` has the multi-index `(a_0, .., a_{D-1})` with `a = sum_k a_k (p+1)^k`
/// (lexicographic, axis 0 fastest) and sits at `xi = (a_0 / p, .., a_{D-1} / p)`.
/// Basis function `a` is `N_a(xi) = prod_k L_{a_k}(xi_k)`.
///
/// Evaluation works on stack buffers and never allocates.
#[derive(Debug, Clone, PartialEq)]
pub struct LagrangeBasis<const D: usize> {
    degree: usize,
    n_local: usize,
    one_d: Lagrange1d,
}

impl<const D: usize> LagrangeBasis<D> {
    /// Basis of degree `degree`; errors for `D == 0`, degree 0 or degree above [`MAX_DEGREE`].
    pub fn new(degree: usize) -> Result<Self, MeshError> {
        if D == 0 {
            return Err(MeshError::ZeroDimension);
        }
        if !(1..=MAX_DEGREE).contains(&degree) {
            return Err(MeshError::InvalidDegree {
                degree,
                max: MAX_DEGREE,
            });
        }
        let n_local = checked_product([degree + 1; D]).ok_or_else(|| MeshError::TooManyNodes {
            nodes_per_axis: vec![degree + 1; D],
        })?;
        Ok(Self {
            degree,
            n_local,
            one_d: Lagrange1d::new(degree),
        })
    }

    /// Polynomial degree `p` per axis.
    pub fn degree(&self) -> usize {
        self.degree
    }

    /// Number of local basis functions, `(p + 1)^D`.
    pub fn n_local(&self) -> usize {
        self.n_local
    }

    /// Multi-index `(a_0, .., a_{D-1})`, each in `0..=p`, of local node `a`.
    ///
    /// Precondition: `a < n_local()` (checked in debug builds).
    pub fn local_multi_index(&self, a: usize) -> [usize; D] {
        debug_assert!(a < self.n_local, "local node {a} out of range");
        multi_index(a, [self.degree + 1; D])
    }

    /// Reference coordinates in `[0,1]^D` of local node `a`.
    ///
    /// Precondition: `a < n_local()` (checked in debug builds).
    pub fn local_node(&self, a: usize) -> [f64; D] {
        self.local_multi_index(a).map(|j| self.one_d.node(j))
    }

    /// Values `N_a(xi)` of all basis functions at reference point `xi`.
    ///
    /// `out.len()` must equal [`LagrangeBasis::n_local`] (checked in debug builds; in release
    /// only `min(out.len(), n_local)` entries are written).
    pub fn values(&self, xi: [f64; D], out: &mut [f64]) {
        debug_assert_eq!(out.len(), self.n_local, "values buffer has wrong length");
        let mut tables = [[0.0; MAX_NODES_1D]; D];
        for (table, &t) in tables.iter_mut().zip(xi.iter()) {
            self.one_d.values(t, table);
        }
        for (value, multi) in out.iter_mut().zip(self.local_lattice()) {
            *value = tensor_value(&multi, &tables);
        }
    }

    /// Reference gradients `dN_a/dxi` of all basis functions at reference point `xi`.
    ///
    /// Physical gradients follow by dividing component `k` by the cell size `h[k]`.
    /// `out.len()` must equal [`LagrangeBasis::n_local`] (checked in debug builds).
    pub fn gradients(&self, xi: [f64; D], out: &mut [[f64; D]]) {
        debug_assert_eq!(out.len(), self.n_local, "gradients buffer has wrong length");
        let (values, derivatives) = self.tables_with_derivatives(xi);
        for (grad, multi) in out.iter_mut().zip(self.local_lattice()) {
            *grad = tensor_gradient(&multi, &values, &derivatives);
        }
    }

    /// Values and reference gradients together (cheaper than calling both separately).
    ///
    /// Both buffers must have length [`LagrangeBasis::n_local`] (checked in debug builds).
    pub fn values_and_gradients(&self, xi: [f64; D], values: &mut [f64], grads: &mut [[f64; D]]) {
        debug_assert_eq!(values.len(), self.n_local, "values buffer has wrong length");
        debug_assert_eq!(grads.len(), self.n_local, "gradients buffer has wrong length");
        let (tables, derivatives) = self.tables_with_derivatives(xi);
        for ((value, grad), multi) in values.iter_mut().zip(grads.iter_mut()).zip(self.local_lattice()) {
            *value = tensor_value(&multi, &tables);
            *grad = tensor_gradient(&multi, &tables, &derivatives);
        }
    }

    /// Local multi-indices in local node order.
    fn local_lattice(&self) -> LatticeIter<D> {
        LatticeIter::new([self.degree + 1; D])
    }

    /// 1D values and derivatives per axis at `xi`.
    fn tables_with_derivatives(&self, xi: [f64; D]) -> ([Table1d; D], [Table1d; D]) {
        let mut values = [[0.0; MAX_NODES_1D]; D];
        let mut derivatives = [[0.0; MAX_NODES_1D]; D];
        for ((v, d), &t) in values.iter_mut().zip(derivatives.iter_mut()).zip(xi.iter()) {
            self.one_d.values_and_derivatives(t, v, d);
        }
        (values, derivatives)
    }
}

/// `prod_k values[k][multi[k]]`.
fn tensor_value<const D: usize>(multi: &[usize; D], values: &[Table1d; D]) -> f64 {
    multi.iter().zip(values.iter()).map(|(&j, table)| table[j]).product()
}

/// Component `k` is `derivatives[k][multi[k]] * prod_{l != k} values[l][multi[l]]`.
fn tensor_gradient<const D: usize>(multi: &[usize; D], values: &[Table1d; D], derivatives: &[Table1d; D]) -> [f64; D] {
    std::array::from_fn(|k| {
        (0..D)
            .map(|l| {
                let table = if l == k { &derivatives[l] } else { &values[l] };
                table[multi[l]]
            })
            .product()
    })
}
