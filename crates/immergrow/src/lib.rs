//! immergrow: immersed (unfitted) finite elements for finite growth with contact.
//!
//! This facade re-exports the workspace's crates under short names:
//! - [`mesh`]: structured background grids and Lagrange bases (the solver uses Q1–Q3);
//! - [`geometry`]: level sets (f > 0 inside), CSG, discrete level sets, voxel images;
//! - [`quadrature`]: Bernstein polynomials, Gauss rules and Saye's quadrature for
//!   implicitly defined domains;
//! - [`material`]: hyperelastic laws on the elastic part of F = Fₑ F_g, growth tensors
//!   and growth evolution laws with consistent tangents;
//! - [`contact`]: rigid obstacles and the penalty / augmented-Lagrangian contact law;
//! - [`solver`]: assembly, stabilisation, surface loads, contact, Newton, linear solvers and
//!   the geometry mapping of staged growth;
//! - [`io`]: VTK output;
//!
//! and holds the owning [`Simulation`] with a scene's defaults ([`simulation`]; the shortest way
//! to a simulation of one's own, walked through in docs/tutorial.md), the scene files
//! ([`scene`]), the runner of `immergrow run` ([`runner`]) and the growing-sphere reference
//! solution ([`benchmarks`]). A guide for users is `docs/guide.md`.
//!
//! ```
//! use immergrow::geometry::{DiscreteLevelSet, LevelSet, Sphere};
//! use immergrow::mesh::{Grid, LagrangeSpace};
//!
//! let grid = Grid::new([0.0; 3], [1.25; 3], [8; 3]).unwrap();
//! let ball = Sphere::new([0.0; 3], 1.0).unwrap();
//! let f_h = DiscreteLevelSet::interpolate(LagrangeSpace::new(grid, 1).unwrap(), &ball);
//! assert!(f_h.value([0.0; 3]) > 0.0);
//! ```

#![deny(missing_docs)]
// Functions over clippy.toml's too-many-lines-threshold (100) are split when written.
#![warn(clippy::too_many_lines)]

pub mod benchmarks;
pub mod checkpoint;
pub mod logging;
pub mod output;
pub mod runner;
pub mod scene;
pub mod simulation;

pub use simulation::{Simulation, SimulationBuilder, SimulationError};

pub use immergrow_contact as contact;
pub use immergrow_geometry as geometry;
pub use immergrow_io as io;
pub use immergrow_linalg as linalg;
pub use immergrow_material as material;
pub use immergrow_mesh as mesh;
pub use immergrow_quadrature as quadrature;
pub use immergrow_solver as solver;

pub mod prelude;

/// faer, whose sparse matrices appear in [`solver::LinearSolver`]'s signature.
pub use faer;
/// The logging facade the crates report through (warnings such as a clipped body or a free
/// rigid motion): install a logger (`env_logger`, or [`logging`]) to see them.
pub use log;
/// nalgebra, whose `Vector3` and `Matrix3` appear in the material and solver signatures.
pub use nalgebra;

/// The README's example, compiled and run as a doc test so that it cannot go stale.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
pub struct ReadmeDoctests;
