//! The [`LevelSet`] trait: an implicit description of a body.
//!
//! Sign convention (the paper's, docs/model.md (M21)): `f > 0` inside the body (the physical
//! domain Ω₀), `f < 0` outside, and the boundary Γ is `{f = 0}`. deal.II and ngsxfem use
//! the opposite sign; convert at their boundary, never here.

use crate::GeometryError;
use immergrow_quadrature::bernstein::Bernstein;

/// An implicitly defined body in `D` dimensions: positive inside, negative outside.
///
/// Coordinates are in the user's length unit; a signed *distance* has the same unit and a
/// unit gradient, but a level set need not be a distance (see [`crate::Ellipsoid`]).
pub trait LevelSet<const D: usize>: Send + Sync {
    /// The level-set value at the physical point `x`.
    fn value(&self, x: [f64; D]) -> f64;

    /// The gradient ∇f at `x` (points into the body, since f grows inwards). Where f is
    /// not differentiable (a sphere's centre, a CSG crease) any one-sided gradient is
    /// returned.
    fn gradient(&self, x: [f64; D]) -> [f64; D];

    /// The restriction of the level set to the box `[lo, hi]` as a tensor-product
    /// polynomial in Bernstein form on the box's local coordinates `[0, 1]^D`.
    ///
    /// The default interpolates the level set at the Chebyshev–Lobatto nodes of degree
    /// `degree` per axis (the *geometry order*; [`interpolate_on_box`]); discrete level
    /// sets override it with their exact cell polynomial.
    fn restrict(&self, lo: [f64; D], hi: [f64; D], degree: usize) -> Result<Bernstein, GeometryError> {
        interpolate_on_box(|x| self.value(x), lo, hi, degree)
    }
}

/// Interpolates `f` at the tensor Chebyshev–Lobatto nodes of degree `degree` per axis of
/// the box `[lo, hi]` (nodes (1 − cos(iπ/p))/2 of the local coordinates, box corners and
/// faces included) and returns the Bernstein form on the box's local coordinates
/// ([`Bernstein::interpolate_chebyshev`]).
///
/// Stable at every degree up to [`immergrow_quadrature::bernstein::MAX_DEGREE`]: for an
/// f analytic near the box the error falls geometrically with the degree down to a few
/// units of round-off of f's values (docs/geometry.md has the measured table), where
/// equispaced interpolation stalls at ~1e-9 by degree 31 or diverges. Degrees 1 and 2 use
/// the equispaced nodes (they coincide) and arithmetic. Values of f at nodes on a face are
/// taken at that face's exact coordinate, so a zero set on a grid plane gives a face of
/// exactly zero coefficients.
pub fn interpolate_on_box<const D: usize>(
    f: impl Fn([f64; D]) -> f64,
    lo: [f64; D],
    hi: [f64; D],
    degree: usize,
) -> Result<Bernstein, GeometryError> {
    if degree == 0 {
        return Err(GeometryError::InvalidParameter {
            name: "degree",
            reason: "the geometry order must be at least 1".into(),
        });
    }
    let poly = Bernstein::interpolate_chebyshev(D, &[degree; D], |xi| f(local_to_physical(xi, lo, hi)))?;
    Ok(poly)
}

/// Maps local box coordinates `xi ∈ [0, 1]^D` to the physical box `[lo, hi]`:
/// `lo + xi (hi − lo)`, exactly `hi` at `xi = 1`.
pub fn local_to_physical<const D: usize>(xi: &[f64], lo: [f64; D], hi: [f64; D]) -> [f64; D] {
    std::array::from_fn(|a| {
        if xi[a] == 1.0 {
            hi[a]
        } else {
            lo[a] + xi[a] * (hi[a] - lo[a])
        }
    })
}

impl<const D: usize, T: LevelSet<D> + ?Sized> LevelSet<D> for Box<T> {
    fn value(&self, x: [f64; D]) -> f64 {
        (**self).value(x)
    }
    fn gradient(&self, x: [f64; D]) -> [f64; D] {
        (**self).gradient(x)
    }
    fn restrict(&self, lo: [f64; D], hi: [f64; D], degree: usize) -> Result<Bernstein, GeometryError> {
        (**self).restrict(lo, hi, degree)
    }
}

