//! Implicit Euler for ϑ̇ = k(ϑ) ⟨φ(C, ϑ)⟩ at one point, shared by the evolving laws.

use super::{GrowthRate, LocalNewton};
use crate::error::MaterialError;
use nalgebra::Matrix3;

/// A growth stimulus φ at (C, ϑ) with its partial derivatives.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Stimulus {
    /// φ (Pa for stress stimuli, dimensionless for stretch stimuli).
    pub value: f64,
    /// ∂φ/∂ϑ at fixed C.
    pub d_theta: f64,
    /// ∂φ/∂C at fixed ϑ (symmetric).
    pub d_c: Matrix3<f64>,
}

/// One implicit Euler step ϑ_{n+1} = ϑ_n + dt k(ϑ_{n+1}) ⟨φ(C, ϑ_{n+1})⟩.
///
/// Returns `None` when ϑ does not move (dt = 0, φ(C, ϑ_n) ≤ 0, or ϑ_n ≥ ϑ_max), otherwise
/// ϑ_{n+1} and the consistent sensitivity ∂ϑ/∂C = −(∂R/∂ϑ)⁻¹ ∂R/∂C = dt k φ_C / R_ϑ of the
/// residual R(ϑ) = ϑ − ϑ_n − dt k(ϑ) φ(C, ϑ), whose slope is R_ϑ = 1 − dt (k′φ + k φ_ϑ).
///
/// Growth is active only when the trial stimulus φ(C, ϑ_n) is positive. Then R(ϑ_n) < 0 and
/// R(ϑ_max) = ϑ_max − ϑ_n > 0 (k(ϑ_max) = 0), so a root lies in (ϑ_n, ϑ_max); any root there
/// has φ = (ϑ − ϑ_n)/(dt k) ≥ 0, so dropping the Macaulay bracket inside the interval is exact.
pub(crate) fn implicit_euler_step(
    rate: &GrowthRate,
    newton: &LocalNewton,
    theta_n: f64,
    dt: f64,
    mut stimulus: impl FnMut(f64) -> Result<Stimulus, MaterialError>,
    observer: &mut impl FnMut(f64),
) -> Result<Option<(f64, Matrix3<f64>)>, MaterialError> {
    if !(dt.is_finite() && dt >= 0.0) {
        return Err(MaterialError::InvalidParameter {
            name: "dt",
            value: dt,
            requirement: "finite and non-negative".to_string(),
        });
    }
    let theta_max = rate.theta_max();
    if dt == 0.0 || theta_n >= theta_max {
        return Ok(None);
    }
    let trial = stimulus(theta_n)?;
    if !trial.value.is_finite() {
        return Err(MaterialError::NonFinite {
            quantity: "growth stimulus",
        });
    }
    if trial.value <= 0.0 {
        return Ok(None);
    }
    let mut last = trial;
    let (theta, slope) = newton.solve(
        |theta| {
            let s = if theta == theta_n { trial } else { stimulus(theta)? };
            last = s;
            let (k, dk) = (rate.value(theta), rate.derivative(theta));
            Ok((
                theta - theta_n - dt * k * s.value,
                1.0 - dt * (dk * s.value + k * s.d_theta),
            ))
        },
        theta_n,
        theta_max,
        observer,
    )?;
    if !(slope.is_finite() && slope != 0.0) {
        return Err(MaterialError::NonFinite {
            quantity: "slope of the growth residual",
        });
    }
    // `last` is the stimulus at the converged ϑ: the solver returns its last iterate.
    Ok(Some((theta, last.d_c * (dt * rate.value(theta) / slope))))
}
