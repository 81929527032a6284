//! From text to a typed [`Scene`]: TOML parsing, deserialization into the raw structs with
//! errors located by key, then each section's conversion (`section/*.rs`: the per-variant
//! key checks, defaults and expression parsing), and the helpers the sections share for
//! their conversion (keys that do not apply, required keys, expressions) and for the checks
//! of their values (positive numbers, finite vectors, counts in messages).

use super::error::{SceneError, SceneErrorKind};
use super::expr::Expr;
use super::locate::{child, Locator, SceneProblem};
use super::section::boundary::RawBoundary;
use super::section::contact::RawContact;
use super::section::geometry::RawShape;
use super::section::growth::RawGrowth;
use super::section::material::RawMaterial;
use super::section::mesh::RawMesh;
use super::section::nutrient::RawNutrient;
use super::section::output::RawOutput;
use super::section::quadrature::RawQuadrature;
use super::section::solver::RawSolver;
use super::section::stabilization::RawStabilization;
use super::section::stages::RawStages;
use super::section::time::RawTime;
use super::section::{
    boundary, contact, geometry, growth, material, mesh, nutrient, output, quadrature, solver, stabilization, stages,
    time,
};
use super::{Quadrature, Scene};
use serde::Deserialize;
use toml::de::DeTable;

/// The scene file as written: serde structs with every key optional and unknown keys
/// rejected, one per section (`section/*.rs`). Tables whose keys depend on a selector
/// (`shape`, `model`, `kind`, `method`) hold the union of the keys of all their variants;
/// each section's `convert` then checks which apply and builds the typed section. (serde's
/// internally tagged enums cannot be combined with `deny_unknown_fields` and a sibling key
/// such as `levelset`, and would lose the key spans.)
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawScene {
    pub mesh: Option<RawMesh>,
    pub geometry: Option<RawShape>,
    pub quadrature: Option<RawQuadrature>,
    pub material: Option<RawMaterial>,
    pub growth: Option<RawGrowth>,
    pub boundary: Option<RawBoundary>,
    pub stabilization: Option<RawStabilization>,
    pub solver: Option<RawSolver>,
    pub output: Option<RawOutput>,
    pub contact: Option<RawContact>,
    pub stages: Option<RawStages>,
    pub time: Option<RawTime>,
    pub nutrient: Option<RawNutrient>,
}

/// Parses `text` into the raw scene and the positions of its keys.
pub(crate) fn deserialize(text: &str, name: &str) -> Result<(RawScene, Locator), SceneError> {
    let document = DeTable::parse(text).map_err(|e| {
        let locator = Locator::text_only(text);
        toml_error(&e, name, &locator, SceneErrorKind::Syntax)
    })?;
    let locator = Locator::new(text, document.get_ref());
    let raw = serde::Deserialize::deserialize(toml::de::Deserializer::from(document))
        .map_err(|e| toml_error(&e, name, &locator, SceneErrorKind::WrongType))?;
    Ok((raw, locator))
}

/// serde's words for the expected type in TOML's words.
fn in_toml_words(message: &str) -> String {
    let mut out = message
        .replace("expected a sequence", "expected an array")
        .replace("expected usize", "expected a non-negative integer")
        .replace("expected f64", "expected a number")
        .replace("a boolean", "true or false");
    if let Some(i) = out.find("expected struct Raw") {
        let end = out[i..].find([',', ';']).map_or(out.len(), |e| i + e);
        out.replace_range(i..end, "expected a table");
    }
    out
}

/// A toml error, with the key at its span and a kind read from serde's message.
fn toml_error(e: &toml::de::Error, name: &str, locator: &Locator, default_kind: SceneErrorKind) -> SceneError {
    let message = in_toml_words(&e.message().trim().replace('\n', "; "));
    let kind = if message.starts_with("unknown field") {
        SceneErrorKind::UnknownKey
    } else if message.starts_with("missing field") {
        SceneErrorKind::MissingKey
    } else {
        default_kind
    };
    let span = e.span();
    let key = match (&span, default_kind) {
        (Some(span), SceneErrorKind::WrongType) => locator.path_at(span).unwrap_or_default().to_owned(),
        _ => String::new(),
    };
    let (line, column) = span
        .as_ref()
        .map(|s| locator.position(s.start))
        .map(|(l, c)| (u32::try_from(l).ok(), u32::try_from(c).ok()))
        .unwrap_or_default();
    let value = match kind {
        SceneErrorKind::WrongType => span.as_ref().and_then(|s| locator.excerpt(s)),
        _ => None,
    };
    let message = match kind {
        SceneErrorKind::UnknownKey => format!("{message} (unknown keys are errors)"),
        SceneErrorKind::Syntax => match &span {
            Some(s) if !locator.line_text(s.start).is_empty() => {
                format!("invalid TOML: {message}, in `{}`", locator.line_text(s.start))
            }
            _ => format!("invalid TOML: {message}"),
        },
        _ => message,
    };
    SceneError {
        file: name.to_owned(),
        key,
        value,
        line,
        column,
        kind,
        message,
    }
}

