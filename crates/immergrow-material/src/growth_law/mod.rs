//! Growth evolution (docs/model.md (M12)–(M17)): the [`GrowthLaw`] trait, the per-quadrature-point
//! [`GrowthState`], and the laws users expect:
//!
//! - [`PrescribedGrowth`]: ϑ(X, t) given by a closure, no evolution equation;
//! - [`StressDrivenGrowth`]: ϑ̇ = k(ϑ) ⟨tr(Mₑ) − p_crit⟩, Mₑ = Cₑ Sₑ the Mandel stress;
//! - [`StrainDrivenFibreGrowth`]: ϑ̇ = k(ϑ) ⟨λₑ − λ_crit⟩, λₑ the elastic fibre stretch;
//! - [`NutrientDrivenGrowth`]: ϑ̇ = k(ϑ) ⟨c/c∞ − c_crit⟩, c a coupled nutrient concentration
//!   (no growth where c < c_nec, necrosis; docs/model.md (M62)–(M63));
//!
//! with k(ϑ) = k₀ ((ϑ_max − ϑ)/(ϑ_max − 1))^γ ([`GrowthRate`]). The evolving laws integrate by
//! implicit Euler, solved per point by a safeguarded [`LocalNewton`], and return the
//! consistent sensitivity ∂ϑ/∂C = −(∂R/∂ϑ)⁻¹ ∂R/∂C that the global tangent needs (none for the
//! nutrient-driven law, whose stimulus does not depend on C). Laws that read scalar fields
//! coupled to the mechanics get them through [`GrowthLaw::update_with_fields`].

mod fibre_field;
mod fibre_stretch;
mod growth_rate;
mod implicit_euler;
mod local_newton;
mod nutrient_driven;
mod prescribed;
mod stress_driven;

pub use fibre_field::{FibreDirection, FibreField};
pub use fibre_stretch::StrainDrivenFibreGrowth;
pub use growth_rate::GrowthRate;
pub use local_newton::LocalNewton;
pub use nutrient_driven::NutrientDrivenGrowth;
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

    /// The update with the values at the point of the scalar fields the problem couples to the
    /// mechanics (for instance a nutrient concentration), in the order they were coupled;
    /// laws that need none ignore them (the default calls `update`).
    ///
    /// The fields are held fixed over the step (staggered coupling: they are solved before or
    /// after the mechanics, not with it), so they add nothing to ∂ϑ/∂C. A law that reads a
    /// field beyond the end of `fields` returns [`MaterialError::MissingField`]. Wrappers of a
    /// law ([`FibreField`], `&T`, `Box<T>`, `Arc<T>`) forward this method to the wrapped law;
    /// a wrapper that implements only `update` would, through this default, drop the fields.
    #[allow(clippy::too_many_arguments)]
    fn update_with_fields(
        &self,
        elastic: &dyn Hyperelastic,
        c: &Matrix3<f64>,
        state_n: &GrowthState,
        fields: &[f64],
        x: [f64; 3],
        t: f64,
        dt: f64,
    ) -> Result<GrowthUpdate, MaterialError> {
        let _ = fields;
        self.update(elastic, c, state_n, x, t, dt)
    }

    /// The state of the point at reference position `x` (m) before any growth: its growth
    /// tensor with the variables at their neutral value and the point's directions (a fibre
    /// d₀(X)). The default is isotropic, F_g = I; [`PrescribedGrowth::with_fibre`] and
    /// [`FibreField`] (for any law) give a fibre field.
    fn initial_state(&self, x: [f64; 3]) -> Result<GrowthState, MaterialError> {
        let _ = x;
        Ok(GrowthState::default())
    }
}

