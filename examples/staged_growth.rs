//! Large growth without remeshing (docs/model.md (M54)–(M58)): grow, map the grown body back onto the fixed
//! grid by L² projection, carry the map to the original configuration, continue.
//!
//! Default: the compatible-growth table. A ball R₀ = 0.5 (an eighth, symmetry on x, y, z = 0)
//! grows with constant ϑ = 2 in 4 stages (stress free: the exact result is the ball of radius
//! 1). For n = 8, 16, 32 Q1 cells on [0, 1.25]³ and both mass matrices: the error of the final
//! body's volume and radius (largest deviation of the zero level set from |x| = 1 over 400
//! rays), the worst volume change of a single mapping, the wall time of the mappings and of
//! the whole run, and Newton iterations.
//!
//! `--theta3`: total ϑ = 3 (27 times the volume) of a ball R₀ = 0.4 in `--stages` stages
//! (default 6) with the compressible Neo-Hookean λ = 10, μ = 1, an incompatible profile
//! ϑ(r) = 3 − 0.5 (r/R₀)² so that residual stresses build up; time and Newton iterations per
//! stage.
//!
//!   cargo run --release --example staged_growth [-- --max-n 16] [--json]
//!   cargo run --release --example staged_growth -- --theta3 [--n 16] [--stages 6]
//!
//! Each run is a scene (the scene's `[stages]`), run by the same stage code as `immergrow run`
//! (`runner::run_grown`, which also projects the final grown body onto the grid, as a next
//! stage would see it, for its volume and radius).

use immergrow::geometry::LevelSet;
use immergrow::runner::run_grown;
use immergrow::scene::Scene;
use std::time::Instant;

#[derive(Debug, Clone, serde::Serialize)]
struct Run {
    n: usize,
    mass: &'static str,
    stages: usize,
    volume: f64,
    volume_error: f64,
    radius_error: f64,
    /// Largest |V_after − V_before| / V_before over the mappings.
    mapping_volume_change: f64,
    mapping_seconds: f64,
    seconds: f64,
    /// Newton iterations per stage (sum over its load steps).
    newton: Vec<usize>,
    /// Wall seconds per stage (set-up, Newton and the mapping after it).
    stage_seconds: Vec<f64>,
}

/// Largest |r − radius| of the zero level set along 400 rays of the positive octant.
fn radius_error(level_set: &dyn LevelSet<3>, radius: f64) -> f64 {
    let mut worst = 0.0_f64;
    for i in 0..20 {
        for j in 0..20 {
            let (theta, phi) = (
                (i as f64 + 0.5) / 20.0 * std::f64::consts::FRAC_PI_2,
                (j as f64 + 0.5) / 20.0 * std::f64::consts::FRAC_PI_2,
            );
            let dir = [theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos()];
            let (mut lo, mut hi) = (0.5 * radius, 1.2 * radius);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if level_set.value(dir.map(|c| c * mid)) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            worst = worst.max((lo - radius).abs());
        }
    }
    worst
}

/// The scene: the eighth ball R₀ growing to ϑ(X) (total, the expression `theta`) in `stages`
/// stages of 2 load steps on n³ Q1 cells of [0, 1.25]³ (compressible Neo-Hookean λ = 10,
/// μ = 1, the pointwise dilatation, ghost penalty, Saye's rule with 3 points per segment),
/// projected with `mass`.
fn scene(n: usize, r0: f64, theta: &str, stages: usize, mass: &str) -> Result<Scene, Box<dyn std::error::Error>> {
    let text = format!(
        r#"
[mesh]
max = [1.25, 1.25, 1.25]
cells = [{n}, {n}, {n}]
dilatation = "pointwise"
[geometry]
shape = "sphere"
radius = {r0:?}
[quadrature]
order = 3
[material]
lambda = 10.0
mu = 1.0
[growth]
theta = "{theta}"
[boundary]
symmetry = ["x_min", "y_min", "z_min"]
[solver]
load_steps = 2
[stages]
count = {stages}
mass = "{mass}"
[output]
vtk = false
"#
    );
    Ok(Scene::from_toml_str(&text, "staged_growth")?)
}

