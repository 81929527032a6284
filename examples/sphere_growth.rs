//! The paper's first benchmark: a ball of radius 1 grows with ϑ(X) = 1 + 0.3|X|
//! (compressible Neo-Hookean of eq 19, energy per reference volume), an eighth of it on
//! [0, 1.25]³ with symmetry on x = 0, y = 0, z = 0, solved on the fixed background grid.
//! Prints the set-up, the Newton residuals of every load step, and the radial displacement
//! at probes on the x axis against the radially symmetric reference solution.
//!
//! Run (defaults: the paper's 8³ linear cells, λ = 10, μ = 1, 2 load steps):
//!   cargo run --release --example sphere_growth
//!   cargo run --release --example sphere_growth -- --n 16 --degree 2 --lambda 100 --steps 4

use immergrow::benchmarks::growing_sphere::GrowingSphere;
use immergrow::geometry::{CellKind, CellRules, DiscreteLevelSet, RuleOptions, Sphere};
use immergrow::material::{EnergyConvention, GrowthMaterial, NeoHookean, PrescribedGrowth};
use immergrow::mesh::{Grid, LagrangeSpace};
use immergrow::quadrature::Saye;
use immergrow_solver::{solve, DofMap, NewtonOptions, Problem};
use std::time::Instant;

fn value_after<T: std::str::FromStr>(args: &[String], flag: &str, default: T) -> Result<T, String> {
    match args.iter().position(|a| a == flag) {
        None => Ok(default),
        Some(i) => args
            .get(i + 1)
            .ok_or(format!("{flag} needs a value"))?
            .parse()
            .map_err(|_| format!("{flag}: '{}' is not a valid value", args[i + 1])),
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = value_after(&args, "--n", 8)?;
    let degree: usize = value_after(&args, "--degree", 1)?;
    let lambda: f64 = value_after(&args, "--lambda", 10.0)?;
    let steps: usize = value_after(&args, "--steps", 2)?;
    let mu = 1.0;

    let start = Instant::now();
    let grid = Grid::new([0.0; 3], [1.25; 3], [n; 3])?;
    let space = LagrangeSpace::new(grid.clone(), degree)?;
    // Level set by nodal interpolation of R − |x| (eq 22) on the displacement space.
    let level_set = DiscreteLevelSet::interpolate(space.clone(), &Sphere::new([0.0; 3], 1.0)?);
    let options = RuleOptions {
        geometry_degree: degree,
        interior_order: degree + 1,
        surface: false,
    };
    let rules = CellRules::build(&grid, &level_set, &Saye::new(degree + 2)?, options)?;
    let dofs = DofMap::new(&space, &rules, &["x_min", "y_min", "z_min"])?;
    let setup_seconds = start.elapsed().as_secs_f64();

    let material = GrowthMaterial::new(
        NeoHookean::new(lambda, mu)?,
        // Load steps scale the growth: ϑ(X, t) = 1 + t (ϑ(X) − 1).
        PrescribedGrowth::new(|x, t| 1.0 + t * 0.3 * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()),
        EnergyConvention::PerReferenceVolume,
    );
    let problem = Problem {
        space: &space,
        rules: &rules,
        dofs: &dofs,
        material: &material,
    };
    let newton = NewtonOptions {
        load_steps: steps,
        relative_tolerance: 1e-10,
        ..Default::default()
    };
    let solve_start = Instant::now();
    let result = solve(&problem, &newton)?;
    let solve_seconds = solve_start.elapsed().as_secs_f64();

    let count = |kind| rules.kinds().iter().filter(|k| **k == kind).count();
    println!(
        "Growing eighth ball, theta = 1 + 0.3 r, Neo-Hookean lambda = {lambda}, mu = {mu}, energy per reference volume"
    );
    println!(
        "grid {n}^3 cells of [0,1.25]^3, Q{degree}, Saye q = {}: {} active cells ({} cut), {} dofs ({} constrained)",
        degree + 2,
        count(CellKind::Inside) + count(CellKind::Cut),
        count(CellKind::Cut),
        dofs.n_dofs(),
        dofs.n_constrained()
    );
    for step in &result.steps {
        let residuals: Vec<String> = step.residuals.iter().map(|r| format!("{r:.2e}")).collect();
        println!(
            "load t = {:.3}: {} Newton iterations, |R| = {}",
            step.t,
            step.iterations(),
            residuals.join(", ")
        );
    }
    let reference = GrowingSphere::paper(lambda, mu, EnergyConvention::PerReferenceVolume)?.solve(1e-12)?;
    println!(
        "{:>6} {:>14} {:>14} {:>10}",
        "r", "u_r computed", "u_r reference", "error"
    );
    for r in [0.25, 0.5, 0.75, 1.0] {
        let u = dofs
            .displacement_at(&space, &result.displacement, [r, 0.0, 0.0])
            .ok_or("probe outside the body")?;
        let exact = reference.displacement(r);
        println!(
            "{r:>6.2} {:>14.6e} {exact:>14.6e} {:>10.2e}",
            u[0],
            (u[0] - exact).abs()
        );
    }
    println!("seconds: set-up {setup_seconds:.3}, Newton (assembly + solves) {solve_seconds:.3}");
    Ok(())
}
