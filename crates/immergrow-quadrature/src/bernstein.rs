//! Tensor-product polynomials in Bernstein form on the unit box, and robust real roots of
//! univariate Bernstein polynomials.
//!
//! Conventions: every polynomial lives on the unit box `[0,1]^dim` in local coordinates,
//! `dim ∈ {1, 2, 3}`, with degree `p_a` on axis `a`. Axes beyond `dim` are unused and carry
//! degree 0. Coefficients are stored with axis 0 fastest: the coefficient of
//! `B_{i0,p0}(x0) B_{i1,p1}(x1) B_{i2,p2}(x2)` sits at `i0 + (p0+1) (i1 + (p1+1) i2)`, where
//! `B_{i,p}(t) = C(p,i) tⁱ (1−t)^{p−i}`.
//!
//! Bernstein form gives the tools Saye's algorithm needs: the coefficients enclose the
//! range on the box (convex-hull property), derivatives, face restrictions and subdivision
//! are cheap exact coefficient operations, and sign changes of the coefficients bound the
//! number of roots (Descartes' rule of signs), which [`roots_1d`] uses to isolate roots.

use crate::QuadratureError;

/// Largest supported degree per axis.
pub const MAX_DEGREE: usize = 31;

/// Relative size, against the largest value, below which [`Bernstein::from_chebyshev_values`]
/// drops a Chebyshev mode of the interpolant: 4 ε, the level of the rounding of the values
/// (measured: the noise the values' rounding puts on the modes of a quadratic's interpolant
/// stays below it at every degree up to [`MAX_DEGREE`] in 3D).
pub const CHEBYSHEV_CHOP: f64 = 4.0 * f64::EPSILON;

/// Relative tolerance below which a Bernstein coefficient counts as zero in the decisions
/// that degenerate geometry needs: a coefficient `c` with `|c| ≤ ZERO_TOLERANCE · max|cᵢ|`
/// (see [`Bernstein::zero_tolerance`]) is round-off of an exact zero. Cell classification,
/// the faces on which ψ ≡ 0 ([`Bernstein::vanishing_order`]) and the cut-cell rules all
/// use it, so that they agree on which cells touch the interface.
pub const ZERO_TOLERANCE: f64 = 1e-14;

/// Length of the stack buffers used for one line of coefficients.
const INLINE: usize = MAX_DEGREE + 1;

/// Length of the small stack buffers used when every degree is below it (the common
/// low-order case), so that evaluations do not clear [`INLINE`]-sized buffers.
const SMALL: usize = 8;

/// A tensor-product polynomial in Bernstein form on the unit box `[0,1]^dim`,
/// `dim ∈ 1..=3`, with degree `p_a ≤` [`MAX_DEGREE`] on axis `a` (unused axes: degree 0).
///
/// Coefficient index: `i0 + (p0+1) (i1 + (p1+1) i2)` (axis 0 fastest).
#[derive(Clone, Debug, PartialEq)]
pub struct Bernstein {
    dim: usize,
    degree: [usize; 3],
    coeffs: Vec<f64>,
}

impl Bernstein {
    /// The polynomial with the given Bernstein coefficients (ordered as documented on
    /// [`Bernstein`]); `degree` has one entry per axis.
    ///
    /// # Errors
    /// [`QuadratureError::InvalidDimension`] unless `dim ∈ 1..=3`,
    /// [`QuadratureError::DegreeCountMismatch`] unless `degree.len() == dim`,
    /// [`QuadratureError::DegreeTooHigh`] for a degree above [`MAX_DEGREE`],
    /// [`QuadratureError::LengthMismatch`] unless there are `Π (p_a + 1)` coefficients,
    /// [`QuadratureError::NonFinite`] for a NaN or infinite coefficient.
    pub fn new(dim: usize, degree: &[usize], coeffs: Vec<f64>) -> Result<Self, QuadratureError> {
        let degree = validated_degree(dim, degree)?;
        check_length(degree, coeffs.len())?;
        check_finite(&coeffs)?;
        Ok(Self { dim, degree, coeffs })
    }

    /// The constant `value` on `[0,1]^dim` (all degrees 0). `dim` must be in `1..=3`
    /// (checked by a debug assertion; release builds clamp it into that range).
    pub fn constant(dim: usize, value: f64) -> Self {
        debug_assert!((1..=3).contains(&dim), "dimension {dim} not in 1..=3");
        Self {
            dim: dim.clamp(1, 3),
            degree: [0; 3],
            coeffs: vec![value],
        }
    }

    /// The polynomial of the given degrees taking the given values at the equispaced
    /// tensor nodes `i_a / p_a` (the node of an axis with `p_a = 0` is `1/2`); values are
    /// ordered like the coefficients (axis 0 fastest).
    ///
    /// This is the exact conversion of a tensor-product Lagrange polynomial on equispaced
    /// nodes (e.g. a Q1 or Q2 element function on its cell) to Bernstein form, up to
    /// round-off. The conversion is ill-conditioned for high degrees (as equispaced
    /// interpolation is); it is well behaved up to degree ~10.
    ///
    /// # Errors
    /// As for [`Bernstein::new`] (for the values), plus [`QuadratureError::NonFinite`] if
    /// the conversion overflows.
    pub fn from_equispaced_values(dim: usize, degree: &[usize], values: &[f64]) -> Result<Self, QuadratureError> {
        let degree = validated_degree(dim, degree)?;
        check_length(degree, values.len())?;
        check_finite(values)?;
        let mut coeffs = values.to_vec();
        for axis in 0..dim {
            convert_axis_to_bernstein(&mut coeffs, degree, axis);
        }
        check_finite(&coeffs)?;
        Ok(Self { dim, degree, coeffs })
    }

    /// Interpolates `f` at the equispaced tensor nodes (see
    /// [`Bernstein::from_equispaced_values`]); `f` receives the local coordinates of a
    /// node as a slice of length `dim`.
    ///
    /// # Errors
    /// As for [`Bernstein::from_equispaced_values`]; [`QuadratureError::NonFinite`] also
    /// when `f` returns NaN or an infinity.
    pub fn interpolate(
        dim: usize,
        degree: &[usize],
        mut f: impl FnMut(&[f64]) -> f64,
    ) -> Result<Self, QuadratureError> {
        let degree3 = validated_degree(dim, degree)?;
        let values: Vec<f64> = multi_indices(degree3)
            .map(|i| {
                let mut x = [0.0; 3];
                for (a, xa) in x.iter_mut().enumerate().take(dim) {
                    *xa = equispaced_node(degree3[a], i[a]);
                }
                f(&x[..dim])
            })
            .collect();
        Self::from_equispaced_values(dim, degree, &values)
    }

    /// The polynomial of the given degrees interpolating the given values at the tensor
    /// Chebyshev–Lobatto nodes `x_{i_a} =` [`chebyshev_lobatto_node`]`(p_a, i_a)` (the node
    /// of an axis with `p_a = 0` is `1/2`), up to modes at the level of round-off; values are
    /// ordered like the coefficients (axis 0 fastest).
    ///
    /// This is the stable way to approximate a smooth function by a high-degree polynomial
    /// in Bernstein form. Interpolation at these nodes is near-best (Lebesgue constant
    /// Λ_p ≤ (2/π) ln(p + 1) + 1, against ~2^p/(e p ln p) for equispaced nodes). Solving for
    /// the Bernstein coefficients directly would reproduce the values but not the
    /// coefficients: the rounding errors of the values (ε |v|) are interpolated too, and in
    /// Bernstein form such noise has coefficients amplified by up to ~2^p per axis, so that
    /// in 3D the coefficients of a smooth function carry noise of relative size 1e-9 at
    /// degree 12 and 1e2 at degree 24 (and then the values, too, lose accuracy: ε times the
    /// coefficients). Instead, for any degree above 2:
    /// 1. the interpolant's Chebyshev coefficients `a_k` (of `Π_a T_{k_a}(2x_a − 1)`) are
    ///    computed by the discrete cosine transform of the Lobatto points, axis by axis;
    /// 2. modes with `|a_k| ≤` [`CHEBYSHEV_CHOP`]` · max|v|` (the level of the values'
    ///    rounding) are dropped, and so are modes whose Bernstein coefficients are so large
    ///    that their rounding would cost more than their content (`A_k · 8 d (p + 1) ε ≥ 1`,
    ///    `A_k` the largest Bernstein coefficient of the mode; only for non-smooth data at
    ///    degrees above ~20 in 3D);
    /// 3. the rest is converted to Bernstein form with the exact Chebyshev-to-Bernstein
    ///    matrix, `T_k(2x − 1) = Σ_i [Σ_j (−1)^(k−j) C(2k, 2j) C(p − k, i − j)/C(p, i)] B_{i,p}`.
    ///
    /// A face on which every value is exactly zero gets exactly zero coefficients. Each
    /// dropped mode changes the polynomial by at most `|a_k|`; docs/geometry.md has the
    /// measured accuracy against the degree. Degrees ≤ 2 (every axis) use the same nodes and
    /// arithmetic as [`Bernstein::from_equispaced_values`] (the nodes coincide).
    ///
    /// # Errors
    /// As for [`Bernstein::from_equispaced_values`].
    pub fn from_chebyshev_values(dim: usize, degree: &[usize], values: &[f64]) -> Result<Self, QuadratureError> {
        let degree = validated_degree(dim, degree)?;
        check_length(degree, values.len())?;
        check_finite(values)?;
        let mut coeffs = values.to_vec();
        if degree.iter().all(|&p| p <= 2) {
            for axis in 0..dim {
                convert_axis_to_bernstein(&mut coeffs, degree, axis);
            }
            return Ok(Self { dim, degree, coeffs });
        }
        // Chebyshev coefficients, and the largest Bernstein coefficient of each mode per axis.
        let mut amplification = [[1.0f64; INLINE]; 3];
        let mut matrices = Vec::with_capacity(dim);
        for axis in 0..dim {
            let p = degree[axis];
            let matrix = chebyshev_to_bernstein_matrix(p);
            if p > 0 {
                values_to_chebyshev_axis(&mut coeffs, degree, axis);
                for (k, a) in amplification[axis].iter_mut().enumerate().take(p + 1) {
                    *a = (0..=p).map(|i| matrix[i * (p + 1) + k].abs()).fold(0.0, f64::max);
                }
            }
            matrices.push(matrix);
        }
        let chop = CHEBYSHEV_CHOP * values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let p_max = degree.iter().copied().max().unwrap_or(0);
        let harmful = 1.0 / (8.0 * (dim * (p_max + 1)) as f64 * f64::EPSILON);
        for (i, c) in multi_indices(degree).zip(coeffs.iter_mut()) {
            let a: f64 = (0..dim).map(|axis| amplification[axis][i[axis]]).product();
            if c.abs() <= chop || a >= harmful {
                *c = 0.0;
            }
        }
        for (axis, matrix) in matrices.iter().enumerate() {
            if degree[axis] > 0 {
                chebyshev_to_bernstein_axis(&mut coeffs, degree, axis, matrix);
            }
        }
        // Faces of exactly zero values: exactly zero coefficients (the interpolant vanishes
        // there; the dropped modes would leave round-off).
        for axis in 0..dim {
            let p = degree[axis];
            for fixed in [0, p] {
                let on_face = |i: &[usize; 3]| i[axis] == fixed;
                if multi_indices(degree)
                    .zip(values)
                    .all(|(i, &v)| !on_face(&i) || v == 0.0)
                {
                    for (i, c) in multi_indices(degree).zip(coeffs.iter_mut()) {
                        if on_face(&i) {
                            *c = 0.0;
                        }
                    }
                }
            }
        }
        check_finite(&coeffs)?;
        Ok(Self { dim, degree, coeffs })
    }

    /// Interpolates `f` at the tensor Chebyshev–Lobatto nodes (see
    /// [`Bernstein::from_chebyshev_values`]); `f` receives the local coordinates of a node
    /// as a slice of length `dim`.
    ///
    /// # Errors
    /// As for [`Bernstein::from_chebyshev_values`]; [`QuadratureError::NonFinite`] also
    /// when `f` returns NaN or an infinity.
    pub fn interpolate_chebyshev(
        dim: usize,
        degree: &[usize],
        mut f: impl FnMut(&[f64]) -> f64,
    ) -> Result<Self, QuadratureError> {
        let degree3 = validated_degree(dim, degree)?;
        let values: Vec<f64> = multi_indices(degree3)
            .map(|i| {
                let mut x = [0.0; 3];
                for (a, xa) in x.iter_mut().enumerate().take(dim) {
                    *xa = chebyshev_lobatto_node(degree3[a], i[a]);
                }
                f(&x[..dim])
            })
            .collect();
        Self::from_chebyshev_values(dim, degree, &values)
    }

