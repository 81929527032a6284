//! Growth evolution (docs/model.md (M12)–(M17)): the [`GrowthLaw`] trait, the per-quadrature-point
//! [`GrowthState`], and the laws users expect:
//!
//! - [`PrescribedGrowth`]: ϑ(X, t) given by a closure, no evolution equation;
//! - [`StressDrivenGrowth`]: ϑ̇ = k(ϑ) ⟨tr(Mₑ) − p_crit⟩, Mₑ = Cₑ Sₑ the Mandel stress;
//! - [`StrainDrivenFibreGrowth`]: ϑ̇ = k(ϑ) ⟨λₑ − λ_crit⟩, λₑ the elastic fibre stretch;
//!
//! with k(ϑ) = k₀ ((ϑ_max − ϑ)/(ϑ_max − 1))^γ ([`GrowthRate`]). The evolving laws integrate by
//! implicit Euler, solved per point by a safeguarded [`LocalNewton`], and return the
//! consistent sensitivity ∂ϑ/∂C = −(∂R/∂ϑ)⁻¹ ∂R/∂C that the global tangent needs.

mod fibre_field;
mod fibre_stretch;
mod growth_rate;
mod implicit_euler;
mod local_newton;
mod prescribed;
mod stress_driven;

pub use fibre_field::{FibreDirection, FibreField};
pub use fibre_stretch::StrainDrivenFibreGrowth;
pub use growth_rate::GrowthRate;
pub use local_newton::LocalNewton;
pub use prescribed::PrescribedGrowth;
pub use stress_driven::StressDrivenGrowth;

use crate::error::MaterialError;
use crate::growth_tensor::GrowthTensor;
use crate::hyperelastic::Hyperelastic;
use nalgebra::Matrix3;
use std::fmt::Debug;

/// What a quadrature point remembers between time steps: its growth tensor F_g, which
/// carries the growth variable(s) ϑ and the growth direction(s) of that point (FEBio stores
/// F_g at each material point the same way).
///
/// Outputs, defined once: ϑ = `growth_tensor.variables()`, J_g = `growth_tensor.jacobian()`
/// (volume ratio of growth), and J = Jₑ J_g.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GrowthState {
    /// The growth tensor at the end of the last converged step.
    pub growth_tensor: GrowthTensor,
}

impl GrowthState {
    /// The state holding `growth_tensor`.
    pub fn new(growth_tensor: GrowthTensor) -> Self {
        Self { growth_tensor }
    }
}

/// The result of one growth update at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GrowthUpdate {
    /// The state at t_{n+1}.
    pub state: GrowthState,
    /// ∂ϑ_{n+1}/∂C (symmetric, units of ϑ per unit C, i.e. dimensionless) of the growth
    /// variable ϑ = `variables()[0]` when it evolved with C in this step; `None` when ϑ does
    /// not depend on C (prescribed growth, no growth in the step).
    pub dtheta_dc: Option<Matrix3<f64>>,
    /// The local Newton updates the law made (0 for prescribed growth and for a step without
    /// growth): the cost and the difficulty of the point's update.
    pub local_iterations: usize,
}

/// A growth law: how the growth state of one point moves from t_n to t_{n+1} = `t`.
///
/// Conventions:
/// - `c` is the right Cauchy–Green tensor C = FᵀF at t_{n+1} (laws are objective by
///   construction); `x` the reference position X (m); `t` the time at the end of the step and
///   `dt` = t_{n+1} − t_n ≥ 0 (s); ϑ and k₀ dt are dimensionless;
/// - the law may use `elastic` (the hyperelastic law of the material) for stress stimuli;
/// - laws that evolve ϑ with C report ∂ϑ/∂C in [`GrowthUpdate::dtheta_dc`] for the
///   consistent tangent; only single-variable evolution is expressed this way.
pub trait GrowthLaw: Debug + Send + Sync {
    /// The implicit-Euler update of `state_n` over the step (t − dt, t].
    fn update(
        &self,
        elastic: &dyn Hyperelastic,
        c: &Matrix3<f64>,
        state_n: &GrowthState,
        x: [f64; 3],
        t: f64,
        dt: f64,
    ) -> Result<GrowthUpdate, MaterialError>;

    /// The state of the point at reference position `x` (m) before any growth: its growth
    /// tensor with the variables at their neutral value and the point's directions (a fibre
    /// d₀(X)). The default is isotropic, F_g = I; [`PrescribedGrowth::with_fibre`] and
    /// [`FibreField`] (for any law) give a fibre field.
    fn initial_state(&self, x: [f64; 3]) -> Result<GrowthState, MaterialError> {
        let _ = x;
        Ok(GrowthState::default())
    }
}

/// Forwards [`GrowthLaw::update`] and [`GrowthLaw::initial_state`], so that a law can be shared (`&law`) or chosen at run time
/// (`Box<dyn GrowthLaw>`).
macro_rules! forward_growth_law {
    ($($pointer:ty),*) => {$(
        impl<T: GrowthLaw + ?Sized> GrowthLaw for $pointer {
            fn update(
                &self,
                elastic: &dyn Hyperelastic,
                c: &Matrix3<f64>,
                state_n: &GrowthState,
                x: [f64; 3],
                t: f64,
                dt: f64,
            ) -> Result<GrowthUpdate, MaterialError> {
                (**self).update(elastic, c, state_n, x, t, dt)
            }

            fn initial_state(&self, x: [f64; 3]) -> Result<GrowthState, MaterialError> {
                (**self).initial_state(x)
            }
        }
    )*};
}

forward_growth_law!(&T, Box<T>, std::sync::Arc<T>);

/// The growth variable ϑ of a single-variable (isotropic or fibre) growth tensor.
fn single_variable(law: &'static str, growth: &GrowthTensor) -> Result<f64, MaterialError> {
    match growth.variables() {
        [theta] => Ok(*theta),
        _ => Err(MaterialError::IncompatibleGrowthTensor {
            law,
            expected: "isotropic or transversely isotropic",
            found: growth.kind().name(),
        }),
    }
}

/// Checks the growth tensor is orthotropic (three growth variables).
fn require_orthotropic(law: &'static str, growth: &GrowthTensor) -> Result<(), MaterialError> {
    if growth.kind() == crate::GrowthKind::Orthotropic {
        Ok(())
    } else {
        Err(MaterialError::IncompatibleGrowthTensor {
            law,
            expected: "orthotropic",
            found: growth.kind().name(),
        })
    }
}
