//! Solving one stage: its load steps by Newton (with the Uzawa loop of the augmented
//! Lagrangian), and after every converged step its summary entry, VTK files, `summary.json`
//! and the checkpoint ([`StepWriter`]).

use super::resume::{write_checkpoint, CheckpointState, ResumedStage};
use super::setup::{Carried, RunContext, StageProblem, StageSetup};
use super::summary::NutrientStepSummary;
use super::summary::{
    step_summary, write_summary, CellCounts, StageSummary, StageTimings, StepProbe, StepSummary, Summary, Volumes,
};
use super::{distributed, timing, Run, RunError, RunEvent};
use crate::output::{ExtraFields, StepLoad, VtkSeries};
use crate::scene::{ContactMethod, GrowthLawKind, Scene};
use immergrow_material::Hyperelastic;
use immergrow_solver::newton::StepObserver;
use immergrow_solver::{
    Communicator, ContactTerm, LinearSolver, LoadPosition, Newton, NewtonResult, NonlinearSystem, ScalarProblem,
    SolverError, Staggered, StaggeredOptions, StepRecord,
};
use std::path::Path;
use std::time::Instant;

/// The state a stage's load stepping starts from.
pub(super) struct StageStart {
    u: Vec<f64>,
    position: LoadPosition,
}

/// A solved stage.
pub(super) struct Solved {
    /// The dof vector at the stage's end.
    pub displacement: Vec<f64>,
    /// Seconds in Newton (without the steps' output).
    pub newton_seconds: f64,
    /// Converged steps of the stage.
    pub steps: usize,
}

/// The start of the stage's load stepping: its beginning, or the checkpoint's step with its
/// contact multipliers.
pub(super) fn start_of_stage<H: Hyperelastic + Sync + Send + Clone + 'static>(
    setup: &StageSetup<H>,
    problem: &StageProblem<'_, H>,
    resumed: Option<ResumedStage>,
) -> Result<StageStart, RunError> {
    let Some(r) = resumed else {
        return Ok(StageStart {
            u: vec![0.0; setup.dofs.n_dofs()],
            position: LoadPosition::start(&setup.options),
        });
    };
    if let Some(c) = setup.contact.as_ref() {
        if !r.multipliers.is_empty() && r.multipliers.len() != problem.n_surface_points() * c.obstacles().len() {
            return Err(RunError::Unsupported {
                key: "checkpoint",
                reason: "the stored contact multipliers do not fit the surface points".into(),
            });
        }
        c.set_multipliers(r.multipliers);
    }
    if let Some(history) = setup.history.as_ref() {
        history.restore(&r.history).map_err(|e| RunError::Unsupported {
            key: "checkpoint",
            reason: format!("the stored growth history does not fit the stage: {e}"),
        })?;
    }
    if r.u.len() != setup.dofs.n_dofs() {
        return Err(RunError::Unsupported {
            key: "checkpoint",
            reason: format!(
                "the stored displacement has {} entries, the stage has {} dofs",
                r.u.len(),
                setup.dofs.n_dofs()
            ),
        });
    }
    Ok(StageStart {
        u: r.u,
        position: r.position,
    })
}

