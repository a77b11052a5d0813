//! Helpers shared by the drive crate's integration tests.
//!
//! Each test file includes this with `mod common;` and uses only some of
//! the helpers, hence the `dead_code` allowance.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A fresh, empty folder under the system temp folder, unique to this
/// process and call, removed with its contents when dropped (also when the
/// test fails). WHY: folders named only by tag and process id, removed by
/// the last line of a test, stayed behind for every failed run and every
/// test that never removed them (about 130 in /tmp after a day of runs).
pub struct TempDir(PathBuf);

impl TempDir {
    /// Creates `TMP/bondsim-TAG-PID-N`.
    pub fn new(tag: &str) -> Self {
        static N: AtomicUsize = AtomicUsize::new(0);
        let dir = std::env::temp_dir().join(format!(
            "bondsim-{tag}-{}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl std::ops::Deref for TempDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for TempDir {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
