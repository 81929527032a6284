//! The names a simulation written against the library uses, in one `use`:
//!
//! ```
//! use immergrow::prelude::*;
//!
//! // An eighth of the unit ball on [0, 1.25]³ (4³ Q1 cells, symmetry planes), grown
//! // uniformly by ϑ = 1.5: stress-free growth, u = 0.5 X.
//! let grid = Grid::new([0.0; 3], [1.25; 3], [4; 3])?;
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
//! let ghost = GhostPenalty::new(&space, &dofs, &rules, 0.1, 1.0)?;
//! let problem = Problem::new(&space, &rules, &dofs, &material)?.with_constant_form(&ghost)?;
//! let result = Newton::new(&problem, NewtonOptions::default()).run()?;
//! let u = dofs.displacement_at(&space, &result.displacement, [0.5, 0.25, 0.0]).unwrap();
//! assert!((u[0] - 0.25).abs() < 1e-8 && (u[1] - 0.125).abs() < 1e-8);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub use crate::contact::{ContactLaw, ContactMethod, LevelSetObstacle, Obstacle, PlaneObstacle, SphereObstacle};
pub use crate::geometry::{
    AxisBox, CellRules, Cylinder, DiscreteLevelSet, Ellipsoid, LevelSet, RuleOptions, Sphere, Union,
};
pub use crate::material::{
    EnergyConvention, GrowthLaw, GrowthMaterial, GrowthState, GrowthTensor, Hyperelastic,
    NearlyIncompressibleNeoHookean, NeoHookean, PrescribedGrowth,
};
pub use crate::mesh::{Grid, LagrangeSpace};
pub use crate::quadrature::{CutQuadrature, Saye};
pub use crate::simulation::{Simulation, SimulationBuilder, SimulationError};
pub use crate::solver::{
    default_linear_solver, ContactTerm, Dilatation, DirichletMethod, DofMap, EmbeddedDirichlet, GhostPenalty,
    LinearSolver, Newton, NewtonOptions, NewtonResult, Problem, SolverError, SurfaceLoad,
};
pub use nalgebra::{Matrix3, Vector3};
