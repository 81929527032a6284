//! The fuzz driver of the scene reader and the voxel-image readers in its long form: random
//! mutations and grammar scenes, damaged NIfTI, gzip and raw files, for a given time per
//! family, then a table of the inputs tried, accepted, rejected by kind of error, and
//! crashed.
//!
//! ```text
//! cargo run --release --example fuzz_inputs -- --seconds 600 [--family scenes|images|all] [--seed N]
//! ```
//!
//! Exit status 1 when an input crashed or an error did not name its place (the inputs are
//! printed after the table). The driver is `crates/immergrow/tests/fuzz/mod.rs`, whose short
//! form runs in `cargo test -p immergrow --test fuzz_inputs`.

#[path = "../crates/immergrow/tests/fuzz/mod.rs"]
mod fuzz;

use std::process::ExitCode;
use std::time::{Duration, Instant};

#[global_allocator]
static ALLOCATOR: fuzz::Tracking = fuzz::Tracking;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut seconds = 60.0;
    let mut family = "all".to_string();
    let mut seed = 1u64;
    let mut i = 0;
    while i < args.len() {
        let value = args.get(i + 1).cloned().unwrap_or_default();
        match args[i].as_str() {
            "--seconds" => seconds = value.parse().unwrap_or(seconds),
            "--family" => family = value,
            "--seed" => seed = value.parse().unwrap_or(seed),
            other => {
                eprintln!("unknown argument {other:?}; usage: fuzz_inputs [--seconds S] [--family scenes|images|all] [--seed N]");
                return ExitCode::from(2);
            }
        }
        i += 2;
    }
    let budget = fuzz::Budget {
        inputs: u64::MAX,
        time: Duration::from_secs_f64(seconds),
    };
    let mut tallies = Vec::new();
    if matches!(family.as_str(), "scenes" | "all") {
        let start = Instant::now();
        tallies.extend(fuzz::fuzz_scenes(seed, budget));
        eprintln!("scenes: {:.0} s", start.elapsed().as_secs_f64());
    }
    if matches!(family.as_str(), "images" | "all") {
        let start = Instant::now();
        tallies.extend(fuzz::fuzz_images(seed, budget));
        eprintln!("images: {:.0} s", start.elapsed().as_secs_f64());
    }
    println!("seed {seed}, {seconds} s per family\n");
    print!("{}", fuzz::table(&tallies));
    for t in &tallies {
        println!(
            "\nslowest {} input ({:.3} s):\n{}",
            t.kind,
            t.slowest.as_secs_f64(),
            t.slowest_input
        );
    }
    let findings = fuzz::findings(&tallies);
    if findings.is_empty() {
        println!("\nno crash, every error names its place");
        ExitCode::SUCCESS
    } else {
        println!("\n{findings}");
        ExitCode::FAILURE
    }
}
