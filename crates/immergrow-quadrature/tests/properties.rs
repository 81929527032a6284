//! The properties every cut-cell rule must keep (docs/quadrature.md, "Properties every rule keeps"), for the
//! three methods behind `CutQuadrature`, plus exact volumes and areas of curved bodies.

use immergrow_quadrature::bernstein::Bernstein;
use immergrow_quadrature::{CutQuadrature, Indicator, Octree, Phase, Saye};
use proptest::prelude::*;
use std::f64::consts::PI;

/// A box with distinct side lengths (so that "longest side" is never a tie).
const LO: [f64; 3] = [0.1, -0.2, 0.3];
const HI: [f64; 3] = [0.6, 0.45, 1.0];

fn methods(q: usize) -> Vec<Box<dyn CutQuadrature>> {
    vec![
        Box::new(Saye::new(q).unwrap()),
        Box::new(Octree::new(2, q).unwrap()),
        Box::new(Indicator::new(q).unwrap()),
    ]
}

fn monomial(x: &[f64], e: &[i32]) -> f64 {
    x.iter().zip(e).map(|(v, k)| v.powi(*k)).product()
}

fn monomial_integral(lo: &[f64], hi: &[f64], e: &[i32]) -> f64 {
    (0..lo.len())
        .map(|a| (hi[a].powi(e[a] + 1) - lo[a].powi(e[a] + 1)) / (e[a] + 1) as f64)
        .product()
}

/// A cell: its polynomial and its box.
type Cell = (Bernstein, [f64; 3], [f64; 3]);

/// Cells of an n³ grid of [lo, hi]³ with the degree-`p` interpolant of `f` on each cell.
fn tile(lo: f64, hi: f64, n: usize, p: usize, f: impl Fn([f64; 3]) -> f64) -> Vec<Cell> {
    let h = (hi - lo) / n as f64;
    let mut cells = Vec::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let clo = [lo + i as f64 * h, lo + j as f64 * h, lo + k as f64 * h];
                let chi = [clo[0] + h, clo[1] + h, clo[2] + h];
                let poly =
                    Bernstein::interpolate(3, &[p; 3], |t| f(std::array::from_fn(|a| clo[a] + t[a] * h))).unwrap();
                cells.push((poly, clo, chi));
            }
        }
    }
    cells
}

