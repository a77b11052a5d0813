//! ISO 3888-1 (double lane change) and ISO 3888-2 (obstacle avoidance):
//! the cone layout from the vehicle width, the path-following driver
//! through it, the cones struck, and the highest entry speed that passes.
//!
//! | file | concept |
//! |---|---|
//! | [`layout`] | the standards' lanes and cones from the vehicle width (in `bondsim_drive::course`) |
//! | [`footprint`] | the body's rectangle and the cones it strikes (in `bondsim_drive::course`) |
//! | [`course`] | the driver's path through the cones (`bondsim_drive::course::line`) |
//! | [`bisect`] | the highest passing speed by bisection |
//!
//! The geometry lives in `bondsim_drive::course`, so a scenario file can
//! drive the same course (`[driver.path] course = "iso3888-1"`); it is
//! re-exported here under its old paths.
//!
//! Each probe is one run: the car starts [`course::LEAD_IN`] m before the
//! entry line at the probe's speed, straight, at static equilibrium, the
//! path follower steering; on ISO 3888-1 the speed hold holds the speed
//! through the course, on ISO 3888-2 the throttle is released when the
//! front of the car reaches the entry line (the car coasts). A probe
//! passes when the car's rear crosses the exit line, no cone was struck
//! (a cone is struck when it lies inside the body's footprint at any
//! output sample, every 5 ms), and the entry speed (when the front
//! crosses the entry line) is within [`ENTRY_TOLERANCE_KM_H`] of the
//! probe's. The highest passing entry speed is found by bisection between
//! [`Settings::lower_km_h`] and [`Settings::upper_km_h`] to
//! [`Settings::tolerance_km_h`].

pub mod bisect;
pub use bondsim_drive::course::line as course;
pub use bondsim_drive::course::{footprint, layout};

use std::sync::Arc;

use serde_json::{Map, Value, json};

use bondsim_drive::driver::SteerProfile;
use bondsim_drive::path_follower::PathFollowerParams;
use bondsim_drive::speed::LongitudinalParams;
use bondsim_sim::trace::Trace;

use crate::report::{Compare, Criterion, Figure, Marker, Report, Series, VariantReport};
use crate::setup::{Control, RunSpec, SafetyError, TestSetup, col};

use bisect::{Probe, Search, highest_passing};
use bondsim_drive::course::Passage;
use course::{CLEARANCE, CoursePath, LEAD_IN, course_path};
use footprint::Footprint;
use layout::{Cone, Course, Layout};

/// Largest difference between the measured and the intended entry speed
/// \[km/h\] for a probe to count (our choice, the usual +-3 km/h of a test
/// track's speed tolerance; not confirmed from the standards).
pub const ENTRY_TOLERANCE_KM_H: f64 = 3.0;
/// Trace output interval \[s\]: the footprint is checked against the cones
/// at every sample (at 100 km/h the car moves 0.14 m between samples,
/// sideways far less).
pub const INTERVAL: f64 = 0.005;

/// The settings of the procedure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// The body's footprint; also gives the vehicle width `b` of the
    /// layout. Default [`Footprint::from_params`].
    pub footprint: Footprint,
    /// Lower end of the speed search \[km/h\]. Default 30.
    pub lower_km_h: f64,
    /// Upper end \[km/h\]. Default 130 (ISO 3888-1), 110 (ISO 3888-2).
    pub upper_km_h: f64,
    /// Width of the final bracket \[km/h\]. Default 0.5.
    pub tolerance_km_h: f64,
    /// The criterion's entry speed \[km/h\]: the car must pass at least at
    /// this speed. Default 80 (ISO 3888-1, its usual test speed), 60 (ISO
    /// 3888-2); our choice, the standards set no pass speed.
    pub reference_km_h: f64,
}

impl Settings {
    /// The defaults for `course` and the vehicle of `setup`.
    pub fn new(course: Course, setup: &TestSetup) -> Self {
        let (upper, reference) = match course {
            Course::DoubleLaneChange => (130.0, 80.0),
            Course::ObstacleAvoidance => (110.0, 60.0),
        };
        Self {
            footprint: Footprint::from_params(&setup.params),
            lower_km_h: 30.0,
            upper_km_h: upper,
            tolerance_km_h: 0.5,
            reference_km_h: reference,
        }
    }