    /// The dimension (1, 2 or 3).
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The degree per axis (unused axes: 0).
    pub fn degree(&self) -> [usize; 3] {
        self.degree
    }

    /// The Bernstein coefficients (axis 0 fastest).
    pub fn coeffs(&self) -> &[f64] {
        &self.coeffs
    }

    /// The value at `x` (local coordinates, `x.len() ≥ dim`; points outside the box give
    /// the polynomial's extension). Does not allocate.
    pub fn eval(&self, x: &[f64]) -> f64 {
        debug_assert!(x.len() >= self.dim);
        let mut basis = [[0.0; INLINE]; 3];
        for (a, b) in basis.iter_mut().enumerate() {
            bernstein_basis(self.degree[a], self.coordinate(x, a), b);
        }
        contract_value(&self.coeffs, self.degree, &basis)
    }

    /// The partial derivatives in local coordinates at `x` (unused axes: 0).
    pub fn gradient(&self, x: &[f64]) -> [f64; 3] {
        self.eval_and_gradient(x).1
    }

    /// The value and the local-coordinate gradient at `x` (unused axes: 0), in one pass.
    /// Does not allocate.
    pub fn eval_and_gradient(&self, x: &[f64]) -> (f64, [f64; 3]) {
        debug_assert!(x.len() >= self.dim);
        if self.degree.iter().all(|&p| p < SMALL) {
            self.eval_and_gradient_with::<SMALL>(x)
        } else {
            self.eval_and_gradient_with::<INLINE>(x)
        }
    }

    /// [`Bernstein::eval_and_gradient`] with basis buffers of length `N` (> every degree);
    /// the arithmetic does not depend on `N`.
    fn eval_and_gradient_with<const N: usize>(&self, x: &[f64]) -> (f64, [f64; 3]) {
        let mut basis = [[0.0; N]; 3];
        let mut dbasis = [[0.0; N]; 3];
        for a in 0..3 {
            let t = self.coordinate(x, a);
            bernstein_basis_and_derivative(self.degree[a], t, &mut basis[a], &mut dbasis[a]);
        }
        contract_value_and_gradient(&self.coeffs, self.degree, &basis, &dbasis)
    }

    /// The exact partial derivative along `axis` (`< dim`): degree `p − 1` on that axis,
    /// coefficients `p (c_{i+1} − c_i)`. For `p = 0` it is the zero polynomial with the
    /// same degrees.
    pub fn derivative(&self, axis: usize) -> Bernstein {
        debug_assert!(axis < self.dim, "axis {axis} out of range");
        let p = self.degree[axis];
        if p == 0 {
            return Self {
                dim: self.dim,
                degree: self.degree,
                coeffs: vec![0.0; self.coeffs.len()],
            };
        }
        let mut degree = self.degree;
        degree[axis] = p - 1;
        let old = strides(self.degree);
        let step = old[axis];
        let scale = p as f64;
        let coeffs = multi_indices(degree)
            .map(|i| {
                let k = flat_index(old, i);
                scale * (self.coeffs[k + step] - self.coeffs[k])
            })
            .collect();
        Self {
            dim: self.dim,
            degree,
            coeffs,
        }
    }

    /// `(min, max)` of the coefficients: an enclosure of the range on the box.
    pub fn bounds(&self) -> (f64, f64) {
        min_max(&self.coeffs)
    }

    /// Whether every coefficient satisfies `|c| ≤ tol` (so `|f| ≤ tol` on the box).
    pub fn is_zero(&self, tol: f64) -> bool {
        self.coeffs.iter().all(|c| c.abs() <= tol)
    }

    /// Fixes coordinate `axis` to `t`: a polynomial of dimension `dim − 1` whose axes are
    /// the remaining ones in their original order.
    ///
    /// Requires `dim ≥ 2` (for `dim = 1` use [`Bernstein::eval`]); this is checked by a
    /// debug assertion, and release builds return the 1-D constant `f(t)`.
    pub fn restrict(&self, axis: usize, t: f64) -> Bernstein {
        debug_assert!(axis < self.dim, "axis {axis} out of range");
        if self.dim == 1 {
            debug_assert!(false, "restrict of a 1-D polynomial: use eval");
            return Self::constant(1, eval_1d(&self.coeffs, t));
        }
        let mut basis = [0.0; INLINE];
        bernstein_basis(self.degree[axis], t, &mut basis);
        let degree = drop_axis(self.degree, axis);
        let new_strides = strides(degree);
        let mut coeffs = vec![0.0; coeff_count(degree)];
        for (c, i) in self.coeffs.iter().zip(multi_indices(self.degree)) {
            coeffs[flat_index(new_strides, drop_axis(i, axis))] += c * basis[i[axis]];
        }
        Self {
            dim: self.dim - 1,
            degree,
            coeffs,
        }
    }

    /// The exact restriction to the face `x_axis = side` (`side` 0: lower face, 1: upper
    /// face), by copying the coefficients of that face; axes as in [`Bernstein::restrict`].
    ///
    /// Requires `dim ≥ 2` (debug assertion; release builds return the 1-D constant value
    /// at that end).
    pub fn face(&self, axis: usize, side: usize) -> Bernstein {
        let mut out = Self {
            dim: 1,
            degree: [0; 3],
            coeffs: Vec::new(),
        };
        self.face_into(axis, side, &mut out);
        out
    }

    /// [`Bernstein::face`] written into `out`, reusing its coefficient storage: no
    /// allocation once `out` has held a polynomial at least as large.
    pub fn face_into(&self, axis: usize, side: usize, out: &mut Bernstein) {
        debug_assert!(axis < self.dim, "axis {axis} out of range");
        debug_assert!(side <= 1, "side {side} is neither 0 nor 1");
        let fixed = if side == 0 { 0 } else { self.degree[axis] };
        out.coeffs.clear();
        if self.dim == 1 {
            debug_assert!(false, "face of a 1-D polynomial: use eval");
            out.dim = 1;
            out.degree = [0; 3];
            out.coeffs.push(self.coeffs[fixed]);
            return;
        }
        let degree = drop_axis(self.degree, axis);
        let old = strides(self.degree);
        out.dim = self.dim - 1;
        out.degree = degree;
        out.coeffs.reserve(coeff_count(degree));
        out.coeffs
            .extend(multi_indices(degree).map(|j| self.coeffs[flat_index(old, insert_axis(j, axis, fixed))]));
    }

    /// The absolute zero tolerance of this polynomial, [`ZERO_TOLERANCE`] times its largest
    /// coefficient magnitude (units of the polynomial's values).
    pub fn zero_tolerance(&self) -> f64 {
        ZERO_TOLERANCE * self.coeffs.iter().fold(0.0f64, |m, c| m.max(c.abs()))
    }

    /// The coefficient layer `layer` along `axis` counted from the face `side` (0: the
    /// lower face `x_axis = 0`, 1: the upper face), as a polynomial on the face's axes in
    /// their original order; layer 0 is [`Bernstein::face`]. If the layers before it vanish,
    /// ψ ≈ C(p, m) s^m L_m(y) near the face (s the distance to the face in local
    /// coordinates, m = `layer`), so the sign of this layer is the sign of ψ next to the face.
    ///
    /// Requires `dim ≥ 2` and `layer ≤ p_axis` (debug assertions; release builds clamp the
    /// layer and, for `dim = 1`, return the 1-D constant coefficient).
    pub fn layer(&self, axis: usize, side: usize, layer: usize) -> Bernstein {
        debug_assert!(axis < self.dim, "axis {axis} out of range");
        debug_assert!(side <= 1, "side {side} is neither 0 nor 1");
        let p = self.degree[axis];
        debug_assert!(layer <= p, "layer {layer} beyond degree {p}");
        let layer = layer.min(p);
        let fixed = if side == 0 { layer } else { p - layer };
        if self.dim == 1 {
            debug_assert!(false, "layer of a 1-D polynomial: use the coefficient");
            return Self::constant(1, self.coeffs[fixed]);
        }
        let degree = drop_axis(self.degree, axis);
        let old = strides(self.degree);
        Self {
            dim: self.dim - 1,
            degree,
            coeffs: multi_indices(degree)
                .map(|j| self.coeffs[flat_index(old, insert_axis(j, axis, fixed))])
                .collect(),
        }
    }

    /// The number m of coefficient layers along `axis`, counted from the face `side`, whose
    /// coefficients all satisfy `|c| ≤ tol`: ψ vanishes to order m on that face (m = 0:
    /// ψ ≢ 0 there; m = p_axis + 1: every layer vanishes, ψ ≡ 0 within `tol`).
    pub fn vanishing_order(&self, axis: usize, side: usize, tol: f64) -> usize {
        let p = self.degree[axis];
        let step = strides(self.degree)[axis];
        let starts: Vec<usize> = line_starts(self.degree, axis).collect();
        (0..=p)
            .take_while(|&layer| {
                let i = if side == 0 { layer } else { p - layer };
                starts.iter().all(|&start| self.coeffs[start + i * step].abs() <= tol)
            })
            .count()
    }

    /// Whether some face of the box could carry ψ ≡ 0 within `tol`: some corner coefficient
    /// has `|c| ≤ tol` (a necessary condition, cheap: 2^dim coefficients).
    pub fn may_vanish_on_a_face(&self, tol: f64) -> bool {
        let st = strides(self.degree);
        (0..1usize << self.dim).any(|corner| {
            let k: usize = (0..self.dim)
                .map(|a| {
                    if corner >> a & 1 == 1 {
                        self.degree[a] * st[a]
                    } else {
                        0
                    }
                })
                .sum();
            self.coeffs[k].abs() <= tol
        })
    }

    /// The order to which the polynomial vanishes on each face of the box, `[axis][side]`
    /// ([`Bernstein::vanishing_order`] with `tol`, 0 where it does not vanish); `None` when
    /// it vanishes on no face, or on every layer of some axis (ψ ≡ 0 within `tol`).
    pub fn zero_face_orders(&self, tol: f64) -> Option<[[usize; 2]; 3]> {
        if !self.may_vanish_on_a_face(tol) {
            return None;
        }
        let mut orders = [[0; 2]; 3];
        for (k, order) in orders.iter_mut().enumerate().take(self.dim) {
            for (side, m) in order.iter_mut().enumerate() {
                *m = self.vanishing_order(k, side, tol);
            }
            if order[0] + order[1] > self.degree[k] {
                return None;
            }
        }
        orders.iter().flatten().any(|&m| m > 0).then_some(orders)
    }

    /// The polynomial with every face on which it vanishes (within `tol`) divided out
    /// ([`Bernstein::deflate`] for each order of [`Bernstein::zero_face_orders`]); `None`
    /// when there is no such face. On the open box the result has the sign and the zero set
    /// of the polynomial.
    pub fn without_zero_faces(&self, tol: f64) -> Option<Bernstein> {
        let orders = self.zero_face_orders(tol)?;
        let mut current = self.clone();
        for (k, order) in orders.iter().enumerate().take(self.dim) {
            for (side, &m) in order.iter().enumerate() {
                if m > 0 {
                    current = current.deflate(k, side, m);
                }
            }
        }
        Some(current)
    }

    /// Divides out the factor `x_axis^m` (`side` 0) or `(1 − x_axis)^m` (`side` 1): the
    /// polynomial ψ̃ of degree `p − m` on `axis` with ψ = x^m ψ̃ (or (1 − x)^m ψ̃), exactly
    /// in Bernstein form. The `m` layers next to that face are taken as zero (they are
    /// dropped), so this is exact when they vanish, see [`Bernstein::vanishing_order`]. On
    /// the open box ψ̃ has the sign and the zero set of ψ, with ∇ψ̃ parallel to ∇ψ on that
    /// zero set.
    ///
    /// Coefficients: ψ = Σ_{i ≥ m} c_i B_{i,p} = x^m Σ_j c_{j+m} [p!/(p−m)!] [j!/(j+m)!] B_{j,p−m}
    /// for `side` 0, and the mirror image for `side` 1. Requires `m ≤ p_axis` (debug
    /// assertion; release builds clamp it).
    pub fn deflate(&self, axis: usize, side: usize, m: usize) -> Bernstein {
        debug_assert!(axis < self.dim, "axis {axis} out of range");
        let p = self.degree[axis];
        debug_assert!(m <= p, "cannot divide out {m} layers of degree {p}");
        let m = m.min(p);
        let mut degree = self.degree;
        degree[axis] = p - m;
        let old = strides(self.degree);
        // p!/(p−m)! · j!/(j+m)! = C(p, j+m) / C(p−m, j), both exact in f64.
        let binomials = &BINOMIALS;
        let coeffs = multi_indices(degree)
            .map(|i| {
                let j = i[axis];
                let mut source = i;
                let (src, ratio) = if side == 0 {
                    (j + m, binomials[p][j + m] / binomials[p - m][j])
                } else {
                    (j, binomials[p][j] / binomials[p - m][j])
                };
                source[axis] = src;
                self.coeffs[flat_index(old, source)] * ratio
            })
            .collect();
        Self {
            dim: self.dim,
            degree,
            coeffs,
        }
    }

