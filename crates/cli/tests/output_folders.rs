//! The output folders of `simulate`, `test` and `sweep` (issue 11.4): an
//! unusable folder is refused before any simulation, `--force` over an
//! earlier run leaves none of its files, and `manifest.json` lists exactly
//! the files in the folder. (`run` and `demo`: crates/cli/tests/run_demo.rs.)

mod common;
use common::{bondsim, root, stderr};

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        stderr(o)
    );
}

/// A fresh folder (removed at the end of the test).
struct Tmp(PathBuf);

impl Tmp {
    fn new(tag: &str) -> Self {
        static N: AtomicUsize = AtomicUsize::new(0);
        let p = std::env::temp_dir().join(format!(
            "bondsim-outfolders-{tag}-{}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        Self(p)
    }
    fn join(&self, rel: &str) -> PathBuf {
        self.0.join(rel)
    }
    fn arg(&self, rel: &str) -> String {
        self.join(rel).display().to_string()
    }
}

impl Drop for Tmp {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Every file below `dir`, relative, `/`-separated.
fn files(dir: &Path) -> BTreeSet<String> {
    fn walk(root: &Path, rel: &Path, out: &mut BTreeSet<String>) {
        for e in std::fs::read_dir(root.join(rel)).unwrap() {
            let e = e.unwrap();
            let p = rel.join(e.file_name());
            if e.file_type().unwrap().is_dir() {
                walk(root, &p, out);
            } else {
                out.insert(p.display().to_string().replace('\\', "/"));
            }
        }
    }
    let mut out = BTreeSet::new();
    walk(dir, Path::new(""), &mut out);
    out
}

/// The names `manifest.json` lists under `files`, and under
/// `not_from_this_run`.
fn manifest(dir: &Path) -> (BTreeSet<String>, BTreeSet<String>) {
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    let names = |key: &str, field: Option<&str>| -> BTreeSet<String> {
        m[key]
            .as_array()
            .unwrap_or_else(|| panic!("manifest without `{key}`: {m}"))
            .iter()
            .map(|f| {
                let v = field.map_or(f, |k| &f[k]);
                v.as_str().unwrap().to_string()
            })
            .collect()
    };
    (
        names("files", Some("name")),
        names("not_from_this_run", None),
    )
}

/// The manifest lists exactly the files in `dir` (besides itself and the
/// ones in `foreign`, which it lists as not from this run).
fn assert_manifest_exact(dir: &Path, foreign: &[&str]) {
    let (listed, not_ours) = manifest(dir);
    let foreign: BTreeSet<String> = foreign.iter().map(|s| s.to_string()).collect();
    let mut present = files(dir);
    assert!(present.remove("manifest.json"));
    let ours: BTreeSet<String> = present.difference(&foreign).cloned().collect();
    assert_eq!(listed, ours, "manifest `files` against the folder");
    assert_eq!(not_ours, foreign, "manifest `not_from_this_run`");
}

/// A sweep of `runs` runs of the uncontrolled scenario shortened to
/// `duration` s, in `tmp`: returns the sweep file.
fn sweep_file(tmp: &Tmp, runs: u64, duration: f64) -> String {
    let base = std::fs::read_to_string(root().join("scenarios/uncontrolled.toml")).unwrap();
    let base = base.replace("duration = 10.0 ", &format!("duration = {duration:?} "));
    assert!(base.contains(&format!("duration = {duration:?}")));
    std::fs::write(tmp.join("base.toml"), base).unwrap();
    let sweep = format!(
        "[sweep]\nscenario = \"base.toml\"\nsamples = {runs}\nseed = 1\nmetrics = [\"final_speed\"]\n\
         [[sweep.axis]]\nkey = \"road.seed\"\ndistribution = {{ kind = \"seed\" }}\n"
    );
    std::fs::write(tmp.join("sweep.toml"), sweep).unwrap();
    tmp.arg("sweep.toml")
}

/// Folders that cannot be written: below a file, and (on Linux) inside
/// `/sys`, which even root cannot write.
fn unusable(tmp: &Tmp) -> Vec<String> {
    std::fs::write(tmp.join("file"), "x").unwrap();
    let mut v = vec![tmp.arg("file/sub"), tmp.arg("file")];
    let sys = Path::new("/sys/fs");
    if sys.is_dir() && std::fs::create_dir(sys.join("bondsim-probe")).is_err() {
        v.push("/sys/fs/bondsim-out".to_string());
    }
    v
}

fn assert_refused(o: &Output, dir: &str, started: Instant) {
    assert_eq!(o.status.code(), Some(1), "{dir}: {}", stderr(o));
    let e = stderr(o);
    assert!(e.starts_with("error: ") && e.contains(dir), "{e}");
    assert!(
        e.contains("cannot") || e.contains("not a folder"),
        "{dir}: {e}"
    );
    assert!(!e.contains("Os {"), "Rust debug text: {e}");
    assert!(
        o.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    // Each job below takes minutes; a refusal before it starts takes a
    // fraction of a second even on a loaded machine.
    assert!(
        started.elapsed() < Duration::from_secs(60),
        "{dir}: refused only after {:?}",
        started.elapsed()
    );
}

#[test]
fn unusable_folders_are_refused_before_any_simulation() {
    let tmp = Tmp::new("unusable");
    // 20 000 runs of 10 s: far longer than the bound in `assert_refused`,
    // even to prepare.
    let sweep = sweep_file(&tmp, 20_000, 10.0);
    let rlc = root().join("examples/rlc.toml").display().to_string();
    for dir in unusable(&tmp) {
        let t = Instant::now();
        let o = bondsim(&["sweep", &sweep, "--out", &dir, "--force"]);
        assert_refused(&o, &dir, t);
        let t = Instant::now();
        let o = bondsim(&[
            "simulate",
            &rlc,
            "--duration",
            "1e5",
            "--integrator",
            "rk4",
            "--step",
            "1e-4",
            "--interval",
            "10",
            "--out",
            &dir,
            "--force",
        ]);
        assert_refused(&o, &dir, t);
        let t = Instant::now();
        let o = bondsim(&["test", "iso7401", "--out", &dir, "--force"]);
        assert_refused(&o, &dir, t);
    }
    // Nothing was left behind next to the folders.
    let left: Vec<_> = files(&tmp.0)
        .into_iter()
        .filter(|n| n.contains("partial") || n.contains("probe"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn simulate_force_over_an_older_run_leaves_none_of_its_files() {
    let tmp = Tmp::new("simulate");
    let rlc = root().join("examples/rlc.toml").display().to_string();
    let out = tmp.arg("out");
    let run = |extra: &[&str]| {
        let mut args = vec!["simulate", &rlc, "--duration", "0.2", "--out", &out];
        args.extend_from_slice(extra);
        bondsim(&args)
    };
    ok(&run(&["--figures", "svg"]));
    assert!(tmp.join("out/signals.svg").is_file());
    assert_manifest_exact(&tmp.join("out"), &[]);
    ok(&run(&["--force"]));
    let now = files(&tmp.join("out"));
    assert!(now.iter().all(|n| !n.ends_with(".svg")), "{now:?}");
    assert!(now.contains("signals.png"), "{now:?}");
    assert_manifest_exact(&tmp.join("out"), &[]);

    // Over a sweep's folder (results, figures/ and traces/ listed in its
    // manifest): none of the sweep's files stay, a file of the user's does.
    let sweep = sweep_file(&tmp, 2, 0.2);
    let swept = tmp.arg("swept");
    ok(&bondsim(&["sweep", &sweep, "--out", &swept, "--traces"]));
    std::fs::write(tmp.join("swept/notes.txt"), "mine").unwrap();
    ok(&bondsim(&[
        "simulate",
        &rlc,
        "--duration",
        "0.2",
        "--out",
        &swept,
        "--force",
    ]));
    let now = files(&tmp.join("swept"));
    assert!(
        now.iter()
            .all(|n| !n.starts_with("traces") && !n.starts_with("figures") && n != "results.csv"),
        "{now:?}"
    );
    assert!(!tmp.join("swept/traces").exists() && !tmp.join("swept/figures").exists());
    assert_manifest_exact(&tmp.join("swept"), &["notes.txt"]);
}

#[test]
fn test_force_over_an_older_run_leaves_none_of_its_files() {
    let tmp = Tmp::new("test");
    let out = tmp.arg("out");
    let run = |extra: &[&str]| {
        let mut args = vec!["test", "iso4138", "--control", "none", "--out", &out];
        args.extend_from_slice(extra);
        bondsim(&args)
    };
    ok(&run(&["--figures", "svg"]));
    let first = files(&tmp.join("out"));
    assert!(first.iter().any(|n| n.ends_with(".svg")), "{first:?}");
    assert_manifest_exact(&tmp.join("out"), &[]);
    ok(&run(&["--force"]));
    let now = files(&tmp.join("out"));
    assert!(now.iter().all(|n| !n.ends_with(".svg")), "{now:?}");
    assert!(now.iter().any(|n| n.ends_with(".png")), "{now:?}");
    assert_manifest_exact(&tmp.join("out"), &[]);
}

#[test]
fn sweep_force_over_an_older_run_leaves_none_of_its_files_and_lists_its_own() {
    let tmp = Tmp::new("sweep");
    let rlc = root().join("examples/rlc.toml").display().to_string();
    let out = tmp.arg("out");
    // An earlier `simulate` in the folder, and a file of the user's.
    ok(&bondsim(&[
        "simulate",
        &rlc,
        "--duration",
        "0.2",
        "--out",
        &out,
    ]));
    let old = files(&tmp.join("out"));
    assert!(old.contains("trace.csv") && old.contains("signals.png"));
    std::fs::write(tmp.join("out/notes.txt"), "mine").unwrap();

    let sweep = sweep_file(&tmp, 3, 0.2);
    ok(&bondsim(&[
        "sweep", &sweep, "--out", &out, "--force", "--traces",
    ]));
    let now = files(&tmp.join("out"));
    for stale in old.iter().filter(|n| *n != "manifest.json") {
        assert!(
            !now.contains(stale),
            "stale {stale} of the earlier run: {now:?}"
        );
    }
    assert!(now.contains("results.csv") && now.contains("traces/run-000002.csv"));
    assert_eq!(
        std::fs::read_to_string(tmp.join("out/notes.txt")).unwrap(),
        "mine"
    );
    assert_manifest_exact(&tmp.join("out"), &["notes.txt"]);

    // Resumed and merged folders are listed exactly too.
    ok(&bondsim(&[
        "sweep", &sweep, "--out", &out, "--resume", "--traces",
    ]));
    assert_manifest_exact(&tmp.join("out"), &["notes.txt"]);
    let merged = tmp.arg("merged");
    ok(&bondsim(&[
        "sweep",
        "merge",
        &tmp.arg("out"),
        "--out",
        &merged,
    ]));
    assert_manifest_exact(&tmp.join("merged"), &[]);
}
