//! Nutrient-driven growth: the stimulus is a coupled concentration (docs/model.md (M62)–(M63)).

use super::implicit_euler::{implicit_euler_step, Stimulus};
use super::{single_variable, GrowthLaw, GrowthRate, GrowthState, GrowthUpdate, LocalNewton};
use crate::error::{require_positive, MaterialError};
use crate::hyperelastic::Hyperelastic;
use nalgebra::Matrix3;

const LAW: &str = "nutrient-driven growth";
const FIELD: &str = "concentration";

/// Nutrient-driven growth ϑ̇ = k(ϑ) ⟨s⟩, s = c/c∞ − c_crit, where c is the concentration of a
/// nutrient (oxygen, glucose) at the point, a scalar field the problem couples to the
/// mechanics (docs/model.md (M12), (M13), (M62)–(M63)).
///
/// - c is `fields[field]` of [`GrowthLaw::update_with_fields`] (index 0 unless
///   [`NutrientDrivenGrowth::with_field`] chooses another), in the user's concentration unit
///   (mol/m³, kg/m³, ...), the unit of c∞ and c_nec too;
/// - c∞ > 0 is the reference concentration (that of the supply at the surface), c_crit ∈ [0, 1)
///   the critical ratio c/c∞ below which the point does not grow; s is dimensionless, so k₀
///   is in 1/s;
/// - where c < c_nec (the necrotic threshold, ≥ 0) the point is necrotic and does not grow,
///   ϑ̇ = 0, whatever s; c_nec = 0 switches necrosis off. Necrosis is not remembered (the
///   state holds F_g only): a point whose concentration recovers grows again;
/// - a negative c (the round-off of a discrete field, e.g. −1e-12) is taken as c = 0; a NaN
///   or infinite c is [`MaterialError::NonFinite`] (`concentration`), and fewer fields than
///   `field + 1` (none at all through [`GrowthLaw::update`]) are
///   [`MaterialError::MissingField`].
///
/// ϑ grows toward ϑ_max and never shrinks. Works with any single-variable growth tensor in
/// the state (isotropic: volume growth; transversely isotropic: growth along the fibre, see
/// [`FibreField`](super::FibreField)).
///
/// Coupling is staggered: c is held fixed over the step (the concentration is solved before
/// or after the mechanics, not with it), so s does not depend on C or ϑ within the step,
/// ∂s/∂C = 0 and ∂s/∂ϑ = 0, and the update reports no sensitivity
/// ([`GrowthUpdate::dtheta_dc`] is `None`): the material tangent is that at fixed growth.
/// Implicit Euler (docs/model.md (M15)) then solves ϑ − ϑ_n − Δt k(ϑ) s = 0; for γ = 1,
/// ϑ_{n+1} = (ϑ_n + a ϑ_max)/(1 + a) with a = Δt k₀ s/(ϑ_max − 1).
///
/// ```
/// use immergrow_material::{GrowthLaw, GrowthRate, GrowthState, MaterialError, NeoHookean, NutrientDrivenGrowth};
/// use nalgebra::Matrix3;
///
/// // k₀ = 0.5 1/s, ϑ_max = 2, γ = 1; c∞ = 1 mol/m³, c_crit = 0.3, c_nec = 0.1 mol/m³.
/// let law = NutrientDrivenGrowth::new(GrowthRate::new(0.5, 2.0, 1.0)?, 1.0, 0.3, 0.1)?;
/// let elastic = NeoHookean::new(1.0, 1.0)?;
/// let (cauchy_green, state) = (Matrix3::identity(), GrowthState::default());
/// let theta = |c: f64| -> Result<f64, MaterialError> {
///     let update = law.update_with_fields(&elastic, &cauchy_green, &state, &[c], [0.0; 3], 0.1, 0.1)?;
///     Ok(update.state.growth_tensor.variables()[0])
/// };
/// // Well fed, c = 0.8 mol/m³: s = 0.5, a = 0.1 · 0.5 · 0.5 = 0.025, ϑ = 1.05/1.025.
/// assert!((theta(0.8)? - 1.05 / 1.025).abs() < 1e-14);
/// // Starved (c/c∞ = 0.2 < c_crit) or necrotic (c = 0.05 < c_nec): no growth.
/// assert_eq!(theta(0.2)?, 1.0);
/// assert_eq!(theta(0.05)?, 1.0);
/// // Without the concentration: a set-up error.
/// let missing = law.update(&elastic, &cauchy_green, &state, [0.0; 3], 0.1, 0.1);
/// assert!(matches!(missing, Err(MaterialError::MissingField { index: 0, given: 0, .. })));
/// # Ok::<(), MaterialError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NutrientDrivenGrowth {
    rate: GrowthRate,
    reference_concentration: f64,
    critical_ratio: f64,
    necrotic_threshold: f64,
    field: usize,
    newton: LocalNewton,
}

