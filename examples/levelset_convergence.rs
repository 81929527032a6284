//! How well does a discrete level set on the background grid represent a sphere?
//!
//! The ball R = 1 about the origin on [0, 1.25]³ (an eighth of it lies in the box), meshed
//! by n³ cells, n = 8, 16, 32, 64. For each construction of f_h (docs/model.md
//! (M22)–(M25)) we measure
//! - the interface error: the largest | |x| − R | over the roots of f_h on the edges of
//!   the cut cells;
//! - the relative error of the enclosed volume, |V_h − π/6| / (π/6), with V_h integrated
//!   over {f_h > 0} by Saye's quadrature (order 12: far more accurate than f_h itself);
//!
//! and the observed rates log₂(e_{n/2} / e_n).
//!
//! Run:
//!   cargo run --release --example levelset_convergence
//!   cargo run --release --example levelset_convergence -- --json
//!   cargo run --release --example levelset_convergence -- --max-n 32 --plot out/levelset.svg
//!   cargo run --release --example levelset_convergence -- --measure-order 16
//!
//! The table goes to stdout; a log-log plot of both errors against h is written as SVG
//! (default `out/levelset_convergence.svg`).

use immergrow::geometry::{classify_polynomial, CellKind, DiscreteLevelSet, LevelSet, Sphere};
use immergrow::mesh::{Grid, LagrangeSpace};
use immergrow::quadrature::bernstein::{roots_1d, Bernstein};
use immergrow::quadrature::{CutQuadrature, Phase, Saye};
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::PI;

#[derive(Clone, Copy)]
enum Construction {
    /// (M23): Cᵢ = φ(xᵢ), φ = R − |x| ((M26)).
    Nodal,
    /// (M24) with the indicator of (M25) at 4 Gauss points per axis.
    Average,
}

impl Construction {
    fn name(self) -> &'static str {
        match self {
            Construction::Nodal => "nodal",
            Construction::Average => "average",
        }
    }
}

#[derive(Serialize)]
struct Row {
    construction: &'static str,
    degree: usize,
    n: usize,
    interface_error: f64,
    volume_error: f64,
    cut_cells: usize,
    seconds: f64,
}

/// Gauss points per axis of the average (M24).
const AVERAGE_ORDER: usize = 4;
/// Default Saye order used to measure the enclosed volume (`--measure-order`).
const MEASURE_ORDER: usize = 12;

/// Restricts a cell polynomial to the edge along `axis` at the other two local
/// coordinates given by `sides` (0 or 1 each, in increasing axis order).
fn edge_polynomial(poly: &Bernstein, axis: usize, sides: [usize; 2]) -> Bernstein {
    let others: Vec<usize> = (0..3).filter(|&a| a != axis).collect();
    // Restrict the higher axis first so that the lower axis index stays valid.
    poly.face(others[1], sides[1]).face(others[0], sides[0])
}

/// Largest | |x| − R | over the roots of f_h on the 12 edges of a cut cell.
fn cell_interface_error(poly: &Bernstein, lo: [f64; 3], hi: [f64; 3], radius: f64) -> f64 {
    let mut worst = 0.0f64;
    let mut roots = Vec::new();
    for axis in 0..3 {
        let others: Vec<usize> = (0..3).filter(|&a| a != axis).collect();
        for s0 in 0..2 {
            for s1 in 0..2 {
                let edge = edge_polynomial(poly, axis, [s0, s1]);
                roots.clear();
                roots_1d(edge.coeffs(), &mut roots);
                for &t in &roots {
                    let mut x = [0.0; 3];
                    x[axis] = lo[axis] + t * (hi[axis] - lo[axis]);
                    x[others[0]] = if s0 == 0 { lo[others[0]] } else { hi[others[0]] };
                    x[others[1]] = if s1 == 0 { lo[others[1]] } else { hi[others[1]] };
                    let r = x.iter().map(|c| c * c).sum::<f64>().sqrt();
                    worst = worst.max((r - radius).abs());
                }
            }
        }
    }
    worst
}

fn measure(
    construction: Construction,
    degree: usize,
    n: usize,
    measure_order: usize,
) -> Result<Row, Box<dyn std::error::Error>> {
    let start = std::time::Instant::now();
    let radius = 1.0;
    let sphere = Sphere::new([0.0; 3], radius)?;
    let grid = Grid::new([0.0; 3], [1.25; 3], [n; 3])?;
    let space = LagrangeSpace::new(grid.clone(), degree)?;
    let f_h = match construction {
        Construction::Nodal => DiscreteLevelSet::interpolate(space, &sphere),
        Construction::Average => DiscreteLevelSet::indicator_average(space, &sphere, AVERAGE_ORDER)?,
    };
    let saye = Saye::new(measure_order)?;
    let per_cell: Vec<(f64, f64, bool)> = (0..grid.n_cells())
        .into_par_iter()
        .map(|cell| -> Result<(f64, f64, bool), String> {
            let poly = f_h.cell_polynomial(cell).map_err(|e| e.to_string())?;
            let (lo, hi) = grid.cell_box(cell);
            let cell_volume: f64 = (0..3).map(|a| hi[a] - lo[a]).product();
            Ok(match classify_polynomial(&poly) {
                CellKind::Inside => (cell_volume, 0.0, false),
                CellKind::Outside => (0.0, 0.0, false),
                CellKind::Cut => {
                    let rule = saye.volume(&poly, &lo, &hi, Phase::Inside).map_err(|e| e.to_string())?;
                    (rule.measure(), cell_interface_error(&poly, lo, hi, radius), true)
                }
            })
        })
        .collect::<Result<_, String>>()?;
    let volume: f64 = per_cell.iter().map(|c| c.0).sum();
    let interface_error = per_cell.iter().map(|c| c.1).fold(0.0, f64::max);
    let cut_cells = per_cell.iter().filter(|c| c.2).count();
    let exact = PI / 6.0;
    // Sanity: f_h is a usable level set (positive at the centre).
    debug_assert!(f_h.value([0.0; 3]) > 0.0);
    Ok(Row {
        construction: construction.name(),
        degree,
        n,
        interface_error,
        volume_error: (volume - exact).abs() / exact,
        cut_cells,
        seconds: start.elapsed().as_secs_f64(),
    })
}

