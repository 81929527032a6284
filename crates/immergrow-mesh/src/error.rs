//! The error type of this crate.

use thiserror::Error;

/// Everything that can go wrong when building grids, bases and spaces from user input.
///
/// Every message names the offending value so that a bad configuration file can be fixed
/// without reading the source.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MeshError {
    /// The spatial dimension `D` is zero; grids and bases need at least one axis.
    #[error("spatial dimension must be at least 1, got D = 0")]
    ZeroDimension,

    /// The bounds along an axis are not finite with `min < max` (or their difference overflows).
    #[error(
        "invalid bounds on axis {axis}: min = {min}, max = {max} \
         (need finite min < max with a finite extent max - min)"
    )]
    InvalidBounds {
        /// Axis (0-based) whose bounds are bad.
        axis: usize,
        /// Lower bound as given.
        min: f64,
        /// Upper bound as given.
        max: f64,
    },

    /// An axis was given zero cells.
    #[error("axis {axis} has 0 cells; every axis needs at least 1 cell")]
    ZeroCells {
        /// Axis (0-based) with zero cells.
        axis: usize,
    },

    /// Cells are so small relative to the coordinates' magnitude that cell faces
    /// cannot be told apart in floating point.
    #[error(
        "cell size {cell_size} on axis {axis} is too small to resolve at coordinate \
         magnitude {magnitude} (need cell size >= {min_ratio} * magnitude)"
    )]
    CellsTooSmall {
        /// Axis (0-based) with unresolvable cells.
        axis: usize,
        /// Cell size `(max - min) / cells` on that axis.
        cell_size: f64,
        /// `max(|min|, |max|)` on that axis.
        magnitude: f64,
        /// Smallest admissible ratio `cell_size / magnitude`.
        min_ratio: f64,
    },

    /// The total number of cells does not fit in `usize`.
    #[error("total number of cells for cells per axis {cells:?} overflows usize")]
    TooManyCells {
        /// Cells per axis as given.
        cells: Vec<usize>,
    },

    /// The total number of nodes (of a basis or a space) does not fit in `usize`.
    #[error("total number of nodes for nodes per axis {nodes_per_axis:?} overflows usize")]
    TooManyNodes {
        /// Nodes per axis that were requested.
        nodes_per_axis: Vec<usize>,
    },

    /// The polynomial degree is outside the supported range.
    #[error("Lagrange degree {degree} is not supported; need 1 <= degree <= {max}")]
    InvalidDegree {
        /// Degree as given.
        degree: usize,
        /// Largest supported degree.
        max: usize,
    },

    /// A box-face name could not be parsed.
    #[error("unknown box face name {name:?}; expected one of x_min, x_max, y_min, y_max, z_min, z_max")]
    UnknownFaceName {
        /// Name as given.
        name: String,
    },

    /// A box face refers to an axis the grid does not have.
    #[error("box face {face} is normal to axis {axis}, but the grid has only {dim} axes")]
    FaceAxisOutOfRange {
        /// Display name of the face.
        face: String,
        /// Axis of the face.
        axis: usize,
        /// Spatial dimension of the grid.
        dim: usize,
    },
}
