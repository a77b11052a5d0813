//! `bondsim sweep` end to end: thread-count independence, shards run as
//! separate processes (with the Slurm and Kubernetes variables) merged
//! into the single-process table byte for byte, resume after Ctrl-C, and
//! bad input rejected before any run.

mod common;
use common::TempDir;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bondsim() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_bondsim"));
    // The scheduler variables of the machine running the tests must not
    // choose a shard.
    for v in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_STEP",
        "JOB_COMPLETION_INDEX",
        "BONDSIM_SHARD_COUNT",
    ] {
        c.env_remove(v);
    }
    c
}

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

/// A fresh folder holding a short version of the uncontrolled demo
/// scenario (`duration` s) and the sweep file `sweep` (its `scenario`
/// key pointing at it), removed when dropped.
fn setup(duration: f64, sweep: &str) -> TempDir {
    let dir = TempDir::new("sweep-test");
    let base = std::fs::read_to_string(repo("scenarios/uncontrolled.toml")).unwrap();
    let base = base.replace("duration = 10.0 ", &format!("duration = {duration:?} "));
    assert!(base.contains(&format!("duration = {duration:?}")));
    std::fs::write(dir.join("base.toml"), base).unwrap();
    std::fs::write(dir.join("sweep.toml"), sweep).unwrap();
    dir
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn fails(out: &Output) -> String {
    assert!(!out.status.success(), "expected a failure");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn sweep(dir: &Path, out: &str, extra: &[&str]) -> Output {
    bondsim()
        .arg("sweep")
        .arg(dir.join("sweep.toml"))
        .arg("--out")
        .arg(dir.join(out))
        .args(extra)
        .output()
        .unwrap()
}

fn results(dir: &Path, out: &str) -> String {
    std::fs::read_to_string(dir.join(out).join("results.csv")).unwrap()
}

const MC: &str = r#"
[sweep]
scenario = "base.toml"
samples = 12
design = "latin_hypercube"
seed = 11
metrics = ["yaw_ratio", "final_speed", "max_abs_slip_rl"]
[[sweep.axis]]
key = "initial.speed"
range = { from = 10.0, to = 16.0, count = 3 }
[[sweep.axis]]
key = "vehicle.tyre.road_friction"
distribution = { kind = "truncated_normal", mean = 0.8, std = 0.2, low = 0.3, high = 1.0 }
[[sweep.axis]]
key = "road.seed"
distribution = { kind = "seed" }
"#;

#[test]
fn one_and_two_threads_give_the_same_bytes() {
    let dir = setup(0.5, MC);
    let text = ok(&sweep(&dir, "j1", &["--jobs", "1"]));
    assert!(text.contains("ran 12 runs"), "{text}");
    ok(&sweep(&dir, "j2", &["--jobs", "2", "--traces"]));
    let (a, b) = (results(&dir, "j1"), results(&dir, "j2"));
    assert_eq!(a, b);
    // 12 rows, every run ok, each with its own road.
    let lines: Vec<&str> = a.lines().collect();
    assert_eq!(
        lines[0],
        "run,initial.speed,vehicle.tyre.road_friction,road.seed,yaw_ratio,final_speed,max_abs_slip_rl,warnings,status"
    );
    assert_eq!(lines.len(), 13);
    let seeds: std::collections::BTreeSet<&str> = lines[1..]
        .iter()
        .map(|l| l.split(',').nth(3).unwrap())
        .collect();
    assert_eq!(seeds.len(), 12);
    assert!(lines[1..].iter().all(|l| l.ends_with(",ok")), "{a}");
    // Friction within the truncation; speeds on the 3 levels, 4 runs each.
    for l in &lines[1..] {
        let f: Vec<&str> = l.split(',').collect();
        let mu: f64 = f[2].parse().unwrap();
        assert!((0.3..=1.0).contains(&mu), "{l}");
        assert!(["10.0", "13.0", "16.0"].contains(&f[1]), "{l}");
    }
    for name in [
        "manifest.json",
        "summary.md",
        "figures/hist_final_speed.png",
    ] {
        assert!(dir.join("j1").join(name).is_file(), "{name}");
    }
    assert!(dir.join("j2/traces/run-000011.csv").is_file());
    let summary = std::fs::read_to_string(dir.join("j1/summary.md")).unwrap();
    assert!(summary.contains("| final_speed | 12 |"), "{summary}");
    let manifest = std::fs::read_to_string(dir.join("j1/manifest.json")).unwrap();
    assert!(manifest.contains("\"complete\": true"), "{manifest}");
    // A traced run's trace gives the row's metric: the same code as a run.
    let trace = std::fs::read_to_string(dir.join("j2/traces/run-000011.csv")).unwrap();
    let last = trace.lines().last().unwrap();
    let header: Vec<&str> = trace.lines().next().unwrap().split(',').collect();
    let u = header.iter().position(|h| *h == "u").unwrap();
    let final_u = last.split(',').nth(u).unwrap();
    assert_eq!(lines[12].split(',').nth(5).unwrap(), final_u);
}

#[test]
fn four_shards_in_separate_processes_merge_to_the_single_run() {
    let dir = setup(0.3, &MC.replace("samples = 12", "samples = 10"));
    ok(&sweep(&dir, "all", &["--no-figures"]));
    // Two shards as Slurm array tasks 1-4 (offset by the minimum), two as
    // Kubernetes Indexed Job pods; all four at once.
    let envs: [Vec<(&str, &str)>; 4] = [
        vec![
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ],
        vec![
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ],
        vec![("JOB_COMPLETION_INDEX", "2"), ("BONDSIM_SHARD_COUNT", "4")],
        vec![("JOB_COMPLETION_INDEX", "3")],
    ];
    let children: Vec<_> = envs
        .iter()
        .enumerate()
        .map(|(k, env)| {
            let mut c = bondsim();
            c.arg("sweep")
                .arg(dir.join("sweep.toml"))
                .arg("--out")
                .arg(dir.join(format!("shard{k}")))
                .args(["--jobs", "1", "--no-figures"]);
            if k == 3 {
                c.args(["--shard-count", "4"]);
            }
            c.envs(env.iter().copied())
                .stdout(Stdio::piped())
                .stderr(Stdio::piped());
            c.spawn().unwrap()
        })
        .collect();
    for (k, child) in children.into_iter().enumerate() {
        let out = child.wait_with_output().unwrap();
        let text = ok(&out);
        assert!(text.contains(&format!("shard {k}/4")), "{text}");
    }
    // Shard k holds runs k, k + 4, ...
    let s1 = results(&dir, "shard1");
    let runs: Vec<&str> = s1
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(runs, ["1", "5", "9"]);

    let merged = dir.join("merged");
    let mut m = bondsim();
    m.args(["sweep", "merge"]);
    for k in [2, 0, 3, 1] {
        m.arg(dir.join(format!("shard{k}")));
    }
    ok(&m.arg("--out").arg(&merged).output().unwrap());
    assert_eq!(results(&dir, "merged"), results(&dir, "all"));
    assert!(merged.join("figures/hist_final_speed.png").is_file());

    // A missing shard is reported with the missing runs.
    let e = fails(
        &bondsim()
            .args(["sweep", "merge"])
            .arg(dir.join("shard0"))
            .arg(dir.join("shard1"))
            .arg(dir.join("shard2"))
            .arg("--out")
            .arg(dir.join("m2"))
            .output()
            .unwrap(),
    );
    assert!(
        e.contains("3 of 10 runs missing: 3, 7") || e.contains("2 of 10 runs missing: 3, 7"),
        "{e}"
    );
    // An interrupted shard (its manifest says so) is named, with what to do.
    let cut = dir.join("shard0cut");
    std::fs::create_dir_all(&cut).unwrap();
    let table = std::fs::read_to_string(dir.join("shard0/results.csv")).unwrap();
    let kept: Vec<&str> = table.lines().collect();
    std::fs::write(
        cut.join("results.csv"),
        kept[..kept.len() - 1].join("\n") + "\n",
    )
    .unwrap();
    let manifest = std::fs::read_to_string(dir.join("shard0/manifest.json")).unwrap();
    assert!(manifest.contains("\"complete\": true"), "{manifest}");
    std::fs::write(
        cut.join("manifest.json"),
        manifest.replace("\"complete\": true", "\"complete\": false"),
    )
    .unwrap();
    let mut m = bondsim();
    m.args(["sweep", "merge"]).arg(&cut);
    for k in 1..4 {
        m.arg(dir.join(format!("shard{k}")));
    }
    let e = fails(&m.arg("--out").arg(dir.join("m3")).output().unwrap());
    assert!(
        e.contains("1 of 10 runs missing")
            && e.contains("unfinished: shard 0/4 in ")
            && e.contains("--resume"),
        "{e}"
    );
    // A shard twice is reported as duplicates.
    let e = fails(
        &bondsim()
            .args(["sweep", "merge"])
            .arg(dir.join("shard0"))
            .arg(dir.join("shard0"))
            .arg("--out")
            .arg(dir.join("m3"))
            .output()
            .unwrap(),
    );
    assert!(e.contains("duplicate run(s): 0, 4, 8"), "{e}");
    // Shards of a different sweep are refused.
    std::fs::write(
        dir.join("sweep.toml"),
        MC.replace("samples = 12", "samples = 10")
            .replace("seed = 11", "seed = 12"),
    )
    .unwrap();
    ok(&sweep(&dir, "other", &["--shard", "0/4", "--no-figures"]));
    let e = fails(
        &bondsim()
            .args(["sweep", "merge"])
            .arg(dir.join("shard1"))
            .arg(dir.join("other"))
            .arg("--out")
            .arg(dir.join("m4"))
            .output()
            .unwrap(),
    );
    assert!(
        e.contains("hold different sweeps: the sweep files differ"),
        "{e}"
    );
    assert!(!dir.join("m4/results.csv").exists());
}

#[test]
fn ctrl_c_keeps_finished_rows_and_resume_completes_them() {
    let dir = setup(
        0.3,
        &MC.replace("samples = 12", "samples = 60").replace(
            "metrics = [\"yaw_ratio\", \"final_speed\", \"max_abs_slip_rl\"]",
            "metrics = [\"final_speed\"]",
        ),
    );
    let child = bondsim()
        .arg("sweep")
        .arg(dir.join("sweep.toml"))
        .arg("--out")
        .arg(dir.join("part"))
        .args(["--jobs", "1", "--no-figures"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for a few rows, then Ctrl-C.
    let start = Instant::now();
    loop {
        let rows = std::fs::read_to_string(dir.join("part/results.csv"))
            .map_or(0, |t| t.lines().count().saturating_sub(1));
        if rows >= 3 || start.elapsed() > Duration::from_secs(120) {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let pid = child.id().to_string();
    assert!(
        Command::new("kill")
            .args(["-INT", &pid])
            .status()
            .unwrap()
            .success()
    );
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    if out.status.success() {
        // The sweep finished before the signal arrived: nothing to resume.
        eprintln!("note: the sweep ended before Ctrl-C reached it");
    } else {
        assert!(
            stderr.contains("interrupted:") && stderr.contains("--resume"),
            "{stderr}"
        );
        let part = results(&dir, "part");
        let n = part.lines().count() - 1;
        assert!((3..60).contains(&n), "{n} rows\n{part}");
        // Rows are sorted and complete.
        let runs: Vec<u64> = part
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().parse().unwrap())
            .collect();
        assert!(runs.windows(2).all(|w| w[0] < w[1]));
        let manifest = std::fs::read_to_string(dir.join("part/manifest.json")).unwrap();
        assert!(manifest.contains("\"complete\": false"), "{manifest}");
        // Without --resume or --force the folder is refused.
        let e = fails(&sweep(&dir, "part", &[]));
        assert!(e.contains("--resume"), "{e}");
    }
    let text = ok(&sweep(
        &dir,
        "part",
        &["--resume", "--jobs", "2", "--no-figures"],
    ));
    assert!(
        text.contains("already done") || out.status.success(),
        "{text}"
    );
    ok(&sweep(&dir, "full", &["--no-figures"]));
    assert_eq!(results(&dir, "part"), results(&dir, "full"));
}

#[test]
fn bad_input_is_named_before_any_run() {
    let head = "[sweep]\nscenario = \"base.toml\"\nsamples = 4\nmetrics = [\"final_speed\"]\n";
    let cases: &[(String, &str)] = &[
        (
            format!("{head}[[sweep.axis]]\nkey = \"initial.sped\"\nvalues = [1.0]\n"),
            "sweep.toml:6: axis `initial.sped`: value 1 of 1 (1.0):",
        ),
        (
            format!("{head}[[sweep.axis]]\nkey = \"initial.speed\"\nvalues = [10.0, -5.0]\n"),
            "sweep.toml:6: axis `initial.speed`: value 2 of 2 (-5.0): ",
        ),
        (
            format!(
                "{head}[[sweep.axis]]\nkey = \"vehicle.tyre.road_friction\"\ndistribution = {{ kind = \"uniform\", low = -0.5, high = 1.0 }}\n"
            ),
            "sweep.toml:6: axis `vehicle.tyre.road_friction`: the distribution's lower bound (-0.5)",
        ),
        (
            format!(
                "{head}[[sweep.axis]]\nkey = \"vehicle.tyre.road_friction\"\ndistribution = {{ kind = \"normal\", mean = 0.8, std = 0.0 }}\n"
            ),
            "sweep.toml:7: `sweep.axis[1].distribution.std`: expected a finite number > 0",
        ),
        (
            format!("{head}[[sweep.axis]]\nkey = \"vehicle.tyre.grip\"\nvalues = [1.0]\n"),
            "sweep.toml:6: axis `vehicle.tyre.grip`",
        ),
        (
            format!("{head}[[sweep.axis]]\nkey = \"road.seed\"\nvalues = [1.5]\n"),
            "sweep.toml:6: axis `road.seed`",
        ),
        (
            format!("{head}[[sweep.axis]]\nkey = \"control.yaw\"\nvalues = [1.0]\n"),
            "(`control.yaw` is a string in the base scenario, \"none\"; the axis gives a float, 1.0)",
        ),
        (
            "[sweep]\nscenario = \"base.toml\"\nmetrics = [\"final_sped\"]\n".to_string(),
            "sweep.toml:3: `sweep.metrics[1]`: unknown metric `final_sped`; known metrics: yaw_ratio",
        ),
        (
            "[sweep]\nscenario = \"missing.toml\"\n".to_string(),
            "missing.toml: cannot read",
        ),
        (
            "[sweep]\nscenario = \".\"\nmetrics = [\"final_speed\"]\n".to_string(),
            "sweep.toml: `sweep.scenario`: ",
        ),
        (
            format!(
                "[sweep]\nscenario = \"base.toml\"\nmetrics = [\"final_speed\"]\n{}",
                ["initial.speed", "vehicle.body.mass", "vehicle.tyre.road_friction", "control.skyhook.damping"]
                    .iter()
                    .map(|k| format!("[[sweep.axis]]\nkey = \"{k}\"\nrange = {{ from = 1.0, to = 2.0, count = 1000000 }}\n"))
                    .collect::<String>()
            ),
            "a factorial of at most 100000000 runs; these axes make about 1e24",
        ),
        // A sensor on no vehicle output: what only setting a run up finds,
        // named before any run (was every run's status, exit 0).
        (
            format!(
                "{head}[[sweep.axis]]\nkey = \"sensors.yaw_rte.noise_std\"\nvalues = [0.0, 0.1]\n"
            ),
            "sweep.toml:6: axis `sensors.yaw_rte.noise_std`: value 1 of 2 (0.0): ",
        ),
        (
            format!(
                "{head}[[sweep.axis]]\nkey = \"initial.speed\"\nrange = {{ from = 5e-324, to = 1e-323, count = 5 }}\n"
            ),
            "sweep.toml:7: `sweep.axis[1].range.count`: levels that differ: 5 levels from 5e-324 to 1e-323 include 5e-324 twice",
        ),
    ];
    for (text, want) in cases {
        let dir = setup(0.2, text);
        let e = fails(&sweep(&dir, "out", &[]));
        assert!(e.contains(want), "want {want:?}\n got {e}\nfor\n{text}");
        assert!(!dir.join("out/results.csv").exists(), "{text}");
    }
    // A normal distribution reaching negative speeds: named by the run.
    let dir = setup(
        0.2,
        &format!(
            "{head}[[sweep.axis]]\nkey = \"initial.speed\"\ndistribution = {{ kind = \"normal\", mean = 0.5, std = 5.0 }}\n"
        ),
    );
    let e = fails(&sweep(&dir, "out", &[]));
    assert!(
        e.contains("sweep.toml:6: axis `initial.speed`: run "),
        "{e}"
    );
    assert!(e.contains("initial.speed = -"), "{e}");
    assert!(!dir.join("out/results.csv").exists());
    // Shard specifications.
    for (args, want) in [
        (
            vec!["--shard", "5/4"],
            "shard 5/4: the shard index counts from 0 to 3 for 4 shards, found 5",
        ),
        (vec!["--shard", "1"], "shard 1: expected K/N"),
        (vec!["--jobs", "0"], "--jobs: expected at least 1"),
        (
            vec!["--jobs", "100000"],
            "--jobs: expected at most 1024 worker threads",
        ),
    ] {
        let e = fails(&sweep(&dir, "out", &args));
        assert!(e.contains(want), "{args:?}: {e}");
    }
    let e = fails(
        &bondsim()
            .arg("sweep")
            .arg(dir.join("sweep.toml"))
            .arg("--out")
            .arg(dir.join("out"))
            .env("JOB_COMPLETION_INDEX", "1")
            .output()
            .unwrap(),
    );
    assert!(
        e.contains("JOB_COMPLETION_INDEX=1") && e.contains("--shard-count"),
        "{e}"
    ); // A sensor typo in the base scenario itself.
    let dir = setup(0.2, head);
    let mut base = std::fs::read_to_string(dir.join("base.toml")).unwrap();
    base.push_str("\n[sensors.yaw_rte]\nnoise_std = 0.1\n");
    std::fs::write(dir.join("base.toml"), &base).unwrap();
    let e = fails(&sweep(&dir, "out", &[]));
    assert!(
        e.contains("sweep.toml: `sweep.scenario`: the base scenario is invalid: ")
            && e.contains("base.toml:")
            && e.contains(
                "`sensors.yaw_rte`: expected a sensor on a vehicle output; did you mean `yaw_rate`?"
            ),
        "{e}"
    );
    assert!(!dir.join("out/results.csv").exists());
}

#[test]
fn a_failed_run_is_a_row_not_the_end() {
    // An adaptive integrator allowed a single step per 1 ms tick fails on
    // the first tick that needs more: that run's row says why, the other
    // runs still run.
    let dir = setup(
        0.3,
        "[sweep]\nscenario = \"base.toml\"\nmetrics = [\"final_speed\"]\n[[sweep.axis]]\nkey = \"sim.max_steps\"\nvalues = [100000, 1]\n",
    );
    let base = std::fs::read_to_string(dir.join("base.toml")).unwrap();
    std::fs::write(
        dir.join("base.toml"),
        base.replace("integrator = \"rk4\" ", "integrator = \"dopri5\" "),
    )
    .unwrap();
    let text = ok(&sweep(&dir, "out", &["--no-figures"]));
    let csv = results(&dir, "out");
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[1].ends_with(",ok"), "{csv}");
    assert!(
        lines[2].starts_with("1,1,,") && lines[2].contains("error:"),
        "{csv}"
    );
    assert!(text.contains("1 failed"), "{text}");
}

/// A sweep of a test procedure: each run is `bondsim test fmvss126` on the
/// run's vehicle, and its row holds the report's values, cross-checked here
/// against the report `bondsim test` writes for the same vehicle.
#[test]
fn a_procedure_sweep_records_the_reports_values_and_pass_rates() {
    let text = r#"
[sweep]
procedure = "fmvss126"
metrics = ["pass", "yaw_ratio_1_00", "lateral_displacement.margin", "lateral_displacement.pass", "A_deg"]
[[sweep.axis]]
key = "vehicle.tyre.road_friction"
values = [0.25, 1.0]
"#;
    let dir = setup(0.2, text);
    let stdout = ok(&sweep(&dir, "out", &["--jobs", "2"]));
    assert!(stdout.contains("2 runs"), "{stdout}");
    let csv = results(&dir, "out");
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "run,vehicle.tyre.road_friction,pass,yaw_ratio_1_00,lateral_displacement.margin,lateral_displacement.pass,A_deg,warnings,status"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2, "{csv}");
    assert!(rows.iter().all(|r| r[8] == "ok"), "{csv}");

    // The same vehicle through `bondsim test`.
    let car = dir.join("car.toml");
    let table1 = std::fs::read_to_string(repo("vehicle/default.toml")).unwrap();
    assert!(table1.contains("road_friction = 1.0"), "Table 1 has mu = 1");
    std::fs::write(&car, &table1).unwrap();
    let out = bondsim()
        .args(["test", "fmvss126", "--control", "none", "--vehicle"])
        .arg(&car)
        .arg("--out")
        .arg(dir.join("test"))
        .output()
        .unwrap();
    ok(&out);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("test/report.json")).unwrap())
            .unwrap();
    let row = &rows[1];
    assert_eq!(row[1], "1.0");
    let verdict = if report["pass"].as_bool().unwrap() {
        "pass"
    } else {
        "fail"
    };
    assert_eq!(row[2], verdict);
    let criteria = report["criteria"].as_array().unwrap();
    let family = |f: &str| -> Vec<&serde_json::Value> {
        criteria
            .iter()
            .filter(|c| c["name"].as_str().unwrap().split(' ').next() == Some(f))
            .collect()
    };
    let least = |f: &str| {
        family(f)
            .into_iter()
            .min_by(|a, b| {
                a["margin"]
                    .as_f64()
                    .unwrap()
                    .total_cmp(&b["margin"].as_f64().unwrap())
            })
            .unwrap()
            .clone()
    };
    let num = |s: &str| s.parse::<f64>().unwrap();
    assert_eq!(
        num(row[3]),
        least("yaw_ratio_1_00")["value"].as_f64().unwrap()
    );
    assert_eq!(
        num(row[4]),
        least("lateral_displacement")["margin"].as_f64().unwrap()
    );
    let all_pass = family("lateral_displacement")
        .iter()
        .all(|c| c["pass"].as_bool().unwrap());
    assert_eq!(row[5], if all_pass { "pass" } else { "fail" });
    assert_eq!(num(row[6]), report["A_deg"].as_f64().unwrap());

    // Summary and figures treat the verdict as a pass/fail metric.
    let summary = std::fs::read_to_string(dir.join("out/summary.md")).unwrap();
    assert!(summary.contains("Test procedure: fmvss126"), "{summary}");
    assert!(summary.contains("pass"), "{summary}");
    assert!(
        dir.join("out/figures/pass_rate_pass_vs_vehicle_tyre_road_friction.png")
            .exists()
    );
    let manifest = std::fs::read_to_string(dir.join("out/manifest.json")).unwrap();
    assert!(manifest.contains("procedure fmvss126"), "{manifest}");
}

#[test]
fn bad_procedure_sweeps_are_named_before_any_run() {
    let head = "[sweep]\nprocedure = \"fmvss126\"\nmetrics = [\"pass\"]\n";
    let steer = "[sweep]\nprocedure = \"fmvss126\"\ncontrol = \"steer\"\nmetrics = [\"pass\"]\n";
    let cases: &[(String, &str)] = &[
        (
            "[sweep]\nprocedure = \"fmvss999\"\n".to_string(),
            "sweep.toml:2: `sweep.procedure`: unknown test procedure `fmvss999`; known procedures: fmvss126",
        ),
        (
            "[sweep]\nprocedure = \"fmvss126\"\ncontrol = \"abs\"\n".to_string(),
            "sweep.toml:3: `sweep.control`: unknown control `abs`",
        ),
        (
            "[sweep]\nprocedure = \"fmvss126\"\nscenario = \"base.toml\"\n".to_string(),
            "`sweep.procedure`: either `scenario` or `procedure`, not both",
        ),
        (
            "[sweep]\nscenario = \"base.toml\"\ncontrol = \"none\"\n".to_string(),
            "sweep.toml:3: `sweep.control`: only with `procedure`",
        ),
        (
            "[sweep]\nprocedure = \"fmvss126\"\nvehicle = \"missing.toml\"\n".to_string(),
            "missing.toml: cannot read",
        ),
        (
            format!("{head}[[sweep.axis]]\nkey = \"initial.speed\"\nvalues = [1.0]\n"),
            "sweep.toml:5: `sweep.axis[1].key`: a vehicle key",
        ),
        (
            format!("{head}[[sweep.axis]]\nkey = \"vehicle.body.mass\"\nvalues = [1500.0, -1.0]\n"),
            "sweep.toml:5: axis `vehicle.body.mass`: value 2 of 2 (-1.0):",
        ),
        (
            format!("{head}[[sweep.axis]]\nkey = \"vehicle.body.masss\"\nvalues = [1500.0]\n"),
            "sweep.toml:5: axis `vehicle.body.masss`: value 1 of 1",
        ),
        (
            format!("{head}[[sweep.axis]]\nkey = \"control\"\nvalues = [\"none\", \"abs\"]\n"),
            "sweep.toml:5: axis `control`: value 2 of 2 (abs): `control`: unknown control `abs`",
        ),
        // The yaw controllers' keys: checked as a scenario's, and only on
        // runs of that controller.
        (
            format!("{head}[[sweep.axis]]\nkey = \"control.steer.ki\"\nvalues = [300.0]\n"),
            "sweep.toml:5: `control.steer.ki`: sets the steer controller, but every run is control `none`: set `sweep.control = \"steer\"` or add a `control` axis",
        ),
        (
            format!("{steer}[[sweep.axis]]\nkey = \"control.steer.kii\"\nvalues = [1.0]\n"),
            "sweep.toml:6: axis `control.steer.kii`: value 1 of 1 (1.0): `control.steer.kii`: unknown field `kii`, expected one of `kp`, `ki`",
        ),
        (
            format!("{steer}[[sweep.axis]]\nkey = \"control.steer.ki\"\nvalues = [300.0, -1.0]\n"),
            "sweep.toml:6: axis `control.steer.ki`: value 2 of 2 (-1.0): `control.steer.ki`: expected a finite number >= 0, found -1",
        ),
        (
            format!("{steer}[[sweep.axis]]\nkey = \"control.brake.ki\"\nvalues = [1e12]\n"),
            "sweep.toml:6: `control.brake.ki`: sets the brake controller, but every run is control `steer`",
        ),
        (
            format!("{head}[[sweep.axis]]\nkey = \"control.yaw\"\nvalues = [\"steer\"]\n"),
            "sweep.toml:5: `sweep.axis[1].key`: a vehicle key (`vehicle.body.mass`, `vehicle.tyre.road_friction`, ...), `control` or a yaw controller's key (`control.steer.ki`, `control.brake.kp`, ...) for a sweep of procedure `fmvss126`, found `control.yaw`",
        ),
        (
            "[sweep]\nprocedure = \"fmvss126\"\nmetrics = [\"yaw_ratio_9\"]\n".to_string(),
            "sweep.toml:3: `sweep.metrics[1]`: unknown metric `yaw_ratio_9` of procedure fmvss126; it reports: pass, A_deg",
        ),
    ];
    for (text, want) in cases {
        let dir = setup(0.2, text);
        let e = fails(&sweep(&dir, "out", &[]));
        assert!(e.contains(want), "want {want:?}\n got {e}\nfor\n{text}");
        assert!(!dir.join("out/results.csv").exists(), "{text}");
    }
    let dir = setup(0.2, head);
    let e = fails(&sweep(&dir, "out", &["--traces"]));
    assert!(e.contains("--traces"), "{e}");
}

/// A run that starts outside the model's range fails with that cause (not
/// "the step is too large") and keeps its warnings; `bondsim run` prints
/// the warning before the error that refers to it.
#[test]
fn a_run_failing_at_its_start_says_so_and_keeps_its_warnings() {
    let dir = setup(
        0.2,
        "[sweep]\nscenario = \"base.toml\"\nmetrics = [\"final_speed\"]\n[[sweep.axis]]\nkey = \"initial.speed\"\nvalues = [10.0, 1000.0]\n",
    );
    let o = sweep(&dir, "out", &["--no-figures"]);
    ok(&o);
    let table = results(&dir, "out");
    let row = table.lines().find(|l| l.starts_with("1,")).unwrap();
    assert!(
        row.contains("`initial.speed` = 1000 m/s is outside the plausible range [0, 70] m/s"),
        "{row}"
    );
    assert!(
        row.contains("at t = 0 s: `u` = 1000 breaks |u| <= 150 m/s; likely cause: the initial state is already outside this bound"),
        "{row}"
    );
    let base = std::fs::read_to_string(dir.join("base.toml")).unwrap();
    let fast = base.replace("speed = 12.5 ", "speed = 1000.0 ");
    assert_ne!(base, fast);
    std::fs::write(dir.join("fast.toml"), fast).unwrap();
    let o = bondsim()
        .arg("run")
        .arg(dir.join("fast.toml"))
        .arg("--out")
        .arg(dir.join("run"))
        .output()
        .unwrap();
    let e = fails(&o);
    let warning = e.find("warning: ").expect("a warning");
    let error = e.find("error: ").expect("an error");
    assert!(warning < error, "{e}");
    assert!(
        e.contains("the initial state is already outside this bound"),
        "{e}"
    );
}

/// `--resume` of a folder whose task stopped before its first row (an
/// empty `results.csv`, or only the manifest) starts the shard; one whose
/// runs kept traces (or did not) must be resumed the same way; a changed
/// sweep is named.
#[test]
fn resume_after_an_early_stop_and_with_other_options() {
    let text = "[sweep]\nscenario = \"base.toml\"\nsamples = 4\nmetrics = [\"final_speed\"]\n[[sweep.axis]]\nkey = \"road.seed\"\ndistribution = { kind = \"seed\" }\n";
    let dir = setup(0.2, text);
    ok(&sweep(&dir, "out", &["--no-figures", "--traces"]));
    let first = results(&dir, "out");
    let e = fails(&sweep(&dir, "out", &["--no-figures", "--resume"]));
    assert!(
        e.contains("the runs already done kept their traces (--traces): resume with --traces too"),
        "{e}"
    );
    std::fs::write(dir.join("out/results.csv"), "").unwrap();
    ok(&sweep(
        &dir,
        "out",
        &["--no-figures", "--traces", "--resume"],
    ));
    assert_eq!(results(&dir, "out"), first);
    std::fs::remove_file(dir.join("out/results.csv")).unwrap();
    ok(&sweep(
        &dir,
        "out",
        &["--no-figures", "--traces", "--resume"],
    ));
    assert_eq!(results(&dir, "out"), first);
    // An edited axis value is refused, not kept.
    let table = results(&dir, "out");
    let mut lines: Vec<String> = table.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = lines[1].split(',').map(str::to_string).collect();
    cells[1] = "12345".into();
    lines[1] = cells.join(",");
    std::fs::write(dir.join("out/results.csv"), lines.join("\n") + "\n").unwrap();
    let e = fails(&sweep(
        &dir,
        "out",
        &["--no-figures", "--traces", "--resume"],
    ));
    assert!(
        e.contains("run 0's `road.seed` is 12345 here, but this sweep gives run 0 ")
            && e.contains("the row was edited"),
        "{e}"
    );
    std::fs::write(dir.join("out/results.csv"), &table).unwrap();
    // Another sweep's folder: the difference is named.
    std::fs::write(
        dir.join("sweep.toml"),
        text.replace("samples = 4", "samples = 5"),
    )
    .unwrap();
    let e = fails(&sweep(
        &dir,
        "out",
        &["--no-figures", "--traces", "--resume"],
    ));
    assert!(
        e.contains("these results are of a different sweep: the sweep files differ"),
        "{e}"
    );
    // A folder of other files is not resumed into.
    std::fs::create_dir_all(dir.join("other")).unwrap();
    std::fs::write(dir.join("other/notes.txt"), "mine").unwrap();
    let e = fails(&sweep(&dir, "other", &["--no-figures", "--resume"]));
    assert!(
        e.contains("--resume: no results.csv and no manifest.json of a sweep here"),
        "{e}"
    );
}

/// An array wider than the sweep: the empty shards succeed and say so.
#[test]
fn an_empty_shard_says_so() {
    let dir = setup(
        0.2,
        "[sweep]\nscenario = \"base.toml\"\nsamples = 3\nmetrics = [\"final_speed\"]\n",
    );
    let out = ok(&sweep(&dir, "out", &["--no-figures", "--shard", "5/8"]));
    assert!(
        out.contains(
            "note: shard 5/8 has no runs: the sweep has 3 runs, so shards 3/8 and above are empty"
        ),
        "{out}"
    );
    assert!(out.contains("ran 0 runs in"), "{out}");
}
