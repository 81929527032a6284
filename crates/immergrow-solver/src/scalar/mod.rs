//! Scalar fields on the immersed grid (docs/model.md §15): a concentration, a temperature or
//! a morphogen with one unknown per active node of the displacement's [`DofMap`](crate::DofMap),
//! assembled with the same cell rules, shape functions, ghost penalty and embedded
//! conditions as the displacement.
//!
//! - [`law`]: what a field's physics gives at a point, the [`ScalarLaw`] trait (the
//!   extension point for a field of one's own);
//! - [`nutrient`]: quasi-static nutrient transport on the current configuration
//!   ([`NutrientTransport`]: linear or Michaelis–Menten uptake, a surface value or an
//!   exchange);
//! - [`problem`]: the assembly and the Newton solve of a field ([`ScalarProblem`]);
//! - [`coupling`]: the staggered coupling to the mechanics ([`Staggered`], [`CoupledField`]).
//!
//! A field of one's own: steady heat conduction k Δc = 0 with c = 37 on the surface of a
//! ball, through the four methods of [`ScalarLaw`]:
//!
//! ```
//! use immergrow_geometry::{CellRules, DiscreteLevelSet, RuleOptions, Sphere};
//! use immergrow_mesh::{Grid, LagrangeSpace};
//! use immergrow_quadrature::Saye;
//! use immergrow_solver::scalar::{ScalarLaw, ScalarPoint, ScalarProblem, SurfaceTerms, VolumeTerms};
//! use immergrow_solver::{DofMap, SolverError};
//! use nalgebra::{Matrix3, Vector3};
//!
//! #[derive(Debug)]
//! struct Conduction {
//!     k: f64,
//! }
//!
//! impl ScalarLaw for Conduction {
//!     fn volume(&self, p: &ScalarPoint) -> Result<VolumeTerms, SolverError> {
//!         Ok(VolumeTerms {
//!             flux: p.gradient * self.k,
//!             flux_gradient: Matrix3::identity() * self.k,
//!             flux_value: Vector3::zeros(),
//!             source: 0.0,
//!             source_value: 0.0,
//!         })
//!     }
//!     fn surface(&self, _p: &ScalarPoint, _normal: [f64; 3]) -> Result<SurfaceTerms, SolverError> {
//!         Ok(SurfaceTerms::Dirichlet { value: 37.0 })
//!     }
//!     fn stiffness_scale(&self, _h: f64) -> f64 {
//!         self.k
//!     }
//! }
//!
//! let grid = Grid::new([-1.0; 3], [1.0; 3], [4; 3])?;
//! let space = LagrangeSpace::new(grid.clone(), 1)?;
//! let ball = DiscreteLevelSet::interpolate(space.clone(), &Sphere::new([0.0; 3], 0.8)?);
//! let options = RuleOptions { geometry_degree: 1, interior_order: 2, surface: true };
//! let rules = CellRules::build(&grid, &ball, &Saye::new(3)?, options)?;
//! let dofs = DofMap::new(&space, &rules, &[])?;
//! let law = Conduction { k: 0.5 };
//! let problem = ScalarProblem::new(&space, &rules, &dofs, &law)?.with_ghost_penalty(0.1)?;
//! let c = problem.solve(None, None)?.values;
//! // A constant is in the space and the ghost penalty vanishes on it: c = 37 everywhere.
//! assert!(c.iter().all(|&ci| (ci - 37.0).abs() < 1e-9));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod coupling;
pub mod law;
pub mod nutrient;
pub mod problem;

pub use coupling::{CoupledField, FieldStatistics, Staggered, StaggeredOptions};
pub use law::{ScalarLaw, ScalarPoint, SurfaceTerms, VolumeTerms};
pub use nutrient::{NutrientSupply, NutrientTransport, Uptake};
pub use problem::{FieldRange, ScalarProblem, ScalarSolution, ScalarSystem};
