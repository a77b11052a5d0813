//! Plausible ranges of the scenario keys: where the vehicle model and the
//! run settings make sense for a road vehicle.
//!
//! Like the vehicle keys (`bondsim_vehicle::params::ranges`), each numeric
//! scenario key has
//!
//! * a **plausible range** `[lo, hi]` (of |value| for a key whose sign is a
//!   direction, such as the steer amplitude): a value outside it is
//!   accepted, with a [`ScenarioWarning`] printed and recorded with the run
//!   (`summary.json`, `manifest.json`);
//! * for most keys, a **possible range** `[lo / 1000, hi * 1000]` (a bound
//!   of 0 stays 0): outside it the value cannot describe a road-vehicle run
//!   (a forward speed of 1e6 m/s, a hand-wheel amplitude of 1e308 deg) and
//!   is an error naming the key, the line and both ranges.
//!
//! Values that cannot be at all (non-finite numbers, negative times,
//! periods that are no multiple of the tick, ...) are errors of the
//! parser's own checks, before these ranges. Keys whose hard bound is a
//! size limit instead (`sim.duration`, `sim.step`: at most 1e8 ticks, at
//! most `max_steps` steps a tick) have no possible range here. Keys in a
//! signal's own unit (a sensor's noise, bias and quantum) have no range.
//!
//! WHY the same factor of 1000 as the vehicle keys: any deliberate study
//! (a toy car, a rig at 300 km/h) passes with a warning, while a typo of
//! several orders of magnitude or a fuzzed value is stopped before it
//! produces numbers.

use std::fmt;

/// How far outside the plausible range a value may still lie (factor on
/// each side) before it is an error.
pub const POSSIBLE_FACTOR: f64 = 1e3;

/// The plausible range of one key.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeyRange {
    /// Dotted key; `sensors.*.lag` stands for every sensor's `lag`.
    pub key: &'static str,
    /// SI unit (`1`: dimensionless).
    pub unit: &'static str,
    /// Plausible lower bound.
    pub lo: f64,
    /// Plausible upper bound.
    pub hi: f64,
    /// Whether the range is of |value| (the sign is a direction).
    pub symmetric: bool,
    /// Whether a value outside `[lo / 1000, hi * 1000]` is an error.
    pub possible: bool,
    /// What the range is based on, for the warning.
    pub why: &'static str,
}

const fn r(key: &'static str, unit: &'static str, lo: f64, hi: f64, why: &'static str) -> KeyRange {
    KeyRange {
        key,
        unit,
        lo,
        hi,
        symmetric: false,
        possible: true,
        why,
    }
}

const fn sym(key: &'static str, unit: &'static str, hi: f64, why: &'static str) -> KeyRange {
    KeyRange {
        key,
        unit,
        lo: 0.0,
        hi,
        symmetric: true,
        possible: true,
        why,
    }
}

const fn soft(
    key: &'static str,
    unit: &'static str,
    lo: f64,
    hi: f64,
    why: &'static str,
) -> KeyRange {
    KeyRange {
        key,
        unit,
        lo,
        hi,
        symmetric: false,
        possible: false,
        why,
    }
}

const STEP: &str = "the tyre and wheel-spin modes need steps of about 1 ms (RK4); much smaller steps only cost time";
const PERIOD: &str = "a controller or sensor of a car runs at 1 ms to 100 ms";

