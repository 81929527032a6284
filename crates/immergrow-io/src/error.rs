//! The output crate's error type.

use immergrow_geometry::GeometryError;
use immergrow_mesh::MeshError;
use std::path::PathBuf;

/// Everything that can go wrong when building or writing output.
///
/// Errors of file operations name the file; errors of the data name the field, cell or
/// parameter at fault.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// Creating, writing or renaming a file failed.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file that was to be written.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The output path does not end in a file name (e.g. `/` or `..`).
    #[error("cannot write {}: the path does not name a file", path.display())]
    NotAFile {
        /// The path given.
        path: PathBuf,
    },
    /// A field has the wrong number of values for the points or cells it belongs to.
    #[error("field `{name}` has {actual} values, {expected} expected ({tuples} tuples of {components})")]
    FieldLength {
        /// The field's name.
        name: String,
        /// Values expected: `tuples * components`.
        expected: usize,
        /// Values given.
        actual: usize,
        /// Points or cells the field belongs to.
        tuples: usize,
        /// Components per tuple.
        components: usize,
    },
    /// A field has a number of components other than 1 (scalar), 3 (vector) or 9 (tensor).
    #[error("field `{name}` has {components} components per tuple; 1, 3 or 9 are supported")]
    Components {
        /// The field's name.
        name: String,
        /// The number given.
        components: usize,
    },
    /// A value is NaN or infinite, which ASCII VTK files cannot hold.
    #[error("`{name}`: value {index} is {value}; only finite numbers can be written")]
    NonFinite {
        /// The field's name, or `points` for point coordinates, `time` for a time step.
        name: String,
        /// Position of the value in the flat array.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A field name is empty or already used by another field of the same points or cells.
    #[error("invalid field name `{name}`: {reason}")]
    FieldName {
        /// The name given.
        name: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A cell has the wrong number of nodes or refers to a point that does not exist.
    #[error("cell {cell}: {reason}")]
    Connectivity {
        /// Index of the cell (or triangle) in the order given.
        cell: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// A background-grid cell index is out of range or listed twice.
    #[error("background cell {cell}: {reason}")]
    BackgroundCell {
        /// The cell index given.
        cell: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// A parameter is out of range; names the parameter.
    #[error("invalid {name}: {reason}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// What is wrong with its value.
        reason: String,
    },
    /// The level-set polynomial of a cell could not be obtained or is not three-dimensional.
    #[error("level-set polynomial of cell {cell}: {source}")]
    Polynomial {
        /// The background cell.
        cell: usize,
        /// The underlying error.
        source: GeometryError,
    },
    /// A Lagrange space could not be built on the grid.
    #[error(transparent)]
    Mesh(#[from] MeshError),
}
