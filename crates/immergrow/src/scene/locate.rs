//! Where keys and values sit in a scene file: dotted key paths, byte spans, line:column.
//!
//! The file is parsed once into toml's spanned document; every key and value is recorded
//! with its path (`geometry.parts[1].radius`), so that a deserialization error (which
//! carries a byte span) can be given its key, and a validation error (which knows its key)
//! can be given its line and column.

use super::error::{SceneError, SceneErrorKind};
use std::ops::Range;
use toml::de::{DeTable, DeValue};

/// One key (or array element) of the file.
#[derive(Debug, Clone)]
struct Entry {
    path: String,
    key: Option<Range<usize>>,
    value: Range<usize>,
    /// Tables are located but never quoted as values.
    is_table: bool,
}

/// The positions of every key and value of one scene file.
#[derive(Debug, Clone)]
pub(crate) struct Locator {
    text: String,
    line_starts: Vec<usize>,
    entries: Vec<Entry>,
}

/// Which part of a key's entry a problem points at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Anchor {
    /// The value (the default).
    Value,
    /// The key itself (unknown or misplaced keys).
    Key,
    /// A 1-based character column inside a string value (expression errors).
    InString(usize),
}

/// A problem of a scene, keyed by its path (`geometry.radius`) but found before its place in
/// the file is known: [`SceneProblem::into_error`] locates it with the file's [`Locator`].
#[derive(Debug, Clone)]
pub(crate) struct SceneProblem {
    pub kind: SceneErrorKind,
    pub key: String,
    /// The value as held by the scene, used when the file does not show it.
    pub value: Option<String>,
    pub message: String,
    pub anchor: Anchor,
}

impl SceneProblem {
    /// A problem with the value of `key`.
    pub fn new(kind: SceneErrorKind, key: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            kind,
            key: key.into(),
            value: None,
            message: message.into(),
            anchor: Anchor::Value,
        }
    }

    /// An out-of-range value.
    pub fn invalid(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self::new(SceneErrorKind::InvalidValue, key, message)
    }

    /// Records the value as the scene holds it, written as in TOML.
    pub fn with_value(mut self, value: impl Written) -> Self {
        self.value = Some(value.written());
        self
    }

    /// Points at the key rather than the value.
    pub fn at_key(mut self) -> Self {
        self.anchor = Anchor::Key;
        self
    }

    /// Points at a column inside a string value.
    pub fn at_column(mut self, column: usize) -> Self {
        self.anchor = Anchor::InString(column);
        self
    }

    /// The error, located in `locator`'s file when there is one.
    pub fn into_error(self, file: &str, locator: Option<&Locator>) -> SceneError {
        let mut error = SceneError {
            file: file.to_owned(),
            key: self.key.clone(),
            value: self.value.clone(),
            line: None,
            column: None,
            kind: self.kind,
            message: self.message.clone(),
        };
        if let Some(locator) = locator {
            locator.place(&self, &mut error);
        }
        error
    }
}

/// A value written as it would be in a TOML file.
pub(crate) trait Written {
    /// The TOML text of the value.
    fn written(&self) -> String;
}

impl Written for f64 {
    fn written(&self) -> String {
        let a = self.abs();
        if a != 0.0 && a.is_finite() && !(1e-4..1e15).contains(&a) {
            format!("{self:e}")
        } else {
            format!("{self}")
        }
    }
}

impl Written for usize {
    fn written(&self) -> String {
        self.to_string()
    }
}

impl Written for &str {
    fn written(&self) -> String {
        format!("{self:?}")
    }
}

impl Written for String {
    fn written(&self) -> String {
        format!("{self:?}")
    }
}

impl<T: Written> Written for [T; 3] {
    fn written(&self) -> String {
        format!("[{}, {}, {}]", self[0].written(), self[1].written(), self[2].written())
    }
}

impl<T: Written> Written for &T {
    fn written(&self) -> String {
        (**self).written()
    }
}

