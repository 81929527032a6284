//! `[growth]`: the growth field. Its typed section with the defaults, the keys as written,
//! the conversion and the checks of its values, side by side: a key of `[growth]` is added
//! here (and in docs/scenes.md).

use crate::scene::convert::{expression, nonzero3, not_applicable, positive, required};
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
    /// ϑ̇ = k(ϑ) ⟨tr Mₑ − p_crit⟩, Mₑ the elastic Mandel stress (docs/model.md (M13), (M14)):
    /// growth where the material is less compressed than p_crit (a negative p_crit lets a
    /// free body grow and stops growth where compression reaches |p_crit|).
    StressDriven,
    /// ϑ̇ = k(ϑ) ⟨λₑ − λ_crit⟩, λₑ the elastic stretch along the fibre (kind = "fibre").
    StrainDriven,
    /// ϑ̇ = k(ϑ) ⟨c/c∞ − c_crit⟩ with the concentration c of `[nutrient]` (docs/model.md
    /// (M62)), no growth where c is below the necrotic threshold.
    NutrientDriven,
}

impl GrowthLawKind {
    /// Whether ϑ evolves by an equation (and is stored at the quadrature points).
    pub fn is_evolving(self) -> bool {
        !matches!(self, GrowthLawKind::Prescribed)
    }

    /// The name written as `law = "..."`.
    pub fn name(self) -> &'static str {
        match self {
            GrowthLawKind::Prescribed => "prescribed",
            GrowthLawKind::StressDriven => "stress_driven",
            GrowthLawKind::StrainDriven => "strain_driven",
            GrowthLawKind::NutrientDriven => "nutrient_driven",
        }
    }
}

/// The parameters of an evolving law: the rate k(ϑ) = k₀ ((ϑ_max − ϑ)/(ϑ_max − 1))^γ
/// (docs/model.md (M13)), the threshold of its stimulus and the initial ϑ.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evolution {
    /// k₀ > 0, the growth rate at ϑ = 1 per unit stimulus and unit time (1/(stress·time) for
    /// `stress_driven`, 1/time for `strain_driven`). Required.
    pub k0: f64,
    /// ϑ_max > 1, where growth saturates. Required.
    pub theta_max: f64,
    /// γ > 0, the exponent of the saturation. Default 2.
    pub gamma: f64,
    /// p_crit (stress), finite: the `stress_driven` threshold of tr Mₑ. Required there.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p_crit: Option<f64>,
    /// λ_crit > 0: the `strain_driven` threshold of the elastic fibre stretch. Required
    /// there.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lambda_crit: Option<f64>,
    /// c_crit ∈ [0, 1): the `nutrient_driven` threshold of c/c∞. Default 0 there.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub c_crit: Option<f64>,
    /// ϑ at t = 0, an expression of x, y, z and r (not t), in (0, ϑ_max) on the body.
    /// Default `"1"`.
    pub theta0: Expr,
}

/// The default γ of an evolving law.
pub const DEFAULT_GAMMA: f64 = 2.0;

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
#[derive(Debug, Clone, PartialEq)]
pub struct Growth {
    /// The evolution law. Default [`GrowthLawKind::Prescribed`].
    pub law: GrowthLawKind,
    /// The growth tensor.
    pub kind: GrowthKind,
    /// The growth variable ϑ(X) at the end of loading (dimensionless, > 0), an expression of
    /// x, y, z, r = |X| and t, for prescribed growth. Default `"1 + 0.3*r"`. See
    /// [`Growth::theta_at`] for how t enters.
    pub theta: Expr,
    /// The parameters of an evolving law (`None` for prescribed growth).
    pub evolution: Option<Evolution>,
}

impl Serialize for Growth {
    /// Writes `theta` for prescribed growth and the law's parameters for an evolving one
    /// (the reader rejects the other).
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Written<'a> {
            law: GrowthLawKind,
            #[serde(flatten)]
            kind: &'a GrowthKind,
            #[serde(skip_serializing_if = "Option::is_none")]
            theta: Option<&'a Expr>,
            #[serde(flatten, skip_serializing_if = "Option::is_none")]
            evolution: Option<&'a Evolution>,
        }
        Written {
            law: self.law,
            kind: &self.kind,
            theta: self.evolution.is_none().then_some(&self.theta),
            evolution: self.evolution.as_ref(),
        }
        .serialize(serializer)
    }
}

impl Default for Growth {
    fn default() -> Self {
        Self {
            law: GrowthLawKind::Prescribed,
            kind: GrowthKind::Isotropic,
            theta: Expr::parse(DEFAULT_THETA).unwrap_or_else(|_| Expr::constant(1.0)),
            evolution: None,
        }
    }
}

/// The default growth field: the paper's growing sphere.
pub const DEFAULT_THETA: &str = "1 + 0.3*r";

