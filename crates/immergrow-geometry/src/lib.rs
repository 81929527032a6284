//! Implicit geometry for immersed finite elements.
//!
//! A body is a level set f with **f > 0 inside** (the paper's sign), f < 0 outside and
//! the boundary at f = 0. This crate provides
//! - the [`LevelSet`] trait (value, gradient, restriction to a box as a Bernstein
//!   polynomial), with analytic shapes ([`Sphere`], [`Ellipsoid`], [`AxisBox`],
//!   [`HalfSpace`], [`Cylinder`], [`Torus`]), CSG ([`Union`], [`Intersection`],
//!   [`Difference`], [`Complement`]) and [`RigidTransform`];
//! - [`DiscreteLevelSet`]: f_h = Σ Nᵢ Cᵢ on a Q1–Q3 background grid (docs/model.md (M22)) by
//!   nodal interpolation (M23) or the quasi-interpolant (M24) (of the indicator or a voxel
//!   image, (M25));
//! - voxel images ([`image`]): NIfTI-1 and raw readers;
//! - cell classification ([`classify_cells`]) that never calls a cut cell uncut, and the
//!   cached quadrature rules of all cells ([`CellRules`]): only cut cells pay for cut
//!   quadrature.
//!
//! ```
//! use immergrow_geometry::{classify_cells, CellKind, DiscreteLevelSet, LevelSet, Sphere};
//! use immergrow_mesh::{Grid, LagrangeSpace};
//!
//! let grid = Grid::new([0.0; 3], [1.25; 3], [8; 3]).unwrap();
//! let sphere = Sphere::new([0.0; 3], 1.0).unwrap();
//! let f_h = DiscreteLevelSet::interpolate(LagrangeSpace::new(grid.clone(), 2).unwrap(), &sphere);
//! assert!((f_h.value([0.5, 0.0, 0.0]) - 0.5).abs() < 1e-3);
//! let kinds = classify_cells(&grid, &f_h, 2).unwrap();
//! assert!(kinds.iter().any(|k| *k == CellKind::Cut));
//! ```

#![deny(missing_docs)]
// Functions over clippy.toml's too-many-lines-threshold (100) are split when written.
#![warn(clippy::too_many_lines)]

pub mod analytic;
pub mod cell_rules;
pub mod classify;
pub mod csg;
pub mod discrete;
pub mod error;
pub mod image;
pub mod levelset;

pub use analytic::{AxisBox, Cylinder, Ellipsoid, HalfSpace, Sphere, Torus};
pub use cell_rules::{CellRules, CellSurfaceRule, CellVolumeRule, QuadratureFallbacks, RuleOptions};
pub use classify::{classify_cells, classify_cells_in, classify_polynomial, CellKind};
pub use csg::{Complement, Difference, DynLevelSet, Intersection, RigidTransform, Union};
pub use discrete::DiscreteLevelSet;
pub use error::GeometryError;
pub use levelset::LevelSet;
