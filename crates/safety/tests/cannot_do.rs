//! A car that cannot do what a procedure asks gets a report that says
//! why, and fails, never a panic or a silent pass: here the Table 1 car on
//! a road of friction 0.15 (at most about 1.5 m/s^2 of lateral
//! acceleration).

use bondsim_safety::{Control, Procedure, TestSetup};
use bondsim_vehicle::params::VehicleParams;

fn on_ice() -> TestSetup {
    let mut p = VehicleParams::default();
    p.tyre.road_friction = 0.15;
    TestSetup::new(p, vec![Control::None])
}

#[test]
fn fmvss126_cannot_find_a_and_says_so() {
    let r = Procedure::from_name("fmvss126")
        .unwrap()
        .run(&on_ice())
        .unwrap();
    let v = &r.variants[0];
    let why = v.could_not_run.as_deref().unwrap_or_default();
    assert!(
        why.contains("never reaches 0.375 g"),
        "{why}\n{}",
        r.markdown()
    );
    assert!(!v.pass && !r.json()["pass"].as_bool().unwrap());
    assert!(r.markdown().contains("could not be run"));
}

#[test]
fn iso4138_stops_where_the_car_leaves_the_circle_and_says_so() {
    let r = Procedure::from_name("iso4138")
        .unwrap()
        .run(&on_ice())
        .unwrap();
    let j = r.json();
    let top = j["highest_steady_ay_m_s2"].as_f64().unwrap();
    assert!(top < 1.6, "{top}");
    let limit = j["limit"].to_string();
    assert!(limit.contains("leaves the circle"), "{limit}");
}

/// The report says which controller settings it judged (here the steering
/// PI with a test file's ki), in the markdown and in the JSON notes.
#[test]
fn a_report_names_the_controller_settings_it_ran() {
    let mut setup = on_ice();
    setup.controls = vec![Control::Steer];
    setup.steer.ki = 300.0;
    let r = Procedure::from_name("iso4138")
        .unwrap()
        .run(&setup)
        .unwrap();
    let want = "Steering control (settings given): kp = 100 A/(rad/s), ki = 300 A/rad";
    assert!(r.markdown().contains(want), "{}", r.markdown());
    let notes = r.json()["notes"].to_string();
    assert!(notes.contains(want), "{notes}");
    assert!(!notes.contains("Brake control"), "{notes}");
}
