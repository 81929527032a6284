//! Frictionless contact of the embedded surface with rigid obstacles (docs/model.md (M41)–(M46)), as a
//! [`SurfaceLoad`] over the surface rules of the cut cells.
//!
//! At every surface point and for every obstacle o, with x = X + u:
//! p_o = ⟨λ_o − β d_o(x)⟩ and t = Σ_o p_o ∇d_o(x) per unit reference area
//! ([`immergrow_contact::law`]). Only points with p_o > 0 contribute to residual and tangent;
//! a scene whose obstacles are never reached assembles nothing but the gap evaluations.
//!
//! Augmented Lagrangian: the multipliers λ (stress, one per point and obstacle, zero at the
//! start) are stored here and updated by [`ContactTerm::update_multipliers`] between Newton
//! solves (Uzawa, docs/model.md (M45)). [`ContactTerm::augment`] gives the loop for a load
//! stepping ([`UzawaLoop::update`], for [`Newton::augmented`](crate::Newton::augmented)): after each converged Newton solve of a step it
//! updates the multipliers until the penetration tolerance or the update limit is reached.

use crate::surface_load::{SurfaceLoad, SurfacePoint, SurfaceTraction};
use crate::{Problem, SolverError};
use immergrow_contact::{ContactLaw, ContactMethod, Obstacle};
use immergrow_material::{GrowthLaw, Hyperelastic};
use std::sync::RwLock;

/// Contact with a set of rigid obstacles under one law.
#[derive(Debug)]
pub struct ContactTerm {
    obstacles: Vec<Box<dyn Obstacle>>,
    law: ContactLaw,
    /// λ, index · n_obstacles + o; missing entries are 0.
    multipliers: RwLock<Vec<f64>>,
}

/// Contact at one surface point (see [`ContactTerm::report`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPointState {
    /// Reference position X (length).
    pub position: [f64; 3],
    /// Spatial position x = X + u (length).
    pub spatial_position: [f64; 3],
    /// Smallest gap over the obstacles, min_o d_o(X + u) (length).
    pub gap: f64,
    /// Nominal contact pressure Σ_o p_o: force per unit *reference* area of the surface
    /// (stress), the pressure of the penalty law.
    pub nominal_pressure: f64,
    /// Cauchy contact pressure: force per unit *current* area, the nominal pressure times
    /// dA/da = 1/(J |F⁻ᵀ N|) (Nanson's formula n da = J F⁻ᵀ N dA; stress).
    pub cauchy_pressure: f64,
}

/// Summary of the contact state at a solution.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactReport {
    /// Surface points with pressure.
    pub active_points: usize,
    /// Total contact force on the body, Σ w t (force: stress·length²).
    pub force: [f64; 3],
    /// Largest penetration max(0, −min gap) over the surface points (length).
    pub max_penetration: f64,
    /// Largest nominal pressure over the points (stress; see [`ContactPointState`]).
    pub max_nominal_pressure: f64,
    /// Largest Cauchy pressure over the points (stress).
    pub max_cauchy_pressure: f64,
    /// Every surface point, in index order.
    pub points: Vec<ContactPointState>,
}

impl ContactTerm {
    /// Contact with `obstacles` under `law` (penalty β in stress/length; a common choice is
    /// β = β̂ μ / h, β̂ dimensionless).
    pub fn new(obstacles: Vec<Box<dyn Obstacle>>, law: ContactLaw) -> Self {
        Self {
            obstacles,
            law,
            multipliers: RwLock::new(Vec::new()),
        }
    }

    /// The obstacles.
    pub fn obstacles(&self) -> &[Box<dyn Obstacle>] {
        &self.obstacles
    }

    /// The law.
    pub fn law(&self) -> &ContactLaw {
        &self.law
    }

    fn multiplier(multipliers: &[f64], slot: usize) -> f64 {
        multipliers.get(slot).copied().unwrap_or(0.0)
    }

