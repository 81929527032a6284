//! Scene files: a whole simulation described in TOML (the user's manual is `docs/scenes.md`).
//!
//! A [`Scene`] is read with [`Scene::from_path`] or [`Scene::from_toml_str`], which parse,
//! convert and [validate](Scene::validate) it for a run ([`Scene::from_path_for`] and
//! [`Scene::from_toml_str_for`] validate only what a [`Purpose`] uses, e.g. the geometry); every problem comes back as one
//! [`SceneError`] naming the file, the key (`geometry.radius`), the value as written and its
//! line and column. Every key has a default, so a scene states only what it changes:
//!
//! ```
//! use immergrow::scene::{Scene, Shape};
//!
//! let scene = Scene::from_toml_str(
//!     r#"
//!     [geometry]
//!     shape = "sphere"
//!     radius = 1.0
//!     [boundary]
//!     symmetry = ["x_min", "y_min", "z_min"]
//!     "#,
//!     "benchmark.toml",
//! )?;
//! assert_eq!(scene.mesh.cells, [8, 8, 8]);
//! assert!(matches!(scene.geometry.shape, Shape::Sphere { radius, .. } if radius == 1.0));
//!
//! let err = Scene::from_toml_str("[geometry]\nradius = -1.0\n", "bad.toml").unwrap_err();
//! assert_eq!((err.key.as_str(), err.line), ("geometry.radius", Some(2)));
//! # Ok::<(), immergrow::scene::SceneError>(())
//! ```
//!
//! The builders turn a scene into the objects of the other crates: [`Scene::grid`],
//! [`Scene::space`], [`Scene::level_set`] (the exact geometry), [`Scene::discrete_level_set`]
//! (the body as the run sees it), [`Scene::quadrature`] and [`Scene::cell_rules`].

mod build;
mod convert;
pub mod error;
pub mod expr;
pub mod limits;
mod locate;
mod section;
mod validate;

pub use build::{BodyLevelSet, Census, ImageLevelSet};
pub use error::{SceneError, SceneErrorKind};
pub use expr::{Expr, ExprError};
pub use section::boundary::{Boundary, SurfaceCondition};
pub use section::contact::Contact;
pub use section::geometry::{Geometry, LevelSetMethod, Shape};
pub use section::growth::{Growth, GrowthKind, GrowthLawKind, DEFAULT_THETA};
pub use section::material::{Material, MaterialModel};
pub use section::mesh::{DilatationMethod, Mesh};
pub use section::nutrient::Nutrient;
pub use section::output::Output;
pub use section::quadrature::Quadrature;
pub use section::solver::{LinearMethod, PetscPreconditioner, PetscSettings, Solver};
pub use section::stabilization::Stabilization;
pub use section::stages::Stages;
pub use section::time::Time;
// The library's own settings enums, which the sections hold and scene files name by their
// snake_case names (the crates' `serde` feature).
pub use immergrow_contact::ContactMethod;
pub use immergrow_material::EnergyConvention;
pub use immergrow_solver::mapping::MassMatrix;
pub use immergrow_solver::{DirichletMethod, FactorPrecision, LineSearch, Predictor};

use locate::{Locator, SceneProblem};
use section::solver::WrittenSolver;
use serde::{Serialize, Serializer};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A validated simulation: geometry, discretisation, material, growth, boundary conditions,
/// solver settings and output. Lengths are in the user's unit throughout; moduli and
/// stresses in one stress unit (that of `material.mu`).
#[derive(Debug, Clone, Default)]
pub struct Scene {
    /// `[mesh]`: the background grid.
    pub mesh: Mesh,
    /// `[geometry]`: the body.
    pub geometry: Geometry,
    /// `[quadrature]`: the cut-cell rule.
    pub quadrature: Quadrature,
    /// `[material]`: the elastic law.
    pub material: Material,
    /// `[growth]`: the growth field.
    pub growth: Growth,
    /// `[boundary]`: constraints and embedded Dirichlet data.
    pub boundary: Boundary,
    /// `[stabilization]`: treatment of small cut cells.
    pub stabilization: Stabilization,
    /// `[solver]`: load stepping, Newton and the linear solver.
    pub solver: Solver,
    /// `[output]`: where and what to write.
    pub output: Output,
    /// `[contact]`: rigid obstacles. Default none (no contact is assembled).
    pub contact: Option<Contact>,
    /// `[stages]`: grow, map the grown body back onto the grid, continue. Default one stage.
    pub stages: Stages,
    /// `[time]`: the physical time of an evolving growth law (its steps are
    /// `solver.load_steps`). Default none: the load parameter t ∈ (0, 1].
    pub time: Option<Time>,
    /// `[nutrient]`: a nutrient field solved at every step. Default none (no field is
    /// assembled).
    pub nutrient: Option<Nutrient>,
    origin: Origin,
}

