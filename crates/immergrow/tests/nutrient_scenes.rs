//! Scenes with `[nutrient]`: the field alone under prescribed growth against the ball's
//! profile, nutrient-driven growth without uptake (c ≡ c∞: the free ball's scalar
//! implicit-Euler sequence), growth where the nutrient reaches, a resumed run equal to the
//! uninterrupted one, and the keys' errors.

use immergrow::runner::{resume, run};
use immergrow::scene::Scene;
use std::path::PathBuf;

fn out_dir(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("immergrow-nutrient-{name}-{}", std::process::id()))
}

/// The eighth ball R = 1 on 6³ Q1 cells with the scene's `[growth]`, `[nutrient]` and the
/// rest of `extra`.
fn ball(growth: &str, nutrient: &str, extra: &str) -> Scene {
    let text = format!(
        r#"
[mesh]
cells = [6, 6, 6]
[geometry]
shape = "sphere"
radius = 1.0
[growth]
{growth}
[nutrient]
{nutrient}
[boundary]
symmetry = ["x_min", "y_min", "z_min"]
[output]
vtk = false
probes = [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.3, 0.4, 0.5]]
{extra}
"#
    );
    Scene::from_toml_str(&text, "nutrient.toml").unwrap()
}

/// c(r) = R sinh(αr)/(r sinh(αR)) for c∞ = 1.
fn profile(r: f64, alpha: f64) -> f64 {
    if r < 1e-12 {
        return alpha / alpha.sinh();
    }
    (alpha * r).sinh() / (r * alpha.sinh())
}

/// Prescribed growth ϑ = 1 (no deformation): every step solves the field on the reference
/// body, whose probes follow the closed form to the discretisation error of 6³ Q1 cells.
#[test]
fn the_field_alone_follows_the_ball_profile() {
    let scene = ball(
        "theta = \"1\"",
        "diffusivity = 1.0\nuptake = \"linear\"\nrate = 9.0\nsurface_value = 1.0\nnecrotic_threshold = 0.5",
        "[solver]\nload_steps = 2",
    );
    let dir = out_dir("alone");
    let summary = run(&scene, &dir, &mut |_| {}).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(summary.steps.len(), 2);
    for step in &summary.steps {
        let n = step.nutrient.as_ref().expect("the nutrient per step");
        // Prescribed growth does not read c: one mechanics solve per step.
        assert_eq!(n.staggered_iterations, 1);
        // One linear solve per step, after it (the mechanics does not read c).
        assert_eq!(n.newton_iterations, [1], "{n:?}");
        // c(0) = 3/sinh 3 = 0.2999 < 0.5 < c(R) = 1: a necrotic core of radius r₀ with
        // c(r₀) = 0.5, r₀ ≈ 0.597: volume π r₀³/6 ≈ 0.111 (an eighth), to the mesh's error.
        assert!(n.min > 0.25 && n.min < 0.35 && (n.max - 1.0).abs() < 0.05, "{n:?}");
        assert!((n.necrotic_volume - 0.111).abs() < 0.02, "{}", n.necrotic_volume);
        for (probe, x) in step
            .probes
            .as_ref()
            .unwrap()
            .iter()
            .zip([[0.0f64; 3], [0.5, 0.0, 0.0], [0.3, 0.4, 0.5]])
        {
            let r: f64 = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
            let c = probe.unwrap().concentration.unwrap();
            // h = 1/6 against the layer 1/α = 1/3: a few per cent (docs/benchmarks.md).
            assert!(
                (c - profile(r, 3.0)).abs() < 0.03,
                "r = {r}: {c} against {}",
                profile(r, 3.0)
            );
        }
    }
}

/// The eighth ball under nutrient-driven growth without uptake (c ≡ c∞ = 2), k₀ = 0.5,
/// ϑ_max = 2, γ = 1, c_crit = 0.2, over (0, 2] in `STEPS` steps, with `extra` tables.
fn without_uptake(extra: &str, name: &str) -> immergrow::runner::Summary {
    let scene = ball(
        "law = \"nutrient_driven\"\nk0 = 0.5\ntheta_max = 2.0\ngamma = 1.0\nc_crit = 0.2",
        "diffusivity = 1.0\nrate = 0.0\nsurface_value = 2.0",
        &format!("[time]\nend = 2.0\nsteps = {STEPS}\n{extra}"),
    );
    let dir = out_dir(name);
    let summary = run(&scene, &dir, &mut |_| {}).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    summary
}

