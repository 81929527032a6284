//! A fibre field for any growth law: every point starts with its own fibre direction d₀(X).

use super::{GrowthLaw, GrowthState, GrowthUpdate};
use crate::error::MaterialError;
use crate::growth_tensor::GrowthTensor;
use crate::hyperelastic::Hyperelastic;
use nalgebra::{Matrix3, Vector3};
use std::fmt::Debug;
use std::sync::Arc;

/// The fibre direction d₀(X) of a point (any non-zero length; normalised per point).
pub type FibreDirection = Arc<dyn Fn([f64; 3]) -> [f64; 3] + Send + Sync>;

/// `law` with the fibre field d₀(X): its updates unchanged, its initial state at X the
/// transversely isotropic growth tensor F_g = I + (ϑ − 1) d₀⊗d₀ at ϑ = 1 along
/// d₀(X)/|d₀(X)| (docs/model.md (M12)). This is how an evolving fibre law
/// ([`StrainDrivenFibreGrowth`](super::StrainDrivenFibreGrowth)) grows along fibres that vary
/// in space (circumferential fibres of a vessel, the helix of a myocardium); the law reads d₀
/// from the state at every update. A zero or non-finite d₀(X) is
/// [`MaterialError::NotUnitDirection`] at that point.
#[derive(Clone)]
pub struct FibreField<L> {
    law: L,
    fibre: FibreDirection,
}

impl<L: GrowthLaw> FibreField<L> {
    /// `law` along the fibres `fibre(X)`.
    pub fn new(law: L, fibre: impl Fn([f64; 3]) -> [f64; 3] + Send + Sync + 'static) -> Self {
        Self {
            law,
            fibre: Arc::new(fibre),
        }
    }

    /// The law underneath.
    pub fn law(&self) -> &L {
        &self.law
    }
}

impl<L: Debug> Debug for FibreField<L> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FibreField")
            .field("law", &self.law)
            .finish_non_exhaustive()
    }
}

impl<L: GrowthLaw> GrowthLaw for FibreField<L> {
    fn update(
        &self,
        elastic: &dyn Hyperelastic,
        c: &Matrix3<f64>,
        state_n: &GrowthState,
        x: [f64; 3],
        t: f64,
        dt: f64,
    ) -> Result<GrowthUpdate, MaterialError> {
        self.law.update(elastic, c, state_n, x, t, dt)
    }

    /// The wrapped law's [`GrowthLaw::update_with_fields`], so that a law reading coupled
    /// fields (a nutrient concentration) still sees them.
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
        self.law.update_with_fields(elastic, c, state_n, fields, x, t, dt)
    }

    fn initial_state(&self, x: [f64; 3]) -> Result<GrowthState, MaterialError> {
        fibre_state((self.fibre)(x))
    }
}

/// The state at ϑ = 1 of the fibre growth tensor along `d` (normalised; a zero or
/// non-finite direction is passed on as it is, and refused by name).
pub(super) fn fibre_state(d: [f64; 3]) -> Result<GrowthState, MaterialError> {
    let d = Vector3::from(d);
    let length = d.norm();
    let unit = if length.is_finite() && length > 0.0 {
        d / length
    } else {
        d
    };
    Ok(GrowthState::new(GrowthTensor::transversely_isotropic(1.0, unit)?))
}