impl NutrientDrivenGrowth {
    /// The law with growth rate k(ϑ) (k₀ in 1/s), reference concentration c∞
    /// (`reference_concentration`, positive and finite), critical ratio c_crit
    /// (`critical_ratio`, in [0, 1)) and necrotic threshold c_nec (`necrotic_threshold`,
    /// finite and ≥ 0, in the unit of c∞), reading the concentration from field 0 and solved
    /// with the default [`LocalNewton`]. A value out of range is
    /// [`MaterialError::InvalidParameter`] naming `c_inf`, `c_crit` or `necrotic_threshold`.
    pub fn new(
        rate: GrowthRate,
        reference_concentration: f64,
        critical_ratio: f64,
        necrotic_threshold: f64,
    ) -> Result<Self, MaterialError> {
        let reference_concentration = require_positive("c_inf", reference_concentration)?;
        if !(critical_ratio.is_finite() && (0.0..1.0).contains(&critical_ratio)) {
            return Err(MaterialError::InvalidParameter {
                name: "c_crit",
                value: critical_ratio,
                requirement: "finite, at least 0 and less than 1".to_string(),
            });
        }
        if !(necrotic_threshold.is_finite() && necrotic_threshold >= 0.0) {
            return Err(MaterialError::InvalidParameter {
                name: "necrotic_threshold",
                value: necrotic_threshold,
                requirement: "finite and non-negative".to_string(),
            });
        }
        Ok(Self {
            rate,
            reference_concentration,
            critical_ratio,
            necrotic_threshold,
            field: 0,
            newton: LocalNewton::default(),
        })
    }

    /// The same law reading the concentration from coupled field `index` (the order in which
    /// the problem coupled its fields) instead of field 0.
    pub fn with_field(self, index: usize) -> Self {
        Self { field: index, ..self }
    }

    /// The same law with other local Newton settings.
    pub fn with_local_newton(self, newton: LocalNewton) -> Self {
        Self { newton, ..self }
    }

    /// k(ϑ).
    pub fn rate(&self) -> &GrowthRate {
        &self.rate
    }

    /// c∞, in the user's concentration unit.
    pub fn reference_concentration(&self) -> f64 {
        self.reference_concentration
    }

    /// c_crit (dimensionless, a ratio to c∞).
    pub fn critical_ratio(&self) -> f64 {
        self.critical_ratio
    }

    /// c_nec, in the unit of c∞.
    pub fn necrotic_threshold(&self) -> f64 {
        self.necrotic_threshold
    }

    /// The index of the coupled field the concentration is read from.
    pub fn field(&self) -> usize {
        self.field
    }

    /// The local Newton settings.
    pub fn local_newton(&self) -> &LocalNewton {
        &self.newton
    }

    /// True where the point is necrotic at concentration `concentration`: c⁺ < c_nec with
    /// c⁺ = max(c, 0) (never with c_nec = 0; false for a NaN c).
    pub fn is_necrotic(&self, concentration: f64) -> bool {
        clamp_round_off(concentration) < self.necrotic_threshold
    }

