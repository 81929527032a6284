//! Analytic level sets: signed distances of simple shapes (positive inside).
//!
//! Every constructor validates its parameters and returns
//! [`GeometryError::InvalidParameter`] naming the offending one.

use crate::{GeometryError, LevelSet};

fn invalid(name: &'static str, reason: impl Into<String>) -> GeometryError {
    GeometryError::InvalidParameter {
        name,
        reason: reason.into(),
    }
}

fn check_finite<const D: usize>(name: &'static str, v: [f64; D]) -> Result<(), GeometryError> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(invalid(name, format!("{v:?} has a non-finite component")))
    }
}

fn check_positive(name: &'static str, v: f64) -> Result<(), GeometryError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(name, format!("{v} is not a positive finite number")))
    }
}

fn sub<const D: usize>(a: [f64; D], b: [f64; D]) -> [f64; D] {
    std::array::from_fn(|i| a[i] - b[i])
}

fn dot<const D: usize>(a: [f64; D], b: [f64; D]) -> f64 {
    a.iter().zip(b.iter()).map(|(x, y)| x * y).sum()
}

fn norm<const D: usize>(a: [f64; D]) -> f64 {
    dot(a, a).sqrt()
}

/// Normalises `v`; errors (naming `name`) when it is zero or not finite.
pub(crate) fn unit<const D: usize>(name: &'static str, v: [f64; D]) -> Result<[f64; D], GeometryError> {
    check_finite(name, v)?;
    let n = norm(v);
    if n > 0.0 {
        Ok(v.map(|c| c / n))
    } else {
        Err(invalid(name, "must not be the zero vector"))
    }
}

/// Ball of radius `radius` about `center`: f(x) = R − |x − c| (docs/model.md (M26)).
/// An exact signed distance. In 2D it is a disc.
#[derive(Debug, Clone, PartialEq)]
pub struct Sphere<const D: usize> {
    center: [f64; D],
    radius: f64,
}

impl<const D: usize> Sphere<D> {
    /// A ball; `radius > 0`.
    pub fn new(center: [f64; D], radius: f64) -> Result<Self, GeometryError> {
        check_finite("center", center)?;
        check_positive("radius", radius)?;
        Ok(Self { center, radius })
    }
    /// Centre of the ball.
    pub fn center(&self) -> [f64; D] {
        self.center
    }
    /// Radius of the ball.
    pub fn radius(&self) -> f64 {
        self.radius
    }
}

impl<const D: usize> LevelSet<D> for Sphere<D> {
    fn value(&self, x: [f64; D]) -> f64 {
        self.radius - norm(sub(x, self.center))
    }
    /// −(x − c)/|x − c|; the zero vector at the centre.
    fn gradient(&self, x: [f64; D]) -> [f64; D] {
        let d = sub(x, self.center);
        let r = norm(d);
        if r > 0.0 {
            d.map(|c| -c / r)
        } else {
            [0.0; D]
        }
    }
}

/// Axis-aligned ellipsoid with semi-axes `a` about `center`:
/// f(x) = (a_min / 2) (1 − Σ ((x_i − c_i)/a_i)²).
///
/// Not a distance: it is the quadratic level set (exactly represented by a degree-2
/// polynomial, so Q2 or geometry order 2 captures it exactly), scaled so that |∇f| = 1 at
/// the ends of the shortest axis. With equal semi-axes it is (R² − |x − c|²)/(2R).
#[derive(Debug, Clone, PartialEq)]
pub struct Ellipsoid<const D: usize> {
    center: [f64; D],
    semi_axes: [f64; D],
    scale: f64,
}

impl<const D: usize> Ellipsoid<D> {
    /// An ellipsoid; every semi-axis positive.
    pub fn new(center: [f64; D], semi_axes: [f64; D]) -> Result<Self, GeometryError> {
        check_finite("center", center)?;
        for a in semi_axes {
            check_positive("semi_axes", a)?;
        }
        let a_min = semi_axes.iter().cloned().fold(f64::INFINITY, f64::min);
        Ok(Self {
            center,
            semi_axes,
            scale: 0.5 * a_min,
        })
    }
}

