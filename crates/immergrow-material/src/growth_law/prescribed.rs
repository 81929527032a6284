//! Prescribed growth: ϑ(X, t) is given, there is no evolution equation (the paper's benchmark).

use super::{require_orthotropic, single_variable, GrowthLaw, GrowthState, GrowthUpdate};
use crate::error::MaterialError;
use crate::hyperelastic::Hyperelastic;
use nalgebra::Matrix3;
use std::fmt;
use std::sync::Arc;

type ScalarField = Arc<dyn Fn([f64; 3], f64) -> f64 + Send + Sync>;
type StretchField = Arc<dyn Fn([f64; 3], f64) -> [f64; 3] + Send + Sync>;
type FibreField = Arc<dyn Fn([f64; 3]) -> [f64; 3] + Send + Sync>;

#[derive(Clone)]
enum Field {
    Scalar(ScalarField),
    Stretches(StretchField),
}

/// Growth prescribed as a field of the reference position X (m) and the time t (s):
/// ϑ_{n+1} = ϑ(X, t_{n+1}), independent of the deformation (so ∂ϑ/∂C = 0).
///
/// [`PrescribedGrowth::new`] sets the single growth variable of an isotropic or fibre growth
/// tensor, [`PrescribedGrowth::orthotropic`] the three stretches of an orthotropic one; the
/// directions stay those of the state. The paper's growing sphere is
/// `PrescribedGrowth::new(|x, t| 1.0 + t * 0.3 * norm(x))` with load steps t ∈ (0, 1]
/// (docs/model.md (M17), §14).
///
/// ```
/// use immergrow_material::{GrowthLaw, GrowthState, NeoHookean, PrescribedGrowth};
/// use nalgebra::Matrix3;
///
/// let law = PrescribedGrowth::new(|x, t| 1.0 + t * 0.3 * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt());
/// let elastic = NeoHookean::new(1.0, 1.0).unwrap();
/// let update = law.update(&elastic, &Matrix3::identity(), &GrowthState::default(), [0.0, 0.0, 1.0], 1.0, 0.1).unwrap();
/// assert!((update.state.growth_tensor.variables()[0] - 1.3).abs() < 1e-15);
/// assert!(update.dtheta_dc.is_none());
/// ```
#[derive(Clone)]
pub struct PrescribedGrowth {
    field: Field,
    /// The fibre d₀(X) of transversely isotropic growth; `None`: isotropic (or the state's).
    fibre: Option<FibreField>,
}

impl PrescribedGrowth {
    /// Growth variable ϑ(X, t) of an isotropic or transversely isotropic growth tensor. The
    /// field must return ϑ > 0; other values give [`MaterialError::InvalidParameter`].
    pub fn new(theta: impl Fn([f64; 3], f64) -> f64 + Send + Sync + 'static) -> Self {
        Self {
            field: Field::Scalar(Arc::new(theta)),
            fibre: None,
        }
    }

    /// Transversely isotropic growth F_g = I + (ϑ − 1) d₀ ⊗ d₀ along the fibre field d₀(X)
    /// (normalised where it is evaluated; a zero or non-finite direction is an error at that
    /// point), instead of isotropic growth F_g = ϑ I: the law's
    /// [initial state](GrowthLaw::initial_state) carries the fibre of each point.
    ///
    /// ```
    /// use immergrow_material::{GrowthLaw, PrescribedGrowth};
    ///
    /// let law = PrescribedGrowth::new(|_, t| 1.0 + t).with_fibre(|x| [x[0], x[1], 0.0]);
    /// let state = law.initial_state([3.0, 4.0, 1.0]).unwrap();
    /// let d0 = state.growth_tensor.fibre().unwrap();
    /// assert!((d0.x - 0.6).abs() < 1e-15 && (d0.y - 0.8).abs() < 1e-15 && d0.z == 0.0);
    /// ```
    pub fn with_fibre(mut self, fibre: impl Fn([f64; 3]) -> [f64; 3] + Send + Sync + 'static) -> Self {
        self.fibre = Some(Arc::new(fibre));
        self
    }

    /// Stretches [ϑ₁, ϑ₂, ϑ₃](X, t) of an orthotropic growth tensor, along its frame.
    pub fn orthotropic(stretches: impl Fn([f64; 3], f64) -> [f64; 3] + Send + Sync + 'static) -> Self {
        Self {
            field: Field::Stretches(Arc::new(stretches)),
            fibre: None,
        }
    }

    /// The prescribed growth variables at (X, t).
    pub fn variables(&self, x: [f64; 3], t: f64) -> Vec<f64> {
        match &self.field {
            Field::Scalar(f) => vec![f(x, t)],
            Field::Stretches(f) => f(x, t).to_vec(),
        }
    }
}

impl fmt::Debug for PrescribedGrowth {
    fn fmt(&self, out: &mut fmt::Formatter<'_>) -> fmt::Result {
        let field = match self.field {
            Field::Scalar(_) => "theta(X, t)",
            Field::Stretches(_) => "[theta_1, theta_2, theta_3](X, t)",
        };
        out.debug_struct("PrescribedGrowth")
            .field("field", &field)
            .field("fibre", &self.fibre.as_ref().map(|_| "d0(X)"))
            .finish()
    }
}

impl GrowthLaw for PrescribedGrowth {
    /// The state with the growth variable(s) of the field at (`x`, `t`); C, the elastic law
    /// and `dt` are not used.
    #[inline]
    fn update(
        &self,
        _elastic: &dyn Hyperelastic,
        _c: &Matrix3<f64>,
        state_n: &GrowthState,
        x: [f64; 3],
        t: f64,
        _dt: f64,
    ) -> Result<GrowthUpdate, MaterialError> {
        let growth = &state_n.growth_tensor;
        let growth_tensor = match &self.field {
            Field::Scalar(f) => {
                single_variable("prescribed scalar growth", growth)?;
                growth.with_variables(&[f(x, t)])?
            }
            Field::Stretches(f) => {
                require_orthotropic("prescribed orthotropic growth", growth)?;
                growth.with_variables(&f(x, t))?
            }
        };
        Ok(GrowthUpdate {
            state: GrowthState::new(growth_tensor),
            dtheta_dc: None,
            local_iterations: 0,
        })
    }

    /// Isotropic, or with [`PrescribedGrowth::with_fibre`] the fibre d₀(X) at ϑ = 1.
    fn initial_state(&self, x: [f64; 3]) -> Result<GrowthState, MaterialError> {
        match &self.fibre {
            None => Ok(GrowthState::default()),
            Some(d0) => super::fibre_field::fibre_state(d0(x)),
        }
    }
}
