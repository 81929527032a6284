//! Assembly, linear solvers, Newton and load stepping for immersed finite elements of
//! finite growth (MATH.md §4, §6).
//!
//! - [`dofs`]: active degrees of freedom on active (inside or cut) cells and symmetry
//!   constraints on box faces ([`DofMap`]);
//! - [`assembly`]: total-Lagrangian residual and consistent tangent ([`Problem::assemble`]),
//!   parallel and deterministic;
//! - [`linear`]: faer sparse Cholesky with LU fallback ([`solve_direct`]);
//! - [`newton`]: load stepping with cut-back and Newton–Raphson ([`solve`]);
//! - [`error`]: the error type [`SolverError`].
//!
//! No stabilisation (ghost penalty, finite cell α) and no regularisation is applied yet.
//!
//! ```
//! use immergrow_geometry::{CellRules, DiscreteLevelSet, RuleOptions, Sphere};
//! use immergrow_material::{EnergyConvention, GrowthMaterial, NeoHookean, PrescribedGrowth};
//! use immergrow_mesh::{Grid, LagrangeSpace};
//! use immergrow_quadrature::Saye;
//! use immergrow_solver::{solve, DofMap, NewtonOptions, Problem};
//!
//! // The eighth ball R = 1 on [0, 1.25]³, 2³ Q1 cells, uniform growth ϑ = 1.5.
//! let grid = Grid::new([0.0; 3], [1.25; 3], [2; 3])?;
//! let space = LagrangeSpace::new(grid.clone(), 1)?;
//! let ball = DiscreteLevelSet::interpolate(space.clone(), &Sphere::new([0.0; 3], 1.0)?);
//! let options = RuleOptions { geometry_degree: 1, interior_order: 2, surface: false };
//! let rules = CellRules::build(&grid, &ball, &Saye::new(3)?, options)?;
//! let dofs = DofMap::new(&space, &rules, &["x_min", "y_min", "z_min"])?;
//! let material = GrowthMaterial::new(
//!     NeoHookean::new(10.0, 1.0)?,
//!     PrescribedGrowth::new(|_, t| 1.0 + 0.5 * t),
//!     EnergyConvention::PerReferenceVolume,
//! );
//! let problem = Problem { space: &space, rules: &rules, dofs: &dofs, material: &material };
//! let result = solve(&problem, &NewtonOptions::default())?;
//! // Stress-free growth: u = 0.5 X.
//! let u = dofs.displacement_at(&space, &result.displacement, [0.5, 0.25, 0.0]).unwrap();
//! assert!((u[0] - 0.25).abs() < 1e-8 && (u[1] - 0.125).abs() < 1e-8 && u[2].abs() < 1e-8);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![deny(missing_docs)]

pub mod assembly;
pub mod dofs;
pub mod error;
pub mod linear;
pub mod newton;

pub use assembly::{Assembled, Problem};
pub use dofs::DofMap;
pub use error::SolverError;
pub use linear::{solve_direct, Factorisation};
pub use newton::{solve, solve_from, NewtonOptions, NewtonResult, StepRecord};
