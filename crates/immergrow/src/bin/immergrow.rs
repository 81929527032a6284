//! The `immergrow` program: scene files from the command line.
//!
//! ```text
//! immergrow check SCENE.toml
//! immergrow quadrature SCENE.toml [--method saye|octree|indicator] [--order Q] [--depth K]
//! immergrow run SCENE.toml [--out DIR] [--resume]
//! immergrow help [COMMAND] | --help | --version
//! ```
//!
//! Exit status: 0 on success (for `run`: the run is complete), 1 when a run failed (its
//! `summary.json` says why, with the converged steps before the failure), 2 for bad input: a
//! usage error (with the usage on standard error), a scene that cannot be read or is invalid,
//! a setting the program does not support, or a checkpoint that cannot be resumed. The
//! error goes to standard error.
//!
//! The command line is parsed by `clap` (derive): help per subcommand, `--version`, and
//! errors that name the flag.

use clap::{Parser, Subcommand, ValueEnum};
use immergrow::scene::{Purpose, Quadrature, Scene};
use std::error::Error;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Immersed finite elements for finite growth, driven by TOML scene files (docs/scenes.md).
#[derive(Debug, Parser)]
#[command(
    name = "immergrow",
    version,
    after_help = "Exit status: 0 done, 1 the run failed (summary.json says why), 2 bad input (usage, scene, \
                  checkpoint)."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// What the command line asks for.
#[derive(Debug, PartialEq, Subcommand)]
enum Command {
    /// Parse and validate the scene; print the grid, cell and unknown counts, then "ok".
    Check {
        /// The scene file (TOML).
        scene: PathBuf,
    },
    /// Build the cut-cell rules of the scene's body and print their measures as one JSON line.
    ///
    /// The line holds volume, area (null without a surface rule), points, cut_cells,
    /// seconds, method and fallbacks (sub-boxes with the low-order rule). Only [mesh],
    /// [geometry] and [quadrature] need to be valid (and the file a scene file).
    Quadrature {
        /// The scene file (TOML).
        scene: PathBuf,
        /// The cut-cell rule, instead of the scene's [quadrature] method.
        #[arg(long, value_enum)]
        method: Option<Method>,
        /// Points per segment (saye) or Gauss order (octree, indicator), instead of the scene's.
        #[arg(long, value_name = "Q")]
        order: Option<usize>,
        /// Refinement depth of the octree rule.
        #[arg(long, value_name = "K")]
        depth: Option<usize>,
    },
    /// Run the simulation.
    ///
    /// After every converged load step DIR/summary.json and DIR/checkpoint.bin are rewritten
    /// (atomically); --resume continues from the checkpoint.
    Run {
        /// The scene file (TOML).
        scene: PathBuf,
        /// The output directory, instead of the scene's [output] dir.
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Continue a killed or failed run from DIR/checkpoint.bin (the same scene only).
        #[arg(long)]
        resume: bool,
    },
}

/// The cut-cell rules of `immergrow quadrature --method`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Method {
    Saye,
    Octree,
    Indicator,
}

impl Method {
    fn name(self) -> &'static str {
        match self {
            Method::Saye => "saye",
            Method::Octree => "octree",
            Method::Indicator => "indicator",
        }
    }
}

/// A command that failed: the error and the exit status it calls for.
#[derive(Debug)]
struct Failure {
    /// 1: the run failed; 2: bad input.
    status: u8,
    error: Box<dyn Error>,
}

impl Failure {
    /// Bad input (exit status 2).
    fn input(error: impl Into<Box<dyn Error>>) -> Self {
        Self {
            status: 2,
            error: error.into(),
        }
    }

    /// A failed run (exit status 1).
    fn run(error: impl Into<Box<dyn Error>>) -> Self {
        Self {
            status: 1,
            error: error.into(),
        }
    }
}

