//! The ghost penalty (`stabilization`) and the condition-number estimate (`condition`).

use faer::sparse::{SparseColMat, Triplet};
use immergrow_geometry::{CellKind, CellRules, DiscreteLevelSet, HalfSpace, LevelSet, RuleOptions, Sphere};
use immergrow_material::{EnergyConvention, GrowthMaterial, NeoHookean, PrescribedGrowth};
use immergrow_mesh::{Grid, LagrangeSpace};
use immergrow_quadrature::Saye;
use immergrow_solver::condition::{estimate_condition_number, estimate_condition_number_with, ConditionOptions};
use immergrow_solver::stabilization::GhostPenalty;
use immergrow_solver::{ConstantForm, DofMap, Problem, SolverError};

struct Setup {
    space: LagrangeSpace<3>,
    rules: CellRules<3>,
    dofs: DofMap,
}

/// Q`degree` on `[0, max]` with `cells`, body `{level_set > 0}` (cell polynomial of degree
/// `degree`), Saye with `degree + 2` points.
fn setup(max: [f64; 3], cells: [usize; 3], degree: usize, level_set: &impl LevelSet<3>, symmetry: &[&str]) -> Setup {
    let grid = Grid::new([0.0; 3], max, cells).unwrap();
    let space = LagrangeSpace::new(grid.clone(), degree).unwrap();
    let options = RuleOptions {
        geometry_degree: degree,
        interior_order: degree + 1,
        surface: false,
    };
    let rules = CellRules::build(&grid, level_set, &Saye::new(degree + 2).unwrap(), options).unwrap();
    let dofs = DofMap::new(&space, &rules, symmetry).unwrap();
    Setup { space, rules, dofs }
}

/// The ball of radius `radius` about the origin on `[0, l]³` with `n³` cells, level set by
/// nodal interpolation of the signed distance on the same space.
fn eighth_ball(n: usize, degree: usize, l: f64, radius: f64, symmetry: &[&str]) -> Setup {
    let grid = Grid::new([0.0; 3], [l; 3], [n; 3]).unwrap();
    let space = LagrangeSpace::new(grid, degree).unwrap();
    let ball = DiscreteLevelSet::interpolate(space, &Sphere::new([0.0; 3], radius).unwrap());
    setup([l; 3], [n; 3], degree, &ball, symmetry)
}

/// The dof vector interpolating the vector field `f` at the active nodes.
fn interpolate(s: &Setup, f: impl Fn([f64; 3]) -> [f64; 3]) -> Vec<f64> {
    let mut u = vec![0.0; s.dofs.n_dofs()];
    for (rank, &node) in s.dofs.active_nodes().iter().enumerate() {
        let v = f(s.space.node_coords(node));
        u[3 * rank..3 * rank + 3].copy_from_slice(&v);
    }
    u
}

fn dense(n: usize, triplets: &[Triplet<u32, u32, f64>]) -> Vec<Vec<f64>> {
    let mut m = vec![vec![0.0; n]; n];
    for t in triplets {
        m[t.row as usize][t.col as usize] += t.val;
    }
    m
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// Σ_{a,b,c ≤ p} coefficient · x^a y^b z^c with fixed pseudo-random coefficients: a member
/// of Q_p (containing P_p).
fn q_polynomial(p: usize, seed: u64) -> impl Fn([f64; 3]) -> f64 {
    let mut state = seed;
    let coefficients: Vec<f64> = (0..(p + 1).pow(3))
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        })
        .collect();
    move |x| {
        let mut sum = 0.0;
        for (i, c) in coefficients.iter().enumerate() {
            let (a, b, d) = (i % (p + 1), (i / (p + 1)) % (p + 1), i / (p + 1).pow(2));
            sum += c * x[0].powi(a as i32) * x[1].powi(b as i32) * x[2].powi(d as i32);
        }
        sum
    }
}

