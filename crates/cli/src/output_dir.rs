//! Output folders that cannot be half-written.
//!
//! Every command that writes a folder of results (`run`, `demo`,
//! `simulate`, `test`, `model linearize`) goes through [`OutputDir`]:
//!
//! 1. [`OutputDir::prepare`] checks the target **before any simulation**:
//!    it must be a folder (or not exist), be empty unless `--force`, and be
//!    writable. The check is real: a staging folder
//!    `.<name>.partial-<pid>` is created next to the target (on the same
//!    file system, so the final rename is atomic) and a probe file is
//!    written into it.
//! 2. The command writes every file into the staging folder
//!    ([`OutputDir::write`], [`OutputDir::create`], or [`OutputDir::path`]
//!    plus [`OutputDir::record`] for files written by other libraries).
//! 3. [`OutputDir::commit`] writes `manifest.json` (what was written, its
//!    size, the command and its inputs, the run's warnings) and moves the
//!    staging folder into place. If the command fails before that, the
//!    staging folder is removed when the `OutputDir` is dropped and the
//!    target is untouched.
//!
//! With `--force` over a folder that holds only files of an earlier bondsim
//! run (all listed in its `manifest.json`), the old folder is swapped out as
//! a whole, so no stale file survives. If it also holds files bondsim did
//! not write, those are left in place (bondsim never deletes what it did
//! not write) and are listed in the new manifest under `not_from_this_run`;
//! the earlier run's own files that this run did not rewrite are removed.
//!
//! `bondsim sweep` writes its folder in place instead (its rows must survive
//! a killed process for `--resume`): it checks the folder with
//! [`OutputDir::probe`] before the first run, and [`finish_in_place`] removes
//! the files an earlier run listed that the sweep did not write and lists the
//! sweep's files in its manifest.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use serde_json::{Value, json};
use thiserror::Error;

/// The manifest's file name inside every output folder.
pub const MANIFEST: &str = "manifest.json";

/// Why an output folder cannot be prepared, written or committed. Every
/// message names the folder or file.
#[derive(Debug, Error)]
pub enum OutputError {
    /// The folder has files and `--force` was not given.
    #[error(
        "output folder {dir} is not empty; pass --force to replace it (files of an earlier bondsim run are replaced; other files are kept and listed in {MANIFEST})"
    )]
    NotEmpty {
        /// The folder.
        dir: String,
    },
    /// The folder cannot be used (not a folder, not creatable, not writable).
    #[error("output folder {dir}: {message}")]
    Unusable {
        /// The folder.
        dir: String,
        /// What is wrong.
        message: String,
    },
    /// A file could not be written.
    #[error("{path}: cannot write: {message}")]
    Write {
        /// The file (its final place).
        path: String,
        /// The cause, as the operating system says it.
        message: String,
    },
    /// A file name given by the command is not a plain file name.
    #[error("{name}: not a plain file name for the output folder")]
    BadName {
        /// The name.
        name: String,
    },
}

/// The operating system's message for `e`, without Rust's debug wrapping
/// (`Permission denied (os error 13)`).
pub fn io_message(e: &std::io::Error) -> String {
    e.to_string()
}

/// One file written into the folder.
#[derive(Debug, Clone)]
struct Written {
    name: String,
    description: String,
}

/// An output folder being written; see the module documentation.
#[derive(Debug)]
pub struct OutputDir {
    target: PathBuf,
    staging: PathBuf,
    files: Vec<Written>,
    committed: bool,
}

