//! The [`LevelSet`] trait: an implicit description of a body.
//!
//! Sign convention (the paper's, MATH.md §5): `f > 0` inside the body (the physical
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
    /// The default interpolates the level set at the equispaced nodes of degree `degree`
    /// per axis (the *geometry order*); discrete level sets override it with their exact
    /// cell polynomial.
    fn restrict(&self, lo: [f64; D], hi: [f64; D], degree: usize) -> Result<Bernstein, GeometryError> {
        interpolate_on_box(|x| self.value(x), lo, hi, degree)
    }
}

/// Interpolates `f` on the equispaced nodes of degree `degree` per axis of the box
/// `[lo, hi]` and returns the Bernstein form on the box's local coordinates.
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
    let poly = Bernstein::interpolate(D, &[degree; D], |xi| f(local_to_physical(xi, lo, hi)))?;
    Ok(poly)
}

/// Maps local box coordinates `xi ∈ [0, 1]^D` to the physical box `[lo, hi]`.
pub fn local_to_physical<const D: usize>(xi: &[f64], lo: [f64; D], hi: [f64; D]) -> [f64; D] {
    std::array::from_fn(|a| lo[a] + xi[a] * (hi[a] - lo[a]))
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
