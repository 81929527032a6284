//! The scene runner on the growing-sphere benchmark: convergence rates of the L² error
//! against the radial reference, the summary file and probes.

use immergrow::runner::run;
use immergrow::scene::Scene;

fn scene(n: usize, degree: usize, vtk: bool) -> Scene {
    scene_with(n, degree, vtk, "pointwise", 10.0)
}

fn scene_with(n: usize, degree: usize, vtk: bool, dilatation: &str, lambda: f64) -> Scene {
    let text = format!(
        r#"
[mesh]
min = [0.0, 0.0, 0.0]
max = [1.25, 1.25, 1.25]
cells = [{n}, {n}, {n}]
degree = {degree}
dilatation = "{dilatation}"
[material]
lambda = {lambda:?}
mu = 1.0
[geometry]
shape = "sphere"
radius = 1.0
[quadrature]
method = "saye"
order = {q}
[growth]
theta = "1 + 0.3*r"
[boundary]
symmetry = ["x_min", "y_min", "z_min"]
[solver]
load_steps = 2
[output]
vtk = {vtk}
probes = [[0.5, 0.0, 0.0], [1.2, 1.2, 1.2], [1.0, 0.0, 0.0]]
"#,
        q = degree + 2
    );
    Scene::from_toml_str(&text, "test scene").unwrap()
}

fn l2(n: usize, degree: usize) -> f64 {
    let dir = std::env::temp_dir().join(format!("immergrow-runner-test-{n}-{degree}-{}", std::process::id()));
    let summary = run(&scene(n, degree, false), &dir, &mut |_| {}).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    summary.errors.expect("the reference applies").l2_displacement
}

#[test]
fn l2_error_converges_at_the_optimal_rates_with_the_nodal_level_set() {
    // Theory: O(h^{p+1}) for Q_p with the nodal level set (geometry error O(h^{p+1})).
    // Measured (examples/sphere_convergence): Q1 1.97 (4 → 8), Q2 3.3; asserted with 0.2–0.3
    // below, for pre-asymptotic wobble.
    let q1 = (l2(4, 1) / l2(8, 1)).log2();
    assert!(q1 > 1.8, "Q1 rate {q1}");
    let q2 = (l2(4, 2) / l2(8, 2)).log2();
    assert!(q2 > 2.7, "Q2 rate {q2}");
}

#[test]
fn q3_converges_at_rate_four() {
    // Theory: O(h⁴) for Q3 with the nodal level set. Measured (release, this scene): 3.0e-5
    // (n = 4), 5.3e-6 (n = 6), 1.8e-6 (n = 8), rates 4.28 (4 → 6) and 3.84 (6 → 8); asserted
    // 0.3 below 4 for pre-asymptotic wobble, well above Q2's 3.
    let rate = (l2(4, 3) / l2(6, 3)).ln() / 1.5f64.ln();
    assert!(rate > 3.7, "Q3 rate {rate}");
}

fn relative_l2(n: usize, degree: usize, dilatation: &str, lambda: f64) -> f64 {
    let dir = std::env::temp_dir().join(format!(
        "immergrow-runner-dilatation-{n}-{degree}-{dilatation}-{lambda}-{}",
        std::process::id()
    ));
    let summary = run(&scene_with(n, degree, false, dilatation, lambda), &dir, &mut |_| {}).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    summary.errors.expect("the reference applies").l2_relative
}

