//! The paper's second benchmark (its Fig. 5; docs/model.md (M41)–(M46)): the growing eighth ball
//! (ϑ = 1 + 0.3 r, λ = 10, μ = 1) against the rigid half-space z > 1.1, with symmetry on
//! x = 0, y = 0, z = 0 and penalty contact integrated over the embedded surface.
//!
//! Default: runs the built-in scene `examples/scenes/sphere_contact.toml` through
//! `immergrow::runner` (as `immergrow run` does) and prints, per load step, the Newton
//! residuals, the active contact points, the contact force and the largest penetration.
//! VTK output (cells, interface, contact points with pressure and gap, .pvd) goes to
//! `out/sphere_contact/`.
//!
//! `--sweep`: the speed/accuracy trade-off of the penalty. The same problem, composed from
//! the library directly, for β̂ = 1e1 … 1e8 and 1e10 (β = β̂ μ / h) with the pure penalty, and
//! for the augmented Lagrangian at β̂ = 10 and 1000 with 1, 2, 4, 8 and 16 Uzawa updates per step: the
//! largest penetration, the contact force F_z, Newton iterations per load step, wall time,
//! and a Lanczos estimate of the condition number of the final tangent. Table on stdout,
//! plots `out/sphere_contact/penalty_tradeoff.svg`, and `--json` for the rows.
//!
//!   cargo run --release --example sphere_contact
//!   cargo run --release --example sphere_contact -- --n 16 --penalty 1000 --method augmented_lagrangian
//!   cargo run --release --example sphere_contact -- --sweep [--n 8] [--json] [--residual-line-search]

use immergrow::contact::{ContactLaw, ContactMethod};
use immergrow::material::{EnergyConvention, GrowthMaterial, NeoHookean, PrescribedGrowth};
use immergrow::runner::{run, RunEvent};
use immergrow::scene::Scene;
use immergrow::solver::condition::estimate_condition_number;
use immergrow::solver::stabilization::GhostPenalty;
use immergrow::solver::{default_linear_solver, ContactTerm, DofMap, LineSearch, Newton, NewtonOptions, Problem};
use std::path::{Path, PathBuf};
use std::time::Instant;

const SCENE: &str = include_str!("scenes/sphere_contact.toml");

fn value_after(args: &[String], flag: &str) -> Result<Option<String>, String> {
    match args.iter().position(|a| a == flag) {
        None => Ok(None),
        Some(i) => args
            .get(i + 1)
            .cloned()
            .map(Some)
            .ok_or(format!("{flag} needs a value")),
    }
}

/// One run of the sweep.
#[derive(Debug, Clone, serde::Serialize)]
struct Row {
    method: &'static str,
    /// Dimensionless β̂ (β = β̂ μ / h).
    penalty: f64,
    /// Uzawa updates allowed per load step (0: pure penalty).
    updates: usize,
    max_penetration: f64,
    force_z: f64,
    active_points: usize,
    /// Newton iterations per load step (all solves of the step).
    iterations: Vec<usize>,
    seconds: f64,
    condition: f64,
}

fn solve_direct(
    scene: &Scene,
    method: ContactMethod,
    beta_hat: f64,
    updates: usize,
    line_search: LineSearch,
) -> Result<Row, Box<dyn std::error::Error>> {
    let clock = Instant::now();
    let space = scene.space()?;
    let body = scene.discrete_level_set()?;
    let quadrature = scene.quadrature()?;
    let rules = scene.cell_rules_for(&body, quadrature.as_ref(), true)?;
    let dofs = DofMap::new(&space, &rules, &["x_min", "y_min", "z_min"])?;
    let material = GrowthMaterial::new(
        NeoHookean::new(10.0, 1.0)?,
        PrescribedGrowth::new(|x, t| {
            let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
            1.0 + t * 0.3 * r
        }),
        EnergyConvention::PerReferenceVolume,
    );
    let ghost = GhostPenalty::new(&space, &dofs, &rules, 0.1, 1.0)?;
    let h = space.grid().cell_size()[0];
    let contact = ContactTerm::new(scene.obstacles()?, ContactLaw::new(beta_hat * 1.0 / h, method)?);
    let problem = Problem::new(&space, &rules, &dofs, &material)?
        .with_constant_form(&ghost)?
        .with_surface_load(&contact)?;
    let mut linear = default_linear_solver(&problem);
    let options = NewtonOptions {
        load_steps: scene.solver.load_steps,
        relative_tolerance: scene.solver.tolerance,
        line_search,
        ..NewtonOptions::default()
    };
    let mut done = 0usize;
    let mut update = |u: &[f64]| {
        if done >= updates {
            done = 0;
            return Ok(false);
        }
        done += 1;
        contact.update_multipliers(&problem, u)?;
        Ok(true)
    };
    let result = Newton::new(&problem, options)
        .linear_solver(linear.as_mut())
        .augmented(&mut update)
        .run()?;
    let seconds = clock.elapsed().as_secs_f64();
    let report = contact.report(&problem, &result.displacement)?;
    let tangent = problem
        .assemble(&result.displacement, 1.0, 0.0, true)?
        .tangent
        .ok_or("no tangent")?;
    let condition = estimate_condition_number(problem.matrix(&tangent)?, |i| dofs.is_constrained(i))?;
    Ok(Row {
        method: method.name(),
        penalty: beta_hat,
        updates,
        max_penetration: report.max_penetration,
        force_z: report.force[2],
        active_points: report.active_points,
        iterations: result.steps.iter().map(|s| s.total_iterations()).collect(),
        seconds,
        condition: condition.condition,
    })
}

