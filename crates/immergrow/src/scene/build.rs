//! From a scene to the objects of the other crates: grid, space, level sets, the cut-cell
//! rule and the per-cell rules; and the census printed by `immergrow check`.

use super::error::SceneErrorKind;
use super::locate::{child, element, SceneProblem};
use super::{GrowthKind, GrowthLawKind, LevelSetMethod, Quadrature, Scene, SceneError, Shape};
use immergrow_contact::{LevelSetObstacle, Obstacle, PlaneObstacle, SphereObstacle};
use immergrow_geometry::image::{read_nifti, VoxelImage};
use immergrow_geometry::{
    classify_cells, classify_cells_in, AxisBox, CellKind, CellRules, Cylinder, Difference, DiscreteLevelSet,
    DynLevelSet, Ellipsoid, GeometryError, HalfSpace, Intersection, LevelSet, RuleOptions, Sphere, Torus, Union,
};
use immergrow_material::{
    GrowthLaw, GrowthRate, GrowthState, GrowthTensor, NutrientDrivenGrowth, PrescribedGrowth, StrainDrivenFibreGrowth,
    StressDrivenGrowth,
};
use immergrow_mesh::{BoxFace, Grid, LagrangeSpace};
use immergrow_quadrature::bernstein::Bernstein;
use immergrow_quadrature::{CutQuadrature, Indicator, Octree, Saye};
use std::collections::{HashMap, HashSet};
use std::path::PathBuf;
use std::sync::Arc;

/// Images read while building one level set, by resolved path, with their minimum.
type Images = HashMap<PathBuf, (Arc<VoxelImage>, f64)>;

/// The body as a run sees it: a discrete level set on the grid (`nodal`, `average`) or the
/// analytic one itself (`exact`).
pub enum BodyLevelSet {
    /// f_h = Σ Nᵢ Cᵢ on the displacement space.
    Discrete(Box<DiscreteLevelSet<3>>),
    /// The analytic (or image) level set, restricted to each cell by interpolation at the
    /// scene's `exact_degree`.
    Exact(Box<dyn LevelSet<3>>),
}

impl std::fmt::Debug for BodyLevelSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BodyLevelSet::Discrete(d) => f.debug_tuple("Discrete").field(&d.space().degree()).finish(),
            BodyLevelSet::Exact(_) => f.write_str("Exact(..)"),
        }
    }
}

impl LevelSet<3> for BodyLevelSet {
    fn value(&self, x: [f64; 3]) -> f64 {
        match self {
            BodyLevelSet::Discrete(d) => d.value(x),
            BodyLevelSet::Exact(e) => e.value(x),
        }
    }
    fn gradient(&self, x: [f64; 3]) -> [f64; 3] {
        match self {
            BodyLevelSet::Discrete(d) => d.gradient(x),
            BodyLevelSet::Exact(e) => e.gradient(x),
        }
    }
    fn restrict(&self, lo: [f64; 3], hi: [f64; 3], degree: usize) -> Result<Bernstein, GeometryError> {
        match self {
            BodyLevelSet::Discrete(d) => d.restrict(lo, hi, degree),
            BodyLevelSet::Exact(e) => e.restrict(lo, hi, degree),
        }
    }
}

/// A gray-scale image as a level set: f(x) = I(x) − threshold with I trilinear between
/// voxel centres, and the image's minimum (the background) outside it. Not a distance: f
/// has the unit of the gray values.
#[derive(Debug, Clone)]
pub struct ImageLevelSet {
    image: Arc<VoxelImage>,
    threshold: f64,
    background: f64,
    step: f64,
}

impl ImageLevelSet {
    /// The level set of `image` at `threshold` (finite).
    pub fn new(image: Arc<VoxelImage>, threshold: f64) -> Self {
        let background = image.data().iter().cloned().fold(f32::INFINITY, f32::min) as f64;
        Self::with_background(image, threshold, background)
    }

    /// As [`ImageLevelSet::new`] with the image's minimum `background` known.
    fn with_background(image: Arc<VoxelImage>, threshold: f64, background: f64) -> Self {
        let step = 0.25 * image.spacing().iter().cloned().fold(f64::INFINITY, f64::min);
        Self {
            image,
            threshold,
            background,
            step,
        }
    }

    /// The image.
    pub fn image(&self) -> &VoxelImage {
        &self.image
    }

    /// The gray-value threshold.
    pub fn threshold(&self) -> f64 {
        self.threshold
    }
}

