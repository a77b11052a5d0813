//! ISO 7401 lateral transient response: step steer and frequency response
//! (continuous sine), at constant speed.
//!
//! Speed [`SPEED`] = 80 km/h held by the speed hold (the usual test speed;
//! not confirmed from the standard's text). **Step:** the hand wheel turns
//! to the angle that gives [`STEP_AY`] = 4 m/s^2 in the steady state of the
//! linear bicycle model (the usual level; not confirmed) in
//! [`STEP_TRANSITION`] s (raised cosine, peak rate above 200 deg/s), held
//! [`STEP_HOLD`] s. Times are measured from the instant the steering angle
//! reaches 50 % of its final value: yaw-rate response time (first reach of
//! 90 % of the steady state, the mean over the last second), peak response
//! time, overshoot, lateral-acceleration response time. **Frequency
//! response** by ISO 7401's random input: a seeded random steer
//! ([`crate::spectral::RandomSteer`]: flat from [`RANDOM_BAND`].0 to .1 Hz,
//! RMS [`RANDOM_RMS`] of the step's angle) for [`RANDOM_RECORD`] s after
//! [`RANDOM_SETTLE`] s; gain, phase and coherence of the yaw rate against
//! the steering-wheel angle by the Welch-averaged H1 estimate
//! ([`crate::spectral::h1`], Hann window, [`SEGMENT`] s segments half
//! overlapping) at every 0.1 Hz from [`REPORT_BAND`].0 to .1 Hz, beside
//! the linear bicycle model's. As a cross-check, continuous sines at
//! [`FREQUENCIES`] with the amplitude of half the step's, gain and phase
//! from least-squares sine fits over the last [`FIT_PERIODS`] periods.
//! ISO 7401 sets
//! no limits: the criteria "yaw-rate overshoot <= [`MAX_OVERSHOOT`]" and
//! "yaw-rate response time <= [`MAX_RESPONSE_TIME`] s" are ours (a
//! well-damped, prompt yaw response).

use serde_json::{Map, Value, json};

use bondsim_drive::driver::SteerProfile;
use bondsim_drive::speed::LongitudinalParams;
use bondsim_sim::metrics::signal::{first_crossing, step_response};
use bondsim_sim::trace::Trace;

use crate::bicycle::Bicycle;
use crate::report::{Compare, Criterion, Figure, Marker, Report, Series, VariantReport, fmt};
use crate::setup::{RunSpec, SafetyError, TestSetup, col};
use crate::spectral::{Estimate, RandomSteer, h1};

/// Test speed \[m/s\].
pub const SPEED: f64 = 80.0 / 3.6;
/// Largest departure of the step run's speed from [`SPEED`] after the
/// step starts, as a share of it \[-\]: 2 %, as for ISO 4138's points
/// here (ISO 7401's own tolerance is not confirmed). A run beyond it is
/// not a constant-speed test and is reported as not run.
pub const MAX_SPEED_DEVIATION: f64 = 0.02;
/// Steady-state lateral acceleration of the step \[m/s^2\].
pub const STEP_AY: f64 = 4.0;
/// Step transition \[s\].
pub const STEP_TRANSITION: f64 = 0.15;
/// Step start \[s\].
pub const STEP_START: f64 = 1.0;
/// Time held after the step \[s\].
pub const STEP_HOLD: f64 = 5.0;
/// Frequencies of the continuous sines \[Hz\].
pub const FREQUENCIES: [f64; 8] = [0.2, 0.3, 0.5, 0.7, 1.0, 1.3, 1.6, 2.0];
/// Periods fitted per sine.
pub const FIT_PERIODS: f64 = 3.0;
/// Seed of the random steer's phases (a fixed seed: the same input, and
/// so the same report, on every run).
pub const RANDOM_SEED: u64 = 7401;
/// RMS of the random steer as a share of the step's angle \[-\]: about 1
/// m/s^2 RMS lateral acceleration on Table 1 (peaks near 3 m/s^2), the
/// linear range.
pub const RANDOM_RMS: f64 = 0.25;
/// Band of the random steer's components \[Hz\] (ISO 7401: content up to
/// at least 2 Hz).
pub const RANDOM_BAND: (f64, f64) = (0.05, 3.0);
/// Settling time before the record: the fade-in (2 s) and the transient
/// \[s\].
pub const RANDOM_SETTLE: f64 = 5.0;
/// Length of the record analysed \[s\]: 23 half-overlapping segments.
pub const RANDOM_RECORD: f64 = 120.0;
/// Segment length of the Welch average \[s\]: the frequency resolution
/// is its inverse, 0.1 Hz.
pub const SEGMENT: f64 = 10.0;
/// Band reported \[Hz\].
pub const REPORT_BAND: (f64, f64) = (0.1, 2.5);
/// Sample interval of the random-steer run's trace \[s\].
pub const RANDOM_INTERVAL: f64 = 0.01;
/// Points with a coherence below this are flagged as not to be trusted
/// \[-\] (the usual rule of modal testing).
pub const MIN_COHERENCE: f64 = 0.9;

