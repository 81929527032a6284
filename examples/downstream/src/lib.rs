//! A user's own immersed growth simulation, composed from immergrow's traits: every physics
//! ingredient below is defined here, outside the library, and handed to the library's
//! [`Simulation`] builder, which owns the grid, the cut-cell rules, the unknowns and the
//! terms and takes a scene's defaults for everything not set ([`simulation`]).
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
use immergrow::material::{GrowthState, GrowthTensor, GrowthUpdate, MaterialError};
use immergrow::prelude::*;
use immergrow::solver::{LineSearch, SurfacePoint, SurfaceTraction};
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
            local_iterations: 0,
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

/// The scaffold: a gyroid of period 0.4 in the block [0.2, 0.8]² × [0, 0.45].
pub fn scaffold() -> GyroidScaffold {
    GyroidScaffold {
        k: 2.0 * std::f64::consts::PI / 0.4,
        level: 0.5,
        lo: [0.2, 0.2, 0.0],
        hi: [0.8, 0.8, 0.45],
    }
}

/// The follower pressure of `config` on the faces whose normal points up (N_z > 0.5).
pub fn pressure(config: &Config) -> FollowerPressure {
    FollowerPressure {
        pressure: config.pressure,
        min_nz: 0.5,
    }
}

/// The simulation: the scaffold (λ = 10, μ = 1, nutrient growth g_max = 0.25, ℓ = 0.05) on
/// `config.cells`³ Q1 cells of [0, 1]³, clamped on z = 0, under the follower pressure, with
/// the organ above it when asked for. Everything else is the library's default (a scene's):
/// Saye's quadrature, the ghost penalty, the contact penalty β̂ = 100, Newton with the growth
/// predictor.
pub fn simulation(config: &Config) -> Result<Simulation<NeoHookean, NutrientGrowth>, SimulationError> {
    let body = scaffold();
    let growth = NutrientGrowth {
        body: Arc::new(body.clone()),
        g_max: 0.25,
        length: 0.05,
    };
    let n = config.cells;
    let grid = Grid::new([0.0; 3], [1.0; 3], [n; 3])?;
    let mut builder = Simulation::builder(grid, body, NeoHookean::new(10.0, 1.0)?, growth)
        .fixed(&["z_min"])
        .surface_load(pressure(config))
        // The follower pressure is not conservative (no energy): backtracking on ‖R‖.
        .newton(NewtonOptions {
            load_steps: config.load_steps,
            line_search: LineSearch::Residual,
            ..NewtonOptions::default()
        });
    if config.organ {
        builder = builder.obstacle(ParaboloidOrgan {
            apex: 0.47,
            curvature: 1.5,
            axis: [0.5, 0.5],
        });
    }
    builder.build()
}

/// The balance of forces at the end of a run.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Total applied pressure force Σ w t on the body at the end (force).
    pub pressure_force: [f64; 3],
    /// Total contact force on the body at the end (force).
    pub contact_force: [f64; 3],
    /// The force of the clamped base on the body ([`Simulation::reaction`], force).
    pub reaction: [f64; 3],
    /// The residual of the unconstrained problem summed over every dof (force): the
    /// reaction plus the free rows' residual; −(applied + contact) in exact arithmetic,
    /// since Σ_a N_a = 1 makes the internal forces self-equilibrated.
    pub residual_sum: [f64; 3],
    /// Surface points with contact pressure.
    pub active_contact_points: usize,
}

/// The forces at the converged dof vector `u` of `simulation`.
pub fn outcome(
    simulation: &Simulation<NeoHookean, NutrientGrowth>,
    config: &Config,
    u: &[f64],
) -> Result<Outcome, SimulationError> {
    let problem = simulation.problem()?;
    let load = pressure(config);
    let mut pressure_force = [0.0; 3];
    for point in problem.surface_points(u)? {
        if let Some(t) = load.traction(&point, 1.0)? {
            for (total, t_k) in pressure_force.iter_mut().zip(t.traction) {
                *total += point.weight * t_k;
            }
        }
    }
    let reaction = simulation.reaction(u, 1.0)?;
    // The constrained problem's residual is zero at the constrained rows.
    let mut residual_sum = reaction;
    for (d, r) in problem.residual(u, 1.0, 0.0)?.iter().enumerate() {
        residual_sum[d % 3] += r;
    }
    let (contact_force, active_contact_points) = match simulation.contact_report(u)? {
        Some(report) => (report.force, report.active_points),
        None => ([0.0; 3], 0),
    };
    Ok(Outcome {
        pressure_force,
        contact_force,
        reaction,
        residual_sum,
        active_contact_points,
    })
}