impl<const D: usize> LevelSet<D> for Ellipsoid<D> {
    fn value(&self, x: [f64; D]) -> f64 {
        let s: f64 = (0..D)
            .map(|i| ((x[i] - self.center[i]) / self.semi_axes[i]).powi(2))
            .sum();
        self.scale * (1.0 - s)
    }
    fn gradient(&self, x: [f64; D]) -> [f64; D] {
        std::array::from_fn(|i| -2.0 * self.scale * (x[i] - self.center[i]) / self.semi_axes[i].powi(2))
    }
}

/// Axis-aligned box `[min, max]`: the exact signed distance (positive inside).
#[derive(Debug, Clone, PartialEq)]
pub struct AxisBox<const D: usize> {
    min: [f64; D],
    max: [f64; D],
}

impl<const D: usize> AxisBox<D> {
    /// A box; `min < max` in every component.
    pub fn new(min: [f64; D], max: [f64; D]) -> Result<Self, GeometryError> {
        check_finite("min", min)?;
        check_finite("max", max)?;
        if (0..D).any(|i| min[i] >= max[i]) {
            return Err(invalid(
                "max",
                format!("{max:?} is not above min {min:?} in every component"),
            ));
        }
        Ok(Self { min, max })
    }
}

impl<const D: usize> LevelSet<D> for AxisBox<D> {
    fn value(&self, x: [f64; D]) -> f64 {
        // q_i > 0 outside the slab of axis i, by how far.
        let q: [f64; D] = std::array::from_fn(|i| (self.min[i] - x[i]).max(x[i] - self.max[i]));
        let outside = norm(q.map(|c| c.max(0.0)));
        let inside = q.iter().cloned().fold(f64::NEG_INFINITY, f64::max).min(0.0);
        -(outside + inside)
    }
    fn gradient(&self, x: [f64; D]) -> [f64; D] {
        let q: [f64; D] = std::array::from_fn(|i| (self.min[i] - x[i]).max(x[i] - self.max[i]));
        // Outward direction of each slab at x.
        let dir: [f64; D] = std::array::from_fn(|i| {
            if self.min[i] - x[i] > x[i] - self.max[i] {
                -1.0
            } else {
                1.0
            }
        });
        let pos = q.map(|c| c.max(0.0));
        let n = norm(pos);
        if n > 0.0 {
            std::array::from_fn(|i| -dir[i] * pos[i] / n)
        } else {
            let mut k = 0;
            for i in 1..D {
                if q[i] > q[k] {
                    k = i;
                }
            }
            std::array::from_fn(|i| if i == k { -dir[i] } else { 0.0 })
        }
    }
}

/// Half-space {x : (x − p)·n < 0}; `normal` n is its outward normal (normalised on
/// construction). f(x) = −(x − p)·n, an exact signed distance.
#[derive(Debug, Clone, PartialEq)]
pub struct HalfSpace<const D: usize> {
    point: [f64; D],
    normal: [f64; D],
}

impl<const D: usize> HalfSpace<D> {
    /// The half-space behind the plane through `point` with outward normal `normal`.
    pub fn new(point: [f64; D], normal: [f64; D]) -> Result<Self, GeometryError> {
        check_finite("point", point)?;
        let normal = unit("normal", normal)?;
        Ok(Self { point, normal })
    }
    /// The unit outward normal.
    pub fn normal(&self) -> [f64; D] {
        self.normal
    }
}

impl<const D: usize> LevelSet<D> for HalfSpace<D> {
    fn value(&self, x: [f64; D]) -> f64 {
        -dot(sub(x, self.point), self.normal)
    }
    fn gradient(&self, _x: [f64; D]) -> [f64; D] {
        self.normal.map(|c| -c)
    }
}

/// Infinite circular cylinder of radius `radius` about the line through `point` along
/// `axis`: f(x) = R − |(x − p) − ((x − p)·a) a|, an exact signed distance.
#[derive(Debug, Clone, PartialEq)]
pub struct Cylinder {
    point: [f64; 3],
    axis: [f64; 3],
    radius: f64,
}

impl Cylinder {
    /// A cylinder; `axis` non-zero (normalised here), `radius > 0`.
    pub fn new(point: [f64; 3], axis: [f64; 3], radius: f64) -> Result<Self, GeometryError> {
        check_finite("point", point)?;
        let axis = unit("axis", axis)?;
        check_positive("radius", radius)?;
        Ok(Self { point, axis, radius })
    }
    fn radial(&self, x: [f64; 3]) -> [f64; 3] {
        let d = sub(x, self.point);
        let s = dot(d, self.axis);
        std::array::from_fn(|i| d[i] - s * self.axis[i])
    }
}

