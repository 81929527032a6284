//! An adaptive embedded Runge–Kutta integrator: Dormand–Prince 5(4) (Dormand & Prince 1980,
//! "A family of embedded Runge–Kutta formulae", J. Comput. Appl. Math. 6, 19–26), the
//! fifth-order solution propagated (local extrapolation), the fourth-order one used for the
//! error estimate, first-same-as-last (the fifth-order weights are the last row of the
//! Runge–Kutta matrix, so the solution is the last stage's argument).
//!
//! Step-size control: per-component scale `atol + rtol · max(|yᵢ|, |ỹᵢ|)`, root-mean-square
//! error norm, accepted when the norm is ≤ 1, new step `h · clamp(0.9 · err^(−1/5), 0.2, 5)`
//! (no growth right after a rejection). A right-hand side that fails (returns `Err`) during a
//! trial step is treated as a rejected step with a four times smaller step; only if the step
//! size then underflows is its error returned.

/// Nodes cᵢ.
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];

/// Runge–Kutta matrix, row i holds a_{i,0..i}.
const A: [[f64; 6]; 7] = [
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];

/// Fifth- minus fourth-order weights: the local error estimate.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// Why an integration stopped.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum OdeError<E> {
    /// The right-hand side failed and smaller steps did not help.
    Rhs(E),
    /// The step size fell below round-off at `t`.
    StepSizeUnderflow { t: f64 },
    /// More than the allowed number of steps.
    TooManySteps { t: f64 },
}

/// Tolerances and limits of [`integrate`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Options {
    pub rtol: f64,
    pub atol: f64,
    pub max_steps: usize,
    /// First trial step; `None` picks one from the tolerances and the initial slope.
    pub initial_step: Option<f64>,
}

fn error_norm<const N: usize>(err: &[f64; N], y: &[f64; N], y_new: &[f64; N], opts: &Options) -> f64 {
    let mut sum = 0.0;
    for i in 0..N {
        let scale = opts.atol + opts.rtol * y[i].abs().max(y_new[i].abs());
        sum += (err[i] / scale).powi(2);
    }
    (sum / N as f64).sqrt()
}

/// Integrates y′ = f(t, y) from `t0` to `t1 ≥ t0`, starting at `y0`; `observer(t, y, y′)` is
/// called at `t0` and after every accepted step (the last call is at exactly `t1`). Returns
/// y(t1).
pub(crate) fn integrate<const N: usize, F, Er, O>(
    mut rhs: F,
    t0: f64,
    y0: [f64; N],
    t1: f64,
    opts: &Options,
    mut observer: O,
) -> Result<[f64; N], OdeError<Er>>
where
    F: FnMut(f64, &[f64; N]) -> Result<[f64; N], Er>,
    O: FnMut(f64, &[f64; N], &[f64; N]),
{
    let mut t = t0;
    let mut y = y0;
    let mut k0 = rhs(t, &y).map_err(OdeError::Rhs)?;
    observer(t, &y, &k0);
    let span = t1 - t0;
    if span.is_nan() || span <= 0.0 {
        return Ok(y);
    }
    let mut h = match opts.initial_step {
        Some(h) if h > 0.0 => h,
        _ => {
            // Hairer–Nørsett–Wanner's first guess: h ≈ 0.01 ‖y‖/‖y′‖, capped by the tolerance.
            let zero = [0.0; N];
            let d0 = error_norm(&y, &zero, &y, opts);
            let d1 = error_norm(&k0, &zero, &y, opts);
            if d0 < 1e-5 || d1 < 1e-5 {
                1e-6 * span
            } else {
                0.01 * d0 / d1
            }
        }
    }
    .min(span);
    let mut last_rejected = false;
    let mut last_rhs_error: Option<Er> = None;
    let mut steps = 0usize;
    loop {
        if steps >= opts.max_steps {
            return Err(OdeError::TooManySteps { t });
        }
        steps += 1;
        let remaining = t1 - t;
        let last = h >= remaining;
        if last {
            h = remaining;
        }
        if h <= 16.0 * f64::EPSILON * t.abs().max(span) {
            return Err(match last_rhs_error {
                Some(e) => OdeError::Rhs(e),
                None => OdeError::StepSizeUnderflow { t },
            });
        }
        match try_step(&mut rhs, t, &y, &k0, h) {
            Err(e) => {
                last_rhs_error = Some(e);
                h *= 0.25;
                last_rejected = true;
            }
            Ok((y_new, k_new, err)) => {
                let norm = error_norm(&err, &y, &y_new, opts);
                if norm.is_finite() && norm <= 1.0 {
                    t = if last { t1 } else { t + h };
                    y = y_new;
                    k0 = k_new;
                    last_rhs_error = None;
                    observer(t, &y, &k0);
                    if last {
                        return Ok(y);
                    }
                    let mut factor = if norm == 0.0 { 5.0 } else { 0.9 * norm.powf(-0.2) };
                    factor = factor.clamp(0.2, 5.0);
                    if last_rejected {
                        factor = factor.min(1.0);
                    }
                    h *= factor;
                    last_rejected = false;
                } else {
                    let factor = if norm.is_finite() {
                        (0.9 * norm.powf(-0.2)).clamp(0.1, 0.9)
                    } else {
                        0.25
                    };
                    h *= factor;
                    last_rejected = true;
                }
            }
        }
    }
}

