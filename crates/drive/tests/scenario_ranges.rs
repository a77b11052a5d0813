//! Every scenario key has a plausible range (issue 11.2): a value that
//! cannot describe a road-vehicle run is an error naming the file, line and
//! key (before: `initial.speed = 1e6` and an amplitude of 1e308 deg were
//! accepted); a value outside the model's validity is a warning with the
//! file, line, key and range.

use std::path::Path;

mod common;
use common::TempDir;

use bondsim_drive::scenario::Scenario;
use bondsim_drive::scenario::ranges::RANGES;

const HEAD: &str = "[sim]\nduration = 2.0\n\n[initial]\nspeed = 12.5\n";

/// `HEAD` with `from` replaced by `to` (if given), then `extra`.
fn text(from: &str, to: &str, extra: &str) -> String {
    assert!(HEAD.contains(from));
    format!("{}{extra}", HEAD.replacen(from, to, 1))
}

#[test]
fn values_that_cannot_be_a_road_vehicle_run_are_errors() {
    for (text, key, line) in [
        (text("speed = 12.5", "speed = 1e6", ""), "initial.speed", 5),
        (
            text(
                "",
                "",
                "[driver.steer]\nkind = \"step\"\namplitude_deg = 1e308\n",
            ),
            "driver.steer.amplitude_deg",
            8,
        ),
        (
            text(
                "",
                "",
                "[driver.steer]\nkind = \"sine\"\namplitude_deg = -1e7\nfrequency = 1\n",
            ),
            "driver.steer.amplitude_deg",
            8,
        ),
        (
            text(
                "",
                "",
                "[driver.steer]\nkind = \"sine\"\namplitude_deg = 5\nfrequency = 1e9\n",
            ),
            "driver.steer.frequency",
            9,
        ),
        (
            text("", "", "[road]\nkind = \"random\"\ngd0 = 1e3\n"),
            "road.gd0",
            8,
        ),
        (
            text(
                "",
                "",
                "[control]\nsuspension = \"skyhook\"\n[control.skyhook]\ndamping = 1e12\n",
            ),
            "control.skyhook.damping",
            9,
        ),
        (
            text(
                "",
                "",
                "[control]\nyaw = \"steer\"\n[control.steer]\nkp = 1e9\n",
            ),
            "control.steer.kp",
            9,
        ),
        (
            text(
                "",
                "",
                "[control]\nyaw = \"brake\"\n[control.brake]\nreference_speed = 1e9\n",
            ),
            "control.brake.reference_speed",
            9,
        ),
        (
            text("", "", "[sensors.yaw_rate]\nlag = 1e5\n"),
            "sensors.yaw_rate.lag",
            7,
        ),
        (
            text(
                "duration = 2.0",
                "duration = 2.0\nintegrator = \"dopri5\"\nrtol = 1e3",
                "",
            ),
            "sim.rtol",
            4,
        ),
    ] {
        let e = Scenario::parse_str(&text, "r.toml").unwrap_err();
        assert_eq!(e.key(), Some(key), "{e}");
        let msg = e.to_string();
        assert!(
            msg.starts_with(&format!(
                "r.toml:{line}: `{key}`: expected a value in the possible range"
            )),
            "{msg}"
        );
        assert!(msg.contains("plausible"), "{msg}");
        assert!(msg.len() < 400, "{msg}");
    }
    // A tiny number in a message is in exponent form, not 300 digits.
    let e = Scenario::parse_str(
        &text(
            "duration = 2.0",
            "duration = 2.0\nintegrator = \"dopri5\"\nrtol = 1e-300",
            "",
        ),
        "r.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(e.ends_with("found 1e-300"), "{e}");
}

#[test]
fn values_outside_the_models_validity_are_warnings_with_their_line() {
    let sc = Scenario::parse_str(
        &text(
            "speed = 12.5",
            "speed = 100",
            "[driver.steer]\nkind = \"step\"\namplitude_deg = -900\n[sensors.yaw_rate]\nlag = 2\n",
        ),
        "w.toml",
    )
    .unwrap();
    let w = sc.warnings();
    let got: Vec<(&str, Option<usize>)> = w.iter().map(|w| (w.key.as_str(), w.line)).collect();
    assert_eq!(
        got,
        [
            ("initial.speed", Some(5)),
            ("driver.steer.amplitude_deg", Some(8)),
            ("sensors.yaw_rate.lag", Some(10)),
        ]
    );
    let first = w[0].to_string();
    assert!(
        first.starts_with(
            "w.toml:5: `initial.speed` = 100 m/s is outside the plausible range [0, 70] m/s"
        ),
        "{first}"
    );
    assert!(w[1].to_string().contains("|value| <= 720 deg"), "{}", w[1]);
    // Plausible values give none; unused keys are not looked at.
    let sc = Scenario::parse_str(HEAD, "ok.toml").unwrap();
    assert!(sc.warnings().is_empty(), "{:?}", sc.warnings());
}

#[test]
fn the_shipped_scenarios_and_every_default_are_plausible() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_some_and(|x| x == "toml") {
            let sc = Scenario::from_file(&path).unwrap();
            assert!(
                sc.warnings().is_empty(),
                "{}: {:?}",
                path.display(),
                sc.warnings()
            );
            n += 1;
        }
    }
    assert!(n >= 4);
    // Every range holds the default of its key, where the key has one.
    let full = "[sim]\nduration = 1\n[initial]\nspeed = 10\n[control]\nsuspension = \"skyhook\"\nyaw = \"brake\"\n[control.steer]\n[sensors.yaw_rate]\n";
    let sc = Scenario::parse_str(full, "d.toml").unwrap();
    assert!(sc.warnings().is_empty(), "{:?}", sc.warnings());
    let values = sc.numeric_values();
    for r in RANGES {
        let documented = r.key.replace("sensors.*.", "sensors.yaw_rate.");
        if let Some((_, v)) = values.iter().find(|(k, _)| *k == documented) {
            assert!(r.plausible(*v), "{}: default {v}", r.key);
        }
    }
}