/// Every numeric scenario key with a range (the sensor keys `noise_std`,
/// `bias` and `quantum` are in the signal's unit and have none; `sim.seed`
/// and `road.seed` are any u64).
pub const RANGES: &[KeyRange] = &[
    soft(
        "sim.duration",
        "s",
        0.0,
        3600.0,
        "a manoeuvre or a drive cycle lasts seconds to an hour",
    ),
    soft("sim.step", "s", 1e-6, 0.01, STEP),
    r("sim.tick", "s", 1e-5, 0.1, PERIOD),
    r(
        "sim.rtol",
        "1",
        1e-12,
        1e-2,
        "tolerances tighter than 1e-12 are below rounding; looser than 1e-2 is no longer accurate",
    ),
    r(
        "sim.atol",
        "state units",
        1e-14,
        1e-2,
        "the states are O(1e-3) to O(1e4) in SI units",
    ),
    r("sim.max_step", "s", 1e-6, 1.0, STEP),
    soft(
        "sim.max_steps",
        "1",
        10.0,
        1e7,
        "steps per tick; the adaptive methods need a few to a few thousand",
    ),
    r(
        "initial.speed",
        "m/s",
        0.0,
        70.0,
        "road vehicles, 0 to 250 km/h",
    ),
    sym(
        "driver.steer.amplitude_deg",
        "deg",
        720.0,
        "two turns of the hand wheel",
    ),
    soft("driver.steer.start", "s", 0.0, 3600.0, "within the run"),
    // Any short ramp or step is integrated exactly: no lower bound.
    r(
        "driver.steer.duration",
        "s",
        0.0,
        100.0,
        "a steer ramp of a driver or a test robot",
    ),
    r(
        "driver.steer.transition",
        "s",
        0.0,
        10.0,
        "a steer step of a driver or a test robot",
    ),
    r(
        "driver.steer.frequency",
        "Hz",
        0.01,
        10.0,
        "a driver steers below a few Hz; the tyre model is quasi-static",
    ),
    r(
        "driver.path.vehicle_width",
        "m",
        1.0,
        3.0,
        "the ISO 3888 courses are for passenger cars, vans and light trucks (road vehicles are at most 2.55 m wide)",
    ),
    soft(
        "driver.path.entry",
        "m",
        10.0,
        500.0,
        "a run-up of a few seconds at test speed lets the speed hold and the path follower settle before the cones",
    ),
    r(
        "driver.steer.dwell",
        "s",
        0.0,
        10.0,
        "FMVSS 126 dwells 0.5 s; a driver holds a steer for seconds",
    ),
    sym(
        "driver.steer.rate_deg_s",
        "deg/s",
        1500.0,
        "a driver or a test robot (ISO 4138 slowly: 13.5 deg/s; robots reach about 1000 deg/s)",
    ),
    r(
        "driver.steer.max_deg",
        "deg",
        0.0,
        720.0,
        "two turns of the hand wheel",
    ),
    r(
        "driver.steer.f0",
        "Hz",
        0.0,
        10.0,
        "a driver steers below a few Hz; the tyre model is quasi-static",
    ),
    r(
        "driver.steer.f1",
        "Hz",
        0.01,
        10.0,
        "a driver steers below a few Hz; the tyre model is quasi-static",
    ),
    soft("driver.steer.rows.time", "s", 0.0, 3600.0, "within the run"),
    sym(
        "driver.steer.rows.angle_deg",
        "deg",
        720.0,
        "two turns of the hand wheel",
    ),
    soft(
        "driver.speed.schedule.time",
        "s",
        0.0,
        3600.0,
        "within the run",
    ),
    r(
        "driver.speed.schedule.speed",
        "m/s",
        0.0,
        70.0,
        "road vehicles, 0 to 250 km/h",
    ),
    r(
        "driver.speed.kp",
        "N m/(m/s)",
        0.0,
        1e4,
        "the default is 600",
    ),
    r("driver.speed.ki", "N m/m", 0.0, 1e4, "the default is 300"),
    r(
        "driver.speed.max_torque",
        "N m",
        10.0,
        2e4,
        "the wheel torque of a car's engine or brakes (1500 kg at 1 g on 0.3 m wheels: 4400 N m)",
    ),
    r("driver.speed.front_share", "1", 0.0, 1.0, "a share"),
    soft(
        "driver.speed.release_time",
        "s",
        0.0,
        3600.0,
        "within the run",
    ),
    sym(
        "driver.speed.release_x",
        "m",
        2.5e5,
        "the distance of an hour at 250 km/h",
    ),
    r(
        "driver.speed.brake_torque",
        "N m",
        0.0,
        2e4,
        "a car's friction brakes (1500 kg at 1 g on 0.3 m wheels: 4400 N m)",
    ),
    soft(
        "driver.speed.brake_from",
        "s",
        0.0,
        3600.0,
        "within the run",
    ),
    r("driver.speed.brake_front_share", "1", 0.0, 1.0, "a share"),
    r(
        "driver.speed.stick_speed",
        "rad/s",
        0.01,
        10.0,
        "below, the friction law is stiff (tiny steps); above (3 m/s at the wheel), the brake fades long before standstill",
    ),
    r(
        "driver.speed.brake_current",
        "A",
        0.0,
        50.0,
        "the electric brakes' motor currents (25 A locks the wheels; the brake controller's default limit is 30 A)",
    ),
    sym(
        "driver.speed.wheel_torque",
        "N m",
        5000.0,
        "the drive torque at one wheel of a car",
    ),
    sym(
        "driver.path.points.x",
        "m",
        2.5e5,
        "the distance of an hour at 250 km/h",
    ),
    sym(
        "driver.path.points.y",
        "m",
        2.5e5,
        "the distance of an hour at 250 km/h",
    ),
    r(
        "driver.path.follower.preview_time",
        "s",
        0.0,
        5.0,
        "drivers preview 0.5 to 2 s ahead",
    ),
    r(
        "driver.path.follower.preview_distance",
        "m",
        0.1,
        50.0,
        "a few car lengths",
    ),
    r(
        "driver.path.follower.lateral_gain",
        "1",
        0.1,
        20.0,
        "the default is 2 (damping ratio 0.58)",
    ),
    r(
        "driver.path.follower.soft_speed",
        "m/s",
        0.1,
        10.0,
        "walking pace to town speed; the default is 1",
    ),
    r(
        "driver.path.follower.integral_gain",
        "rad/(m s)",
        0.0,
        1.0,
        "the default is 0.05",
    ),
    r(
        "driver.path.follower.integral_limit",
        "rad",
        0.0,
        0.5,
        "road-wheel angles of a car are below about 0.5 rad",
    ),
    sym(
        "driver.path.follower.understeer_gradient",
        "rad/(m/s^2)",
        0.05,
        "cars: 0 to 0.01 (Table 1: 0.0044)",
    ),
    r(
        "driver.path.follower.feedforward_time",
        "s",
        0.0,
        2.0,
        "the lags of the steering and the car's yaw, 0.1 to 0.5 s",
    ),
    r(
        "driver.path.follower.servo_time_constant",
        "s",
        1e-3,
        1.0,
        "a steering robot or a driver's arms",
    ),
    r(
        "driver.path.follower.max_rate",
        "rad/s",
        0.1,
        60.0,
        "test robots reach about 1000 deg/s (17.5 rad/s), drivers less",
    ),
    r(
        "driver.path.follower.max_angle",
        "rad",
        0.1,
        20.0,
        "hand wheels turn up to about 3 turns lock to lock",
    ),
    r(
        "driver.path.follower.sideslip_weight",
        "1",
        0.0,
        1.0,
        "a weight",
    ),
    r(
        "driver.path.follower.curvature_compensation",
        "1",
        0.0,
        1.0,
        "a weight",
    ),
    r(
        "road.gd0",
        "m^3",
        1e-6,
        0.3,
        "ISO 8608 classes A (16e-6) to H (0.26)",
    ),
    r(
        "road.rms_velocity",
        "m/s",
        1e-3,
        2.0,
        "ISO 8608 roads at road speeds",
    ),
    r(
        "road.rms_cg_acceleration",
        "m/s^2",
        0.01,
        10.0,
        "ride comfort (ISO 2631) to rough tracks",
    ),
    r(
        "road.waviness",
        "1",
        1.0,
        4.0,
        "measured roads have waviness 1.5 to 3.5 (ISO 8608: 2)",
    ),
    r("road.n_min", "1/m", 1e-3, 1.0, "wavelengths up to 1 km"),
    r(
        "road.n_max",
        "1/m",
        0.1,
        100.0,
        "wavelengths down to the tyre contact length (1 cm)",
    ),
    r(
        "road.components",
        "1",
        16.0,
        1e5,
        "sinusoids of the profile",
    ),
    r("road.correlation", "1", 0.0, 1.0, "a correlation"),
    r(
        "road.grid_spacing",
        "m",
        1e-3,
        0.1,
        "below the shortest wavelength",
    ),
    r(
        "control.skyhook.damping",
        "N s/m",
        0.0,
        2e4,
        "about 1 to 5 times the passive damping",
    ),
    r(
        "control.skyhook.force_limit",
        "N",
        100.0,
        2e4,
        "active-suspension actuators",
    ),
    r("control.skyhook.period", "s", 1e-4, 0.1, PERIOD),
    r(
        "control.steer.kp",
        "A/(rad/s)",
        0.0,
        1e4,
        "the default is 100",
    ),
    r("control.steer.ki", "A/rad", 0.0, 1e5, "the default is 1000"),
    r(
        "control.steer.current_limit",
        "A",
        0.1,
        200.0,
        "steering motors of a car",
    ),
    r("control.steer.period", "s", 1e-4, 0.1, PERIOD),
    r(
        "control.steer.reference_speed",
        "m/s",
        0.0,
        70.0,
        "road vehicles, 0 to 250 km/h",
    ),
    r(
        "control.brake.kp",
        "A/(rad/s)",
        0.0,
        1e4,
        "the default is 300",
    ),
    r("control.brake.ki", "A/rad", 0.0, 1e5, "the default is 3000"),
    r(
        "control.brake.current_limit",
        "A",
        0.1,
        200.0,
        "brake motors of a car",
    ),
    r(
        "control.brake.slip_limit",
        "1",
        0.02,
        0.5,
        "ABS thresholds lie near the friction peak, 0.05 to 0.3",
    ),
    r(
        "control.brake.deadband",
        "rad/s",
        0.0,
        1.0,
        "yaw rates of a car are below about 1 rad/s",
    ),
    r("control.brake.period", "s", 1e-4, 0.1, PERIOD),
    r(
        "control.brake.reference_speed",
        "m/s",
        0.0,
        70.0,
        "road vehicles, 0 to 250 km/h",
    ),
    r(
        "sensors.*.sample_period",
        "s",
        0.0,
        1.0,
        "automotive sensors sample at 1 Hz or faster",
    ),
    r(
        "sensors.*.lag",
        "s",
        0.0,
        1.0,
        "automotive sensors respond within a second",
    ),
    r(
        "sensors.*.delay",
        "s",
        0.0,
        1.0,
        "bus and processing delays of milliseconds",
    ),
    r(
        "output.interval",
        "s",
        1e-4,
        1.0,
        "a trace row every 0.1 ms to 1 s",
    ),
];

