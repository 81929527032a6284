//! The growth rate function k(ϑ) of the evolving laws (docs/model.md (M13); Göktepe, Abilez, Kuhl 2010).

use crate::error::{require_positive, MaterialError};

/// k(ϑ) = k₀ ((ϑ_max − ϑ)/(ϑ_max − 1))^γ for ϑ ≤ ϑ_max, and 0 beyond: growth slows as ϑ
/// approaches the saturation ϑ_max, which it never exceeds.
///
/// Units: k₀ is the rate per unit stimulus (1/(Pa·s) for a stress stimulus, 1/s for a
/// stretch stimulus); ϑ_max > 1 and γ > 0 are dimensionless.
///
/// ```
/// use immergrow_material::GrowthRate;
///
/// let k = GrowthRate::new(0.5, 2.0, 3.0).unwrap(); // k₀ = 0.5, ϑ_max = 2, γ = 3
/// assert_eq!(k.value(1.0), 0.5);
/// assert_eq!(k.value(2.0), 0.0);
/// assert!(GrowthRate::new(0.5, 1.0, 3.0).is_err()); // ϑ_max must exceed 1
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GrowthRate {
    k0: f64,
    theta_max: f64,
    gamma: f64,
}

impl GrowthRate {
    /// The rate with k₀ (`k0`) > 0, saturation ϑ_max (`theta_max`) > 1 and exponent
    /// γ (`gamma`) > 0, all finite; otherwise [`MaterialError::InvalidParameter`].
    pub fn new(k0: f64, theta_max: f64, gamma: f64) -> Result<Self, MaterialError> {
        let k0 = require_positive("k0", k0)?;
        if !(theta_max.is_finite() && theta_max > 1.0) {
            return Err(MaterialError::InvalidParameter {
                name: "theta_max",
                value: theta_max,
                requirement: "finite and greater than 1".to_string(),
            });
        }
        let gamma = require_positive("gamma", gamma)?;
        Ok(Self { k0, theta_max, gamma })
    }

    /// k₀.
    pub fn k0(&self) -> f64 {
        self.k0
    }

    /// ϑ_max.
    pub fn theta_max(&self) -> f64 {
        self.theta_max
    }

    /// γ.
    pub fn gamma(&self) -> f64 {
        self.gamma
    }

    /// k(ϑ).
    pub fn value(&self, theta: f64) -> f64 {
        if theta >= self.theta_max {
            return 0.0;
        }
        self.k0 * ((self.theta_max - theta) / (self.theta_max - 1.0)).powf(self.gamma)
    }

    /// k′(ϑ) = −k₀ γ/(ϑ_max − 1) ((ϑ_max − ϑ)/(ϑ_max − 1))^(γ−1) for ϑ < ϑ_max, 0 beyond.
    pub fn derivative(&self, theta: f64) -> f64 {
        if theta >= self.theta_max {
            return 0.0;
        }
        let span = self.theta_max - 1.0;
        -self.k0 * self.gamma / span * ((self.theta_max - theta) / span).powf(self.gamma - 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivative_matches_finite_differences() {
        let k = GrowthRate::new(1.3, 2.5, 1.7).unwrap();
        let h = 1e-6;
        for theta in [0.8, 1.0, 1.6, 2.3] {
            let fd = (k.value(theta + h) - k.value(theta - h)) / (2.0 * h);
            assert!((fd - k.derivative(theta)).abs() < 1e-8, "theta = {theta}");
        }
    }

    #[test]
    fn parameters_are_validated() {
        assert!(GrowthRate::new(0.0, 2.0, 1.0).is_err());
        assert!(GrowthRate::new(1.0, 2.0, 0.0).is_err());
        assert!(GrowthRate::new(1.0, f64::NAN, 1.0)
            .unwrap_err()
            .to_string()
            .contains("theta_max"));
    }
}
