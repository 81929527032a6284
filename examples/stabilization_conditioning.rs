//! Condition number of the tangent against the smallest cut fraction, without stabilisation,
//! with the ghost penalty and with the finite cell α-method (issue 5, item 3).
//!
//! The eighth ball of radius R = 1 + ε h on [0, 1.25]³ with 5³ cells (h = 0.25): the grid
//! nodes (4h, 0, 0), (0, 4h, 0), (0, 0, 4h) lie on the unit sphere, so a radius just above 1
//! leaves a sliver of volume fraction ~ ε³ in the cells beyond them. Neo-Hookean λ = 10,
//! μ = 1, tangent at u = 0 (the small-strain stiffness), symmetry dofs left out. κ by Lanczos
//! (immergrow_solver::condition, relative tolerance 1e-4); "fails" where the unstabilised
//! matrix is not numerically positive definite.
//!
//!   cargo run --release --example stabilization_conditioning -- [--degree 2] [--gamma 0.1] [--alpha 1e-4]

use immergrow::geometry::{CellRules, DiscreteLevelSet, RuleOptions, Sphere};
use immergrow::material::{EnergyConvention, GrowthMaterial, NeoHookean, PrescribedGrowth};
use immergrow::mesh::{Grid, LagrangeSpace};
use immergrow::quadrature::Saye;
use immergrow::solver::condition::{estimate_condition_number_with, ConditionOptions};
use immergrow::solver::stabilization::GhostPenalty;
use immergrow::solver::{DofMap, Problem, SolverError};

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

fn kappa<H, L>(problem: &Problem<'_, H, L>, dofs: &DofMap) -> Result<String, SolverError>
where
    H: immergrow::material::Hyperelastic + Sync,
    L: immergrow::material::GrowthLaw + Sync,
{
    let u = vec![0.0; dofs.n_dofs()];
    let values = problem
        .assemble(&u, 0.0, 0.0, true)?
        .tangent
        .expect("tangent requested");
    let k = problem.matrix(&values)?;
    let options = ConditionOptions {
        tolerance: 1e-4,
        max_steps: 300,
    };
    Ok(
        match estimate_condition_number_with(k, |d| dofs.is_constrained(d), &options) {
            Ok(e) => format!("{:.2e}", e.condition),
            Err(immergrow::solver::LinalgError::Failed(_)) => "fails".into(),
            Err(e) => return Err(e.into()),
        },
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let degree: usize = value_after(&args, "--degree", 1)?;
    let gamma: f64 = value_after(&args, "--gamma", 0.1)?;
    let alpha: f64 = value_after(&args, "--alpha", 1e-4)?;
    let n = 5;
    let grid = Grid::new([0.0; 3], [1.25; 3], [n; 3])?;
    let h = 1.25 / n as f64;
    let space = LagrangeSpace::new(grid.clone(), degree)?;
    let material = GrowthMaterial::new(
        NeoHookean::new(10.0, 1.0)?,
        PrescribedGrowth::new(|_, _| 1.0),
        EnergyConvention::PerReferenceVolume,
    );
    println!("Q{degree}, {n}^3 cells, R = 1 + eps h; gamma = {gamma}, alpha = {alpha}");
    println!(
        "{:>8} {:>14} {:>12} {:>14} {:>12}",
        "eps", "min fraction", "none", "ghost penalty", "alpha"
    );
    for eps in [1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6] {
        let ball = DiscreteLevelSet::interpolate(space.clone(), &Sphere::new([0.0; 3], 1.0 + eps * h)?);
        let saye = Saye::new(degree + 2)?;
        let options = RuleOptions {
            geometry_degree: degree,
            interior_order: degree + 1,
            surface: false,
        };
        let mut rules = CellRules::build(&grid, &ball, &saye, options)?;
        rules.build_fictitious(&ball, &saye, degree)?;
        let dofs = DofMap::new(&space, &rules, &["x_min", "y_min", "z_min"])?;
        let fraction = rules
            .cut_cells()
            .iter()
            .map(|&c| rules.volume(c).measure() / grid.cell_measure())
            .filter(|f| *f > 0.0)
            .fold(f64::INFINITY, f64::min);
        let plain = Problem::new(&space, &rules, &dofs, &material)?;
        let ghost = GhostPenalty::new(&space, &dofs, &rules, gamma, 1.0)?;
        let stabilised = Problem::new(&space, &rules, &dofs, &material)?.with_constant_form(&ghost)?;
        let fictitious = Problem::new(&space, &rules, &dofs, &material)?.with_fictitious_material(alpha)?;
        println!(
            "{eps:>8.0e} {fraction:>14.2e} {:>12} {:>14} {:>12}",
            kappa(&plain, &dofs)?,
            kappa(&stabilised, &dofs)?,
            kappa(&fictitious, &dofs)?
        );
    }
    Ok(())
}
