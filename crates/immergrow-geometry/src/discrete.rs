//! Discrete level sets on the background grid: f_h(x) = Σᵢ Nᵢ(x) Cᵢ (docs/model.md (M22)),
//! with Nᵢ the continuous Lagrange basis (Q1–Q3 in the solver) of an [`immergrow_mesh::LagrangeSpace`].
//!
//! Coefficients come from
//! - nodal interpolation Cᵢ = φ(xᵢ) of any level set (docs/model.md (M23)): optimal, O(h^(p+1));
//! - the quasi-interpolant Cᵢ = ∫ Nᵢ g dx / ∫ Nᵢ dx over the support of Nᵢ (docs/model.md (M24)),
//!   with g the indicator (+1 inside, −1 outside) or gray values minus a threshold ((M25)).
//!   It reproduces constants, works straight from voxels, and is only first-order accurate
//!   whatever the degree (the paper's statement, confirmed by `levelset_convergence`).

use crate::image::VoxelImage;
use crate::{GeometryError, LevelSet};
use immergrow_mesh::LagrangeSpace;
use immergrow_quadrature::bernstein::Bernstein;
use immergrow_quadrature::gauss::gauss_legendre;
use rayon::prelude::*;

/// A level set given by its coefficients on a Lagrange space of the background grid.
#[derive(Debug, Clone)]
pub struct DiscreteLevelSet<const D: usize> {
    space: LagrangeSpace<D>,
    coeffs: Vec<f64>,
}

/// Tensor Gauss points (local coordinates) and weights (summing to 1) on the unit cell.
fn tensor_gauss<const D: usize>(order: usize) -> Vec<([f64; D], f64)> {
    let rule = gauss_legendre(order);
    let n = rule.nodes.len();
    let total = n.pow(D as u32);
    (0..total)
        .map(|mut flat| {
            let mut xi = [0.0; D];
            let mut w = 1.0;
            for x in xi.iter_mut() {
                let i = flat % n;
                flat /= n;
                *x = rule.nodes[i];
                w *= rule.weights[i];
            }
            (xi, w)
        })
        .collect()
}

impl<const D: usize> DiscreteLevelSet<D> {
    /// Wraps given coefficients, one per node of `space`.
    pub fn from_coefficients(space: LagrangeSpace<D>, coeffs: Vec<f64>) -> Result<Self, GeometryError> {
        if coeffs.len() != space.n_nodes() {
            return Err(GeometryError::CoefficientCount {
                expected: space.n_nodes(),
                actual: coeffs.len(),
            });
        }
        if let Some(i) = coeffs.iter().position(|c| !c.is_finite()) {
            return Err(GeometryError::InvalidParameter {
                name: "coefficients",
                reason: format!("coefficient {i} is {}", coeffs[i]),
            });
        }
        Ok(Self { space, coeffs })
    }

    /// Nodal interpolation Cᵢ = φ(xᵢ) (docs/model.md (M23)).
    pub fn interpolate(space: LagrangeSpace<D>, level_set: &impl LevelSet<D>) -> Self {
        let coeffs = (0..space.n_nodes())
            .into_par_iter()
            .map(|i| level_set.value(space.node_coords(i)))
            .collect();
        Self { space, coeffs }
    }

