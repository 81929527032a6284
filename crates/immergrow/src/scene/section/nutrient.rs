//! `[nutrient]`: a quasi-static nutrient field on the body, solved at every step on the
//! current configuration (docs/model.md (M64)–(M65)) and read by `[growth] law =
//! "nutrient_driven"`. Its typed section with the defaults, the keys as written, the
//! conversion and the checks of its values, side by side: a key of `[nutrient]` is added
//! here (and in docs/scenes.md).

use crate::scene::convert::{not_applicable, positive, required};
use crate::scene::locate::SceneProblem;
use crate::scene::Scene;
use immergrow_solver::{DirichletMethod, NutrientSupply, Uptake};
use serde::{Deserialize, Serialize, Serializer};

/// `[nutrient]`: d Δₓc = r(c) in the body, c = c∞ or an exchange on its surface.
#[derive(Debug, Clone, PartialEq)]
pub struct Nutrient {
    /// d > 0 (length²/time). Required.
    pub diffusivity: f64,
    /// `uptake = "linear"` with `rate` β ≥ 0 (1/time), or `"michaelis_menten"` with
    /// `max_rate` r_max > 0 (concentration/time) and `half_saturation` K > 0
    /// (concentration). Default linear; its parameters are required.
    pub uptake: Uptake,
    /// `surface_value` c∞ (concentration), or `exchange` κ ≥ 0 (length/time) with
    /// `far_value` c_far: one of the two is required.
    pub supply: NutrientSupply,
    /// c_nec ≥ 0 (concentration): below it a point is necrotic (no growth, reported per cell
    /// and as a volume). Default 0.
    pub necrotic_threshold: f64,
    /// How c = c∞ is imposed: Nitsche (default) or penalty (surface_value only).
    pub method: DirichletMethod,
    /// Dimensionless penalty β̂ > 0 of that condition (β̂ d/h_min). Default 100.
    pub penalty: f64,
    /// Iterate nutrient and mechanics within a step until c changes by less than
    /// `tolerance` (max |Δc| / max |c|); `false`: one nutrient solve per step, at the last
    /// converged configuration. Default true.
    pub iterate: bool,
    /// The staggered tolerance, > 0. Default 1e-6.
    pub tolerance: f64,
    /// Nutrient updates per step at most, ≥ 1. Default 20.
    pub max_iterations: usize,
}

impl Nutrient {
    /// The concentration growth is measured against: c∞, or c_far for an exchange.
    pub fn reference_concentration(&self) -> f64 {
        match self.supply {
            NutrientSupply::SurfaceValue { value } => value,
            NutrientSupply::Exchange { far_value, .. } => far_value,
        }
    }
}