/// The random steer's profile for a step of `amp` \[rad\].
pub fn random_steer(amp: f64) -> Result<SteerProfile, String> {
    let rows = RandomSteer {
        seed: RANDOM_SEED,
        rms: RANDOM_RMS * amp,
        f_lo: RANDOM_BAND.0,
        f_hi: RANDOM_BAND.1,
        spacing: 0.01,
        fade: 2.0,
    }
    .rows(RANDOM_INTERVAL, RANDOM_SETTLE + RANDOM_RECORD);
    SteerProfile::table(&rows).map_err(|e| e.to_string())
}

/// The H1 estimate of the yaw rate against the steering-wheel angle from a
/// random-steer trace (the samples from [`RANDOM_SETTLE`] on).
pub fn random_response(tr: &Trace) -> Result<Estimate, String> {
    let t = col(tr, "t");
    let from = t.partition_point(|&v| v < RANDOM_SETTLE - 1e-9);
    let x = col(tr, "handwheel_angle");
    let y = col(tr, "yaw_rate");
    let n = x.len().min(y.len());
    if from >= n {
        return Err("the random-steer run ended before its record".into());
    }
    h1(
        &x[from..n],
        &y[from..n],
        RANDOM_INTERVAL,
        (SEGMENT / RANDOM_INTERVAL).round() as usize,
        REPORT_BAND.0,
        REPORT_BAND.1,
    )
    .map_err(|e| e.to_string())
}

/// Our overshoot limit \[-\].
pub const MAX_OVERSHOOT: f64 = 0.25;
/// Our yaw-rate response-time limit \[s\] (a car that takes longer is
/// sluggish or, near its critical speed, barely stable).
pub const MAX_RESPONSE_TIME: f64 = 0.5;

fn pedals() -> Option<LongitudinalParams> {
    Some(LongitudinalParams::hold(SPEED))
}

fn step_amplitude(setup: &TestSetup) -> f64 {
    let b = Bicycle::from_params(&setup.params);
    (b.wheelbase() / (SPEED * SPEED) + b.understeer_gradient()) * STEP_AY / b.steering_ratio
}

/// The speed over `t >= from`: (mean, min, max) \[m/s\]; `None` without
/// samples there.
fn speed_band(t: &[f64], u: &[f64], from: f64) -> Option<(f64, f64, f64)> {
    let (mut sum, mut n) = (0.0, 0usize);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (&ti, &ui) in t.iter().zip(u) {
        if ti >= from {
            sum += ui;
            n += 1;
            // A NaN speed stays in the band (`f64::min` would skip it).
            if ui < lo || ui.is_nan() || lo.is_nan() {
                lo = if lo.is_nan() { lo } else { ui };
            }
            if ui > hi || ui.is_nan() || hi.is_nan() {
                hi = if hi.is_nan() { hi } else { ui };
            }
        }
    }
    (n > 0).then(|| (sum / n as f64, lo, hi))
}

