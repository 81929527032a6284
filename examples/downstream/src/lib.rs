//! A user's own immersed growth simulation, composed from immergrow's traits alone: every
//! physics ingredient below is defined here, outside the library, and plugged into the stock
//! assembler and Newton solver.
//!
//! - [`GyroidScaffold`]: a `LevelSet` — a block of a solid gyroid lattice (a tissue-engineering
//!   scaffold) resting on the plane z = 0;
//! - [`NutrientGrowth`]: a `GrowthLaw` — isotropic growth fed by nutrient diffusing in from the
//!   surface, ϑ = 1 + t g_max exp(−d/ℓ) with d the depth below the surface;
//! - [`ParaboloidOrgan`]: an `Obstacle` — a rigid neighbouring organ whose lower face is the
//!   paraboloid z = z₀ + a ((x − x_c)² + (y − y_c)²);
//! - [`FollowerPressure`]: a `SurfaceLoad` — a pressure p on the deformed surface,
//!   t = −p J F⁻ᵀ N per unit reference area (Nanson), with its derivative ∂t/∂F.

use immergrow::contact::{Obstacle, ObstacleGeometry};
use immergrow::geometry::LevelSet;
use immergrow::material::{GrowthLaw, GrowthState, GrowthTensor, GrowthUpdate, Hyperelastic, MaterialError};
use immergrow::solver::{SolverError, SurfaceLoad, SurfacePoint, SurfaceTraction};
use nalgebra::Matrix3;
use std::sync::Arc;

/// The solid gyroid sin(kx)cos(ky) + sin(ky)cos(kz) + sin(kz)cos(kx) > −`level` inside the box
/// [lo, hi]; f > 0 inside (immergrow's sign), a smooth minimum of the parts' distances.
#[derive(Debug, Clone)]
pub struct GyroidScaffold {
    /// Wave number k = 2π / period (1/length).
    pub k: f64,
    /// Iso-level: larger is denser (0 gives half the volume).
    pub level: f64,
    /// The bounding box.
    pub lo: [f64; 3],
    /// The bounding box.
    pub hi: [f64; 3],
}

impl GyroidScaffold {
    fn gyroid(&self, x: [f64; 3]) -> (f64, [f64; 3]) {
        let k = self.k;
        let (s, c): (Vec<f64>, Vec<f64>) = x.iter().map(|v| ((k * v).sin(), (k * v).cos())).unzip();
        let g = s[0] * c[1] + s[1] * c[2] + s[2] * c[0] + self.level;
        let grad = [
            k * (c[0] * c[1] - s[2] * s[0]),
            k * (-s[0] * s[1] + c[1] * c[2]),
            k * (-s[1] * s[2] + c[2] * c[0]),
        ];
        // Divided by k: roughly a distance near the iso-surface.
        (g / k, grad.map(|v| v / k))
    }

    /// The parts: the gyroid and the six faces of the box, each (value, gradient).
    fn parts(&self, x: [f64; 3]) -> Vec<(f64, [f64; 3])> {
        let mut out = vec![self.gyroid(x)];
        for a in 0..3 {
            let mut e = [0.0; 3];
            e[a] = 1.0;
            out.push((x[a] - self.lo[a], e));
            out.push((self.hi[a] - x[a], e.map(|v| -v)));
        }
        out
    }
}

impl LevelSet<3> for GyroidScaffold {
    fn value(&self, x: [f64; 3]) -> f64 {
        self.parts(x).iter().map(|p| p.0).fold(f64::INFINITY, f64::min)
    }
    fn gradient(&self, x: [f64; 3]) -> [f64; 3] {
        let parts = self.parts(x);
        let (mut best, mut grad) = (f64::INFINITY, [0.0; 3]);
        for (v, g) in parts {
            if v < best {
                best = v;
                grad = g;
            }
        }
        grad
    }
}