impl Growth {
    /// Whether the growth tensor is isotropic, J_g = ϑ³ (along a fibre J_g = ϑ).
    pub fn is_isotropic(&self) -> bool {
        self.kind == GrowthKind::Isotropic
    }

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
    pub k0: Option<f64>,
    pub theta_max: Option<f64>,
    pub gamma: Option<f64>,
    pub p_crit: Option<f64>,
    pub lambda_crit: Option<f64>,
    pub c_crit: Option<f64>,
    pub theta0: Option<String>,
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
    let law = raw.law.unwrap_or_default();
    let evolution = evolution(raw, law)?;
    if evolution.is_some() && raw.theta.is_some() {
        return Err(not_applicable(
            "growth",
            "theta",
            format!(
                "applies to law = \"prescribed\"; an evolving law starts from `theta0` (law = \"{}\")",
                law.name()
            ),
        ));
    }
    Ok(Growth {
        law,
        kind,
        theta: expression("growth.theta", raw.theta.as_deref().unwrap_or(DEFAULT_THETA))?,
        evolution,
    })
}

/// The parameters of an evolving law; for prescribed growth, none may be written.
fn evolution(raw: &RawGrowth, law: GrowthLawKind) -> Result<Option<Evolution>, SceneProblem> {
    let written = [
        ("k0", raw.k0.is_some()),
        ("theta_max", raw.theta_max.is_some()),
        ("gamma", raw.gamma.is_some()),
        ("p_crit", raw.p_crit.is_some()),
        ("lambda_crit", raw.lambda_crit.is_some()),
        ("c_crit", raw.c_crit.is_some()),
        ("theta0", raw.theta0.is_some()),
    ];
    let reject = |key: &str, applies: &str| {
        Err(not_applicable(
            "growth",
            key,
            format!("applies to {applies}, not to law = \"{}\"", law.name()),
        ))
    };
    if !law.is_evolving() {
        return match written.iter().find(|(_, w)| *w) {
            Some((key, _)) => reject(
                key,
                "an evolving law (law = \"stress_driven\", \"strain_driven\" or \"nutrient_driven\")",
            ),
            None => Ok(None),
        };
    }
    if law != GrowthLawKind::StressDriven && raw.p_crit.is_some() {
        return reject("p_crit", "law = \"stress_driven\"");
    }
    if law != GrowthLawKind::StrainDriven && raw.lambda_crit.is_some() {
        return reject("lambda_crit", "law = \"strain_driven\"");
    }
    if law != GrowthLawKind::NutrientDriven && raw.c_crit.is_some() {
        return reject("c_crit", "law = \"nutrient_driven\"");
    }
    let context = format!("law `{}`", law.name());
    Ok(Some(Evolution {
        k0: required("growth", "k0", raw.k0, &context)?,
        theta_max: required("growth", "theta_max", raw.theta_max, &context)?,
        gamma: raw.gamma.unwrap_or(DEFAULT_GAMMA),
        p_crit: match law {
            GrowthLawKind::StressDriven => Some(required("growth", "p_crit", raw.p_crit, &context)?),
            _ => None,
        },
        lambda_crit: match law {
            GrowthLawKind::StrainDriven => Some(required("growth", "lambda_crit", raw.lambda_crit, &context)?),
            _ => None,
        },
        c_crit: match law {
            GrowthLawKind::NutrientDriven => Some(raw.c_crit.unwrap_or(0.0)),
            _ => None,
        },
        theta0: expression("growth.theta0", raw.theta0.as_deref().unwrap_or("1"))?,
    }))
}

/// Checks `[growth]`: the fibre direction, an evolving law's parameters (ϑ on the body is
/// checked in `validate.rs`).
pub(crate) fn validate(scene: &Scene) -> Result<(), SceneProblem> {
    if let GrowthKind::Fibre { fibre } = scene.growth.kind {
        nonzero3("growth.fibre", fibre, "the fibre direction")?;
    }
    let Some(e) = &scene.growth.evolution else {
        return Ok(());
    };
    positive("growth.k0", e.k0, "the growth rate k0")?;
    if !(e.theta_max.is_finite() && e.theta_max > 1.0) {
        return Err(
            SceneProblem::invalid("growth.theta_max", "theta_max must be a number above 1").with_value(e.theta_max),
        );
    }
    positive("growth.gamma", e.gamma, "the exponent gamma")?;
    if let Some(p) = e.p_crit.filter(|p| !p.is_finite()) {
        return Err(SceneProblem::invalid("growth.p_crit", "p_crit must be a finite stress").with_value(p));
    }
    if let Some(l) = e.lambda_crit {
        positive("growth.lambda_crit", l, "the critical stretch lambda_crit")?;
    }
    if let Some(c) = e.c_crit.filter(|c| !(c.is_finite() && (0.0..1.0).contains(c))) {
        return Err(SceneProblem::invalid(
            "growth.c_crit",
            "c_crit is a fraction of the reference concentration: it must lie in [0, 1)",
        )
        .with_value(c));
    }
    if scene.growth.law == GrowthLawKind::StrainDriven && scene.growth.kind == GrowthKind::Isotropic {
        return Err(SceneProblem::invalid(
            "growth.law",
            "law = \"strain_driven\" grows along a fibre: it needs kind = \"fibre\" with `fibre`",
        ));
    }
    if e.theta0.uses_t() {
        return Err(SceneProblem::invalid(
            "growth.theta0",
            "theta0 is the state at t = 0: it cannot use t",
        ));
    }
    Ok(())
}
