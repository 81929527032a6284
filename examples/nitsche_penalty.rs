//! Nitsche's penalty against λ/μ: is the embedded Dirichlet condition coercive from
//! compressible to nearly incompressible tissue?
//!
//! Nitsche's symmetric term carries the elasticity A₀ at F = I, whose volumetric part is λ, so
//! the penalty must grow with λ: the scene's `penalty` β̂ is multiplied by E₀/h with E₀ the
//! largest normal stiffness (λ + 2μ). Earlier versions multiplied by μ/h; that scaling is
//! run here as β̂ μ/E₀, so both rows of a λ/μ solve the same problem with the two rules.
//!
//! Two problems on the eighth ball R = 1 (symmetry planes, ghost penalty γ = 0.1), through
//! the scene runner:
//! - **patch**: no growth, u = t (0.10 x, −0.05 y, 0.08 z) prescribed on the sphere (Nitsche);
//!   the exact solution is that homogeneous field, in the space of every element;
//! - **sphere**: the growing ball ϑ = 1 + 0.3 r with its reference surface displacement
//!   u_ref(1) X t prescribed on the sphere; the error is the largest over NGSolve's probes
//!   against the radial reference.
//!
//! Run:
//!   cargo run --release --example nitsche_penalty                 # table, out/nitsche_penalty.svg
//!   cargo run --release --example nitsche_penalty -- --json

use immergrow::benchmarks::growing_sphere::GrowingSphere;
use immergrow::material::EnergyConvention;
use immergrow::runner::run;
use immergrow::scene::Scene;
use std::path::Path;
use std::time::Instant;

/// One run.
#[derive(Debug, Clone, serde::Serialize)]
struct Row {
    problem: &'static str,
    element: &'static str,
    lambda_over_mu: f64,
    /// "E0" (λ + 2μ, this version) or "mu" (earlier versions).
    scaling: &'static str,
    /// Largest probe error of u (length), `None` when the run failed.
    max_probe_error: Option<f64>,
    newton_iterations: usize,
    load_steps: usize,
    seconds: f64,
    failure: Option<String>,
}

const PROBES: [[f64; 3]; 5] = [
    [1.0, 0.0, 0.0],
    [0.5, 0.5, 0.0],
    [0.5, 0.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.5196152422706632, 0.5196152422706632, 0.5196152422706632],
];

/// The exact displacement of a problem at a reference point (length).
type ExactField = Box<dyn Fn([f64; 3]) -> [f64; 3]>;

fn scene_text(element: &str, lambda: f64, penalty: f64, theta: &str, displacement: [String; 3]) -> String {
    let (degree, dilatation, n) = match element {
        "Q1" => (1, "pointwise", 12),
        _ => (2, "projected", 6),
    };
    format!(
        "[mesh]\ncells = [{n}, {n}, {n}]\ndegree = {degree}\ndilatation = \"{dilatation}\"\n\
         [quadrature]\norder = {order}\n[material]\nlambda = {lambda:?}\nmu = 1.0\n[growth]\ntheta = \"{theta}\"\n\
         [boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n\
         [boundary.surface]\nmethod = \"nitsche\"\npenalty = {penalty:?}\ndisplacement = [\"{}\", \"{}\", \"{}\"]\n\
         [solver]\nload_steps = 1\n[output]\nvtk = false\nprobes = {probes:?}\n",
        displacement[0],
        displacement[1],
        displacement[2],
        order = degree + 2,
        probes = PROBES,
    )
}