/// Volume of {f > 0} and area of {f = 0} summed over the tiles.
fn measure(method: &dyn CutQuadrature, cells: &[Cell]) -> (f64, f64) {
    let mut volume = 0.0;
    let mut area = 0.0;
    for (poly, lo, hi) in cells {
        volume += method.volume(poly, lo, hi, Phase::Inside).unwrap().measure();
        area += method.surface(poly, lo, hi).map(|s| s.measure()).unwrap_or(0.0);
    }
    (volume, area)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Partition: rule({f > 0}) + rule({f < 0}) integrates every polynomial of degree
    /// ≤ 2q − 1 per axis over the whole box exactly (to round-off), for every method.
    #[test]
    fn inside_and_outside_partition_the_box_for_every_method(
        coeffs in prop::collection::vec(-1.0..1.0f64, 27),
        e in prop::array::uniform3(0i32..6),
        q in 2usize..5,
    ) {
        let psi = Bernstein::new(3, &[2, 2, 2], coeffs).unwrap();
        let e: Vec<i32> = e.iter().map(|&k| k.min(2 * q as i32 - 1)).collect();
        let exact = monomial_integral(&LO, &HI, &e);
        for m in methods(q) {
            let inside = m.volume(&psi, &LO, &HI, Phase::Inside).unwrap();
            let outside = m.volume(&psi, &LO, &HI, Phase::Outside).unwrap();
            let sum = inside.integrate(|x| monomial(x, &e)) + outside.integrate(|x| monomial(x, &e));
            // A sum of at most a few thousand positive-weight terms of size ≤ 1: round-off 1e-13.
            prop_assert!((sum - exact).abs() <= 1e-12 * exact.abs().max(1e-3), "{}: {} vs {}", m.name(), sum, exact);
            prop_assert!(inside.weights.iter().chain(&outside.weights).all(|w| *w > 0.0));
        }
    }

    /// Divergence theorem on a box cut by a plane: ∫ div G dV = ∫_Γ G·n dS + ∫_{faces ∩ body}
    /// G·n dA. With an affine ψ every integrand Saye meets is a polynomial, so q = 4 is exact
    /// for G of degree ≤ 2 and the identity holds to round-off.
    #[test]
    fn divergence_theorem_holds_on_plane_cuts(n in prop::array::uniform3(-1.0..1.0f64), c in -0.3..0.3f64) {
        prop_assume!(n.iter().map(|v| v * v).sum::<f64>() > 1e-2);
        let centre: Vec<f64> = (0..3).map(|a| 0.5 * (LO[a] + HI[a])).collect();
        let psi = Bernstein::interpolate(3, &[1, 1, 1], |t| {
            c - (0..3).map(|a| n[a] * (LO[a] + t[a] * (HI[a] - LO[a]) - centre[a])).sum::<f64>()
        }).unwrap();
        let residual = divergence_residual(&Saye::new(4).unwrap(), &psi);
        prop_assert!(residual.abs() < 1e-13, "{}", residual);
    }

    /// Mirroring the box or permuting its axes maps the rule onto itself: the volume and
    /// area agree to round-off.
    #[test]
    fn mirrored_and_permuted_cells_give_the_same_sums(coeffs in prop::collection::vec(-1.0..1.0f64, 27)) {
        let saye = Saye::new(5).unwrap();
        let psi = Bernstein::new(3, &[2, 2, 2], coeffs.clone()).unwrap();
        let v = saye.volume(&psi, &LO, &HI, Phase::Inside).unwrap().measure();
        let s = saye.surface(&psi, &LO, &HI).unwrap().measure();
        let idx = |i: usize, j: usize, k: usize| i + 3 * (j + 3 * k);
        // Mirror x: coefficient (i, j, k) -> (2 − i, j, k).
        let mirrored: Vec<f64> = (0..27).map(|m| { let (i, j, k) = (m % 3, (m / 3) % 3, m / 9); coeffs[idx(2 - i, j, k)] }).collect();
        let pm = Bernstein::new(3, &[2, 2, 2], mirrored).unwrap();
        // Permute axes (x, y, z) -> (y, z, x): new coefficient (i, j, k) = old (k, i, j), box permuted alike.
        let permuted: Vec<f64> = (0..27).map(|m| { let (i, j, k) = (m % 3, (m / 3) % 3, m / 9); coeffs[idx(k, i, j)] }).collect();
        let pp = Bernstein::new(3, &[2, 2, 2], permuted).unwrap();
        let (plo, phi) = ([LO[1], LO[2], LO[0]], [HI[1], HI[2], HI[0]]);
        let vol = HI.iter().zip(&LO).map(|(h, l)| h - l).product::<f64>();
        for (p, lo, hi) in [(&pm, LO, HI), (&pp, plo, phi)] {
            let v2 = saye.volume(p, &lo, &hi, Phase::Inside).unwrap().measure();
            let s2 = saye.surface(p, &lo, &hi).unwrap().measure();
            prop_assert!((v - v2).abs() <= 1e-13 * vol, "volume {} vs {}", v, v2);
            prop_assert!((s - s2).abs() <= 1e-12 * (1.0 + s), "area {} vs {}", s, s2);
        }
    }
}

/// ∫ div G over {ψ > 0} minus the boundary fluxes, with G = (x² y, y z, x z²).
fn divergence_residual(method: &dyn CutQuadrature, psi: &Bernstein) -> f64 {
    let g = |x: &[f64]| [x[0] * x[0] * x[1], x[1] * x[2], x[0] * x[2] * x[2]];
    let div = |x: &[f64]| 2.0 * x[0] * x[1] + x[2] + 2.0 * x[0] * x[2];
    let volume = method.volume(psi, &LO, &HI, Phase::Inside).unwrap().integrate(div);
    let surface = method
        .surface(psi, &LO, &HI)
        .unwrap()
        .integrate(|x, n| g(x).iter().zip(n).map(|(a, b)| a * b).sum());
    let mut faces = 0.0;
    for axis in 0..3 {
        let others: Vec<usize> = (0..3).filter(|&a| a != axis).collect();
        let (flo, fhi) = ([LO[others[0]], LO[others[1]]], [HI[others[0]], HI[others[1]]]);
        for (side, sign, at) in [(0, -1.0, LO[axis]), (1, 1.0, HI[axis])] {
            let face = psi.face(axis, side);
            let rule = method.volume(&face, &flo, &fhi, Phase::Inside).unwrap();
            faces += sign
                * rule.integrate(|y| {
                    let mut x = [0.0; 3];
                    x[axis] = at;
                    x[others[0]] = y[0];
                    x[others[1]] = y[1];
                    g(&x)[axis]
                });
        }
    }
    volume - surface - faces
}

