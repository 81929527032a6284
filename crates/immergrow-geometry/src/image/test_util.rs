//! Test helpers: unique temporary file paths that are removed on drop.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// A unique path in the system temp directory; the file (if created) is removed on drop.
pub(crate) struct TempFile(PathBuf);

impl TempFile {
    /// A fresh path whose file name ends with `suffix` (e.g. "round-trip.nii.gz").
    pub(crate) fn new(suffix: &str) -> Self {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let name = format!("immergrow-image-test-{}-{n}-{suffix}", std::process::id());
        Self(std::env::temp_dir().join(name))
    }

    /// The path.
    pub(crate) fn path(&self) -> &Path {
        &self.0
    }

    /// Writes `bytes` to the path, replacing any previous content.
    pub(crate) fn write(&self, bytes: &[u8]) {
        std::fs::write(&self.0, bytes).expect("writing test file");
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// Gzip-compresses `bytes` in memory.
pub(crate) fn gzip(bytes: &[u8]) -> Vec<u8> {
    use std::io::Write;
    let mut encoder = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    encoder.write_all(bytes).expect("in-memory gzip");
    encoder.finish().expect("in-memory gzip")
}