impl Serialize for Nutrient {
    /// The keys as a scene writes them (those of the chosen uptake and supply only).
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Written {
            diffusivity: f64,
            uptake: &'static str,
            #[serde(skip_serializing_if = "Option::is_none")]
            rate: Option<f64>,
            #[serde(skip_serializing_if = "Option::is_none")]
            max_rate: Option<f64>,
            #[serde(skip_serializing_if = "Option::is_none")]
            half_saturation: Option<f64>,
            #[serde(skip_serializing_if = "Option::is_none")]
            surface_value: Option<f64>,
            #[serde(skip_serializing_if = "Option::is_none")]
            exchange: Option<f64>,
            #[serde(skip_serializing_if = "Option::is_none")]
            far_value: Option<f64>,
            necrotic_threshold: f64,
            #[serde(skip_serializing_if = "Option::is_none")]
            method: Option<DirichletMethod>,
            #[serde(skip_serializing_if = "Option::is_none")]
            penalty: Option<f64>,
            iterate: bool,
            tolerance: f64,
            max_iterations: usize,
        }
        let (uptake, rate, max_rate, half_saturation) = match self.uptake {
            Uptake::Linear { rate } => ("linear", Some(rate), None, None),
            Uptake::MichaelisMenten {
                max_rate,
                half_saturation,
            } => ("michaelis_menten", None, Some(max_rate), Some(half_saturation)),
        };
        let (surface_value, exchange, far_value) = match self.supply {
            NutrientSupply::SurfaceValue { value } => (Some(value), None, None),
            NutrientSupply::Exchange { coefficient, far_value } => (None, Some(coefficient), Some(far_value)),
        };
        let dirichlet = surface_value.is_some();
        Written {
            diffusivity: self.diffusivity,
            uptake,
            rate,
            max_rate,
            half_saturation,
            surface_value,
            exchange,
            far_value,
            necrotic_threshold: self.necrotic_threshold,
            method: dirichlet.then_some(self.method),
            penalty: dirichlet.then_some(self.penalty),
            iterate: self.iterate,
            tolerance: self.tolerance,
            max_iterations: self.max_iterations,
        }
        .serialize(serializer)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum UptakeName {
    Linear,
    MichaelisMenten,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawNutrient {
    pub diffusivity: Option<f64>,
    pub uptake: Option<UptakeName>,
    pub rate: Option<f64>,
    pub max_rate: Option<f64>,
    pub half_saturation: Option<f64>,
    pub surface_value: Option<f64>,
    pub exchange: Option<f64>,
    pub far_value: Option<f64>,
    pub necrotic_threshold: Option<f64>,
    pub method: Option<DirichletMethod>,
    pub penalty: Option<f64>,
    pub iterate: Option<bool>,
    pub tolerance: Option<f64>,
    pub max_iterations: Option<usize>,
}

/// The typed `[nutrient]` (none without the table): the uptake and the supply chosen by
/// their keys, the keys of the other variants rejected.
pub(crate) fn convert(raw: Option<&RawNutrient>) -> Result<Option<Nutrient>, SceneProblem> {
    let Some(raw) = raw else { return Ok(None) };
    let reject = |key: &str, applies: &str| Err(not_applicable("nutrient", key, format!("applies to {applies}")));
    let uptake = match raw.uptake.unwrap_or(UptakeName::Linear) {
        UptakeName::Linear => {
            if raw.max_rate.is_some() {
                return reject("max_rate", "uptake = \"michaelis_menten\" only");
            }
            if raw.half_saturation.is_some() {
                return reject("half_saturation", "uptake = \"michaelis_menten\" only");
            }
            Uptake::Linear {
                rate: required("nutrient", "rate", raw.rate, "uptake `linear`")?,
            }
        }
        UptakeName::MichaelisMenten => {
            if raw.rate.is_some() {
                return reject("rate", "uptake = \"linear\" only");
            }
            let context = "uptake `michaelis_menten`";
            Uptake::MichaelisMenten {
                max_rate: required("nutrient", "max_rate", raw.max_rate, context)?,
                half_saturation: required("nutrient", "half_saturation", raw.half_saturation, context)?,
            }
        }
    };
    let supply = match (raw.surface_value, raw.exchange) {
        (Some(_), Some(_)) => return reject("exchange", "a surface without `surface_value` (choose one of the two)"),
        (Some(value), None) => {
            if raw.far_value.is_some() {
                return reject("far_value", "an `exchange` condition only");
            }
            NutrientSupply::SurfaceValue { value }
        }
        (None, Some(coefficient)) => {
            if raw.method.is_some() || raw.penalty.is_some() {
                let key = if raw.method.is_some() { "method" } else { "penalty" };
                return reject(
                    key,
                    "`surface_value` (the exchange is a Robin condition, without penalty)",
                );
            }
            NutrientSupply::Exchange {
                coefficient,
                far_value: required("nutrient", "far_value", raw.far_value, "an `exchange` condition")?,
            }
        }
        (None, None) => {
            return Err(SceneProblem::new(
                crate::scene::SceneErrorKind::MissingKey,
                "nutrient.surface_value",
                "[nutrient] needs `surface_value` (c on the surface) or `exchange` with `far_value`",
            ))
        }
    };
    if raw.iterate == Some(false) {
        for (key, given) in [
            ("tolerance", raw.tolerance.is_some()),
            ("max_iterations", raw.max_iterations.is_some()),
        ] {
            if given {
                return reject(key, "iterate = true only");
            }
        }
    }
    Ok(Some(Nutrient {
        diffusivity: required("nutrient", "diffusivity", raw.diffusivity, "[nutrient]")?,
        uptake,
        supply,
        necrotic_threshold: raw.necrotic_threshold.unwrap_or(0.0),
        method: raw.method.unwrap_or(DirichletMethod::Nitsche),
        penalty: raw.penalty.unwrap_or(100.0),
        iterate: raw.iterate.unwrap_or(true),
        tolerance: raw.tolerance.unwrap_or(1e-6),
        max_iterations: raw.max_iterations.unwrap_or(20),
    }))
}

/// Checks `[nutrient]`: every number in its range (the law's own checks, keyed here).
pub(crate) fn validate(scene: &Scene) -> Result<(), SceneProblem> {
    let Some(n) = &scene.nutrient else { return Ok(()) };
    positive("nutrient.diffusivity", n.diffusivity, "the diffusivity")?;
    match n.uptake {
        Uptake::Linear { rate } => {
            if !(rate.is_finite() && rate >= 0.0) {
                return Err(
                    SceneProblem::invalid("nutrient.rate", "the uptake rate must be a number ≥ 0").with_value(rate),
                );
            }
        }
        Uptake::MichaelisMenten {
            max_rate,
            half_saturation,
        } => {
            positive("nutrient.max_rate", max_rate, "the maximal uptake rate")?;
            positive(
                "nutrient.half_saturation",
                half_saturation,
                "the half-saturation concentration",
            )?;
        }
    }
    match n.supply {
        NutrientSupply::SurfaceValue { value } => {
            if !value.is_finite() || value < 0.0 {
                return Err(SceneProblem::invalid(
                    "nutrient.surface_value",
                    "the surface concentration must be a number ≥ 0",
                )
                .with_value(value));
            }
            positive("nutrient.penalty", n.penalty, "the penalty")?;
        }
        NutrientSupply::Exchange { coefficient, far_value } => {
            if !(coefficient.is_finite() && coefficient >= 0.0) {
                return Err(SceneProblem::invalid(
                    "nutrient.exchange",
                    "the exchange coefficient must be a number ≥ 0",
                )
                .with_value(coefficient));
            }
            if !far_value.is_finite() || far_value < 0.0 {
                return Err(SceneProblem::invalid(
                    "nutrient.far_value",
                    "the far-field concentration must be a number ≥ 0",
                )
                .with_value(far_value));
            }
        }
    }
    if !(n.necrotic_threshold.is_finite() && n.necrotic_threshold >= 0.0) {
        return Err(SceneProblem::invalid(
            "nutrient.necrotic_threshold",
            "the necrotic threshold must be a concentration ≥ 0",
        )
        .with_value(n.necrotic_threshold));
    }
    positive("nutrient.tolerance", n.tolerance, "the staggered tolerance")?;
    if n.max_iterations == 0 {
        return Err(SceneProblem::invalid("nutrient.max_iterations", "at least 1 update is needed").with_value(0usize));
    }
    Ok(())
}
