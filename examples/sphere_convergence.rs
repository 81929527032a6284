//! Convergence of the growing-sphere benchmark against the radial reference solution
//! (the paper's Fig. 4) and the speed/accuracy trade: L² error of u and wall time for
//! n = 4..N cells per axis for Q1 and Q2 and n = 4..N/2 for Q3, level set nodal (docs/model.md (M23)) and
//! average ((M24) with the indicator of (M25)), and two Saye quadrature orders (degree + 1 and
//! degree + 2).
//! Every run goes through the scene runner (λ = 10, μ = 1, energy per reference volume,
//! ghost penalty γ = 0.1, 2 load steps, no VTK).
//!
//!   cargo run --release --example sphere_convergence              # table, out/sphere_convergence*.svg
//!   cargo run --release --example sphere_convergence -- --max-n 32 --json
//!
//! Rates are log2(e(n/2) / e(n)) between successive n of one series.

use immergrow::runner::run;
use immergrow::scene::Scene;
use serde::Serialize;
use std::path::Path;

const SCENE: &str = include_str!("scenes/sphere_benchmark.toml");

#[derive(Debug, Clone, Serialize)]
struct Row {
    levelset: &'static str,
    degree: usize,
    order: usize,
    n: usize,
    dofs: usize,
    l2_error: f64,
    seconds: f64,
}

fn scene(levelset: &str, degree: usize, order: usize, n: usize) -> Result<Scene, Box<dyn std::error::Error>> {
    let mut table: toml::Table = SCENE.parse()?;
    let section = |table: &mut toml::Table, name: &str| -> Result<toml::Table, String> {
        match table.remove(name) {
            Some(toml::Value::Table(t)) => Ok(t),
            _ => Err(format!("the built-in scene has no [{name}]")),
        }
    };
    let mut mesh = section(&mut table, "mesh")?;
    mesh.insert(
        "cells".into(),
        toml::Value::Array(vec![toml::Value::Integer(n as i64); 3]),
    );
    mesh.insert("degree".into(), toml::Value::Integer(degree as i64));
    table.insert("mesh".into(), toml::Value::Table(mesh));
    let mut geometry = section(&mut table, "geometry")?;
    geometry.insert("levelset".into(), toml::Value::String(levelset.into()));
    table.insert("geometry".into(), toml::Value::Table(geometry));
    let mut quadrature = section(&mut table, "quadrature")?;
    quadrature.insert("order".into(), toml::Value::Integer(order as i64));
    table.insert("quadrature".into(), toml::Value::Table(quadrature));
    let mut output = section(&mut table, "output")?;
    output.insert("vtk".into(), toml::Value::Boolean(false));
    table.insert("output".into(), toml::Value::Table(output));
    Ok(Scene::from_toml_str(&toml::to_string(&table)?, "sphere_convergence")?)
}

fn plot<X: Fn(&Row) -> f64>(
    rows: &[Row],
    path: &Path,
    caption: &str,
    x_desc: &str,
    x: X,
) -> Result<(), Box<dyn std::error::Error>> {
    use plotters::prelude::*;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let (xmin, xmax) = rows
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), r| (a.min(x(r)), b.max(x(r))));
    let (emin, emax) = rows.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| {
        (a.min(r.l2_error), b.max(r.l2_error))
    });
    let tmp = path.with_extension("svg.tmp");
    {
        let root = SVGBackend::new(&tmp, (900, 650)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(caption, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(
                (xmin * 0.7..xmax * 1.5).log_scale(),
                (emin * 0.5..emax * 2.0).log_scale(),
            )?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc("L2 error of u")
            .x_label_formatter(&|v| format!("{v:.3}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()?;
        let colours = [
            RED,
            BLUE,
            GREEN,
            MAGENTA,
            CYAN,
            BLACK,
            RGBColor(200, 120, 0),
            RGBColor(0, 120, 60),
        ];
        let mut series: Vec<(&str, usize, usize)> = Vec::new();
        for r in rows {
            if !series.contains(&(r.levelset, r.degree, r.order)) {
                series.push((r.levelset, r.degree, r.order));
            }
        }
        for (i, key) in series.iter().enumerate() {
            let colour = colours[i % colours.len()];
            let points: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| (r.levelset, r.degree, r.order) == *key)
                .map(|r| (x(r), r.l2_error))
                .collect();
            chart
                .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))?
                .label(format!("{} Q{} q={}", key.0, key.1, key.2))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
            chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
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
    let json = args.iter().any(|a| a == "--json");
    let max_n: usize = match args.iter().position(|a| a == "--max-n") {
        Some(i) => args.get(i + 1).ok_or("--max-n needs a value")?.parse()?,
        None => 16,
    };
    let mut rows = Vec::new();
    for levelset in ["nodal", "average"] {
        for degree in [1usize, 2, 3] {
            // Q3 costs about what Q2 costs at twice the cells per axis.
            let top = if degree == 3 { max_n / 2 } else { max_n };
            for order in [degree + 1, degree + 2] {
                let mut n = 4;
                while n <= top {
                    let s = scene(levelset, degree, order, n)?;
                    let dir = std::env::temp_dir().join(format!("immergrow-convergence-{}", std::process::id()));
                    let summary = run(&s, &dir, &mut |_| {})?;
                    let _ = std::fs::remove_dir_all(&dir);
                    let errors = summary
                        .errors
                        .ok_or("the reference does not apply to the built-in scene")?;
                    rows.push(Row {
                        levelset,
                        degree,
                        order,
                        n,
                        dofs: summary.dofs,
                        l2_error: errors.l2_displacement,
                        seconds: summary.timings.total,
                    });
                    n *= 2;
                }
            }
        }
    }
    if json {
        println!("{}", serde_json::json!({ "rows": rows }));
    } else {
        println!(
            "{:<8} {:>2} {:>2} {:>4} {:>8} {:>11} {:>6} {:>9}",
            "levelset", "Q", "q", "n", "dofs", "L2 error", "rate", "seconds"
        );
        for (i, r) in rows.iter().enumerate() {
            let rate = match i.checked_sub(1).map(|j| &rows[j]) {
                Some(p) if (p.levelset, p.degree, p.order) == (r.levelset, r.degree, r.order) => {
                    format!(
                        "{:6.2}",
                        (p.l2_error / r.l2_error).log2() / (r.n as f64 / p.n as f64).log2()
                    )
                }
                _ => "     -".into(),
            };
            println!(
                "{:<8} {:>2} {:>2} {:>4} {:>8} {:>11.3e} {rate} {:>9.3}",
                r.levelset, r.degree, r.order, r.n, r.dofs, r.l2_error, r.seconds
            );
        }
    }
    plot(
        &rows,
        Path::new("out/sphere_convergence.svg"),
        "Growing sphere: L2 error of u against h",
        "cell size h",
        |r| 1.25 / r.n as f64,
    )?;
    plot(
        &rows,
        Path::new("out/sphere_convergence_time.svg"),
        "Growing sphere: L2 error of u against wall time (2-core machine)",
        "seconds",
        |r| r.seconds.max(1e-3),
    )?;
    Ok(())
}
