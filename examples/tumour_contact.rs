//! A tumour that grows until it is pressed: the stress-driven law ϑ̇ = k(ϑ) ⟨tr Mₑ − p_crit⟩
//! (docs/model.md (M13), (M14)) with a negative p_crit, the homeostatic pressure. A free ball
//! grows; where a rigid neighbour presses it, compression builds up until tr Mₑ = p_crit and
//! growth stops there, while the free side keeps growing.
//!
//! An eighth of the ball R = 1 (symmetry on x, y, z = 0), Q1 on [0, 1.6]³, Neo-Hookean λ = 10,
//! μ = 1, k₀ = 0.5, ϑ_max = 1.8, γ = 2, p_crit = −0.3, over the time (0, 30] in 30 steps,
//! against (a) the plane z = 1.1 and (b) a rigid ball of radius 0.5 touching the tumour's top
//! at z = 1.1. ϑ at a pressed point X = (0, 0, 0.95) and a free point X = (0.95, 0, 0) is
//! printed per step and plotted against time (`out/tumour_contact/theta.svg`); the VTK series
//! of each case is in `out/tumour_contact/{plane,ball}/steps.pvd`.
//!
//!   cargo run --release --example tumour_contact [-- --n 10] [--json]
//!   cargo run --release --example tumour_contact -- --cost    # evolving against prescribed
//!
//! `--cost`: the free ball without an obstacle, the evolving law against
//! the prescribed law ϑ = 1 + 0.3 t x on the same mesh (Q1 n = 16, Q2 n = 8): the wall time
//! of one assembly of residual and tangent, what each Newton iteration assembles, and the
//! history's memory.

use immergrow::contact::{PlaneObstacle, SphereObstacle};
use immergrow::material::{GrowthRate, StressDrivenGrowth};
use immergrow::prelude::*;
use std::path::Path;

/// One case's history: per step the time, ϑ at the pressed and at the free point, the
/// contact force F_z and the Newton iterations.
#[derive(Debug, Clone, serde::Serialize)]
struct Case {
    obstacle: &'static str,
    time: Vec<f64>,
    theta_pressed: Vec<f64>,
    theta_free: Vec<f64>,
    contact_force_z: Vec<f64>,
    newton: Vec<usize>,
    seconds: f64,
}

const PRESSED: [f64; 3] = [0.0, 0.0, 0.95];
const FREE: [f64; 3] = [0.95, 0.0, 0.0];
const END_TIME: f64 = 30.0;
const STEPS: usize = 30;

fn simulate(
    n: usize,
    name: &'static str,
    obstacle: impl immergrow::contact::Obstacle + 'static,
) -> Result<Case, Box<dyn std::error::Error>> {
    let clock = std::time::Instant::now();
    let law = StressDrivenGrowth::new(GrowthRate::new(0.5, 1.8, 2.0)?, -0.3)?;
    let simulation = Simulation::builder(
        Grid::new([0.0; 3], [1.6; 3], [n; 3])?,
        Sphere::new([0.0; 3], 1.0)?,
        NeoHookean::new(10.0, 1.0)?,
        law,
    )
    .symmetry(&["x_min", "y_min", "z_min"])
    .obstacle(obstacle)
    .evolving(END_TIME)
    .load_steps(STEPS)
    .build()?;
    let mut case = Case {
        obstacle: name,
        time: Vec::new(),
        theta_pressed: Vec::new(),
        theta_free: Vec::new(),
        contact_force_z: Vec::new(),
        newton: Vec::new(),
        seconds: 0.0,
    };
    let mut failure = None;
    let dir = Path::new("out/tumour_contact").join(name);
    let result = simulation.solve_with_output_observed(&dir, &mut |record, u, _| {
        let measured = (|| -> Result<(f64, f64, f64), SimulationError> {
            let theta =
                |x| -> Result<f64, SimulationError> { Ok(simulation.probe(u, x)?.map_or(f64::NAN, |p| p.theta)) };
            let force = simulation.contact_report(u)?.map_or(0.0, |r| r.force[2]);
            Ok((theta(PRESSED)?, theta(FREE)?, force))
        })();
        match measured {
            Ok((pressed, free, force)) => {
                case.time.push(END_TIME * record.t);
                case.theta_pressed.push(pressed);
                case.theta_free.push(free);
                case.contact_force_z.push(force);
                case.newton.push(record.total_iterations());
            }
            Err(e) => failure = Some(e),
        }
    });
    if let Some(e) = failure {
        return Err(e.into());
    }
    result?;
    case.seconds = clock.elapsed().as_secs_f64();
    Ok(case)
}