/// ψ = r² − |x − c|² on the box `[LO, HI]`, exactly quadratic.
fn ball_in_box(c: [f64; 3], r: f64) -> Bernstein {
    Bernstein::interpolate(3, &[2, 2, 2], |t| {
        r * r
            - (0..3)
                .map(|a| (LO[a] + t[a] * (HI[a] - LO[a]) - c[a]).powi(2))
                .sum::<f64>()
    })
    .unwrap()
}

/// Errors at increasing orders fall by at least `factor` per step until they reach `floor`.
fn converges_exponentially(errors: &[f64], factor: f64, floor: f64) -> bool {
    errors.windows(2).all(|w| w[1] <= w[0] / factor || w[1] <= floor) && *errors.last().unwrap() <= floor
}

/// Relative volume and area errors of Saye at q = 4, 8, 12, 16, 20.
fn errors_by_order(cells: &[Cell], v_exact: f64, a_exact: f64) -> (Vec<f64>, Vec<f64>) {
    [4, 8, 12, 16, 20]
        .iter()
        .map(|&q| {
            let (v, a) = measure(&Saye::new(q).unwrap(), cells);
            ((v - v_exact).abs() / v_exact, (a - a_exact).abs() / a_exact)
        })
        .unzip()
}

#[test]
fn divergence_theorem_on_a_curved_cut_converges_exponentially() {
    // A ball whose centre lies outside the box (the usual cut-cell situation), cutting it
    // transversally.
    let psi = ball_in_box([0.0, 0.0, 0.0], 0.7);
    let residuals: Vec<f64> = [2, 4, 8, 16, 24]
        .iter()
        .map(|&q| divergence_residual(&Saye::new(q).unwrap(), &psi).abs())
        .collect();
    assert!(converges_exponentially(&residuals, 10.0, 1e-14), "{residuals:?}");
}

#[test]
fn a_ball_inside_a_box_converges_exponentially() {
    // The centre inside the box forces bisection; the sub-boxes next to the silhouette need
    // well-conditioned height directions (|∂ₖψ| ≥ θ|∇ψ|) for the exponential rate.
    let (c, r) = ([0.31, 0.47, 0.55], 0.25);
    let psi = Bernstein::interpolate(3, &[2; 3], |t| {
        r * r - (0..3).map(|a| (t[a] - c[a]).powi(2)).sum::<f64>()
    })
    .unwrap();
    let (v_exact, a_exact) = (4.0 / 3.0 * PI * r * r * r, 4.0 * PI * r * r);
    let (ev, ea): (Vec<f64>, Vec<f64>) = [4, 8, 16]
        .iter()
        .map(|&q| {
            let saye = Saye::new(q).unwrap();
            let v = saye
                .volume(&psi, &[0.0; 3], &[1.0; 3], Phase::Inside)
                .unwrap()
                .measure();
            let a = saye.surface(&psi, &[0.0; 3], &[1.0; 3]).unwrap().measure();
            ((v - v_exact).abs() / v_exact, (a - a_exact).abs() / a_exact)
        })
        .unzip();
    assert!(converges_exponentially(&ev, 100.0, 1e-12), "volume {ev:?}");
    assert!(converges_exponentially(&ea, 100.0, 1e-12), "area {ea:?}");
}

#[test]
fn a_ball_tangent_to_a_face_converges_exponentially() {
    // Tangency to z = 1 at one point, the ball cutting the other faces: with
    // well-conditioned height directions the divergence residual still falls exponentially.
    let psi = ball_in_box([0.3, 0.1, 0.6], 0.4);
    let residuals: Vec<f64> = [2, 4, 8, 16]
        .iter()
        .map(|&q| divergence_residual(&Saye::new(q).unwrap(), &psi).abs())
        .collect();
    assert!(converges_exponentially(&residuals, 30.0, 1e-12), "{residuals:?}");
}