impl LevelSet<3> for ImageLevelSet {
    fn value(&self, x: [f64; 3]) -> f64 {
        self.image.sample(x).unwrap_or(self.background) - self.threshold
    }
    /// Central differences over a quarter of the smallest voxel spacing.
    fn gradient(&self, x: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|a| {
            let mut plus = x;
            let mut minus = x;
            plus[a] += self.step;
            minus[a] -= self.step;
            (self.value(plus) - self.value(minus)) / (2.0 * self.step)
        })
    }
}

/// Counts of a scene on its mesh, without quadrature (what `immergrow check` prints).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Census {
    /// Cells of the grid.
    pub cells: usize,
    /// Cells proven inside the body.
    pub inside_cells: usize,
    /// Cut cells (not proven one-signed).
    pub cut_cells: usize,
    /// Nodes of the displacement space on active (inside or cut) cells.
    pub active_nodes: usize,
    /// Displacement unknowns before constraints: 3 per active node.
    pub dofs: usize,
    /// Of those, fixed by symmetry or fixed faces.
    pub constrained_dofs: usize,
}

impl Census {
    /// Active cells: inside or cut.
    pub fn active_cells(&self) -> usize {
        self.inside_cells + self.cut_cells
    }
}

/// A geometry error of the shape at `path`, keyed by the parameter it names.
fn shape_problem(path: &str, e: GeometryError) -> SceneProblem {
    match e {
        GeometryError::InvalidParameter { name, reason } => SceneProblem::invalid(child(path, name), reason),
        GeometryError::Image(e) => SceneProblem::new(SceneErrorKind::Image, child(path, "path"), e.to_string()),
        other => SceneProblem::invalid(path, other.to_string()),
    }
}

impl Scene {
    /// The background grid of `[mesh]`.
    pub fn grid(&self) -> Result<Grid<3>, SceneError> {
        self.grid_problem().map_err(|p| self.error(p))
    }

    pub(crate) fn grid_problem(&self) -> Result<Grid<3>, SceneProblem> {
        Grid::new(self.mesh.min, self.mesh.max, self.mesh.cells)
            .map_err(|e| SceneProblem::invalid("mesh", e.to_string()))
    }

    /// The displacement space: continuous Q1, Q2 or Q3 (`mesh.degree`) on [`Scene::grid`].
    pub fn space(&self) -> Result<LagrangeSpace<3>, SceneError> {
        self.space_problem().map_err(|p| self.error(p))
    }

    pub(crate) fn space_problem(&self) -> Result<LagrangeSpace<3>, SceneProblem> {
        LagrangeSpace::new(self.grid_problem()?, self.mesh.degree)
            .map_err(|e| SceneProblem::invalid("mesh.degree", e.to_string()))
    }

    /// The exact geometry of `[geometry]`: the analytic shape, CSG tree or image level set
    /// (images are read here), f > 0 inside.
    pub fn level_set(&self) -> Result<Box<dyn LevelSet<3>>, SceneError> {
        self.level_set_problem().map_err(|p| self.error(p))
    }

    pub(crate) fn level_set_problem(&self) -> Result<Box<dyn LevelSet<3>>, SceneProblem> {
        self.shape_level_set(&self.geometry.shape, "geometry", &mut Images::new())
    }

