//! The contact law and the obstacles against finite differences and exact values.

use immergrow_contact::{ContactLaw, ContactMethod, LevelSetObstacle, Obstacle, PlaneObstacle, SphereObstacle};
use immergrow_geometry::{Ellipsoid, Sphere};
use proptest::prelude::*;

/// max |∂t/∂x − FD| / max(|∂t/∂x|, β) with central differences of step 1e-7: truncation
/// O(1e-14 · |∇³d|) and round-off O(1e-16 |t| / 1e-7) ≈ 1e-9 relative.
fn stiffness_error(obstacle: &dyn Obstacle, law: &ContactLaw, x: [f64; 3], lambda: f64) -> f64 {
    let r = law.response(&obstacle.evaluate(x), lambda);
    let eps = 1e-7;
    let mut worst = 0.0_f64;
    for j in 0..3 {
        let (mut xp, mut xm) = (x, x);
        xp[j] += eps;
        xm[j] -= eps;
        let tp = law.response(&obstacle.evaluate(xp), lambda).traction;
        let tm = law.response(&obstacle.evaluate(xm), lambda).traction;
        for i in 0..3 {
            let fd = (tp[i] - tm[i]) / (2.0 * eps);
            worst = worst.max((fd - r.stiffness[i][j]).abs());
        }
    }
    worst / law.penalty()
}

proptest! {
    #[test]
    fn plane_tangent(x in prop::array::uniform3(-1.0..1.0f64), lambda in 0.0..5.0f64) {
        let plane = PlaneObstacle::new([0.1, -0.2, 0.3], [0.3, -1.0, 2.0]).unwrap();
        for method in [ContactMethod::Penalty, ContactMethod::AugmentedLagrangian] {
            let law = ContactLaw::new(50.0, method).unwrap();
            let gap = plane.evaluate(x).distance;
            let trial = if method == ContactMethod::Penalty { -50.0 * gap } else { lambda - 50.0 * gap };
            // Away from the kink λ − β g = 0 (FD steps 1e-7 across it would not be a derivative).
            prop_assume!(trial.abs() > 1e-3);
            prop_assert!(stiffness_error(&plane, &law, x, lambda) < 1e-7);
        }
    }

    #[test]
    fn sphere_tangent_with_curvature(dir in prop::array::uniform3(-1.0..1.0f64), depth in 0.01..0.3f64) {
        let norm = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
        prop_assume!(norm > 0.1);
        let ball = SphereObstacle::new([0.5, 0.5, 2.0], 1.0).unwrap();
        let x = [0.5 + dir[0] / norm * (1.0 - depth), 0.5 + dir[1] / norm * (1.0 - depth), 2.0 + dir[2] / norm * (1.0 - depth)];
        let law = ContactLaw::new(100.0, ContactMethod::Penalty).unwrap();
        let r = law.response(&ball.evaluate(x), 0.0);
        prop_assert!((r.gap + depth).abs() < 1e-12);
        prop_assert!((r.pressure - 100.0 * depth).abs() < 1e-9);
        prop_assert!(stiffness_error(&ball, &law, x, 0.0) < 1e-7);
    }

    #[test]
    fn level_set_obstacle_matches_the_exact_sphere(dir in prop::array::uniform3(-1.0..1.0f64), depth in 0.01..0.3f64) {
        let norm = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
        prop_assume!(norm > 0.1);
        let exact = SphereObstacle::new([0.0, 0.0, 0.0], 1.0).unwrap();
        let from_level_set = LevelSetObstacle::new(Sphere::new([0.0, 0.0, 0.0], 1.0).unwrap());
        let x = dir.map(|c| c / norm * (1.0 - depth));
        let (a, b) = (exact.evaluate(x), from_level_set.evaluate(x));
        prop_assert!((a.distance - b.distance).abs() < 1e-14);
        for i in 0..3 {
            // ∇d = −∇f/|∇f| + f ∇∇f ∇f/|∇f|³ with ∇∇f by central differences (δ = 1e-5): for a
            // distance ∇∇f ∇f = 0, so only the difference error δ²|∇⁴f| ≈ 1e-10/r³ (r ≥ 0.7)
            // times |f| ≤ 0.3 remains, plus round-off ε/δ · |f| ≈ 1e-11.
            prop_assert!((a.gradient[i] - b.gradient[i]).abs() < 1e-9);
            for j in 0..3 {
                // Central differences of ∇d with 10 δ = 1e-4: (10δ)²/6 |∇³n| ≈ 1e-8 · 6/(6 r³) ≤ 3e-8.
                prop_assert!((a.hessian[i][j] - b.hessian[i][j]).abs() < 1e-7);
            }
        }
    }
}

#[test]
fn level_set_obstacle_tangent_on_an_ellipsoid() {
    // Not a distance: the law is still the exact derivative of its own energy.
    let obstacle = LevelSetObstacle::new(Ellipsoid::new([0.0; 3], [1.0, 0.7, 0.5]).unwrap());
    let law = ContactLaw::new(10.0, ContactMethod::Penalty).unwrap();
    for x in [[0.8, 0.1, 0.1], [0.2, 0.5, 0.2], [0.1, -0.2, 0.4]] {
        assert!(obstacle.distance(x) < 0.0, "{x:?} should penetrate");
        let e = stiffness_error(&obstacle, &law, x, 0.0);
        assert!(e < 1e-6, "{x:?}: {e:e}");
    }
}