/// Why a step run whose speed ranged over `[lo, hi]` \[m/s\] is not a
/// constant-speed test at `target` \[m/s\], if it is not.
fn speed_not_held(lo: f64, hi: f64, target: f64) -> Option<String> {
    let (below, above) = ((lo - target).abs(), (hi - target).abs());
    // Not `f64::max`, which would drop a NaN.
    let deviation = if below > above || below.is_nan() {
        below
    } else {
        above
    } / target;
    // A NaN speed is not held either.
    (deviation.is_nan() || deviation > MAX_SPEED_DEVIATION).then(|| {
        format!(
            "the speed hold kept the speed between {lo:.2} and {hi:.2} m/s after the step, {:.1} % from the test speed {target:.2} m/s at most (more than {:.0} %): not a constant-speed test",
            100.0 * deviation,
            100.0 * MAX_SPEED_DEVIATION
        )
    })
}

/// Least-squares fit `y ~ a sin(w t) + b cos(w t) + c` over `t >= from`:
/// (amplitude, phase \[rad\]).
#[allow(clippy::needless_range_loop)] // a 3 x 3 normal-equation solve reads best indexed
fn sine_fit(t: &[f64], y: &[f64], f: f64, from: f64) -> Option<(f64, f64)> {
    let w = std::f64::consts::TAU * f;
    let mut m = [[0.0f64; 3]; 3];
    let mut r = [0.0f64; 3];
    for (ti, yi) in t.iter().zip(y) {
        if *ti < from {
            continue;
        }
        let b = [(w * ti).sin(), (w * ti).cos(), 1.0];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += b[i] * b[j];
            }
            r[i] += b[i] * yi;
        }
    }
    // Gaussian elimination, 3 x 3.
    for i in 0..3 {
        let p = m[i][i];
        if p.abs() < 1e-12 {
            return None;
        }
        for j in i + 1..3 {
            let k = m[j][i] / p;
            for c in i..3 {
                m[j][c] -= k * m[i][c];
            }
            r[j] -= k * r[i];
        }
    }
    let mut x = [0.0; 3];
    for i in (0..3).rev() {
        let s: f64 = (i + 1..3).map(|j| m[i][j] * x[j]).sum();
        x[i] = (r[i] - s) / m[i][i];
    }
    Some((x[0].hypot(x[1]), x[1].atan2(x[0])))
}

