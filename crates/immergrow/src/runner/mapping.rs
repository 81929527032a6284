//! From one stage to the next: the grown body mapped back onto the grid, the map to the
//! original configuration carried along, and the probes moved with the body (docs/mapping.md).

use super::setup::{Carried, RunContext, StageSetup};
use super::summary::MappingSummary;
use super::{
    timing, RunError, MAPPING_OUTSIDE_CELLS, MAPPING_REACH_CELLS, PROBE_BOUNDARY_TOLERANCE, PROBE_REACH_CELLS,
};
use crate::scene::{BodyLevelSet, Scene};
use immergrow_geometry::LevelSet;
use immergrow_solver::mapping::{next_stage, ProjectionOptions};

/// The next stage's carried state, and what the mapping did.
pub(super) struct Mapped {
    pub carried: Carried,
    pub summary: MappingSummary,
}

/// Maps the body grown by `u` (the solution of `setup`'s stage) back onto the grid.
pub(super) fn to_next_stage<H>(
    scene: &Scene,
    context: &RunContext,
    setup: &StageSetup<H>,
    u: &[f64],
    carried: &Carried,
) -> Result<Mapped, RunError> {
    let (mapped, seconds) = timing::timed(|| map(scene, context, setup, u, carried));
    let MappedState {
        carried,
        quadrature_points,
        nodes_continued,
        nodes_outside,
    } = mapped?;
    Ok(Mapped {
        carried,
        summary: MappingSummary {
            quadrature_points,
            nodes_continued,
            nodes_outside,
            seconds,
        },
    })
}

/// What [`map`] gives: the carried state and the counts of `NextStage`.
struct MappedState {
    carried: Carried,
    /// Projection points: covered, reached by continuation, outside.
    quadrature_points: [usize; 3],
    nodes_continued: usize,
    nodes_outside: usize,
}

fn map<H>(
    scene: &Scene,
    context: &RunContext,
    setup: &StageSetup<H>,
    u: &[f64],
    carried: &Carried,
) -> Result<MappedState, RunError> {
    let space = &context.space;
    let body = &carried.body;
    let options = ProjectionOptions {
        mass: scene.stages.mass,
        outside: -MAPPING_OUTSIDE_CELLS * context.h_min,
        reach: MAPPING_REACH_CELLS,
        order: space.degree() + 2,
    };
    let next = next_stage(space, &setup.dofs, u, &|x| body.value(x), &carried.map, &options)?;
    // Probes are material points: those in the original body are carried along (a surface
    // probe stays on the mapped surface only up to the projection error, so the level set is
    // not asked again).
    let stage = setup.stage;
    let probes = carried
        .probes
        .iter()
        .map(|p| {
            p.and_then(|x| {
                let inside = stage > 1 || body.value(x) >= -PROBE_BOUNDARY_TOLERANCE * context.h_min;
                let reach = if stage > 1 { PROBE_REACH_CELLS } else { 0.0 };
                let d = setup.dofs.displacement_within(space, u, x, reach).filter(|_| inside)?;
                Some([x[0] + d[0], x[1] + d[1], x[2] + d[2]])
            })
        })
        .collect();
    Ok(MappedState {
        carried: Carried {
            body: BodyLevelSet::Discrete(Box::new(next.level_set)),
            map: next.map,
            probes,
        },
        quadrature_points: next.points.as_array(),
        nodes_continued: next.nodes_continued,
        nodes_outside: next.nodes_outside,
    })
}
