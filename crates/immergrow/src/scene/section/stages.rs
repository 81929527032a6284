//! `[stages]`: staged growth. Its typed section with the defaults, the keys as written, the
//! conversion and the checks of its values, side by side: a key of `[stages]` is added here
//! (and in docs/scenes.md).

use crate::scene::convert::not_applicable;
use crate::scene::locate::SceneProblem;
use crate::scene::Scene;
use immergrow_solver::mapping::MassMatrix;
use serde::{Deserialize, Serialize, Serializer};

/// `[stages]`: staged growth without remeshing (docs/model.md (M54)–(M58)). Stage k of `count` reaches
/// ϑ_k = 1 + (k/count)(ϑ − 1) of the `[growth]` total; between stages the grown body is
/// mapped back onto the grid (L² projection of its level set) and the map to the original
/// configuration is carried, so the next stage starts from the residual stresses.
#[derive(Debug, Clone, PartialEq)]
pub struct Stages {
    /// Number of stages, ≥ 1. Default 1 (no mapping).
    pub count: usize,
    /// The fraction of the total growth reached at the end of each stage, increasing in
    /// (0, 1] and ending at 1, instead of the equal fractions k/count (then `count` is its
    /// length). Default none.
    pub targets: Option<Vec<f64>>,
    /// Mass matrix of the projection between stages. Default [`MassMatrix::Consistent`];
    /// a scene file may write it only with more than one stage.
    pub mass: MassMatrix,
}

impl Serialize for Stages {
    /// Writes `mass` only with more than one stage (the reader rejects it otherwise).
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Written<'a> {
            count: usize,
            #[serde(skip_serializing_if = "Option::is_none")]
            targets: Option<&'a Vec<f64>>,
            #[serde(skip_serializing_if = "Option::is_none")]
            mass: Option<MassMatrix>,
        }
        Written {
            count: self.count,
            targets: self.targets.as_ref(),
            mass: (self.count > 1).then_some(self.mass),
        }
        .serialize(serializer)
    }
}

impl Stages {
    /// The load parameter of the whole growth at the end of stage k = 1..=count (and 0 for
    /// k = 0).
    pub fn end_of(&self, k: usize) -> f64 {
        match (&self.targets, k) {
            (_, 0) => 0.0,
            (Some(t), k) => t[k - 1],
            (None, k) => k as f64 / self.count as f64,
        }
    }
}

impl Default for Stages {
    fn default() -> Self {
        Self {
            count: 1,
            targets: None,
            mass: MassMatrix::Consistent,
        }
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawStages {
    pub count: Option<usize>,
    pub targets: Option<Vec<f64>>,
    pub mass: Option<MassMatrix>,
}

/// The stages; `mass` is an error when written for a single stage (nothing is mapped).
pub(crate) fn convert(raw: Option<&RawStages>) -> Result<Stages, SceneProblem> {
    let d = Stages::default();
    let Some(raw) = raw else { return Ok(d) };
    let count = match (&raw.targets, raw.count) {
        (Some(t), None) => t.len(),
        (_, c) => c.unwrap_or(d.count),
    };
    if raw.mass.is_some() && count == 1 {
        return Err(not_applicable(
            "stages",
            "mass",
            "applies with more than one stage only: the mass matrix is that of the mapping between stages, \
             and a single stage maps nothing"
                .into(),
        ));
    }
    Ok(Stages {
        count,
        targets: raw.targets.clone(),
        mass: raw.mass.unwrap_or(d.mass),
    })
}

/// Checks `[stages]`: the count and the targets (the stages against `[boundary.surface]`
/// are checked in `validate.rs`).
pub(crate) fn validate(scene: &Scene) -> Result<(), SceneProblem> {
    let s = &scene.stages;
    if s.count == 0 {
        return Err(SceneProblem::invalid("stages.count", "at least 1 stage is needed").with_value(0usize));
    }
    if let Some(t) = &s.targets {
        if t.len() != s.count {
            return Err(SceneProblem::invalid(
                "stages.count",
                format!(
                    "`count` = {} disagrees with the {} `targets`; give one of them",
                    s.count,
                    t.len()
                ),
            )
            .with_value(s.count));
        }
        let increasing = t.windows(2).all(|w| w[0] < w[1]);
        if t.is_empty() || !increasing || t[0] <= 0.0 || t.last() != Some(&1.0) || t.iter().any(|v| !v.is_finite()) {
            return Err(SceneProblem::invalid(
                "stages.targets",
                "the targets must increase strictly in (0, 1] and end at 1 (fractions of the total growth)",
            ));
        }
    }
    Ok(())
}
