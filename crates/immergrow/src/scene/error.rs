//! [`SceneError`]: one error per problem, naming the file, the key, the value and the place.

use std::fmt;

/// What kind of problem a [`SceneError`] reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SceneErrorKind {
    /// The scene file could not be read.
    Io,
    /// The text is not valid TOML.
    Syntax,
    /// A key that the scene format does not know, or that does not apply here (e.g.
    /// `semi_axes` for a sphere).
    UnknownKey,
    /// A value of the wrong type or an unknown name (e.g. a string where a number belongs,
    /// `shape = "cube"`).
    WrongType,
    /// A key that must be given is missing.
    MissingKey,
    /// A value of the right type that is out of range or inconsistent (e.g. a negative
    /// radius, `min ≥ max`, an unknown box face).
    InvalidValue,
    /// An expression that does not parse.
    Expression,
    /// The body does not meet the mesh: outside the mesh box, or empty.
    Geometry,
    /// A voxel image that is missing or cannot be read.
    Image,
}

/// A problem in a scene file.
///
/// `key` is the dotted path of the offending key, with array indices in brackets
/// (`geometry.radius`, `geometry.parts[1].center`, `boundary.symmetry[0]`); it is empty for
/// problems of the whole file (I/O, TOML syntax). `line` and `column` are 1-based and point
/// at the offending value (or, for an unknown key, at the key); they are `None` for
/// defaults that were not written in the file and for scenes not read from text. (Lines and
/// columns are `u32` to keep the error small enough to return by value.)
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct SceneError {
    /// The scene file's name (or the source name given to [`super::Scene::from_toml_str`]).
    pub file: String,
    /// The dotted key path, e.g. `geometry.radius`.
    pub key: String,
    /// The offending value as written in the file (or as held by the scene), if any.
    pub value: Option<String>,
    /// 1-based line of the problem.
    pub line: Option<u32>,
    /// 1-based column (in characters) of the problem.
    pub column: Option<u32>,
    /// The kind of problem.
    pub kind: SceneErrorKind,
    /// What is wrong, in words.
    pub message: String,
}

impl fmt::Display for SceneError {
    /// `file:line:column: key = value: message`, leaving out what is unknown.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.file)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
            if let Some(column) = self.column {
                write!(f, ":{column}")?;
            }
        }
        f.write_str(": ")?;
        if !self.key.is_empty() {
            f.write_str(&self.key)?;
            if let Some(value) = &self.value {
                write!(f, " = {value}")?;
            }
            f.write_str(": ")?;
        }
        f.write_str(&self.message)
    }
}