impl OutputDir {
    /// Checks `target` and creates the staging folder; see the module
    /// documentation. Nothing in `target` is changed.
    pub fn prepare(target: &Path, force: bool) -> Result<Self, OutputError> {
        let dir = target.display().to_string();
        let unusable = |message: String| OutputError::Unusable {
            dir: dir.clone(),
            message,
        };
        match std::fs::symlink_metadata(target) {
            Ok(m) if m.is_dir() => {
                let mut entries = std::fs::read_dir(target)
                    .map_err(|e| unusable(format!("cannot read: {}", io_message(&e))))?;
                if !force && entries.next().is_some() {
                    return Err(OutputError::NotEmpty { dir });
                }
            }
            Ok(m) if m.file_type().is_symlink() => match std::fs::metadata(target) {
                Ok(m) if m.is_dir() => {
                    return Err(unusable(
                        "is a symbolic link to a folder; give the folder itself".into(),
                    ));
                }
                _ => return Err(unusable("exists and is not a folder".into())),
            },
            Ok(_) => return Err(unusable("exists and is not a folder".into())),
            // Missing, or below a file: the parent check below says which.
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
                ) => {}
            Err(e) => return Err(unusable(format!("cannot read: {}", io_message(&e)))),
        }
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .filter(|n| n != "..")
            .ok_or_else(|| unusable("has no folder name (give e.g. out/run)".into()))?;
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).map_err(|e| {
            unusable(format!(
                "cannot create its parent {}: {}",
                parent.display(),
                io_message(&e)
            ))
        })?;
        let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if staging.exists() {
            // Left by an earlier process with the same id that was killed.
            let _ = std::fs::remove_dir_all(&staging);
        }
        std::fs::create_dir(&staging).map_err(|e| {
            unusable(format!(
                "cannot write in {}: {}",
                parent.display(),
                io_message(&e)
            ))
        })?;
        let out = Self {
            target: target.to_path_buf(),
            staging,
            files: Vec::new(),
            committed: false,
        };
        let probe = out.staging.join(".probe");
        std::fs::write(&probe, b"bondsim")
            .and_then(|()| std::fs::remove_file(&probe))
            .map_err(|e| unusable(format!("cannot write: {}", io_message(&e))))?;
        if target.is_dir() {
            // An existing folder is swapped out or written into at commit:
            // it must take files too, or the run would fail only after
            // simulating.
            probe_in(target).map_err(|e| unusable(format!("cannot write: {}", io_message(&e))))?;
        }
        Ok(out)
    }

    /// Checks, before any work, that results can be written at `target` in
    /// place (as `bondsim sweep` writes them, row by row, so that an
    /// interrupted sweep can be resumed): `target` is a folder or does not
    /// exist, and a file can be created in it or, when it does not exist,
    /// in its nearest existing ancestor. Nothing is left behind.
    pub fn probe(target: &Path) -> Result<(), OutputError> {
        let dir = target.display().to_string();
        let unusable = |message: String| OutputError::Unusable {
            dir: dir.clone(),
            message,
        };
        let mut at = target;
        loop {
            match std::fs::metadata(at) {
                Ok(m) if m.is_dir() => break,
                Ok(_) if at == target => {
                    return Err(unusable("exists and is not a folder".into()));
                }
                Ok(_) => {
                    return Err(unusable(format!(
                        "cannot create it: {} is not a folder",
                        at.display()
                    )));
                }
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
                    ) =>
                {
                    at = match at.parent() {
                        Some(p) if !p.as_os_str().is_empty() => p,
                        _ => Path::new("."),
                    };
                }
                Err(e) => return Err(unusable(format!("cannot read: {}", io_message(&e)))),
            }
        }
        probe_in(at).map_err(|e| {
            let place = if at == target {
                String::new()
            } else {
                format!(" in {}", at.display())
            };
            unusable(format!("cannot write{place}: {}", io_message(&e)))
        })
    }

    fn check_name(name: &str) -> Result<(), OutputError> {
        let plain = !name.is_empty()
            && name != MANIFEST
            && Path::new(name).file_name().is_some_and(|n| n == name)
            && !name.starts_with('.');
        if plain {
            Ok(())
        } else {
            Err(OutputError::BadName { name: name.into() })
        }
    }

    fn write_error(&self, name: &str, e: &std::io::Error) -> OutputError {
        OutputError::Write {
            path: self.target.join(name).display().to_string(),
            message: io_message(e),
        }
    }

    /// Where to write `name` now (inside the staging folder). Call
    /// [`OutputDir::record`] once the file is written.
    pub fn path(&self, name: &str) -> PathBuf {
        self.staging.join(name)
    }

    /// Records a file written at [`OutputDir::path`] by someone else
    /// (a plotting library), with a one-line description for the manifest.
    pub fn record(&mut self, name: &str, description: &str) -> Result<(), OutputError> {
        Self::check_name(name)?;
        if !self.staging.join(name).is_file() {
            return Err(OutputError::Write {
                path: self.target.join(name).display().to_string(),
                message: "the file was not written".into(),
            });
        }
        self.files.retain(|f| f.name != name);
        self.files.push(Written {
            name: name.into(),
            description: description.into(),
        });
        Ok(())
    }

    /// Writes `bytes` as `name`.
    pub fn write(
        &mut self,
        name: &str,
        description: &str,
        bytes: &[u8],
    ) -> Result<(), OutputError> {
        self.write_unrecorded(name, bytes)?;
        self.record(name, description)
    }

    /// Writes `bytes` as `name` without recording it (so from any thread,
    /// through a shared reference); call [`OutputDir::record`] afterwards.
    pub fn write_unrecorded(&self, name: &str, bytes: &[u8]) -> Result<(), OutputError> {
        Self::check_name(name)?;
        std::fs::write(self.path(name), bytes).map_err(|e| self.write_error(name, &e))
    }

    /// Writes `name` through `fill`, buffered; `fill`'s error is reported
    /// against the file.
    pub fn create<E: std::fmt::Display>(
        &mut self,
        name: &str,
        description: &str,
        fill: impl FnOnce(&mut BufWriter<File>) -> Result<(), E>,
    ) -> Result<(), OutputError> {
        self.create_unrecorded(name, fill)?;
        self.record(name, description)
    }

    /// [`OutputDir::create`] without recording the file (so from any
    /// thread, through a shared reference); call [`OutputDir::record`]
    /// afterwards.
    pub fn create_unrecorded<E: std::fmt::Display>(
        &self,
        name: &str,
        fill: impl FnOnce(&mut BufWriter<File>) -> Result<(), E>,
    ) -> Result<(), OutputError> {
        Self::check_name(name)?;
        let file = File::create(self.path(name)).map_err(|e| self.write_error(name, &e))?;
        let mut w = BufWriter::new(file);
        fill(&mut w).map_err(|e| OutputError::Write {
            path: self.target.join(name).display().to_string(),
            message: e.to_string(),
        })?;
        w.flush().map_err(|e| self.write_error(name, &e))
    }

    /// The names written so far, in order.
    pub fn names(&self) -> Vec<&str> {
        self.files.iter().map(|f| f.name.as_str()).collect()
    }

    /// Writes the manifest and moves the results into place. `info` is
    /// merged into the manifest (the command, its inputs, its warnings).
    /// Returns the names of the files now in the target, manifest last.
    pub fn commit(mut self, info: Value) -> Result<Vec<String>, OutputError> {
        let old = previous_run(&self.target);
        let foreign: Vec<String> = old
            .present
            .iter()
            .filter(|n| !old.listed.contains(n) && n.as_str() != MANIFEST)
            .cloned()
            .collect();
        let mut manifest = json!({
            "tool": "bondsim",
            "version": env!("CARGO_PKG_VERSION"),
            "folder": self.target.display().to_string(),
            "files": self.files.iter().map(|f| {
                let bytes = std::fs::metadata(self.staging.join(&f.name)).map(|m| m.len()).unwrap_or(0);
                json!({"name": f.name, "bytes": bytes, "what": f.description})
            }).collect::<Vec<_>>(),
            "not_from_this_run": foreign,
        });
        if let (Value::Object(m), Value::Object(extra)) = (&mut manifest, info) {
            for (k, v) in extra {
                m.insert(k, v);
            }
        }
        let mut text = serde_json::to_string_pretty(&manifest).unwrap_or_default();
        text.push('\n');
        std::fs::write(self.staging.join(MANIFEST), text)
            .map_err(|e| self.write_error(MANIFEST, &e))?;

        let dir = self.target.display().to_string();
        let unusable = |message: String| OutputError::Unusable {
            dir: dir.clone(),
            message,
        };
        if old.present.is_empty() || foreign.is_empty() {
            // Swap the whole folder: nothing of the old run survives.
            let aside = self
                .staging
                .with_file_name(format!("{}.old", self.staging.display()));
            let had_old = self.target.exists();
            if had_old {
                std::fs::rename(&self.target, &aside).map_err(|e| {
                    unusable(format!(
                        "cannot move the old folder aside: {}",
                        io_message(&e)
                    ))
                })?;
            }
            if let Err(e) = std::fs::rename(&self.staging, &self.target) {
                if had_old {
                    let _ = std::fs::rename(&aside, &self.target);
                }
                return Err(unusable(format!(
                    "cannot move the results into place: {}",
                    io_message(&e)
                )));
            }
            if had_old {
                let _ = std::fs::remove_dir_all(&aside);
            }
        } else {
            // Files bondsim did not write stay; move ours in one by one
            // (each rename is atomic) and drop the old run's leftovers.
            let mut names = self
                .names()
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>();
            names.push(MANIFEST.into());
            for n in &names {
                std::fs::rename(self.staging.join(n), self.target.join(n))
                    .map_err(|e| self.write_error(n, &e))?;
            }
            for n in &old.listed {
                if !names.contains(n) {
                    let _ = remove_listed(&self.target, n);
                }
            }
            let _ = std::fs::remove_dir_all(&self.staging);
        }
        self.committed = true;
        let mut out: Vec<String> = self.files.iter().map(|f| f.name.clone()).collect();
        out.push(MANIFEST.into());
        Ok(out)
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

/// Creates and removes a probe file in the folder `dir`.
fn probe_in(dir: &Path) -> std::io::Result<()> {
    let probe = dir.join(format!(".bondsim-probe-{}", std::process::id()));
    std::fs::write(&probe, b"bondsim")?;
    std::fs::remove_file(&probe)
}

/// Whether `name` is a path bondsim may have written inside an output
/// folder: relative, plain components (`figures/hist.png`), none hidden.
fn is_listed_path(name: &str) -> bool {
    let p = Path::new(name);
    !name.is_empty()
        && name != MANIFEST
        && p.components().all(|c| match c {
            std::path::Component::Normal(s) => !s.to_string_lossy().starts_with('.'),
            _ => false,
        })
}

/// The files the manifest of the bondsim run in `target` says it wrote
/// (none if there is no readable manifest); paths relative to `target`.
pub fn previous_files(target: &Path) -> Vec<String> {
    // The manifest alone: not a walk of the folder, which may be `/`.
    listed_files(target)
}

/// Every file below `dir` (recursively; symbolic links not followed) with
/// its size, as paths relative to `dir` with `/` separators, sorted.
pub fn list_files(dir: &Path) -> Vec<(String, u64)> {
    entries(dir)
        .into_iter()
        .filter_map(|(n, size)| size.map(|s| (n, s)))
        .collect()
}

/// Every file below `dir` with `Some(size)`, and every empty folder with
/// `None`; relative paths with `/` separators, sorted.
fn entries(dir: &Path) -> Vec<(String, Option<u64>)> {
    fn walk(root: &Path, rel: &str, out: &mut Vec<(String, Option<u64>)>) {
        let Ok(rd) = std::fs::read_dir(root.join(rel)) else {
            return;
        };
        let before = out.len();
        for e in rd.filter_map(Result::ok) {
            let name = e.file_name().to_string_lossy().into_owned();
            let path = if rel.is_empty() {
                name
            } else {
                format!("{rel}/{name}")
            };
            // `DirEntry::metadata` does not follow a symbolic link.
            match e.metadata() {
                Ok(m) if m.is_dir() => walk(root, &path, out),
                Ok(m) => out.push((path, Some(m.len()))),
                Err(_) => out.push((path, Some(0))),
            }
        }
        if out.len() == before && !rel.is_empty() {
            out.push((rel.to_string(), None));
        }
    }
    let mut out = Vec::new();
    walk(dir, "", &mut out);
    out.sort();
    out
}

/// Removes the earlier run's file `name` below `target` (a path from its
/// manifest) and the folders that leaves empty, never `target` itself.
fn remove_listed(target: &Path, name: &str) -> std::io::Result<()> {
    if !is_listed_path(name) {
        return Ok(());
    }
    let path = target.join(name);
    if std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_file()) {
        std::fs::remove_file(&path)?;
    }
    let mut parent = Path::new(name).parent();
    while let Some(p) = parent.filter(|p| !p.as_os_str().is_empty()) {
        if std::fs::remove_dir(target.join(p)).is_err() {
            break;
        }
        parent = p.parent();
    }
    Ok(())
}

