//! ISO 4138 steady-state circular driving, method 1 (constant radius).
//!
//! The path follower drives a circle of [`RADIUS`] m (a choice: ISO 4138
//! allows several radii; 100 m is common) at a series of constant speeds
//! held by the speed hold, each giving the lateral acceleration
//! `a_y = 0.5, 1.0, ... m/s^2` (increments of 0.5 m/s^2, the standard's
//! largest) up to [`AY_MAX`] or until the car can no longer hold the circle
//! (path error above [`MAX_PATH_ERROR`], speed off by more than 2 %, or
//! an unsteady a_y); both turn directions. Each speed is its own run of
//! [`RUN_TIME`] s starting on the tangent line at that speed; the
//! steady-state values are means over the last [`WINDOW`] s (the
//! standard's quasi-steady-state points at discrete speeds).
//!
//! Measured per point: a_y, steering-wheel angle, sideslip, roll angle,
//! speed. Gradients (least-squares slopes against a_y in g) over the
//! linear range a_y <= [`LINEAR_TO`] m/s^2: understeer gradient at the
//! steering wheel `d delta_sw / d a_y` \[deg/g\] (the steering-wheel angle
//! grows with a_y exactly as fast as the car understeers), sideslip and
//! roll gradients. ISO 4138 sets no limits; the criterion that the
//! understeer gradient is positive (a stable, understeering car) is ours.

use std::sync::Arc;

use serde_json::{Map, Value, json};

use bondsim_drive::driver::SteerProfile;
use bondsim_drive::path::Path;
use bondsim_drive::speed::LongitudinalParams;
use bondsim_sim::metrics::signal::linear_fit;
use bondsim_sim::trace::Trace;

use crate::bicycle::Bicycle;
use crate::report::{Compare, Criterion, Figure, Marker, Report, Series, VariantReport, fmt};
use crate::setup::{RunSpec, SafetyError, TestSetup, col};

/// Circle radius \[m\].
pub const RADIUS: f64 = 100.0;
/// Lateral-acceleration step \[m/s^2\].
pub const AY_STEP: f64 = 0.5;
/// Highest target lateral acceleration \[m/s^2\].
pub const AY_MAX: f64 = 8.0;
/// Upper end of the linear range for the gradients \[m/s^2\] (our
/// choice, the usual 0.4 g of passenger-car practice; ISO 4138 defines no
/// number in our notes). On Table 1 the steering-wheel angle's slope grows
/// by 4 % from the first points to 4 m/s^2 (tyre nonlinearity), by 12 % to
/// 6 m/s^2. It was 2 m/s^2 while the vehicle's unstable pitch-heave mode
/// ended the series at 2.49 m/s^2 (before the attitude-coupling fix).
pub const LINEAR_TO: f64 = 4.0;
/// The small lateral acceleration \[m/s^2\] up to which the gradient is
/// checked against the linear bicycle model (`understeer_gradient_small_ay`
/// in the report): the bicycle model has linear tyres.
pub const SMALL_AY: f64 = 2.0;
/// Length of each constant-speed run \[s\].
pub const RUN_TIME: f64 = 12.0;
/// Averaging window at the end of each run \[s\].
pub const WINDOW: f64 = 3.0;
/// Largest path error in the window for a valid point \[m\].
pub const MAX_PATH_ERROR: f64 = 0.3;
/// Straight lead-in before the circle \[m\].
pub const LEAD_IN: f64 = 20.0;
const G: f64 = 9.81;

/// One steady-state point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// Target lateral acceleration \[m/s^2\].
    pub target_ay: f64,
    /// Mean |a_y| \[m/s^2\].
    pub ay: f64,
    /// Mean |steering-wheel angle| \[deg\].
    pub steering_wheel_deg: f64,
    /// Mean sideslip, signed so that positive = nose inside the circle
    /// (ISO sign for a left turn) \[deg\].
    pub sideslip_deg: f64,
    /// Mean roll angle, positive = rolling out of the turn \[deg\].
    pub roll_deg: f64,
    /// Mean speed \[m/s\].
    pub speed: f64,
    /// Largest path error in the window \[m\].
    pub path_error: f64,
}

/// The run at `target_ay` \[m/s^2\] turning left or right.
pub fn spec(setup: &TestSetup, target_ay: f64, left: bool) -> Result<RunSpec, SafetyError> {
    let v = (target_ay * RADIUS).sqrt();
    let arc = (v * RUN_TIME + 50.0) / RADIUS;
    let path = Path::circle(RADIUS, left, LEAD_IN, arc).map_err(|e| SafetyError::Setting {
        procedure: "iso4138",
        key: "radius".into(),
        expected: "a valid circle".into(),
        found: e.to_string(),
    })?;
    Ok(RunSpec {
        name: format!(
            "circle R {RADIUS} m, a_y {target_ay} m/s^2 {}",
            if left { "left" } else { "right" }
        ),
        duration: RUN_TIME,
        speed: v,
        steer: SteerProfile::none(),
        pedals: Some(LongitudinalParams::hold(v)),
        path: Some((Arc::new(path), setup.follower_params())),
        interval: 0.01,
    })
}

