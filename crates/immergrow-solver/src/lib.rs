//! Assembly, linear solvers, Newton and load stepping for immersed finite elements of
//! finite growth (docs/model.md §5, §7–§13).
//!
//! - [`dofs`]: active degrees of freedom on active (inside or cut) cells, symmetry and fixed
//!   faces ([`DofMap`]);
//! - [`pattern`]: the sparsity pattern of a [`DofMap`], computed once ([`SparsityPattern`]);
//! - [`assembly`]: total-Lagrangian residual and consistent tangent ([`Problem::assemble`]),
//!   parallel and deterministic, with the finite cell α-method and embedded Dirichlet
//!   conditions (Nitsche, penalty) as options;
//! - [`surface_load`]: tractions on the embedded surface ([`SurfaceLoad`]), the extension point
//!   for surface physics;
//! - [`contact`]: frictionless penalty / augmented-Lagrangian contact with rigid obstacles
//!   ([`ContactTerm`]);
//! - [`stabilization`]: the ghost penalty ([`stabilization::GhostPenalty`]);
//! - [`scalar`]: scalar fields on the same grid ([`ScalarProblem`], a [`ScalarLaw`] of one's
//!   own or [`NutrientTransport`]) and their staggered coupling to the mechanics
//!   ([`Staggered`]);
//! - [`partition`]: z-slabs of cells per process and sums over processes (distributed runs);
//! - [`ordering`]: geometric nested dissection of a [`DofMap`]'s node lattice;
//! - [`linear`]: the [`LinearSolver`] trait: Cholesky (cached symbolic factor), LU, CG, auto
//!   (re-exported from `immergrow-linalg`, with [`condition`], [`SparsityPattern`] and
//!   [`Communicator`]);
//! - [`multigrid`]: CG preconditioned by a geometric V-cycle on the background grid
//!   ([`GeometricMultigrid`], Q1);
//! - [`mapping`]: pre-images of a deformed configuration, L² projection of the grown level
//!   set and transfer of the accumulated state (staged growth without remeshing);
//! - [`newton`]: load stepping with cut-back, Newton–Raphson with line search ([`Newton`]),
//!   on any [`NonlinearSystem`] ([`nonlinear`]; the [`Problem`] is one);
//! - [`error`]: the error type [`SolverError`].
//!
//! ```
//! use immergrow_geometry::{CellRules, DiscreteLevelSet, RuleOptions, Sphere};
//! use immergrow_material::{EnergyConvention, GrowthMaterial, NeoHookean, PrescribedGrowth};
//! use immergrow_mesh::{Grid, LagrangeSpace};
//! use immergrow_quadrature::Saye;
//! use immergrow_solver::{DofMap, Newton, NewtonOptions, Problem};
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
//! let problem = Problem::new(&space, &rules, &dofs, &material)?;
//! let result = Newton::new(&problem, NewtonOptions::default()).run()?;
//! // Stress-free growth: u = 0.5 X.
//! let u = dofs.displacement_at(&space, &result.displacement, [0.5, 0.25, 0.0]).unwrap();
//! assert!((u[0] - 0.25).abs() < 1e-8 && (u[1] - 0.125).abs() < 1e-8 && u[2].abs() < 1e-8);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![deny(missing_docs)]
// Functions over clippy.toml's too-many-lines-threshold (100) are split when written.
#![warn(clippy::too_many_lines)]

pub mod assembly;
/// The Lanczos condition estimate ([`immergrow_linalg::condition`]).
pub use immergrow_linalg::condition;
pub mod constraints;
pub mod contact;
pub mod dilatation;
pub mod dofs;
pub mod error;
pub mod history;
pub mod history_transfer;
/// The linear solvers ([`immergrow_linalg::linear`]).
pub use immergrow_linalg::linear;
pub mod mapping;
pub mod multigrid;
pub mod newton;
pub mod nonlinear;
pub mod ordering;
pub mod partition;
pub mod pattern;
pub mod scalar;
pub mod stabilization;
pub mod surface_load;

pub use assembly::{
    Assembled, CellFields, ConstantForm, DirichletMethod, EmbeddedDirichlet, GrowthPrediction, ProbeValues, Problem,
};
pub use contact::{ContactPointState, ContactReport, ContactTerm, UzawaLoop};
pub use dilatation::Dilatation;
pub use dofs::DofMap;
pub use error::SolverError;
pub use history::{GrowthHistory, LocalNewtonStatistics};
pub use history_transfer::{GrowthField, OriginalVolume, TransferReport};
pub use immergrow_linalg::{Communicator, LinalgError};
pub use linear::{
    solve_direct, AutoSolver, CgSolver, CholeskySolver, FactorPrecision, Factorisation, LinearSolution, LinearSolver,
    LuSolver, Ordering,
};
pub use multigrid::{GeometricMultigrid, MultigridOptions, MultigridStatistics};
pub use newton::{
    default_linear_solver, Augmentation, LineSearch, LoadPosition, Newton, NewtonOptions, NewtonResult, Predictor,
    StepObserver, StepRecord,
};
pub use nonlinear::{CouplingUpdate, NonlinearSystem};
pub use partition::SlabPartition;
pub use pattern::SparsityPattern;
pub use scalar::{
    CoupledField, FieldStatistics, NutrientSupply, NutrientTransport, ScalarLaw, ScalarProblem, ScalarSolution,
    Staggered, StaggeredOptions, Uptake,
};
pub use stabilization::GhostPenalty;
pub use surface_load::{SurfaceLoad, SurfacePoint, SurfaceTraction};
