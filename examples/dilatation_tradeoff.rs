//! The dilatation knob measured: the standard (pointwise J) displacement element against the
//! projected-dilatation element (J projected onto P_{k−1} per cell: mean dilatation for Q1,
//! Q2/P1 for Q2), on the growing-sphere benchmark for λ/μ = 10 (the paper's material) and
//! λ/μ = 1000 (nearly incompressible tissue). For each run: L² error of u relative to the
//! reference, the largest error at the five probes of the NGSolve comparison (two of them on
//! the free surface), Newton iterations and wall time.
//!
//!   cargo run --release --example dilatation_tradeoff              # table, out/dilatation_tradeoff.svg
//!   cargo run --release --example dilatation_tradeoff -- --max-n 16 --json
//!   cargo run --release --example dilatation_tradeoff -- --lambdas 1,3,10,30,100 --degrees 1,2,3 --n 16,8,6
//!
//! `--lambdas` sets the λ/μ values (default 10 and 1000), `--degrees` the degrees (default
//! 1, 2), `--n` one grid per degree instead of the sizes 4, 8, … up to `--max-n` (twice that
//! for Q1). Selecting `dilatation = "auto"` is measured with these rows: `auto` takes the
//! projected element where it wins.
//!
//! Every run goes through the scene runner (energy per intermediate volume, ghost penalty
//! γ = 0.1, 2 load steps, Saye order k + 2, no VTK).

use immergrow::runner::run;
use immergrow::scene::Scene;
use serde::Serialize;
use std::path::Path;

/// The probes of the NGSolve peer: two on the surface, three inside.
const PROBES: [[f64; 3]; 5] = [
    [1.0, 0.0, 0.0],
    [0.5, 0.5, 0.0],
    [0.5, 0.0, 0.0],
    [0.0, 0.0, 1.0],
    [
        0.519_615_242_270_663_2,
        0.519_615_242_270_663_2,
        0.519_615_242_270_663_2,
    ],
];

#[derive(Debug, Clone, Serialize)]
struct Row {
    degree: usize,
    dilatation: &'static str,
    lambda_over_mu: f64,
    n: usize,
    dofs: usize,
    l2_relative: f64,
    max_probe_error: f64,
    newton_iterations: usize,
    seconds: f64,
}

fn scene(degree: usize, dilatation: &str, lambda: f64, n: usize) -> Result<Scene, Box<dyn std::error::Error>> {
    let probes: Vec<String> = PROBES
        .iter()
        .map(|p| format!("[{:?}, {:?}, {:?}]", p[0], p[1], p[2]))
        .collect();
    let text = format!(
        r#"
[mesh]
cells = [{n}, {n}, {n}]
degree = {degree}
dilatation = "{dilatation}"
[geometry]
shape = "sphere"
radius = 1.0
[quadrature]
method = "saye"
order = {q}
[material]
lambda = {lambda:?}
mu = 1.0
energy = "intermediate"
[growth]
theta = "1 + 0.3*r"
[boundary]
symmetry = ["x_min", "y_min", "z_min"]
[solver]
load_steps = 2
[output]
vtk = false
probes = [{probes}]
"#,
        q = degree + 2,
        probes = probes.join(", ")
    );
    Ok(Scene::from_toml_str(&text, "dilatation_tradeoff")?)
}

