//! Runs the `bondsim` binary on the example models and on bad files.

mod common;
use common::{TempDir, bondsim, example, root, stderr, stdout};

fn bad(name: &str) -> String {
    root()
        .join("crates/engine/tests/bad")
        .join(name)
        .display()
        .to_string()
}

#[test]
fn info_lists_states_inputs_outputs_and_causality() {
    let o = bondsim(&["model", "info", &example("quarter_car.toml")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = stdout(&o);
    assert!(s.contains("model: quarter car"), "{s}");
    assert!(s.contains("states: 6 (4 energy, 2 auxiliary)"), "{s}");
    assert!(s.contains("causality: integral"), "{s}");
    for line in [
        "body.p",
        "kg m/s",
        "tyre.q",
        "body_height",
        "auxiliary",
        "road_velocity",
        "suspension_force",
    ] {
        assert!(s.contains(line), "{line} missing in\n{s}");
    }
}

#[test]
fn info_json_has_the_documented_fields() {
    for (file, energy, states) in [
        ("rlc.toml", 2, 2),
        ("dc_motor.toml", 2, 3),
        ("quarter_car.toml", 4, 6),
    ] {
        let o = bondsim(&["model", "info", &example(file), "--json"]);
        assert!(o.status.success(), "{file}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("valid JSON");
        assert_eq!(v["energy_states"], energy, "{file}");
        let st = v["states"].as_array().unwrap();
        assert_eq!(st.len(), states, "{file}");
        for s in st {
            assert!(s["name"].is_string() && s["unit"].is_string(), "{s}");
            assert!(s["kind"] == "energy" || s["kind"] == "auxiliary", "{s}");
        }
        for key in ["inputs", "outputs"] {
            for s in v[key].as_array().unwrap() {
                assert!(s["name"].is_string() && s["unit"].is_string(), "{s}");
            }
        }
    }
    let o = bondsim(&["model", "info", &example("dc_motor.toml"), "--json"]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["inputs"][0]["name"], "voltage");
    assert_eq!(v["inputs"][0]["unit"], "V");
    assert_eq!(v["states"][2]["name"], "angle");
    assert_eq!(v["states"][2]["kind"], "auxiliary");
    assert_eq!(v["causality"]["status"], "integral");
}

#[test]
fn equations_text_and_latex() {
    let o = bondsim(&["model", "equations", &example("rlc.toml")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = stdout(&o);
    assert!(
        s.contains("d/dt L.p = ") && s.contains("d/dt C.q = "),
        "{s}"
    );
    let o = bondsim(&["model", "equations", &example("rlc.toml"), "--latex"]);
    let s = stdout(&o);
    assert!(s.contains("\\begin{align*}") && s.contains("\\dot{"), "{s}");
}

#[test]
fn graph_prints_dot() {
    let o = bondsim(&["model", "graph", &example("dc_motor.toml")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = stdout(&o);
    assert!(s.starts_with("digraph"), "{s}");
    assert!(s.contains("label=\"GY:motor\""), "{s}");
    assert!(s.contains("tee"), "causal strokes drawn: {s}");
}

#[test]
fn causal_problem_exits_non_zero_naming_the_file_and_line() {
    let path = bad("derivative_causality.toml");
    let o = bondsim(&["model", "info", &path]);
    assert!(!o.status.success());
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.starts_with(&format!("error: {path}:12:")), "{e}");
    assert!(
        e.contains("derivative causality") && e.contains("hub"),
        "{e}"
    );
    assert!(stdout(&o).is_empty());
}

#[test]
fn malformed_files_exit_non_zero_with_what_was_expected() {
    for (file, needle) in [
        (
            "unknown_kind.toml",
            "unknown element kind `K`, expected one of",
        ),
        ("unknown_key.toml", "unknown key `stiffness`"),
        ("dangling_bond.toml", "`dampr` is not an element"),
    ] {
        let path = bad(file);
        for cmd in ["info", "equations", "graph"] {
            let o = bondsim(&["model", cmd, &path]);
            assert_eq!(o.status.code(), Some(1), "{file} {cmd}");
            let e = stderr(&o);
            assert!(e.contains(&path) && e.contains(needle), "{file} {cmd}: {e}");
            assert!(!e.contains("panicked"), "{e}");
        }
    }
}

#[test]
fn builtin_vehicle_without_a_file() {
    let o = bondsim(&["model", "info", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["energy_states"], 23);
    let states = v["states"].as_array().unwrap();
    assert_eq!(states.len(), 31);
    assert!(
        states
            .iter()
            .any(|s| s["name"] == "steering.delta" && s["kind"] == "auxiliary")
    );
    assert!(states.iter().any(|s| s["name"] == "body.yaw_inertia.p"
        && s["kind"] == "energy"
        && s["unit"] == "kg m^2/s"));
    let inputs = v["inputs"].as_array().unwrap();
    assert_eq!(inputs.len(), 18);
    assert!(
        inputs
            .iter()
            .any(|s| s["name"] == "steer_motor_current" && s["unit"] == "A")
    );
    let outputs = v["outputs"].as_array().unwrap();
    assert!(
        outputs
            .iter()
            .any(|s| s["name"] == "yaw_rate" && s["unit"] == "rad/s")
    );

    let o = bondsim(&["model", "equations"]);
    assert!(o.status.success());
    assert!(stdout(&o).contains("d/dt body.mass_x.p"));
    let o = bondsim(&["model", "equations", "--latex"]);
    assert!(stdout(&o).contains("\\begin{align*}"));
    let o = bondsim(&["model", "graph"]);
    assert!(o.status.success());
    assert!(stdout(&o).starts_with("digraph"));
    // The generated Rust of the vehicle is the committed native code.
    for (args, file) in [
        (&["model", "rust", "--inline"][..], "default_vehicle.rs"),
        (&["model", "rust"][..], "vehicle_structure.rs"),
    ] {
        let o = bondsim(args);
        assert!(o.status.success());
        let committed =
            std::fs::read_to_string(root().join("crates/vehicle/src/native").join(file)).unwrap();
        assert!(
            committed.ends_with(&stdout(&o)),
            "bondsim {args:?} differs from {file}"
        );
    }

    // A bad vehicle parameter file is an error naming the file and key.
    let dir = TempDir::new("cli-vehicle");
    let bad = dir.join("bad_vehicle.toml");
    std::fs::write(&bad, "[body]\nmass = -5.0\n").unwrap();
    let o = bondsim(&["model", "info", "--vehicle", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("bad_vehicle.toml") && e.contains("body.mass"),
        "{e}"
    );
}

#[test]
fn missing_and_unreadable_files() {
    let o = bondsim(&["model", "graph", "/nonexistent/model.toml"]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("/nonexistent/model.toml") && e.contains("cannot read"),
        "{e}"
    );

    // A usage error is clap's: exit status 2.
    let o = bondsim(&["model", "frobnicate"]);
    assert_eq!(o.status.code(), Some(2));
}