    /// The level set of `shape` (at key `path`); images already read (by resolved path) are
    /// shared, so that parts naming one file hold one copy of it.
    fn shape_level_set(&self, shape: &Shape, path: &str, images: &mut Images) -> Result<DynLevelSet<3>, SceneProblem> {
        let bad = |e| shape_problem(path, e);
        Ok(match shape {
            Shape::Sphere { center, radius } => Box::new(Sphere::new(*center, *radius).map_err(bad)?),
            Shape::Ellipsoid { center, semi_axes } => Box::new(Ellipsoid::new(*center, *semi_axes).map_err(bad)?),
            Shape::Box { min, max } => Box::new(AxisBox::new(*min, *max).map_err(bad)?),
            Shape::Cylinder { point, axis, radius } => Box::new(Cylinder::new(*point, *axis, *radius).map_err(bad)?),
            Shape::Torus {
                center,
                axis,
                major_radius,
                minor_radius,
            } => Box::new(Torus::new(*center, *axis, *major_radius, *minor_radius).map_err(bad)?),
            Shape::Plane { point, normal } => Box::new(HalfSpace::new(*point, *normal).map_err(bad)?),
            Shape::Union { parts } | Shape::Intersection { parts } | Shape::Difference { parts } => {
                let min_parts = if matches!(shape, Shape::Difference { .. }) {
                    2
                } else {
                    1
                };
                if parts.len() < min_parts {
                    return Err(SceneProblem::invalid(
                        child(path, "parts"),
                        format!(
                            "a {} needs at least {min_parts} part(s), {} given",
                            shape.name(),
                            parts.len()
                        ),
                    ));
                }
                let key = child(path, "parts");
                let mut built = parts
                    .iter()
                    .enumerate()
                    .map(|(i, p)| self.shape_level_set(p, &element(&key, i), images))
                    .collect::<Result<Vec<_>, _>>()?;
                match shape {
                    Shape::Union { .. } => Box::new(Union::new(built).map_err(bad)?),
                    Shape::Intersection { .. } => Box::new(Intersection::new(built).map_err(bad)?),
                    _ => {
                        let rest = built.split_off(1);
                        let first = built
                            .pop()
                            .ok_or_else(|| SceneProblem::invalid(key.clone(), "no parts"))?;
                        let removed: DynLevelSet<3> = if rest.len() == 1 {
                            rest.into_iter()
                                .next()
                                .ok_or_else(|| SceneProblem::invalid(key.clone(), "no parts"))?
                        } else {
                            Box::new(Union::new(rest).map_err(bad)?)
                        };
                        Box::new(Difference::new(first, removed))
                    }
                }
            }
            Shape::Image { path: file, threshold } => {
                if !threshold.is_finite() {
                    return Err(SceneProblem::invalid(
                        child(path, "threshold"),
                        "the threshold must be finite",
                    ));
                }
                let resolved = self.resolve(file);
                let (image, background) = match images.get(&resolved) {
                    Some(known) => known.clone(),
                    None => {
                        let image = Arc::new(self.read_image(file, path)?);
                        let background = image.data().iter().cloned().fold(f32::INFINITY, f32::min) as f64;
                        images.insert(resolved, (image.clone(), background));
                        (image, background)
                    }
                };
                Box::new(ImageLevelSet::with_background(image, *threshold, background))
            }
        })
    }

    fn read_image(&self, file: &std::path::Path, path: &str) -> Result<VoxelImage, SceneProblem> {
        let resolved = self.resolve(file);
        if !resolved.is_file() {
            return Err(SceneProblem::new(
                SceneErrorKind::Image,
                child(path, "path"),
                format!("the image file {} does not exist", resolved.display()),
            ));
        }
        let image = read_nifti(&resolved).map_err(|e| {
            SceneProblem::new(
                SceneErrorKind::Image,
                child(path, "path"),
                format!("cannot read the image: {e}"),
            )
        })?;
        // Gray values are the level set: NaN or infinite ones (stored so, or float64 beyond
        // the float32 range) would make it meaningless where they are sampled.
        let data = image.data();
        if let Some(first) = data.iter().position(|v| !v.is_finite()) {
            let [nx, ny, _] = image.dims();
            let count = data.iter().filter(|v| !v.is_finite()).count();
            return Err(SceneProblem::new(
                SceneErrorKind::Image,
                child(path, "path"),
                format!(
                    "the image {} has {count} gray value(s) that are not finite numbers, the first {} at voxel \
                     ({}, {}, {}): the level set needs finite gray values",
                    resolved.display(),
                    data[first],
                    first % nx,
                    first / nx % ny,
                    first / (nx * ny)
                ),
            ));
        }
        Ok(image)
    }

    /// The body as the run sees it, per `geometry.levelset`: nodal interpolation or the
    /// average on [`Scene::space`] (docs/model.md (M23), (M24); for a top-level image: of its gray
    /// values minus the threshold, otherwise of the indicator, (M25)), or the exact level set.
    pub fn discrete_level_set(&self) -> Result<BodyLevelSet, SceneError> {
        self.body_problem().map_err(|p| self.error(p))
    }