/// `immergrow check`: the summary of a valid scene.
fn check(path: &Path) -> Result<(), Failure> {
    let scene = Scene::from_path(path).map_err(Failure::input)?;
    let census = scene.census().map_err(Failure::input)?;
    let m = &scene.mesh;
    println!("{}", scene.source_name());
    let point = |p: [f64; 3]| format!("[{}, {}, {}]", p[0], p[1], p[2]);
    println!(
        "  grid: {} x {} x {} cells on {} to {}, Q{}",
        m.cells[0],
        m.cells[1],
        m.cells[2],
        point(m.min),
        point(m.max),
        m.degree
    );
    println!(
        "  body: {}, level set {}",
        scene.geometry.shape.name(),
        scene.geometry.levelset.name()
    );
    println!(
        "  cells: {} active of {} ({} inside, {} cut)",
        census.active_cells(),
        census.cells,
        census.inside_cells,
        census.cut_cells
    );
    println!(
        "  dofs: {} (3 x {} active nodes), {} constrained, {} free",
        census.dofs,
        census.active_nodes,
        census.constrained_dofs,
        census.dofs - census.constrained_dofs
    );
    println!("  quadrature: {}", scene.quadrature().map_err(Failure::input)?.name());
    println!("ok");
    Ok(())
}

/// The scene's quadrature with the command-line overrides.
fn overridden(
    scene: &Scene,
    method: Option<&str>,
    order: Option<usize>,
    depth: Option<usize>,
) -> Result<Quadrature, Box<dyn Error>> {
    let current = scene.quadrature;
    let method = method.unwrap_or(current.name());
    if depth.is_some() && method != "octree" {
        return Err(format!("--depth applies to the octree method only, not {method}").into());
    }
    let depth = depth.or(match current {
        Quadrature::Octree { depth, .. } => Some(depth),
        _ => None,
    });
    let order = order.unwrap_or(current.order());
    Quadrature::from_parts(method, order, depth).ok_or_else(|| format!("unknown quadrature method {method:?}").into())
}

/// The JSON line printed by `immergrow quadrature`, in this key order.
#[derive(serde::Serialize)]
struct QuadratureLine {
    /// Measure of the body by the rules (length³).
    volume: f64,
    /// Area of its surface (length²), `null` for a method without surface rule.
    area: Option<f64>,
    /// Volume quadrature points of all cells: the cut cells' and the inside cells'.
    points: usize,
    /// Number of cut cells.
    cut_cells: usize,
    /// Wall time of building the rules (classification included, level set excluded).
    seconds: f64,
    /// The rule, e.g. `saye(q=4)`.
    method: String,
    /// Sub-boxes of the rules that got Saye's low-order fallback (volume, surface); 0 normally.
    fallbacks: usize,
}

/// `immergrow quadrature`: volume, area, points and time of the cut-cell rules.
fn quadrature(path: &Path, method: Option<&str>, order: Option<usize>, depth: Option<usize>) -> Result<(), Failure> {
    // The rules need the mesh, the body and the quadrature only: a scene without boundary
    // conditions (or with an unfinished material) is measured all the same.
    let mut scene = Scene::from_path_for(path, Purpose::Geometry).map_err(Failure::input)?;
    scene.quadrature = overridden(&scene, method, order, depth).map_err(Failure::input)?;
    scene.validate_for(Purpose::Geometry).map_err(Failure::input)?;
    let rule = scene.quadrature().map_err(Failure::input)?;
    let body = scene.discrete_level_set().map_err(Failure::input)?;
    let surface = scene.quadrature.has_surface_rule();
    let start = Instant::now();
    let rules = scene
        .cell_rules_for(&body, rule.as_ref(), surface)
        .map_err(Failure::run)?;
    let seconds = start.elapsed().as_secs_f64();
    let inside = rules
        .kinds()
        .iter()
        .filter(|k| **k == immergrow::geometry::CellKind::Inside)
        .count();
    let interior_points = scene.rule_options().interior_order.pow(3);
    let line = QuadratureLine {
        volume: rules.total_volume(),
        area: surface.then(|| rules.total_area()),
        points: rules.cut_points().0 + inside * interior_points,
        cut_cells: rules.cut_cells().len(),
        seconds,
        method: rule.name(),
        fallbacks: rules.quadrature_fallbacks().total(),
    };
    println!("{}", serde_json::to_string(&line).map_err(Failure::run)?);
    Ok(())
}

