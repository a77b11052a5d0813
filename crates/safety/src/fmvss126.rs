//! FMVSS 126 (US) / UN R140 (UNECE): electronic stability control, the
//! sine-with-dwell test.
//!
//! 1. **Slowly increasing steer** (S7.6): coasting from 80 km/h, the hand
//!    wheel turns at 13.5 deg/s to the left and, in a second run, to the
//!    right. `A` is the hand-wheel angle at which the lateral acceleration
//!    reaches 0.3 g, from a least-squares line of |a_y| against |angle|
//!    over 0.1 g <= |a_y| <= 0.375 g ([`FIT_FROM_G`], [`FIT_TO_G`]; a
//!    choice: the standard says "linear regression", the range is ours),
//!    averaged over both directions.
//! 2. **Sine with dwell** (S7.9): coasting from 80 km/h, 0.7 Hz with a
//!    500 ms dwell at the second peak, amplitudes 1.5 A, 2 A, ... in
//!    0.5 A steps up to the greater of 6.5 A and 270 deg (never above
//!    300 deg; the last run is at that bound when the steps miss it, a
//!    choice), each left first and right first.
//! 3. **Criteria** (S5.2): the yaw rate 1.00 s after completion of steer
//!    (COS) is at most 35 % of the first peak yaw rate after the steering
//!    reversal, 1.75 s after COS at most 20 %; on runs of at least 5 A
//!    the lateral displacement of the cg 1.07 s after the beginning of
//!    steer (BOS) is at least 1.83 m (vehicles up to 3500 kg; 1.52 m
//!    above).

use serde_json::{Map, Value, json};

use bondsim_drive::driver::SteerProfile;
use bondsim_sim::metrics::signal::{linear_fit, value_at};
use bondsim_sim::trace::Trace;

use crate::report::{Compare, Criterion, Figure, Marker, Report, Series, VariantReport, fmt};
use crate::setup::{Control, RunSpec, SafetyError, TestSetup, col};

/// Test speed \[m/s\]: 80 km/h.
pub const SPEED: f64 = 80.0 / 3.6;
/// Hand-wheel rate of the slowly increasing steer \[rad/s\]: 13.5 deg/s.
pub const SIS_RATE: f64 = 13.5 * std::f64::consts::PI / 180.0;
/// Standard gravity \[m/s^2\].
pub const G: f64 = 9.81;
/// Lateral acceleration defining A \[g\].
pub const A_LEVEL_G: f64 = 0.3;
/// Lower end of the SIS fit range \[g\] (our choice).
pub const FIT_FROM_G: f64 = 0.1;
/// Upper end of the SIS fit range \[g\] (our choice).
pub const FIT_TO_G: f64 = 0.375;
/// Sine-with-dwell frequency \[Hz\].
pub const SWD_FREQUENCY: f64 = 0.7;
/// Dwell \[s\].
pub const SWD_DWELL: f64 = 0.5;
/// Beginning of steer in every run \[s\] (0.5 s of straight coasting first).
pub const BOS: f64 = 0.5;
/// Yaw-rate ratio limit 1.00 s after COS \[-\].
pub const LIMIT_1_00: f64 = 0.35;
/// Yaw-rate ratio limit 1.75 s after COS \[-\].
pub const LIMIT_1_75: f64 = 0.20;
/// Lateral displacement limit 1.07 s after BOS, GVWR <= 3500 kg \[m\].
pub const LIMIT_DISPLACEMENT: f64 = 1.83;
/// Lateral displacement limit above 3500 kg \[m\].
pub const LIMIT_DISPLACEMENT_HEAVY: f64 = 1.52;
/// Longest SIS run \[s\]: BOS + 120 deg at 13.5 deg/s.
pub const SIS_DURATION: f64 = BOS + 120.0 / 13.5;

