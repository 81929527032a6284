//! The quadrature crate's error type.

/// Errors of this crate: invalid user data for polynomials, rules and boxes.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum QuadratureError {
    /// The dimension is not 1, 2 or 3.
    #[error("unsupported dimension {dim}: expected 1, 2 or 3")]
    InvalidDimension {
        /// The dimension given.
        dim: usize,
    },
    /// The number of per-axis degrees differs from the dimension.
    #[error("expected one degree per axis ({dim}), got {got}")]
    DegreeCountMismatch {
        /// The dimension given.
        dim: usize,
        /// The number of degrees given.
        got: usize,
    },
    /// A degree exceeds [`crate::bernstein::MAX_DEGREE`].
    #[error("degree {degree} on axis {axis} exceeds the maximum {max}")]
    DegreeTooHigh {
        /// The axis.
        axis: usize,
        /// The degree given.
        degree: usize,
        /// The largest supported degree.
        max: usize,
    },
    /// The number of coefficients or values does not match the degrees.
    #[error("expected {expected} coefficients or values, got {got}")]
    LengthMismatch {
        /// `Π (p_a + 1)`.
        expected: usize,
        /// The number given.
        got: usize,
    },
    /// A coefficient, value or coordinate is NaN or infinite (for conversions: also a
    /// result that overflowed).
    #[error("non-finite input value")]
    NonFinite,
    /// A quadrature order that is not supported (e.g. 0 points).
    #[error("invalid quadrature order {order}")]
    InvalidOrder {
        /// The order given.
        order: usize,
    },
    /// A point or box has a different dimension than the polynomial.
    #[error("dimension mismatch: expected {expected}, got {actual}")]
    DimensionMismatch {
        /// The polynomial's dimension.
        expected: usize,
        /// The dimension given.
        actual: usize,
    },
    /// A box with `lo_a ≥ hi_a` on some axis, or non-finite corners.
    #[error("invalid box: lo {lo:?}, hi {hi:?}")]
    InvalidBox {
        /// Lower corner given.
        lo: Vec<f64>,
        /// Upper corner given.
        hi: Vec<f64>,
    },
    /// The method has no surface rule (the indicator method).
    #[error("the {method} method has no surface rule; use saye or octree for surface integrals")]
    NoSurfaceRule {
        /// The method's name.
        method: &'static str,
    },
    /// An octree depth beyond the supported maximum.
    #[error("octree depth {depth} exceeds the maximum {max}")]
    DepthTooLarge {
        /// The depth asked for.
        depth: usize,
        /// The largest supported depth.
        max: usize,
    },
}
