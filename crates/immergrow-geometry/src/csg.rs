//! Constructive solid geometry on level sets (positive inside).
//!
//! With f > 0 inside: union = max, intersection = min, complement = −f and
//! difference A \ B = min(f_A, −f_B). The result of max/min of signed distances is a
//! signed distance outside (union) or inside (intersection) and a correct level set
//! everywhere; its gradient is that of the active operand.

use crate::{GeometryError, LevelSet};

/// A boxed level set, the unit of composition.
pub type DynLevelSet<const D: usize> = Box<dyn LevelSet<D>>;

fn need_parts(n: usize) -> Result<(), GeometryError> {
    if n == 0 {
        Err(GeometryError::InvalidParameter {
            name: "parts",
            reason: "a union or intersection needs at least one part".into(),
        })
    } else {
        Ok(())
    }
}

/// Index of the part with the largest (or, with `largest = false`, smallest) value at x.
fn active_part<const D: usize>(parts: &[DynLevelSet<D>], x: [f64; D], largest: bool) -> usize {
    let mut best = 0;
    let mut best_value = parts[0].value(x);
    for (i, p) in parts.iter().enumerate().skip(1) {
        let v = p.value(x);
        if (largest && v > best_value) || (!largest && v < best_value) {
            best = i;
            best_value = v;
        }
    }
    best
}

/// Union of bodies: f = maxᵢ fᵢ.
pub struct Union<const D: usize> {
    parts: Vec<DynLevelSet<D>>,
}

impl<const D: usize> Union<D> {
    /// The union of at least one part.
    pub fn new(parts: Vec<DynLevelSet<D>>) -> Result<Self, GeometryError> {
        need_parts(parts.len())?;
        Ok(Self { parts })
    }
}

impl<const D: usize> LevelSet<D> for Union<D> {
    fn value(&self, x: [f64; D]) -> f64 {
        self.parts.iter().map(|p| p.value(x)).fold(f64::NEG_INFINITY, f64::max)
    }
    fn gradient(&self, x: [f64; D]) -> [f64; D] {
        self.parts[active_part(&self.parts, x, true)].gradient(x)
    }
}

/// Intersection of bodies: f = minᵢ fᵢ.
pub struct Intersection<const D: usize> {
    parts: Vec<DynLevelSet<D>>,
}

impl<const D: usize> Intersection<D> {
    /// The intersection of at least one part.
    pub fn new(parts: Vec<DynLevelSet<D>>) -> Result<Self, GeometryError> {
        need_parts(parts.len())?;
        Ok(Self { parts })
    }
}

impl<const D: usize> LevelSet<D> for Intersection<D> {
    fn value(&self, x: [f64; D]) -> f64 {
        self.parts.iter().map(|p| p.value(x)).fold(f64::INFINITY, f64::min)
    }
    fn gradient(&self, x: [f64; D]) -> [f64; D] {
        self.parts[active_part(&self.parts, x, false)].gradient(x)
    }
}

/// Complement: the outside of a body becomes the body, f = −f_A.
pub struct Complement<const D: usize> {
    inner: DynLevelSet<D>,
}

impl<const D: usize> Complement<D> {
    /// The complement of `inner`.
    pub fn new(inner: DynLevelSet<D>) -> Self {
        Self { inner }
    }
}

impl<const D: usize> LevelSet<D> for Complement<D> {
    fn value(&self, x: [f64; D]) -> f64 {
        -self.inner.value(x)
    }
    fn gradient(&self, x: [f64; D]) -> [f64; D] {
        self.inner.gradient(x).map(|c| -c)
    }
}

/// Difference A \ B: f = min(f_A, −f_B); B is removed from A.
pub struct Difference<const D: usize> {
    a: DynLevelSet<D>,
    b: DynLevelSet<D>,
}

impl<const D: usize> Difference<D> {
    /// `a` with `b` cut away.
    pub fn new(a: DynLevelSet<D>, b: DynLevelSet<D>) -> Self {
        Self { a, b }
    }
}