    /// The quasi-interpolant of docs/model.md (M24), Cᵢ = ∫ Nᵢ g dx / ∫ Nᵢ dx over the support of Nᵢ,
    /// with both integrals taken by the tensor Gauss rule of `order` points per axis on
    /// every cell. `g` is evaluated once per Gauss point. Reproduces constants exactly.
    pub fn average(
        space: LagrangeSpace<D>,
        g: impl Fn([f64; D]) -> f64 + Sync,
        order: usize,
    ) -> Result<Self, GeometryError> {
        if order == 0 {
            return Err(GeometryError::InvalidParameter {
                name: "order",
                reason: "the averaging rule needs at least one Gauss point per axis".into(),
            });
        }
        let rule = tensor_gauss::<D>(order);
        let n_local = space.basis().n_local();
        // Per-cell contributions (numerator, denominator) in local node order, then a
        // sequential scatter: deterministic whatever the thread count.
        let local: Vec<(f64, f64)> = (0..space.grid().n_cells())
            .into_par_iter()
            .flat_map_iter(|cell| {
                let mut sums = vec![(0.0, 0.0); n_local];
                let mut n = vec![0.0; n_local];
                for (xi, w) in &rule {
                    space.basis().values(*xi, &mut n);
                    let gv = g(space.grid().to_physical(cell, *xi));
                    for (s, na) in sums.iter_mut().zip(&n) {
                        s.0 += w * na * gv;
                        s.1 += w * na;
                    }
                }
                sums
            })
            .collect();
        let mut num = vec![0.0; space.n_nodes()];
        let mut den = vec![0.0; space.n_nodes()];
        let mut nodes = vec![0; n_local];
        for cell in 0..space.grid().n_cells() {
            space.cell_nodes(cell, &mut nodes);
            for (a, &node) in nodes.iter().enumerate() {
                let (sn, sd) = local[cell * n_local + a];
                num[node] += sn;
                den[node] += sd;
            }
        }
        // Every node's support has positive measure and the equispaced Lagrange bases up to
        // degree 7 have positive integrals (the Newton–Cotes weights: 1/2 for Q1; 1/6, 2/3
        // for Q2; 1/8, 3/8 for Q3), so den > 0 there; from degree 8 on some are negative.
        if let Some(node) = den.iter().position(|d| d.is_nan() || *d <= 0.0) {
            return Err(GeometryError::InvalidParameter {
                name: "degree",
                reason: format!(
                    "the average of (M24) divides by the integral of each basis function, and node {node}'s is {}                      (degree {}: equispaced Lagrange bases from degree 8 on have negative integrals)",
                    den[node],
                    space.degree()
                ),
            });
        }
        let coeffs = num.iter().zip(&den).map(|(a, b)| a / b).collect();
        Ok(Self { space, coeffs })
    }

    /// The average (M24) of the indicator (docs/model.md (M25)): g = +1 where `level_set` > 0, −1 elsewhere,
    /// evaluated at the Gauss points of `order` per axis.
    pub fn indicator_average(
        space: LagrangeSpace<D>,
        level_set: &impl LevelSet<D>,
        order: usize,
    ) -> Result<Self, GeometryError> {
        Self::average(space, |x| if level_set.value(x) > 0.0 { 1.0 } else { -1.0 }, order)
    }

    /// The Lagrange space the coefficients live on.
    pub fn space(&self) -> &LagrangeSpace<D> {
        &self.space
    }

    /// The coefficients Cᵢ, one per node.
    pub fn coeffs(&self) -> &[f64] {
        &self.coeffs
    }

    /// The nodal values of `cell` in the basis' local (equispaced, axis-0-fastest) order.
    fn cell_values(&self, cell: usize) -> Vec<f64> {
        self.space
            .cell_nodes_vec(cell)
            .iter()
            .map(|&i| self.coeffs[i])
            .collect()
    }

    /// The exact restriction of f_h to `cell` in Bernstein form on the cell's local
    /// coordinates (degree p per axis).
    pub fn cell_polynomial(&self, cell: usize) -> Result<Bernstein, GeometryError> {
        let p = self.space.degree();
        Ok(Bernstein::from_equispaced_values(D, &[p; D], &self.cell_values(cell))?)
    }
}

impl DiscreteLevelSet<3> {
    /// The average (docs/model.md (M24)) of a gray-scale image: g = I(x) − threshold ((M25)), I trilinearly interpolated
    /// at the Gauss points; outside the image I is taken as the image's minimum (the
    /// background). The body is where the gray value exceeds `threshold`.
    pub fn image_average(
        space: LagrangeSpace<3>,
        image: &VoxelImage,
        threshold: f64,
        order: usize,
    ) -> Result<Self, GeometryError> {
        if !threshold.is_finite() {
            return Err(GeometryError::InvalidParameter {
                name: "threshold",
                reason: format!("{threshold} is not finite"),
            });
        }
        let background = image.data().iter().cloned().fold(f32::INFINITY, f32::min) as f64;
        Self::average(space, |x| image.sample(x).unwrap_or(background) - threshold, order)
    }
}

