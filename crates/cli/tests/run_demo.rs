//! Runs `bondsim run` and `bondsim demo` end to end: output files, the
//! output-folder guard, bad scenario files, determinism.

mod common;
use common::{bondsim, stderr, stdout};

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Columns every trace.csv must have.
const REQUIRED: &[&str] = &[
    "t",
    "u",
    "v",
    "yaw_rate",
    "yaw_rate_ref",
    "ay",
    "ax",
    "delta",
    "steer_motor_current",
    "brake_current_fl",
    "brake_current_fr",
    "brake_current_rl",
    "brake_current_rr",
    "slip_fl",
    "slip_fr",
    "slip_rl",
    "slip_rr",
    "normal_force_fl",
    "normal_force_fr",
    "normal_force_rl",
    "normal_force_rr",
    "x",
    "y",
    "psi",
];

const FIGURES: &[&str] = &[
    "fig08_yaw_uncontrolled.png",
    "fig09_lateral_acceleration.png",
    "fig10_yaw_steer_control.png",
    "fig11_steer_motor_current.png",
    "fig12_yaw_brake_control.png",
    "fig13_brake_current_rl.png",
    "fig14_forward_speed.png",
    "fig15_yaw_brake_measured_reference.png",
    "fig16_brake_current_rl_measured_reference.png",
];

const RUN_FIGURES: &[&str] = &[
    "yaw_rate.png",
    "lateral_acceleration.png",
    "steering.png",
    "brake_currents.png",
    "speed.png",
    "trajectory.png",
];

fn scenario(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name)
        .display()
        .to_string()
}

/// A fresh, unique, not yet existing path under the system temp folder;
/// removed (with its contents) when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> Self {
        static COUNT: AtomicUsize = AtomicUsize::new(0);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let dir = std::env::temp_dir().join(format!(
            "bondsim-cli-test-{tag}-{}-{}-{nanos}",
            std::process::id(),
            COUNT.fetch_add(1, Ordering::Relaxed)
        ));
        TempDir(dir)
    }

    fn path(&self) -> &Path {
        &self.0
    }

    fn join(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }

    fn arg(&self) -> String {
        self.0.display().to_string()
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn assert_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        bytes.len() > 1000,
        "{} is {} bytes",
        path.display(),
        bytes.len()
    );
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
}

/// Checks the header of a trace CSV and returns its number of data rows.
fn assert_trace(path: &Path) -> usize {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    for c in REQUIRED {
        assert!(
            header.contains(c),
            "{}: no column {c} in {header:?}",
            path.display()
        );
    }
    let rows: Vec<&str> = lines.collect();
    for row in &rows {
        assert_eq!(
            row.split(',').count(),
            header.len(),
            "{}: {row}",
            path.display()
        );
    }
    rows.len()
}

/// A copy of a shipped scenario with one line replaced.
fn edited_scenario(dir: &TempDir, name: &str, from: &str, to: &str) -> String {
    let text = std::fs::read_to_string(scenario("uncontrolled.toml")).unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with(from))
        .unwrap_or_else(|| panic!("no line starting with {from}"));
    let text = text.replacen(line, to, 1);
    std::fs::create_dir_all(dir.path()).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

