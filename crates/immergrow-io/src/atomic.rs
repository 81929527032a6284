//! Atomic file writes: readers (ParaView watching a growing time series, a crashed run's
//! last output) see either the old file or the complete new one, never a partial file.
//!
//! The content goes to a temporary file in the target's directory (same file system, so
//! the final rename is atomic on POSIX systems), is flushed to disk, and is then renamed
//! over the target. On any error the temporary file is removed.

use crate::IoError;
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Distinguishes temporary files of concurrent writes from the same process.
static TEMPORARY_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes the file `path` atomically with the content produced by `body`.
///
/// The temporary file is `.<file name>.<process id>.<counter>.tmp` beside `path`; the
/// directory must exist. An existing file at `path` is replaced.
///
/// # Errors
/// [`IoError::NotAFile`] if `path` has no file name; [`IoError::Write`] (naming `path`) if
/// creating, writing, syncing or renaming fails, including errors returned by `body`.
pub fn write_atomically(
    path: impl AsRef<Path>,
    body: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), IoError> {
    let path = path.as_ref();
    let temporary = temporary_path(path)?;
    let result = write_and_rename(&temporary, path, body);
    if result.is_err() {
        // The temporary file may not exist (creation failed); nothing else to report.
        let _ = std::fs::remove_file(&temporary);
    }
    result.map_err(|source| IoError::Write {
        path: path.to_path_buf(),
        source,
    })?;
    log::debug!("wrote {}", path.display());
    Ok(())
}

/// The temporary file beside `path`.
fn temporary_path(path: &Path) -> Result<PathBuf, IoError> {
    let name = path.file_name().ok_or_else(|| IoError::NotAFile {
        path: path.to_path_buf(),
    })?;
    let count = TEMPORARY_COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut temporary_name = std::ffi::OsString::from(".");
    temporary_name.push(name);
    temporary_name.push(format!(".{}.{count}.tmp", std::process::id()));
    Ok(path.with_file_name(temporary_name))
}

/// Creates `temporary` (which must not exist), fills it, syncs it and renames it to `path`.
fn write_and_rename(
    temporary: &Path,
    path: &Path,
    body: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let file = OpenOptions::new().write(true).create_new(true).open(temporary)?;
    let mut writer = BufWriter::new(file);
    body(&mut writer)?;
    let file: File = writer.into_inner().map_err(|e| e.into_error())?;
    file.sync_all()?;
    drop(file);
    std::fs::rename(temporary, path)
}