    fn read(&self) -> std::sync::RwLockReadGuard<'_, Vec<f64>> {
        // A poisoned lock only means a panic elsewhere; the numbers are still valid.
        self.multipliers.read().unwrap_or_else(|e| e.into_inner())
    }

    /// The multipliers λ (stress), index · n_obstacles + o (empty until the first update).
    pub fn multipliers(&self) -> Vec<f64> {
        self.read().clone()
    }

    /// Sets the multipliers λ (stress; as [`ContactTerm::multipliers`] gives them), e.g. from
    /// a checkpoint; missing entries count as 0.
    pub fn set_multipliers(&self, multipliers: Vec<f64>) {
        *self.multipliers.write().unwrap_or_else(|e| e.into_inner()) = multipliers;
    }

    /// Gap, pressure and force at every surface point of `problem` at the solution `u`.
    pub fn report<H: Hyperelastic + Sync, L: GrowthLaw + Sync>(
        &self,
        problem: &Problem<'_, H, L>,
        u: &[f64],
    ) -> Result<ContactReport, SolverError> {
        let multipliers = self.read();
        let n_obs = self.obstacles.len();
        let mut report = ContactReport {
            active_points: 0,
            force: [0.0; 3],
            max_penetration: 0.0,
            max_nominal_pressure: 0.0,
            max_cauchy_pressure: 0.0,
            points: Vec::new(),
        };
        for point in problem.surface_points(u)? {
            let x = point.spatial_position();
            let mut state = ContactPointState {
                position: point.position,
                spatial_position: x,
                gap: f64::INFINITY,
                nominal_pressure: 0.0,
                cauchy_pressure: 0.0,
            };
            for (o, obstacle) in self.obstacles.iter().enumerate() {
                let r = self.law.response(
                    &obstacle.evaluate(x),
                    Self::multiplier(&multipliers, point.index * n_obs + o),
                );
                state.gap = state.gap.min(r.gap);
                state.nominal_pressure += r.pressure;
                for k in 0..3 {
                    report.force[k] += point.weight * r.traction[k];
                }
            }
            if state.nominal_pressure > 0.0 {
                report.active_points += 1;
                state.cauchy_pressure = state.nominal_pressure / area_ratio(&point);
            }
            report.max_penetration = report.max_penetration.max(-state.gap);
            report.max_nominal_pressure = report.max_nominal_pressure.max(state.nominal_pressure);
            report.max_cauchy_pressure = report.max_cauchy_pressure.max(state.cauchy_pressure);
            report.points.push(state);
        }
        Ok(report)
    }

    /// One Uzawa update λ ← ⟨λ − β g⟩ at every point (augmented Lagrangian only; the pure
    /// penalty method has no multipliers and returns 0). Returns the largest change of a
    /// multiplier (stress).
    pub fn update_multipliers<H: Hyperelastic + Sync, L: GrowthLaw + Sync>(
        &self,
        problem: &Problem<'_, H, L>,
        u: &[f64],
    ) -> Result<f64, SolverError> {
        if self.law.method() != ContactMethod::AugmentedLagrangian {
            return Ok(0.0);
        }
        let points = problem.surface_points(u)?;
        let n_obs = self.obstacles.len();
        let mut multipliers = self.multipliers.write().unwrap_or_else(|e| e.into_inner());
        multipliers.resize(problem.n_surface_points() * n_obs, 0.0);
        let mut change = 0.0_f64;
        for point in &points {
            let x = point.spatial_position();
            for (o, obstacle) in self.obstacles.iter().enumerate() {
                let slot = point.index * n_obs + o;
                let updated = self.law.updated_multiplier(multipliers[slot], obstacle.distance(x));
                change = change.max((updated - multipliers[slot]).abs());
                multipliers[slot] = updated;
            }
        }
        Ok(change)
    }
}

/// The Uzawa loop of the augmented Lagrangian for one load step after another (see
/// [`ContactTerm::augment`]): after each converged Newton solve, [`UzawaLoop::update`]
/// either updates the multipliers and asks for another solve (`true`), or ends the step's
/// loop (`false`) once the largest penetration is at most `tolerance` (length) or
/// `max_updates` updates were made; the count restarts with the next step.
#[derive(Debug)]
pub struct UzawaLoop<'t> {
    term: &'t ContactTerm,
    tolerance: f64,
    max_updates: usize,
    updates: usize,
}

impl ContactTerm {
    /// The Uzawa loop of this term: penetration tolerance (length) and updates per load step.
    pub fn augment(&self, tolerance: f64, max_updates: usize) -> UzawaLoop<'_> {
        UzawaLoop {
            term: self,
            tolerance,
            max_updates,
            updates: 0,
        }
    }
}

impl UzawaLoop<'_> {
    /// After a converged solve `u` of `problem`: whether the multipliers were updated and the
    /// step is to be solved again. Logs a warning when the loop ends above the tolerance.
    pub fn update<H: Hyperelastic + Sync, L: GrowthLaw + Sync>(
        &mut self,
        problem: &Problem<'_, H, L>,
        u: &[f64],
    ) -> Result<bool, SolverError> {
        let report = self.term.report(problem, u)?;
        if report.max_penetration <= self.tolerance || self.updates >= self.max_updates {
            if report.max_penetration > self.tolerance {
                log::warn!(
                    "penetration {:.3e} above the contact tolerance {:.3e} after {} multiplier updates",
                    report.max_penetration,
                    self.tolerance,
                    self.updates
                );
            }
            self.updates = 0;
            return Ok(false);
        }
        self.updates += 1;
        self.term.update_multipliers(problem, u)?;
        Ok(true)
    }
}

/// da/dA = J |F⁻ᵀ N| at a surface point (Nanson's formula), the current area of a unit of
/// reference area; 1 where F is singular (a failed point has no meaningful area).
fn area_ratio(point: &SurfacePoint) -> f64 {
    let f = &point.deformation_gradient;
    let j = f.determinant();
    let Some(inverse) = f.try_inverse() else { return 1.0 };
    let n = nalgebra::Vector3::from(point.normal);
    let ratio = j * (inverse.transpose() * n).norm();
    if ratio.is_finite() && ratio > 0.0 {
        ratio
    } else {
        1.0
    }
}

impl SurfaceLoad for ContactTerm {
    fn traction(&self, point: &SurfacePoint, _t: f64) -> Result<Option<SurfaceTraction>, SolverError> {
        let multipliers = self.read();
        let x = point.spatial_position();
        let n_obs = self.obstacles.len();
        let mut out: Option<SurfaceTraction> = None;
        for (o, obstacle) in self.obstacles.iter().enumerate() {
            let lambda = Self::multiplier(&multipliers, point.index * n_obs + o);
            // Cheap test first: only a point that penetrates (or holds a multiplier) is active.
            if lambda <= 0.0 && obstacle.distance(x) >= 0.0 {
                continue;
            }
            let r = self.law.response(&obstacle.evaluate(x), lambda);
            if !r.is_active() {
                continue;
            }
            let acc = out.get_or_insert(SurfaceTraction {
                traction: [0.0; 3],
                d_displacement: [[0.0; 3]; 3],
                d_gradient: None,
            });
            for i in 0..3 {
                acc.traction[i] += r.traction[i];
                for k in 0..3 {
                    acc.d_displacement[i][k] += r.stiffness[i][k];
                }
            }
        }
        Ok(out)
    }

    fn is_contact(&self) -> bool {
        true
    }
}