    fn validate(&self, course: Course) -> Result<(), SafetyError> {
        let bad = |key: &str, expected: &str, v: f64| SafetyError::Setting {
            procedure: course.name(),
            key: key.into(),
            expected: expected.into(),
            found: v.to_string(),
        };
        let f = &self.footprint;
        for (k, v) in [("width", f.width), ("front", f.front), ("rear", f.rear)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(k, "a finite length > 0, in m", v));
            }
        }
        if !(self.lower_km_h.is_finite() && self.lower_km_h >= 5.0) {
            return Err(bad("lower_km_h", "a speed >= 5 km/h", self.lower_km_h));
        }
        if !(self.upper_km_h.is_finite() && self.upper_km_h > self.lower_km_h) {
            return Err(bad(
                "upper_km_h",
                "a speed above lower_km_h",
                self.upper_km_h,
            ));
        }
        if !(self.tolerance_km_h.is_finite() && self.tolerance_km_h > 0.0) {
            return Err(bad(
                "tolerance_km_h",
                "a speed > 0, in km/h",
                self.tolerance_km_h,
            ));
        }
        if !self.reference_km_h.is_finite() {
            return Err(bad("reference_km_h", "a finite speed", self.reference_km_h));
        }
        Ok(())
    }
}

/// What one probe's run gave.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Speed when the front crossed the entry line \[km/h\] (`None`: it
    /// never did).
    pub entry_speed_km_h: Option<f64>,
    /// Speed when the rear crossed the exit line \[km/h\] (`None`: it never
    /// did).
    pub exit_speed_km_h: Option<f64>,
    /// Lowest speed between entry and exit (or the run's end) \[km/h\].
    pub min_speed_km_h: f64,
    /// The cones struck (indices into [`Layout::cones`]), ascending.
    pub cones_struck: Vec<usize>,
    /// Largest |a_y| between entry and exit \[m/s^2\].
    pub max_abs_ay: f64,
    /// Largest distance of the cg from the driver's path between entry and
    /// exit \[m\].
    pub max_path_error: f64,
    /// Why the probe failed, in words (`None` when it passed).
    pub reason: Option<String>,
}

impl Outcome {
    /// Whether the probe passed.
    pub fn pass(&self) -> bool {
        self.reason.is_none()
    }
}

/// The run of a probe at `speed_km_h`.
pub fn spec(
    setup: &TestSetup,
    layout: &Layout,
    cp: &CoursePath,
    f: &Footprint,
    speed_km_h: f64,
) -> RunSpec {
    let v = speed_km_h / 3.6;
    let distance = LEAD_IN + layout.length() + f.rear + 10.0;
    let pedals = match layout.course {
        Course::DoubleLaneChange => LongitudinalParams::hold(v),
        Course::ObstacleAvoidance => LongitudinalParams {
            release_x: Some(LEAD_IN - f.front),
            ..LongitudinalParams::hold(v)
        },
    };
    RunSpec {
        name: format!("{} at {speed_km_h:.2} km/h", layout.course.name()),
        duration: (distance / (0.8 * v)).min(120.0),
        speed: v,
        steer: SteerProfile::none(),
        pedals: Some(pedals),
        path: Some((Arc::new(cp.path.clone()), follower(setup))),
        interval: INTERVAL,
    }
}

/// The path follower's settings on the course: the vehicle's
/// feed-forward ([`TestSetup::follower_params`]) with the full
/// curvature-change compensation (`curvature_compensation = 1`): the
/// course's lane changes have continuous curvature, and the preview's own
/// anticipation on top of the feed-forward made the car cut into them
/// (0.24 m from the path at 30 km/h on ISO 3888-2 with the default 0.7,
/// 0.19 m with 1).
pub fn follower(setup: &TestSetup) -> PathFollowerParams {
    PathFollowerParams {
        curvature_compensation: 1.0,
        ..setup.follower_params()
    }
}

