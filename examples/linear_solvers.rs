//! The linear solvers and fill-reducing orderings on the growing-sphere tangent (Q1/Q2,
//! n³ cells of [0, 1.25]³, eighth ball R = 1, λ = 10, μ = 1, tangent at u = 0, t = 0,
//! which is SPD; the right-hand side is the residual of the first load step t = 0.5):
//! factor size, symbolic and numeric factorisation time, and solve time per method.
//!
//!   cargo run --release --example linear_solvers -- --n 32 --degree 1 [--gamma 0.1] [--lu] [--cg]
//!
//! With `--gamma` the ghost penalty is added (and nested dissection moves its couplings into
//! the separators).

use immergrow::geometry::{CellRules, DiscreteLevelSet, RuleOptions, Sphere};
use immergrow::material::{EnergyConvention, GrowthMaterial, NeoHookean, PrescribedGrowth};
use immergrow::mesh::{Grid, LagrangeSpace};
use immergrow::quadrature::Saye;
use immergrow::solver::linear::matvec;
use immergrow::solver::ordering::nested_dissection_with;
use immergrow::solver::{CgSolver, CholeskySolver, DofMap, LinearSolver, LuSolver, Ordering, Problem};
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
    let n: usize = value_after(&args, "--n", 16)?;
    let degree: usize = value_after(&args, "--degree", 1)?;
    let with_lu = args.iter().any(|a| a == "--lu");
    let with_cg = args.iter().any(|a| a == "--cg");
    let grid = Grid::new([0.0; 3], [1.25; 3], [n; 3])?;
    let space = LagrangeSpace::new(grid.clone(), degree)?;
    let level_set = DiscreteLevelSet::interpolate(space.clone(), &Sphere::new([0.0; 3], 1.0)?);
    let options = RuleOptions {
        geometry_degree: degree,
        interior_order: degree + 1,
        surface: false,
    };
    let rules = CellRules::build(&grid, &level_set, &Saye::new(degree + 2)?, options)?;
    let dofs = DofMap::new(&space, &rules, &["x_min", "y_min", "z_min"])?;
    let material = GrowthMaterial::new(
        NeoHookean::new(10.0, 1.0)?,
        PrescribedGrowth::new(|x, t| 1.0 + t * 0.3 * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()),
        EnergyConvention::PerReferenceVolume,
    );
    let gamma: f64 = value_after(&args, "--gamma", 0.0)?;
    let ghost = immergrow::solver::stabilization::GhostPenalty::new(&space, &dofs, &rules, gamma, 1.0)?;
    let mut problem = Problem::new(&space, &rules, &dofs, &material)?;
    if gamma > 0.0 {
        problem = problem.with_constant_form(&ghost)?;
    }
    let u = vec![0.0; dofs.n_dofs()];
    let start = Instant::now();
    let assembled = problem.assemble(&u, 0.0, 0.0, true)?;
    let assembly = start.elapsed().as_secs_f64();
    let values = assembled.tangent.expect("tangent requested");
    let k = problem.matrix(&values)?;
    let b: Vec<f64> = problem.residual(&u, 0.5, 0.5)?.iter().map(|r| -r).collect();
    println!(
        "Q{degree}, n = {n}: {} dofs, {} stored entries, assembly {assembly:.3} s",
        dofs.n_dofs(),
        problem.pattern().nnz()
    );
    println!(
        "{:<22} {:>12} {:>10} {:>10} {:>10} {:>10}",
        "method", "nnz(L)", "symbolic", "numeric", "2nd numeric", "residual"
    );
    let nd = nested_dissection_with(&space, &dofs, problem.extra_couplings());
    let mut inverse_nd = vec![0; nd.len()];
    for (new, &old) in nd.iter().enumerate() {
        inverse_nd[old] = new;
    }
    let orderings = [
        ("cholesky, AMD", Ordering::Amd),
        ("cholesky, ND", Ordering::Custom(nd)),
        ("cholesky, ND inverse", Ordering::Custom(inverse_nd)),
    ];
    for (name, ordering) in orderings {
        let mut solver = CholeskySolver::new(ordering);
        let t0 = Instant::now();
        let nnz = solver.factor_nnz(k)?;
        let symbolic = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let x = solver.solve(k, &b)?;
        let numeric = t1.elapsed().as_secs_f64();
        let t2 = Instant::now();
        let _ = solver.solve(k, &b)?;
        let second = t2.elapsed().as_secs_f64();
        let r: f64 = matvec(k, &x.x)
            .iter()
            .zip(&b)
            .map(|(a, c)| (a - c).powi(2))
            .sum::<f64>()
            .sqrt();
        println!("{name:<22} {nnz:>12} {symbolic:>10.3} {numeric:>10.3} {second:>10.3} {r:>10.2e}");
    }
    if with_lu {
        let mut lu = LuSolver::default();
        let t1 = Instant::now();
        let x = lu.solve(k, &b)?;
        let r: f64 = matvec(k, &x.x)
            .iter()
            .zip(&b)
            .map(|(a, c)| (a - c).powi(2))
            .sum::<f64>()
            .sqrt();
        println!(
            "{:<22} {:>12} {:>10} {:>10.3} {:>10} {r:>10.2e}",
            "lu",
            "-",
            "-",
            t1.elapsed().as_secs_f64(),
            "-"
        );
    }
    if with_cg {
        let mut cg = CgSolver::default();
        let t1 = Instant::now();
        match cg.solve(k, &b) {
            Ok(x) => println!(
                "{:<22} {:>12} {:>10} {:>10.3} {:>10} iterations {}",
                "cg",
                "-",
                "-",
                t1.elapsed().as_secs_f64(),
                "-",
                x.iterations
            ),
            Err(e) => println!("cg: {e}"),
        }
    }
    Ok(())
}
