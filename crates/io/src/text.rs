//! Text input: [`read_text`], which every text reader of slamcorr goes through (the CARMEN
//! reader, which streams, uses [`strip_bom`] on its first line), and line-oriented numeric text,
//! shared by the trajectory, relations and times readers.
//!
//! A leading UTF-8 byte-order mark (`EF BB BF`, which some Windows editors write) is accepted and
//! skipped by every text reader, so a file reads the same with or without one.
//!
//! Hand-written rather than through the `csv` crate: every format here is a few numbers per line,
//! and what matters is the error message (`FILE:LINE: field 3 (y): not a number: "abc"`), which is
//! simplest to get exactly right with a small tokenizer.

use crate::{Error, Result};
use std::path::Path;

/// The UTF-8 byte-order mark.
const BOM: char = '\u{feff}';

/// `text` without a leading byte-order mark.
pub(crate) fn strip_bom(text: &str) -> &str {
    text.strip_prefix(BOM).unwrap_or(text)
}

/// Reads a whole file as UTF-8 text, naming the file (and the line of the first invalid byte)
/// on failure; a leading byte-order mark is dropped.
pub fn read_text(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|source| Error::Read { path: path.to_path_buf(), cause: source })?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let line = 1 + e.as_bytes()[..e.utf8_error().valid_up_to()].iter().filter(|&&b| b == b'\n').count();
        Error::line(path, line, "not valid UTF-8 text")
    })?;
    Ok(match text.strip_prefix(BOM) {
        Some(rest) => rest.to_string(),
        None => text,
    })
}

/// A data line: its 1-based number and its fields.
pub(crate) struct Row<'a> {
    pub line: usize,
    pub fields: Vec<&'a str>,
}

/// Splits text into data rows: empty lines and lines starting with `#` are skipped; fields are
/// separated by `sep` (None: any whitespace).
pub(crate) fn rows<'a>(text: &'a str, sep: Option<char>) -> impl Iterator<Item = Row<'a>> {
    strip_bom(text).lines().enumerate().filter_map(move |(i, raw)| {
        let trimmed = raw.trim();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            return None;
        }
        let fields = match sep {
            None => trimmed.split_whitespace().collect(),
            Some(c) => trimmed.split(c).map(str::trim).collect(),
        };
        Some(Row { line: i + 1, fields })
    })
}

impl Row<'_> {
    /// Checks the field count against the names of the expected fields.
    pub fn expect_fields(&self, path: &Path, names: &[&str]) -> Result<()> {
        if self.fields.len() != names.len() {
            return Err(Error::line(
                path,
                self.line,
                format!("expected {} fields ({}), found {}", names.len(), names.join(" "), self.fields.len()),
            ));
        }
        Ok(())
    }

    /// Parses field `index` (0-based) as a finite number; `name` goes into the message.
    pub fn number(&self, path: &Path, index: usize, name: &str) -> Result<f64> {
        let raw = self.fields[index];
        let value: f64 = raw.parse().map_err(|_| {
            Error::line(path, self.line, format!("field {} ({name}): not a number: {raw:?}", index + 1))
        })?;
        if !value.is_finite() {
            return Err(Error::line(
                path,
                self.line,
                format!("field {} ({name}): not a finite number: {raw:?}", index + 1),
            ));
        }
        Ok(value)
    }

    /// All fields as finite numbers, named by `names` (whose length was checked).
    pub fn numbers(&self, path: &Path, names: &[&str]) -> Result<Vec<f64>> {
        self.expect_fields(path, names)?;
        (0..names.len()).map(|i| self.number(path, i, names[i])).collect()
    }
}

/// Checks that timestamps strictly increase; `lines[i]` is the line of `stamps[i]`.
pub(crate) fn check_increasing(path: &Path, stamps: &[f64], lines: &[usize]) -> Result<()> {
    for i in 1..stamps.len() {
        if stamps[i] <= stamps[i - 1] {
            let what = if stamps[i] == stamps[i - 1] { "duplicate" } else { "out of order" };
            return Err(Error::line(
                path,
                lines[i],
                format!(
                    "timestamp {} {what}: previous (line {}) is {}; timestamps must strictly increase",
                    stamps[i],
                    lines[i - 1],
                    stamps[i - 1]
                ),
            ));
        }
    }
    Ok(())
}

/// A TOML parse error of `text` (read from `path`) as an error at its line (1-based; 1 when the
/// error has no span).
pub(crate) fn toml_error(path: &Path, text: &str, e: &toml::de::Error) -> Error {
    let line = e.span().map(|s| 1 + text[..s.start.min(text.len())].matches('\n').count()).unwrap_or(1);
    Error::line(path, line, e.message().to_string())
}