impl Serialize for Scene {
    /// Every section with every key that applies (defaults included); the solver's keys
    /// that do not apply to its linear solver (and, with Nitsche's method, to the
    /// unsymmetric tangent) are left out, as the reader rejects them.
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Written<'a> {
            mesh: &'a Mesh,
            geometry: &'a Geometry,
            quadrature: &'a Quadrature,
            material: &'a Material,
            growth: &'a Growth,
            boundary: &'a Boundary,
            stabilization: &'a Stabilization,
            solver: WrittenSolver<'a>,
            output: &'a Output,
            #[serde(skip_serializing_if = "Option::is_none")]
            contact: Option<&'a Contact>,
            stages: &'a Stages,
            #[serde(skip_serializing_if = "Option::is_none")]
            time: Option<&'a Time>,
            #[serde(skip_serializing_if = "Option::is_none")]
            nutrient: Option<&'a Nutrient>,
        }
        Written {
            mesh: &self.mesh,
            geometry: &self.geometry,
            quadrature: &self.quadrature,
            material: &self.material,
            growth: &self.growth,
            boundary: &self.boundary,
            stabilization: &self.stabilization,
            solver: WrittenSolver {
                solver: &self.solver,
                symmetric: self.has_symmetric_tangent(),
                timed: self.time.is_some(),
            },
            output: &self.output,
            contact: self.contact.as_ref(),
            stages: &self.stages,
            time: self.time.as_ref(),
            nutrient: self.nutrient.as_ref(),
        }
        .serialize(serializer)
    }
}

impl PartialEq for Scene {
    /// Scenes are equal when their settings are; where they were read from does not count.
    fn eq(&self, other: &Self) -> bool {
        self.mesh == other.mesh
            && self.geometry == other.geometry
            && self.quadrature == other.quadrature
            && self.material == other.material
            && self.growth == other.growth
            && self.boundary == other.boundary
            && self.stabilization == other.stabilization
            && self.solver == other.solver
            && self.output == other.output
            && self.contact == other.contact
            && self.stages == other.stages
            && self.time == other.time
            && self.nutrient == other.nutrient
    }
}

/// Where a scene was read from: its name for messages, the directory relative paths are
/// resolved against, and the positions of its keys.
#[derive(Debug, Clone)]
struct Origin {
    name: String,
    base_dir: PathBuf,
    locator: Option<Arc<Locator>>,
}

impl Default for Origin {
    fn default() -> Self {
        Self {
            name: "<scene>".into(),
            base_dir: PathBuf::from("."),
            locator: None,
        }
    }
}

/// What a scene is read for, and so what [`Scene::validate_for`] checks. Whatever the
/// purpose, the whole file must be a scene file: TOML syntax, unknown keys, types, keys that
/// do not apply, expressions and face names are checked when it is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Purpose {
    /// The body on its mesh and its cut-cell rules (`immergrow quadrature`): the values of
    /// `[mesh]`, `[geometry]` and `[quadrature]`, and a body that meets the mesh box and is
    /// not empty on the mesh. Material, growth, boundary conditions, solver, output, contact
    /// and stages are not validated: such a scene may not be valid for a run.
    Geometry,
    /// A simulation (`immergrow check`, `immergrow run`, [`crate::runner::run`]): every
    /// value, and the body with its growth field, its boundary conditions and no free rigid
    /// motion. The default.
    #[default]
    Run,
}

impl Scene {
    /// Reads, converts and validates for a run ([`Purpose::Run`]) the scene file at `path`.
    /// Relative paths in the scene (an image's `path`) are resolved against the file's
    /// directory.
    pub fn from_path(path: &Path) -> Result<Self, SceneError> {
        Self::from_path_for(path, Purpose::Run)
    }

