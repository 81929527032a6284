//! The nutrient field on the immersed grid against its references (docs/benchmarks.md,
//! "Nutrient transport"): the eighth of a ball of radius R = 1 on [0, 1.25]³ with
//! c = c∞ on its surface (Nitsche) and the ghost penalty, d = 1.
//!
//! 1. Linear uptake d Δc = β c against c(r) = c∞ R sinh(αr) / (r sinh(αR)), α = √(β/d),
//!    at αR = 1, 5 and 20 (a boundary layer of width R/20): relative L² error, observed
//!    rate, unknowns and time (rules + solve) for Q1 and Q2.
//! 2. Michaelis–Menten uptake r = r_max c/(K + c) against the 1-D radial reference
//!    (Chebyshev collocation, `immergrow::benchmarks::nutrient`), with the Newton residuals
//!    of the finest solve.
//!
//! ```text
//! cargo run --release --example nutrient_convergence [-- --max-n 64 --plot out/nutrient.svg --threads 1]
//! ```

use immergrow::benchmarks::nutrient::{linear_uptake_dirichlet, RadialBoundary, RadialNutrient};
use immergrow_geometry::{CellRules, DiscreteLevelSet, RuleOptions, Sphere};
use immergrow_mesh::{Grid, LagrangeSpace};
use immergrow_quadrature::Saye;
use immergrow_solver::{DofMap, NutrientSupply, NutrientTransport, ScalarProblem, Uptake};
use std::time::Instant;

const EDGE: f64 = 1.25;

#[derive(Debug, Clone)]
struct Row {
    case: String,
    degree: usize,
    n: usize,
    unknowns: usize,
    error: f64,
    newton: Vec<f64>,
    rules_seconds: f64,
    solve_seconds: f64,
    /// Of `solve_seconds`: in assembly and in the linear solves.
    assembly_seconds: f64,
    linear_seconds: f64,
}

