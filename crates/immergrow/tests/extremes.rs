//! The extremes, through the runner: each scene ends with a result checked against its
//! reference solution, or with a clear error that names the setting. And determinism: the
//! same summary, bit for bit, on 1 and on 2 threads.

use immergrow::runner::{run, Summary};
use immergrow::scene::Scene;

/// Runs the scene text in a scratch directory on a pool of `threads` threads.
fn run_on(text: &str, threads: usize) -> Summary {
    static RUNS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let id = RUNS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("immergrow-extremes-{}-{id}", std::process::id()));
    let scene = Scene::from_toml_str(text, "extreme scene").unwrap_or_else(|e| panic!("{e}"));
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let summary = pool
        .install(|| run(&scene, &dir, &mut |_| {}))
        .unwrap_or_else(|e| panic!("{e}"));
    std::fs::remove_dir_all(&dir).ok();
    summary
}

fn sphere(extra: &str) -> String {
    format!(
        "[geometry]\nshape = \"sphere\"\nradius = 1.0\n[boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n\
         [output]\nvtk = false\nprobes = [[0.5, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 0.5, 0.0]]\n{extra}"
    )
}

/// The largest distance of a probe's displacement from its radial reference.
fn probe_error(s: &Summary) -> f64 {
    s.probes
        .iter()
        .map(|p| {
            let (d, r) = (p.displacement.unwrap(), p.reference_displacement.unwrap());
            (0..3).map(|k| (d[k] - r[k]).powi(2)).sum::<f64>().sqrt()
        })
        .fold(0.0, f64::max)
}

/// Every residual, probe value and volume of a summary, as bits.
fn bits(s: &Summary) -> Vec<u64> {
    let mut v: Vec<u64> = s
        .steps
        .iter()
        .flat_map(|st| st.residuals.iter().chain(&st.step_lengths).map(|x| x.to_bits()))
        .collect();
    for p in &s.probes {
        v.extend(p.displacement.iter().flatten().map(|x| x.to_bits()));
        v.extend(p.cauchy_stress.iter().flatten().flatten().map(|x| x.to_bits()));
        v.extend(p.theta.map(f64::to_bits));
    }
    v.push(s.volume.deformed.to_bits());
    v
}

#[test]
fn results_are_bitwise_the_same_on_1_and_2_threads() {
    let scenes = [
        (
            "sphere, projected Q2",
            sphere("[mesh]\ncells = [6, 6, 6]\ndegree = 2\ndilatation = \"projected\"\n[solver]\nload_steps = 2\n"),
        ),
        (
            "contact",
            sphere(
                "[mesh]\ncells = [6, 6, 6]\n[solver]\nload_steps = 3\n[contact]\npenalty = 1000\n\
                 [[contact.obstacles]]\nshape = \"plane\"\npoint = [0, 0, 1.1]\nnormal = [0, 0, -1]\n",
            ),
        ),
        (
            "stages",
            sphere("[mesh]\ncells = [6, 6, 6]\n[solver]\nload_steps = 2\n[stages]\ncount = 2\n"),
        ),
    ];
    for (name, text) in scenes {
        let (one, two) = (run_on(&text, 1), run_on(&text, 2));
        assert!(!one.steps.is_empty());
        assert_eq!(bits(&one), bits(&two), "{name}: 1 and 2 threads differ");
    }
}

#[test]
fn a_sphere_through_nodes_and_tangent_to_a_node_plane() {
    // h = 0.2 on [0, 1.2]³: the sphere R = 1 passes through the nodes (1, 0, 0), (0.6, 0.8, 0),
    // (0.8, 0.6, 0), … and touches the node plane x = 1 at (1, 0, 0) (and y = 1, z = 1): cut
    // cells with ψ = 0 at nodes, and cells that only touch the body. Against the same ball on
    // a grid it crosses generically (h = 1.25/6): the errors are of one size, O(h²) in Q1.
    let through = run_on(
        &sphere("[mesh]\nmax = [1.2, 1.2, 1.2]\ncells = [6, 6, 6]\n[solver]\nload_steps = 2\n"),
        1,
    );
    let generic = run_on(&sphere("[mesh]\ncells = [6, 6, 6]\n[solver]\nload_steps = 2\n"), 1);
    let (e, g) = (through.errors.unwrap().l2_relative, generic.errors.unwrap().l2_relative);
    eprintln!(
        "through nodes: relative L² {e:.3e} (generic grid {g:.3e}), probes {:.3e}",
        probe_error(&through)
    );
    // Same order; the through-node grid is 4 % finer (h 0.2 against 0.208).
    assert!(e < 2.0 * g && e > 0.25 * g, "{e:e} against {g:e}");
    assert!(
        through.probes.iter().all(|p| p.inside),
        "(1, 0, 0) lies on the surface, inside the closed body"
    );
}

