//! The metrics of a vehicle drive, over the standard trace columns
//! ([`crate::closed_loop::STANDARD_COLUMNS`] and the vehicle outputs), on the
//! generic metric kinds of `bondsim_sim::metrics`.
//!
//! | name | unit | what |
//! |---|---|---|
//! | `yaw_ratio` | - | mean yaw rate / mean neutral-steer yaw rate over the steady window; n/a on a straight run or an unsteady reference |
//! | `final_speed` | m/s | forward speed `u` at the end |
//! | `ay_mean_g`, `ay_min_g`, `ay_max_g` | g | lateral acceleration over the steady window |
//! | `max_abs_ay` | m/s^2 | peak \|ay\| over the run |
//! | `max_abs_yaw_rate` | rad/s | peak \|yaw rate\| over the run |
//! | `max_abs_slip_<i>` | - | peak \|longitudinal slip\| of wheel `<i>` |
//! | `peak_steer_current` | A | peak \|steering-motor current\| |
//! | `peak_brake_current_<i>` | A | peak \|brake-motor current\| of wheel `<i>` |
//! | `max_abs_sideslip_deg` | deg | peak \|body sideslip angle\| |
//! | `max_abs_roll_deg` | deg | peak \|roll angle\| |
//! | `final_lateral_displacement` | m | `y` at the end (left of the start line positive) |
//!
//! `<i>` is one of `fl`, `fr`, `rl`, `rr`.

use bondsim_sim::metrics::generic::{Final, MaxAbs, RatioOfMeans, Stat, WindowStat};
use bondsim_sim::metrics::{MetricError, MetricSet};

/// Standard gravity used to express accelerations in g \[m/s^2\] (the
/// vehicle model's value).
pub const G: f64 = 9.81;

/// Default start of the steady-state window \[s\] (the demonstration runs
/// settle by 5 s after their 0.5-1.5 s steer ramp).
pub const DEFAULT_STEADY_FROM: f64 = 5.0;

/// `yaw_ratio` is not applicable when the mean neutral-steer yaw rate is
/// below this \[rad/s\] (about 0.06 deg/s: a straight run).
pub const MIN_REFERENCE_YAW_RATE: f64 = 1e-3;

/// `yaw_ratio` is not applicable when the reference spreads by more than
/// this fraction of its mean over the window (a sine steer, a transient).
pub const MAX_REFERENCE_SPREAD: f64 = 0.5;

const WHEELS: [&str; 4] = ["fl", "fr", "rl", "rr"];

/// The drive metrics with the steady-state window `t >= steady_from` \[s\].
///
/// ```
/// use bondsim_drive::metrics::{catalogue, DEFAULT_STEADY_FROM};
/// let set = catalogue(DEFAULT_STEADY_FROM);
/// let names: Vec<_> = set.list().iter().map(|m| m.name.clone()).collect();
/// assert!(names.iter().any(|n| n == "yaw_ratio"));
/// assert!(names.iter().any(|n| n == "max_abs_slip_rl"));
/// ```
pub fn catalogue(steady_from: f64) -> MetricSet {
    let mut set = MetricSet::new();
    let add = |m: Result<(), MetricError>| debug_assert!(m.is_ok());
    let win = format!("over t >= {steady_from} s");
    add(set.insert(RatioOfMeans::new(
        "yaw_ratio",
        "yaw_rate",
        "yaw_rate_ref",
        steady_from,
        MIN_REFERENCE_YAW_RATE,
        MAX_REFERENCE_SPREAD,
        "-",
        &format!("mean yaw rate / mean neutral-steer yaw rate {win}"),
    )));
    add(set.insert(Final::new(
        "final_speed",
        "u",
        "m/s",
        "forward speed u at the end of the run",
    )));
    for (name, stat, what) in [
        ("ay_mean_g", Stat::Mean, "mean"),
        ("ay_min_g", Stat::Min, "smallest"),
        ("ay_max_g", Stat::Max, "largest"),
    ] {
        add(set.insert(WindowStat::new(
            name,
            "ay",
            stat,
            steady_from,
            1.0 / G,
            "g",
            &format!("{what} lateral acceleration {win}, in g = {G} m/s^2"),
        )));
    }
    add(set.insert(MaxAbs::new(
        "max_abs_ay",
        "ay",
        1.0,
        "m/s^2",
        "peak |lateral acceleration| over the run",
    )));
    add(set.insert(MaxAbs::new(
        "max_abs_yaw_rate",
        "yaw_rate",
        1.0,
        "rad/s",
        "peak |yaw rate| over the run",
    )));
    for w in WHEELS {
        add(set.insert(MaxAbs::new(
            &format!("max_abs_slip_{w}"),
            &format!("slip_{w}"),
            1.0,
            "-",
            &format!("peak |longitudinal slip| of wheel {w} over the run"),
        )));
    }
    add(set.insert(MaxAbs::new(
        "peak_steer_current",
        "steer_motor_current",
        1.0,
        "A",
        "peak |steering-motor current| over the run",
    )));
    for w in WHEELS {
        add(set.insert(MaxAbs::new(
            &format!("peak_brake_current_{w}"),
            &format!("brake_current_{w}"),
            1.0,
            "A",
            &format!("peak |brake-motor current| of wheel {w} over the run"),
        )));
    }
    let deg = 180.0 / std::f64::consts::PI;
    add(set.insert(MaxAbs::new(
        "max_abs_sideslip_deg",
        "sideslip",
        deg,
        "deg",
        "peak |body sideslip angle atan(v/u)| over the run",
    )));
    add(set.insert(MaxAbs::new(
        "max_abs_roll_deg",
        "roll",
        deg,
        "deg",
        "peak |body roll angle| over the run",
    )));
    add(set.insert(Final::new(
        "final_lateral_displacement",
        "y",
        "m",
        "lateral position y at the end, left of the start line positive",
    )));
    set
}

#[cfg(test)]
mod tests;
