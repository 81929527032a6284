//! `immergrow run`: a scene solved end to end, with its summary and VTK output.
//!
//! Phases (each timed in the summary): `setup` (grid, level set, classification and cut-cell
//! rules, dofs, stabilisation, sparsity pattern), `newton` (assembly and linear solves of
//! every load step), `output` (probes, fields and files). The summary is written as
//! `DIR/summary.json` (atomically) also when Newton fails: then `steps` holds the converged
//! steps, `failure` the error, and the function returns the error after writing.
//!
//! Growth: the scene's ϑ expression is ramped over the load (see
//! [`crate::scene::Growth::theta_at`]); isotropic F_g = ϑ I, or fibre growth
//! F_g = I + (ϑ − 1) d₀ ⊗ d₀ along the scene's uniform fibre d₀.

use crate::benchmarks::growing_sphere::{GrowingSphere, Growth as RadialGrowth};
use crate::checkpoint::{self, Checkpoint, CheckpointError, CHECKPOINT_FILE};
use crate::scene::{
    BodyLevelSet, ContactMethod, GrowthKind, LineSearchMethod, LinearMethod, MaterialModel, ProjectionMass, Scene,
    Shape, Stabilization, SurfaceMethod,
};
use immergrow_contact::ContactLaw;
use immergrow_geometry::{CellKind, CellRules, LevelSet};
use immergrow_io::interface::{triangulate_interface_with, TriangleSurface};
use immergrow_io::vtk::{BackgroundMesh, Collection, Field, PolyData};
use immergrow_io::IoError;
use immergrow_material::{
    GrowthLaw, GrowthMaterial, GrowthState, GrowthTensor, Hyperelastic, NearlyIncompressibleNeoHookean, NeoHookean,
    PrescribedGrowth,
};
use immergrow_mesh::LagrangeSpace;
use immergrow_solver::mapping::{project_level_set, DeformedMesh, MassMatrix, ProjectionOptions, ReferenceMap};
use immergrow_solver::stabilization::GhostPenalty;
use immergrow_solver::{
    solve_from_position, AutoSolver, CgSolver, CholeskySolver, Communicator, ContactReport, ContactTerm,
    DirichletMethod, DofMap, EmbeddedDirichlet, LineSearch, LinearSolver, LoadPosition, LuSolver, NewtonOptions,
    Ordering, Problem, SlabPartition, SolverError, StepRecord,
};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A probe with level set ψ ≥ −this × h counts as on the body's boundary (round-off).
pub const PROBE_BOUNDARY_TOLERANCE: f64 = 1e-12;

/// The level set's value where no deformed cell reaches, in cells (× h_min, negative).
pub const MAPPING_OUTSIDE_CELLS: f64 = 3.0;

/// How far (in cells) the nearest deformed cell's map is continued beyond the covered region
/// when the grown body is mapped back onto the grid.
pub const MAPPING_REACH_CELLS: f64 = 2.0;

/// How far (in cells) from the active cells a probe carried through a mapping may lie and
/// still take the nearest cell's values: the mapped surface moves by the projection error,
/// O(h^{p+1}), so a probe on the surface can end up just outside the active cells.
pub const PROBE_REACH_CELLS: f64 = 0.5;

/// Sub-divisions per cell axis of the interface triangulation written to VTK.
pub const INTERFACE_SUBDIVISIONS: usize = 3;

/// Everything that can stop a run.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scene could not be built.
    #[error("{0}")]
    Scene(#[from] crate::scene::SceneError),
    /// The solver failed (after the summary was written).
    #[error("solver: {0}")]
    Solver(#[from] SolverError),
    /// Output could not be written.
    #[error("output: {0}")]
    Io(#[from] IoError),
    /// The scene asks for something `run` does not do.
    #[error("`{key}`: {reason}")]
    Unsupported {
        /// Scene key.
        key: &'static str,
        /// Why.
        reason: String,
    },
    /// The output directory could not be created.
    #[error("cannot create the output directory {path}: {source}")]
    OutputDir {
        /// The directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A run cannot be resumed from the checkpoint (missing, damaged, another scene).
    #[error("{0}")]
    Checkpoint(#[from] CheckpointError),
}

impl RunError {
    /// Whether the input is at fault (the scene, a setting `run` does not support, the
    /// checkpoint to resume from), rather than the run: the `immergrow` program exits with
    /// 2 for these and 1 for a run that failed.
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            RunError::Scene(_) | RunError::Unsupported { .. } | RunError::Checkpoint(_)
        )
    }
}

/// What a run reports while it goes (for a progress bar or log lines).
#[derive(Debug, Clone, PartialEq)]
pub enum RunEvent {
    /// A phase starts.
    Phase(&'static str),
    /// A load (sub-)step converged: load parameter reached, Newton iterations, final |R|.
    Step {
        /// Load parameter reached.
        t: f64,
        /// Newton iterations.
        iterations: usize,
        /// Final residual norm.
        residual: f64,
    },
}

/// Where a run stands (`summary.json`'s `status`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunStatus {
    /// Going on: `steps` holds the converged steps so far.
    Running,
    /// Every step and the output done.
    Complete,
    /// Stopped by the error in `failure`; the converged steps before it are kept.
    Failed,
}

/// `summary.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary {
    /// `running` (rewritten after every converged step), `complete` or `failed`.
    pub status: RunStatus,
    /// The scene file (or source name).
    pub scene: String,
    /// Unknowns (3 per active node, constrained ones included).
    pub dofs: usize,
    /// Constrained unknowns.
    pub constrained_dofs: usize,
    /// Processes of the run (1, or the ranks of a distributed run under `mpirun`).
    pub processes: usize,
    /// Active and cut cell counts.
    pub cells: CellCounts,
    /// The converged load steps (of every stage; `t` is the load parameter of the whole
    /// growth).
    pub steps: Vec<StepSummary>,
    /// One entry per stage (`[stages]`; a single one without).
    pub stages: Vec<StageSummary>,
    /// Probes, in the scene's order.
    pub probes: Vec<ProbeSummary>,
    /// Body volume in the reference and deformed configurations (length³).
    pub volume: Volumes,
    /// Wall-clock seconds per phase.
    pub timings: Timings,
    /// L² errors against the growing-sphere reference, when it applies.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub errors: Option<Errors>,
    /// The cut-cell rule and the sub-boxes that got its low-order fallback, over every stage.
    pub quadrature: QuadratureSummary,
    /// Linear solver used per Newton iteration, counted.
    pub linear_solver: String,
    /// Stabilisation applied (`ghost_penalty`, `alpha`, `none`) and its face count.
    pub stabilization: String,
    /// The error that ended the run early, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
    /// Files written, relative to the output directory.
    pub files: Vec<String>,
}

impl Summary {
    /// The summary of a run of `scene` on `processes` processes before its first step.
    fn new(scene: &Scene, processes: usize) -> Self {
        Self {
            status: RunStatus::Running,
            scene: scene.source_name().to_string(),
            dofs: 0,
            constrained_dofs: 0,
            processes,
            cells: CellCounts { active: 0, cut: 0 },
            steps: Vec::new(),
            stages: Vec::new(),
            probes: Vec::new(),
            volume: Volumes {
                reference: 0.0,
                deformed: 0.0,
            },
            timings: Timings::default(),
            errors: None,
            quadrature: QuadratureSummary::default(),
            linear_solver: String::new(),
            stabilization: String::new(),
            failure: None,
            files: Vec::new(),
        }
    }
}

/// The cut-cell quadrature of a run (`summary.json`'s `quadrature`).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct QuadratureSummary {
    /// The rule, e.g. `saye(q=4)`.
    pub method: String,
    /// Sub-boxes of the volume rules that got Saye's low-order fallback (no height direction
    /// within the depth or subdivision budget), summed over the stages; 0 is the normal case.
    pub volume_fallbacks: usize,
    /// The same for the surface rules.
    pub surface_fallbacks: usize,
    /// The same for the α-method's fictitious-part rules.
    pub fictitious_fallbacks: usize,
    /// Cut cells with a fallback in any of their rules, summed over the stages.
    pub cells_with_fallbacks: usize,
}

