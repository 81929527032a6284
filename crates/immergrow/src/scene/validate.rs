//! Validation of a typed scene: first every value on its own ([`values`]: each section's
//! `validate` in `section/*.rs`, and the checks that need several sections), then the body
//! against the mesh ([`body`]), each for a [`Purpose`]: a geometry checks the mesh, the body
//! and the quadrature only, a run everything. Each check returns the first problem, keyed by
//! its path.

use super::build::{active_nodes, BodyLevelSet};
use super::convert::count_words;
use super::error::SceneErrorKind;
use super::limits::MAX_EVALUATIONS;
use super::locate::{element, SceneProblem, Written};
use super::section::{
    boundary, contact, geometry, growth, material, mesh, nutrient, output, quadrature, solver, stabilization, stages,
    time,
};
use super::{LevelSetMethod, Purpose, Scene, Shape};
use immergrow_geometry::{CellKind, LevelSet};
use immergrow_mesh::{BoxFace, LagrangeSpace};

/// Checks every value that `purpose` uses and that can be checked without building the
/// geometry.
pub(crate) fn values(scene: &Scene, purpose: Purpose) -> Result<(), SceneProblem> {
    mesh::validate(scene)?;
    geometry::validate(scene)?;
    quadrature::validate(scene)?;
    if purpose == Purpose::Geometry {
        return Ok(());
    }
    surface_rules(scene)?;
    material::validate(scene)?;
    growth::validate(scene)?;
    boundary::validate(scene)?;
    stabilization::validate(scene)?;
    // [time] before [solver]: its steps are the solver's load steps.
    time::validate(scene)?;
    solver::validate(scene)?;
    output::validate(scene)?;
    contact::validate(scene)?;
    nutrient::validate(scene)?;
    nutrient_driven_growth(scene)?;
    contact_surface_rule(scene)?;
    stages::validate(scene)?;
    evolving_growth(scene)?;
    stages_without_surface_condition(scene)
}

/// `law = "nutrient_driven"` reads `[nutrient]`, whose reference concentration (c∞ or
/// c_far) must be positive.
fn nutrient_driven_growth(scene: &Scene) -> Result<(), SceneProblem> {
    let driven = scene.growth.law == crate::scene::GrowthLawKind::NutrientDriven;
    match &scene.nutrient {
        None if driven => Err(SceneProblem::invalid(
            "growth.law",
            "law = \"nutrient_driven\" grows where the nutrient of [nutrient] reaches: the scene needs a [nutrient] table",
        )),
        None => Ok(()),
        Some(n) => {
            let reference = n.reference_concentration();
            if driven && (reference.is_nan() || reference <= 0.0) {
                let key = match n.supply {
                    immergrow_solver::NutrientSupply::SurfaceValue { .. } => "nutrient.surface_value",
                    immergrow_solver::NutrientSupply::Exchange { .. } => "nutrient.far_value",
                };
                return Err(SceneProblem::invalid(
                    key,
                    "nutrient-driven growth measures c against this concentration: it must be positive",
                )
                .with_value(n.reference_concentration()));
            }
            Ok(())
        }
    }
}

/// Contact needs a rule with a surface rule.
fn contact_surface_rule(scene: &Scene) -> Result<(), SceneProblem> {
    if scene.contact.is_none() {
        return Ok(());
    }
    if !scene.quadrature.has_surface_rule() {
        return Err(SceneProblem::invalid(
            "quadrature.method",
            format!(
                "contact is integrated over the body's surface, and the `{}` rule has no surface rule",
                scene.quadrature.name()
            ),
        ));
    }
    Ok(())
}