/// Isotropic growth fed from the surface: ϑ(X, t) = 1 + t g_max exp(−d(X)/ℓ), with d the depth
/// f(X)/|∇f(X)| below the surface of the body's level set f (length), ℓ the nutrient's
/// penetration length. Prescribed (no evolution equation), so ∂ϑ/∂C = 0.
#[derive(Debug, Clone)]
pub struct NutrientGrowth {
    /// The body's level set (f > 0 inside).
    pub body: Arc<GyroidScaffold>,
    /// Growth at the surface at t = 1: ϑ = 1 + g_max there.
    pub g_max: f64,
    /// Penetration length ℓ > 0 (length).
    pub length: f64,
}

impl NutrientGrowth {
    /// ϑ at the reference point X and load parameter t.
    pub fn theta(&self, x: [f64; 3], t: f64) -> f64 {
        let f = self.body.value(x);
        let g = self.body.gradient(x);
        let norm = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt().max(1e-12);
        let depth = (f / norm).max(0.0);
        1.0 + t * self.g_max * (-depth / self.length).exp()
    }
}

impl GrowthLaw for NutrientGrowth {
    fn update(
        &self,
        _elastic: &dyn Hyperelastic,
        _c: &Matrix3<f64>,
        state_n: &GrowthState,
        x: [f64; 3],
        t: f64,
        _dt: f64,
    ) -> Result<GrowthUpdate, MaterialError> {
        let _ = state_n; // prescribed: no memory of the previous state
        Ok(GrowthUpdate {
            state: GrowthState::new(GrowthTensor::isotropic(self.theta(x, t))?),
            dtheta_dc: None,
        })
    }
}

/// A rigid organ above the body, bounded below by z = z₀ + a r², r² = (x − x_c)² + (y − y_c)²:
/// the gap is measured vertically, d = z₀ + a r² − z (> 0 below the organ), ∇d = (2a(x − x_c),
/// 2a(y − y_c), −1), ∇∇d = diag(2a, 2a, 0).
#[derive(Debug, Clone, Copy)]
pub struct ParaboloidOrgan {
    /// Apex height z₀ (length).
    pub apex: f64,
    /// Curvature a (1/length).
    pub curvature: f64,
    /// Axis position (x_c, y_c) (length).
    pub axis: [f64; 2],
}

impl Obstacle for ParaboloidOrgan {
    fn evaluate(&self, x: [f64; 3]) -> ObstacleGeometry {
        let (dx, dy) = (x[0] - self.axis[0], x[1] - self.axis[1]);
        let a = self.curvature;
        ObstacleGeometry {
            distance: self.apex + a * (dx * dx + dy * dy) - x[2],
            gradient: [2.0 * a * dx, 2.0 * a * dy, -1.0],
            hessian: [[2.0 * a, 0.0, 0.0], [0.0, 2.0 * a, 0.0], [0.0, 0.0, 0.0]],
        }
    }
}

/// A follower pressure p(t) = t p₀ (stress) on the surface points with reference normal
/// N·e_z > `min_nz` (the upper faces), acting on the deformed surface: the traction per unit
/// reference area is t = −p J F⁻ᵀ N (Nanson's formula), with
/// ∂t_i/∂F_kL = −p N_J J (F⁻ᵀ_kL F⁻ᵀ_iJ − F⁻ᵀ_iL F⁻ᵀ_kJ). Not symmetric.
#[derive(Debug, Clone, Copy)]
pub struct FollowerPressure {
    /// p₀ (stress), positive pushes into the body.
    pub pressure: f64,
    /// Only points with N_z above this are loaded.
    pub min_nz: f64,
}

impl SurfaceLoad for FollowerPressure {
    fn traction(&self, point: &SurfacePoint, t: f64) -> Result<Option<SurfaceTraction>, SolverError> {
        let n = point.normal;
        if n[2] <= self.min_nz {
            return Ok(None);
        }
        let f = point.deformation_gradient;
        let j = f.determinant();
        let finv_t = f
            .try_inverse()
            .ok_or_else(|| SolverError::Inconsistent(format!("singular F at surface point {}", point.index)))?
            .transpose();
        let p = t * self.pressure;
        let mut traction = [0.0; 3];
        let mut d_gradient = [[0.0; 9]; 3];
        for i in 0..3 {
            traction[i] = -p * j * (0..3).map(|jj| finv_t[(i, jj)] * n[jj]).sum::<f64>();
            for k in 0..3 {
                for l in 0..3 {
                    d_gradient[i][3 * k + l] = -p
                        * j
                        * (0..3)
                            .map(|jj| n[jj] * (finv_t[(k, l)] * finv_t[(i, jj)] - finv_t[(i, l)] * finv_t[(k, jj)]))
                            .sum::<f64>();
                }
            }
        }
        Ok(Some(SurfaceTraction {
            traction,
            d_displacement: [[0.0; 3]; 3],
            d_gradient: Some(d_gradient),
        }))
    }

