//! The zero of a function on an edge, by regula falsi with the Illinois modification.

/// Iterations at most; the Illinois method converges superlinearly, and a bisection step
/// is taken whenever the secant step leaves the bracket, so this bound is never reached
/// for well-behaved polynomials.
const MAX_ITERATIONS: usize = 100;

/// Which end of the bracket moved last.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Moved {
    Lower,
    Upper,
}

/// A zero of `f` on `[0, 1]`, given `f0 = f(0)` and `f1 = f(1)`.
///
/// The caller has decided from shared lattice signs that `f` changes sign on the edge;
/// when round-off makes `f0` and `f1` agree in sign here, the end with the smaller |f| is
/// returned (the zero sits at a lattice point). The result is the best point found: its
/// |f| is at most a few ulps of max(|f0|, |f1|) for a simple zero.
pub(crate) fn edge_zero(f: impl Fn(f64) -> f64, f0: f64, f1: f64) -> f64 {
    if f0 == 0.0 {
        return 0.0;
    }
    if f1 == 0.0 {
        return 1.0;
    }
    let mut best = if f0.abs() <= f1.abs() {
        (0.0, f0.abs())
    } else {
        (1.0, f1.abs())
    };
    if (f0 > 0.0) == (f1 > 0.0) {
        return best.0;
    }
    let tolerance = f64::EPSILON * f0.abs().max(f1.abs());
    let (mut a, mut b, mut fa, mut fb) = (0.0, 1.0, f0, f1);
    let mut last = None;
    for _ in 0..MAX_ITERATIONS {
        let secant = b - fb * (b - a) / (fb - fa);
        let t = if secant > a && secant < b {
            secant
        } else {
            0.5 * (a + b)
        };
        if !(t > a && t < b) {
            break; // the bracket holds two adjacent floating-point numbers
        }
        let ft = f(t);
        if ft.abs() < best.1 {
            best = (t, ft.abs());
        }
        if ft.abs() <= tolerance {
            break;
        }
        // Illinois: when the same end is kept twice, halve its value so that the secant
        // step does not stall on one side.
        if (ft > 0.0) == (fa > 0.0) {
            a = t;
            fa = ft;
            if last == Some(Moved::Lower) {
                fb *= 0.5;
            }
            last = Some(Moved::Lower);
        } else {
            b = t;
            fb = ft;
            if last == Some(Moved::Upper) {
                fa *= 0.5;
            }
            last = Some(Moved::Upper);
        }
    }
    best.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_of_a_cubic_is_found_to_round_off() {
        let f = |t: f64| (t - 0.3) * (1.0 + t * t) * 2.0;
        let t = edge_zero(f, f(0.0), f(1.0));
        assert!((t - 0.3).abs() < 1e-15, "{t}");
    }

    #[test]
    fn zero_of_a_flat_function_is_found() {
        // A multiple-like zero makes plain regula falsi crawl; Illinois does not.
        let f = |t: f64| (t - 0.9).powi(3) + 1e-9 * (t - 0.9);
        let t = edge_zero(f, f(0.0), f(1.0));
        assert!(f(t).abs() < 1e-15, "{t} {}", f(t));
    }

    #[test]
    fn exact_zeros_at_the_ends_are_returned() {
        assert_eq!(edge_zero(|t| t, 0.0, 1.0), 0.0);
        assert_eq!(edge_zero(|t| t - 1.0, -1.0, 0.0), 1.0);
        // Round-off disagreement with the caller's signs: the end nearest zero.
        assert_eq!(edge_zero(|t| 1.0 + t, 1e-17, 2.0), 0.0);
    }
}