impl<const D: usize> LevelSet<D> for Difference<D> {
    fn value(&self, x: [f64; D]) -> f64 {
        self.a.value(x).min(-self.b.value(x))
    }
    fn gradient(&self, x: [f64; D]) -> [f64; D] {
        if self.a.value(x) <= -self.b.value(x) {
            self.a.gradient(x)
        } else {
            self.b.gradient(x).map(|c| -c)
        }
    }
}

/// A body moved rigidly: the image {R X + t : X in the inner body}.
/// f(x) = f_inner(Rᵀ (x − t)), ∇f(x) = R ∇f_inner(Rᵀ (x − t)).
pub struct RigidTransform<L, const D: usize> {
    inner: L,
    rotation: [[f64; D]; D],
    translation: [f64; D],
}

impl<L: LevelSet<D>, const D: usize> RigidTransform<L, D> {
    /// `rotation` (row-major) must be orthonormal with determinant +1 to round-off.
    pub fn new(inner: L, rotation: [[f64; D]; D], translation: [f64; D]) -> Result<Self, GeometryError> {
        let mut worst = 0.0f64;
        for i in 0..D {
            for j in 0..D {
                let rrt: f64 = (0..D).map(|k| rotation[i][k] * rotation[j][k]).sum();
                let target = if i == j { 1.0 } else { 0.0 };
                worst = worst.max((rrt - target).abs());
            }
        }
        if worst.is_nan() || worst > 1e-10 || !translation.iter().all(|c| c.is_finite()) {
            return Err(GeometryError::InvalidParameter {
                name: "rotation",
                reason: format!("{rotation:?} is not orthonormal (|R Rᵀ − I| = {worst:e})"),
            });
        }
        if determinant(&rotation) < 0.0 {
            return Err(GeometryError::InvalidParameter {
                name: "rotation",
                reason: "a reflection (determinant −1) is not a rigid motion".into(),
            });
        }
        Ok(Self {
            inner,
            rotation,
            translation,
        })
    }

    /// A pure translation by `t`.
    pub fn translation(inner: L, t: [f64; D]) -> Result<Self, GeometryError> {
        let id: [[f64; D]; D] = std::array::from_fn(|i| std::array::from_fn(|j| if i == j { 1.0 } else { 0.0 }));
        Self::new(inner, id, t)
    }

    fn to_inner(&self, x: [f64; D]) -> [f64; D] {
        // Rᵀ (x − t)
        std::array::from_fn(|j| (0..D).map(|i| self.rotation[i][j] * (x[i] - self.translation[i])).sum())
    }
}

impl<L: LevelSet<3>> RigidTransform<L, 3> {
    /// Rotation by `angle` (radians, right-handed) about `axis`, then translation by `t`.
    pub fn axis_angle(inner: L, axis: [f64; 3], angle: f64, t: [f64; 3]) -> Result<Self, GeometryError> {
        let a = crate::analytic::unit("axis", axis)?;
        let (s, c) = angle.sin_cos();
        let k = 1.0 - c;
        let r = [
            [
                c + a[0] * a[0] * k,
                a[0] * a[1] * k - a[2] * s,
                a[0] * a[2] * k + a[1] * s,
            ],
            [
                a[1] * a[0] * k + a[2] * s,
                c + a[1] * a[1] * k,
                a[1] * a[2] * k - a[0] * s,
            ],
            [
                a[2] * a[0] * k - a[1] * s,
                a[2] * a[1] * k + a[0] * s,
                c + a[2] * a[2] * k,
            ],
        ];
        Self::new(inner, r, t)
    }
}

/// Determinant of an orthonormal matrix in 1, 2 or 3 dimensions (±1); +1 for other D.
fn determinant<const D: usize>(m: &[[f64; D]; D]) -> f64 {
    match D {
        1 => m[0][0],
        2 => m[0][0] * m[1][1] - m[0][1] * m[1][0],
        3 => determinant3(m),
        _ => 1.0,
    }
}

fn determinant3<const D: usize>(m: &[[f64; D]; D]) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

impl<L: LevelSet<D>, const D: usize> LevelSet<D> for RigidTransform<L, D> {
    fn value(&self, x: [f64; D]) -> f64 {
        self.inner.value(self.to_inner(x))
    }
    fn gradient(&self, x: [f64; D]) -> [f64; D] {
        let g = self.inner.gradient(self.to_inner(x));
        std::array::from_fn(|i| (0..D).map(|j| self.rotation[i][j] * g[j]).sum())
    }
}

