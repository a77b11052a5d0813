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

/// The trace CSV of `scenario`, as `bondsim run` writes it.
fn trace_csv(scenario: &Path) -> Vec<u8> {
    let trace = simulation_from_file(scenario)
        .unwrap_or_else(|e| panic!("{}: {e}", scenario.display()))
        .run(|_| {})
        .unwrap();
    let mut csv = Vec::new();
    trace.write_csv(&mut csv).unwrap();
    csv
}

/// Runs `scenario` and compares its CSV with `expected`; on a difference,
/// names the first differing line.
fn check(scenario: &Path, expected: &Path) {
    let got = trace_csv(scenario);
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

/// The largest deviation of `scenario`'s trace from the CSV `expected`,
/// each value's |got - want| divided by the largest |want| of its column
/// (so values near a zero crossing are not judged by their own tiny
/// magnitude). Same columns and rows are required.
fn deviation(scenario: &Path, expected: &Path) -> f64 {
    let got = trace_csv(scenario);
    let got = String::from_utf8(got).unwrap();
    let want = std::fs::read_to_string(expected).unwrap();
    let rows = |text: &str| -> (String, Vec<Vec<f64>>) {
        let mut lines = text.lines();
        let header = lines.next().unwrap().to_string();
        let values = lines
            .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
            .collect();
        (header, values)
    };
    let (got_header, got) = rows(&got);
    let (want_header, want) = rows(&want);
    assert_eq!(got_header, want_header, "{}", expected.display());
    assert_eq!(got.len(), want.len(), "{}", expected.display());
    let columns = want_header.split(',').count();
    let scale: Vec<f64> = (0..columns)
        .map(|j| want.iter().map(|r| r[j].abs()).fold(0.0, f64::max))
        .collect();
    let mut worst: f64 = 0.0;
    for (g, w) in got.iter().zip(&want) {
        for j in 0..columns {
            let d = (g[j] - w[j]).abs();
            if d > 0.0 {
                worst = worst.max(d / scale[j]);
            }
        }
    }
    worst
}

/// The switch from glibc's sin/cos/atan2 to the `libm` crate's (issue 9,
/// session 5) moved the results by rounding only: the three demo cases stay
/// within 1e-11 of each column's largest magnitude of the traces made
/// before it with glibc (`golden/glibc_sincos/`, the goldens of the commit
/// before, copied; measured 1.1e-12 at most). A change that moves results
/// on purpose makes this fail: then delete this test and that folder (see
/// `tests/golden/README.md`).
#[test]
fn demo_cases_are_within_rounding_of_the_glibc_sincos_traces() {
    for case in ["uncontrolled", "steer_control", "brake_control"] {
        let d = deviation(
            &root().join(format!("scenarios/{case}.toml")),
            &golden(&format!("glibc_sincos/{case}.csv")),
        );
        assert!(
            d <= 1e-11,
            "{case}: deviation {d:e} of a column's largest magnitude from the glibc trace"
        );
    }
}
