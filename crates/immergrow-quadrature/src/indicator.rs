//! The indicator rule: the tensor Gauss rule of the whole box, keeping only the points
//! where ψ has the wanted sign. The cheapest and crudest cut-cell rule: O(h) in the volume,
//! exact only for uncut boxes, and no surface rule at all.

use crate::bernstein::Bernstein;
use crate::cut::{check_box, tensor_gauss_into, CutQuadrature, Phase};
use crate::gauss::gauss_legendre;
use crate::rule::{SurfaceRule, VolumeRule};
use crate::QuadratureError;

/// Tensor Gauss rule with `order` points per axis, weights of points outside the wanted
/// phase dropped (for `Phase::Inside`: points with ψ ≤ 0 are dropped).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Indicator {
    order: usize,
}

impl Indicator {
    /// The indicator rule with `order` ≥ 1 points per axis.
    pub fn new(order: usize) -> Result<Self, QuadratureError> {
        if order == 0 {
            return Err(QuadratureError::InvalidOrder { order });
        }
        Ok(Self { order })
    }

    /// Points per axis.
    pub fn order(&self) -> usize {
        self.order
    }
}

impl CutQuadrature for Indicator {
    fn name(&self) -> String {
        format!("indicator(q={})", self.order)
    }

    fn volume(&self, psi: &Bernstein, lo: &[f64], hi: &[f64], phase: Phase) -> Result<VolumeRule, QuadratureError> {
        check_box(psi, lo, hi)?;
        let g = gauss_legendre(self.order);
        let mut out = VolumeRule::new(lo.len());
        tensor_gauss_into(&g.nodes, &g.weights, lo, hi, &mut out, |xi| {
            phase.contains(psi.eval(xi))
        });
        Ok(out)
    }

    /// Always [`QuadratureError::NoSurfaceRule`]: point values cannot locate a surface.
    fn surface(&self, _psi: &Bernstein, _lo: &[f64], _hi: &[f64]) -> Result<SurfaceRule, QuadratureError> {
        Err(QuadratureError::NoSurfaceRule { method: "indicator" })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uncut_box_gets_the_full_gauss_rule() {
        let one = Bernstein::constant(3, 2.0);
        let r = Indicator::new(3)
            .unwrap()
            .volume(&one, &[0.0; 3], &[1.0, 2.0, 0.5], Phase::Inside)
            .unwrap();
        assert_eq!(r.len(), 27);
        assert!((r.measure() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn half_space_volume_is_first_order_in_the_order() {
        // ψ = 0.3 − x: volume 0.3 of the unit square; the kept Gauss weights approximate it
        // with an error below the largest weight.
        let psi = Bernstein::new(2, &[1, 0], vec![0.3, -0.7]).unwrap();
        for q in 1..=10 {
            let r = Indicator::new(q)
                .unwrap()
                .volume(&psi, &[0.0; 2], &[1.0; 2], Phase::Inside)
                .unwrap();
            let g = gauss_legendre(q);
            let wmax = g.weights.iter().cloned().fold(0.0, f64::max);
            assert!((r.measure() - 0.3).abs() <= wmax, "q={q}: {}", r.measure());
        }
    }

    #[test]
    fn surface_is_an_error_not_an_empty_rule() {
        let psi = Bernstein::new(2, &[1, 0], vec![0.3, -0.7]).unwrap();
        let e = Indicator::new(2)
            .unwrap()
            .surface(&psi, &[0.0; 2], &[1.0; 2])
            .unwrap_err();
        assert!(matches!(e, QuadratureError::NoSurfaceRule { .. }));
        assert!(Indicator::new(0).is_err());
    }
}
