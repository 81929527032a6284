//! immergrow-quadrature on its own, inside another code's mesh: integrate over the ball
//! |x| < 1 on a graded, user-owned grid of boxes (no immergrow mesh or geometry crate). For
//! every box the user writes the level set ψ = 1 − |x| as a Bernstein polynomial on that box
//! (interpolated at degree 4) and asks Saye's method for the volume rule of {ψ > 0} and the
//! surface rule of {ψ = 0}; the sums are compared with the exact volume 4π/3, area 4π and
//! second moment ∫ x² dV = 4π/15.
//!
//!   cargo run --release -p immergrow-quadrature --example own_cells

use immergrow_quadrature::bernstein::Bernstein;
use immergrow_quadrature::{CutQuadrature, Phase, Saye};

/// The user's own graded 1D breakpoints on [−1.2, 1.2]: finer near |x| = 1.
fn breakpoints(n: usize) -> Vec<f64> {
    (0..=n)
        .map(|i| {
            let s = -1.0 + 2.0 * i as f64 / n as f64;
            1.2 * s.signum() * s.abs().powf(0.8)
        })
        .collect()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let pi = std::f64::consts::PI;
    let (volume, area, moment) = (4.0 * pi / 3.0, 4.0 * pi, 4.0 * pi / 15.0);
    println!(
        "{:>5} {:>6} {:>12} {:>12} {:>12} {:>9}",
        "order", "boxes", "volume err", "area err", "x^2 err", "seconds"
    );
    for n in [6, 12] {
        let b = breakpoints(n);
        for order in [2, 3, 4, 6] {
            let saye = Saye::new(order)?;
            let clock = std::time::Instant::now();
            let (mut v, mut a, mut m) = (0.0, 0.0, 0.0);
            for k in 0..n {
                for j in 0..n {
                    for i in 0..n {
                        let lo = [b[i], b[j], b[k]];
                        let hi = [b[i + 1], b[j + 1], b[k + 1]];
                        // ψ on the box, as a function of the box's local coordinates ξ ∈ [0, 1]³.
                        let psi = Bernstein::interpolate(3, &[4, 4, 4], |xi| {
                            let x: Vec<f64> = (0..3).map(|d| lo[d] + xi[d] * (hi[d] - lo[d])).collect();
                            1.0 - (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
                        })?;
                        let rule = saye.volume(&psi, &lo, &hi, Phase::Inside)?;
                        for (q, w) in rule.weights.iter().enumerate() {
                            let x = &rule.points[3 * q..3 * q + 3];
                            v += w;
                            m += w * x[0] * x[0];
                        }
                        a += saye.surface(&psi, &lo, &hi)?.weights.iter().sum::<f64>();
                    }
                }
            }
            println!(
                "{:>5} {:>6} {:>12.3e} {:>12.3e} {:>12.3e} {:>9.3}",
                order,
                n * n * n,
                (v - volume).abs() / volume,
                (a - area).abs() / area,
                (m - moment).abs() / moment,
                clock.elapsed().as_secs_f64()
            );
        }
    }
    Ok(())
}