const STEPS: usize = 4;

/// The scalar implicit-Euler sequence of ϑ̇ = k(ϑ)(1 − c_crit), k(ϑ) = 0.5 (2 − ϑ):
/// ϑ = ϑ_n + dt 0.5 (2 − ϑ) 0.8  ⇒  ϑ (1 + 0.4 dt) = ϑ_n + 0.8 dt.
fn scalar_sequence() -> Vec<f64> {
    let dt = 2.0 / STEPS as f64;
    let mut theta = 1.0;
    (0..STEPS)
        .map(|_| {
            theta = (theta + 0.8 * dt) / (1.0 + 0.4 * dt);
            theta
        })
        .collect()
}

/// Without uptake c ≡ c∞ (a constant is in the space), so ϑ̇ = k(ϑ)(1 − c_crit) at every
/// point: stress-free homogeneous growth, the scalar implicit-Euler sequence, to Newton's
/// tolerance; the staggered update changes nothing after the first.
#[test]
fn without_uptake_the_ball_grows_by_the_scalar_sequence() {
    let summary = without_uptake("", "uniform");
    assert_eq!(summary.steps.len(), STEPS);
    for (step, theta) in summary.steps.iter().zip(scalar_sequence()) {
        let [lo, _, hi] = step.theta.unwrap();
        assert!(
            (lo - theta).abs() < 1e-10 && (hi - theta).abs() < 1e-10,
            "{lo} {hi} against {theta}"
        );
        let n = step.nutrient.as_ref().unwrap();
        assert!((n.min - 2.0).abs() < 1e-10 && (n.max - 2.0).abs() < 1e-10, "{n:?}");
        assert_eq!(n.staggered_iterations, 1, "{n:?}");
        assert_eq!(n.necrotic_volume, 0.0);
    }
}

/// The same free growth in two stages: the second stage's body is the mapped one and its
/// nutrient is solved on it; without uptake c ≡ c∞ on every body, so ϑ stays on the scalar
/// sequence across the mapping (the stage's growth transfer carries the uniform field
/// exactly).
#[test]
fn without_uptake_two_stages_stay_on_the_scalar_sequence() {
    let summary = without_uptake("[stages]\ncount = 2", "stages");
    assert_eq!(summary.steps.len(), STEPS);
    assert_eq!(summary.steps.last().unwrap().stage, 2);
    for (step, theta) in summary.steps.iter().zip(scalar_sequence()) {
        let [lo, _, hi] = step.theta.unwrap();
        // The transfer's least-squares fit reproduces a uniform field to round-off; Newton's
        // tolerance bounds the rest.
        assert!(
            (lo - theta).abs() < 1e-9 && (hi - theta).abs() < 1e-9,
            "stage {}: {lo} {hi} against {theta}",
            step.stage
        );
        let n = step.nutrient.as_ref().unwrap();
        assert!((n.min - 2.0).abs() < 1e-10 && (n.max - 2.0).abs() < 1e-10, "{n:?}");
    }
}

/// With uptake the nutrient falls toward the centre, and growth stops where it is short:
/// a necrotic core and a quiescent layer that do not grow, a proliferating rim that does;
/// iterating the coupling takes more than one mechanics solve per step (the body's growth
/// changes c) and ends below the tolerance.
#[test]
fn growth_follows_the_nutrient() {
    let scene = ball(
        "law = \"nutrient_driven\"\nk0 = 0.5\ntheta_max = 2.0\nc_crit = 0.3",
        "diffusivity = 1.0\nuptake = \"michaelis_menten\"\nmax_rate = 20.0\nhalf_saturation = 0.5\nsurface_value = 1.0\n\
         necrotic_threshold = 0.2\ntolerance = 1e-8",
        "[time]\nend = 0.5\nsteps = 2",
    );
    let dir = out_dir("driven");
    let summary = run(&scene, &dir, &mut |_| {}).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    let last = summary.steps.last().unwrap();
    let probes: Vec<_> = last.probes.as_ref().unwrap().iter().map(|p| p.unwrap()).collect();
    let n = last.nutrient.as_ref().unwrap();
    assert!(n.min < 0.2, "a necrotic core: {n:?}");
    assert!(n.necrotic_volume > 0.0);
    // The centre is necrotic and r = 0.5 quiescent (c/c∞ < c_crit): no growth at any point
    // of their cells, ϑ = 1 exactly; the outer probe (c/c∞ > c_crit) grows.
    assert!(probes[0].concentration.unwrap() < 0.2);
    assert!(probes[1].concentration.unwrap() < 0.3);
    assert!(probes[2].concentration.unwrap() > 0.3);
    assert_eq!((probes[0].theta, probes[1].theta), (1.0, 1.0), "{probes:?}");
    assert!(probes[2].theta > 1.0, "{probes:?}");
    for step in &summary.steps {
        let n = step.nutrient.as_ref().unwrap();
        assert!(n.staggered_iterations >= 2, "{n:?}");
        assert!(*n.coupling_changes.last().unwrap() <= 1e-8, "{n:?}");
    }
}