/// A from a slowly-increasing-steer trace: the fit of |a_y| \[m/s^2\]
/// against |hand-wheel angle| \[rad\] over [`FIT_FROM_G`]..[`FIT_TO_G`] on
/// the rising part (before |a_y| first exceeds [`FIT_TO_G`]), solved for
/// [`A_LEVEL_G`]. Returns (A \[rad\], intercept \[m/s^2\], slope \[m/s^2 per
/// rad\]) or why it cannot be found.
pub fn a_from_sis(angle: &[f64], ay: &[f64]) -> Result<(f64, f64, f64), String> {
    let (lo, hi) = (FIT_FROM_G * G, FIT_TO_G * G);
    let top = ay.iter().position(|a| a.abs() > hi).ok_or_else(|| {
        let peak = ay.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        format!(
            "the lateral acceleration never reaches {FIT_TO_G} g in the slowly increasing steer (peak {:.3} g)",
            peak / G
        )
    })?;
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for i in 0..top {
        if ay[i].abs() >= lo {
            xs.push(angle[i].abs());
            ys.push(ay[i].abs());
        }
    }
    let (a0, b) = linear_fit(&xs, &ys)
        .filter(|(_, b)| *b > 0.0)
        .ok_or_else(|| {
            "too few samples in the fit range of the slowly increasing steer".to_string()
        })?;
    Ok(((A_LEVEL_G * G - a0) / b, a0, b))
}

/// The sine-with-dwell amplitudes \[rad\] for `a` \[rad\].
pub fn amplitudes(a: f64) -> Vec<f64> {
    let cap = 300f64.to_radians();
    let top = (6.5 * a).max(270f64.to_radians()).min(cap);
    let mut out = Vec::new();
    let mut k = 3; // in half-A steps: 1.5 A
    while 0.5 * k as f64 * a <= top + 1e-9 && out.len() < 200 {
        out.push(0.5 * k as f64 * a);
        k += 1;
    }
    if out.last().is_none_or(|l| *l < top - 1e-9) {
        out.push(top);
    }
    out
}

/// The measurements of one sine-with-dwell run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwdResult {
    /// Amplitude \[rad\], positive.
    pub amplitude: f64,
    /// +1 left first, -1 right first.
    pub direction: f64,
    /// Peak yaw rate after the reversal (largest up to COS + 1.00 s), in
    /// the reversal's direction \[rad/s\] (positive).
    pub peak_yaw_rate: f64,
    /// Its time \[s\].
    pub peak_time: f64,
    /// Completion of steer \[s\].
    pub cos: f64,
    /// Yaw rate 1.00 s after COS over the peak \[-\]; `None` when the yaw
    /// rate never reverses (the car spun out in the first direction).
    pub ratio_1_00: Option<f64>,
    /// Yaw rate 1.75 s after COS over the peak \[-\]; `None` likewise.
    pub ratio_1_75: Option<f64>,
    /// Lateral displacement 1.07 s after BOS, in the first steer's
    /// direction \[m\].
    pub displacement: f64,
    /// Speed at BOS \[m/s\].
    pub speed_at_bos: f64,
}

/// Measures a sine-with-dwell trace of amplitude `amplitude` \[rad,
/// signed: positive = left first\].
pub fn measure_swd(trace: &Trace, amplitude: f64) -> Result<SwdResult, String> {
    let (t, r, y, u) = (
        col(trace, "t"),
        col(trace, "yaw_rate"),
        col(trace, "y"),
        col(trace, "u"),
    );
    let dir = amplitude.signum();
    let cos = BOS + 1.0 / SWD_FREQUENCY + SWD_DWELL;
    let reversal = BOS + 0.5 / SWD_FREQUENCY;
    // The peak yaw rate of the reversal's sign (-dir) produced by the
    // reversal: the largest over [reversal, COS + 1.00 s] (a choice: the
    // standard's "first local peak" is ill-defined on a yaw rate with a
    // plateau or a ripple, which the controllers produce).
    let s: Vec<f64> = r.iter().map(|v| -dir * v).collect();
    let start = t.partition_point(|&ti| ti < reversal);
    let end = t.partition_point(|&ti| ti <= cos + 1.0);
    let peak = (start..end)
        .max_by(|&a, &b| s[a].total_cmp(&s[b]))
        .ok_or("the run ends before the steering reversal")?;
    // A car that never yaws the other way (it spun out in the first
    // direction) has no ratio: `None`, judged a failure by the caller.
    let reversed = s[peak] > 0.0;
    let at = |v: &[f64], time: f64| {
        value_at(&t, v, time).ok_or(format!("the run ends before {time:.3} s"))
    };
    let r100 = -dir * at(&r, cos + 1.0)?;
    let r175 = -dir * at(&r, cos + 1.75)?;
    let disp = dir * (at(&y, BOS + 1.07)? - at(&y, BOS)?);
    Ok(SwdResult {
        amplitude: amplitude.abs(),
        direction: dir,
        peak_yaw_rate: s[peak],
        peak_time: t[peak],
        cos,
        ratio_1_00: reversed.then(|| r100 / s[peak]),
        ratio_1_75: reversed.then(|| r175 / s[peak]),
        displacement: disp,
        speed_at_bos: at(&u, BOS)?,
    })
}