/// Runs (or resumes) the scene; progress as a one-line bar on a terminal, as log lines
/// otherwise.
fn run_command(scene: &Scene, out_dir: &Path, resume: bool) -> Result<(), Failure> {
    use immergrow::runner::RunEvent;
    use std::io::{IsTerminal, Write};
    immergrow::logging::init_from_env(log::LevelFilter::Info);
    let terminal = std::io::stderr().is_terminal();
    let started = Instant::now();
    let mut on_event = |event: RunEvent| match event {
        RunEvent::Phase(name) => {
            if terminal {
                eprint!("\r\x1b[2K[{:7.1} s] {name}", started.elapsed().as_secs_f64());
            } else {
                log::info!("phase {name}");
            }
        }
        RunEvent::Step {
            t,
            iterations,
            residual,
        } => {
            if terminal {
                let width = 30;
                let done = ((t.clamp(0.0, 1.0)) * width as f64).round() as usize;
                eprint!(
                    "\r\x1b[2K[{:7.1} s] [{}{}] t = {t:.3}, {iterations} Newton iterations, |R| = {residual:.2e}",
                    started.elapsed().as_secs_f64(),
                    "#".repeat(done),
                    " ".repeat(width - done)
                );
            } else {
                log::info!("load t = {t:.4} converged: {iterations} Newton iterations, |R| = {residual:.3e}");
            }
            let _ = std::io::stderr().flush();
        }
    };
    let result = if resume {
        immergrow::runner::resume(scene, out_dir, &mut on_event)
    } else {
        immergrow::runner::run(scene, out_dir, &mut on_event)
    };
    if terminal {
        eprintln!();
    }
    let summary = result.map_err(|e| match e.is_bad_input() {
        true => Failure::input(e),
        false => Failure::run(e),
    })?;
    println!(
        "{} dofs, {} active cells ({} cut), {} load steps; volume {:.6} -> {:.6}; {:.2} s; summary in {}",
        summary.dofs,
        summary.cells.active,
        summary.cells.cut,
        summary.steps.len(),
        summary.volume.reference,
        summary.volume.deformed,
        summary.timings.total,
        out_dir.join("summary.json").display()
    );
    if let Some(e) = summary.errors {
        println!(
            "L2 error against the growing-sphere reference: {:.3e} (relative {:.3e})",
            e.l2_displacement, e.l2_relative
        );
    }
    Ok(())
}

/// `immergrow run`: the simulation.
fn run(path: &Path, out: Option<&Path>, resume: bool) -> Result<(), Failure> {
    let scene = Scene::from_path(path).map_err(Failure::input)?;
    let out_dir = out.map_or_else(|| scene.output.dir.clone(), Path::to_path_buf);
    if secondary_rank(&scene).map_err(Failure::run)?.is_some() {
        return run_secondary(scene, &out_dir, resume);
    }
    let result = run_command(&scene, &out_dir, resume);
    abort_job_on_failure(&scene, &result);
    result
}

/// Under `mpirun` with PETSc, a failure on rank 0 ends the whole job (the other ranks
/// would otherwise wait in a collective call).
#[cfg(feature = "petsc")]
fn abort_job_on_failure(scene: &Scene, result: &Result<(), Failure>) {
    if let Err(f) = result {
        if scene.solver.linear == immergrow::scene::LinearMethod::Petsc
            && immergrow_petsc::runtime().is_ok_and(|r| r.size > 1)
        {
            eprintln!("immergrow: {}", f.error);
            immergrow_petsc::abort(i32::from(f.status));
        }
    }
}

#[cfg(not(feature = "petsc"))]
fn abort_job_on_failure(_: &Scene, _: &Result<(), Failure>) {}