/// The range of dotted `key` (`sensors.yaw_rate.lag` matches
/// `sensors.*.lag`).
///
/// A value read from a table file a scenario names is checked by the range
/// of the inline form: `driver.steer.file.angle_deg` by
/// `driver.steer.rows.angle_deg`, `driver.path.file.x` by
/// `driver.path.points.x`.
pub fn range(key: &str) -> Option<&'static KeyRange> {
    let inline;
    let key = if let Some(col) = key.strip_prefix("driver.steer.file.") {
        inline = format!("driver.steer.rows.{col}");
        inline.as_str()
    } else if let Some(col) = key.strip_prefix("driver.path.file.") {
        inline = format!("driver.path.points.{col}");
        inline.as_str()
    } else {
        key
    };
    RANGES
        .iter()
        .find(|r| match r.key.strip_prefix("sensors.*.") {
            Some(field) => key
                .strip_prefix("sensors.")
                .and_then(|rest| rest.rsplit_once('.'))
                .is_some_and(|(_, f)| f == field),
            None => r.key == key,
        })
}

impl KeyRange {
    /// The possible range, if outside it is an error.
    pub fn possible_range(&self) -> Option<(f64, f64)> {
        self.possible
            .then(|| (self.lo / POSSIBLE_FACTOR, self.hi * POSSIBLE_FACTOR))
    }