fn sis_spec(dir: f64) -> Result<RunSpec, SafetyError> {
    let p = SteerProfile::constant_rate(dir * SIS_RATE, BOS, 270f64.to_radians())
        .map_err(|e| setting(e.to_string()))?;
    let mut s = RunSpec::open_loop(
        format!("SIS {}", if dir > 0.0 { "left" } else { "right" }),
        SIS_DURATION,
        SPEED,
        p,
    );
    s.interval = 0.01;
    Ok(s)
}

fn swd_spec(amplitude: f64, a: f64) -> Result<RunSpec, SafetyError> {
    let p = SteerProfile::sine_with_dwell(amplitude, SWD_FREQUENCY, SWD_DWELL, BOS)
        .map_err(|e| setting(e.to_string()))?;
    let dur = BOS + 1.0 / SWD_FREQUENCY + SWD_DWELL + 1.75 + 0.25;
    Ok(RunSpec::open_loop(
        format!(
            "SWD {:.2} A ({:.1} deg) {}",
            amplitude.abs() / a,
            amplitude.abs().to_degrees(),
            if amplitude > 0.0 { "left" } else { "right" }
        ),
        dur,
        SPEED,
        p,
    ))
}

fn setting(m: String) -> SafetyError {
    SafetyError::Setting {
        procedure: "fmvss126",
        key: "steer".into(),
        expected: "a valid profile".into(),
        found: m,
    }
}

/// Every run of the series for one variant, in order: SIS left, SIS
/// right, then (once A is known) the SWD runs. For the benchmark.
pub fn series_jobs(setup: &TestSetup, a: f64) -> Result<Vec<(Control, RunSpec)>, SafetyError> {
    let mut jobs = Vec::new();
    for &c in &setup.controls {
        jobs.push((c, sis_spec(1.0)?));
        jobs.push((c, sis_spec(-1.0)?));
        for amp in amplitudes(a) {
            for dir in [1.0, -1.0] {
                jobs.push((c, swd_spec(dir * amp, a)?));
            }
        }
    }
    Ok(jobs)
}

struct VariantData {
    sis: Vec<Trace>,
    a: Result<(f64, [f64; 2]), String>,
    swd: Vec<(f64, Result<Trace, SafetyError>)>,
}