#[test]
fn ghost_penalty_annihilates_global_polynomials_of_degree_p() {
    for degree in [1, 2, 3] {
        let s = eighth_ball(4, degree, 1.25, 1.0, &[]);
        let g = GhostPenalty::new(&s.space, &s.dofs, &s.rules, 0.1, 1.0).unwrap();
        assert!(g.faces() > 0);
        let norm_g = dense(s.dofs.n_dofs(), &g.triplets())
            .iter()
            .map(|row| row.iter().map(|x| x.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        let (f0, f1, f2) = (
            q_polynomial(degree, 1),
            q_polynomial(degree, 2),
            q_polynomial(degree, 3),
        );
        let u = interpolate(&s, |x| [f0(x), f1(x), f2(x)]);
        let mut r = vec![0.0; u.len()];
        g.add_to_residual(&u, &mut r).unwrap();
        let bound = 1e-12 * norm_g * max_abs(&u);
        assert!(max_abs(&r) <= bound, "Q{degree}: |G u| = {:e} > {bound:e}", max_abs(&r));
        assert!(g.energy(&u).unwrap().abs() <= bound * max_abs(&u) * u.len() as f64);

        // A polynomial of degree p + 1 along x has a jump in its p-th derivative: not annihilated.
        let v = interpolate(&s, |x| [x[0].powi(degree as i32 + 1), 0.0, 0.0]);
        let mut r = vec![0.0; v.len()];
        g.add_to_residual(&v, &mut r).unwrap();
        assert!(max_abs(&r) > 1e6 * bound, "Q{degree}: x^(p+1) is not penalised");
    }
}

#[test]
fn ghost_penalty_is_symmetric_positive_semidefinite() {
    for degree in [1, 2] {
        let s = eighth_ball(3, degree, 1.25, 1.0, &["x_min", "y_min", "z_min"]);
        let g = GhostPenalty::new(&s.space, &s.dofs, &s.rules, 0.1, 2.0).unwrap();
        let n = s.dofs.n_dofs();
        let m = dense(n, &g.triplets());
        for (i, row) in m.iter().enumerate() {
            for (j, &gij) in row.iter().enumerate() {
                assert_eq!(gij, m[j][i], "Q{degree}: G[{i}][{j}] ≠ G[{j}][{i}]");
            }
            if s.dofs.is_constrained(i) {
                assert!(row.iter().all(|x| *x == 0.0), "constrained row {i} is not empty");
            }
        }
        let eigenvalues = nalgebra::DMatrix::from_fn(n, n, |i, j| m[i][j]).symmetric_eigenvalues();
        let largest = eigenvalues.max();
        assert!(largest > 0.0);
        assert!(
            eigenvalues.min() >= -1e-12 * largest,
            "Q{degree}: eigenvalue {:e} of G is negative (largest {largest:e})",
            eigenvalues.min()
        );
        // The residual is G u, and the energy ½ uᵀ G u, for an arbitrary u that is zero on
        // the constrained dofs.
        let u: Vec<f64> = (0..n)
            .map(|i| {
                if s.dofs.is_constrained(i) {
                    0.0
                } else {
                    ((i * 7919) % 13) as f64 - 6.0
                }
            })
            .collect();
        let mut r = vec![0.0; n];
        g.add_to_residual(&u, &mut r).unwrap();
        let gu: Vec<f64> = m
            .iter()
            .map(|row| row.iter().zip(&u).map(|(a, b)| a * b).sum())
            .collect();
        let scale = max_abs(&gu);
        assert!(r.iter().zip(&gu).all(|(a, b)| (a - b).abs() <= 1e-12 * scale));
        let energy = 0.5 * u.iter().zip(&gu).map(|(a, b)| a * b).sum::<f64>();
        assert!((g.energy(&u).unwrap() - energy).abs() <= 1e-12 * energy.abs());
    }
}

/// Half-space `{x_axis < cut}` on a box `[0, max]` with 3 cells per axis.
fn slab(axis: usize, cut: f64, max: [f64; 3], degree: usize) -> Setup {
    let mut point = [0.0; 3];
    point[axis] = cut;
    let mut normal = [0.0; 3];
    normal[axis] = 1.0;
    setup(max, [3; 3], degree, &HalfSpace::new(point, normal).unwrap(), &[])
}

#[test]
fn kink_across_the_faces_of_a_cut_column_has_the_exact_penalty() {
    // Anisotropic cells; the cut plane x_axis = 0.47 max[axis] lies in the middle layer of
    // cells, so the faces at x_axis = max[axis]/3 (between the inside and the cut layer) are
    // in F_g, and the kink of u = |x_axis − max[axis]/3| e_c lies on exactly these faces.
    let max = [1.5, 1.0, 2.0];
    let (gamma, mu) = (0.3, 2.5);
    for degree in [1, 2] {
        for axis in 0..3 {
            let s = slab(axis, 0.47 * max[axis], max, degree);
            let g = GhostPenalty::new(&s.space, &s.dofs, &s.rules, gamma, mu).unwrap();
            let h = max[axis] / 3.0;
            let plane_area: f64 = (0..3).filter(|&b| b != axis).map(|b| max[b]).product();
            let x_f = h;
            for c in 0..3 {
                let u = interpolate(&s, |x| {
                    let mut v = [0.0; 3];
                    v[c] = (x[axis] - x_f).abs();
                    v
                });
                // [∂_n u] = 2 on the plane, all higher jumps vanish:
                // ½ g(u, u) = ½ γ μ h ∫_F 2² dS.
                let exact = 0.5 * gamma * mu * h * 4.0 * plane_area;
                let energy = g.energy(&u).unwrap();
                assert!(
                    (energy - exact).abs() <= 1e-12 * exact,
                    "Q{degree}, axis {axis}, component {c}: {energy} vs {exact}"
                );
            }
            if degree == 2 {
                // u = (x − x_F)₊²: [∂_n u] = 0, [∂_n² u] = 2, weight h³/(2!)².
                let u = interpolate(&s, |x| [(x[axis] - x_f).max(0.0).powi(2), 0.0, 0.0]);
                let exact = 0.5 * gamma * mu * h.powi(3) / 4.0 * 4.0 * plane_area;
                let energy = g.energy(&u).unwrap();
                assert!(
                    (energy - exact).abs() <= 1e-12 * exact,
                    "Q2, axis {axis}, curvature jump: {energy} vs {exact}"
                );
            }
        }
    }
}

#[test]
fn doubling_gamma_doubles_the_penalty() {
    let s = eighth_ball(3, 2, 1.25, 1.0, &["x_min", "y_min", "z_min"]);
    let g1 = GhostPenalty::new(&s.space, &s.dofs, &s.rules, 0.1, 1.0).unwrap();
    let g2 = GhostPenalty::new(&s.space, &s.dofs, &s.rules, 0.2, 1.0).unwrap();
    let (t1, t2) = (g1.triplets(), g2.triplets());
    assert_eq!(t1.len(), t2.len());
    for (a, b) in t1.iter().zip(&t2) {
        assert_eq!((a.row, a.col), (b.row, b.col));
        assert_eq!(b.val, 2.0 * a.val);
    }
    let zero = GhostPenalty::new(&s.space, &s.dofs, &s.rules, 0.0, 1.0).unwrap();
    assert!(zero.triplets().iter().all(|t| t.val == 0.0));
}

/// The stress scale taken from the elastic law is its shear modulus, for the compressible
/// and the nearly incompressible law: the penalty is that of `new` with μ, bit for bit.
#[test]
fn the_ghost_penalty_of_a_law_takes_its_shear_modulus() {
    let s = eighth_ball(3, 2, 1.25, 1.0, &["x_min", "y_min", "z_min"]);
    let by_mu = GhostPenalty::new(&s.space, &s.dofs, &s.rules, 0.1, 2.5).unwrap();
    let laws: [&dyn Fn() -> GhostPenalty; 2] = [
        &|| GhostPenalty::for_law(&s.space, &s.dofs, &s.rules, 0.1, &NeoHookean::new(40.0, 2.5).unwrap()).unwrap(),
        &|| {
            let law = immergrow_material::NearlyIncompressibleNeoHookean::new(2.5, 1e4).unwrap();
            GhostPenalty::for_law(&s.space, &s.dofs, &s.rules, 0.1, &law).unwrap()
        },
    ];
    for by_law in laws {
        let (a, b) = (by_mu.triplets(), by_law().triplets());
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert_eq!((x.row, x.col), (y.row, y.col));
            assert!(
                (x.val - y.val).abs() <= 4.0 * f64::EPSILON * x.val.abs(),
                "{} against {}",
                x.val,
                y.val
            );
        }
    }
    assert_eq!(GhostPenalty::DEFAULT_GAMMA, 0.1);
}

fn material(mu: f64) -> GrowthMaterial<NeoHookean, PrescribedGrowth> {
    GrowthMaterial::new(
        NeoHookean::new(10.0, mu).unwrap(),
        PrescribedGrowth::new(|_, t| 1.0 + 0.5 * t),
        EnergyConvention::PerReferenceVolume,
    )
}

#[test]
fn assembling_with_the_constant_form_adds_g_to_residual_and_tangent() {
    let s = eighth_ball(3, 2, 1.25, 1.0, &["x_min", "y_min", "z_min"]);
    let material = material(1.0);
    let g = GhostPenalty::new(&s.space, &s.dofs, &s.rules, 0.1, 1.0).unwrap();
    let plain = Problem::new(&s.space, &s.rules, &s.dofs, &material).unwrap();
    let stabilised = Problem::new(&s.space, &s.rules, &s.dofs, &material)
        .unwrap()
        .with_constant_form(&g)
        .unwrap();
    let u = interpolate(&s, |x| [0.01 * x[1] * x[1], -0.02 * x[0] * x[2], 0.01 * x[2].powi(3)]);
    let u: Vec<f64> = u
        .iter()
        .enumerate()
        .map(|(d, v)| if s.dofs.is_constrained(d) { 0.0 } else { *v })
        .collect();
    let (t, dt) = (0.5, 0.5);
    let a = plain.assemble(&u, t, dt, true).unwrap();
    let b = stabilised.assemble(&u, t, dt, true).unwrap();
    let mut expected = a.residual.clone();
    g.add_to_residual(&u, &mut expected).unwrap();
    let scale = max_abs(&expected);
    assert!(b
        .residual
        .iter()
        .zip(&expected)
        .all(|(x, y)| (x - y).abs() <= 1e-13 * scale));
    let k = plain.matrix(a.tangent.as_ref().unwrap()).unwrap();
    let sum = g.add_to_matrix(k).unwrap().to_dense();
    let kg = stabilised.matrix(b.tangent.as_ref().unwrap()).unwrap().to_dense();
    let n = s.dofs.n_dofs();
    let mut max_diff = 0.0_f64;
    let mut max_entry = 0.0_f64;
    for i in 0..n {
        for j in 0..n {
            max_diff = max_diff.max((sum[(i, j)] - kg[(i, j)]).abs());
            max_entry = max_entry.max(sum[(i, j)].abs());
        }
    }
    assert!(max_diff <= 1e-13 * max_entry, "K + G differs by {max_diff:e}");
}

#[test]
fn invalid_parameters_are_rejected() {
    let s = eighth_ball(2, 1, 1.25, 1.0, &[]);
    for (gamma, mu) in [
        (-0.1, 1.0),
        (f64::NAN, 1.0),
        (0.1, 0.0),
        (0.1, -1.0),
        (0.1, f64::INFINITY),
    ] {
        let result = GhostPenalty::new(&s.space, &s.dofs, &s.rules, gamma, mu);
        assert!(
            matches!(result, Err(SolverError::InvalidParameter { .. })),
            "γ = {gamma}, μ = {mu}"
        );
    }
    let g = GhostPenalty::new(&s.space, &s.dofs, &s.rules, 0.1, 1.0).unwrap();
    let mut r = vec![0.0; 2];
    assert!(g.add_to_residual(&[0.0; 3], &mut r).is_err());
    assert!(g.energy(&[0.0; 5]).is_err());
    // Rules from another grid.
    let other = eighth_ball(3, 1, 1.25, 1.0, &[]);
    assert!(GhostPenalty::new(&s.space, &s.dofs, &other.rules, 0.1, 1.0).is_err());
}

#[test]
fn penalised_faces_are_counted_by_hand() {
    // [0, 3]³, 3³ unit cells, body x < 1.4: layer i = 0 inside, i = 1 cut, i = 2 outside.
    // F_g: 9 faces x = 1 between the layers, 6 faces normal to y and 6 normal to z inside
    // the cut layer; nothing towards the outside layer.
    let s = slab(0, 1.4, [3.0; 3], 1);
    let g = GhostPenalty::new(&s.space, &s.dofs, &s.rules, 0.1, 1.0).unwrap();
    assert_eq!(g.faces(), 21);
    let per_axis = |a: usize| g.penalised_faces().iter().filter(|f| f.axis == a).count();
    assert_eq!([per_axis(0), per_axis(1), per_axis(2)], [9, 6, 6]);

    // Body x + y + z < 2.7: cells with i + j + k ≤ 2 are cut (10 of them), the others
    // outside; every face between two of them has a lower cell with i + j + k ≤ 1
    // (4 cells) and there is one per axis and lower cell: 12 faces.
    let plane = HalfSpace::new([0.9; 3], [1.0; 3]).unwrap();
    let s = setup([3.0; 3], [3; 3], 1, &plane, &[]);
    let cut = s.rules.kinds().iter().filter(|k| **k == CellKind::Cut).count();
    assert_eq!((cut, s.dofs.active_cells().len()), (10, 10));
    let g = GhostPenalty::new(&s.space, &s.dofs, &s.rules, 0.1, 1.0).unwrap();
    assert_eq!(g.faces(), 12);
}

/// The 1-D Laplacian tridiag(−1, 2, −1) of size n, eigenvalues 2 − 2 cos(kπ/(n+1)).
fn laplacian(n: usize) -> SparseColMat<u32, f64> {
    let mut t = Vec::new();
    for i in 0..n as u32 {
        t.push(Triplet::new(i, i, 2.0));
        if ((i + 1) as usize) < n {
            t.push(Triplet::new(i, i + 1, -1.0));
            t.push(Triplet::new(i + 1, i, -1.0));
        }
    }
    SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
}

fn laplacian_eigenvalue(n: usize, k: usize) -> f64 {
    2.0 - 2.0 * (k as f64 * std::f64::consts::PI / (n as f64 + 1.0)).cos()
}

#[test]
fn condition_number_of_the_1d_laplacian() {
    // n = 50: the Krylov space exhausts the whole space; the others stop on the residual.
    for (n, tolerance) in [(50, 1e-8), (400, 1e-4), (2000, 1e-3)] {
        let options = ConditionOptions {
            tolerance,
            max_steps: 300,
        };
        let e = estimate_condition_number_with(laplacian(n).as_ref(), |_| false, &options).unwrap();
        let (max, min) = (laplacian_eigenvalue(n, n), laplacian_eigenvalue(n, 1));
        assert!(e.converged, "n = {n}: not converged in {:?} steps", e.steps);
        assert!(
            (e.lambda_max - max).abs() <= tolerance * max,
            "n = {n}: λ_max {} vs {max}",
            e.lambda_max
        );
        assert!(
            (e.lambda_min - min).abs() <= tolerance * min,
            "n = {n}: λ_min {} vs {min}",
            e.lambda_min
        );
        assert!((e.condition - max / min).abs() <= 3.0 * tolerance * max / min);
        // Ritz values are bounded by the spectrum (up to the round-off of the factorisation).
        assert!(e.lambda_max <= max * (1.0 + 1e-12) && e.lambda_min >= min * (1.0 - 1e-10));
    }
    // Too few steps: reported as not converged, with λ_max from below.
    let options = ConditionOptions {
        tolerance: 1e-6,
        max_steps: 20,
    };
    let e = estimate_condition_number_with(laplacian(2000).as_ref(), |_| false, &options).unwrap();
    assert!(!e.converged && e.steps.largest == 20 && e.lambda_max < laplacian_eigenvalue(2000, 2000));
    assert!(estimate_condition_number_with(
        laplacian(5).as_ref(),
        |_| false,
        &ConditionOptions {
            tolerance: 0.0,
            max_steps: 5
        }
    )
    .is_err());
}

#[test]
fn condition_number_skips_decoupled_dofs() {
    // diag(1000, 1, 2, ..., 10) with the first dof skipped: κ = 10.
    let mut t: Vec<_> = (1..=10).map(|i| Triplet::new(i, i, i as f64)).collect();
    t.push(Triplet::new(0, 0, 1000.0));
    let k = SparseColMat::try_new_from_triplets(11, 11, &t).unwrap();
    let e = estimate_condition_number(k.as_ref(), |i| i == 0).unwrap();
    assert!((e.lambda_max - 10.0).abs() <= 1e-6 * 10.0 && (e.lambda_min - 1.0).abs() <= 1e-6);
    let all = estimate_condition_number(k.as_ref(), |_| false).unwrap();
    assert!((all.condition - 1000.0).abs() <= 1e-3);
    // A skipped dof that is coupled is refused.
    let coupled = laplacian(5);
    assert!(matches!(
        estimate_condition_number(coupled.as_ref(), |i| i == 2),
        Err(immergrow_solver::LinalgError::Inconsistent(_))
    ));
}

#[test]
fn condition_number_refuses_indefinite_and_singular_matrices() {
    let indefinite = SparseColMat::try_new_from_triplets(
        3,
        3,
        &[
            Triplet::new(0, 0, 2.0),
            Triplet::new(1, 1, -1.0),
            Triplet::new(2, 2, 3.0),
        ],
    )
    .unwrap();
    assert!(matches!(
        estimate_condition_number(indefinite.as_ref(), |_| false),
        Err(immergrow_solver::LinalgError::Failed(_))
    ));
    // Pure Neumann 1-D Laplacian: singular (constants in the kernel).
    let mut t = Vec::new();
    for i in 0..4 {
        t.push(Triplet::new(i, i, 1.0));
        t.push(Triplet::new(i + 1, i + 1, 1.0));
        t.push(Triplet::new(i, i + 1, -1.0));
        t.push(Triplet::new(i + 1, i, -1.0));
    }
    let singular = SparseColMat::try_new_from_triplets(5, 5, &t).unwrap();
    assert!(estimate_condition_number(singular.as_ref(), |_| false).is_err());
    let not_square = SparseColMat::<u32, f64>::try_new_from_triplets(2, 3, &[]).unwrap();
    assert!(estimate_condition_number(not_square.as_ref(), |_| false).is_err());
}

/// κ(K) and κ(K + G) for the eighth ball of radius 1 + ε h on [0, 1.25]³ with 5³ cells
/// (h = 0.25): the nodes (4, 0, 0) h, (0, 4, 0) h, (0, 0, 4) h lie at distance 1, so the
/// three cells beyond them are cut in a sliver whose volume fraction vanishes with ε.
/// Returns (ε, smallest cut fraction, κ(K), κ(K + G)) per ε.
fn condition_table(degree: usize, gamma: f64) -> Vec<(f64, f64, f64, f64)> {
    let (n, l, mu) = (5, 1.25, 1.0);
    let h = l / n as f64;
    let material = material(mu);
    let symmetry = ["x_min", "y_min", "z_min"];
    [1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6]
        .into_iter()
        .map(|eps| {
            let s = eighth_ball(n, degree, l, 1.0 + eps * h, &symmetry);
            let cell_measure = s.space.grid().cell_measure();
            let fraction = s
                .rules
                .cut_cells()
                .iter()
                .map(|&c| s.rules.volume(c).measure() / cell_measure)
                .filter(|f| *f > 0.0)
                .fold(f64::INFINITY, f64::min);
            let u = vec![0.0; s.dofs.n_dofs()];
            let problem = Problem::new(&s.space, &s.rules, &s.dofs, &material).unwrap();
            let values = problem.assemble(&u, 0.0, 0.0, true).unwrap().tangent.unwrap();
            let k = problem.matrix(&values).unwrap();
            let g = GhostPenalty::new(&s.space, &s.dofs, &s.rules, gamma, mu).unwrap();
            let stabilised = Problem::new(&s.space, &s.rules, &s.dofs, &material)
                .unwrap()
                .with_constant_form(&g)
                .unwrap();
            let values_g = stabilised.assemble(&u, 0.0, 0.0, true).unwrap().tangent.unwrap();
            let kg = stabilised.matrix(&values_g).unwrap();
            let skip = |d: usize| s.dofs.is_constrained(d);
            let options = ConditionOptions {
                tolerance: 1e-4,
                max_steps: 300,
            };
            // K alone may be numerically singular (Cholesky fails): κ = ∞ then.
            let kappa = match estimate_condition_number_with(k, skip, &options) {
                Ok(e) => {
                    assert!(e.converged, "ε = {eps}: {e:?}");
                    e.condition
                }
                Err(immergrow_solver::LinalgError::Failed(_)) => f64::INFINITY,
                Err(e) => panic!("ε = {eps}: {e}"),
            };
            let kappa_g = estimate_condition_number_with(kg, skip, &options).unwrap();
            assert!(kappa_g.converged, "ε = {eps}: {kappa_g:?}");
            (eps, fraction, kappa, kappa_g.condition)
        })
        .collect()
}

fn check_condition_bounded(degree: usize) {
    let table = condition_table(degree, 0.1);
    let (first, last) = (table[0], table[table.len() - 1]);
    assert!(
        last.1 < 1e-12,
        "Q{degree}: the smallest cut fraction {:e} is not tiny",
        last.1
    );
    let worst_g = table.iter().map(|r| r.3).fold(0.0, f64::max);
    let best_g = table.iter().map(|r| r.3).fold(f64::INFINITY, f64::min);
    assert!(worst_g <= 2.0 * best_g, "Q{degree}: κ(K + G) is not bounded: {table:?}");
    assert!(last.2 >= 1e6 * first.2, "Q{degree}: κ(K) does not blow up: {table:?}");
    assert!(last.2 >= 1e6 * last.3, "Q{degree}: G does not help: {table:?}");
}

#[test]
fn ghost_penalty_bounds_the_condition_number_of_tiny_cuts_q1() {
    check_condition_bounded(1);
}

#[test]
fn ghost_penalty_bounds_the_condition_number_of_tiny_cuts_q2() {
    check_condition_bounded(2);
}

/// The ghost penalty seen only through `for_each_entry`: the trait's derived couplings and
/// value summation, against which the penalty's own node-block versions are checked.
struct EntriesOnly<'a>(&'a GhostPenalty);

