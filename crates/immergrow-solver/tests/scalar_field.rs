//! Scalar fields on the immersed grid (docs/model.md §15): a patch test through the trait
//! API, the tangent against finite differences of the residual, the nutrient profile of a
//! ball against its closed form with the observed rates, and the pull-back to a deformed
//! configuration.

use immergrow_geometry::{CellRules, DiscreteLevelSet, RuleOptions, Sphere};
use immergrow_mesh::{Grid, LagrangeSpace};
use immergrow_quadrature::Saye;
use immergrow_solver::scalar::{ScalarPoint, SurfaceTerms, VolumeTerms};
use immergrow_solver::{
    DirichletMethod, DofMap, NutrientSupply, NutrientTransport, ScalarLaw, ScalarProblem, SolverError, Uptake,
};
use nalgebra::{Matrix3, Vector3};

struct Setup {
    space: LagrangeSpace<3>,
    rules: CellRules<3>,
    dofs: DofMap,
}

/// The eighth ball of radius `radius` on [0, l]³, n³ cells of degree p, with surface rules
/// (the symmetry planes are the field's natural boundary: q·N = 0 there by symmetry).
fn eighth_ball(n: usize, degree: usize, l: f64, radius: f64) -> Setup {
    let grid = Grid::new([0.0; 3], [l; 3], [n; 3]).unwrap();
    let space = LagrangeSpace::new(grid.clone(), degree).unwrap();
    let level_set = DiscreteLevelSet::interpolate(space.clone(), &Sphere::new([0.0; 3], radius).unwrap());
    let options = RuleOptions {
        geometry_degree: degree,
        interior_order: degree + 1,
        surface: true,
    };
    let rules = CellRules::build(&grid, &level_set, &Saye::new(degree + 2).unwrap(), options).unwrap();
    let dofs = DofMap::new(&space, &rules, &[]).unwrap();
    Setup { space, rules, dofs }
}

