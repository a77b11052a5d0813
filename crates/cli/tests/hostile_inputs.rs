//! The CLI as a newcomer with hostile inputs meets it (issue 11): values
//! far outside their range, and what is recorded with a run that had some.

use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

fn bondsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bondsim"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fresh folder (removed at the end of the test).
struct Tmp(PathBuf);

impl Tmp {
    fn new(tag: &str) -> Self {
        static N: AtomicUsize = AtomicUsize::new(0);
        let p = std::env::temp_dir().join(format!(
            "bondsim-hostile-{tag}-{}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        Self(p)
    }
    fn file(&self, name: &str, text: &str) -> String {
        let p = self.0.join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    }
    fn arg(&self, rel: &str) -> String {
        self.0.join(rel).display().to_string()
    }
}

impl Drop for Tmp {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn json(path: PathBuf) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// A speed beyond the plausible range: the run goes ahead with a warning
/// that names the file, line and key, on stderr and in the summary and
/// manifest; a speed that cannot be is refused before anything is written.
#[test]
fn scenario_values_out_of_range_warn_or_are_refused() {
    let tmp = Tmp::new("ranges");
    let sc = tmp.file(
        "fast.toml",
        "[sim]\nduration = 0.05\n\n[initial]\nspeed = 80.0\n",
    );
    let o = bondsim(&["run", &sc, "--out", &tmp.arg("out")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let want =
        format!("{sc}:5: `initial.speed` = 80 m/s is outside the plausible range [0, 70] m/s");
    assert!(
        stderr(&o).contains(&format!("warning: {want}")),
        "{}",
        stderr(&o)
    );
    for file in ["summary.json", "manifest.json"] {
        let j = json(tmp.0.join("out").join(file));
        let warnings = if file == "summary.json" {
            j["cases"][0]["warnings"].clone()
        } else {
            j["warnings"].clone()
        };
        assert!(
            warnings
                .as_array()
                .unwrap()
                .iter()
                .any(|w| w.as_str().unwrap().starts_with(&want)),
            "{file}: {warnings}"
        );
    }

    let sc = tmp.file(
        "absurd.toml",
        "[sim]\nduration = 0.05\n[initial]\nspeed = 1e6\n",
    );
    let o = bondsim(&["run", &sc, "--out", &tmp.arg("absurd")]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.starts_with(&format!(
            "error: {sc}:4: `initial.speed`: expected a value in the possible range"
        )),
        "{e}"
    );
    assert!(!tmp.0.join("absurd").exists());
}
