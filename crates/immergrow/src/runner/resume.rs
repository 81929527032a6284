//! Checkpoints: what a run writes after every converged step, and how a resumed run restores
//! its output, its summary, the carried state and the state of its load stepping.

use super::setup::{Carried, RunContext};
use super::summary::Summary;
use super::{Run, RunError};
use crate::checkpoint::{self, Checkpoint, CheckpointError, CHECKPOINT_FILE};
use crate::output::VtkSeries;
use crate::scene::BodyLevelSet;
use immergrow_mesh::LagrangeSpace;
use immergrow_solver::mapping::ReferenceMap;
use immergrow_solver::LoadPosition;
use std::path::{Path, PathBuf};

/// The output series, the file list and the summary of the checkpoint a run resumes from.
pub(super) fn restore_output(c: &Checkpoint, out_dir: &Path, output: &mut VtkSeries<'_>) -> Result<Summary, RunError> {
    for (time, part, file) in &c.header.collection {
        output.collection.push_part(*time, *part, file.clone())?;
    }
    output.files = c.header.files.clone();
    serde_json::from_value(c.header.summary.clone()).map_err(|e| {
        RunError::Checkpoint(CheckpointError::Damaged {
            path: out_dir.join(CHECKPOINT_FILE),
            reason: format!("its summary does not parse: {e}"),
        })
    })
}

impl Run<'_> {
    /// The carried state of the checkpoint's stage; the stages before it are done (their
    /// summaries are restored).
    pub(super) fn restore(
        &mut self,
        c: &Checkpoint,
        context: &RunContext,
        carried: &mut Carried,
    ) -> Result<ResumedStage, RunError> {
        let state = restore(
            c,
            &context.space,
            &mut carried.body,
            &mut carried.map,
            &mut carried.probes,
        )?;
        log::info!(
            "resuming stage {} at t = {} from {}",
            c.header.stage,
            c.header.position.t,
            self.out_dir.join(CHECKPOINT_FILE).display()
        );
        self.summary.stages.retain(|s| s.stage < c.header.stage);
        Ok(state)
    }
}

/// The state a stage starts from when a run is resumed in it.
pub(super) struct ResumedStage {
    pub u: Vec<f64>,
    pub position: LoadPosition,
    pub multipliers: Vec<f64>,
    /// The committed growth history of an evolving law (empty for prescribed growth).
    pub history: Vec<f64>,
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
        history: checkpoint
            .array("growth_history")
            .map(<[f64]>::to_vec)
            .unwrap_or_default(),
    })
}

/// What a checkpoint is written from, borrowed from the running stage.
pub(super) struct CheckpointState<'c> {
    pub hash: u64,
    pub stage: usize,
    pub u: &'c [f64],
    pub position: &'c LoadPosition,
    pub multipliers: Vec<f64>,
    /// The committed growth history (empty for prescribed growth).
    pub history: Vec<f64>,
    pub carried: &'c Carried,
}

pub(super) fn write_checkpoint(
    dir: &Path,
    state: CheckpointState<'_>,
    summary: &Summary,
    output: &VtkSeries<'_>,
) -> Result<(), RunError> {
    let mut arrays = vec![
        ("displacement".to_string(), state.u.to_vec()),
        ("multipliers".to_string(), state.multipliers),
        (
            "probes".to_string(),
            state
                .carried
                .probes
                .iter()
                .flat_map(|p| p.unwrap_or([f64::NAN; 3]))
                .collect(),
        ),
    ];
    if let Some((previous, _)) = &state.position.previous {
        arrays.push(("previous_displacement".into(), previous.clone()));
    }
    if !state.history.is_empty() {
        arrays.push(("growth_history".into(), state.history));
    }
    if state.stage > 1 {
        let BodyLevelSet::Discrete(discrete) = &state.carried.body else {
            return Err(RunError::Unsupported {
                key: "stages",
                reason: "a mapped body is a discrete level set".into(),
            });
        };
        arrays.push(("level_set".into(), discrete.coeffs().to_vec()));
        arrays.push((
            "original_positions".into(),
            state
                .carried
                .map
                .original_positions()
                .iter()
                .flatten()
                .copied()
                .collect(),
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
