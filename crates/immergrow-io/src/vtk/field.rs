//! Named data arrays attached to points or cells.

use crate::IoError;

/// A named array of `components` numbers per point or per cell (a *tuple* each).
///
/// Components: 1 (scalar), 3 (vector, `x y z`) or 9 (tensor, row-major: `t[i][j]` is
/// component `3 i + j`, as ParaView reads it). Values are written as `Float64` with the
/// shortest decimal form that reads back to the same `f64`. Units are the caller's; name
/// fields with their symbol (`u`, `psi`, `sigma`) and document the units in the run's
/// output description.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    name: String,
    components: usize,
    values: Vec<f64>,
}

impl Field {
    /// One number per point or cell.
    pub fn scalar(name: impl Into<String>, values: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            components: 1,
            values,
        }
    }

    /// One vector per point or cell.
    pub fn vector(name: impl Into<String>, values: Vec<[f64; 3]>) -> Self {
        Self {
            name: name.into(),
            components: 3,
            values: values.into_iter().flatten().collect(),
        }
    }

    /// One 3×3 tensor per point or cell, `values[k][i][j]` = component (i, j) of tuple k.
    pub fn tensor(name: impl Into<String>, values: Vec<[[f64; 3]; 3]>) -> Self {
        Self {
            name: name.into(),
            components: 9,
            values: values.into_iter().flatten().flatten().collect(),
        }
    }

    /// A field from a flat array, `components` consecutive values per tuple.
    ///
    /// # Errors
    /// [`IoError::Components`] unless `components` is 1, 3 or 9;
    /// [`IoError::FieldLength`] if `values.len()` is not a multiple of `components`.
    pub fn from_components(name: impl Into<String>, components: usize, values: Vec<f64>) -> Result<Self, IoError> {
        let name = name.into();
        if !matches!(components, 1 | 3 | 9) {
            return Err(IoError::Components { name, components });
        }
        if values.len() % components != 0 {
            let tuples = values.len() / components + 1;
            return Err(IoError::FieldLength {
                name,
                expected: tuples * components,
                actual: values.len(),
                tuples,
                components,
            });
        }
        Ok(Self {
            name,
            components,
            values,
        })
    }

    /// The name written to the file.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Numbers per tuple: 1, 3 or 9.
    pub fn components(&self) -> usize {
        self.components
    }

    /// The values, tuple after tuple.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Number of tuples (points or cells covered).
    pub fn n_tuples(&self) -> usize {
        self.values.len() / self.components
    }

    /// The field whose tuple `k` is tuple `indices[k]` of this one (indices must be in range).
    pub(crate) fn gather(&self, indices: impl IntoIterator<Item = usize>) -> Field {
        let c = self.components;
        Field {
            name: self.name.clone(),
            components: c,
            values: indices
                .into_iter()
                .flat_map(|i| self.values[c * i..c * (i + 1)].iter().copied())
                .collect(),
        }
    }

    /// Checks that the field has `tuples` tuples and finite values.
    pub(crate) fn check_values(&self, tuples: usize) -> Result<(), IoError> {
        if self.values.len() != tuples * self.components {
            return Err(IoError::FieldLength {
                name: self.name.clone(),
                expected: tuples * self.components,
                actual: self.values.len(),
                tuples,
                components: self.components,
            });
        }
        check_finite(&self.name, &self.values)
    }

    /// Checks the name is not empty and not taken by one of `others`.
    pub(crate) fn check_name(&self, others: &[Field]) -> Result<(), IoError> {
        let reason = if self.name.is_empty() {
            "names must not be empty"
        } else if others.iter().any(|f| f.name == self.name) {
            "another field of the same points or cells has this name"
        } else {
            return Ok(());
        };
        Err(IoError::FieldName {
            name: self.name.clone(),
            reason,
        })
    }
}

/// Checks that every value is finite; `name` names the array in the error.
pub(crate) fn check_finite(name: &str, values: &[f64]) -> Result<(), IoError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(IoError::NonFinite {
            name: name.to_string(),
            index,
            value: values[index],
        }),
    }
}

/// Checks every coordinate of `points` is finite.
pub(crate) fn check_points(points: &[[f64; 3]]) -> Result<(), IoError> {
    check_finite("points", points.as_flattened())
}
