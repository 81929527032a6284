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
mod raw;
mod validate;

pub use build::{BodyLevelSet, Census, ImageLevelSet};
pub use error::{SceneError, SceneErrorKind};
pub use expr::{Expr, ExprError};

use immergrow_mesh::BoxFace;
use locate::{Locator, Problem};
use serde::{Deserialize, Serialize, Serializer};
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
            },
            output: &self.output,
            contact: self.contact.as_ref(),
            stages: &self.stages,
        }
        .serialize(serializer)
    }
}

/// `[solver]` as written: the keys that apply to its linear solver.
struct WrittenSolver<'a> {
    solver: &'a Solver,
    /// Whether the tangent is symmetric (not with Nitsche's method).
    symmetric: bool,
}

impl Serialize for WrittenSolver<'_> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Written<'a> {
            load_steps: usize,
            tolerance: f64,
            max_iterations: usize,
            linear: LinearMethod,
            line_search: LineSearchMethod,
            #[serde(skip_serializing_if = "Option::is_none")]
            reuse_factor: Option<bool>,
            #[serde(skip_serializing_if = "Option::is_none")]
            factor_precision: Option<FactorPrecisionMethod>,
            predictor: PredictorMethod,
            #[serde(skip_serializing_if = "Option::is_none")]
            petsc: Option<&'a PetscSettings>,
        }
        let s = self.solver;
        Written {
            load_steps: s.load_steps,
            tolerance: s.tolerance,
            max_iterations: s.max_iterations,
            linear: s.linear,
            line_search: s.line_search,
            reuse_factor: s.reuse_factor_applies(self.symmetric).then_some(s.reuse_factor),
            factor_precision: s.factor_precision_applies(self.symmetric).then_some(s.factor_precision),
            predictor: s.predictor,
            petsc: (s.linear == LinearMethod::Petsc).then_some(&s.petsc),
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

/// `[mesh]`: the structured background grid on the box `[min, max]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mesh {
    /// Lower corner of the box (length). Default `[0, 0, 0]`.
    pub min: [f64; 3],
    /// Upper corner of the box (length). Default `[1.25, 1.25, 1.25]`.
    pub max: [f64; 3],
    /// Cells per axis, each ≥ 1. Default `[8, 8, 8]`.
    pub cells: [usize; 3],
    /// Lagrange degree of the displacement (and of the discrete level set): 1 (Q1), 2 (Q2)
    /// or 3 (Q3). Default 1.
    pub degree: usize,
    /// How J = det F enters the energy: `pointwise` (the standard displacement element),
    /// `projected` (J projected onto P_{k−1} per cell: the mean dilatation for Q1, Q2/P1 for
    /// Q2, Q3/P2 for Q3) or `auto` (default: projected where λ/μ calls for it, see
    /// [`DilatationMethod::solver`]).
    pub dilatation: DilatationMethod,
}

/// `[mesh] dilatation`: the treatment of the volume ratio J (see
/// [`immergrow_solver::dilatation`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DilatationMethod {
    /// The projected element from λ/μ ≥ [`DilatationMethod::PROJECTED_FROM`] of the degree
    /// on, the pointwise one below. Default.
    #[default]
    Auto,
    /// J at every quadrature point.
    Pointwise,
    /// J replaced by its L² projection onto P_{k−1} over each cell's part of the body.
    Projected,
}

impl DilatationMethod {
    /// The λ/μ from which `auto` takes the projected element, for Q1, Q2 and Q3: where it
    /// is the more accurate of the two on the growing sphere (relative L² error and the
    /// largest probe error, `examples/dilatation_tradeoff.rs --lambdas 0.5,1,3,10,30,100
    /// --degrees 1,2,3 --n 16,8,6`). Q1 and Q2: both errors smaller from λ/μ = 10 on (the
    /// probe errors 2.7× and 6.8× there; at λ/μ = 3 the pointwise L² error is smaller). Q3:
    /// the pointwise element is the more accurate up to λ/μ = 30, the projected one's L²
    /// error is smaller at 100.
    pub const PROJECTED_FROM: [f64; 3] = [10.0, 10.0, 100.0];

    /// The solver's setting for a material with ratio `lambda_over_mu` (λ/μ, for the nearly
    /// incompressible law (κ − 2μ/3)/μ) and elements of degree `degree`.
    pub fn solver(self, lambda_over_mu: f64, degree: usize) -> immergrow_solver::Dilatation {
        match self {
            DilatationMethod::Pointwise => immergrow_solver::Dilatation::Pointwise,
            DilatationMethod::Projected => immergrow_solver::Dilatation::Projected,
            DilatationMethod::Auto => {
                let from = Self::PROJECTED_FROM[degree.clamp(1, 3) - 1];
                if lambda_over_mu >= from {
                    immergrow_solver::Dilatation::Projected
                } else {
                    immergrow_solver::Dilatation::Pointwise
                }
            }
        }
    }
}

