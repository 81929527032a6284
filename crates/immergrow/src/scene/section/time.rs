//! `[time]`: the physical time of an evolving growth law. Its typed section with the
//! defaults, the keys as written, the conversion and the checks of its values, side by side:
//! a key of `[time]` is added here (and in docs/scenes.md).

use crate::scene::convert::{not_applicable, positive};
use crate::scene::limits::MAX_TIME_STEPS;
use crate::scene::locate::SceneProblem;
use crate::scene::Scene;
use serde::{Deserialize, Serialize};

/// `[time]`: the run covers the time (0, `end`] in `steps` equal steps, the growth law's
/// rates in units of that time (docs/model.md (M15)). A step that Newton or a material point
/// cannot solve is halved and retried, as load steps are.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Time {
    /// T > 0, the end of the run (the unit of the law's k₀). Required.
    pub end: f64,
    /// N ≥ 1, the steps over (0, T]. Required.
    pub steps: usize,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawTime {
    pub end: Option<f64>,
    pub steps: Option<usize>,
}

/// The typed `[time]`; its steps are then the solver's load steps, which `[solver]` may not
/// also give.
pub(crate) fn convert(raw: Option<&RawTime>, load_steps_written: bool) -> Result<Option<Time>, SceneProblem> {
    let Some(raw) = raw else { return Ok(None) };
    if load_steps_written {
        return Err(not_applicable(
            "solver",
            "load_steps",
            "does not apply with [time], whose `steps` are the load steps".into(),
        ));
    }
    let context = "[time]";
    Ok(Some(Time {
        end: crate::scene::convert::required("time", "end", raw.end, context)?,
        steps: crate::scene::convert::required("time", "steps", raw.steps, context)?,
    }))
}

/// Checks `[time]`: a positive end, 1 to [`MAX_TIME_STEPS`] steps, an evolving law.
pub(crate) fn validate(scene: &Scene) -> Result<(), SceneProblem> {
    let Some(time) = scene.time else { return Ok(()) };
    positive("time.end", time.end, "the end time")?;
    if time.steps == 0 || time.steps > MAX_TIME_STEPS {
        return Err(SceneProblem::invalid(
            "time.steps",
            format!("the number of time steps must be 1 to {MAX_TIME_STEPS}"),
        )
        .with_value(time.steps));
    }
    if !scene.growth.law.is_evolving() {
        return Err(SceneProblem::invalid(
            "time",
            "[time] is the time of an evolving growth law (growth.law = \"stress_driven\" or \"strain_driven\"); \
             prescribed growth runs over its load parameter t in (0, 1] ([solver] load_steps)",
        ));
    }
    Ok(())
}
