//! `[geometry]`: the body and how the run sees it (also the shapes of `[[contact.obstacles]]`).
//! Its typed section with the defaults, the keys as written, the conversion and the checks
//! of its values, side by side: a key of `[geometry]` or a new shape is added here (and in
//! docs/scenes.md). The body against the mesh is checked in `validate.rs`, the level sets
//! are built in `build.rs`.

use crate::scene::convert::{finite3, nonzero3, not_applicable, only, positive, required};
use crate::scene::error::SceneErrorKind;
use crate::scene::limits::MAX_ORDER;
use crate::scene::locate::{child, element, SceneProblem};
use crate::scene::Scene;
use immergrow_quadrature::bernstein::MAX_DEGREE;
use serde::{Deserialize, Serialize, Serializer};
use std::path::PathBuf;

/// How the body's level set is represented on the grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LevelSetMethod {
    /// Nodal interpolation Cᵢ = φ(xᵢ) on the displacement space (docs/model.md (M23)). Default.
    #[default]
    Nodal,
    /// The quasi-interpolant of docs/model.md (M24) with the indicator (for an image: with its
    /// gray values minus the threshold; (M25)). First-order accurate.
    Average,
    /// No discretisation: the cut cells see the analytic level set, interpolated per cell at
    /// degree `exact_degree`.
    Exact,
}

impl LevelSetMethod {
    /// The name written as `levelset = "..."`.
    pub fn name(self) -> &'static str {
        match self {
            LevelSetMethod::Nodal => "nodal",
            LevelSetMethod::Average => "average",
            LevelSetMethod::Exact => "exact",
        }
    }
}

/// `[geometry]`: the body {f > 0} and how the run sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    /// Level-set representation. Default [`LevelSetMethod::Nodal`].
    pub levelset: LevelSetMethod,
    /// Gauss points per axis and cell of the average (M24) (`levelset = "average"`). Default 4.
    pub average_order: usize,
    /// Degree per axis of the cell polynomial of the analytic level set
    /// (`levelset = "exact"`). Default 4.
    pub exact_degree: usize,
    /// The shape.
    pub shape: Shape,
}

impl Serialize for Geometry {
    /// Writes `average_order` and `exact_degree` only with the level set that uses them (the
    /// reader rejects them otherwise), and the shape's keys beside `levelset`.
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Written<'a> {
            levelset: LevelSetMethod,
            #[serde(skip_serializing_if = "Option::is_none")]
            average_order: Option<usize>,
            #[serde(skip_serializing_if = "Option::is_none")]
            exact_degree: Option<usize>,
            #[serde(flatten)]
            shape: &'a Shape,
        }
        Written {
            levelset: self.levelset,
            average_order: (self.levelset == LevelSetMethod::Average).then_some(self.average_order),
            exact_degree: (self.levelset == LevelSetMethod::Exact).then_some(self.exact_degree),
            shape: &self.shape,
        }
        .serialize(serializer)
    }
}

impl Default for Geometry {
    fn default() -> Self {
        Self {
            levelset: LevelSetMethod::Nodal,
            average_order: 4,
            exact_degree: 4,
            shape: Shape::default(),
        }
    }
}

/// A body, selected by the key `shape`. Lengths in the user's unit; f > 0 inside.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "shape", rename_all = "snake_case")]
pub enum Shape {
    /// Ball |x − center| < radius.
    Sphere {
        /// Centre (length). Default `[0, 0, 0]`.
        center: [f64; 3],
        /// Radius (length) > 0. Default 1.
        radius: f64,
    },
    /// Ellipsoid Σ ((xᵢ − cᵢ)/aᵢ)² < 1.
    Ellipsoid {
        /// Centre (length). Default `[0, 0, 0]`.
        center: [f64; 3],
        /// Semi-axes aᵢ > 0 (length). Required.
        semi_axes: [f64; 3],
    },
    /// Axis-aligned box `min < x < max`.
    Box {
        /// Lower corner (length). Required.
        min: [f64; 3],
        /// Upper corner (length). Required.
        max: [f64; 3],
    },
    /// Infinite circular cylinder about the line through `point` along `axis`.
    Cylinder {
        /// A point on the axis (length). Default `[0, 0, 0]`.
        point: [f64; 3],
        /// Axis direction, non-zero (normalised). Required.
        axis: [f64; 3],
        /// Radius (length) > 0. Required.
        radius: f64,
    },
    /// Ring torus about `center` with symmetry axis `axis`.
    Torus {
        /// Centre (length). Default `[0, 0, 0]`.
        center: [f64; 3],
        /// Symmetry axis, non-zero (normalised). Default `[0, 0, 1]`.
        axis: [f64; 3],
        /// Distance from the centre to the tube's centre (length). Required.
        major_radius: f64,
        /// Tube radius (length), 0 < minor < major. Required.
        minor_radius: f64,
    },
    /// Half-space (x − point)·normal < 0; `normal` is its outward normal.
    Plane {
        /// A point on the plane (length). Default `[0, 0, 0]`.
        point: [f64; 3],
        /// Outward normal, non-zero (normalised). Required.
        normal: [f64; 3],
    },
    /// Union of at least one part.
    Union {
        /// The parts.
        parts: Vec<Shape>,
    },
    /// Intersection of at least one part.
    Intersection {
        /// The parts.
        parts: Vec<Shape>,
    },
    /// The first part with all the others removed (at least two parts).
    Difference {
        /// The parts.
        parts: Vec<Shape>,
    },
    /// A voxel image (NIfTI-1, `.nii` or `.nii.gz`): the body is where the gray value
    /// exceeds `threshold`.
    Image {
        /// The image file, relative to the scene file's directory. Required.
        path: PathBuf,
        /// Gray-value threshold (the image's unit). Required.
        threshold: f64,
    },
}

