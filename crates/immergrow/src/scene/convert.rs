//! From text to a typed [`Scene`]: TOML parsing, deserialization into the raw structs with
//! errors located by key, then the per-variant key checks, defaults and expression parsing.

use super::error::{SceneError, SceneErrorKind};
use super::expr::Expr;
use super::locate::{child, element, Locator, Problem};
use super::raw::*;
use super::{
    Boundary, Contact, Geometry, Growth, GrowthKind, LevelSetMethod, LinearMethod, Material, MaterialModel, Mesh,
    Output, PetscSettings, Quadrature, Scene, Shape, Solver, Stabilization, SurfaceCondition, SurfaceMethod,
    DEFAULT_THETA,
};
use immergrow_mesh::BoxFace;
use std::path::PathBuf;
use toml::de::DeTable;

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
pub(crate) fn scene(raw: &RawScene) -> Result<Scene, Problem> {
    let mesh = mesh(raw.mesh.as_ref());
    let surface = raw.boundary.as_ref().is_some_and(|b| b.surface.is_some()) || raw.contact.is_some();
    let default_order = Quadrature::default_order(mesh.degree, surface);
    Ok(Scene {
        mesh,
        geometry: geometry(raw.geometry.as_ref())?,
        quadrature: quadrature(raw.quadrature.as_ref(), default_order)?,
        material: material(raw.material.as_ref())?,
        growth: growth(raw.growth.as_ref())?,
        boundary: boundary(raw.boundary.as_ref())?,
        stabilization: stabilization(raw.stabilization.as_ref())?,
        solver: solver(raw.solver.as_ref(), raw.boundary.as_ref())?,
        output: output(raw.output.as_ref()),
        contact: contact(raw.contact.as_ref())?,
        stages: stages(raw.stages.as_ref())?,
        origin: Default::default(),
    })
}

/// The error for a key written in a table where it does not apply.
fn not_applicable(table: &str, key: &str, reason: String) -> Problem {
    Problem::new(
        SceneErrorKind::UnknownKey,
        child(table, key),
        format!("`{key}` {reason}"),
    )
    .at_key()
}

