//! Defects found in review, each checked through the runner on what it writes.

use immergrow::runner::run;
use immergrow::scene::Scene;
use std::path::PathBuf;

mod vtk;
use vtk::data_array;

/// A scratch directory removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Self {
        static RUNS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let id = RUNS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("immergrow-review-{name}-{}-{id}", std::process::id()));
        std::fs::remove_dir_all(&dir).ok();
        Self(dir)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.0).ok();
    }
}

#[test]
fn staged_cell_fields_are_written_at_the_growth_of_their_step() {
    // ϑ = 1.6 uniform in 2 stages of 2 load steps: the steps end at ϑ = 1.15, 1.3, 1.45, 1.6.
    // Compatible growth: stress-free, J = J_g = ϑ³, Jₑ = 1 in every cell.
    let dir = Scratch::new("staged-fields");
    let scene = Scene::from_toml_str(
        "[mesh]\ncells = [6, 6, 6]\n[geometry]\nradius = 0.5\n[growth]\ntheta = \"1.6\"\n\
         [boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n[solver]\nload_steps = 2\n\
         [stages]\ncount = 2\n[output]\nvtk = true\n",
        "staged fields",
    )
    .unwrap();
    let summary = run(&scene, &dir.0, &mut |_| {}).unwrap();
    assert_eq!(summary.steps.len(), 4);
    for (index, theta) in [(1, 1.15), (2, 1.3), (3, 1.45), (4, 1.6)] {
        let file = dir.0.join(format!("cells_{index:04}.vtu"));
        let cells = data_array(&file, "theta");
        assert!(!cells.is_empty());
        // ϑ is evaluated, not solved for: exact to round-off of the cell average.
        for v in &cells {
            assert!((v - theta).abs() < 1e-12, "step {index}: theta {v}, expected {theta}");
        }
        let jg = data_array(&file, "J_g");
        for v in &jg {
            assert!((v - theta * theta * theta).abs() < 1e-11, "step {index}: J_g {v}");
        }
        // Stress-free to the round-off of Newton and the mapping (O(1e-9) in the displacement).
        for v in data_array(&file, "J_e") {
            assert!((v - 1.0).abs() < 1e-8, "step {index}: J_e {v}");
        }
        for v in data_array(&file, "von_mises") {
            assert!(v.abs() < 1e-7, "step {index}: von Mises {v}");
        }
    }
}

#[test]
fn q3_cells_grow_in_stages() {
    // ϑ = 1.6 in 2 stages with Q3 (64-node cells through the mapping): compatible growth, so
    // x = 1.6 X exactly in the space; what is left is the round-off of Newton (relative
    // tolerance 1e-10 on O(1) data) and of the state transfer.
    let dir = Scratch::new("q3-stages");
    let scene = Scene::from_toml_str(
        "[mesh]\ncells = [4, 4, 4]\ndegree = 3\n[geometry]\nradius = 0.5\n[growth]\ntheta = \"1.6\"\n\
         [boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n[solver]\nload_steps = 1\n\
         [stages]\ncount = 2\n[output]\nvtk = false\nprobes = [[0.25, 0.25, 0.0], [0.2, 0.1, 0.3], [0.5, 0.0, 0.0]]\n",
        "q3 stages",
    )
    .unwrap();
    let summary = run(&scene, &dir.0, &mut |_| {}).unwrap();
    assert_eq!(summary.stages.len(), 2);
    assert!(summary.stages[0].mapping.is_some());
    for p in &summary.probes {
        let d = p.displacement.expect("carried through the stages");
        for (dk, xk) in d.iter().zip(p.point) {
            assert!((dk - 0.6 * xk).abs() < 1e-9, "{p:?}");
        }
    }
}