/// Judges a probe's trace.
pub fn evaluate(
    trace: &Trace,
    layout: &Layout,
    cp: &CoursePath,
    f: &Footprint,
    speed_km_h: f64,
) -> Outcome {
    let (x, y, psi, u, ay) = (
        col(trace, "x"),
        col(trace, "y"),
        col(trace, "psi"),
        col(trace, "u"),
        col(trace, "ay"),
    );
    let n = x
        .len()
        .min(y.len())
        .min(psi.len())
        .min(u.len())
        .min(ay.len());
    let xc: Vec<f64> = x[..n].iter().map(|v| v - cp.lead_in).collect();
    let passage = Passage::judge(layout, cp, f, &x[..n], &y[..n], &psi[..n]);
    let (entry, exit) = (passage.entry, passage.exit);
    let from = entry.unwrap_or(n);
    let to = exit.map_or(n, |e| e + 1);
    let window = from..to.max(from);
    let kmh = |i: usize| 3.6 * u[i];
    let min_speed_km_h = window.clone().map(kmh).fold(f64::INFINITY, f64::min);
    let max_abs_ay = window.clone().map(|i| ay[i].abs()).fold(0.0, f64::max);
    let max_path_error = passage.max_path_error;
    let cones_struck = passage.cones_struck.clone();
    let entry_speed_km_h = entry.map(kmh);
    let mut why = Vec::new();
    match entry_speed_km_h {
        None => why.push("the car never reached the entry line".to_string()),
        Some(e) if (e - speed_km_h).abs() > ENTRY_TOLERANCE_KM_H => why.push(format!(
            "the entry speed {e:.1} km/h is not within {ENTRY_TOLERANCE_KM_H} km/h of {speed_km_h:.1} km/h"
        )),
        _ => {}
    }
    if exit.is_none() && entry.is_some() {
        let last = n.saturating_sub(1);
        why.push(format!(
            "the car did not cross the exit line (at the end of the run: {:.1} m along the course, {:.1} km/h, heading {:.0} deg)",
            xc.get(last).copied().unwrap_or(0.0),
            3.6 * u.get(last).copied().unwrap_or(0.0),
            psi.get(last).copied().unwrap_or(0.0).to_degrees()
        ));
    }
    if !cones_struck.is_empty() {
        why.push(format!("{} cone(s) struck", cones_struck.len()));
    }
    for m in &passage.missed {
        why.push(format!(
            "the car missed lane {} (its cg up to {:.2} m outside the lane's sides)",
            m.section, m.outside
        ));
    }
    Outcome {
        entry_speed_km_h,
        exit_speed_km_h: exit.map(kmh),
        min_speed_km_h: if min_speed_km_h.is_finite() {
            min_speed_km_h
        } else {
            0.0
        },
        cones_struck,
        max_abs_ay,
        max_path_error,
        reason: (!why.is_empty()).then(|| why.join("; ")),
    }
}

/// A probe's outcome and its trace (kept for the figures).
#[derive(Debug, Clone)]
pub struct ProbeRun {
    /// The judgement.
    pub outcome: Outcome,
    /// The trace, if the run completed.
    pub trace: Option<Trace>,
}

/// Runs one probe.
pub fn probe(
    setup: &TestSetup,
    control: Control,
    layout: &Layout,
    cp: &CoursePath,
    f: &Footprint,
    speed_km_h: f64,
) -> ProbeRun {
    match setup.run(control, &spec(setup, layout, cp, f, speed_km_h)) {
        Ok(tr) => ProbeRun {
            outcome: evaluate(&tr, layout, cp, f, speed_km_h),
            trace: Some(tr),
        },
        Err(e) => ProbeRun {
            outcome: Outcome {
                entry_speed_km_h: None,
                exit_speed_km_h: None,
                min_speed_km_h: 0.0,
                cones_struck: Vec::new(),
                max_abs_ay: 0.0,
                max_path_error: 0.0,
                reason: Some(format!("the run failed: {e}")),
            },
            trace: None,
        },
    }
}

/// The speed search of one control variant.
pub fn search(
    setup: &TestSetup,
    control: Control,
    layout: &Layout,
    cp: &CoursePath,
    s: &Settings,
) -> Search<ProbeRun> {
    highest_passing(s.lower_km_h, s.upper_km_h, s.tolerance_km_h, |v| {
        let r = probe(setup, control, layout, cp, &s.footprint, v);
        (r.outcome.pass(), r)
    })
}

