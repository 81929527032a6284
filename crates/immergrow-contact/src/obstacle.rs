//! Rigid obstacles described by a signed distance d (docs/model.md (M41), (M42)).
//!
//! Sign convention: d(x) > 0 outside the obstacle (where the body may be), d < 0 inside it,
//! d = 0 on its surface. For an exact signed distance, ∇d is the unit normal of the obstacle
//! surface pointing away from the obstacle, and ∇∇d = ∂n/∂x is the curvature of its level
//! surfaces (zero for a plane, (I − n ⊗ n)/|x − c| for a ball). Units: d in length, ∇d
//! dimensionless, ∇∇d in 1/length.

use crate::error::{check_finite, check_positive, ContactError};
use immergrow_geometry::LevelSet;

/// Distance, gradient and Hessian of an obstacle's signed distance at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleGeometry {
    /// d(x) (length), > 0 outside the obstacle.
    pub distance: f64,
    /// ∇d(x): the unit normal pointing away from the obstacle, for a signed distance.
    pub gradient: [f64; 3],
    /// ∇∇d(x) (1/length), symmetric: the derivative of the normal.
    pub hessian: [[f64; 3]; 3],
}

/// A rigid obstacle. Implement `evaluate` for your own obstacle (a neighbouring organ, a
/// moving tool); a [`LevelSet`] of immergrow-geometry becomes one through
/// [`LevelSetObstacle`].
pub trait Obstacle: Send + Sync + std::fmt::Debug {
    /// d, ∇d and ∇∇d at the spatial point `x` (length).
    fn evaluate(&self, x: [f64; 3]) -> ObstacleGeometry;

    /// d(x) alone (length); override when it is much cheaper than [`Obstacle::evaluate`].
    fn distance(&self, x: [f64; 3]) -> f64 {
        self.evaluate(x).distance
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn unit(name: &'static str, v: [f64; 3]) -> Result<[f64; 3], ContactError> {
    let v = check_finite(name, v)?;
    let n = dot(v, v).sqrt();
    if n > 0.0 {
        Ok(v.map(|c| c / n))
    } else {
        Err(ContactError::InvalidParameter {
            name,
            value: format!("{v:?}"),
            reason: "must be a non-zero vector",
        })
    }
}

/// The rigid half-space {x : (x − p)·n < 0} behind the plane through p with outward unit
/// normal n (the same convention as a `plane` shape of the geometry): d(x) = (x − p)·n,
/// ∇d = n, ∇∇d = 0. `PlaneObstacle::new([0, 0, 1], [0, 0, −1])` is the obstacle z > 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneObstacle {
    point: [f64; 3],
    normal: [f64; 3],
}

impl PlaneObstacle {
    /// The obstacle behind the plane through `point` with outward normal `normal`
    /// (normalised here).
    pub fn new(point: [f64; 3], normal: [f64; 3]) -> Result<Self, ContactError> {
        Ok(Self {
            point: check_finite("point", point)?,
            normal: unit("normal", normal)?,
        })
    }

    /// The unit normal pointing out of the obstacle.
    pub fn normal(&self) -> [f64; 3] {
        self.normal
    }
}

impl Obstacle for PlaneObstacle {
    fn evaluate(&self, x: [f64; 3]) -> ObstacleGeometry {
        ObstacleGeometry {
            distance: dot(sub(x, self.point), self.normal),
            gradient: self.normal,
            hessian: [[0.0; 3]; 3],
        }
    }
    fn distance(&self, x: [f64; 3]) -> f64 {
        dot(sub(x, self.point), self.normal)
    }
}

/// The rigid ball |x − c| < R: d = |x − c| − R, ∇d = n = (x − c)/|x − c|,
/// ∇∇d = (I − n ⊗ n)/|x − c|. At x = c, where d has no gradient, n = e_z and ∇∇d = 0 are
/// returned (a surface point that deep inside the obstacle has failed anyway).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereObstacle {
    center: [f64; 3],
    radius: f64,
}

impl SphereObstacle {
    /// The ball of `radius` > 0 about `center`.
    pub fn new(center: [f64; 3], radius: f64) -> Result<Self, ContactError> {
        Ok(Self {
            center: check_finite("center", center)?,
            radius: check_positive("radius", radius)?,
        })
    }
}

impl Obstacle for SphereObstacle {
    fn evaluate(&self, x: [f64; 3]) -> ObstacleGeometry {
        let r = sub(x, self.center);
        let rho = dot(r, r).sqrt();
        if rho == 0.0 {
            return ObstacleGeometry {
                distance: -self.radius,
                gradient: [0.0, 0.0, 1.0],
                hessian: [[0.0; 3]; 3],
            };
        }
        let n = r.map(|c| c / rho);
        let mut hessian = [[0.0; 3]; 3];
        for (i, row) in hessian.iter_mut().enumerate() {
            for (j, h) in row.iter_mut().enumerate() {
                *h = ((i == j) as u8 as f64 - n[i] * n[j]) / rho;
            }
        }
        ObstacleGeometry {
            distance: rho - self.radius,
            gradient: n,
            hessian,
        }
    }
    fn distance(&self, x: [f64; 3]) -> f64 {
        let r = sub(x, self.center);
        dot(r, r).sqrt() - self.radius
    }
}

