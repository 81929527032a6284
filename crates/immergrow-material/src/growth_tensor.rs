//! Growth kinematics: the growth tensor F_g of the split F = Fₑ F_g (docs/model.md (M2)), and
//! the pull-back of elastic stresses and tangents to the reference configuration under
//! either energy convention.

use crate::error::{require_positive, MaterialError};
use crate::tensor::{contract_first_and_third, contract_second_and_fourth, Tensor4};
use nalgebra::{Matrix3, Vector3};

/// Tolerance on |d₀| − 1 and on the orthonormality of a frame, before normalisation.
const DIRECTION_TOLERANCE: f64 = 1e-6;

/// Which volume the strain energy is counted per (docs/model.md (M5)).
///
/// The hyperelastic law gives ψ(Cₑ) per unit volume of whatever it is written in; the
/// reference-configuration energy density is then
/// - [`PerReferenceVolume`](Self::PerReferenceVolume) (the paper's default, S = 2ρ₀ ∂ψ/∂C):
///   W(F) = ψ(Cₑ), S = F_g⁻¹ Sₑ F_g⁻ᵀ, ℂ_MJNL = F_g⁻¹_MA F_g⁻¹_JB F_g⁻¹_NC F_g⁻¹_LD ℂₑ_ABCD;
/// - [`PerIntermediateVolume`](Self::PerIntermediateVolume) (ψ per unit grown volume, as in
///   many growth codes): W(F) = J_g ψ(Cₑ), so W, S, ℂ, P and A all gain the factor J_g.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
pub enum EnergyConvention {
    /// W = ψ(Cₑ): energy per unit reference volume (the paper's default).
    #[default]
    #[cfg_attr(feature = "serde", serde(rename = "reference"))]
    PerReferenceVolume,
    /// W = J_g ψ(Cₑ): ψ is energy per unit intermediate (grown) volume.
    #[cfg_attr(feature = "serde", serde(rename = "intermediate"))]
    PerIntermediateVolume,
}

impl EnergyConvention {
    /// The scene name: `reference` or `intermediate` (`[material] energy`).
    pub fn name(self) -> &'static str {
        match self {
            EnergyConvention::PerReferenceVolume => "reference",
            EnergyConvention::PerIntermediateVolume => "intermediate",
        }
    }

    /// The factor W/ψ: 1 per reference volume, J_g per intermediate volume.
    #[inline]
    pub fn volume_factor(self, growth_jacobian: f64) -> f64 {
        match self {
            EnergyConvention::PerReferenceVolume => 1.0,
            EnergyConvention::PerIntermediateVolume => growth_jacobian,
        }
    }
}

/// The three families of growth tensor (docs/model.md (M3)).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GrowthKind {
    /// F_g = ϑ I (docs/model.md (M3)): one growth variable.
    Isotropic,
    /// F_g = I + (ϑ − 1) d₀⊗d₀: growth along the unit fibre d₀ only; one growth variable.
    TransverselyIsotropic,
    /// F_g = Σₐ ϑₐ dₐ⊗dₐ in an orthonormal frame {dₐ}: three growth variables.
    Orthotropic,
}

impl GrowthKind {
    /// The name used in error messages.
    pub fn name(self) -> &'static str {
        match self {
            GrowthKind::Isotropic => "isotropic",
            GrowthKind::TransverselyIsotropic => "transversely isotropic",
            GrowthKind::Orthotropic => "orthotropic",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Isotropic { theta: f64 },
    TransverselyIsotropic { theta: f64, fibre: Vector3<f64> },
    Orthotropic { theta: [f64; 3], frame: [Vector3<f64>; 3] },
}

/// A growth tensor F_g with its growth variables ϑ (dimensionless stretch ratios, ϑ > 0;
/// ϑ > 1 is growth, ϑ < 1 shrinkage, ϑ = 1 no growth) and its directions.
///
/// J_g = det F_g is the volume ratio of growth: J = det F = Jₑ J_g. Constructed only through
/// validated constructors, so ϑ > 0, |d₀| = 1 and frames are orthonormal.
///
/// ```
/// use immergrow_material::GrowthTensor;
/// use nalgebra::Vector3;
///
/// let fibre = GrowthTensor::transversely_isotropic(1.5, Vector3::new(0.0, 0.0, 1.0)).unwrap();
/// assert_eq!(fibre.jacobian(), 1.5);
/// assert_eq!(fibre.tensor()[(2, 2)], 1.5);
/// assert!(GrowthTensor::transversely_isotropic(1.5, Vector3::new(0.0, 0.0, 2.0)).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GrowthTensor {
    kind: Kind,
}