/// Cell counts.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct CellCounts {
    /// Cells with unknowns (inside or cut with quadrature points).
    pub active: usize,
    /// Cut cells.
    pub cut: usize,
}

/// One stage of a staged growth.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StageSummary {
    /// Stage number, from 1.
    pub stage: usize,
    /// Fraction k/N of the total growth reached at its end.
    pub theta_fraction: f64,
    /// Volume of the stage's body at its start and end (length³).
    pub volume: Volumes,
    /// Load (sub-)steps of the stage.
    pub steps: usize,
    /// Seconds in this stage.
    pub timings: StageTimings,
    /// The mapping to the next stage (absent for the last).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mapping: Option<MappingSummary>,
}

/// Seconds of one stage.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, Default)]
pub struct StageTimings {
    /// Cell rules, dofs, stabilisation, pattern.
    pub setup: f64,
    /// Newton.
    pub newton: f64,
    /// Pre-images, projection of the level set and transfer of the state.
    pub mapping: f64,
}

/// What the mapping after a stage did.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct MappingSummary {
    /// Quadrature points of the projection: covered by a deformed cell, reached by the
    /// continued map of the nearest one, given the outside value.
    pub quadrature_points: [usize; 3],
    /// Grid nodes whose X₀ came from a continued map.
    pub nodes_continued: usize,
    /// Grid nodes no deformed cell reaches (far outside; not used).
    pub nodes_outside: usize,
    /// Seconds.
    pub seconds: f64,
}

/// One converged load step.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StepSummary {
    /// Load parameter reached (of the whole growth, over all stages).
    pub t: f64,
    /// The stage it belongs to (1 without `[stages]`).
    pub stage: usize,
    /// Always true here (failed attempts are not steps; see `failure`).
    pub converged: bool,
    /// |R| before each Newton iteration and after the last.
    pub residuals: Vec<f64>,
    /// Line-search step lengths.
    pub step_lengths: Vec<f64>,
    /// Seconds in assembly (line search included).
    pub assembly_seconds: f64,
    /// Seconds in linear solves.
    pub solve_seconds: f64,
    /// Contact at the end of the step, when the scene has `[contact]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact: Option<ContactStepSummary>,
}

/// Contact at the end of a load step.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ContactStepSummary {
    /// Surface points carrying contact pressure.
    pub active_points: usize,
    /// Total contact force on the body Σ w t (force = stress·length²).
    pub force: [f64; 3],
    /// Largest penetration of a surface point into an obstacle (length).
    pub max_penetration: f64,
    /// Largest contact pressure per unit reference area (stress).
    pub max_nominal_pressure: f64,
    /// Largest contact pressure per unit current area, the Cauchy traction (stress).
    pub max_cauchy_pressure: f64,
    /// Uzawa multiplier updates in the step (augmented Lagrangian; 0 for penalty).
    pub multiplier_updates: usize,
    /// |R| sequences of the Newton solves after each multiplier update.
    pub augmented_residuals: Vec<Vec<f64>>,
}

/// One probe.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ProbeSummary {
    /// The reference point.
    pub point: [f64; 3],
    /// Whether the point lies in the closed body (level set ≥ −1e-12 h, in an active cell).
    pub inside: bool,
    /// The body's level set at the point (positive inside; for a distance-like level set,
    /// how far inside the discrete body it is, in length).
    pub level_set: f64,
    /// Displacement (length), absent outside.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub displacement: Option<[f64; 3]>,
    /// Growth variable ϑ, absent outside.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub theta: Option<f64>,
    /// Cauchy stress σ (stress), absent outside.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cauchy_stress: Option<[[f64; 3]; 3]>,
    /// Reference displacement of the growing-sphere benchmark, when it applies.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference_displacement: Option<[f64; 3]>,
}

/// Volumes.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Volumes {
    /// ∫_body dV by the volume rules.
    pub reference: f64,
    /// ∫_body J dV.
    pub deformed: f64,
}

/// Seconds per phase.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, Default)]
pub struct Timings {
    /// Grid, level set, cell rules, dofs, stabilisation, pattern.
    pub setup: f64,
    /// Newton: assembly and linear solves.
    pub newton: f64,
    /// Of which assembly (residuals and tangents).
    pub assembly: f64,
    /// Of which linear solves.
    pub solve: f64,
    /// Mapping between stages.
    pub mapping: f64,
    /// Probes, fields, files.
    pub output: f64,
    /// Everything.
    pub total: f64,
}

/// Errors against the reference.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Errors {
    /// ‖u_h − u_ref‖_{L²(body)} (length^{5/2}).
    pub l2_displacement: f64,
    /// ‖u_h − u_ref‖ / ‖u_ref‖.
    pub l2_relative: f64,
}

/// Runs `scene`, writing into `out_dir` (created if needed); reports progress to `events`.
/// After every converged load step `summary.json` (status `running`) and the checkpoint
/// `checkpoint.bin` are rewritten atomically; at the end the summary has status `complete`,
/// or `failed` with the reason (and the function returns the error).
pub fn run(scene: &Scene, out_dir: &Path, events: &mut dyn FnMut(RunEvent)) -> Result<Summary, RunError> {
    run_from(scene, out_dir, events, Start::Fresh)
}

/// Continues the run of `scene` in `out_dir` from its checkpoint (`out_dir/checkpoint.bin`,
/// the last converged load step of a run that was killed or failed), on the path the
/// uninterrupted run takes: the same scene gives the same results bit for bit. A checkpoint
/// of another scene or program version, a missing or a damaged one is
/// [`RunError::Checkpoint`].
pub fn resume(scene: &Scene, out_dir: &Path, events: &mut dyn FnMut(RunEvent)) -> Result<Summary, RunError> {
    let checkpoint = Checkpoint::read(&out_dir.join(CHECKPOINT_FILE))?;
    run_from(scene, out_dir, events, Start::Resumed(Box::new(checkpoint)))
}

fn run_from(
    scene: &Scene,
    out_dir: &Path,
    events: &mut dyn FnMut(RunEvent),
    start: Start,
) -> Result<Summary, RunError> {
    match scene.material.model {
        MaterialModel::NeoHookean { lambda, mu } => {
            let elastic = NeoHookean::new(lambda, mu).map_err(|e| RunError::Unsupported {
                key: "material",
                reason: e.to_string(),
            })?;
            run_with(scene, elastic, out_dir, events, start)
        }
        MaterialModel::NearlyIncompressible { mu, kappa } => {
            let elastic = NearlyIncompressibleNeoHookean::new(mu, kappa).map_err(|e| RunError::Unsupported {
                key: "material",
                reason: e.to_string(),
            })?;
            run_with(scene, elastic, out_dir, events, start)
        }
    }
}

fn linear_solver(
    scene: &Scene,
    space: &LagrangeSpace<3>,
    dofs: &DofMap,
    couplings: &[(usize, usize)],
    symmetric: bool,
    row_starts: Option<Vec<usize>>,
) -> Result<Box<dyn LinearSolver>, RunError> {
    let nd = || {
        Ordering::Custom(immergrow_solver::ordering::nested_dissection_with(
            space, dofs, couplings,
        ))
    };
    Ok(match scene.solver.linear {
        LinearMethod::Auto if symmetric => {
            let mut auto = AutoSolver::new(nd()).with_factor_precision(scene.solver.factor_precision.solver());
            auto.reuse_factor = scene.solver.reuse_factor;
            Box::new(auto)
        }
        LinearMethod::Auto | LinearMethod::Lu => Box::new(LuSolver::default()),
        LinearMethod::Cholesky => {
            let mut cholesky = CholeskySolver::new(nd());
            cholesky.precision = scene.solver.factor_precision.solver();
            Box::new(cholesky)
        }
        LinearMethod::Cg => Box::new(CgSolver::default()),
        LinearMethod::Petsc => petsc_solver(scene, space, dofs, row_starts, symmetric)?,
    })
}

