//! Checkpoints: after every converged load step a run writes what it needs to go on from
//! there (`DIR/checkpoint.bin`, atomically), so that `immergrow run SCENE --out DIR --resume`
//! continues a run that was killed, bit for bit on the path the uninterrupted run takes.
//!
//! A checkpoint holds the stage, the load stepping's position (load parameter, nominal steps
//! done, next increment, cut-backs, the previous state for the extrapolation), the
//! displacement, the contact multipliers, from the second stage on the mapped level set and
//! the map to the original configuration, the probes' current reference positions, and the
//! summary and output lists so far. It is tagged with a hash of the scene (every key but
//! `output.dir`, which `--out` may change) and of the program version: a checkpoint of
//! another scene is refused.
//!
//! **Format** (little-endian): the magic `IMGRCKP1`; the length (u64) and the text of a JSON
//! header ([`Header`]); the arrays the header lists, as raw f64 in its order (bit-exact);
//! the FNV-1a 64 hash of everything before it (u64). The reader checks the magic, that
//! every length fits the file before it allocates, and the hash, so a truncated or altered
//! file is an error that says so, never a wrong state.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The file name of a run's checkpoint in its output directory.
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";

/// The first bytes of a checkpoint file.
const MAGIC: &[u8; 8] = b"IMGRCKP1";

/// A checkpoint file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// Reading failed (a missing file included).
    #[error("cannot read the checkpoint {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not a whole checkpoint of this format.
    #[error("the checkpoint {path} is damaged or not a checkpoint: {reason}")]
    Damaged {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The checkpoint belongs to another scene or program version.
    #[error(
        "the checkpoint {path} was written for another scene or program version (hash {found}, this scene and \
         version {expected}); resume only with the scene the run started with, or start afresh without --resume"
    )]
    OtherScene {
        /// The file.
        path: PathBuf,
        /// The hash of this scene.
        expected: String,
        /// The hash in the file.
        found: String,
    },
}

/// The load stepping's position within a stage (see `immergrow_solver::LoadPosition`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Position {
    /// Load parameter of the stage reached.
    pub t: f64,
    /// Nominal load steps of the stage completed.
    pub completed: usize,
    /// The next load increment.
    pub increment: f64,
    /// Cut-backs used in the stage.
    pub cutbacks: usize,
    /// The increment of the last step, when the previous state is stored.
    pub previous_increment: Option<f64>,
}

/// The JSON header of a checkpoint file.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Header {
    /// Hash of the scene and the program version (hex).
    pub scene_hash: String,
    /// The stage the state belongs to, from 1.
    pub stage: usize,
    /// Where its load stepping stands.
    pub position: Position,
    /// The summary so far (as `summary.json` holds it).
    pub summary: serde_json::Value,
    /// The output series so far: (time, part, file).
    pub collection: Vec<(f64, usize, String)>,
    /// Files written so far.
    pub files: Vec<String>,
    /// The arrays that follow the header, by name and length, in order.
    pub arrays: Vec<(String, usize)>,
}

/// A run's state after a converged load step.
#[derive(Debug, Clone)]
pub struct Checkpoint {
    /// The header.
    pub header: Header,
    /// The named arrays (see [`Checkpoint::array`]).
    pub arrays: Vec<(String, Vec<f64>)>,
}

impl Checkpoint {
    /// The array named `name`, if stored.
    pub fn array(&self, name: &str) -> Option<&[f64]> {
        self.arrays.iter().find(|(n, _)| n == name).map(|(_, v)| v.as_slice())
    }