/// For a command that writes its folder in place (`bondsim sweep`): removes
/// the files an earlier run listed (`old`, from [`previous_files`] read
/// before this run started) that this run did not write (`ours` says which
/// paths are this run's), and the folders that leaves empty; then adds to
/// `target/manifest.json` the list of this run's files (`files`, as
/// [`OutputDir::commit`] writes it, `what` from `describe`) and of the files
/// bondsim did not write (`not_from_this_run`), which are kept. Returns the
/// listed names.
pub fn finish_in_place(
    target: &Path,
    old: &[String],
    ours: &dyn Fn(&str) -> bool,
    describe: &dyn Fn(&str) -> String,
) -> Result<Vec<String>, OutputError> {
    for name in old {
        if !ours(name) {
            remove_listed(target, name).map_err(|e| OutputError::Write {
                path: target.join(name).display().to_string(),
                message: format!("cannot remove the earlier run's file: {}", io_message(&e)),
            })?;
        }
    }
    let all = list_files(target);
    let (mine, foreign): (Vec<_>, Vec<_>) = all
        .into_iter()
        .filter(|(n, _)| n != MANIFEST)
        .partition(|(n, _)| ours(n));
    let path = target.join(MANIFEST);
    let text = read_manifest(&path).map_err(|message| OutputError::Write {
        path: path.display().to_string(),
        message,
    })?;
    let mut manifest: Value = serde_json::from_str(&text).map_err(|e| OutputError::Write {
        path: path.display().to_string(),
        message: format!("not a JSON manifest: {e}"),
    })?;
    let files: Vec<Value> = mine
        .iter()
        .map(|(n, bytes)| json!({"name": n, "bytes": bytes, "what": describe(n)}))
        .collect();
    let foreign: Vec<&str> = foreign.iter().map(|(n, _)| n.as_str()).collect();
    if let Value::Object(m) = &mut manifest {
        m.insert("files".into(), Value::Array(files));
        m.insert("not_from_this_run".into(), json!(foreign));
    }
    let mut text = serde_json::to_string_pretty(&manifest).unwrap_or_default();
    text.push('\n');
    // Atomic: a temporary file beside it, renamed.
    let tmp = target.join(format!(".{MANIFEST}.partial-{}", std::process::id()));
    std::fs::write(&tmp, text)
        .and_then(|()| std::fs::rename(&tmp, &path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            OutputError::Write {
                path: path.display().to_string(),
                message: io_message(&e),
            }
        })?;
    let mut names: Vec<String> = mine.into_iter().map(|(n, _)| n).collect();
    names.push(MANIFEST.into());
    Ok(names)
}

