//! Geometric multigrid against the direct solver on the growing sphere's first Newton system
//! (docs/solver.md, "Multigrid"): the eighth ball R on [0, 1.25]³, Q1 (or Q2), Neo-Hookean λ = 10,
//! μ = 1, ϑ = 1 + 0.3 r, the ghost penalty γ = 0.1, the tangent at rest and the load of the
//! grown state. Per row: CG iterations of the V-cycle preconditioner to 1e-10, levels,
//! time (set-up + CG) against one Cholesky (nested dissection), and the difference of the
//! solutions.
//!
//! ```text
//! cargo run --release --example multigrid [-- --max-n 64] [--degree 2] [--alpha 1e-3] [--cuts]
//! ```
//!
//! `--degree 2`: Q2, whose first coarse level is Q1 on the same grid (the Q2 node lattice
//! is the Q1 lattice of the grid refined once, so the trilinear prolongation is the exact
//! embedding of Q1 in Q2: p-multigrid by the same transfer); n·p ≤ max-n.
//!
//! `--alpha A`: the finite cell α-method (fictitious part weighted by A) instead of the
//! ghost penalty.
//!
//! `--cuts`: n = 16 with the radius moved by fractions of h (down to 1e-6 of a cell), the
//! iteration count against the cut position.

use immergrow_geometry::{CellRules, DiscreteLevelSet, RuleOptions, Sphere};
use immergrow_material::{EnergyConvention, GrowthMaterial, NeoHookean, PrescribedGrowth};
use immergrow_mesh::{Grid, LagrangeSpace};
use immergrow_quadrature::Saye;
use immergrow_solver::stabilization::GhostPenalty;
use immergrow_solver::{CholeskySolver, DofMap, GeometricMultigrid, LinearSolver, MultigridOptions, Ordering, Problem};
use std::time::Instant;

struct Row {
    n: usize,
    radius: f64,
    dofs: usize,
    levels: usize,
    coarse: usize,
    iterations: usize,
    multigrid_seconds: f64,
    setup_seconds: f64,
    direct_seconds: f64,
    difference: f64,
}

fn measure(
    n: usize,
    degree: usize,
    radius: f64,
    direct: bool,
    alpha: Option<f64>,
) -> Result<Row, Box<dyn std::error::Error>> {
    let grid = Grid::new([0.0; 3], [1.25; 3], [n; 3])?;
    let space = LagrangeSpace::new(grid.clone(), degree)?;
    let ball = DiscreteLevelSet::interpolate(space.clone(), &Sphere::new([0.0; 3], radius)?);
    let options = RuleOptions {
        geometry_degree: degree,
        interior_order: degree + 1,
        surface: false,
    };
    let saye = Saye::new(degree + 2)?;
    let mut rules = CellRules::build(&grid, &ball, &saye, options)?;
    if alpha.is_some() {
        rules.build_fictitious(&ball, &saye, degree)?;
    }
    let dofs = DofMap::new(&space, &rules, &["x_min", "y_min", "z_min"])?;
    let material = GrowthMaterial::new(
        NeoHookean::new(10.0, 1.0)?,
        PrescribedGrowth::new(|x: [f64; 3], t| 1.0 + 0.3 * t * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()),
        EnergyConvention::PerReferenceVolume,
    );
    let ghost = GhostPenalty::new(&space, &dofs, &rules, 0.1, 1.0)?;
    let problem = match alpha {
        Some(alpha) => Problem::new(&space, &rules, &dofs, &material)?.with_fictitious_material(alpha)?,
        None => Problem::new(&space, &rules, &dofs, &material)?.with_constant_form(&ghost)?,
    };
    let u = vec![0.0; dofs.n_dofs()];
    // K at rest (t = 0: ϑ = 1, SPD) and the load −R(0) of the grown state (t = 1): the
    // tangent at u = 0 of the grown state is compressed and indefinite.
    let values = problem.assemble(&u, 0.0, 0.0, true)?.tangent.ok_or("no tangent")?;
    let k = problem.matrix(&values)?;
    let b: Vec<f64> = problem
        .assemble(&u, 1.0, 1.0, false)?
        .residual
        .iter()
        .map(|r| -r)
        .collect();
    let start = Instant::now();
    let mut multigrid = GeometricMultigrid::new(&space, &dofs, MultigridOptions::for_degree(degree))?;
    let x = multigrid.solve(k, &b)?.x;
    let multigrid_seconds = start.elapsed().as_secs_f64();
    let statistics = multigrid.statistics();
    let (direct_seconds, difference) = if direct {
        let start = Instant::now();
        let order = immergrow_solver::ordering::nested_dissection_with(&space, &dofs, problem.extra_couplings());
        let y = CholeskySolver::new(Ordering::Custom(order)).solve(k, &b)?.x;
        let seconds = start.elapsed().as_secs_f64();
        let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = x.iter().zip(&y).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        (seconds, diff / scale)
    } else {
        (f64::NAN, f64::NAN)
    };
    Ok(Row {
        n,
        radius,
        dofs: dofs.n_dofs(),
        levels: statistics.levels,
        coarse: statistics.coarse_dofs,
        iterations: statistics.iterations,
        multigrid_seconds,
        setup_seconds: statistics.setup_seconds,
        direct_seconds,
        difference,
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let max_n: usize = match args.iter().position(|a| a == "--max-n") {
        Some(i) => args.get(i + 1).ok_or("--max-n needs a value")?.parse()?,
        None => 48,
    };
    let cuts = args.iter().any(|a| a == "--cuts");
    let alpha: Option<f64> = match args.iter().position(|a| a == "--alpha") {
        Some(i) => Some(args.get(i + 1).ok_or("--alpha needs a value")?.parse()?),
        None => None,
    };
    let degree: usize = match args.iter().position(|a| a == "--degree") {
        Some(i) => args.get(i + 1).ok_or("--degree needs a value")?.parse()?,
        None => 1,
    };
    let mut rows = Vec::new();
    if cuts {
        let h = 1.25 / 16.0;
        for fraction in [0.0, 1e-6, 1e-3, 0.1, 0.25, 0.5, 0.75, 0.999] {
            rows.push(measure(16, degree, 1.0 + fraction * h, false, alpha)?);
        }
    } else {
        for n in [8usize, 16, 24, 32, 48, 64, 96, 128]
            .into_iter()
            .filter(|&n| n * degree <= max_n)
        {
            rows.push(measure(n, degree, 1.0, n * degree <= 64, alpha)?);
        }
    }
    println!("| n | R | dofs | levels | coarse dofs | CG iterations | multigrid (s) | of it set-up (s) | Cholesky (s) | max |Δx|/max |x| |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        println!(
            "| {} | {:.7} | {} | {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.1e} |",
            r.n,
            r.radius,
            r.dofs,
            r.levels,
            r.coarse,
            r.iterations,
            r.multigrid_seconds,
            r.setup_seconds,
            r.direct_seconds,
            r.difference
        );
    }
    Ok(())
}