/// The driver modes of issue 8 (`[driver.speed]`, `[driver.path]`, the
/// newer steer kinds, tables) have ranges too. Before, `max_torque = 1e9`,
/// a path point 1e12 m away or a schedule speed of 1e6 m/s passed.
#[test]
fn the_driver_modes_keys_are_ranged() {
    let dir = TempDir::new("ranges");
    let far = dir.join("far.csv");
    std::fs::write(&far, "x_m,y_m\n0,0\n1e12,0\n").unwrap();
    let wide = dir.join("wide.csv");
    std::fs::write(&wide, "x_m,y_m\n0,0\n100,5e5\n").unwrap();
    let steer = dir.join("steer.csv");
    std::fs::write(&steer, "time_s,angle_deg\n0,0\n1,-1e7\n").unwrap();
    let path_file = |p: &Path| format!("[driver.path]\nfile = \"{}\"\n", p.display());
    let errors = [
        (
            "[driver.speed]\nmax_torque = 1e9\n",
            "driver.speed.max_torque",
        ),
        (
            "[driver.speed]\nschedule = [[0, 10], [1, 1e6]]\n",
            "driver.speed.schedule.speed",
        ),
        (
            "[driver.speed]\nstick_speed = 1e-9\n",
            "driver.speed.stick_speed",
        ),
        (
            "[driver.path]\npoints = [[0, 0], [100, 0]]\n[driver.path.follower]\npreview_distance = 1e6\n",
            "driver.path.follower.preview_distance",
        ),
        (
            "[driver.path]\npoints = [[0, 0], [-1e12, 0]]\n",
            "driver.path.points.x",
        ),
        (
            "[driver.steer]\nkind = \"table\"\nrows = [[0, 0], [1, 1e7]]\n",
            "driver.steer.rows.angle_deg",
        ),
        (
            "[driver.steer]\nkind = \"constant_rate\"\nrate_deg_s = -1e8\nmax_deg = 90\n",
            "driver.steer.rate_deg_s",
        ),
        (
            "[driver.steer]\nkind = \"chirp\"\namplitude_deg = 10\nf0 = 0.1\nf1 = 1e6\nduration = 5\n",
            "driver.steer.f1",
        ),
    ];
    for (extra, key) in errors {
        let e = Scenario::parse_str(&text("", "", extra), "e.toml").unwrap_err();
        assert_eq!(e.key(), Some(key), "{extra}: {e}");
        assert!(e.to_string().contains("possible range"), "{e}");
    }
    for (extra, key) in [
        (path_file(&far), "driver.path.file.x"),
        (
            format!(
                "[driver.steer]\nkind = \"table\"\nfile = \"{}\"\n",
                steer.display()
            ),
            "driver.steer.file.angle_deg",
        ),
    ] {
        let e = Scenario::parse_str(&text("", "", &extra), "e.toml").unwrap_err();
        assert_eq!(e.key(), Some(key), "{extra}: {e}");
    }
    // Outside the plausible range, inside the possible one: warnings.
    let sc = Scenario::parse_str(
        &text(
            "",
            "",
            &format!(
                "[driver.speed]\nschedule = [[0, 10], [1, 100]]\nwheel_torque = [0, 0, 6000, 0]\nmax_torque = 8000\n{}",
                path_file(&wide)
            ),
        ),
        "w.toml",
    )
    .unwrap();
    let keys: Vec<String> = sc.warnings().iter().map(|w| w.key.clone()).collect();
    assert_eq!(
        keys,
        [
            "driver.speed.schedule.speed",
            "driver.speed.wheel_torque",
            "driver.path.file.y",
        ],
        "{:?}",
        sc.warnings()
    );
    let w = sc.warnings()[2].to_string();
    assert!(
        w.starts_with("w.toml:") && w.contains("`driver.path.file.y` = 500000 m"),
        "{w}"
    );
}