    /// de Casteljau subdivision at `t` along `axis`: the polynomial reparametrised on
    /// `[0,t]` and on `[t,1]` along that axis, each again on the unit box (`g(u) = f(t u)`
    /// and `h(u) = f(t + (1−t) u)`).
    pub fn split(&self, axis: usize, t: f64) -> (Bernstein, Bernstein) {
        debug_assert!(axis < self.dim, "axis {axis} out of range");
        let mut left = self.clone();
        let mut right = self.clone();
        let p = self.degree[axis];
        let step = strides(self.degree)[axis];
        for start in line_starts(self.degree, axis) {
            let mut lbuf = [0.0; INLINE];
            gather(&self.coeffs, start, step, &mut lbuf[..=p]);
            let mut rbuf = lbuf;
            left_part(&mut lbuf[..=p], t);
            right_part(&mut rbuf[..=p], t);
            scatter(&lbuf[..=p], start, step, &mut left.coeffs);
            scatter(&rbuf[..=p], start, step, &mut right.coeffs);
        }
        (left, right)
    }

    /// The polynomial reparametrised to the sub-box `[lo, hi]` of the unit box (slices of
    /// length `≥ dim`, `0 ≤ lo_a ≤ hi_a ≤ 1`): `g(u) = f(lo + (hi − lo) ∘ u)`.
    pub fn sub_box(&self, lo: &[f64], hi: &[f64]) -> Bernstein {
        debug_assert!(lo.len() >= self.dim && hi.len() >= self.dim);
        let mut out = self.clone();
        for axis in 0..self.dim {
            let (a, b) = (lo[axis], hi[axis]);
            debug_assert!(a <= b, "empty interval [{a}, {b}] on axis {axis}");
            if a == 0.0 && b == 1.0 {
                continue;
            }
            let p = self.degree[axis];
            let step = strides(self.degree)[axis];
            for start in line_starts(self.degree, axis) {
                let mut buf = [0.0; INLINE];
                gather(&out.coeffs, start, step, &mut buf[..=p]);
                sub_interval(&mut buf[..=p], a, b);
                scatter(&buf[..=p], start, step, &mut out.coeffs);
            }
        }
        out
    }

    /// The univariate polynomial `s ↦ f(x with x_axis = s)` as Bernstein coefficients of
    /// degree `p_axis`, written into `out` (cleared first). `x[axis]` is ignored; `x` has
    /// length `≥ dim`. Allocates only if `out` lacks capacity.
    pub fn line(&self, axis: usize, x: &[f64], out: &mut Vec<f64>) {
        debug_assert!(axis < self.dim, "axis {axis} out of range");
        let p = self.degree[axis];
        out.clear();
        out.resize(p + 1, 0.0);
        let mut basis = [[0.0; INLINE]; 3];
        for (a, b) in basis.iter_mut().enumerate() {
            if a != axis {
                bernstein_basis(self.degree[a], self.coordinate(x, a), b);
            }
        }
        let st = strides(self.degree);
        let mut reduced = self.degree;
        reduced[axis] = 0;
        for i in multi_indices(reduced) {
            let weight: f64 = (0..3).filter(|&a| a != axis).map(|a| basis[a][i[a]]).product();
            let start = flat_index(st, i);
            for (k, o) in out.iter_mut().enumerate() {
                *o += weight * self.coeffs[start + k * st[axis]];
            }
        }
    }

    /// [`Bernstein::line`] into a slice: writes the `p_axis + 1` coefficients to the start
    /// of `out` (which must be long enough) and returns that count. The arithmetic is that
    /// of `line` (bit-identical results); nothing is allocated and, for degrees below 8,
    /// no large stack buffer is cleared.
    pub fn line_into(&self, axis: usize, x: &[f64], out: &mut [f64]) -> usize {
        if self.degree.iter().all(|&p| p < SMALL) {
            self.line_with::<SMALL>(axis, x, out)
        } else {
            self.line_with::<INLINE>(axis, x, out)
        }
    }

    /// [`Bernstein::line_into`] with basis buffers of length `N` (> every degree).
    fn line_with<const N: usize>(&self, axis: usize, x: &[f64], out: &mut [f64]) -> usize {
        debug_assert!(axis < self.dim, "axis {axis} out of range");
        let p = self.degree[axis];
        let out = &mut out[..=p];
        // The two other axes, the faster-varying one first (storage order).
        let (a1, a2) = match axis {
            0 => (1, 2),
            1 => (0, 2),
            _ => (0, 1),
        };
        let mut b1 = [0.0; N];
        let mut b2 = [0.0; N];
        bernstein_basis(self.degree[a1], self.coordinate(x, a1), &mut b1);
        bernstein_basis(self.degree[a2], self.coordinate(x, a2), &mut b2);
        let st = strides(self.degree);
        // One sum per output, in a register, adding the terms in storage order as `line`
        // does (so the results are bit-identical).
        for (k, o) in out.iter_mut().enumerate() {
            let coeffs = &self.coeffs[k * st[axis]..];
            let mut sum = 0.0;
            for (i2, &w2) in b2.iter().enumerate().take(self.degree[a2] + 1) {
                for (i1, &w1) in b1.iter().enumerate().take(self.degree[a1] + 1) {
                    sum += (w1 * w2) * coeffs[i1 * st[a1] + i2 * st[a2]];
                }
            }
            *o = sum;
        }
        p + 1
    }

    /// Coordinate `a` of `x`, or 0 for unused axes (their basis is the constant 1).
    fn coordinate(&self, x: &[f64], a: usize) -> f64 {
        if a < self.dim {
            x[a]
        } else {
            0.0
        }
    }
}

// ---------------------------------------------------------------------------------------
// Shapes and indexing

/// Checks the dimension and degrees; returns the degrees padded with zeros.
fn validated_degree(dim: usize, degree: &[usize]) -> Result<[usize; 3], QuadratureError> {
    if !(1..=3).contains(&dim) {
        return Err(QuadratureError::InvalidDimension { dim });
    }
    if degree.len() != dim {
        return Err(QuadratureError::DegreeCountMismatch { dim, got: degree.len() });
    }
    let mut out = [0; 3];
    for (axis, &p) in degree.iter().enumerate() {
        if p > MAX_DEGREE {
            return Err(QuadratureError::DegreeTooHigh {
                axis,
                degree: p,
                max: MAX_DEGREE,
            });
        }
        out[axis] = p;
    }
    Ok(out)
}

fn check_length(degree: [usize; 3], got: usize) -> Result<(), QuadratureError> {
    let expected = coeff_count(degree);
    if got == expected {
        Ok(())
    } else {
        Err(QuadratureError::LengthMismatch { expected, got })
    }
}

fn check_finite(values: &[f64]) -> Result<(), QuadratureError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(QuadratureError::NonFinite)
    }
}

fn coeff_count(degree: [usize; 3]) -> usize {
    degree.iter().map(|p| p + 1).product()
}

fn strides(degree: [usize; 3]) -> [usize; 3] {
    [1, degree[0] + 1, (degree[0] + 1) * (degree[1] + 1)]
}

fn flat_index(strides: [usize; 3], i: [usize; 3]) -> usize {
    i[0] * strides[0] + i[1] * strides[1] + i[2] * strides[2]
}

/// All multi-indices of the shape, in storage order (axis 0 fastest).
fn multi_indices(degree: [usize; 3]) -> impl Iterator<Item = [usize; 3]> {
    (0..=degree[2]).flat_map(move |i2| (0..=degree[1]).flat_map(move |i1| (0..=degree[0]).map(move |i0| [i0, i1, i2])))
}

/// Flat indices of the first coefficient of every line along `axis`.
fn line_starts(degree: [usize; 3], axis: usize) -> impl Iterator<Item = usize> {
    let st = strides(degree);
    let mut reduced = degree;
    reduced[axis] = 0;
    multi_indices(reduced).map(move |i| flat_index(st, i))
}

/// `i` without entry `axis`, the later entries moved down, padded with 0.
fn drop_axis(i: [usize; 3], axis: usize) -> [usize; 3] {
    let mut out = [0; 3];
    let kept = (0..3).filter(|&a| a != axis);
    for (o, a) in out.iter_mut().zip(kept) {
        *o = i[a];
    }
    out
}

/// Inverse of [`drop_axis`]: `j` with `value` inserted at position `axis`.
fn insert_axis(j: [usize; 3], axis: usize, value: usize) -> [usize; 3] {
    let mut out = [0; 3];
    let mut rest = j.iter();
    for (a, o) in out.iter_mut().enumerate() {
        *o = if a == axis {
            value
        } else {
            rest.next().copied().unwrap_or(0)
        };
    }
    out
}

fn gather(coeffs: &[f64], start: usize, step: usize, line: &mut [f64]) {
    for (k, v) in line.iter_mut().enumerate() {
        *v = coeffs[start + k * step];
    }
}

fn scatter(line: &[f64], start: usize, step: usize, coeffs: &mut [f64]) {
    for (k, &v) in line.iter().enumerate() {
        coeffs[start + k * step] = v;
    }
}

fn min_max(values: &[f64]) -> (f64, f64) {
    values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &c| {
        (lo.min(c), hi.max(c))
    })
}

// ---------------------------------------------------------------------------------------
// Basis functions and tensor contraction

/// `out[i] = B_{i,p}(t)` for `i ≤ p` (products of positive factors for `t ∈ [0,1]`).
fn bernstein_basis(p: usize, t: f64, out: &mut [f64]) {
    let s = 1.0 - t;
    let mut power = 1.0;
    for o in out.iter_mut().take(p + 1) {
        *o = power;
        power *= t;
    }
    // Multiply by C(p,i) (1−t)^{p−i}, from i = p down; the binomials are exact in f64.
    let binomials = &BINOMIALS[p];
    let mut s_power = 1.0;
    for i in (0..=p).rev() {
        out[i] *= binomials[i] * s_power;
        s_power *= s;
    }
}

/// `BINOMIALS[p][i]` = C(p, i) for `i ≤ p ≤ MAX_DEGREE` (exact in f64): a table, because a
/// chain of divisions computing them on the fly dominated the cost of a basis evaluation.
static BINOMIALS: [[f64; INLINE]; INLINE] = binomial_table();

/// Pascal's triangle up to row [`MAX_DEGREE`].
const fn binomial_table() -> [[f64; INLINE]; INLINE] {
    let mut table = [[0.0; INLINE]; INLINE];
    let mut p = 0;
    while p < INLINE {
        table[p][0] = 1.0;
        let mut i = 1;
        while i <= p {
            table[p][i] = table[p - 1][i - 1] + table[p - 1][i];
            i += 1;
        }
        p += 1;
    }
    table
}

/// Basis values and their derivatives, `B'_{i,p} = p (B_{i−1,p−1} − B_{i,p−1})`.
fn bernstein_basis_and_derivative<const N: usize>(p: usize, t: f64, value: &mut [f64; N], deriv: &mut [f64; N]) {
    if p == 0 {
        value[0] = 1.0;
        deriv[0] = 0.0;
        return;
    }
    let mut lower = [0.0; N];
    bernstein_basis(p - 1, t, &mut lower);
    let s = 1.0 - t;
    let pf = p as f64;
    for i in 0..=p {
        let left = if i > 0 { lower[i - 1] } else { 0.0 };
        let right = if i < p { lower[i] } else { 0.0 };
        value[i] = s * right + t * left;
        deriv[i] = pf * (left - right);
    }
}

/// `Σ c_{ijk} B_i(x0) B_j(x1) B_k(x2)` given the basis values per axis.
fn contract_value(coeffs: &[f64], degree: [usize; 3], basis: &[[f64; INLINE]; 3]) -> f64 {
    let n0 = degree[0] + 1;
    let n1 = degree[1] + 1;
    let mut total = 0.0;
    for (plane, &b2) in coeffs.chunks_exact(n0 * n1).zip(&basis[2]) {
        let mut acc = 0.0;
        for (row, &b1) in plane.chunks_exact(n0).zip(&basis[1]) {
            acc += dot(row, &basis[0][..n0]) * b1;
        }
        total += acc * b2;
    }
    total
}