impl<const D: usize, T: LevelSet<D> + ?Sized> LevelSet<D> for std::sync::Arc<T> {
    fn value(&self, x: [f64; D]) -> f64 {
        (**self).value(x)
    }
    fn gradient(&self, x: [f64; D]) -> [f64; D] {
        (**self).gradient(x)
    }
    fn restrict(&self, lo: [f64; D], hi: [f64; D], degree: usize) -> Result<Bernstein, GeometryError> {
        (**self).restrict(lo, hi, degree)
    }
}

impl<const D: usize, T: LevelSet<D> + ?Sized> LevelSet<D> for &T {
    fn value(&self, x: [f64; D]) -> f64 {
        (**self).value(x)
    }
    fn gradient(&self, x: [f64; D]) -> [f64; D] {
        (**self).gradient(x)
    }
    fn restrict(&self, lo: [f64; D], hi: [f64; D], degree: usize) -> Result<Bernstein, GeometryError> {
        (**self).restrict(lo, hi, degree)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Sphere;
    use immergrow_quadrature::bernstein::{CHEBYSHEV_CHOP, MAX_DEGREE};
    use std::f64::consts::PI;

    /// γ_n = n ε / (1 − n ε): the round-off factor of n floating-point operations.
    fn gamma(n: usize) -> f64 {
        let u = n as f64 * f64::EPSILON / 2.0;
        u / (1.0 - u)
    }

    /// The Lebesgue constant of interpolation at the p + 1 Chebyshev–Lobatto points is at
    /// most (2/π) ln(p + 1) + 1 (Chebyshev points of the second kind).
    fn lebesgue(p: usize) -> f64 {
        2.0 / PI * ((p + 1) as f64).ln() + 1.0
    }

    /// A Runge-type level set on the line: f(x) = 1/(1 + x²/4) − 9/10, the body |x| < 2/3.
    /// Analytic on [−1, 1] with poles at ±2i, on the Bernstein ellipse E_ρ* of [−1, 1] with
    /// ρ* = 2 + √5 ≈ 4.24.
    struct Runge;

    impl LevelSet<1> for Runge {
        fn value(&self, x: [f64; 1]) -> f64 {
            1.0 / (1.0 + 0.25 * x[0] * x[0]) - 0.9
        }
        fn gradient(&self, x: [f64; 1]) -> [f64; 1] {
            [-0.5 * x[0] / (1.0 + 0.25 * x[0] * x[0]).powi(2)]
        }
    }

    /// max |p(ξ) − f(x(ξ))| over 401 points of [lo, hi], and max |c| of p.
    fn line_error(poly: &Bernstein, f: &impl LevelSet<1>, lo: f64, hi: f64) -> (f64, f64) {
        let err = (0..=400)
            .map(|i| {
                let xi = i as f64 / 400.0;
                (poly.eval(&[xi]) - f.value([lo + xi * (hi - lo)])).abs()
            })
            .fold(0.0, f64::max);
        (err, poly.coeffs().iter().fold(0.0f64, |m, c| m.max(c.abs())))
    }

    #[test]
    fn restriction_of_an_analytic_function_meets_the_chebyshev_error_bound_at_every_degree() {
        // Theory (Trefethen, Approximation Theory and Approximation Practice, Thms 8.1, 8.2):
        // if f is analytic in the open Bernstein ellipse E_ρ of [−1, 1] and |f| ≤ M there,
        // its Chebyshev coefficients are at most 2 M ρ^−k and the interpolant at the p + 1
        // Chebyshev–Lobatto points errs by at most 4 M ρ^−p/(ρ − 1). Take ρ = 4 < ρ* and M the
        // maximum of |f| on ∂E_ρ (maximum principle), sampled densely, with a margin of 1 %
        // (|f| varies by less between samples this close). On top, the construction's
        // round-off and truncation, term by term, with V = max|v| ≤ 1:
        // - the values' rounding δ_f ≤ 8 ε (a few operations, |f'| ≤ 1/4 times the rounding
        //   of the node), amplified by the Lebesgue constant Λ_p;
        // - the cosine transform: each coefficient off by ≤ 2 γ_{p+2} V, p + 1 of them;
        // - the dropped modes: at most p + 1, each ≤ CHEBYSHEV_CHOP · V (in 1-D no mode's
        //   Bernstein coefficients reach 1/(8 (p + 1) ε), so none is dropped for its size);
        // - the conversion to Bernstein form: γ_{2(p+1)} Σ_k A_k |a_k| with A_k ≤ 2^k the
        //   largest Bernstein coefficient of T_k(2x − 1) (checked below) and |a_k| ≤
        //   2 M ρ^−k + 2 (δ_f + γ_{p+2} V);
        // - evaluating the result, γ_{3(p+1)} max|c|, and the reference value, δ_f.
        // The bound falls geometrically to ~5e-13 at p = 31. Equispaced interpolation
        // (Lebesgue constant ~2^p/(e p ln p) ≈ 7e6 at p = 31) amplifies the values' rounding
        // beyond it from p ≈ 17 on.
        let rho: f64 = 4.0;
        let m_bound = 1.01
            * (0..20_000)
                .map(|k| {
                    let t = 2.0 * PI * k as f64 / 20_000.0;
                    // z = (ρ e^{it} + e^{−it}/ρ)/2; f(z) = 1/(1 + z²/4) − 9/10.
                    let (re, im) = (0.5 * (rho + 1.0 / rho) * t.cos(), 0.5 * (rho - 1.0 / rho) * t.sin());
                    let (w_re, w_im) = (1.0 + 0.25 * (re * re - im * im), 0.5 * re * im);
                    let norm = w_re * w_re + w_im * w_im;
                    (w_re / norm - 0.9).hypot(-w_im / norm)
                })
                .fold(0.0, f64::max);
        let delta_f = 8.0 * f64::EPSILON;
        for p in 1..=MAX_DEGREE {
            // A_k ≤ 2^k: the degree-k coefficients (−1)^(k−j) C(2k, 2j)/C(k, j) bound those of
            // any higher degree (degree elevation averages).
            let binomial = |n: usize, k: usize| (0..k).fold(1.0, |b, i| b * (n - i) as f64 / (i + 1) as f64);
            for k in 0..=p {
                let a_k = (0..=k)
                    .map(|j| binomial(2 * k, 2 * j) / binomial(k, j))
                    .fold(0.0, f64::max);
                assert!(a_k <= 2f64.powi(k as i32), "A_{k} = {a_k}");
            }
            let poly = Runge.restrict([-1.0], [1.0], p).unwrap();
            let (err, c_max) = line_error(&poly, &Runge, -1.0, 1.0);
            let n = (p + 1) as f64;
            let truncation = 4.0 * m_bound * rho.powi(-(p as i32)) / (rho - 1.0);
            let noise = 2.0 * (delta_f + gamma(p + 2));
            let conversion: f64 = (0..=p)
                .map(|k| 2f64.powi(k as i32) * (2.0 * m_bound * rho.powi(-(k as i32)) + noise))
                .sum::<f64>()
                * gamma(2 * (p + 1));
            let round_off = lebesgue(p) * delta_f
                + n * 2.0 * gamma(p + 2)
                + n * CHEBYSHEV_CHOP
                + conversion
                + gamma(3 * (p + 1)) * c_max
                + delta_f;
            assert!(
                err <= truncation + round_off,
                "p = {p}: error {err:e} above the bound {:e} (truncation {truncation:e}, round-off {round_off:e})",
                truncation + round_off
            );
        }
    }

    #[test]
    fn restriction_of_a_quadratic_is_the_quadratic_at_every_degree() {
        // The ellipsoid's level set is quadratic: its interpolant of any degree p ≥ 2 is the
        // quadratic itself, whose Bernstein coefficients of degree p are those of degree 2
        // elevated (exact averages). The construction must give them to round-off: its
        // Chebyshev modes beyond degree 2 are round-off of the values (dropped), and the three
        // kept per axis convert with coefficients ≤ 3 (A_2 = 3): error ≤ a few tens of ε
        // times the scale. Solving for the Bernstein coefficients at equispaced (or any)
        // nodes instead interpolates the values' rounding: the coefficients carry noise
        // amplified ~2^p per axis (measured 1e-3 relative at p = 14, 1e18 at p = 31, against
        // 1e-12 at p = 8).
        let ellipsoid = crate::Ellipsoid::new([0.0; 3], [1.0, 0.7, 0.5]).unwrap();
        let (lo, hi) = ([0.44, 0.325, 0.04], [0.84, 0.725, 0.44]);
        let quadratic = ellipsoid.restrict(lo, hi, 2).unwrap();
        let scale = quadratic.coeffs().iter().fold(0.0f64, |m, c| m.max(c.abs()));
        for p in [3, 8, 16, 24, MAX_DEGREE] {
            let poly = ellipsoid.restrict(lo, hi, p).unwrap();
            let elevated = elevate(&quadratic, p);
            let noise = poly
                .coeffs()
                .iter()
                .zip(elevated.coeffs())
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(
                noise <= 64.0 * f64::EPSILON * scale,
                "p = {p}: coefficients off by {noise:e}"
            );
        }
    }

    /// Degree elevation of a 3-D polynomial to degree `p` on every axis:
    /// c'_i = (i/(q+1)) c_{i−1} + (1 − i/(q+1)) c_i, one degree at a time.
    fn elevate(b: &Bernstein, p: usize) -> Bernstein {
        let mut degree = b.degree();
        let mut c = b.coeffs().to_vec();
        for axis in 0..3 {
            while degree[axis] < p {
                let q = degree[axis];
                let mut next = degree;
                next[axis] = q + 1;
                let strides = |d: [usize; 3]| [1, d[0] + 1, (d[0] + 1) * (d[1] + 1)];
                let (old, new) = (strides(degree), strides(next));
                let mut out = vec![0.0; (next[0] + 1) * (next[1] + 1) * (next[2] + 1)];
                for i2 in 0..=next[2] {
                    for i1 in 0..=next[1] {
                        for i0 in 0..=next[0] {
                            let idx = [i0, i1, i2];
                            let at = |j: usize| {
                                let mut m = idx;
                                m[axis] = j;
                                c[m[0] * old[0] + m[1] * old[1] + m[2] * old[2]]
                            };
                            let i = idx[axis];
                            let t = i as f64 / (q + 1) as f64;
                            out[idx[0] * new[0] + idx[1] * new[1] + idx[2] * new[2]] = if i == 0 {
                                at(0)
                            } else if i == q + 1 {
                                at(q)
                            } else {
                                t * at(i - 1) + (1.0 - t) * at(i)
                            };
                        }
                    }
                }
                c = out;
                degree = next;
            }
        }
        Bernstein::new(3, &[p; 3], c).unwrap()
    }

    #[test]
    fn restriction_keeps_zero_faces_exact_and_agrees_with_equispaced_nodes_up_to_degree_two() {
        // The half-space x < 0.5 on boxes with a face on x = 0.5: nodes on that face give
        // f = 0 exactly, so the face's coefficients are exactly 0 at every degree.
        let half = crate::HalfSpace::new([0.5, 0.0, 0.0], [1.0, 0.0, 0.0]).unwrap();
        for p in [1, 2, 3, 7, 31] {
            let below = half.restrict([0.3, 0.0, 0.0], [0.5, 0.1, 0.1], p).unwrap();
            let above = half.restrict([0.5, 0.0, 0.0], [0.7, 0.1, 0.1], p).unwrap();
            assert!(below.face(0, 1).coeffs().iter().all(|&c| c == 0.0), "p = {p}");
            assert!(above.face(0, 0).coeffs().iter().all(|&c| c == 0.0), "p = {p}");
        }
        // Degrees 1 and 2: the Chebyshev–Lobatto nodes are the equispaced ones, and so is the
        // arithmetic (bit for bit).
        let sphere = Sphere::new([0.1, 0.2, 0.3], 0.7).unwrap();
        let (lo, hi) = ([0.25, 0.5, 0.125], [0.5, 0.75, 0.375]);
        for p in [1, 2] {
            let equispaced =
                Bernstein::interpolate(3, &[p; 3], |xi| sphere.value(local_to_physical(xi, lo, hi))).unwrap();
            assert_eq!(sphere.restrict(lo, hi, p).unwrap(), equispaced, "p = {p}");
        }
    }
}
