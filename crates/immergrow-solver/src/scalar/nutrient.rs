//! Quasi-static nutrient transport on the current configuration, pulled back to the
//! reference (docs/model.md (M64)–(M65)).

use super::law::{ScalarLaw, ScalarPoint, SurfaceTerms, VolumeTerms};
use crate::SolverError;
use nalgebra::{Matrix3, Vector3};

/// The nutrient's uptake r(c) per unit current volume (concentration/time).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Uptake {
    /// r = β c, β ≥ 0 (1/time).
    Linear {
        /// β.
        rate: f64,
    },
    /// r = r_max c/(K + c) for c ≥ 0 (saturating), continued by its tangent at 0,
    /// r = r_max c/K, for c < 0 (the undershoot of a discrete field in a boundary layer), so
    /// that r and r′ are continuous and Newton meets no pole at c = −K.
    MichaelisMenten {
        /// r_max > 0 (concentration/time).
        max_rate: f64,
        /// K > 0 (concentration): the concentration of half the maximal uptake.
        half_saturation: f64,
    },
}

impl Uptake {
    /// r(c) and r′(c).
    pub fn rate(&self, c: f64) -> (f64, f64) {
        match *self {
            Uptake::Linear { rate } => (rate * c, rate),
            Uptake::MichaelisMenten {
                max_rate,
                half_saturation: k,
            } => {
                if c >= 0.0 {
                    (max_rate * c / (k + c), max_rate * k / ((k + c) * (k + c)))
                } else {
                    (max_rate * c / k, max_rate / k)
                }
            }
        }
    }

    /// The largest slope r′ (at c = 0; β for linear uptake, r_max/K for Michaelis–Menten).
    pub fn largest_slope(&self) -> f64 {
        self.rate(0.0).1
    }

    fn check(&self) -> Result<(), SolverError> {
        let invalid = |name: &'static str, value: f64, requirement: &str| SolverError::InvalidParameter {
            name,
            reason: format!("must be {requirement}, got {value}"),
        };
        match *self {
            Uptake::Linear { rate } if !(rate.is_finite() && rate >= 0.0) => {
                Err(invalid("rate", rate, "finite and non-negative"))
            }
            Uptake::MichaelisMenten { max_rate, .. } if !(max_rate.is_finite() && max_rate > 0.0) => {
                Err(invalid("max_rate", max_rate, "finite and positive"))
            }
            Uptake::MichaelisMenten { half_saturation, .. }
                if !(half_saturation.is_finite() && half_saturation > 0.0) =>
            {
                Err(invalid("half_saturation", half_saturation, "finite and positive"))
            }
            _ => Ok(()),
        }
    }
}

/// How the nutrient enters through the body's surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NutrientSupply {
    /// c = c∞ on the surface (imposed by Nitsche or penalty).
    SurfaceValue {
        /// c∞ (concentration).
        value: f64,
    },
    /// Exchange with the surroundings, −d ∇ₓc·n = κ (c − c_far) per unit current area.
    Exchange {
        /// κ ≥ 0 (length/time).
        coefficient: f64,
        /// c_far (concentration).
        far_value: f64,
    },
}

/// Nutrient transport d Δₓc = r(c) in the current configuration x = X + u(X), written on
/// the reference configuration: ∇₀·(d J C⁻¹ ∇₀c) = J r(c) (docs/model.md (M64)), with
/// J = det F, C = FᵀF, and the surface condition of [`NutrientSupply`]. On the undeformed
/// body (F = I) it is d Δc = r(c). Units: d length²/time, c concentration, r
/// concentration/time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NutrientTransport {
    diffusivity: f64,
    uptake: Uptake,
    supply: NutrientSupply,
}

impl NutrientTransport {
    /// The law with diffusivity d > 0, `uptake` and `supply`; each parameter is checked
    /// (an error names it).
    pub fn new(diffusivity: f64, uptake: Uptake, supply: NutrientSupply) -> Result<Self, SolverError> {
        if !(diffusivity.is_finite() && diffusivity > 0.0) {
            return Err(SolverError::InvalidParameter {
                name: "diffusivity",
                reason: format!("must be finite and positive, got {diffusivity}"),
            });
        }
        uptake.check()?;
        match supply {
            NutrientSupply::SurfaceValue { value } if !value.is_finite() => Err(SolverError::InvalidParameter {
                name: "surface_value",
                reason: format!("must be finite, got {value}"),
            }),
            NutrientSupply::Exchange { coefficient, .. } if !(coefficient.is_finite() && coefficient >= 0.0) => {
                Err(SolverError::InvalidParameter {
                    name: "exchange",
                    reason: format!("must be finite and non-negative, got {coefficient}"),
                })
            }
            NutrientSupply::Exchange { far_value, .. } if !far_value.is_finite() => {
                Err(SolverError::InvalidParameter {
                    name: "far_value",
                    reason: format!("must be finite, got {far_value}"),
                })
            }
            _ => Ok(Self {
                diffusivity,
                uptake,
                supply,
            }),
        }
    }

    /// d (length²/time).
    pub fn diffusivity(&self) -> f64 {
        self.diffusivity
    }

    /// The uptake.
    pub fn uptake(&self) -> Uptake {
        self.uptake
    }

    /// The supply through the surface.
    pub fn supply(&self) -> NutrientSupply {
        self.supply
    }
}

/// J and C⁻¹ of F; an error for J ≤ 0 or a non-finite F (an inverted configuration).
fn volume_change(f: &Matrix3<f64>) -> Result<(f64, Matrix3<f64>), SolverError> {
    let j = f.determinant();
    if !(j.is_finite() && j > 0.0) {
        return Err(SolverError::NotFinite {
            what: "the nutrient's configuration (det F ≤ 0 or not finite)",
        });
    }
    let c_inv = (f.transpose() * f).try_inverse().ok_or(SolverError::NotFinite {
        what: "the nutrient's configuration (C singular)",
    })?;
    Ok((j, c_inv))
}

impl ScalarLaw for NutrientTransport {
    /// q = d J C⁻¹ ∇₀c, s = J r(c).
    fn volume(&self, p: &ScalarPoint) -> Result<VolumeTerms, SolverError> {
        let (j, c_inv) = volume_change(&p.deformation)?;
        let k = c_inv * (self.diffusivity * j);
        let (r, dr) = self.uptake.rate(p.value);
        Ok(VolumeTerms {
            flux: k * p.gradient,
            flux_gradient: k,
            flux_value: Vector3::zeros(),
            source: j * r,
            source_value: j * dr,
        })
    }

    /// c = c∞, or the exchange h = κ J |F⁻ᵀN| (Nanson: da = J |F⁻ᵀN| dA).
    fn surface(&self, p: &ScalarPoint, normal: [f64; 3]) -> Result<SurfaceTerms, SolverError> {
        match self.supply {
            NutrientSupply::SurfaceValue { value } => Ok(SurfaceTerms::Dirichlet { value }),
            NutrientSupply::Exchange { coefficient, far_value } => {
                let (j, _) = volume_change(&p.deformation)?;
                let f_inv_t = p
                    .deformation
                    .try_inverse()
                    .ok_or(SolverError::NotFinite {
                        what: "the nutrient's configuration (F singular)",
                    })?
                    .transpose();
                let area = j * (f_inv_t * Vector3::from(normal)).norm();
                Ok(SurfaceTerms::Robin {
                    coefficient: coefficient * area,
                    far_value,
                })
            }
        }
    }

    /// d + h² r′(0).
    fn stiffness_scale(&self, h: f64) -> f64 {
        self.diffusivity + h * h * self.uptake.largest_slope()
    }
}