impl Default for Mesh {
    fn default() -> Self {
        Self {
            min: [0.0; 3],
            max: [1.25; 3],
            cells: [8; 3],
            degree: 1,
            dilatation: DilatationMethod::Auto,
        }
    }
}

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

/// `[quadrature]`: the cut-cell rule, selected by the key `method`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum Quadrature {
    /// Saye's high-order rule with `order` Gauss points per 1D segment. The default, order 4.
    Saye {
        /// Points per segment ≥ 1.
        order: usize,
    },
    /// The finite cell method's bisection to `depth` levels (default 3), `order` points per
    /// axis on each leaf.
    Octree {
        /// Levels of bisection, ≤ 12.
        depth: usize,
        /// Gauss points per axis on each leaf ≥ 1.
        order: usize,
    },
    /// Tensor Gauss with the outside points dropped; no surface rule.
    Indicator {
        /// Gauss points per axis ≥ 1.
        order: usize,
    },
}

impl Default for Quadrature {
    /// Saye's rule at the order of the default scene (Q1, no surface terms): 2.
    fn default() -> Self {
        Quadrature::Saye {
            order: Self::default_order(1, false),
        }
    }
}

impl Quadrature {
    /// The order a scene gets when it does not write `order`: degree + 1 Gauss points per
    /// segment, the interior rule's, and one more when the scene has surface terms (an
    /// embedded condition or contact). Measured on the growing sphere (one load step,
    /// `examples/scenes`): the volume terms gain nothing beyond degree + 1 (Q1 n = 16:
    /// relative L² 1.533e-3 at q = 2, 1.553e-3 at 3 and 4; Q2 n = 8: 4.75e-4 at q = 2, 2.49e-4
    /// at 3, 2.51e-4 at 4; Q3 n = 6: 4.91e-5 at 3, 4.86e-5 at 4 and 5) while each order costs
    /// 15–25 % of the run; surface terms need the discrete divergence theorem of the volume
    /// and surface rules (Nitsche's patch test 1.5e-6 at q = 2, 5e-9 at 3 for Q1; the contact
    /// force of the contact benchmark 0.5 % off at q = 2, within 0.1 % from q = 3 on).
    pub fn default_order(degree: usize, surface: bool) -> usize {
        degree + 1 + usize::from(surface)
    }
    /// The octree depth used when `depth` is not given.
    pub const DEFAULT_DEPTH: usize = 3;

    /// The name written as `method = "..."`.
    pub fn name(&self) -> &'static str {
        match self {
            Quadrature::Saye { .. } => "saye",
            Quadrature::Octree { .. } => "octree",
            Quadrature::Indicator { .. } => "indicator",
        }
    }

    /// Gauss points per segment or axis.
    pub fn order(&self) -> usize {
        match *self {
            Quadrature::Saye { order } | Quadrature::Octree { order, .. } | Quadrature::Indicator { order } => order,
        }
    }

    /// Whether the rule has a surface rule (all but the indicator).
    pub fn has_surface_rule(&self) -> bool {
        !matches!(self, Quadrature::Indicator { .. })
    }

    /// The rule named `method` (`saye`, `octree`, `indicator`) with `order` and, for the
    /// octree, `depth` (default [`Quadrature::DEFAULT_DEPTH`]); `None` for an unknown name.
    pub fn from_parts(method: &str, order: usize, depth: Option<usize>) -> Option<Self> {
        match method {
            "saye" => Some(Quadrature::Saye { order }),
            "octree" => Some(Quadrature::Octree {
                depth: depth.unwrap_or(Self::DEFAULT_DEPTH),
                order,
            }),
            "indicator" => Some(Quadrature::Indicator { order }),
            _ => None,
        }
    }
}

/// Which volume the strain-energy density refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Energy {
    /// W = ψ(Cₑ) per unit reference volume (the paper's). Default.
    #[default]
    Reference,
    /// W = J_g ψ(Cₑ): ψ per unit intermediate (grown) volume.
    Intermediate,
}

impl Energy {
    /// The material crate's convention.
    pub fn convention(self) -> immergrow_material::EnergyConvention {
        match self {
            Energy::Reference => immergrow_material::EnergyConvention::PerReferenceVolume,
            Energy::Intermediate => immergrow_material::EnergyConvention::PerIntermediateVolume,
        }
    }
}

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
    /// The energy convention. Default [`Energy::Reference`].
    pub energy: Energy,
}