    fn magnitude(&self, v: f64) -> f64 {
        if self.symmetric { v.abs() } else { v }
    }

    /// Whether `v` is in the plausible range.
    pub fn plausible(&self, v: f64) -> bool {
        let m = self.magnitude(v);
        m >= self.lo && m <= self.hi
    }

    /// Whether `v` is in the possible range (always, for a key without).
    pub fn possible(&self, v: f64) -> bool {
        let m = self.magnitude(v);
        self.possible_range()
            .is_none_or(|(lo, hi)| m >= lo && m <= hi)
    }

    /// `[lo, hi] unit`, or `|value| <= hi unit`.
    pub fn describe(&self, lo: f64, hi: f64) -> String {
        let (lo, hi) = (num(lo), num(hi));
        let unit = if self.unit == "1" {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        if self.symmetric {
            format!("|value| <= {hi}{unit}")
        } else {
            format!("[{lo}, {hi}]{unit}")
        }
    }
}

/// `v` for a message: at most 7 significant digits, in exponent form when
/// very small or large (`1e-7`, not `0.00000010000000000000001`).
pub fn num(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return v.to_string();
    }
    let e = format!("{v:.6e}");
    let rounded: f64 = e.parse().unwrap_or(v);
    if (1e-4..1e7).contains(&v.abs()) {
        return rounded.to_string();
    }
    // Trim the mantissa's trailing zeros: 1.000000e-7 -> 1e-7.
    match e.split_once('e') {
        Some((m, x)) => {
            let m = if m.contains('.') {
                m.trim_end_matches('0').trim_end_matches('.')
            } else {
                m
            };
            format!("{m}e{x}")
        }
        None => e,
    }
}

