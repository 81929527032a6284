//! `immergrow run`: a scene solved end to end, with its summary and VTK output.
//!
//! A run is a short sequence of named steps ([`run`]); the private modules named here hold
//! them:
//! 1. begin: the output directory, the summary (or the one of the checkpoint resumed from);
//! 2. per stage (`setup::StageSetup`): cell rules, dofs, material, stabilisation,
//!    conditions, contact, then the [`Problem`](crate::solver::Problem) borrowing them and
//!    its linear solver;
//! 3. solve the stage's load steps (`stage`): after every converged step its summary
//!    entry, VTK files, `summary.json` and the checkpoint are written;
//! 4. between stages, map the grown body back onto the grid (`mapping`);
//! 5. after the last stage: probes, volumes and errors (`report`), then the summary's
//!    status `complete` (or `failed` with the reason, and the run's error returned).
//!
//! Phases (each timed in the summary): `setup` (grid, level set, classification and cut-cell
//! rules, dofs, stabilisation, sparsity pattern), `newton` (assembly and linear solves of
//! every load step), `mapping`, `output` (probes, fields and files).
//!
//! Growth: the scene's ϑ expression is ramped over the load (see
//! [`crate::scene::Growth::theta_at`]); isotropic F_g = ϑ I, or fibre growth
//! F_g = I + (ϑ − 1) d₀ ⊗ d₀ along the scene's uniform fibre d₀.

mod distributed;
mod mapping;
mod report;
mod resume;
mod setup;
mod solvers;
mod stage;
mod summary;
mod timing;

pub use summary::{
    CellCounts, ContactStepSummary, Errors, MappingSummary, NutrientStepSummary, ProbeSummary, QuadratureSummary,
    RunStatus, StageSummary, StageTimings, StepProbe, StepSummary, Summary, Timings, Volumes,
};

use crate::checkpoint::{self, Checkpoint, CheckpointError, CHECKPOINT_FILE};
use crate::output::VtkSeries;
use crate::scene::{BodyLevelSet, MaterialModel, Scene};
use immergrow_io::IoError;
use immergrow_material::{Hyperelastic, NearlyIncompressibleNeoHookean, NeoHookean};
use immergrow_solver::{Communicator, SolverError};
use setup::{Carried, InheritedGrowth, RunContext, StageSetup};
use std::path::{Path, PathBuf};
use std::time::Instant;
use summary::write_summary;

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

pub use crate::output::INTERFACE_SUBDIVISIONS;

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
    /// The library refused a scene setting's value (the source says why).
    #[error("`{key}`: {source}")]
    Setting {
        /// Scene key.
        key: &'static str,
        /// The library's error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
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

impl From<crate::output::OutputError> for RunError {
    fn from(e: crate::output::OutputError) -> Self {
        match e {
            crate::output::OutputError::Io(e) => RunError::Io(e),
            crate::output::OutputError::Solver(e) => RunError::Solver(e),
        }
    }
}

/// A failed sum over the processes (or another linear-algebra error) as the solver's error.
impl From<immergrow_solver::LinalgError> for RunError {
    fn from(e: immergrow_solver::LinalgError) -> Self {
        RunError::Solver(e.into())
    }
}

impl RunError {
    /// The library's refusal of the value of scene key `key`, kept as the source.
    pub(crate) fn setting(key: &'static str, source: impl std::error::Error + Send + Sync + 'static) -> Self {
        RunError::Setting {
            key,
            source: Box::new(source),
        }
    }

    /// Whether the input is at fault (the scene, a setting `run` does not support, the
    /// checkpoint to resume from), rather than the run: the `immergrow` program exits with
    /// 2 for these and 1 for a run that failed.
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            RunError::Scene(_) | RunError::Unsupported { .. } | RunError::Setting { .. } | RunError::Checkpoint(_)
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

/// Runs `scene` as [`run`] does, then projects the grown body of its last stage onto the grid
/// as a next stage would see it (docs/model.md (M54)–(M58), the scene's `[stages]` mass
/// matrix): the grown shape as a level set on the scene's space, in the original
/// configuration's frame, to measure it or to start another simulation from. One process
/// only.
pub fn run_grown(
    scene: &Scene,
    out_dir: &Path,
    events: &mut dyn FnMut(RunEvent),
) -> Result<(Summary, BodyLevelSet), RunError> {
    let (summary, body) = run_from_with(scene, out_dir, events, Start::Fresh, true)?;
    let body = body.ok_or(RunError::Unsupported {
        key: "stages",
        reason: "the grown body is projected by one process only".into(),
    })?;
    Ok((summary, body))
}

fn run_from(
    scene: &Scene,
    out_dir: &Path,
    events: &mut dyn FnMut(RunEvent),
    start: Start,
) -> Result<Summary, RunError> {
    Ok(run_from_with(scene, out_dir, events, start, false)?.0)
}

/// The run, with the grown body projected after the last stage when `project_grown`.
fn run_from_with(
    scene: &Scene,
    out_dir: &Path,
    events: &mut dyn FnMut(RunEvent),
    start: Start,
    project_grown: bool,
) -> Result<(Summary, Option<BodyLevelSet>), RunError> {
    match scene.material.model {
        MaterialModel::NeoHookean { lambda, mu } => {
            let elastic = NeoHookean::new(lambda, mu).map_err(|e| RunError::setting("material", e))?;
            run_with(scene, elastic, out_dir, events, start, project_grown)
        }
        MaterialModel::NearlyIncompressible { mu, kappa } => {
            let elastic =
                NearlyIncompressibleNeoHookean::new(mu, kappa).map_err(|e| RunError::setting("material", e))?;
            run_with(scene, elastic, out_dir, events, start, project_grown)
        }
    }
}

/// The stage's growth history as the next stage inherits it (none for prescribed growth):
/// its field, its deformed mesh and its growth integral.
fn inherit_growth<'c, H>(
    scene: &Scene,
    context: &'c RunContext,
    setup: &StageSetup<H>,
    u: &[f64],
    carried: &Carried,
) -> Result<Option<InheritedGrowth<'c>>, RunError> {
    let (Some(history), Some(integral)) = (&setup.history, setup.growth_integral(scene, &carried.map)?) else {
        return Ok(None);
    };
    Ok(Some(InheritedGrowth {
        field: immergrow_solver::GrowthField::from_history(history, &setup.rules)?,
        deformed: immergrow_solver::mapping::DeformedMesh::new(&context.space, &setup.dofs, u)?,
        integral,
    }))
}

