//! Residual and tangent assembly ([`Problem::assemble`]) on the growing sphere: the eighth of
//! the unit ball on [0, 1.25]³ with ϑ(X) = 1 + 0.3 |X|, compressible Neo-Hookean λ = 10, μ = 1,
//! symmetry on x = 0, y = 0, z = 0, the ghost penalty (γ = 0.1), nodal level set, Saye
//! q = p + 2, Gauss p + 1 on inside cells; evaluated at u = 0.1 X, t = 1, for Q1 n = 16,
//! Q2 n = 8 and Q3 n = 6 (smaller than the runs of docs/benchmarks.md, to keep the bench
//! short), with the pointwise and the projected dilatation. Throughput is in active cells.
//!
//! Run: `cargo bench -p immergrow-solver --bench assembly`
//! (one thread, for steadier timings: `RAYON_NUM_THREADS=1 cargo bench ...`).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use immergrow_geometry::{CellRules, DiscreteLevelSet, RuleOptions, Sphere};
use immergrow_material::{EnergyConvention, GrowthMaterial, NeoHookean, PrescribedGrowth};
use immergrow_mesh::{Grid, LagrangeSpace};
use immergrow_quadrature::Saye;
use immergrow_solver::stabilization::GhostPenalty;
use immergrow_solver::{Dilatation, DofMap, Problem};
use std::hint::black_box;
use std::time::Duration;

/// The discretisation of the eighth ball with n³ cells of degree `degree`.
struct Setup {
    space: LagrangeSpace<3>,
    rules: CellRules<3>,
    dofs: DofMap,
}

fn setup(n: usize, degree: usize) -> Setup {
    let grid = Grid::new([0.0; 3], [1.25; 3], [n; 3]).expect("valid grid");
    let space = LagrangeSpace::new(grid.clone(), degree).expect("valid degree");
    let sphere = Sphere::new([0.0; 3], 1.0).expect("valid sphere");
    let level_set = DiscreteLevelSet::interpolate(space.clone(), &sphere);
    let saye = Saye::new(degree + 2).expect("valid order");
    let options = RuleOptions {
        geometry_degree: degree,
        interior_order: degree + 1,
        surface: false,
    };
    let rules = CellRules::build(&grid, &level_set, &saye, options).expect("rules");
    let dofs = DofMap::new(&space, &rules, &["x_min", "y_min", "z_min"]).expect("dofs");
    Setup { space, rules, dofs }
}

fn bench(c: &mut Criterion) {
    let material = GrowthMaterial::new(
        NeoHookean::new(10.0, 1.0).expect("valid moduli"),
        PrescribedGrowth::new(|x, t| 1.0 + t * 0.3 * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()),
        EnergyConvention::PerReferenceVolume,
    );
    for (degree, n) in [(1, 16), (2, 8), (3, 6)] {
        let s = setup(n, degree);
        let ghost = GhostPenalty::new(&s.space, &s.dofs, &s.rules, 0.1, 1.0).expect("ghost penalty");
        // u = 0.1 X at the nodes (zero at the constrained dofs).
        let mut u = vec![0.0; s.dofs.n_dofs()];
        for (rank, &node) in s.dofs.active_nodes().iter().enumerate() {
            let x = s.space.node_coords(node);
            for k in 0..3 {
                if !s.dofs.is_constrained(3 * rank + k) {
                    u[3 * rank + k] = 0.1 * x[k];
                }
            }
        }
        let mut group = c.benchmark_group(format!("assemble/Q{degree}_n{n}"));
        group.sample_size(10).measurement_time(Duration::from_secs(5));
        group.throughput(Throughput::Elements(s.dofs.active_cells().len() as u64));
        for dilatation in [Dilatation::Pointwise, Dilatation::Projected] {
            let problem = Problem::new(&s.space, &s.rules, &s.dofs, &material)
                .expect("problem")
                .with_dilatation(dilatation)
                .with_constant_form(&ghost)
                .expect("ghost penalty in the pattern");
            let name = format!("{dilatation:?}").to_lowercase();
            group.bench_function(BenchmarkId::new("residual_tangent", name), |b| {
                b.iter(|| black_box(problem.assemble(black_box(&u), 1.0, 1.0, true).expect("assembly")))
            });
        }
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