impl Default for GrowthTensor {
    /// No growth: F_g = I.
    fn default() -> Self {
        Self::identity()
    }
}

impl GrowthTensor {
    /// No growth, F_g = I, as an isotropic growth tensor with ϑ = 1.
    pub fn identity() -> Self {
        Self {
            kind: Kind::Isotropic { theta: 1.0 },
        }
    }

    /// Isotropic growth F_g = ϑ I (docs/model.md (M3)); ϑ must be positive and finite.
    pub fn isotropic(theta: f64) -> Result<Self, MaterialError> {
        Ok(Self {
            kind: Kind::Isotropic {
                theta: require_positive("theta", theta)?,
            },
        })
    }

    /// Transversely isotropic (fibre) growth F_g = I + (ϑ − 1) d₀⊗d₀; ϑ > 0, and |d₀| = 1
    /// within 1e-6 (then normalised exactly), else [`MaterialError::NotUnitDirection`].
    pub fn transversely_isotropic(theta: f64, fibre: Vector3<f64>) -> Result<Self, MaterialError> {
        let theta = require_positive("theta", theta)?;
        Ok(Self {
            kind: Kind::TransverselyIsotropic {
                theta,
                fibre: unit_direction("d0", fibre)?,
            },
        })
    }

    /// Orthotropic growth F_g = Σₐ ϑₐ dₐ⊗dₐ; each ϑₐ > 0, and the frame orthonormal within
    /// 1e-6 (then re-orthonormalised by Gram–Schmidt), else
    /// [`MaterialError::NonOrthonormalFrame`].
    pub fn orthotropic(theta: [f64; 3], frame: [Vector3<f64>; 3]) -> Result<Self, MaterialError> {
        for t in theta {
            require_positive("theta", t)?;
        }
        Ok(Self {
            kind: Kind::Orthotropic {
                theta,
                frame: orthonormal_frame(frame)?,
            },
        })
    }

    /// Which family the tensor belongs to.
    pub fn kind(&self) -> GrowthKind {
        match self.kind {
            Kind::Isotropic { .. } => GrowthKind::Isotropic,
            Kind::TransverselyIsotropic { .. } => GrowthKind::TransverselyIsotropic,
            Kind::Orthotropic { .. } => GrowthKind::Orthotropic,
        }
    }

    /// The growth variables: `[ϑ]` for isotropic and fibre growth, `[ϑ₁, ϑ₂, ϑ₃]` for
    /// orthotropic growth (one per frame direction).
    #[inline]
    pub fn variables(&self) -> &[f64] {
        match &self.kind {
            Kind::Isotropic { theta } | Kind::TransverselyIsotropic { theta, .. } => std::slice::from_ref(theta),
            Kind::Orthotropic { theta, .. } => theta,
        }
    }

    /// The same family and directions with new growth variables (length as
    /// [`GrowthTensor::variables`], each positive and finite).
    #[inline]
    pub fn with_variables(&self, theta: &[f64]) -> Result<Self, MaterialError> {
        let expected = self.variables().len();
        if theta.len() != expected {
            return Err(MaterialError::WrongVariableCount {
                expected,
                found: theta.len(),
            });
        }
        for &t in theta {
            require_positive("theta", t)?;
        }
        let kind = match self.kind {
            Kind::Isotropic { .. } => Kind::Isotropic { theta: theta[0] },
            Kind::TransverselyIsotropic { fibre, .. } => Kind::TransverselyIsotropic { theta: theta[0], fibre },
            Kind::Orthotropic { frame, .. } => Kind::Orthotropic {
                theta: [theta[0], theta[1], theta[2]],
                frame,
            },
        };
        Ok(Self { kind })
    }