/// The PETSc backend of `[solver.petsc]`, with the node coordinates for GAMG's rigid-body
/// modes; for distributed assembly when the ranks' `row_starts` are given.
#[cfg(feature = "petsc")]
fn petsc_solver(
    scene: &Scene,
    space: &LagrangeSpace<3>,
    dofs: &DofMap,
    row_starts: Option<Vec<usize>>,
    symmetric: bool,
) -> Result<Box<dyn LinearSolver>, RunError> {
    use crate::scene::PetscPreconditioner;
    use immergrow_petsc::{PetscConfig, PetscSolver, Preconditioner};
    let p = &scene.solver.petsc;
    let config = PetscConfig {
        preconditioner: match p.preconditioner {
            PetscPreconditioner::Gamg => Preconditioner::Gamg,
            PetscPreconditioner::Hypre => Preconditioner::Hypre,
            PetscPreconditioner::Mumps => Preconditioner::Mumps,
        },
        rtol: p.rtol,
        max_iterations: p.max_iterations,
        reuse_factor: p.reuse_factor,
        options: p.options.iter().map(|(k, v)| (k.clone(), v.clone())).collect(),
    };
    let coordinates = dofs.active_nodes().iter().map(|&n| space.node_coords(n)).collect();
    let solver = match row_starts {
        Some(starts) => PetscSolver::distributed(config, Some(coordinates), starts, symmetric),
        None => PetscSolver::new(config, Some(coordinates)),
    }
    .map_err(|e| RunError::Unsupported {
        key: "solver.petsc",
        reason: e.to_string(),
    })?;
    Ok(Box::new(solver))
}

/// The processes of a distributed run: PETSc's world when the scene asks for PETSc and
/// `mpirun` started more than one rank; `None` for a run in one process.
#[cfg(feature = "petsc")]
fn distribution(scene: &Scene) -> Result<Option<Box<dyn Communicator>>, RunError> {
    if scene.solver.linear != LinearMethod::Petsc {
        return Ok(None);
    }
    let comm = immergrow_petsc::PetscCommunicator::world().map_err(|e| RunError::Unsupported {
        key: "solver.linear",
        reason: e.to_string(),
    })?;
    Ok((comm.size() > 1).then(|| Box::new(comm) as Box<dyn Communicator>))
}

#[cfg(not(feature = "petsc"))]
fn distribution(_: &Scene) -> Result<Option<Box<dyn Communicator>>, RunError> {
    Ok(None)
}

/// The finite cell's fictitious-part rules of the cut cells (of a process's slab in a
/// distributed run).
fn fictitious_rules(
    scene: &Scene,
    body: &BodyLevelSet,
    method: &dyn immergrow_quadrature::CutQuadrature,
    rules: &mut CellRules<3>,
) -> Result<(), RunError> {
    rules
        .build_fictitious(body, method, scene.geometry_degree())
        .map_err(|e| RunError::Unsupported {
            key: "stabilization",
            reason: format!("fictitious-domain rules: {e}"),
        })
}

/// A rank-local result made collective: when any rank failed, every rank fails, with its
/// own error or with [`SolverError::OtherProcess`], so that no rank goes on alone into a
/// collective call.
fn agree<T>(comm: &dyn Communicator, result: Result<T, RunError>) -> Result<T, RunError> {
    let mut failed = [f64::from(u8::from(result.is_err()))];
    comm.sum(&mut failed)?;
    match result {
        Ok(_) if failed[0] > 0.0 => Err(SolverError::OtherProcess { smaller_step: false }.into()),
        other => other,
    }
}

/// The classification of every cell in a distributed run: each process classifies an equal
/// share of the cell layers, and the shares are summed (as codes 0 outside, 1 inside, 2 cut).
fn distributed_classification(
    scene: &Scene,
    body: &BodyLevelSet,
    grid: &immergrow_mesh::Grid<3>,
    comm: &dyn Communicator,
) -> Result<Vec<CellKind>, RunError> {
    let [nx, ny, nz] = grid.cells_per_axis();
    let (rank, size) = (comm.rank(), comm.size());
    let layers = rank * nz / size..(rank + 1) * nz / size;
    let cells = layers.start * nx * ny..layers.end * nx * ny;
    let mut codes = vec![0.0; grid.n_cells()];
    let own = agree(comm, scene.cell_kinds_in(body, cells.clone()).map_err(RunError::from))?;
    for (code, kind) in codes[cells].iter_mut().zip(own) {
        *code = match kind {
            CellKind::Outside => 0.0,
            CellKind::Inside => 1.0,
            CellKind::Cut => 2.0,
        };
    }
    comm.sum(&mut codes)?;
    Ok(codes
        .iter()
        .map(|&c| match c as u8 {
            1 => CellKind::Inside,
            2 => CellKind::Cut,
            _ => CellKind::Outside,
        })
        .collect())
}

/// The active cells of a distributed run: inside cells, and the cut cells whose rule is not
/// empty on the process that built it (a sum over processes).
fn distributed_active_cells(
    rules: &CellRules<3>,
    partition: &SlabPartition,
    comm: &dyn Communicator,
) -> Result<Vec<usize>, RunError> {
    let cut = rules.cut_cells();
    let mut non_empty: Vec<f64> = cut
        .iter()
        .map(|&c| f64::from(u8::from(partition.owns_cell(c) && !rules.volume(c).is_empty())))
        .collect();
    comm.sum(&mut non_empty)?;
    let mut next_cut = 0;
    Ok(rules
        .active_cells()
        .filter(|&cell| {
            if rules.kinds()[cell] == CellKind::Inside {
                return true;
            }
            // Cut: the active cells and the cut cells both ascend.
            while cut[next_cut] < cell {
                next_cut += 1;
            }
            non_empty[next_cut] > 0.0
        })
        .collect())
}

/// The reference volume of the body: the measure of the volume rules of the cells `cells`
/// (all active cells, or a process's), summed over the processes of a distributed run.
fn reference_volume(rules: &CellRules<3>, cells: &[usize], comm: Option<&dyn Communicator>) -> Result<f64, RunError> {
    let Some(comm) = comm else {
        return Ok(rules.total_volume());
    };
    let mut volume = [cells.iter().map(|&c| rules.volume(c).measure()).sum::<f64>()];
    comm.sum(&mut volume)?;
    Ok(volume[0])
}

#[cfg(not(feature = "petsc"))]
fn petsc_solver(
    _: &Scene,
    _: &LagrangeSpace<3>,
    _: &DofMap,
    _: Option<Vec<usize>>,
    _: bool,
) -> Result<Box<dyn LinearSolver>, RunError> {
    Err(RunError::Unsupported {
        key: "solver.linear",
        reason: "\"petsc\" needs immergrow built with the `petsc` feature (cargo build --features petsc; \
                 PETSc and MPI installed)"
            .into(),
    })
}

/// The radially symmetric reference, when the scene is the growing-sphere benchmark: a
/// sphere at the origin, isotropic growth depending on r only, Neo-Hookean, no embedded
/// condition or fixed face, and on every axis either a symmetry plane at 0 or the whole ball.
fn sphere_reference(scene: &Scene) -> Option<crate::benchmarks::growing_sphere::RadialSolution> {
    use crate::scene::expr::Var;
    let Shape::Sphere { center, radius } = scene.geometry.shape else {
        return None;
    };
    let MaterialModel::NeoHookean { lambda, mu } = scene.material.model else {
        return None;
    };
    let theta = &scene.growth.theta;
    if center != [0.0; 3]
        || scene.growth.kind != GrowthKind::Isotropic
        || theta.uses(Var::X)
        || theta.uses(Var::Y)
        || theta.uses(Var::Z)
        || theta.uses_t()
        || !scene.boundary.fixed.is_empty()
        || scene.boundary.surface.is_some()
        || scene.contact.is_some()
    {
        return None;
    }
    for axis in 0..3 {
        let symmetric = scene.mesh.min[axis] == 0.0
            && scene
                .boundary
                .symmetry
                .iter()
                .any(|f| f.axis() == axis && f.side() == 0);
        let whole = scene.mesh.min[axis] < -radius && scene.mesh.max[axis] > radius;
        if !(whole || (symmetric && scene.mesh.max[axis] > radius)) {
            return None;
        }
    }
    let value = {
        let e = theta.clone();
        move |r: f64| e.eval([r, 0.0, 0.0], 1.0)
    };
    let derivative = {
        let e = theta.clone();
        // Central difference: truncation ~ h² ϑ‴, round-off ~ ε/h; h = 1e-5 keeps both ≲ 1e-10.
        move |r: f64| {
            let h = 1e-5;
            (e.eval([r + h, 0.0, 0.0], 1.0) - e.eval([(r - h).max(0.0), 0.0, 0.0], 1.0)) / (r + h - (r - h).max(0.0))
        }
    };
    let growth = RadialGrowth::new(value, derivative);
    let problem = GrowingSphere::new(lambda, mu, radius, scene.material.energy.convention(), growth).ok()?;
    match problem.solve(1e-11) {
        Ok(s) => Some(s),
        Err(e) => {
            log::warn!("the growing-sphere reference could not be computed: {e}");
            None
        }
    }
}