fn plot(cases: &[Case], path: &Path) -> Result<(), Box<dyn std::error::Error>> {
    use plotters::prelude::*;
    std::fs::create_dir_all(path.parent().unwrap_or(Path::new(".")))?;
    let tmp = path.with_extension("svg.tmp");
    {
        let root = SVGBackend::new(&tmp, (900, 600)).into_drawing_area();
        root.fill(&WHITE)?;
        let top = cases
            .iter()
            .flat_map(|c| c.theta_free.iter().chain(&c.theta_pressed))
            .fold(1.0f64, |a, &b| a.max(b));
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "Stress-driven growth against a rigid neighbour: ϑ over time",
                ("sans-serif", 22),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..END_TIME, 1.0..top * 1.02)?;
        chart.configure_mesh().x_desc("time").y_desc("growth ϑ").draw()?;
        let colours = [RED, BLUE];
        for (case, colour) in cases.iter().zip(colours) {
            for (values, which, dashed) in [
                (&case.theta_pressed, "pressed", false),
                (&case.theta_free, "free", true),
            ] {
                let points: Vec<(f64, f64)> = std::iter::once((0.0, 1.0))
                    .chain(case.time.iter().copied().zip(values.iter().copied()))
                    .collect();
                let style = if dashed {
                    colour.mix(0.5).stroke_width(2)
                } else {
                    colour.stroke_width(2)
                };
                chart
                    .draw_series(LineSeries::new(points, style))?
                    .label(format!("{} obstacle, {which} point", case.obstacle))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            }
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE)
            .draw()?;
        root.present()?;
    }
    std::fs::rename(&tmp, path)?;
    Ok(())
}

/// The least of 5 wall times of one assembly of residual and tangent (what a Newton
/// iteration assembles) at a small displacement, t = 0.5 and dt = 0.1, and the history's bytes
/// (0 for prescribed growth), on the free ball.
fn cost<L: GrowthLaw + Sync>(
    degree: usize,
    n: usize,
    law: L,
    evolving: bool,
) -> Result<(f64, usize), Box<dyn std::error::Error>> {
    let mut builder = Simulation::builder(
        Grid::new([0.0; 3], [1.25; 3], [n; 3])?,
        Sphere::new([0.0; 3], 1.0)?,
        NeoHookean::new(10.0, 1.0)?,
        law,
    )
    .degree(degree)
    .symmetry(&["x_min", "y_min", "z_min"]);
    if evolving {
        builder = builder.evolving(2.0);
    }
    let simulation = builder.build()?;
    let problem = simulation.problem()?;
    let u: Vec<f64> = (0..simulation.dofs().n_dofs())
        .map(|d| {
            if simulation.dofs().is_constrained(d) {
                0.0
            } else {
                1e-3 * ((d * 7919 % 97) as f64 / 97.0 - 0.5)
            }
        })
        .collect();
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let clock = std::time::Instant::now();
        problem.assemble(&u, 0.5, 0.1, true)?;
        best = best.min(clock.elapsed().as_secs_f64());
    }
    let bytes = simulation.growth_history().map_or(0, |h| h.memory_bytes());
    Ok((best, bytes))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "--cost") {
        println!("{:>6} {:>12} {:>16} {:>12}", "mesh", "law", "assembly s", "history MB");
        for (degree, n) in [(1, 16), (2, 8)] {
            // Alternating, twice.
            for _ in 0..2 {
                let prescribed = cost(degree, n, PrescribedGrowth::new(|x, t| 1.0 + 0.3 * t * x[0]), false)?;
                let law = StressDrivenGrowth::new(GrowthRate::new(0.5, 1.8, 2.0)?, -0.3)?;
                let evolving = cost(degree, n, law, true)?;
                for (name, (seconds, bytes)) in [("prescribed", prescribed), ("evolving", evolving)] {
                    println!(
                        "{:>6} {:>12} {:>16.4} {:>12.3}",
                        format!("Q{degree} {n}"),
                        name,
                        seconds,
                        bytes as f64 / 1e6
                    );
                }
            }
        }
        return Ok(());
    }
    let n = match args.iter().position(|a| a == "--n") {
        Some(i) => args.get(i + 1).ok_or("--n needs a value")?.parse()?,
        None => 10,
    };
    let plane = simulate(n, "plane", PlaneObstacle::new([0.0, 0.0, 1.1], [0.0, 0.0, -1.0])?)?;
    let ball = simulate(n, "ball", SphereObstacle::new([0.0, 0.0, 1.6], 0.5)?)?;
    let cases = [plane, ball];
    if args.iter().any(|a| a == "--json") {
        println!("{}", serde_json::json!({ "n": n, "cases": cases }));
        return Ok(());
    }
    println!(
        "eighth ball R = 1, Q1 {n}^3 cells of [0, 1.6]^3, stress-driven growth (k0 = 0.5, theta_max = 1.8, \
         gamma = 2, p_crit = -0.3) over (0, {END_TIME}] in {STEPS} steps"
    );
    for case in &cases {
        println!("\nobstacle: {} ({:.1} s)", case.obstacle, case.seconds);
        println!(
            "{:>6} {:>14} {:>14} {:>12} {:>7}",
            "time", "theta pressed", "theta free", "F_z", "Newton"
        );
        for k in (0..case.time.len()).filter(|k| k % 3 == 2 || *k + 1 == case.time.len()) {
            println!(
                "{:>6.1} {:>14.6} {:>14.6} {:>12.4e} {:>7}",
                case.time[k], case.theta_pressed[k], case.theta_free[k], case.contact_force_z[k], case.newton[k]
            );
        }
    }
    let path = Path::new("out/tumour_contact/theta.svg");
    plot(&cases, path)?;
    println!(
        "\nwrote {} and out/tumour_contact/{{plane,ball}}/steps.pvd",
        path.display()
    );
    Ok(())
}