impl Run<'_> {
    /// The stage's sizes, solver, stabilisation and fallbacks in the summary; returns the
    /// stage body's reference volume (summed over the processes).
    pub(super) fn record_setup<H: Hyperelastic + Sync + Send + Clone + 'static>(
        &mut self,
        context: &RunContext,
        setup: &StageSetup<H>,
        problem: &StageProblem<'_, H>,
        linear_solver: &str,
        stabilization: String,
        resumed: &Option<ResumedStage>,
    ) -> Result<f64, RunError> {
        let summary = &mut self.summary;
        let quadrature = &mut summary.quadrature;
        quadrature.method = context.method.name();
        // A resumed stage's counts are in the checkpoint's summary already.
        if resumed.is_none() {
            let f = setup.fallbacks;
            quadrature.volume_fallbacks += f.volume;
            quadrature.surface_fallbacks += f.surface;
            quadrature.fictitious_fallbacks += f.fictitious;
            quadrature.cells_with_fallbacks += f.cells;
        }
        summary.dofs = setup.dofs.n_dofs();
        summary.constrained_dofs = setup.dofs.n_constrained();
        summary.cells = CellCounts {
            active: setup.dofs.active_cells().len(),
            cut: setup.rules.cut_cells().len(),
        };
        summary.linear_solver = linear_solver.to_string();
        summary.stabilization = stabilization;
        let reference_volume = distributed::reference_volume(&setup.rules, problem.cells(), self.comm)?;
        if setup.stage == 1 {
            summary.volume.reference = reference_volume;
        }
        self.output.new_stage();
        Ok(reference_volume)
    }

    /// Newton over the stage's load steps from `start`; the output of every converged step.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn solve_stage<H: Hyperelastic + Sync + Send + Clone + 'static>(
        &mut self,
        setup: &StageSetup<H>,
        problem: &StageProblem<'_, H>,
        carried: &Carried,
        start: StageStart,
        linear: &mut dyn LinearSolver,
        events: &mut dyn FnMut(RunEvent),
    ) -> Result<Solved, RunError> {
        events(RunEvent::Phase("newton"));
        let newton_start = Instant::now();
        let steps_before = self.summary.steps.len();
        let field = setup.nutrient_problem(self.scene, problem.space)?;
        let staggered = match (&field, setup.nutrient.as_ref(), self.scene.nutrient.as_ref()) {
            (Some(field), Some(n), Some(section)) => Some(Staggered::new(
                problem,
                field,
                &n.values,
                self.scene.growth.law == GrowthLawKind::NutrientDriven,
                StaggeredOptions {
                    iterate: section.iterate,
                    tolerance: section.tolerance,
                    max_iterations: section.max_iterations,
                },
            )?),
            _ => None,
        };
        let mut writer = StepWriter {
            scene: self.scene,
            comm: self.comm,
            is_root: self.is_root,
            out_dir: self.out_dir,
            hash: self.hash,
            run_start: self.start,
            earlier_seconds: self.earlier_seconds,
            setup,
            problem,
            carried,
            output: &mut self.output,
            summary: &mut self.summary,
            events,
            seconds: 0.0,
            error: None,
            nutrient: field.as_ref().zip(staggered.as_ref()),
            nutrient_solves: 0,
            nutrient_seconds: 0.0,
        };
        let mut observer =
            |record: &StepRecord, u: &[f64], reached: &LoadPosition| writer.converged(record, u, reached);
        let result = match &staggered {
            Some(system) => load_stepping(system, problem, setup, self.scene, start, linear, &mut observer),
            None => load_stepping(problem, problem, setup, self.scene, start, linear, &mut observer),
        };
        let (output_seconds, mut output_error) = (writer.seconds, writer.error.take());
        let newton_seconds = newton_start.elapsed().as_secs_f64() - output_seconds;
        let summary = &mut self.summary;
        summary.timings.newton += newton_seconds;
        summary.timings.assembly = summary.steps.iter().map(|s| s.assembly_seconds).sum();
        summary.timings.solve = summary.steps.iter().map(|s| s.solve_seconds).sum();
        summary.timings.output += output_seconds;
        if let Some(c) = self.comm {
            // An output failure on one rank ends the run on all of them together.
            output_error = distributed::agree(c, output_error.map_or(Ok(()), Err)).err();
        }
        if let Some(e) = output_error {
            return Err(e);
        }
        match result {
            Ok(r) => Ok(Solved {
                displacement: r.displacement,
                newton_seconds,
                steps: summary.steps.len() - steps_before,
            }),
            Err(e) => {
                summary.failure = Some(format!("stage {}: {e}", setup.stage));
                Err(e.into())
            }
        }
    }

    /// The stage's entry of the summary (without its mapping).
    pub(super) fn stage_summary<H: Hyperelastic + Sync + Send + Clone + 'static>(
        &self,
        setup: &StageSetup<H>,
        problem: &StageProblem<'_, H>,
        solved: &Solved,
        reference_volume: f64,
        setup_seconds: f64,
    ) -> Result<StageSummary, RunError> {
        let fields = problem.cell_fields(&solved.displacement, 1.0)?;
        Ok(StageSummary {
            stage: setup.stage,
            theta_fraction: self.scene.stages.end_of(setup.stage),
            volume: Volumes {
                reference: reference_volume,
                deformed: fields.iter().map(|c| c.deformed_volume).sum(),
            },
            steps: solved.steps,
            timings: StageTimings {
                setup: setup_seconds,
                newton: solved.newton_seconds,
                mapping: 0.0,
            },
            mapping: None,
            growth_transfer: None,
        })
    }
}