    fn is_symmetric(&self) -> bool {
        false
    }
}

use immergrow::geometry::{CellRules, DiscreteLevelSet, RuleOptions};
use immergrow::material::{EnergyConvention, GrowthMaterial, NeoHookean};
use immergrow::mesh::{Grid, LagrangeSpace};
use immergrow::quadrature::Saye;
use immergrow::solver::stabilization::GhostPenalty;
use immergrow::solver::{default_linear_solver, ContactTerm, DofMap, Newton, NewtonOptions, NewtonResult, Problem};

/// What to simulate.
#[derive(Debug, Clone, Copy)]
pub struct Config {
    /// Cells per axis of the grid on [0, 1]³.
    pub cells: usize,
    /// The follower pressure p₀ (stress) on the scaffold's top faces.
    pub pressure: f64,
    /// Whether the paraboloid organ is present.
    pub organ: bool,
    /// Load steps.
    pub load_steps: usize,
}

/// The set-up of a run: grid, space, body, rules and dofs (borrowed by the problem).
pub struct Setup {
    /// Q1 space on the grid.
    pub space: LagrangeSpace<3>,
    /// The scaffold.
    pub body: Arc<GyroidScaffold>,
    /// Cut-cell rules with surface rules.
    pub rules: CellRules<3>,
    /// Dofs, base z = 0 fixed.
    pub dofs: DofMap,
    /// The same active dofs without the fixed base (for reactions).
    pub free_dofs: DofMap,
}

/// Builds the grid, the scaffold, its cut-cell rules and the dofs.
pub fn setup(config: &Config) -> Result<Setup, Box<dyn std::error::Error>> {
    let n = config.cells;
    let grid = Grid::new([0.0; 3], [1.0; 3], [n; 3])?;
    let space = LagrangeSpace::new(grid.clone(), 1)?;
    let body = Arc::new(GyroidScaffold {
        k: 2.0 * std::f64::consts::PI / 0.4,
        level: 0.5,
        lo: [0.2, 0.2, 0.0],
        hi: [0.8, 0.8, 0.45],
    });
    let level_set = DiscreteLevelSet::interpolate(space.clone(), body.as_ref());
    let options = RuleOptions {
        geometry_degree: 1,
        interior_order: 2,
        surface: true,
    };
    let rules = CellRules::build(&grid, &level_set, &Saye::new(3)?, options)?;
    let free_dofs = DofMap::new(&space, &rules, &[])?;
    let mut dofs = DofMap::new(&space, &rules, &[])?;
    dofs.fix_faces(&space, &["z_min"])?;
    Ok(Setup {
        space,
        body,
        rules,
        dofs,
        free_dofs,
    })
}

/// The outcome of a run.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Newton's result (displacement and per-step records).
    pub result: NewtonResult,
    /// Total applied pressure force Σ w t on the body at the end (force).
    pub pressure_force: [f64; 3],
    /// Total contact force on the body at the end (force).
    pub contact_force: [f64; 3],
    /// Total reaction of the fixed base: the residual of the unconstrained problem summed
    /// over the base dofs (force).
    pub reaction: [f64; 3],
    /// Sum of the unconstrained residual over every dof (force): −(applied + contact) in
    /// exact arithmetic, since Σ_a N_a = 1 makes the internal forces self-equilibrated.
    pub residual_sum: [f64; 3],
    /// Surface points with contact pressure.
    pub active_contact_points: usize,
}