#[test]
fn level_set_obstacle_gap_is_a_first_order_distance() {
    // The ellipsoid's level set c (1 − Σ (xᵢ/aᵢ)²) is no distance: −f alone would measure
    // a gap of about 2δ/a at distance δ. At x = p + δ n (p on the surface, n the unit normal
    // out of the obstacle) the true distance is δ for |δ| below the smallest radius of
    // curvature; −f/|∇f| is within O(δ² κ) of it.
    let semi_axes = [1.0, 0.7, 0.5];
    let obstacle = LevelSetObstacle::new(Ellipsoid::new([0.0; 3], semi_axes).unwrap());
    let mut worst = [0.0_f64; 2];
    for (k, delta) in [1e-2, 1e-3].into_iter().enumerate() {
        for (theta, phi) in [(0.3, 0.2), (1.1, 2.0), (2.5, -1.0), (0.8, 4.0)] {
            let p = [
                semi_axes[0] * f64::sin(theta) * f64::cos(phi),
                semi_axes[1] * f64::sin(theta) * f64::sin(phi),
                semi_axes[2] * f64::cos(theta),
            ];
            let mut n = [0, 1, 2].map(|i| p[i] / (semi_axes[i] * semi_axes[i]));
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            n.iter_mut().for_each(|c| *c /= len);
            for sign in [1.0, -1.0] {
                let x = [0, 1, 2].map(|i| p[i] + sign * delta * n[i]);
                let d = obstacle.distance(x);
                worst[k] = worst[k].max((d - sign * delta).abs());
                // The gradient is the unit normal to O(δ).
                let g = obstacle.evaluate(x).gradient;
                for i in 0..3 {
                    assert!((g[i] - n[i]).abs() < 20.0 * delta, "{x:?}: ∇d {g:?}, n {n:?}");
                }
            }
        }
    }
    // Second order: κ ≤ a_max/a_min² = 4, so |d − δ| ≤ κ δ² ≈ 4e-4 at δ = 1e-2, and the
    // error falls by 100 for a tenth of δ (measured ratio asserted above 50).
    assert!(worst[0] < 4.0 * 1e-4, "{worst:?}");
    assert!(worst[0] / worst[1] > 50.0, "{worst:?}");
}

#[test]
fn penalty_and_uzawa() {
    let plane = PlaneObstacle::new([0.0, 0.0, 1.0], [0.0, 0.0, -1.0]).unwrap();
    let law = ContactLaw::new(1e3, ContactMethod::AugmentedLagrangian).unwrap();
    // No contact: nothing at all.
    let free = law.response(&plane.evaluate([0.0, 0.0, 0.9]), 0.0);
    assert!(!free.is_active() && free.traction == [0.0; 3] && free.stiffness == [[0.0; 3]; 3]);
    assert!((free.gap - 0.1).abs() < 1e-15);
    // A multiplier keeps a point active before it touches (λ − β g > 0).
    let held = law.response(&plane.evaluate([0.0, 0.0, 0.999]), 2.0);
    assert!((held.pressure - 1.0).abs() < 1e-9);
    // Uzawa: λ ← ⟨λ − β g⟩.
    assert!((law.updated_multiplier(2.0, -0.001) - 3.0).abs() < 1e-12);
    assert_eq!(law.updated_multiplier(2.0, 0.01), 0.0);
    // Pure penalty ignores the multiplier.
    let penalty = ContactLaw::new(1e3, ContactMethod::Penalty).unwrap();
    assert!(!penalty.response(&plane.evaluate([0.0, 0.0, 0.999]), 2.0).is_active());
}

#[test]
fn bad_parameters_are_named() {
    let e = ContactLaw::new(-1.0, ContactMethod::Penalty).unwrap_err().to_string();
    assert!(e.contains("penalty") && e.contains("-1"), "{e}");
    let e = PlaneObstacle::new([0.0; 3], [0.0; 3]).unwrap_err().to_string();
    assert!(e.contains("normal"), "{e}");
    let e = SphereObstacle::new([0.0, f64::NAN, 0.0], 1.0).unwrap_err().to_string();
    assert!(e.contains("center"), "{e}");
    assert!(SphereObstacle::new([0.0; 3], 0.0).is_err());
    assert!(LevelSetObstacle::new(Sphere::new([0.0; 3], 1.0).unwrap())
        .with_hessian_step(0.0)
        .is_err());
}

/// β = β̂ μ / h, and each of the three refused by name when not positive and finite.
#[test]
fn the_scaled_penalty_is_beta_hat_mu_over_h() {
    let law = ContactLaw::scaled(100.0, 2.0, 0.125, ContactMethod::AugmentedLagrangian).unwrap();
    assert_eq!(law.penalty(), 1600.0);
    assert_eq!(law.method(), ContactMethod::AugmentedLagrangian);
    let default = ContactLaw::scaled(
        immergrow_contact::DEFAULT_PENALTY_SCALE,
        1.0,
        1.0,
        ContactMethod::Penalty,
    );
    assert_eq!(default.unwrap().penalty(), 100.0);
    for (args, name) in [
        ((0.0, 1.0, 1.0), "penalty"),
        ((1.0, -1.0, 1.0), "shear modulus"),
        ((1.0, 1.0, f64::NAN), "cell size"),
    ] {
        let e = ContactLaw::scaled(args.0, args.1, args.2, ContactMethod::Penalty).unwrap_err();
        assert!(
            matches!(e, immergrow_contact::ContactError::InvalidParameter { name: n, .. } if n == name),
            "{e}"
        );
    }
}
