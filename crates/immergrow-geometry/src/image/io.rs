//! File access shared by the image readers and writers: whole-file reads, gzip
//! detection and decompression, atomic writes.

use super::ImageError;
use flate2::read::MultiGzDecoder;
use flate2::write::GzEncoder;
use flate2::Compression;
use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

fn io_error(path: &Path, source: std::io::Error) -> ImageError {
    ImageError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// All bytes of the file at `path`, as stored (no decompression).
pub(super) fn read_file(path: &Path) -> Result<Vec<u8>, ImageError> {
    fs::read(path).map_err(|e| io_error(path, e))
}

/// True if `bytes` starts with the gzip magic `1f 8b`.
pub(super) fn is_gzip(bytes: &[u8]) -> bool {
    bytes.starts_with(&[0x1f, 0x8b])
}

/// A (possibly multi-member) gzip stream read from `path`, decompressed in steps so that no
/// more is held than the reader asks for: the memory follows the sizes the reader has
/// checked, not the stream (a small file may inflate a thousandfold).
pub(super) struct Gunzip<'a> {
    path: &'a Path,
    decoder: MultiGzDecoder<&'a [u8]>,
    /// Decompressed bytes so far (kept or skipped).
    total: u64,
}

impl<'a> Gunzip<'a> {
    /// The stream of `compressed`, read from `path`.
    pub(super) fn new(path: &'a Path, compressed: &'a [u8]) -> Self {
        Self {
            path,
            decoder: MultiGzDecoder::new(compressed),
            total: 0,
        }
    }

    fn error(&self, source: std::io::Error) -> ImageError {
        ImageError::Decompress {
            path: self.path.to_path_buf(),
            source,
        }
    }

    /// Appends decompressed bytes to `out` until it holds `len` bytes or the stream ends.
    pub(super) fn fill(&mut self, out: &mut Vec<u8>, len: u64) -> Result<(), ImageError> {
        let want = len.saturating_sub(out.len() as u64);
        let got = (&mut self.decoder)
            .take(want)
            .read_to_end(out)
            .map_err(|e| self.error(e))?;
        self.total += got as u64;
        Ok(())
    }

    /// Decompresses the rest of the stream without keeping it (which checks its integrity)
    /// and returns the stream's whole decompressed length.
    pub(super) fn finish(mut self) -> Result<u64, ImageError> {
        let rest = std::io::copy(&mut self.decoder, &mut std::io::sink()).map_err(|e| self.error(e))?;
        Ok(self.total + rest)
    }
}

/// Writes `bytes` (gzip-compressed if `gzip`) to `path` atomically: the data go to a
/// fresh temporary file in the same directory, are synced, and the file is renamed over
/// `path`. On failure the temporary file is removed and `path` is untouched.
pub(super) fn write_atomic(path: &Path, bytes: &[u8], gzip: bool) -> Result<(), ImageError> {
    let tmp = temp_sibling(path)?;
    let result = write_new_file(&tmp, bytes, gzip)
        .and_then(|()| fs::rename(&tmp, path))
        .map_err(|e| io_error(path, e));
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// A not-yet-existing path next to `path`, e.g. `dir/.name.1234.0.tmp`.
fn temp_sibling(path: &Path) -> Result<PathBuf, ImageError> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = path.file_name().ok_or_else(|| ImageError::Invalid {
        reason: format!("{}: not a file path", path.display()),
    })?;
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp_name = format!(".{}.{}.{n}.tmp", name.to_string_lossy(), std::process::id());
    Ok(path.with_file_name(tmp_name))
}

fn write_new_file(tmp: &Path, bytes: &[u8], gzip: bool) -> std::io::Result<()> {
    let file = OpenOptions::new().write(true).create_new(true).open(tmp)?;
    let file = if gzip {
        let mut encoder = GzEncoder::new(BufWriter::new(file), Compression::default());
        encoder.write_all(bytes)?;
        finish_buffered(encoder.finish()?)?
    } else {
        let mut writer = BufWriter::new(file);
        writer.write_all(bytes)?;
        finish_buffered(writer)?
    };
    file.sync_all()
}

fn finish_buffered(writer: BufWriter<File>) -> std::io::Result<File> {
    writer.into_inner().map_err(|e| e.into_error())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::test_util::TempFile;

    #[test]
    fn write_atomic_round_trips_plain_and_gzip_and_leaves_no_temp_files() {
        for gzip in [false, true] {
            let file = TempFile::new(if gzip { "atomic.bin.gz" } else { "atomic.bin" });
            write_atomic(file.path(), b"hello voxels", gzip).unwrap();
            let stored = read_file(file.path()).unwrap();
            assert_eq!(is_gzip(&stored), gzip);
            let bytes = if gzip {
                let mut out = Vec::new();
                Gunzip::new(file.path(), &stored).fill(&mut out, u64::MAX).unwrap();
                out
            } else {
                stored
            };
            assert_eq!(bytes, b"hello voxels");
            let dir = file.path().parent().unwrap();
            let stem = file.path().file_name().unwrap().to_string_lossy().into_owned();
            let leftovers = fs::read_dir(dir)
                .unwrap()
                .filter_map(|e| e.ok())
                .filter(|e| {
                    let n = e.file_name().to_string_lossy().into_owned();
                    n.starts_with(&format!(".{stem}.")) && n.ends_with(".tmp")
                })
                .count();
            assert_eq!(leftovers, 0);
        }
    }

    #[test]
    fn write_atomic_into_a_missing_directory_is_an_io_error_naming_the_path() {
        let file = TempFile::new("no-such-dir");
        let path = file.path().join("image.nii");
        let err = write_atomic(&path, b"x", false).unwrap_err();
        assert!(matches!(err, ImageError::Io { .. }));
        assert!(err.to_string().contains("image.nii"), "{err}");
    }

    #[test]
    fn gunzip_keeps_what_is_asked_for_and_counts_and_checks_the_rest() {
        let data: Vec<u8> = (0..100_000u32).map(|i| (i % 251) as u8).collect();
        let packed = crate::image::test_util::gzip(&data);
        let path = Path::new("stream.gz");
        let mut stream = Gunzip::new(path, &packed);
        let mut kept = Vec::new();
        stream.fill(&mut kept, 10).unwrap();
        assert_eq!(kept, &data[..10]);
        stream.fill(&mut kept, 300).unwrap();
        assert_eq!(kept, &data[..300]);
        assert_eq!(stream.finish().unwrap(), data.len() as u64);
        // A stream shorter than asked for gives what it has.
        let mut all = Vec::new();
        Gunzip::new(path, &packed).fill(&mut all, 1 << 40).unwrap();
        assert_eq!(all, data);
        // Damage after the kept part is found by `finish`, and names the file.
        let mut bad = packed.clone();
        let at = bad.len() - 6;
        bad[at] ^= 0x5a;
        let mut stream = Gunzip::new(path, &bad);
        stream.fill(&mut Vec::new(), 10).unwrap();
        let err = stream.finish().unwrap_err();
        assert!(matches!(err, ImageError::Decompress { .. }), "{err:?}");
        assert!(err.to_string().contains("stream.gz"), "{err}");
    }

    #[test]
    fn missing_file_is_an_io_error_naming_the_path() {
        let file = TempFile::new("missing.nii");
        let err = read_file(file.path()).unwrap_err();
        assert!(matches!(err, ImageError::Io { .. }));
        assert!(err.to_string().contains("missing.nii"), "{err}");
    }
}