#[test]
fn projected_dilatation_converges_optimally_and_does_not_lock() {
    // Theory: the projected element keeps the O(h^{p+1}) L² rate, and its error constant does
    // not grow with λ/μ (the pointwise element's grows like λ/μ: it locks). Measured here
    // (energy per reference volume): rates 1.94 (Q1) and 3.40 (Q2) from n = 4 to 8; relative
    // errors at λ/μ = 1000 are 1.10 (Q1, n = 8) and 1.10 (Q2, n = 4) times those at λ/μ = 10,
    // and the pointwise Q1 error at λ/μ = 1000 is 41 times the projected one.
    let q1 = (relative_l2(4, 1, "projected", 10.0) / relative_l2(8, 1, "projected", 10.0)).log2();
    assert!(q1 > 1.8, "projected Q1 rate {q1}");
    let q2_coarse = relative_l2(4, 2, "projected", 10.0);
    let q2 = (q2_coarse / relative_l2(8, 2, "projected", 10.0)).log2();
    assert!(q2 > 2.7, "projected Q2 rate {q2}");
    for (degree, n, at_10) in [(1, 8, relative_l2(8, 1, "projected", 10.0)), (2, 4, q2_coarse)] {
        let at_1000 = relative_l2(n, degree, "projected", 1000.0);
        eprintln!("Q{degree} n = {n}: projected relative error {at_10:e} (λ/μ = 10), {at_1000:e} (1000)");
        assert!(
            at_1000 < 2.0 * at_10,
            "Q{degree} n = {n}: relative error {at_1000:e} at λ/μ = 1000 against {at_10:e} at 10"
        );
    }
    // Q3/P2 (n = 4): as free of locking; the pointwise Q3 element is not.
    let (q3_10, q3_1000) = (
        relative_l2(4, 3, "projected", 10.0),
        relative_l2(4, 3, "projected", 1000.0),
    );
    let q3_locked = relative_l2(4, 3, "pointwise", 1000.0);
    eprintln!("Q3 n = 4: projected {q3_10:e} (λ/μ = 10), {q3_1000:e} (1000); pointwise {q3_locked:e} (1000)");
    assert!(
        q3_1000 < 2.0 * q3_10,
        "Q3 projected: {q3_1000:e} at λ/μ = 1000 against {q3_10:e} at 10"
    );
    assert!(
        q3_locked > 3.0 * q3_1000,
        "Q3 at λ/μ = 1000: pointwise {q3_locked:e}, projected {q3_1000:e}"
    );
    // The pointwise element on the same Q1 grid locks: its error at λ/μ = 1000 exceeds the
    // projected one by more than a factor of 10.
    let locked = relative_l2(8, 1, "pointwise", 1000.0);
    let free = relative_l2(8, 1, "projected", 1000.0);
    eprintln!("rates Q1 {q1:.2}, Q2 {q2:.2}; Q1 n = 8 at λ/μ = 1000: pointwise {locked:e}, projected {free:e}");
    assert!(locked > 10.0 * free, "pointwise {locked:e} against projected {free:e}");
}