/// Where a run starts: afresh, or from a checkpoint of an earlier run of the same scene.
enum Start {
    Fresh,
    Resumed(Box<Checkpoint>),
}

fn run_with<H: Hyperelastic + Sync + Send + Clone + 'static>(
    scene: &Scene,
    elastic: H,
    out_dir: &Path,
    events: &mut dyn FnMut(RunEvent),
    start_from: Start,
    project_grown: bool,
) -> Result<(Summary, Option<BodyLevelSet>), RunError> {
    let start = Instant::now();
    let distributed = distributed::distribution(scene)?;
    let comm = distributed.as_deref();
    distributed::check_supported(scene, comm)?;
    let (mut run, resumed) = Run::begin(scene, comm, out_dir, start, start_from)?;
    let project_grown = project_grown && comm.is_none();
    let (result, grown) = match run.stages(elastic, events, resumed, project_grown) {
        Ok(grown) => (Ok(()), grown),
        Err(e) => (Err(e), None),
    };
    Ok((run.finish(result)?, grown))
}

/// A run between its set-up and its end: what every stage reads and the output it adds to.
struct Run<'a> {
    scene: &'a Scene,
    /// The processes of a distributed run (every process computes everything collectively;
    /// rank 0 writes the files, each process its own piece of the quadrature points).
    comm: Option<&'a dyn Communicator>,
    is_root: bool,
    out_dir: &'a Path,
    hash: u64,
    start: Instant,
    /// Seconds of the runs this one continues (resumed from a checkpoint).
    earlier_seconds: f64,
    output: VtkSeries<'a>,
    summary: Summary,
}