impl Default for Shape {
    fn default() -> Self {
        Shape::Sphere {
            center: [0.0; 3],
            radius: 1.0,
        }
    }
}

impl Shape {
    /// The name written as `shape = "..."`.
    pub fn name(&self) -> &'static str {
        match self {
            Shape::Sphere { .. } => "sphere",
            Shape::Ellipsoid { .. } => "ellipsoid",
            Shape::Box { .. } => "box",
            Shape::Cylinder { .. } => "cylinder",
            Shape::Torus { .. } => "torus",
            Shape::Plane { .. } => "plane",
            Shape::Union { .. } => "union",
            Shape::Intersection { .. } => "intersection",
            Shape::Difference { .. } => "difference",
            Shape::Image { .. } => "image",
        }
    }
}

/// `[geometry]` and every entry of its `parts`: the selector `shape`, the keys of all
/// shapes, and the discretisation keys allowed only at the top of `[geometry]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawShape {
    pub shape: Option<ShapeName>,
    pub levelset: Option<LevelSetMethod>,
    pub average_order: Option<usize>,
    pub exact_degree: Option<usize>,
    pub center: Option<[f64; 3]>,
    pub radius: Option<f64>,
    pub semi_axes: Option<[f64; 3]>,
    pub min: Option<[f64; 3]>,
    pub max: Option<[f64; 3]>,
    pub point: Option<[f64; 3]>,
    pub axis: Option<[f64; 3]>,
    pub normal: Option<[f64; 3]>,
    pub major_radius: Option<f64>,
    pub minor_radius: Option<f64>,
    pub parts: Option<Vec<RawShape>>,
    pub path: Option<String>,
    pub threshold: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum ShapeName {
    Sphere,
    Ellipsoid,
    Box,
    Cylinder,
    Torus,
    Plane,
    Union,
    Intersection,
    Difference,
    Image,
}

/// The typed `[geometry]`: the level-set settings and the shape.
pub(crate) fn convert(raw: Option<&RawShape>) -> Result<Geometry, SceneProblem> {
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
        shape: convert_shape(raw, "geometry", true)?,
    })
}

