//! Distributed assembly (`Problem::new_partitioned`) checked in one process: threads stand in
//! for the processes, with a communicator that sums through shared memory. The parts of every
//! slab partition must add up to the serial problem: residual, tangent, growth predictor,
//! cell fields, probes and L² error.

use faer::sparse::SparseColMatRef;
use immergrow_geometry::{CellRules, DiscreteLevelSet, RuleOptions, Sphere};
use immergrow_material::{EnergyConvention, GrowthMaterial, NeoHookean, PrescribedGrowth};
use immergrow_mesh::{Grid, LagrangeSpace};
use immergrow_quadrature::Saye;
use immergrow_solver::stabilization::GhostPenalty;
use immergrow_solver::{
    Communicator, Dilatation, DofMap, Factorisation, LinearSolution, LinearSolver, Problem, SlabPartition, SolverError,
};
use std::sync::{Arc, Barrier, Mutex};

/// Processes as threads: every `sum` adds all contributions into a shared vector between
/// barriers, and every thread copies the same result out.
#[derive(Debug)]
struct ThreadCommunicator {
    rank: usize,
    size: usize,
    shared: Arc<(Mutex<Vec<f64>>, Barrier)>,
}

impl Communicator for ThreadCommunicator {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.size
    }
    fn sum(&self, values: &mut [f64]) -> Result<(), immergrow_solver::LinalgError> {
        let (acc, barrier) = &*self.shared;
        barrier.wait();
        {
            let mut acc = acc.lock().unwrap();
            if acc.is_empty() {
                acc.resize(values.len(), 0.0);
            }
            assert_eq!(
                acc.len(),
                values.len(),
                "every process sums a vector of the same length"
            );
            acc.iter_mut().zip(values.iter()).for_each(|(a, v)| *a += v);
        }
        barrier.wait();
        values.copy_from_slice(&acc.lock().unwrap());
        barrier.wait();
        if self.rank == 0 {
            acc.lock().unwrap().clear();
        }
        Ok(())
    }
}

/// Records the system handed to it and returns x = 0.
#[derive(Default)]
struct Capture {
    entries: Vec<(usize, usize, f64)>,
    rhs: Vec<f64>,
}

impl LinearSolver for Capture {
    fn name(&self) -> &'static str {
        "capture"
    }
    fn solve(
        &mut self,
        k: SparseColMatRef<'_, u32, f64>,
        b: &[f64],
    ) -> Result<LinearSolution, immergrow_solver::LinalgError> {
        self.entries = entries(k);
        self.rhs = b.to_vec();
        Ok(LinearSolution {
            x: vec![0.0; b.len()],
            method: Factorisation::External,
            iterations: 0,
        })
    }
}

fn entries(k: SparseColMatRef<'_, u32, f64>) -> Vec<(usize, usize, f64)> {
    let mut out = Vec::new();
    for j in 0..k.ncols() {
        let range = k.col_ptr()[j] as usize..k.col_ptr()[j + 1] as usize;
        for (&i, &v) in k.row_idx()[range.clone()].iter().zip(&k.val()[range]) {
            out.push((i as usize, j, v));
        }
    }
    out
}

/// What one process (or the serial run) computes.
struct Outcome {
    residual: Vec<f64>,
    tangent: Vec<(usize, usize, f64)>,
    predictor_rhs: Vec<f64>,
    predictor_matrix: Vec<(usize, usize, f64)>,
    fields: Vec<[f64; 4]>,
    probes: Vec<Option<[f64; 5]>>,
    l2: (f64, f64),
    cells: usize,
}

const PROBES: [[f64; 3]; 3] = [[0.3, 0.2, 0.1], [0.5, 0.5, 0.55], [0.1, 0.1, 0.95]];

#[allow(clippy::too_many_arguments)]
fn evaluate(
    space: &LagrangeSpace<3>,
    rules: &CellRules<3>,
    dofs: &DofMap,
    material: &GrowthMaterial<NeoHookean, PrescribedGrowth>,
    penalty: &GhostPenalty,
    part: Option<(&SlabPartition, &dyn Communicator)>,
    u: &[f64],
) -> Outcome {
    let problem = match part {
        Some((partition, comm)) => Problem::new_partitioned(space, rules, dofs, material, partition, comm),
        None => Problem::new(space, rules, dofs, material),
    }
    .unwrap()
    .with_dilatation(Dilatation::Projected)
    .with_constant_form(penalty)
    .unwrap();
    let assembled = problem.assemble(u, 1.0, 1.0, true).unwrap();
    let values = assembled.tangent.unwrap();
    let tangent = entries(problem.matrix(&values).unwrap());
    let mut capture = Capture::default();
    problem.growth_predictor(1.0, &mut capture).unwrap().unwrap();
    let fields = problem
        .cell_fields(u, 1.0)
        .unwrap()
        .iter()
        .map(|f| [f.volume, f.deformed_volume, f.cauchy_stress[0], f.jacobian])
        .collect();
    let probes = PROBES
        .iter()
        .map(|&x| {
            problem.probe(u, 1.0, x).unwrap().map(|p| {
                [
                    p.displacement[0],
                    p.displacement[1],
                    p.displacement[2],
                    p.cauchy_stress[0][1],
                    p.theta,
                ]
            })
        })
        .collect();
    let l2 = problem.l2_error_squared(u, &|x| [0.1 * x[0], 0.0, 0.0]).unwrap();
    Outcome {
        residual: assembled.residual,
        tangent,
        predictor_rhs: capture.rhs,
        predictor_matrix: capture.entries,
        fields,
        probes,
        l2,
        cells: problem.cells().len(),
    }
}