/// The inside {f > 0} of a level set f of immergrow-geometry (positive inside, the
/// library's convention) as an obstacle, with the first-order distance
/// d = −f/|∇f| as the gap: a length whatever the unit of f, exact for a signed distance
/// (|∇f| = 1) and for any other f in error by O(d² κ) at distance d from the surface, κ the
/// curvature of its level surfaces. Its gradient
/// ∇d = −∇f/|∇f| + f (∇∇f ∇f)/|∇f|³
/// uses ∇∇f by central differences of ∇f (step δ, length; default 1e-5 · max(1, |x|),
/// error O(δ²), multiplied by f, which is small at a contact point), and ∇∇d comes from
/// central differences of ∇d with step 10 δ; both enter only through the traction p ∇d and
/// its tangent.
///
/// Without the normalisation a level set such as the ellipsoid's 1 − Σ (xᵢ/aᵢ)² would
/// measure the gap in its own units (|∇f| = 2/a on a ball of radius a), and the penalty
/// force would be off by that factor.
#[derive(Clone)]
pub struct LevelSetObstacle<L> {
    level_set: L,
    step: Option<f64>,
}

impl<L: LevelSet<3>> LevelSetObstacle<L> {
    /// The inside of `level_set` as an obstacle.
    pub fn new(level_set: L) -> Self {
        Self { level_set, step: None }
    }

    /// Sets the difference step δ (length) of ∇∇f (∇∇d uses 10 δ).
    pub fn with_hessian_step(mut self, step: f64) -> Result<Self, ContactError> {
        self.step = Some(check_positive("hessian_step", step)?);
        Ok(self)
    }

    /// The level set.
    pub fn level_set(&self) -> &L {
        &self.level_set
    }

    fn step_at(&self, x: [f64; 3]) -> f64 {
        self.step.unwrap_or_else(|| 1e-5 * dot(x, x).sqrt().max(1.0))
    }

    /// ∇d at x (see the type's docs), with the step `delta` for ∇∇f; `None` where ∇f
    /// vanishes or is not finite.
    fn distance_gradient(&self, x: [f64; 3], delta: f64) -> Option<[f64; 3]> {
        let f = self.level_set.value(x);
        let g = self.level_set.gradient(x);
        let s = dot(g, g).sqrt();
        if !(s > 0.0 && s.is_finite()) {
            return None;
        }
        let hf = central_differences(|y| self.level_set.gradient(y), x, delta);
        let hg: [f64; 3] = std::array::from_fn(|i| 0.5 * (0..3).map(|j| (hf[i][j] + hf[j][i]) * g[j]).sum::<f64>());
        Some(std::array::from_fn(|i| -g[i] / s + f * hg[i] / (s * s * s)))
    }
}

/// The matrix ∂v_i/∂x_j of a vector field by central differences with step `delta`.
fn central_differences(v: impl Fn([f64; 3]) -> [f64; 3], x: [f64; 3], delta: f64) -> [[f64; 3]; 3] {
    let columns: [[f64; 3]; 3] = std::array::from_fn(|j| {
        let (mut xp, mut xm) = (x, x);
        xp[j] += delta;
        xm[j] -= delta;
        let (vp, vm) = (v(xp), v(xm));
        std::array::from_fn(|i| (vp[i] - vm[i]) / (2.0 * delta))
    });
    std::array::from_fn(|i| std::array::from_fn(|j| columns[j][i]))
}

impl<L> std::fmt::Debug for LevelSetObstacle<L> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LevelSetObstacle")
            .field("hessian_step", &self.step)
            .finish_non_exhaustive()
    }
}

impl<L: LevelSet<3>> Obstacle for LevelSetObstacle<L> {
    fn evaluate(&self, x: [f64; 3]) -> ObstacleGeometry {
        let delta = self.step_at(x);
        let Some(gradient) = self.distance_gradient(x, delta) else {
            // No normal (a critical point of f, far inside the obstacle): a point there has
            // failed anyway; e_z keeps the numbers finite.
            return ObstacleGeometry {
                distance: -self.level_set.value(x),
                gradient: [0.0, 0.0, 1.0],
                hessian: [[0.0; 3]; 3],
            };
        };
        let outer = 10.0 * delta;
        let h = central_differences(|y| self.distance_gradient(y, delta).unwrap_or(gradient), x, outer);
        let hessian = std::array::from_fn(|i| std::array::from_fn(|j| 0.5 * (h[i][j] + h[j][i])));
        ObstacleGeometry {
            distance: self.distance(x),
            gradient,
            hessian,
        }
    }
    fn distance(&self, x: [f64; 3]) -> f64 {
        let f = self.level_set.value(x);
        let g = self.level_set.gradient(x);
        let s = dot(g, g).sqrt();
        if s > 0.0 && s.is_finite() {
            -f / s
        } else {
            -f
        }
    }
}

impl<T: Obstacle + ?Sized> Obstacle for Box<T> {
    fn evaluate(&self, x: [f64; 3]) -> ObstacleGeometry {
        (**self).evaluate(x)
    }
    fn distance(&self, x: [f64; 3]) -> f64 {
        (**self).distance(x)
    }
}

impl<T: Obstacle + ?Sized> Obstacle for std::sync::Arc<T> {
    fn evaluate(&self, x: [f64; 3]) -> ObstacleGeometry {
        (**self).evaluate(x)
    }
    fn distance(&self, x: [f64; 3]) -> f64 {
        (**self).distance(x)
    }
}
