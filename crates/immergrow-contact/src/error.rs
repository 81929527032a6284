//! The error type of the contact crate.

/// A rejected obstacle or contact parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ContactError {
    /// A parameter is out of range (name, value and why).
    #[error("invalid contact parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// The rejected value, as given.
        value: String,
        /// Why it is rejected.
        reason: &'static str,
    },
}

pub(crate) fn check_positive(name: &'static str, value: f64) -> Result<f64, ContactError> {
    if value > 0.0 && value.is_finite() {
        Ok(value)
    } else {
        Err(ContactError::InvalidParameter {
            name,
            value: value.to_string(),
            reason: "must be a positive, finite number",
        })
    }
}

pub(crate) fn check_finite(name: &'static str, value: [f64; 3]) -> Result<[f64; 3], ContactError> {
    if value.iter().all(|v| v.is_finite()) {
        Ok(value)
    } else {
        Err(ContactError::InvalidParameter {
            name,
            value: format!("{value:?}"),
            reason: "every component must be finite",
        })
    }
}
