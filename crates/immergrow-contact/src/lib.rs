//! Frictionless contact of a body's embedded surface with rigid obstacles (docs/model.md (M41)–(M46)).
//!
//! - [`obstacle`]: the [`Obstacle`] trait (signed distance d > 0 outside the obstacle, its
//!   gradient, the unit normal, and its Hessian, the curvature), with a plane
//!   ([`PlaneObstacle`]), a ball ([`SphereObstacle`]) and any level set of immergrow-geometry
//!   ([`LevelSetObstacle`]: a neighbouring organ given analytically or as an image);
//! - [`law`]: the pointwise penalty / augmented-Lagrangian law [`ContactLaw`]: pressure
//!   p = ⟨λ − β g_N⟩, traction t = p ∇d per unit reference area and its derivative.
//!
//! The solver crate integrates the law over the surface rules of the cut cells
//! (`immergrow_solver::contact`). Used on its own:
//!
//! ```
//! use immergrow_contact::{ContactLaw, ContactMethod, Obstacle, PlaneObstacle};
//!
//! // The rigid half-space z > 1.1; a surface point pushed to z = 1.12 penetrates 0.02.
//! let plane = PlaneObstacle::new([0.0, 0.0, 1.1], [0.0, 0.0, -1.0])?;
//! let law = ContactLaw::new(1e3, ContactMethod::Penalty)?;
//! let r = law.response(&plane.evaluate([0.3, 0.2, 1.12]), 0.0);
//! assert!((r.gap + 0.02).abs() < 1e-12);
//! assert!((r.pressure - 20.0).abs() < 1e-9);
//! assert!((r.traction[2] + 20.0).abs() < 1e-9); // pushes the body down, away from the plane
//! # Ok::<(), immergrow_contact::ContactError>(())
//! ```

#![deny(missing_docs)]
// Functions over clippy.toml's too-many-lines-threshold (100) are split when written.
#![warn(clippy::too_many_lines)]

pub mod error;
pub mod law;
pub mod obstacle;

pub use error::ContactError;
pub use law::{ContactLaw, ContactMethod, ContactResponse, DEFAULT_PENALTY_SCALE};
pub use obstacle::{LevelSetObstacle, Obstacle, ObstacleGeometry, PlaneObstacle, SphereObstacle};
