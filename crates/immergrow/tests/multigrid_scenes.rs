//! `[solver] linear = "multigrid"`: the growing sphere to the same probes as the direct
//! solver (to Newton's tolerance), and the scenes it does not apply to.

use immergrow::runner::run;
use immergrow::scene::Scene;

fn sphere(linear: &str, extra: &str) -> String {
    format!(
        r#"
[mesh]
max = [1.25, 1.25, 1.25]
cells = [16, 16, 16]
{extra}
[geometry]
shape = "sphere"
radius = 1.0
[boundary]
symmetry = ["x_min", "y_min", "z_min"]
[solver]
linear = "{linear}"
load_steps = 2
[output]
vtk = false
probes = [[1.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.0, 0.0, 1.0]]
"#
    )
}

#[test]
fn multigrid_reaches_the_direct_solvers_probes() {
    let mut probes = Vec::new();
    for linear in ["auto", "multigrid"] {
        let scene = Scene::from_toml_str(&sphere(linear, ""), "mg.toml").unwrap();
        let dir = std::env::temp_dir().join(format!("immergrow-mg-{linear}-{}", std::process::id()));
        let summary = run(&scene, &dir, &mut |_| {}).unwrap();
        std::fs::remove_dir_all(&dir).ok();
        assert!(summary.linear_solver.contains(linear), "{}", summary.linear_solver);
        probes.push(summary.probes.iter().map(|p| p.displacement).collect::<Vec<_>>());
    }
    // Both stop at ‖R‖ ≤ 1e-10 S: the states agree to that over the stiffness.
    for (a, b) in probes[0].iter().zip(&probes[1]) {
        let (a, b) = (a.expect("probe in the body"), b.expect("probe in the body"));
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-8, "{a:?} against {b:?}");
        }
    }
}

#[test]
fn multigrid_needs_q1_or_q2_and_a_symmetric_tangent() {
    let q3 = Scene::from_toml_str(&sphere("multigrid", "degree = 3"), "mg.toml").unwrap_err();
    assert_eq!(q3.key, "solver.linear", "{q3}");
    assert!(Scene::from_toml_str(&sphere("multigrid", "degree = 2"), "mg.toml").is_ok());
    let nitsche = sphere("multigrid", "").replace(
        "[solver]",
        "[boundary.surface]\nmethod = \"nitsche\"\ndisplacement = [\"0\", \"0\", \"0\"]\n[solver]",
    );
    let err = Scene::from_toml_str(&nitsche, "mg.toml").unwrap_err();
    assert_eq!(err.key, "solver.linear", "{err}");
}