/// Rejects every written key of `present` not in `allowed`.
fn only(table: &str, present: &[(&'static str, bool)], allowed: &[&str], context: &str) -> Result<(), Problem> {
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

fn required<T: Copy>(table: &str, key: &str, value: Option<T>, context: &str) -> Result<T, Problem> {
    value.ok_or_else(|| {
        Problem::new(
            SceneErrorKind::MissingKey,
            child(table, key),
            format!("{context} needs `{key}`"),
        )
    })
}

fn mesh(raw: Option<&RawMesh>) -> Mesh {
    let d = Mesh::default();
    let Some(raw) = raw else { return d };
    Mesh {
        min: raw.min.unwrap_or(d.min),
        max: raw.max.unwrap_or(d.max),
        cells: raw.cells.unwrap_or(d.cells),
        degree: raw.degree.unwrap_or(d.degree),
        dilatation: raw.dilatation.unwrap_or(d.dilatation),
    }
}

fn geometry(raw: Option<&RawShape>) -> Result<Geometry, Problem> {
    let d = Geometry::default();
    let Some(raw) = raw else { return Ok(d) };
    let levelset = raw.levelset.unwrap_or(d.levelset);
    if raw.average_order.is_some() && levelset != LevelSetMethod::Average {
        return Err(not_applicable(
            "geometry",
            "average_order",
            "applies to levelset = \"average\" only".into(),
        ));
    }
    if raw.exact_degree.is_some() && levelset != LevelSetMethod::Exact {
        return Err(not_applicable(
            "geometry",
            "exact_degree",
            "applies to levelset = \"exact\" only".into(),
        ));
    }
    Ok(Geometry {
        levelset,
        average_order: raw.average_order.unwrap_or(d.average_order),
        exact_degree: raw.exact_degree.unwrap_or(d.exact_degree),
        shape: shape(raw, "geometry", true)?,
    })
}

fn shape(raw: &RawShape, path: &str, top: bool) -> Result<Shape, Problem> {
    if !top {
        for (key, given) in [
            ("levelset", raw.levelset.is_some()),
            ("average_order", raw.average_order.is_some()),
            ("exact_degree", raw.exact_degree.is_some()),
        ] {
            if given {
                return Err(not_applicable(
                    path,
                    key,
                    "is a key of [geometry] itself, not of a part".into(),
                ));
            }
        }
    }
    let name = match raw.shape {
        Some(name) => name,
        None if top => ShapeName::Sphere,
        None => {
            return Err(Problem::new(
                SceneErrorKind::MissingKey,
                child(path, "shape"),
                "every part needs a `shape`",
            ))
        }
    };
    let present = [
        ("center", raw.center.is_some()),
        ("radius", raw.radius.is_some()),
        ("semi_axes", raw.semi_axes.is_some()),
        ("min", raw.min.is_some()),
        ("max", raw.max.is_some()),
        ("point", raw.point.is_some()),
        ("axis", raw.axis.is_some()),
        ("normal", raw.normal.is_some()),
        ("major_radius", raw.major_radius.is_some()),
        ("minor_radius", raw.minor_radius.is_some()),
        ("parts", raw.parts.is_some()),
        ("path", raw.path.is_some()),
        ("threshold", raw.threshold.is_some()),
    ];
    let allowed: &[&str] = match name {
        ShapeName::Sphere => &["center", "radius"],
        ShapeName::Ellipsoid => &["center", "semi_axes"],
        ShapeName::Box => &["min", "max"],
        ShapeName::Cylinder => &["point", "axis", "radius"],
        ShapeName::Torus => &["center", "axis", "major_radius", "minor_radius"],
        ShapeName::Plane => &["point", "normal"],
        ShapeName::Union | ShapeName::Intersection | ShapeName::Difference => &["parts"],
        ShapeName::Image => &["path", "threshold"],
    };
    let kind = format!(
        "{} `{}`",
        if raw.shape.is_none() {
            "the default shape"
        } else {
            "shape"
        },
        shape_word(name)
    );
    only(path, &present, allowed, &kind)?;
    let origin = [0.0; 3];
    Ok(match name {
        ShapeName::Sphere => Shape::Sphere {
            center: raw.center.unwrap_or(origin),
            radius: raw.radius.unwrap_or(1.0),
        },
        ShapeName::Ellipsoid => Shape::Ellipsoid {
            center: raw.center.unwrap_or(origin),
            semi_axes: required(path, "semi_axes", raw.semi_axes, "an ellipsoid")?,
        },
        ShapeName::Box => Shape::Box {
            min: required(path, "min", raw.min, "a box")?,
            max: required(path, "max", raw.max, "a box")?,
        },
        ShapeName::Cylinder => Shape::Cylinder {
            point: raw.point.unwrap_or(origin),
            axis: required(path, "axis", raw.axis, "a cylinder")?,
            radius: required(path, "radius", raw.radius, "a cylinder")?,
        },
        ShapeName::Torus => Shape::Torus {
            center: raw.center.unwrap_or(origin),
            axis: raw.axis.unwrap_or([0.0, 0.0, 1.0]),
            major_radius: required(path, "major_radius", raw.major_radius, "a torus")?,
            minor_radius: required(path, "minor_radius", raw.minor_radius, "a torus")?,
        },
        ShapeName::Plane => Shape::Plane {
            point: raw.point.unwrap_or(origin),
            normal: required(path, "normal", raw.normal, "a plane")?,
        },
        ShapeName::Union | ShapeName::Intersection | ShapeName::Difference => {
            let key = child(path, "parts");
            let raw_parts = raw.parts.as_ref().ok_or_else(|| {
                Problem::new(
                    SceneErrorKind::MissingKey,
                    key.clone(),
                    format!("a {} needs `parts`", shape_word(name)),
                )
            })?;
            let parts = raw_parts
                .iter()
                .enumerate()
                .map(|(i, p)| shape(p, &element(&key, i), false))
                .collect::<Result<Vec<_>, _>>()?;
            match name {
                ShapeName::Union => Shape::Union { parts },
                ShapeName::Intersection => Shape::Intersection { parts },
                _ => Shape::Difference { parts },
            }
        }
        ShapeName::Image => Shape::Image {
            path: PathBuf::from(raw.path.clone().ok_or_else(|| {
                Problem::new(SceneErrorKind::MissingKey, child(path, "path"), "an image needs `path`")
            })?),
            threshold: required(path, "threshold", raw.threshold, "an image")?,
        },
    })
}

fn shape_word(name: ShapeName) -> &'static str {
    match name {
        ShapeName::Sphere => "sphere",
        ShapeName::Ellipsoid => "ellipsoid",
        ShapeName::Box => "box",
        ShapeName::Cylinder => "cylinder",
        ShapeName::Torus => "torus",
        ShapeName::Plane => "plane",
        ShapeName::Union => "union",
        ShapeName::Intersection => "intersection",
        ShapeName::Difference => "difference",
        ShapeName::Image => "image",
    }
}

/// The rule of `[quadrature]`, with `default_order` where `order` is not written.
fn quadrature(raw: Option<&RawQuadrature>, default_order: usize) -> Result<Quadrature, Problem> {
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

fn material(raw: Option<&RawMaterial>) -> Result<Material, Problem> {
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

/// Parses the expression at `key`; the error points at the offending character.
pub(crate) fn expression(key: &str, text: &str) -> Result<Expr, Problem> {
    Expr::parse(text).map_err(|e| {
        Problem::new(
            SceneErrorKind::Expression,
            key,
            format!("cannot parse the expression: {} (column {})", e.message, e.column),
        )
        .at_column(e.column)
    })
}

fn growth(raw: Option<&RawGrowth>) -> Result<Growth, Problem> {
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

fn faces(key: &str, names: Option<&Vec<String>>) -> Result<Vec<BoxFace>, Problem> {
    let mut faces: Vec<BoxFace> = Vec::new();
    for (i, name) in names.into_iter().flatten().enumerate() {
        let path = element(key, i);
        let face = BoxFace::from_name(name).map_err(|e| Problem::invalid(path.clone(), e.to_string()))?;
        if faces.contains(&face) {
            return Err(Problem::invalid(path, format!("the face {face} is listed twice")));
        }
        faces.push(face);
    }
    Ok(faces)
}

fn boundary(raw: Option<&RawBoundary>) -> Result<Boundary, Problem> {
    let Some(raw) = raw else {
        return Ok(Boundary::default());
    };
    let surface = match &raw.surface {
        None => None,
        Some(s) => {
            let d = SurfaceCondition::default();
            let displacement = match &s.displacement {
                None => d.displacement,
                Some(texts) => {
                    let mut parsed = Vec::with_capacity(3);
                    for (i, text) in texts.iter().enumerate() {
                        parsed.push(expression(&element("boundary.surface.displacement", i), text)?);
                    }
                    let [a, b, c]: [Expr; 3] = parsed.try_into().map_err(|_| {
                        Problem::invalid("boundary.surface.displacement", "three components are needed")
                    })?;
                    [a, b, c]
                }
            };
            Some(SurfaceCondition {
                method: s.method.unwrap_or(d.method),
                displacement,
                penalty: s.penalty.unwrap_or(d.penalty),
            })
        }
    };
    Ok(Boundary {
        symmetry: faces("boundary.symmetry", raw.symmetry.as_ref())?,
        fixed: faces("boundary.fixed", raw.fixed.as_ref())?,
        surface,
    })
}

fn stabilization(raw: Option<&RawStabilization>) -> Result<Stabilization, Problem> {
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

fn petsc(raw: Option<&RawPetsc>) -> PetscSettings {
    let d = PetscSettings::default();
    let Some(raw) = raw else { return d };
    PetscSettings {
        preconditioner: raw.preconditioner.unwrap_or(d.preconditioner),
        rtol: raw.rtol.unwrap_or(d.rtol),
        max_iterations: raw.max_iterations.unwrap_or(d.max_iterations),
        reuse_factor: raw.reuse_factor.unwrap_or(d.reuse_factor),
        options: raw
            .options
            .as_ref()
            .map(|o| o.iter().map(|(k, v)| (k.clone(), v.text())).collect())
            .unwrap_or_default(),
    }
}

/// Whether `[boundary.surface]` imposes its displacement by Nitsche's method (its default),
/// which makes the tangent unsymmetric.
fn nitsche(boundary: Option<&RawBoundary>) -> bool {
    boundary
        .and_then(|b| b.surface.as_ref())
        .is_some_and(|s| s.method.unwrap_or_default() == SurfaceMethod::Nitsche)
}

/// The solver settings; `reuse_factor`, `factor_precision` and `[solver.petsc]` are errors
/// when written for a linear solver that does not use them.
fn solver(raw: Option<&RawSolver>, boundary: Option<&RawBoundary>) -> Result<Solver, Problem> {
    let d = Solver::default();
    let Some(raw) = raw else { return Ok(d) };
    let linear = raw.linear.unwrap_or(d.linear);
    let unsymmetric = nitsche(boundary);
    let lu_instead = |key: &str, what: &str| {
        not_applicable(
            "solver",
            key,
            format!(
                "does not apply here: with [boundary.surface] method = \"nitsche\" the tangent is not symmetric, \
                 so linear = \"auto\" solves by LU, which has {what}; leave `{key}` out (or use the \"penalty\" \
                 method)"
            ),
        )
    };
    if raw.reuse_factor.is_some() {
        if linear != LinearMethod::Auto {
            return Err(not_applicable(
                "solver",
                "reuse_factor",
                format!(
                    "applies to linear = \"auto\" only (it keeps that solver's Cholesky factor), not to \"{}\"",
                    linear.name()
                ),
            ));
        }
        if unsymmetric {
            return Err(lu_instead("reuse_factor", "no Cholesky factor to keep"));
        }
    }
    if raw.factor_precision.is_some() {
        if !matches!(linear, LinearMethod::Auto | LinearMethod::Cholesky) {
            return Err(not_applicable(
                "solver",
                "factor_precision",
                format!(
                    "applies to linear = \"auto\" or \"cholesky\" only (the precision of their Cholesky factor), \
                     not to \"{}\"",
                    linear.name()
                ),
            ));
        }
        if linear == LinearMethod::Auto && unsymmetric {
            return Err(lu_instead("factor_precision", "no single-precision factor"));
        }
    }
    if raw.petsc.is_some() && linear != LinearMethod::Petsc {
        return Err(not_applicable(
            "solver",
            "petsc",
            format!(
                "applies to linear = \"petsc\" only: the [solver.petsc] table configures that backend, and \
                 linear = \"{}\"",
                linear.name()
            ),
        ));
    }
    Ok(Solver {
        load_steps: raw.load_steps.unwrap_or(d.load_steps),
        tolerance: raw.tolerance.unwrap_or(d.tolerance),
        max_iterations: raw.max_iterations.unwrap_or(d.max_iterations),
        linear,
        line_search: raw.line_search.unwrap_or(d.line_search),
        reuse_factor: raw.reuse_factor.unwrap_or(d.reuse_factor),
        factor_precision: raw.factor_precision.unwrap_or(d.factor_precision),
        predictor: raw.predictor.unwrap_or(d.predictor),
        petsc: petsc(raw.petsc.as_ref()),
    })
}

fn output(raw: Option<&RawOutput>) -> Output {
    let d = Output::default();
    let Some(raw) = raw else { return d };
    Output {
        dir: raw.dir.as_ref().map_or(d.dir, PathBuf::from),
        vtk: raw.vtk.unwrap_or(d.vtk),
        probes: raw.probes.clone().unwrap_or_default(),
    }
}

fn contact(raw: Option<&RawContact>) -> Result<Option<Contact>, Problem> {
    let Some(raw) = raw else { return Ok(None) };
    let d = Contact::default();
    let method = raw.method.unwrap_or(d.method);
    if method == super::ContactMethod::Penalty {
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
        Problem::new(
            SceneErrorKind::MissingKey,
            key,
            "[contact] needs at least one [[contact.obstacles]] table",
        )
    })?;
    let obstacles = raw_obstacles
        .iter()
        .enumerate()
        .map(|(i, o)| shape(o, &element(key, i), false))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Some(Contact {
        method,
        penalty: raw.penalty.unwrap_or(d.penalty),
        tolerance: raw.tolerance.unwrap_or(d.tolerance),
        max_updates: raw.max_updates.unwrap_or(d.max_updates),
        obstacles,
    }))
}

/// The stages; `mass` is an error when written for a single stage (nothing is mapped).
fn stages(raw: Option<&RawStages>) -> Result<super::Stages, Problem> {
    let d = super::Stages::default();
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
    Ok(super::Stages {
        count,
        targets: raw.targets.clone(),
        mass: raw.mass.unwrap_or(d.mass),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn petsc_option_values_become_text() {
        let raw: RawPetsc = toml::from_str(
            "[options]\npc_gamg_threshold = 0.02\nksp_monitor = true\nksp_type = \"gmres\"\npc_mg_levels = 3\n",
        )
        .unwrap();
        let p = petsc(Some(&raw));
        assert_eq!(p.options["pc_gamg_threshold"], "2e-2");
        assert_eq!(p.options["ksp_monitor"], "true");
        assert_eq!(p.options["ksp_type"], "gmres");
        assert_eq!(p.options["pc_mg_levels"], "3");
    }
}