/// The steady-state point of a run, or why it is not one.
pub fn point(
    trace: &Trace,
    path: &Path,
    a: f64,
    target_ay: f64,
    left: bool,
) -> Result<Point, String> {
    let t = col(trace, "t");
    let end = t.last().copied().unwrap_or(0.0);
    let idx: Vec<usize> = (0..t.len()).filter(|&i| t[i] >= end - WINDOW).collect();
    if idx.is_empty() {
        return Err("empty trace".into());
    }
    let sgn = if left { 1.0 } else { -1.0 };
    let mean = |name: &str, s: f64| {
        let c = col(trace, name);
        idx.iter().map(|&i| s * c[i]).sum::<f64>() / idx.len() as f64
    };
    let (x, y, psi, ay) = (
        col(trace, "x"),
        col(trace, "y"),
        col(trace, "psi"),
        col(trace, "ay"),
    );
    let err = idx
        .iter()
        .map(|&i| {
            path.project(x[i] + a * psi[i].cos(), y[i] + a * psi[i].sin(), None)
                .lateral
                .abs()
        })
        .fold(0.0, f64::max);
    let p = Point {
        target_ay,
        ay: mean("ay", sgn),
        steering_wheel_deg: mean("handwheel_angle", sgn).to_degrees(),
        sideslip_deg: mean("sideslip", sgn).to_degrees(),
        roll_deg: mean("roll", sgn).to_degrees(),
        speed: mean("u", 1.0),
        path_error: err,
    };
    let v = (target_ay * RADIUS).sqrt();
    let spread = idx
        .iter()
        .map(|&i| sgn * ay[i])
        .fold(f64::NEG_INFINITY, f64::max)
        - idx
            .iter()
            .map(|&i| sgn * ay[i])
            .fold(f64::INFINITY, f64::min);
    if err > MAX_PATH_ERROR || !err.is_finite() {
        return Err(format!(
            "the car leaves the circle by {err:.2} m at a_y {target_ay} m/s^2 ({v:.1} m/s)"
        ));
    }
    if (p.speed - v).abs() > 0.02 * v {
        return Err(format!(
            "the speed hold reaches only {:.2} of {v:.2} m/s",
            p.speed
        ));
    }
    if spread > 0.5 {
        return Err(format!(
            "a_y is not steady at {target_ay} m/s^2 (spread {spread:.2} m/s^2)"
        ));
    }
    Ok(p)
}

/// Slope of `f(point)` against a_y in g over the linear range.
pub fn gradient(points: &[Point], f: impl Fn(&Point) -> f64) -> Option<f64> {
    gradient_to(points, LINEAR_TO, f)
}

/// Fewest steady points a gradient is fitted to \[-\]: three (our choice;
/// the standard's minimum is not confirmed). Two points give a slope
/// however far from straight the curve is, and no spread to judge it by:
/// a series that ends at the second level (a car, or a controller with
/// the path follower, that stops being steady at 1.5 m/s^2) has no
/// gradient, rather than one from 0.5 and 1 m/s^2.
pub const MIN_GRADIENT_POINTS: usize = 3;

/// Slope of `f(point)` against a_y in g over the points with a_y <= `to`
/// \[m/s^2\]; `None` with fewer than [`MIN_GRADIENT_POINTS`] there.
pub fn gradient_to(points: &[Point], to: f64, f: impl Fn(&Point) -> f64) -> Option<f64> {
    let lin: Vec<&Point> = points.iter().filter(|p| p.ay <= to + 0.05).collect();
    if lin.len() < MIN_GRADIENT_POINTS {
        return None;
    }
    let x: Vec<f64> = lin.iter().map(|p| p.ay / G).collect();
    let y: Vec<f64> = lin.iter().map(|p| f(p)).collect();
    linear_fit(&x, &y).map(|(_, b)| b)
}

/// The bicycle model's steering-wheel understeer gradient \[deg/g\].
pub fn bicycle_gradient(setup: &TestSetup) -> f64 {
    let b = Bicycle::from_params(&setup.params);
    (b.understeer_gradient() / b.steering_ratio * G).to_degrees()
}