#[test]
fn demo_writes_every_figure_trace_and_summary() {
    let dir = TempDir::new("demo");
    let o = bondsim(&["demo", "--out", &dir.arg()]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in FIGURES {
        assert_png(&dir.join(f));
    }
    let names = [
        "uncontrolled",
        "steer_control",
        "brake_control",
        "brake_control_measured",
    ];
    for case in names {
        assert_eq!(
            assert_trace(&dir.join(&format!("{case}.csv"))),
            1001,
            "{case}"
        );
    }
    // The demo's traces are byte-identical to the golden traces saved
    // before the layer split (crates/drive/tests/golden/README.md).
    let golden = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../drive/tests/golden");
    for case in ["uncontrolled", "steer_control", "brake_control"] {
        let got = std::fs::read(dir.join(&format!("{case}.csv"))).unwrap();
        let want = std::fs::read(golden.join(format!("{case}.csv"))).unwrap();
        assert!(got == want, "{case}.csv differs from its golden trace");
    }
    let md = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    assert!(md.contains("| case |"), "{md}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let cases = json["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 4);
    let out = stdout(&o);
    for (case, row) in names.iter().zip(cases) {
        assert!(md.contains(&format!("| {case} |")), "{md}");
        assert!(out.contains(case), "{out}");
        assert_eq!(row["case"], *case);
    }
    // The paper's story: about 80 % of the neutral-steer yaw rate without
    // control, the reference with the steering controller; the brake
    // controller (reference at the initial speed) slows the car and loses it
    // (Fig. 12: 0.40 of U0 delta / L over t >= 5 s), and with the reference
    // at the measured speed (our improvement) it keeps it; the brake
    // controller uses the left-rear brake, the steering one does not.
    let num = |k: usize, key: &str| cases[k][key].as_f64().unwrap();
    assert!((num(0, "yaw_rate_ratio") - 0.8).abs() < 0.05, "{json}");
    assert!((num(0, "ay_mean_g") - 0.2).abs() < 0.03, "{json}");
    assert!(num(0, "ay_min_g") < num(0, "ay_mean_g") && num(0, "ay_mean_g") < num(0, "ay_max_g"));
    assert!((num(1, "yaw_rate_ratio") - 1.0).abs() < 0.05, "{json}");
    assert!((num(2, "yaw_rate_ratio") - 0.403).abs() < 0.03, "{json}");
    assert!((num(3, "yaw_rate_ratio") - 1.0).abs() < 0.005, "{json}");
    assert!(
        num(2, "final_speed") < 0.1 && num(3, "final_speed") > 7.0,
        "{json}"
    );
    assert!(num(1, "peak_steer_current") > 0.0 && num(1, "peak_brake_current_rl") == 0.0);
    assert!(num(2, "peak_brake_current_rl") > 0.0 && num(2, "peak_steer_current") == 0.0);
    assert!(num(2, "final_speed") < num(1, "final_speed"), "{json}");

    // A second demo into the same folder is refused without --force.
    let o = bondsim(&["demo", "--out", &dir.arg()]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.starts_with("error: ") && e.contains(&dir.arg()) && e.contains("--force"),
        "{e}"
    );
}

#[test]
fn run_writes_the_trace_plots_and_a_summary() {
    let dir = TempDir::new("run");
    let o = bondsim(&["run", &scenario("uncontrolled.toml"), "--out", &dir.arg()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(assert_trace(&dir.join("trace.csv")), 1001);
    for f in RUN_FIGURES {
        assert_png(&dir.join(f));
    }
    let out = stdout(&o);
    assert!(
        out.contains("uncontrolled") && out.contains("yaw rate / neutral"),
        "{out}"
    );
    // The summary --help promises is written too, and every file is in the
    // manifest; the trace's units are in its sidecar.
    let md = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    assert!(md.contains("| uncontrolled |"), "{md}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["cases"][0]["case"], "uncontrolled");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    let listed: Vec<&str> = manifest["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["name"].as_str().unwrap())
        .collect();
    let mut present: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "manifest.json")
        .collect();
    present.sort();
    let mut sorted = listed.clone();
    sorted.sort();
    assert_eq!(present, sorted);
    for f in ["trace.csv", "trace.json", "summary.md", "summary.json"] {
        assert!(listed.contains(&f), "{f} not in {listed:?}");
    }
    let units: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("trace.json")).unwrap()).unwrap();
    let unit = |name: &str| {
        units["columns"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["name"] == name)
            .unwrap_or_else(|| panic!("{name} missing"))["unit"]
            .clone()
    };
    assert_eq!(unit("t"), "s");
    assert_eq!(unit("u"), "m/s");
    assert_eq!(unit("yaw_rate"), "rad/s");
    assert_eq!(unit("brake_current_rl"), "A");
    assert_eq!(unit("normal_force_fl"), "N");
    assert_eq!(units["rows"], 1001);
    assert!(
        units["columns"]
            .as_array()
            .unwrap()
            .iter()
            .all(|c| !c["unit"].as_str().unwrap().is_empty())
    );
}