/// Σ of the parts' entries, position by position of the serial matrix (an entry outside it
/// fails the test).
fn summed_like(serial: &[(usize, usize, f64)], parts: &[&[(usize, usize, f64)]]) -> Vec<f64> {
    let index: std::collections::HashMap<(usize, usize), usize> =
        serial.iter().enumerate().map(|(p, &(i, j, _))| ((i, j), p)).collect();
    let mut sum = vec![0.0; serial.len()];
    for part in parts {
        for &(i, j, v) in *part {
            sum[*index
                .get(&(i, j))
                .unwrap_or_else(|| panic!("({i}, {j}) is not in the serial tangent"))] += v;
        }
    }
    sum
}

/// Relative round-off bound for sums of the same terms in another order: a few hundred
/// terms per entry at most, each with error ε, so 1e-12 of the largest entry is ample
/// (and far below any wrong or missing term, which is O(1) relative).
const ROUND_OFF: f64 = 1e-12;

fn assert_close(what: &str, a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
    let worst = a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(
        worst <= ROUND_OFF * scale,
        "{what}: differs by {worst:e} (scale {scale:e})"
    );
}

#[test]
fn slab_parts_sum_to_the_serial_problem() {
    for degree in [1, 2] {
        let n = 5;
        let grid = Grid::new([0.0; 3], [1.25; 3], [n; 3]).unwrap();
        let space = LagrangeSpace::new(grid.clone(), degree).unwrap();
        let ball = DiscreteLevelSet::interpolate(space.clone(), &Sphere::new([0.0; 3], 1.0).unwrap());
        let options = RuleOptions {
            geometry_degree: degree,
            interior_order: degree + 1,
            surface: false,
        };
        let saye = Saye::new(degree + 2).unwrap();
        let rules = CellRules::build(&grid, &ball, &saye, options).unwrap();
        let symmetry = ["x_min", "y_min", "z_min"];
        let dofs = DofMap::new(&space, &rules, &symmetry).unwrap();
        let material = GrowthMaterial::new(
            NeoHookean::new(10.0, 1.0).unwrap(),
            PrescribedGrowth::new(|x: [f64; 3], t: f64| {
                1.0 + 0.3 * t * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
            }),
            EnergyConvention::PerIntermediateVolume,
        );
        let penalty = GhostPenalty::new(&space, &dofs, &rules, 0.1, 1.0).unwrap();
        // A smooth, non-trivial displacement.
        let mut u = vec![0.0; dofs.n_dofs()];
        for (rank, &node) in dofs.active_nodes().iter().enumerate() {
            let x = space.node_coords(node);
            let v = [
                0.1 * x[0] + 0.02 * x[1] * x[2],
                0.08 * x[1] - 0.03 * x[0] * x[0],
                0.12 * x[2],
            ];
            for (k, vk) in v.iter().enumerate() {
                if !dofs.is_constrained(3 * rank + k) {
                    u[3 * rank + k] = *vk;
                }
            }
        }
        let serial = evaluate(&space, &rules, &dofs, &material, &penalty, None, &u);
        for size in [2, 3] {
            let shared = Arc::new((Mutex::new(Vec::new()), Barrier::new(size)));
            let parts: Vec<Outcome> = std::thread::scope(|scope| {
                let handles: Vec<_> = (0..size)
                    .map(|rank| {
                        let comm = ThreadCommunicator {
                            rank,
                            size,
                            shared: shared.clone(),
                        };
                        let (space, ball, saye, dofs, material, u, grid) =
                            (&space, &ball, &saye, &dofs, &material, &u, &grid);
                        // The classification, known to every process.
                        let kinds = rules.kinds();
                        scope.spawn(move || {
                            let partition = SlabPartition::balanced(grid, kinds, rank, size).unwrap();
                            let own = CellRules::build_in(grid, ball, saye, options, Some(partition.cells())).unwrap();
                            let penalty = GhostPenalty::new(space, dofs, &own, 0.1, 1.0)
                                .unwrap()
                                .restricted_to(&partition);
                            evaluate(space, &own, dofs, material, &penalty, Some((&partition, &comm)), u)
                        })
                    })
                    .collect();
                handles.into_iter().map(|h| h.join().unwrap()).collect()
            });
            let what = |s: &str| format!("Q{degree}, {size} processes: {s}");
            assert_eq!(
                parts.iter().map(|p| p.cells).sum::<usize>(),
                serial.cells,
                "{}",
                what("every active cell in one part")
            );
            assert!(
                parts.iter().all(|p| p.cells < serial.cells),
                "{}",
                what("no part holds all")
            );
            for p in &parts {
                // The sums are the same on every process, bit for bit.
                assert_eq!(p.residual, parts[0].residual, "{}", what("residual on every process"));
                assert_eq!(p.probes, parts[0].probes, "{}", what("probes on every process"));
            }
            let p0 = &parts[0];
            assert_close(&what("residual"), &serial.residual, &p0.residual);
            assert_close(&what("predictor rhs"), &serial.predictor_rhs, &p0.predictor_rhs);
            let tangent_parts: Vec<&[(usize, usize, f64)]> = parts.iter().map(|p| p.tangent.as_slice()).collect();
            let serial_values: Vec<f64> = serial.tangent.iter().map(|e| e.2).collect();
            assert_close(
                &what("tangent"),
                &serial_values,
                &summed_like(&serial.tangent, &tangent_parts),
            );
            let predictor_parts: Vec<&[(usize, usize, f64)]> =
                parts.iter().map(|p| p.predictor_matrix.as_slice()).collect();
            let serial_predictor: Vec<f64> = serial.predictor_matrix.iter().map(|e| e.2).collect();
            assert_close(
                &what("predictor matrix"),
                &serial_predictor,
                &summed_like(&serial.predictor_matrix, &predictor_parts),
            );
            let flat = |f: &[[f64; 4]]| f.iter().flatten().copied().collect::<Vec<f64>>();
            assert_close(&what("cell fields"), &flat(&serial.fields), &flat(&p0.fields));
            for (a, b) in serial.probes.iter().zip(&p0.probes) {
                let (a, b) = (a.expect("probe inside"), b.expect("probe found by one process"));
                assert_close(&what("probe"), &a, &b);
            }
            assert_close(&what("L² error"), &[serial.l2.0, serial.l2.1], &[p0.l2.0, p0.l2.1]);
        }
    }
}

