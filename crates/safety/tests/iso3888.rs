//! ISO 3888: a lane change at a moderate speed goes through the cones
//! without ringing; the speed search brackets the pass speed; a car that
//! cannot fit the lanes gets a report saying why.

use bondsim_safety::iso3888::course::{LEAD_IN, course_path};
use bondsim_safety::iso3888::footprint::Footprint;
use bondsim_safety::iso3888::layout::{Course, Layout};
use bondsim_safety::iso3888::{self, Settings, evaluate, follower, probe, spec};
use bondsim_safety::{Control, Procedure, TestSetup};
use bondsim_sim::trace::Trace;
use bondsim_vehicle::params::VehicleParams;

fn setup() -> TestSetup {
    TestSetup::new(VehicleParams::default(), vec![Control::None])
}

#[test]
fn a_double_lane_change_at_60_km_h_strikes_no_cone_and_settles() {
    let s = setup();
    let f = Footprint::from_params(&s.params);
    let layout = Layout::new(Course::DoubleLaneChange, f.width);
    let cp = course_path(&layout, &f, LEAD_IN).unwrap();
    let run = probe(&s, Control::None, &layout, &cp, &f, 60.0);
    let o = &run.outcome;
    eprintln!("{o:?}");
    assert!(o.pass(), "{o:?}");
    assert!(o.cones_struck.is_empty());
    assert!((o.entry_speed_km_h.unwrap() - 60.0).abs() < 0.5);
    // The speed is held: within 1 km/h through the course.
    assert!(o.min_speed_km_h > 59.0, "{}", o.min_speed_km_h);
    // No ringing: after the exit line the distance from the path decays
    // to below 2 cm 40 m after the exit, well under the largest in the
    // course.
    let tr = run.trace.unwrap();
    let (x, y) = (tr.column("x").unwrap(), tr.column("y").unwrap());
    let err: Vec<(f64, f64)> = x
        .iter()
        .zip(&y)
        .map(|(&x, &y)| (x - LEAD_IN, cp.path.project(x, y, None).lateral.abs()))
        .collect();
    let after = |from: f64| {
        err.iter()
            .filter(|e| e.0 > from)
            .map(|e| e.1)
            .fold(0.0, f64::max)
    };
    for d in [0.0, 10.0, 20.0, 30.0, 40.0, 50.0] {
        eprintln!("after exit + {d} m: {:.4}", after(layout.length() + d));
    }
    let tail = after(layout.length() + 40.0);
    eprintln!(
        "max error {:.3} m, after the exit + 25 m {tail:.4} m",
        o.max_path_error
    );
    assert!(tail < 0.02, "{tail}");
    assert!(tail < 0.2 * o.max_path_error);
    // And the same trace judged again gives the same outcome.
    assert_eq!(evaluate(&tr, &layout, &cp, &f, 60.0), *o);
    // The follower on the course uses the full curvature compensation.
    assert_eq!(follower(&s).curvature_compensation, 1.0);
}

#[test]
fn a_lateral_offset_of_the_car_strikes_the_cones_it_should() {
    // Judge a synthetic trace: the car 0.5 m to the left of the path's
    // start, straight through lane 1: every left cone of lane 1 struck.
    let s = setup();
    let f = Footprint::from_params(&s.params);
    let layout = Layout::new(Course::DoubleLaneChange, f.width);
    let cp = course_path(&layout, &f, LEAD_IN).unwrap();
    let spec = spec(&s, &layout, &cp, &f, 50.0);
    let run = s.run(Control::None, &spec).unwrap();
    let k = run.columns().iter().position(|c| c == "y").unwrap();
    let mut tr = Trace::new(run.columns().to_vec(), run.len());
    for i in 0..run.len() {
        let mut row = run.row(i).unwrap().to_vec();
        row[k] += 0.5;
        tr.push_row(&row);
    }
    let o = evaluate(&tr, &layout, &cp, &f, 50.0);
    let left1: Vec<usize> = layout
        .cones
        .iter()
        .filter(|c| c.section == 1 && c.y > 0.0)
        .map(|c| c.index)
        .collect();
    assert!(left1.iter().all(|i| o.cones_struck.contains(i)), "{o:?}");
    assert!(!o.pass());
}