/// Grows the scene's ball in stages; with `exact_radius`, the final body against the ball of
/// that radius.
fn grow(
    n: usize,
    r0: f64,
    theta: &str,
    stages: usize,
    mass: &'static str,
    exact_radius: Option<f64>,
) -> Result<Run, Box<dyn std::error::Error>> {
    let clock = Instant::now();
    let scene = scene(n, r0, theta, stages, mass)?;
    let dir = std::env::temp_dir().join(format!("immergrow-staged-growth-{}-{n}-{mass}", std::process::id()));
    let (summary, body) = run_grown(&scene, &dir, &mut |_| {})?;
    let seconds = clock.elapsed().as_secs_f64();
    std::fs::remove_dir_all(&dir).ok();
    // The final body's volume as the next stage would see it: its cell rules.
    let final_volume = scene
        .cell_rules_for(&body, scene.quadrature()?.as_ref(), false)?
        .total_volume();
    let mut mapping_volume_change = 0.0_f64;
    for pair in summary.stages.windows(2) {
        let before = pair[0].volume.deformed;
        mapping_volume_change = mapping_volume_change.max((pair[1].volume.reference - before).abs() / before);
    }
    let newton = (1..=stages)
        .map(|k| {
            let steps = summary.steps.iter().filter(|s| s.stage == k);
            steps.map(|s| s.residuals.len() - 1).sum()
        })
        .collect();
    let stage_seconds = summary
        .stages
        .iter()
        .map(|s| s.timings.setup + s.timings.newton + s.timings.mapping)
        .collect();
    let ball = |r: f64| std::f64::consts::PI / 6.0 * r.powi(3);
    let (volume_error, radius_err) = match exact_radius {
        Some(r) => ((final_volume - ball(r)).abs() / ball(r), radius_error(&body, r)),
        None => (f64::NAN, f64::NAN),
    };
    Ok(Run {
        n,
        mass,
        stages,
        volume: final_volume,
        volume_error,
        radius_error: radius_err,
        mapping_volume_change,
        mapping_seconds: summary.timings.mapping,
        seconds,
        newton,
        stage_seconds,
    })
}

fn value_after(args: &[String], flag: &str) -> Result<Option<usize>, String> {
    match args.iter().position(|a| a == flag) {
        None => Ok(None),
        Some(i) => args
            .get(i + 1)
            .ok_or(format!("{flag} needs a value"))?
            .parse()
            .map(Some)
            .map_err(|_| format!("{flag}: not a count")),
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let json = args.iter().any(|a| a == "--json");
    if args.iter().any(|a| a == "--theta3") {
        let n = value_after(&args, "--n")?.unwrap_or(16);
        let stages = value_after(&args, "--stages")?.unwrap_or(6);
        let run = grow(n, 0.4, "3 - 0.5*r^2/0.16", stages, "consistent", None)?;
        if json {
            println!("{}", serde_json::to_string(&run)?);
            return Ok(());
        }
        println!("ball R0 = 0.4, theta = 3 - 0.5 (r/R0)^2 (total), {stages} stages, {n}^3 Q1 cells of [0, 1.25]^3");
        println!(
            "initial volume {:.6}, final body volume {:.6} (ratio {:.2}), {:.1} s",
            std::f64::consts::PI / 6.0 * 0.064,
            run.volume,
            run.volume / (std::f64::consts::PI / 6.0 * 0.064),
            run.seconds
        );
        println!("{:>6} {:>8} {:>10}", "stage", "Newton", "seconds");
        for (k, (it, s)) in run.newton.iter().zip(&run.stage_seconds).enumerate() {
            println!("{:>6} {:>8} {:>10.2}", k + 1, it, s);
        }
        return Ok(());
    }
    let max_n = value_after(&args, "--max-n")?.unwrap_or(32);
    let mut rows = Vec::new();
    for n in [8, 16, 32].into_iter().filter(|&n| n <= max_n) {
        for mass in ["consistent", "lumped"] {
            rows.push(grow(n, 0.5, "2", 4, mass, Some(1.0))?);
        }
    }
    if json {
        println!("{}", serde_json::json!({ "rows": rows }));
        return Ok(());
    }
    println!("ball R0 = 0.5, theta = 2 in 4 stages (exact: the ball of radius 1), Q1 on [0, 1.25]^3");
    println!(
        "{:>4} {:>11} {:>12} {:>12} {:>14} {:>10} {:>9} {:>12}",
        "n", "mass", "volume err", "radius err", "max mapping dV", "mapping s", "total s", "Newton"
    );
    for r in &rows {
        println!(
            "{:>4} {:>11} {:>12.3e} {:>12.3e} {:>14.3e} {:>10.2} {:>9.2} {:>12}",
            r.n,
            r.mass,
            r.volume_error,
            r.radius_error,
            r.mapping_volume_change,
            r.mapping_seconds,
            r.seconds,
            r.newton.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(",")
        );
    }
    for mass in ["consistent", "lumped"] {
        let errors: Vec<(usize, f64, f64)> = rows
            .iter()
            .filter(|r| r.mass == mass)
            .map(|r| (r.n, r.volume_error, r.radius_error))
            .collect();
        for w in errors.windows(2) {
            println!(
                "{mass}: rate n = {} -> {}: volume {:.2}, radius {:.2}",
                w[0].0,
                w[1].0,
                (w[0].1 / w[1].1).log2(),
                (w[0].2 / w[1].2).log2()
            );
        }
    }
    Ok(())
}
