//! The paper's first benchmark, the README's main job: a ball of radius 1 grows with
//! ϑ(X) = 1 + 0.3|X| (compressible Neo-Hookean, docs/model.md (M6)), an eighth of it on [0, 1.25]³
//! with symmetry on x = 0, y = 0, z = 0, solved on the fixed background grid with the
//! ghost penalty. The built-in scene is `examples/scenes/sphere_benchmark.toml`; this
//! program runs it through `immergrow::runner` (as `immergrow run` does) and prints the
//! summary: Newton residuals of every load step, probes against the radial reference
//! solution, the L² error, volumes and timings. Output goes to `out/sphere_growth/`.
//!
//! Run (defaults: 8³ linear cells, λ = 10, μ = 1, energy per reference volume, γ = 0.1):
//!   cargo run --release --example sphere_growth
//!   cargo run --release --example sphere_growth -- --n 16 --degree 2 --energy intermediate --gamma 0.1 --steps 2

use immergrow::runner::{run, RunEvent};
use immergrow::scene::Scene;
use std::path::PathBuf;

const SCENE: &str = include_str!("scenes/sphere_benchmark.toml");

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

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    // Log lines only when RUST_LOG is set (`debug` shows every Newton iteration).
    if std::env::var("RUST_LOG").is_ok() {
        immergrow::logging::init_from_env(log::LevelFilter::Info);
    }
    let mut scene = Scene::from_toml_str(SCENE, "examples/scenes/sphere_benchmark.toml")?;
    // Overrides, applied to the TOML text so that they are validated like a scene file.
    let mut text = scene.to_toml_string()?;
    let mut table: toml::Table = text.parse()?;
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
    if let Some(l) = value_after(&args, "--lambda")? {
        let l: f64 = l.parse().map_err(|_| format!("--lambda: '{l}' is not a number"))?;
        set(&mut table, "material", "lambda", toml::Value::Float(l));
    }
    if let Some(e) = value_after(&args, "--energy")? {
        set(&mut table, "material", "energy", toml::Value::String(e));
    }
    if let Some(s) = value_after(&args, "--steps")? {
        let s: i64 = s.parse().map_err(|_| format!("--steps: '{s}' is not a count"))?;
        set(&mut table, "solver", "load_steps", toml::Value::Integer(s));
    }
    if let Some(g) = value_after(&args, "--gamma")? {
        let g: f64 = g.parse().map_err(|_| format!("--gamma: '{g}' is not a number"))?;
        let mut t = toml::Table::new();
        if g > 0.0 {
            t.insert("method".into(), toml::Value::String("ghost_penalty".into()));
            t.insert("gamma".into(), toml::Value::Float(g));
        } else {
            t.insert("method".into(), toml::Value::String("none".into()));
        }
        table.insert("stabilization".into(), toml::Value::Table(t));
    }
    let vtk = !args.iter().any(|a| a == "--no-vtk");
    set(&mut table, "output", "vtk", toml::Value::Boolean(vtk));
    text = toml::to_string(&table)?;
    scene = Scene::from_toml_str(&text, "sphere_growth (built-in scene with overrides)")?;
    let out = value_after(&args, "--out")?.map_or_else(|| PathBuf::from("out/sphere_growth"), PathBuf::from);

    let m = &scene.mesh;
    println!(
        "Growing eighth ball, theta = {}, {:?}, energy {}; grid {}x{}x{} cells of [0,1.25]^3, Q{}, {}",
        scene.growth.theta.source(),
        scene.material.model,
        scene.material.energy.name(),
        m.cells[0],
        m.cells[1],
        m.cells[2],
        m.degree,
        scene.quadrature.name(),
    );
    let summary = run(&scene, &out, &mut |event| {
        if let RunEvent::Step { t, iterations, .. } = event {
            eprintln!("  load t = {t:.3} converged in {iterations} Newton iterations");
        }
    })?;
    println!(
        "{} active cells ({} cut), {} dofs ({} constrained), stabilisation {}, linear solver {}",
        summary.cells.active,
        summary.cells.cut,
        summary.dofs,
        summary.constrained_dofs,
        summary.stabilization,
        summary.linear_solver
    );
    for step in &summary.steps {
        let r: Vec<String> = step.residuals.iter().map(|r| format!("{r:.2e}")).collect();
        println!(
            "load t = {:.3}: {} Newton iterations, |R| = {}",
            step.t,
            step.residuals.len() - 1,
            r.join(", ")
        );
    }
    println!(
        "{:>24} {:>14} {:>14} {:>10}",
        "probe X", "|u| computed", "|u| reference", "error"
    );
    for p in &summary.probes {
        let x = format!("({}, {}, {})", p.point[0], p.point[1], p.point[2]);
        match (p.displacement, p.reference_displacement) {
            (Some(u), Some(r)) => {
                let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                let e = [u[0] - r[0], u[1] - r[1], u[2] - r[2]];
                println!("{x:>24} {:>14.6e} {:>14.6e} {:>10.2e}", norm(u), norm(r), norm(e));
            }
            (Some(u), None) => println!("{x:>24} {u:?}"),
            _ => println!("{x:>24} outside the discrete body (level set {:.2e})", p.level_set),
        }
    }
    if let Some(e) = summary.errors {
        println!(
            "L2 error of u: {:.3e} (relative {:.3e})",
            e.l2_displacement, e.l2_relative
        );
    }
    println!(
        "volume: reference {:.6}, deformed {:.6}; seconds: set-up {:.3}, Newton {:.3} (assembly {:.3}, linear solves {:.3}), output {:.3}",
        summary.volume.reference,
        summary.volume.deformed,
        summary.timings.setup,
        summary.timings.newton,
        summary.timings.assembly,
        summary.timings.solve,
        summary.timings.output
    );
    println!("written to {}: {}", out.display(), summary.files.len());
    Ok(())
}