#[test]
fn low_order_fallbacks_of_the_cut_cell_rule_are_counted_in_the_summary() {
    use immergrow::geometry::image::{write_nifti, VoxelImage};
    // A 2³ checkerboard of gray values 1 and 0 at threshold 0.5: the trilinear image is
    // 0.5 (2ξ − 1)(2η − 1)(2ζ − 1) between the voxel centres, whose zero set is three planes
    // meeting in lines. On a cell that does not bisect onto them no height direction exists
    // near the lines: Saye bisects to its budget and takes the low-order rule there.
    let dir = Scratch::new("fallbacks");
    std::fs::create_dir_all(&dir.0).unwrap();
    let data: Vec<f32> = (0..8)
        .map(|i| ((i & 1) + ((i >> 1) & 1) + (i >> 2)) % 2)
        .map(|v| 1.0 - v as f32)
        .collect();
    let image = VoxelImage::new([2; 3], [0.5; 3], [0.25; 3], data).unwrap();
    write_nifti(&dir.0.join("board.nii"), &image).unwrap();
    std::fs::write(
        dir.0.join("scene.toml"),
        "[mesh]\nmin = [0.25, 0.25, 0.25]\nmax = [0.8, 0.8, 0.8]\ncells = [1, 1, 1]\n\
         [geometry]\nshape = \"image\"\npath = \"board.nii\"\nthreshold = 0.5\nlevelset = \"exact\"\nexact_degree = 3\n\
         [growth]\ntheta = \"1\"\n[boundary]\nfixed = [\"x_min\", \"y_min\", \"z_min\"]\n[solver]\nload_steps = 1\n\
         [output]\nvtk = false\n",
    )
    .unwrap();
    let scene = Scene::from_path(&dir.0.join("scene.toml")).unwrap();
    let rules = scene.cell_rules().unwrap();
    let expected = rules.quadrature_fallbacks();
    assert!(
        expected.total() > 0,
        "the checkerboard should need the fallback: {expected:?}"
    );
    let summary = run(&scene, &dir.0.join("out"), &mut |_| {}).unwrap();
    let q = &summary.quadrature;
    assert_eq!(
        (q.volume_fallbacks, q.surface_fallbacks, q.cells_with_fallbacks),
        (expected.volume, expected.surface, expected.cells)
    );
    let written = std::fs::read_to_string(dir.0.join("out/summary.json")).unwrap();
    assert!(written.contains("\"volume_fallbacks\""), "{written}");
}

#[test]
fn nitsche_with_the_projected_dilatation_converges_like_the_traction_free_run() {
    // The growing sphere at λ/μ = 1000 (projected Q2, n = 6, 5 load steps) with its own
    // reference surface displacement u_ref(1) X t prescribed by Nitsche's method: the solution
    // is the traction-free one. With the pointwise stress in the flux (the locking λ ln J term
    // back on Γ) Newton did not converge (8 cut-backs at t = 0.57); with the bulk's P_eff it
    // converges without a cut-back (3, 2, 2, 2, 2 iterations), to the traction-free error.
    use immergrow::benchmarks::growing_sphere::GrowingSphere;
    use immergrow::material::EnergyConvention;
    let reference = GrowingSphere::paper(1000.0, 1.0, EnergyConvention::PerReferenceVolume)
        .unwrap()
        .solve(1e-11)
        .unwrap();
    let c = reference.displacement(1.0);
    let scene = |surface: &str| {
        format!(
            "[mesh]\ncells = [6, 6, 6]\ndegree = 2\ndilatation = \"projected\"\n[quadrature]\norder = 4\n\
             [material]\nlambda = 1000.0\n[boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n{surface}\
             [solver]\nload_steps = 5\n[output]\nvtk = false\n\
             probes = [[0.5, 0.0, 0.0], [0.5, 0.5, 0.0], [0.3, 0.3, 0.3]]\n"
        )
    };
    let nitsche = format!(
        "[boundary.surface]\nmethod = \"nitsche\"\ndisplacement = [\"{c:?}*t*x\", \"{c:?}*t*y\", \"{c:?}*t*z\"]\n"
    );
    let error = |s: &immergrow::runner::Summary| {
        s.probes
            .iter()
            .map(|p| {
                let d = p.displacement.unwrap();
                let r = (p.point[0].powi(2) + p.point[1].powi(2) + p.point[2].powi(2)).sqrt();
                let ur = reference.displacement(r) / r;
                (0..3).map(|k| (d[k] - ur * p.point[k]).powi(2)).sum::<f64>().sqrt()
            })
            .fold(0.0, f64::max)
    };
    let dir = Scratch::new("nitsche-projected");
    let free = run(&Scene::from_toml_str(&scene(""), "free").unwrap(), &dir.0, &mut |_| {}).unwrap();
    let held = run(
        &Scene::from_toml_str(&scene(&nitsche), "held").unwrap(),
        &dir.0,
        &mut |_| {},
    )
    .unwrap();
    let iterations = |s: &immergrow::runner::Summary| s.steps.iter().map(|st| st.residuals.len() - 1).sum::<usize>();
    eprintln!(
        "traction-free: {} Newton iterations, probe error {:.3e}; Nitsche: {} iterations in {} steps, {:.3e}",
        iterations(&free),
        error(&free),
        iterations(&held),
        held.steps.len(),
        error(&held)
    );
    assert_eq!(held.steps.len(), 5, "no cut-back");
    assert!(iterations(&held) <= iterations(&free) + 5);
    assert!(
        error(&held) < 2.0 * error(&free),
        "{:e} against {:e}",
        error(&held),
        error(&free)
    );
}