/// The typed scene of a raw one: applies defaults, rejects keys that do not apply to the
/// selected variant, parses expressions and face names.
pub(crate) fn scene(raw: &RawScene) -> Result<Scene, SceneProblem> {
    let mesh = mesh::convert(raw.mesh.as_ref());
    let surface =
        raw.boundary.as_ref().is_some_and(|b| b.surface.is_some()) || raw.contact.is_some() || raw.nutrient.is_some();
    let default_order = Quadrature::default_order(mesh.degree, surface);
    let load_steps_written = raw.solver.as_ref().is_some_and(|s| s.load_steps.is_some());
    let time = time::convert(raw.time.as_ref(), load_steps_written)?;
    let mut solver = solver::convert(raw.solver.as_ref(), raw.boundary.as_ref())?;
    if let Some(t) = time {
        // The time steps are the load steps of Newton's stepping.
        solver.load_steps = t.steps;
    }
    Ok(Scene {
        mesh,
        geometry: geometry::convert(raw.geometry.as_ref())?,
        quadrature: quadrature::convert(raw.quadrature.as_ref(), default_order)?,
        material: material::convert(raw.material.as_ref())?,
        growth: growth::convert(raw.growth.as_ref())?,
        boundary: boundary::convert(raw.boundary.as_ref())?,
        stabilization: stabilization::convert(raw.stabilization.as_ref())?,
        solver,
        output: output::convert(raw.output.as_ref()),
        contact: contact::convert(raw.contact.as_ref())?,
        stages: stages::convert(raw.stages.as_ref())?,
        time,
        nutrient: nutrient::convert(raw.nutrient.as_ref())?,
        origin: Default::default(),
    })
}

/// The error for a key written in a table where it does not apply.
pub(crate) fn not_applicable(table: &str, key: &str, reason: String) -> SceneProblem {
    SceneProblem::new(
        SceneErrorKind::UnknownKey,
        child(table, key),
        format!("`{key}` {reason}"),
    )
    .at_key()
}

/// Rejects every written key of `present` not in `allowed`.
pub(crate) fn only(
    table: &str,
    present: &[(&'static str, bool)],
    allowed: &[&str],
    context: &str,
) -> Result<(), SceneProblem> {
    for (key, given) in present {
        if *given && !allowed.contains(key) {
            let keys = if allowed.is_empty() {
                "none".to_owned()
            } else {
                allowed.join(", ")
            };
            return Err(not_applicable(
                table,
                key,
                format!("does not apply to {context} (its keys: {keys})"),
            ));
        }
    }
    Ok(())
}

/// The value of a key the selected variant needs.
pub(crate) fn required<T: Copy>(table: &str, key: &str, value: Option<T>, context: &str) -> Result<T, SceneProblem> {
    value.ok_or_else(|| {
        SceneProblem::new(
            SceneErrorKind::MissingKey,
            child(table, key),
            format!("{context} needs `{key}`"),
        )
    })
}

/// Parses the expression at `key`; the error points at the offending character.
pub(crate) fn expression(key: &str, text: &str) -> Result<Expr, SceneProblem> {
    Expr::parse(text).map_err(|e| {
        SceneProblem::new(
            SceneErrorKind::Expression,
            key,
            format!("cannot parse the expression: {} (column {})", e.message, e.column),
        )
        .at_column(e.column)
    })
}

/// A positive finite number, or the error naming `what`.
pub(crate) fn positive(key: &str, value: f64, what: &str) -> Result<(), SceneProblem> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(SceneProblem::invalid(key, format!("{what} must be a positive number")).with_value(value))
    }
}

/// Three finite components.
pub(crate) fn finite3(key: &str, v: [f64; 3]) -> Result<(), SceneProblem> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(SceneProblem::invalid(key, "every component must be a finite number").with_value(v))
    }
}

/// Three finite components, not all zero.
pub(crate) fn nonzero3(key: &str, v: [f64; 3], what: &str) -> Result<(), SceneProblem> {
    finite3(key, v)?;
    if v.iter().any(|c| *c != 0.0) {
        Ok(())
    } else {
        Err(SceneProblem::invalid(key, format!("{what} must not be the zero vector")).with_value(v))
    }
}

/// A count as written in messages: exact below a million, else with three digits.
pub(crate) fn count_words(n: u128) -> String {
    if n < 1_000_000 {
        n.to_string()
    } else {
        format!("{:.3e}", n as f64)
    }
}