/// Runs the procedure with the default [`Settings`].
pub fn run(setup: &TestSetup, course: Course) -> Result<Report, SafetyError> {
    run_with(setup, course, &Settings::new(course, setup))
}

fn cone_json(c: &Cone) -> Value {
    json!({"index": c.index, "section": c.section, "side": c.side, "x_m": c.x, "y_m": c.y})
}

fn opt(v: Option<f64>) -> Value {
    v.map_or(Value::Null, Value::from)
}

/// Runs the procedure with `settings`.
pub fn run_with(
    setup: &TestSetup,
    course: Course,
    settings: &Settings,
) -> Result<Report, SafetyError> {
    settings.validate(course)?;
    let f = settings.footprint;
    let layout = Layout::new(course, f.width);
    let title = match course {
        Course::DoubleLaneChange => "ISO 3888-1 double lane change",
        Course::ObstacleAvoidance => "ISO 3888-2 obstacle avoidance (severe lane change)",
    };
    let speed_rule = match course {
        Course::DoubleLaneChange => "the speed hold holds the entry speed through the course",
        Course::ObstacleAvoidance => {
            "the throttle is released when the front reaches the entry line; the car coasts"
        }
    };
    let mut notes = vec![
        format!(
            "Lanes for a vehicle width b = {:.3} m (the body footprint: track + {} m; length {:.2} m = wheelbase + {} m front + {} m rear overhang, our choice). {}",
            f.width,
            footprint::WIDTH_OVER_TRACK,
            f.length(),
            footprint::FRONT_OVERHANG,
            footprint::REAR_OVERHANG,
            match course {
                Course::DoubleLaneChange =>
                    "Sections 15/30/25/25/15 m; widths 1.1 b + 0.25, 1.2 b + 0.25, 1.3 b + 0.25 m; lane 3's right side 3.5 m left of lane 1's centre line (Chrono's reading; not checked against the ISO text); lane 5's right side is lane 1's.",
                Course::ObstacleAvoidance =>
                    "Sections 12/13.5/11/12.5/12 m; widths 1.1 b + 0.25, b + 1, max(3, 1.3 b + 0.25) m (section 5: sources differ, our choice); lane 3's right side 1 m left of lane 1's left side; lane 5's right side is lane 1's.",
            }
        ),
        format!(
            "Cones (points) along both sides of sections 1, 3, 5, at most {} m apart; a cone is struck when it lies inside the body's rectangle at any 5 ms sample. The driver follows the lanes' centre lines joined by quintic lane changes stretched into the lanes as far as a car driven exactly on the path keeps {CLEARANCE} m from every cone. Each probe starts {LEAD_IN} m before the entry line at its speed; {speed_rule}.",
            layout::CONE_SPACING
        ),
        format!(
            "A probe passes when no cone is struck, the cg stays within each gated lane over its section (a car that does not turn passes beside lane 3's cones and strikes none), the rear crosses the exit line and the entry speed is within {ENTRY_TOLERANCE_KM_H} km/h. The highest passing entry speed: bisection on [{}, {}] km/h to {} km/h (it assumes that a car passing at a speed passes at every lower one; every probe is listed). The criterion, passing at {} km/h or faster, is ours: the standard sets no pass speed.",
            settings.lower_km_h,
            settings.upper_km_h,
            settings.tolerance_km_h,
            settings.reference_km_h
        ),
    ];
    let lanes_json: Vec<Value> = layout
        .lanes
        .iter()
        .map(|l| {
            json!({"section": l.section, "x_start_m": l.x_start, "x_end_m": l.x_end, "width_m": l.width,
                   "centre_m": l.centre, "left_m": l.left(), "right_m": l.right()})
        })
        .collect();
    let mut layout_md = String::from(
        "| section | from [m] | to [m] | width [m] | centre [m] | left side [m] | right side [m] |\n|---|---:|---:|---:|---:|---:|---:|\n",
    );
    for l in &layout.lanes {
        layout_md.push_str(&format!(
            "| {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} |\n",
            l.section,
            l.x_start,
            l.x_end,
            l.width,
            l.centre,
            l.left(),
            l.right()
        ));
    }
    let mut sections = vec![("Course layout".to_string(), layout_md)];
    let cp = match course_path(&layout, &f, LEAD_IN).map_err(|e| e.to_string()) {
        Ok(cp) => cp,
        Err(why) => {
            return Ok(Report {
                procedure: course.name().into(),
                title: title.into(),
                vehicle: setup.vehicle_label.clone(),
                notes,
                variants: setup
                    .controls
                    .iter()
                    .map(|&c| VariantReport::not_run(c, why.clone()))
                    .collect(),
                sections,
                figures: Vec::new(),
            });
        }
    };
    notes.push(format!(
        "The path: lane changes stretched {:.1} m and {:.1} m into the lanes around them; clearance of the ideal run {:.3} m; peak curvature {:.4} 1/m (at {} km/h a lateral acceleration of {:.2} m/s^2).",
        cp.extension[0],
        cp.extension[1],
        cp.clearance,
        cp.peak_curvature,
        settings.reference_km_h,
        cp.peak_curvature * (settings.reference_km_h / 3.6).powi(2)
    ));
    // One speed search per variant, the variants in parallel.
    let searches: Vec<Search<ProbeRun>> = if setup.threads > 1 && setup.controls.len() > 1 {
        std::thread::scope(|scope| {
            let handles: Vec<_> = setup
                .controls
                .iter()
                .map(|&c| {
                    let (layout, cp) = (&layout, &cp);
                    scope.spawn(move || search(setup, c, layout, cp, settings))
                })
                .collect();
            handles
                .into_iter()
                .zip(&setup.controls)
                .map(|(h, &c)| h.join().unwrap_or_else(|_| failed_search(c)))
                .collect()
        })
    } else {
        setup
            .controls
            .iter()
            .map(|&c| search(setup, c, &layout, &cp, settings))
            .collect()
    };
    let mut variants = Vec::new();
    let mut fig_pass = xy_figure(
        "path_passing",
        "Path at the highest passing entry speed",
        &layout,
        &cp,
    );
    let mut fig_fail = xy_figure(
        "path_failing",
        "Path at the lowest failing entry speed (struck cones marked)",
        &layout,
        &cp,
    );
    let mut fig_speed = along(
        "speed",
        "Speed at the highest passing entry speed",
        "speed [km/h]",
    );
    let mut fig_ay = along(
        "lateral_acceleration",
        "Lateral acceleration at the highest passing entry speed",
        "lateral acceleration [m/s^2]",
    );
    for (g, (&c, s)) in setup.controls.iter().zip(&searches).enumerate() {
        let mut probes_json = Vec::new();
        let mut md = String::from(
            "| # | speed [km/h] | entry [km/h] | exit [km/h] | min speed [km/h] | cones struck | which | max abs a_y [m/s^2] | max path error [m] | result |\n|---:|---:|---:|---:|---:|---:|---|---:|---:|---|\n",
        );
        for (k, p) in s.probes.iter().enumerate() {
            let o = &p.outcome.outcome;
            let which: Vec<Value> = o
                .cones_struck
                .iter()
                .map(|&i| cone_json(&layout.cones[i]))
                .collect();
            probes_json.push(json!({
                "speed_km_h": p.speed_km_h,
                "pass": p.pass,
                "entry_speed_km_h": opt(o.entry_speed_km_h),
                "exit_speed_km_h": opt(o.exit_speed_km_h),
                "min_speed_km_h": o.min_speed_km_h,
                "cones_struck": o.cones_struck.len(),
                "struck_cones": which,
                "max_abs_ay_m_s2": o.max_abs_ay,
                "max_path_error_m": o.max_path_error,
                "reason": o.reason,
            }));
            let f1 = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.1}"));
            md.push_str(&format!(
                "| {} | {:.2} | {} | {} | {:.1} | {} | {} | {:.2} | {:.3} | {} |\n",
                k + 1,
                p.speed_km_h,
                f1(o.entry_speed_km_h),
                f1(o.exit_speed_km_h),
                o.min_speed_km_h,
                o.cones_struck.len(),
                o.cones_struck
                    .iter()
                    .map(|i| i.to_string())
                    .collect::<Vec<_>>()
                    .join(" "),
                o.max_abs_ay,
                o.max_path_error,
                o.reason.clone().unwrap_or_else(|| "pass".into())
            ));
        }
        let find = |v: Option<f64>| v.and_then(|v| s.probes.iter().find(|p| p.speed_km_h == v));
        let best = find(s.highest_pass_km_h);
        let worst = find(s.lowest_fail_km_h);
        let mut measured = Map::new();
        measured.insert("course".into(), json!(course.name()));
        measured.insert("vehicle_width_m".into(), json!(f.width));
        measured.insert(
            "footprint".into(),
            json!({"width_m": f.width, "length_m": f.length(), "front_of_cg_m": f.front, "rear_of_cg_m": f.rear}),
        );
        measured.insert("lanes".into(), Value::Array(lanes_json.clone()));
        measured.insert(
            "cones".into(),
            Value::Array(layout.cones.iter().map(cone_json).collect()),
        );
        measured.insert(
            "path".into(),
            json!({"extension_m": cp.extension, "ideal_clearance_m": cp.clearance,
                   "required_clearance_m": CLEARANCE, "peak_curvature_1_m": cp.peak_curvature,
                   "lead_in_m": LEAD_IN}),
        );
        measured.insert("speed_rule".into(), json!(speed_rule));
        measured.insert(
            "search".into(),
            json!({"lower_km_h": settings.lower_km_h, "upper_km_h": settings.upper_km_h,
                   "tolerance_km_h": settings.tolerance_km_h}),
        );
        measured.insert("probes".into(), Value::Array(probes_json));
        measured.insert(
            "highest_passing_entry_speed_km_h".into(),
            opt(s.highest_pass_km_h),
        );
        measured.insert(
            "lowest_failing_entry_speed_km_h".into(),
            opt(s.lowest_fail_km_h),
        );
        measured.insert(
            "cones_struck_at_lowest_failing".into(),
            worst.map_or(json!([]), |p| {
                Value::Array(
                    p.outcome
                        .outcome
                        .cones_struck
                        .iter()
                        .map(|&i| cone_json(&layout.cones[i]))
                        .collect(),
                )
            }),
        );
        measured.insert(
            "reference_speed_km_h".into(),
            json!(settings.reference_km_h),
        );
        let value = s.highest_pass_km_h.unwrap_or(0.0);
        let criteria = vec![Criterion::new(
            "highest_passing_entry_speed",
            value,
            Compare::AtLeast,
            settings.reference_km_h,
            "km/h",
        )];
        let mut v = VariantReport::new(c, measured, criteria);
        if s.highest_pass_km_h.is_none() {
            md.push_str(&format!(
                "\nNo speed passed: even {} km/h failed ({}); the criterion's value is then 0.\n",
                settings.lower_km_h,
                worst
                    .and_then(|p| p.outcome.outcome.reason.clone())
                    .unwrap_or_default()
            ));
        }
        if s.lowest_fail_km_h.is_none() {
            md.push_str(&format!(
                "\nEvery speed passed, up to the search's upper end {} km/h.\n",
                settings.upper_km_h
            ));
        }
        sections.push((format!("Probes: {}", c.label()), md));
        if let Some(tr) = best.and_then(|p| p.outcome.trace.as_ref()) {
            let xc: Vec<f64> = col(tr, "x").iter().map(|v| v - LEAD_IN).collect();
            let label = format!(
                "{} {:.1} km/h",
                c.label(),
                best.map_or(0.0, |p| p.speed_km_h)
            );
            fig_pass
                .series
                .push(line(&label, xc.clone(), col(tr, "y"), g, layout.length()));
            fig_speed.series.push(line(
                &label,
                xc.clone(),
                col(tr, "u").iter().map(|v| 3.6 * v).collect(),
                g,
                layout.length(),
            ));
            fig_ay
                .series
                .push(line(&label, xc, col(tr, "ay"), g, layout.length()));
        }
        if let Some(p) = worst {
            if let Some(tr) = p.outcome.trace.as_ref() {
                let xc: Vec<f64> = col(tr, "x").iter().map(|v| v - LEAD_IN).collect();
                fig_fail.series.push(line(
                    &format!("{} {:.1} km/h", c.label(), p.speed_km_h),
                    xc,
                    col(tr, "y"),
                    g,
                    layout.length(),
                ));
            }
            let hit = &p.outcome.outcome.cones_struck;
            if !hit.is_empty() {
                fig_fail.series.push(Series {
                    label: format!("struck cones, {}", c.label()),
                    x: hit.iter().map(|&i| layout.cones[i].x).collect(),
                    y: hit.iter().map(|&i| layout.cones[i].y).collect(),
                    points: true,
                    group: Some(g),
                });
            }
        }
        if v.could_not_run.is_none() && s.probes.is_empty() {
            v = VariantReport::not_run(c, "no probe ran");
        }
        variants.push(v);
    }
    let marks = [
        (0.0, "entry line"),
        (layout.lanes[1].x_start, "lane 3"),
        (layout.length(), "exit line"),
    ];
    for fig in [&mut fig_speed, &mut fig_ay] {
        for (x, label) in marks {
            fig.markers.push(Marker {
                group: setup.controls.len(),
                label: label.into(),
                x,
                y: x,
            });
        }
    }
    Ok(Report {
        procedure: course.name().into(),
        title: title.into(),
        vehicle: setup.vehicle_label.clone(),
        notes,
        variants,
        sections,
        figures: vec![fig_pass, fig_fail, fig_speed, fig_ay],
    })
}