fn plot(rows: &[Row], path: &Path) -> Result<(), Box<dyn std::error::Error>> {
    use plotters::prelude::*;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let (tmin, tmax) = rows.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| {
        (a.min(r.seconds), b.max(r.seconds))
    });
    let (emin, emax) = rows.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| {
        (a.min(r.max_probe_error), b.max(r.max_probe_error))
    });
    let tmp = path.with_extension("svg.tmp");
    {
        let root = SVGBackend::new(&tmp, (900, 650)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "Growing sphere: largest probe error against wall time",
                ("sans-serif", 22),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(
                (tmin.max(1e-3) * 0.7..tmax * 1.5).log_scale(),
                (emin * 0.5..emax * 2.0).log_scale(),
            )?;
        chart
            .configure_mesh()
            .x_desc("seconds (2-core machine)")
            .y_desc("largest probe error of u")
            .x_label_formatter(&|v| format!("{v:.2}"))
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
        let mut series: Vec<(usize, &str, u64)> = Vec::new();
        for r in rows {
            let key = (r.degree, r.dilatation, r.lambda_over_mu.to_bits());
            if !series.contains(&key) {
                series.push(key);
            }
        }
        for (i, key) in series.iter().enumerate() {
            let colour = colours[i % colours.len()];
            let points: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| (r.degree, r.dilatation, r.lambda_over_mu.to_bits()) == *key)
                .map(|r| (r.seconds.max(1e-3), r.max_probe_error))
                .collect();
            chart
                .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))?
                .label(format!("Q{} {} λ/μ={}", key.0, key.1, f64::from_bits(key.2)))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
            chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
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
    let max_n: usize = match args.iter().position(|a| a == "--max-n") {
        Some(i) => args.get(i + 1).ok_or("--max-n needs a value")?.parse()?,
        None => 8,
    };
    let list = |flag: &str| -> Result<Option<Vec<String>>, Box<dyn std::error::Error>> {
        Ok(match args.iter().position(|a| a == flag) {
            Some(i) => Some(
                args.get(i + 1)
                    .ok_or(format!("{flag} needs a value"))?
                    .split(',')
                    .map(String::from)
                    .collect(),
            ),
            None => None,
        })
    };
    let lambdas: Vec<f64> = match list("--lambdas")? {
        Some(v) => v.iter().map(|x| x.parse()).collect::<Result<_, _>>()?,
        None => vec![10.0, 1000.0],
    };
    let degrees: Vec<usize> = match list("--degrees")? {
        Some(v) => v.iter().map(|x| x.parse()).collect::<Result<_, _>>()?,
        None => vec![1, 2],
    };
    let fixed_n: Option<Vec<usize>> = match list("--n")? {
        Some(v) => Some(v.iter().map(|x| x.parse()).collect::<Result<_, _>>()?),
        None => None,
    };
    if fixed_n.as_ref().is_some_and(|v| v.len() != degrees.len()) {
        return Err("--n needs one grid per degree".into());
    }
    let mut rows = Vec::new();
    for &lambda in &lambdas {
        for (d, &degree) in degrees.iter().enumerate() {
            for dilatation in ["pointwise", "projected"] {
                // Q1 to twice the Q2 size (about the same dofs).
                let limit = if degree == 1 { 2 * max_n } else { max_n };
                let sizes: Vec<usize> = match &fixed_n {
                    Some(v) => vec![v[d]],
                    None => std::iter::successors(Some(4usize), |n| Some(2 * n))
                        .take_while(|&n| n <= limit)
                        .collect(),
                };
                for n in sizes {
                    let s = scene(degree, dilatation, lambda, n)?;
                    let dir = std::env::temp_dir().join(format!("immergrow-dilatation-{}", std::process::id()));
                    let summary = run(&s, &dir, &mut |_| {})?;
                    let _ = std::fs::remove_dir_all(&dir);
                    let errors = summary.errors.as_ref().ok_or("the reference does not apply")?;
                    let max_probe_error = summary
                        .probes
                        .iter()
                        .filter_map(|p| {
                            let (u, r) = (p.displacement?, p.reference_displacement?);
                            Some((0..3).map(|k| (u[k] - r[k]).powi(2)).sum::<f64>().sqrt())
                        })
                        .fold(0.0, f64::max);
                    rows.push(Row {
                        degree,
                        dilatation,
                        lambda_over_mu: lambda,
                        n,
                        dofs: summary.dofs,
                        l2_relative: errors.l2_relative,
                        max_probe_error,
                        newton_iterations: summary.steps.iter().map(|s| s.residuals.len().saturating_sub(1)).sum(),
                        seconds: summary.timings.total,
                    });
                }
            }
        }
    }
    if json {
        println!("{}", serde_json::json!({ "rows": rows }));
    } else {
        println!(
            "{:>2} {:<10} {:>6} {:>3} {:>7} {:>11} {:>11} {:>6} {:>8}",
            "Q", "dilatation", "λ/μ", "n", "dofs", "L2 rel", "max probe", "Newton", "seconds"
        );
        for r in &rows {
            println!(
                "{:>2} {:<10} {:>6} {:>3} {:>7} {:>11.3e} {:>11.3e} {:>6} {:>8.2}",
                r.degree,
                r.dilatation,
                r.lambda_over_mu,
                r.n,
                r.dofs,
                r.l2_relative,
                r.max_probe_error,
                r.newton_iterations,
                r.seconds
            );
        }
    }
    plot(&rows, Path::new("out/dilatation_tradeoff.svg"))?;
    Ok(())
}