#[test]
fn cells_cut_at_1e_12_of_their_volume() {
    // R = 1 + 1e-4 h on h = 0.25 (5³ cells of [0, 1.25]³): the three cells beyond x, y, z = 1 at
    // the poles hold slivers of volume fraction ~(1e-4)³ = 1e-12; the ghost penalty keeps the
    // system solvable and the error that of a regular cut.
    let radius = 1.0 + 1e-4 * 0.25;
    let text = format!(
        "[mesh]\ncells = [5, 5, 5]\n[geometry]\nradius = {radius}\n[boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n\
         [solver]\nload_steps = 2\n[output]\nvtk = false\nprobes = [[0.5, 0.0, 0.0], [0.5, 0.5, 0.0]]\n"
    );
    let sliver = run_on(&text, 1);
    let regular = run_on(&text.replace(&format!("radius = {radius}"), "radius = 0.95"), 1);
    let (e, r) = (sliver.errors.unwrap().l2_relative, regular.errors.unwrap().l2_relative);
    eprintln!(
        "slivers of 1e-12: relative L² {e:.3e} (R = 0.95: {r:.3e}), Newton {:?}",
        sliver.steps.iter().map(|s| s.residuals.len() - 1).collect::<Vec<_>>()
    );
    assert!(e < 2.0 * r, "{e:e} against {r:e}");
    assert!(
        sliver.steps.iter().all(|s| s.residuals.len() <= 6),
        "Newton needs more iterations"
    );
}

#[test]
fn nearly_incompressible_growth_with_the_projected_dilatation() {
    // λ/μ = 1e4: the projected Q2 element does not lock, its error stays that of λ/μ = 10
    // (the runner's locking test compares it with the pointwise element, which locks).
    let text = |lambda: f64| {
        sphere(&format!(
            "[mesh]\ncells = [4, 4, 4]\ndegree = 2\ndilatation = \"projected\"\n[material]\nlambda = {lambda:?}\n\
             [solver]\nload_steps = 1\n"
        ))
    };
    let stiff = run_on(&text(1e4), 1);
    let soft = run_on(&text(10.0), 1);
    let (e, s) = (stiff.errors.unwrap().l2_relative, soft.errors.unwrap().l2_relative);
    eprintln!(
        "λ/μ = 1e4: projected {e:.3e} (λ/μ = 10: {s:.3e}), Newton {:?}",
        stiff.steps.iter().map(|s| s.residuals.len() - 1).collect::<Vec<_>>()
    );
    assert!(e < 2.0 * s, "{e:e} against {s:e}");
}

#[test]
fn growth_by_three_in_stages() {
    // ϑ = 3 (27 times the volume) in 4 stages: compatible growth, x = 3 X exactly in Q1; the
    // grown ball R = 0.3 → 0.9 stays in the box. Round-off of Newton (rtol 1e-10) and of four
    // mappings of the state on O(1) data.
    let summary = run_on(
        "[mesh]\ncells = [8, 8, 8]\n[geometry]\nradius = 0.3\n[growth]\ntheta = \"3\"\n\
         [boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n[solver]\nload_steps = 1\n[stages]\ncount = 4\n\
         [output]\nvtk = false\nprobes = [[0.1, 0.1, 0.1], [0.2, 0.0, 0.1], [0.3, 0.0, 0.0]]\n",
        1,
    );
    assert_eq!(summary.stages.len(), 4);
    for p in &summary.probes {
        let d = p.displacement.unwrap();
        for (dk, xk) in d.iter().zip(p.point) {
            assert!((dk - 2.0 * xk).abs() < 1e-9, "{p:?}");
        }
        assert!((p.theta.unwrap() - 3.0).abs() < 1e-12);
    }
    // The volume grows 27-fold, to the mappings' O(h²) volume error (h² = 0.024).
    let ratio = summary.stages[3].volume.deformed / summary.stages[0].volume.reference;
    assert!((ratio / 27.0 - 1.0).abs() < 0.025, "volume ratio {ratio}");
}

