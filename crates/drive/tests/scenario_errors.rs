//! Scenario messages that used to mislead (issue 11.3): `[vehicle]`
//! overrides reported against a re-serialised overlay (`[vehicle]:2` for a
//! key on line 11) and repeating themselves, `[vehicle.tyres]` offered keys
//! without `file`, `Scenario::build` naming `<scenario>`, an empty file, and
//! trace columns that name nothing.

mod common;
use common::TempDir;

use bondsim_drive::scenario::{Scenario, ScenarioError};
use bondsim_drive::test_plant::TestCar;
use bondsim_drive::vehicle_plant::{RunSetupError, simulation_from_scenario, vehicle_params};
use bondsim_vehicle::params::{ParamsError, ParamsErrorKind};

/// A fresh folder with the given files, removed when dropped.
fn folder(tag: &str, files: &[(&str, &str)]) -> TempDir {
    let dir = TempDir::new(&format!("scenario-errors-{tag}"));
    for (name, text) in files {
        std::fs::write(dir.join(name), text).unwrap();
    }
    dir
}

const HEAD: &str = "[sim]\nduration = 0.1\n\n[initial]\nspeed = 12.5\n";

/// The typed vehicle error for scenario `text` (with `files` beside it).
fn vehicle_error(tag: &str, text: &str, files: &[(&str, &str)]) -> (ParamsError, TempDir) {
    let mut all = vec![("s.toml", text)];
    all.extend_from_slice(files);
    let dir = folder(tag, &all);
    let sc = Scenario::from_file(&dir.join("s.toml")).unwrap();
    match vehicle_params(&sc) {
        Err(RunSetupError::VehicleParams(e)) => (e, dir),
        other => panic!("{tag}: expected a vehicle parameter error, got {other:?}"),
    }
}

#[test]
fn a_vehicle_override_error_names_the_scenario_line_once() {
    // The key is on line 11 of the scenario.
    let text = format!("{HEAD}\n# comment\n# comment\n\n[vehicle.body]\nmass = -1\n");
    let (e, dir) = vehicle_error("line", &text, &[]);
    let file = dir.join("s.toml").display().to_string();
    assert_eq!(e.origin, file);
    assert_eq!(e.line, Some(11), "{e}");
    assert_eq!(e.key(), Some("vehicle.body.mass"));
    assert!(matches!(e.kind, ParamsErrorKind::OutOfRange { value, .. } if value == -1.0));
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!("{file}:11: `vehicle.body.mass`: ")),
        "{msg}"
    );
    assert_eq!(msg.matches("s.toml").count(), 1, "repeated: {msg}");
    assert!(!msg.contains("[vehicle]:"), "{msg}");

    // A wrong type and an unknown key in a section, each at its line.
    let text = format!("{HEAD}[vehicle.wheel]\nradius = \"big\"\n");
    let (e, _) = vehicle_error("type", &text, &[]);
    assert_eq!(
        (e.key(), e.line),
        (Some("vehicle.wheel.radius"), Some(7)),
        "{e}"
    );
    assert!(matches!(e.kind, ParamsErrorKind::WrongType { .. }), "{e}");
    let text = format!("{HEAD}[vehicle.body]\nmasss = 3\n");
    let (e, _) = vehicle_error("unknown", &text, &[]);
    assert_eq!(
        (e.key(), e.line),
        (Some("vehicle.body.masss"), Some(7)),
        "{e}"
    );
    assert!(e.to_string().contains("`cg_height`"), "{e}");
}

/// The folders of these tests are removed when done (before, every run
/// left its folders in the temp folder: about 130 after a day of runs).
#[test]
fn the_tests_folders_are_removed_when_done() {
    let text = format!("{HEAD}[vehicle.body]\nmass = -1\n");
    let (_, dir) = vehicle_error("removed", &text, &[("extra.csv", "x\n")]);
    let path = dir.to_path_buf();
    assert!(path.join("s.toml").is_file());
    drop(dir);
    assert!(!path.exists(), "{} is left behind", path.display());
}

#[test]
fn an_unknown_vehicle_section_lists_file_and_suggests() {
    let text = format!("{HEAD}[vehicle.tyres]\nmodel = \"linear\"\n");
    let (e, _) = vehicle_error("tyres", &text, &[]);
    assert_eq!((e.key(), e.line), (Some("vehicle.tyres"), Some(6)), "{e}");
    assert!(matches!(e.kind, ParamsErrorKind::UnknownKey(_)));
    let msg = e.to_string();
    for want in ["`file`", "`tyre`", "`body`", "did you mean `tyre`?"] {
        assert!(msg.contains(want), "{want} missing: {msg}");
    }
    // A section that is not a table.
    let (e, _) = vehicle_error("scalar", &format!("{HEAD}[vehicle]\nbody = 3\n"), &[]);
    assert_eq!((e.key(), e.line), (Some("vehicle.body"), Some(7)), "{e}");
    assert!(e.to_string().contains("found an integer"), "{e}");
}