    pub(crate) fn body_problem(&self) -> Result<BodyLevelSet, SceneProblem> {
        let exact = self.level_set_problem()?;
        match self.geometry.levelset {
            LevelSetMethod::Exact => Ok(BodyLevelSet::Exact(exact)),
            LevelSetMethod::Nodal => Ok(BodyLevelSet::Discrete(Box::new(DiscreteLevelSet::interpolate(
                self.space_problem()?,
                &exact,
            )))),
            LevelSetMethod::Average => {
                let space = self.space_problem()?;
                let order = self.geometry.average_order;
                let averaged = match &self.geometry.shape {
                    Shape::Image { path, threshold } => {
                        let image = self.read_image(path, "geometry")?;
                        DiscreteLevelSet::image_average(space, &image, *threshold, order)
                    }
                    _ => DiscreteLevelSet::indicator_average(space, &exact, order),
                };
                averaged
                    .map(|d| BodyLevelSet::Discrete(Box::new(d)))
                    .map_err(|e| SceneProblem::invalid("geometry.average_order", e.to_string()))
            }
        }
    }

    /// The cut-cell rule of `[quadrature]`.
    pub fn quadrature(&self) -> Result<Box<dyn CutQuadrature>, SceneError> {
        quadrature_of(&self.quadrature).map_err(|p| self.error(p))
    }

    /// The dilatation of the run: `[mesh] dilatation` with `auto` resolved for the scene's
    /// material and degree ([`super::DilatationMethod::solver`]).
    pub fn dilatation(&self) -> immergrow_solver::Dilatation {
        self.mesh
            .dilatation
            .solver(self.material.model.lambda_over_mu(), self.mesh.degree)
    }

    /// Whether the run needs surface rules: an embedded condition, contact or a nutrient
    /// (its surface condition).
    pub fn needs_surface(&self) -> bool {
        self.boundary.surface.is_some() || self.contact.is_some() || self.nutrient.is_some()
    }

    /// The rigid obstacles of `[contact]` (none without it): a `plane` or `sphere` as the
    /// exact signed distance, any other shape through its level set, with the first-order
    /// distance −f/|∇f| as the gap.
    pub fn obstacles(&self) -> Result<Vec<Box<dyn Obstacle>>, SceneError> {
        let Some(contact) = &self.contact else {
            return Ok(Vec::new());
        };
        let mut out: Vec<Box<dyn Obstacle>> = Vec::new();
        let mut images = Images::new();
        for (i, shape) in contact.obstacles.iter().enumerate() {
            let path = element("contact.obstacles", i);
            let bad =
                |e: immergrow_contact::ContactError| self.error(SceneProblem::invalid(path.clone(), e.to_string()));
            out.push(match shape {
                Shape::Plane { point, normal } => Box::new(PlaneObstacle::new(*point, *normal).map_err(bad)?),
                Shape::Sphere { center, radius } => Box::new(SphereObstacle::new(*center, *radius).map_err(bad)?),
                other => Box::new(LevelSetObstacle::new(
                    self.shape_level_set(other, &path, &mut images)
                        .map_err(|p| self.error(p))?,
                )),
            });
        }
        Ok(out)
    }

    /// Degree per axis of the cell polynomials: the mesh degree for discrete level sets
    /// (which use their exact cell polynomial), `exact_degree` for the exact one.
    pub fn geometry_degree(&self) -> usize {
        match self.geometry.levelset {
            LevelSetMethod::Exact => self.geometry.exact_degree,
            _ => self.mesh.degree,
        }
    }

    /// The rule options of the run: geometry degree as [`Scene::geometry_degree`], mesh
    /// degree + 1 Gauss points per axis on inside cells, surface rules when needed.
    pub fn rule_options(&self) -> RuleOptions {
        RuleOptions {
            geometry_degree: self.geometry_degree(),
            interior_order: self.mesh.degree + 1,
            surface: self.needs_surface(),
        }
    }

    /// Classifies every cell and builds the cut-cell rules of the scene (its quadrature and
    /// [`Scene::rule_options`]).
    pub fn cell_rules(&self) -> Result<CellRules<3>, SceneError> {
        let method = self.quadrature()?;
        self.cell_rules_with(method.as_ref(), self.needs_surface())
    }

    /// As [`Scene::cell_rules`] with another cut-cell rule, surface rules on request.
    pub fn cell_rules_with(&self, method: &dyn CutQuadrature, surface: bool) -> Result<CellRules<3>, SceneError> {
        let body = self.discrete_level_set()?;
        self.cell_rules_for(&body, method, surface)
    }

