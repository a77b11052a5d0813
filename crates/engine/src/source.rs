//! Reading input files safely and pointing into them: shared by every
//! loader of the project (model files here; vehicle parameters, scenarios,
//! sweep and run files in the other crates).
//!
//! * [`SourceFile::read`] refuses what is not a regular file (`/dev/zero`, a
//!   directory, a FIFO) and files larger than a cap
//!   ([`DEFAULT_MAX_BYTES`] unless told otherwise), so that a wrong path can
//!   neither hang the program nor exhaust its memory.
//! * [`LineIndex`] converts byte offsets (TOML spans) into 1-based
//!   line:column in O(log n), built once per file, so that locating every
//!   element of a 10 000-element file stays linear.
//! * [`truncate_for_message`] shortens a value quoted in an error message
//!   (a 15 MB string must not be repeated into 45 MB of stderr).
//!
//! ```
//! use bondsim_engine::source::{SourceFile, truncate_for_message};
//! let src = SourceFile::from_string("a = 1\nb = 2\n", "inline");
//! assert_eq!(src.line_col(6), (2, 1));
//! assert_eq!(src.origin(), "inline");
//! let err = SourceFile::read(std::env::temp_dir(), 1024).unwrap_err();
//! assert!(err.to_string().contains("not a regular file"), "{err}");
//! let long = "x".repeat(1000);
//! assert!(truncate_for_message(&long, 40).len() < 80);
//! ```

use std::borrow::Cow;
use std::fs::File;
use std::io::Read;
use std::path::Path;

use thiserror::Error;

/// The largest input file [`SourceFile::read_default`] accepts: 64 MiB.
/// Every input of the project is text written by hand or by a generator;
/// the largest model measured (a 10 000-stage ladder, 50 000 elements) is
/// about 2 MB.
pub const DEFAULT_MAX_BYTES: u64 = 64 * 1024 * 1024;

/// How many characters of a value [`truncate_for_message`] keeps by default
/// when errors quote it.
pub const MESSAGE_VALUE_CHARS: usize = 200;

/// Why an input file could not be read.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum SourceError {
    /// The path is a directory, a device, a FIFO or a socket.
    #[error("{path}: not a regular file ({what}); expected a text file")]
    NotRegularFile {
        /// The path as given.
        path: String,
        /// What it is instead: `a directory`, `a device, FIFO or socket`.
        what: &'static str,
    },
    /// The file is larger than the cap.
    #[error("{path}: the file is {size} bytes, more than the limit of {limit} bytes")]
    TooLarge {
        /// The path as given.
        path: String,
        /// Its size (or a lower bound, if it grew while being read).
        size: u64,
        /// The cap.
        limit: u64,
    },
    /// The file is not UTF-8 text.
    #[error("{path}: not UTF-8 text (invalid byte at offset {offset})")]
    NotUtf8 {
        /// The path as given.
        path: String,
        /// Offset of the first invalid byte.
        offset: usize,
    },
    /// The operating system refused (missing file, no permission, ...).
    #[error("{path}: {message}")]
    Io {
        /// The path as given.
        path: String,
        /// The operating system's message.
        message: String,
    },
}

impl SourceError {
    /// The path the error is about.
    pub fn path(&self) -> &str {
        match self {
            SourceError::NotRegularFile { path, .. }
            | SourceError::TooLarge { path, .. }
            | SourceError::NotUtf8 { path, .. }
            | SourceError::Io { path, .. } => path,
        }
    }

    /// The message without the leading `PATH: `, for callers that print the
    /// path themselves.
    pub fn reason(&self) -> String {
        let full = self.to_string();
        let prefix = format!("{}: ", self.path());
        full.strip_prefix(&prefix).unwrap_or(&full).to_string()
    }
}

/// Byte offsets of the starts of the lines of one text: built once, then
/// each offset -> (line, column) is a binary search plus a count of the
/// characters before it on its line.
///
/// ```
/// use bondsim_engine::source::LineIndex;
/// let text = "a = 1\nbé = 2\n";
/// let lines = LineIndex::new(text);
/// assert_eq!(lines.line_col(text, 0), (1, 1));
/// assert_eq!(lines.line_col(text, 10), (2, 4)); // columns count characters
/// assert_eq!(lines.line_count(), 3);
/// ```
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LineIndex {
    starts: Vec<usize>,
}