#[test]
fn torus_volume_and_area_are_exact_to_high_order() {
    // f = 4R²(x² + y²) − (|x|² + R² − r²)² > 0 inside: degree 4, exactly interpolated.
    let (big, small) = (1.0, 0.4);
    let cells = tile(-1.5, 1.5, 6, 4, |x| {
        let s = x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + big * big - small * small;
        4.0 * big * big * (x[0] * x[0] + x[1] * x[1]) - s * s
    });
    let (v_exact, a_exact) = (2.0 * PI * PI * big * small * small, 4.0 * PI * PI * big * small);
    let (ev, ea) = errors_by_order(&cells, v_exact, a_exact);
    // Exponential in q down to the round-off of a sum over ~200 cut cells.
    assert!(converges_exponentially(&ev, 10.0, 1e-13), "volume {ev:?}");
    assert!(converges_exponentially(&ea, 10.0, 1e-13), "area {ea:?}");
}

#[test]
fn spheroid_volume_and_area_are_exact_to_high_order() {
    // Oblate spheroid semi-axes (1, 1, 0.6): V = 4π a² c / 3, A = 2π a² (1 + (1 − e²)/e artanh e).
    let (a, c) = (1.0f64, 0.6f64);
    let cells = tile(-1.1, 1.1, 5, 2, |x| {
        1.0 - (x[0] * x[0] + x[1] * x[1]) / (a * a) - x[2] * x[2] / (c * c)
    });
    let e = (1.0 - c * c / (a * a)).sqrt();
    let a_exact = 2.0 * PI * a * a * (1.0 + (1.0 - e * e) / e * e.atanh());
    let v_exact = 4.0 * PI * a * a * c / 3.0;
    let (ev, ea) = errors_by_order(&cells, v_exact, a_exact);
    assert!(converges_exponentially(&ev, 10.0, 1e-13), "volume {ev:?}");
    assert!(converges_exponentially(&ea, 10.0, 1e-13), "area {ea:?}");
}

#[test]
fn small_sphere_cap_through_a_face_converges_with_the_order() {
    // The ball of radius 1 centred at (0.5, 0.5, −1 + ε) pokes into [0,1]³ by ε through
    // z = 0. Exact cap: V = π ε² (3 − ε)/3, A = 2π ε. ψ = (1 − |x − c|²) is quadratic.
    for eps in [1e-4, 1e-8, 1e-12] {
        let psi = Bernstein::interpolate(3, &[2, 2, 2], |t| {
            1.0 - (t[0] - 0.5).powi(2) - (t[1] - 0.5).powi(2) - (t[2] + 1.0 - eps).powi(2)
        })
        .unwrap();
        let (v_exact, a_exact) = (PI * eps * eps * (3.0 - eps) / 3.0, 2.0 * PI * eps);
        let mut errors = Vec::new();
        for q in [1, 2, 4, 8] {
            let saye = Saye::new(q).unwrap();
            let v = saye
                .volume(&psi, &[0.0; 3], &[1.0; 3], Phase::Inside)
                .unwrap()
                .measure();
            let a = saye.surface(&psi, &[0.0; 3], &[1.0; 3]).unwrap().measure();
            errors.push(((v - v_exact).abs() / v_exact, (a - a_exact).abs() / a_exact));
        }
        // The data ψ itself carries a relative error ~1e-16/ε in the cap's depth.
        let floor = 1e-12f64.max(64.0 * f64::EPSILON / eps);
        let (ev, ea) = errors[3];
        assert!(ev < floor && ea < floor, "ε = {eps}: {errors:?}");
    }
}

#[test]
fn golden_unit_ball_on_twelve_cubed_cells() {
    // Cross-library case: unit ball on 12³ cells of [−1.035, 1.035]³. With the exact
    // quadratic level set every cell polynomial is exact, so Saye converges to 4π/3 and 4π;
    // deal.II quotes 1.33334π and 3.99996π at 2 points (with |x| − 1, not a polynomial) and
    // 1.3333333π, 4.0000000π at 4.
    let cells = tile(-1.035, 1.035, 12, 2, |x| 1.0 - x[0] * x[0] - x[1] * x[1] - x[2] * x[2]);
    let (v2, a2) = measure(&Saye::new(2).unwrap(), &cells);
    let (v4, a4) = measure(&Saye::new(4).unwrap(), &cells);
    // At 4 points the quoted 8 digits are met.
    assert!((v4 / PI - 4.0 / 3.0).abs() < 5e-8, "{}", v4 / PI);
    assert!((a4 / PI - 4.0).abs() < 5e-8, "{}", a4 / PI);
    // At 2 points the quoted 6 digits are met or beaten.
    assert!((v2 / PI - 4.0 / 3.0).abs() < 5e-5, "{}", v2 / PI);
    assert!((a2 / PI - 4.0).abs() < 5e-5, "{}", a2 / PI);
}