/// Value and the three partial derivatives, contracting axis by axis.
fn contract_value_and_gradient<const N: usize>(
    coeffs: &[f64],
    degree: [usize; 3],
    basis: &[[f64; N]; 3],
    dbasis: &[[f64; N]; 3],
) -> (f64, [f64; 3]) {
    let n0 = degree[0] + 1;
    let n1 = degree[1] + 1;
    let mut value = 0.0;
    let mut grad = [0.0; 3];
    // Explicit index ranges rather than `chunks_exact`, whose length checks cost integer
    // divisions that dominated the evaluation of low-degree polynomials.
    for i2 in 0..=degree[2] {
        let plane = &coeffs[i2 * n0 * n1..(i2 + 1) * n0 * n1];
        let (mut v, mut g0, mut g1) = (0.0, 0.0, 0.0);
        for i1 in 0..n1 {
            let row = &plane[i1 * n0..(i1 + 1) * n0];
            let rv = dot(row, &basis[0][..n0]);
            let rd = dot(row, &dbasis[0][..n0]);
            v += rv * basis[1][i1];
            g0 += rd * basis[1][i1];
            g1 += rv * dbasis[1][i1];
        }
        value += v * basis[2][i2];
        grad[0] += g0 * basis[2][i2];
        grad[1] += g1 * basis[2][i2];
        grad[2] += v * dbasis[2][i2];
    }
    (value, grad)
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

// ---------------------------------------------------------------------------------------
// Equispaced values -> Bernstein coefficients

/// Node `i / p` of an equispaced grid of degree `p` (the midpoint for `p = 0`).
fn equispaced_node(p: usize, i: usize) -> f64 {
    if p == 0 {
        0.5
    } else {
        i as f64 / p as f64
    }
}

/// Node `i` of the `p + 1` Chebyshev–Lobatto (Chebyshev extreme) points on [0, 1],
/// `x_i = (1 − cos(iπ/p))/2 = sin²(iπ/(2p))`, in increasing order (the midpoint for
/// `p = 0`). Computed as sin² for `i < p/2` and as `x_{p−i} = 1 − x_i` above, so that the
/// set is symmetric, with `x_0 = 0`, `x_p = 1` and, for even `p`, `x_{p/2} = 1/2` exactly.
///
/// Requires `i ≤ p` (debug assertion; release builds clamp `i`).
pub fn chebyshev_lobatto_node(p: usize, i: usize) -> f64 {
    debug_assert!(i <= p, "node {i} of degree {p}");
    if p == 0 {
        return 0.5;
    }
    let i = i.min(p);
    if 2 * i == p {
        0.5
    } else if 2 * i < p {
        (std::f64::consts::FRAC_PI_2 * i as f64 / p as f64).sin().powi(2)
    } else {
        1.0 - chebyshev_lobatto_node(p, p - i)
    }
}

/// `cos(mπ/p)` for `m = 0..2p`, with the values at multiples of π/2 exact.
fn cosine_table(p: usize) -> Vec<f64> {
    (0..2 * p)
        .map(|m| {
            if m == 0 {
                1.0
            } else if m == p {
                -1.0
            } else if 2 * m == p || 2 * m == 3 * p {
                0.0
            } else {
                (std::f64::consts::PI * m as f64 / p as f64).cos()
            }
        })
        .collect()
}

/// Replaces the values at the Chebyshev–Lobatto nodes `ξ_i` of every line along `axis`
/// (degree `p ≥ 1`) by the coefficients `a_k` of the interpolant `Σ_k a_k T_k(2ξ − 1)`:
/// `a_k = (w_k/p) Σ_i'' v_i T_k(2ξ_i − 1)` (discrete orthogonality on the Lobatto points;
/// `Σ''` halves the end terms, `w_k` = 1 for k ∈ {0, p}, 2 otherwise), with
/// `T_k(2ξ_i − 1) = cos(k (i + p) π/p)`.
fn values_to_chebyshev_axis(coeffs: &mut [f64], degree: [usize; 3], axis: usize) {
    let p = degree[axis];
    let cosine = cosine_table(p);
    let step = strides(degree)[axis];
    for start in line_starts(degree, axis) {
        let mut v = [0.0; INLINE];
        gather(coeffs, start, step, &mut v[..=p]);
        let mut a = [0.0; INLINE];
        for (k, ak) in a.iter_mut().enumerate().take(p + 1) {
            let mut sum = 0.0;
            for (i, &vi) in v.iter().enumerate().take(p + 1) {
                let half = if i == 0 || i == p { 0.5 } else { 1.0 };
                sum += half * vi * cosine[(k * (i + p)) % (2 * p)];
            }
            *ak = sum * if k == 0 || k == p { 1.0 } else { 2.0 } / p as f64;
        }
        scatter(&a[..=p], start, step, coeffs);
    }
}

/// `K[i][k]`, row-major: the Bernstein coefficient `i` of degree `p` of `T_k(2ξ − 1)`,
/// `Σ_j (−1)^(k−j) C(2k, 2j) C(p − k, i − j) / C(p, i)` (the degree-k coefficients
/// `(−1)^(k−j) C(2k, 2j)/C(k, j)` elevated to degree p).
fn chebyshev_to_bernstein_matrix(p: usize) -> Vec<f64> {
    let n = p + 1;
    // Pascal's triangle to 2p in floating point (C(2k, 2j) exceeds 2^53 beyond 2k = 56:
    // a relative error of a few ε).
    let mut binom = vec![vec![0.0f64; 2 * p + 1]; 2 * p + 1];
    for r in 0..=2 * p {
        binom[r][0] = 1.0;
        for c in 1..=r {
            binom[r][c] = binom[r - 1][c - 1] + if c < r { binom[r - 1][c] } else { 0.0 };
        }
    }
    let mut k_matrix = vec![0.0; n * n];
    for i in 0..=p {
        for k in 0..=p {
            let mut sum = 0.0;
            for j in i.saturating_sub(p - k)..=i.min(k) {
                let sign = if (k - j) % 2 == 0 { 1.0 } else { -1.0 };
                sum += sign * binom[2 * k][2 * j] * binom[p - k][i - j];
            }
            k_matrix[i * n + k] = sum / binom[p][i];
        }
    }
    k_matrix
}

/// Replaces the Chebyshev coefficients of every line along `axis` by its Bernstein
/// coefficients, with the matrix of [`chebyshev_to_bernstein_matrix`].
fn chebyshev_to_bernstein_axis(coeffs: &mut [f64], degree: [usize; 3], axis: usize, k_matrix: &[f64]) {
    let p = degree[axis];
    let n = p + 1;
    let step = strides(degree)[axis];
    for start in line_starts(degree, axis) {
        let mut a = [0.0; INLINE];
        gather(coeffs, start, step, &mut a[..n]);
        let mut c = [0.0; INLINE];
        for (i, ci) in c.iter_mut().enumerate().take(n) {
            *ci = (0..n).map(|k| k_matrix[i * n + k] * a[k]).sum();
        }
        scatter(&c[..n], start, step, coeffs);
    }
}

/// Replaces values at the equispaced nodes of `axis` by Bernstein coefficients, line by
/// line. Degrees 0 and 1 need nothing (the matrix is the identity).
fn convert_axis_to_bernstein(coeffs: &mut [f64], degree: [usize; 3], axis: usize) {
    let p = degree[axis];
    if p <= 1 {
        return;
    }
    let solver = LuSolver::bernstein_at_equispaced_nodes(p);
    let step = strides(degree)[axis];
    for start in line_starts(degree, axis) {
        let mut buf = [0.0; INLINE];
        gather(coeffs, start, step, &mut buf[..=p]);
        solver.solve(&mut buf[..=p]);
        scatter(&buf[..=p], start, step, coeffs);
    }
}

/// LU factorisation with partial pivoting of a small dense matrix.
struct LuSolver {
    n: usize,
    /// Row-major `L` (unit, below the diagonal) and `U` (on and above).
    lu: Vec<f64>,
    /// Row `k` of the factorised matrix is row `perm[k]` of the original.
    perm: Vec<usize>,
}

impl LuSolver {
    /// The matrix `M[i][j] = B_{j,p}(i/p)` mapping Bernstein coefficients to node values.
    fn bernstein_at_equispaced_nodes(p: usize) -> Self {
        let n = p + 1;
        let mut lu = vec![0.0; n * n];
        for (i, row) in lu.chunks_exact_mut(n).enumerate() {
            let mut basis = [0.0; INLINE];
            bernstein_basis(p, equispaced_node(p, i), &mut basis);
            row.copy_from_slice(&basis[..n]);
        }
        Self::factorise(n, lu)
    }

    fn factorise(n: usize, mut lu: Vec<f64>) -> Self {
        let mut perm: Vec<usize> = (0..n).collect();
        for k in 0..n {
            let pivot = (k..n)
                .max_by(|&a, &b| lu[a * n + k].abs().total_cmp(&lu[b * n + k].abs()))
                .unwrap_or(k);
            if pivot != k {
                for j in 0..n {
                    lu.swap(k * n + j, pivot * n + j);
                }
                perm.swap(k, pivot);
            }
            let diag = lu[k * n + k];
            for r in k + 1..n {
                let factor = lu[r * n + k] / diag;
                lu[r * n + k] = factor;
                for j in k + 1..n {
                    lu[r * n + j] -= factor * lu[k * n + j];
                }
            }
        }
        Self { n, lu, perm }
    }

    /// Solves `M c = rhs` in place.
    fn solve(&self, rhs: &mut [f64]) {
        let n = self.n;
        let mut y = [0.0; INLINE];
        for (k, yk) in y.iter_mut().enumerate().take(n) {
            *yk = rhs[self.perm[k]];
        }
        for r in 0..n {
            let s: f64 = (0..r).map(|j| self.lu[r * n + j] * y[j]).sum();
            y[r] -= s;
        }
        for r in (0..n).rev() {
            let s: f64 = (r + 1..n).map(|j| self.lu[r * n + j] * y[j]).sum();
            y[r] = (y[r] - s) / self.lu[r * n + r];
        }
        rhs.copy_from_slice(&y[..n]);
    }
}

// ---------------------------------------------------------------------------------------
// Univariate de Casteljau tools

/// In place: the coefficients of `u ↦ f(t u)` (the part on `[0,t]`).
fn left_part(c: &mut [f64], t: f64) {
    let s = 1.0 - t;
    let p = c.len().saturating_sub(1);
    for r in 1..=p {
        for k in (r..=p).rev() {
            c[k] = s * c[k - 1] + t * c[k];
        }
    }
}

/// In place: the coefficients of `u ↦ f(t + (1−t) u)` (the part on `[t,1]`).
fn right_part(c: &mut [f64], t: f64) {
    let s = 1.0 - t;
    let p = c.len().saturating_sub(1);
    for r in 1..=p {
        for k in 0..=p - r {
            c[k] = s * c[k] + t * c[k + 1];
        }
    }
}

/// In place: the coefficients of `u ↦ f(a + (b−a) u)` for `0 ≤ a ≤ b ≤ 1`, by two
/// subdivisions with parameters in `[0,1]` (convex combinations only).
fn sub_interval(c: &mut [f64], a: f64, b: f64) {
    if b != 1.0 {
        left_part(c, b);
    }
    if a != 0.0 {
        let s = if b != 0.0 { a / b } else { 0.0 };
        right_part(c, s);
    }
}

/// Runs `f` on a mutable copy of `src`, stored on the stack up to [`INLINE`] entries.
fn with_copy<R>(src: &[f64], f: impl FnOnce(&mut [f64]) -> R) -> R {
    if src.len() <= INLINE {
        let mut buf = [0.0; INLINE];
        let copy = &mut buf[..src.len()];
        copy.copy_from_slice(src);
        f(copy)
    } else {
        f(&mut src.to_vec())
    }
}

/// Value at `t` of the univariate Bernstein polynomial with the given coefficients
/// (degree `coeffs.len() − 1`), by de Casteljau's algorithm; 0 for an empty slice.
/// Allocates only for degree above [`MAX_DEGREE`].
pub fn eval_1d(coeffs: &[f64], t: f64) -> f64 {
    if coeffs.len() <= 1 {
        return coeffs.first().copied().unwrap_or(0.0);
    }
    with_copy(coeffs, |c| {
        let s = 1.0 - t;
        for n in (1..c.len()).rev() {
            for k in 0..n {
                c[k] = s * c[k] + t * c[k + 1];
            }
        }
        c[0]
    })
}

/// Value and derivative at `t ∈ [0,1]`: de Casteljau above [`MAX_DEGREE`], otherwise the
/// `O(p)` scaled Horner scheme of [`horner_with_derivative`].
fn eval_1d_with_derivative(coeffs: &[f64], t: f64) -> (f64, f64) {
    match coeffs.len() {
        0 => (0.0, 0.0),
        1 => (coeffs[0], 0.0),
        n if n <= INLINE => horner_with_derivative(coeffs, t),
        _ => de_casteljau_with_derivative(coeffs, t),
    }
}

/// Value and derivative by de Casteljau (the last level gives both); `coeffs.len() ≥ 2`.
fn de_casteljau_with_derivative(coeffs: &[f64], t: f64) -> (f64, f64) {
    let p = coeffs.len() - 1;
    with_copy(coeffs, |c| {
        let s = 1.0 - t;
        for n in (2..=p).rev() {
            for k in 0..n {
                c[k] = s * c[k] + t * c[k + 1];
            }
        }
        (s * c[0] + t * c[1], p as f64 * (c[1] - c[0]))
    })
}

/// Value and derivative of `Σ c_i B_{i,p}(t)` for `t ∈ [0,1]` and `1 ≤ p ≤ MAX_DEGREE`
/// without scratch space: Horner's rule in the ratio `t/(1−t)` (for `t ≤ 1/2`) or
/// `(1−t)/t`, which is at most 1, so every term is multiplied by positive factors only and
/// the rounding error is bounded like de Casteljau's, by `O(p ε) Σ |c_i| B_{i,p}(t)`.
/// The derivative is `p Σ (c_{i+1} − c_i) B_{i,p−1}(t)`, accumulated alongside.
fn horner_with_derivative(c: &[f64], t: f64) -> (f64, f64) {
    let p = c.len() - 1;
    let s = 1.0 - t;
    let pf = p as f64;
    // Binomials C(p, i) and C(p−1, i) are exact in f64 for p ≤ MAX_DEGREE.
    if t <= 0.5 {
        let u = t / s;
        let (mut value, mut deriv) = (c[p], 0.0);
        let (mut binom, mut binom_lower) = (1.0, 1.0); // C(p, i+1), C(p−1, i)
        for i in (0..p).rev() {
            binom = binom * (i + 1) as f64 / (p - i) as f64; // now C(p, i)
            value = value * u + c[i] * binom;
            deriv = deriv * u + (c[i + 1] - c[i]) * binom_lower;
            if i > 0 {
                binom_lower = binom_lower * i as f64 / (p - i) as f64; // C(p−1, i−1)
            }
        }
        let sp1 = s.powi(p as i32 - 1);
        (value * sp1 * s, pf * deriv * sp1)
    } else {
        let v = s / t;
        let (mut value, mut deriv) = (c[0], 0.0);
        let (mut binom, mut binom_lower) = (1.0, 1.0); // C(p, i−1), C(p−1, i−1)
        for i in 1..=p {
            binom = binom * (p - i + 1) as f64 / i as f64; // now C(p, i)
            value = value * v + c[i] * binom;
            deriv = deriv * v + (c[i] - c[i - 1]) * binom_lower;
            if i < p {
                binom_lower = binom_lower * (p - i) as f64 / i as f64; // C(p−1, i)
            }
        }
        let tp1 = t.powi(p as i32 - 1);
        (value * tp1 * t, pf * deriv * tp1)
    }
}

// ---------------------------------------------------------------------------------------
// Univariate roots

/// What [`roots_1d`] found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RootsOutcome {
    /// The polynomial is not identically zero; its roots in `[0,1]` (possibly none) were
    /// appended.
    Roots,
    /// Every coefficient is exactly zero (or there are none): no roots were appended.
    IdenticallyZero,
}