impl LineIndex {
    /// Indexes `text`.
    pub fn new(text: &str) -> Self {
        let mut starts = Vec::with_capacity(text.len() / 32 + 1);
        starts.push(0);
        starts.extend(
            text.bytes()
                .enumerate()
                .filter(|(_, b)| *b == b'\n')
                .map(|(i, _)| i + 1),
        );
        LineIndex { starts }
    }

    /// Number of lines (a trailing newline starts an empty last line).
    pub fn line_count(&self) -> usize {
        self.starts.len()
    }

    /// The 1-based line of byte `offset` (clamped to the text).
    pub fn line(&self, offset: usize) -> usize {
        self.starts.partition_point(|s| *s <= offset).max(1)
    }

    /// Byte offset where 1-based `line` starts, if it exists.
    pub fn line_start(&self, line: usize) -> Option<usize> {
        line.checked_sub(1)
            .and_then(|i| self.starts.get(i).copied())
    }

    /// 1-based (line, column) of byte `offset` in `text` (the text this
    /// index was built from); the column counts characters.
    pub fn line_col(&self, text: &str, offset: usize) -> (usize, usize) {
        let offset = floor_char_boundary(text, offset.min(text.len()));
        let line = self.line(offset);
        let start = self.starts[line - 1].min(offset);
        let column = text[start..offset].chars().count() + 1;
        (line, column)
    }
}

/// A text read from a file (or given in memory) with its origin and line
/// index.
#[derive(Clone, Debug)]
pub struct SourceFile {
    origin: String,
    text: String,
    lines: LineIndex,
}

impl SourceFile {
    /// Reads `path` as UTF-8 text: refuses anything but a regular file
    /// (following symbolic links) and files over `max_bytes`.
    pub fn read(path: impl AsRef<Path>, max_bytes: u64) -> Result<SourceFile, SourceError> {
        let path = path.as_ref();
        let origin = path.display().to_string();
        let text = read_text(path, max_bytes)?;
        Ok(Self::from_string(text, origin))
    }

    /// [`read`](Self::read) with the [`DEFAULT_MAX_BYTES`] cap.
    pub fn read_default(path: impl AsRef<Path>) -> Result<SourceFile, SourceError> {
        Self::read(path, DEFAULT_MAX_BYTES)
    }

    /// A text given in memory; `origin` names it in messages (`<stdin>`,
    /// `inline`, ...).
    pub fn from_string(text: impl Into<String>, origin: impl Into<String>) -> SourceFile {
        let text = text.into();
        let lines = LineIndex::new(&text);
        SourceFile {
            origin: origin.into(),
            text,
            lines,
        }
    }

    /// The path or label the text came from.
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// The text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The line index.
    pub fn lines(&self) -> &LineIndex {
        &self.lines
    }

    /// 1-based (line, column) of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        self.lines.line_col(&self.text, offset)
    }

    /// 1-based line of a byte offset.
    pub fn line(&self, offset: usize) -> usize {
        self.lines.line(offset)
    }
}

/// Reads `path` as UTF-8 text with the checks of [`SourceFile::read`].
pub fn read_text(path: &Path, max_bytes: u64) -> Result<String, SourceError> {
    let name = || path.display().to_string();
    let io = |e: std::io::Error| SourceError::Io {
        path: name(),
        message: e.to_string(),
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(SourceError::NotRegularFile {
            path: name(),
            what: if meta.is_dir() {
                "a directory"
            } else {
                "a device, FIFO or socket"
            },
        });
    }
    if meta.len() > max_bytes {
        return Err(SourceError::TooLarge {
            path: name(),
            size: meta.len(),
            limit: max_bytes,
        });
    }
    let file = File::open(path).map_err(io)?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    // Read one byte past the cap, in case the file grew after the check.
    file.take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > max_bytes {
        return Err(SourceError::TooLarge {
            path: name(),
            size: bytes.len() as u64,
            limit: max_bytes,
        });
    }
    String::from_utf8(bytes).map_err(|e| SourceError::NotUtf8 {
        path: name(),
        offset: e.utf8_error().valid_up_to(),
    })
}