/// The growth evolution law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GrowthLawKind {
    /// ϑ(X, t) given by the expression `theta`; no evolution equation. Default.
    #[default]
    Prescribed,
}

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
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Growth {
    /// The evolution law. Default [`GrowthLawKind::Prescribed`].
    pub law: GrowthLawKind,
    /// The growth tensor.
    #[serde(flatten)]
    pub kind: GrowthKind,
    /// The growth variable ϑ(X) at the end of loading (dimensionless, > 0), an expression of
    /// x, y, z, r = |X| and t. Default `"1 + 0.3*r"`. See [`Growth::theta_at`] for how t
    /// enters.
    pub theta: Expr,
}

impl Default for Growth {
    fn default() -> Self {
        Self {
            law: GrowthLawKind::Prescribed,
            kind: GrowthKind::Isotropic,
            theta: Expr::parse(DEFAULT_THETA).unwrap_or_else(|_| Expr::constant(1.0)),
        }
    }
}

/// The default growth field: the paper's growing sphere.
pub const DEFAULT_THETA: &str = "1 + 0.3*r";

impl Growth {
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

/// How a Dirichlet condition on the embedded surface {f = 0} is imposed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SurfaceMethod {
    /// Nitsche's method (consistent, symmetric). Default.
    #[default]
    Nitsche,
    /// A penalty term.
    Penalty,
}

/// `[boundary.surface]`: a prescribed displacement on the body's surface {f = 0}.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SurfaceCondition {
    /// Nitsche or penalty. Default [`SurfaceMethod::Nitsche`].
    pub method: SurfaceMethod,
    /// The three displacement components (length), expressions of x, y, z, r, t. Default
    /// `["0", "0", "0"]`.
    pub displacement: [Expr; 3],
    /// Dimensionless penalty factor β > 0; the solver's term is β E₀ / h_min (docs/model.md (M34)). Default 100.
    pub penalty: f64,
}

impl Default for SurfaceCondition {
    fn default() -> Self {
        Self {
            method: SurfaceMethod::Nitsche,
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

/// `[stabilization]`: the treatment of basis functions with tiny support in cut cells,
/// selected by the key `method`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum Stabilization {
    /// Ghost penalty on the faces of cut cells with dimensionless factor `gamma` > 0.
    /// The default, γ = 0.1.
    GhostPenalty {
        /// Dimensionless penalty factor.
        gamma: f64,
    },
    /// The finite cell α-method: the fictitious part of active cells with stiffness α,
    /// 0 < α < 1 (dimensionless, relative to the material). Default α = 1e-6.
    Alpha {
        /// Relative stiffness of the fictitious domain.
        alpha: f64,
    },
    /// No stabilisation.
    None,
}

impl Default for Stabilization {
    fn default() -> Self {
        Stabilization::GhostPenalty { gamma: 0.1 }
    }
}

/// The linear solver of each Newton iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LinearMethod {
    /// Sparse Cholesky, falling back to LU. Default.
    #[default]
    Auto,
    /// Sparse Cholesky only.
    Cholesky,
    /// Sparse LU.
    Lu,
    /// Preconditioned conjugate gradients.
    Cg,
    /// PETSc (Krylov + AMG, on one rank or under `mpirun`), configured by `[solver.petsc]`;
    /// needs immergrow built with the `petsc` feature.
    Petsc,
}

impl LinearMethod {
    /// The name written as `linear = "..."`.
    pub fn name(self) -> &'static str {
        match self {
            LinearMethod::Auto => "auto",
            LinearMethod::Cholesky => "cholesky",
            LinearMethod::Lu => "lu",
            LinearMethod::Cg => "cg",
            LinearMethod::Petsc => "petsc",
        }
    }
}

/// `[solver.petsc]`: the PETSc backend (`linear = "petsc"`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PetscSettings {
    /// `gamg` (CG + smoothed aggregation with rigid-body modes; default), `hypre` (CG +
    /// BoomerAMG) or `mumps` (direct Cholesky).
    pub preconditioner: PetscPreconditioner,
    /// Relative tolerance on the true residual, in (0, 1). Default 1e-10.
    pub rtol: f64,
    /// Krylov iterations at most, ≥ 1. Default 1000.
    pub max_iterations: usize,
    /// Keep the preconditioner while iterations ≤ reuse_factor × (after a fresh setup) + 5;
    /// 0 sets it up for every solve. Default 2.
    pub reuse_factor: f64,
    /// PETSc options (names without `-`), e.g. `pc_gamg_threshold = 0.02`. Default none.
    pub options: std::collections::BTreeMap<String, String>,
}