/// Newton's load stepping of `system` (the stage's problem, or it with the nutrient in a
/// staggered scheme) from `start`, with the Uzawa loop of the augmented Lagrangian on
/// `problem`'s contact.
fn load_stepping<S: NonlinearSystem + ?Sized, H: Hyperelastic + Sync + Send + Clone + 'static>(
    system: &S,
    problem: &StageProblem<'_, H>,
    setup: &StageSetup<H>,
    scene: &Scene,
    start: StageStart,
    linear: &mut dyn LinearSolver,
    observer: StepObserver<'_>,
) -> Result<NewtonResult, SolverError> {
    let newton = Newton::new(system, setup.options)
        .resume(start.u, start.position)
        .linear_solver(linear)
        .observer(observer);
    match (setup.contact.as_ref(), scene.contact.as_ref()) {
        (Some(term), Some(c)) if c.method == ContactMethod::AugmentedLagrangian => {
            let mut uzawa = term.augment(c.tolerance, c.max_updates);
            let mut update = |u: &[f64]| uzawa.update(problem, u);
            newton.augmented(&mut update).run()
        }
        _ => newton.run(),
    }
}

/// The nutrient's field and its staggered scheme, as the writer reads them.
type NutrientParts<'w, H> = (&'w ScalarProblem<'w>, &'w Staggered<'w, 'w, StageProblem<'w, H>>);

/// What is written after every converged step: its summary entry, the VTK files, and (rank
/// 0) `summary.json` and the checkpoint. The first failure is kept in `error` and stops
/// further writing (in a distributed run every rank still takes part in the collective
/// cell fields).
struct StepWriter<'w, 'o, H> {
    scene: &'w Scene,
    comm: Option<&'w dyn Communicator>,
    is_root: bool,
    out_dir: &'w Path,
    hash: u64,
    run_start: Instant,
    earlier_seconds: f64,
    setup: &'w StageSetup<H>,
    problem: &'w StageProblem<'w, H>,
    carried: &'w Carried,
    output: &'w mut VtkSeries<'o>,
    summary: &'w mut Summary,
    events: &'w mut dyn FnMut(RunEvent),
    /// Seconds spent writing.
    seconds: f64,
    error: Option<RunError>,
    /// The nutrient (with `[nutrient]`).
    nutrient: Option<NutrientParts<'w, H>>,
    /// Nutrient solves and their seconds reported in earlier steps.
    nutrient_solves: usize,
    nutrient_seconds: f64,
}