    /// The fibre d₀ of transversely isotropic growth (unit length), `None` otherwise.
    pub fn fibre(&self) -> Option<Vector3<f64>> {
        match self.kind {
            Kind::TransverselyIsotropic { fibre, .. } => Some(fibre),
            _ => None,
        }
    }

    /// The orthonormal frame {d₁, d₂, d₃} of orthotropic growth, `None` otherwise.
    pub fn frame(&self) -> Option<[Vector3<f64>; 3]> {
        match self.kind {
            Kind::Orthotropic { frame, .. } => Some(frame),
            _ => None,
        }
    }

    /// F_g itself (dimensionless).
    #[inline]
    pub fn tensor(&self) -> Matrix3<f64> {
        match self.kind {
            Kind::Isotropic { theta } => Matrix3::identity() * theta,
            Kind::TransverselyIsotropic { theta, fibre } => {
                Matrix3::identity() + fibre * fibre.transpose() * (theta - 1.0)
            }
            Kind::Orthotropic { theta, frame } => spectral(theta, frame),
        }
    }

    /// F_g⁻¹: ϑ⁻¹ I, I + (ϑ⁻¹ − 1) d₀⊗d₀, or Σₐ ϑₐ⁻¹ dₐ⊗dₐ.
    #[inline]
    pub fn inverse(&self) -> Matrix3<f64> {
        match self.kind {
            Kind::Isotropic { theta } => Matrix3::identity() * theta.recip(),
            Kind::TransverselyIsotropic { theta, fibre } => {
                Matrix3::identity() + fibre * fibre.transpose() * (theta.recip() - 1.0)
            }
            Kind::Orthotropic { theta, frame } => spectral(theta.map(f64::recip), frame),
        }
    }

    /// J_g = det F_g: ϑ³, ϑ, or ϑ₁ϑ₂ϑ₃.
    #[inline]
    pub fn jacobian(&self) -> f64 {
        match self.kind {
            Kind::Isotropic { theta } => theta * theta * theta,
            Kind::TransverselyIsotropic { theta, .. } => theta,
            Kind::Orthotropic { theta, .. } => theta[0] * theta[1] * theta[2],
        }
    }

    /// ∂F_g/∂ϑₐ for growth variable `a`: I, d₀⊗d₀, or dₐ⊗dₐ; `None` if there is no
    /// variable `a`.
    pub fn derivative(&self, a: usize) -> Option<Matrix3<f64>> {
        match self.kind {
            Kind::Orthotropic { frame, .. } if a < 3 => Some(frame[a] * frame[a].transpose()),
            _ if a == 0 => Some(self.first_derivative()),
            _ => None,
        }
    }

    /// ∂F_g/∂ϑ₀: every growth tensor has a variable 0.
    #[inline]
    pub(crate) fn first_derivative(&self) -> Matrix3<f64> {
        match self.kind {
            Kind::Isotropic { .. } => Matrix3::identity(),
            Kind::TransverselyIsotropic { fibre, .. } => fibre * fibre.transpose(),
            Kind::Orthotropic { frame, .. } => frame[0] * frame[0].transpose(),
        }
    }

    /// The elastic deformation gradient Fₑ = F F_g⁻¹ (docs/model.md (M2)).
    #[inline]
    pub fn elastic_deformation(&self, f: &Matrix3<f64>) -> Matrix3<f64> {
        match self.kind {
            Kind::Isotropic { theta } => f * theta.recip(),
            _ => f * self.inverse(),
        }
    }

    /// The elastic right Cauchy–Green tensor Cₑ = F_g⁻ᵀ C F_g⁻¹ (docs/model.md (M4)).
    pub fn elastic_right_cauchy_green(&self, c: &Matrix3<f64>) -> Matrix3<f64> {
        let g = self.inverse();
        g.transpose() * c * g
    }

    /// The reference second Piola–Kirchhoff stress S = f F_g⁻¹ Sₑ F_g⁻ᵀ, f = 1 or J_g by
    /// `convention` (docs/model.md (M9)).
    pub fn pull_back_stress(&self, s_e: &Matrix3<f64>, convention: EnergyConvention) -> Matrix3<f64> {
        let g = self.inverse();
        g * s_e * g.transpose() * convention.volume_factor(self.jacobian())
    }