/// Runs the procedure.
pub fn run(setup: &TestSetup) -> Result<Report, SafetyError> {
    let amp = step_amplitude(setup);
    let bad = |e: String| SafetyError::Setting {
        procedure: "iso7401",
        key: "steer".into(),
        expected: "a valid profile".into(),
        found: e,
    };
    let mut jobs = Vec::new();
    for &c in &setup.controls {
        let step =
            SteerProfile::step(amp, STEP_START, STEP_TRANSITION).map_err(|e| bad(e.to_string()))?;
        let mut s = RunSpec::open_loop("step steer", STEP_START + STEP_HOLD, SPEED, step);
        s.pedals = pedals();
        s.interval = 0.002;
        jobs.push((c, s));
        for f in FREQUENCIES {
            let p = SteerProfile::sine(0.5 * amp, f, 1.0).map_err(|e| bad(e.to_string()))?;
            let mut s = RunSpec::open_loop(
                format!("sine {f} Hz"),
                1.0 + 3.0 + (FIT_PERIODS + 1.0) / f,
                SPEED,
                p,
            );
            s.pedals = pedals();
            jobs.push((c, s));
        }
        let mut s = RunSpec::open_loop(
            "random steer",
            RANDOM_SETTLE + RANDOM_RECORD,
            SPEED,
            random_steer(amp).map_err(bad)?,
        );
        s.pedals = pedals();
        s.interval = RANDOM_INTERVAL;
        jobs.push((c, s));
    }
    let traces = setup.run_all(&jobs);
    let bike = Bicycle::from_params(&setup.params);
    let t50 = STEP_START + 0.5 * STEP_TRANSITION;
    let mut variants = Vec::new();
    let mut sections = Vec::new();
    let mut fig_step = Figure {
        file: "step_yaw_rate".into(),
        title: "Step steer: yaw rate".into(),
        x_label: "time [s]".into(),
        y_label: "yaw rate [deg/s]".into(),
        series: Vec::new(),
        markers: Vec::new(),
    };
    let mut fig_gain = Figure {
        file: "yaw_gain".into(),
        title: "Yaw-rate / steering-wheel angle gain".into(),
        x_label: "frequency [Hz]".into(),
        y_label: "gain [1/s]".into(),
        series: Vec::new(),
        markers: Vec::new(),
    };
    let mut fig_phase = Figure {
        file: "yaw_phase".into(),
        title: "Yaw-rate / steering-wheel angle phase".into(),
        x_label: "frequency [Hz]".into(),
        y_label: "phase [deg]".into(),
        series: Vec::new(),
        markers: Vec::new(),
    };
    let per = 2 + FREQUENCIES.len();
    let mut fig_coherence = Figure {
        file: "yaw_coherence".into(),
        title: "Coherence of the yaw rate with the steering-wheel angle (random steer)".into(),
        x_label: "frequency [Hz]".into(),
        y_label: "coherence [-]".into(),
        series: Vec::new(),
        markers: Vec::new(),
    };
    let mut h1_table = String::from(
        "| control | frequency [Hz] | gain [1/s] | phase [deg] | coherence | random error [%] | bicycle gain [1/s] | bicycle phase [deg] |\n|---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let mut table = String::from(
        "| control | yaw-rate response time [s] | peak response time [s] | overshoot [%] | a_y response time [s] | steady yaw rate [deg/s] | steady a_y [m/s^2] |\n|---|---:|---:|---:|---:|---:|---:|\n",
    );
    let mut fr_table = String::from(
        "| control | frequency [Hz] | gain [1/s] | phase [deg] | bicycle gain [1/s] | bicycle phase [deg] |\n|---|---:|---:|---:|---:|---:|\n",
    );
    for (vi, &c) in setup.controls.iter().enumerate() {
        let base = vi * per;
        let step_tr: &Trace = match &traces[base] {
            Ok(t) => t,
            Err(e) => {
                variants.push(VariantReport::not_run(c, e.to_string()));
                continue;
            }
        };
        let t = col(step_tr, "t");
        let r = col(step_tr, "yaw_rate");
        let ay = col(step_tr, "ay");
        let Some(sr) = step_response(&t, &r, t50, 1.0) else {
            variants.push(VariantReport::not_run(
                c,
                "the yaw rate does not reach 90 % of a steady state after the step",
            ));
            continue;
        };
        let ay_ss = bondsim_sim::metrics::signal::mean_from(&t, &ay, STEP_START + STEP_HOLD - 1.0)
            .unwrap_or(0.0);
        let ay_t90 = first_crossing(&t, &ay, 0.9 * ay_ss, t50).map(|x| x - t50);
        let (u_mean, u_min, u_max) = speed_band(&t, &col(step_tr, "u"), STEP_START).unwrap_or((
            f64::NAN,
            f64::NAN,
            f64::NAN,
        ));
        fig_step.series.push(Series {
            label: c.label().into(),
            x: t.clone(),
            y: r.iter().map(|v| v.to_degrees()).collect(),
            points: false,
            group: None,
        });
        fig_step.markers.push(Marker {
            group: vi,
            label: format!("90 % ({})", c.name()),
            x: t50 + sr.response_time_90,
            y: 0.9 * sr.steady_state.to_degrees(),
        });
        fig_step.markers.push(Marker {
            group: vi,
            label: format!("peak ({})", c.name()),
            x: t50 + sr.peak_time,
            y: sr.peak.to_degrees(),
        });
        table.push_str(&format!(
            "| {} | {:.3} | {:.3} | {:.1} | {} | {:.2} | {:.2} |\n",
            c.label(),
            sr.response_time_90,
            sr.peak_time,
            100.0 * sr.overshoot,
            ay_t90.map_or("n/a".into(), |v| format!("{v:.3}")),
            sr.steady_state.to_degrees(),
            ay_ss
        ));
        let mut fr = Vec::new();
        let (mut fx, mut fg, mut fp) = (Vec::new(), Vec::new(), Vec::new());
        for (k, f) in FREQUENCIES.iter().enumerate() {
            let Ok(tr) = &traces[base + 1 + k] else {
                continue;
            };
            let t = col(tr, "t");
            let end = t.last().copied().unwrap_or(0.0);
            let from = end - FIT_PERIODS / f;
            let (Some((ai, pi)), Some((ao, po))) = (
                sine_fit(&t, &col(tr, "handwheel_angle"), *f, from),
                sine_fit(&t, &col(tr, "yaw_rate"), *f, from),
            ) else {
                continue;
            };
            let gain = ao / ai;
            let mut phase = (po - pi).to_degrees();
            while phase > 90.0 {
                phase -= 360.0;
            }
            while phase < -270.0 {
                phase += 360.0;
            }
            let (bg, bp) = bike.yaw_response(SPEED, *f);
            fr_table.push_str(&format!(
                "| {} | {f} | {:.3} | {:.1} | {:.3} | {:.1} |\n",
                c.label(),
                gain,
                phase,
                bg,
                bp
            ));
            fr.push(json!({"frequency_hz": f, "gain_per_s": gain, "phase_deg": phase, "bicycle_gain_per_s": bg, "bicycle_phase_deg": bp}));
            fx.push(*f);
            fg.push(gain);
            fp.push(phase);
        }
        fig_gain.series.push(Series {
            label: format!("{} (sines)", c.label()),
            x: fx.clone(),
            y: fg,
            points: true,
            group: Some(vi),
        });
        fig_phase.series.push(Series {
            label: format!("{} (sines)", c.label()),
            x: fx,
            y: fp,
            points: true,
            group: Some(vi),
        });
        let random = match &traces[base + 1 + FREQUENCIES.len()] {
            Ok(tr) => random_response(tr),
            Err(e) => Err(format!("the random-steer run failed: {e}")),
        };
        let mut h1_json = Vec::new();
        let mut low_coherence = Vec::new();
        match &random {
            Ok(est) => {
                for p in &est.points {
                    let (bg, bp) = bike.yaw_response(SPEED, p.frequency);
                    h1_table.push_str(&format!(
                        "| {} | {:.1} | {:.4} | {:.1} | {:.3} | {:.1} | {:.4} | {:.1} |\n",
                        c.label(),
                        p.frequency,
                        p.gain,
                        p.phase_deg,
                        p.coherence,
                        100.0 * p.random_error,
                        bg,
                        bp
                    ));
                    if p.coherence < MIN_COHERENCE {
                        low_coherence.push(p.frequency);
                    }
                    h1_json.push(json!({"frequency_hz": p.frequency, "gain_per_s": p.gain,
                        "phase_deg": p.phase_deg, "coherence": p.coherence,
                        "random_error": p.random_error, "bicycle_gain_per_s": bg,
                        "bicycle_phase_deg": bp}));
                }
                let fx: Vec<f64> = est.points.iter().map(|p| p.frequency).collect();
                fig_gain.series.push(Series {
                    label: format!("{} (random steer, H1)", c.label()),
                    x: fx.clone(),
                    y: est.points.iter().map(|p| p.gain).collect(),
                    points: false,
                    group: Some(vi),
                });
                fig_phase.series.push(Series {
                    label: format!("{} (random steer, H1)", c.label()),
                    x: fx.clone(),
                    y: est.points.iter().map(|p| p.phase_deg).collect(),
                    points: false,
                    group: Some(vi),
                });
                fig_coherence.series.push(Series {
                    label: c.label().into(),
                    x: fx,
                    y: est.points.iter().map(|p| p.coherence).collect(),
                    points: false,
                    group: Some(vi),
                });
            }
            Err(e) => h1_table.push_str(&format!(
                "| {} | - | - | - | - | - | - | - |\n\nThe frequency response of {} could not be estimated: {e}\n\n",
                c.label(),
                c.label()
            )),
        }
        let mut measured = Map::new();
        measured.insert("target_speed_m_s".into(), json!(SPEED));
        measured.insert("speed_m_s".into(), json!(u_mean));
        measured.insert("speed_min_m_s".into(), json!(u_min));
        measured.insert("speed_max_m_s".into(), json!(u_max));
        measured.insert("step_amplitude_deg".into(), json!(amp.to_degrees()));
        measured.insert(
            "yaw_rate_response_time_s".into(),
            json!(sr.response_time_90),
        );
        measured.insert("yaw_rate_peak_response_time_s".into(), json!(sr.peak_time));
        measured.insert("yaw_rate_overshoot".into(), json!(sr.overshoot));
        measured.insert(
            "steady_yaw_rate_deg_s".into(),
            json!(sr.steady_state.to_degrees()),
        );
        measured.insert("lateral_acceleration_response_time_s".into(), json!(ay_t90));
        measured.insert("steady_lateral_acceleration_m_s2".into(), json!(ay_ss));
        measured.insert("frequency_response".into(), Value::Array(h1_json));
        measured.insert(
            "frequency_response_method".into(),
            json!({"input": "random steer", "seed": RANDOM_SEED,
                   "rms_deg": (RANDOM_RMS * amp).to_degrees(), "band_hz": [RANDOM_BAND.0, RANDOM_BAND.1],
                   "record_s": RANDOM_RECORD, "segment_s": SEGMENT, "window": "hann",
                   "overlap": 0.5, "segments": random.as_ref().map_or(0, |e| e.segments),
                   "estimator": "H1 = G_xy / G_xx", "error": random.as_ref().err()}),
        );
        measured.insert("low_coherence_frequencies_hz".into(), json!(low_coherence));
        measured.insert("frequency_response_sine".into(), Value::Array(fr));
        let criteria = vec![
            Criterion::new(
                "yaw_rate_overshoot",
                sr.overshoot,
                Compare::AtMost,
                MAX_OVERSHOOT,
                "-",
            ),
            Criterion::new(
                "yaw_rate_response_time",
                sr.response_time_90,
                Compare::AtMost,
                MAX_RESPONSE_TIME,
                "s",
            ),
        ];
        let mut report = VariantReport::new(c, measured, criteria);
        if let Some(why) = speed_not_held(u_min, u_max, SPEED) {
            report.could_not_run = Some(why);
            report.pass = false;
        }
        variants.push(report);
    }
    let fb: Vec<f64> = (1..=40).map(|k| k as f64 * 0.05).collect();
    fig_gain.series.push(Series {
        label: "limit: linear bicycle model".into(),
        x: fb.clone(),
        y: fb.iter().map(|f| bike.yaw_response(SPEED, *f).0).collect(),
        points: false,
        group: None,
    });
    fig_phase.series.push(Series {
        label: "limit: linear bicycle model".into(),
        x: fb.clone(),
        y: fb.iter().map(|f| bike.yaw_response(SPEED, *f).1).collect(),
        points: false,
        group: None,
    });
    sections.push(("Step steer".into(), table));
    sections.push((
        "Frequency response (random steer, H1 with Welch averaging)".into(),
        h1_table,
    ));
    sections.push((
        "Frequency response (continuous sines, cross-check)".into(),
        fr_table,
    ));
    Ok(Report {
        procedure: "iso7401".into(),
        title: "ISO 7401 lateral transient response: step steer and frequency response".into(),
        vehicle: setup.vehicle_label.clone(),
        notes: vec![
            format!(
                "Speed {:.0} km/h held by the speed hold (a step run whose speed departs from it by more than {:.0} % after the step is reported as not run). Step: hand wheel to {} deg (the bicycle model's angle for {STEP_AY} m/s^2) in {STEP_TRANSITION} s from {STEP_START} s; times from the 50 % steering instant; steady state = mean over the last second.",
                SPEED * 3.6,
                100.0 * MAX_SPEED_DEVIATION,
                fmt(amp.to_degrees())
            ),
            format!(
                "Frequency response (ISO 7401 random input): a random steer of {:.1} deg RMS, flat from {} to {} Hz (seed {RANDOM_SEED}), {RANDOM_RECORD} s recorded after {RANDOM_SETTLE} s; H1 = G_xy / G_xx of the yaw rate against the steering-wheel angle from Welch-averaged spectra ({SEGMENT} s Hann-windowed segments, half overlapping, linear trend removed), with the coherence (points below {MIN_COHERENCE} are not to be trusted) and the estimate's random error sqrt(1 - coh) / (sqrt(coh) sqrt(2 n)).",
                (RANDOM_RMS * amp).to_degrees(),
                RANDOM_BAND.0,
                RANDOM_BAND.1
            ),
            format!(
                "Cross-check: continuous sines of half the step's amplitude at {:?} Hz, gain and phase by least-squares sine fits over the last {FIT_PERIODS} periods. ISO 7401 sets no limits; the criteria yaw-rate overshoot <= {:.0} % and yaw-rate response time <= {MAX_RESPONSE_TIME} s are ours.",
                FREQUENCIES,
                100.0 * MAX_OVERSHOOT
            ),
        ],
        variants,
        sections,
        figures: vec![fig_step, fig_gain, fig_phase, fig_coherence],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_departure_beyond_two_percent_is_not_a_constant_speed_test() {
        let t: Vec<f64> = (0..=600).map(|k| k as f64 * 0.01).collect();
        // Held until the step, then slowing by 3 % linearly.
        let u: Vec<f64> = t
            .iter()
            .map(|&ti| SPEED * (1.0 - 0.03 * ((ti - STEP_START).max(0.0) / 5.0)))
            .collect();
        let (mean, lo, hi) = speed_band(&t, &u, STEP_START).unwrap();
        assert_eq!(hi, SPEED);
        assert!((lo - 0.97 * SPEED).abs() < 1e-12);
        assert!((mean - 0.985 * SPEED).abs() < 1e-3);
        let why = speed_not_held(lo, hi, SPEED).unwrap();
        assert!(why.contains("3.0 % from the test speed 22.22 m/s"), "{why}");
        // Within 2 %: held; a NaN speed is not.
        assert_eq!(speed_not_held(0.985 * SPEED, 1.01 * SPEED, SPEED), None);
        assert!(speed_not_held(f64::NAN, SPEED, SPEED).is_some());
        assert!(speed_not_held(SPEED, f64::NAN, SPEED).is_some());
        let mut u_nan = u.clone();
        u_nan[300] = f64::NAN;
        let (_, lo, hi) = speed_band(&t, &u_nan, STEP_START).unwrap();
        assert!(lo.is_nan() && hi.is_nan());
        assert_eq!(speed_band(&t, &u, 100.0), None);
    }

    #[test]
    fn sine_fit_recovers_amplitude_and_phase() {
        let t: Vec<f64> = (0..2000).map(|k| k as f64 * 0.005).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|t| 0.3 + 2.0 * (std::f64::consts::TAU * 0.7 * t - 0.4).sin())
            .collect();
        let (a, p) = sine_fit(&t, &y, 0.7, 2.0).unwrap();
        assert!((a - 2.0).abs() < 1e-9 && (p + 0.4).abs() < 1e-9, "{a} {p}");
    }
}