/// Joins a table key to a parent path.
pub(crate) fn child(parent: &str, key: &str) -> String {
    if parent.is_empty() {
        key.to_owned()
    } else {
        format!("{parent}.{key}")
    }
}

/// Joins an array index to a parent path.
pub(crate) fn element(parent: &str, index: usize) -> String {
    format!("{parent}[{index}]")
}

impl Locator {
    /// Records the keys and values of a parsed document.
    pub fn new(text: &str, root: &DeTable<'_>) -> Self {
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        let mut locator = Self {
            text: text.to_owned(),
            line_starts,
            entries: Vec::new(),
        };
        locator.record_table("", root);
        locator
    }

    /// A locator that knows only line positions (for TOML syntax errors).
    pub fn text_only(text: &str) -> Self {
        Self::new(text, &DeTable::new())
    }

    fn record_table(&mut self, path: &str, table: &DeTable<'_>) {
        for (key, value) in table.iter() {
            let path = child(path, key.get_ref());
            self.entries.push(Entry {
                path: path.clone(),
                key: Some(key.span()),
                value: value.span(),
                is_table: value.get_ref().is_table(),
            });
            self.record_value(&path, value.get_ref());
        }
    }

    fn record_value(&mut self, path: &str, value: &DeValue<'_>) {
        match value {
            DeValue::Table(table) => self.record_table(path, table),
            DeValue::Array(items) => {
                for (i, item) in items.iter().enumerate() {
                    let path = element(path, i);
                    self.entries.push(Entry {
                        path: path.clone(),
                        key: None,
                        value: item.span(),
                        is_table: item.get_ref().is_table(),
                    });
                    self.record_value(&path, item.get_ref());
                }
            }
            _ => {}
        }
    }

    /// 1-based (line, column in characters) of a byte offset.
    pub fn position(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let line = self.line_starts.partition_point(|&s| s <= offset).max(1);
        let start = self.line_starts[line - 1];
        let column = self.text.get(start..offset).map_or(1, |s| s.chars().count() + 1);
        (line, column)
    }

    /// The key path of the innermost key or value at `span` (a deserialization error's).
    pub fn path_at(&self, span: &Range<usize>) -> Option<&str> {
        let at = span.start;
        let contains = |r: &Range<usize>| r.start <= at && (at < r.end || (r.is_empty() && at == r.start));
        // A key span wins over the value spans around it (unknown-field errors point at keys).
        if let Some(e) = self.entries.iter().find(|e| e.key.as_ref().is_some_and(contains)) {
            return Some(&e.path);
        }
        self.entries
            .iter()
            .filter(|e| contains(&e.value))
            .min_by_key(|e| e.value.len())
            .map(|e| e.path.as_str())
    }

    /// The text of the line holding byte `offset`, trimmed.
    pub fn line_text(&self, offset: usize) -> &str {
        let (line, _) = self.position(offset);
        let start = self.line_starts[line - 1];
        let end = self.line_starts.get(line).map_or(self.text.len(), |e| e - 1);
        self.text.get(start..end).unwrap_or_default().trim()
    }

    /// The source text of `span`, on one line and at most 60 characters.
    pub fn excerpt(&self, span: &Range<usize>) -> Option<String> {
        let raw = self.text.get(span.clone())?.trim();
        if raw.is_empty() {
            return None;
        }
        let one_line: String = raw.split_whitespace().collect::<Vec<_>>().join(" ");
        if one_line.chars().count() > 60 {
            Some(format!("{}...", one_line.chars().take(57).collect::<String>()))
        } else {
            Some(one_line)
        }
    }

    fn entry(&self, path: &str) -> Option<&Entry> {
        self.entries.iter().find(|e| e.path == path)
    }

    /// The entry of `path`, or of its nearest ancestor written in the file; the flag says
    /// whether it is the key itself.
    fn nearest(&self, path: &str) -> Option<(&Entry, bool)> {
        let mut p = path;
        let mut exact = true;
        loop {
            if let Some(e) = self.entry(p) {
                return Some((e, exact));
            }
            exact = false;
            let cut = p.rfind(['.', '['])?;
            p = &p[..cut];
        }
    }

