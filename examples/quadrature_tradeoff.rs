//! The speed/accuracy trade of the cut-cell rules.
//!
//! An eighth of the ball R = 1 in [0, 1.25]³ with the level set f = 1 − |x|², exactly
//! quadratic, so that every cell polynomial (Bernstein degree 2) is the sphere itself and
//! the only error is the quadrature's. For n = 4, 8, 16, 32 cells per axis:
//! - Saye with order q = 1..10,
//! - Octree (finite cell method, q = 2 per leaf) with depth k = 0..6,
//! - Indicator with order q = 1..10 (volume only: it has no surface rule),
//!
//! we report the relative volume error (exact π/6), the relative area error of the curved
//! surface (exact π/2), the number of points of the cut cells and the seconds spent
//! generating them on one thread (inside cells cost nothing here: one shared Gauss rule).
//!
//! Run:
//!   cargo run --release --example quadrature_tradeoff
//!   cargo run --release --example quadrature_tradeoff -- --json
//!   cargo run --release --example quadrature_tradeoff -- --max-n 16 --plot out/tradeoff.svg

use immergrow::quadrature::bernstein::Bernstein;
use immergrow::quadrature::{CutQuadrature, Indicator, Octree, Phase, Saye};
use serde::Serialize;
use std::f64::consts::PI;
use std::time::Instant;

#[derive(Serialize)]
struct Row {
    method: &'static str,
    order: Option<usize>,
    depth: Option<usize>,
    n: usize,
    volume_error: f64,
    area_error: Option<f64>,
    points: usize,
    cut_cells: usize,
    seconds: f64,
}

/// A cut cell: its polynomial and its box.
type CutCell = (Bernstein, [f64; 3], [f64; 3]);

/// Cut cells of the n³ grid with their exact cell polynomials, and the inside volume.
fn cells(n: usize) -> (Vec<CutCell>, f64) {
    let h = 1.25 / n as f64;
    let mut cut = Vec::new();
    let mut inside = 0.0;
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let lo = [i as f64 * h, j as f64 * h, k as f64 * h];
                let hi = [lo[0] + h, lo[1] + h, lo[2] + h];
                let poly = Bernstein::interpolate(3, &[2; 3], |t| {
                    1.0 - (0..3).map(|a| (lo[a] + t[a] * h).powi(2)).sum::<f64>()
                })
                .expect("degree 2 is supported");
                let (min, max) = poly.bounds();
                if min > 0.0 {
                    inside += h * h * h;
                } else if max >= 0.0 {
                    cut.push((poly, lo, hi));
                }
            }
        }
    }
    (cut, inside)
}