impl<const D: usize> LevelSet<D> for DiscreteLevelSet<D> {
    /// f_h(x). Points within the grid's locate tolerance (1e-12 of the extent) outside the
    /// box are clamped onto it; points farther out lie outside the body by definition and
    /// get a negative value: the smallest coefficient, or −f64::MIN_POSITIVE if all are
    /// positive. Finite whatever x is (NaN input gives that negative value too).
    fn value(&self, x: [f64; D]) -> f64 {
        let Some((cell, xi)) = self.space.grid().locate(x) else {
            return self
                .coeffs
                .iter()
                .cloned()
                .fold(f64::INFINITY, f64::min)
                .min(-f64::MIN_POSITIVE);
        };
        let nodes = self.space.cell_nodes_vec(cell);
        let mut n = vec![0.0; nodes.len()];
        self.space.basis().values(xi, &mut n);
        nodes.iter().zip(&n).map(|(&i, na)| self.coeffs[i] * na).sum()
    }

    /// ∇f_h(x) in physical coordinates (reference gradient divided by the cell size).
    fn gradient(&self, x: [f64; D]) -> [f64; D] {
        let Some((cell, xi)) = self.space.grid().locate(x) else {
            return [0.0; D];
        };
        let nodes = self.space.cell_nodes_vec(cell);
        let mut g = vec![[0.0; D]; nodes.len()];
        self.space.basis().gradients(xi, &mut g);
        let h = self.space.grid().cell_size();
        std::array::from_fn(|k| nodes.iter().zip(&g).map(|(&i, ga)| self.coeffs[i] * ga[k]).sum::<f64>() / h[k])
    }

