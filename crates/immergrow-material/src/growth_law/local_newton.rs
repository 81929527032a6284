//! The scalar Newton iteration that solves the implicit Euler growth update at one point.

use crate::error::{require_positive, MaterialError};

/// Relative size of a Newton update below which x is as accurate as f64 allows.
const ROUND_OFF_STEP: f64 = 4.0 * f64::EPSILON;

/// Settings of the local Newton iteration for R(ϑ) = 0 (the implicit Euler residual, which
/// is dimensionless like ϑ): converged when |R| ≤ `tolerance`, or when the Newton update
/// |R/R′| falls below 4ε |ϑ| (R at its round-off floor, ϑ exact to a few ulps); more than
/// `max_iterations` Newton updates give [`MaterialError::LocalNewtonDiverged`] carrying the
/// last residual.
///
/// The iteration is safeguarded: the root is bracketed in [ϑ_n, ϑ_max] (R(ϑ_n) < 0 < R(ϑ_max)
/// whenever growth is active), and a Newton step that leaves the current bracket, or a
/// non-finite or zero slope, is replaced by bisection. Near the root the steps are pure
/// Newton steps, so convergence is quadratic.
///
/// ```
/// use immergrow_material::LocalNewton;
///
/// let newton = LocalNewton::new(1e-12, 25).unwrap();
/// assert_eq!(newton, LocalNewton::default());
/// assert!(LocalNewton::new(0.0, 25).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalNewton {
    tolerance: f64,
    max_iterations: u32,
}

impl Default for LocalNewton {
    /// |R| ≤ 1e-12 within 25 updates.
    fn default() -> Self {
        Self {
            tolerance: 1e-12,
            max_iterations: 25,
        }
    }
}

impl LocalNewton {
    /// Settings with `tolerance` > 0 (finite) on |R| and `max_iterations` ≥ 1.
    pub fn new(tolerance: f64, max_iterations: u32) -> Result<Self, MaterialError> {
        let tolerance = require_positive("tolerance", tolerance)?;
        if max_iterations == 0 {
            return Err(MaterialError::InvalidParameter {
                name: "max_iterations",
                value: 0.0,
                requirement: "at least 1".to_string(),
            });
        }
        Ok(Self {
            tolerance,
            max_iterations,
        })
    }

    /// The tolerance on |R|.
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    /// The cap on Newton updates.
    pub fn max_iterations(&self) -> u32 {
        self.max_iterations
    }

    /// Solves R(x) = 0 in the bracket (`lower`, `upper`) starting from `lower`, where
    /// `residual(x)` returns (R, dR/dx) and R(lower) < 0 < R(upper). Returns the root and the
    /// slope there; `observer` receives |R| of every iterate.
    pub(crate) fn solve(
        &self,
        mut residual: impl FnMut(f64) -> Result<(f64, f64), MaterialError>,
        lower: f64,
        upper: f64,
        observer: &mut impl FnMut(f64),
    ) -> Result<(f64, f64), MaterialError> {
        let (mut lo, mut hi) = (lower, upper);
        let mut x = lower;
        let mut iteration = 0;
        loop {
            let (r, slope) = residual(x)?;
            if !r.is_finite() {
                return Err(MaterialError::NonFinite {
                    quantity: "growth residual",
                });
            }
            observer(r.abs());
            let step = r / slope;
            // Converged: |R| within tolerance, or R at its round-off floor (a steep R, e.g.
            // dt k φ_ϑ ≫ 1, cannot get below slope × ε|x|), where the Newton update would not
            // move x by more than a few ulps.
            if r.abs() <= self.tolerance || (slope.is_finite() && step.abs() <= ROUND_OFF_STEP * x.abs().max(1.0)) {
                return Ok((x, slope));
            }
            if iteration == self.max_iterations {
                log::debug!(
                    "local growth Newton stopped after {iteration} updates, |R| = {:e}",
                    r.abs()
                );
                return Err(MaterialError::LocalNewtonDiverged {
                    iterations: iteration,
                    residual: r.abs(),
                    theta: x,
                });
            }
            if r < 0.0 {
                lo = x;
            } else {
                hi = x;
            }
            let newton = x - step;
            x = if slope.is_finite() && slope != 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            iteration += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_a_bracketed_root_quadratically() {
        let newton = LocalNewton::new(1e-14, 20).unwrap();
        let mut history = Vec::new();
        let (x, slope) = newton
            .solve(|x| Ok((x * x * x - 2.0, 3.0 * x * x)), 1.0, 2.0, &mut |r| {
                history.push(r)
            })
            .unwrap();
        assert!((x - 2f64.cbrt()).abs() < 1e-14);
        assert!((slope - 3.0 * x * x).abs() < 1e-12);
        for w in history.windows(2).filter(|w| w[1] > 1e-13) {
            assert!(w[1] / (w[0] * w[0]) < 10.0, "{history:?}");
        }
    }

    #[test]
    fn bisects_when_newton_leaves_the_bracket() {
        // atan has Newton steps that overshoot from far away; the bracket keeps them in check.
        let newton = LocalNewton::default();
        let (x, _) = newton
            .solve(
                |x| Ok(((x - 3.0).atan(), 1.0 / (1.0 + (x - 3.0).powi(2)))),
                -20.0,
                30.0,
                &mut |_| {},
            )
            .unwrap();
        assert!((x - 3.0).abs() < 1e-12);
    }

    #[test]
    fn reports_the_residual_when_the_cap_is_hit() {
        let newton = LocalNewton::new(1e-15, 1).unwrap();
        let err = newton
            .solve(|x| Ok((x.exp() - 10.0, x.exp())), 0.0, 5.0, &mut |_| {})
            .unwrap_err();
        match err {
            MaterialError::LocalNewtonDiverged {
                iterations: 1,
                residual,
                ..
            } => assert!(residual > 1e-15),
            other => panic!("unexpected {other}"),
        }
    }
}
