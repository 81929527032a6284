//! Validation of a typed scene: first every value on its own ([`values`]), then the body
//! against the mesh ([`body`]), each for a [`Purpose`]: a geometry checks the mesh, the body
//! and the quadrature only, a run everything. Each check returns the first problem, keyed by
//! its path.

use super::build::{active_nodes, quadrature_of, BodyLevelSet};
use super::error::SceneErrorKind;
use super::limits::{MAX_EVALUATIONS, MAX_GRID_NODES, MAX_ORDER};
use super::locate::{child, element, Problem, Written};
use super::{GrowthKind, LevelSetMethod, MaterialModel, Purpose, Scene, Shape, Stabilization};
use immergrow_geometry::{CellKind, LevelSet};
use immergrow_mesh::{BoxFace, LagrangeSpace};
use immergrow_quadrature::bernstein::MAX_DEGREE;

fn positive(key: &str, value: f64, what: &str) -> Result<(), Problem> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Problem::invalid(key, format!("{what} must be a positive number")).with_value(value))
    }
}

fn finite3(key: &str, v: [f64; 3]) -> Result<(), Problem> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(Problem::invalid(key, "every component must be a finite number").with_value(v))
    }
}

fn nonzero3(key: &str, v: [f64; 3], what: &str) -> Result<(), Problem> {
    finite3(key, v)?;
    if v.iter().any(|c| *c != 0.0) {
        Ok(())
    } else {
        Err(Problem::invalid(key, format!("{what} must not be the zero vector")).with_value(v))
    }
}

/// Checks every value that `purpose` uses and that can be checked without building the
/// geometry.
pub(crate) fn values(scene: &Scene, purpose: Purpose) -> Result<(), Problem> {
    mesh(scene)?;
    geometry_settings(scene)?;
    shape(&scene.geometry.shape, "geometry")?;
    quadrature(scene)?;
    if purpose == Purpose::Geometry {
        return Ok(());
    }
    surface_rules(scene)?;
    material(scene)?;
    growth(scene)?;
    boundary(scene)?;
    stabilization(scene)?;
    solver(scene)?;
    output(scene)?;
    contact(scene)?;
    stages(scene)
}

fn stages(scene: &Scene) -> Result<(), Problem> {
    let s = &scene.stages;
    if s.count == 0 {
        return Err(Problem::invalid("stages.count", "at least 1 stage is needed").with_value(0usize));
    }
    if let Some(t) = &s.targets {
        if t.len() != s.count {
            return Err(Problem::invalid(
                "stages.count",
                format!(
                    "`count` = {} disagrees with the {} `targets`; give one of them",
                    s.count,
                    t.len()
                ),
            )
            .with_value(s.count));
        }
        let increasing = t.windows(2).all(|w| w[0] < w[1]);
        if t.is_empty() || !increasing || t[0] <= 0.0 || t.last() != Some(&1.0) || t.iter().any(|v| !v.is_finite()) {
            return Err(Problem::invalid(
                "stages.targets",
                "the targets must increase strictly in (0, 1] and end at 1 (fractions of the total growth)",
            ));
        }
    }
    if s.count > 1 && scene.boundary.surface.is_some() {
        return Err(Problem::invalid(
            "stages.count",
            "staged growth with an embedded Dirichlet condition ([boundary.surface]) is not supported: \
             its data g(X, t) refers to the original surface",
        )
        .with_value(s.count));
    }
    Ok(())
}

fn contact(scene: &Scene) -> Result<(), Problem> {
    let Some(c) = &scene.contact else { return Ok(()) };
    positive("contact.penalty", c.penalty, "the penalty")?;
    positive("contact.tolerance", c.tolerance, "the penetration tolerance")?;
    if c.max_updates == 0 {
        return Err(Problem::invalid("contact.max_updates", "at least 1 update is needed").with_value(0usize));
    }
    if c.obstacles.is_empty() {
        return Err(Problem::invalid("contact.obstacles", "at least one obstacle is needed"));
    }
    for (i, o) in c.obstacles.iter().enumerate() {
        shape(o, &element("contact.obstacles", i))?;
    }
    if !scene.quadrature.has_surface_rule() {
        return Err(Problem::invalid(
            "quadrature.method",
            format!(
                "contact is integrated over the body's surface, and the `{}` rule has no surface rule",
                scene.quadrature.name()
            ),
        ));
    }
    Ok(())
}