/// The load parameter of a step twice: as the stage's problem sees it (its material maps it to
/// the whole growth) and of the whole growth (what the output series is indexed by).
#[derive(Debug, Clone, Copy)]
struct StepLoad {
    /// t ∈ (0, 1] of the stage.
    stage: f64,
    /// t0 + span · stage, of the whole growth.
    global: f64,
}

struct Output<'a> {
    dir: &'a Path,
    collection: Collection,
    files: Vec<String>,
    /// The interface in the reference configuration, triangulated at the first step.
    interface: Option<TriangleSurface>,
    /// Whether this process writes the files (rank 0 of a distributed run).
    is_root: bool,
}

impl Output<'_> {
    fn write_step<H: Hyperelastic + Sync, L: GrowthLaw + Sync>(
        &mut self,
        problem: &Problem<'_, H, L>,
        body: &BodyLevelSet,
        u: &[f64],
        load: StepLoad,
        index: usize,
    ) -> Result<(), RunError> {
        let space = problem.space;
        let cells = problem.dofs.active_cells();
        let t = load.global;
        // Collective in a distributed run: every process takes part, rank 0 writes. The
        // problem's material maps its own (stage) load parameter to the whole growth.
        let fields = problem.cell_fields(u, load.stage)?;
        if !self.is_root {
            return Ok(());
        }
        let mut mesh = BackgroundMesh::new(space, cells)?;
        mesh.add_node_field(&Field::vector("u", problem.dofs.nodal_displacements(u)))?;
        let psi: Vec<f64> = (0..space.n_nodes()).map(|n| body.value(space.node_coords(n))).collect();
        mesh.add_node_field(&Field::scalar("psi", psi))?;
        let column = |f: &dyn Fn(&immergrow_solver::CellFields) -> f64| fields.iter().map(f).collect::<Vec<f64>>();
        mesh.add_cell_field(&Field::scalar("theta", column(&|c| c.theta)))?;
        mesh.add_cell_field(&Field::tensor(
            "sigma",
            fields
                .iter()
                .map(|c| {
                    let s = c.cauchy_stress;
                    [[s[0], s[1], s[2]], [s[3], s[4], s[5]], [s[6], s[7], s[8]]]
                })
                .collect(),
        ))?;
        mesh.add_cell_field(&Field::scalar("von_mises", column(&|c| c.von_mises)))?;
        mesh.add_cell_field(&Field::scalar("J", column(&|c| c.jacobian)))?;
        mesh.add_cell_field(&Field::scalar("J_g", column(&|c| c.growth_jacobian)))?;
        mesh.add_cell_field(&Field::scalar("J_e", column(&|c| c.elastic_jacobian)))?;
        let name = format!("cells_{index:04}.vtu");
        mesh.write(self.dir.join(&name))?;
        self.collection.push_part(t, 0, name.clone())?;
        self.files.push(name);

        // The deformed interface: triangles in the reference configuration moved by u_h.
        // The reference interface is the same for every step: triangulated once.
        if self.interface.is_none() {
            let grid = space.grid();
            let degree = space.degree().max(1);
            self.interface = Some(triangulate_interface_with(
                grid,
                problem.rules.cut_cells(),
                INTERFACE_SUBDIVISIONS,
                |cell| {
                    let (lo, hi) = grid.cell_box(cell);
                    body.restrict(lo, hi, degree)
                },
            )?);
        }
        let surface = self.interface.as_ref().expect("triangulated above");
        let displacement: Vec<[f64; 3]> = surface
            .points
            .iter()
            .map(|&x| problem.dofs.displacement_at(space, u, x).unwrap_or([0.0; 3]))
            .collect();
        let deformed: Vec<[f64; 3]> = surface
            .points
            .iter()
            .zip(&displacement)
            .map(|(x, d)| [x[0] + d[0], x[1] + d[1], x[2] + d[2]])
            .collect();
        let mut poly = PolyData::new(deformed)?;
        poly.set_triangles(surface.triangles.clone())?;
        poly.add_point_field(Field::vector("u", displacement))?;
        let name = format!("interface_{index:04}.vtp");
        poly.write(self.dir.join(&name))?;
        self.collection.push_part(t, 1, name.clone())?;
        self.files.push(name);
        Ok(())
    }
}

impl Output<'_> {
    /// The surface points at their deformed positions with the contact gap and pressure.
    fn write_contact(&mut self, report: &ContactReport, t: f64, index: usize) -> Result<(), RunError> {
        let mut poly = PolyData::new(report.points.iter().map(|p| p.spatial_position).collect())?;
        poly.set_vertices(true);
        poly.add_point_field(Field::scalar(
            "nominal_pressure",
            report.points.iter().map(|p| p.nominal_pressure).collect(),
        ))?;
        poly.add_point_field(Field::scalar(
            "cauchy_pressure",
            report.points.iter().map(|p| p.cauchy_pressure).collect(),
        ))?;
        poly.add_point_field(Field::scalar("gap", report.points.iter().map(|p| p.gap).collect()))?;
        let name = format!("contact_{index:04}.vtp");
        poly.write(self.dir.join(&name))?;
        self.collection.push_part(t, 2, name.clone())?;
        self.files.push(name);
        Ok(())
    }
}

/// The quadrature points of the volume rules of `cells` (physical, reference configuration)
/// with their weights, and the surface points with normals when surface rules exist. In a
/// distributed run (`piece` = (rank, size)) every process writes its own cells' points as
/// `quadrature_points_<rank>.vtp` (and `surface_points_<rank>.vtp`); rank 0 lists them all.
fn write_quadrature_points(
    rules: &CellRules<3>,
    cells: &[usize],
    dir: &Path,
    piece: Option<(usize, usize)>,
    files: &mut Vec<String>,
) -> Result<(), RunError> {
    let name = |base: &str, rank: usize| match piece {
        Some(_) => format!("{base}_{rank}.vtp"),
        None => format!("{base}.vtp"),
    };
    let (rank, size) = piece.unwrap_or((0, 1));
    let mut list = |base: &str| {
        if rank == 0 {
            files.extend((0..size).map(|r| name(base, r)));
        }
    };
    let grid = rules.grid();
    let (mut points, mut weights) = (Vec::new(), Vec::new());
    for &cell in cells {
        let rule = rules.volume(cell);
        for (q, w) in rule.weights.iter().enumerate() {
            points.push(grid.to_physical(
                cell,
                [rule.points[3 * q], rule.points[3 * q + 1], rule.points[3 * q + 2]],
            ));
            weights.push(rule.scale * w);
        }
    }
    let mut poly = PolyData::new(points)?;
    poly.set_vertices(true);
    poly.add_point_field(Field::scalar("weight", weights))?;
    poly.write(dir.join(name("quadrature_points", rank)))?;
    list("quadrature_points");
    if rules.has_surface() {
        let (mut points, mut weights, mut normals) = (Vec::new(), Vec::new(), Vec::new());
        for &cell in rules
            .cut_cells()
            .iter()
            .filter(|c| piece.is_none() || cells.binary_search(c).is_ok())
        {
            let rule = rules.surface(cell);
            for (q, w) in rule.weights.iter().enumerate() {
                points.push(grid.to_physical(
                    cell,
                    [rule.points[3 * q], rule.points[3 * q + 1], rule.points[3 * q + 2]],
                ));
                weights.push(*w);
                normals.push([rule.normals[3 * q], rule.normals[3 * q + 1], rule.normals[3 * q + 2]]);
            }
        }
        let mut poly = PolyData::new(points)?;
        poly.set_vertices(true);
        poly.add_point_field(Field::scalar("weight", weights))?;
        poly.add_point_field(Field::vector("normal", normals))?;
        poly.write(dir.join(name("surface_points", rank)))?;
        list("surface_points");
    }
    Ok(())
}

