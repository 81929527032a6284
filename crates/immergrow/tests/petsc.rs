//! PETSc behind `[solver] linear = "petsc"` (feature `petsc`): the same probes as faer's
//! direct solver, on one rank in-process and on two ranks under `mpirun` (distributed
//! assembly: each rank its own slab of cells), Q1 and Q2.
#![cfg(feature = "petsc")]

use immergrow::runner::run;
use immergrow::scene::Scene;
use std::path::Path;
use std::process::Command;

fn scene_text(degree: usize, linear: &str, dir: &Path, vtk: bool) -> String {
    format!(
        r#"
[mesh]
cells = [6, 6, 6]
degree = {degree}
dilatation = "projected"
[geometry]
shape = "sphere"
radius = 1.0
[quadrature]
order = {q}
[material]
lambda = 10.0
mu = 1.0
energy = "intermediate"
[growth]
theta = "1 + 0.3*r"
[boundary]
symmetry = ["x_min", "y_min", "z_min"]
[solver]
load_steps = 1
linear = "{linear}"
[output]
dir = "{dir}"
vtk = {vtk}
probes = [[1.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.0, 0.0, 1.0]]
"#,
        q = degree + 2,
        dir = dir.display()
    )
}

fn summary(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn probes(summary_path: &Path) -> Vec<[f64; 3]> {
    let json = summary(summary_path);
    json["probes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let d = p["displacement"].as_array().unwrap();
            [0, 1, 2].map(|i| d[i].as_f64().unwrap())
        })
        .collect()
}

fn max_difference(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .flat_map(|(p, q)| (0..3).map(move |i| (p[i] - q[i]).abs()))
        .fold(0.0, f64::max)
}

/// Newton stops at ‖R‖ ≤ 1e-10 ‖R₀‖ with either solver, from the same start, so the two
/// solutions differ by about κ(K) · 1e-10 · |u|: 1e-8 on |u| ≈ 0.2 leaves a margin of
/// κ ≲ 1e3 relative; measured: 5e-13.
const PROBE_TOLERANCE: f64 = 1e-8;

#[test]
fn petsc_reproduces_the_direct_solver_on_one_and_two_ranks() {
    let base = std::env::temp_dir().join(format!("immergrow-petsc-test-{}", std::process::id()));
    for degree in [1, 2] {
        let run_in_process = |linear: &str| {
            let dir = base.join(format!("q{degree}-{linear}"));
            let scene = Scene::from_toml_str(&scene_text(degree, linear, &dir, false), "test scene").unwrap();
            run(&scene, &dir, &mut |_| {}).unwrap();
            probes(&dir.join("summary.json"))
        };
        let direct = run_in_process("auto");
        let one_rank = run_in_process("petsc");
        // The probe (1, 0, 0) lies on the symmetry planes y = 0 and z = 0: its u_y and u_z
        // are exactly zero when the constrained dofs are, also after inexact Krylov solves.
        assert_eq!(
            (one_rank[0][1], one_rank[0][2]),
            (0.0, 0.0),
            "Q{degree}, 1 rank: constrained dofs drifted"
        );
        let d1 = max_difference(&direct, &one_rank);
        assert!(d1 < PROBE_TOLERANCE, "Q{degree}, 1 rank: probes differ by {d1:e}");
        // Two ranks: the program under mpirun.
        let dir = base.join(format!("q{degree}-mpi"));
        std::fs::create_dir_all(&dir).unwrap();
        let scene_path = dir.join("scene.toml");
        std::fs::write(&scene_path, scene_text(degree, "petsc", &dir, true)).unwrap();
        // This process started MPI as a singleton (PETSc on one rank, above), which left
        // Open MPI's variables in its environment: the child mpirun must not inherit them.
        let mut mpirun = Command::new("mpirun");
        for (key, _) in std::env::vars() {
            if ["OMPI_", "PMIX_", "OPAL_", "ORTE_"].iter().any(|p| key.starts_with(p)) {
                mpirun.env_remove(key);
            }
        }
        let output = mpirun
            .args(["--allow-run-as-root", "--oversubscribe", "-np", "2"])
            .arg(env!("CARGO_BIN_EXE_immergrow"))
            .arg("run")
            .arg(&scene_path)
            .output()
            .expect("mpirun (openmpi-bin) is installed");
        assert!(
            output.status.success(),
            "mpirun failed: {}\n{}",
            String::from_utf8_lossy(&output.stdout),
            String::from_utf8_lossy(&output.stderr)
        );
        let two_ranks = probes(&dir.join("summary.json"));
        assert_eq!(
            (two_ranks[0][1], two_ranks[0][2]),
            (0.0, 0.0),
            "Q{degree}, 2 ranks: constrained dofs drifted"
        );
        let d2 = max_difference(&direct, &two_ranks);
        eprintln!("Q{degree}: 1 rank {d1:e}, 2 ranks {d2:e}");
        assert!(d2 < PROBE_TOLERANCE, "Q{degree}, 2 ranks: probes differ by {d2:e}");
        // Distributed assembly: the summary's sums over the ranks match the serial run's
        // (volumes to round-off; the L² error to the solver tolerance, as the probes), and
        // every rank wrote its piece of the quadrature points.
        let (serial, mpi) = (
            summary(&base.join(format!("q{degree}-auto")).join("summary.json")),
            summary(&dir.join("summary.json")),
        );
        assert_eq!(mpi["processes"], 2);
        assert_eq!(mpi["dofs"], serial["dofs"]);
        assert_eq!(mpi["cells"], serial["cells"]);
        assert_eq!(mpi["stabilization"], serial["stabilization"]);
        let value = |j: &serde_json::Value, a: &str, b: &str| j[a][b].as_f64().unwrap();
        let volume = (
            value(&serial, "volume", "reference"),
            value(&mpi, "volume", "reference"),
        );
        assert!(
            (volume.0 - volume.1).abs() <= 1e-13 * volume.0,
            "reference volume {volume:?}"
        );
        let l2 = (
            value(&serial, "errors", "l2_displacement"),
            value(&mpi, "errors", "l2_displacement"),
        );
        assert!((l2.0 - l2.1).abs() <= PROBE_TOLERANCE, "L² error {l2:?}");
        for file in [
            "cells_0001.vtu",
            "quadrature_points_0.vtp",
            "quadrature_points_1.vtp",
            "steps.pvd",
        ] {
            assert!(dir.join(file).is_file(), "Q{degree}, 2 ranks: {file} missing");
        }
    }
    std::fs::remove_dir_all(&base).ok();
}