#[test]
fn summary_and_vtk_files_are_written_and_outside_probes_reported() {
    let dir = std::env::temp_dir().join(format!("immergrow-runner-files-{}", std::process::id()));
    let summary = run(&scene(4, 1, true), &dir, &mut |_| {}).unwrap();
    // The set-up phase holds every stage's set-up (rules, dofs, stabilisation, pattern), and
    // the phases fit in the total.
    let t = &summary.timings;
    let staged: f64 = summary.stages.iter().map(|s| s.timings.setup).sum();
    assert!(
        t.setup >= staged && staged > 0.0,
        "setup {} against the stages' {staged}",
        t.setup
    );
    assert!(t.setup + t.newton + t.mapping + t.output <= t.total, "{t:?}");
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(json["dofs"].as_u64().unwrap() as usize, summary.dofs);
    assert_eq!(json["steps"].as_array().unwrap().len(), 2);
    assert!(json["steps"][1]["converged"].as_bool().unwrap());
    let probes = json["probes"].as_array().unwrap();
    assert_eq!(probes.len(), 3);
    assert!(probes[0]["inside"].as_bool().unwrap());
    assert!(probes[0]["displacement"].is_array() && probes[0]["cauchy_stress"].is_array());
    assert!(
        !probes[1]["inside"].as_bool().unwrap(),
        "(1.2, 1.2, 1.2) is outside the ball"
    );
    assert!(probes[1].get("displacement").is_none());
    // (1, 0, 0) is on the surface (ψ_h is exact along the x axis up to round-off) and on a
    // face whose upper cell is inactive: reported, from the active cell below.
    assert!(probes[2]["inside"].as_bool().unwrap(), "{}", probes[2]);
    let ux = probes[2]["displacement"][0].as_f64().unwrap();
    let rx = probes[2]["reference_displacement"][0].as_f64().unwrap();
    // n = 4 Q1 (h = 0.31): measured 11.8 % low (2.4 % at n = 8, O(h²)); the check is that the
    // value comes from the body's cell, not from the inactive cell (which would give 0).
    assert!((ux - rx).abs() < 0.2 * rx, "{ux} vs {rx}");
    // n = 4 Q1: measured 4.8e-2 (1.2e-2 at n = 8).
    assert!(json["errors"]["l2_relative"].as_f64().unwrap() < 0.1);
    // Growth increases the volume: ϑ³ averages about 2 over the ball.
    assert!(summary.volume.deformed > 1.5 * summary.volume.reference);
    for file in [
        "cells_0001.vtu",
        "cells_0002.vtu",
        "interface_0002.vtp",
        "quadrature_points.vtp",
        "steps.pvd",
    ] {
        assert!(dir.join(file).is_file(), "{file} missing");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn nitsche_and_alpha_scene_approaches_the_homogeneous_deformation_as_alpha_falls() {
    // examples/scenes/sphere_nitsche_alpha.toml: u = A X on the surface, no growth. The exact
    // solution u = A X is in the space and Nitsche is consistent (with ghost penalty it is
    // reproduced to round-off: tests of immergrow-solver), but the α-method adds the stress of
    // the fictitious material, α ∫ P : ∇v over the fictitious part, which is not balanced:
    // an O(α^s) error. Measured max probe errors: 2.3e-4 (α = 1e-2), 7.6e-5 (α = 1e-3).
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/scenes/sphere_nitsche_alpha.toml"
    );
    let mut scene = Scene::from_path(std::path::Path::new(path)).unwrap();
    let mut errors = Vec::new();
    for alpha in [1e-2, 1e-3] {
        scene.stabilization = immergrow::scene::Stabilization::Alpha { alpha };
        let dir = std::env::temp_dir().join(format!("immergrow-runner-nitsche-{}", std::process::id()));
        let summary = run(&scene, &dir, &mut |_| {}).unwrap();
        std::fs::remove_dir_all(&dir).ok();
        assert!(summary.errors.is_none(), "not the growing-sphere benchmark");
        let mut worst = 0.0_f64;
        for p in &summary.probes {
            let u = p.displacement.expect("probes are inside");
            let exact = [0.1 * p.point[0], -0.05 * p.point[1], 0.08 * p.point[2]];
            worst = (0..3).map(|c| (u[c] - exact[c]).abs()).fold(worst, f64::max);
        }
        errors.push(worst);
    }
    assert!(errors[1] < 0.5 * errors[0], "{errors:?}");
    // Against |u| ~ 0.1: under 1 % at α = 1e-3.
    assert!(errors[1] < 1e-3, "{errors:?}");
}

#[test]
fn uniform_fibre_growth_is_the_stress_free_stretch_along_the_fibre() {
    // F_g = I + (ϑ − 1) e_x ⊗ e_x with constant ϑ = 1.2 is compatible: u = 0.2 x e_x exactly.
    let mut scene = scene(4, 1, false);
    scene.growth.kind = immergrow::scene::GrowthKind::Fibre { fibre: [1.0, 0.0, 0.0] };
    scene.growth.theta = immergrow::scene::Expr::parse("1.2").unwrap();
    let dir = std::env::temp_dir().join(format!("immergrow-runner-fibre-{}", std::process::id()));
    let summary = run(&scene, &dir, &mut |_| {}).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert!(
        summary.errors.is_none(),
        "the radial reference does not apply to fibre growth"
    );
    for p in summary.probes.iter().filter(|p| p.inside) {
        let u = p.displacement.unwrap();
        let exact = [0.2 * p.point[0], 0.0, 0.0];
        let err = (0..3).map(|c| (u[c] - exact[c]).abs()).fold(0.0, f64::max);
        assert!(err < 1e-9, "{:?}: {u:?}", p.point);
        assert!((p.theta.unwrap() - 1.2).abs() < 1e-14);
    }
    assert!((summary.volume.deformed / summary.volume.reference - 1.2).abs() < 1e-9);
}

fn contact_scene(n: usize, contact: &str, line_search: &str) -> Scene {
    let text = format!(
        r#"
[mesh]
cells = [{n}, {n}, {n}]
[growth]
theta = "1 + 0.3*r"
[boundary]
symmetry = ["x_min", "y_min", "z_min"]
[quadrature]
# The order is written: the default depends on whether the scene has surface terms, and a
# scene with a far obstacle is compared with one without.
order = 3
[solver]
load_steps = 4
line_search = "{line_search}"
# What `auto` picks with contact; set here so that a scene without contact takes the same
# Newton path and can be compared bit for bit.
predictor = "none"
[output]
vtk = true
probes = [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]
{contact}
"#
    );
    Scene::from_toml_str(&text, "contact scene").unwrap()
}

const PLANE_AT_1_1: &str = "[[contact.obstacles]]\nshape = \"plane\"\npoint = [0, 0, 1.1]\nnormal = [0, 0, -1]\n";

#[test]
fn contact_runs_report_force_penetration_and_write_contact_points() {
    let dir = std::env::temp_dir().join(format!("immergrow-runner-contact-{}", std::process::id()));
    let scene = contact_scene(4, &format!("[contact]\npenalty = 100\n{PLANE_AT_1_1}"), "auto");
    let summary = run(&scene, &dir, &mut |_| {}).unwrap();
    let last = summary.steps.last().unwrap().contact.as_ref().expect("contact summary");
    assert!(last.active_points > 0);
    // The plane pushes the body down (−z) and nothing else (symmetry of the set-up).
    assert!(
        last.force[2] < 0.0 && last.force[0] == 0.0 && last.force[1] == 0.0,
        "{:?}",
        last.force
    );
    // Penalty: penetration p/β > 0, and small against the free growth (~0.1 beyond the plane).
    assert!(
        last.max_penetration > 0.0 && last.max_penetration < 0.02,
        "{}",
        last.max_penetration
    );
    let pole = summary.probes[0].displacement.unwrap();
    assert!(
        pole[2] < 0.1 + last.max_penetration + 1e-12,
        "the pole {pole:?} went through the plane"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let step = &json["steps"][summary.steps.len() - 1]["contact"];
    assert_eq!(step["active_points"].as_u64().unwrap() as usize, last.active_points);
    assert_eq!(step["force"].as_array().unwrap().len(), 3);
    let name = format!("contact_{:04}.vtp", summary.steps.len());
    let vtp = std::fs::read_to_string(dir.join(&name)).unwrap();
    assert!(
        vtp.contains("\"nominal_pressure\"") && vtp.contains("\"cauchy_pressure\"") && vtp.contains("\"gap\""),
        "{name}"
    );
    assert!(std::fs::read_to_string(dir.join("steps.pvd")).unwrap().contains(&name));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_far_obstacle_changes_nothing_and_the_augmented_lagrangian_meets_its_tolerance() {
    let dir = std::env::temp_dir().join(format!("immergrow-runner-far-{}", std::process::id()));
    let far = "[[contact.obstacles]]\nshape = \"plane\"\npoint = [0, 0, 5]\nnormal = [0, 0, -1]\n";
    let with_far = run(
        &contact_scene(4, &format!("[contact]\n{far}"), "residual"),
        &dir,
        &mut |_| {},
    )
    .unwrap();
    let without = run(&contact_scene(4, "", "residual"), &dir, &mut |_| {}).unwrap();
    for (a, b) in with_far.probes.iter().zip(&without.probes) {
        assert_eq!(a.displacement, b.displacement, "a far obstacle must change nothing");
    }
    assert!(with_far
        .steps
        .iter()
        .all(|s| s.contact.as_ref().unwrap().active_points == 0));
    assert!(without.steps.iter().all(|s| s.contact.is_none()));

    let al = format!(
        "[contact]\nmethod = \"augmented_lagrangian\"\npenalty = 1000\ntolerance = 1e-5\nmax_updates = 30\n{PLANE_AT_1_1}"
    );
    let summary = run(&contact_scene(4, &al, "auto"), &dir, &mut |_| {}).unwrap();
    let last = summary.steps.last().unwrap().contact.as_ref().unwrap();
    assert!(last.max_penetration <= 1e-5, "{}", last.max_penetration);
    assert!(last.multiplier_updates > 0 && last.augmented_residuals.len() == last.multiplier_updates);
    std::fs::remove_dir_all(&dir).ok();
}

fn staged(text: &str) -> immergrow::runner::Summary {
    static RUNS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let run_id = RUNS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("immergrow-runner-staged-{}-{run_id}", std::process::id()));
    let scene = Scene::from_toml_str(text, "staged scene").unwrap();
    let summary = run(&scene, &dir, &mut |_| {}).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    summary
}

#[test]
fn compatible_growth_in_stages_stays_stress_free_and_exact() {
    // ϑ = 2 in 4 stages: every length doubles once (x = 2 X), not 2⁴ times.
    let summary = staged(
        "[mesh]\ncells = [8, 8, 8]\n[geometry]\nradius = 0.5\n[growth]\ntheta = \"2\"\n\
         [boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n[solver]\nload_steps = 1\n\
         [stages]\ncount = 4\n[output]\nvtk = false\nprobes = [[0.25, 0.25, 0.0], [0.2, 0.1, 0.3], [0.5, 0.0, 0.0]]\n",
    );
    assert_eq!(summary.stages.len(), 4);
    for p in &summary.probes {
        let d = p.displacement.expect("carried through the stages");
        for (dk, xk) in d.iter().zip(p.point) {
            // The homogeneous state is exact in Q1: round-off of Newton and of the mapping.
            assert!((dk - xk).abs() < 1e-9, "{p:?}");
        }
    }
    // Each mapping conserves the volume up to the projection error, O(h²) (h² = 0.024 here).
    let h2 = (1.25f64 / 8.0).powi(2);
    for pair in summary.stages.windows(2) {
        let (before, after) = (pair[0].volume.deformed, pair[1].volume.reference);
        assert!((after - before).abs() / before < h2, "{before} → {after}");
    }
    // The last stage ends at ϑ = 2 (J = 8 times the first reference volume, within O(h²)).
    let ratio = summary.stages[3].volume.deformed / summary.stages[0].volume.reference;
    assert!((ratio / 8.0 - 1.0).abs() < h2, "volume ratio {ratio}");
}

#[test]
fn incompatible_growth_in_two_stages_matches_one_stage_within_the_discretisation_error() {
    let text = |stages: usize| {
        format!(
            "[mesh]\ncells = [8, 8, 8]\n[growth]\ntheta = \"1 + 0.3*r\"\n\
             [boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n[solver]\nload_steps = 2\n\
             [stages]\ncount = {stages}\n[output]\nvtk = false\n\
             probes = [[0.5, 0.0, 0.0], [0.75, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 0.5, 0.0]]\n"
        )
    };
    let error = |s: &immergrow::runner::Summary| {
        s.probes
            .iter()
            .map(|p| {
                let (d, r) = (p.displacement.unwrap(), p.reference_displacement.unwrap());
                ((d[0] - r[0]).powi(2) + (d[1] - r[1]).powi(2) + (d[2] - r[2]).powi(2)).sqrt()
            })
            .fold(0.0, f64::max)
    };
    let (one, two) = (staged(&text(1)), staged(&text(2)));
    let (e1, e2) = (error(&one), error(&two));
    eprintln!("largest probe error against the radial reference: 1 stage {e1:.3e}, 2 stages {e2:.3e}");
    // Same order as the discretisation error (the state transfer adds O(h²) of its own).
    assert!(e2 < 2.0 * e1, "1 stage {e1:e}, 2 stages {e2:e}");
    assert_eq!(two.stages.len(), 2);
    assert!(two.stages[0].mapping.is_some() && two.stages[1].mapping.is_none());
}

#[test]
fn an_image_body_grows_in_stages_against_an_obstacle() {
    use immergrow::geometry::image::{write_nifti, VoxelImage};
    // A voxelised ellipsoid resting on z = 0 (24³ voxels of 0.05), gray 1 inside, 0 outside.
    let dir = std::env::temp_dir().join(format!("immergrow-runner-image-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut data = Vec::new();
    for k in 0..24 {
        for j in 0..24 {
            for i in 0..24 {
                let x = [i, j, k].map(|v| (v as f64 + 0.5) * 0.05);
                let r = ((x[0] - 0.6) / 0.35).powi(2) + ((x[1] - 0.6) / 0.3).powi(2) + (x[2] / 0.3).powi(2);
                data.push(if r < 1.0 { 1.0f32 } else { 0.0 });
            }
        }
    }
    let image = VoxelImage::new([24; 3], [0.05; 3], [0.025; 3], data).unwrap();
    write_nifti(&dir.join("body.nii.gz"), &image).unwrap();
    // The body starts stage 2 pressed against the plane (it touches it in stage 1).
    let scene_text = "[mesh]\nmax = [1.2, 1.2, 1.2]\ncells = [8, 8, 8]\n\
        [geometry]\nshape = \"image\"\npath = \"body.nii.gz\"\nthreshold = 0.5\nlevelset = \"average\"\n\
        [growth]\ntheta = \"1.3\"\n[boundary]\nfixed = [\"z_min\"]\n[solver]\nload_steps = 2\n\
        [stages]\ncount = 2\n[contact]\npenalty = 100\n\
        [[contact.obstacles]]\nshape = \"plane\"\npoint = [0, 0, 0.33]\nnormal = [0, 0, -1]\n\
        [output]\nvtk = true\n";
    std::fs::write(dir.join("scene.toml"), scene_text).unwrap();
    let scene = Scene::from_path(&dir.join("scene.toml")).unwrap();
    let summary = run(&scene, &dir.join("out"), &mut |_| {}).unwrap();
    assert_eq!(summary.stages.len(), 2);
    let first = summary.steps.iter().rposition(|s| s.stage == 1).unwrap();
    assert!(
        summary.steps[first].contact.as_ref().unwrap().active_points > 0,
        "in contact at the mapping"
    );
    let last = summary.steps.last().unwrap().contact.as_ref().unwrap();
    assert!(last.active_points > 0 && last.force[2] < 0.0);
    // The stage-2 steps are in the .pvd series after those of stage 1.
    let pvd = std::fs::read_to_string(dir.join("out/steps.pvd")).unwrap();
    assert!(pvd.contains(&format!("cells_{:04}.vtu", summary.steps.len())));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn stages_may_end_at_given_growth_targets() {
    let summary = staged(
        "[mesh]\ncells = [6, 6, 6]\n[geometry]\nradius = 0.5\n[growth]\ntheta = \"2\"\n\
         [boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n[solver]\nload_steps = 1\n\
         [stages]\ntargets = [0.2, 0.7, 1.0]\n[output]\nvtk = false\nprobes = [[0.25, 0.25, 0.0]]\n",
    );
    let fractions: Vec<f64> = summary.stages.iter().map(|s| s.theta_fraction).collect();
    assert_eq!(fractions, [0.2, 0.7, 1.0]);
    let d = summary.probes[0].displacement.unwrap();
    assert!((d[0] - 0.25).abs() < 1e-9 && (d[1] - 0.25).abs() < 1e-9, "{d:?}");
}

/// The stress-free ball R₀ = 0.5 grown by ϑ = 1.5 in 2 stages: the grown body that
/// `run_grown` projects onto the grid is the ball of radius 0.75, to second order in h (the
/// nodal level set and the L² projections are both O(h²) in the volume).
fn grown_volume_error(n: usize) -> f64 {
    let text = format!(
        r#"
[mesh]
max = [1.25, 1.25, 1.25]
cells = [{n}, {n}, {n}]
[geometry]
shape = "sphere"
radius = 0.5
[growth]
theta = "1.5"
[boundary]
symmetry = ["x_min", "y_min", "z_min"]
[stages]
count = 2
[output]
vtk = false
"#
    );
    let scene = Scene::from_toml_str(&text, "grown body").unwrap();
    let dir = std::env::temp_dir().join(format!("immergrow-run-grown-{n}-{}", std::process::id()));
    let (summary, body) = immergrow::runner::run_grown(&scene, &dir, &mut |_| {}).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(summary.stages.len(), 2);
    let volume = scene
        .cell_rules_for(&body, scene.quadrature().unwrap().as_ref(), false)
        .unwrap()
        .total_volume();
    let exact = std::f64::consts::PI / 6.0 * 0.75f64.powi(3);
    (volume - exact).abs() / exact
}

#[test]
fn the_grown_body_projected_after_the_last_stage_converges_at_second_order() {
    let (coarse, fine) = (grown_volume_error(8), grown_volume_error(16));
    let rate = (coarse / fine).log2();
    eprintln!("grown volume error {coarse:.3e} -> {fine:.3e}, rate {rate:.2}");
    // Theory 2; 0.4 below for pre-asymptotic wobble on these coarse grids.
    assert!(rate > 1.6, "rate {rate}");
}