fn plot(rows: &[Row], path: &Path) -> Result<(), Box<dyn std::error::Error>> {
    use plotters::prelude::*;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let penalty: Vec<&Row> = rows.iter().filter(|r| r.updates == 0).collect();
    let al: Vec<&Row> = rows.iter().filter(|r| r.updates > 0).collect();
    let floor = 1e-14;
    let (pmin, pmax) = rows.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| {
        let p = r.max_penetration.max(floor);
        (a.min(p), b.max(p))
    });
    let tmp = path.with_extension("svg.tmp");
    {
        let root = SVGBackend::new(&tmp, (1300, 560)).into_drawing_area();
        root.fill(&WHITE)?;
        let (left, right) = root.split_horizontally(650);
        let mut chart = ChartBuilder::on(&left)
            .caption("Penalty: penetration against beta", ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d((3.0..3e10f64).log_scale(), (pmin * 0.3..pmax * 3.0).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("beta / (mu / h)")
            .y_desc("largest penetration")
            .x_label_formatter(&|v| format!("{v:.0e}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()?;
        let pts: Vec<(f64, f64)> = penalty
            .iter()
            .map(|r| (r.penalty, r.max_penetration.max(floor)))
            .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), &RED))?
            .label("penalty")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, RED.filled())))?;
        chart.configure_series_labels().border_style(BLACK).draw()?;
        let umax = al.iter().map(|r| r.updates).max().unwrap_or(1) as f64;
        let mut chart = ChartBuilder::on(&right)
            .caption("Augmented Lagrangian", ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d((0.7..umax * 1.5).log_scale(), (pmin * 0.3..pmax * 3.0).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("Uzawa updates per load step")
            .y_desc("largest penetration")
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()?;
        for (beta_hat, colour) in [(10.0, BLUE), (1000.0, GREEN)] {
            let pts: Vec<(f64, f64)> = al
                .iter()
                .filter(|r| r.penalty == beta_hat)
                .map(|r| (r.updates as f64, r.max_penetration.max(floor)))
                .collect();
            chart
                .draw_series(LineSeries::new(pts.clone(), &colour))?
                .label(format!("beta = {beta_hat} mu/h"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, colour.filled())))?;
        }
        chart.configure_series_labels().border_style(BLACK).draw()?;

        root.present()?;
    }
    std::fs::rename(&tmp, path)?;
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if std::env::var("RUST_LOG").is_ok() {
        immergrow::logging::init_from_env(log::LevelFilter::Info);
    }
    let scene = Scene::from_toml_str(SCENE, "examples/scenes/sphere_contact.toml")?;
    let mut table: toml::Table = scene.to_toml_string()?.parse()?;
    let set = |table: &mut toml::Table, section: &str, key: &str, value: toml::Value| {
        if let Some(toml::Value::Table(t)) = table.get_mut(section) {
            t.insert(key.to_string(), value);
        }
    };
    if let Some(n) = value_after(&args, "--n")? {
        let n: i64 = n.parse().map_err(|_| format!("--n: '{n}' is not a cell count"))?;
        set(
            &mut table,
            "mesh",
            "cells",
            toml::Value::Array(vec![toml::Value::Integer(n); 3]),
        );
    }
    if let Some(d) = value_after(&args, "--degree")? {
        let d: i64 = d.parse().map_err(|_| format!("--degree: '{d}' is not a degree"))?;
        set(&mut table, "mesh", "degree", toml::Value::Integer(d));
        set(&mut table, "quadrature", "order", toml::Value::Integer(d + 2));
    }
    if let Some(p) = value_after(&args, "--penalty")? {
        let p: f64 = p.parse().map_err(|_| format!("--penalty: '{p}' is not a number"))?;
        set(&mut table, "contact", "penalty", toml::Value::Float(p));
    }
    if let Some(m) = value_after(&args, "--method")? {
        set(&mut table, "contact", "method", toml::Value::String(m));
    }
    let vtk = !args.iter().any(|a| a == "--no-vtk");
    set(&mut table, "output", "vtk", toml::Value::Boolean(vtk));
    let scene = Scene::from_toml_str(
        &toml::to_string(&table)?,
        "sphere_contact (built-in scene with overrides)",
    )?;
    let out = value_after(&args, "--out")?.map_or_else(|| PathBuf::from("out/sphere_contact"), PathBuf::from);
    let m = &scene.mesh;
    let contact = scene.contact.as_ref().ok_or("the scene has no [contact]")?;

    // The energy line search unless --residual-line-search (for comparison).
    let line_search = if args.iter().any(|a| a == "--residual-line-search") {
        LineSearch::Residual
    } else {
        LineSearch::Energy
    };
    if args.iter().any(|a| a == "--sweep") {
        let mut rows = Vec::new();
        for e in [1, 2, 3, 4, 5, 6, 7, 8, 10] {
            eprintln!("penalty beta^ = 1e{e}");
            rows.push(solve_direct(
                &scene,
                ContactMethod::Penalty,
                10f64.powi(e),
                0,
                line_search,
            )?);
        }
        for beta_hat in [10.0, 1000.0] {
            for updates in [1, 2, 4, 8, 16] {
                eprintln!("augmented Lagrangian, beta^ = {beta_hat}, {updates} updates");
                rows.push(solve_direct(
                    &scene,
                    ContactMethod::AugmentedLagrangian,
                    beta_hat,
                    updates,
                    line_search,
                )?);
            }
        }
        if args.iter().any(|a| a == "--json") {
            println!(
                "{}",
                serde_json::json!({ "n": m.cells[0], "degree": m.degree, "rows": rows })
            );
        } else {
            println!(
                "Growing eighth ball against z > 1.1, {}^3 Q{} cells (h = {}), 5 load steps",
                m.cells[0],
                m.degree,
                (scene.mesh.max[0] - scene.mesh.min[0]) / m.cells[0] as f64
            );
            println!(
                "{:>22} {:>8} {:>8} {:>12} {:>12} {:>7} {:>18} {:>8} {:>10}",
                "method", "beta^", "updates", "penetration", "F_z", "active", "Newton per step", "seconds", "kappa"
            );
            for r in &rows {
                let its: Vec<String> = r.iterations.iter().map(|i| i.to_string()).collect();
                println!(
                    "{:>22} {:>8.0e} {:>8} {:>12.3e} {:>12.6e} {:>7} {:>18} {:>8.2} {:>10.2e}",
                    r.method,
                    r.penalty,
                    r.updates,
                    r.max_penetration,
                    r.force_z,
                    r.active_points,
                    its.join(","),
                    r.seconds,
                    r.condition
                );
            }
        }
        let path = out.join("penalty_tradeoff.svg");
        plot(&rows, &path)?;
        eprintln!("plot: {}", path.display());
        return Ok(());
    }

    println!(
        "Growing eighth ball (theta = {}) against z > 1.1: {}^3 Q{} cells, contact {} with beta^ = {}",
        scene.growth.theta.source(),
        m.cells[0],
        m.degree,
        contact.method_name(),
        contact.penalty
    );
    let summary = run(&scene, &out, &mut |event| {
        if let RunEvent::Step { t, iterations, .. } = event {
            eprintln!("  load t = {t:.3} converged in {iterations} Newton iterations");
        }
    })?;
    println!(
        "{} dofs, {} active cells ({} cut), linear solver {}",
        summary.dofs, summary.cells.active, summary.cells.cut, summary.linear_solver
    );
    println!(
        "{:>6} {:>7} {:>12} {:>13} {:>8}  Newton |R|",
        "t", "active", "F_z", "penetration", "updates"
    );
    for step in &summary.steps {
        let c = step.contact.as_ref().ok_or("contact missing from the summary")?;
        let r: Vec<String> = step.residuals.iter().map(|r| format!("{r:.1e}")).collect();
        println!(
            "{:>6.3} {:>7} {:>12.5e} {:>13.4e} {:>8}  {}",
            step.t,
            c.active_points,
            c.force[2],
            c.max_penetration,
            c.multiplier_updates,
            r.join(" ")
        );
        for (k, again) in c.augmented_residuals.iter().enumerate() {
            let r: Vec<String> = again.iter().map(|r| format!("{r:.1e}")).collect();
            println!("{:>50} {}  {}", "after update", k + 1, r.join(" "));
        }
    }
    for p in &summary.probes {
        match p.displacement {
            Some(u) => println!("probe {:?}: u = ({:.6}, {:.6}, {:.6})", p.point, u[0], u[1], u[2]),
            None => println!("probe {:?}: outside the body", p.point),
        }
    }
    println!(
        "seconds: set-up {:.3}, Newton {:.3} (assembly {:.3}, solves {:.3}), output {:.3}; written to {}",
        summary.timings.setup,
        summary.timings.newton,
        summary.timings.assembly,
        summary.timings.solve,
        summary.timings.output,
        out.display()
    );
    Ok(())
}
