//! A body from a voxel image, grown in stages against a rigid obstacle (docs/model.md (M24),
//! (M25), §13, §11): the whole path from an image to a grown organ, through a scene file.
//!
//! 1. Builds an organ-like phantom: a voxelised union of two ellipsoids resting on the plane
//!    z = 0 (a "liver" with a lobe), gray value 1 inside, 0 outside, with uniform noise of
//!    ±0.15 (a fixed seed), 48³ voxels of 0.025 on [0, 1.2]³; writes it as
//!    `out/image_growth/phantom.nii.gz` (NIfTI-1, gzip).
//! 2. Writes the scene `out/image_growth/organ.toml`: `shape = "image"` with threshold 0.5
//!    and the average level set (M24), the base z = 0 fixed, ϑ = 1.3 (isotropic, total) in 2
//!    stages, a rigid plane z > 0.36 above the organ (a neighbouring organ), penalty contact.
//! 3. Runs it (`immergrow::runner`), printing per stage and step the Newton iterations, the
//!    active contact points and force, and the volumes; VTK in `out/image_growth/`.
//!
//!   cargo run --release --example image_growth [-- --n 16 --stages 2]

use immergrow::geometry::image::{write_nifti, VoxelImage};
use immergrow::runner::{run, RunEvent};
use immergrow::scene::Scene;
use std::path::PathBuf;

/// Voxels per axis and their size.
const VOXELS: usize = 48;
const VOXEL: f64 = 0.025;

/// The phantom's gray value at x, noise-free: 1 in the union of the two ellipsoids.
fn inside(x: [f64; 3]) -> bool {
    let e = |c: [f64; 3], a: [f64; 3]| {
        ((x[0] - c[0]) / a[0]).powi(2) + ((x[1] - c[1]) / a[1]).powi(2) + ((x[2] - c[2]) / a[2]).powi(2) < 1.0
    };
    e([0.5, 0.55, 0.05], [0.34, 0.26, 0.26]) || e([0.8, 0.5, 0.05], [0.2, 0.16, 0.2])
}

fn phantom() -> Result<VoxelImage, Box<dyn std::error::Error>> {
    // xorshift noise with a fixed seed: the same image on every machine.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut noise = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut data = Vec::with_capacity(VOXELS.pow(3));
    for k in 0..VOXELS {
        for j in 0..VOXELS {
            for i in 0..VOXELS {
                let x = [i, j, k].map(|v| (v as f64 + 0.5) * VOXEL);
                let gray = if inside(x) { 1.0 } else { 0.0 };
                data.push((gray + 0.15 * noise()) as f32);
            }
        }
    }
    Ok(VoxelImage::new([VOXELS; 3], [VOXEL; 3], [0.5 * VOXEL; 3], data)?)
}

fn value_after(args: &[String], flag: &str) -> Result<Option<usize>, String> {
    match args.iter().position(|a| a == flag) {
        None => Ok(None),
        Some(i) => args
            .get(i + 1)
            .ok_or(format!("{flag} needs a value"))?
            .parse()
            .map(Some)
            .map_err(|_| format!("{flag}: not a count")),
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if std::env::var("RUST_LOG").is_ok() {
        immergrow::logging::init_from_env(log::LevelFilter::Info);
    }
    let n = value_after(&args, "--n")?.unwrap_or(16);
    let stages = value_after(&args, "--stages")?.unwrap_or(2);
    let dir = PathBuf::from("out/image_growth");
    std::fs::create_dir_all(&dir)?;
    let image_path = dir.join("phantom.nii.gz");
    write_nifti(&image_path, &phantom()?)?;
    let scene_text = format!(
        r#"# Written by `cargo run --example image_growth`: an organ-like phantom image grown against
# a rigid plane in stages.
[mesh]
min = [0.0, 0.0, 0.0]
max = [1.2, 1.2, 1.2]
cells = [{n}, {n}, {n}]
degree = 1

[geometry]
shape = "image"
path = "phantom.nii.gz"
threshold = 0.5
levelset = "average"

[material]
lambda = 10.0
mu = 1.0

[growth]
theta = "1.3"

[boundary]
fixed = ["z_min"]

[solver]
load_steps = 3

[stages]
count = {stages}

[contact]
penalty = 100.0

[[contact.obstacles]]
shape = "plane"
point = [0.0, 0.0, 0.36]
normal = [0.0, 0.0, -1.0]

[output]
vtk = true
probes = [[0.5, 0.55, 0.25], [0.8, 0.5, 0.2]]
"#
    );
    let scene_path = dir.join("organ.toml");
    std::fs::write(&scene_path, &scene_text)?;
    let scene = Scene::from_path(&scene_path)?;
    println!(
        "phantom {}^3 voxels of {VOXEL} -> {}; scene {}; {n}^3 Q1 cells, theta = 1.3 in {stages} stages, plane z > 0.36",
        VOXELS,
        image_path.display(),
        scene_path.display()
    );
    let summary = run(&scene, &dir, &mut |event| {
        if let RunEvent::Step { t, iterations, .. } = event {
            eprintln!("  load t = {t:.3} converged in {iterations} Newton iterations");
        }
    })?;
    println!(
        "{:>6} {:>6} {:>7} {:>7} {:>12} {:>12}",
        "stage", "t", "Newton", "active", "F_z", "penetration"
    );
    for s in &summary.steps {
        let c = s.contact.as_ref().ok_or("contact missing")?;
        println!(
            "{:>6} {:>6.3} {:>7} {:>7} {:>12.4e} {:>12.3e}",
            s.stage,
            s.t,
            s.residuals.len() - 1,
            c.active_points,
            c.force[2],
            c.max_penetration
        );
    }
    for s in &summary.stages {
        println!(
            "stage {}: volume {:.5} -> {:.5}, {:.2} s Newton, {:.2} s mapping",
            s.stage, s.volume.reference, s.volume.deformed, s.timings.newton, s.timings.mapping
        );
    }
    println!(
        "{} dofs in the last stage; total {:.1} s; files in {}",
        summary.dofs,
        summary.timings.total,
        dir.display()
    );
    Ok(())
}
