//! Scenario files select the driver modes: speed hold, throttle release,
//! brake pedal, drive torque per wheel, the path follower on points or a
//! CSV file, and the new steer profiles; bad values are errors naming the
//! file, the key (and line) and what was expected.

mod common;
use common::TempDir;

use bondsim_drive::driver::SteerProfile;
use bondsim_drive::scenario::Scenario;
use bondsim_drive::vehicle_plant::simulation_from_scenario;

const BASE: &str = "[sim]\nduration = 8.0\n[initial]\nspeed = 16.67\n";

fn parse(extra: &str) -> Result<Scenario, String> {
    Scenario::parse_str(&format!("{BASE}{extra}"), "s.toml").map_err(|e| e.to_string())
}

#[test]
fn a_lane_change_by_points_with_the_speed_held() {
    let sc = parse(
        "[driver.speed]\nschedule = [[0, 16.67]]\n[driver.path]\npoints = [[0, 0], [40, 0], [45, 0.15], [50, 0.6], [55, 1.3], [60, 2.2], [65, 2.9], [70, 3.35], [75, 3.5], [200, 3.5]]\n[driver.path.follower]\nundersteer_gradient = 0.0044\n",
    )
    .unwrap();
    let tr = simulation_from_scenario(&sc).unwrap().run(|_| {}).unwrap();
    let (y, u) = (tr.column("y").unwrap(), tr.column("u").unwrap());
    let (yl, ul) = (y[y.len() - 1], u[u.len() - 1]);
    eprintln!("end: y {yl:.3} m, u {ul:.3} m/s");
    assert!((yl - 3.5).abs() < 0.1, "{yl}");
    assert!((ul - 16.67).abs() < 0.3, "{ul}");
}

#[test]
fn throttle_release_brake_pedal_and_wheel_torque() {
    // Released at 2 s then braked from 3 s: slower at the end than a coast.
    let coast = parse("[driver.speed]\nschedule = [[0, 16.67]]\nrelease_time = 2.0\n").unwrap();
    let brake = parse(
        "[driver.speed]\nschedule = [[0, 16.67]]\nrelease_time = 2.0\nbrake_torque = 1500\nbrake_from = 3.0\n",
    )
    .unwrap();
    let push = parse("[driver.speed]\nwheel_torque = [0, 0, 100, 100]\n").unwrap();
    let end = |sc: &Scenario| {
        let u = match simulation_from_scenario(sc).unwrap().run(|_| {}) {
            Ok(t) => t,
            Err(e) => panic!("{:?}: {e}", sc.driver.speed),
        };
        *u.column("u").unwrap().last().unwrap()
    };
    let (c, b, p) = (end(&coast), end(&brake), end(&push));
    eprintln!("coast {c:.2}, brake {b:.2}, rear torque {p:.2} m/s");
    assert!(b < c - 3.0, "{b} vs {c}");
    assert!(p > 16.67 + 0.5, "{p}");
}

#[test]
fn the_new_steer_profiles_parse_to_their_profiles() {
    let d = |t: &str| {
        parse(&format!("[driver.steer]\n{t}\n"))
            .unwrap()
            .driver
            .steer
    };
    let _ = d(
        "kind = \"sine_with_dwell\"\namplitude_deg = 90\nfrequency = 0.7\ndwell = 0.5\nstart = 1",
    );
    let sc = parse("[driver.steer]\nkind = \"sine_with_dwell\"\namplitude_deg = 90\nfrequency = 0.7\ndwell = 0.5\nstart = 1\n").unwrap();
    let parts = sc
        .build(
            &bondsim_drive::vehicle_plant::VehiclePlant::new(
                bondsim_vehicle::Vehicle::new(Default::default()).unwrap(),
            )
            .geometry(),
        )
        .unwrap();
    let want = SteerProfile::sine_with_dwell(90f64.to_radians(), 0.7, 0.5, 1.0).unwrap();
    assert_eq!(parts.driver, want);
    for ok in [
        "kind = \"constant_rate\"\nrate_deg_s = -13.5\nmax_deg = 270",
        "kind = \"chirp\"\namplitude_deg = 10\nf0 = 0.1\nf1 = 2\nduration = 5",
        "kind = \"table\"\nrows = [[0, 0], [1, 30], [2, -30]]",
    ] {
        d(ok);
    }
}

