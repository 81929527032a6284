//! The error type of the solver crate.

use immergrow_linalg::LinalgError;
use immergrow_material::MaterialError;
use immergrow_mesh::MeshError;

/// Everything that can go wrong in degree-of-freedom numbering, assembly and Newton.
#[derive(Debug, thiserror::Error)]
pub enum SolverError {
    /// A symmetry face name or the mesh was rejected.
    #[error("mesh: {0}")]
    Mesh(#[from] MeshError),
    /// The rules, space and grid do not fit together (a case no typed variant names).
    #[error("inconsistent input: {0}")]
    Inconsistent(String),
    /// A vector (displacement, initial guess, values of a pattern) has the wrong length.
    #[error("{what} has {len} entries, {expected} expected")]
    LengthMismatch {
        /// What the vector is.
        what: &'static str,
        /// Its length.
        len: usize,
        /// The length expected (the number of dofs, of pattern entries, …).
        expected: usize,
    },
    /// A matrix entry falls outside the tangent's sparsity pattern (a term added couplings
    /// it did not declare).
    #[error("entry ({row}, {col}) outside the sparsity pattern{hint}")]
    OutsidePattern {
        /// Row (dof).
        row: usize,
        /// Column (dof).
        col: usize,
        /// The likely cause, or empty.
        hint: &'static str,
    },
    /// A term needs cell rules that were not built.
    #[error("{term} needs {rules}")]
    MissingRules {
        /// The term (the α-method, an embedded condition, a surface load, contact).
        term: &'static str,
        /// The rules it needs and how to build them.
        rules: &'static str,
    },
    /// A feature that a distributed run does not support.
    #[error("{feature} is not supported in a distributed run")]
    NotDistributed {
        /// The feature.
        feature: &'static str,
    },
    /// The map to the original configuration (staged growth) is singular in a cell: the
    /// mapped body folded over there.
    #[error("the map to the original configuration is singular in cell {cell}")]
    SingularReferenceMap {
        /// Background cell index.
        cell: usize,
    },
    /// A field that must be finite is not (the displacement mapped to the next stage, …).
    #[error("{what} is not finite")]
    NotFinite {
        /// The field.
        what: &'static str,
    },
    /// There is no active cell (the body misses the grid, or the mapping lost it).
    #[error("no active cell: {context}")]
    NoActiveCells {
        /// Where none was found.
        context: &'static str,
    },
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
    /// A sum over the processes of a distributed run failed.
    #[error("communication failed: {0}")]
    Communication(String),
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

/// Each error of the linear algebra as the solver's variant of the same name and message
/// (a communication failure is a failure on another process's side of the sum).
impl From<LinalgError> for SolverError {
    fn from(e: LinalgError) -> Self {
        match e {
            LinalgError::LengthMismatch { what, len, expected } => SolverError::LengthMismatch { what, len, expected },
            LinalgError::InvalidParameter { name, reason } => SolverError::InvalidParameter { name, reason },
            LinalgError::Inconsistent(message) => SolverError::Inconsistent(message),
            LinalgError::Failed(message) => SolverError::LinearSolver(message),
            LinalgError::Communication(message) => SolverError::Communication(message),
        }
    }
}