/// The shape's name (the default sphere for `[geometry]` itself), after checking that only
/// the keys of that shape (and, on `[geometry]`, of the table itself) are given.
fn shape_name_and_keys(raw: &RawShape, path: &str, top: bool) -> Result<ShapeName, SceneProblem> {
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
            return Err(SceneProblem::new(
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
    Ok(name)
}

/// The shape of `[geometry]` (`top`), of one of its parts or of an obstacle, at key `path`.
pub(crate) fn convert_shape(raw: &RawShape, path: &str, top: bool) -> Result<Shape, SceneProblem> {
    let name = shape_name_and_keys(raw, path, top)?;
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
                SceneProblem::new(
                    SceneErrorKind::MissingKey,
                    key.clone(),
                    format!("a {} needs `parts`", shape_word(name)),
                )
            })?;
            let parts = raw_parts
                .iter()
                .enumerate()
                .map(|(i, p)| convert_shape(p, &element(&key, i), false))
                .collect::<Result<Vec<_>, _>>()?;
            match name {
                ShapeName::Union => Shape::Union { parts },
                ShapeName::Intersection => Shape::Intersection { parts },
                _ => Shape::Difference { parts },
            }
        }
        ShapeName::Image => Shape::Image {
            path: PathBuf::from(raw.path.clone().ok_or_else(|| {
                SceneProblem::new(SceneErrorKind::MissingKey, child(path, "path"), "an image needs `path`")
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

/// Checks `[geometry]`: its level-set settings, then the numbers of its shape.
pub(crate) fn validate(scene: &Scene) -> Result<(), SceneProblem> {
    settings(scene)?;
    validate_shape(&scene.geometry.shape, "geometry")
}

fn settings(scene: &Scene) -> Result<(), SceneProblem> {
    let g = &scene.geometry;
    if g.levelset == LevelSetMethod::Average && g.average_order == 0 {
        return Err(SceneProblem::invalid(
            "geometry.average_order",
            "the average needs at least 1 Gauss point per axis",
        )
        .with_value(g.average_order));
    }
    if g.levelset == LevelSetMethod::Average && g.average_order > MAX_ORDER {
        return Err(SceneProblem::invalid(
            "geometry.average_order",
            format!("the average takes at most {MAX_ORDER} Gauss points per axis (see the limits of scene files)"),
        )
        .with_value(g.average_order));
    }
    if g.levelset == LevelSetMethod::Exact && !(1..=MAX_DEGREE).contains(&g.exact_degree) {
        return Err(SceneProblem::invalid(
            "geometry.exact_degree",
            format!("the geometry degree must be between 1 and {MAX_DEGREE}"),
        )
        .with_value(g.exact_degree));
    }
    Ok(())
}

/// The numbers of a shape (and its parts); images are checked when the geometry is built.
pub(crate) fn validate_shape(s: &Shape, path: &str) -> Result<(), SceneProblem> {
    let key = |k: &str| child(path, k);
    match s {
        Shape::Sphere { center, radius } => {
            finite3(&key("center"), *center)?;
            positive(&key("radius"), *radius, "the radius")
        }
        Shape::Ellipsoid { center, semi_axes } => {
            finite3(&key("center"), *center)?;
            if semi_axes.iter().all(|a| a.is_finite() && *a > 0.0) {
                Ok(())
            } else {
                Err(
                    SceneProblem::invalid(key("semi_axes"), "every semi-axis must be a positive number")
                        .with_value(semi_axes),
                )
            }
        }
        Shape::Box { min, max } => {
            finite3(&key("min"), *min)?;
            finite3(&key("max"), *max)?;
            match (0..3).find(|&a| min[a] >= max[a]) {
                Some(a) => Err(SceneProblem::invalid(
                    key("max"),
                    format!("max must exceed min on every axis (axis {a}: {} ≤ {})", max[a], min[a]),
                )
                .with_value(max)),
                None => Ok(()),
            }
        }
        Shape::Cylinder { point, axis, radius } => {
            finite3(&key("point"), *point)?;
            nonzero3(&key("axis"), *axis, "the axis")?;
            positive(&key("radius"), *radius, "the radius")
        }
        Shape::Torus {
            center,
            axis,
            major_radius,
            minor_radius,
        } => {
            finite3(&key("center"), *center)?;
            nonzero3(&key("axis"), *axis, "the axis")?;
            positive(&key("major_radius"), *major_radius, "the major radius")?;
            positive(&key("minor_radius"), *minor_radius, "the minor radius")?;
            if minor_radius >= major_radius {
                return Err(SceneProblem::invalid(
                    key("minor_radius"),
                    format!("the minor radius must be below the major radius {major_radius} (a ring torus)"),
                )
                .with_value(minor_radius));
            }
            Ok(())
        }
        Shape::Plane { point, normal } => {
            finite3(&key("point"), *point)?;
            nonzero3(&key("normal"), *normal, "the normal")
        }
        Shape::Union { parts } | Shape::Intersection { parts } | Shape::Difference { parts } => {
            let min_parts = if matches!(s, Shape::Difference { .. }) { 2 } else { 1 };
            if parts.len() < min_parts {
                return Err(SceneProblem::invalid(
                    key("parts"),
                    format!(
                        "a {} needs at least {min_parts} part(s), {} given",
                        s.name(),
                        parts.len()
                    ),
                ));
            }
            let parts_key = key("parts");
            for (i, p) in parts.iter().enumerate() {
                validate_shape(p, &element(&parts_key, i))?;
            }
            Ok(())
        }
        Shape::Image { path: file, threshold } => {
            if file.as_os_str().is_empty() {
                return Err(SceneProblem::invalid(key("path"), "the image path is empty"));
            }
            if !threshold.is_finite() {
                return Err(
                    SceneProblem::invalid(key("threshold"), "the threshold must be a finite number")
                        .with_value(threshold),
                );
            }
            Ok(())
        }
    }
}