fn step_summary(record: &StepRecord, contact: Option<&ContactReport>) -> StepSummary {
    StepSummary {
        stage: 1,
        contact: contact.map(|r| ContactStepSummary {
            active_points: r.active_points,
            force: r.force,
            max_penetration: r.max_penetration,
            max_nominal_pressure: r.max_nominal_pressure,
            max_cauchy_pressure: r.max_cauchy_pressure,
            multiplier_updates: record.augmentations.len(),
            augmented_residuals: record.augmentations.clone(),
        }),
        t: record.t,
        converged: true,
        residuals: record.residuals.clone(),
        step_lengths: record.step_lengths.clone(),
        assembly_seconds: record.assembly_seconds,
        solve_seconds: record.solve_seconds,
    }
}

fn write_summary(dir: &Path, summary: &Summary) -> Result<(), RunError> {
    let text = serde_json::to_string_pretty(summary).map_err(|e| RunError::Unsupported {
        key: "output",
        reason: format!("summary could not be serialised: {e}"),
    })?;
    immergrow_io::atomic::write_atomically(dir.join("summary.json"), |w| w.write_all(text.as_bytes()))?;
    Ok(())
}

/// Where a run starts: afresh, or from a checkpoint of an earlier run of the same scene.
enum Start {
    Fresh,
    Resumed(Box<Checkpoint>),
}

/// The state a stage starts from when a run is resumed in it.
struct ResumedStage {
    u: Vec<f64>,
    position: LoadPosition,
    multipliers: Vec<f64>,
}

/// Restores the body, the map and the probes of a checkpoint's stage, and the state of its
/// load stepping.
fn restore(
    checkpoint: &Checkpoint,
    space: &LagrangeSpace<3>,
    body: &mut BodyLevelSet,
    map: &mut ReferenceMap,
    probes: &mut [Option<[f64; 3]>],
) -> Result<ResumedStage, RunError> {
    let missing = |name: &str| {
        RunError::Checkpoint(CheckpointError::Damaged {
            path: PathBuf::from(CHECKPOINT_FILE),
            reason: format!("it holds no `{name}`"),
        })
    };
    let array = |name: &str| checkpoint.array(name).ok_or_else(|| missing(name));
    let header = &checkpoint.header;
    if header.stage > 1 {
        let coefficients = array("level_set")?.to_vec();
        let discrete =
            immergrow_geometry::DiscreteLevelSet::from_coefficients(space.clone(), coefficients).map_err(|e| {
                RunError::Unsupported {
                    key: "checkpoint",
                    reason: format!("the stored level set does not fit the mesh: {e}"),
                }
            })?;
        *body = BodyLevelSet::Discrete(Box::new(discrete));
        let original: Vec<[f64; 3]> = array("original_positions")?
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        *map = ReferenceMap::from_original_positions(space, original)?;
    }
    let stored = array("probes")?;
    if stored.len() != 3 * probes.len() {
        return Err(missing("probe for every scene probe"));
    }
    for (p, c) in probes.iter_mut().zip(stored.chunks_exact(3)) {
        *p = (!c[0].is_nan()).then(|| [c[0], c[1], c[2]]);
    }
    let u = array("displacement")?.to_vec();
    let position = LoadPosition {
        t: header.position.t,
        completed: header.position.completed,
        increment: header.position.increment,
        cutbacks: header.position.cutbacks,
        previous: match header.position.previous_increment {
            Some(dt) => Some((array("previous_displacement")?.to_vec(), dt)),
            None => None,
        },
    };
    Ok(ResumedStage {
        u,
        position,
        multipliers: array("multipliers")?.to_vec(),
    })
}

/// What a checkpoint is written from, borrowed from the running stage.
struct CheckpointState<'c> {
    hash: u64,
    stage: usize,
    u: &'c [f64],
    position: &'c LoadPosition,
    multipliers: Vec<f64>,
    body: &'c BodyLevelSet,
    map: &'c ReferenceMap,
    probes: &'c [Option<[f64; 3]>],
}

fn write_checkpoint(
    dir: &Path,
    state: CheckpointState<'_>,
    summary: &Summary,
    output: &Output<'_>,
) -> Result<(), RunError> {
    let mut arrays = vec![
        ("displacement".to_string(), state.u.to_vec()),
        ("multipliers".to_string(), state.multipliers),
        (
            "probes".to_string(),
            state.probes.iter().flat_map(|p| p.unwrap_or([f64::NAN; 3])).collect(),
        ),
    ];
    if let Some((previous, _)) = &state.position.previous {
        arrays.push(("previous_displacement".into(), previous.clone()));
    }
    if state.stage > 1 {
        let BodyLevelSet::Discrete(discrete) = state.body else {
            return Err(RunError::Unsupported {
                key: "stages",
                reason: "a mapped body is a discrete level set".into(),
            });
        };
        arrays.push(("level_set".into(), discrete.coeffs().to_vec()));
        arrays.push((
            "original_positions".into(),
            state.map.original_positions().iter().flatten().copied().collect(),
        ));
    }
    let checkpoint = Checkpoint {
        header: checkpoint::Header {
            scene_hash: format!("{:016x}", state.hash),
            stage: state.stage,
            position: checkpoint::Position {
                t: state.position.t,
                completed: state.position.completed,
                increment: state.position.increment,
                cutbacks: state.position.cutbacks,
                previous_increment: state.position.previous.as_ref().map(|(_, dt)| *dt),
            },
            summary: serde_json::to_value(summary).map_err(|e| RunError::Unsupported {
                key: "output",
                reason: format!("summary could not be serialised: {e}"),
            })?,
            collection: output
                .collection
                .entries()
                .iter()
                .map(|e| (e.time, e.part, e.file.clone()))
                .collect(),
            files: output.files.clone(),
            arrays: Vec::new(),
        },
        arrays,
    };
    checkpoint.write(&dir.join(CHECKPOINT_FILE))?;
    Ok(())
}