impl<'a> Run<'a> {
    /// The output directory, the scene's hash and the summary the run starts with (that of
    /// the checkpoint when resumed, which is checked against the scene).
    fn begin(
        scene: &'a Scene,
        comm: Option<&'a dyn Communicator>,
        out_dir: &'a Path,
        start: Instant,
        start_from: Start,
    ) -> Result<(Self, Option<Box<Checkpoint>>), RunError> {
        let is_root = comm.is_none_or(|c| c.rank() == 0);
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
        let mut output = VtkSeries::new(out_dir, is_root);
        let mut summary = match &resumed {
            None => Summary::new(scene, comm.map_or(1, |c| c.size())),
            Some(c) => resume::restore_output(c, out_dir, &mut output)?,
        };
        summary.status = summary::RunStatus::Running;
        summary.failure = None;
        let earlier_seconds = summary.timings.total;
        let run = Run {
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
        Ok((run, resumed))
    }

    /// The stages, from the first (or the checkpoint's) to the last.
    fn stages<H: Hyperelastic + Sync + Send + Clone + 'static>(
        &mut self,
        elastic: H,
        events: &mut dyn FnMut(RunEvent),
        resumed: Option<Box<Checkpoint>>,
        project_grown: bool,
    ) -> Result<Option<BodyLevelSet>, RunError> {
        events(RunEvent::Phase("setup"));
        let mut grown = None;
        let context = RunContext::new(self.scene)?;
        let mut carried = Carried::new(self.scene, &context.space)?;
        let (first_stage, mut resumed_stage) = match resumed {
            None => (1, None),
            Some(c) => (c.header.stage, Some(self.restore(&c, &context, &mut carried)?)),
        };
        self.summary.timings.setup += self.start.elapsed().as_secs_f64();
        let mut inherited: Option<InheritedGrowth<'_>> = None;
        for stage in first_stage..=context.stages {
            let stage_start = Instant::now();
            let setup = StageSetup::build(
                self.scene,
                &context,
                &carried.body,
                stage,
                elastic.clone(),
                self.comm,
                inherited.as_ref(),
            )?;
            let growth_transfer = self.growth_transfer(&setup, &carried, inherited.take())?;
            let (problem, stabilization) = setup.problem(self.scene, &context, &carried.map, self.comm)?;
            let mut linear = solvers::linear_solver(self.scene, &context.space, &setup, &problem)?;
            let reference_volume =
                self.record_setup(&context, &setup, &problem, linear.name(), stabilization, &resumed_stage)?;
            let stage_setup = stage_start.elapsed().as_secs_f64();
            self.summary.timings.setup += stage_setup;
            let start = stage::start_of_stage(&setup, &problem, resumed_stage.take())?;
            let solved = self.solve_stage(&setup, &problem, &carried, start, linear.as_mut(), events)?;
            let mut stage_summary = self.stage_summary(&setup, &problem, &solved, reference_volume, stage_setup)?;
            stage_summary.growth_transfer = growth_transfer;
            if stage < context.stages {
                events(RunEvent::Phase("mapping"));
                inherited = inherit_growth(self.scene, &context, &setup, &solved.displacement, &carried)?;
                let mapped = mapping::to_next_stage(self.scene, &context, &setup, &solved.displacement, &carried)?;
                stage_summary.timings.mapping = mapped.summary.seconds;
                self.summary.timings.mapping += mapped.summary.seconds;
                stage_summary.mapping = Some(mapped.summary);
                self.summary.stages.push(stage_summary);
                carried = mapped.carried;
                continue;
            }
            self.summary.stages.push(stage_summary);
            let (reported, seconds) = timing::timed(|| self.report(&context, &setup, &problem, &carried, &solved));
            reported?;
            self.summary.timings.output += seconds;
            if project_grown {
                events(RunEvent::Phase("mapping"));
                let mapped = mapping::to_next_stage(self.scene, &context, &setup, &solved.displacement, &carried)?;
                grown = Some(mapped.carried.body);
            }
        }
        self.finish_files()?;
        Ok(grown)
    }

    /// The summary of the history carried into `setup`'s stage from `inherited`, with the
    /// growth integral at the stage's start.
    fn growth_transfer<H>(
        &self,
        setup: &StageSetup<H>,
        carried: &Carried,
        inherited: Option<InheritedGrowth<'_>>,
    ) -> Result<Option<summary::GrowthTransferSummary>, RunError> {
        let (Some(report), Some(inherited)) = (setup.growth_transfer, inherited) else {
            return Ok(None);
        };
        let Some(after) = setup.growth_integral(self.scene, &carried.map)? else {
            return Ok(None);
        };
        Ok(Some(summary::GrowthTransferSummary {
            transferred: report.transferred,
            without_preimage: report.without_preimage,
            growth_integral_before: inherited.integral,
            growth_integral_after: after,
        }))
    }

    /// The summary's status and failure, written (rank 0); the run's result.
    fn finish(self, result: Result<(), RunError>) -> Result<Summary, RunError> {
        let Run {
            mut summary,
            output,
            scene,
            comm,
            is_root,
            out_dir,
            earlier_seconds,
            start,
            ..
        } = self;
        summary.timings.total = earlier_seconds + start.elapsed().as_secs_f64();
        match result {
            Ok(()) => {
                summary.status = summary::RunStatus::Complete;
                if is_root {
                    write_summary(out_dir, &summary)?;
                }
                Ok(summary)
            }
            Err(e) => {
                summary.status = summary::RunStatus::Failed;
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

    /// The series file and the list of files written, at the end of the last stage.
    fn finish_files(&mut self) -> Result<(), RunError> {
        if self.scene.output.vtk && self.is_root {
            self.output.collection.write(self.out_dir.join("steps.pvd"))?;
            if !self.output.files.iter().any(|f| f == "steps.pvd") {
                self.output.files.push("steps.pvd".into());
            }
        }
        let summary = &mut self.summary;
        summary.files = self.output.files.clone();
        for name in ["summary.json", CHECKPOINT_FILE] {
            if self.is_root && !summary.files.iter().any(|f| f == name) {
                summary.files.push(name.into());
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::RunError;
    use immergrow_material::NeoHookean;
    use std::error::Error;

    /// A refused setting keeps the library's error as its source, and is bad input.
    #[test]
    fn a_refused_setting_keeps_its_source() {
        let refused = NeoHookean::new(10.0, -1.0).unwrap_err();
        let err = RunError::setting("material", refused.clone());
        assert!(err.is_bad_input());
        let source = err.source().expect("the library's error is kept");
        assert_eq!(source.to_string(), refused.to_string());
        assert_eq!(err.to_string(), format!("`material`: {refused}"));
    }
}
