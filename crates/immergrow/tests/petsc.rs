//! PETSc behind `[solver] linear = "petsc"` (feature `petsc`): the same probes as faer's
//! direct solver, on one rank in-process and on two ranks under `mpirun`, Q1 and Q2.
#![cfg(feature = "petsc")]

use immergrow::runner::run;
use immergrow::scene::Scene;
use std::path::Path;
use std::process::Command;

fn scene_text(degree: usize, linear: &str, dir: &Path) -> String {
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
vtk = false
probes = [[1.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.0, 0.0, 1.0]]
"#,
        q = degree + 2,
        dir = dir.display()
    )
}

fn probes(summary_path: &Path) -> Vec<[f64; 3]> {
    let text = std::fs::read_to_string(summary_path).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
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
            let scene = Scene::from_toml_str(&scene_text(degree, linear, &dir), "test scene").unwrap();
            run(&scene, &dir, &mut |_| {}).unwrap();
            probes(&dir.join("summary.json"))
        };
        let direct = run_in_process("auto");
        let one_rank = run_in_process("petsc");
        let d1 = max_difference(&direct, &one_rank);
        assert!(d1 < PROBE_TOLERANCE, "Q{degree}, 1 rank: probes differ by {d1:e}");
        // Two ranks: the program under mpirun.
        let dir = base.join(format!("q{degree}-mpi"));
        std::fs::create_dir_all(&dir).unwrap();
        let scene_path = dir.join("scene.toml");
        std::fs::write(&scene_path, scene_text(degree, "petsc", &dir)).unwrap();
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
        let d2 = max_difference(&direct, &two_ranks);
        eprintln!("Q{degree}: 1 rank {d1:e}, 2 ranks {d2:e}");
        assert!(d2 < PROBE_TOLERANCE, "Q{degree}, 2 ranks: probes differ by {d2:e}");
    }
    std::fs::remove_dir_all(&base).ok();
}