    /// The stimulus (dimensionless) at concentration `concentration`: s = c⁺/c∞ − c_crit with
    /// c⁺ = max(c, 0), except exactly 0 where the point is necrotic
    /// ([`NutrientDrivenGrowth::is_necrotic`]); NaN for a NaN c. The point grows where s > 0.
    pub fn stimulus(&self, concentration: f64) -> f64 {
        if self.is_necrotic(concentration) {
            return 0.0;
        }
        clamp_round_off(concentration) / self.reference_concentration - self.critical_ratio
    }

    /// |R| of every local Newton iterate of the update of `state_n` at concentration
    /// `concentration` (empty when there is no growth in the step): the convergence record
    /// of [`GrowthLaw::update_with_fields`].
    pub fn residual_history(
        &self,
        concentration: f64,
        state_n: &GrowthState,
        dt: f64,
    ) -> Result<Vec<f64>, MaterialError> {
        let mut history = Vec::new();
        self.step(concentration, state_n, dt, &mut |r| history.push(r))?;
        Ok(history)
    }

    /// The concentration c = `fields[field]`, or [`MaterialError::MissingField`].
    fn concentration(&self, fields: &[f64]) -> Result<f64, MaterialError> {
        fields.get(self.field).copied().ok_or(MaterialError::MissingField {
            law: LAW,
            field: FIELD,
            index: self.field,
            given: fields.len(),
        })
    }

    fn step(
        &self,
        concentration: f64,
        state_n: &GrowthState,
        dt: f64,
        observer: &mut impl FnMut(f64),
    ) -> Result<GrowthUpdate, MaterialError> {
        if !concentration.is_finite() {
            return Err(MaterialError::NonFinite { quantity: FIELD });
        }
        let growth_n = state_n.growth_tensor;
        let theta_n = single_variable(LAW, &growth_n)?;
        // c is held fixed over the step: s depends on neither ϑ nor C.
        let stimulus = Stimulus {
            value: self.stimulus(concentration),
            d_theta: 0.0,
            d_c: Matrix3::zeros(),
        };
        let theta = implicit_euler_step(&self.rate, &self.newton, theta_n, dt, |_| Ok(stimulus), observer)?;
        Ok(GrowthUpdate {
            state: match theta {
                None => *state_n,
                Some((theta, _)) => GrowthState::new(growth_n.with_variables(&[theta])?),
            },
            dtheta_dc: None,
            local_iterations: 0,
        })
    }
}

/// c⁺ = max(c, 0), with a NaN kept (`f64::max` would drop it).
fn clamp_round_off(concentration: f64) -> f64 {
    if concentration < 0.0 {
        0.0
    } else {
        concentration
    }
}

impl GrowthLaw for NutrientDrivenGrowth {
    /// Always [`MaterialError::MissingField`]: the law needs the concentration, which only
    /// [`GrowthLaw::update_with_fields`] gives.
    fn update(
        &self,
        elastic: &dyn Hyperelastic,
        c: &Matrix3<f64>,
        state_n: &GrowthState,
        x: [f64; 3],
        t: f64,
        dt: f64,
    ) -> Result<GrowthUpdate, MaterialError> {
        self.update_with_fields(elastic, c, state_n, &[], x, t, dt)
    }