fn radial(x: [f64; 3]) -> f64 {
    (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
}

/// c(r) = c∞ R sinh(αr) / (r sinh(αR)), the ball's profile under linear uptake
/// (d Δc = β c, α = √(β/d), c(R) = c∞).
fn ball_profile(r: f64, radius: f64, alpha: f64, c_inf: f64) -> f64 {
    if alpha * r < 1e-8 {
        return c_inf * alpha * radius / (alpha * radius).sinh();
    }
    c_inf * radius * (alpha * r).sinh() / (r * (alpha * radius).sinh())
}

/// The Laplace equation with c = g(X) = a·X + b on the surface, as a law of one's own.
#[derive(Debug)]
struct Harmonic {
    a: [f64; 3],
    b: f64,
}

impl ScalarLaw for Harmonic {
    fn volume(&self, p: &ScalarPoint) -> Result<VolumeTerms, SolverError> {
        Ok(VolumeTerms {
            flux: p.gradient,
            flux_gradient: Matrix3::identity(),
            flux_value: Vector3::zeros(),
            source: 0.0,
            source_value: 0.0,
        })
    }

    fn surface(&self, p: &ScalarPoint, _normal: [f64; 3]) -> Result<SurfaceTerms, SolverError> {
        let value = self.a[0] * p.x[0] + self.a[1] * p.x[1] + self.a[2] * p.x[2] + self.b;
        Ok(SurfaceTerms::Dirichlet { value })
    }

    fn stiffness_scale(&self, _h: f64) -> f64 {
        1.0
    }
}

/// A linear field is in every space, so Nitsche reproduces it to round-off (with the ghost
/// penalty, which vanishes on it, and without; Q1 and Q2). The whole ball of radius 0.8 on
/// [−1, 1]³: the surface is the only boundary. The cut-cell rules integrate over the
/// interpolated body, whose volume and surface rules satisfy the divergence theorem only to
/// their quadrature error: at 3–4 points per segment that leaves 1e-7 (Q1) and 1e-5 (Q2) in
/// the L² error, at 8 points round-off, which is what is asserted.
#[test]
fn a_linear_field_passes_the_patch_test() {
    const QPATCH: usize = 8;
    for degree in [1, 2] {
        let grid = Grid::new([-1.0; 3], [1.0; 3], [5; 3]).unwrap();
        let space = LagrangeSpace::new(grid.clone(), degree).unwrap();
        let level_set = DiscreteLevelSet::interpolate(space.clone(), &Sphere::new([0.05, -0.02, 0.01], 0.8).unwrap());
        let options = RuleOptions {
            geometry_degree: degree,
            interior_order: degree + 1,
            surface: true,
        };
        let rules = CellRules::build(&grid, &level_set, &Saye::new(QPATCH).unwrap(), options).unwrap();
        let dofs = DofMap::new(&space, &rules, &[]).unwrap();
        let law = Harmonic {
            a: [0.3, -1.1, 0.7],
            b: 2.0,
        };
        for gamma in [None, Some(0.1)] {
            let mut problem = ScalarProblem::new(&space, &rules, &dofs, &law).unwrap();
            if let Some(gamma) = gamma {
                problem = problem.with_ghost_penalty(gamma).unwrap();
            }
            let c = problem.solve(None, None).unwrap().values;
            let exact = |x: [f64; 3]| 0.3 * x[0] - 1.1 * x[1] + 0.7 * x[2] + 2.0;
            let (error, norm) = problem.l2_error(&c, exact);
            let worst = dofs
                .active_nodes()
                .iter()
                .zip(&c)
                .map(|(&node, ci)| (ci - exact(space.node_coords(node))).abs())
                .fold(0.0, f64::max);
            eprintln!("Q{degree} {gamma:?}: L2 {:e} nodal {worst:e}", error / norm);
            // Round-off of a direct solve: κ(K) ε |c| with κ ≲ 1e6 on these cut cells.
            // Exact quadrature of the polynomial integrands up to the rule's (high) order:
            // the residual of the exact field is round-off, and so the error in the body is
            // κ ε with κ the condition of the system restricted to the body (≲ 1e5).
            assert!(
                error / norm < 1e-10,
                "Q{degree}, γ = {gamma:?}: L² error {:e}",
                error / norm
            );
            if gamma.is_some() {
                // With the ghost penalty the fictitious nodes are controlled too.
                assert!(worst < 1e-8, "Q{degree}, γ = {gamma:?}: nodal error {worst:e}");
            }
        }
    }
}

/// The assembled tangent is the derivative of the assembled residual: Michaelis–Menten
/// uptake, a deformed configuration, Nitsche and the ghost penalty; and an exchange (Robin)
/// condition. Central differences of step ε have error O(ε² c‴) ≈ 1e-12 relative.
#[test]
fn the_tangent_is_the_derivative_of_the_residual() {
    let setup = eighth_ball(3, 2, 1.25, 1.0);
    let mm = Uptake::MichaelisMenten {
        max_rate: 4.0,
        half_saturation: 0.3,
    };
    let laws = [
        NutrientTransport::new(0.7, mm, NutrientSupply::SurfaceValue { value: 1.0 }).unwrap(),
        NutrientTransport::new(
            0.7,
            mm,
            NutrientSupply::Exchange {
                coefficient: 2.0,
                far_value: 1.5,
            },
        )
        .unwrap(),
    ];
    let n_u = setup.dofs.n_dofs();
    let u: Vec<f64> = (0..n_u).map(|i| 0.01 * ((i as f64) * 0.37).sin()).collect();
    for law in &laws {
        let problem = ScalarProblem::new(&setup.space, &setup.rules, &setup.dofs, law)
            .unwrap()
            .with_ghost_penalty(0.1)
            .unwrap();
        let n = problem.n_dofs();
        let c: Vec<f64> = (0..n).map(|i| 0.5 + 0.4 * ((i as f64) * 0.91).cos()).collect();
        let values = problem.assemble(&c, Some(&u), true).unwrap().tangent.unwrap();
        let k = problem.pattern().matrix(&values).unwrap().to_dense();
        let eps = 1e-6;
        let (mut worst, mut scale) = (0.0f64, 0.0f64);
        for j in 0..n {
            let mut plus = c.clone();
            let mut minus = c.clone();
            plus[j] += eps;
            minus[j] -= eps;
            let rp = problem.assemble(&plus, Some(&u), false).unwrap().residual;
            let rm = problem.assemble(&minus, Some(&u), false).unwrap().residual;
            for i in 0..n {
                let fd = (rp[i] - rm[i]) / (2.0 * eps);
                worst = worst.max((k[(i, j)] - fd).abs());
                scale = scale.max(k[(i, j)].abs());
            }
        }
        assert!(worst / scale < 1e-8, "{law:?}: tangent error {:e}", worst / scale);
    }
}

/// Relative L² errors of the eighth ball's profile at αR = `alpha`, Q`degree`, with the
/// ghost penalty, on n = `ns` cells per axis of [0, 1.25]³.
fn profile_errors(degree: usize, alpha: f64, ns: &[usize]) -> Vec<f64> {
    ns.iter()
        .map(|&n| {
            let setup = eighth_ball(n, degree, 1.25, 1.0);
            let law = NutrientTransport::new(
                1.0,
                Uptake::Linear { rate: alpha * alpha },
                NutrientSupply::SurfaceValue { value: 1.0 },
            )
            .unwrap();
            let problem = ScalarProblem::new(&setup.space, &setup.rules, &setup.dofs, &law)
                .unwrap()
                .with_ghost_penalty(0.1)
                .unwrap();
            let c = problem.solve(None, None).unwrap().values;
            let (error, norm) = problem.l2_error(&c, |x| ball_profile(radial(x), 1.0, alpha, 1.0));
            error / norm
        })
        .collect()
}

/// The observed L² rates of the profile approach p + 1 (2 for Q1, 3 for Q2) at αR = 1 and
/// 5. The finest pair must be within 0.3 of the asymptotic rate: the pre-asymptotic
/// deviation at h/R = 1/12.8 (Q1) and 1/6.4 (Q2) with the boundary layer 1/α = 0.2 resolved
/// by 2–3 cells; docs/benchmarks.md has the full table with αR = 20.
#[test]
fn the_nutrient_profile_converges_at_the_optimal_rates() {
    for (degree, ns) in [(1, [4usize, 8, 16]), (2, [2, 4, 8])] {
        for alpha in [1.0, 5.0] {
            let errors = profile_errors(degree, alpha, &ns);
            let rate = (errors[1] / errors[2]).log2();
            let expected = (degree + 1) as f64;
            assert!(
                (rate - expected).abs() < 0.3,
                "Q{degree}, αR = {alpha}: errors {errors:?}, rate {rate:.2}"
            );
        }
    }
}

/// On a uniformly scaled configuration x = λX the body is the ball of radius λR, and the
/// field in reference coordinates is c(λ|X|) of that ball: the pull-back of d J C⁻¹ and J r
/// (and of the exchange's area change). The discrete solution is the same problem on the
/// same mesh up to the scaling, so the difference is round-off of the solve.
#[test]
fn a_scaled_configuration_is_the_scaled_ball() {
    let lambda = 1.3;
    let big = eighth_ball(6, 1, 1.25 * lambda, lambda);
    let small = eighth_ball(6, 1, 1.25, 1.0);
    let u: Vec<f64> = small
        .dofs
        .active_nodes()
        .iter()
        .flat_map(|&node| small.space.node_coords(node).map(|x| (lambda - 1.0) * x))
        .collect();
    // The ghost penalty is γ k h^(2j−1) ∫ [∂ⁿʲc]² with k = d + h² β of the law at rest: on the
    // big grid (h → λh) in reference coordinates it is λ k(λh)/k(h) times the deformed
    // problem's, so γ is scaled to make the two discrete problems the same.
    let (d, beta, h) = (0.8, 6.0, 1.25 / 6.0);
    let gamma = 0.1;
    let gamma_big = gamma * (d + h * h * beta) / (lambda * (d + lambda * lambda * h * h * beta));
    for supply in [
        NutrientSupply::SurfaceValue { value: 1.0 },
        NutrientSupply::Exchange {
            coefficient: 3.0,
            far_value: 1.0,
        },
    ] {
        let law = NutrientTransport::new(d, Uptake::Linear { rate: beta }, supply).unwrap();
        let on_big = ScalarProblem::new(&big.space, &big.rules, &big.dofs, &law)
            .unwrap()
            .with_ghost_penalty(gamma_big)
            .unwrap()
            .solve(None, None)
            .unwrap()
            .values;
        let deformed = ScalarProblem::new(&small.space, &small.rules, &small.dofs, &law)
            .unwrap()
            .with_ghost_penalty(gamma)
            .unwrap()
            .solve(Some(&u), None)
            .unwrap()
            .values;
        assert_eq!(big.dofs.active_nodes(), small.dofs.active_nodes());
        let worst = on_big
            .iter()
            .zip(&deformed)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        // The same linear system up to the factor λ (Nitsche's β̂ k/h_min: k = dλ on the
        // deformed body, h_min λ on the big grid; the exchange's area factor J|F⁻ᵀN| = λ²):
        // equal to round-off of the two solves.
        assert!(worst < 1e-10, "{supply:?}: max difference {worst:e}");
    }
}

/// Michaelis–Menten uptake is solved by Newton with a quadratic tail.
#[test]
fn michaelis_menten_uptake_converges_quadratically() {
    let setup = eighth_ball(6, 2, 1.25, 1.0);
    let law = NutrientTransport::new(
        1.0,
        Uptake::MichaelisMenten {
            max_rate: 10.0,
            half_saturation: 0.2,
        },
        NutrientSupply::SurfaceValue { value: 1.0 },
    )
    .unwrap();
    let problem = ScalarProblem::new(&setup.space, &setup.rules, &setup.dofs, &law)
        .unwrap()
        .with_ghost_penalty(0.1)
        .unwrap()
        .with_dirichlet_method(DirichletMethod::Nitsche, 100.0)
        .unwrap();
    let solution = problem.solve(None, None).unwrap();
    let residuals = &solution.newton.steps[0].residuals;
    assert!(residuals.len() >= 3, "{residuals:?}");
    let n = residuals.len();
    // Quadratic: the last reduction is at least the square of the one before (relative to
    // the first residual), within a factor 100 for the constants.
    let r = |k: usize| residuals[k] / residuals[0];
    assert!(
        r(n - 1) < 100.0 * r(n - 2) * r(n - 2) || r(n - 1) < 1e-14,
        "{residuals:?}"
    );
    // Inside the body 0 < c ≤ c∞ (maximum principle); the extension to the fictitious nodes
    // continues the increasing profile beyond c∞, so only positivity is asserted there.
    assert!(solution.values.iter().all(|&c| c > 0.0), "{:?}", solution.values);
}