/// `value` cut to at most `max_chars` characters for quoting in a message,
/// with a note of how much was left out: `abc… (15000000 characters in
/// all)`. Short values are returned as they are.
///
/// ```
/// use bondsim_engine::source::truncate_for_message;
/// assert_eq!(truncate_for_message("short", 10), "short");
/// let long = "a".repeat(50);
/// assert_eq!(truncate_for_message(&long, 10), "aaaaaaaaaa… (50 characters in all)");
/// ```
pub fn truncate_for_message(value: &str, max_chars: usize) -> Cow<'_, str> {
    // Cheap test first: a value of at most max_chars bytes is short.
    if value.len() <= max_chars {
        return Cow::Borrowed(value);
    }
    match value.char_indices().nth(max_chars) {
        None => Cow::Borrowed(value),
        Some((cut, _)) => Cow::Owned(format!(
            "{}… ({} characters in all)",
            &value[..cut],
            value.chars().count()
        )),
    }
}

/// [`truncate_for_message`] with [`MESSAGE_VALUE_CHARS`].
pub fn short(value: &str) -> Cow<'_, str> {
    truncate_for_message(value, MESSAGE_VALUE_CHARS)
}

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_index_agrees_with_counting_newlines() {
        let text = "one\n\ntwo é\nthree\n";
        let idx = LineIndex::new(text);
        for off in 0..=text.len() {
            let off = floor_char_boundary(text, off);
            let before = &text[..off];
            let line = before.matches('\n').count() + 1;
            let col = before.rsplit('\n').next().unwrap().chars().count() + 1;
            assert_eq!(idx.line_col(text, off), (line, col), "offset {off}");
        }
        assert_eq!(idx.line_col(text, 10_000), (5, 1));
        assert_eq!(idx.line_start(3), Some(5));
        assert_eq!(idx.line_start(0), None);
    }

    #[test]
    fn directories_and_devices_are_refused() {
        let dir = std::env::temp_dir();
        assert!(matches!(
            read_text(&dir, 100),
            Err(SourceError::NotRegularFile {
                what: "a directory",
                ..
            })
        ));
        if Path::new("/dev/zero").exists() {
            let e = read_text(Path::new("/dev/zero"), 100).unwrap_err();
            assert!(matches!(e, SourceError::NotRegularFile { .. }), "{e}");
        }
        let e = read_text(Path::new("/no/such/file.toml"), 100).unwrap_err();
        assert!(matches!(e, SourceError::Io { .. }));
        assert_eq!(e.path(), "/no/such/file.toml");
    }

    #[test]
    fn size_cap_and_utf8_are_checked() {
        let dir = std::env::temp_dir().join(format!("bondsim-source-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let big = dir.join("big.toml");
        std::fs::write(&big, "x".repeat(2000)).unwrap();
        let e = read_text(&big, 1000).unwrap_err();
        assert!(
            matches!(
                e,
                SourceError::TooLarge {
                    size: 2000,
                    limit: 1000,
                    ..
                }
            ),
            "{e}"
        );
        assert_eq!(read_text(&big, 2000).unwrap().len(), 2000);
        let bin = dir.join("bin.toml");
        std::fs::write(&bin, [b'a', 0xff, b'b']).unwrap();
        assert!(matches!(
            read_text(&bin, 100),
            Err(SourceError::NotUtf8 { offset: 1, .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn truncation_keeps_whole_characters() {
        let v = "é".repeat(300);
        let t = truncate_for_message(&v, 5);
        assert!(t.starts_with("ééééé…"), "{t}");
        assert!(t.ends_with("(300 characters in all)"));
        assert_eq!(truncate_for_message(&"é".repeat(5), 5), "é".repeat(5));
    }
}
