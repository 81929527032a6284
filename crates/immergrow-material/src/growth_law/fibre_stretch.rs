//! Strain-driven fibre growth: the stimulus is the elastic stretch of the fibre (docs/model.md (M14)).

use super::implicit_euler::{implicit_euler_step, Stimulus};
use super::{GrowthLaw, GrowthRate, GrowthState, GrowthUpdate, LocalNewton};
use crate::error::{require_positive, MaterialError};
use crate::growth_tensor::GrowthTensor;
use crate::hyperelastic::Hyperelastic;
use nalgebra::Matrix3;

const LAW: &str = "strain-driven fibre growth";

/// Strain-driven fibre growth ϑ̇ = k(ϑ) ⟨φ⟩, φ = λₑ − λ_crit, for the transversely isotropic
/// growth tensor F_g = I + (ϑ − 1) d₀⊗d₀ (Göktepe, Abilez, Kuhl 2010; docs/model.md (M12)–(M15)).
///
/// λ = |F d₀| = √(d₀·C d₀) is the total fibre stretch and λₑ = |Fₑ d₀| = λ/ϑ the elastic one
/// (F_g⁻¹ d₀ = d₀/ϑ); the fibre grows (ϑ increases toward ϑ_max) while it is elastically
/// stretched beyond λ_crit. Both stretches are dimensionless, so k₀ is in 1/s.
///
/// Linearisation: ∂φ/∂C = d₀⊗d₀/(2λϑ), ∂φ/∂ϑ = −λ/ϑ².
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrainDrivenFibreGrowth {
    rate: GrowthRate,
    critical_stretch: f64,
    newton: LocalNewton,
}

impl StrainDrivenFibreGrowth {
    /// The law with growth rate k(ϑ) and threshold λ_crit (`critical_stretch`, positive and
    /// finite), solved with the default [`LocalNewton`].
    pub fn new(rate: GrowthRate, critical_stretch: f64) -> Result<Self, MaterialError> {
        let critical_stretch = require_positive("lambda_crit", critical_stretch)?;
        Ok(Self {
            rate,
            critical_stretch,
            newton: LocalNewton::default(),
        })
    }

    /// The same law with other local Newton settings.
    pub fn with_local_newton(self, newton: LocalNewton) -> Self {
        Self { newton, ..self }
    }

    /// k(ϑ).
    pub fn rate(&self) -> &GrowthRate {
        &self.rate
    }

    /// λ_crit.
    pub fn critical_stretch(&self) -> f64 {
        self.critical_stretch
    }

    /// The local Newton settings.
    pub fn local_newton(&self) -> &LocalNewton {
        &self.newton
    }

    /// The elastic fibre stretch λₑ = √(d₀·C d₀)/ϑ of a fibre growth tensor at `c`.
    pub fn elastic_fibre_stretch(&self, c: &Matrix3<f64>, growth: &GrowthTensor) -> Result<f64, MaterialError> {
        let (fibre_stretch, theta, _) = fibre_kinematics(c, growth)?;
        Ok(fibre_stretch / theta)
    }

    /// |R| of every local Newton iterate of the update of `state_n` (empty when there is no
    /// growth in the step).
    pub fn residual_history(
        &self,
        c: &Matrix3<f64>,
        state_n: &GrowthState,
        dt: f64,
    ) -> Result<Vec<f64>, MaterialError> {
        let mut history = Vec::new();
        self.step(c, state_n, dt, &mut |r| history.push(r))?;
        Ok(history)
    }

    fn step(
        &self,
        c: &Matrix3<f64>,
        state_n: &GrowthState,
        dt: f64,
        observer: &mut impl FnMut(f64),
    ) -> Result<GrowthUpdate, MaterialError> {
        let growth_n = state_n.growth_tensor;
        let (fibre_stretch, theta_n, fibre_dyad) = fibre_kinematics(c, &growth_n)?;
        let stimulus = |theta: f64| {
            Ok(Stimulus {
                value: fibre_stretch / theta - self.critical_stretch,
                d_theta: -fibre_stretch / (theta * theta),
                d_c: fibre_dyad / (2.0 * fibre_stretch * theta),
            })
        };
        match implicit_euler_step(&self.rate, &self.newton, theta_n, dt, stimulus, observer)? {
            None => Ok(GrowthUpdate {
                state: *state_n,
                dtheta_dc: None,
                local_iterations: 0,
            }),
            Some((theta, dtheta_dc)) => Ok(GrowthUpdate {
                state: GrowthState::new(growth_n.with_variables(&[theta])?),
                dtheta_dc: Some(dtheta_dc),
                local_iterations: 0,
            }),
        }
    }
}

/// (λ, ϑ, d₀⊗d₀) of a fibre growth tensor at C; errors for other growth tensors and for
/// C without a positive fibre stretch.
fn fibre_kinematics(c: &Matrix3<f64>, growth: &GrowthTensor) -> Result<(f64, f64, Matrix3<f64>), MaterialError> {
    let Some(fibre) = growth.fibre() else {
        return Err(MaterialError::IncompatibleGrowthTensor {
            law: LAW,
            expected: "transversely isotropic",
            found: growth.kind().name(),
        });
    };
    let squared = fibre.dot(&(c * fibre));
    if !squared.is_finite() {
        return Err(MaterialError::NonFinite { quantity: "C" });
    }
    if squared <= 0.0 {
        return Err(MaterialError::NonPositiveJacobian {
            name: "fibre stretch squared d0.C.d0",
            value: squared,
        });
    }
    Ok((squared.sqrt(), growth.variables()[0], fibre * fibre.transpose()))
}

impl GrowthLaw for StrainDrivenFibreGrowth {
    /// Implicit Euler with the local Newton; the elastic law, `x` and `t` are not used.
    fn update(
        &self,
        _elastic: &dyn Hyperelastic,
        c: &Matrix3<f64>,
        state_n: &GrowthState,
        _x: [f64; 3],
        _t: f64,
        dt: f64,
    ) -> Result<GrowthUpdate, MaterialError> {
        // One residual per iterate: the updates are one fewer.
        let mut residuals = 0usize;
        let mut update = self.step(c, state_n, dt, &mut |_| residuals += 1)?;
        update.local_iterations = residuals.saturating_sub(1);
        Ok(update)
    }
}