    /// The reference tangent ℂ_MJNL = f F_g⁻¹_MA F_g⁻¹_JB F_g⁻¹_NC F_g⁻¹_LD ℂₑ_ABCD, f = 1 or
    /// J_g by `convention` (docs/model.md (M9)).
    pub fn pull_back_tangent(&self, tangent_e: &Tensor4, convention: EnergyConvention) -> Tensor4 {
        let factor = convention.volume_factor(self.jacobian());
        match self.kind {
            Kind::Isotropic { theta } => tangent_e * (factor / (theta * theta * theta * theta)),
            _ => {
                let g = self.inverse();
                contract_first_and_third(&contract_second_and_fourth(tangent_e, &g), &g) * factor
            }
        }
    }

    /// The reference first Piola–Kirchhoff stress P = f Pₑ F_g⁻ᵀ (= F S), f = 1 or J_g by
    /// `convention`, from the elastic one Pₑ = Fₑ Sₑ.
    #[inline]
    pub fn pull_back_first_piola_kirchhoff(&self, p_e: &Matrix3<f64>, convention: EnergyConvention) -> Matrix3<f64> {
        let factor = convention.volume_factor(self.jacobian());
        match self.kind {
            Kind::Isotropic { theta } => p_e * (factor / theta),
            _ => p_e * self.inverse().transpose() * factor,
        }
    }

    /// The reference first-elasticity tangent A_iJkL = f Aₑ_iBkD F_g⁻¹_JB F_g⁻¹_LD at fixed
    /// growth, f = 1 or J_g by `convention`, from Aₑ = ∂Pₑ/∂Fₑ (since Fₑ = F F_g⁻¹ and
    /// P = f Pₑ F_g⁻ᵀ).
    pub fn pull_back_first_elasticity(&self, a_e: &Tensor4, convention: EnergyConvention) -> Tensor4 {
        let mut a = *a_e;
        self.pull_back_first_elasticity_in_place(&mut a, convention);
        a
    }

    /// [`GrowthTensor::pull_back_first_elasticity`] overwriting its argument (no 9×9 copy
    /// for isotropic growth, the common case of assembly).
    #[inline]
    pub(crate) fn pull_back_first_elasticity_in_place(&self, a: &mut Tensor4, convention: EnergyConvention) {
        let factor = convention.volume_factor(self.jacobian());
        match self.kind {
            Kind::Isotropic { theta } => *a *= factor / (theta * theta),
            _ => *a = contract_second_and_fourth(a, &self.inverse()) * factor,
        }
    }
}

/// Σₐ vₐ dₐ⊗dₐ.
fn spectral(values: [f64; 3], frame: [Vector3<f64>; 3]) -> Matrix3<f64> {
    (0..3).map(|a| frame[a] * frame[a].transpose() * values[a]).sum()
}

/// `d` normalised, after checking | |d| − 1 | ≤ 1e-6.
fn unit_direction(name: &'static str, d: Vector3<f64>) -> Result<Vector3<f64>, MaterialError> {
    let norm = d.norm();
    if norm.is_finite() && (norm - 1.0).abs() <= DIRECTION_TOLERANCE {
        Ok(d / norm)
    } else {
        Err(MaterialError::NotUnitDirection { name, norm })
    }
}

