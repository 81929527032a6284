//! Scenes with an evolving growth law (`[growth] law = "stress_driven"`, `[time]`): free
//! homogeneous growth is the scalar implicit-Euler sequence, a run resumed from a step's
//! checkpoint ends as the uninterrupted run, and the keys are checked.

use immergrow::runner::{resume, run, RunEvent};
use immergrow::scene::Scene;
use std::path::{Path, PathBuf};

/// The free eighth ball R = 1 (symmetry planes only) growing by ϑ̇ = k(ϑ) ⟨tr Mₑ − p_crit⟩
/// with k(ϑ) = 0.5 (2 − ϑ) (k₀ = 0.5, ϑ_max = 2, γ = 1) and p_crit = −1, over (0, 2] in
/// `steps` steps.
fn free_ball(steps: usize, extra: &str) -> Scene {
    let text = format!(
        r#"
[mesh]
cells = [4, 4, 4]
[geometry]
shape = "sphere"
radius = 1.0
[growth]
law = "stress_driven"
k0 = 0.5
theta_max = 2.0
gamma = 1.0
p_crit = -1.0
[boundary]
symmetry = ["x_min", "y_min", "z_min"]
[time]
end = 2.0
steps = {steps}
[output]
vtk = false
probes = [[0.5, 0.0, 0.0], [0.2, 0.3, 0.4]]
{extra}
"#
    );
    Scene::from_toml_str(&text, "evolving").unwrap()
}

/// ϑ_{n+1} = ϑ_n + dt k(ϑ_{n+1}) |p_crit|, k(ϑ) = 0.5 (2 − ϑ), solved exactly (it is linear).
fn scalar_sequence(end: f64, steps: usize) -> Vec<f64> {
    let dt = end / steps as f64;
    let mut theta = 1.0;
    (0..steps)
        .map(|_| {
            // ϑ = ϑ_n + 0.5 dt (2 − ϑ)  ⇒  ϑ (1 + 0.5 dt) = ϑ_n + dt.
            theta = (theta + dt) / (1.0 + 0.5 * dt);
            theta
        })
        .collect()
}

fn out_dir(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("immergrow-evolving-{name}-{}", std::process::id()))
}

#[test]
fn a_free_ball_grows_by_the_scalar_sequence_at_every_quadrature_point() {
    let steps = 5;
    let dir = out_dir("free");
    let summary = run(&free_ball(steps, ""), &dir, &mut |_| {}).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    let expected = scalar_sequence(2.0, steps);
    assert_eq!(summary.steps.len(), steps);
    for (step, theta) in summary.steps.iter().zip(&expected) {
        let [lo, mean, hi] = step.theta.expect("ϑ per step with an evolving law");
        // Stress free up to Newton's tolerance: every point on the scalar sequence.
        for value in [lo, mean, hi] {
            assert!(
                (value - theta).abs() < 1e-10,
                "step at t = {}: {value} against {theta}",
                step.t
            );
        }
        let time = step.time.expect("the physical time with [time]");
        assert!((time - 2.0 * step.t).abs() < 1e-15);
        assert!((step.time_step.unwrap() - 2.0 / steps as f64).abs() < 1e-15);
        // The probes' ϑ, step by step.
        for probe in step.probes.as_ref().unwrap() {
            assert!((probe.unwrap().theta - theta).abs() < 1e-10);
        }
        // The grown volume: ∫ J_g dV₀ = ϑ³ V₀.
        let grown = step.growth_integral.unwrap();
        let expected_volume = theta.powi(3) * summary.volume.reference;
        assert!(
            (grown - expected_volume).abs() < 1e-9 * expected_volume,
            "{grown} against {expected_volume}"
        );
    }
    // Homogeneous growth: u = (ϑ − 1) X at every probe.
    let theta = expected[steps - 1];
    for probe in &summary.probes {
        let u = probe.displacement.unwrap();
        for k in 0..3 {
            assert!(
                (u[k] - (theta - 1.0) * probe.point[k]).abs() < 1e-9,
                "{u:?} at {:?}",
                probe.point
            );
        }
        assert!((probe.theta.unwrap() - theta).abs() < 1e-10);
    }
    // The grown volume is ϑ³ times the reference volume.
    let ratio = summary.volume.deformed / summary.volume.reference;
    assert!(
        (ratio - theta.powi(3)).abs() < 1e-8 * ratio,
        "{ratio} against {}",
        theta.powi(3)
    );
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
    }
}