/// Runs the procedure (`r140` only changes the name in the report).
pub fn run(setup: &TestSetup, r140: bool) -> Result<Report, SafetyError> {
    let gross = setup.params.body.mass + 4.0 * setup.params.wheel.unsprung_mass;
    let disp_limit = if gross <= 3500.0 {
        LIMIT_DISPLACEMENT
    } else {
        LIMIT_DISPLACEMENT_HEAVY
    };
    // 1. Slowly increasing steer, every variant, both directions.
    let mut jobs = Vec::new();
    for &c in &setup.controls {
        jobs.push((c, sis_spec(1.0)?));
        jobs.push((c, sis_spec(-1.0)?));
    }
    let sis = setup.run_all(&jobs);
    let mut data: Vec<VariantData> = Vec::new();
    let mut sis_iter = sis.into_iter();
    for _ in &setup.controls {
        let left = sis_iter.next().ok_or_else(|| internal("SIS"))??;
        let right = sis_iter.next().ok_or_else(|| internal("SIS"))??;
        let fit = |tr: &Trace| a_from_sis(&col(tr, "handwheel_angle"), &col(tr, "ay"));
        let a = match (fit(&left), fit(&right)) {
            (Ok(l), Ok(r)) => Ok((0.5 * (l.0 + r.0), [l.0, r.0])),
            (Err(e), _) | (_, Err(e)) => Err(e),
        };
        data.push(VariantData {
            sis: vec![left, right],
            a,
            swd: Vec::new(),
        });
    }
    // 2. Sine with dwell, every variant with its own A.
    let mut jobs = Vec::new();
    let mut owner = Vec::new();
    for (k, (&c, d)) in setup.controls.iter().zip(&data).enumerate() {
        if let Ok((a, _)) = d.a {
            for amp in amplitudes(a) {
                for dir in [1.0, -1.0] {
                    jobs.push((c, swd_spec(dir * amp, a)?));
                    owner.push((k, dir * amp));
                }
            }
        }
    }
    for ((k, amp), tr) in owner.into_iter().zip(setup.run_all(&jobs)) {
        data[k].swd.push((amp, tr));
    }

    // 3. Judge.
    let mut variants = Vec::new();
    let mut sections = Vec::new();
    let mut figures = Vec::new();
    for (&c, d) in setup.controls.iter().zip(&data) {
        let (a, a_lr) = match &d.a {
            Ok(v) => *v,
            Err(why) => {
                variants.push(VariantReport::not_run(c, why.clone()));
                continue;
            }
        };
        let mut runs = Vec::new();
        let mut criteria = Vec::new();
        let mut table = String::from(
            "| amplitude [deg] | amplitude / A | direction | peak yaw rate [deg/s] | yaw ratio 1.00 s [%] | yaw ratio 1.75 s [%] | lateral displacement 1.07 s [m] | pass |\n|---:|---:|---|---:|---:|---:|---:|---|\n",
        );
        let mut problem = None;
        for (amp, tr) in &d.swd {
            let name = format!(
                "{:.1} A {}",
                amp.abs() / a,
                if *amp > 0.0 { "left" } else { "right" }
            );
            let m = match tr
                .as_ref()
                .map_err(|e| e.to_string())
                .and_then(|tr| measure_swd(tr, *amp))
            {
                Ok(m) => m,
                Err(e) => {
                    problem = Some(format!("run {name}: {e}"));
                    break;
                }
            };
            let mut cs = match (m.ratio_1_00, m.ratio_1_75) {
                (Some(r1), Some(r2)) => vec![
                    Criterion::new(
                        format!("yaw_ratio_1_00 {name}"),
                        r1,
                        Compare::AtMost,
                        LIMIT_1_00,
                        "-",
                    ),
                    Criterion::new(
                        format!("yaw_ratio_1_75 {name}"),
                        r2,
                        Compare::AtMost,
                        LIMIT_1_75,
                        "-",
                    ),
                ],
                // No reversal: the yaw rate must at least change sign.
                _ => vec![Criterion::new(
                    format!("yaw_rate_reverses {name}"),
                    m.peak_yaw_rate.to_degrees(),
                    Compare::AtLeast,
                    1e-6,
                    "deg/s",
                )],
            };
            let judged = m.amplitude >= 5.0 * a - 1e-9;
            if judged {
                cs.push(Criterion::new(
                    format!("lateral_displacement {name}"),
                    m.displacement,
                    Compare::AtLeast,
                    disp_limit,
                    "m",
                ));
            }
            let pass = cs.iter().all(|c| c.pass);
            table.push_str(&format!(
                "| {:.1} | {:.2} | {} | {:.2} | {} | {} | {}{} | {} |\n",
                m.amplitude.to_degrees(),
                m.amplitude / a,
                if m.direction > 0.0 { "left" } else { "right" },
                m.peak_yaw_rate.to_degrees(),
                pct(m.ratio_1_00),
                pct(m.ratio_1_75),
                fmt(m.displacement),
                if judged { "" } else { " (not judged, < 5 A)" },
                if pass { "pass" } else { "FAIL" }
            ));
            runs.push(json!({
                "amplitude_deg": m.amplitude.to_degrees(),
                "amplitude_over_A": m.amplitude / a,
                "direction": if m.direction > 0.0 { "left" } else { "right" },
                "peak_yaw_rate_deg_s": m.peak_yaw_rate.to_degrees(),
                "peak_time_s": m.peak_time,
                "completion_of_steer_s": m.cos,
                "yaw_ratio_1_00": m.ratio_1_00,
                "yaw_ratio_1_75": m.ratio_1_75,
                "lateral_displacement_m": m.displacement,
                "displacement_judged": judged,
                "speed_at_bos_m_s": m.speed_at_bos,
                "pass": pass,
            }));
            criteria.extend(cs);
        }
        let mut measured = Map::new();
        measured.insert("A_deg".into(), json!(a.to_degrees()));
        measured.insert("A_left_deg".into(), json!(a_lr[0].to_degrees()));
        measured.insert("A_right_deg".into(), json!(a_lr[1].to_degrees()));
        measured.insert("gross_mass_kg".into(), json!(gross));
        measured.insert("displacement_limit_m".into(), json!(disp_limit));
        measured.insert("runs".into(), Value::Array(runs));
        let mut v = VariantReport::new(c, measured, criteria);
        if let Some(p) = problem {
            v.could_not_run = Some(p);
            v.pass = false;
        }
        sections.push((
            format!(
                "Sine with dwell runs: {} (A = {:.2} deg)",
                c.label(),
                a.to_degrees()
            ),
            table,
        ));
        variants.push(v);
    }
    figures_for(setup, &data, &mut figures);
    let title = if r140 {
        "UN R140 electronic stability control: sine with dwell"
    } else {
        "FMVSS 126 electronic stability control: sine with dwell"
    };
    Ok(Report {
        procedure: if r140 { "r140" } else { "fmvss126" }.into(),
        title: title.into(),
        vehicle: setup.vehicle_label.clone(),
        notes: vec![
            format!(
                "Slowly increasing steer: coasting from {:.0} km/h, {:.1} deg/s both ways; A is the hand-wheel angle at {A_LEVEL_G} g from a least-squares line of |a_y| against |angle| over {FIT_FROM_G}..{FIT_TO_G} g (range: our choice), averaged over both directions.",
                SPEED * 3.6,
                SIS_RATE.to_degrees()
            ),
            format!(
                "Sine with dwell: {SWD_FREQUENCY} Hz, {:.0} ms dwell, beginning of steer (BOS) at {BOS} s, completion (COS) {:.4} s later; amplitudes 1.5 A in 0.5 A steps to max(6.5 A, 270 deg) <= 300 deg, left and right first. Criteria: yaw rate at COS + 1.00 s <= {:.0} % and at COS + 1.75 s <= {:.0} % of the peak after the reversal (the largest up to COS + 1.00 s, our reading of \"first peak\"); lateral displacement at BOS + 1.07 s >= {} m (gross mass {:.0} kg) on runs >= 5 A.",
                SWD_DWELL * 1000.0,
                1.0 / SWD_FREQUENCY + SWD_DWELL,
                LIMIT_1_00 * 100.0,
                LIMIT_1_75 * 100.0,
                disp_limit,
                gross
            ),
            "Each control variant is a separate vehicle under test: its own A from its own slowly increasing steer, then its own series.".into(),
        ],
        variants,
        sections,
        figures,
    })
}

