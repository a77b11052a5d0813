//! `bondsim test`: a procedure end to end, and every kind of bad input
//! giving a message and exit status 1, never a panic.

mod common;
use common::{TempDir, bondsim, root, stderr};

use std::path::PathBuf;

/// A folder `out` (not yet created) in a fresh temporary folder, and the
/// guard that removes both when the test ends.
fn tmp(name: &str) -> (TempDir, PathBuf) {
    let dir = TempDir::new(&format!("test-{name}"));
    let out = dir.join("out");
    (dir, out)
}

#[test]
fn iso3888_2_writes_report_and_figures() {
    let (_tmp, out) = tmp("iso3888-2");
    let o = bondsim(&[
        "test",
        "iso3888-2",
        "--control",
        "none",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "report.md",
        "report.json",
        "path_passing.png",
        "path_failing.png",
        "speed.png",
        "lateral_acceleration.png",
        "manifest.json",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(j["procedure"], "iso3888-2");
    assert!(j["highest_passing_entry_speed_km_h"].as_f64().unwrap() > 30.0);
    assert_eq!(j["cones"].as_array().unwrap().len(), 30);
    assert!(!j["probes"].as_array().unwrap().is_empty());
    assert!(j["criteria"][0]["limit"].as_f64() == Some(60.0));
}

#[test]
fn fmvss126_writes_report_and_figures() {
    let (_tmp, out) = tmp("fmvss126");
    let vehicle = root().join("vehicle/variants/rear_heavy.toml");
    let o = bondsim(&[
        "test",
        "fmvss126",
        "--vehicle",
        vehicle.to_str().unwrap(),
        "--control",
        "none",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "report.md",
        "report.json",
        "sis_ay_vs_angle.png",
        "swd_yaw_rate.png",
        "manifest.json",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(j["pass"], false);
    assert!(j["A_deg"].as_f64().unwrap() > 10.0);
    assert!(!j["runs"].as_array().unwrap().is_empty());
}

#[test]
fn bad_input_is_a_message() {
    let (_tmp, out) = tmp("bad");
    let o_s = out.to_str().unwrap();
    let o = bondsim(&["test", "fmvss999", "--out", o_s]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("unknown test procedure `fmvss999`") && stderr(&o).contains("fmvss126"),
        "{}",
        stderr(&o)
    );
    let o = bondsim(&["test", "fmvss126", "--control", "abs", "--out", o_s]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("unknown control `abs`"),
        "{}",
        stderr(&o)
    );
    let o = bondsim(&[
        "test",
        "fmvss126",
        "--vehicle",
        "/nonexistent/car.toml",
        "--out",
        o_s,
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("/nonexistent/car.toml"),
        "{}",
        stderr(&o)
    );
    // A test file: missing, without `procedure`, with an unknown key.
    let o = bondsim(&["test", "/nonexistent/t.toml", "--out", o_s]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("/nonexistent/t.toml"), "{}", stderr(&o));
    let (_tmp, dir) = tmp("files");
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("t.toml");
    std::fs::write(&f, "[test]\ncontrol = [\"none\"]\n").unwrap();
    let o = bondsim(&["test", f.to_str().unwrap(), "--out", o_s]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("t.toml") && stderr(&o).contains("procedure"),
        "{}",
        stderr(&o)
    );
    std::fs::write(&f, "[test]\nprocedure = \"fmvss126\"\nspeed = 3\n").unwrap();
    let o = bondsim(&["test", f.to_str().unwrap(), "--out", o_s]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("speed"), "{}", stderr(&o));
    // The controllers' settings: checked as a scenario's, named by line.
    for (body, want) in [
        (
            "[control.steer]\nkii = 1.0\n",
            "t.toml:4: `control.steer.kii`: unknown field `kii`",
        ),
        (
            "[control.brake]\nki = -3.0\n",
            "t.toml:4: `control.brake.ki`: expected a finite number >= 0, found -3",
        ),
        (
            "[control]\nyaw = \"brake\"\n",
            "t.toml:4: `control.yaw`: expected `[control.steer]` or `[control.brake]`",
        ),
    ] {
        std::fs::write(&f, format!("[test]\nprocedure = \"iso4138\"\n{body}")).unwrap();
        let o = bondsim(&["test", f.to_str().unwrap(), "--out", o_s]);
        assert_eq!(o.status.code(), Some(1), "{body}");
        assert!(stderr(&o).contains(want), "{body}: {}", stderr(&o));
        assert!(
            !out.exists(),
            "{body}: an output folder after a bad test file"
        );
    }
    assert!(!stderr(&o).contains("panicked"));
}

#[test]
fn a_scenario_on_the_iso3888_1_course_reports_the_cones_struck() {
    let (_tmp, out) = tmp("course-run");
    let file = root().join("scenarios/iso3888_1.toml");
    let o = bondsim(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = common::stdout(&o);
    assert!(
        text.contains("course iso3888-1: 0 of 44 cones struck; entered at"),
        "{text}"
    );
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let c = &m["course"];
    assert_eq!(c["course"], "iso3888-1");
    assert_eq!(c["cones_struck"], 0);
    assert_eq!(c["clean"], true);
    let e = c["max_path_error_m"].as_f64().unwrap();
    assert!(e > 0.0 && e < 0.3, "{e}");
    // The same course for a 1.2 m vehicle: the lanes are too narrow for
    // this car, an error naming the key, exit status 1.
    let narrow = out.with_extension("narrow.toml");
    std::fs::write(
        &narrow,
        std::fs::read_to_string(&file)
            .unwrap()
            .replace("# vehicle_width = 1.79", "vehicle_width = 1.2"),
    )
    .unwrap();
    let o = bondsim(&[
        "run",
        narrow.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--force",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("driver.path.course"), "{}", stderr(&o));
}