/// A scenario value outside its plausible range: accepted, but the run may
/// be outside the model's validity.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioWarning {
    /// The scenario file (or the name it was parsed under).
    pub file: String,
    /// Line of the key, when written in the file.
    pub line: Option<usize>,
    /// Dotted key.
    pub key: String,
    /// The value.
    pub value: f64,
    /// The range it is outside of.
    pub range: KeyRange,
}

impl ScenarioWarning {
    /// The warning without the file and line: for values that came from
    /// somewhere else than a file (a sweep's axis values, a Python call's
    /// arguments), whose caller names the origin itself.
    pub fn message(&self) -> String {
        let unit = if self.range.unit == "1" {
            String::new()
        } else {
            format!(" {}", self.range.unit)
        };
        format!(
            "`{}` = {}{unit} is outside the plausible range {} ({}); the results may be outside the model's validity",
            self.key,
            num(self.value),
            self.range.describe(self.range.lo, self.range.hi),
            self.range.why
        )
    }
}

impl fmt::Display for ScenarioWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let line = self.line.map(|l| format!(":{l}")).unwrap_or_default();
        write!(f, "{}{line}: {}", self.file, self.message())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_are_ordered_and_sensor_keys_match_any_sensor() {
        for r in RANGES {
            assert!(r.lo <= r.hi && r.lo >= 0.0, "{}", r.key);
            assert!(!r.why.is_empty(), "{}", r.key);
        }
        assert_eq!(range("sensors.yaw_rate.lag").unwrap().key, "sensors.*.lag");
        assert!(range("sensors.yaw_rate.bias").is_none());
        assert!(range("initial.speedy").is_none());
        let a = range("driver.steer.amplitude_deg").unwrap();
        assert!(a.plausible(-700.0) && !a.plausible(-800.0));
        assert!(a.possible(-7e5) && !a.possible(1e308));
        let v = range("initial.speed").unwrap();
        assert_eq!(v.possible_range(), Some((0.0, 7e4)));
        assert!(range("sim.duration").unwrap().possible(1e300));
        assert_eq!(num(1e-4 / POSSIBLE_FACTOR), "1e-7");
        assert_eq!(num(5e-324), "4.940656e-324");
        assert_eq!(num(70.0 * POSSIBLE_FACTOR), "70000");
        assert_eq!(num(1e308), "1e308");
        assert_eq!(num(-0.5), "-0.5");
    }
}