    /// Implicit Euler with the local Newton at c = `fields[field]`; the elastic law, C, `x`
    /// and `t` are not used, and `dtheta_dc` is `None` (staggered coupling, type-level docs).
    fn update_with_fields(
        &self,
        _elastic: &dyn Hyperelastic,
        _c: &Matrix3<f64>,
        state_n: &GrowthState,
        fields: &[f64],
        _x: [f64; 3],
        _t: f64,
        dt: f64,
    ) -> Result<GrowthUpdate, MaterialError> {
        let concentration = self.concentration(fields)?;
        // One residual per iterate: the updates are one fewer.
        let mut residuals = 0usize;
        let mut update = self.step(concentration, state_n, dt, &mut |_| residuals += 1)?;
        update.local_iterations = residuals.saturating_sub(1);
        Ok(update)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::growth_law::FibreField;
    use crate::growth_tensor::{GrowthKind, GrowthTensor};
    use crate::neo_hookean::NeoHookean;
    use nalgebra::Vector3;

    fn elastic() -> NeoHookean {
        NeoHookean::new(2.0, 1.0).unwrap()
    }

    /// ϑ_{n+1} of `law` from ϑ_n = `theta_n` (isotropic) at concentration `c` over `dt`.
    fn step(law: &NutrientDrivenGrowth, theta_n: f64, c: f64, dt: f64) -> GrowthUpdate {
        let state = GrowthState::new(GrowthTensor::isotropic(theta_n).unwrap());
        law.update_with_fields(&elastic(), &Matrix3::identity(), &state, &[c], [0.0; 3], 1.0, dt)
            .unwrap()
    }

    #[test]
    fn implicit_euler_matches_the_closed_form_for_a_linear_rate() {
        // γ = 1: R(ϑ) = (1 + a) ϑ − (ϑ_n + a ϑ_max), a = Δt k₀ s/(ϑ_max − 1), is affine in ϑ,
        // so the first Newton update from ϑ_n lands on the root up to round-off, and the
        // residual there (round-off, ~ε (1 + a) ϑ_max ≪ the 1e-12 of LocalNewton) stops the
        // iteration after that one update. The tolerance 1e-12 on |R| alone would only bound
        // the error by 1e-12/(1 + a); here it is the round-off of ϑ_n − R/R′ (R and R′ each
        // about 5 roundings, so ≲ 10ε |ϑ − ϑ_n| + ε |ϑ|) and of the closed form (≲ 5ε |ϑ|),
        // both with |ϑ|, |ϑ − ϑ_n| ≤ ϑ_max: 16 ε ϑ_max bounds the difference.
        for (k0, theta_max, theta_n, c_inf, c_crit, c, dt) in [
            (0.5, 2.0, 1.0, 1.0, 0.3, 0.8, 0.1),
            (2.0, 3.0, 1.4, 5.0, 0.0, 5.0, 0.7),
            (0.05, 1.5, 1.2, 0.2, 0.5, 0.17, 3.0),
            (1.0, 10.0, 0.9, 1.0, 0.1, 1.3, 2.0),
        ] {
            let law =
                NutrientDrivenGrowth::new(GrowthRate::new(k0, theta_max, 1.0).unwrap(), c_inf, c_crit, 0.0).unwrap();
            let s = c / c_inf - c_crit;
            let a = dt * k0 * s / (theta_max - 1.0);
            let closed = (theta_n + a * theta_max) / (1.0 + a);
            let update = step(&law, theta_n, c, dt);
            let theta = update.state.growth_tensor.variables()[0];
            let bound = 16.0 * f64::EPSILON * theta_max;
            assert!(
                (theta - closed).abs() <= bound,
                "{theta} vs {closed}: {:e} > {bound:e}",
                theta - closed
            );
            assert_eq!(update.local_iterations, 1);
            assert_eq!(update.dtheta_dc, None);
            assert_eq!(
                law.residual_history(c, &GrowthState::new(GrowthTensor::isotropic(theta_n).unwrap()), dt)
                    .unwrap()
                    .len(),
                2
            );
        }
    }

    #[test]
    fn no_growth_at_or_below_the_critical_ratio_where_necrotic_or_over_no_time() {
        // c∞ = 2, c_crit = 0.25 (c = 0.5 is exactly at the threshold), c_nec = 0.8: necrosis
        // stops growth even where c/c∞ − c_crit > 0.
        let law = NutrientDrivenGrowth::new(GrowthRate::new(1.0, 2.0, 2.0).unwrap(), 2.0, 0.25, 0.8).unwrap();
        assert_eq!(law.stimulus(0.5), 0.0);
        assert!(law.is_necrotic(0.7) && !law.is_necrotic(0.8));
        assert_eq!(law.stimulus(0.7), 0.0);
        assert!(law.stimulus(1.0) > 0.0);
        let no_growth = |c: f64, dt: f64| {
            let update = step(&law, 1.1, c, dt);
            assert_eq!(
                update.state,
                GrowthState::new(GrowthTensor::isotropic(1.1).unwrap()),
                "c = {c}, dt = {dt}"
            );
            assert_eq!((update.dtheta_dc, update.local_iterations), (None, 0));
        };
        no_growth(0.5, 0.1); // at c_crit (and below c_nec)
        no_growth(0.7, 0.1); // necrotic although c/c∞ − c_crit = 0.1 > 0
        no_growth(0.0, 0.1);
        no_growth(-1e-12, 0.1);
        no_growth(1.0, 0.0); // well fed, no time
        assert!(step(&law, 1.1, 1.0, 0.1).state.growth_tensor.variables()[0] > 1.1);

        // Without necrosis and without a critical ratio, the round-off −1e-12 is c = 0: s = 0.
        let law = NutrientDrivenGrowth::new(GrowthRate::new(1.0, 2.0, 2.0).unwrap(), 2.0, 0.0, 0.0).unwrap();
        assert!(!law.is_necrotic(-1e-12) && !law.is_necrotic(0.0));
        assert_eq!(law.stimulus(-1e-12), 0.0);
        assert_eq!(step(&law, 1.0, -1e-12, 0.1).state, GrowthState::default());
        assert!(law.stimulus(f64::NAN).is_nan() && !law.is_necrotic(f64::NAN));
    }

    #[test]
    fn small_steps_agree_with_the_explicit_first_order_growth() {
        // ϑ = 1 + δ with δ = Δt s k(1 + δ) ≤ Δt s k₀ (k decreasing), so
        // d = 1 + k₀ Δt s − ϑ = Δt s (k₀ − k(1 + δ)) = Δt s |k′(ξ)| δ, ξ ∈ (1, 1 + δ). For γ ≥ 1,
        // |k′| decreases in ϑ, so 0 ≤ d ≤ k₀ |k′(1)| Δt² s² with |k′(1)| = k₀ γ/(ϑ_max − 1), and
        // d/(k₀ |k′(1)| Δt² s²) = 1 − O(Δt). The local Newton stops at |R| ≤ 1e-12 with
        // R′ = 1 + Δt s |k′| ≥ 1, which moves ϑ by at most 1e-12 more.
        let (k0, theta_max, gamma) = (0.8, 1.5, 2.0);
        let law = NutrientDrivenGrowth::new(GrowthRate::new(k0, theta_max, gamma).unwrap(), 1.0, 0.2, 0.05).unwrap();
        let c = 0.8;
        let s = law.stimulus(c);
        let newton = law.local_newton().tolerance();
        let slope = k0 * gamma / (theta_max - 1.0);
        for dt in [1e-2, 1e-3, 1e-4] {
            let theta = step(&law, 1.0, c, dt).state.growth_tensor.variables()[0];
            let d = 1.0 + k0 * dt * s - theta;
            let leading = k0 * slope * dt * dt * s * s;
            assert!(
                d >= -newton && d <= leading + newton,
                "dt = {dt}: d = {d:e}, bound {leading:e}"
            );
            if dt == 1e-4 {
                assert!(d >= 0.99 * leading, "dt = {dt}: d = {d:e} is not O(dt²) ~ {leading:e}");
            }
        }
    }

    #[test]
    fn missing_fields_and_non_finite_concentrations_are_errors() {
        let law = NutrientDrivenGrowth::new(GrowthRate::new(1.0, 2.0, 1.0).unwrap(), 1.0, 0.1, 0.0).unwrap();
        let state = GrowthState::default();
        let c = Matrix3::identity();
        let missing = law.update(&elastic(), &c, &state, [0.0; 3], 1.0, 0.1).unwrap_err();
        assert_eq!(
            missing,
            MaterialError::MissingField {
                law: LAW,
                field: "concentration",
                index: 0,
                given: 0
            }
        );
        assert_eq!(
            missing.to_string(),
            "nutrient-driven growth needs the coupled field 'concentration' (index 0), the problem couples 0 field(s)"
        );
        assert!(!missing.calls_for_smaller_step());
        let third = law.with_field(2);
        let err = third
            .update_with_fields(&elastic(), &c, &state, &[1.0, 1.0], [0.0; 3], 1.0, 0.1)
            .unwrap_err();
        assert!(
            matches!(err, MaterialError::MissingField { index: 2, given: 2, .. }),
            "{err}"
        );
        let grown = third
            .update_with_fields(&elastic(), &c, &state, &[0.0, 0.0, 1.0], [0.0; 3], 1.0, 0.1)
            .unwrap();
        assert!(grown.state.growth_tensor.variables()[0] > 1.0);
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let err = law
                .update_with_fields(&elastic(), &c, &state, &[bad], [0.0; 3], 1.0, 0.1)
                .unwrap_err();
            assert_eq!(
                err,
                MaterialError::NonFinite {
                    quantity: "concentration"
                }
            );
            assert!(err.calls_for_smaller_step());
        }
        let orthotropic =
            GrowthState::new(GrowthTensor::orthotropic([1.0; 3], [Vector3::x(), Vector3::y(), Vector3::z()]).unwrap());
        let err = law
            .update_with_fields(&elastic(), &c, &orthotropic, &[1.0], [0.0; 3], 1.0, 0.1)
            .unwrap_err();
        assert!(
            matches!(err, MaterialError::IncompatibleGrowthTensor { law: LAW, .. }),
            "{err}"
        );
    }

