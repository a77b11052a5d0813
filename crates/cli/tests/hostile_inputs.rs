//! The CLI as a newcomer with hostile inputs meets it (issue 11): values
//! far outside their range, and what is recorded with a run that had some.

mod common;
use common::{bondsim, stderr};

use std::path::PathBuf;
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};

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

/// A sweep file of two 0.02 s runs over `initial.speed` = `speeds`, with
/// its scenario, in `tmp`.
fn small_sweep(tmp: &Tmp, speeds: &str) -> String {
    let sc = tmp.file(
        "s.toml",
        "[sim]\nduration = 0.02\n[initial]\nspeed = 10\n[output]\ninterval = 0.01\n",
    );
    tmp.file(
        "sweep.toml",
        &format!(
            "[sweep]\nscenario = \"{sc}\"\nmetrics = [\"final_speed\"]\n[[sweep.axis]]\nkey = \"initial.speed\"\nvalues = {speeds}\n"
        ),
    )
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

/// Files that are not regular text files (a device that never ends, a
/// folder) given wherever a command reads a file: each is refused at once
/// with a message naming it. Before, `test`, `sweep` (its file and its
/// base scenario), `simulate --run` and `fmu export` (model and library)
/// read `/dev/zero` until memory ran out.
#[cfg(unix)]
#[test]
fn devices_and_folders_are_refused_wherever_a_file_is_read() {
    let tmp = Tmp::new("devices");
    let zero = tmp.arg("zero.toml");
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    let folder = tmp.arg("folder.toml");
    std::fs::create_dir_all(&folder).unwrap();
    let rlc = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/rlc.toml")
        .display()
        .to_string();
    let sweep_on = |scenario: &str| {
        tmp.file(
            "sweep.toml",
            &format!(
                "[sweep]\nscenario = \"{scenario}\"\nmetrics = [\"final_speed\"]\n[[sweep.axis]]\nkey = \"initial.speed\"\nvalues = [10.0]\n"
            ),
        )
    };
    for bad in [&zero, &folder] {
        let out = tmp.arg("out");
        let sweep = sweep_on(bad);
        let cases: Vec<Vec<&str>> = vec![
            vec!["run", bad, "--out", &out],
            vec!["test", bad, "--out", &out],
            vec!["sweep", bad, "--out", &out],
            vec!["sweep", &sweep, "--out", &out],
            vec!["simulate", &rlc, "--run", bad, "--out", &out],
            vec!["simulate", bad, "--out", &out],
            vec!["model", "info", bad],
            vec!["fmu", "export", bad, "--out", &out],
            vec!["fmu", "export", &rlc, "--library", bad, "--out", &out],
        ];
        for args in cases {
            // Under a memory cap: a read of /dev/zero fails within it
            // instead of taking the machine's memory.
            let o = Command::new("sh")
                .arg("-c")
                .arg("ulimit -v 4000000 && exec \"$0\" \"$@\"")
                .arg(env!("CARGO_BIN_EXE_bondsim"))
                .args(&args)
                .output()
                .unwrap();
            let e = stderr(&o);
            assert_eq!(o.status.code(), Some(1), "{args:?}: {e}");
            let name = std::path::Path::new(bad)
                .file_name()
                .unwrap()
                .to_str()
                .unwrap();
            assert!(
                e.contains(name) && e.contains("not a regular file"),
                "{args:?}: {e}"
            );
            assert!(!e.contains("out of memory"), "{args:?}: {e}");
        }
    }
}

/// A huge or tiny number in a message is in exponent form: before,
/// `--duration 1e300` printed 301 digits and `--step 1e-300` 302.
#[test]
fn huge_and_tiny_numbers_in_messages_are_short() {
    let rlc = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/rlc.toml")
        .display()
        .to_string();
    let tmp = Tmp::new("numbers");
    for (flags, found) in [
        (vec!["--duration", "1e300"], "found 1e300"),
        (
            vec!["--duration", "1", "--integrator", "rk4", "--step", "1e-300"],
            "found 1e-300",
        ),
    ] {
        let mut args = vec!["simulate", rlc.as_str(), "--out"];
        let out = tmp.arg("out");
        args.push(&out);
        args.extend(flags);
        let o = bondsim(&args);
        assert_eq!(o.status.code(), Some(1));
        let e = stderr(&o);
        assert!(e.trim_end().ends_with(found), "{e}");
        assert!(e.len() < 300, "{e}");
    }
}

/// A syntax error on a line of megabytes is quoted cut short: before, the
/// sweep and test files' messages repeated a 200 000-character line.
#[test]
fn a_huge_line_in_an_error_is_cut_short() {
    let tmp = Tmp::new("huge");
    let deep = format!("{}{}", "[".repeat(100_000), "]".repeat(100_000));
    let sweep = tmp.file(
        "sweep.toml",
        &format!("[sweep]\nscenario = \"s.toml\"\nmetrics = [\"final_speed\"]\nx = {deep}\n"),
    );
    let test = tmp.file("test.toml", &format!("[test]\nprocedure = {deep}\n"));
    let scenario = tmp.file(
        "scenario.toml",
        &format!("[sim]\nduration = 1\n[initial]\nspeed = 1\n[vehicle.body]\nmass = {deep}\n"),
    );
    let out = tmp.arg("out");
    for args in [
        vec!["sweep", sweep.as_str(), "--out", &out],
        vec!["test", test.as_str(), "--out", &out],
        vec!["run", scenario.as_str(), "--out", &out],
    ] {
        let o = bondsim(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let e = stderr(&o);
        assert!(e.len() < 8192, "{args:?}: {} bytes of message", e.len());
        assert!(e.contains("characters in all"), "{args:?}: {e}");
    }
}

/// `sweep --resume` and `sweep merge` read back a results folder's
/// `results.csv` and `manifest.json`. Before, both were read whole with no
/// check: `/dev/zero` in their place (or a FIFO, which blocks for ever) was
/// read until memory ran out. Now each is a regular file of at most a
/// stated size (64 MiB for the manifest, 1 GiB for the table), else an
/// error naming it.
#[cfg(unix)]
#[test]
fn resume_and_merge_refuse_special_and_huge_folder_files() {
    let tmp = Tmp::new("folder-files");
    let sweep = small_sweep(&tmp, "[10.0, 11.0]");
    let run = |args: &[&str]| {
        Command::new("sh")
            .arg("-c")
            .arg("ulimit -v 4000000 && exec timeout 120 \"$0\" \"$@\"")
            .arg(env!("CARGO_BIN_EXE_bondsim"))
            .args(args)
            .output()
            .unwrap()
    };
    let good = tmp.arg("good");
    let o = run(&["sweep", &sweep, "--out", &good, "--no-figures"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let fifo_ok = |p: &str| {
        Command::new("mkfifo")
            .arg(p)
            .status()
            .is_ok_and(|s| s.success())
    };
    // (file replaced, by what, what the message must say)
    let mut cases: Vec<(&str, &str, &str)> = vec![
        ("results.csv", "zero", "not a regular file"),
        ("manifest.json", "zero", "not a regular file"),
        ("results.csv", "huge", "more than the limit"),
        ("manifest.json", "huge", "more than the limit"),
    ];
    if fifo_ok(&tmp.arg("probe.fifo")) {
        cases.push(("results.csv", "fifo", "not a regular file"));
        cases.push(("manifest.json", "fifo", "not a regular file"));
    }
    for (k, (name, how, says)) in cases.into_iter().enumerate() {
        let dir = tmp.arg(&format!("bad{k}"));
        let o = run(&["sweep", &sweep, "--out", &dir, "--no-figures"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let target = format!("{dir}/{name}");
        std::fs::remove_file(&target).unwrap();
        match how {
            "zero" => std::os::unix::fs::symlink("/dev/zero", &target).unwrap(),
            "fifo" => assert!(fifo_ok(&target)),
            // Sparse: 2 GiB of size, no disk.
            _ => std::fs::File::create(&target)
                .unwrap()
                .set_len(2 << 30)
                .unwrap(),
        }
        let merged = tmp.arg(&format!("merged{k}"));
        for args in [
            vec!["sweep", &sweep, "--out", &dir, "--resume", "--no-figures"],
            vec!["sweep", "merge", &dir, &good, "--out", &merged],
        ] {
            let o = run(&args);
            let e = stderr(&o);
            assert_eq!(o.status.code(), Some(1), "{name} {how} {args:?}: {e}");
            assert!(
                e.contains(name) && e.contains(says),
                "{name} {how} {args:?}: {e}"
            );
        }
    }
}

/// A results folder written before results.csv had its `warnings` column
/// (session 4), met by `--resume` and `sweep merge`. Before, both said only
/// that the header did not match (or differed), not which column, why or
/// what to do.
#[test]
fn an_older_results_folder_is_explained_on_resume_and_merge() {
    let tmp = Tmp::new("old-header");
    let sweep = small_sweep(&tmp, "[10.0, 11.0]");
    let (old, new) = (tmp.arg("old"), tmp.arg("new"));
    for dir in [&old, &new] {
        let o = bondsim(&["sweep", &sweep, "--out", dir, "--no-figures"]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    // What an older bondsim wrote: no `warnings` column (4th of 5).
    let csv = std::fs::read_to_string(format!("{old}/results.csv")).unwrap();
    let older: String = csv
        .lines()
        .map(|l| {
            let mut f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 5, "{l}");
            f.remove(3);
            f.join(",") + "\n"
        })
        .collect();
    assert!(older.starts_with("run,initial.speed,final_speed,status\n"));
    std::fs::write(format!("{old}/results.csv"), &older).unwrap();

    let o = bondsim(&["sweep", &sweep, "--out", &old, "--resume", "--no-figures"]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o).trim_end(),
        format!(
            "error: {old}/results.csv: the header does not have the expected columns: it lacks `warnings`. \
             It has: run, initial.speed, final_speed, status; \
             this sweep writes: run, initial.speed, final_speed, warnings, status. \
             The folder was probably written by an older bondsim, from before results.csv had its `warnings` column; \
             use --force to start afresh in this folder (its rows are replaced), or run the sweep into a new folder (--out NEW_DIR)."
        )
    );
    // The folder is left as it was.
    assert_eq!(
        std::fs::read_to_string(format!("{old}/results.csv")).unwrap(),
        older
    );

    let merged = tmp.arg("merged");
    let o = bondsim(&["sweep", "merge", &new, &old, "--out", &merged]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.starts_with(&format!(
            "error: {old}/results.csv: the header does not have the expected columns: it lacks `warnings`. \
             It has: run, initial.speed, final_speed, status; \
             {new}/results.csv has: run, initial.speed, final_speed, warnings, status. \
             {old}/results.csv was probably written by an older bondsim"
        )) && e.contains("--shard K/N --out DIR --force`), then merge."),
        "{e}"
    );
    // Either order names the older folder.
    let o = bondsim(&["sweep", "merge", &old, &new, "--out", &merged]);
    let e = stderr(&o);
    assert!(
        e.contains("it has `warnings` in addition")
            && e.contains(&format!(
                "{old}/results.csv was probably written by an older bondsim"
            )),
        "{e}"
    );
    assert!(!std::path::Path::new(&merged).join("results.csv").exists());

    // What the message says to do works.
    let o = bondsim(&["sweep", &sweep, "--out", &old, "--force", "--no-figures"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(format!("{old}/results.csv")).unwrap(),
        csv
    );
}

/// A sweep records each run's warnings (issue 11: before, `bondsim run`
/// printed them but a sweep's runs kept none): a `warnings` column in
/// results.csv and a count with the most frequent ones in summary.md.
#[test]
fn a_sweep_records_each_runs_warnings() {
    let tmp = Tmp::new("sweep-warnings");
    let sweep = small_sweep(&tmp, "[10.0, 100.0]");
    let out = tmp.arg("out");
    let o = bondsim(&["sweep", &sweep, "--out", &out, "--no-figures"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(format!("{out}/results.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "run,initial.speed,final_speed,warnings,status");
    assert!(lines[1].ends_with(",,ok"), "{csv}");
    assert!(
        lines[2].contains("`initial.speed` = 100 m/s is outside the plausible range [0, 70] m/s")
            && lines[2].ends_with(",ok"),
        "{csv}"
    );
    let md = std::fs::read_to_string(format!("{out}/summary.md")).unwrap();
    assert!(md.contains("(2 ok, 0 failed); 1 with warnings."), "{md}");
    assert!(
        md.contains("| 1 | ") && md.contains("`initial.speed` = 100 m/s"),
        "{md}"
    );
}

/// Run files and tables for `simulate`, and the path and steering tables
/// of scenarios, fed what an outsider writes (issue 11, part 5). Before:
/// `output.interval = 1e-300` was reported as `duration` = 10 and a tiny
/// `tick` as `duration` = 1; `columns = ["t", "C.q"]` failed on
/// `output.plot`, a key the file did not write; `["t", "t"]` gave a trace
/// with two `t` columns; a table naming its column twice used the first
/// silently; a path or steering file without its header line lost its
/// first row silently.
#[test]
fn run_files_tables_and_paths_from_an_outsider() {
    let tmp = Tmp::new("outsider");
    let rlc = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/rlc.toml")
        .display()
        .to_string();
    let qc = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/quarter_car.toml")
        .display()
        .to_string();
    let simulate = |model: &str, run: &str| {
        let run = tmp.file("r.toml", run);
        bondsim(&[
            "simulate",
            model,
            "--run",
            &run,
            "--out",
            &tmp.arg("o"),
            "--force",
        ])
    };
    for (run, key, not) in [
        (
            "[output]\ninterval = 1e-300\n",
            "`output.interval`",
            "`duration`",
        ),
        (
            "[sim]\nduration = 1\ntick = 1e-300\n",
            "`sim.tick`",
            "`duration`",
        ),
        ("[sim]\nduration = 1e300\n", "`sim.duration`", "`output"),
        (
            "[sim]\nduration = 1\nintegrator = \"rk4\"\nstep = 1e-300\n",
            "`sim.step`",
            "`duration`",
        ),
    ] {
        let o = simulate(&rlc, run);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{run}: {e}");
        assert!(e.contains(key) && !e.contains(not), "{run}: {e}");
    }
    for columns in [r#"["t", "C.q"]"#, r#"["t", "t", "C.q", "C.q"]"#] {
        let o = simulate(
            &rlc,
            &format!("[sim]\nduration = 0.1\n[output]\ncolumns = {columns}\n"),
        );
        assert!(o.status.success(), "{columns}: {}", stderr(&o));
        let trace = std::fs::read_to_string(tmp.0.join("o/trace.csv")).unwrap();
        assert!(trace.starts_with("t,C.q\n"), "{columns}: {trace}");
    }
    tmp.file("twice.csv", "t,road_velocity,road_velocity\n0,0,1\n1,0,1\n");
    let o = simulate(
        &qc,
        "[sim]\nduration = 0.1\n[inputs]\nroad_velocity = { kind = \"table\", file = \"twice.csv\", column = \"road_velocity\" }\n",
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("twice.csv: column `road_velocity` appears 2 times in the header"),
        "{e}"
    );
    // Tables of a scenario without their header line.
    tmp.file("path.csv", "0,0\n50,0\n100,3\n");
    tmp.file("steer.csv", "0,0\n1,30\n");
    for (table, key) in [
        ("[driver.path]\nfile = \"path.csv\"\n", "driver.path.file"),
        (
            "[driver.steer]\nkind = \"table\"\nfile = \"steer.csv\"\n",
            "driver.steer.file",
        ),
    ] {
        let sc = tmp.file(
            "s.toml",
            &format!("[sim]\nduration = 0.1\n[initial]\nspeed = 10\n{table}"),
        );
        let o = bondsim(&["run", &sc, "--out", &tmp.arg("so"), "--force"]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{e}");
        assert!(
            e.contains(&format!("`{key}`")) && e.contains("line 1") && e.contains("header"),
            "{e}"
        );
    }
}