fn run(
    method: &dyn CutQuadrature,
    label: (&'static str, Option<usize>, Option<usize>),
    n: usize,
) -> Result<Row, Box<dyn std::error::Error>> {
    let (cut, inside) = cells(n);
    let start = Instant::now();
    let (mut volume, mut area, mut points, mut has_surface) = (inside, 0.0, 0, true);
    for (poly, lo, hi) in &cut {
        let v = method.volume(poly, lo, hi, Phase::Inside)?;
        volume += v.measure();
        points += v.len();
        match method.surface(poly, lo, hi) {
            Ok(s) => {
                area += s.measure();
                points += s.len();
            }
            Err(_) => has_surface = false,
        }
    }
    let seconds = start.elapsed().as_secs_f64();
    Ok(Row {
        method: label.0,
        order: label.1,
        depth: label.2,
        n,
        volume_error: (volume - PI / 6.0).abs() / (PI / 6.0),
        area_error: has_surface.then(|| (area - PI / 2.0).abs() / (PI / 2.0)),
        points,
        cut_cells: cut.len(),
        seconds,
    })
}

/// Log-log plot of volume and area error against seconds, one line per method and n.
fn plot(rows: &[Row], path: &std::path::Path) -> Result<(), Box<dyn std::error::Error>> {
    use plotters::prelude::*;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let floor = 1e-16;
    let tmp = path.with_extension("svg.tmp");
    {
        let root = SVGBackend::new(&tmp, (1200, 560)).into_drawing_area();
        root.fill(&WHITE)?;
        let halves = root.split_evenly((1, 2));
        let tmin = rows.iter().map(|r| r.seconds).fold(f64::INFINITY, f64::min).max(1e-7);
        let tmax = rows.iter().map(|r| r.seconds).fold(0.0, f64::max);
        for (panel, (title, area)) in halves.iter().zip([("volume", false), ("curved area", true)]) {
            let mut chart = ChartBuilder::on(panel)
                .caption(
                    format!("Eighth ball: relative {title} error vs time"),
                    ("sans-serif", 18),
                )
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d((tmin * 0.5..tmax * 2.0).log_scale(), (floor..2.0).log_scale())?;
            chart
                .configure_mesh()
                .x_desc("seconds (one thread, all cut cells)")
                .y_desc("relative error")
                .x_label_formatter(&|v| format!("{v:.0e}"))
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .draw()?;
            for (method, colour) in [("saye", RED), ("octree", BLUE), ("indicator", GREEN)] {
                let sizes: Vec<usize> = rows.iter().map(|r| r.n).fold(Vec::new(), |mut v, n| {
                    if !v.contains(&n) {
                        v.push(n);
                    }
                    v
                });
                for (i, n) in sizes.iter().enumerate() {
                    let series: Vec<(f64, f64)> = rows
                        .iter()
                        .filter(|r| r.method == method && r.n == *n)
                        .filter_map(|r| {
                            let e = if area { r.area_error? } else { r.volume_error };
                            Some((r.seconds.max(tmin), e.max(floor)))
                        })
                        .collect();
                    if series.is_empty() {
                        continue;
                    }
                    let style = colour.stroke_width(1 + i as u32);
                    chart.draw_series(series.iter().map(|&p| Circle::new(p, 2, colour.filled())))?;
                    let s = chart.draw_series(LineSeries::new(series, style))?;
                    if i + 1 == sizes.len() {
                        s.label(format!("{method} (thicker: larger n)"))
                            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
                    }
                }
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE)
                .border_style(BLACK)
                .draw()?;
        }
        root.present()?;
    }
    std::fs::rename(&tmp, path)?;
    Ok(())
}

fn value_after(args: &[String], flag: &str) -> Option<String> {
    args.iter()
        .position(|a| a == flag)
        .and_then(|i| args.get(i + 1).cloned())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let json = args.iter().any(|a| a == "--json");
    let max_n: usize = value_after(&args, "--max-n").map_or(Ok(32), |v| v.parse())?;
    let plot_path = value_after(&args, "--plot").unwrap_or_else(|| "out/quadrature_tradeoff.svg".into());
    let mut rows = Vec::new();
    for n in [4, 8, 16, 32].into_iter().filter(|&n| n <= max_n) {
        for q in 1..=10 {
            rows.push(run(&Saye::new(q)?, ("saye", Some(q), None), n)?);
        }
        for k in 0..=6 {
            rows.push(run(&Octree::new(k, 2)?, ("octree", Some(2), Some(k)), n)?);
        }
        for q in 1..=10 {
            rows.push(run(&Indicator::new(q)?, ("indicator", Some(q), None), n)?);
        }
    }
    plot(&rows, std::path::Path::new(&plot_path))?;
    if json {
        println!("{}", serde_json::json!({ "rows": rows }));
        return Ok(());
    }
    println!("Eighth ball R = 1 in [0,1.25]^3, f = 1 - |x|^2 (exact); one thread; plot: {plot_path}");
    println!(
        "{:<10} {:>3} {:>3} {:>4} {:>9} {:>11} {:>11} {:>10} {:>10} {:>9}",
        "method", "q", "k", "n", "cut cells", "volume err", "area err", "points", "seconds", "us/cell"
    );
    for r in &rows {
        let opt = |v: Option<usize>| v.map_or("-".to_string(), |v| v.to_string());
        println!(
            "{:<10} {:>3} {:>3} {:>4} {:>9} {:>11.3e} {:>11} {:>10} {:>10.4} {:>9.2}",
            r.method,
            opt(r.order),
            opt(r.depth),
            r.n,
            r.cut_cells,
            r.volume_error,
            r.area_error.map_or("-".to_string(), |e| format!("{e:.3e}")),
            r.points,
            r.seconds,
            1e6 * r.seconds / r.cut_cells as f64
        );
    }
    Ok(())
}