#[test]
fn bad_driver_keys_name_the_key_and_what_was_expected() {
    let dir = TempDir::new("scdrv");
    std::fs::write(dir.join("one.csv"), "x_m,y_m\n0,0\n").unwrap();
    std::fs::write(dir.join("bad.csv"), "x_m,y_m\n0,0\n1;2\n").unwrap();
    std::fs::write(dir.join("good.csv"), "x_m,y_m\n0,0\n100,0\n").unwrap();
    std::fs::write(
        dir.join("back.csv"),
        "x_m,y_m\n0,0\n# the turn\n\n100,0\n50,0\n",
    )
    .unwrap();
    let file = |body: &str| {
        let p = dir.join("s.toml");
        std::fs::write(&p, format!("{BASE}{body}")).unwrap();
        Scenario::from_file(&p)
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    assert!(file("[driver.path]\nfile = \"good.csv\"\n").is_ok());
    // A path that doubles back on itself (before: accepted silently, with
    // a heading across the path and zero curvature at the reversal).
    let expected = "expected points along a path that turns by at most 90 deg at any point \
                    (check the points' order and signs; round a sharp corner with points every \
                    metre or two), found";
    let e = file("[driver.path]\npoints = [[0, 0], [100, 0], [50, 0]]\n").unwrap_err();
    let s = dir.join("s.toml").display().to_string();
    assert_eq!(
        e,
        format!(
            "{s}:6: `driver.path.points`: {expected} at point 2 (100, 0) the path turns by \
             180 deg, more than 90 deg: it doubles back on itself"
        )
    );
    let e = file("[driver.path]\nfile = \"back.csv\"\n").unwrap_err();
    let csv = dir.join("back.csv").display().to_string();
    assert_eq!(
        e,
        format!(
            "{s}:6: `driver.path.file`: {expected} {csv}: line 5: at point 2 (100, 0) the path \
             turns by 180 deg, more than 90 deg: it doubles back on itself"
        )
    );
    for (body, want) in [
        ("[driver.path]\npoints = [[1, 1]]\n", "driver.path.points"),
        (
            "[driver.path]\npoints = [[0, 0], [1, 0]]\nfile = \"good.csv\"\n",
            "exactly one of `points`, `file` and `course`",
        ),
        (
            "[driver.path]\n",
            "exactly one of `points`, `file` and `course`",
        ),
        (
            "[driver.path]\nfile = \"missing.csv\"\n",
            "driver.path.file",
        ),
        ("[driver.path]\nfile = \"one.csv\"\n", "at least 2 distinct"),
        ("[driver.path]\nfile = \"bad.csv\"\n", "line 3"),
        (
            "[driver.path]\npoints = [[0, 0], [1, 0]]\n[driver.path.follower]\nlateral_gain = -1\n",
            "driver.path.follower.lateral_gain",
        ),
        (
            "[driver.path]\npoints = [[0, 0], [1, 0]]\n[driver.path.follower]\nzz = 1\n",
            "unknown field `zz`",
        ),
        ("[driver.speed]\nkp = -1\n", "driver.speed.kp"),
        (
            "[driver.speed]\nwheel_torque = [0, 0, 5000, 0]\n",
            "driver.speed.wheel_torque[2]",
        ),
        (
            "[driver.speed]\nschedule = [[1, 10], [0, 20]]\n",
            "driver.speed.schedule",
        ),
        (
            "[driver.steer]\nkind = \"sine_with_dwell\"\namplitude_deg = 90\nfrequency = 0.7\n",
            "driver.steer.dwell",
        ),
        (
            "[driver.steer]\nkind = \"constant_rate\"\nrate_deg_s = 0\nmax_deg = 90\n",
            "driver.steer.rate_deg_s",
        ),
        (
            "[driver.steer]\nkind = \"chirp\"\namplitude_deg = 1\nf0 = 2\nf1 = 1\nduration = 5\n",
            "driver.steer.f1",
        ),
        (
            "[driver.steer]\nkind = \"table\"\nrows = [[0, 1], [1, 2]]\n",
            "driver.steer.rows",
        ),
        (
            "[driver.steer]\nkind = \"table\"\nfile = \"missing.csv\"\n",
            "driver.steer.file",
        ),
        (
            "[driver.steer]\nkind = \"ramp\"\namplitude_deg = 1\nduration = 1\ndwell = 1\n",
            "driver.steer.dwell",
        ),
    ] {
        let e = file(body).unwrap_err();
        assert!(e.contains(want), "{body}: {e}");
        assert!(e.contains("s.toml"), "{body}: {e}");
    }
}
