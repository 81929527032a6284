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

/// Decompresses a (possibly multi-member) gzip stream read from `path`.
pub(super) fn gunzip(path: &Path, compressed: &[u8]) -> Result<Vec<u8>, ImageError> {
    let mut out = Vec::new();
    MultiGzDecoder::new(compressed)
        .read_to_end(&mut out)
        .map_err(|source| ImageError::Decompress {
            path: path.to_path_buf(),
            source,
        })?;
    Ok(out)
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
                gunzip(file.path(), &stored).unwrap()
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
    fn missing_file_is_an_io_error_naming_the_path() {
        let file = TempFile::new("missing.nii");
        let err = read_file(file.path()).unwrap_err();
        assert!(matches!(err, ImageError::Io { .. }));
        assert!(err.to_string().contains("missing.nii"), "{err}");
    }
}
