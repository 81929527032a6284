//! `[boundary]` and `[boundary.surface]`: constraints on box faces and on the embedded
//! surface. Its typed section with the defaults, the keys as written, the conversion and
//! the checks of its values, side by side: a key of `[boundary]` is added here (and in
//! docs/scenes.md).

use crate::scene::convert::{expression, positive};
use crate::scene::expr::Expr;
use crate::scene::locate::{element, SceneProblem};
use crate::scene::Scene;
use immergrow_mesh::BoxFace;
use immergrow_solver::DirichletMethod;
use serde::{Deserialize, Serialize, Serializer};

/// `[boundary.surface]`: a prescribed displacement on the body's surface {f = 0}.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SurfaceCondition {
    /// Nitsche or penalty. Default [`DirichletMethod::Nitsche`].
    pub method: DirichletMethod,
    /// The three displacement components (length), expressions of x, y, z, r, t. Default
    /// `["0", "0", "0"]`.
    pub displacement: [Expr; 3],
    /// Dimensionless penalty factor β > 0; the solver's term is β E₀ / h_min (docs/model.md (M34)). Default 100.
    pub penalty: f64,
}

impl Default for SurfaceCondition {
    fn default() -> Self {
        Self {
            method: DirichletMethod::Nitsche,
            displacement: std::array::from_fn(|_| Expr::constant(0.0)),
            penalty: 100.0,
        }
    }
}

/// `[boundary]`: constraints on box faces and on the embedded surface.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Boundary {
    /// Box faces that are symmetry planes: the normal displacement component is zero there.
    /// Default none.
    #[serde(serialize_with = "serialize_faces")]
    pub symmetry: Vec<BoxFace>,
    /// Box faces where all displacement components are zero. Default none.
    #[serde(serialize_with = "serialize_faces")]
    pub fixed: Vec<BoxFace>,
    /// A Dirichlet condition on the body's surface. Default none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub surface: Option<SurfaceCondition>,
}

fn serialize_faces<S: Serializer>(faces: &[BoxFace], serializer: S) -> Result<S::Ok, S::Error> {
    serializer.collect_seq(faces.iter().map(|f| f.to_string()))
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBoundary {
    pub symmetry: Option<Vec<String>>,
    pub fixed: Option<Vec<String>>,
    pub surface: Option<RawSurface>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSurface {
    pub method: Option<DirichletMethod>,
    pub displacement: Option<[String; 3]>,
    pub penalty: Option<f64>,
}

fn faces(key: &str, names: Option<&Vec<String>>) -> Result<Vec<BoxFace>, SceneProblem> {
    let mut faces: Vec<BoxFace> = Vec::new();
    for (i, name) in names.into_iter().flatten().enumerate() {
        let path = element(key, i);
        let face = BoxFace::from_name(name).map_err(|e| SceneProblem::invalid(path.clone(), e.to_string()))?;
        if faces.contains(&face) {
            return Err(SceneProblem::invalid(path, format!("the face {face} is listed twice")));
        }
        faces.push(face);
    }
    Ok(faces)
}

/// The typed `[boundary]`: face names and expressions parsed.
pub(crate) fn convert(raw: Option<&RawBoundary>) -> Result<Boundary, SceneProblem> {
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
                        SceneProblem::invalid("boundary.surface.displacement", "three components are needed")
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

/// Checks `[boundary]`: faces listed once, the penalty (the faces against the body and the
/// rigid motions are checked in `validate.rs`).
pub(crate) fn validate(scene: &Scene) -> Result<(), SceneProblem> {
    let b = &scene.boundary;
    for (key, faces) in [("boundary.symmetry", &b.symmetry), ("boundary.fixed", &b.fixed)] {
        for (i, face) in faces.iter().enumerate() {
            if faces[..i].contains(face) {
                return Err(SceneProblem::invalid(
                    element(key, i),
                    format!("the face {face} is listed twice"),
                ));
            }
        }
    }
    if let Some(s) = &b.surface {
        positive("boundary.surface.penalty", s.penalty, "the penalty factor")?;
    }
    Ok(())
}
