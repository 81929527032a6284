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
//! Composed from the library directly (no scene file), as a user's own driver would be.

use immergrow::geometry::{CellRules, DiscreteLevelSet, LevelSet, RuleOptions, Sphere};
use immergrow::material::{EnergyConvention, GrowthMaterial, NeoHookean, PrescribedGrowth};
use immergrow::mesh::{Grid, LagrangeSpace};
use immergrow::quadrature::Saye;
use immergrow::solver::mapping::{next_stage, MassMatrix, ProjectionOptions, ReferenceMap};
use immergrow::solver::stabilization::GhostPenalty;
use immergrow::solver::{default_linear_solver, DofMap, Newton, NewtonOptions, Problem};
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
    /// Wall seconds per stage (Newton and the mapping after it).
    stage_seconds: Vec<f64>,
}

fn rules_for(level_set: &DiscreteLevelSet<3>) -> Result<CellRules<3>, Box<dyn std::error::Error>> {
    let space = level_set.space();
    let options = RuleOptions {
        geometry_degree: space.degree(),
        interior_order: space.degree() + 1,
        surface: false,
    };
    Ok(CellRules::build(
        space.grid(),
        level_set,
        &Saye::new(space.degree() + 2)?,
        options,
    )?)
}

/// Largest |r − radius| of the zero level set along 400 rays of the positive octant.
fn radius_error(level_set: &DiscreteLevelSet<3>, radius: f64) -> f64 {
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

/// Grows the eighth ball R₀ with ϑ(X) (total) in `stages` stages on n³ Q1 cells of [0, 1.25]³.
fn grow(
    n: usize,
    r0: f64,
    theta: fn([f64; 3]) -> f64,
    stages: usize,
    mass: MassMatrix,
    exact_radius: Option<f64>,
) -> Result<Run, Box<dyn std::error::Error>> {
    let clock = Instant::now();
    let grid = Grid::new([0.0; 3], [1.25; 3], [n; 3])?;
    let space = LagrangeSpace::new(grid, 1)?;
    let h = 1.25 / n as f64;
    let mut body = DiscreteLevelSet::interpolate(space.clone(), &Sphere::new([0.0; 3], r0)?);
    let mut map = ReferenceMap::identity(&space);
    let (mut newton, mut stage_seconds) = (Vec::new(), Vec::new());
    let (mut mapping_seconds, mut mapping_volume_change) = (0.0, 0.0_f64);
    let mut volume = 0.0;
    for stage in 1..=stages {
        let stage_clock = Instant::now();
        let rules = rules_for(&body)?;
        if stage > 1 {
            mapping_volume_change = mapping_volume_change.max((rules.total_volume() - volume).abs() / volume);
        }
        let dofs = DofMap::new(&space, &rules, &["x_min", "y_min", "z_min"])?;
        let (t0, span) = ((stage - 1) as f64 / stages as f64, 1.0 / stages as f64);
        let material = GrowthMaterial::new(
            NeoHookean::new(10.0, 1.0)?,
            PrescribedGrowth::new(move |x, t| 1.0 + (t0 + span * t) * (theta(x) - 1.0)),
            EnergyConvention::PerReferenceVolume,
        );
        let ghost = GhostPenalty::new(&space, &dofs, &rules, 0.1, 1.0)?;
        let mut problem = Problem::new(&space, &rules, &dofs, &material)?.with_constant_form(&ghost)?;
        if stage > 1 {
            problem = problem.with_reference_map(&map)?;
        }
        let mut linear = default_linear_solver(&problem);
        let options = NewtonOptions {
            load_steps: 2,
            ..NewtonOptions::default()
        };
        let result = Newton::new(&problem, options).linear_solver(linear.as_mut()).run()?;
        newton.push(result.steps.iter().map(|s| s.iterations()).sum());
        volume = problem
            .cell_fields(&result.displacement, 1.0)?
            .iter()
            .map(|c| c.deformed_volume)
            .sum();
        // Map the grown body back onto the grid, with the map to the original configuration;
        // after the last stage too, for the final body's radius and volume as the next stage
        // would see it.
        let mapping_clock = Instant::now();
        let options = ProjectionOptions {
            mass,
            outside: -3.0 * h,
            reach: 2.0,
            order: 3,
        };
        let old = &body;
        let next = next_stage(&space, &dofs, &result.displacement, &|x| old.value(x), &map, &options)?;
        body = next.level_set;
        if stage < stages {
            map = next.map;
            mapping_seconds += mapping_clock.elapsed().as_secs_f64();
        }
        stage_seconds.push(stage_clock.elapsed().as_secs_f64());
    }
    let final_volume = rules_for(&body)?.total_volume();
    let (volume_error, radius_err) = match exact_radius {
        Some(r) => (
            (final_volume - std::f64::consts::PI / 6.0 * r.powi(3)).abs() / (std::f64::consts::PI / 6.0 * r.powi(3)),
            radius_error(&body, r),
        ),
        None => (f64::NAN, f64::NAN),
    };
    Ok(Run {
        n,
        mass: match mass {
            MassMatrix::Consistent => "consistent",
            MassMatrix::Lumped => "lumped",
        },
        stages,
        volume: final_volume,
        volume_error,
        radius_error: radius_err,
        mapping_volume_change,
        mapping_seconds,
        seconds: clock.elapsed().as_secs_f64(),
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
        let run = grow(
            n,
            0.4,
            |x| 3.0 - 0.5 * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) / 0.16,
            stages,
            MassMatrix::Consistent,
            None,
        )?;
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
        for mass in [MassMatrix::Consistent, MassMatrix::Lumped] {
            rows.push(grow(n, 0.5, |_| 2.0, 4, mass, Some(1.0))?);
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
