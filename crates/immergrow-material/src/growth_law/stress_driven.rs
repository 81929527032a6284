//! Stress-driven growth: the stimulus is the trace of the Mandel stress (docs/model.md (M14)).

use super::implicit_euler::{implicit_euler_step, Stimulus};
use super::{single_variable, GrowthLaw, GrowthRate, GrowthState, GrowthUpdate, LocalNewton};
use crate::error::{require_finite, MaterialError};
use crate::growth_tensor::GrowthTensor;
use crate::hyperelastic::Hyperelastic;
use crate::tensor::left_double_contraction;
use nalgebra::Matrix3;

const LAW: &str = "stress-driven growth";

/// Stress-driven growth ϑ̇ = k(ϑ) ⟨φ⟩, φ = tr(Mₑ) − p_crit, with Mₑ = Cₑ Sₑ the Mandel stress
/// of the intermediate configuration (Göktepe, Abilez, Kuhl 2010; docs/model.md (M12)–(M15)).
///
/// Growth happens only under a trace of the Mandel stress above p_crit (Pa; positive values
/// of tr Mₑ are tension); ϑ grows toward ϑ_max and never shrinks. Works with any
/// single-variable growth tensor in the state (isotropic: volume growth; transversely
/// isotropic: growth along the fibre). For the Neo-Hookean law (docs/model.md (M6)),
/// tr Mₑ = μ (I₁ − 3) + 3λ ln Jₑ.
///
/// Linearisation: with Cₑ = F_g⁻ᵀ C F_g⁻¹ and L = (∂F_g/∂ϑ) F_g⁻¹,
/// ∂φ/∂Cₑ = Sₑ + ½ Cₑ : ℂₑ, ∂φ/∂C = F_g⁻¹ (∂φ/∂Cₑ) F_g⁻ᵀ, ∂φ/∂ϑ = −(∂φ/∂Cₑ) : (Lᵀ Cₑ + Cₑ L).
///
/// ```
/// use immergrow_material::{GrowthLaw, GrowthRate, GrowthState, NeoHookean, StressDrivenGrowth};
/// use nalgebra::Matrix3;
///
/// let law = StressDrivenGrowth::new(GrowthRate::new(1.0, 2.0, 2.0).unwrap(), 0.0).unwrap();
/// let elastic = NeoHookean::new(1.0, 1.0).unwrap();
/// let c = Matrix3::identity() * 1.44; // F = 1.2 I: tension
/// let update = law.update(&elastic, &c, &GrowthState::default(), [0.0; 3], 0.1, 0.1).unwrap();
/// let theta = update.state.growth_tensor.variables()[0];
/// assert!(theta > 1.0 && theta < 2.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StressDrivenGrowth {
    rate: GrowthRate,
    critical_pressure: f64,
    newton: LocalNewton,
}

impl StressDrivenGrowth {
    /// The law with growth rate k(ϑ) and threshold p_crit (`critical_pressure`, Pa, finite),
    /// solved with the default [`LocalNewton`].
    pub fn new(rate: GrowthRate, critical_pressure: f64) -> Result<Self, MaterialError> {
        let critical_pressure = require_finite("p_crit", critical_pressure)?;
        Ok(Self {
            rate,
            critical_pressure,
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

    /// p_crit in Pa.
    pub fn critical_pressure(&self) -> f64 {
        self.critical_pressure
    }

    /// The local Newton settings.
    pub fn local_newton(&self) -> &LocalNewton {
        &self.newton
    }

    /// The stimulus φ = tr(Cₑ Sₑ) − p_crit (Pa) at right Cauchy–Green tensor `c` and growth
    /// tensor `growth`.
    pub fn stimulus(
        &self,
        elastic: &dyn Hyperelastic,
        c: &Matrix3<f64>,
        growth: &GrowthTensor,
    ) -> Result<f64, MaterialError> {
        let c_e = growth.elastic_right_cauchy_green(c);
        Ok(c_e.dot(&elastic.stress(&c_e)?) - self.critical_pressure)
    }

    /// |R| of every local Newton iterate of the update of `state_n` (empty when there is no
    /// growth in the step): the convergence record of [`GrowthLaw::update`].
    pub fn residual_history(
        &self,
        elastic: &dyn Hyperelastic,
        c: &Matrix3<f64>,
        state_n: &GrowthState,
        dt: f64,
    ) -> Result<Vec<f64>, MaterialError> {
        let mut history = Vec::new();
        self.step(elastic, c, state_n, dt, &mut |r| history.push(r))?;
        Ok(history)
    }

    fn step(
        &self,
        elastic: &dyn Hyperelastic,
        c: &Matrix3<f64>,
        state_n: &GrowthState,
        dt: f64,
        observer: &mut impl FnMut(f64),
    ) -> Result<GrowthUpdate, MaterialError> {
        let growth_n = state_n.growth_tensor;
        let theta_n = single_variable(LAW, &growth_n)?;
        let stimulus = |theta: f64| self.linearised_stimulus(elastic, c, &growth_n.with_variables(&[theta])?);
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

    /// φ with ∂φ/∂ϑ and ∂φ/∂C at (C, ϑ) (type-level docs).
    fn linearised_stimulus(
        &self,
        elastic: &dyn Hyperelastic,
        c: &Matrix3<f64>,
        growth: &GrowthTensor,
    ) -> Result<Stimulus, MaterialError> {
        let g = growth.inverse();
        let c_e = g.transpose() * c * g;
        let response = elastic.evaluate(&c_e)?;
        let dphi_dce = response.stress + left_double_contraction(&c_e, &response.tangent) * 0.5;
        let l = growth.first_derivative() * g;
        let dce_dtheta = -(l.transpose() * c_e + c_e * l);
        Ok(Stimulus {
            value: c_e.dot(&response.stress) - self.critical_pressure,
            d_theta: dphi_dce.dot(&dce_dtheta),
            d_c: g * dphi_dce * g.transpose(),
        })
    }
}

impl GrowthLaw for StressDrivenGrowth {
    /// Implicit Euler with the local Newton; `x` and `t` are not used (the stimulus is local).
    fn update(
        &self,
        elastic: &dyn Hyperelastic,
        c: &Matrix3<f64>,
        state_n: &GrowthState,
        _x: [f64; 3],
        _t: f64,
        dt: f64,
    ) -> Result<GrowthUpdate, MaterialError> {
        // One residual per iterate: the updates are one fewer.
        let mut residuals = 0usize;
        let mut update = self.step(elastic, c, state_n, dt, &mut |_| residuals += 1)?;
        update.local_iterations = residuals.saturating_sub(1);
        Ok(update)
    }
}