fn run_with<H: Hyperelastic + Sync + Send + Clone + 'static>(
    scene: &Scene,
    elastic: H,
    out_dir: &Path,
    events: &mut dyn FnMut(RunEvent),
    start_from: Start,
) -> Result<Summary, RunError> {
    let start = Instant::now();
    let distributed = distribution(scene)?;
    let comm = distributed.as_deref();
    // In a distributed run every process computes everything collectively, and rank 0
    // writes the files (each process writes its own piece of the quadrature points).
    let is_root = comm.is_none_or(|c| c.rank() == 0);
    if let Some(c) = comm {
        if scene.stages.count > 1 || scene.contact.is_some() {
            return Err(RunError::Unsupported {
                key: "solver.linear",
                reason: format!(
                    "a distributed run ({} processes) supports neither staged growth nor contact yet; \
                     run them in one process",
                    c.size()
                ),
            });
        }
    }
    std::fs::create_dir_all(out_dir).map_err(|source| RunError::OutputDir {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let hash = checkpoint::scene_hash(scene);
    let resumed = match start_from {
        Start::Fresh => None,
        Start::Resumed(c) => {
            c.check_scene(&out_dir.join(CHECKPOINT_FILE), hash)?;
            Some(c)
        }
    };
    let mut output = Output {
        dir: out_dir,
        collection: Collection::new(),
        files: Vec::new(),
        interface: None,
        is_root,
    };
    let mut summary = match &resumed {
        None => Summary::new(scene, comm.map_or(1, |c| c.size())),
        Some(c) => {
            for (time, part, file) in &c.header.collection {
                output.collection.push_part(*time, *part, file.clone())?;
            }
            output.files = c.header.files.clone();
            serde_json::from_value(c.header.summary.clone()).map_err(|e| {
                RunError::Checkpoint(CheckpointError::Damaged {
                    path: out_dir.join(CHECKPOINT_FILE),
                    reason: format!("its summary does not parse: {e}"),
                })
            })?
        }
    };
    summary.status = RunStatus::Running;
    summary.failure = None;
    let earlier_seconds = summary.timings.total;
    let mut run = StagesRun {
        scene,
        comm,
        is_root,
        out_dir,
        hash,
        start,
        earlier_seconds,
        output,
        summary,
    };
    let result = run.stages(elastic, events, resumed);
    let StagesRun {
        mut summary, output, ..
    } = run;
    summary.timings.total = earlier_seconds + start.elapsed().as_secs_f64();
    match result {
        Ok(()) => {
            summary.status = RunStatus::Complete;
            if is_root {
                write_summary(out_dir, &summary)?;
            }
            Ok(summary)
        }
        Err(e) => {
            summary.status = RunStatus::Failed;
            summary.failure.get_or_insert_with(|| e.to_string());
            summary.files = output.files.clone();
            if is_root {
                // Best effort: the run's own error is the one to report.
                if scene.output.vtk && !output.collection.entries().is_empty() {
                    if let Err(w) = output.collection.write(out_dir.join("steps.pvd")) {
                        log::error!("steps.pvd could not be written: {w}");
                    }
                }
                if let Err(w) = write_summary(out_dir, &summary) {
                    log::error!("the summary of the failed run could not be written: {w}");
                }
            }
            if let (Some(c), RunError::Solver(s)) = (comm, &e) {
                if !matches!(s, SolverError::OtherProcess { .. }) {
                    // Newton fails on every rank together; the others wait here until rank 0
                    // has written the summary, since a failing rank ends the whole job.
                    c.sum(&mut [0.0])?;
                }
            }
            Err(e)
        }
    }
}

/// A run between its set-up and its end: what every stage reads and the output it adds to.
struct StagesRun<'a> {
    scene: &'a Scene,
    comm: Option<&'a dyn Communicator>,
    is_root: bool,
    out_dir: &'a Path,
    hash: u64,
    start: Instant,
    /// Seconds of the runs this one continues (resumed from a checkpoint).
    earlier_seconds: f64,
    output: Output<'a>,
    summary: Summary,
}

impl StagesRun<'_> {
    fn stages<H: Hyperelastic + Sync + Send + Clone + 'static>(
        &mut self,
        elastic: H,
        events: &mut dyn FnMut(RunEvent),
        resumed: Option<Box<Checkpoint>>,
    ) -> Result<(), RunError> {
        let scene = self.scene;
        let comm = self.comm;
        let is_root = self.is_root;
        let out_dir = self.out_dir;
        let start = self.start;
        let hash = self.hash;
        events(RunEvent::Phase("setup"));
        let space = scene.space()?;
        let method = scene.quadrature()?;
        let stages = scene.stages.count;
        let symmetry: Vec<String> = scene.boundary.symmetry.iter().map(|f| f.to_string()).collect();
        let symmetry: Vec<&str> = symmetry.iter().map(String::as_str).collect();
        let fixed: Vec<String> = scene.boundary.fixed.iter().map(|f| f.to_string()).collect();
        let fixed: Vec<&str> = fixed.iter().map(String::as_str).collect();
        let h_min = space.grid().cell_size().iter().cloned().fold(f64::INFINITY, f64::min);
        let options = NewtonOptions {
            load_steps: scene.solver.load_steps,
            relative_tolerance: scene.solver.tolerance,
            max_iterations: scene.solver.max_iterations,
            line_search: match (scene.solver.line_search, scene.contact.is_some()) {
                (LineSearchMethod::Residual, _) | (LineSearchMethod::Auto, false) => LineSearch::Residual,
                (LineSearchMethod::Energy, _) | (LineSearchMethod::Auto, true) => LineSearch::Energy,
            },
            predictor: scene.solver.predictor.solver(scene.contact.is_some()),
            ..Default::default()
        };
        // The body, the map back to the original configuration and the probes' current
        // reference positions, carried from stage to stage.
        let mut body = scene.discrete_level_set()?;
        let mut map = ReferenceMap::identity(&space);
        let mut probe_positions: Vec<Option<[f64; 3]>> = scene.output.probes.iter().map(|&p| Some(p)).collect();
        let (first_stage, mut resumed_stage) = match &resumed {
            None => (1, None),
            Some(c) => {
                let state = restore(c, &space, &mut body, &mut map, &mut probe_positions)?;
                log::info!(
                    "resuming stage {} at t = {} from {}",
                    c.header.stage,
                    c.header.position.t,
                    out_dir.join(CHECKPOINT_FILE).display()
                );
                // The stages before the checkpoint's are done (their summaries are restored).
                self.summary.stages.retain(|s| s.stage < c.header.stage);
                (c.header.stage, Some(state))
            }
        };
        drop(resumed);
        self.summary.timings.setup += start.elapsed().as_secs_f64();
        // Seconds of the last stage's probes, errors and files (the steps' own output is
        // counted per stage).
        let mut output_seconds = 0.0;
        for stage in first_stage..=stages {
            let stage_start = Instant::now();
            let (mut rules, partition) = match comm {
                None => (
                    scene.cell_rules_for(&body, method.as_ref(), scene.needs_surface())?,
                    None,
                ),
                Some(c) => {
                    let clock = Instant::now();
                    let kinds = distributed_classification(scene, &body, space.grid(), c)?;
                    let partition = SlabPartition::balanced(space.grid(), &kinds, c.rank(), c.size())?;
                    log::debug!(
                        "rank {}: classified in {:.2} s, slab layers {:?}",
                        c.rank(),
                        clock.elapsed().as_secs_f64(),
                        partition.layers_of(c.rank())
                    );
                    let cells = partition.cells();
                    let clock = Instant::now();
                    let mut rules = scene
                        .cell_rules_from_kinds(&body, method.as_ref(), scene.needs_surface(), kinds, cells)
                        .map_err(RunError::from);
                    if let (Ok(r), Stabilization::Alpha { .. }) = (rules.as_mut(), &scene.stabilization) {
                        if let Err(e) = fictitious_rules(scene, &body, method.as_ref(), r) {
                            rules = Err(e);
                        }
                    }
                    let rules = agree(c, rules)?;
                    log::debug!("rank {}: rules in {:.2} s", c.rank(), clock.elapsed().as_secs_f64());
                    (rules, Some(partition))
                }
            };
            if let (None, Stabilization::Alpha { .. }) = (comm, &scene.stabilization) {
                fictitious_rules(scene, &body, method.as_ref(), &mut rules)?;
            }
            // Low-order fallbacks of the cut-cell rule (CellRules logs a warning at build).
            let fallbacks = rules.quadrature_fallbacks();
            let mut counts = [
                fallbacks.volume,
                fallbacks.surface,
                fallbacks.fictitious,
                fallbacks.cells,
            ]
            .map(|c| c as f64);
            if let Some(c) = comm {
                c.sum(&mut counts)?;
            }
            let quadrature = &mut self.summary.quadrature;
            quadrature.method = method.name();
            // A resumed stage's counts are in the checkpoint's summary already.
            if resumed_stage.is_none() {
                quadrature.volume_fallbacks += counts[0] as usize;
                quadrature.surface_fallbacks += counts[1] as usize;
                quadrature.fictitious_fallbacks += counts[2] as usize;
                quadrature.cells_with_fallbacks += counts[3] as usize;
            }
            let mut dofs = match (&partition, comm) {
                (Some(p), Some(c)) => {
                    DofMap::from_active_cells(&space, distributed_active_cells(&rules, p, c)?, &symmetry)?
                }
                _ => DofMap::new(&space, &rules, &symmetry)?,
            };
            dofs.fix_faces(&space, &fixed)?;
            log::debug!(
                "stage {stage}: rules and dofs after {:.2} s",
                stage_start.elapsed().as_secs_f64()
            );
            let growth = scene.growth.clone();
            // Stage k runs the load parameter of the whole growth from its start to its end
            // ((k − 1)/N to k/N, or the scene's targets).
            let t0 = scene.stages.end_of(stage - 1);
            let span = scene.stages.end_of(stage) - t0;
            let material = GrowthMaterial::new(
                elastic.clone(),
                PrescribedGrowth::new(move |x, t| growth.theta_at(x, t0 + span * t)),
                scene.material.energy.convention(),
            );
            let ghost = match scene.stabilization {
                Stabilization::GhostPenalty { gamma } => {
                    let penalty = GhostPenalty::new(&space, &dofs, &rules, gamma, scene.material.model.mu())?;
                    Some(match &partition {
                        Some(p) => penalty.restricted_to(p),
                        None => penalty,
                    })
                }
                _ => None,
            };
            let surface_condition = scene.boundary.surface.clone();
            let displacement = surface_condition.as_ref().map(|c| {
                let e = c.displacement.clone();
                move |x: [f64; 3], t: f64| [e[0].eval(x, t), e[1].eval(x, t), e[2].eval(x, t)]
            });
            let mut problem = match (&partition, comm) {
                (Some(p), Some(c)) => Problem::new_partitioned(&space, &rules, &dofs, &material, p, c)?,
                _ => Problem::new(&space, &rules, &dofs, &material)?,
            }
            .with_dilatation(scene.dilatation());
            if stage > 1 {
                problem = problem.with_reference_map(&map)?;
            }
            if let GrowthKind::Fibre { fibre } = scene.growth.kind {
                // F_g = I + (ϑ − 1) d₀ ⊗ d₀ with the scene's (uniform) fibre d₀.
                let tensor = GrowthTensor::transversely_isotropic(1.0, Vector3::from(fibre)).map_err(|e| {
                    RunError::Unsupported {
                        key: "growth.fibre",
                        reason: e.to_string(),
                    }
                })?;
                problem = problem.with_initial_growth_state(GrowthState::new(tensor));
            }
            let mut stabilization = "none".to_string();
            if let Some(g) = ghost.as_ref() {
                problem = problem.with_constant_form(g)?;
                let mut faces = [g.faces() as f64];
                if let Some(c) = comm {
                    c.sum(&mut faces)?;
                }
                stabilization = format!("ghost_penalty ({} faces)", faces[0]);
            }
            if let Stabilization::Alpha { alpha } = scene.stabilization {
                problem = problem.with_fictitious_material(alpha)?;
                stabilization = format!("alpha ({alpha:e})");
            }
            if let (Some(c), Some(g)) = (surface_condition.as_ref(), displacement.as_ref()) {
                problem = problem.with_embedded_dirichlet(EmbeddedDirichlet {
                    method: match c.method {
                        SurfaceMethod::Nitsche => DirichletMethod::Nitsche,
                        SurfaceMethod::Penalty => DirichletMethod::Penalty,
                    },
                    penalty: c.penalty,
                    displacement: g,
                })?;
            }
            let contact = match &scene.contact {
                Some(c) => {
                    let method = match c.method {
                        ContactMethod::Penalty => immergrow_contact::ContactMethod::Penalty,
                        ContactMethod::AugmentedLagrangian => immergrow_contact::ContactMethod::AugmentedLagrangian,
                    };
                    let law = ContactLaw::new(c.penalty * scene.material.model.mu() / h_min, method).map_err(|e| {
                        RunError::Unsupported {
                            key: "contact.penalty",
                            reason: e.to_string(),
                        }
                    })?;
                    Some(ContactTerm::new(scene.obstacles()?, law))
                }
                None => None,
            };
            if let Some(c) = contact.as_ref() {
                problem = problem.with_surface_load(c)?;
            }
            log::debug!(
                "stage {stage}: problem after {:.2} s",
                stage_start.elapsed().as_secs_f64()
            );
            let row_starts = partition.as_ref().map(|p| p.row_starts(&space, &dofs));
            let mut linear = linear_solver(
                scene,
                &space,
                &dofs,
                problem.extra_couplings(),
                problem.is_symmetric(),
                row_starts,
            )?;
            let summary = &mut self.summary;
            summary.dofs = dofs.n_dofs();
            summary.constrained_dofs = dofs.n_constrained();
            summary.cells = CellCounts {
                active: dofs.active_cells().len(),
                cut: rules.cut_cells().len(),
            };
            summary.linear_solver = linear.name().to_string();
            summary.stabilization = stabilization;
            let stage_reference_volume = reference_volume(&rules, problem.cells(), comm)?;
            if stage == 1 {
                summary.volume.reference = stage_reference_volume;
            }
            let stage_setup = stage_start.elapsed().as_secs_f64();
            summary.timings.setup += stage_setup;
            self.output.interface = None;
            // The state the stage's load stepping starts from: its beginning, or a checkpoint.
            let (u_start, position) = match resumed_stage.take() {
                Some(r) => {
                    if let Some(c) = contact.as_ref() {
                        if !r.multipliers.is_empty()
                            && r.multipliers.len() != problem.n_surface_points() * c.obstacles().len()
                        {
                            return Err(RunError::Unsupported {
                                key: "checkpoint",
                                reason: "the stored contact multipliers do not fit the surface points".into(),
                            });
                        }
                        c.set_multipliers(r.multipliers);
                    }
                    if r.u.len() != dofs.n_dofs() {
                        return Err(RunError::Unsupported {
                            key: "checkpoint",
                            reason: format!(
                                "the stored displacement has {} entries, the stage has {} dofs",
                                r.u.len(),
                                dofs.n_dofs()
                            ),
                        });
                    }
                    (r.u, r.position)
                }
                None => (vec![0.0; dofs.n_dofs()], LoadPosition::start(&options)),
            };

            events(RunEvent::Phase("newton"));
            let newton_start = Instant::now();
            let steps_before = summary.steps.iter().filter(|s| s.stage < stage).count();
            let mut stage_output_seconds = 0.0;
            let mut output_error = None;
            let output = &mut self.output;
            let elapsed_before = self.earlier_seconds;
            let mut observer = |record: &StepRecord, u: &[f64], reached: &LoadPosition| {
                let last = record
                    .augmentations
                    .last()
                    .unwrap_or(&record.residuals)
                    .last()
                    .copied()
                    .unwrap_or(0.0);
                let t_global = t0 + span * record.t;
                events(RunEvent::Step {
                    t: t_global,
                    iterations: record.total_iterations(),
                    residual: last,
                });
                let report = match contact.as_ref().map(|c| c.report(&problem, u)).transpose() {
                    Ok(r) => r,
                    Err(e) => {
                        output_error.get_or_insert(e.into());
                        None
                    }
                };
                let mut step = step_summary(record, report.as_ref());
                step.t = t_global;
                step.stage = stage;
                summary.steps.push(step);
                // In a distributed run the cell fields are a collective sum: every rank takes
                // part in every step's output, even after a write failed on rank 0.
                let clock = Instant::now();
                if scene.output.vtk && (output_error.is_none() || comm.is_some()) {
                    let index = summary.steps.len();
                    let written = output
                        .write_step(
                            &problem,
                            &body,
                            u,
                            StepLoad {
                                stage: record.t,
                                global: t_global,
                            },
                            index,
                        )
                        .and_then(|()| match &report {
                            Some(r) => output.write_contact(r, t_global, index),
                            None => Ok(()),
                        })
                        .and_then(|()| match is_root {
                            true => Ok(output.collection.write(out_dir.join("steps.pvd"))?),
                            false => Ok(()),
                        });
                    if let Err(e) = written {
                        output_error.get_or_insert(e);
                    }
                }
                // The step described on disk, and what resuming from it needs.
                if is_root && output_error.is_none() {
                    summary.files = output.files.clone();
                    summary.timings.total = elapsed_before + start.elapsed().as_secs_f64();
                    let written = write_summary(out_dir, summary).and_then(|()| {
                        write_checkpoint(
                            out_dir,
                            CheckpointState {
                                hash,
                                stage,
                                u,
                                position: reached,
                                multipliers: contact.as_ref().map(|c| c.multipliers()).unwrap_or_default(),
                                body: &body,
                                map: &map,
                                probes: &probe_positions,
                            },
                            summary,
                            output,
                        )
                    });
                    if let Err(e) = written {
                        output_error.get_or_insert(e);
                    }
                }
                stage_output_seconds += clock.elapsed().as_secs_f64();
            };
            let result = match (contact.as_ref(), scene.contact.as_ref()) {
                (Some(term), Some(c)) if c.method == ContactMethod::AugmentedLagrangian => {
                    // Updates of the current step; the step's loop ends with the first `false`, so
                    // the count restarts there.
                    let mut updates = 0usize;
                    let mut update = |u: &[f64]| -> Result<bool, SolverError> {
                        let report = term.report(&problem, u)?;
                        if report.max_penetration <= c.tolerance || updates >= c.max_updates {
                            if report.max_penetration > c.tolerance {
                                log::warn!(
                                    "penetration {:.3e} above contact.tolerance = {:.3e} after {} multiplier updates",
                                    report.max_penetration,
                                    c.tolerance,
                                    updates
                                );
                            }
                            updates = 0;
                            return Ok(false);
                        }
                        updates += 1;
                        term.update_multipliers(&problem, u)?;
                        Ok(true)
                    };
                    solve_from_position(
                        &problem,
                        u_start,
                        position,
                        &options,
                        linear.as_mut(),
                        &mut observer,
                        Some(&mut update),
                    )
                }
                _ => solve_from_position(
                    &problem,
                    u_start,
                    position,
                    &options,
                    linear.as_mut(),
                    &mut observer,
                    None,
                ),
            };
            let newton_seconds = newton_start.elapsed().as_secs_f64() - stage_output_seconds;
            let summary = &mut self.summary;
            summary.timings.newton += newton_seconds;
            summary.timings.assembly = summary.steps.iter().map(|s| s.assembly_seconds).sum();
            summary.timings.solve = summary.steps.iter().map(|s| s.solve_seconds).sum();
            summary.timings.output += stage_output_seconds;
            if let Some(c) = comm {
                // An output failure on one rank ends the run on all of them together.
                output_error = agree(c, output_error.map_or(Ok(()), Err)).err();
            }
            if let Some(e) = output_error {
                return Err(e);
            }
            let result = match result {
                Ok(r) => r,
                Err(e) => {
                    summary.failure = Some(format!("stage {stage}: {e}"));
                    return Err(e.into());
                }
            };
            let u = &result.displacement;
            let fields = problem.cell_fields(u, 1.0)?;
            let deformed_volume: f64 = fields.iter().map(|c| c.deformed_volume).sum();
            let mut stage_summary = StageSummary {
                stage,
                theta_fraction: scene.stages.end_of(stage),
                volume: Volumes {
                    reference: stage_reference_volume,
                    deformed: deformed_volume,
                },
                steps: summary.steps.len() - steps_before,
                timings: StageTimings {
                    setup: stage_setup,
                    newton: newton_seconds,
                    mapping: 0.0,
                },
                mapping: None,
            };

            if stage < stages {
                // Map the grown body back onto the grid and carry the state (docs/mapping.md).
                events(RunEvent::Phase("mapping"));
                let clock = Instant::now();
                let deformed = DeformedMesh::new(&space, &dofs, u)?;
                let projection = project_level_set(
                    &deformed,
                    &|x| body.value(x),
                    &ProjectionOptions {
                        mass: match scene.stages.mass {
                            ProjectionMass::Consistent => MassMatrix::Consistent,
                            ProjectionMass::Lumped => MassMatrix::Lumped,
                        },
                        outside: -MAPPING_OUTSIDE_CELLS * h_min,
                        reach: MAPPING_REACH_CELLS,
                        order: space.degree() + 2,
                    },
                )?;
                let (next_map, nodes) = map.transfer(&deformed, MAPPING_REACH_CELLS)?;
                // Probes are material points: those in the original body are carried along (a
                // surface probe stays on the mapped surface only up to the projection error, so
                // the level set is not asked again).
                for p in probe_positions.iter_mut() {
                    *p = p.and_then(|x| {
                        let inside = stage > 1 || body.value(x) >= -PROBE_BOUNDARY_TOLERANCE * h_min;
                        let reach = if stage > 1 { PROBE_REACH_CELLS } else { 0.0 };
                        let d = dofs.displacement_within(&space, u, x, reach).filter(|_| inside)?;
                        Some([x[0] + d[0], x[1] + d[1], x[2] + d[2]])
                    });
                }
                let seconds = clock.elapsed().as_secs_f64();
                stage_summary.timings.mapping = seconds;
                summary.timings.mapping += seconds;
                stage_summary.mapping = Some(MappingSummary {
                    quadrature_points: projection.points,
                    nodes_continued: nodes[0],
                    nodes_outside: nodes[1],
                    seconds,
                });
                summary.stages.push(stage_summary);
                map = next_map;
                body = BodyLevelSet::Discrete(Box::new(projection.level_set));
                continue;
            }
            summary.stages.push(stage_summary);

            // The last stage: probes, volumes, errors, files.
            let out_start = Instant::now();
            // The radial reference holds for any number of stages (it is the same final state);
            // the L² error is computed on the last stage's reference configuration, so only for
            // one.
            let reference = sphere_reference(scene);
            summary.probes.clear();
            for (&original, current) in scene.output.probes.iter().zip(&probe_positions) {
                let (level_set, probe, point) = match current {
                    Some(x) => {
                        let level_set = body.value(*x);
                        // On the boundary up to round-off of the level-set evaluation: inside;
                        // after a mapping, every carried probe is a point of the body.
                        let inside = stages > 1 || level_set >= -PROBE_BOUNDARY_TOLERANCE * h_min;
                        let reach = if stages > 1 { PROBE_REACH_CELLS } else { 0.0 };
                        let probe = if inside {
                            problem.probe_within(u, 1.0, *x, reach)?
                        } else {
                            None
                        };
                        (level_set, probe, *x)
                    }
                    None => (f64::NEG_INFINITY, None, original),
                };
                let reference_displacement = reference.as_ref().filter(|_| probe.is_some()).map(|s| {
                    let r = (original[0] * original[0] + original[1] * original[1] + original[2] * original[2]).sqrt();
                    let ur = s.displacement(r);
                    if r == 0.0 {
                        [0.0; 3]
                    } else {
                        [ur * original[0] / r, ur * original[1] / r, ur * original[2] / r]
                    }
                });
                // The displacement from the original position: x_current + u − X₀.
                let displacement = probe.map(|p| {
                    [
                        point[0] + p.displacement[0] - original[0],
                        point[1] + p.displacement[1] - original[1],
                        point[2] + p.displacement[2] - original[2],
                    ]
                });
                summary.probes.push(ProbeSummary {
                    point: original,
                    inside: probe.is_some(),
                    level_set,
                    displacement,
                    theta: probe.map(|p| p.theta),
                    cauchy_stress: probe.map(|p| p.cauchy_stress),
                    reference_displacement,
                });
            }
            summary.volume.deformed = deformed_volume;
            if let Some(s) = reference.as_ref().filter(|_| stages == 1) {
                let exact = |x: [f64; 3]| {
                    let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
                    if r == 0.0 {
                        return [0.0; 3];
                    }
                    let ur = s.displacement(r.min(s.problem().radius()));
                    [ur * x[0] / r, ur * x[1] / r, ur * x[2] / r]
                };
                let (err, norm) = problem.l2_error_squared(u, &exact)?;
                summary.errors = Some(Errors {
                    l2_displacement: err.sqrt(),
                    l2_relative: (err / norm).sqrt(),
                });
            }
            if scene.output.vtk {
                let piece = comm.map(|c| (c.rank(), c.size()));
                write_quadrature_points(&rules, problem.cells(), out_dir, piece, &mut self.output.files)?;
            }
            output_seconds += out_start.elapsed().as_secs_f64();
        }
        if scene.output.vtk && is_root {
            self.output.collection.write(out_dir.join("steps.pvd"))?;
            if !self.output.files.iter().any(|f| f == "steps.pvd") {
                self.output.files.push("steps.pvd".into());
            }
        }
        let summary = &mut self.summary;
        summary.files = self.output.files.clone();
        for name in ["summary.json", CHECKPOINT_FILE] {
            if is_root && !summary.files.iter().any(|f| f == name) {
                summary.files.push(name.into());
            }
        }
        summary.timings.output += output_seconds;
        Ok(())
    }
}