#[test]
fn a_ball_touching_a_face_from_inside_converges_exponentially() {
    let r = 0.25;
    let touching = Bernstein::interpolate(3, &[2; 3], |t| {
        r * r - (t[0] - 0.5).powi(2) - (t[1] - 0.5).powi(2) - (t[2] - 0.75).powi(2)
    })
    .unwrap();
    let exact = 4.0 / 3.0 * PI * r * r * r;
    let errors: Vec<f64> = [2, 4, 8, 16]
        .iter()
        .map(|&q| {
            let v = Saye::new(q)
                .unwrap()
                .volume(&touching, &[0.0; 3], &[1.0; 3], Phase::Inside)
                .unwrap();
            (v.measure() - exact).abs() / exact
        })
        .collect();
    assert!(converges_exponentially(&errors, 30.0, 1e-12), "{errors:?}");
}

#[test]
fn extremes_give_finite_correct_sums_without_panics() {
    let unit = ([0.0; 3], [1.0; 3]);
    // A sphere touching the face z = 1 from inside: the whole ball, V = 4π/3 r³.
    let r = 0.25;
    let touching = Bernstein::interpolate(3, &[2; 3], |t| {
        r * r - (t[0] - 0.5).powi(2) - (t[1] - 0.5).powi(2) - (t[2] - 0.75).powi(2)
    })
    .unwrap();
    // A plane through a corner and one through an edge.
    let corner = Bernstein::interpolate(3, &[1; 3], |t| 1.0 - t[0] - t[1] - t[2]).unwrap();
    let edge = Bernstein::interpolate(3, &[1; 3], |t| t[0] - t[1]).unwrap();
    // A double root along the plane x = 1/2 (tangency of the zero set), both signs.
    let double_pos = Bernstein::interpolate(3, &[2, 0, 0], |t| (t[0] - 0.5).powi(2)).unwrap();
    let double_neg = Bernstein::interpolate(3, &[2, 0, 0], |t| -(t[0] - 0.5).powi(2)).unwrap();
    let exact_ball = 4.0 / 3.0 * PI * r * r * r;
    let exact_sphere = 4.0 * PI * r * r;
    for m in methods(6) {
        let vol = |p: &Bernstein| m.volume(p, &unit.0, &unit.1, Phase::Inside).unwrap().measure();
        // Saye is exact (to round-off) for the planes and the double roots; octree (k = 2)
        // and the indicator are first-order methods: gross correctness only.
        let tol = if m.name().starts_with("saye") { 1e-13 } else { 0.1 };
        assert!((vol(&corner) - 1.0 / 6.0).abs() < tol, "{}", m.name());
        assert!((vol(&edge) - 0.5).abs() < tol, "{}", m.name());
        assert!(
            (vol(&double_pos) - 1.0).abs() < tol && vol(&double_neg) < tol,
            "{}",
            m.name()
        );
        let v = vol(&touching);
        assert!(v.is_finite() && (0.0..=1.0).contains(&v), "{}: {}", m.name(), v);
        assert!(
            !m.name().starts_with("saye") || (v - exact_ball).abs() < 0.1 * exact_ball,
            "{}: {}",
            m.name(),
            vol(&touching)
        );
        if let (true, Ok(s)) = (m.name().starts_with("saye"), m.surface(&touching, &unit.0, &unit.1)) {
            assert!(
                (s.measure() - exact_sphere).abs() < 0.1 * exact_sphere,
                "{}: {}",
                m.name(),
                s.measure()
            );
        }
        for p in [&double_pos, &double_neg, &corner, &edge] {
            if let Ok(s) = m.surface(p, &unit.0, &unit.1) {
                assert!(s
                    .weights
                    .iter()
                    .chain(&s.normals)
                    .chain(&s.points)
                    .all(|v| v.is_finite()));
            }
        }
    }
}