fn rate(previous: Option<&Row>, current: &Row, error: impl Fn(&Row) -> f64) -> String {
    match previous {
        Some(p) if p.construction == current.construction && p.degree == current.degree => {
            format!(
                "{:5.2}",
                (error(p) / error(current)).log2() / (current.n as f64 / p.n as f64).log2()
            )
        }
        _ => "    -".into(),
    }
}

/// Log-log plot of the interface and volume errors against h, one line per construction.
fn plot(rows: &[Row], path: &std::path::Path) -> Result<(), Box<dyn std::error::Error>> {
    use plotters::prelude::*;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let h = |r: &Row| 1.25 / r.n as f64;
    let (hmin, hmax) = rows
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), r| (a.min(h(r)), b.max(h(r))));
    let all = rows
        .iter()
        .flat_map(|r| [r.interface_error, r.volume_error])
        .filter(|e| *e > 0.0);
    let (emin, emax) = all.fold((f64::INFINITY, 0.0f64), |(a, b), e| (a.min(e), b.max(e)));
    let tmp = path.with_extension("svg.tmp");
    {
        let root = SVGBackend::new(&tmp, (800, 600)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption("Discrete level set of the unit sphere", ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(
                (hmin * 0.8..hmax * 4.0).log_scale(),
                (emin * 0.5..emax * 2.0).log_scale(),
            )?;
        chart
            .configure_mesh()
            .x_desc("cell size h")
            .y_desc("error")
            .x_label_formatter(&|v| format!("{v:.3}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()?;
        let colours = [RED, BLUE, GREEN];
        let cases: Vec<(&str, usize)> = rows.iter().fold(Vec::new(), |mut v, r| {
            if !v.contains(&(r.construction, r.degree)) {
                v.push((r.construction, r.degree));
            }
            v
        });
        for (i, (name, degree)) in cases.iter().enumerate() {
            let colour = colours[i % colours.len()];
            let series: Vec<&Row> = rows
                .iter()
                .filter(|r| r.construction == *name && r.degree == *degree)
                .collect();
            let interface: Vec<(f64, f64)> = series.iter().map(|r| (h(r), r.interface_error)).collect();
            let volume: Vec<(f64, f64)> = series.iter().map(|r| (h(r), r.volume_error)).collect();
            chart
                .draw_series(LineSeries::new(interface, colour.stroke_width(2)))?
                .label(format!("{name} Q{degree}: interface"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
            chart
                .draw_series(LineSeries::new(volume, colour.stroke_width(1)))?
                .label(format!("{name} Q{degree}: volume (thin)"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(1)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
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
    let max_n = match args.iter().position(|a| a == "--max-n") {
        Some(i) => args.get(i + 1).ok_or("--max-n needs a value")?.parse::<usize>()?,
        None => 64,
    };
    let measure_order = match args.iter().position(|a| a == "--measure-order") {
        Some(i) => args
            .get(i + 1)
            .ok_or("--measure-order needs a value")?
            .parse::<usize>()?,
        None => MEASURE_ORDER,
    };
    let sizes: Vec<usize> = [8, 16, 32, 64].into_iter().filter(|&n| n <= max_n).collect();
    let cases = [
        (Construction::Nodal, 1),
        (Construction::Nodal, 2),
        (Construction::Average, 1),
    ];
    let mut rows = Vec::new();
    for (construction, degree) in cases {
        for &n in &sizes {
            rows.push(measure(construction, degree, n, measure_order)?);
        }
    }
    let plot_path = match args.iter().position(|a| a == "--plot") {
        Some(i) => std::path::PathBuf::from(args.get(i + 1).ok_or("--plot needs a path")?),
        None => std::path::PathBuf::from("out/levelset_convergence.svg"),
    };
    plot(&rows, &plot_path)?;
    if json {
        println!("{}", serde_json::json!({ "rows": rows }));
        return Ok(());
    }
    println!("Sphere R = 1 on [0, 1.25]^3, n^3 cells; volume by Saye order {measure_order}; (M24) with {AVERAGE_ORDER} Gauss points/axis");
    println!(
        "{:<12} {:>3} {:>5} {:>9} {:>12} {:>6} {:>12} {:>6} {:>9}",
        "levelset", "deg", "n", "cut cells", "interface", "rate", "volume", "rate", "seconds"
    );
    for (i, row) in rows.iter().enumerate() {
        let prev = if i > 0 { rows.get(i - 1) } else { None };
        println!(
            "{:<12} {:>3} {:>5} {:>9} {:>12.3e} {} {:>12.3e} {} {:>9.3}",
            row.construction,
            row.degree,
            row.n,
            row.cut_cells,
            row.interface_error,
            rate(prev, row, |r| r.interface_error),
            row.volume_error,
            rate(prev, row, |r| r.volume_error),
            row.seconds
        );
    }
    Ok(())
}