    /// Writes the checkpoint to `path` atomically.
    pub fn write(&self, path: &Path) -> Result<(), immergrow_io::IoError> {
        let mut header = self.header.clone();
        header.arrays = self.arrays.iter().map(|(n, v)| (n.clone(), v.len())).collect();
        let text = serde_json::to_vec(&header).map_err(|e| immergrow_io::IoError::Write {
            path: path.to_path_buf(),
            source: std::io::Error::other(e),
        })?;
        let mut bytes =
            Vec::with_capacity(24 + text.len() + 8 * self.arrays.iter().map(|(_, v)| v.len()).sum::<usize>());
        bytes.extend_from_slice(MAGIC);
        bytes.extend_from_slice(&(text.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&text);
        for (_, values) in &self.arrays {
            for v in values {
                bytes.extend_from_slice(&v.to_le_bytes());
            }
        }
        let hash = fnv1a(&bytes);
        immergrow_io::atomic::write_atomically(path, |w: &mut dyn std::io::Write| {
            w.write_all(&bytes)?;
            w.write_all(&hash.to_le_bytes())
        })
    }

    /// Reads and checks the checkpoint at `path` (see the module docs).
    pub fn read(path: &Path) -> Result<Self, CheckpointError> {
        let bytes = std::fs::read(path).map_err(|source| CheckpointError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let damaged = |reason: String| CheckpointError::Damaged {
            path: path.to_path_buf(),
            reason,
        };
        if bytes.len() < MAGIC.len() + 16 || &bytes[..MAGIC.len()] != MAGIC {
            return Err(damaged("it does not start with the checkpoint magic".into()));
        }
        let (body, trailer) = bytes.split_at(bytes.len() - 8);
        let stored = u64::from_le_bytes(trailer.try_into().expect("8 bytes"));
        if fnv1a(body) != stored {
            return Err(damaged(format!(
                "its content hash does not match ({} bytes; truncated or altered)",
                bytes.len()
            )));
        }
        let mut at = MAGIC.len();
        let header_len = u64::from_le_bytes(body[at..at + 8].try_into().expect("8 bytes"));
        at += 8;
        let header_len = usize::try_from(header_len)
            .ok()
            .filter(|&n| n <= body.len() - at)
            .ok_or_else(|| damaged(format!("its header length {header_len} exceeds the file")))?;
        let header: Header = serde_json::from_slice(&body[at..at + header_len])
            .map_err(|e| damaged(format!("its header does not parse: {e}")))?;
        at += header_len;
        let mut arrays = Vec::with_capacity(header.arrays.len());
        for (name, len) in &header.arrays {
            let bytes_needed = len
                .checked_mul(8)
                .filter(|&n| n <= body.len() - at)
                .ok_or_else(|| damaged(format!("the array `{name}` of {len} values exceeds the file")))?;
            let values = body[at..at + bytes_needed]
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
                .collect();
            at += bytes_needed;
            arrays.push((name.clone(), values));
        }
        if at != body.len() {
            return Err(damaged(format!("{} bytes after the last array", body.len() - at)));
        }
        Ok(Self { header, arrays })
    }

    /// Checks that the checkpoint belongs to the scene with hash `expected`.
    pub fn check_scene(&self, path: &Path, expected: u64) -> Result<(), CheckpointError> {
        let expected = format!("{expected:016x}");
        if self.header.scene_hash != expected {
            return Err(CheckpointError::OtherScene {
                path: path.to_path_buf(),
                expected,
                found: self.header.scene_hash.clone(),
            });
        }
        Ok(())
    }
}

/// The hash a checkpoint is tagged with: FNV-1a 64 of the program version and of the scene
/// written back as TOML with `output.dir` emptied (the directory `--out` may change).
pub fn scene_hash(scene: &crate::scene::Scene) -> u64 {
    let mut scene = scene.clone();
    scene.output.dir = PathBuf::new();
    // A scene that cannot be written as TOML (no valid scene) still hashes, by its Debug form.
    let written = scene.to_toml_string().unwrap_or_else(|_| format!("{scene:?}"));
    let text = format!("immergrow {}\n{written}", env!("CARGO_PKG_VERSION"));
    fnv1a(text.as_bytes())
}

/// FNV-1a, 64 bit.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Checkpoint {
        Checkpoint {
            header: Header {
                scene_hash: format!("{:016x}", 42u64),
                stage: 2,
                position: Position {
                    t: 0.5,
                    completed: 1,
                    increment: 0.25,
                    cutbacks: 1,
                    previous_increment: Some(0.25),
                },
                summary: serde_json::json!({"status": "running"}),
                collection: vec![(0.5, 0, "cells_0001.vtu".into())],
                files: vec!["cells_0001.vtu".into()],
                arrays: Vec::new(),
            },
            arrays: vec![
                ("u".into(), vec![0.1, -0.0, f64::MIN_POSITIVE, 1.0 / 3.0]),
                ("empty".into(), Vec::new()),
                ("probes".into(), vec![f64::NAN, 2.0]),
            ],
        }
    }

    #[test]
    fn a_checkpoint_reads_back_bit_for_bit() {
        let dir = std::env::temp_dir().join(format!("immergrow-checkpoint-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(CHECKPOINT_FILE);
        let c = sample();
        c.write(&path).unwrap();
        let back = Checkpoint::read(&path).unwrap();
        assert_eq!(back.header.stage, 2);
        assert_eq!(back.header.position, c.header.position);
        for ((n, a), (m, b)) in c.arrays.iter().zip(&back.arrays) {
            assert_eq!(n, m);
            assert_eq!(a.len(), b.len());
            assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()), "{n}");
        }
        assert!(back.check_scene(&path, 42).is_ok());
        assert!(matches!(
            back.check_scene(&path, 43),
            Err(CheckpointError::OtherScene { .. })
        ));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_damaged_checkpoint_is_an_error_that_says_so() {
        let dir = std::env::temp_dir().join(format!("immergrow-checkpoint-damaged-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(CHECKPOINT_FILE);
        sample().write(&path).unwrap();
        let good = std::fs::read(&path).unwrap();
        // Every truncation and a bit flip at every byte: an error, never a state.
        for len in 0..good.len() {
            std::fs::write(&path, &good[..len]).unwrap();
            assert!(Checkpoint::read(&path).is_err(), "truncated to {len}");
        }
        for at in 0..good.len() {
            let mut bad = good.clone();
            bad[at] ^= 0x10;
            std::fs::write(&path, &bad).unwrap();
            let e = Checkpoint::read(&path).unwrap_err();
            assert!(e.to_string().contains("checkpoint"), "{e}");
        }
        std::fs::remove_file(&path).ok();
        assert!(matches!(Checkpoint::read(&path), Err(CheckpointError::Read { .. })));
        std::fs::remove_dir_all(&dir).ok();
    }
}
