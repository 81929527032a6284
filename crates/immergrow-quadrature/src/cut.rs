//! The [`CutQuadrature`] trait: one interface for every cut-cell rule, so that a user can
//! trade speed for accuracy at run time ([`crate::Saye`], [`crate::Octree`],
//! [`crate::Indicator`]).

use crate::bernstein::Bernstein;
use crate::rule::{SurfaceRule, VolumeRule};
use crate::QuadratureError;

/// Which side of the zero set a volume rule covers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Phase {
    /// {ψ > 0}: the body.
    Inside,
    /// {ψ < 0}: the complement of the body.
    Outside,
}

impl Phase {
    /// +1 for `Inside`, −1 for `Outside`: the sign ψ must have.
    pub fn sign(self) -> i8 {
        match self {
            Phase::Inside => 1,
            Phase::Outside => -1,
        }
    }

    /// True when the value `v` of ψ lies strictly on this side.
    pub fn contains(self, v: f64) -> bool {
        match self {
            Phase::Inside => v > 0.0,
            Phase::Outside => v < 0.0,
        }
    }
}

/// Quadrature on a box cut by the zero set of a polynomial.
///
/// `psi` is given in Bernstein form on the local coordinates `[0,1]^d` of the physical
/// box `[lo, hi]` (`d` = `psi.dim()` = `lo.len()` = `hi.len()`). Rules come back in
/// *physical* coordinates with physical weights (length^d for volumes, length^(d−1) for
/// surfaces); surface normals are unit vectors pointing out of {ψ > 0}. An empty rule (a cut
/// too small to hold a point, or an empty domain) is a normal outcome, not an error.
pub trait CutQuadrature: Send + Sync + std::fmt::Debug {
    /// A short name with the parameters, e.g. `saye(q=4)`.
    fn name(&self) -> String;

    /// The volume rule of `{ψ > 0}` (`Phase::Inside`) or `{ψ < 0}` (`Phase::Outside`).
    fn volume(&self, psi: &Bernstein, lo: &[f64], hi: &[f64], phase: Phase) -> Result<VolumeRule, QuadratureError>;

    /// The surface rule of `{ψ = 0}`; methods without one return
    /// [`QuadratureError::NoSurfaceRule`].
    fn surface(&self, psi: &Bernstein, lo: &[f64], hi: &[f64]) -> Result<SurfaceRule, QuadratureError>;
}

/// Validates the common arguments of every [`CutQuadrature`] method.
pub fn check_box(psi: &Bernstein, lo: &[f64], hi: &[f64]) -> Result<(), QuadratureError> {
    let d = psi.dim();
    if lo.len() != d || hi.len() != d {
        return Err(QuadratureError::DimensionMismatch {
            expected: d,
            actual: if lo.len() != d { lo.len() } else { hi.len() },
        });
    }
    if (0..d).any(|a| !lo[a].is_finite() || !hi[a].is_finite() || lo[a] >= hi[a]) {
        return Err(QuadratureError::InvalidBox {
            lo: lo.to_vec(),
            hi: hi.to_vec(),
        });
    }
    if psi.coeffs().iter().any(|c| !c.is_finite()) {
        return Err(QuadratureError::NonFinite);
    }
    Ok(())
}

/// Appends the tensor Gauss rule of `nodes`/`weights` (on [0, 1]) on the box `[lo, hi]`
/// to `out`, keeping only the points whose *local* coordinates satisfy `keep`.
pub fn tensor_gauss_into(
    nodes: &[f64],
    weights: &[f64],
    lo: &[f64],
    hi: &[f64],
    out: &mut VolumeRule,
    mut keep: impl FnMut(&[f64]) -> bool,
) {
    let d = lo.len();
    let q = nodes.len();
    if q == 0 {
        return;
    }
    let mut idx = [0usize; 3];
    let mut x = [0.0; 3];
    let mut xi = [0.0; 3];
    for _ in 0..q.pow(d as u32) {
        let mut w = 1.0;
        for a in 0..d {
            xi[a] = nodes[idx[a]];
            x[a] = lo[a] + xi[a] * (hi[a] - lo[a]);
            w *= weights[idx[a]] * (hi[a] - lo[a]);
        }
        if keep(&xi[..d]) {
            out.push(&x[..d], w);
        }
        for i in idx.iter_mut().take(d) {
            *i += 1;
            if *i < q {
                break;
            }
            *i = 0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Indicator, Octree, Saye};

    /// ψ = x² + y² − z² on [0, 1]³: the apex of the cone, a singular point of ψ, is the corner
    /// 0 of the box and lies on the interface.
    fn cone() -> Bernstein {
        Bernstein::interpolate(3, &[2, 2, 2], |x| x[0] * x[0] + x[1] * x[1] - x[2] * x[2]).unwrap()
    }

    /// ψ = 1 − |x|² on [0, 1.25]³: smooth, the eighth of the unit ball.
    fn ball() -> Bernstein {
        Bernstein::interpolate(3, &[2, 2, 2], |x| {
            1.0 - 1.5625 * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2])
        })
        .unwrap()
    }

    #[test]
    fn fallbacks_reach_callers_of_the_trait() {
        let saye = Saye::new(3).unwrap();
        let methods: [(&dyn CutQuadrature, bool); 4] = [
            (&saye, true),
            // No bisection at all: every box without a height direction falls back.
            (&Saye::new(3).unwrap().with_max_depth(0), true),
            (&Octree::new(2, 2).unwrap(), false),
            (&Indicator::new(3).unwrap(), false),
        ];
        let (lo, hi) = ([0.0; 3], [1.0; 3]);
        for (method, has_fallbacks) in methods {
            let volume = method.volume(&cone(), &lo, &hi, Phase::Inside).unwrap();
            let outside = method.volume(&cone(), &lo, &hi, Phase::Outside).unwrap();
            assert_eq!(
                volume.fallbacks > 0,
                has_fallbacks,
                "{}: {}",
                method.name(),
                volume.fallbacks
            );
            assert_eq!(outside.fallbacks > 0, has_fallbacks, "{}", method.name());
            if let Ok(surface) = method.surface(&cone(), &lo, &hi) {
                assert_eq!(surface.fallbacks > 0, has_fallbacks, "{}", method.name());
            }
        }
        // The counts are those of the statistics.
        let (rule, stats) = saye.volume_with_stats(&cone(), &lo, &hi, Phase::Inside).unwrap();
        assert_eq!(rule.fallbacks, stats.fallbacks);
        let (rule, stats) = saye.surface_with_stats(&cone(), &lo, &hi).unwrap();
        assert_eq!(rule.fallbacks, stats.fallbacks);
        // A smooth interface needs none with the default depth, but some without bisection
        // (the eighth ball's box has no well-conditioned height direction).
        let (lo, hi) = ([0.0; 3], [1.25; 3]);
        assert_eq!(saye.volume(&ball(), &lo, &hi, Phase::Inside).unwrap().fallbacks, 0);
        assert_eq!(saye.surface(&ball(), &lo, &hi).unwrap().fallbacks, 0);
        let shallow = saye.with_max_depth(0);
        assert!(shallow.volume(&ball(), &lo, &hi, Phase::Inside).unwrap().fallbacks > 0);
    }
}