/// An evolving law's ϑ₀ in (0, ϑ_max) at the `n` nodes `nodes` in the body (and the surface
/// data finite there, as for prescribed growth).
fn initial_theta_on_body(
    scene: &Scene,
    e: &crate::scene::section::growth::Evolution,
    nodes: impl Iterator<Item = [f64; 3]>,
    n: u128,
) -> Result<(), SceneProblem> {
    if n.saturating_mul(e.theta0.size() as u128) > MAX_EVALUATIONS as u128 {
        return Err(SceneProblem::invalid(
            "growth.theta0",
            format!(
                "checking theta0 at the {} nodes in the body takes more than the {} (2^32) operations validation \
                 allows; use fewer cells or a shorter expression",
                count_words(n),
                count_words(MAX_EVALUATIONS as u128)
            ),
        ));
    }
    for x in nodes {
        let theta0 = e.theta0.eval(x, 0.0);
        if !(theta0.is_finite() && theta0 > 0.0 && theta0 < e.theta_max) {
            return Err(SceneProblem::invalid(
                "growth.theta0",
                format!(
                    "theta0 must lie in (0, theta_max = {}) in the body, but at X = {} it is {theta0}",
                    e.theta_max,
                    x.written()
                ),
            ));
        }
        if let Some(surface) = &scene.boundary.surface {
            for (c, u) in surface.displacement.iter().enumerate() {
                if !u.eval(x, 1.0).is_finite() {
                    return Err(SceneProblem::invalid(
                        element("boundary.surface.displacement", c),
                        format!("the surface displacement is not finite at X = {}", x.written()),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// With `[time]` and `[stages]`, every stage's share of the time takes a whole number of the
/// time steps.
fn evolving_growth(scene: &Scene) -> Result<(), SceneProblem> {
    let Some(time) = scene.time else { return Ok(()) };
    for k in 1..=scene.stages.count {
        let share = time.steps as f64 * (scene.stages.end_of(k) - scene.stages.end_of(k - 1));
        if (share - share.round()).abs() > 1e-9 * time.steps as f64 || share.round() < 1.0 {
            return Err(SceneProblem::invalid(
                "time.steps",
                format!(
                    "stage {k} covers {:.6} of the {} time steps: every stage boundary must fall on a step \
                     boundary (choose `steps` as a multiple of the stages, or matching `stages.targets`)",
                    share, time.steps
                ),
            )
            .with_value(time.steps));
        }
    }
    Ok(())
}

/// Staged growth and an embedded Dirichlet condition do not go together.
fn stages_without_surface_condition(scene: &Scene) -> Result<(), SceneProblem> {
    let s = &scene.stages;
    if s.count > 1 && scene.boundary.surface.is_some() {
        return Err(SceneProblem::invalid(
            "stages.count",
            "staged growth with an embedded Dirichlet condition ([boundary.surface]) is not supported: \
             its data g(X, t) refers to the original surface",
        )
        .with_value(s.count));
    }
    Ok(())
}

/// A rule with surface rules where the run needs them.
fn surface_rules(scene: &Scene) -> Result<(), SceneProblem> {
    if scene.needs_surface() && !scene.quadrature.has_surface_rule() {
        return Err(SceneProblem::invalid(
            "quadrature.method",
            "the indicator method has no surface rule, which [boundary.surface], [contact] and [nutrient] need; use \
             saye or octree",
        )
        .with_value(scene.quadrature.name()));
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
pub(crate) fn body(scene: &Scene, purpose: Purpose) -> Result<(), SceneProblem> {
    let shape = &scene.geometry.shape;
    let (min, max) = (scene.mesh.min, scene.mesh.max);
    match extent(shape) {
        Extent::Empty => {
            return Err(SceneProblem::new(
                SceneErrorKind::Geometry,
                body_key(shape),
                "the body is empty: the parts of an intersection do not overlap",
            ))
        }
        Extent::Bounded(lo, hi) if (0..3).any(|a| hi[a] <= min[a] || lo[a] >= max[a]) => {
            return Err(SceneProblem::new(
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
        return Err(SceneProblem::new(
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
fn body_cost(scene: &Scene) -> Result<(), SceneProblem> {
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
        return Err(SceneProblem::invalid(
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
) -> Result<(), SceneProblem> {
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
        return Err(SceneProblem::invalid(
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
            return Err(SceneProblem::invalid(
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
    if let Some(e) = &scene.growth.evolution {
        return initial_theta_on_body(scene, e, inside(), n);
    }
    for x in inside() {
        for k in 1..=times {
            let t = if uses_t { k as f64 / steps as f64 } else { 1.0 };
            let theta = scene.growth.theta_at(x, t);
            if !(theta.is_finite() && theta > 0.0) {
                return Err(SceneProblem::invalid(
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
                    return Err(SceneProblem::invalid(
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
fn face_touches_body(
    scene: &Scene,
    body: &BodyLevelSet,
    kinds: &[CellKind],
    face: BoxFace,
) -> Result<bool, SceneProblem> {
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
            .map_err(|e| SceneProblem::invalid("geometry", e.to_string()))?;
        if poly.face(face.axis(), face.side()).bounds().1 > 0.0 {
            return Ok(true);
        }
    }
    Ok(false)
}

fn faces_touch_body(scene: &Scene, body: &BodyLevelSet, kinds: &[CellKind]) -> Result<(), SceneProblem> {
    let b = &scene.boundary;
    for (key, faces, what) in [
        ("boundary.symmetry", &b.symmetry, "a symmetry plane"),
        ("boundary.fixed", &b.fixed, "a fixed face"),
    ] {
        for (i, face) in faces.iter().enumerate() {
            if !face_touches_body(scene, body, kinds, *face)? {
                return Err(SceneProblem::invalid(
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
fn rigid_motions(scene: &Scene) -> Result<(), SceneProblem> {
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
    Err(SceneProblem::invalid(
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
