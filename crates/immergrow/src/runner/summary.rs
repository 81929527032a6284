//! `summary.json`: the types of the run's summary and its (atomic) writing.

use super::RunError;
use crate::scene::Scene;
use immergrow_solver::{ContactReport, StepRecord};
use serde::{Deserialize, Serialize};
use std::path::Path;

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
    pub(super) fn new(scene: &Scene, processes: usize) -> Self {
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
    /// How an evolving law's history came to this stage's points from the previous stage's
    /// (absent in the first stage and for prescribed growth).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub growth_transfer: Option<GrowthTransferSummary>,
}

/// An evolving law's history carried across a mapping.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct GrowthTransferSummary {
    /// New points that took their state from a pre-image.
    pub transferred: usize,
    /// New points without a pre-image (they start from the initial state).
    pub without_preimage: usize,
    /// ∫ J_g dV₀ over the original configuration at the end of the previous stage.
    pub growth_integral_before: f64,
    /// The same at the start of this stage, from the carried states.
    pub growth_integral_after: f64,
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
    /// min, mean and max of ϑ over the quadrature points at the end of the step, with an
    /// evolving growth law (absent for prescribed growth).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta: Option<[f64; 3]>,
    /// The physical time T·t reached, with `[time]` (absent without it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<f64>,
    /// The step's length in that time, with `[time]` (a cut-back halves it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_step: Option<f64>,
    /// ∫ J_g dV₀ over the original configuration at the end of the step (the grown volume),
    /// with an evolving growth law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub growth_integral: Option<f64>,
    /// The local Newton of an evolving law in the step: the most updates one point needed,
    /// and the failed point evaluations of its attempts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub local_newton: Option<immergrow_solver::LocalNewtonStatistics>,
    /// u, ϑ, the Cauchy stress (and c with `[nutrient]`) at the scene's probes at the end of
    /// the step, in their order (`null` for a probe outside the body), with an evolving
    /// growth law or `[nutrient]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub probes: Option<Vec<Option<StepProbe>>>,
    /// The nutrient of `[nutrient]` at the end of the step (absent without it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nutrient: Option<NutrientStepSummary>,
}

/// The nutrient field at the end of a step and what solving it cost.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct NutrientStepSummary {
    /// The smallest c at the body's volume points (concentration).
    pub min: f64,
    /// The largest c there.
    pub max: f64,
    /// The current volume where c < `necrotic_threshold` (length³).
    pub necrotic_volume: f64,
    /// Mechanics solves of the step: 1, plus one per staggered update that changed c by
    /// more than the tolerance.
    pub staggered_iterations: usize,
    /// max |Δc| / max |c| of each staggered update of the step.
    pub coupling_changes: Vec<f64>,
    /// The nutrient's Newton iterations of each of its solves in the step.
    pub newton_iterations: Vec<usize>,
    /// Seconds in the step's nutrient solves.
    pub seconds: f64,
}

/// A probe's growth and stress at the end of a step.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct StepProbe {
    /// The displacement u at the probe (length).
    #[serde(default)]
    pub displacement: [f64; 3],
    /// ϑ.
    pub theta: f64,
    /// The Cauchy stress σ (stress).
    pub cauchy_stress: [[f64; 3]; 3],
    /// The nutrient's c, with `[nutrient]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub concentration: Option<f64>,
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

pub(super) fn step_summary(record: &StepRecord, contact: Option<&ContactReport>) -> StepSummary {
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
        theta: None,
        time: None,
        time_step: None,
        growth_integral: None,
        local_newton: None,
        probes: None,
        nutrient: None,
    }
}

pub(super) fn write_summary(dir: &Path, summary: &Summary) -> Result<(), RunError> {
    let text = serde_json::to_string_pretty(summary).map_err(|e| RunError::Unsupported {
        key: "output",
        reason: format!("summary could not be serialised: {e}"),
    })?;
    immergrow_io::atomic::write_atomically(dir.join("summary.json"), |w| w.write_all(text.as_bytes()))?;
    Ok(())
}