impl<const D: usize> std::fmt::Debug for Union<D> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Union").field("parts", &self.parts.len()).finish()
    }
}

impl<const D: usize> std::fmt::Debug for Intersection<D> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Intersection")
            .field("parts", &self.parts.len())
            .finish()
    }
}

impl<const D: usize> std::fmt::Debug for Complement<D> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Complement").finish_non_exhaustive()
    }
}

impl<const D: usize> std::fmt::Debug for Difference<D> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Difference").finish_non_exhaustive()
    }
}

impl<L, const D: usize> std::fmt::Debug for RigidTransform<L, D> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RigidTransform")
            .field("rotation", &self.rotation)
            .field("translation", &self.translation)
            .finish_non_exhaustive()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{AxisBox, Sphere};
    use proptest::prelude::*;

    fn ball(c: [f64; 3], r: f64) -> DynLevelSet<3> {
        Box::new(Sphere::new(c, r).unwrap())
    }

    proptest! {
        #[test]
        fn csg_signs_follow_set_operations(x in prop::array::uniform3(-2.0..2.0f64)) {
            let a = Sphere::new([0.0; 3], 1.0).unwrap();
            let b = Sphere::new([0.8, 0.0, 0.0], 0.6).unwrap();
            let (ia, ib) = (a.value(x) > 0.0, b.value(x) > 0.0);
            let u = Union::new(vec![ball([0.0; 3], 1.0), ball([0.8, 0.0, 0.0], 0.6)]).unwrap();
            let i = Intersection::new(vec![ball([0.0; 3], 1.0), ball([0.8, 0.0, 0.0], 0.6)]).unwrap();
            let d = Difference::new(ball([0.0; 3], 1.0), ball([0.8, 0.0, 0.0], 0.6));
            let c = Complement::new(ball([0.0; 3], 1.0));
            prop_assert_eq!(u.value(x) > 0.0, ia || ib);
            prop_assert_eq!(i.value(x) > 0.0, ia && ib);
            prop_assert_eq!(d.value(x) > 0.0, ia && !b.value(x).ge(&0.0));
            prop_assert_eq!(c.value(x) > 0.0, a.value(x) < 0.0);
        }

        #[test]
        fn rigid_transform_moves_the_body(x in prop::array::uniform3(-2.0..2.0f64), angle in -3.0..3.0f64) {
            let b = AxisBox::new([-0.5, -0.2, -0.1], [0.5, 0.2, 0.1]).unwrap();
            let t = [0.3, -0.1, 0.2];
            let moved = RigidTransform::axis_angle(b.clone(), [1.0, 2.0, 3.0], angle, t).unwrap();
            // x = R X + t  =>  f_moved(x) = f(X)
            let r = &moved.rotation;
            let big_x = x;
            let small_x: [f64; 3] = std::array::from_fn(|i| (0..3).map(|j| r[i][j] * big_x[j]).sum::<f64>() + t[i]);
            prop_assert!((moved.value(small_x) - b.value(big_x)).abs() < 1e-12);
            // Gradient rotates with the body and keeps unit length for a distance.
            let g = moved.gradient(small_x);
            let g0 = b.gradient(big_x);
            let rg0: [f64; 3] = std::array::from_fn(|i| (0..3).map(|j| r[i][j] * g0[j]).sum());
            for k in 0..3 { prop_assert!((g[k] - rg0[k]).abs() < 1e-12); }
        }
    }

    #[test]
    fn empty_union_is_an_error() {
        assert!(Union::<3>::new(vec![]).is_err());
        assert!(Intersection::<2>::new(vec![]).is_err());
    }

    #[test]
    fn reflections_and_non_orthonormal_matrices_are_rejected() {
        let s = Sphere::new([0.0; 2], 1.0).unwrap();
        assert!(RigidTransform::new(s.clone(), [[1.0, 0.0], [0.0, -1.0]], [0.0; 2]).is_err());
        assert!(RigidTransform::new(s, [[2.0, 0.0], [0.0, 1.0]], [0.0; 2]).is_err());
    }
}
