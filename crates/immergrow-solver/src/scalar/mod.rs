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

pub mod coupling;
pub mod law;
pub mod nutrient;
pub mod problem;

pub use coupling::{CoupledField, FieldStatistics, Staggered, StaggeredOptions};
pub use law::{ScalarLaw, ScalarPoint, SurfaceTerms, VolumeTerms};
pub use nutrient::{NutrientSupply, NutrientTransport, Uptake};
pub use problem::{FieldRange, ScalarProblem, ScalarSolution, ScalarSystem};