impl Default for PetscSettings {
    fn default() -> Self {
        Self {
            preconditioner: PetscPreconditioner::Gamg,
            rtol: 1e-10,
            max_iterations: 1000,
            reuse_factor: 2.0,
            options: Default::default(),
        }
    }
}

/// `[solver.petsc] preconditioner`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PetscPreconditioner {
    /// CG + GAMG. Default.
    #[default]
    Gamg,
    /// CG + hypre BoomerAMG.
    Hypre,
    /// MUMPS Cholesky.
    Mumps,
}

/// `[solver]`: load stepping and Newton.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Solver {
    /// Equal load steps to t = 1, ≥ 1. Default 5.
    pub load_steps: usize,
    /// Newton's relative residual tolerance (to the step's initial residual), > 0.
    /// Default 1e-10.
    pub tolerance: f64,
    /// Newton iterations per load step, ≥ 1. Default 25.
    pub max_iterations: usize,
    /// The linear solver. Default [`LinearMethod::Auto`].
    pub linear: LinearMethod,
    /// Newton's line search. Default [`LineSearchMethod::Auto`].
    pub line_search: LineSearchMethod,
    /// With `linear = "auto"` on a symmetric problem: keep the Cholesky factor and solve the
    /// next Newton systems by CG preconditioned with it, factoring only when that fails
    /// ([`immergrow_solver::AutoSolver::reuse_factor`]). Default false. A scene file may
    /// write it only where it applies: not with another `linear`, nor with Nitsche's method
    /// (whose unsymmetric tangent `auto` solves by LU).
    pub reuse_factor: bool,
    /// With `linear = "auto"` (on a symmetric problem) or `"cholesky"`: `double` (default)
    /// or `single`, an f32 factor (half the memory) that preconditions CG in f64 to the same
    /// 1e-12 residual ([`immergrow_solver::FactorPrecision`]). Written elsewhere, an error.
    pub factor_precision: FactorPrecisionMethod,
    /// The first Newton iterate: `auto` (default: `growth` without `[contact]`, `none` with
    /// it), `none` (u = 0) or `growth` (the small-strain solution about the stress-free grown
    /// state; [`immergrow_solver::Predictor`]).
    pub predictor: PredictorMethod,
    /// `[solver.petsc]`: the PETSc backend's settings (used with `linear = "petsc"`; the
    /// table is an error with another `linear`).
    pub petsc: PetscSettings,
}

impl Solver {
    /// Whether `reuse_factor` is used: with `linear = "auto"` on a `symmetric` tangent (the
    /// runner's `auto` solves an unsymmetric one by LU).
    pub fn reuse_factor_applies(&self, symmetric: bool) -> bool {
        self.linear == LinearMethod::Auto && symmetric
    }

    /// Whether `factor_precision` is used: with `linear = "cholesky"`, or `"auto"` on a
    /// `symmetric` tangent.
    pub fn factor_precision_applies(&self, symmetric: bool) -> bool {
        self.linear == LinearMethod::Cholesky || self.reuse_factor_applies(symmetric)
    }
}

/// `[solver] predictor`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PredictorMethod {
    /// `growth` for a scene without `[contact]`, `none` with it (the predicted body may
    /// start deep inside an obstacle). Default.
    #[default]
    Auto,
    /// Newton starts from u = 0.
    None,
    /// Newton starts from the growth predictor.
    Growth,
}

impl PredictorMethod {
    /// The solver's setting for a scene with (`contact`) or without contact.
    pub fn solver(self, contact: bool) -> immergrow_solver::Predictor {
        match (self, contact) {
            (PredictorMethod::None, _) | (PredictorMethod::Auto, true) => immergrow_solver::Predictor::None,
            (PredictorMethod::Growth, _) | (PredictorMethod::Auto, false) => immergrow_solver::Predictor::Growth,
        }
    }
}

/// `[solver] factor_precision`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FactorPrecisionMethod {
    /// f64 factor. Default.
    #[default]
    Double,
    /// f32 factor as the preconditioner of CG in f64.
    Single,
}

impl FactorPrecisionMethod {
    /// The solver's setting.
    pub fn solver(self) -> immergrow_solver::FactorPrecision {
        match self {
            FactorPrecisionMethod::Double => immergrow_solver::FactorPrecision::Double,
            FactorPrecisionMethod::Single => immergrow_solver::FactorPrecision::Single,
        }
    }
}

/// Newton's line search (`solver.line_search`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LineSearchMethod {
    /// `energy` when the scene has `[contact]`, `residual` otherwise. Default.
    #[default]
    Auto,
    /// Backtracking until ‖R‖ decreases.
    Residual,
    /// Regula falsi on the energy's derivative along the Newton direction (robust at large
    /// contact penalties).
    Energy,
}