/// What an existing target holds: every file and empty folder (relative
/// paths), and the files its manifest says bondsim wrote.
struct PreviousRun {
    present: Vec<String>,
    listed: Vec<String>,
}

/// A folder's `manifest.json` through the project's guarded reader: a
/// regular file of at most 64 MiB. Before, a FIFO in its place blocked
/// `--force` and `sweep --resume` for ever, and `/dev/zero` was read until
/// memory ran out.
fn read_manifest(path: &Path) -> Result<String, String> {
    bondsim_engine::source::read_text(path, bondsim_engine::source::DEFAULT_MAX_BYTES)
        .map_err(|e| e.reason())
}

fn previous_run(target: &Path) -> PreviousRun {
    // Files (and empty folders) at any depth: a sweep's `figures/*.png`
    // are listed one by one in its manifest.
    let present = entries(target).into_iter().map(|(n, _)| n).collect();
    PreviousRun {
        present,
        listed: listed_files(target),
    }
}

/// The files an earlier run's manifest in `target` lists (none without a
/// readable manifest); never a path outside the folder.
fn listed_files(target: &Path) -> Vec<String> {
    read_manifest(&target.join(MANIFEST))
        .ok()
        .and_then(|s| serde_json::from_str::<Value>(&s).ok())
        .and_then(|v| {
            v.get("files").and_then(Value::as_array).map(|fs| {
                fs.iter()
                    .filter_map(|f| f.get("name").and_then(Value::as_str))
                    // A tampered manifest cannot make bondsim delete `../x`.
                    .filter(|n| is_listed_path(n))
                    .map(str::to_string)
                    .collect::<Vec<_>>()
            })
        })
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Tmp(PathBuf);
    impl Tmp {
        fn new(tag: &str) -> Self {
            let p =
                std::env::temp_dir().join(format!("bondsim-outdir-{tag}-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&p);
            std::fs::create_dir_all(&p).unwrap();
            Self(p)
        }
    }
    impl Drop for Tmp {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    fn listing(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_failed_command_leaves_nothing() {
        let tmp = Tmp::new("fail");
        let target = tmp.0.join("run");
        {
            let mut out = OutputDir::prepare(&target, false).unwrap();
            out.write("a.csv", "a", b"1").unwrap();
            // dropped without commit: the command failed midway
        }
        assert!(!target.exists());
        assert!(listing(&tmp.0).is_empty(), "{:?}", listing(&tmp.0));
    }

    #[test]
    fn commit_writes_a_manifest_and_force_replaces_the_old_run() {
        let tmp = Tmp::new("force");
        let target = tmp.0.join("run");
        let mut out = OutputDir::prepare(&target, false).unwrap();
        out.write("a.csv", "first", b"1").unwrap();
        out.write("b.png", "plot", b"2").unwrap();
        let names = out.commit(json!({"command": "test"})).unwrap();
        assert_eq!(names, ["a.csv", "b.png", MANIFEST]);
        assert_eq!(listing(&target), ["a.csv", "b.png", MANIFEST]);
        let m: Value =
            serde_json::from_str(&std::fs::read_to_string(target.join(MANIFEST)).unwrap()).unwrap();
        assert_eq!(m["command"], "test");
        assert_eq!(m["files"][1]["name"], "b.png");
        assert_eq!(m["files"][1]["bytes"], 1);

        // Not empty: refused without --force, before anything is written.
        let e = OutputDir::prepare(&target, false).unwrap_err();
        assert!(e.to_string().contains("--force"), "{e}");

        // A rerun writing fewer files leaves no stale b.png.
        let mut out = OutputDir::prepare(&target, true).unwrap();
        out.write("a.csv", "second", b"3").unwrap();
        out.commit(json!({})).unwrap();
        assert_eq!(listing(&target), ["a.csv", MANIFEST]);
        assert_eq!(std::fs::read(target.join("a.csv")).unwrap(), b"3");

        // A file the user put there is kept and marked in the manifest.
        std::fs::write(target.join("notes.txt"), "mine").unwrap();
        let mut out = OutputDir::prepare(&target, true).unwrap();
        out.write("c.csv", "third", b"4").unwrap();
        out.commit(json!({})).unwrap();
        assert_eq!(listing(&target), ["c.csv", MANIFEST, "notes.txt"]);
        let m: Value =
            serde_json::from_str(&std::fs::read_to_string(target.join(MANIFEST)).unwrap()).unwrap();
        assert_eq!(m["not_from_this_run"][0], "notes.txt");
        assert!(listing(&tmp.0).iter().all(|n| !n.contains("partial")));
    }

    #[test]
    fn unusable_targets_are_refused_before_any_work() {
        let tmp = Tmp::new("bad");
        let file = tmp.0.join("file");
        std::fs::write(&file, "x").unwrap();
        let e = OutputDir::prepare(&file, true).unwrap_err();
        assert!(e.to_string().contains("not a folder"), "{e}");
        let e = OutputDir::prepare(&file.join("sub"), true).unwrap_err();
        assert!(e.to_string().contains("cannot create its parent"), "{e}");
        assert!(!e.to_string().contains("Os {"), "{e}");
        let out = OutputDir::prepare(&tmp.0.join("ok"), false).unwrap();
        assert!(OutputDir::check_name("../x").is_err());
        assert!(OutputDir::check_name(MANIFEST).is_err());
        drop(out);
    }

    #[test]
    fn probe_checks_in_place_folders_and_leaves_nothing() {
        let tmp = Tmp::new("probe");
        let file = tmp.0.join("file");
        std::fs::write(&file, "x").unwrap();
        let e = OutputDir::probe(&file).unwrap_err();
        assert!(e.to_string().contains("not a folder"), "{e}");
        let e = OutputDir::probe(&file.join("a/b")).unwrap_err();
        assert!(e.to_string().contains("is not a folder"), "{e}");
        OutputDir::probe(&tmp.0.join("new/deeper")).unwrap();
        OutputDir::probe(&tmp.0).unwrap();
        assert_eq!(listing(&tmp.0), ["file"]);
        if std::fs::create_dir(Path::new("/sys/fs/bondsim-probe")).is_err()
            && Path::new("/sys/fs").is_dir()
        {
            // Not writable even by root.
            let e = OutputDir::probe(Path::new("/sys/fs/bondsim-out")).unwrap_err();
            assert!(e.to_string().contains("cannot write in /sys/fs"), "{e}");
        }
    }

    #[test]
    fn nested_listed_files_are_replaced_and_foreign_ones_kept() {
        let tmp = Tmp::new("nested");
        let target = tmp.0.join("run");
        std::fs::create_dir_all(target.join("figures")).unwrap();
        std::fs::write(target.join("figures/a.png"), "old").unwrap();
        std::fs::write(target.join("results.csv"), "old").unwrap();
        std::fs::write(
            target.join(MANIFEST),
            r#"{"files": [{"name": "figures/a.png"}, {"name": "results.csv"}, {"name": "../escape"}]}"#,
        )
        .unwrap();
        assert_eq!(previous_files(&target), ["figures/a.png", "results.csv"]);
        // Only an earlier run's files: the folder is swapped whole.
        let mut out = OutputDir::prepare(&target, true).unwrap();
        out.write("trace.csv", "t", b"1").unwrap();
        out.commit(json!({})).unwrap();
        assert_eq!(listing(&target), [MANIFEST, "trace.csv"]);

        // In place, with a file of the user's in a subfolder.
        std::fs::create_dir_all(target.join("figures")).unwrap();
        std::fs::write(target.join("figures/mine.txt"), "mine").unwrap();
        let old = previous_files(&target);
        std::fs::write(target.join("results.csv"), "rows").unwrap();
        let names =
            finish_in_place(&target, &old, &|n| n == "results.csv", &|_| "r".into()).unwrap();
        assert_eq!(names, ["results.csv", MANIFEST]);
        assert_eq!(listing(&target), ["figures", MANIFEST, "results.csv"]);
        let m: Value =
            serde_json::from_str(&std::fs::read_to_string(target.join(MANIFEST)).unwrap()).unwrap();
        assert_eq!(m["not_from_this_run"][0], "figures/mine.txt");
        assert_eq!(m["files"][0]["bytes"], 4);
    }

    #[cfg(unix)]
    #[test]
    fn an_unwritable_parent_is_found_at_prepare() {
        use std::os::unix::fs::PermissionsExt;
        let tmp = Tmp::new("ro");
        let ro = tmp.0.join("ro");
        std::fs::create_dir(&ro).unwrap();
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
        let probe = std::fs::write(ro.join("x"), "x");
        if probe.is_ok() {
            // Running as root: permissions are not enforced; nothing to test.
            std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
            return;
        }
        let e = OutputDir::prepare(&ro.join("run"), false).unwrap_err();
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
        assert!(e.to_string().contains("cannot write"), "{e}");
        assert!(e.to_string().contains("Permission denied"), "{e}");
    }
}
