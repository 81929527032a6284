//! Shared set-up of the eighth ball on [0, 1.25]³.
#![allow(dead_code)]

use immergrow_geometry::{CellRules, DiscreteLevelSet, RuleOptions, Sphere};
use immergrow_material::{EnergyConvention, GrowthMaterial, NeoHookean, PrescribedGrowth};
use immergrow_material::{GrowthLaw, Hyperelastic};
use immergrow_mesh::{Grid, LagrangeSpace};
use immergrow_quadrature::Saye;
use immergrow_solver::{DofMap, Problem};

pub type Material = GrowthMaterial<NeoHookean, PrescribedGrowth>;

pub struct Setup {
    pub space: LagrangeSpace<3>,
    pub rules: CellRules<3>,
    pub dofs: DofMap,
}

/// The eighth ball R = 1 on [0, l]³ with n³ cells, Q`degree`, level set by nodal
/// interpolation of the sphere on the same space, Saye q = degree + 2.
pub fn eighth_ball(n: usize, degree: usize, l: f64, symmetry: &[&str]) -> Setup {
    let grid = Grid::new([0.0; 3], [l; 3], [n; 3]).unwrap();
    let space = LagrangeSpace::new(grid.clone(), degree).unwrap();
    let sphere = Sphere::new([0.0; 3], 1.0).unwrap();
    let level_set = DiscreteLevelSet::interpolate(space.clone(), &sphere);
    let saye = Saye::new(degree + 2).unwrap();
    let options = RuleOptions {
        geometry_degree: degree,
        interior_order: degree + 1,
        surface: false,
    };
    let rules = CellRules::build(&grid, &level_set, &saye, options).unwrap();
    let dofs = DofMap::new(&space, &rules, symmetry).unwrap();
    Setup { space, rules, dofs }
}

/// Neo-Hookean (λ, μ) with ϑ(X, t) = 1 + t (ϑ(X) − 1).
pub fn material(lambda: f64, mu: f64, theta: impl Fn([f64; 3]) -> f64 + Send + Sync + 'static) -> Material {
    GrowthMaterial::new(
        NeoHookean::new(lambda, mu).unwrap(),
        PrescribedGrowth::new(move |x, t| 1.0 + t * (theta(x) - 1.0)),
        EnergyConvention::PerReferenceVolume,
    )
}

pub fn radial(x: [f64; 3]) -> f64 {
    (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
}

/// max |K − K_fd| / max |K| over the unconstrained columns, K the assembled tangent at
/// (u, t, dt) and K_fd central differences (step 1e-6) of the assembled residual.
pub fn relative_tangent_error<H: Hyperelastic + Sync, L: GrowthLaw + Sync>(
    problem: &Problem<'_, H, L>,
    u: &[f64],
    t: f64,
    dt: f64,
) -> f64 {
    let n = u.len();
    let values = problem.assemble(u, t, dt, true).unwrap().tangent.unwrap();
    let k = problem.matrix(&values).unwrap().to_dense();
    let eps = 1e-6;
    let (mut max_diff, mut max_k) = (0.0_f64, 0.0_f64);
    for j in (0..n).filter(|&j| !problem.dofs.is_constrained(j)) {
        let (mut up, mut um) = (u.to_vec(), u.to_vec());
        up[j] += eps;
        um[j] -= eps;
        let rp = problem.residual(&up, t, dt).unwrap();
        let rm = problem.residual(&um, t, dt).unwrap();
        for i in 0..n {
            let fd = (rp[i] - rm[i]) / (2.0 * eps);
            max_diff = max_diff.max((fd - k[(i, j)]).abs());
            max_k = max_k.max(k[(i, j)].abs());
        }
    }
    max_diff / max_k
}
