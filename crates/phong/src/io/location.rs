//! Where something is in a text file, as `path:line:column` (1-based).

use std::fmt;
use std::sync::Arc;

/// A position in a named text file. Prints as `path:line:column`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// The file's name as the user gave it.
    pub file: Arc<str>,
    /// 1-based line.
    pub line: u32,
    /// 1-based column, in characters.
    pub column: u32,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file, self.line, self.column)
    }
}

/// Turns byte offsets of one text into lines and columns.
#[derive(Clone, Debug)]
pub struct LineIndex<'a> {
    file: Arc<str>,
    text: &'a str,
    line_starts: Vec<usize>,
}

impl<'a> LineIndex<'a> {
    /// The index of `text`, which came from `file`.
    pub fn new(file: &str, text: &'a str) -> Self {
        let line_starts = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        Self {
            file: Arc::from(file),
            text,
            line_starts,
        }
    }

    /// The location of byte `offset` (clamped to the text).
    pub fn locate(&self, offset: usize) -> Location {
        let offset = offset.min(self.text.len());
        let line = self.line_starts.partition_point(|&start| start <= offset) - 1;
        let start = self.line_starts[line];
        let column = self
            .text
            .get(start..offset)
            .map_or(offset - start, |prefix| prefix.chars().count());
        Location {
            file: self.file.clone(),
            line: line as u32 + 1,
            column: column as u32 + 1,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_become_one_based_lines_and_columns() {
        let index = LineIndex::new("s.toml", "ab\ncd\n\nxyz");
        assert_eq!(index.locate(0).to_string(), "s.toml:1:1");
        assert_eq!(index.locate(4).to_string(), "s.toml:2:2");
        assert_eq!(index.locate(6).to_string(), "s.toml:3:1");
        assert_eq!(index.locate(9).to_string(), "s.toml:4:3");
        assert_eq!(index.locate(999).to_string(), "s.toml:4:4");
    }
}