impl LevelSet<3> for Cylinder {
    fn value(&self, x: [f64; 3]) -> f64 {
        self.radius - norm(self.radial(x))
    }
    fn gradient(&self, x: [f64; 3]) -> [f64; 3] {
        let r = self.radial(x);
        let n = norm(r);
        if n > 0.0 {
            r.map(|c| -c / n)
        } else {
            [0.0; 3]
        }
    }
}

/// Torus about `center` with symmetry axis `axis`, major radius R (centre to tube
/// centre) and minor radius r (tube): f(x) = r − sqrt((ρ − R)² + h²) with h the axial and
/// ρ the radial coordinate of x − c. An exact signed distance. Volume 2π²Rr², area 4π²Rr.
#[derive(Debug, Clone, PartialEq)]
pub struct Torus {
    center: [f64; 3],
    axis: [f64; 3],
    major_radius: f64,
    minor_radius: f64,
}

impl Torus {
    /// A torus; `0 < minor_radius < major_radius`.
    pub fn new(center: [f64; 3], axis: [f64; 3], major_radius: f64, minor_radius: f64) -> Result<Self, GeometryError> {
        check_finite("center", center)?;
        let axis = unit("axis", axis)?;
        check_positive("major_radius", major_radius)?;
        check_positive("minor_radius", minor_radius)?;
        if minor_radius >= major_radius {
            return Err(invalid(
                "minor_radius",
                format!("{minor_radius} must be below major_radius {major_radius} (a ring torus)"),
            ));
        }
        Ok(Self {
            center,
            axis,
            major_radius,
            minor_radius,
        })
    }
    /// Vector from the nearest point of the tube's centre circle to x.
    fn offset_from_core(&self, x: [f64; 3]) -> [f64; 3] {
        let d = sub(x, self.center);
        let h = dot(d, self.axis);
        let radial: [f64; 3] = std::array::from_fn(|i| d[i] - h * self.axis[i]);
        let rho = norm(radial);
        let e = if rho > 0.0 {
            radial.map(|c| c / rho)
        } else {
            // On the axis every core point is equally near: pick one.
            any_perpendicular(self.axis)
        };
        std::array::from_fn(|i| d[i] - self.major_radius * e[i])
    }
}

