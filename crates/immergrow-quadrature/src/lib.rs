//! Quadrature for implicitly defined domains, with no knowledge of meshes: a box and a
//! polynomial in, a rule out.
//!
//! - [`gauss`]: Gauss–Legendre rules on [0, 1] of any order (cached).
//! - [`bernstein`]: tensor-product polynomials in Bernstein form on the unit box in 1, 2
//!   and 3 dimensions: evaluation, derivatives, bounds, restriction, subdivision, and
//!   robust one-dimensional roots.
//! - [`cut`]: the [`CutQuadrature`] trait shared by all cut-cell rules, chosen at run time:
//!   - [`saye`]: Saye's high-order volume and surface rules on {ψ > 0}, {ψ < 0}, {ψ = 0};
//!   - [`octree`]: the finite cell method's recursive bisection;
//!   - [`indicator`]: tensor Gauss with the outside points dropped.
//! - [`rule`]: the rules as structures of arrays.
//!
//! Conventions: polynomials live on the local coordinates [0, 1]^d of a box; ψ > 0 is the
//! body; surface normals point out of the body (n = −∇ψ/|∇ψ|).
//!
//! ```
//! use immergrow_quadrature::bernstein::Bernstein;
//! use immergrow_quadrature::{CutQuadrature, Phase, Saye};
//!
//! // Quarter disc x² + y² < 1 in the box [0, 1.2]²: ψ = 1 − x² − y², exactly quadratic.
//! let (lo, hi) = ([0.0, 0.0], [1.2, 1.2]);
//! let psi = Bernstein::interpolate(2, &[2, 2], |t| 1.0 - (1.2 * t[0]).powi(2) - (1.2 * t[1]).powi(2)).unwrap();
//! let saye = Saye::new(8).unwrap();
//! let area = saye.volume(&psi, &lo, &hi, Phase::Inside).unwrap();
//! let arc = saye.surface(&psi, &lo, &hi).unwrap();
//! assert!((area.measure() - std::f64::consts::FRAC_PI_4).abs() < 1e-10);
//! assert!((arc.measure() - std::f64::consts::FRAC_PI_2).abs() < 1e-10);
//! ```

#![deny(missing_docs)]
// Functions over clippy.toml's too-many-lines-threshold (100) are split when written.
#![warn(clippy::too_many_lines)]

pub mod bernstein;
pub mod cut;
pub mod error;
pub mod gauss;
pub mod indicator;
pub mod octree;
pub mod rule;
pub mod saye;

pub use cut::{CutQuadrature, Phase};
pub use error::QuadratureError;
pub use indicator::Indicator;
pub use octree::Octree;
pub use rule::{SurfaceRule, VolumeRule};
pub use saye::{Saye, SayeStats};
