//! ISO 4138: the understeer gradient against the linear bicycle model at
//! small lateral acceleration; an oversteering car's is negative.

use bondsim_safety::iso4138::{
    self, LINEAR_TO, Point, SMALL_AY, bicycle_gradient, gradient, gradient_to, point, spec,
};
use bondsim_safety::{Control, TestSetup};
use bondsim_vehicle::params::VehicleParams;

fn points(setup: &TestSetup, to: f64) -> Vec<Point> {
    let a = setup.params.body.cg_to_front_axle;
    let levels: Vec<f64> = (1..=((to / iso4138::AY_STEP) as usize))
        .map(|k| k as f64 * iso4138::AY_STEP)
        .collect();
    let jobs: Vec<_> = levels
        .iter()
        .map(|&l| (Control::None, spec(setup, l, true).unwrap()))
        .collect();
    setup
        .run_all(&jobs)
        .into_iter()
        .zip(&jobs)
        .zip(&levels)
        .map(|((tr, (_, job)), &l)| {
            point(&tr.unwrap(), &job.path.as_ref().unwrap().0, a, l, true).unwrap()
        })
        .collect()
}

#[test]
fn understeer_gradient_matches_the_bicycle_model_at_small_ay() {
    let setup = TestSetup::new(VehicleParams::default(), vec![Control::None]);
    let pts = points(&setup, LINEAR_TO);
    let g = gradient_to(&pts, SMALL_AY, |p| p.steering_wheel_deg).unwrap();
    let b = bicycle_gradient(&setup);
    let wide = gradient(&pts, |p| p.steering_wheel_deg).unwrap();
    eprintln!(
        "understeer gradient {g:.3} deg/g to {SMALL_AY} m/s^2, {wide:.3} deg/g to {LINEAR_TO} m/s^2, bicycle {b:.3} deg/g"
    );
    assert!((g - b).abs() < 0.03 * b, "{g} vs {b}");
    // Over the whole linear range the tyres' saturation shows: a little
    // more understeer, still within 6 % of the bicycle model, and every
    // level up to 4 m/s^2 is steady (the pitch-heave mode ended the series
    // at 2.49 m/s^2 before the attitude-coupling fix).
    assert_eq!(pts.len(), (LINEAR_TO / iso4138::AY_STEP) as usize);
    assert!(wide > g && (wide - b).abs() < 0.06 * b, "{wide} vs {b}");
    // The intercept is the Ackermann angle l / R at the steering wheel.
    let p = &setup.params;
    let ackermann = (p.wheelbase() / iso4138::RADIUS / p.steering.gear_ratio).to_degrees();
    let first = &pts[0];
    let predicted = ackermann + b * first.ay / 9.81;
    assert!(
        (first.steering_wheel_deg - predicted).abs() < 0.03 * predicted,
        "{first:?} vs {predicted}"
    );
    // Roll grows with a_y, outward.
    assert!(
        pts.windows(2)
            .all(|w| w[1].roll_deg > w[0].roll_deg && w[0].roll_deg > 0.0)
    );
}

#[test]
fn an_oversteering_car_has_a_negative_gradient() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../vehicle/variants/rear_heavy.toml");
    let setup = TestSetup::new(
        VehicleParams::from_file(&path).unwrap(),
        vec![Control::None],
    );
    // Up to 2 m/s^2 (the car holds the circle to 2.5 m/s^2 and leaves it
    // at 3, near its critical speed; before the pitch-heave fix the path
    // follower's loop rang above 1 m/s^2).
    let g = gradient(&points(&setup, SMALL_AY), |p| p.steering_wheel_deg).unwrap();
    let b = bicycle_gradient(&setup);
    eprintln!("rear heavy: {g:.3} deg/g, bicycle {b:.3}");
    assert!(g < 0.0 && (g - b).abs() < 0.05 * b.abs(), "{g} vs {b}");
}

#[test]
fn a_gradient_needs_three_steady_points() {
    // Points on a straight line of 40 deg/g: two are too few (a slope
    // however curved the series), three give the line's slope.
    let at = |ay: f64| Point {
        target_ay: ay,
        ay,
        steering_wheel_deg: 30.0 + 40.0 * ay / 9.81,
        sideslip_deg: 0.0,
        roll_deg: 0.0,
        speed: (ay * 100.0).sqrt(),
        path_error: 0.0,
    };
    assert_eq!(iso4138::MIN_GRADIENT_POINTS, 3);
    let two = [at(0.5), at(1.0)];
    assert_eq!(gradient(&two, |p| p.steering_wheel_deg), None);
    let three = [at(0.5), at(1.0), at(1.5)];
    let g = gradient(&three, |p| p.steering_wheel_deg).unwrap();
    // x = a_y / g with the same g: the slope is 40 deg/g.
    assert!((g - 40.0).abs() < 1e-9, "{g}");
    // Points beyond the range do not count toward the three.
    let beyond = [at(0.5), at(1.0), at(LINEAR_TO + 1.0)];
    assert_eq!(gradient(&beyond, |p| p.steering_wheel_deg), None);
}

/// Why the steering-control variant has no gradient on Table 1: the PI's
/// integral gain with the path follower's steering robot. At 1.5 m/s^2
/// (12.25 m/s on the 100 m circle) the default ki = 1000 A/rad rings
/// (a limit cycle near 3 Hz, the motor current at its 20 A limit); a third
/// of it holds the circle steady. The gains come from the setup.
#[test]
fn the_steering_pis_integral_gain_decides_whether_the_circle_is_steady() {
    let level = 1.5;
    let steady = |ki: f64| {
        let mut setup = TestSetup::new(VehicleParams::default(), vec![Control::Steer]);
        setup.steer.ki = ki;
        let job = spec(&setup, level, true).unwrap();
        let trace = setup.run(Control::Steer, &job).unwrap();
        let a = setup.params.body.cg_to_front_axle;
        point(&trace, &job.path.as_ref().unwrap().0, a, level, true)
    };
    let e = steady(1000.0).unwrap_err();
    assert!(e.contains("a_y is not steady at 1.5 m/s^2"), "{e}");
    let p = steady(300.0).unwrap();
    assert!((p.ay - level).abs() < 0.02, "{p:?}");
    // The controller makes the car neutral: the hand wheel stays at the
    // Ackermann angle l / R (29.9 deg), as at the lower levels.
    assert!((p.steering_wheel_deg - 29.9).abs() < 0.3, "{p:?}");
}