    /// As [`Scene::cell_rules_with`] on a body level set built before (to time the rules
    /// alone, or to reuse the body).
    pub fn cell_rules_for(
        &self,
        body: &BodyLevelSet,
        method: &dyn CutQuadrature,
        surface: bool,
    ) -> Result<CellRules<3>, SceneError> {
        let grid = self.grid()?;
        let options = RuleOptions {
            surface,
            ..self.rule_options()
        };
        CellRules::build(&grid, body, method, options)
            .map_err(|e| self.error(SceneProblem::invalid("quadrature", e.to_string())))
    }

    /// The rules of a distributed run's process: the classification `kinds` of every cell
    /// (gathered from the processes) and the cut-cell rules of `cells` only (its slab; see
    /// [`CellRules::from_kinds`]).
    pub fn cell_rules_from_kinds(
        &self,
        body: &BodyLevelSet,
        method: &dyn CutQuadrature,
        surface: bool,
        kinds: Vec<CellKind>,
        cells: std::ops::Range<usize>,
    ) -> Result<CellRules<3>, SceneError> {
        let grid = self.grid()?;
        let options = RuleOptions {
            surface,
            ..self.rule_options()
        };
        CellRules::from_kinds(&grid, body, method, options, kinds, Some(cells))
            .map_err(|e| self.error(SceneProblem::invalid("quadrature", e.to_string())))
    }

    /// The classification of the cells `cells` of the scene's grid for `body` (no quadrature).
    pub fn cell_kinds_in(
        &self,
        body: &BodyLevelSet,
        cells: std::ops::Range<usize>,
    ) -> Result<Vec<CellKind>, SceneError> {
        let grid = self.grid()?;
        classify_cells_in(&grid, body, self.geometry_degree(), cells)
            .map_err(|e| self.error(SceneProblem::invalid("geometry", e.to_string())))
    }

    /// Cell and unknown counts of the scene on its mesh (classification only, no quadrature).
    pub fn census(&self) -> Result<Census, SceneError> {
        let space = self.space()?;
        let body = self.discrete_level_set()?;
        let kinds = self.classify(&body).map_err(|p| self.error(p))?;
        Ok(census_of(self, &space, &kinds))
    }

    pub(crate) fn classify(&self, body: &BodyLevelSet) -> Result<Vec<CellKind>, SceneProblem> {
        classify_cells(&self.grid_problem()?, body, self.geometry_degree())
            .map_err(|e| SceneProblem::invalid("geometry", e.to_string()))
    }
}

/// An evolving law whose points start from ϑ₀(X) of `[growth] theta0`, isotropic or along the
/// scene's fibre.
#[derive(Debug)]
struct StartingAt<L> {
    law: L,
    theta0: crate::scene::Expr,
    fibre: Option<[f64; 3]>,
}

impl<L: GrowthLaw> GrowthLaw for StartingAt<L> {
    fn update(
        &self,
        elastic: &dyn immergrow_material::Hyperelastic,
        c: &nalgebra::Matrix3<f64>,
        state_n: &GrowthState,
        x: [f64; 3],
        t: f64,
        dt: f64,
    ) -> Result<immergrow_material::GrowthUpdate, immergrow_material::MaterialError> {
        self.law.update(elastic, c, state_n, x, t, dt)
    }

    fn update_with_fields(
        &self,
        elastic: &dyn immergrow_material::Hyperelastic,
        c: &nalgebra::Matrix3<f64>,
        state_n: &GrowthState,
        fields: &[f64],
        x: [f64; 3],
        t: f64,
        dt: f64,
    ) -> Result<immergrow_material::GrowthUpdate, immergrow_material::MaterialError> {
        self.law.update_with_fields(elastic, c, state_n, fields, x, t, dt)
    }

    fn initial_state(&self, x: [f64; 3]) -> Result<GrowthState, immergrow_material::MaterialError> {
        let theta = self.theta0.eval(x, 0.0);
        let tensor = match self.fibre {
            Some(d) => GrowthTensor::transversely_isotropic(theta, nalgebra::Vector3::from(d))?,
            None => GrowthTensor::isotropic(theta)?,
        };
        Ok(GrowthState::new(tensor))
    }
}

