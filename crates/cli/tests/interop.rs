//! The Python side of the tests, in one Rust test so that `cargo test
//! --workspace` runs it with no manual step:
//!
//! 1. a venv in `target/interop/venv` with `crates/python/tests/requirements.txt`
//!    (fmpy, numpy, pytest, maturin) from PyPI, made once (a marker file
//!    records the requirements it was made for);
//! 2. the `bondsim` wheel built once by maturin (its own target folder, so
//!    it does not wait for the lock cargo holds while testing) and installed;
//! 3. the FMUs exported once with this `bondsim` binary, and the reference
//!    outputs of the CLI that the package must reproduce: `bondsim run` of
//!    `crates/python/tests/data/fmu_steer.toml` (and of `fmu_steer_steer.toml`,
//!    `fmu_steer_brake.toml`, the same with a yaw controller), `bondsim sweep` of
//!    `crates/python/tests/data/sweep_grid.toml` and `bondsim test fmvss126
//!    --control none`;
//! 4. pytest on `crates/python/tests`, which must collect and pass tests
//!    (exit code 5, "no tests collected", is a failure of the set-up).
//!
//! Set `BONDSIM_PYTHON` to choose the interpreter that makes the venv
//! (default `python3`).

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// Runs a command, failing the test with its output if it fails.
fn run(what: &str, cmd: &mut Command) -> String {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("{what}: cannot start {cmd:?}: {e}"));
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.status.success(),
        "{what} failed ({}):\n{cmd:?}\n{text}",
        out.status
    );
    text
}

fn venv(work: &Path, root: &Path) -> PathBuf {
    let venv = work.join("venv");
    let python = venv.join("bin/python");
    let requirements = root.join("crates/python/tests/requirements.txt");
    let wanted = std::fs::read_to_string(&requirements).unwrap();
    let marker = venv.join(".bondsim-requirements");
    if python.is_file() && std::fs::read_to_string(&marker).ok().as_deref() == Some(&wanted) {
        return python;
    }
    let base = std::env::var("BONDSIM_PYTHON").unwrap_or_else(|_| "python3".to_string());
    let _ = std::fs::remove_dir_all(&venv);
    run(
        "creating the venv",
        Command::new(&base).args(["-m", "venv"]).arg(&venv),
    );
    run(
        "pip install",
        Command::new(&python)
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--disable-pip-version-check",
                "-r",
            ])
            .arg(&requirements),
    );
    std::fs::write(&marker, wanted).unwrap();
    python
}

fn wheel(work: &Path, root: &Path, venv_python: &Path) {
    let wheels = work.join("wheels");
    let _ = std::fs::remove_dir_all(&wheels);
    let maturin = venv_python.with_file_name("maturin");
    run(
        "maturin build",
        Command::new(&maturin)
            .args(["build", "--release", "--quiet", "-m"])
            .arg(root.join("crates/python/Cargo.toml"))
            .arg("-o")
            .arg(&wheels)
            .arg("--interpreter")
            .arg(venv_python)
            .env("CARGO_TARGET_DIR", work.join("cargo")),
    );
    let wheel = std::fs::read_dir(&wheels)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.extension().is_some_and(|e| e == "whl"))
        .expect("maturin wrote a wheel");
    run(
        "installing the wheel",
        Command::new(venv_python)
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--disable-pip-version-check",
                "--force-reinstall",
                "--no-deps",
            ])
            .arg(&wheel),
    );
}

fn bondsim(what: &str, args: &[&str]) -> String {
    run(what, Command::new(env!("CARGO_BIN_EXE_bondsim")).args(args))
}

#[test]
fn fmpy_and_python_package_checks() {
    let root = root();
    let work = root.join("target/interop");
    std::fs::create_dir_all(&work).unwrap();
    let python = venv(&work, &root);
    wheel(&work, &root, &python);

    let fmus = work.join("fmus");
    let _ = std::fs::remove_dir_all(&fmus);
    std::fs::create_dir_all(&fmus).unwrap();
    let fmu = |name: &str| fmus.join(format!("{name}.fmu")).display().to_string();
    let ex = |name: &str| root.join("examples").join(name).display().to_string();
    for (name, model, kind) in [
        ("rlc", Some("rlc.toml"), "both"),
        ("rlc_me", Some("rlc.toml"), "me"),
        ("quarter_car", Some("quarter_car.toml"), "both"),
        ("vehicle", None, "both"),
        ("vehicle_cs", None, "cs"),
    ] {
        let out = fmu(name);
        let mut args = vec!["fmu", "export"];
        let model = model.map(ex);
        if let Some(m) = &model {
            args.push(m);
        }
        args.extend(["--out", &out, "--kind", kind]);
        let said = bondsim("fmu export", &args);
        assert!(said.starts_with("wrote "), "{said}");
    }
    let steer = work.join("steer");
    bondsim(
        "bondsim run (reference trace)",
        &[
            "run",
            &root
                .join("crates/python/tests/data/fmu_steer.toml")
                .display()
                .to_string(),
            "--out",
            &steer.display().to_string(),
            "--force",
        ],
    );

    // The same manoeuvre with each of the paper's yaw controllers, for the
    // vehicle FMU's built-in controllers (`control.yaw`).
    let controlled = work.join("controlled");
    for mode in ["steer", "brake"] {
        bondsim(
            "bondsim run (reference trace with a yaw controller)",
            &[
                "run",
                &root
                    .join(format!("crates/python/tests/data/fmu_steer_{mode}.toml"))
                    .display()
                    .to_string(),
                "--out",
                &controlled.join(mode).display().to_string(),
                "--force",
            ],
        );
    }
    let sweep = work.join("sweep");
    bondsim(
        "bondsim sweep (reference results)",
        &[
            "sweep",
            &root
                .join("crates/python/tests/data/sweep_grid.toml")
                .display()
                .to_string(),
            "--out",
            &sweep.display().to_string(),
            "--force",
            "--no-figures",
        ],
    );
    let safety = work.join("test-fmvss126");
    bondsim(
        "bondsim test (reference report)",
        &[
            "test",
            "fmvss126",
            "--control",
            "none",
            "--out",
            &safety.display().to_string(),
            "--force",
        ],
    );

    let out = Command::new(&python)
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
        .arg(root.join("crates/python/tests"))
        .env("BONDSIM_FMUS", &fmus)
        .env("BONDSIM_ROOT", &root)
        .env("BONDSIM_STEER_TRACE", steer.join("trace.csv"))
        .env("BONDSIM_CONTROLLED_TRACES", &controlled)
        .env("BONDSIM_SWEEP_RESULTS", sweep.join("results.csv"))
        .env("BONDSIM_TEST_REPORT", safety.join("report.json"))
        .current_dir(&work)
        .output()
        .expect("pytest runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    match out.status.code() {
        Some(0) => {
            let summary = text
                .lines()
                .rev()
                .find(|l| l.contains("passed"))
                .unwrap_or("");
            assert!(
                summary.contains("passed"),
                "pytest reported no passed test:\n{text}"
            );
            println!("pytest: {summary}");
        }
        Some(5) => panic!("pytest collected no tests: the test set-up is broken\n{text}"),
        _ => panic!("pytest failed ({}):\n{text}", out.status),
    }
}