#[test]
fn a_resumed_evolving_run_ends_as_the_uninterrupted_one() {
    let scene = free_ball(
        6,
        "[contact]\n[[contact.obstacles]]\nshape = \"plane\"\npoint = [0.0, 0.0, 1.3]\nnormal = [0.0, 0.0, -1.0]",
    );
    let (full, part) = (out_dir("full"), out_dir("part"));
    let mut seen = 0;
    // At the fourth step's event the checkpoint on disk is the third step's: a run killed
    // there.
    let uninterrupted = run(&scene, &full, &mut |event| {
        if let RunEvent::Step { .. } = event {
            seen += 1;
            if seen == 4 {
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
        assert_eq!(a.residuals, b.residuals);
        assert_eq!(a.theta, b.theta);
        assert_eq!(a.contact.as_ref().map(|c| c.force), b.contact.as_ref().map(|c| c.force));
    }
    let probes = |s: &immergrow::runner::Summary| s.probes.iter().map(|p| p.displacement).collect::<Vec<_>>();
    assert_eq!(probes(&resumed), probes(&uninterrupted));
    // The plane stops the ball at z = 1.3: it is pressed there, and ϑ is no longer uniform.
    let [lo, _, hi] = uninterrupted.steps.last().unwrap().theta.unwrap();
    assert!(hi - lo > 1e-3, "ϑ in [{lo}, {hi}]");
}

/// The message of the scene error of `text`.
fn error_of(text: &str) -> String {
    let text = format!("[boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n{text}");
    match Scene::from_toml_str(&text, "bad") {
        Ok(_) => "accepted".into(),
        Err(e) => e.to_string(),
    }
}

#[test]
fn evolving_law_keys_are_checked_where_they_are_written() {
    let law = "[growth]\nlaw = \"stress_driven\"\nk0 = 0.5\ntheta_max = 2.0\np_crit = -1.0\n";
    let time = "[time]\nend = 1.0\nsteps = 4\n";
    let cases = [
        (format!("{law}theta = \"1.2\"\n{time}"), "theta"),
        ("[growth]\nk0 = 0.5\n".to_string(), "k0"),
        (
            format!("[growth]\nlaw = \"stress_driven\"\ntheta_max = 2.0\np_crit = 0.0\n{time}"),
            "k0",
        ),
        (
            format!("[growth]\nlaw = \"stress_driven\"\nk0 = 0.5\ntheta_max = 0.9\np_crit = 0.0\n{time}"),
            "theta_max",
        ),
        (format!("{law}lambda_crit = 1.1\n{time}"), "lambda_crit"),
        (
            format!("[growth]\nlaw = \"strain_driven\"\nk0 = 0.5\ntheta_max = 2.0\nlambda_crit = 1.1\n{time}"),
            "fibre",
        ),
        (format!("{law}theta0 = \"2.5\"\n{time}"), "theta0"),
        (format!("{law}theta0 = \"1 + t\"\n{time}"), "theta0"),
        (format!("{law}{time}[solver]\nload_steps = 3\n"), "load_steps"),
        // 4 steps in 3 stages: a stage boundary between steps.
        (format!("{law}{time}[stages]\ncount = 3\n"), "time.steps"),
        (time.to_string(), "time"),
        (format!("{law}[time]\nend = -1.0\nsteps = 4\n"), "time.end"),
        (format!("{law}[time]\nend = 1.0\nsteps = 0\n"), "time.steps"),
    ];
    for (text, key) in cases {
        let message = error_of(&text);
        eprintln!("{key}: {message}");
        assert!(
            message.contains(key) && message != "accepted",
            "{key}: {message}\n{text}"
        );
    }
    // Written back, an evolving scene reads the same.
    let boundary = "[boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n";
    let scene = Scene::from_toml_str(&format!("{boundary}{law}theta0 = \"1 + 0.1*r\"\n{time}"), "good").unwrap();
    let again = Scene::from_toml_str(&scene.to_toml_string().unwrap(), "again").unwrap();
    assert_eq!(scene, again);
}

/// The homeostatic state of a box growing under a rigid plane, by hand: lateral stretch a
/// (free, Sₑ_xx = 0), vertical stretch c (the plane's penalty: P_zz = −β (c − 1) H), and ϑ
/// where growth stops (tr Mₑ = p_crit); Neo-Hookean (M6) with Fₑ = diag(a, a, c)/ϑ, energy per
/// reference volume, so P_zz = c Sₑ_zz / ϑ². Newton with a central-difference Jacobian.
fn homeostatic_state(lambda: f64, mu: f64, p_crit: f64, beta: f64, height: f64) -> [f64; 3] {
    let residual = |v: [f64; 3]| -> [f64; 3] {
        let [theta, a, c] = v;
        let ce = [
            a * a / (theta * theta),
            a * a / (theta * theta),
            c * c / (theta * theta),
        ];
        let ln_je = (a * a * c / theta.powi(3)).ln();
        let se = ce.map(|cii| mu * (1.0 - 1.0 / cii) + lambda * ln_je / cii);
        let trace_m: f64 = ce.iter().map(|cii| mu * (cii - 1.0) + lambda * ln_je).sum();
        [
            se[0],
            trace_m - p_crit,
            c * se[2] / (theta * theta) + beta * (c - 1.0) * height,
        ]
    };
    let mut v = [1.05, 1.05, 1.0];
    for _ in 0..60 {
        let r = residual(v);
        let mut jac = [[0.0; 3]; 3];
        for j in 0..3 {
            let (mut vp, mut vm) = (v, v);
            vp[j] += 1e-7;
            vm[j] -= 1e-7;
            let (rp, rm) = (residual(vp), residual(vm));
            for i in 0..3 {
                jac[i][j] = (rp[i] - rm[i]) / 2e-7;
            }
        }
        let m = nalgebra::Matrix3::from_fn(|i, j| jac[i][j]);
        let dv = m.lu().solve(&nalgebra::Vector3::from(r)).unwrap();
        for k in 0..3 {
            v[k] -= dv[k];
        }
    }
    let r = residual(v);
    assert!(r.iter().all(|x| x.abs() < 1e-12), "hand solution {r:?}");
    v
}

#[test]
#[allow(clippy::needless_range_loop)] // k indexes three components alike
fn a_confined_box_grows_until_the_homeostatic_pressure_q1_and_q2() {
    // The block [0, 0.5]³ (symmetry on x, y, z = 0; the half-space z < 0.5 clipped by the
    // grid, whose cut faces x = 0.5 and y = 0.5 are traction free, and whose level set is
    // linear, so exact for Q1 and Q2) under a rigid plane at z = 0.5 that it touches at t = 0, growing by ϑ̇ = k(ϑ) ⟨tr Mₑ − p_crit⟩ with p_crit = −0.5: free growth
    // until the vertical confinement compresses it to tr Mₑ = p_crit. Implicit Euler's fixed
    // points are the ODE's equilibria, so long steps reach the homeostatic state.
    let (beta_hat, h) = (1.0e3, 0.125);
    let [theta, a, c] = homeostatic_state(10.0, 1.0, -0.5, beta_hat * 1.0 / h, 0.5);
    eprintln!("hand solution: ϑ = {theta:.10}, lateral stretch {a:.10}, vertical {c:.10}");
    // T long enough for ϑ to settle at every point (at T = 100 in 20 steps Q2 was still
    // 2e-6 away from the fixed point; at T = 400 both are there to 1e-10).
    let (end, steps) = (400.0, 20);
    for degree in [1, 2] {
        let text = format!(
            r#"
[mesh]
max = [0.5, 0.5, 1.0]
cells = [4, 4, 8]
degree = {degree}
[geometry]
shape = "plane"
point = [0.0, 0.0, 0.5]
normal = [0.0, 0.0, 1.0]
[growth]
law = "stress_driven"
k0 = 1.0
theta_max = 3.0
gamma = 1.0
p_crit = -0.5
[boundary]
symmetry = ["x_min", "y_min", "z_min"]
[contact]
penalty = {beta_hat:?}
[[contact.obstacles]]
shape = "plane"
point = [0.0, 0.0, 0.5]
normal = [0.0, 0.0, -1.0]
[time]
end = {end:?}
steps = {steps}
[output]
vtk = false
probes = [[0.25, 0.25, 0.25]]
"#
        );
        let scene = Scene::from_toml_str(&text, "confined").unwrap();
        let dir = out_dir(&format!("confined-{degree}"));
        let summary = run(&scene, &dir, &mut |_| {}).unwrap();
        std::fs::remove_dir_all(&dir).ok();
        let last = summary.steps.last().unwrap();
        let [lo, mean, hi] = last.theta.unwrap();
        let u = summary.probes[0].displacement.unwrap();
        let force = last.contact.as_ref().unwrap().force;
        let local: Vec<usize> = summary
            .steps
            .iter()
            .map(|s| s.local_newton.unwrap().max_iterations)
            .collect();
        eprintln!("Q{degree}: largest local Newton iterations per step {local:?}");
        // The first step grows every point (the stimulus is positive): local Newton works.
        assert!(local[0] >= 1);
        let iterations: Vec<usize> = summary.steps.iter().map(|s| s.residuals.len() - 1).collect();
        eprintln!(
            "Q{degree}: ϑ in [{lo:.10}, {hi:.10}], stretches {:.10} {:.10}, F_z {:.6e}, Newton {iterations:?}",
            1.0 + u[0] / 0.25,
            1.0 + u[2] / 0.25,
            force[2]
        );
        // Homogeneous, so exact in the element space; Newton's tolerance (1e-10 of the force
        // scale) bounds what is left.
        for value in [lo, mean, hi] {
            assert!((value - theta).abs() < 1e-7, "Q{degree}: ϑ {value} against {theta}");
        }
        assert!((1.0 + u[0] / 0.25 - a).abs() < 1e-7 && (1.0 + u[1] / 0.25 - a).abs() < 1e-7);
        assert!((1.0 + u[2] / 0.25 - c).abs() < 1e-7);
        // The contact force on the body: P_zz over the top face 0.5 × 0.5.
        let p_zz = -(beta_hat / h) * (c - 1.0) * 0.5;
        assert!(
            (force[2] - 0.25 * p_zz).abs() < 1e-7 * p_zz.abs(),
            "F_z {} against {}",
            force[2],
            0.25 * p_zz
        );
    }
}

#[test]
fn the_history_is_carried_across_stages_free_growth_in_1_2_and_4_stages() {
    let steps = 8;
    let expected = scalar_sequence(2.0, steps)[steps - 1];
    for stages in [1, 2, 4] {
        let extra = if stages > 1 {
            format!("[stages]\ncount = {stages}\n")
        } else {
            String::new()
        };
        let dir = out_dir(&format!("stages-{stages}"));
        let summary = run(&free_ball(steps, &extra), &dir, &mut |_| {}).unwrap();
        std::fs::remove_dir_all(&dir).ok();
        assert_eq!(summary.steps.len(), steps);
        assert_eq!(summary.stages.len(), stages);
        let [lo, mean, hi] = summary.steps.last().unwrap().theta.unwrap();
        eprintln!("{stages} stage(s): ϑ in [{lo:.12}, {hi:.12}], scalar {expected:.12}");
        for value in [lo, mean, hi] {
            assert!(
                (value - expected).abs() < 1e-8,
                "{stages} stages: {value} against {expected}"
            );
        }
        for pair in summary.stages.windows(2) {
            let t = pair[1].growth_transfer.expect("the history is carried");
            // The mapping's own volume change: the projected body against the deformed one.
            let mapping = pair[1].volume.reference / pair[0].volume.deformed;
            let carried = t.growth_integral_after / t.growth_integral_before;
            eprintln!(
                "  into stage {}: {} points carried, {} without a pre-image, ∫J_g dV₀ {:.6} → {:.6} \
                 (ratio {carried:.10}; the mapping's volume ratio {mapping:.10})",
                pair[1].stage, t.transferred, t.without_preimage, t.growth_integral_before, t.growth_integral_after
            );
            assert_eq!(t.without_preimage, 0);
            // Constant ϑ is carried exactly (the fit reproduces constants, the map of
            // homogeneous growth is linear): ∫J_g dV₀ changes only with the body's volume.
            assert!((carried - mapping).abs() < 1e-8, "{carried} against {mapping}");
        }
    }
}

#[test]
fn evolving_growth_runs_with_the_augmented_lagrangian() {
    let plane = "[[contact.obstacles]]\nshape = \"plane\"\npoint = [0.0, 0.0, 1.2]\nnormal = [0.0, 0.0, -1.0]";
    let last_contact = |method: &str| {
        let extra = format!("[contact]\n{method}\n{plane}");
        let dir = out_dir(&format!("uzawa-{}", method.len()));
        let summary = run(&free_ball(3, &extra), &dir, &mut |_| {}).unwrap();
        std::fs::remove_dir_all(&dir).ok();
        let last = summary.steps.last().unwrap().clone();
        (last.contact.unwrap(), last.theta.unwrap())
    };
    let (penalty, _) = last_contact("");
    let (uzawa, theta) = last_contact("method = \"augmented_lagrangian\"\ntolerance = 1e-6\nmax_updates = 5");
    eprintln!(
        "penetration: penalty {:.3e}, augmented Lagrangian {:.3e} after {} updates; F_z {:.4e} and {:.4e}; ϑ {theta:?}",
        penalty.max_penetration, uzawa.max_penetration, uzawa.multiplier_updates, penalty.force[2], uzawa.force[2]
    );
    assert!(uzawa.multiplier_updates > 0);
    // The multipliers remove penetration the penalty leaves (pointwise Uzawa converges
    // slowly, docs/contact.md, so less rather than below the tolerance).
    assert!(uzawa.max_penetration < 0.5 * penalty.max_penetration);
    assert!(theta[2] - theta[0] > 1e-3, "pressed points grow less: ϑ in {theta:?}");
}