/// Sums a surface load's traction Σ w t over every surface point at u (force).
fn total_traction<H, L>(
    problem: &Problem<'_, H, L>,
    load: &dyn SurfaceLoad,
    u: &[f64],
    t: f64,
) -> Result<[f64; 3], SolverError>
where
    H: Hyperelastic + Sync,
    L: GrowthLaw + Sync,
{
    let mut total = [0.0; 3];
    for point in problem.surface_points(u)? {
        if let Some(tr) = load.traction(&point, t)? {
            for (total_k, t_k) in total.iter_mut().zip(tr.traction) {
                *total_k += point.weight * t_k;
            }
        }
    }
    Ok(total)
}

/// Grows the scaffold (λ = 10, μ = 1, nutrient growth g_max = 0.25, ℓ = 0.05) under the
/// follower pressure, optionally against the organ, and measures the balance of forces.
pub fn simulate(setup: &Setup, config: &Config) -> Result<Outcome, Box<dyn std::error::Error>> {
    let growth = NutrientGrowth {
        body: setup.body.clone(),
        g_max: 0.25,
        length: 0.05,
    };
    let elastic = NeoHookean::new(10.0, 1.0)?;
    // The ghost penalty takes its stress scale (μ) from the elastic law.
    let gamma = GhostPenalty::DEFAULT_GAMMA;
    let ghost = GhostPenalty::for_law(&setup.space, &setup.dofs, &setup.rules, gamma, &elastic)?;
    let material = GrowthMaterial::new(elastic, growth, EnergyConvention::PerReferenceVolume);
    let pressure = FollowerPressure {
        pressure: config.pressure,
        min_nz: 0.5,
    };
    let h = 1.0 / config.cells as f64;
    let organ = ContactTerm::new(
        vec![Box::new(ParaboloidOrgan {
            apex: 0.47,
            curvature: 1.5,
            axis: [0.5, 0.5],
        })],
        // β = β̂ μ / h with the default β̂ of scenes (100).
        immergrow::contact::ContactLaw::scaled(
            immergrow::contact::DEFAULT_PENALTY_SCALE,
            1.0,
            h,
            immergrow::contact::ContactMethod::Penalty,
        )?,
    );
    let mut problem = Problem::new(&setup.space, &setup.rules, &setup.dofs, &material)?
        .with_constant_form(&ghost)?
        .with_surface_load(&pressure)?;
    if config.organ {
        problem = problem.with_surface_load(&organ)?;
    }
    let mut linear = default_linear_solver(&problem);
    let options = NewtonOptions {
        load_steps: config.load_steps,
        // The follower pressure is not conservative (no energy): backtracking on ‖R‖.
        line_search: immergrow::solver::LineSearch::Residual,
        ..NewtonOptions::default()
    };
    let result = Newton::new(&problem, options).linear_solver(linear.as_mut()).run()?;
    let u = &result.displacement;
    // Reactions: the same problem without the base constraint, at the converged u.
    let ghost_free = GhostPenalty::for_law(&setup.space, &setup.free_dofs, &setup.rules, gamma, &elastic)?;
    let mut free = Problem::new(&setup.space, &setup.rules, &setup.free_dofs, &material)?
        .with_constant_form(&ghost_free)?
        .with_surface_load(&pressure)?;
    if config.organ {
        free = free.with_surface_load(&organ)?;
    }
    let r = free.residual(u, 1.0, 1.0 / config.load_steps as f64)?;
    let (mut reaction, mut residual_sum) = ([0.0; 3], [0.0; 3]);
    for (d, value) in r.iter().enumerate() {
        residual_sum[d % 3] += value;
        if setup.dofs.is_constrained(d) {
            reaction[d % 3] += value;
        }
    }
    let pressure_force = total_traction(&problem, &pressure, u, 1.0)?;
    let (contact_force, active_contact_points) = if config.organ {
        let report = organ.report(&problem, u)?;
        (report.force, report.active_points)
    } else {
        ([0.0; 3], 0)
    };
    Ok(Outcome {
        result,
        pressure_force,
        contact_force,
        reaction,
        residual_sum,
        active_contact_points,
    })
}