impl<H: Hyperelastic + Sync + Send + Clone + 'static> StepWriter<'_, '_, H> {
    fn converged(&mut self, record: &StepRecord, u: &[f64], reached: &LoadPosition) {
        let last = record
            .augmentations
            .last()
            .unwrap_or(&record.residuals)
            .last()
            .copied()
            .unwrap_or(0.0);
        let t_global = self.setup.t0 + self.setup.span * record.t;
        (self.events)(RunEvent::Step {
            t: t_global,
            iterations: record.total_iterations(),
            residual: last,
        });
        let contact = self.setup.contact.as_ref();
        let report = match contact.map(|c| c.report(self.problem, u)).transpose() {
            Ok(r) => r,
            Err(e) => {
                self.error.get_or_insert(e.into());
                None
            }
        };
        let mut step = step_summary(record, report.as_ref());
        step.t = t_global;
        step.stage = self.setup.stage;
        if let Err(e) = self.evolving_fields(&mut step, record, u) {
            self.error.get_or_insert(e);
        }
        step.nutrient = self.nutrient_summary(record, u);
        self.summary.steps.push(step);
        let (written, seconds) = timing::timed(|| {
            let load = StepLoad {
                stage: record.t,
                global: t_global,
            };
            self.write_files(u, load, report.as_ref())?;
            self.write_state(u, reached, contact)
        });
        if let Err(e) = written {
            self.error.get_or_insert(e);
        }
        self.seconds += seconds;
    }

    /// What a step of an evolving law adds to its summary entry: ϑ over the points, the
    /// physical time and step, the local Newton, the grown volume and the probes' ϑ and σ.
    fn evolving_fields(&self, step: &mut StepSummary, record: &StepRecord, u: &[f64]) -> Result<(), RunError> {
        step.time = self.scene.time.map(|time| time.end * step.t);
        step.time_step = self
            .scene
            .time
            .map(|time| time.end * self.setup.span * record.increment);
        if let Some(history) = self.setup.history.as_ref() {
            step.theta = Some(history.theta_range(1.0));
            step.local_newton = Some(history.step_statistics());
            step.growth_integral = self.setup.growth_integral(self.scene, &self.carried.map)?;
        } else if self.nutrient.is_none() {
            return Ok(());
        }
        let concentration = self.nutrient.map(|(field, _)| {
            let values = self
                .setup
                .nutrient
                .as_ref()
                .map(|n| n.values.values())
                .unwrap_or_default();
            move |x: [f64; 3]| field.value_at(&values, x)
        });
        let reach = if self.setup.stage > 1 {
            super::PROBE_REACH_CELLS
        } else {
            0.0
        };
        let mut probes = Vec::with_capacity(self.carried.probes.len());
        for x in &self.carried.probes {
            let value = match x {
                Some(x) => self.problem.probe_within(u, record.t, *x, reach)?,
                None => None,
            };
            let c = match (&concentration, x) {
                (Some(at), Some(x)) => at(*x),
                _ => None,
            };
            probes.push(value.map(|p| StepProbe {
                displacement: p.displacement,
                theta: p.theta,
                cauchy_stress: p.cauchy_stress,
                concentration: c,
            }));
        }
        step.probes = Some(probes);
        Ok(())
    }

    /// The step's VTK files and the series. In a distributed run the cell fields are a
    /// collective sum: every rank takes part in every step's output, even after a write
    /// failed on rank 0.
    fn write_files(
        &mut self,
        u: &[f64],
        load: StepLoad,
        report: Option<&immergrow_solver::ContactReport>,
    ) -> Result<(), RunError> {
        if !(self.scene.output.vtk && (self.error.is_none() || self.comm.is_some())) {
            return Ok(());
        }
        let index = self.summary.steps.len();
        let extra = self.nutrient_fields();
        self.output
            .write_step_with(self.problem, &self.carried.body, u, load, index, &extra)
            .and_then(|()| match report {
                Some(r) => self.output.write_contact(r, load.global, index),
                None => Ok(()),
            })
            .and_then(|()| match self.is_root {
                true => Ok(self.output.collection.write(self.out_dir.join("steps.pvd"))?),
                false => Ok(()),
            })
            .map_err(RunError::from)
    }

    /// The nutrient's range, necrotic volume and cost at the end of the step (none without
    /// `[nutrient]`).
    fn nutrient_summary(&mut self, record: &StepRecord, u: &[f64]) -> Option<NutrientStepSummary> {
        let (field, staggered) = self.nutrient?;
        let values = self.setup.nutrient.as_ref()?.values.values();
        let threshold = self.scene.nutrient.as_ref().map_or(0.0, |n| n.necrotic_threshold);
        let range = field.statistics(&values, Some(u), threshold);
        let statistics = staggered.statistics();
        let new = statistics.solves.saturating_sub(self.nutrient_solves);
        let seconds = statistics.seconds - self.nutrient_seconds;
        self.nutrient_solves = statistics.solves;
        self.nutrient_seconds = statistics.seconds;
        let iterations = &statistics.newton_iterations;
        Some(NutrientStepSummary {
            min: range.min,
            max: range.max,
            necrotic_volume: range.volume_below,
            staggered_iterations: 1 + record.coupled_solves.len(),
            coupling_changes: record.coupling_changes.clone(),
            newton_iterations: iterations[iterations.len() - new..].to_vec(),
            seconds,
        })
    }

    /// The nutrient's c per node and the necrotic cells (cell mean of c below the
    /// threshold: 1, else 0) for the cells file.
    fn nutrient_fields(&self) -> ExtraFields {
        let (Some((field, _)), Some(n)) = (self.nutrient, self.setup.nutrient.as_ref()) else {
            return ExtraFields::default();
        };
        let values = n.values.values();
        let threshold = self.scene.nutrient.as_ref().map_or(0.0, |n| n.necrotic_threshold);
        let necrotic = field
            .cell_means(&values)
            .iter()
            .map(|&c| if c < threshold { 1.0 } else { 0.0 })
            .collect();
        ExtraFields {
            node: vec![("c".into(), field.nodal_values(&values))],
            cell: vec![("necrotic".into(), necrotic)],
        }
    }

    /// The step described on disk (rank 0): `summary.json` and what resuming from it needs.
    fn write_state(
        &mut self,
        u: &[f64],
        reached: &LoadPosition,
        contact: Option<&ContactTerm>,
    ) -> Result<(), RunError> {
        if !(self.is_root && self.error.is_none()) {
            return Ok(());
        }
        self.summary.files = self.output.files.clone();
        self.summary.timings.total = self.earlier_seconds + self.run_start.elapsed().as_secs_f64();
        write_summary(self.out_dir, self.summary)?;
        let state = CheckpointState {
            hash: self.hash,
            stage: self.setup.stage,
            u,
            position: reached,
            multipliers: contact.map(|c| c.multipliers()).unwrap_or_default(),
            history: self.setup.history.as_ref().map(|h| h.committed()).unwrap_or_default(),
            carried: self.carried,
        };
        write_checkpoint(self.out_dir, state, self.summary, self.output)
    }
}