#[test]
fn vehicle_file_errors_name_the_file_they_are_in() {
    // A key of the vehicle file: that file and its line.
    let text = format!("{HEAD}[vehicle]\nfile = \"car.toml\"\n");
    let (e, dir) = vehicle_error(
        "file",
        &text,
        &[("car.toml", "[body]\nmass = 1500\n\ntrack = -1\n")],
    );
    assert_eq!(e.origin, dir.join("car.toml").display().to_string());
    assert_eq!((e.key(), e.line), (Some("body.track"), Some(4)), "{e}");

    // An override over a file: the scenario's line, not the file's.
    let text = format!("{HEAD}[vehicle]\nfile = \"car.toml\"\n[vehicle.wheel]\nradius = 0\n");
    let (e, dir) = vehicle_error("over", &text, &[("car.toml", "[wheel]\nradius = 0.3\n")]);
    assert_eq!(e.origin, dir.join("s.toml").display().to_string());
    assert_eq!(
        (e.key(), e.line),
        (Some("vehicle.wheel.radius"), Some(9)),
        "{e}"
    );

    // A missing file and a file that is not a string: the scenario's line.
    let text = format!("{HEAD}[vehicle]\nfile = \"nothere.toml\"\n");
    let (e, _) = vehicle_error("missing", &text, &[]);
    assert_eq!((e.key(), e.line), (Some("vehicle.file"), Some(7)), "{e}");
    assert!(e.to_string().contains("nothere.toml"), "{e}");
    let (e, _) = vehicle_error("int", &format!("{HEAD}[vehicle]\nfile = 3\n"), &[]);
    assert_eq!((e.key(), e.line), (Some("vehicle.file"), Some(7)), "{e}");
    assert!(e.to_string().contains("must be a string"), "{e}");
}

#[test]
fn build_errors_name_the_file_and_line() {
    // Rejected only when built (the road is calibrated against a plant).
    let text = format!("{HEAD}[road]\nkind = \"random\"\nrms_cg_acceleration = 0.3\n");
    let sc = Scenario::parse_str(&text, "named.toml").unwrap();
    let e = sc.build(&TestCar::default().geometry()).unwrap_err();
    let msg = e.to_string();
    assert!(msg.starts_with("named.toml:8: "), "{msg}");
    assert!(!msg.contains("<scenario>"), "{msg}");
    assert_eq!(sc.label(), "named.toml");
}

#[test]
fn an_empty_scenario_says_what_a_scenario_needs() {
    for text in ["", "\n\n", "# only a comment\n"] {
        let e = Scenario::parse_str(text, "empty.toml").unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, ScenarioError::Parse { .. }));
        assert!(
            msg.starts_with("empty.toml: ")
                && msg.contains("[sim] duration")
                && msg.contains("[initial] speed"),
            "{msg}"
        );
    }
}

#[test]
fn trace_columns_that_are_empty_or_no_signal_are_errors() {
    let text = format!("{HEAD}[output]\ncolumns = [\"az\", \"\"]\n");
    let e = Scenario::parse_str(&text, "c.toml").unwrap_err();
    assert_eq!(e.key(), Some("output.columns"), "{e}");
    assert!(e.to_string().starts_with("c.toml:7: "), "{e}");
    assert!(e.to_string().contains("found an empty name"), "{e}");
    // A name that is no signal: found when the run is set up, with the
    // file, the line and a suggestion (before: no file, no line).
    let text = format!("{HEAD}[output]\ncolumns = [\"wheel_sped_fl\"]\n");
    let sc = Scenario::parse_str(&text, "c.toml").unwrap();
    let e = simulation_from_scenario(&sc).err().unwrap().to_string();
    assert!(e.starts_with("c.toml:7: `output.columns`"), "{e}");
    assert!(e.contains("did you mean `wheel_speed_fl`?"), "{e}");
    assert!(e.contains("found `wheel_sped_fl`"), "{e}");
    // A standard column (`t`, `ay`) or a repeated name is the same signal,
    // written once.
    let text = format!("{HEAD}[output]\ncolumns = [\"t\", \"ay\", \"az\", \"az\"]\n");
    let sc = Scenario::parse_str(&text, "c.toml").unwrap();
    let sim = simulation_from_scenario(&sc).unwrap();
    let names = sim.column_names();
    for c in ["t", "ay", "az"] {
        assert_eq!(
            names.iter().filter(|n| *n == c).count(),
            1,
            "{c}: {names:?}"
        );
    }
}