    /// Reads and converts the scene file at `path` and validates what `purpose` uses.
    pub fn from_path_for(path: &Path, purpose: Purpose) -> Result<Self, SceneError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| SceneError {
            file: name.clone(),
            key: String::new(),
            value: None,
            line: None,
            column: None,
            kind: SceneErrorKind::Io,
            message: format!("cannot read the scene file: {e}"),
        })?;
        let base_dir = path.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf);
        Self::parse(&text, name, base_dir, purpose)
    }

    /// Parses, converts and validates for a run a scene given as text; `source_name` names it
    /// in errors. Relative paths are resolved against the working directory.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Self, SceneError> {
        Self::from_toml_str_for(text, source_name, Purpose::Run)
    }

    /// As [`Scene::from_toml_str`], validating what `purpose` uses.
    pub fn from_toml_str_for(text: &str, source_name: &str, purpose: Purpose) -> Result<Self, SceneError> {
        Self::parse(text, source_name.to_owned(), PathBuf::from("."), purpose)
    }

    fn parse(text: &str, name: String, base_dir: PathBuf, purpose: Purpose) -> Result<Self, SceneError> {
        let (raw, locator) = convert::deserialize(text, &name)?;
        let locator = Arc::new(locator);
        let mut scene = convert::scene(&raw).map_err(|p| p.into_error(&name, Some(&locator)))?;
        scene.origin = Origin {
            name,
            base_dir,
            locator: Some(locator),
        };
        scene.validate_for(purpose)?;
        Ok(scene)
    }

    /// Checks, for a run, every value and the body against the mesh: positive sizes,
    /// consistent boxes, known faces, a body that meets the mesh box and is not empty, ϑ > 0
    /// on the body, box faces that touch the body, no rigid-body motion left free, readable
    /// images. Called by the constructors; call it again after changing a scene in code.
    pub fn validate(&self) -> Result<(), SceneError> {
        self.validate_for(Purpose::Run)
    }

    /// Checks what `purpose` uses (see [`Purpose`]); [`Scene::validate`] is
    /// `validate_for(Purpose::Run)`.
    pub fn validate_for(&self, purpose: Purpose) -> Result<(), SceneError> {
        validate::values(self, purpose).map_err(|p| self.error(p))?;
        validate::body(self, purpose).map_err(|p| self.error(p))
    }

    /// The load (or time) steps of stage `stage` (from 1): with `[time]` the stage's share
    /// of `time.steps`, otherwise `solver.load_steps` in every stage.
    pub fn stage_steps(&self, stage: usize) -> usize {
        match self.time {
            Some(time) => {
                let share = self.stages.end_of(stage) - self.stages.end_of(stage.saturating_sub(1));
                ((time.steps as f64 * share).round() as usize).max(1)
            }
            None => self.solver.load_steps,
        }
    }

    /// Whether the run's tangent is symmetric: it is not with a `[boundary.surface]` imposed
    /// by Nitsche's method (then `linear = "auto"` solves by LU).
    pub fn has_symmetric_tangent(&self) -> bool {
        !matches!(&self.boundary.surface, Some(s) if s.method == DirichletMethod::Nitsche)
    }

    /// The scene's name in messages (the file name, or `<scene>` for a scene built in code).
    pub fn source_name(&self) -> &str {
        &self.origin.name
    }

    /// The directory against which relative paths in the scene are resolved.
    pub fn base_dir(&self) -> &Path {
        &self.origin.base_dir
    }

    /// `path` resolved against [`Scene::base_dir`] (absolute paths are kept).
    pub fn resolve(&self, path: &Path) -> PathBuf {
        if path.is_absolute() {
            path.to_path_buf()
        } else {
            self.origin.base_dir.join(path)
        }
    }

    /// The scene as TOML, every key that applies written out (defaults included); reading it
    /// back gives an equal scene. (A scene read for [`Purpose::Geometry`] may hold NaN in a
    /// section that purpose does not validate; it is written and read back as it was, but NaN
    /// equals nothing.)
    pub fn to_toml_string(&self) -> Result<String, SceneError> {
        toml::to_string(self).map_err(|e| {
            self.error(SceneProblem::new(
                SceneErrorKind::InvalidValue,
                "",
                format!("cannot write the scene as TOML: {e}"),
            ))
        })
    }

    /// A problem of this scene as an error located in its file.
    fn error(&self, problem: SceneProblem) -> SceneError {
        problem.into_error(&self.origin.name, self.origin.locator.as_deref())
    }
}
