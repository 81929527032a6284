//! After the last stage: the probes (displacement from the original position, ϑ, σ), the
//! deformed volume, the errors against the growing-sphere reference when the scene is that
//! benchmark, and the quadrature points.

use super::setup::{Carried, RunContext, StageSetup};
use super::stage::Solved;
use super::summary::{Errors, ProbeSummary};
use super::{Run, RunError, PROBE_BOUNDARY_TOLERANCE, PROBE_REACH_CELLS};
use crate::benchmarks::growing_sphere::{GrowingSphere, Growth as RadialGrowth, RadialSolution};
use crate::output::write_quadrature_points;
use crate::scene::{GrowthKind, MaterialModel, Scene, Shape};
use immergrow_geometry::LevelSet;
use immergrow_material::{GrowthLaw, Hyperelastic};
use immergrow_solver::Problem;

impl Run<'_> {
    /// Probes, volume, errors and quadrature points of the last stage's solution.
    pub(super) fn report<H: Hyperelastic + Sync + Send + Clone + 'static>(
        &mut self,
        context: &RunContext,
        setup: &StageSetup<H>,
        problem: &Problem<'_, H, Box<dyn GrowthLaw>>,
        carried: &Carried,
        solved: &Solved,
    ) -> Result<(), RunError> {
        let scene = self.scene;
        let u = &solved.displacement;
        // The radial reference holds for any number of stages (it is the same final state);
        // the L² error is computed on the last stage's reference configuration, so only for
        // one.
        let reference = sphere_reference(scene);
        self.summary.probes = probes(scene, context, problem, carried, u, reference.as_ref())?;
        self.summary.volume.deformed = self.summary.stages.last().map_or(0.0, |s| s.volume.deformed);
        if let Some(s) = reference.as_ref().filter(|_| context.stages == 1) {
            let exact = |x: [f64; 3]| {
                let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
                if r == 0.0 {
                    return [0.0; 3];
                }
                let ur = s.displacement(r.min(s.problem().radius()));
                [ur * x[0] / r, ur * x[1] / r, ur * x[2] / r]
            };
            let (err, norm) = problem.l2_error_squared(u, &exact)?;
            self.summary.errors = Some(Errors {
                l2_displacement: err.sqrt(),
                l2_relative: (err / norm).sqrt(),
            });
        }
        if scene.output.vtk {
            let piece = self.comm.map(|c| (c.rank(), c.size()));
            let growth = setup.history.as_ref().map(|history| crate::output::PointGrowth {
                history,
                isotropic: scene.growth.is_isotropic(),
            });
            write_quadrature_points(
                &setup.rules,
                problem.cells(),
                self.out_dir,
                piece,
                &mut self.output.files,
                growth.as_ref(),
            )?;
        }
        Ok(())
    }
}

/// The scene's probes at the solution `u` of the last stage, with the radial reference's
/// displacement when it applies.
fn probes<H: Hyperelastic + Sync + Send + Clone + 'static>(
    scene: &Scene,
    context: &RunContext,
    problem: &Problem<'_, H, Box<dyn GrowthLaw>>,
    carried: &Carried,
    u: &[f64],
    reference: Option<&RadialSolution>,
) -> Result<Vec<ProbeSummary>, RunError> {
    let staged = context.stages > 1;
    let mut probes = Vec::new();
    for (&original, current) in scene.output.probes.iter().zip(&carried.probes) {
        let (level_set, probe, point) = match current {
            Some(x) => {
                let level_set = carried.body.value(*x);
                // On the boundary up to round-off of the level-set evaluation: inside; after a
                // mapping, every carried probe is a point of the body.
                let inside = staged || level_set >= -PROBE_BOUNDARY_TOLERANCE * context.h_min;
                let reach = if staged { PROBE_REACH_CELLS } else { 0.0 };
                let probe = if inside {
                    problem.probe_within(u, 1.0, *x, reach)?
                } else {
                    None
                };
                (level_set, probe, *x)
            }
            None => (f64::NEG_INFINITY, None, original),
        };
        let reference_displacement = reference.filter(|_| probe.is_some()).map(|s| {
            let r = (original[0] * original[0] + original[1] * original[1] + original[2] * original[2]).sqrt();
            let ur = s.displacement(r);
            if r == 0.0 {
                [0.0; 3]
            } else {
                [ur * original[0] / r, ur * original[1] / r, ur * original[2] / r]
            }
        });
        // The displacement from the original position: x_current + u − X₀.
        let displacement = probe.map(|p| {
            [
                point[0] + p.displacement[0] - original[0],
                point[1] + p.displacement[1] - original[1],
                point[2] + p.displacement[2] - original[2],
            ]
        });
        probes.push(ProbeSummary {
            point: original,
            inside: probe.is_some(),
            level_set,
            displacement,
            theta: probe.map(|p| p.theta),
            cauchy_stress: probe.map(|p| p.cauchy_stress),
            reference_displacement,
        });
    }
    Ok(probes)
}

/// The radially symmetric reference, when the scene is the growing-sphere benchmark: a
/// sphere at the origin, isotropic growth depending on r only, Neo-Hookean, no embedded
/// condition or fixed face, and on every axis either a symmetry plane at 0 or the whole ball.
fn sphere_reference(scene: &Scene) -> Option<RadialSolution> {
    use crate::scene::expr::Var;
    if scene.growth.law.is_evolving() {
        return None;
    }
    let Shape::Sphere { center, radius } = scene.geometry.shape else {
        return None;
    };
    let MaterialModel::NeoHookean { lambda, mu } = scene.material.model else {
        return None;
    };
    let theta = &scene.growth.theta;
    if center != [0.0; 3]
        || scene.growth.kind != GrowthKind::Isotropic
        || theta.uses(Var::X)
        || theta.uses(Var::Y)
        || theta.uses(Var::Z)
        || theta.uses_t()
        || !scene.boundary.fixed.is_empty()
        || scene.boundary.surface.is_some()
        || scene.contact.is_some()
    {
        return None;
    }
    for axis in 0..3 {
        let symmetric = scene.mesh.min[axis] == 0.0
            && scene
                .boundary
                .symmetry
                .iter()
                .any(|f| f.axis() == axis && f.side() == 0);
        let whole = scene.mesh.min[axis] < -radius && scene.mesh.max[axis] > radius;
        if !(whole || (symmetric && scene.mesh.max[axis] > radius)) {
            return None;
        }
    }
    let value = {
        let e = theta.clone();
        move |r: f64| e.eval([r, 0.0, 0.0], 1.0)
    };
    let derivative = {
        let e = theta.clone();
        // Central difference: truncation ~ h² ϑ‴, round-off ~ ε/h; h = 1e-5 keeps both ≲ 1e-10.
        move |r: f64| {
            let h = 1e-5;
            (e.eval([r + h, 0.0, 0.0], 1.0) - e.eval([(r - h).max(0.0), 0.0, 0.0], 1.0)) / (r + h - (r - h).max(0.0))
        }
    };
    let growth = RadialGrowth::new(value, derivative);
    let problem = GrowingSphere::new(lambda, mu, radius, scene.material.energy, growth).ok()?;
    match problem.solve(1e-11) {
        Ok(s) => Some(s),
        Err(e) => {
            log::warn!("the growing-sphere reference could not be computed: {e}");
            None
        }
    }
}