/// The homogeneous state F = diag(a, a, c) of the slab {z < 0.6} on [0, 1]³ grown by ϑ = 1.2
/// under the plane z = 0.66 with penalty β (per reference area): P_xx(a, c) = 0 and
/// P_zz(a, c) = −β ⟨0.6 c − 0.66⟩, by a 2 × 2 Newton on the Neo-Hookean law (λ = 10, μ = 1).
fn confined_state(beta: f64) -> (f64, f64) {
    let p = |a: f64, c: f64| {
        // Energy per reference volume, F_e = F / ϑ.
        let (lambda, mu, theta) = (10.0, 1.0, 1.2f64);
        let (ae, ce) = (a / theta, c / theta);
        let je = ae * ae * ce;
        let s = |l: f64| mu * (l - 1.0 / l) + lambda * je.ln() / l;
        // P = ∂W/∂F = (1/ϑ) ∂ψ/∂F_e, principal stretches.
        (s(ae) / theta, s(ce) / theta)
    };
    let residual = |a: f64, c: f64| {
        let (pxx, pzz) = p(a, c);
        [pxx, pzz / beta + (0.6 * c - 0.66).max(0.0)]
    };
    let (mut a, mut c) = (1.2, 1.1);
    for _ in 0..100 {
        let r = residual(a, c);
        let e = 1e-7;
        let (ra, rc) = (residual(a + e, c), residual(a, c + e));
        let j = [
            [(ra[0] - r[0]) / e, (rc[0] - r[0]) / e],
            [(ra[1] - r[1]) / e, (rc[1] - r[1]) / e],
        ];
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        a -= (j[1][1] * r[0] - j[0][1] * r[1]) / det;
        c -= (-j[1][0] * r[0] + j[0][0] * r[1]) / det;
    }
    let r = residual(a, c);
    assert!(r[0].abs() < 1e-13 && r[1].abs() < 1e-13, "{r:?}");
    (a, c)
}

#[test]
fn contact_at_a_penalty_of_1e10() {
    // The confined slab through a scene: β̂ = 1e10, β = β̂ μ/h = 4e10. The penetration is 1e-12
    // and the state exact to the round-off of Newton with the default tolerance.
    let summary = run_on(
        "[mesh]\nmax = [1, 1, 1]\ncells = [4, 4, 4]\n[geometry]\nshape = \"plane\"\npoint = [0, 0, 0.6]\nnormal = [0, 0, 1]\n\
         [growth]\ntheta = \"1.2\"\n[boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n[solver]\nload_steps = 2\n\
         [contact]\npenalty = 1e10\n[[contact.obstacles]]\nshape = \"plane\"\npoint = [0, 0, 0.66]\nnormal = [0, 0, -1]\n\
         [output]\nvtk = false\nprobes = [[0.5, 0.5, 0.6], [1.0, 1.0, 0.3], [0.25, 0.75, 0.5]]\n",
        1,
    );
    let (a, c) = confined_state(4e10);
    eprintln!(
        "β̂ = 1e10: a = {a}, c = {c}, Newton {:?}",
        summary.steps.iter().map(|s| s.residuals.len() - 1).collect::<Vec<_>>()
    );
    for p in &summary.probes {
        let d = p.displacement.unwrap();
        let exact = [(a - 1.0) * p.point[0], (a - 1.0) * p.point[1], (c - 1.0) * p.point[2]];
        for (dk, ek) in d.iter().zip(exact) {
            assert!((dk - ek).abs() < 1e-9, "{p:?} against {exact:?}");
        }
    }
    let contact = summary.steps.last().unwrap().contact.as_ref().unwrap();
    assert!(contact.max_penetration < 1e-11, "{}", contact.max_penetration);
}