/// This process's MPI rank when it is not rank 0 of a PETSc run under `mpirun`.
#[cfg(feature = "petsc")]
fn secondary_rank(scene: &Scene) -> Result<Option<usize>, Box<dyn Error>> {
    if scene.solver.linear != immergrow::scene::LinearMethod::Petsc {
        return Ok(None);
    }
    let runtime = immergrow_petsc::runtime()?;
    Ok((runtime.rank > 0).then_some(runtime.rank))
}

#[cfg(not(feature = "petsc"))]
fn secondary_rank(_: &Scene) -> Result<Option<usize>, Box<dyn Error>> {
    Ok(None)
}

/// A rank other than 0 takes part in every collective step of the distributed run (its own
/// cells, its rows of the solve) and writes only its piece of the quadrature points; it
/// prints nothing but its own error.
fn run_secondary(scene: Scene, out_dir: &Path, resume: bool) -> Result<(), Failure> {
    let result = if resume {
        immergrow::runner::resume(&scene, out_dir, &mut |_| {})
    } else {
        immergrow::runner::run(&scene, out_dir, &mut |_| {})
    };
    if let Err(e) = &result {
        // Its own message, in case this rank's failure ends the job before rank 0 reports.
        eprintln!(
            "immergrow (rank {}): {e}",
            secondary_rank(&scene).ok().flatten().unwrap_or(0)
        );
    }
    let result = result.map(|_| ()).map_err(|e| match e.is_bad_input() {
        true => Failure::input(e),
        false => Failure::run(e),
    });
    abort_job_on_failure(&scene, &result);
    result
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Help and --version to standard output (status 0), usage errors to standard
            // error with the usage (status 2).
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    let result = match &cli.command {
        Command::Check { scene } => check(scene),
        Command::Quadrature {
            scene,
            method,
            order,
            depth,
        } => quadrature(scene, method.map(Method::name), *order, *depth),
        Command::Run { scene, out, resume } => run(scene, out.as_deref(), *resume),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("immergrow: {}", f.error);
            ExitCode::from(f.status)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    fn parse(s: &str) -> Result<Command, clap::Error> {
        Cli::try_parse_from(std::iter::once("immergrow").chain(s.split_whitespace())).map(|c| c.command)
    }

    #[test]
    fn the_command_line_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn subcommands_and_flags_parse() {
        assert_eq!(
            parse("check a.toml").unwrap(),
            Command::Check { scene: "a.toml".into() }
        );
        assert_eq!(
            parse("quadrature a.toml --method octree --order=2 --depth 4").unwrap(),
            Command::Quadrature {
                scene: "a.toml".into(),
                method: Some(Method::Octree),
                order: Some(2),
                depth: Some(4)
            }
        );
        assert_eq!(
            parse("run --out o a.toml").unwrap(),
            Command::Run {
                scene: "a.toml".into(),
                out: Some("o".into()),
                resume: false,
            }
        );
        assert_eq!(
            parse("run a.toml --resume --out o").unwrap(),
            Command::Run {
                scene: "a.toml".into(),
                out: Some("o".into()),
                resume: true,
            }
        );
    }

    #[test]
    fn usage_errors_name_the_flag() {
        for (line, text) in [
            ("", "Usage"),
            ("check", "<SCENE>"),
            ("check a.toml b.toml", "'b.toml'"),
            ("check a.toml --out x", "'--out'"),
            ("quadrature a.toml --order", "--order <Q>"),
            ("quadrature a.toml --order two", "'two' for '--order <Q>'"),
            (
                "quadrature a.toml --method gauss",
                "[possible values: saye, octree, indicator]",
            ),
            (
                "run a.toml --out x --out y",
                "'--out <DIR>' cannot be used multiple times",
            ),
            ("run a.toml --resume=yes", "--resume"),
            ("check a.toml --resume", "'--resume'"),
            ("solve a.toml", "'solve'"),
        ] {
            let err = parse(line).unwrap_err();
            assert_eq!(err.exit_code(), 2, "{line:?}");
            assert!(err.to_string().contains(text), "{line:?}: {err}");
        }
    }
}
