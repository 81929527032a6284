//! The cases where cut-cell quadrature is known to stumble, measured with our rules: the
//! numbers to compare with deal.II 9.4's `NonMatching::QuadratureGenerator` (see
//! docs/quadrature.md for both side by side).
//!
//! 1. A plane on a grid plane: x = 0.5 on the 8³ grid of the unit cube (area 1, once).
//! 2. A small cap: the unit ball centred at (0.5, 0.5, −1 + ε) pokes into [0,1]³ by ε
//!    through z = 0; exact volume π ε² (3 − ε)/3 (the cut fraction), area 2π ε. Cut
//!    fractions 1e-4 .. 1e-16, i.e. ε ≈ √(fraction/π).
//! 3. The golden case: the unit ball on 12³ cells of [−1.035, 1.035]³.
//!
//! Run: `cargo run --release --example quadrature_extremes`

use immergrow::geometry::{CellRules, DiscreteLevelSet, HalfSpace, RuleOptions};
use immergrow::mesh::{Grid, LagrangeSpace};
use immergrow::quadrature::bernstein::Bernstein;
use immergrow::quadrature::{CutQuadrature, Phase, Saye};
use std::f64::consts::PI;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("1. Plane x = 0.5 on the 8^3 grid of the unit cube (exact area 1, volume 0.5)");
    let grid = Grid::new([0.0; 3], [1.0; 3], [8; 3])?;
    let plane = HalfSpace::new([0.5, 0.0, 0.0], [1.0, 0.0, 0.0])?;
    for degree in [1, 2] {
        let f_h = DiscreteLevelSet::interpolate(LagrangeSpace::new(grid.clone(), degree)?, &plane);
        for q in [1, 2, 4] {
            let rules = CellRules::build(&grid, &f_h, &Saye::new(q)?, RuleOptions::default())?;
            println!(
                "   Q{degree} q={q}: cut cells {:3}  area {:.15}  volume {:.15}",
                rules.cut_cells().len(),
                rules.total_area(),
                rules.total_volume()
            );
        }
    }

    println!("\n2. Cap through a cell face, by cut fraction: relative errors volume / area");
    print!("   {:>8} {:>8}", "fraction", "eps");
    let orders = [1, 2, 4, 8, 16];
    for q in orders {
        print!(" {:>19}", format!("q={q}"));
    }
    println!();
    for fraction in [1e-4, 1e-8, 1e-12, 1e-16] {
        let eps: f64 = (fraction / PI).sqrt();
        let psi = Bernstein::interpolate(3, &[2, 2, 2], |t| {
            1.0 - (t[0] - 0.5).powi(2) - (t[1] - 0.5).powi(2) - (t[2] + 1.0 - eps).powi(2)
        })?;
        let (v_exact, a_exact) = (PI * eps * eps * (3.0 - eps) / 3.0, 2.0 * PI * eps);
        print!("   {fraction:>8.0e} {eps:>8.1e}");
        for q in orders {
            let saye = Saye::new(q)?;
            let v = saye.volume(&psi, &[0.0; 3], &[1.0; 3], Phase::Inside)?.measure();
            let a = saye.surface(&psi, &[0.0; 3], &[1.0; 3])?.measure();
            print!(
                " {:>9.1e}/{:<9.1e}",
                (v - v_exact).abs() / v_exact,
                (a - a_exact).abs() / a_exact
            );
        }
        println!();
    }
    println!("   (floor: the coefficients of ψ fix the cap depth only to ~1e-16, a relative 1e-16/eps)");

    println!("\n3. Unit ball, 12^3 cells of [-1.035, 1.035]^3, psi = 1 - |x|^2 exact per cell");
    let n = 12;
    let h = 2.07 / n as f64;
    let mut cells = Vec::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let lo = [-1.035 + i as f64 * h, -1.035 + j as f64 * h, -1.035 + k as f64 * h];
                let hi = [lo[0] + h, lo[1] + h, lo[2] + h];
                let p = Bernstein::interpolate(3, &[2; 3], |t| {
                    1.0 - (0..3).map(|a| (lo[a] + t[a] * h).powi(2)).sum::<f64>()
                })?;
                cells.push((p, lo, hi));
            }
        }
    }
    for q in [2, 4] {
        let saye = Saye::new(q)?;
        let (mut v, mut a) = (0.0, 0.0);
        for (p, lo, hi) in &cells {
            v += saye.volume(p, lo, hi, Phase::Inside)?.measure();
            a += saye.surface(p, lo, hi)?.measure();
        }
        println!("   q={q}: volume/pi = {:.8}  area/pi = {:.8}", v / PI, a / PI);
    }
    Ok(())
}