/// Runs the procedure.
pub fn run(setup: &TestSetup) -> Result<Report, SafetyError> {
    let levels: Vec<f64> = (1..=((AY_MAX / AY_STEP).round() as usize))
        .map(|k| k as f64 * AY_STEP)
        .collect();
    let mut jobs = Vec::new();
    for &c in &setup.controls {
        for left in [true, false] {
            for &l in &levels {
                jobs.push((c, spec(setup, l, left)?));
            }
        }
    }
    let traces = setup.run_all(&jobs);
    let a = setup.params.body.cg_to_front_axle;
    let mut variants = Vec::new();
    let mut sections = Vec::new();
    let mut fig_sw = fig(
        "steering_wheel_vs_ay",
        "Steering-wheel angle against lateral acceleration",
        "steering-wheel angle [deg]",
    );
    let mut fig_beta = fig(
        "sideslip_vs_ay",
        "Sideslip angle against lateral acceleration",
        "sideslip [deg]",
    );
    let mut fig_roll = fig(
        "roll_vs_ay",
        "Roll angle against lateral acceleration",
        "roll [deg]",
    );
    let bike_grad = bicycle_gradient(setup);
    let mut k = 0;
    for &c in &setup.controls {
        let mut dirs = Vec::new();
        let mut limit_note = Vec::new();
        for left in [true, false] {
            let mut pts = Vec::new();
            let mut stopped = None;
            for &l in &levels {
                let tr = &traces[k];
                let job = &jobs[k].1;
                k += 1;
                if stopped.is_some() {
                    continue;
                }
                let r = match (tr, job.path.as_ref()) {
                    (Ok(tr), Some((path, _))) => point(tr, path, a, l, left),
                    (Err(e), _) => Err(e.to_string()),
                    (Ok(_), None) => Err("the run has no path".into()),
                };
                match r {
                    Ok(p) => pts.push(p),
                    Err(e) => stopped = Some(e),
                }
            }
            if let Some(why) = &stopped {
                limit_note.push(format!("{}: {why}", if left { "left" } else { "right" }));
            }
            dirs.push((left, pts));
        }
        // The points and where the series stopped, also for a variant
        // with too few of them for a gradient.
        let mut all = Vec::new();
        let mut table = String::from(
            "| direction | target a_y [m/s^2] | a_y [m/s^2] | speed [m/s] | steering wheel [deg] | sideslip [deg] | roll [deg] | path error [m] |\n|---|---:|---:|---:|---:|---:|---:|---:|\n",
        );
        for (left, pts) in &dirs {
            for p in pts {
                all.push(json!({
                    "direction": if *left { "left" } else { "right" },
                    "target_ay": p.target_ay,
                    "ay": p.ay,
                    "speed_m_s": p.speed,
                    "steering_wheel_deg": p.steering_wheel_deg,
                    "sideslip_deg": p.sideslip_deg,
                    "roll_deg": p.roll_deg,
                    "path_error_m": p.path_error,
                }));
                table.push_str(&format!(
                    "| {} | {} | {:.3} | {:.2} | {:.2} | {:.3} | {:.3} | {:.3} |\n",
                    if *left { "left" } else { "right" },
                    p.target_ay,
                    p.ay,
                    p.speed,
                    p.steering_wheel_deg,
                    p.sideslip_deg,
                    p.roll_deg,
                    p.path_error
                ));
            }
        }
        sections.push((
            format!("Steady-state points: {}", c.label()),
            format!(
                "{table}\nLimit: {}",
                if limit_note.is_empty() {
                    format!("none up to {AY_MAX} m/s^2")
                } else {
                    limit_note.join("; ")
                }
            ),
        ));
        let (left_pts, right_pts) = (&dirs[0].1, &dirs[1].1);
        let grads: Vec<f64> = [left_pts, right_pts]
            .iter()
            .filter_map(|p| gradient(p, |p| p.steering_wheel_deg))
            .collect();
        if grads.len() < 2 {
            let mut v = VariantReport::not_run(
                c,
                format!(
                    "fewer than {MIN_GRADIENT_POINTS} steady points in the linear range (a_y <= {LINEAR_TO} m/s^2) in {} direction, too few for a gradient: {}",
                    if gradient(left_pts, |p| p.steering_wheel_deg).is_none() {
                        "the left"
                    } else {
                        "the right"
                    },
                    limit_note.join("; ")
                ),
            );
            v.measured.insert("points".into(), Value::Array(all));
            v.measured.insert("limit".into(), json!(limit_note));
            variants.push(v);
            continue;
        }
        let ug = 0.5 * (grads[0] + grads[1]);
        let sg = mean2(
            gradient(left_pts, |p| p.sideslip_deg),
            gradient(right_pts, |p| p.sideslip_deg),
        );
        let rg = mean2(
            gradient(left_pts, |p| p.roll_deg),
            gradient(right_pts, |p| p.roll_deg),
        );
        let max_ay = left_pts
            .iter()
            .chain(right_pts)
            .map(|p| p.ay)
            .fold(0.0, f64::max);
        let mut measured = Map::new();
        measured.insert("radius_m".into(), json!(RADIUS));
        measured.insert("understeer_gradient_deg_per_g".into(), json!(ug));
        measured.insert("understeer_gradient_left_deg_per_g".into(), json!(grads[0]));
        measured.insert(
            "understeer_gradient_right_deg_per_g".into(),
            json!(grads[1]),
        );
        measured.insert(
            "bicycle_understeer_gradient_deg_per_g".into(),
            json!(bike_grad),
        );
        measured.insert("sideslip_gradient_deg_per_g".into(), json!(sg));
        measured.insert("roll_gradient_deg_per_g".into(), json!(rg));
        measured.insert("linear_range_to_m_s2".into(), json!(LINEAR_TO));
        measured.insert(
            "understeer_gradient_small_ay_deg_per_g".into(),
            json!(mean2(
                gradient_to(left_pts, SMALL_AY, |p| p.steering_wheel_deg),
                gradient_to(right_pts, SMALL_AY, |p| p.steering_wheel_deg),
            )),
        );
        measured.insert("small_ay_to_m_s2".into(), json!(SMALL_AY));
        measured.insert("highest_steady_ay_m_s2".into(), json!(max_ay));
        measured.insert("limit".into(), json!(limit_note));
        measured.insert("points".into(), Value::Array(all));
        let criteria = vec![Criterion::new(
            "understeer_gradient",
            ug,
            Compare::AtLeast,
            0.0,
            "deg/g",
        )];
        variants.push(VariantReport::new(c, measured, criteria));
        for (f, get) in [
            (
                &mut fig_sw,
                (|p: &Point| p.steering_wheel_deg) as fn(&Point) -> f64,
            ),
            (&mut fig_beta, |p: &Point| p.sideslip_deg),
            (&mut fig_roll, |p: &Point| p.roll_deg),
        ] {
            f.series.push(Series {
                label: format!("{} (left)", c.label()),
                x: left_pts.iter().map(|p| p.ay / G).collect(),
                y: left_pts.iter().map(get).collect(),
                points: false,
                group: None,
            });
        }
    }
    // The bicycle model's steering-wheel angle, for scale.
    let b = Bicycle::from_params(&setup.params);
    let xs: Vec<f64> = (0..=8).map(|i| i as f64 * 0.1).collect();
    fig_sw.series.push(Series {
        label: "limit: linear bicycle model".into(),
        x: xs.clone(),
        y: xs
            .iter()
            .map(|g| (b.steady_steer(RADIUS, g * G) / b.steering_ratio).to_degrees())
            .collect(),
        points: false,
        group: None,
    });
    for f in [&mut fig_sw, &mut fig_beta, &mut fig_roll] {
        f.markers.push(Marker {
            group: setup.controls.len(),
            label: format!("end of the linear range {LINEAR_TO} m/s^2"),
            x: LINEAR_TO / G,
            y: 0.0,
        });
    }
    Ok(Report {
        procedure: "iso4138".into(),
        title: "ISO 4138 steady-state circular driving (constant radius)".into(),
        vehicle: setup.vehicle_label.clone(),
        notes: vec![
            format!(
                "Constant radius {RADIUS} m (our choice), lateral acceleration in steps of {AY_STEP} m/s^2 to {AY_MAX} m/s^2 or the car's limit, both directions; each speed a {RUN_TIME} s run with the path follower and the speed hold, means over its last {WINDOW} s; a point counts if the path error stays below {MAX_PATH_ERROR} m, the speed within 2 % and a_y steady."
            ),
            format!(
                "Gradients are least-squares slopes against a_y in g over a_y <= {LINEAR_TO} m/s^2 (our linear range; `understeer_gradient_small_ay_deg_per_g` over a_y <= {SMALL_AY} m/s^2, where the bicycle model's linear tyres apply). The linear bicycle model's steering-wheel understeer gradient is {} deg/g (K / steering ratio). ISO 4138 sets no limits; the criterion understeer gradient >= 0 is ours.",
                fmt(bike_grad)
            ),
        ],
        variants,
        sections,
        figures: vec![fig_sw, fig_beta, fig_roll],
    })
}

fn mean2(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) => Some(0.5 * (a + b)),
        (a, b) => a.or(b),
    }
}

fn fig(file: &str, title: &str, y: &str) -> Figure {
    Figure {
        file: file.into(),
        title: title.into(),
        x_label: "lateral acceleration [g]".into(),
        y_label: y.into(),
        series: Vec::new(),
        markers: Vec::new(),
    }
}
