//! `[growth]`: the growth field. Its typed section with the defaults, the keys as written,
//! the conversion and the checks of its values, side by side: a key of `[growth]` is added
//! here (and in docs/scenes.md).

use crate::scene::convert::{expression, nonzero3, not_applicable, required};
use crate::scene::expr::Expr;
use crate::scene::locate::SceneProblem;
use crate::scene::Scene;
use serde::{Deserialize, Serialize};

/// The growth evolution law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GrowthLawKind {
    /// ϑ(X, t) given by the expression `theta`; no evolution equation. Default.
    #[default]
    Prescribed,
}

/// The growth tensor, selected by the key `kind`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum GrowthKind {
    /// F_g = ϑ I. Default.
    #[default]
    Isotropic,
    /// F_g = I + (ϑ − 1) d₀⊗d₀ along the unit fibre d₀.
    Fibre {
        /// The fibre direction (normalised by the solver), non-zero. Required.
        fibre: [f64; 3],
    },
}

/// `[growth]`: the growth field.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Growth {
    /// The evolution law. Default [`GrowthLawKind::Prescribed`].
    pub law: GrowthLawKind,
    /// The growth tensor.
    #[serde(flatten)]
    pub kind: GrowthKind,
    /// The growth variable ϑ(X) at the end of loading (dimensionless, > 0), an expression of
    /// x, y, z, r = |X| and t. Default `"1 + 0.3*r"`. See [`Growth::theta_at`] for how t
    /// enters.
    pub theta: Expr,
}

impl Default for Growth {
    fn default() -> Self {
        Self {
            law: GrowthLawKind::Prescribed,
            kind: GrowthKind::Isotropic,
            theta: Expr::parse(DEFAULT_THETA).unwrap_or_else(|_| Expr::constant(1.0)),
        }
    }
}

/// The default growth field: the paper's growing sphere.
pub const DEFAULT_THETA: &str = "1 + 0.3*r";

impl Growth {
    /// ϑ at the reference position `x` and load parameter `t` ∈ [0, 1]. An expression that
    /// does not mention `t` is the final field and is ramped linearly,
    /// ϑ(X, t) = 1 + t (θ(X) − 1) (docs/model.md (M17)); one that mentions `t` is used as written.
    pub fn theta_at(&self, x: [f64; 3], t: f64) -> f64 {
        if self.theta.uses_t() {
            self.theta.eval(x, t)
        } else {
            1.0 + t * (self.theta.eval(x, 1.0) - 1.0)
        }
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawGrowth {
    pub law: Option<GrowthLawKind>,
    pub kind: Option<GrowthKindName>,
    pub theta: Option<String>,
    pub fibre: Option<[f64; 3]>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum GrowthKindName {
    Isotropic,
    Fibre,
}

/// The typed `[growth]`: the law, the growth tensor selected by `kind`, ϑ parsed.
pub(crate) fn convert(raw: Option<&RawGrowth>) -> Result<Growth, SceneProblem> {
    let Some(raw) = raw else {
        return Ok(Growth::default());
    };
    let kind = match raw.kind.unwrap_or(GrowthKindName::Isotropic) {
        GrowthKindName::Isotropic => {
            if raw.fibre.is_some() {
                return Err(not_applicable(
                    "growth",
                    "fibre",
                    "applies to kind = \"fibre\" only".into(),
                ));
            }
            GrowthKind::Isotropic
        }
        GrowthKindName::Fibre => GrowthKind::Fibre {
            fibre: required("growth", "fibre", raw.fibre, "kind `fibre`")?,
        },
    };
    Ok(Growth {
        law: raw.law.unwrap_or_default(),
        kind,
        theta: expression("growth.theta", raw.theta.as_deref().unwrap_or(DEFAULT_THETA))?,
    })
}

/// Checks `[growth]`: the fibre direction (ϑ on the body is checked in `validate.rs`).
pub(crate) fn validate(scene: &Scene) -> Result<(), SceneProblem> {
    match scene.growth.kind {
        GrowthKind::Isotropic => Ok(()),
        GrowthKind::Fibre { fibre } => nonzero3("growth.fibre", fibre, "the fibre direction"),
    }
}
