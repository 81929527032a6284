//! `[stabilization]`: small cut cells. Its typed section with the defaults, the keys as
//! written, the conversion and the checks of its values, side by side: a key of
//! `[stabilization]` is added here (and in docs/scenes.md).

use crate::scene::convert::{only, positive};
use crate::scene::locate::SceneProblem;
use crate::scene::Scene;
use serde::{Deserialize, Serialize};

/// `[stabilization]`: the treatment of basis functions with tiny support in cut cells,
/// selected by the key `method`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum Stabilization {
    /// Ghost penalty on the faces of cut cells with dimensionless factor `gamma` > 0.
    /// The default, γ = 0.1.
    GhostPenalty {
        /// Dimensionless penalty factor.
        gamma: f64,
    },
    /// The finite cell α-method: the fictitious part of active cells with stiffness α,
    /// 0 < α < 1 (dimensionless, relative to the material). Default α = 1e-6.
    Alpha {
        /// Relative stiffness of the fictitious domain.
        alpha: f64,
    },
    /// No stabilisation.
    None,
}

impl Default for Stabilization {
    fn default() -> Self {
        Stabilization::GhostPenalty {
            gamma: immergrow_solver::GhostPenalty::DEFAULT_GAMMA,
        }
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawStabilization {
    pub method: Option<StabilizationName>,
    pub gamma: Option<f64>,
    pub alpha: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum StabilizationName {
    GhostPenalty,
    Alpha,
    None,
}

/// The typed `[stabilization]`: the method selected by `method` and its factor.
pub(crate) fn convert(raw: Option<&RawStabilization>) -> Result<Stabilization, SceneProblem> {
    let Some(raw) = raw else {
        return Ok(Stabilization::default());
    };
    let present = [("gamma", raw.gamma.is_some()), ("alpha", raw.alpha.is_some())];
    Ok(match raw.method.unwrap_or(StabilizationName::GhostPenalty) {
        StabilizationName::GhostPenalty => {
            only("stabilization", &present, &["gamma"], "method `ghost_penalty`")?;
            Stabilization::GhostPenalty {
                gamma: raw.gamma.unwrap_or(0.1),
            }
        }
        StabilizationName::Alpha => {
            only("stabilization", &present, &["alpha"], "method `alpha`")?;
            Stabilization::Alpha {
                alpha: raw.alpha.unwrap_or(1e-6),
            }
        }
        StabilizationName::None => {
            only("stabilization", &present, &[], "method `none`")?;
            Stabilization::None
        }
    })
}

/// Checks `[stabilization]`: the factor.
pub(crate) fn validate(scene: &Scene) -> Result<(), SceneProblem> {
    match scene.stabilization {
        Stabilization::GhostPenalty { gamma } => {
            positive("stabilization.gamma", gamma, "the ghost-penalty factor gamma")
        }
        Stabilization::Alpha { alpha } => {
            if alpha.is_finite() && alpha > 0.0 && alpha < 1.0 {
                Ok(())
            } else {
                Err(
                    SceneProblem::invalid("stabilization.alpha", "alpha must lie strictly between 0 and 1")
                        .with_value(alpha),
                )
            }
        }
        Stabilization::None => Ok(()),
    }
}
