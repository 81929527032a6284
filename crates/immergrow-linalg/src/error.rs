//! The error type of the linear-algebra crate.

/// What can go wrong in a pattern, a linear solve, a condition estimate or a sum over
/// processes.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinalgError {
    /// A vector or value array has the wrong length.
    #[error("{what} has {len} entries, {expected} expected")]
    LengthMismatch {
        /// What the vector is.
        what: &'static str,
        /// Its length.
        len: usize,
        /// The length expected.
        expected: usize,
    },
    /// A parameter is out of range.
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Why it is rejected.
        reason: String,
    },
    /// The inputs do not fit together (a matrix that is not square, a permutation of the
    /// wrong size, a coupling beyond the nodes, …).
    #[error("inconsistent input: {0}")]
    Inconsistent(String),
    /// A factorisation or an iterative solve failed (not SPD, singular, not converged, a
    /// backend's error).
    #[error("linear solver failed: {0}")]
    Failed(String),
    /// A sum over the processes of a distributed run failed.
    #[error("communication failed: {0}")]
    Communication(String),
}