fn radial(x: [f64; 3]) -> f64 {
    (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
}

/// The eighth ball's field of `uptake` on n³ Q`degree` cells, against `exact`.
fn measure(
    case: &str,
    degree: usize,
    n: usize,
    uptake: Uptake,
    exact: &(dyn Fn(f64) -> f64 + Sync),
) -> Result<Row, Box<dyn std::error::Error>> {
    let start = Instant::now();
    let grid = Grid::new([0.0; 3], [EDGE; 3], [n; 3])?;
    let space = LagrangeSpace::new(grid.clone(), degree)?;
    let level_set = DiscreteLevelSet::interpolate(space.clone(), &Sphere::new([0.0; 3], 1.0)?);
    let options = RuleOptions {
        geometry_degree: degree,
        interior_order: degree + 1,
        surface: true,
    };
    let rules = CellRules::build(&grid, &level_set, &Saye::new(degree + 2)?, options)?;
    let dofs = DofMap::new(&space, &rules, &[])?;
    let rules_seconds = start.elapsed().as_secs_f64();
    let law = NutrientTransport::new(1.0, uptake, NutrientSupply::SurfaceValue { value: 1.0 })?;
    let start = Instant::now();
    let problem = ScalarProblem::new(&space, &rules, &dofs, &law)?.with_ghost_penalty(0.1)?;
    let solution = problem.solve(None, None)?;
    let solve_seconds = start.elapsed().as_secs_f64();
    // The references live on r ≤ R; where the interpolated body overhangs the sphere (by
    // O(h^(p+1)), Q2) they are continued by their surface value, an error of the order of
    // the geometry's over a shell of that thickness.
    let (error, norm) = problem.l2_error(&solution.values, |x| exact(radial(x).min(1.0)));
    Ok(Row {
        case: case.to_string(),
        degree,
        n,
        unknowns: problem.n_dofs(),
        error: error / norm,
        newton: solution.newton.steps[0].residuals.clone(),
        rules_seconds,
        solve_seconds,
        assembly_seconds: solution.newton.steps[0].assembly_seconds,
        linear_seconds: solution.newton.steps[0].solve_seconds,
    })
}

fn rate(previous: Option<&Row>, row: &Row) -> String {
    match previous {
        Some(p) if p.case == row.case && p.degree == row.degree => {
            format!(
                "{:5.2}",
                (p.error / row.error).log2() / (row.n as f64 / p.n as f64).log2()
            )
        }
        _ => "    -".into(),
    }
}

fn print_table(rows: &[Row]) {
    println!(
        "| case | Q | n | unknowns | rel. L² error | rate | rules (s) | solve (s) | assembly (s) | linear (s) | Newton |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for (i, row) in rows.iter().enumerate() {
        println!(
            "| {} | {} | {} | {} | {:.3e} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {} |",
            row.case,
            row.degree,
            row.n,
            row.unknowns,
            row.error,
            rate(i.checked_sub(1).map(|k| &rows[k]), row),
            row.rules_seconds,
            row.solve_seconds,
            row.assembly_seconds,
            row.linear_seconds,
            row.newton.len() - 1
        );
    }
}

/// Log-log plot of the errors against h, one line per case and degree.
fn plot(rows: &[Row], path: &std::path::Path) -> Result<(), Box<dyn std::error::Error>> {
    use plotters::prelude::*;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let h = |r: &Row| EDGE / r.n as f64;
    let (hmin, hmax) = rows
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), r| (a.min(h(r)), b.max(h(r))));
    let (emin, emax) = rows
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), r| (a.min(r.error), b.max(r.error)));
    let tmp = path.with_extension("svg.tmp");
    {
        let root = SVGBackend::new(&tmp, (900, 650)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption("Nutrient in the ball: relative L² error", ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(
                (hmin * 0.8..hmax * 1.5).log_scale(),
                (emin * 0.5..emax * 2.0).log_scale(),
            )?;
        chart
            .configure_mesh()
            .x_desc("cell size h")
            .y_desc("‖c − c_ref‖ / ‖c_ref‖")
            .x_label_formatter(&|v| format!("{v:.3}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()?;
        let colours = [RED, BLUE, GREEN, MAGENTA];
        let mut cases: Vec<(String, usize)> = Vec::new();
        for r in rows {
            if !cases.contains(&(r.case.clone(), r.degree)) {
                cases.push((r.case.clone(), r.degree));
            }
        }
        for (i, (case, degree)) in cases.iter().enumerate() {
            let colour = colours[i % colours.len()];
            let width = if *degree == 1 { 1 } else { 3 };
            let series: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| &r.case == case && r.degree == *degree)
                .map(|r| (h(r), r.error))
                .collect();
            chart
                .draw_series(LineSeries::new(series, colour.stroke_width(width)))?
                .label(format!("{case}, Q{degree}"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(width)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE)
            .border_style(BLACK)
            .draw()?;
        root.present()?;
    }
    std::fs::rename(&tmp, path)?;
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |flag: &str| args.iter().position(|a| a == flag).and_then(|i| args.get(i + 1));
    let max_n: usize = value("--max-n").map_or(Ok(32), |v| v.parse())?;
    if let Some(threads) = value("--threads") {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads.parse()?)
            .build_global()?;
    }
    let plot_path = std::path::PathBuf::from(value("--plot").map_or("out/nutrient_convergence.svg", String::as_str));
    let mut rows = Vec::new();
    for alpha in [1.0, 5.0, 20.0] {
        let exact = move |r: f64| linear_uptake_dirichlet(r, 1.0, alpha, 1.0);
        for (degree, sizes) in [(1, [4usize, 8, 16, 32, 64]), (2, [2, 4, 8, 16, 32])] {
            for n in sizes.into_iter().filter(|&n| n * degree <= max_n) {
                let case = format!("linear, αR = {alpha}");
                rows.push(measure(
                    &case,
                    degree,
                    n,
                    Uptake::Linear { rate: alpha * alpha },
                    &exact,
                )?);
            }
        }
    }
    // Michaelis–Menten: r_max = 10, K = 0.2 (uptake saturated near the surface, linear with
    // β = 50 deep inside): the 1-D reference at its default resolution.
    let (max_rate, half_saturation) = (10.0, 0.2);
    let reference = RadialNutrient::michaelis_menten(
        1.0,
        1.0,
        max_rate,
        half_saturation,
        RadialBoundary::Dirichlet { value: 1.0 },
    )?
    .solve(immergrow::benchmarks::nutrient::DEFAULT_DEGREE)?;
    let exact = |r: f64| reference.value(r);
    for (degree, sizes) in [(1, [4usize, 8, 16, 32, 64]), (2, [2, 4, 8, 16, 32])] {
        for n in sizes.into_iter().filter(|&n| n * degree <= max_n) {
            let uptake = Uptake::MichaelisMenten {
                max_rate,
                half_saturation,
            };
            rows.push(measure("Michaelis–Menten", degree, n, uptake, &exact)?);
        }
    }
    print_table(&rows);
    for row in rows.iter().filter(|r| r.case == "Michaelis–Menten") {
        println!(
            "Michaelis–Menten Q{} n = {}: Newton residuals {:?}",
            row.degree,
            row.n,
            row.newton.iter().map(|r| format!("{r:.2e}")).collect::<Vec<_>>()
        );
    }
    println!(
        "1-D reference: Chebyshev degree {}, its Newton residuals {:?}",
        reference.degree(),
        reference
            .newton_residuals()
            .iter()
            .map(|r| format!("{r:.1e}"))
            .collect::<Vec<_>>()
    );
    plot(&rows, &plot_path)?;
    println!("plot: {}", plot_path.display());
    Ok(())
}
