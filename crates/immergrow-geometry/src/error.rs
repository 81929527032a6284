//! The geometry crate's error type.

use crate::image::ImageError;

/// Everything that can go wrong when building or evaluating a geometry.
#[derive(Debug, thiserror::Error)]
pub enum GeometryError {
    /// A shape or construction parameter is out of range; names the parameter.
    #[error("invalid {name}: {reason}")]
    InvalidParameter {
        /// The parameter's name as a user would write it (e.g. `radius`).
        name: &'static str,
        /// What is wrong with its value.
        reason: String,
    },
    /// The coefficient vector does not match the space.
    #[error("{expected} level-set coefficients expected, {actual} given")]
    CoefficientCount {
        /// Number of nodes of the space.
        expected: usize,
        /// Length of the given vector.
        actual: usize,
    },
    /// A grid or space could not be built.
    #[error(transparent)]
    Mesh(#[from] immergrow_mesh::MeshError),
    /// A polynomial could not be built.
    #[error(transparent)]
    Polynomial(#[from] immergrow_quadrature::QuadratureError),
    /// A voxel image could not be read or is inconsistent.
    #[error(transparent)]
    Image(#[from] ImageError),
}
