//! The error type of this crate.

/// What went wrong in a PETSc call or before one.
#[derive(Debug, thiserror::Error)]
pub enum PetscError {
    /// A PETSc function returned a non-zero error code.
    #[error("PETSc {function} failed with error code {code}: {message}")]
    Call {
        /// The C function called.
        function: &'static str,
        /// PETSc's error code.
        code: i32,
        /// PETSc's message (from its error handler), with the C function and file where the
        /// error arose.
        message: String,
    },
    /// The library loaded at run time is not the version this crate was built against.
    #[error("PETSc {found} loaded, but immergrow-petsc was built against {built}")]
    Version {
        /// Major.minor of the headers at build time.
        built: String,
        /// Major.minor.subminor of the library at run time.
        found: String,
    },
    /// A size or index does not fit PETSc's integer, or the input is inconsistent; checked
    /// before anything reaches C.
    #[error("invalid input for PETSc: {0}")]
    Input(String),
    /// KSP stopped without converging.
    #[error("PETSc KSP did not converge: reason {reason} after {iterations} iterations (residual {residual:e})")]
    Diverged {
        /// PETSc's `KSPConvergedReason` (negative).
        reason: i32,
        /// Iterations performed.
        iterations: usize,
        /// Final residual norm.
        residual: f64,
    },
}

impl From<PetscError> for immergrow_linalg::LinalgError {
    fn from(e: PetscError) -> Self {
        immergrow_linalg::LinalgError::Failed(e.to_string())
    }
}