impl Scene {
    /// The growth law of `[growth]` for a stage that runs the whole growth's load parameter
    /// from `t0` over `span` (t0 = 0, span = 1 in one stage): prescribed ϑ(X, t0 + span t),
    /// or the evolving law with its rate, threshold and ϑ₀.
    pub fn growth_law(&self, t0: f64, span: f64) -> Result<Box<dyn GrowthLaw>, SceneError> {
        let growth = self.growth.clone();
        let Some(e) = &self.growth.evolution else {
            return Ok(Box::new(PrescribedGrowth::new(move |x, t| {
                growth.theta_at(x, t0 + span * t)
            })));
        };
        let bad = |key: &str, err: immergrow_material::MaterialError| {
            self.error(SceneProblem::invalid(format!("growth.{key}"), err.to_string()))
        };
        let rate = GrowthRate::new(e.k0, e.theta_max, e.gamma).map_err(|err| bad("k0", err))?;
        let fibre = match self.growth.kind {
            GrowthKind::Fibre { fibre } => Some(fibre),
            GrowthKind::Isotropic => None,
        };
        let theta0 = e.theta0.clone();
        Ok(match self.growth.law {
            GrowthLawKind::StressDriven => {
                let law = StressDrivenGrowth::new(rate, e.p_crit.unwrap_or(0.0)).map_err(|err| bad("p_crit", err))?;
                Box::new(StartingAt { law, theta0, fibre })
            }
            GrowthLawKind::NutrientDriven => {
                let nutrient = self.nutrient.as_ref();
                let reference = nutrient.map_or(1.0, |n| n.reference_concentration());
                let necrotic = nutrient.map_or(0.0, |n| n.necrotic_threshold);
                let law = NutrientDrivenGrowth::new(rate, reference, e.c_crit.unwrap_or(0.0), necrotic)
                    .map_err(|err| bad("c_crit", err))?;
                Box::new(StartingAt { law, theta0, fibre })
            }
            _ => {
                let law = StrainDrivenFibreGrowth::new(rate, e.lambda_crit.unwrap_or(1.0))
                    .map_err(|err| bad("lambda_crit", err))?;
                Box::new(StartingAt { law, theta0, fibre })
            }
        })
    }
}

/// The [`CutQuadrature`] of a `[quadrature]` section.
pub(crate) fn quadrature_of(q: &Quadrature) -> Result<Box<dyn CutQuadrature>, SceneProblem> {
    let bad = |e: immergrow_quadrature::QuadratureError| {
        let key = if matches!(e, immergrow_quadrature::QuadratureError::DepthTooLarge { .. }) {
            "quadrature.depth"
        } else {
            "quadrature.order"
        };
        SceneProblem::invalid(key, e.to_string())
    };
    Ok(match *q {
        Quadrature::Saye { order } => Box::new(Saye::new(order).map_err(bad)?),
        Quadrature::Octree { depth, order } => Box::new(Octree::new(depth, order).map_err(bad)?),
        Quadrature::Indicator { order } => Box::new(Indicator::new(order).map_err(bad)?),
    })
}

/// The nodes of the active cells, ascending.
pub(crate) fn active_nodes(space: &LagrangeSpace<3>, kinds: &[CellKind]) -> Vec<usize> {
    let mut active = vec![false; space.n_nodes()];
    let mut nodes = vec![0; space.basis().n_local()];
    for (cell, kind) in kinds.iter().enumerate() {
        if *kind != CellKind::Outside {
            space.cell_nodes(cell, &mut nodes);
            for &n in &nodes {
                active[n] = true;
            }
        }
    }
    (0..space.n_nodes()).filter(|&n| active[n]).collect()
}

/// The active nodes on a box face.
pub(crate) fn active_face_nodes(space: &LagrangeSpace<3>, active: &[usize], face: BoxFace) -> Vec<usize> {
    let on_face: HashSet<usize> = space.face_nodes(face).into_iter().collect();
    active.iter().copied().filter(|n| on_face.contains(n)).collect()
}

fn census_of(scene: &Scene, space: &LagrangeSpace<3>, kinds: &[CellKind]) -> Census {
    let active = active_nodes(space, kinds);
    let mut constrained: HashSet<(usize, usize)> = HashSet::new();
    for face in &scene.boundary.symmetry {
        for n in active_face_nodes(space, &active, *face) {
            constrained.insert((n, face.axis()));
        }
    }
    for face in &scene.boundary.fixed {
        for n in active_face_nodes(space, &active, *face) {
            for c in 0..3 {
                constrained.insert((n, c));
            }
        }
    }
    Census {
        cells: kinds.len(),
        inside_cells: kinds.iter().filter(|k| **k == CellKind::Inside).count(),
        cut_cells: kinds.iter().filter(|k| **k == CellKind::Cut).count(),
        active_nodes: active.len(),
        dofs: 3 * active.len(),
        constrained_dofs: constrained.len(),
    }
}
