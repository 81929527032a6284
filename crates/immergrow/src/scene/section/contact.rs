//! `[contact]` and `[[contact.obstacles]]`: frictionless contact with rigid obstacles. Its
//! typed section with the defaults, the keys as written, the conversion and the checks of
//! its values, side by side: a key of `[contact]` is added here (and in docs/scenes.md). The
//! obstacles are shapes of `geometry.rs`; they are built in `build.rs`.

use super::geometry::{convert_shape, validate_shape, RawShape, Shape};
use crate::scene::convert::{not_applicable, positive};
use crate::scene::error::SceneErrorKind;
use crate::scene::locate::{element, SceneProblem};
use crate::scene::Scene;
use immergrow_contact::ContactMethod;
use serde::{Deserialize, Serialize, Serializer};

/// `[contact]`: frictionless contact of the body's surface with rigid obstacles
/// (`[[contact.obstacles]]`, each a shape with the keys of `[geometry]`; the obstacle is the
/// inside of the shape).
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// Penalty or augmented Lagrangian. Default [`ContactMethod::Penalty`].
    pub method: ContactMethod,
    /// Dimensionless penalty β̂ > 0; the law's penalty is β = β̂ μ / h_min (stress/length).
    /// Default 100.
    pub penalty: f64,
    /// Penetration tolerance (length) > 0 of the augmented Lagrangian. Default 1e-4.
    pub tolerance: f64,
    /// Uzawa updates per load step at most, ≥ 1 (augmented Lagrangian). Default 20.
    pub max_updates: usize,
    /// The obstacles, at least one.
    pub obstacles: Vec<Shape>,
}

impl Serialize for Contact {
    /// Writes `tolerance` and `max_updates` only with the augmented Lagrangian (the reader
    /// rejects them otherwise).
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Written<'a> {
            method: ContactMethod,
            penalty: f64,
            #[serde(skip_serializing_if = "Option::is_none")]
            tolerance: Option<f64>,
            #[serde(skip_serializing_if = "Option::is_none")]
            max_updates: Option<usize>,
            obstacles: &'a [Shape],
        }
        let al = self.method == ContactMethod::AugmentedLagrangian;
        Written {
            method: self.method,
            penalty: self.penalty,
            tolerance: al.then_some(self.tolerance),
            max_updates: al.then_some(self.max_updates),
            obstacles: &self.obstacles,
        }
        .serialize(serializer)
    }
}

impl Contact {
    /// The scene name of the method.
    pub fn method_name(&self) -> &'static str {
        match self.method {
            ContactMethod::Penalty => "penalty",
            ContactMethod::AugmentedLagrangian => "augmented_lagrangian",
        }
    }
}

impl Default for Contact {
    fn default() -> Self {
        Self {
            method: ContactMethod::Penalty,
            penalty: immergrow_contact::DEFAULT_PENALTY_SCALE,
            tolerance: 1e-4,
            max_updates: 20,
            obstacles: Vec::new(),
        }
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawContact {
    pub method: Option<ContactMethod>,
    pub penalty: Option<f64>,
    pub tolerance: Option<f64>,
    pub max_updates: Option<usize>,
    pub obstacles: Option<Vec<RawShape>>,
}

/// The typed `[contact]` (none without the table): the method, its keys, the obstacles.
pub(crate) fn convert(raw: Option<&RawContact>) -> Result<Option<Contact>, SceneProblem> {
    let Some(raw) = raw else { return Ok(None) };
    let d = Contact::default();
    let method = raw.method.unwrap_or(d.method);
    if method == ContactMethod::Penalty {
        for (key, given) in [
            ("tolerance", raw.tolerance.is_some()),
            ("max_updates", raw.max_updates.is_some()),
        ] {
            if given {
                return Err(not_applicable(
                    "contact",
                    key,
                    "applies to method = \"augmented_lagrangian\" only".into(),
                ));
            }
        }
    }
    let key = "contact.obstacles";
    let raw_obstacles = raw.obstacles.as_ref().ok_or_else(|| {
        SceneProblem::new(
            SceneErrorKind::MissingKey,
            key,
            "[contact] needs at least one [[contact.obstacles]] table",
        )
    })?;
    let obstacles = raw_obstacles
        .iter()
        .enumerate()
        .map(|(i, o)| convert_shape(o, &element(key, i), false))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Some(Contact {
        method,
        penalty: raw.penalty.unwrap_or(d.penalty),
        tolerance: raw.tolerance.unwrap_or(d.tolerance),
        max_updates: raw.max_updates.unwrap_or(d.max_updates),
        obstacles,
    }))
}

/// Checks `[contact]`: the penalty, the tolerance, the updates and the obstacles' numbers
/// (the quadrature's surface rule is checked in `validate.rs`).
pub(crate) fn validate(scene: &Scene) -> Result<(), SceneProblem> {
    let Some(c) = &scene.contact else { return Ok(()) };
    positive("contact.penalty", c.penalty, "the penalty")?;
    positive("contact.tolerance", c.tolerance, "the penetration tolerance")?;
    if c.max_updates == 0 {
        return Err(SceneProblem::invalid("contact.max_updates", "at least 1 update is needed").with_value(0usize));
    }
    if c.obstacles.is_empty() {
        return Err(SceneProblem::invalid(
            "contact.obstacles",
            "at least one obstacle is needed",
        ));
    }
    for (i, o) in c.obstacles.iter().enumerate() {
        validate_shape(o, &element("contact.obstacles", i))?;
    }
    Ok(())
}