/// A material failure in one process's cells fails the assembly on every process, each
/// able to ask for a smaller step, so that all take the same path through Newton.
#[test]
fn a_failure_on_one_process_fails_all() {
    let n = 4;
    let grid = Grid::new([0.0; 3], [1.25; 3], [n; 3]).unwrap();
    let space = LagrangeSpace::new(grid.clone(), 1).unwrap();
    let ball = DiscreteLevelSet::interpolate(space.clone(), &Sphere::new([0.0; 3], 1.0).unwrap());
    let options = RuleOptions {
        geometry_degree: 1,
        interior_order: 2,
        surface: false,
    };
    let saye = Saye::new(3).unwrap();
    let rules = CellRules::build(&grid, &ball, &saye, options).unwrap();
    let dofs = DofMap::new(&space, &rules, &[]).unwrap();
    let material = GrowthMaterial::new(
        NeoHookean::new(10.0, 1.0).unwrap(),
        PrescribedGrowth::new(|_: [f64; 3], _: f64| 1.0),
        EnergyConvention::PerReferenceVolume,
    );
    // Nodes above z = 0.9 pushed down past their neighbours: inverted cells in the top layers
    // only.
    let mut u = vec![0.0; dofs.n_dofs()];
    for (rank, &node) in dofs.active_nodes().iter().enumerate() {
        if space.node_coords(node)[2] > 0.9 {
            u[3 * rank + 2] = -0.8;
        }
    }
    let shared = Arc::new((Mutex::new(Vec::new()), Barrier::new(2)));
    let errors: Vec<SolverError> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..2)
            .map(|rank| {
                let comm = ThreadCommunicator {
                    rank,
                    size: 2,
                    shared: shared.clone(),
                };
                let (space, ball, saye, dofs, material, u, grid, kinds) =
                    (&space, &ball, &saye, &dofs, &material, &u, &grid, rules.kinds());
                scope.spawn(move || {
                    let partition = SlabPartition::balanced(grid, kinds, rank, 2).unwrap();
                    let own = CellRules::build_in(grid, ball, saye, options, Some(partition.cells())).unwrap();
                    let problem = Problem::new_partitioned(space, &own, dofs, material, &partition, &comm).unwrap();
                    problem.assemble(u, 1.0, 1.0, true).unwrap_err()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert!(
        matches!(errors[0], SolverError::OtherProcess { smaller_step: true }),
        "{:?}",
        errors[0]
    );
    assert!(matches!(errors[1], SolverError::Material { .. }), "{:?}", errors[1]);
    assert!(errors.iter().all(|e| e.calls_for_smaller_step()));
}