/// The frame re-orthonormalised by Gram–Schmidt, after checking max |dₐ·d_b − δ_ab| ≤ 1e-6.
fn orthonormal_frame(frame: [Vector3<f64>; 3]) -> Result<[Vector3<f64>; 3], MaterialError> {
    let mut deviation = 0.0_f64;
    for a in 0..3 {
        for b in 0..3 {
            let delta = if a == b { 1.0 } else { 0.0 };
            let gram = frame[a].dot(&frame[b]);
            deviation = if gram.is_finite() {
                deviation.max((gram - delta).abs())
            } else {
                f64::INFINITY
            };
        }
    }
    if deviation > DIRECTION_TOLERANCE {
        return Err(MaterialError::NonOrthonormalFrame { deviation });
    }
    let d1 = frame[0].normalize();
    let d2 = (frame[1] - d1 * d1.dot(&frame[1])).normalize();
    let d3 = (frame[2] - d1 * d1.dot(&frame[2]) - d2 * d2.dot(&frame[2])).normalize();
    Ok([d1, d2, d3])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame() -> [Vector3<f64>; 3] {
        let r = nalgebra::Rotation3::from_scaled_axis(Vector3::new(0.3, -0.8, 0.5));
        [r * Vector3::x(), r * Vector3::y(), r * Vector3::z()]
    }

    fn all_kinds() -> Vec<GrowthTensor> {
        vec![
            GrowthTensor::isotropic(1.3).unwrap(),
            GrowthTensor::transversely_isotropic(0.7, Vector3::new(0.6, 0.0, 0.8)).unwrap(),
            GrowthTensor::orthotropic([1.2, 0.8, 2.5], frame()).unwrap(),
        ]
    }

    #[test]
    fn inverse_and_jacobian_match_the_tensor() {
        for g in all_kinds() {
            let fg = g.tensor();
            assert!((fg * g.inverse() - Matrix3::identity()).norm() < 1e-14, "{g:?}");
            assert!((fg.determinant() - g.jacobian()).abs() < 1e-13, "{g:?}");
        }
    }

    #[test]
    fn derivative_matches_finite_differences_in_each_variable() {
        let h = 1e-6;
        for g in all_kinds() {
            let theta = g.variables().to_vec();
            for a in 0..theta.len() {
                let (mut up, mut down) = (theta.clone(), theta.clone());
                up[a] += h;
                down[a] -= h;
                let fd =
                    (g.with_variables(&up).unwrap().tensor() - g.with_variables(&down).unwrap().tensor()) / (2.0 * h);
                assert!((fd - g.derivative(a).unwrap()).norm() < 1e-9, "{g:?} variable {a}");
            }
            assert!(g.derivative(theta.len()).is_none());
        }
    }

    #[test]
    fn fibre_growth_stretches_the_fibre_only() {
        let d0 = Vector3::new(0.0, 0.6, 0.8);
        let g = GrowthTensor::transversely_isotropic(1.7, d0).unwrap();
        assert!((g.tensor() * d0 - d0 * 1.7).norm() < 1e-15);
        let across = Vector3::new(1.0, 0.0, 0.0);
        assert!((g.tensor() * across - across).norm() < 1e-15);
    }

    #[test]
    fn directions_and_frames_are_checked() {
        let bad = GrowthTensor::transversely_isotropic(1.0, Vector3::new(1.0, 1.0, 0.0)).unwrap_err();
        assert!(
            matches!(bad, MaterialError::NotUnitDirection { name: "d0", .. }),
            "{bad}"
        );
        let mut skew = frame();
        skew[1] += skew[0] * 0.01;
        assert!(matches!(
            GrowthTensor::orthotropic([1.0; 3], skew).unwrap_err(),
            MaterialError::NonOrthonormalFrame { .. }
        ));
        let mut nan = frame();
        nan[2].x = f64::NAN;
        assert!(GrowthTensor::orthotropic([1.0; 3], nan).is_err());
        assert!(GrowthTensor::isotropic(0.0).is_err());
        assert!(GrowthTensor::isotropic(f64::INFINITY).is_err());
        assert!(GrowthTensor::orthotropic([1.0, -1.0, 1.0], frame()).is_err());
        let iso = GrowthTensor::identity();
        assert_eq!(
            iso.with_variables(&[1.0, 2.0]).unwrap_err(),
            MaterialError::WrongVariableCount { expected: 1, found: 2 }
        );
    }

    #[test]
    fn nearly_orthonormal_frames_are_made_exactly_orthonormal() {
        let mut f = frame();
        f[1] += f[0] * 1e-8;
        let g = GrowthTensor::orthotropic([1.0, 2.0, 3.0], f).unwrap();
        let d = g.frame().unwrap();
        assert!(d[0].dot(&d[1]).abs() < 1e-15 && (d[1].norm() - 1.0).abs() < 1e-15);
    }
}
