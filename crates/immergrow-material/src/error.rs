//! The one error type of the crate.

use thiserror::Error;

/// Everything that can go wrong in a constitutive evaluation.
///
/// Two families, which a caller tells apart with [`MaterialError::calls_for_smaller_step`]:
/// - *bad set-up* (a parameter, a direction or a frame out of range, a coupled field the
///   problem does not provide): fix the input;
/// - *bad state* (an inverted element, a non-finite value, a local Newton iteration that did
///   not converge): the global Newton solver should cut its load or time step and retry.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MaterialError {
    /// A material, growth or solver parameter outside its admissible range.
    #[error("invalid parameter {name} = {value}: must be {requirement}")]
    InvalidParameter {
        /// The parameter as the constructors name it (`mu`, `lambda`, `kappa`, `theta`, `k0`, `dt`, ...).
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// What the value must satisfy.
        requirement: String,
    },
    /// A NaN or an infinity in an input (`F`, `C_e`) or in a computed quantity.
    #[error("non-finite value (NaN or infinity) in {quantity}")]
    NonFinite {
        /// Which quantity (`F`, `C_e`, `growth residual`, ...).
        quantity: &'static str,
    },
    /// A volume ratio J = det F, Jₑ = det Fₑ or det Cₑ = Jₑ² that is not positive: the
    /// deformation inverts matter, the energy is undefined (ln Jₑ).
    #[error("volume ratio {name} = {value} is not positive: the element is inverted")]
    NonPositiveJacobian {
        /// `J`, `J_e` or `det C_e`.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A growth direction whose length is not 1 (within 1e-6).
    #[error("growth direction {name} has length {norm}, expected a unit vector")]
    NotUnitDirection {
        /// `d0` (fibre) or `d1`, `d2`, `d3` (frame).
        name: &'static str,
        /// Its Euclidean length.
        norm: f64,
    },
    /// An orthotropic frame {d₁, d₂, d₃} that is not orthonormal (within 1e-6).
    #[error("growth frame is not orthonormal: max |d_a . d_b - delta_ab| = {deviation}")]
    NonOrthonormalFrame {
        /// The largest deviation of the Gram matrix from the identity.
        deviation: f64,
    },
    /// A growth law given a state whose growth tensor it cannot evolve.
    #[error("{law} needs a {expected} growth tensor, the state holds a {found} one")]
    IncompatibleGrowthTensor {
        /// The growth law.
        law: &'static str,
        /// The growth tensor kind(s) it works with.
        expected: &'static str,
        /// The kind found in the state.
        found: &'static str,
    },
    /// A list of growth variables of the wrong length for its growth tensor.
    #[error("the growth tensor has {expected} growth variable(s), {found} given")]
    WrongVariableCount {
        /// Variables of the growth tensor (1 isotropic and fibre, 3 orthotropic).
        expected: usize,
        /// Variables given.
        found: usize,
    },
    /// A growth law that reads a coupled scalar field (a nutrient concentration, ...) at its
    /// index in the fields the problem couples to the mechanics, given fewer fields than that
    /// (none at all through [`GrowthLaw::update`](crate::GrowthLaw::update)).
    #[error("{law} needs the coupled field '{field}' (index {index}), the problem couples {given} field(s)")]
    MissingField {
        /// The growth law.
        law: &'static str,
        /// The field it reads (`concentration`, ...).
        field: &'static str,
        /// Its index in the coupled fields.
        index: usize,
        /// The number of fields given.
        given: usize,
    },
    /// The local Newton iteration of the implicit Euler growth update hit its iteration cap.
    #[error(
        "local Newton iteration of the growth update did not converge in {iterations} iterations: \
         residual {residual:e} at theta = {theta}"
    )]
    LocalNewtonDiverged {
        /// Newton updates performed.
        iterations: u32,
        /// |R(ϑ)| of the last iterate (dimensionless, like ϑ).
        residual: f64,
        /// The last iterate ϑ.
        theta: f64,
    },
}

impl MaterialError {
    /// True for errors of the *state* (inverted element, non-finite value, local Newton
    /// failure), after which a global Newton solver should cut its step and retry; false for
    /// errors of the set-up (including [`MaterialError::MissingField`]), which no step size
    /// can cure.
    pub fn calls_for_smaller_step(&self) -> bool {
        matches!(
            self,
            MaterialError::NonFinite { .. }
                | MaterialError::NonPositiveJacobian { .. }
                | MaterialError::LocalNewtonDiverged { .. }
        )
    }
}

/// Checks `value` is finite and positive, else [`MaterialError::InvalidParameter`] naming it.
pub(crate) fn require_positive(name: &'static str, value: f64) -> Result<f64, MaterialError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(MaterialError::InvalidParameter {
            name,
            value,
            requirement: "positive and finite".to_string(),
        })
    }
}

/// Checks `value` is finite, else [`MaterialError::InvalidParameter`] naming it.
pub(crate) fn require_finite(name: &'static str, value: f64) -> Result<f64, MaterialError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(MaterialError::InvalidParameter {
            name,
            value,
            requirement: "finite".to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_parameter_and_its_value() {
        let e = require_positive("mu", -2.5).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("mu") && text.contains("-2.5"), "{text}");
        assert!(!e.calls_for_smaller_step());
    }

    #[test]
    fn a_missing_coupled_field_is_a_set_up_error_naming_the_field() {
        let e = MaterialError::MissingField {
            law: "nutrient-driven growth",
            field: "concentration",
            index: 0,
            given: 0,
        };
        assert_eq!(
            e.to_string(),
            "nutrient-driven growth needs the coupled field 'concentration' (index 0), \
             the problem couples 0 field(s)"
        );
        assert!(!e.calls_for_smaller_step());
    }

    #[test]
    fn state_errors_call_for_a_smaller_step() {
        assert!(MaterialError::NonPositiveJacobian {
            name: "J_e",
            value: -0.1
        }
        .calls_for_smaller_step());
        assert!(MaterialError::NonFinite { quantity: "F" }.calls_for_smaller_step());
        assert!(MaterialError::LocalNewtonDiverged {
            iterations: 3,
            residual: 1.0,
            theta: 1.2
        }
        .calls_for_smaller_step());
    }
}