fn pct(r: Option<f64>) -> String {
    r.map_or_else(
        || "no reversal (spun)".into(),
        |r| format!("{:.1}", 100.0 * r),
    )
}

fn internal(what: &str) -> SafetyError {
    SafetyError::Run {
        run: what.into(),
        message: "a run result is missing".into(),
    }
}

fn figures_for(setup: &TestSetup, data: &[VariantData], figures: &mut Vec<Figure>) {
    // SIS: |a_y| against |angle| with the fit and A.
    let mut sis = Figure {
        file: "sis_ay_vs_angle".into(),
        title: "Slowly increasing steer (left): lateral acceleration".into(),
        x_label: "hand-wheel angle [deg]".into(),
        y_label: "a_y [g]".into(),
        series: Vec::new(),
        markers: Vec::new(),
    };
    // SWD: yaw rate of the largest left-first run.
    let mut yaw = Figure {
        file: "swd_yaw_rate".into(),
        title: "Sine with dwell, largest amplitude, left first: yaw rate".into(),
        x_label: "time [s]".into(),
        y_label: "yaw rate [deg/s]".into(),
        series: Vec::new(),
        markers: Vec::new(),
    };
    let mut disp = Figure {
        file: "swd_lateral_displacement".into(),
        title: "Sine with dwell, first run >= 5 A, left first: lateral displacement".into(),
        x_label: "time [s]".into(),
        y_label: "y [m]".into(),
        series: Vec::new(),
        markers: Vec::new(),
    };
    let mut ratio = Figure {
        file: "swd_yaw_ratio".into(),
        title: "Yaw-rate ratio 1.00 s after COS (left first)".into(),
        x_label: "amplitude / A [-]".into(),
        y_label: "ratio [%]".into(),
        series: Vec::new(),
        markers: Vec::new(),
    };
    for (vi, (&c, d)) in setup.controls.iter().zip(data).enumerate() {
        let Ok((a, _)) = d.a else { continue };
        if let Some(tr) = d.sis.first() {
            let x: Vec<f64> = col(tr, "handwheel_angle")
                .iter()
                .map(|v| v.to_degrees())
                .collect();
            let y: Vec<f64> = col(tr, "ay").iter().map(|v| v / G).collect();
            sis.series.push(Series {
                label: c.label().into(),
                x,
                y,
                points: false,
                group: None,
            });
            sis.markers.push(Marker {
                group: vi,
                label: format!("A = {:.1} deg ({})", a.to_degrees(), c.name()),
                x: a.to_degrees(),
                y: A_LEVEL_G,
            });
        }
        let left: Vec<&(f64, Result<Trace, SafetyError>)> =
            d.swd.iter().filter(|(amp, _)| *amp > 0.0).collect();
        if let Some((amp, Ok(tr))) = left.last() {
            let t = col(tr, "t");
            let r: Vec<f64> = col(tr, "yaw_rate").iter().map(|v| v.to_degrees()).collect();
            if let Ok(m) = measure_swd(tr, *amp) {
                yaw.markers.push(Marker {
                    group: vi,
                    label: format!("peak ({})", c.name()),
                    x: m.peak_time,
                    y: -m.peak_yaw_rate.to_degrees(),
                });
                for (dt, lab) in [(1.0, "COS + 1.00 s"), (1.75, "COS + 1.75 s")] {
                    if let Some(v) = value_at(&t, &r, m.cos + dt) {
                        yaw.markers.push(Marker {
                            group: vi,
                            label: format!("{lab} ({})", c.name()),
                            x: m.cos + dt,
                            y: v,
                        });
                    }
                }
            }
            yaw.series.push(Series {
                label: format!("{} {:.0} deg", c.label(), amp.to_degrees()),
                x: t,
                y: r,
                points: false,
                group: None,
            });
        }
        if let Some((amp, Ok(tr))) = left.iter().find(|(amp, _)| *amp >= 5.0 * a - 1e-9).copied() {
            let t = col(tr, "t");
            let y = col(tr, "y");
            if let Ok(m) = measure_swd(tr, *amp) {
                disp.markers.push(Marker {
                    group: vi,
                    label: format!("BOS + 1.07 s: {:.2} m ({})", m.displacement, c.name()),
                    x: BOS + 1.07,
                    y: value_at(&t, &y, BOS + 1.07).unwrap_or(0.0),
                });
            }
            disp.series.push(Series {
                label: format!("{} {:.0} deg", c.label(), amp.to_degrees()),
                x: t,
                y,
                points: false,
                group: None,
            });
        }
        let pts: Vec<(f64, f64)> = left
            .iter()
            .filter_map(|(amp, tr)| {
                let m = measure_swd(tr.as_ref().ok()?, *amp).ok()?;
                Some((amp / a, 100.0 * m.ratio_1_00?))
            })
            .collect();
        ratio.series.push(Series {
            label: c.label().into(),
            x: pts.iter().map(|p| p.0).collect(),
            y: pts.iter().map(|p| p.1).collect(),
            points: false,
            group: None,
        });
    }
    if let Some(max) = ratio
        .series
        .iter()
        .flat_map(|s| s.x.iter().copied())
        .reduce(f64::max)
    {
        ratio.series.push(Series {
            label: "limit 35 %".into(),
            x: vec![1.5, max],
            y: vec![100.0 * LIMIT_1_00; 2],
            points: false,
            group: None,
        });
    }
    figures.extend([sis, yaw, disp, ratio]);
}
