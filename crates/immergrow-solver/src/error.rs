//! The error type of the solver crate.

use immergrow_material::MaterialError;
use immergrow_mesh::MeshError;

/// Everything that can go wrong in degree-of-freedom numbering, assembly and Newton.
#[derive(Debug, thiserror::Error)]
pub enum SolverError {
    /// A symmetry face name or the mesh was rejected.
    #[error("mesh: {0}")]
    Mesh(#[from] MeshError),
    /// The rules, space and grid do not fit together.
    #[error("inconsistent input: {0}")]
    Inconsistent(String),
    /// A parameter is out of range.
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Why it is rejected.
        reason: String,
    },
    /// The material law failed at a quadrature point of `cell`.
    #[error("material failure in cell {cell}: {source}")]
    Material {
        /// Background cell index.
        cell: usize,
        /// The material error.
        source: MaterialError,
    },
    /// Building the sparse matrix failed.
    #[error("sparse matrix creation failed: {0}")]
    Sparse(String),
    /// Both Cholesky and LU failed to factor the tangent.
    #[error("linear solver failed: {0}")]
    LinearSolver(String),
    /// Another process of a distributed run failed (its log names the failure).
    #[error("{}", if *smaller_step { "a material failure on another process" } else { "an error on another process (see its log)" })]
    OtherProcess {
        /// Whether that failure calls for a smaller load step.
        smaller_step: bool,
    },
    /// Newton did not converge even after the allowed number of load cut-backs.
    #[error("Newton did not converge at t = {t} (increment {increment}) after {cutbacks} cut-backs")]
    NotConverged {
        /// Load parameter targeted.
        t: f64,
        /// Last load increment tried.
        increment: f64,
        /// Cut-backs used.
        cutbacks: usize,
    },
}

impl SolverError {
    /// True when a smaller load increment may cure the error (material failure that says so).
    pub fn calls_for_smaller_step(&self) -> bool {
        matches!(self, SolverError::Material { source, .. } if source.calls_for_smaller_step())
            || matches!(self, SolverError::OtherProcess { smaller_step: true })
    }
}