    #[test]
    fn parameters_are_validated_by_name() {
        let rate = GrowthRate::new(1.0, 2.0, 1.0).unwrap();
        let name = |result: Result<NutrientDrivenGrowth, MaterialError>| match result {
            Err(MaterialError::InvalidParameter { name, .. }) => name,
            other => panic!("unexpected {other:?}"),
        };
        for c_inf in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert_eq!(name(NutrientDrivenGrowth::new(rate, c_inf, 0.1, 0.0)), "c_inf");
        }
        for c_crit in [-0.1, 1.0, f64::NAN] {
            assert_eq!(name(NutrientDrivenGrowth::new(rate, 1.0, c_crit, 0.0)), "c_crit");
        }
        for c_nec in [-1e-3, f64::NAN, f64::INFINITY] {
            assert_eq!(
                name(NutrientDrivenGrowth::new(rate, 1.0, 0.1, c_nec)),
                "necrotic_threshold"
            );
        }
        let law = NutrientDrivenGrowth::new(rate, 2.0, 0.0, 0.5).unwrap().with_field(1);
        assert_eq!(
            (
                law.reference_concentration(),
                law.critical_ratio(),
                law.necrotic_threshold(),
                law.field()
            ),
            (2.0, 0.0, 0.5, 1)
        );
    }

    #[test]
    fn fibre_growth_tensor_grows_along_the_fibre_with_the_isotropic_rate() {
        let law = NutrientDrivenGrowth::new(GrowthRate::new(1.5, 2.0, 2.0).unwrap(), 1.0, 0.2, 0.1).unwrap();
        let fibred = FibreField::new(law, |_x| [0.0, 0.0, 2.0]);
        let state = fibred.initial_state([0.0; 3]).unwrap();
        let f = Matrix3::new(1.1, 0.05, 0.0, 0.0, 1.05, 0.02, 0.0, 0.0, 1.2);
        // Through the wrapper, which forwards the fields to the law.
        let update = fibred
            .update_with_fields(&elastic(), &(f.transpose() * f), &state, &[0.9], [0.0; 3], 1.0, 0.2)
            .unwrap();
        let growth = update.state.growth_tensor;
        assert_eq!(growth.kind(), GrowthKind::TransverselyIsotropic);
        assert_eq!(growth.fibre(), Some(Vector3::z()));
        // The scalar equation does not see the kind of growth tensor: the same ϑ as isotropic.
        assert_eq!(
            growth.variables(),
            step(&law, 1.0, 0.9, 0.2).state.growth_tensor.variables()
        );
        assert!(growth.variables()[0] > 1.0);
        let expected = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, growth.variables()[0]));
        assert!((growth.tensor() - expected).amax() < 1e-15);
        assert_eq!(update.dtheta_dc, None);
    }
}