/// Forwards [`GrowthLaw::update`], [`GrowthLaw::update_with_fields`] and
/// [`GrowthLaw::initial_state`], so that a law can be shared (`&law`) or chosen at run time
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

            fn update_with_fields(
                &self,
                elastic: &dyn Hyperelastic,
                c: &Matrix3<f64>,
                state_n: &GrowthState,
                fields: &[f64],
                x: [f64; 3],
                t: f64,
                dt: f64,
            ) -> Result<GrowthUpdate, MaterialError> {
                (**self).update_with_fields(elastic, c, state_n, fields, x, t, dt)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neo_hookean::NeoHookean;
    use std::sync::Arc;

    /// The update through `update` and through `update_with_fields` with unrelated fields,
    /// which a law that reads none must ignore.
    fn both(law: &dyn GrowthLaw, c: &Matrix3<f64>, state: &GrowthState) -> (GrowthUpdate, GrowthUpdate) {
        let elastic = NeoHookean::new(2.0, 1.0).unwrap();
        let plain = law.update(&elastic, c, state, [0.3, 0.1, 0.0], 0.5, 0.25).unwrap();
        let fields = law
            .update_with_fields(&elastic, c, state, &[0.7, -3.0], [0.3, 0.1, 0.0], 0.5, 0.25)
            .unwrap();
        (plain, fields)
    }

    /// Every float of `update`, as bits.
    fn bits(update: &GrowthUpdate) -> Vec<u64> {
        let growth = update.state.growth_tensor;
        let sensitivity = update.dtheta_dc.map(|m| m.as_slice().to_vec()).unwrap_or_default();
        growth
            .tensor()
            .iter()
            .chain(growth.variables())
            .chain(&sensitivity)
            .map(|v| v.to_bits())
            .collect()
    }

    #[test]
    fn update_with_fields_defaults_to_update_for_laws_without_fields() {
        let rate = GrowthRate::new(1.0, 2.0, 2.0).unwrap();
        let f = Matrix3::new(1.2, 0.05, 0.0, 0.0, 1.1, 0.02, 0.0, 0.0, 1.15);
        let c = f.transpose() * f;
        let stress = StressDrivenGrowth::new(rate, 0.1).unwrap();
        let fibre = FibreField::new(StrainDrivenFibreGrowth::new(rate, 1.0).unwrap(), |_x| [1.0, 1.0, 0.0]);
        let prescribed = PrescribedGrowth::new(|x, t| 1.0 + t * x[0]);
        let fibre_state = fibre.initial_state([0.0; 3]).unwrap();
        let cases: [(&dyn GrowthLaw, GrowthState); 6] = [
            (&stress, GrowthState::default()),
            (&&stress, GrowthState::default()),
            (&Box::new(stress), GrowthState::default()),
            (&Arc::new(stress), GrowthState::default()),
            (&fibre, fibre_state),
            (&prescribed, GrowthState::default()),
        ];
        for (law, state) in cases {
            let (plain, fields) = both(law, &c, &state);
            assert_eq!(plain, fields, "{law:?}");
            assert_eq!(bits(&plain), bits(&fields), "{law:?}");
        }
        // The stress-driven case grew, with a sensitivity: the comparison was not vacuous.
        let (plain, _) = both(&stress, &c, &GrowthState::default());
        assert!(plain.state.growth_tensor.variables()[0] > 1.0 && plain.dtheta_dc.is_some());
    }

    #[test]
    fn pointers_and_fibre_fields_forward_the_fields_to_the_law() {
        let elastic = NeoHookean::new(2.0, 1.0).unwrap();
        let law = NutrientDrivenGrowth::new(GrowthRate::new(1.0, 2.0, 1.0).unwrap(), 1.0, 0.2, 0.0).unwrap();
        let c = Matrix3::identity();
        let state = GrowthState::default();
        let direct = law
            .update_with_fields(&elastic, &c, &state, &[0.9], [0.0; 3], 1.0, 0.1)
            .unwrap();
        assert!(direct.state.growth_tensor.variables()[0] > 1.0);
        let boxed: Box<dyn GrowthLaw> = Box::new(law);
        let shared: Arc<dyn GrowthLaw> = Arc::new(law);
        let pointers: [&dyn GrowthLaw; 3] = [&&law, &boxed, &shared];
        for pointer in pointers {
            let update = pointer
                .update_with_fields(&elastic, &c, &state, &[0.9], [0.0; 3], 1.0, 0.1)
                .unwrap();
            assert_eq!(bits(&update), bits(&direct));
            assert!(matches!(
                pointer.update(&elastic, &c, &state, [0.0; 3], 1.0, 0.1),
                Err(MaterialError::MissingField { .. })
            ));
        }
        let fibred = FibreField::new(law, |_x| [1.0, 0.0, 0.0]);
        let update = fibred
            .update_with_fields(
                &elastic,
                &c,
                &fibred.initial_state([0.0; 3]).unwrap(),
                &[0.9],
                [0.0; 3],
                1.0,
                0.1,
            )
            .unwrap();
        assert_eq!(
            update.state.growth_tensor.variables(),
            direct.state.growth_tensor.variables()
        );
    }
}