/// Subdivision depth limit: intervals are never narrower than `2^-48` (~3.6e-15).
const MAX_DEPTH: u32 = 48;

/// Limit on the number of intervals examined by one call (bounds the work on pathological
/// inputs; ordinary calls need a few dozen at most).
const MAX_INTERVALS: usize = 4096;

/// Coefficients within `TAU_FACTOR (p+1) ε` of zero (after scaling the largest to 1)
/// are treated as round-off noise.
const TAU_FACTOR: f64 = 8.0;

/// Iteration limit of the safeguarded Newton and bisection polishers.
const MAX_POLISH_ITERATIONS: usize = 200;

/// Roots in `[0,1]` of the univariate Bernstein polynomial with the given coefficients
/// (degree `coeffs.len() − 1`), appended to `out` in ascending order.
///
/// Method: the coefficients are scaled so the largest has magnitude 1; intervals are
/// examined by their Bernstein coefficients (computed afresh from the input by
/// de Casteljau subdivision) and bisected until each holds no root (all coefficients of one
/// sign), exactly one simple root (one coefficient sign change, end values of opposite
/// sign), or only round-off noise. Simple roots are polished to full precision by Newton's
/// method safeguarded by bisection.
///
/// Behaviour at the limits of floating point:
/// * Roots exactly at 0 or 1 (or exactly at a subdivision point) are reported exactly.
/// * A point where the polynomial touches zero (double root, tangency) is reported once,
///   located at the extremum (the root of the derivative), even if round-off makes the
///   computed polynomial miss zero or cross it twice.
/// * Roots closer together than the round-off noise allows to separate (for interior
///   roots roughly `√(8(p+1)ε) ≈ 1e-7` spacing for a polynomial with coefficients of
///   order 1) form one cluster and are reported as one root.
/// * A polynomial within noise of zero near an end point (e.g. `x + 1e-20`) reports a
///   root at that end.
/// * Every coefficient exactly 0 (or an empty slice): [`RootsOutcome::IdenticallyZero`]
///   and nothing appended. Callers wanting a tolerance should test
///   [`Bernstein::is_zero`] or the coefficients first.
/// * Non-finite coefficients: nothing is appended ([`RootsOutcome::Roots`]).
///
/// Work is bounded (depth ≤ 48, at most 4096 intervals); no allocation for degree
/// `≤` [`MAX_DEGREE`] other than growing `out`.
pub fn roots_1d(coeffs: &[f64], out: &mut Vec<f64>) -> RootsOutcome {
    if coeffs.iter().all(|&c| c == 0.0) {
        return RootsOutcome::IdenticallyZero;
    }
    if coeffs.iter().any(|c| !c.is_finite()) {
        return RootsOutcome::Roots;
    }
    let scale = coeffs.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
    let tau = TAU_FACTOR * coeffs.len() as f64 * f64::EPSILON;
    with_copy(coeffs, |normalised| {
        for c in normalised.iter_mut() {
            *c /= scale;
        }
        let normalised = &*normalised;
        with_copy(normalised, |work| {
            let mut collector = Collector::new(normalised, out);
            isolate(normalised, work, tau, &mut collector);
            collector.flush();
        });
    });
    RootsOutcome::Roots
}

/// Depth-first bisection of `[0,1]`, left to right, feeding findings to `collector`;
/// `work` is scratch space of the same length as `c`.
fn isolate(c: &[f64], work: &mut [f64], tau: f64, collector: &mut Collector<'_>) {
    // Most calls are decided on [0,1] itself: no stack needed.
    if !examine(c, work, tau, (0.0, 1.0, 0), false, collector) {
        return;
    }
    let mut stack = [(0.0, 0.0, 0_u32); MAX_DEPTH as usize + 2];
    stack[0] = (0.5, 1.0, 1);
    stack[1] = (0.0, 0.5, 1);
    let mut top = 2;
    let mut examined = 1;
    while top > 0 {
        top -= 1;
        let (a, b, depth) = stack[top];
        examined += 1;
        let exhausted = examined >= MAX_INTERVALS;
        if examine(c, work, tau, (a, b, depth), exhausted, collector) {
            let m = 0.5 * (a + b);
            stack[top] = (m, b, depth + 1);
            stack[top + 1] = (a, m, depth + 1);
            top += 2;
        }
    }
}

/// Classifies the interval `(a, b, depth)` and records what it holds; returns whether it
/// must be bisected.
fn examine(
    c: &[f64],
    work: &mut [f64],
    tau: f64,
    (a, b, depth): (f64, f64, u32),
    exhausted: bool,
    collector: &mut Collector<'_>,
) -> bool {
    work.copy_from_slice(c);
    sub_interval(work, a, b);
    match classify(work, tau, depth, exhausted) {
        Verdict::NoRoot { clear } => {
            if clear {
                collector.flush();
            }
        }
        Verdict::Simple => {
            let guess = a + (b - a) * control_polygon_root(work);
            let root = polish_bracketed(c, a, b, work[0], guess);
            collector.add_simple(root);
        }
        Verdict::EndpointRoots { lower, upper } => {
            if lower {
                collector.add_cluster(a, a, Some(a));
            }
            if lower && upper {
                collector.flush();
            }
            if upper {
                collector.add_cluster(b, b, Some(b));
            }
        }
        Verdict::Noise => collector.add_cluster(a, b, None),
        Verdict::Split => return true,
    }
    false
}

/// Where the control polygon `(i/p, d_i)` first crosses zero, in `[0,1]` (a good first
/// guess for the one root of an interval with one coefficient sign change).
fn control_polygon_root(d: &[f64]) -> f64 {
    let p = d.len() - 1;
    for i in 0..p {
        let (u, v) = (d[i], d[i + 1]);
        if v == 0.0 {
            return (i + 1) as f64 / p as f64;
        }
        if u != 0.0 && (u < 0.0) != (v < 0.0) {
            return (i as f64 + u / (u - v)) / p as f64;
        }
    }
    0.5
}

/// What the coefficients on one interval say about its roots.
#[derive(Debug, PartialEq)]
enum Verdict {
    /// All coefficients beyond noise with one sign; `clear` if beyond twice the noise
    /// level (only such intervals separate clusters).
    NoRoot { clear: bool },
    /// Exactly one sign change, end values beyond twice the noise level of opposite signs.
    Simple,
    /// Exact zeros at one or both ends, the rest strictly of one sign.
    EndpointRoots { lower: bool, upper: bool },
    /// Nothing more can be resolved (noise level, depth or work limit).
    Noise,
    /// Undecided: bisect.
    Split,
}

/// Classifies an interval by its coefficients `d`. Noise is `|c| ≤ tau`; decisions that
/// end a cluster (a clear one-signed interval, a simple root) need `2 tau`, so round-off
/// flickering around `tau` cannot split one cluster into several.
fn classify(d: &[f64], tau: f64, depth: u32, exhausted: bool) -> Verdict {
    let (lo, hi) = min_max(d);
    if lo > tau || hi < -tau {
        let clear = lo > 2.0 * tau || hi < -2.0 * tau;
        return Verdict::NoRoot { clear };
    }
    let (first, last) = (d[0], d[d.len() - 1]);
    let beyond = |c: f64| c.abs() > 2.0 * tau;
    let opposite_ends = beyond(first) && beyond(last) && (first < 0.0) != (last < 0.0);
    if opposite_ends && sign_changes(d) == 1 {
        return Verdict::Simple;
    }
    if lo >= -tau && hi <= tau {
        return Verdict::Noise;
    }
    if let Some(verdict) = endpoint_roots(d, tau) {
        return verdict;
    }
    if depth >= MAX_DEPTH || exhausted {
        Verdict::Noise
    } else {
        Verdict::Split
    }
}

/// Number of sign changes in the sequence, ignoring exact zeros.
fn sign_changes(d: &[f64]) -> usize {
    let mut count = 0;
    let mut previous: Option<bool> = None;
    for &c in d.iter().filter(|&&c| c != 0.0) {
        let negative = c < 0.0;
        if previous.is_some_and(|p| p != negative) {
            count += 1;
        }
        previous = Some(negative);
    }
    count
}

/// Exact zero coefficients at an end mean an exact root there; if all other coefficients
/// are nonzero with one sign (and a nonzero end is beyond noise), there is no other root.
fn endpoint_roots(d: &[f64], tau: f64) -> Option<Verdict> {
    let lead = d.iter().take_while(|&&c| c == 0.0).count();
    let trail = d.iter().rev().take_while(|&&c| c == 0.0).count();
    if (lead == 0 && trail == 0) || lead + trail >= d.len() {
        return None;
    }
    let core = &d[lead..d.len() - trail];
    let positive = core[0] > 0.0;
    if !core.iter().all(|&c| c != 0.0 && (c > 0.0) == positive) {
        return None;
    }
    let clear_of_noise = |c: f64| c.abs() > tau;
    if (lead == 0 && !clear_of_noise(core[0])) || (trail == 0 && !clear_of_noise(core[core.len() - 1])) {
        return None;
    }
    Some(Verdict::EndpointRoots {
        lower: lead > 0,
        upper: trail > 0,
    })
}

