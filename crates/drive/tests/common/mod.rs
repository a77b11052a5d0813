//! Helpers shared by the drive crate's integration tests.
//!
//! Each test file includes this with `mod common;` and uses only some of
//! the helpers, hence the `dead_code` allowance.
#![allow(dead_code)]

use std::path::Path;

/// A fresh, empty folder under the system temp folder (`bondsim-TAG-`
/// and a random suffix), removed with its contents when dropped, also when
/// the test fails: the `tempfile` crate's guard. WHY: folders named by tag
/// and process id and removed by a test's last line stayed behind for every
/// failed run (about 130 in /tmp after a day of runs).
pub struct TempDir(tempfile::TempDir);

impl TempDir {
    /// Creates `TMP/bondsim-TAG-XXXXXX`.
    pub fn new(tag: &str) -> Self {
        let dir = tempfile::Builder::new()
            .prefix(&format!("bondsim-{tag}-"))
            .tempdir()
            .expect("a temporary folder");
        Self(dir)
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        self.0.path()
    }
}

impl std::ops::Deref for TempDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        self.0.path()
    }
}

impl AsRef<Path> for TempDir {
    fn as_ref(&self) -> &Path {
        self.0.path()
    }
}
