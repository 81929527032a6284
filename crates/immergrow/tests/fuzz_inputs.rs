//! The fuzz driver of `tests/fuzz` in its short form (fixed seeds, a few hundred inputs of
//! each kind, a few seconds): every scene and image input gives `Ok` or an error that names
//! its place, without a panic, and no input allocates beyond the driver's bound. The long
//! form is the example `fuzz_inputs`. Also the regressions on memory that the driver's
//! allocation tracking makes testable.

mod fuzz;

use fuzz::{Budget, Tally};
use immergrow::geometry::image::{read_nifti, write_nifti, VoxelImage};
use immergrow::scene::Scene;
use std::sync::{Mutex, MutexGuard};
use std::time::Duration;

#[global_allocator]
static ALLOCATOR: fuzz::Tracking = fuzz::Tracking;

/// The allocation counters are global: the tests of this file run one at a time.
static SERIAL: Mutex<()> = Mutex::new(());

fn serial() -> MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

#[track_caller]
fn assert_clean(tallies: &[Tally], at_least: u64) {
    let table = fuzz::table(tallies);
    eprintln!("{table}");
    for t in tallies {
        assert!(t.tried >= at_least, "too few {} inputs:\n{table}", t.kind);
        assert!(t.ok + t.errors.values().sum::<u64>() > 0, "{table}");
    }
    assert!(tallies.iter().all(Tally::clean), "{table}\n{}", fuzz::findings(tallies));
}

#[test]
fn the_scene_reader_gives_ok_or_a_placed_error_for_every_fuzzed_scene() {
    let _serial = serial();
    let budget = Budget {
        inputs: 200,
        time: Duration::from_secs(3),
    };
    let tallies = fuzz::fuzz_scenes(0x5eed, budget);
    assert_clean(&tallies, 30);
    // The inputs reach validation, not only the TOML reader.
    let errors = |kind: &str| {
        tallies
            .iter()
            .map(|t| t.errors.get(kind).copied().unwrap_or(0))
            .sum::<u64>()
    };
    assert!(
        errors("InvalidValue") > 0 && errors("Syntax") > 0,
        "{}",
        fuzz::table(&tallies)
    );
    assert!(
        tallies.iter().map(|t| t.ok).sum::<u64>() > 0,
        "{}",
        fuzz::table(&tallies)
    );
}

#[test]
fn the_image_readers_give_ok_or_a_placed_error_for_every_fuzzed_file() {
    let _serial = serial();
    let budget = Budget {
        inputs: 400,
        time: Duration::from_secs(2),
    };
    let tallies = fuzz::fuzz_images(0x1a6e, budget);
    assert_clean(&tallies, 100);
    assert!(tallies.iter().all(|t| t.ok > 0), "{}", fuzz::table(&tallies));
}

#[test]
fn a_gzipped_image_with_more_data_than_its_header_says_is_not_held_in_memory() {
    let _serial = serial();
    let dir = fuzz::Scratch::new("inflating");
    let small = dir.path().join("small.nii");
    write_nifti(&small, &fuzz::ball_image(4, 0.25)).unwrap();
    let mut bytes = std::fs::read(&small).unwrap();
    // 64 MB of zeros after the voxel data: some 64 kB of gzip.
    bytes.resize(bytes.len() + (64 << 20), 0);
    let path = dir.path().join("inflating.nii.gz");
    std::fs::write(&path, fuzz::gzip(&bytes)).unwrap();
    drop(bytes);
    let _ = fuzz::take_largest();
    let _ = fuzz::take_peak();
    let image = read_nifti(&path).unwrap();
    let (largest, peak) = (fuzz::take_largest(), fuzz::take_peak());
    assert_eq!(image.dims(), [4; 3]);
    // The header says 352 + 256 bytes: nothing near the stream's 64 MB is kept.
    assert!(
        largest < 1 << 20 && peak < 4 << 20,
        "largest allocation {largest}, peak {peak}"
    );
}

#[test]
fn image_parts_that_name_one_file_share_one_copy_of_it() {
    let _serial = serial();
    let dir = fuzz::Scratch::new("shared");
    // 64³ voxels: 1 MB of f32 data.
    let image = VoxelImage::from_fn([64; 3], [1.0 / 64.0; 3], [0.0; 3], |x| (x[0] + x[1] + x[2]) as f32).unwrap();
    let path = dir.path().join("ramp.nii");
    write_nifti(&path, &image).unwrap();
    drop(image);
    let part = format!(
        "{{ shape = \"image\", path = \"{}\", threshold = 1.5 }}",
        path.display()
    );
    let parts = vec![part; 40].join(", ");
    let text = format!(
        "[mesh]\ncells = [4, 4, 4]\n[geometry]\nshape = \"union\"\nparts = [{parts}]\n[boundary]\nfixed = [\"x_min\"]\n"
    );
    let before = fuzz::live_bytes();
    let _ = fuzz::take_peak();
    let scene = Scene::from_toml_str(&text, "shared.toml").unwrap_or_else(|e| panic!("{e}"));
    let level_set = scene.level_set().unwrap();
    let peak = fuzz::take_peak().saturating_sub(before);
    drop(level_set);
    // One copy of the 1 MB image (and the file's bytes while it is read), not 40.
    assert!(peak < 8 << 20, "{peak} bytes at the peak for 40 parts of a 1 MB image");
}