/// One trial step: returns the fifth-order solution, its derivative (the FSAL stage) and the
/// error estimate.
#[allow(clippy::type_complexity)]
fn try_step<const N: usize, F, Er>(
    rhs: &mut F,
    t: f64,
    y: &[f64; N],
    k0: &[f64; N],
    h: f64,
) -> Result<([f64; N], [f64; N], [f64; N]), Er>
where
    F: FnMut(f64, &[f64; N]) -> Result<[f64; N], Er>,
{
    let mut k = [[0.0; N]; 7];
    k[0] = *k0;
    for stage in 1..7 {
        let mut ys = *y;
        for (j, kj) in k.iter().enumerate().take(stage) {
            let a = A[stage][j];
            if a != 0.0 {
                for i in 0..N {
                    ys[i] += h * a * kj[i];
                }
            }
        }
        if stage == 6 {
            // The last stage is evaluated at the new solution (FSAL).
            k[6] = rhs(t + h, &ys)?;
            let mut err = [0.0; N];
            for (j, kj) in k.iter().enumerate() {
                for i in 0..N {
                    err[i] += h * E[j] * kj[i];
                }
            }
            return Ok((ys, k[6], err));
        }
        k[stage] = rhs(t + C[stage] * h, &ys)?;
    }
    unreachable!("the stage loop returns at its last stage")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts(tol: f64) -> Options {
        Options {
            rtol: tol,
            atol: tol,
            max_steps: 1_000_000,
            initial_step: None,
        }
    }

    #[test]
    fn exponential_and_oscillator_to_tolerance() {
        let y = integrate(
            |_, y: &[f64; 1]| Ok::<_, ()>([y[0]]),
            0.0,
            [1.0],
            2.0,
            &opts(1e-12),
            |_, _, _| {},
        )
        .unwrap();
        assert!((y[0] - 2f64.exp()).abs() < 1e-10, "{}", y[0] - 2f64.exp());
        let y = integrate(
            |_, y: &[f64; 2]| Ok::<_, ()>([y[1], -y[0]]),
            0.0,
            [0.0, 1.0],
            10.0,
            &opts(1e-13),
            |_, _, _| {},
        )
        .unwrap();
        assert!((y[0] - 10f64.sin()).abs() < 1e-11 && (y[1] - 10f64.cos()).abs() < 1e-11);
    }

    #[test]
    fn tableau_is_consistent() {
        for (row, c) in A.iter().zip(C) {
            assert!((row.iter().sum::<f64>() - c).abs() < 1e-15);
        }
        assert!(E.iter().sum::<f64>().abs() < 1e-16);
        // The propagated (fifth-order) weights are the last row of A (FSAL).
        assert!((A[6].iter().sum::<f64>() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn fifth_order_with_fixed_steps() {
        // Error of a single step of size h on y' = y scales like h⁶ (local order 5 + 1).
        let step_error = |h: f64| {
            let (y, _, _) = try_step(&mut |_, y: &[f64; 1]| Ok::<_, ()>([y[0]]), 0.0, &[1.0], &[1.0], h).unwrap();
            (y[0] - h.exp()).abs()
        };
        let ratio = step_error(0.2) / step_error(0.1);
        assert!(
            (ratio.log2() - 6.0).abs() < 0.2,
            "observed local order {}",
            ratio.log2()
        );
    }

    #[test]
    fn failing_rhs_is_reported() {
        let r = integrate(
            |t, y: &[f64; 1]| if t > 0.5 { Err("bad") } else { Ok([y[0]]) },
            0.0,
            [1.0],
            1.0,
            &opts(1e-8),
            |_, _, _| {},
        );
        assert_eq!(r, Err(OdeError::Rhs("bad")));
    }
}