/// A unit vector perpendicular to the unit vector `a`.
fn any_perpendicular(a: [f64; 3]) -> [f64; 3] {
    let t = if a[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let s = dot(t, a);
    let p: [f64; 3] = std::array::from_fn(|i| t[i] - s * a[i]);
    let n = norm(p);
    p.map(|c| c / n)
}

impl LevelSet<3> for Torus {
    fn value(&self, x: [f64; 3]) -> f64 {
        self.minor_radius - norm(self.offset_from_core(x))
    }
    fn gradient(&self, x: [f64; 3]) -> [f64; 3] {
        let v = self.offset_from_core(x);
        let n = norm(v);
        if n > 0.0 {
            v.map(|c| -c / n)
        } else {
            [0.0; 3]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn fd_gradient<const D: usize>(ls: &impl LevelSet<D>, x: [f64; D]) -> [f64; D] {
        let h = 1e-6;
        std::array::from_fn(|i| {
            let mut p = x;
            let mut m = x;
            p[i] += h;
            m[i] -= h;
            (ls.value(p) - ls.value(m)) / (2.0 * h)
        })
    }

    fn assert_gradient_matches<const D: usize>(ls: &impl LevelSet<D>, x: [f64; D]) {
        let g = ls.gradient(x);
        let fd = fd_gradient(ls, x);
        for i in 0..D {
            // central differences: O(h²) truncation plus O(eps/h) round-off ~ 1e-9
            assert!((g[i] - fd[i]).abs() < 1e-7, "component {i}: {g:?} vs {fd:?} at {x:?}");
        }
    }

    fn point() -> impl Strategy<Value = [f64; 3]> {
        prop::array::uniform3(-2.0..2.0f64)
    }

    proptest! {
        #[test]
        fn sphere_gradient_matches_finite_differences(x in point()) {
            let s = Sphere::new([0.1, -0.2, 0.3], 1.0).unwrap();
            prop_assume!(s.value(x) < 0.99);
            assert_gradient_matches(&s, x);
        }

        #[test]
        fn ellipsoid_gradient_matches_finite_differences(x in point()) {
            assert_gradient_matches(&Ellipsoid::new([0.0; 3], [1.0, 0.5, 0.8]).unwrap(), x);
        }

        #[test]
        fn box_is_a_signed_distance_with_matching_gradient(x in point()) {
            let b = AxisBox::new([-1.0, -0.5, -0.25], [1.0, 0.5, 0.25]).unwrap();
            // Away from the creases (medial axis / edges) the distance is smooth.
            let q: Vec<f64> = (0..3).map(|i| (b.min[i] - x[i]).max(x[i] - b.max[i])).collect();
            let mut sorted = q.clone();
            sorted.sort_by(|a, c| c.partial_cmp(a).unwrap());
            prop_assume!(sorted[0] - sorted[1] > 1e-3 && q.iter().all(|c| c.abs() > 1e-3));
            assert_gradient_matches(&b, x);
            let g = b.gradient(x);
            prop_assert!((norm(g) - 1.0).abs() < 1e-12);
        }

        #[test]
        fn cylinder_and_torus_gradients_match_finite_differences(x in point()) {
            let c = Cylinder::new([0.1, 0.0, 0.0], [1.0, 1.0, 0.0], 0.5).unwrap();
            prop_assume!(c.value(x) < 0.49);
            assert_gradient_matches(&c, x);
            let t = Torus::new([0.0; 3], [0.0, 0.0, 1.0], 1.0, 0.3).unwrap();
            prop_assume!(t.value(x) < 0.29);
            let rho = (x[0] * x[0] + x[1] * x[1]).sqrt();
            prop_assume!(rho > 1e-3);
            assert_gradient_matches(&t, x);
        }

        #[test]
        fn half_space_value_is_distance_to_plane(x in point()) {
            let h = HalfSpace::new([0.0, 0.0, 1.1], [0.0, 0.0, 2.0]).unwrap();
            prop_assert!((h.value(x) - (1.1 - x[2])).abs() < 1e-14);
        }
    }

    #[test]
    fn sphere_is_zero_on_its_surface_and_positive_inside() {
        let s = Sphere::new([0.0; 3], 2.0).unwrap();
        assert_eq!(s.value([2.0, 0.0, 0.0]), 0.0);
        assert!(s.value([0.5, 0.5, 0.5]) > 0.0);
        assert!(s.value([3.0, 0.0, 0.0]) < 0.0);
        assert_eq!(s.gradient([0.0; 3]), [0.0; 3]);
    }

    #[test]
    fn equal_semi_axes_give_the_scaled_quadratic_ball() {
        let e = Ellipsoid::new([0.0; 3], [2.0; 3]).unwrap();
        let x = [0.3, -0.7, 1.1];
        let r2: f64 = x.iter().map(|c| c * c).sum();
        assert!((e.value(x) - (4.0 - r2) / 4.0).abs() < 1e-14);
        assert!((norm(e.gradient([2.0, 0.0, 0.0])) - 1.0).abs() < 1e-14);
    }

    #[test]
    fn torus_distance_on_the_tube_centre_is_the_minor_radius() {
        let t = Torus::new([0.0; 3], [0.0, 0.0, 1.0], 1.0, 0.25).unwrap();
        assert!((t.value([0.0, 1.0, 0.0]) - 0.25).abs() < 1e-15);
        assert!((t.value([0.0, 0.0, 0.0]) - (0.25 - 1.0)).abs() < 1e-15);
    }

    #[test]
    fn bad_parameters_name_the_parameter() {
        let e = Sphere::new([0.0; 3], -1.0).unwrap_err().to_string();
        assert!(e.contains("radius") && e.contains("-1"), "{e}");
        let e = HalfSpace::new([0.0; 3], [0.0; 3]).unwrap_err().to_string();
        assert!(e.contains("normal"), "{e}");
        let e = AxisBox::new([0.0; 2], [1.0, 0.0]).unwrap_err().to_string();
        assert!(e.contains("max"), "{e}");
        let e = Torus::new([0.0; 3], [0.0, 0.0, 1.0], 0.5, 0.6).unwrap_err().to_string();
        assert!(e.contains("minor_radius"), "{e}");
        assert!(Sphere::new([f64::NAN, 0.0, 0.0], 1.0).is_err());
        assert!(Ellipsoid::new([0.0; 3], [1.0, 0.0, 1.0]).is_err());
        assert!(Cylinder::new([0.0; 3], [0.0; 3], 1.0).is_err());
    }
}