impl Default for Solver {
    fn default() -> Self {
        Self {
            load_steps: 1,
            tolerance: 1e-10,
            max_iterations: 25,
            linear: LinearMethod::Auto,
            line_search: LineSearchMethod::Auto,
            reuse_factor: true,
            factor_precision: FactorPrecisionMethod::Single,
            predictor: PredictorMethod::Auto,
            petsc: PetscSettings::default(),
        }
    }
}

/// The mass matrix of the geometry mapping's L² projection (`stages.mass`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProjectionMass {
    /// The consistent mass matrix (docs/model.md (M56)), solved by sparse Cholesky. Default.
    #[default]
    Consistent,
    /// The row-sum lumped mass matrix: no solve, a 4–5 times larger error.
    Lumped,
}

/// `[stages]`: staged growth without remeshing (docs/model.md (M54)–(M58)). Stage k of `count` reaches
/// ϑ_k = 1 + (k/count)(ϑ − 1) of the `[growth]` total; between stages the grown body is
/// mapped back onto the grid (L² projection of its level set) and the map to the original
/// configuration is carried, so the next stage starts from the residual stresses.
#[derive(Debug, Clone, PartialEq)]
pub struct Stages {
    /// Number of stages, ≥ 1. Default 1 (no mapping).
    pub count: usize,
    /// The fraction of the total growth reached at the end of each stage, increasing in
    /// (0, 1] and ending at 1, instead of the equal fractions k/count (then `count` is its
    /// length). Default none.
    pub targets: Option<Vec<f64>>,
    /// Mass matrix of the projection between stages. Default [`ProjectionMass::Consistent`];
    /// a scene file may write it only with more than one stage.
    pub mass: ProjectionMass,
}

impl Serialize for Stages {
    /// Writes `mass` only with more than one stage (the reader rejects it otherwise).
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct Written<'a> {
            count: usize,
            #[serde(skip_serializing_if = "Option::is_none")]
            targets: Option<&'a Vec<f64>>,
            #[serde(skip_serializing_if = "Option::is_none")]
            mass: Option<ProjectionMass>,
        }
        Written {
            count: self.count,
            targets: self.targets.as_ref(),
            mass: (self.count > 1).then_some(self.mass),
        }
        .serialize(serializer)
    }
}

impl Stages {
    /// The load parameter of the whole growth at the end of stage k = 1..=count (and 0 for
    /// k = 0).
    pub fn end_of(&self, k: usize) -> f64 {
        match (&self.targets, k) {
            (_, 0) => 0.0,
            (Some(t), k) => t[k - 1],
            (None, k) => k as f64 / self.count as f64,
        }
    }
}

impl Default for Stages {
    fn default() -> Self {
        Self {
            count: 1,
            targets: None,
            mass: ProjectionMass::Consistent,
        }
    }
}

/// How contact is enforced (`contact.method`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactMethod {
    /// Pure penalty: penetration ≈ pressure / β. Default.
    #[default]
    Penalty,
    /// Penalty with Uzawa updates of the multipliers until the penetration is below
    /// `tolerance`.
    AugmentedLagrangian,
}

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
            penalty: 100.0,
            tolerance: 1e-4,
            max_updates: 20,
            obstacles: Vec::new(),
        }
    }
}

/// `[output]`: what the run writes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Output {
    /// Output directory, relative to the working directory. Default `out`.
    pub dir: PathBuf,
    /// Whether to write VTK files. Default true.
    pub vtk: bool,
    /// Reference points (length) where displacement, ϑ and stress are reported; inside the
    /// mesh box. Default none.
    pub probes: Vec<[f64; 3]>,
}

impl Default for Output {
    fn default() -> Self {
        Self {
            dir: PathBuf::from("out"),
            vtk: true,
            probes: Vec::new(),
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

    /// Whether the run's tangent is symmetric: it is not with a `[boundary.surface]` imposed
    /// by Nitsche's method (then `linear = "auto"` solves by LU).
    pub fn has_symmetric_tangent(&self) -> bool {
        !matches!(&self.boundary.surface, Some(s) if s.method == SurfaceMethod::Nitsche)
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
            self.error(Problem::new(
                SceneErrorKind::InvalidValue,
                "",
                format!("cannot write the scene as TOML: {e}"),
            ))
        })
    }

    /// A problem of this scene as an error located in its file.
    fn error(&self, problem: Problem) -> SceneError {
        problem.into_error(&self.origin.name, self.origin.locator.as_deref())
    }
}