/// A run of touching intervals where roots cannot be told apart, possibly with an exact
/// root.
struct Cluster {
    lo: f64,
    hi: f64,
    exact: Option<f64>,
}

/// Turns findings (in ascending order) into roots: merges touching clusters, keeps the
/// output sorted.
struct Collector<'a> {
    coeffs: &'a [f64],
    out: &'a mut Vec<f64>,
    pending: Option<Cluster>,
    last: f64,
}

impl<'a> Collector<'a> {
    fn new(coeffs: &'a [f64], out: &'a mut Vec<f64>) -> Self {
        Self {
            coeffs,
            out,
            pending: None,
            last: 0.0,
        }
    }

    fn add_simple(&mut self, root: f64) {
        self.flush();
        self.push(root);
    }

    /// Adds a noise interval or exact point; it joins the pending cluster unless a clear
    /// interval or a simple root came in between (which flushed it).
    fn add_cluster(&mut self, lo: f64, hi: f64, exact: Option<f64>) {
        match self.pending.as_mut() {
            Some(cluster) => {
                cluster.hi = cluster.hi.max(hi);
                cluster.exact = cluster.exact.or(exact);
            }
            None => self.pending = Some(Cluster { lo, hi, exact }),
        }
    }

    fn flush(&mut self) {
        if let Some(cluster) = self.pending.take() {
            let root = cluster_root(self.coeffs, &cluster);
            self.push(root);
        }
    }

    fn push(&mut self, root: f64) {
        let root = root.clamp(self.last, 1.0);
        self.out.push(root);
        self.last = root;
    }
}

/// The one root reported for a cluster `[lo, hi]`: an exact root if known; else a sign
/// change of `f`; else an extremum (sign change of `f'`, a tangency); else the point of
/// smallest `|f|` among the ends and the midpoint.
fn cluster_root(c: &[f64], cluster: &Cluster) -> f64 {
    if let Some(root) = cluster.exact {
        return root;
    }
    let (lo, hi) = (cluster.lo, cluster.hi);
    let (f_lo, d_lo) = eval_1d_with_derivative(c, lo);
    let (f_hi, d_hi) = eval_1d_with_derivative(c, hi);
    if f_lo == 0.0 {
        return lo;
    }
    if f_hi == 0.0 {
        return hi;
    }
    if (f_lo < 0.0) != (f_hi < 0.0) {
        return polish_bracketed(c, lo, hi, f_lo, 0.5 * (lo + hi));
    }
    if d_lo != 0.0 && d_hi != 0.0 && (d_lo < 0.0) != (d_hi < 0.0) {
        return bisect_derivative(c, lo, hi, d_lo);
    }
    let mid = 0.5 * (lo + hi);
    [lo, mid, hi]
        .into_iter()
        .min_by(|&x, &y| eval_1d(c, x).abs().total_cmp(&eval_1d(c, y).abs()))
        .unwrap_or(mid)
}

/// The root in `[a, b]` of `f`, given that `f(a)` has the sign of `f_a` and `f(b)` the
/// opposite sign, starting from `guess` (the midpoint if outside): Newton steps while they stay in the bracket and shrink fast enough,
/// bisection otherwise.
fn polish_bracketed(c: &[f64], a: f64, b: f64, f_a: f64, guess: f64) -> f64 {
    let negative_at_lo = f_a < 0.0;
    let (mut lo, mut hi) = (a, b);
    let mut x = if guess > a && guess < b { guess } else { 0.5 * (a + b) };
    let mut previous_step = b - a;
    for _ in 0..MAX_POLISH_ITERATIONS {
        let (f, df) = eval_1d_with_derivative(c, x);
        if f == 0.0 {
            return x;
        }
        if (f < 0.0) == negative_at_lo {
            lo = x;
        } else {
            hi = x;
        }
        let newton = x - f / df;
        if (newton - x).abs() <= 2.0 * f64::EPSILON * x.abs() {
            return x; // Newton has converged
        }
        let newton_ok = newton > lo && newton < hi && 2.0 * (newton - x).abs() <= previous_step;
        let next = if newton_ok { newton } else { 0.5 * (lo + hi) };
        let step = (next - x).abs();
        if next <= lo || next >= hi || step == 0.0 {
            return x;
        }
        previous_step = if newton_ok { step } else { hi - lo };
        x = next;
    }
    x
}