    /// Exact when `[lo, hi]` lies in one cell (the cell polynomial, reparametrised to the
    /// box); otherwise interpolation of degree `degree` (f_h is only piecewise polynomial).
    fn restrict(&self, lo: [f64; D], hi: [f64; D], degree: usize) -> Result<Bernstein, GeometryError> {
        let centre: [f64; D] = std::array::from_fn(|a| 0.5 * (lo[a] + hi[a]));
        if let Some((cell, _)) = self.space.grid().locate(centre) {
            let (clo, chi) = self.space.grid().cell_box(cell);
            let tol = 1e-12 * (0..D).map(|a| chi[a] - clo[a]).fold(0.0, f64::max);
            if (0..D).all(|a| lo[a] >= clo[a] - tol && hi[a] <= chi[a] + tol) {
                let poly = self.cell_polynomial(cell)?;
                let same = (0..D).all(|a| (lo[a] - clo[a]).abs() <= tol && (hi[a] - chi[a]).abs() <= tol);
                if same {
                    return Ok(poly);
                }
                let to_local = |x: [f64; D]| -> Vec<f64> {
                    (0..D)
                        .map(|a| ((x[a] - clo[a]) / (chi[a] - clo[a])).clamp(0.0, 1.0))
                        .collect()
                };
                return Ok(poly.sub_box(&to_local(lo), &to_local(hi)));
            }
        }
        crate::levelset::interpolate_on_box(|x| self.value(x), lo, hi, degree)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Sphere;
    use immergrow_mesh::Grid;
    use proptest::prelude::*;

    fn space(degree: usize, n: usize) -> LagrangeSpace<3> {
        LagrangeSpace::new(
            Grid::new([-0.5, 0.0, 0.25], [1.0, 1.2, 1.0], [n, n + 1, n + 2]).unwrap(),
            degree,
        )
        .unwrap()
    }

    /// A polynomial of degree ≤ p in each variable (so in the Q_p space).
    fn tensor_polynomial(p: usize, x: [f64; 3]) -> f64 {
        let q = |t: f64, a: f64, b: f64| if p == 1 { a + b * t } else { a + b * t - 0.7 * t * t };
        q(x[0], 0.3, -1.1) * q(x[1], -0.4, 0.8) * q(x[2], 1.2, 0.5) + 0.25
    }

    struct Poly(usize);
    impl LevelSet<3> for Poly {
        fn value(&self, x: [f64; 3]) -> f64 {
            tensor_polynomial(self.0, x)
        }
        fn gradient(&self, _x: [f64; 3]) -> [f64; 3] {
            unreachable!("not used by nodal interpolation")
        }
    }

    proptest! {
        #[test]
        fn nodal_interpolation_is_exact_in_the_space(x in prop::array::uniform3(0.0..1.0f64), p in 1usize..=2) {
            let s = space(p, 3);
            let f_h = DiscreteLevelSet::interpolate(s.clone(), &Poly(p));
            let y = [-0.5 + 1.5 * x[0], 1.2 * x[1], 0.25 + 0.75 * x[2]];
            let exact = tensor_polynomial(p, y);
            prop_assert!((f_h.value(y) - exact).abs() < 1e-13 * (1.0 + exact.abs()));
        }

        #[test]
        fn cell_polynomial_agrees_with_point_evaluation(xi in prop::array::uniform3(0.0..1.0f64), p in 1usize..=2) {
            let s = space(p, 3);
            let f_h = DiscreteLevelSet::interpolate(s.clone(), &Sphere::new([0.2, 0.5, 0.4], 0.6).unwrap());
            for cell in [0, 7, s.grid().n_cells() - 1] {
                let poly = f_h.cell_polynomial(cell).unwrap();
                let x = s.grid().to_physical(cell, xi);
                prop_assert!((poly.eval(&xi) - f_h.value(x)).abs() < 1e-13);
            }
        }

        #[test]
        fn gradient_matches_finite_differences(x in prop::array::uniform3(0.05..0.95f64), p in 1usize..=2) {
            let s = space(p, 2);
            let f_h = DiscreteLevelSet::interpolate(s.clone(), &Sphere::new([0.2, 0.5, 0.4], 0.6).unwrap());
            let y = [-0.5 + 1.5 * x[0], 1.2 * x[1], 0.25 + 0.75 * x[2]];
            // Stay inside one cell so that f_h is smooth across the stencil.
            let (cell, _) = s.grid().locate(y).unwrap();
            let (lo, hi) = s.grid().cell_box(cell);
            let h = 1e-6;
            prop_assume!((0..3).all(|a| y[a] - lo[a] > 2.0 * h && hi[a] - y[a] > 2.0 * h));
            let g = f_h.gradient(y);
            for a in 0..3 {
                let (mut yp, mut ym) = (y, y);
                yp[a] += h;
                ym[a] -= h;
                let fd = (f_h.value(yp) - f_h.value(ym)) / (2.0 * h);
                prop_assert!((g[a] - fd).abs() < 1e-7, "axis {} {} {}", a, g[a], fd);
            }
        }

        #[test]
        fn restriction_to_a_sub_box_is_exact(a in prop::array::uniform3(0.0..0.5f64), b in prop::array::uniform3(0.5..1.0f64), xi in prop::array::uniform3(0.0..1.0f64)) {
            let s = space(2, 2);
            let f_h = DiscreteLevelSet::interpolate(s.clone(), &Sphere::new([0.2, 0.5, 0.4], 0.6).unwrap());
            let (clo, chi) = s.grid().cell_box(5);
            let lo: [f64; 3] = std::array::from_fn(|k| clo[k] + a[k] * (chi[k] - clo[k]));
            let hi: [f64; 3] = std::array::from_fn(|k| clo[k] + b[k] * (chi[k] - clo[k]));
            let poly = f_h.restrict(lo, hi, 1).unwrap();
            let x: [f64; 3] = std::array::from_fn(|k| lo[k] + xi[k] * (hi[k] - lo[k]));
            prop_assert!((poly.eval(&xi) - f_h.value(x)).abs() < 1e-12);
        }
    }

    #[test]
    fn nodal_q2_circle_in_two_dimensions_converges_at_third_order() {
        // Largest |f_h − φ| on the zero set of φ: sample the circle R = 0.7.
        let error = |n: usize| {
            let grid = Grid::new([-1.0; 2], [1.0; 2], [n; 2]).unwrap();
            let circle = Sphere::new([0.05, -0.02], 0.7).unwrap();
            let f_h = DiscreteLevelSet::interpolate(LagrangeSpace::new(grid, 2).unwrap(), &circle);
            (0..720)
                .map(|k| {
                    let t = k as f64 * std::f64::consts::PI / 360.0;
                    f_h.value([0.05 + 0.7 * t.cos(), -0.02 + 0.7 * t.sin()]).abs()
                })
                .fold(0.0, f64::max)
        };
        let (e1, e2) = (error(16), error(32));
        let rate = (e1 / e2).log2();
        // Interpolation error of a smooth function by Q2: O(h³).
        assert!(rate > 2.7 && rate < 3.5, "rate {rate} ({e1:e}, {e2:e})");
    }

    #[test]
    fn average_reproduces_constants() {
        for p in 1..=2 {
            for c in [-2.5, 0.0, 1.0, 7.25] {
                let f_h = DiscreteLevelSet::average(space(p, 3), |_| c, 3).unwrap();
                for &v in f_h.coeffs() {
                    assert!((v - c).abs() <= 4.0 * f64::EPSILON * c.abs(), "p={p} c={c} v={v}");
                }
            }
        }
    }

    #[test]
    fn indicator_average_is_positive_deep_inside_and_negative_far_outside() {
        let s = space(1, 8);
        let ball = Sphere::new([0.25, 0.6, 0.6], 0.3).unwrap();
        let f_h = DiscreteLevelSet::indicator_average(s.clone(), &ball, 4).unwrap();
        for (i, &c) in f_h.coeffs().iter().enumerate() {
            let x = s.node_coords(i);
            let d = ball.value(x);
            // A node whose support lies entirely on one side averages to exactly ±1.
            let h = s.grid().cell_size().iter().cloned().fold(0.0, f64::max) * 3f64.sqrt();
            if d > h {
                assert_eq!(c, 1.0);
            } else if d < -h {
                assert_eq!(c, -1.0);
            }
            assert!((-1.0..=1.0).contains(&c));
        }
    }

    #[test]
    fn image_average_recovers_a_voxelised_ball() {
        // A 64³ image of the ball R = 0.3 about (0.5, 0.5, 0.5): gray 1 inside, 0 outside,
        // thresholded at 0.5. With voxels of 1/64 and cells of 1/16 the zero set of the Q1
        // quasi-interpolant lies within O(h) of the sphere: check |f_h| changes sign
        // within one cell diagonal of the true surface along the axes.
        let image = VoxelImage::from_fn([64; 3], [1.0 / 64.0; 3], [0.5 / 64.0; 3], |x| {
            let r = ((x[0] - 0.5).powi(2) + (x[1] - 0.5).powi(2) + (x[2] - 0.5).powi(2)).sqrt();
            if r < 0.3 {
                1.0
            } else {
                0.0
            }
        })
        .unwrap();
        let s = LagrangeSpace::new(Grid::new([0.0; 3], [1.0; 3], [16; 3]).unwrap(), 1).unwrap();
        let f_h = DiscreteLevelSet::image_average(s, &image, 0.5, 3).unwrap();
        assert!(f_h.value([0.5; 3]) > 0.0);
        assert!(f_h.value([0.02, 0.02, 0.02]) < 0.0);
        let h = 1.0 / 16.0;
        for dir in [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]] {
            let at = |r: f64| f_h.value(std::array::from_fn(|a| 0.5 + r * dir[a]));
            assert!(at(0.3 - 2.0 * h) > 0.0 && at(0.3 + 2.0 * h) < 0.0, "direction {dir:?}");
        }
        assert!(DiscreteLevelSet::image_average(f_h.space().clone(), &image, f64::NAN, 3).is_err());
    }

    #[test]
    fn points_far_outside_the_grid_are_outside_the_body() {
        let s = space(1, 2);
        let f_h = DiscreteLevelSet::from_coefficients(s.clone(), vec![1.0; s.n_nodes()]).unwrap();
        for x in [[5.0, 0.5, 0.5], [f64::NAN, 0.5, 0.5], [-1.0, -1.0, -1.0]] {
            let v = f_h.value(x);
            assert!(v < 0.0 && v.is_finite(), "{x:?}: {v}");
        }
    }

    #[test]
    fn wrong_coefficient_count_is_an_error() {
        let s = space(1, 2);
        let e = DiscreteLevelSet::from_coefficients(s, vec![0.0; 3]).unwrap_err();
        assert!(matches!(e, GeometryError::CoefficientCount { actual: 3, .. }));
        assert!(DiscreteLevelSet::average(space(1, 2), |_| 1.0, 0).is_err());
    }
}
