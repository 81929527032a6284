//! `[quadrature]`: the cut-cell rule. Its typed section with the defaults, the keys as
//! written, the conversion and the checks of its values, side by side: a key of
//! `[quadrature]` is added here (and in docs/scenes.md). Whether the rule has the surface
//! rule a run needs is checked in `validate.rs`.

use crate::scene::build::quadrature_of;
use crate::scene::convert::not_applicable;
use crate::scene::limits::MAX_ORDER;
use crate::scene::locate::SceneProblem;
use crate::scene::Scene;
use serde::{Deserialize, Serialize};

/// `[quadrature]`: the cut-cell rule, selected by the key `method`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum Quadrature {
    /// Saye's high-order rule with `order` Gauss points per 1D segment. The default, order 4.
    Saye {
        /// Points per segment ≥ 1.
        order: usize,
    },
    /// The finite cell method's bisection to `depth` levels (default 3), `order` points per
    /// axis on each leaf.
    Octree {
        /// Levels of bisection, ≤ 12.
        depth: usize,
        /// Gauss points per axis on each leaf ≥ 1.
        order: usize,
    },
    /// Tensor Gauss with the outside points dropped; no surface rule.
    Indicator {
        /// Gauss points per axis ≥ 1.
        order: usize,
    },
}

impl Default for Quadrature {
    /// Saye's rule at the order of the default scene (Q1, no surface terms): 2.
    fn default() -> Self {
        Quadrature::Saye {
            order: Self::default_order(1, false),
        }
    }
}

impl Quadrature {
    /// The order a scene gets when it does not write `order`: degree + 1 Gauss points per
    /// segment, the interior rule's, and one more when the scene has surface terms (an
    /// embedded condition or contact). Measured on the growing sphere (one load step,
    /// `examples/scenes`): the volume terms gain nothing beyond degree + 1 (Q1 n = 16:
    /// relative L² 1.533e-3 at q = 2, 1.553e-3 at 3 and 4; Q2 n = 8: 4.75e-4 at q = 2, 2.49e-4
    /// at 3, 2.51e-4 at 4; Q3 n = 6: 4.91e-5 at 3, 4.86e-5 at 4 and 5) while each order costs
    /// 15–25 % of the run; surface terms need the discrete divergence theorem of the volume
    /// and surface rules (Nitsche's patch test 1.5e-6 at q = 2, 5e-9 at 3 for Q1; the contact
    /// force of the contact benchmark 0.5 % off at q = 2, within 0.1 % from q = 3 on).
    pub fn default_order(degree: usize, surface: bool) -> usize {
        degree + 1 + usize::from(surface)
    }
    /// The octree depth used when `depth` is not given.
    pub const DEFAULT_DEPTH: usize = 3;

    /// The name written as `method = "..."`.
    pub fn name(&self) -> &'static str {
        match self {
            Quadrature::Saye { .. } => "saye",
            Quadrature::Octree { .. } => "octree",
            Quadrature::Indicator { .. } => "indicator",
        }
    }

    /// Gauss points per segment or axis.
    pub fn order(&self) -> usize {
        match *self {
            Quadrature::Saye { order } | Quadrature::Octree { order, .. } | Quadrature::Indicator { order } => order,
        }
    }

    /// Whether the rule has a surface rule (all but the indicator).
    pub fn has_surface_rule(&self) -> bool {
        !matches!(self, Quadrature::Indicator { .. })
    }

    /// The rule named `method` (`saye`, `octree`, `indicator`) with `order` and, for the
    /// octree, `depth` (default [`Quadrature::DEFAULT_DEPTH`]); `None` for an unknown name.
    pub fn from_parts(method: &str, order: usize, depth: Option<usize>) -> Option<Self> {
        match method {
            "saye" => Some(Quadrature::Saye { order }),
            "octree" => Some(Quadrature::Octree {
                depth: depth.unwrap_or(Self::DEFAULT_DEPTH),
                order,
            }),
            "indicator" => Some(Quadrature::Indicator { order }),
            _ => None,
        }
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawQuadrature {
    pub method: Option<QuadratureName>,
    pub order: Option<usize>,
    pub depth: Option<usize>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum QuadratureName {
    Saye,
    Octree,
    Indicator,
}

/// The rule of `[quadrature]`, with `default_order` where `order` is not written.
pub(crate) fn convert(raw: Option<&RawQuadrature>, default_order: usize) -> Result<Quadrature, SceneProblem> {
    let Some(raw) = raw else {
        return Ok(Quadrature::Saye { order: default_order });
    };
    let method = raw.method.unwrap_or(QuadratureName::Saye);
    let order = raw.order.unwrap_or(default_order);
    if raw.depth.is_some() && method != QuadratureName::Octree {
        return Err(not_applicable(
            "quadrature",
            "depth",
            "applies to method = \"octree\" only".into(),
        ));
    }
    Ok(match method {
        QuadratureName::Saye => Quadrature::Saye { order },
        QuadratureName::Octree => Quadrature::Octree {
            depth: raw.depth.unwrap_or(Quadrature::DEFAULT_DEPTH),
            order,
        },
        QuadratureName::Indicator => Quadrature::Indicator { order },
    })
}

/// Checks `[quadrature]`: the order, and that the rule can be built.
pub(crate) fn validate(scene: &Scene) -> Result<(), SceneProblem> {
    let order = scene.quadrature.order();
    if order == 0 {
        return Err(SceneProblem::invalid("quadrature.order", "the order must be at least 1").with_value(0usize));
    }
    if order > MAX_ORDER {
        return Err(SceneProblem::invalid(
            "quadrature.order",
            format!("the order must be at most {MAX_ORDER} Gauss points (see the limits of scene files)"),
        )
        .with_value(order));
    }
    quadrature_of(&scene.quadrature).map(|_| ())
}