fn mesh(scene: &Scene) -> Result<(), Problem> {
    let m = &scene.mesh;
    finite3("mesh.min", m.min)?;
    finite3("mesh.max", m.max)?;
    if let Some(a) = (0..3).find(|&a| m.min[a] >= m.max[a]) {
        return Err(Problem::invalid(
            "mesh.max",
            format!(
                "max must exceed min on every axis: on axis {} max = {} ≤ min = {}",
                ["x", "y", "z"][a],
                m.max[a],
                m.min[a]
            ),
        )
        .with_value(m.max));
    }
    if m.cells.contains(&0) {
        return Err(Problem::invalid("mesh.cells", "every axis needs at least 1 cell").with_value(m.cells));
    }
    if !(1..=3).contains(&m.degree) {
        return Err(
            Problem::invalid("mesh.degree", "the degree must be 1 (Q1), 2 (Q2) or 3 (Q3)").with_value(m.degree),
        );
    }
    // Nodes per axis and in all, in u128 (saturating: beyond the limit either way).
    let per_axis = m.cells.map(|c| c as u128 * m.degree as u128 + 1);
    let nodes = per_axis[0].saturating_mul(per_axis[1]).saturating_mul(per_axis[2]);
    if nodes > MAX_GRID_NODES as u128 {
        return Err(Problem::invalid(
            "mesh.cells",
            format!(
                "the grid has {} x {} x {} = {} nodes of degree {}, more than the {MAX_GRID_NODES} (2^24) a scene \
                 may have: a run keeps arrays over every node of the grid and indexes its tangent with 32-bit \
                 integers; use fewer cells",
                per_axis[0],
                per_axis[1],
                per_axis[2],
                count_words(nodes),
                m.degree
            ),
        )
        .with_value(m.cells));
    }
    scene.space_problem().map(|_| ())
}

/// A count as written in messages: exact below a million, else with three digits.
fn count_words(n: u128) -> String {
    if n < 1_000_000 {
        n.to_string()
    } else {
        format!("{:.3e}", n as f64)
    }
}

fn geometry_settings(scene: &Scene) -> Result<(), Problem> {
    let g = &scene.geometry;
    if g.levelset == LevelSetMethod::Average && g.average_order == 0 {
        return Err(Problem::invalid(
            "geometry.average_order",
            "the average needs at least 1 Gauss point per axis",
        )
        .with_value(g.average_order));
    }
    if g.levelset == LevelSetMethod::Average && g.average_order > MAX_ORDER {
        return Err(Problem::invalid(
            "geometry.average_order",
            format!("the average takes at most {MAX_ORDER} Gauss points per axis (see the limits of scene files)"),
        )
        .with_value(g.average_order));
    }
    if g.levelset == LevelSetMethod::Exact && !(1..=MAX_DEGREE).contains(&g.exact_degree) {
        return Err(Problem::invalid(
            "geometry.exact_degree",
            format!("the geometry degree must be between 1 and {MAX_DEGREE}"),
        )
        .with_value(g.exact_degree));
    }
    Ok(())
}