    /// Fills in the line, column and written value of `problem`'s key.
    fn place(&self, problem: &SceneProblem, error: &mut SceneError) {
        let Some((entry, exact)) = self.nearest(&problem.key) else {
            return;
        };
        let offset = match problem.anchor {
            _ if !exact => entry.key.as_ref().unwrap_or(&entry.value).start,
            Anchor::Key => entry.key.as_ref().unwrap_or(&entry.value).start,
            Anchor::Value => entry.value.start,
            Anchor::InString(column) => entry.value.start + self.string_offset(&entry.value, column),
        };
        let (line, column) = self.position(offset);
        error.line = u32::try_from(line).ok();
        error.column = u32::try_from(column).ok();
        // The value as written, unless the scene holds its own (it may have been changed
        // since it was read).
        if exact && problem.anchor != Anchor::Key && error.value.is_none() && !entry.is_table {
            error.value = self.excerpt(&entry.value);
        }
    }

    /// Byte offset, from the opening quote, of the 1-based character `column` of a string
    /// value written on one line without escapes; 0 (the quote) otherwise.
    fn string_offset(&self, span: &Range<usize>, column: usize) -> usize {
        let Some(raw) = self.text.get(span.clone()) else {
            return 0;
        };
        let quoted = raw.len() >= 2
            && (raw.starts_with('"') && raw.ends_with('"') || raw.starts_with('\'') && raw.ends_with('\''))
            && !raw.contains('\\')
            && !raw.contains('\n')
            && !raw.starts_with("\"\"\"")
            && !raw.starts_with("'''");
        if !quoted {
            return 0;
        }
        let content = &raw[1..raw.len() - 1];
        1 + content
            .char_indices()
            .nth(column.saturating_sub(1))
            .map_or(content.len(), |(i, _)| i)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn locator(text: &str) -> Locator {
        let doc = DeTable::parse(text).unwrap();
        Locator::new(text, doc.get_ref())
    }

    #[test]
    fn paths_of_tables_arrays_and_inline_tables() {
        let text = "[mesh]\ncells = [8, 8, 8]\n\n[geometry]\nshape = \"union\"\nparts = [ { shape = \"sphere\", radius = 1.0 },\n  { shape = \"box\", min = [0, 0, 0] } ]\n";
        let loc = locator(text);
        let paths: Vec<&str> = loc.entries.iter().map(|e| e.path.as_str()).collect();
        for p in [
            "mesh",
            "mesh.cells",
            "mesh.cells[2]",
            "geometry.parts[0].radius",
            "geometry.parts[1].min[0]",
        ] {
            assert!(paths.contains(&p), "{p} missing from {paths:?}");
        }
        let radius = loc.entry("geometry.parts[0].radius").unwrap();
        assert_eq!(loc.position(radius.value.start), (6, 40));
        assert_eq!(loc.path_at(&radius.value), Some("geometry.parts[0].radius"));
        assert_eq!(loc.excerpt(&radius.value).as_deref(), Some("1.0"));
    }

    #[test]
    fn problems_are_placed_at_the_value_or_the_nearest_written_ancestor() {
        let text = "[growth]\ntheta = \"1 + q\"\n";
        let loc = locator(text);
        let e = SceneProblem::new(SceneErrorKind::Expression, "growth.theta", "unknown name")
            .at_column(5)
            .into_error("s.toml", Some(&loc));
        assert_eq!((e.line, e.column), (Some(2), Some(14)));
        assert_eq!(e.value.as_deref(), Some("\"1 + q\""));
        let e = SceneProblem::invalid("growth.fibre", "missing").into_error("s.toml", Some(&loc));
        assert_eq!((e.line, e.column), (Some(1), Some(2)));
        assert_eq!(e.value, None);
    }
}