fn failed_search(c: Control) -> Search<ProbeRun> {
    Search {
        probes: vec![Probe {
            speed_km_h: 0.0,
            pass: false,
            outcome: ProbeRun {
                outcome: Outcome {
                    entry_speed_km_h: None,
                    exit_speed_km_h: None,
                    min_speed_km_h: 0.0,
                    cones_struck: Vec::new(),
                    max_abs_ay: 0.0,
                    max_path_error: 0.0,
                    reason: Some(format!(
                        "the speed search of {} stopped unexpectedly",
                        c.label()
                    )),
                },
                trace: None,
            },
        }],
        highest_pass_km_h: None,
        lowest_fail_km_h: None,
    }
}

/// A curve against the distance along the course, clipped to 20 m before
/// the entry and after the exit line.
fn line(label: &str, x: Vec<f64>, y: Vec<f64>, group: usize, length: f64) -> Series {
    let (x, y): (Vec<f64>, Vec<f64>) = x
        .into_iter()
        .zip(y)
        .filter(|(x, _)| *x >= -20.0 && *x <= length + 20.0)
        .unzip();
    Series {
        label: label.into(),
        x,
        y,
        points: false,
        group: Some(group),
    }
}

fn xy_figure(file: &str, title: &str, layout: &Layout, cp: &CoursePath) -> Figure {
    let n = 400;
    let (px, py): (Vec<f64>, Vec<f64>) = (0..=n)
        .map(|k| {
            let (x, y, _) = cp.path.at(cp.path.length() * k as f64 / n as f64);
            (x - LEAD_IN, y)
        })
        .filter(|(x, _)| *x >= -20.0 && *x <= layout.length() + 20.0)
        .unzip();
    Figure {
        file: file.into(),
        title: title.into(),
        x_label: "distance along the course x [m]".into(),
        y_label: "lateral position y [m]".into(),
        series: vec![
            Series {
                label: "cones".into(),
                x: layout.cones.iter().map(|c| c.x).collect(),
                y: layout.cones.iter().map(|c| c.y).collect(),
                points: true,
                group: None,
            },
            Series {
                label: "limit: the driver's path".into(),
                x: px,
                y: py,
                points: false,
                group: None,
            },
        ],
        markers: Vec::new(),
    }
}

fn along(file: &str, title: &str, y: &str) -> Figure {
    Figure {
        file: file.into(),
        title: title.into(),
        x_label: "distance along the course x [m]".into(),
        y_label: y.into(),
        series: Vec::new(),
        markers: Vec::new(),
    }
}