/// The numbers of a shape (and its parts); images are checked when the geometry is built.
fn shape(s: &Shape, path: &str) -> Result<(), Problem> {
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
                    Problem::invalid(key("semi_axes"), "every semi-axis must be a positive number")
                        .with_value(semi_axes),
                )
            }
        }
        Shape::Box { min, max } => {
            finite3(&key("min"), *min)?;
            finite3(&key("max"), *max)?;
            match (0..3).find(|&a| min[a] >= max[a]) {
                Some(a) => Err(Problem::invalid(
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
                return Err(Problem::invalid(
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
                return Err(Problem::invalid(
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
                shape(p, &element(&parts_key, i))?;
            }
            Ok(())
        }
        Shape::Image { path: file, threshold } => {
            if file.as_os_str().is_empty() {
                return Err(Problem::invalid(key("path"), "the image path is empty"));
            }
            if !threshold.is_finite() {
                return Err(
                    Problem::invalid(key("threshold"), "the threshold must be a finite number").with_value(threshold),
                );
            }
            Ok(())
        }
    }
}

fn quadrature(scene: &Scene) -> Result<(), Problem> {
    let order = scene.quadrature.order();
    if order == 0 {
        return Err(Problem::invalid("quadrature.order", "the order must be at least 1").with_value(0usize));
    }
    if order > MAX_ORDER {
        return Err(Problem::invalid(
            "quadrature.order",
            format!("the order must be at most {MAX_ORDER} Gauss points (see the limits of scene files)"),
        )
        .with_value(order));
    }
    quadrature_of(&scene.quadrature).map(|_| ())
}

/// A rule with surface rules where the run needs them.
fn surface_rules(scene: &Scene) -> Result<(), Problem> {
    if scene.needs_surface() && !scene.quadrature.has_surface_rule() {
        return Err(Problem::invalid(
            "quadrature.method",
            "the indicator method has no surface rule, which [boundary.surface] needs; use saye or octree",
        )
        .with_value(scene.quadrature.name()));
    }
    Ok(())
}

fn material(scene: &Scene) -> Result<(), Problem> {
    match scene.material.model {
        MaterialModel::NeoHookean { lambda, mu } => {
            if !(lambda.is_finite() && lambda >= 0.0) {
                return Err(Problem::invalid("material.lambda", "lambda must be a number ≥ 0").with_value(lambda));
            }
            positive("material.mu", mu, "the shear modulus mu")
        }
        MaterialModel::NearlyIncompressible { mu, kappa } => {
            positive("material.mu", mu, "the shear modulus mu")?;
            positive("material.kappa", kappa, "the bulk modulus kappa")
        }
    }
}

fn growth(scene: &Scene) -> Result<(), Problem> {
    match scene.growth.kind {
        GrowthKind::Isotropic => Ok(()),
        GrowthKind::Fibre { fibre } => nonzero3("growth.fibre", fibre, "the fibre direction"),
    }
}

fn boundary(scene: &Scene) -> Result<(), Problem> {
    let b = &scene.boundary;
    for (key, faces) in [("boundary.symmetry", &b.symmetry), ("boundary.fixed", &b.fixed)] {
        for (i, face) in faces.iter().enumerate() {
            if faces[..i].contains(face) {
                return Err(Problem::invalid(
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

fn stabilization(scene: &Scene) -> Result<(), Problem> {
    match scene.stabilization {
        Stabilization::GhostPenalty { gamma } => {
            positive("stabilization.gamma", gamma, "the ghost-penalty factor gamma")
        }
        Stabilization::Alpha { alpha } => {
            if alpha.is_finite() && alpha > 0.0 && alpha < 1.0 {
                Ok(())
            } else {
                Err(
                    Problem::invalid("stabilization.alpha", "alpha must lie strictly between 0 and 1")
                        .with_value(alpha),
                )
            }
        }
        Stabilization::None => Ok(()),
    }
}

fn solver(scene: &Scene) -> Result<(), Problem> {
    let s = &scene.solver;
    if s.load_steps == 0 {
        return Err(Problem::invalid("solver.load_steps", "at least 1 load step is needed").with_value(0usize));
    }
    positive("solver.tolerance", s.tolerance, "the tolerance")?;
    if s.max_iterations == 0 {
        return Err(
            Problem::invalid("solver.max_iterations", "at least 1 Newton iteration is needed").with_value(0usize),
        );
    }
    if !scene.has_symmetric_tangent() && matches!(s.linear, super::LinearMethod::Cholesky | super::LinearMethod::Cg) {
        return Err(Problem::invalid(
            "solver.linear",
            format!(
                "\"{}\" needs a symmetric tangent, and [boundary.surface] method = \"nitsche\" makes it \
                 unsymmetric: use \"auto\" or \"lu\" (LU), \"petsc\", or the \"penalty\" method",
                s.linear.name()
            ),
        ));
    }
    let p = &scene.solver.petsc;
    if !(p.rtol > 0.0 && p.rtol < 1.0) {
        return Err(
            Problem::invalid("solver.petsc.rtol", "the relative tolerance must lie in (0, 1)").with_value(p.rtol),
        );
    }
    if p.max_iterations == 0 {
        return Err(
            Problem::invalid("solver.petsc.max_iterations", "at least 1 iteration is needed").with_value(0usize),
        );
    }
    if !(p.reuse_factor >= 0.0 && p.reuse_factor.is_finite()) {
        return Err(
            Problem::invalid("solver.petsc.reuse_factor", "must be a non-negative number").with_value(p.reuse_factor),
        );
    }
    for name in p.options.keys() {
        if name.is_empty() || name.starts_with('-') || name.contains(char::is_whitespace) {
            return Err(Problem::invalid(
                child("solver.petsc.options", name),
                "write PETSc option names without the leading '-' and without spaces",
            ));
        }
    }
    // After the PETSc settings, so that a build without PETSc still checks them.
    if s.linear == super::LinearMethod::Petsc && !cfg!(feature = "petsc") {
        return Err(Problem::invalid(
            "solver.linear",
            "\"petsc\" needs immergrow built with the `petsc` feature (PETSc and MPI installed)",
        ));
    }
    Ok(())
}

fn output(scene: &Scene) -> Result<(), Problem> {
    let o = &scene.output;
    if o.dir.as_os_str().is_empty() {
        return Err(Problem::invalid("output.dir", "the output directory is empty"));
    }
    let (min, max) = (scene.mesh.min, scene.mesh.max);
    for (i, p) in o.probes.iter().enumerate() {
        let key = element("output.probes", i);
        finite3(&key, *p)?;
        if (0..3).any(|a| p[a] < min[a] || p[a] > max[a]) {
            return Err(Problem::invalid(
                key,
                format!(
                    "the probe lies outside the mesh box {} to {}",
                    min.written(),
                    max.written()
                ),
            )
            .with_value(p));
        }
    }
    Ok(())
}

/// Where a shape may be: nowhere, inside a box, or unbounded.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Extent {
    Empty,
    Bounded([f64; 3], [f64; 3]),
    Unbounded,
}

/// A box that holds the shape (images count as unbounded: their extent needs the file).
fn extent(s: &Shape) -> Extent {
    let around = |c: [f64; 3], r: [f64; 3]| {
        Extent::Bounded(
            std::array::from_fn(|a| c[a] - r[a]),
            std::array::from_fn(|a| c[a] + r[a]),
        )
    };
    match s {
        Shape::Sphere { center, radius } => around(*center, [*radius; 3]),
        Shape::Ellipsoid { center, semi_axes } => around(*center, *semi_axes),
        Shape::Box { min, max } => Extent::Bounded(*min, *max),
        Shape::Torus {
            center,
            major_radius,
            minor_radius,
            ..
        } => around(*center, [major_radius + minor_radius; 3]),
        Shape::Cylinder { .. } | Shape::Plane { .. } | Shape::Image { .. } => Extent::Unbounded,
        Shape::Union { parts } => parts.iter().map(extent).fold(Extent::Empty, |acc, e| match (acc, e) {
            (Extent::Unbounded, _) | (_, Extent::Unbounded) => Extent::Unbounded,
            (Extent::Empty, e) | (e, Extent::Empty) => e,
            (Extent::Bounded(l1, h1), Extent::Bounded(l2, h2)) => Extent::Bounded(
                std::array::from_fn(|a| l1[a].min(l2[a])),
                std::array::from_fn(|a| h1[a].max(h2[a])),
            ),
        }),
        Shape::Intersection { parts } => parts
            .iter()
            .map(extent)
            .fold(Extent::Unbounded, |acc, e| match (acc, e) {
                (Extent::Empty, _) | (_, Extent::Empty) => Extent::Empty,
                (Extent::Unbounded, e) | (e, Extent::Unbounded) => e,
                (Extent::Bounded(l1, h1), Extent::Bounded(l2, h2)) => {
                    let lo: [f64; 3] = std::array::from_fn(|a| l1[a].max(l2[a]));
                    let hi: [f64; 3] = std::array::from_fn(|a| h1[a].min(h2[a]));
                    if (0..3).all(|a| lo[a] < hi[a]) {
                        Extent::Bounded(lo, hi)
                    } else {
                        Extent::Empty
                    }
                }
            }),
        Shape::Difference { parts } => parts.first().map_or(Extent::Empty, extent),
    }
}

/// The key that best locates the whole body in the file.
fn body_key(s: &Shape) -> &'static str {
    match s {
        Shape::Sphere { .. } | Shape::Ellipsoid { .. } | Shape::Torus { .. } => "geometry.center",
        Shape::Box { .. } => "geometry.min",
        Shape::Cylinder { .. } | Shape::Plane { .. } => "geometry.point",
        Shape::Union { .. } | Shape::Intersection { .. } | Shape::Difference { .. } => "geometry.parts",
        Shape::Image { .. } => "geometry.path",
    }
}

/// Checks the body against the mesh: it meets the box and is not empty on the mesh; for a
/// run also that ϑ and the surface data are finite (ϑ positive) on it, the constrained faces
/// touch it and no rigid motion is left free.
pub(crate) fn body(scene: &Scene, purpose: Purpose) -> Result<(), Problem> {
    let shape = &scene.geometry.shape;
    let (min, max) = (scene.mesh.min, scene.mesh.max);
    match extent(shape) {
        Extent::Empty => {
            return Err(Problem::new(
                SceneErrorKind::Geometry,
                body_key(shape),
                "the body is empty: the parts of an intersection do not overlap",
            ))
        }
        Extent::Bounded(lo, hi) if (0..3).any(|a| hi[a] <= min[a] || lo[a] >= max[a]) => {
            return Err(Problem::new(
                SceneErrorKind::Geometry,
                body_key(shape),
                format!(
                    "the body lies outside the mesh box {} to {}: it is contained in {} to {}",
                    min.written(),
                    max.written(),
                    lo.written(),
                    hi.written()
                ),
            ))
        }
        _ => {}
    }
    body_cost(scene)?;
    let body = scene.body_problem()?;
    let kinds = scene.classify(&body)?;
    if kinds.iter().all(|k| *k == CellKind::Outside) {
        let h = scene.grid_problem()?.cell_size();
        return Err(Problem::new(
            SceneErrorKind::Geometry,
            "geometry",
            format!(
                "the body is empty on this mesh: no cell is inside or cut (an empty shape, or one smaller than \
                 the cells of size {})",
                h.written()
            ),
        ));
    }
    if purpose == Purpose::Geometry {
        return Ok(());
    }
    let space = scene.space_problem()?;
    let active = active_nodes(&space, &kinds);
    fields_on_body(scene, &space, &active, &body)?;
    faces_touch_body(scene, &body, &kinds)?;
    rigid_motions(scene)
}

/// The cost of one evaluation of a shape's level set: its primitive shapes.
fn shape_cost(s: &Shape) -> u128 {
    match s {
        Shape::Union { parts } | Shape::Intersection { parts } | Shape::Difference { parts } => {
            parts.iter().map(shape_cost).sum::<u128>().max(1)
        }
        _ => 1,
    }
}

/// Units of work of classifying one cell besides its polynomial's coefficients: locating
/// it and converting its polynomial, about a microsecond.
const CLASSIFY: u128 = 256;

/// Units of work of one Gauss point of the average (docs/model.md (M24)) besides the level set and the basis
/// functions (about 300 ns).
const AVERAGE_POINT: u128 = 64;

/// Rejects a body whose building and classification would exceed [`MAX_EVALUATIONS`] units
/// of work (one unit about 4 ns, measured on the release build): the level set at every
/// node (nodal) or at the Gauss points of every cell with the (p + 1)³ basis functions there
/// (average, some 400 ns a point for Q1), and the classification of every cell (a discrete
/// level set from its coefficients; the analytic one interpolated at (d + 1)³ points for
/// `exact_degree` d, then converted to Bernstein form, some 4 (d + 1)⁴ units: 14 ms a cell
/// at d = 31).
fn body_cost(scene: &Scene) -> Result<(), Problem> {
    let space = scene.space_problem()?;
    let nodes = space.n_nodes() as u128;
    let cells = space.grid().n_cells() as u128;
    let shapes = shape_cost(&scene.geometry.shape);
    let basis = (scene.mesh.degree as u128 + 1).pow(3);
    let g = &scene.geometry;
    let (evaluations, key, what, advice) = match g.levelset {
        LevelSetMethod::Nodal => (
            nodes * shapes + cells * (basis + CLASSIFY),
            "mesh.cells",
            format!(
                "{} nodes x {shapes} shape(s), {} cells to classify",
                count_words(nodes),
                count_words(cells)
            ),
            "use fewer cells",
        ),
        LevelSetMethod::Average => {
            let order = g.average_order as u128;
            (
                cells * order.pow(3) * (AVERAGE_POINT + 4 * basis + shapes) + cells * (basis + CLASSIFY),
                "geometry.average_order",
                format!(
                    "{} cells x {order}^3 Gauss points, each with {shapes} shape(s) and {basis} basis functions",
                    count_words(cells)
                ),
                "use a lower average_order or fewer cells",
            )
        }
        LevelSetMethod::Exact => {
            let d1 = g.exact_degree as u128 + 1;
            (
                cells * (d1.pow(3) * shapes + 4 * d1.pow(4) + CLASSIFY),
                "geometry.exact_degree",
                format!(
                    "{} cells x ({d1}^3 interpolation points x {shapes} shape(s) + 4 x {d1}^4 to convert them)",
                    count_words(cells)
                ),
                "use a lower exact_degree or fewer cells",
            )
        }
    };
    if evaluations > MAX_EVALUATIONS as u128 {
        return Err(Problem::invalid(
            key,
            format!(
                "building the body on this mesh takes about {} units of work ({what}), more than the {} \
                 (2^32) validation allows; {advice}",
                count_words(evaluations),
                count_words(MAX_EVALUATIONS as u128)
            ),
        ));
    }
    Ok(())
}

/// ϑ > 0 and finite, and finite surface displacements, at the active nodes inside the body
/// as the run sees it; at most [`MAX_EVALUATIONS`] operations of the expressions.
fn fields_on_body(
    scene: &Scene,
    space: &LagrangeSpace<3>,
    active: &[usize],
    body: &BodyLevelSet,
) -> Result<(), Problem> {
    let steps = scene.solver.load_steps.max(1);
    let uses_t = scene.growth.theta.uses_t();
    let times = if uses_t { steps } else { 1 };
    // The level set at a node: a discrete one's coefficient there (its basis is
    // interpolatory), which costs nothing, unlike locating the node and evaluating its cell.
    let at_node = |n: usize| match body {
        BodyLevelSet::Discrete(d) => d.coeffs().get(n).copied().unwrap_or(f64::NEG_INFINITY),
        BodyLevelSet::Exact(e) => e.value(space.node_coords(n)),
    };
    // The nodes in the body, counted first to bound the work, then visited.
    let inside = || {
        active
            .iter()
            .filter(|&&n| at_node(n) >= 0.0)
            .map(|&n| space.node_coords(n))
    };
    let n = inside().count() as u128;
    let theta_cost = n
        .saturating_mul(times as u128)
        .saturating_mul(scene.growth.theta.size() as u128);
    if theta_cost > MAX_EVALUATIONS as u128 {
        let (key, what) = if uses_t {
            ("solver.load_steps", format!(" at each of the {steps} load steps"))
        } else {
            ("growth.theta", String::new())
        };
        return Err(Problem::invalid(
            key,
            format!(
                "checking theta at the {} nodes in the body{what} takes {} operations of the expression, more than \
                 the {} (2^32) validation allows; use fewer load steps, fewer cells or a shorter expression",
                count_words(n),
                count_words(theta_cost),
                count_words(MAX_EVALUATIONS as u128)
            ),
        ));
    }
    if let Some(surface) = &scene.boundary.surface {
        let size: u128 = surface.displacement.iter().map(|u| u.size() as u128).sum();
        if n.saturating_mul(size) > MAX_EVALUATIONS as u128 {
            return Err(Problem::invalid(
                "boundary.surface.displacement",
                format!(
                    "checking the displacement at the {} nodes in the body takes {} operations of its expressions, \
                     more than the {} (2^32) validation allows; use fewer cells or shorter expressions",
                    count_words(n),
                    count_words(n.saturating_mul(size)),
                    count_words(MAX_EVALUATIONS as u128)
                ),
            ));
        }
    }
    for x in inside() {
        for k in 1..=times {
            let t = if uses_t { k as f64 / steps as f64 } else { 1.0 };
            let theta = scene.growth.theta_at(x, t);
            if !(theta.is_finite() && theta > 0.0) {
                return Err(Problem::invalid(
                    "growth.theta",
                    format!(
                        "theta must be positive and finite in the body, but at X = {}, t = {t} it is {theta}",
                        x.written()
                    ),
                ));
            }
        }
        if let Some(surface) = &scene.boundary.surface {
            for (c, u) in surface.displacement.iter().enumerate() {
                let value = u.eval(x, 1.0);
                if !value.is_finite() {
                    return Err(Problem::invalid(
                        element("boundary.surface.displacement", c),
                        format!(
                            "the displacement must be finite in the body, but at X = {}, t = 1 it is {value}",
                            x.written()
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// Whether the body reaches the box face: some cell on the face has a positive Bernstein
/// coefficient of its level set on that face (exact for a one-signed face restriction,
/// conservative otherwise).
fn face_touches_body(scene: &Scene, body: &BodyLevelSet, kinds: &[CellKind], face: BoxFace) -> Result<bool, Problem> {
    let grid = scene.grid_problem()?;
    let layer = if face.side() == 0 {
        0
    } else {
        grid.cells_per_axis()[face.axis()] - 1
    };
    for (cell, kind) in kinds.iter().enumerate() {
        if *kind == CellKind::Outside || grid.cell_multi_index(cell)[face.axis()] != layer {
            continue;
        }
        if *kind == CellKind::Inside {
            return Ok(true);
        }
        let (lo, hi) = grid.cell_box(cell);
        let poly = body
            .restrict(lo, hi, scene.geometry_degree())
            .map_err(|e| Problem::invalid("geometry", e.to_string()))?;
        if poly.face(face.axis(), face.side()).bounds().1 > 0.0 {
            return Ok(true);
        }
    }
    Ok(false)
}

fn faces_touch_body(scene: &Scene, body: &BodyLevelSet, kinds: &[CellKind]) -> Result<(), Problem> {
    let b = &scene.boundary;
    for (key, faces, what) in [
        ("boundary.symmetry", &b.symmetry, "a symmetry plane"),
        ("boundary.fixed", &b.fixed, "a fixed face"),
    ] {
        for (i, face) in faces.iter().enumerate() {
            if !face_touches_body(scene, body, kinds, *face)? {
                return Err(Problem::invalid(
                    element(key, i),
                    format!("the box face {face} does not touch the body, so it cannot be {what}"),
                )
                .with_value(face.to_string()));
            }
        }
    }
    Ok(())
}

/// Without a fixed face or a surface condition, symmetry planes normal to all three axes are
/// needed: a plane normal to axis a stops the translation along a and the rotations about
/// the other two axes.
fn rigid_motions(scene: &Scene) -> Result<(), Problem> {
    let b = &scene.boundary;
    if !b.fixed.is_empty() || b.surface.is_some() {
        return Ok(());
    }
    let free: Vec<&str> = (0..3)
        .filter(|&a| !b.symmetry.iter().any(|f| f.axis() == a))
        .map(|a| ["x", "y", "z"][a])
        .collect();
    if free.is_empty() {
        return Ok(());
    }
    Err(Problem::invalid(
        "boundary.symmetry",
        format!(
            "the body is free to move rigidly: no symmetry plane is normal to {}, no face is fixed and there \
             is no [boundary.surface]; add symmetry planes (x_min, y_min, z_min, ...), `fixed` faces or a surface \
             condition",
            free.join(", ")
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extents_of_csg() {
        let ball = |c: f64| Shape::Sphere {
            center: [c, 0.0, 0.0],
            radius: 1.0,
        };
        assert_eq!(
            extent(&Shape::Intersection {
                parts: vec![ball(0.0), ball(3.0)]
            }),
            Extent::Empty
        );
        assert_eq!(
            extent(&Shape::Union {
                parts: vec![ball(0.0), ball(3.0)]
            }),
            Extent::Bounded([-1.0, -1.0, -1.0], [4.0, 1.0, 1.0])
        );
        let plane = Shape::Plane {
            point: [0.0; 3],
            normal: [1.0, 0.0, 0.0],
        };
        assert_eq!(
            extent(&Shape::Intersection {
                parts: vec![plane.clone(), ball(3.0)]
            }),
            Extent::Bounded([2.0, -1.0, -1.0], [4.0, 1.0, 1.0])
        );
        assert_eq!(
            extent(&Shape::Union {
                parts: vec![plane, ball(3.0)]
            }),
            Extent::Unbounded
        );
    }
}
