//! ParaView collections (`.pvd`): a time series of dataset files.

use super::xml::{escape, Real};
use crate::atomic::write_atomically;
use crate::IoError;
use std::io::Write;
use std::path::Path;

/// One dataset of a [`Collection`].
#[derive(Debug, Clone, PartialEq)]
pub struct CollectionEntry {
    /// The time (pseudo-time or load factor; the caller's unit) the file belongs to.
    pub time: f64,
    /// Part number: datasets with the same time and different parts are shown together
    /// (e.g. part 0 the background cells, part 1 the interface).
    pub part: usize,
    /// The dataset file, relative to the directory of the `.pvd` file (an absolute path
    /// also works but ties the output to its location).
    pub file: String,
}

/// A list of dataset files with their times, written as a ParaView `.pvd` file.
///
/// Rewrite it after every time step: the write is atomic, so ParaView can reload it while
/// the run continues.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Collection {
    entries: Vec<CollectionEntry>,
}

impl Collection {
    /// An empty collection.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `file` (relative to the `.pvd` file's directory) as part 0 at `time`.
    ///
    /// # Errors
    /// As [`Collection::push_part`].
    pub fn push(&mut self, time: f64, file: impl Into<String>) -> Result<(), IoError> {
        self.push_part(time, 0, file)
    }

    /// Adds `file` (relative to the `.pvd` file's directory) as part `part` at `time`.
    ///
    /// # Errors
    /// [`IoError::NonFinite`] if `time` is not finite; [`IoError::InvalidParameter`] if
    /// `file` is empty.
    pub fn push_part(&mut self, time: f64, part: usize, file: impl Into<String>) -> Result<(), IoError> {
        if !time.is_finite() {
            return Err(IoError::NonFinite {
                name: "time".into(),
                index: self.entries.len(),
                value: time,
            });
        }
        let file = file.into();
        if file.is_empty() {
            return Err(IoError::InvalidParameter {
                name: "file",
                reason: "the dataset file name is empty".into(),
            });
        }
        self.entries.push(CollectionEntry { time, part, file });
        Ok(())
    }

    /// The entries, in the order added.
    pub fn entries(&self) -> &[CollectionEntry] {
        &self.entries
    }

    /// Writes the collection as a `.pvd` file, atomically.
    ///
    /// # Errors
    /// As [`write_atomically`].
    pub fn write(&self, path: impl AsRef<Path>) -> Result<(), IoError> {
        write_atomically(path, |w| self.write_xml(w))
    }

    /// The XML document.
    fn write_xml(&self, w: &mut dyn Write) -> std::io::Result<()> {
        writeln!(w, r#"<?xml version="1.0"?>"#)?;
        writeln!(
            w,
            r#"<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">"#
        )?;
        writeln!(w, "  <Collection>")?;
        for entry in &self.entries {
            writeln!(
                w,
                r#"    <DataSet timestep="{}" group="" part="{}" file="{}"/>"#,
                Real(entry.time),
                entry.part,
                escape(&entry.file)
            )?;
        }
        writeln!(w, "  </Collection>")?;
        writeln!(w, "</VTKFile>")
    }
}