#[test]
fn an_unusable_output_folder_fails_before_simulating_and_force_leaves_no_stale_files() {
    let dir = TempDir::new("atomic");
    std::fs::create_dir_all(dir.path()).unwrap();
    std::fs::write(dir.join("file"), "x").unwrap();
    let sc = scenario("uncontrolled.toml");
    // A folder below a file cannot be created: refused at once, nothing run.
    let start = std::time::Instant::now();
    let o = bondsim(&[
        "run",
        &sc,
        "--out",
        &dir.join("file/sub").display().to_string(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("file/sub") && e.contains("cannot create"), "{e}");
    assert!(!e.contains("Os {"), "no Rust debug text: {e}");
    assert!(stdout(&o).is_empty());
    let refused = start.elapsed();

    // A rerun with --force over an earlier run: its stale files are gone.
    let out = dir.join("run");
    let o = bondsim(&["run", &sc, "--out", &out.display().to_string()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        refused < start.elapsed() / 2,
        "the refusal came before the run"
    );
    std::fs::write(out.join("stale.png"), "old").unwrap();
    let m = out.join("manifest.json");
    let mut manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&m).unwrap()).unwrap();
    manifest["files"]
        .as_array_mut()
        .unwrap()
        .push(serde_json::json!({"name": "stale.png"}));
    std::fs::write(&m, manifest.to_string()).unwrap();
    let o = bondsim(&["run", &sc, "--out", &out.display().to_string(), "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        !out.join("stale.png").exists(),
        "stale file of the old run left"
    );
    assert!(out.join("trace.csv").exists());
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("partial"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn run_refuses_a_non_empty_folder_without_force() {
    let dir = TempDir::new("force");
    std::fs::create_dir_all(dir.path()).unwrap();
    std::fs::write(dir.join("keep.txt"), "mine").unwrap();
    let sc = scenario("uncontrolled.toml");
    let o = bondsim(&["run", &sc, "--out", &dir.arg()]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.starts_with("error: ") && e.contains(&dir.arg()) && e.contains("not empty"),
        "{e}"
    );
    assert!(!dir.join("trace.csv").exists());

    let o = bondsim(&["run", &sc, "--out", &dir.arg(), "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_trace(&dir.join("trace.csv"));
    assert_eq!(
        std::fs::read_to_string(dir.join("keep.txt")).unwrap(),
        "mine"
    );
    // The file bondsim did not write is kept and marked in the manifest.
    let manifest = std::fs::read_to_string(dir.join("manifest.json")).unwrap();
    let manifest: serde_json::Value = serde_json::from_str(&manifest).unwrap();
    assert_eq!(manifest["not_from_this_run"][0], "keep.txt");

    // An output path that is a file is an error too.
    let o = bondsim(&[
        "run",
        &sc,
        "--out",
        &dir.join("keep.txt").display().to_string(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("keep.txt"), "{}", stderr(&o));
}

#[test]
fn bad_scenarios_exit_non_zero_naming_the_file_and_key() {
    let dir = TempDir::new("bad");
    let out = dir.join("out").display().to_string();
    let missing = dir.join("missing.toml").display().to_string();
    let unknown = edited_scenario(
        &dir,
        "unknown.toml",
        "seed = 1  ",
        "seed = 1\nbogus_key = 3",
    );
    let bad_value = edited_scenario(&dir, "bad_value.toml", "duration = 10.0", "duration = -1.0");
    let bad_type = edited_scenario(&dir, "bad_type.toml", "speed = 12.5", "speed = \"fast\"");
    for (file, needles) in [
        (&missing, &["cannot read"][..]),
        (&unknown, &["bogus_key", "line 11"][..]),
        (&bad_value, &["sim.duration", "> 0"][..]),
        (&bad_type, &["speed", "line 13"][..]),
    ] {
        let o = bondsim(&["run", file, "--out", &out]);
        assert_eq!(o.status.code(), Some(1), "{file}");
        let e = stderr(&o);
        assert!(e.starts_with(&format!("error: {file}")), "{e}");
        for n in needles {
            assert!(e.contains(n), "{file}: `{n}` not in {e}");
        }
        assert!(!e.contains("panicked"), "{e}");
        assert!(stdout(&o).is_empty());
        assert!(!Path::new(&out).exists(), "no output for a bad scenario");
    }
}

#[test]
fn the_same_scenario_gives_a_byte_identical_trace() {
    let a = TempDir::new("det-a");
    let b = TempDir::new("det-b");
    let sc = scenario("brake_control.toml");
    for dir in [&a, &b] {
        let o = bondsim(&["run", &sc, "--out", &dir.arg()]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let ta = std::fs::read(a.join("trace.csv")).unwrap();
    let tb = std::fs::read(b.join("trace.csv")).unwrap();
    assert!(!ta.is_empty());
    assert!(ta == tb, "traces differ");
}