fn measure(
    problem: &'static str,
    element: &'static str,
    lambda: f64,
    scaling: &'static str,
) -> Result<Row, Box<dyn std::error::Error>> {
    let beta_hat = 100.0;
    let penalty = match scaling {
        "E0" => beta_hat,
        _ => beta_hat / (lambda + 2.0),
    };
    let (text, exact): (String, ExactField) = match problem {
        "patch" => (
            scene_text(
                element,
                lambda,
                penalty,
                "1",
                ["0.10*t*x".into(), "-0.05*t*y".into(), "0.08*t*z".into()],
            ),
            Box::new(|x: [f64; 3]| [0.10 * x[0], -0.05 * x[1], 0.08 * x[2]]),
        ),
        _ => {
            let reference = GrowingSphere::paper(lambda, 1.0, EnergyConvention::PerReferenceVolume)?.solve(1e-11)?;
            let c = reference.displacement(1.0);
            (
                scene_text(
                    element,
                    lambda,
                    penalty,
                    "1 + 0.3*r",
                    [format!("{c:?}*t*x"), format!("{c:?}*t*y"), format!("{c:?}*t*z")],
                ),
                Box::new(move |x: [f64; 3]| {
                    let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
                    let ur = reference.displacement(r);
                    [ur * x[0] / r, ur * x[1] / r, ur * x[2] / r]
                }),
            )
        }
    };
    let scene = Scene::from_toml_str(&text, "nitsche_penalty")?;
    let dir = std::env::temp_dir().join(format!("immergrow-nitsche-penalty-{}", std::process::id()));
    let clock = Instant::now();
    let result = run(&scene, &dir, &mut |_| {});
    let seconds = clock.elapsed().as_secs_f64();
    std::fs::remove_dir_all(&dir).ok();
    let row = |max_probe_error, newton_iterations, load_steps, failure| Row {
        problem,
        element,
        lambda_over_mu: lambda,
        scaling,
        max_probe_error,
        newton_iterations,
        load_steps,
        seconds,
        failure,
    };
    Ok(match result {
        Ok(s) => {
            let error = s
                .probes
                .iter()
                .filter_map(|p| {
                    let d = p.displacement?;
                    let e = exact(p.point);
                    Some((0..3).map(|k| (d[k] - e[k]).powi(2)).sum::<f64>().sqrt())
                })
                .fold(0.0, f64::max);
            let iterations = s.steps.iter().map(|st| st.residuals.len() - 1).sum();
            row(Some(error), iterations, s.steps.len(), None)
        }
        Err(e) => row(None, 0, 0, Some(e.to_string())),
    })
}

fn plot(rows: &[Row], path: &Path) -> Result<(), Box<dyn std::error::Error>> {
    use plotters::prelude::*;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let errors: Vec<f64> = rows.iter().filter_map(|r| r.max_probe_error).collect();
    let (emin, emax) = errors
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &e| (a.min(e.max(1e-16)), b.max(e)));
    let tmp = path.with_extension("svg.tmp");
    {
        let root = SVGBackend::new(&tmp, (900, 650)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "Nitsche's condition: largest probe error against λ/μ",
                ("sans-serif", 22),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d((0.5..2e4).log_scale(), (emin * 0.3..emax * 3.0).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("λ/μ")
            .y_desc("largest probe error of u (failed runs left out)")
            .x_label_formatter(&|v| format!("{v:.0e}"))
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
        let mut series: Vec<(&str, &str, &str)> = Vec::new();
        for r in rows {
            let key = (r.problem, r.element, r.scaling);
            if !series.contains(&key) {
                series.push(key);
            }
        }
        for (i, key) in series.iter().enumerate() {
            let colour = colours[i % colours.len()];
            let points: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| (r.problem, r.element, r.scaling) == *key)
                .filter_map(|r| r.max_probe_error.map(|e| (r.lambda_over_mu, e.max(1e-16))))
                .collect();
            chart
                .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))?
                .label(format!("{} {} penalty × {}/h", key.0, key.1, key.2))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
            chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE)
            .border_style(BLACK)
            .draw()?;
        root.present()?;
    }
    std::fs::rename(&tmp, path)?;
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let json = std::env::args().any(|a| a == "--json");
    let mut rows = Vec::new();
    if !json {
        println!("| problem | element | λ/μ | penalty × | largest probe error | Newton its (steps) | seconds |");
        println!("|---|---|---|---|---|---|---|");
    }
    for problem in ["patch", "sphere"] {
        for element in ["Q1", "Q2P1"] {
            for lambda in [1.0, 10.0, 100.0, 1e3, 1e4] {
                for scaling in ["mu", "E0"] {
                    let r = measure(problem, element, lambda, scaling)?;
                    if json {
                        println!("{}", serde_json::to_string(&r)?);
                    } else {
                        let error = match (&r.max_probe_error, &r.failure) {
                            (Some(e), _) => format!("{e:.2e}"),
                            (None, Some(f)) => format!("failed: {}", f.chars().take(60).collect::<String>()),
                            _ => "–".into(),
                        };
                        println!(
                            "| {} | {} | {:e} | {} | {error} | {} ({}) | {:.2} |",
                            r.problem,
                            r.element,
                            r.lambda_over_mu,
                            if r.scaling == "E0" { "E₀/h" } else { "μ/h" },
                            r.newton_iterations,
                            r.load_steps,
                            r.seconds
                        );
                    }
                    rows.push(r);
                }
            }
        }
    }
    plot(&rows, Path::new("out/nitsche_penalty.svg"))?;
    Ok(())
}
