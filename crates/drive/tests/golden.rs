//! The vehicle loop reproduces, byte for byte, the saved golden traces (made
//! before the layout change of issue 7 and re-made on purpose since; see
//! `tests/golden/README.md` for each file's origin). The trace CSV uses
//! round-trip float formatting, so equal bytes mean bit-identical numbers.

use std::path::{Path, PathBuf};

use bondsim_drive::vehicle_plant::simulation_from_file;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn golden(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name)
}

/// Runs `scenario` and compares its CSV with `expected`; on a difference,
/// names the first differing line.
fn check(scenario: &Path, expected: &Path) {
    let trace = simulation_from_file(scenario)
        .unwrap_or_else(|e| panic!("{}: {e}", scenario.display()))
        .run(|_| {})
        .unwrap();
    let mut got = Vec::new();
    trace.write_csv(&mut got).unwrap();
    let want = std::fs::read(expected).unwrap();
    if got != want {
        let got = String::from_utf8_lossy(&got);
        let want = String::from_utf8_lossy(&want);
        let (i, (g, w)) = got
            .lines()
            .zip(want.lines())
            .enumerate()
            .find(|(_, (g, w))| g != w)
            .unwrap_or((0, ("<length differs>", "")));
        panic!(
            "{} differs from {} at line {}:\n got  {g}\n want {w}",
            scenario.display(),
            expected.display(),
            i + 1
        );
    }
}

#[test]
fn uncontrolled_matches_golden() {
    check(
        &root().join("scenarios/uncontrolled.toml"),
        &golden("uncontrolled.csv"),
    );
}

#[test]
fn steer_control_matches_golden() {
    check(
        &root().join("scenarios/steer_control.toml"),
        &golden("steer_control.csv"),
    );
}

#[test]
fn brake_control_matches_golden() {
    check(
        &root().join("scenarios/brake_control.toml"),
        &golden("brake_control.csv"),
    );
}

#[test]
fn brake_control_measured_matches_golden() {
    check(
        &root().join("scenarios/brake_control_measured.toml"),
        &golden("brake_control_measured.csv"),
    );
}

#[test]
fn steer_control_dopri5_matches_golden() {
    check(
        &golden("steer_control_dopri5.toml"),
        &golden("steer_control_dopri5.csv"),
    );
}

#[test]
fn steer_control_implicit_matches_golden() {
    check(
        &golden("steer_control_implicit.toml"),
        &golden("steer_control_implicit.csv"),
    );
}

/// `body.attitude_coupling = "paper"` is the model before the consistent
/// attitude coupling: `steer_control_paper.csv` is the `steer_control.csv`
/// golden as it was before that change, kept byte for byte (README).
#[test]
fn steer_control_paper_attitude_coupling_matches_the_golden_before_the_fix() {
    check(
        &golden("steer_control_paper.toml"),
        &golden("steer_control_paper.csv"),
    );
}
