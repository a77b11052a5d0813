//! `bondsim model ...` on inputs that used to crash it: names and units of
//! 65 536+ characters (the table printer's width argument overflowed), and
//! a stdout closed before the output is written (`... | head -1`).

mod common;
use common::{TempDir, example};

use std::io::Read;
use std::process::{Command, Stdio};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_bondsim"))
}

#[test]
fn names_and_units_of_70000_characters_print() {
    let long = "m".repeat(70_000);
    let unit = "u".repeat(70_000);
    let text = format!(
        "bonds = [[\"push\", \"{long}\"]]\n\n[elements]\npush = {{ kind = \"Se\", value = \"1.0\" }}\n{long} = {{ kind = \"I\", m = \"2.0\", unit = \"{unit}\" }}\n"
    );
    let dir = TempDir::new("long-name");
    let path = dir.join("long.toml");
    std::fs::write(&path, text).unwrap();
    let p = path.display().to_string();
    for args in [
        vec!["model", "info", p.as_str()],
        vec!["model", "info", p.as_str(), "--json"],
        vec!["model", "equations", p.as_str()],
        vec!["model", "linearize", p.as_str()],
    ] {
        let o = bin().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(out.contains(&long[..1000]), "{args:?}");
    }
    // The table keeps one line per state: name, unit, kind.
    let o = bin().args(["model", "info", &p]).output().unwrap();
    let out = String::from_utf8(o.stdout).unwrap();
    let row = out.lines().find(|l| l.contains(&long)).unwrap();
    assert!(
        row.contains(&unit) && row.ends_with("energy"),
        "{}",
        &row[row.len() - 20..]
    );
}

/// Runs `args` with stdout a pipe whose reading end is closed at once:
/// every write fails with EPIPE. The command must exit 0 quietly.
fn closed_stdout(args: &[&str]) {
    let mut child = bin()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Close the reading end before the child (which first builds the model)
    // writes anything.
    drop(child.stdout.take());
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    assert!(status.success(), "{args:?}: {status} {err}");
    assert!(err.is_empty(), "{args:?}: {err}");
}

#[test]
fn a_closed_stdout_ends_model_commands_quietly() {
    let qc = example("quarter_car.toml");
    closed_stdout(&["model", "info", "--json"]);
    closed_stdout(&["model", "info"]);
    closed_stdout(&["model", "info", &qc, "--json"]);
    closed_stdout(&["model", "equations"]);
    closed_stdout(&["model", "equations", "--latex"]);
    closed_stdout(&["model", "graph"]);
    closed_stdout(&["model", "rust"]);
    closed_stdout(&["model", "linearize", "--speed", "12.5", "--json"]);
    closed_stdout(&["model", "linearize", &qc]);
}
