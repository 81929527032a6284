//! The nutrient field against its references (docs/model.md (M68)): the exchange (Robin)
//! condition against its closed form, and Michaelis–Menten uptake against the 1-D radial
//! collocation, at the optimal L² rate of Q1 (2).

use immergrow::benchmarks::nutrient::{linear_uptake_robin, RadialBoundary, RadialNutrient, DEFAULT_DEGREE};
use immergrow_geometry::{CellRules, DiscreteLevelSet, RuleOptions, Sphere};
use immergrow_mesh::{Grid, LagrangeSpace};
use immergrow_quadrature::Saye;
use immergrow_solver::{DofMap, NutrientSupply, NutrientTransport, ScalarProblem, Uptake};

fn radial(x: [f64; 3]) -> f64 {
    (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
}

/// Relative L² errors of the eighth ball's field (R = 1 on [0, 1.25]³, Q1, ghost penalty)
/// on n = `ns` cells per axis against `exact` (continued by its surface value where the
/// interpolated body overhangs r = 1).
fn errors(law: &NutrientTransport, ns: &[usize], exact: impl Fn(f64) -> f64 + Sync) -> Vec<f64> {
    ns.iter()
        .map(|&n| {
            let grid = Grid::new([0.0; 3], [1.25; 3], [n; 3]).unwrap();
            let space = LagrangeSpace::new(grid.clone(), 1).unwrap();
            let level_set = DiscreteLevelSet::interpolate(space.clone(), &Sphere::new([0.0; 3], 1.0).unwrap());
            let options = RuleOptions {
                geometry_degree: 1,
                interior_order: 2,
                surface: true,
            };
            let rules = CellRules::build(&grid, &level_set, &Saye::new(3).unwrap(), options).unwrap();
            let dofs = DofMap::new(&space, &rules, &[]).unwrap();
            let problem = ScalarProblem::new(&space, &rules, &dofs, law)
                .unwrap()
                .with_ghost_penalty(0.1)
                .unwrap();
            let c = problem.solve(None, None).unwrap().values;
            let (error, norm) = problem.l2_error(&c, |x| exact(radial(x).min(1.0)));
            error / norm
        })
        .collect()
}

/// The observed rate of the finest pair is within 0.3 of 2: the pre-asymptotic deviation at
/// these h (docs/benchmarks.md has the table to n = 64, where the rates are 2.03–2.08).
fn assert_second_order(errors: &[f64], what: &str) {
    let rate = (errors[errors.len() - 2] / errors[errors.len() - 1]).log2();
    assert!((rate - 2.0).abs() < 0.3, "{what}: errors {errors:?}, rate {rate:.2}");
}

#[test]
fn the_exchange_condition_converges_to_its_closed_form() {
    let (d, beta, kappa, far) = (1.0, 9.0, 2.0, 1.0);
    let law = NutrientTransport::new(
        d,
        Uptake::Linear { rate: beta },
        NutrientSupply::Exchange {
            coefficient: kappa,
            far_value: far,
        },
    )
    .unwrap();
    let alpha = (beta / d).sqrt();
    let e = errors(&law, &[6, 12, 24], |r| {
        linear_uptake_robin(r, 1.0, alpha, d, kappa, far)
    });
    assert_second_order(&e, "exchange");
}

#[test]
fn michaelis_menten_uptake_converges_to_the_radial_reference() {
    let (max_rate, half_saturation) = (10.0, 0.2);
    let reference = RadialNutrient::michaelis_menten(
        1.0,
        1.0,
        max_rate,
        half_saturation,
        RadialBoundary::Dirichlet { value: 1.0 },
    )
    .unwrap()
    .solve(DEFAULT_DEGREE)
    .unwrap();
    let law = NutrientTransport::new(
        1.0,
        Uptake::MichaelisMenten {
            max_rate,
            half_saturation,
        },
        NutrientSupply::SurfaceValue { value: 1.0 },
    )
    .unwrap();
    let e = errors(&law, &[6, 12, 24], |r| reference.value(r));
    assert_second_order(&e, "Michaelis–Menten");
}
