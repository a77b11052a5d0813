//! Every scenario key has a plausible range (issue 11.2): a value that
//! cannot describe a road-vehicle run is an error naming the file, line and
//! key (before: `initial.speed = 1e6` and an amplitude of 1e308 deg were
//! accepted); a value outside the model's validity is a warning with the
//! file, line, key and range.

use std::path::Path;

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