impl ConstantForm for EntriesOnly<'_> {
    fn add_residual(&self, u: &[f64], residual: &mut [f64]) {
        self.0.add_to_residual(u, residual).unwrap();
    }

    fn for_each_entry(&self, f: &mut dyn FnMut(usize, usize, f64)) {
        self.0.for_each_entry(f);
    }
}

#[test]
fn node_block_couplings_and_values_equal_the_entry_by_entry_ones() {
    // Q1–Q3 with symmetry planes (constrained dofs in the patches): the same pattern and,
    // face by face in the same order, bitwise the same tangent.
    for degree in [1, 2, 3] {
        let s = eighth_ball(3, degree, 1.25, 1.0, &["x_min", "y_min", "z_min"]);
        let material = material(1.0);
        let g = GhostPenalty::new(&s.space, &s.dofs, &s.rules, 0.1, 1.0).unwrap();
        let entries = EntriesOnly(&g);
        let fast = Problem::new(&s.space, &s.rules, &s.dofs, &material)
            .unwrap()
            .with_constant_form(&g)
            .unwrap();
        let slow = Problem::new(&s.space, &s.rules, &s.dofs, &material)
            .unwrap()
            .with_constant_form(&entries)
            .unwrap();
        assert_eq!(
            fast.pattern().symbolic().col_ptr(),
            slow.pattern().symbolic().col_ptr(),
            "Q{degree}"
        );
        assert_eq!(
            fast.pattern().symbolic().row_idx(),
            slow.pattern().symbolic().row_idx(),
            "Q{degree}"
        );
        let u = interpolate(&s, |x| {
            [0.01 * x[1] * x[1], -0.02 * x[0] * x[2], 0.03 * x[0] * x[1] * x[2]]
        });
        let a = fast.assemble(&u, 0.5, 0.5, true).unwrap();
        let b = slow.assemble(&u, 0.5, 0.5, true).unwrap();
        assert_eq!(a.tangent, b.tangent, "Q{degree}");
        assert_eq!(a.residual, b.residual, "Q{degree}");
        // The penalty does add couplings beyond the cells'.
        let plain = Problem::new(&s.space, &s.rules, &s.dofs, &material).unwrap();
        assert!(fast.pattern().nnz() > plain.pattern().nnz(), "Q{degree}");
    }
}
