//! A run killed with SIGKILL loses nothing: `summary.json` describes every converged step,
//! and `immergrow run --resume` continues from the checkpoint to the results of the
//! uninterrupted run, bit for bit. Exit statuses: 0 complete, 1 failed, 2 bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A scratch directory removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("immergrow-kill-{name}-{}", std::process::id()));
        std::fs::remove_dir_all(&dir).ok();
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.0).ok();
    }
}

/// Two stages of three load steps each (the mapping's level set and reference map are part
/// of the state from the fourth step on).
const SCENE: &str = "[mesh]\ncells = [8, 8, 8]\n[quadrature]\norder = 3\n\
    [boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n[solver]\nload_steps = 3\n[stages]\ncount = 2\n\
    [output]\nvtk = true\nprobes = [[1.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.5, 0.5, 0.0], [0.3, 0.2, 0.1]]\n";

fn program() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_immergrow"));
    c.stdout(Stdio::null()).stderr(Stdio::piped()).env("RUST_LOG", "warn");
    c
}

fn summary(dir: &Path) -> Option<serde_json::Value> {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).ok()?).ok()
}

fn steps_on_disk(dir: &Path) -> usize {
    summary(dir).map_or(0, |s| s["steps"].as_array().map_or(0, Vec::len))
}

/// Starts a run (or a resume) and kills it with SIGKILL once its summary shows `after`
/// converged steps, i.e. in step `after + 1`. Returns the steps on disk after the kill.
fn kill_in_step(scene: &Path, out: &Path, resume: bool, after: usize) -> usize {
    let mut command = program();
    command.args(["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    if resume {
        command.arg("--resume");
    }
    let mut child = command.spawn().unwrap();
    let deadline = Instant::now() + Duration::from_secs(300);
    while steps_on_disk(out) < after {
        assert!(Instant::now() < deadline, "the run did not reach step {after}");
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended ({status}) before it was killed");
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    child.kill().unwrap(); // SIGKILL
    let status = child.wait().unwrap();
    assert!(!status.success(), "killed: {status}");
    let on_disk = steps_on_disk(out);
    eprintln!("killed ({status}) with {on_disk} converged steps on disk");
    on_disk
}

/// Every probe value and every residual, as their bits.
fn results(s: &serde_json::Value) -> Vec<u64> {
    let mut bits = Vec::new();
    let mut push = |v: &serde_json::Value| {
        let mut stack = vec![v];
        while let Some(v) = stack.pop() {
            match v {
                serde_json::Value::Number(n) => bits.push(n.as_f64().unwrap().to_bits()),
                serde_json::Value::Array(a) => stack.extend(a.iter().rev()),
                _ => {}
            }
        }
    };
    for p in s["probes"].as_array().unwrap() {
        for key in ["displacement", "theta", "cauchy_stress"] {
            push(&p[key]);
        }
    }
    for step in s["steps"].as_array().unwrap() {
        push(&step["residuals"]);
        push(&step["t"]);
    }
    push(&s["volume"]["deformed"]);
    bits
}

#[test]
fn a_run_killed_twice_and_resumed_ends_as_the_uninterrupted_run() {
    let dir = Scratch::new("twice");
    let scene = dir.0.join("scene.toml");
    std::fs::write(&scene, SCENE).unwrap();

    let whole = dir.0.join("whole");
    let out = program()
        .args(["run", scene.to_str().unwrap(), "--out", whole.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let reference = summary(&whole).unwrap();
    assert_eq!(reference["status"], "complete");
    assert_eq!(reference["steps"].as_array().unwrap().len(), 6);

    // Killed in its third step: the two converged steps are described on disk.
    let killed = dir.0.join("killed");
    let on_disk = kill_in_step(&scene, &killed, false, 2);
    let partial = summary(&killed).unwrap();
    assert_eq!(partial["status"], "running");
    assert!((2..6).contains(&on_disk), "{on_disk} steps on disk");
    for k in 1..=on_disk {
        assert!(killed.join(format!("cells_{k:04}.vtu")).exists(), "step {k}'s cells");
    }
    assert!(killed.join("checkpoint.bin").exists());
    // Resumed, and killed again in stage 2 (the fifth step), then resumed to the end.
    let on_disk = kill_in_step(&scene, &killed, true, 4);
    assert!((4..6).contains(&on_disk), "{on_disk} steps on disk");
    let out = program()
        .args([
            "run",
            scene.to_str().unwrap(),
            "--out",
            killed.to_str().unwrap(),
            "--resume",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let resumed = summary(&killed).unwrap();
    assert_eq!(resumed["status"], "complete");
    assert_eq!(resumed["stages"].as_array().unwrap().len(), 2);
    assert_eq!(results(&resumed), results(&reference), "the resumed run differs");
    assert!(killed.join("cells_0006.vtu").exists());
    let pvd = std::fs::read_to_string(killed.join("steps.pvd")).unwrap();
    for k in 1..=6 {
        assert_eq!(pvd.matches(&format!("cells_{k:04}.vtu")).count(), 1, "{pvd}");
    }
}

#[test]
fn resuming_another_scene_or_without_a_checkpoint_is_bad_input() {
    let dir = Scratch::new("refused");
    let scene = dir.0.join("scene.toml");
    let small = "[mesh]\ncells = [4, 4, 4]\n[boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n\
                 [solver]\nload_steps = 2\n[output]\nvtk = false\n";
    std::fs::write(&scene, small).unwrap();
    let out_dir = dir.0.join("out");
    let args = |resume: bool| {
        let mut a = vec!["run", scene.to_str().unwrap(), "--out", out_dir.to_str().unwrap()];
        if resume {
            a.push("--resume");
        }
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    // No checkpoint yet.
    let out = program().args(args(true)).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("checkpoint") && stderr.contains("checkpoint.bin"),
        "{stderr}"
    );
    let out = program().args(args(false)).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    // The scene changed (another growth): refused, and nothing is overwritten.
    let before = std::fs::read(out_dir.join("summary.json")).unwrap();
    std::fs::write(&scene, format!("{small}[growth]\ntheta = \"1.2\"\n")).unwrap();
    let out = program().args(args(true)).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("another scene"), "{stderr}");
    assert_eq!(std::fs::read(out_dir.join("summary.json")).unwrap(), before);
    // A damaged checkpoint: refused with the reason.
    let path = out_dir.join("checkpoint.bin");
    let mut bytes = std::fs::read(&path).unwrap();
    bytes.truncate(bytes.len() / 2);
    std::fs::write(&path, bytes).unwrap();
    std::fs::write(&scene, small).unwrap();
    let out = program().args(args(true)).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("damaged"));
}

#[test]
fn a_failed_run_exits_with_1_and_its_summary_says_why() {
    let dir = Scratch::new("failed");
    let scene = dir.0.join("scene.toml");
    // One Newton iteration per step cannot converge the growing ball: the run fails after
    // its cut-backs, with a summary.
    std::fs::write(
        &scene,
        "[mesh]\ncells = [4, 4, 4]\n[boundary]\nsymmetry = [\"x_min\", \"y_min\", \"z_min\"]\n\
         [solver]\nload_steps = 1\nmax_iterations = 1\npredictor = \"none\"\n[output]\nvtk = false\n",
    )
    .unwrap();
    let out_dir = dir.0.join("out");
    let out = program()
        .args(["run", scene.to_str().unwrap(), "--out", out_dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
    let s = summary(&out_dir).unwrap();
    assert_eq!(s["status"], "failed");
    assert!(
        s["failure"].as_str().unwrap().contains("not converge"),
        "{}",
        s["failure"]
    );
}
