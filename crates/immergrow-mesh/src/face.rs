//! Faces: faces of the whole box ([`BoxFace`]) and faces between two cells ([`InteriorFace`]).

use std::fmt;

use crate::MeshError;

/// A face of the whole grid box, normal to an axis (0-based: 0 = x, 1 = y, 2 = z).
///
/// `Min(a)` is the face `x_a = min[a]`, `Max(a)` the face `x_a = max[a]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BoxFace {
    /// The face at the lower bound of the given axis.
    Min(usize),
    /// The face at the upper bound of the given axis.
    Max(usize),
}

const AXIS_NAMES: [&str; 3] = ["x", "y", "z"];

impl BoxFace {
    /// Parses `"x_min"`, `"x_max"`, `"y_min"`, `"y_max"`, `"z_min"` or `"z_max"`
    /// (exact, lower case), as used in configuration files.
    ///
    /// The axis is not checked against a dimension; use [`BoxFace::check_dimension`].
    pub fn from_name(name: &str) -> Result<Self, MeshError> {
        let unknown = || MeshError::UnknownFaceName { name: name.to_owned() };
        let (axis_name, side) = name.split_once('_').ok_or_else(unknown)?;
        let axis = AXIS_NAMES.iter().position(|&a| a == axis_name).ok_or_else(unknown)?;
        match side {
            "min" => Ok(Self::Min(axis)),
            "max" => Ok(Self::Max(axis)),
            _ => Err(unknown()),
        }
    }

    /// Axis (0-based) the face is normal to.
    pub fn axis(self) -> usize {
        match self {
            Self::Min(axis) | Self::Max(axis) => axis,
        }
    }

    /// Side of the box: 0 for `Min`, 1 for `Max` (same convention as [`crate::Grid::neighbour`]).
    pub fn side(self) -> usize {
        match self {
            Self::Min(_) => 0,
            Self::Max(_) => 1,
        }
    }

    /// Returns `self` if its axis exists in dimension `dim`, an error naming the face otherwise.
    pub fn check_dimension(self, dim: usize) -> Result<Self, MeshError> {
        if self.axis() < dim {
            Ok(self)
        } else {
            Err(MeshError::FaceAxisOutOfRange {
                face: self.to_string(),
                axis: self.axis(),
                dim,
            })
        }
    }
}

impl fmt::Display for BoxFace {
    /// Writes the name accepted by [`BoxFace::from_name`] (e.g. `y_max`);
    /// axes beyond z are written as `axis3_min` etc.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let side = if self.side() == 0 { "min" } else { "max" };
        match AXIS_NAMES.get(self.axis()) {
            Some(name) => write!(f, "{name}_{side}"),
            None => write!(f, "axis{}_{side}", self.axis()),
        }
    }
}

/// A face shared by two cells of a grid, normal to `axis`.
///
/// `lower` is the cell on the lower side (smaller coordinate along `axis`), `upper`
/// the cell on the upper side; `upper = lower + stride(axis)` in cell numbering.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct InteriorFace {
    /// Axis (0-based) the face is normal to; the face normal from `lower` to `upper` is `+e_axis`.
    pub axis: usize,
    /// Cell index on the lower side.
    pub lower: usize,
    /// Cell index on the upper side.
    pub upper: usize,
}
