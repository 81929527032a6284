//! The scene file as written: serde structs with every key optional and unknown keys
//! rejected. Tables whose keys depend on a selector (`shape`, `model`, `kind`, `method`) hold
//! the union of the keys of all their variants here; [`super::convert`] then checks which
//! apply and builds the typed scene. (serde's internally tagged enums cannot be combined with
//! `deny_unknown_fields` and a sibling key such as `levelset`, and would lose the key spans.)

use super::{
    ContactMethod, DilatationMethod, Energy, FactorPrecisionMethod, GrowthLawKind, LevelSetMethod, LineSearchMethod,
    LinearMethod, PetscPreconditioner, PredictorMethod, ProjectionMass, SurfaceMethod,
};
use serde::Deserialize;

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
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMesh {
    pub min: Option<[f64; 3]>,
    pub max: Option<[f64; 3]>,
    pub cells: Option<[usize; 3]>,
    pub degree: Option<usize>,
    pub dilatation: Option<DilatationMethod>,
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

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMaterial {
    pub model: Option<ModelName>,
    pub lambda: Option<f64>,
    pub mu: Option<f64>,
    pub kappa: Option<f64>,
    pub energy: Option<Energy>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum ModelName {
    NeoHookean,
    NearlyIncompressible,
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
    pub method: Option<SurfaceMethod>,
    pub displacement: Option<[String; 3]>,
    pub penalty: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawStabilization {
    pub method: Option<StabilizationName>,
    pub gamma: Option<f64>,
    pub alpha: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum StabilizationName {
    GhostPenalty,
    Alpha,
    None,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSolver {
    pub load_steps: Option<usize>,
    pub tolerance: Option<f64>,
    pub max_iterations: Option<usize>,
    pub linear: Option<LinearMethod>,
    pub line_search: Option<LineSearchMethod>,
    pub reuse_factor: Option<bool>,
    pub factor_precision: Option<FactorPrecisionMethod>,
    pub predictor: Option<PredictorMethod>,
    pub petsc: Option<RawPetsc>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPetsc {
    pub preconditioner: Option<PetscPreconditioner>,
    pub rtol: Option<f64>,
    pub max_iterations: Option<usize>,
    pub reuse_factor: Option<f64>,
    pub options: Option<std::collections::BTreeMap<String, RawOptionValue>>,
}

/// A PETSc option's value as written: text, number or boolean.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub(crate) enum RawOptionValue {
    Bool(bool),
    Int(i64),
    Float(f64),
    Text(String),
}

impl RawOptionValue {
    pub fn text(&self) -> String {
        match self {
            RawOptionValue::Bool(b) => b.to_string(),
            RawOptionValue::Int(i) => i.to_string(),
            RawOptionValue::Float(f) => format!("{f:e}"),
            RawOptionValue::Text(s) => s.clone(),
        }
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawOutput {
    pub dir: Option<String>,
    pub vtk: Option<bool>,
    pub probes: Option<Vec<[f64; 3]>>,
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

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawStages {
    pub count: Option<usize>,
    pub targets: Option<Vec<f64>>,
    pub mass: Option<ProjectionMass>,
}