#[test]
fn the_speed_search_brackets_the_pass_speed_and_records_every_probe() {
    let s = setup();
    let mut st = Settings::new(Course::DoubleLaneChange, &s);
    st.lower_km_h = 40.0;
    st.upper_km_h = 100.0;
    st.tolerance_km_h = 2.0;
    let r = iso3888::run_with(&s, Course::DoubleLaneChange, &st).unwrap();
    let v = &r.variants[0];
    let m = &v.measured;
    let hi = m["highest_passing_entry_speed_km_h"].as_f64().unwrap();
    let lo = m["lowest_failing_entry_speed_km_h"].as_f64().unwrap();
    eprintln!("pass {hi} km/h, fail {lo} km/h");
    assert!(lo - hi <= 2.0 && lo > hi);
    // 60 km/h passes (above), so the bracket lies above it.
    assert!(hi >= 60.0, "{hi}");
    let probes = m["probes"].as_array().unwrap();
    // 2 bounds + ceil(log2(60 / 2)) = 5 halvings.
    assert_eq!(probes.len(), 7);
    for p in probes {
        let speed = p["speed_km_h"].as_f64().unwrap();
        let pass = p["pass"].as_bool().unwrap();
        assert_eq!(
            pass,
            p["cones_struck"].as_u64() == Some(0) && p["reason"].is_null()
        );
        assert!(!pass || speed <= hi);
    }
    // The failing probe names its cones with their positions.
    let struck = m["cones_struck_at_lowest_failing"].as_array().unwrap();
    assert!(!struck.is_empty());
    assert!(struck[0]["x_m"].is_number() && struck[0]["section"].is_number());
    // The criterion: the pass speed against the 80 km/h reference.
    let c = &v.criteria[0];
    assert_eq!((c.value, c.limit), (hi, 80.0));
    assert_eq!(c.pass, hi >= 80.0);
    assert_eq!(r.figures.len(), 4);
    let json = r.json();
    assert!(json["cones"].as_array().unwrap().len() == layout_cones());
}

fn layout_cones() -> usize {
    Layout::new(Course::DoubleLaneChange, 1.79).cones.len()
}

#[test]
fn a_car_too_long_for_the_course_gets_a_report_not_a_panic() {
    let s = setup();
    let mut st = Settings::new(Course::ObstacleAvoidance, &s);
    st.footprint.front = 3.5;
    st.footprint.rear = 4.5;
    let r = iso3888::run_with(&s, Course::ObstacleAvoidance, &st).unwrap();
    let why = r.variants[0].could_not_run.as_deref().unwrap();
    assert!(why.contains("cannot pass the cones"), "{why}");
    assert!(!r.variants[0].pass);
    assert!(r.markdown().contains("could not be run"));
}

#[test]
fn bad_settings_are_errors() {
    let s = setup();
    let base = Settings::new(Course::DoubleLaneChange, &s);
    for bad in [
        Settings {
            lower_km_h: f64::NAN,
            ..base
        },
        Settings {
            upper_km_h: 20.0,
            ..base
        },
        Settings {
            tolerance_km_h: 0.0,
            ..base
        },
        Settings {
            footprint: Footprint {
                width: -1.0,
                ..base.footprint
            },
            ..base
        },
    ] {
        let e = iso3888::run_with(&s, Course::DoubleLaneChange, &bad).unwrap_err();
        assert!(e.to_string().contains("iso3888-1"), "{e}");
    }
    assert!(matches!(
        Procedure::from_name("ISO3888-2"),
        Ok(Procedure::Iso3888(Course::ObstacleAvoidance))
    ));
    assert!(Procedure::from_name("iso3888-3").is_err());
}

#[test]
fn a_car_that_cannot_turn_misses_lane_3_and_fails() {
    // On ice (road friction 0.15: at most 1.5 m/s^2) at 100 km/h the car
    // slides past lane 3's cones without striking any: it must fail, for
    // missing the lane.
    let mut params = VehicleParams::default();
    params.tyre.road_friction = 0.15;
    let s = TestSetup::new(params, vec![Control::None]);
    let f = Footprint::from_params(&s.params);
    let layout = Layout::new(Course::DoubleLaneChange, f.width);
    let cp = course_path(&layout, &f, LEAD_IN).unwrap();
    let o = probe(&s, Control::None, &layout, &cp, &f, 100.0).outcome;
    eprintln!("{o:?}");
    assert!(!o.pass());
    let why = o.reason.as_deref().unwrap();
    assert!(why.contains("missed lane 3"), "{why}");
}
