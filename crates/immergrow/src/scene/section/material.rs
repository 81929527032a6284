//! `[material]`: the elastic law. Its typed section with the defaults, the keys as written,
//! the conversion and the checks of its values, side by side: a key of `[material]` or a
//! new law is added here (and in docs/scenes.md).

use crate::scene::convert::{only, positive, required};
use crate::scene::locate::SceneProblem;
use crate::scene::Scene;
use immergrow_material::EnergyConvention;
use serde::{Deserialize, Serialize};

/// The elastic law, selected by the key `model`. Moduli in the stress unit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum MaterialModel {
    /// Compressible Neo-Hookean (docs/model.md (M6)).
    NeoHookean {
        /// Lamé's first parameter λ ≥ 0. Default 10.
        lambda: f64,
        /// Shear modulus μ > 0. Default 1.
        mu: f64,
    },
    /// μ/2 (Ī₁ − 3) + κ U(J), for κ/μ up to 10⁴.
    NearlyIncompressible {
        /// Shear modulus μ > 0. Default 1.
        mu: f64,
        /// Bulk modulus κ > 0. Required.
        kappa: f64,
    },
}

impl Default for MaterialModel {
    fn default() -> Self {
        MaterialModel::NeoHookean { lambda: 10.0, mu: 1.0 }
    }
}

impl MaterialModel {
    /// The shear modulus μ.
    pub fn mu(&self) -> f64 {
        match *self {
            MaterialModel::NeoHookean { mu, .. } | MaterialModel::NearlyIncompressible { mu, .. } => mu,
        }
    }

    /// λ/μ, the ratio that decides volumetric locking: λ of the Neo-Hookean law, or
    /// λ = κ − 2μ/3 of the nearly incompressible one.
    pub fn lambda_over_mu(&self) -> f64 {
        match *self {
            MaterialModel::NeoHookean { lambda, mu } => lambda / mu,
            MaterialModel::NearlyIncompressible { mu, kappa } => (kappa - 2.0 * mu / 3.0) / mu,
        }
    }
}

/// `[material]`: the elastic law and the energy convention.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Material {
    /// The law and its moduli.
    #[serde(flatten)]
    pub model: MaterialModel,
    /// The energy convention. Default [`EnergyConvention::PerReferenceVolume`].
    pub energy: EnergyConvention,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMaterial {
    pub model: Option<ModelName>,
    pub lambda: Option<f64>,
    pub mu: Option<f64>,
    pub kappa: Option<f64>,
    pub energy: Option<EnergyConvention>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum ModelName {
    NeoHookean,
    NearlyIncompressible,
}

/// The typed `[material]`: the law selected by `model` and its moduli.
pub(crate) fn convert(raw: Option<&RawMaterial>) -> Result<Material, SceneProblem> {
    let Some(raw) = raw else {
        return Ok(Material::default());
    };
    let present = [
        ("lambda", raw.lambda.is_some()),
        ("mu", raw.mu.is_some()),
        ("kappa", raw.kappa.is_some()),
    ];
    let model = match raw.model.unwrap_or(ModelName::NeoHookean) {
        ModelName::NeoHookean => {
            only("material", &present, &["lambda", "mu"], "model `neo_hookean`")?;
            MaterialModel::NeoHookean {
                lambda: raw.lambda.unwrap_or(10.0),
                mu: raw.mu.unwrap_or(1.0),
            }
        }
        ModelName::NearlyIncompressible => {
            only("material", &present, &["mu", "kappa"], "model `nearly_incompressible`")?;
            MaterialModel::NearlyIncompressible {
                mu: raw.mu.unwrap_or(1.0),
                kappa: required("material", "kappa", raw.kappa, "model `nearly_incompressible`")?,
            }
        }
    };
    Ok(Material {
        model,
        energy: raw.energy.unwrap_or_default(),
    })
}

/// Checks `[material]`: the moduli.
pub(crate) fn validate(scene: &Scene) -> Result<(), SceneProblem> {
    match scene.material.model {
        MaterialModel::NeoHookean { lambda, mu } => {
            if !(lambda.is_finite() && lambda >= 0.0) {
                return Err(SceneProblem::invalid("material.lambda", "lambda must be a number ≥ 0").with_value(lambda));
            }
            positive("material.mu", mu, "the shear modulus mu")
        }
        MaterialModel::NearlyIncompressible { mu, kappa } => {
            positive("material.mu", mu, "the shear modulus mu")?;
            positive("material.kappa", kappa, "the bulk modulus kappa")
        }
    }
}