/// A root of `f'` in `[lo, hi]` given `f'(lo)` with sign of `d_lo` and the opposite sign
/// at `hi`, by bisection.
fn bisect_derivative(c: &[f64], mut lo: f64, mut hi: f64, d_lo: f64) -> f64 {
    let negative_at_lo = d_lo < 0.0;
    for _ in 0..MAX_POLISH_ITERATIONS {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        let (_, d) = eval_1d_with_derivative(c, mid);
        if d == 0.0 {
            return mid;
        }
        if (d < 0.0) == negative_at_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    // ---- helpers ------------------------------------------------------------------

    fn binomial(n: usize, k: usize) -> f64 {
        (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
    }

    /// Monomial coefficients (a_j of x^j) to Bernstein coefficients of the same degree.
    fn monomial_to_bernstein_1d(a: &[f64]) -> Vec<f64> {
        let p = a.len() - 1;
        (0..=p)
            .map(|k| (0..=k).map(|j| binomial(k, j) / binomial(p, j) * a[j]).sum())
            .collect()
    }

    /// Tensor monomial coefficients (same layout as Bernstein coefficients) to Bernstein.
    fn monomial_to_bernstein(degree: [usize; 3], a: &[f64]) -> Vec<f64> {
        let mut c = a.to_vec();
        for axis in 0..3 {
            let p = degree[axis];
            let step = strides(degree)[axis];
            for start in line_starts(degree, axis) {
                let line: Vec<f64> = (0..=p).map(|k| c[start + k * step]).collect();
                for (k, v) in monomial_to_bernstein_1d(&line).into_iter().enumerate() {
                    c[start + k * step] = v;
                }
            }
        }
        c
    }

    fn eval_monomial(degree: [usize; 3], a: &[f64], x: &[f64]) -> f64 {
        multi_indices(degree)
            .zip(a)
            .map(|(i, &ai)| {
                (0..3)
                    .map(|ax| x.get(ax).copied().unwrap_or(0.0).powi(i[ax] as i32))
                    .product::<f64>()
                    * ai
            })
            .sum()
    }

    /// Bernstein coefficients of Π (x − r_i) (degree = number of roots).
    fn from_roots(roots: &[f64]) -> Vec<f64> {
        let mut c = vec![1.0];
        for &r in roots {
            let m = c.len() - 1;
            let lin = [-r, 1.0 - r];
            let mut next = vec![0.0; m + 2];
            for (i, &ci) in c.iter().enumerate() {
                for (j, &lj) in lin.iter().enumerate() {
                    next[i + j] += binomial(m, i) * binomial(1, j) / binomial(m + 1, i + j) * ci * lj;
                }
            }
            c = next;
        }
        c
    }

    fn roots_of(c: &[f64]) -> (Vec<f64>, RootsOutcome) {
        let mut out = Vec::new();
        let outcome = roots_1d(c, &mut out);
        (out, outcome)
    }

    fn assert_roots(c: &[f64], expected: &[f64], tol: f64) {
        let (found, outcome) = roots_of(c);
        assert_eq!(outcome, RootsOutcome::Roots);
        assert_eq!(found.len(), expected.len(), "found {found:?}, expected {expected:?}");
        for (f, e) in found.iter().zip(expected) {
            assert!((f - e).abs() <= tol, "found {found:?}, expected {expected:?}");
        }
    }

    fn sample_points(dim: usize, n: usize) -> Vec<Vec<f64>> {
        let pts1: Vec<f64> = (0..=n).map(|i| i as f64 / n as f64).collect();
        let mut out = vec![vec![]];
        for _ in 0..dim {
            out = out
                .into_iter()
                .flat_map(|p| {
                    pts1.iter().map(move |&t| {
                        let mut q = p.clone();
                        q.push(t);
                        q
                    })
                })
                .collect();
        }
        out
    }

    /// Random polynomial: dimension 1..=3, degrees 0..=4, coefficients in [-1, 1].
    fn arb_bernstein() -> impl Strategy<Value = Bernstein> {
        (1usize..=3)
            .prop_flat_map(|dim| proptest::collection::vec(0usize..=4, dim))
            .prop_flat_map(|deg| {
                let n = deg.iter().map(|p| p + 1).product::<usize>();
                (Just(deg), proptest::collection::vec(-1.0f64..1.0, n))
            })
            .prop_map(|(deg, c)| Bernstein::new(deg.len(), &deg, c).unwrap())
    }

    fn arb_point(dim: usize) -> impl Strategy<Value = Vec<f64>> {
        proptest::collection::vec(0.0f64..=1.0, dim)
    }

    // ---- construction -------------------------------------------------------------

    #[test]
    fn new_rejects_invalid_shapes_and_values() {
        assert_eq!(
            Bernstein::new(0, &[], vec![1.0]),
            Err(QuadratureError::InvalidDimension { dim: 0 })
        );
        assert_eq!(
            Bernstein::new(4, &[1; 4], vec![0.0; 16]),
            Err(QuadratureError::InvalidDimension { dim: 4 })
        );
        assert_eq!(
            Bernstein::new(2, &[1], vec![0.0; 2]),
            Err(QuadratureError::DegreeCountMismatch { dim: 2, got: 1 })
        );
        assert_eq!(
            Bernstein::new(1, &[MAX_DEGREE + 1], vec![0.0; MAX_DEGREE + 2]),
            Err(QuadratureError::DegreeTooHigh {
                axis: 0,
                degree: MAX_DEGREE + 1,
                max: MAX_DEGREE
            })
        );
        assert_eq!(
            Bernstein::new(2, &[1, 2], vec![0.0; 5]),
            Err(QuadratureError::LengthMismatch { expected: 6, got: 5 })
        );
        assert_eq!(
            Bernstein::new(1, &[1], vec![0.0, f64::NAN]),
            Err(QuadratureError::NonFinite)
        );
        assert!(Bernstein::interpolate(1, &[2], |x| 1.0 / (x[0] - 0.5)).is_err());
    }

    #[test]
    fn accessors_report_shape_with_unused_axes_of_degree_zero() {
        let f = Bernstein::new(2, &[2, 1], vec![0.0; 6]).unwrap();
        assert_eq!(f.dim(), 2);
        assert_eq!(f.degree(), [2, 1, 0]);
        assert_eq!(f.coeffs().len(), 6);
    }

    #[test]
    fn constant_evaluates_to_its_value_with_zero_gradient() {
        let f = Bernstein::constant(3, 2.5);
        assert_eq!(f.eval(&[0.3, 0.1, 0.9]), 2.5);
        assert_eq!(f.gradient(&[0.3, 0.1, 0.9]), [0.0; 3]);
        assert_eq!(f.bounds(), (2.5, 2.5));
    }

    #[test]
    fn from_equispaced_values_reproduces_any_q1_polynomial() {
        // Trilinear f = 1 + 2x − y + 3xz − xyz on nodes {0,1}^3.
        let f = |x: &[f64]| 1.0 + 2.0 * x[0] - x[1] + 3.0 * x[0] * x[2] - x[0] * x[1] * x[2];
        let poly = Bernstein::interpolate(3, &[1, 1, 1], f).unwrap();
        for x in sample_points(3, 7) {
            assert!((poly.eval(&x) - f(&x)).abs() < 1e-14);
        }
    }

    #[test]
    fn from_equispaced_values_reproduces_any_q2_polynomial() {
        // Values of a multi-quadratic at the 27 nodes {0, 1/2, 1}^3 give it everywhere.
        let f = |x: &[f64]| {
            let (a, b, c) = (x[0], x[1], x[2]);
            0.3 - a * a * b + 2.0 * a * b * c * c - c * c * a * a * b * b + 0.7 * b * b - c
        };
        let values: Vec<f64> = multi_indices([2, 2, 2])
            .map(|i| f(&[i[0] as f64 / 2.0, i[1] as f64 / 2.0, i[2] as f64 / 2.0]))
            .collect();
        let poly = Bernstein::from_equispaced_values(3, &[2, 2, 2], &values).unwrap();
        for x in sample_points(3, 9) {
            assert!((poly.eval(&x) - f(&x)).abs() < 1e-14, "at {x:?}");
        }
    }

    #[test]
    fn chebyshev_lobatto_nodes_are_symmetric_and_exact_at_the_ends_and_the_middle() {
        for p in 1..=MAX_DEGREE {
            assert_eq!((chebyshev_lobatto_node(p, 0), chebyshev_lobatto_node(p, p)), (0.0, 1.0));
            for i in 0..=p {
                let x = chebyshev_lobatto_node(p, i);
                let exact = 0.5 * (1.0 - (std::f64::consts::PI * i as f64 / p as f64).cos());
                assert!((x - exact).abs() <= 2.0 * f64::EPSILON, "p={p} i={i}");
                if 2 * i <= p {
                    assert_eq!(chebyshev_lobatto_node(p, p - i), 1.0 - x, "p={p} i={i}");
                }
                if i > 0 {
                    assert!(x > chebyshev_lobatto_node(p, i - 1));
                }
            }
            if p % 2 == 0 {
                assert_eq!(chebyshev_lobatto_node(p, p / 2), 0.5);
            }
        }
        assert_eq!(chebyshev_lobatto_node(0, 0), 0.5);
    }

    proptest! {
        #[test]
        fn chebyshev_construction_reproduces_polynomials_of_its_degree(
            a in proptest::collection::vec(-1.0f64..1.0, 4 * 3 * 5),
            extra in 0usize..6,
            x in arb_point(3),
        ) {
            // A tensor polynomial of degrees (3, 2, 4) in monomial form, interpolated with
            // degrees raised by `extra`: the interpolant is the polynomial itself. Its
            // Chebyshev modes beyond the degrees are round-off (dropped); the values are
            // reproduced to the round-off of the sums (|a| ≤ 1, 60 terms, x ∈ [0, 1]).
            let degree = [3, 2, 4];
            let f = |x: &[f64]| eval_monomial(degree, &a, x);
            let raised: Vec<usize> = degree.iter().map(|p| p + extra).collect();
            let poly = Bernstein::interpolate_chebyshev(3, &raised, f).unwrap();
            prop_assert!((poly.eval(&x) - f(&x)).abs() <= 1e-13, "{} vs {}", poly.eval(&x), f(&x));
        }
    }

    #[test]
    fn chebyshev_construction_keeps_zero_faces_exactly_zero() {
        // f = x (1 − y) e^z vanishes on the faces x = 0 and y = 1 at every node there.
        let f = |x: &[f64]| x[0] * (1.0 - x[1]) * x[2].exp();
        for p in [3, 7, 15, MAX_DEGREE] {
            let poly = Bernstein::interpolate_chebyshev(3, &[p, p, p], f).unwrap();
            assert!(poly.face(0, 0).coeffs().iter().all(|&c| c == 0.0), "p={p}");
            assert!(poly.face(1, 1).coeffs().iter().all(|&c| c == 0.0), "p={p}");
            assert!(poly.face(2, 0).coeffs().iter().any(|&c| c != 0.0), "p={p}");
        }
    }

    #[test]
    fn layers_orders_and_deflation_of_faces_on_which_the_polynomial_vanishes() {
        // ψ = x² (1 − y) g(x, y, z) with g > 0: order 2 on x = 0, 1 on y = 1, 0 elsewhere.
        let g = |x: &[f64]| 1.0 + 0.5 * x[0] - 0.25 * x[1] * x[2] + 0.1 * x[2];
        let psi = Bernstein::interpolate(3, &[3, 2, 1], |x| x[0] * x[0] * (1.0 - x[1]) * g(x)).unwrap();
        let tol = psi.zero_tolerance();
        assert_eq!(psi.zero_face_orders(tol), Some([[2, 0], [0, 1], [0, 0]]));
        assert_eq!(psi.vanishing_order(0, 0, tol), 2);
        assert!(psi.may_vanish_on_a_face(tol));
        // Layer 2 from x = 0 has the sign of ψ next to that face: > 0 on the open face.
        let layer = psi.layer(0, 0, 2);
        assert_eq!(layer.degree(), [2, 1, 0]);
        assert!(layer.bounds().0 >= 0.0 && layer.bounds().1 > 0.0);
        assert_eq!(psi.layer(0, 0, 0), psi.face(0, 0));
        // Deflated: ψ̃ = ψ / (x² (1 − y)) = g, of degree (1, 1, 1), exactly.
        let deflated = psi.without_zero_faces(tol).unwrap();
        assert_eq!(deflated.degree(), [1, 1, 1]);
        for x in sample_points(3, 5) {
            assert!((deflated.eval(&x) - g(&x)).abs() < 1e-14, "at {x:?}");
        }
        let once = psi.deflate(0, 0, 2).deflate(1, 1, 1);
        assert_eq!(once, deflated);
        // No zero face: nothing to do.
        let positive = Bernstein::interpolate(2, &[2, 2], |x| 1.0 + x[0] * x[1]).unwrap();
        assert!(!positive.may_vanish_on_a_face(positive.zero_tolerance()));
        assert_eq!(positive.zero_face_orders(0.0), None);
        assert_eq!(positive.without_zero_faces(0.0), None);
        // ψ ≡ 0 is not a polynomial with zero faces.
        assert_eq!(
            Bernstein::new(2, &[1, 1], vec![0.0; 4]).unwrap().zero_face_orders(0.0),
            None
        );
        // Round-off counts as zero: a face at 1e-17 against coefficients of 1.
        let almost = Bernstein::new(1, &[1], vec![1e-17, 1.0]).unwrap();
        assert_eq!(
            almost.zero_face_orders(almost.zero_tolerance()),
            Some([[1, 0], [0, 0], [0, 0]])
        );
        assert_eq!(almost.zero_face_orders(0.0), None);
    }

    #[test]
    fn interpolate_uses_the_midpoint_for_degree_zero_axes() {
        let poly = Bernstein::interpolate(2, &[1, 0], |x| x[0] + 10.0 * x[1]).unwrap();
        assert!((poly.eval(&[0.25, 0.9]) - (0.25 + 5.0)).abs() < 1e-14);
    }

    proptest! {
        #[test]
        fn values_round_trip_through_bernstein_form(f in arb_bernstein()) {
            let d = f.degree();
            let values: Vec<f64> = multi_indices(d)
                .map(|i| {
                    let x: Vec<f64> = (0..f.dim()).map(|a| equispaced_node(d[a], i[a])).collect();
                    f.eval(&x)
                })
                .collect();
            let g = Bernstein::from_equispaced_values(f.dim(), &d[..f.dim()], &values).unwrap();
            for (a, b) in f.coeffs().iter().zip(g.coeffs()) {
                prop_assert!((a - b).abs() < 1e-12);
            }
        }

        #[test]
        fn eval_agrees_with_the_monomial_form(
            (deg, a) in proptest::collection::vec(0usize..=5, 3)
                .prop_flat_map(|deg| {
                    let n = deg.iter().map(|p| p + 1).product::<usize>();
                    (Just(deg), proptest::collection::vec(-1.0f64..1.0, n))
                }),
            x in arb_point(3),
        ) {
            let degree = [deg[0], deg[1], deg[2]];
            let f = Bernstein::new(3, &deg, monomial_to_bernstein(degree, &a)).unwrap();
            prop_assert!((f.eval(&x) - eval_monomial(degree, &a, &x)).abs() < 1e-13);
        }

        #[test]
        fn gradient_agrees_with_finite_differences_and_derivative(
            f in arb_bernstein(),
            x in arb_point(3),
        ) {
            let x = &x[..f.dim()];
            let (value, grad) = f.eval_and_gradient(x);
            prop_assert!((value - f.eval(x)).abs() < 1e-14);
            prop_assert_eq!(grad, f.gradient(x));
            let h = 1e-6;
            for axis in 0..3 {
                if axis >= f.dim() {
                    prop_assert_eq!(grad[axis], 0.0);
                    continue;
                }
                let mut xp = x.to_vec();
                let mut xm = x.to_vec();
                xp[axis] += h;
                xm[axis] -= h;
                let fd = (f.eval(&xp) - f.eval(&xm)) / (2.0 * h);
                prop_assert!((grad[axis] - fd).abs() < 1e-7, "axis {axis}: {} vs {fd}", grad[axis]);
                let d = f.derivative(axis);
                prop_assert!((d.eval(x) - grad[axis]).abs() < 1e-12);
                let mut expected = f.degree();
                expected[axis] = expected[axis].saturating_sub(1);
                prop_assert_eq!(d.degree(), expected);
            }
        }

        #[test]
        fn bounds_enclose_dense_samples(f in arb_bernstein()) {
            let (lo, hi) = f.bounds();
            for x in sample_points(f.dim(), 12) {
                let v = f.eval(&x);
                prop_assert!(v >= lo - 1e-14 && v <= hi + 1e-14);
            }
        }

        #[test]
        fn split_pieces_evaluate_to_the_original_at_mapped_points(
            f in arb_bernstein(),
            axis_seed in 0usize..3,
            t in 0.0f64..=1.0,
            x in arb_point(3),
        ) {
            let axis = axis_seed % f.dim();
            let x = &x[..f.dim()];
            let (left, right) = f.split(axis, t);
            let mut y = x.to_vec();
            y[axis] = t * x[axis];
            prop_assert!((left.eval(x) - f.eval(&y)).abs() < 1e-13);
            y[axis] = t + (1.0 - t) * x[axis];
            prop_assert!((right.eval(x) - f.eval(&y)).abs() < 1e-13);
        }

        #[test]
        fn sub_box_evaluates_to_the_original_at_mapped_points(
            f in arb_bernstein(),
            corners in proptest::collection::vec((0.0f64..=1.0, 0.0f64..=1.0), 3),
            u in arb_point(3),
        ) {
            let dim = f.dim();
            let lo: Vec<f64> = corners.iter().map(|&(a, b)| a.min(b)).take(dim).collect();
            let hi: Vec<f64> = corners.iter().map(|&(a, b)| a.max(b)).take(dim).collect();
            let g = f.sub_box(&lo, &hi);
            let x: Vec<f64> = (0..dim).map(|a| lo[a] + (hi[a] - lo[a]) * u[a]).collect();
            prop_assert!((g.eval(&u[..dim]) - f.eval(&x)).abs() < 1e-13);
        }

        #[test]
        fn restrict_face_and_line_agree_with_eval(
            f in arb_bernstein(),
            axis_seed in 0usize..3,
            t in 0.0f64..=1.0,
            x in arb_point(3),
        ) {
            let dim = f.dim();
            let axis = axis_seed % dim;
            let x = &x[..dim];
            // line: s ↦ f(x with x_axis = s)
            let mut line = Vec::new();
            f.line(axis, x, &mut line);
            prop_assert_eq!(line.len(), f.degree()[axis] + 1);
            let mut y = x.to_vec();
            y[axis] = t;
            prop_assert!((eval_1d(&line, t) - f.eval(&y)).abs() < 1e-13);
            if dim >= 2 {
                let rest: Vec<f64> = (0..dim).filter(|&a| a != axis).map(|a| x[a]).collect();
                let r = f.restrict(axis, t);
                prop_assert_eq!(r.dim(), dim - 1);
                prop_assert!((r.eval(&rest) - f.eval(&y)).abs() < 1e-13);
                for side in 0..2 {
                    let face = f.face(axis, side);
                    y[axis] = side as f64;
                    prop_assert!((face.eval(&rest) - f.eval(&y)).abs() < 1e-13);
                    prop_assert_eq!(&face, &f.restrict(axis, side as f64));
                }
            }
        }
    }

    #[test]
    fn derivative_of_degree_zero_axis_is_zero() {
        let f = Bernstein::new(2, &[2, 0], vec![1.0, 2.0, 5.0]).unwrap();
        let d = f.derivative(1);
        assert_eq!(d.degree(), [2, 0, 0]);
        assert!(d.is_zero(0.0));
    }

    #[test]
    fn derivative_of_a_quadratic_is_the_difference_of_coefficients() {
        let f = Bernstein::new(1, &[2], vec![1.0, 2.0, 5.0]).unwrap();
        assert_eq!(f.derivative(0).coeffs(), &[2.0, 6.0]);
    }

    #[test]
    fn face_copies_the_face_coefficients() {
        // 2-D, degree (1, 2): coefficients c[i0 + 2 i1].
        let f = Bernstein::new(2, &[1, 2], vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]).unwrap();
        assert_eq!(f.face(0, 0).coeffs(), &[0.0, 2.0, 4.0]);
        assert_eq!(f.face(0, 1).coeffs(), &[1.0, 3.0, 5.0]);
        assert_eq!(f.face(1, 1).coeffs(), &[4.0, 5.0]);
        assert_eq!(f.face(1, 1).degree(), [1, 0, 0]);
    }

    #[test]
    fn restrict_keeps_the_order_of_remaining_axes() {
        let f = Bernstein::interpolate(3, &[1, 2, 3], |x| x[0] + x[1] * x[1] + x[2].powi(3)).unwrap();
        let r = f.restrict(1, 0.5);
        assert_eq!(r.degree(), [1, 3, 0]);
        assert!((r.eval(&[0.2, 0.6]) - (0.2 + 0.25 + 0.216)).abs() < 1e-14);
    }

    #[test]
    fn is_zero_compares_every_coefficient_with_the_tolerance() {
        let f = Bernstein::new(1, &[2], vec![1e-13, -1e-13, 0.0]).unwrap();
        assert!(f.is_zero(1e-12));
        assert!(!f.is_zero(1e-14));
    }

    #[test]
    fn eval_1d_handles_empty_and_constant_slices() {
        assert_eq!(eval_1d(&[], 0.3), 0.0);
        assert_eq!(eval_1d(&[4.0], 0.3), 4.0);
        assert!((eval_1d(&[0.0, 1.0], 0.3) - 0.3).abs() < 1e-16);
    }

    #[test]
    fn eval_1d_above_max_degree_uses_heap_scratch() {
        // Degree 39: Bernstein coefficients of x are i/39.
        let c: Vec<f64> = (0..40).map(|i| i as f64 / 39.0).collect();
        assert!((eval_1d(&c, 0.7) - 0.7).abs() < 1e-14);
        let (v, d) = eval_1d_with_derivative(&c, 0.3);
        assert!((v - 0.3).abs() < 1e-14 && (d - 1.0).abs() < 1e-12);
    }

    #[test]
    fn roots_above_max_degree_are_found() {
        let roots: Vec<f64> = (1..=5).map(|i| i as f64 / 6.0).collect();
        // Degree-elevate to 36 by multiplying with the constant-one polynomial of degree 31.
        let mut c = from_roots(&roots);
        let m = c.len() - 1;
        let n = 31;
        let mut elevated = vec![0.0; m + n + 1];
        for (i, &ci) in c.iter().enumerate() {
            for j in 0..=n {
                elevated[i + j] += binomial(m, i) * binomial(n, j) / binomial(m + n, i + j) * ci;
            }
        }
        c = elevated;
        assert_eq!(c.len(), 37);
        assert_roots(&c, &roots, 1e-12);
    }

    proptest! {
        #[test]
        fn horner_and_de_casteljau_agree_on_value_and_derivative(
            c in proptest::collection::vec(-1.0f64..1.0, 2..=INLINE),
            t in 0.0f64..=1.0,
        ) {
            let (v, d) = horner_with_derivative(&c, t);
            let (v_ref, d_ref) = de_casteljau_with_derivative(&c, t);
            let p = c.len() as f64;
            prop_assert!((v - v_ref).abs() < 1e-14 * p);
            prop_assert!((d - d_ref).abs() < 1e-13 * p * p);
            prop_assert!((v_ref - eval_1d(&c, t)).abs() < 1e-15 * p);
        }
    }

    // ---- roots --------------------------------------------------------------------

    #[test]
    fn roots_of_a_linear_polynomial() {
        assert_roots(&[-0.3, 0.7], &[0.3], 1e-15);
        assert_roots(&[-0.5, 0.5], &[0.5], 0.0);
    }

    #[test]
    fn roots_of_well_separated_products_are_found_to_full_precision() {
        let cases: &[&[f64]] = &[
            &[0.5],
            &[0.1, 0.7],
            &[0.2, 0.4, 0.9],
            &[0.05, 0.3, 0.55, 0.8, 0.95],
            &[0.25, 0.5, 0.75],
            &[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9],
        ];
        for roots in cases {
            assert_roots(&from_roots(roots), roots, 1e-12);
            let negated: Vec<f64> = from_roots(roots).iter().map(|c| -3.0 * c).collect();
            assert_roots(&negated, roots, 1e-12);
        }
    }

    #[test]
    fn no_roots_for_a_polynomial_of_one_sign() {
        assert_roots(&[1.0, -0.2, 1.0], &[], 0.0); // min 0.4 at 1/2
        assert_roots(&[3.0], &[], 0.0);
        // (x − 0.5)² + 1e-6: complex pair close to the real axis.
        let c: Vec<f64> = from_roots(&[0.5, 0.5]).iter().map(|c| c + 1e-6).collect();
        assert_roots(&c, &[], 0.0);
    }

    #[test]
    fn zero_polynomial_is_reported_as_identically_zero() {
        assert_eq!(roots_of(&[0.0, 0.0, 0.0]), (vec![], RootsOutcome::IdenticallyZero));
        assert_eq!(roots_of(&[]), (vec![], RootsOutcome::IdenticallyZero));
        assert_eq!(roots_of(&[-0.0]), (vec![], RootsOutcome::IdenticallyZero));
    }

    #[test]
    fn non_finite_coefficients_give_no_roots() {
        assert_eq!(roots_of(&[f64::NAN, 1.0]), (vec![], RootsOutcome::Roots));
        assert_eq!(roots_of(&[f64::INFINITY, -1.0]), (vec![], RootsOutcome::Roots));
    }

    #[test]
    fn roots_at_the_end_points_are_exact() {
        assert_roots(&[0.0, 1.0], &[0.0], 0.0);
        assert_roots(&[1.0, 0.0], &[1.0], 0.0);
        assert_roots(&from_roots(&[0.0, 1.0]), &[0.0, 1.0], 0.0);
        assert_roots(&from_roots(&[0.0, 0.4, 1.0]), &[0.0, 0.4, 1.0], 1e-15);
        assert_roots(&from_roots(&[0.0, 0.0]), &[0.0], 0.0); // x², tangent at 0
        assert_roots(&from_roots(&[1.0, 1.0, 1.0]), &[1.0], 0.0);
        assert_roots(&[0.0, 0.0, 0.0, 1.0], &[0.0], 0.0); // x³
    }

    #[test]
    fn roots_at_subdivision_points_are_reported_once() {
        assert_roots(&from_roots(&[0.25, 0.5, 0.75]), &[0.25, 0.5, 0.75], 1e-15);
        assert_roots(&from_roots(&[0.125, 0.5, 0.625]), &[0.125, 0.5, 0.625], 1e-15);
    }

    #[test]
    fn double_root_is_reported_once() {
        for r in [0.3, 0.5, 0.123456, 0.9, 1e-3, 0.999] {
            assert_roots(&from_roots(&[r, r]), &[r], 1e-9);
            let negated: Vec<f64> = from_roots(&[0.05, r, r]).iter().map(|c| -c).collect();
            let mut expected = [0.05, r];
            expected.sort_by(f64::total_cmp);
            assert_roots(&negated, &expected, 1e-9);
        }
        // A tangency next to simple roots.
        assert_roots(&from_roots(&[0.1, 0.3, 0.3, 0.8]), &[0.1, 0.3, 0.8], 1e-9);
    }

    #[test]
    fn tangency_missed_by_round_off_is_still_reported() {
        // (x − 0.3)² lifted by much less than the noise level: still one touching root.
        let c: Vec<f64> = from_roots(&[0.3, 0.3]).iter().map(|c| c + 1e-17).collect();
        assert_roots(&c, &[0.3], 1e-7);
        let c: Vec<f64> = from_roots(&[0.3, 0.3]).iter().map(|c| c - 1e-17).collect();
        assert_roots(&c, &[0.3], 1e-7);
    }

    #[test]
    fn triple_root_is_reported_once() {
        let (found, _) = roots_of(&from_roots(&[0.4, 0.4, 0.4]));
        assert_eq!(found.len(), 1);
        assert!((found[0] - 0.4).abs() < 1e-4);
    }

    #[test]
    fn close_simple_roots_are_separated_down_to_the_noise_level() {
        for gap in [1e-3, 1e-4, 1e-5, 1e-6] {
            let roots = [0.2, 0.5, 0.5 + gap, 0.9];
            // First-order conditioning: round-off ε over |f'| ≈ gap · 0.3 · 0.4.
            let tol = 1e-12 + 1e-15 / (gap * 0.1);
            assert_roots(&from_roots(&roots), &roots, tol);
        }
    }

    #[test]
    fn clusters_below_the_noise_level_are_handled_sanely() {
        for gap in [1e-8, 1e-10, 1e-12, 1e-14] {
            for base in [0.5, 0.3, 1e-3] {
                let roots = [base, base + gap];
                let (found, _) = roots_of(&from_roots(&roots));
                assert!(!found.is_empty() && found.len() <= 2, "gap {gap}: {found:?}");
                assert!(found.iter().all(|r| (r - base).abs() < 1e-6), "gap {gap}: {found:?}");
            }
        }
    }

    #[test]
    fn polynomial_within_noise_of_zero_at_an_end_reports_that_end() {
        assert_roots(&[1e-20, 1.0], &[0.0], 1e-15);
        assert_roots(&[1.0, 0.5, -1e-19], &[1.0], 1e-15);
    }

    #[test]
    fn tiny_and_huge_coefficients_are_scaled() {
        let c: Vec<f64> = from_roots(&[0.2, 0.6]).iter().map(|c| c * 1e-300).collect();
        assert_roots(&c, &[0.2, 0.6], 1e-14);
        let c: Vec<f64> = from_roots(&[0.2, 0.6]).iter().map(|c| c * 1e300).collect();
        assert_roots(&c, &[0.2, 0.6], 1e-14);
    }

    #[test]
    fn roots_are_appended_after_existing_entries() {
        let mut out = vec![7.0];
        assert_eq!(roots_1d(&[-0.5, 0.5], &mut out), RootsOutcome::Roots);
        assert_eq!(out, vec![7.0, 0.5]);
    }

    /// Sorted roots in (0,1) with gaps ≥ 0.05 from each other.
    fn arb_separated_roots() -> impl Strategy<Value = Vec<f64>> {
        proptest::collection::vec(0.02f64..0.98, 0..7).prop_filter_map("gaps", |mut r| {
            r.sort_by(f64::total_cmp);
            r.windows(2).all(|w| w[1] - w[0] >= 0.05).then_some(r)
        })
    }

    proptest! {
        #[test]
        fn random_products_of_linear_factors_have_their_roots_found(
            roots in arb_separated_roots(),
            scale in prop_oneof![Just(1.0), Just(-1.0), Just(1e-8), Just(-3e5)],
        ) {
            let c: Vec<f64> = from_roots(&roots).iter().map(|c| c * scale).collect();
            let (found, outcome) = roots_of(&c);
            prop_assert_eq!(outcome, RootsOutcome::Roots);
            prop_assert_eq!(found.len(), roots.len(), "found {:?} expected {:?}", &found, &roots);
            for (f, r) in found.iter().zip(&roots) {
                let deriv: f64 = roots.iter().filter(|&s| s != r).map(|s| (r - s).abs()).product();
                let tol = 1e-13 + 1e-15 / deriv;
                prop_assert!((f - r).abs() <= tol, "found {:?} expected {:?}", &found, &roots);
            }
        }

        #[test]
        fn random_products_with_a_double_root_report_it_once(
            roots in arb_separated_roots().prop_filter("non-empty", |r| !r.is_empty()),
            pick in 0usize..8,
        ) {
            let double = roots[pick % roots.len()];
            let mut with_double = roots.clone();
            with_double.push(double);
            let (found, _) = roots_of(&from_roots(&with_double));
            prop_assert_eq!(found.len(), roots.len(), "found {:?} expected {:?}", &found, &roots);
            for (f, r) in found.iter().zip(&roots) {
                prop_assert!((f - r).abs() <= 1e-6, "found {:?} expected {:?}", &found, &roots);
            }
        }

        #[test]
        fn arbitrary_coefficients_give_sorted_roots_at_every_sign_change(
            c in proptest::collection::vec(
                prop_oneof![-1.0f64..1.0, Just(0.0), -1e-300f64..1e-300, -1e300f64..1e300],
                1..24,
            ),
        ) {
            let (found, _) = roots_of(&c);
            prop_assert!(found.windows(2).all(|w| w[0] <= w[1]));
            prop_assert!(found.iter().all(|r| (0.0..=1.0).contains(r)));
            // Every clear sign change between samples has a root between them.
            let scale = c.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let noise = 1e-12 * scale;
            let n = 200;
            let samples: Vec<f64> = (0..=n).map(|i| eval_1d(&c, i as f64 / n as f64)).collect();
            for i in 0..n {
                let (a, b) = (samples[i], samples[i + 1]);
                if a.abs() > noise && b.abs() > noise && (a < 0.0) != (b < 0.0) {
                    let (lo, hi) = (i as f64 / n as f64, (i + 1) as f64 / n as f64);
                    prop_assert!(found.iter().any(|&r| r >= lo && r <= hi),
                        "sign change in [{lo}, {hi}] missed: {:?}", &found);
                }
            }
        }
    }
}