fn copy_dir(from: &std::path::Path, to: &std::path::Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
    }
}

/// A run killed after its second step and resumed ends as the uninterrupted one, bit for
/// bit: the field is solved again at the checkpoint's configuration, as the uninterrupted
/// run solved it there.
#[test]
fn a_resumed_coupled_run_ends_as_the_uninterrupted_one() {
    for iterate in ["true", "false"] {
        let scene = ball(
            "law = \"nutrient_driven\"\nk0 = 0.5\ntheta_max = 2.0\nc_crit = 0.3",
            &format!("diffusivity = 1.0\nrate = 4.0\nsurface_value = 1.0\niterate = {iterate}"),
            "[time]\nend = 0.6\nsteps = 4",
        );
        let (full, part) = (out_dir(&format!("full-{iterate}")), out_dir(&format!("part-{iterate}")));
        let mut seen = 0;
        // At the third step's event the checkpoint on disk is the second step's.
        let uninterrupted = run(&scene, &full, &mut |event| {
            if let immergrow::runner::RunEvent::Step { .. } = event {
                seen += 1;
                if seen == 3 {
                    copy_dir(&full, &part);
                }
            }
        })
        .unwrap();
        let resumed = resume(&scene, &part, &mut |_| {}).unwrap();
        std::fs::remove_dir_all(&full).ok();
        std::fs::remove_dir_all(&part).ok();
        assert_eq!(resumed.steps.len(), uninterrupted.steps.len());
        for (a, b) in resumed.steps.iter().zip(&uninterrupted.steps) {
            assert_eq!(a.residuals, b.residuals, "iterate = {iterate}");
            assert_eq!(a.theta, b.theta);
            let range = |s: &immergrow::runner::StepSummary| s.nutrient.as_ref().map(|n| (n.min, n.max));
            assert_eq!(range(a), range(b));
        }
    }
}

/// Keys that do not apply, missing keys and values out of range name the key.
#[test]
fn nutrient_keys_are_checked() {
    let cases: [(&str, &str); 7] = [
        (
            "[growth]\nlaw = \"nutrient_driven\"\nk0 = 1.0\ntheta_max = 2.0\n[time]\nend = 1.0\nsteps = 1",
            "growth.law",
        ),
        (
            "[nutrient]\ndiffusivity = 1.0\nuptake = \"michaelis_menten\"\nrate = 1.0\nsurface_value = 1.0",
            "nutrient.rate",
        ),
        ("[nutrient]\ndiffusivity = 1.0\nrate = 1.0", "nutrient.surface_value"),
        (
            "[nutrient]\ndiffusivity = -1.0\nrate = 1.0\nsurface_value = 1.0",
            "nutrient.diffusivity",
        ),
        (
            "[nutrient]\ndiffusivity = 1.0\nrate = 1.0\nexchange = 2.0\nfar_value = 1.0\npenalty = 10.0",
            "nutrient.penalty",
        ),
        (
            "[nutrient]\ndiffusivity = 1.0\nrate = 1.0\nsurface_value = 1.0\n[growth]\nlaw = \"nutrient_driven\"\n\
             k0 = 1.0\ntheta_max = 2.0\nc_crit = 1.5\n[time]\nend = 1.0\nsteps = 1",
            "growth.c_crit",
        ),
        (
            "[nutrient]\ndiffusivity = 1.0\nrate = 1.0\nsurface_value = 1.0\niterate = false\ntolerance = 1e-3",
            "nutrient.tolerance",
        ),
    ];
    for (text, key) in cases {
        let err = Scene::from_toml_str(text, "bad.toml").unwrap_err();
        assert_eq!(err.key, key, "{text}: {err}");
    }
}
