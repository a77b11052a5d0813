//! Scenario files: one TOML file describes a whole run.
//!
//! ```toml
//! [sim]
//! duration = 10.0        # s, required
//! step = 0.001           # s, integration step (rk4) or first trial step
//! integrator = "rk4"     # "rk4", "dopri5" or "implicit"
//! # tick = 0.001         # s, control tick; default = step
//! # rtol = 1e-6, atol = 1e-8, max_step = inf, max_steps = 100000 (adaptive)
//! # seed = 0            # sensor-noise seed; also the road's if [road] has none
//!
//! [initial]
//! speed = 12.5           # m/s, required
//!
//! [driver.steer]         # hand-wheel angle; default kind = "none"
//! kind = "ramp"          # "ramp", "step", "sine" or "none"
//! amplitude_deg = 45.0   # deg, left positive (ramp, step, sine)
//! start = 0.5            # s (default 0)
//! duration = 1.0         # s (ramp only)
//! # transition = 0.05    # s (step only, default 0.05)
//! # frequency = 0.5      # Hz (sine only)
//!
//! [road]
//! kind = "random"        # or "smooth" (default)
//! seed = 1
//! iso_class = "C"        # or gd0 = 256e-6 (m^3), rms_velocity = 0.2 (m/s at initial.speed)
//!                        # or rms_cg_acceleration = 0.3 (m/s^2, calibrated against the vehicle)
//! # waviness = 2, n_min = 0.011, n_max = 2.83, components = 256,
//! # correlation = 0, grid_spacing = 0.01
//!
//! [control]
//! suspension = "skyhook" # or "passive" (default)
//! yaw = "steer"          # or "brake" or "none" (default)
//! [control.skyhook]      # optional: damping, force_limit, period
//! [control.steer]        # optional: kp, ki, current_limit, period, reference_speed
//! [control.brake]        # optional: kp, ki, current_limit, slip_limit, slip_action, deadband, period,
//!                        # reference_speed ("measured" (default), "initial" or a speed in m/s)
//!
//! [sensors.yaw_rate]     # optional, per plant output: sample_period, noise_std, bias, lag, delay, quantum
//!
//! [vehicle]              # opaque here; the vehicle crate parses it
//!
//! [output]
//! interval = 0.01        # s
//! columns = ["wheel_speed_fl"]   # extra columns beyond the standard ones
//! ```
//!
//! Every table rejects unknown keys. Every error names the file, the key
//! and what was expected.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use thiserror::Error;

use bondsim_ode::{IntegratorKind, IntegratorSettings};
use bondsim_sim::controller::{Controller, Passive};
use bondsim_sim::error::{ParamError, integer_ratio};
use bondsim_sim::runner::{SensorSuite, SimConfig, check_size};
use bondsim_sim::sensor::SensorConfig;

use crate::closed_loop::standard_output;
use crate::controller::{
    BrakeYaw, BrakeYawParams, NeutralSteer, ReferenceSpeed, Skyhook, SkyhookParams, SteerYaw,
    SteerYawParams,
};
use crate::course::{Course as CourseKind, CoursePath, Footprint, Layout, course_path};
use crate::driver::{DEFAULT_STEP_TRANSITION, SteerProfile};
use crate::geometry::VehicleGeometry;
use crate::path::{Path as Course, PathError};
use crate::path_follower::PathFollowerParams;
use crate::road::{IsoClass, RandomRoadParams, Road, Roughness};
use crate::speed::LongitudinalParams;

/// Why a scenario could not be read or used.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: String,
        /// The cause.
        source: std::io::Error,
    },
    /// TOML syntax error, unknown key, or a value of the wrong type; the
    /// message gives line, column, key and the expected values.
    #[error("{file}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// The parser's message.
        message: String,
    },
    /// A value out of range, a missing key, or a key that does not apply.
    #[error("{file}{}: `{key}`: expected {expected}, found {found}", line.map(|l| format!(":{l}")).unwrap_or_default())]
    Invalid {
        /// The file.
        file: String,
        /// 1-based line of the key (or of its table when the key is not in
        /// the file), when known.
        line: Option<usize>,
        /// Dotted key path, e.g. `sim.duration`.
        key: String,
        /// What a valid value looks like.
        expected: String,
        /// What was found.
        found: String,
    },
}

impl ScenarioError {
    /// The dotted key of an [`ScenarioError::Invalid`] error.
    pub fn key(&self) -> Option<&str> {
        match self {
            Self::Invalid { key, .. } => Some(key),
            _ => None,
        }
    }

    /// The message without the file and line, on one line: for settings
    /// that came from somewhere else than a file (a sweep's axis values,
    /// a Python call's arguments), whose caller names the origin itself.
    pub fn message(&self) -> String {
        let text = match self {
            Self::Invalid {
                key,
                expected,
                found,
                ..
            } => format!("`{key}`: expected {expected}, found {found}"),
            Self::Parse { message, .. } => message.clone(),
            Self::Io { source, .. } => format!("cannot read: {source}"),
        };
        text.split_whitespace().collect::<Vec<_>>().join(" ")
    }
}

/// `"rk4"`, `"dopri5"` or `"implicit"` ([`IntegratorKind::from_name`]).
fn integrator_kind<'de, D: serde::Deserializer<'de>>(d: D) -> Result<IntegratorKind, D::Error> {
    let name = String::deserialize(d)?;
    IntegratorKind::from_name(&name)
        .ok_or_else(|| serde::de::Error::unknown_variant(&name, IntegratorKind::NAMES))
}

/// `\[sim\]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimSection {
    /// Simulated time \[s\]; > 0.
    pub duration: f64,
    /// Integration step \[s\] (RK4) or first trial step (adaptive). Default
    /// 1e-3; at most `duration`.
    #[serde(default = "default_step")]
    pub step: f64,
    /// Method. Default `rk4`.
    #[serde(default, deserialize_with = "integrator_kind")]
    pub integrator: IntegratorKind,
    /// Control tick \[s\]. Default: `step`.
    #[serde(default)]
    pub tick: Option<f64>,
    /// Relative tolerance (adaptive methods). Default 1e-6.
    #[serde(default = "default_rtol")]
    pub rtol: f64,
    /// Absolute tolerance (adaptive methods). Default 1e-8.
    #[serde(default = "default_atol")]
    pub atol: f64,
    /// Largest step (adaptive methods) \[s\]. Default none.
    #[serde(default)]
    pub max_step: Option<f64>,
    /// Most steps per tick (adaptive methods). Default 100000.
    #[serde(default = "default_max_steps")]
    pub max_steps: usize,
    /// Seed of the sensor noise (and of the road if `\[road\]` has none).
    /// Default 0.
    #[serde(default)]
    pub seed: u64,
}

fn default_step() -> f64 {
    1e-3
}
fn default_rtol() -> f64 {
    1e-6
}
fn default_atol() -> f64 {
    1e-8
}
fn default_max_steps() -> usize {
    100_000
}

/// `\[initial\]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSection {
    /// Initial forward speed \[m/s\]; >= 0.
    pub speed: f64,
}

/// Kind of hand-wheel profile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SteerKind {
    /// No steering.
    #[default]
    None,
    /// Ramp and hold.
    Ramp,
    /// Smoothed step.
    Step,
    /// Sine.
    Sine,
    /// Sine with dwell (FMVSS 126).
    SineWithDwell,
    /// Slowly increasing steer at a constant rate.
    ConstantRate,
    /// Linear sine sweep.
    Chirp,
    /// A table of (time, angle) rows, inline or from a CSV file.
    Table,
}

/// `\[driver.steer\]`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SteerSection {
    /// Profile kind. Default `none`.
    #[serde(default)]
    pub kind: SteerKind,
    /// Hand-wheel amplitude \[deg, left positive\].
    pub amplitude_deg: Option<f64>,
    /// Start time \[s\]. Default 0.
    pub start: Option<f64>,
    /// Ramp duration \[s\] (ramp).
    pub duration: Option<f64>,
    /// Transition time \[s\] (step). Default 0.05.
    pub transition: Option<f64>,
    /// Frequency \[Hz\] (sine, sine with dwell).
    pub frequency: Option<f64>,
    /// Dwell \[s\] (sine with dwell).
    pub dwell: Option<f64>,
    /// Rate \[deg/s, sign = direction\] (constant rate).
    pub rate_deg_s: Option<f64>,
    /// Largest angle \[deg\] (constant rate).
    pub max_deg: Option<f64>,
    /// Start frequency \[Hz\] (chirp).
    pub f0: Option<f64>,
    /// End frequency \[Hz\] (chirp).
    pub f1: Option<f64>,
    /// CSV file `time_s,angle_deg` (table), relative to the scenario.
    pub file: Option<String>,
    /// Inline rows \[\[time s, angle deg\], ...\] (table).
    pub rows: Option<Vec<(f64, f64)>>,
}

/// `\[driver.path\]`: closed-loop steering along a path: exactly one of
/// `points`, `file` and `course`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathSection {
    /// The path's points \[\[x m, y m\], ...\] in the vehicle's start frame.
    pub points: Option<Vec<(f64, f64)>>,
    /// A CSV file of `x_m,y_m` rows (a header line first), relative to the
    /// scenario.
    pub file: Option<String>,
    /// A standard course: `"iso3888-1"` (double lane change) or
    /// `"iso3888-2"` (obstacle avoidance), laid out ahead of the car
    /// ([`crate::course`]); the path is the driver's line through its cones.
    pub course: Option<String>,
    /// The vehicle width `b` the course's lanes are laid out for \[m\]
    /// (course only). Default: the car's own width, track + 0.25 m
    /// ([`crate::course::Footprint::from_geometry`]). A larger value widens
    /// the lanes (an easier course), a smaller one narrows them until the
    /// car cannot pass.
    pub vehicle_width: Option<f64>,
    /// Distance from the car's start (its cg) to the course's entry line
    /// \[m\] (course only; >= 0). Default [`crate::course::LEAD_IN`] = 60
    /// m: the straight run-up in which the speed hold and the path follower
    /// settle; a short one starts the car unsettled at the cones.
    pub entry: Option<f64>,
    /// `\[driver.path.follower\]`: the steering law's settings.
    #[serde(default)]
    pub follower: PathFollowerParams,
}

/// `\[driver\]`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriverSection {
    /// The hand-wheel angle profile.
    #[serde(default)]
    pub steer: SteerSection,
    /// `\[driver.speed\]`: speed hold, throttle release, brake pedal,
    /// drive torque per wheel; absent = the car coasts.
    pub speed: Option<LongitudinalParams>,
    /// `\[driver.path\]`: the path follower; absent = open-loop steering.
    pub path: Option<PathSection>,
}

/// Kind of road.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RoadKind {
    /// Flat.
    #[default]
    Smooth,
    /// Random ISO 8608 profile.
    Random,
}

/// `\[road\]`; the optional values default as in [`RandomRoadParams`].
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoadSection {
    /// Kind. Default `smooth`.
    #[serde(default)]
    pub kind: RoadKind,
    /// Seed of the profile. Default `sim.seed`.
    pub seed: Option<u64>,
    /// ISO 8608 class, "A" to "H".
    pub iso_class: Option<IsoClass>,
    /// Gd(n0) \[m^3\].
    pub gd0: Option<f64>,
    /// RMS road velocity \[m/s\] at `initial.speed`.
    pub rms_velocity: Option<f64>,
    /// Target RMS vertical acceleration of the cg \[m/s^2\] over the run:
    /// the road level is calibrated against the vehicle by pilot runs of
    /// the same scenario (see
    /// [`crate::vehicle_plant::simulation_from_scenario`]).
    pub rms_cg_acceleration: Option<f64>,
    /// PSD waviness \[-\].
    pub waviness: Option<f64>,
    /// Lowest spatial frequency \[cycles/m\].
    pub n_min: Option<f64>,
    /// Highest spatial frequency \[cycles/m\].
    pub n_max: Option<f64>,
    /// Number of sinusoids.
    pub components: Option<usize>,
    /// Left-right correlation \[-\].
    pub correlation: Option<f64>,
    /// Slope table spacing \[m\].
    pub grid_spacing: Option<f64>,
}

/// Suspension control mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SuspensionMode {
    /// No actuator force.
    #[default]
    Passive,
    /// Skyhook damping.
    Skyhook,
}

/// Yaw control mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum YawMode {
    /// No yaw control.
    #[default]
    None,
    /// PI through the steering motor.
    Steer,
    /// PI through differential braking.
    Brake,
}

/// `\[control\]`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlSection {
    /// Suspension mode. Default `passive`.
    #[serde(default)]
    pub suspension: SuspensionMode,
    /// Yaw mode. Default `none`.
    #[serde(default)]
    pub yaw: YawMode,
    /// `\[control.skyhook\]`.
    #[serde(default)]
    pub skyhook: SkyhookParams,
    /// `\[control.steer\]`.
    #[serde(default)]
    pub steer: SteerYawParams,
    /// `\[control.brake\]`.
    #[serde(default)]
    pub brake: BrakeYawParams,
}

/// `\[output\]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSection {
    /// Row interval \[s\]. Default 0.01.
    #[serde(default = "default_interval")]
    pub interval: f64,
    /// Extra columns after the standard ones.
    #[serde(default)]
    pub columns: Vec<String>,
}

fn default_interval() -> f64 {
    0.01
}

impl Default for OutputSection {
    fn default() -> Self {
        Self {
            interval: default_interval(),
            columns: Vec::new(),
        }
    }
}

/// A parsed, validated scenario.
///
/// ```
/// use bondsim_drive::scenario::Scenario;
/// let sc = Scenario::parse_str(
///     "[sim]\nduration = 2.0\n[initial]\nspeed = 12.5\n",
///     "inline.toml",
/// ).unwrap();
/// assert_eq!(sc.sim.duration, 2.0);
/// let err = Scenario::parse_str("[sim]\nduration = -1\n[initial]\nspeed = 1\n", "bad.toml")
///     .unwrap_err();
/// assert_eq!(err.key(), Some("sim.duration"));
/// assert!(err.to_string().starts_with("bad.toml"));
/// ```
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// `\[sim\]`.
    pub sim: SimSection,
    /// `\[initial\]`.
    pub initial: InitialSection,
    /// `\[driver\]`.
    #[serde(default)]
    pub driver: DriverSection,
    /// `\[road\]`.
    #[serde(default)]
    pub road: RoadSection,
    /// `\[control\]`.
    #[serde(default)]
    pub control: ControlSection,
    /// `\[sensors.<output name>\]`.
    #[serde(default)]
    pub sensors: BTreeMap<String, SensorConfig>,
    /// `\[vehicle\]`, left to the vehicle crate.
    #[serde(default)]
    pub vehicle: toml::Table,
    /// `\[output\]`.
    #[serde(default)]
    pub output: OutputSection,
    /// The file it was read from, if any.
    #[serde(skip)]
    pub source: Option<PathBuf>,
    /// The name [`Scenario::parse_str`] was given for the text (usually its
    /// file), for messages when there is no [`Scenario::source`].
    #[serde(skip)]
    pub origin: Option<String>,
    /// Line of every key and table header written in the text, by dotted
    /// path (empty for a scenario built in code).
    #[serde(skip)]
    pub lines: KeyLines,
}

/// 1-based lines of the keys of a TOML text, by dotted path (`sim`,
/// `sim.duration`, `sensors.yaw_rate.delay`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct KeyLines(BTreeMap<String, usize>);

impl KeyLines {
    /// Every key of `text` (which must parse as TOML; otherwise empty).
    pub fn of(text: &str) -> Self {
        let mut map = BTreeMap::new();
        if let Ok(doc) = toml::de::DeTable::parse(text) {
            let starts: Vec<usize> = std::iter::once(0)
                .chain(text.match_indices('\n').map(|(i, _)| i + 1))
                .collect();
            let line = |offset: usize| starts.partition_point(|&s| s <= offset);
            fn walk(
                t: &toml::de::DeTable<'_>,
                prefix: &str,
                line: &dyn Fn(usize) -> usize,
                map: &mut BTreeMap<String, usize>,
            ) {
                for (k, v) in t.iter() {
                    let path = if prefix.is_empty() {
                        k.get_ref().to_string()
                    } else {
                        format!("{prefix}.{}", k.get_ref())
                    };
                    map.insert(path.clone(), line(k.span().start));
                    if let toml::de::DeValue::Table(inner) = v.get_ref() {
                        walk(inner, &path, line, map);
                    }
                }
            }
            walk(doc.get_ref(), "", &line, &mut map);
        }
        Self(map)
    }

    /// The line of `key`, or of the nearest enclosing table written in the
    /// text.
    pub fn line(&self, key: &str) -> Option<usize> {
        let mut k = key;
        loop {
            if let Some(&l) = self.0.get(k) {
                return Some(l);
            }
            k = &k[..k.rfind('.')?];
        }
    }

    /// Whether `key` (a key or a table) is written in the text.
    pub fn has(&self, key: &str) -> bool {
        self.0.contains_key(key)
    }
}

/// A scenario's standard course laid out for its vehicle
/// ([`Scenario::course`]).
#[derive(Debug, Clone)]
pub struct CourseSetup {
    /// The lanes and cones, in course coordinates (entry line at x = 0).
    pub layout: Layout,
    /// The car's body in the ground plane (the cones it strikes).
    pub footprint: Footprint,
    /// The driver's line, in the vehicle's start frame (course x + the
    /// run-up `line.lead_in`).
    pub line: CoursePath,
}

/// Everything [`crate::closed_loop::from_parts`] needs besides the
/// plant and its initial state.
pub struct ScenarioParts {
    /// Run settings.
    pub config: SimConfig,
    /// The vehicle's dimensions the parts were built for.
    pub geometry: VehicleGeometry,
    /// The controllers selected in `\[control\]`.
    pub controllers: Vec<Box<dyn Controller>>,
    /// Sensor settings.
    pub sensors: SensorSuite,
    /// The road.
    pub road: Road,
    /// The driver's hand-wheel profile.
    pub driver: SteerProfile,
    /// `\[driver.speed\]`, if written.
    pub speed: Option<LongitudinalParams>,
    /// `\[driver.path\]`: the path and the follower's settings, if written.
    pub path: Option<(std::sync::Arc<Course>, PathFollowerParams)>,
    /// `\[initial\] speed` \[m/s\], for the plant's initial state.
    pub initial_speed: f64,
    /// The held speed \[m/s\] of the yaw controller's neutral-steer
    /// reference (its `reference_speed` resolved against the initial
    /// speed), or `None` for the measured speed (also without yaw control).
    /// The driver feed's `yaw_rate_ref` signal, and so the trace column,
    /// uses it: the column is what the yaw controller tracks.
    pub reference_speed: Option<f64>,
}

impl std::fmt::Debug for ScenarioParts {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ScenarioParts")
            .field("config", &self.config)
            .field(
                "controllers",
                &self
                    .controllers
                    .iter()
                    .map(|c| c.name().to_string())
                    .collect::<Vec<_>>(),
            )
            .field("sensors", &self.sensors)
            .field("driver", &self.driver)
            .field("initial_speed", &self.initial_speed)
            .field("reference_speed", &self.reference_speed)
            .finish_non_exhaustive()
    }
}

struct Ctx<'a> {
    file: &'a str,
    lines: &'a KeyLines,
}

impl Ctx<'_> {
    fn invalid(&self, key: &str, expected: &str, found: impl ToString) -> ScenarioError {
        let mut found = found.to_string();
        // A number written out in full (5e-324 is 327 characters) is shown
        // in exponent form.
        if found.len() > 24
            && let Ok(v) = found.parse::<f64>()
        {
            found = ranges::num(v);
        }
        ScenarioError::Invalid {
            file: self.file.to_string(),
            line: self.lines.line(key),
            key: key.to_string(),
            expected: expected.to_string(),
            found,
        }
    }

    fn param(&self, prefix: &str, e: ParamError) -> ScenarioError {
        let e = e.prefixed(prefix);
        self.invalid(&e.key, e.expected, e.found)
    }

    fn positive(&self, key: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.invalid(key, "a finite number > 0", v))
        }
    }

    fn unused(&self, key: &str, present: bool, kind: &str) -> Result<(), ScenarioError> {
        if present {
            Err(self.invalid(key, &format!("no such key for {kind}"), "a value"))
        } else {
            Ok(())
        }
    }

    fn required(&self, key: &str, v: Option<f64>, kind: &str) -> Result<f64, ScenarioError> {
        v.ok_or_else(|| self.invalid(key, &format!("a value (required for {kind})"), "nothing"))
    }
}

impl Scenario {
    /// Parses and validates TOML `text`; `file` names it in errors.
    pub fn parse_str(text: &str, file: &str) -> Result<Self, ScenarioError> {
        Self::parse_from(text, file, None)
    }

    /// The yaw controllers' tables `[control.steer]` and `[control.brake]`
    /// of a file that is not a scenario (a test file of `bondsim test`, the
    /// controller keys of a procedure sweep's run), checked exactly as a
    /// scenario's: the parameters' own checks, a period that is a whole
    /// multiple of the 1 ms tick of the test procedures, the possible
    /// ranges. The file's other tables are ignored; inside `[control]` only
    /// `steer` and `brake` may appear. Errors name `file`, the key and its
    /// line in `text`; values outside their plausible range come back as
    /// warnings. An absent table is the controller's defaults.
    ///
    /// ```
    /// use bondsim_drive::scenario::Scenario;
    /// let text = "[test]\nprocedure = \"iso4138\"\n[control.steer]\nki = 500.0\n";
    /// let (steer, brake, warnings) = Scenario::yaw_controls_of(text, "t.toml").unwrap();
    /// assert_eq!((steer.ki, steer.kp, brake.ki), (500.0, 100.0, 3000.0));
    /// assert!(warnings.is_empty());
    /// let bad = "[control.steer]\nki = -1.0\n";
    /// let e = Scenario::yaw_controls_of(bad, "t.toml").unwrap_err().to_string();
    /// assert!(e.starts_with("t.toml:2: `control.steer.ki`"), "{e}");
    /// ```
    pub fn yaw_controls_of(
        text: &str,
        file: &str,
    ) -> Result<(SteerYawParams, BrakeYawParams, Vec<ranges::ScenarioWarning>), ScenarioError> {
        let lines = KeyLines::of(text);
        let parse = |line: Option<usize>, message: String| ScenarioError::Parse {
            file: match line {
                Some(l) => format!("{file}:{l}"),
                None => file.to_string(),
            },
            message,
        };
        let table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| parse(None, plain_message(e.to_string().trim_end())))?;
        let mut steer = SteerYawParams::default();
        let mut brake = BrakeYawParams::default();
        if let Some(control) = table.get("control") {
            let Some(control) = control.as_table() else {
                return Err(parse(
                    lines.line("control"),
                    "`control`: expected a table (`[control.steer]`, `[control.brake]`)".into(),
                ));
            };
            for (name, value) in control {
                let key = format!("control.{name}");
                let Some(t) = value
                    .as_table()
                    .filter(|_| name == "steer" || name == "brake")
                else {
                    return Err(parse(
                        lines.line(&key),
                        format!(
                            "`{key}`: expected `[control.steer]` or `[control.brake]` (a test has no suspension or yaw mode of its own)"
                        ),
                    ));
                };
                // Key by key, so that a misspelt key or a wrong type names
                // itself and its line.
                for (k, v) in t {
                    let one: toml::Table = std::iter::once((k.clone(), v.clone())).collect();
                    let checked = if name == "steer" {
                        toml::Value::Table(one).try_into::<SteerYawParams>().err()
                    } else {
                        toml::Value::Table(one).try_into::<BrakeYawParams>().err()
                    };
                    if let Some(e) = checked {
                        let full = format!("{key}.{k}");
                        return Err(parse(
                            lines.line(&full),
                            format!("`{full}`: {}", plain_message(e.to_string().trim_end())),
                        ));
                    }
                }
                let whole = toml::Value::Table(t.clone());
                let wrong = |e: toml::de::Error| {
                    parse(
                        lines.line(&key),
                        format!("`{key}`: {}", plain_message(e.to_string().trim_end())),
                    )
                };
                if name == "steer" {
                    steer = whole.try_into().map_err(wrong)?;
                } else {
                    brake = whole.try_into().map_err(wrong)?;
                }
            }
        }
        let mut sc = Scenario::parse_str(
            "[sim]\nduration = 1.0\nstep = 0.001\n[initial]\nspeed = 10.0\n",
            file,
        )?;
        sc.control.steer = steer;
        sc.control.brake = brake;
        // Both tables are checked whether written or not (the defaults pass).
        sc.control.yaw = YawMode::Steer;
        sc.lines = lines;
        let cx = Ctx {
            file,
            lines: &sc.lines,
        };
        sc.check_controls(&cx)?;
        sc.control.yaw = YawMode::Brake;
        sc.check_controls(&cx)?;
        sc.check_possible(&cx)?;
        let warnings = sc
            .warnings()
            .into_iter()
            .filter(|w| w.key.starts_with("control."))
            .collect();
        Ok((sc.control.steer, sc.control.brake, warnings))
    }

    /// Parses and validates with the source file known, so files the
    /// scenario names (a path or steering table) resolve against it.
    fn parse_from(text: &str, file: &str, source: Option<&Path>) -> Result<Self, ScenarioError> {
        let mut sc: Scenario = toml::from_str(text).map_err(|e| {
            // A file with no key at all (empty, or only comments).
            let table = text.parse::<toml::Table>().ok();
            let empty = table.as_ref().is_some_and(toml::Table::is_empty);
            // Another of bondsim's files given where a scenario belongs.
            let other = table.as_ref().and_then(|t| {
                if t.contains_key("sweep") {
                    Some("; this is a sweep file: run it with `bondsim sweep FILE --out DIR`")
                } else if t.contains_key("test") {
                    Some("; this is a test file: run it with `bondsim test FILE`")
                } else {
                    None
                }
            });
            let message = if empty {
                "the file has no settings; a scenario needs at least `[sim] duration` and `[initial] speed` (see docs/scenario-format.md)".to_string()
            } else {
                format!(
                    "{}{}",
                    plain_message(e.to_string().trim_end()),
                    other.unwrap_or_default()
                )
            };
            ScenarioError::Parse {
                file: file.to_string(),
                message,
            }
        })?;
        sc.lines = KeyLines::of(text);
        sc.source = source.map(Path::to_path_buf);
        sc.origin = Some(file.to_string());
        sc.validate_as(file)?;
        // What the user wrote (code may add a standard column, as a sweep's
        // metrics do).
        sc.check_columns(&Ctx {
            file,
            lines: &sc.lines,
        })?;
        Ok(sc)
    }

    /// Reads, parses and validates a scenario file.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let file = path.display().to_string();
        // A regular file of at most 64 MiB: `/dev/zero` or a folder is
        // refused instead of read until memory runs out.
        let text =
            bondsim_engine::source::read_text(path, bondsim_engine::source::DEFAULT_MAX_BYTES)
                .map_err(|e| ScenarioError::Io {
                    file: file.clone(),
                    source: std::io::Error::other(e.reason()),
                })?;
        Self::parse_from(&text, &file, Some(path))
    }

    /// The file name used in messages: the file it was read from, else the
    /// name given to [`Scenario::parse_str`], else `<scenario>` (built in
    /// code).
    pub fn label(&self) -> String {
        match (&self.source, &self.origin) {
            (Some(p), _) => p.display().to_string(),
            (None, Some(o)) => o.clone(),
            (None, None) => "<scenario>".to_string(),
        }
    }

    /// A path given relative to the scenario file (as `\[vehicle\] file` may
    /// be), resolved against the file's directory.
    pub fn resolve(&self, relative: &str) -> PathBuf {
        let p = Path::new(relative);
        match (&self.source, p.is_absolute()) {
            (Some(src), false) => src.parent().unwrap_or(Path::new("")).join(p),
            _ => p.to_path_buf(),
        }
    }

    /// The control tick \[s\]: `sim.tick`, or `sim.step` when unset.
    pub fn tick(&self) -> f64 {
        self.sim.tick.unwrap_or(self.sim.step)
    }

    /// Checks every value; `parse_str` and `from_file` call it.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.validate_as(&self.label())
    }

    fn validate_as(&self, file: &str) -> Result<(), ScenarioError> {
        let cx = Ctx {
            file,
            lines: &self.lines,
        };
        self.settings(&cx)?;
        self.steer_profile(&cx)?;
        self.path(&cx, None)?;
        if let Some(sp) = &self.driver.speed {
            sp.validate().map_err(|e| cx.param("driver.speed", e))?;
        }
        self.road_params(&cx)?;
        self.check_controls(&cx)?;
        let tick = self.tick();
        for (name, cfg) in &self.sensors {
            cfg.validate(tick)
                .map_err(|e| cx.param(&format!("sensors.{name}"), e))?;
        }
        let iv = cx.positive("output.interval", self.output.interval)?;
        if integer_ratio(iv, tick).is_none() {
            return Err(cx.invalid("output.interval", "a whole multiple of the tick", iv));
        }
        self.check_possible(&cx)
    }

    /// Every numeric key the run uses (or the file writes) with its value,
    /// by dotted key: what the plausible ranges
    /// ([`ranges::RANGES`]) are checked on.
    pub fn numeric_values(&self) -> Vec<(String, f64)> {
        let mut v: Vec<(String, f64)> = Vec::new();
        let mut push = |k: &str, x: f64| v.push((k.to_string(), x));
        let s = &self.sim;
        let written = |k: &str| self.lines.has(k);
        push("sim.duration", s.duration);
        push("sim.step", s.step);
        if let Some(t) = s.tick {
            push("sim.tick", t);
        }
        let adaptive = s.integrator != IntegratorKind::Rk4;
        if adaptive || written("sim.rtol") {
            push("sim.rtol", s.rtol);
        }
        if adaptive || written("sim.atol") {
            push("sim.atol", s.atol);
        }
        if let Some(m) = s.max_step {
            push("sim.max_step", m);
        }
        push("sim.max_steps", s.max_steps as f64);
        push("initial.speed", self.initial.speed);
        let st = &self.driver.steer;
        for (k, x) in [
            ("amplitude_deg", st.amplitude_deg),
            ("start", st.start),
            ("duration", st.duration),
            ("transition", st.transition),
            ("frequency", st.frequency),
            ("dwell", st.dwell),
            ("rate_deg_s", st.rate_deg_s),
            ("max_deg", st.max_deg),
            ("f0", st.f0),
            ("f1", st.f1),
        ] {
            if let Some(x) = x {
                push(&format!("driver.steer.{k}"), x);
            }
        }
        // Tables: the extremes of each column (of the rows written inline,
        // or of the file's rows, when it reads; its own checks report a
        // file that does not).
        let file_rows = |f: &Option<String>| {
            f.as_ref()
                .and_then(|f| read_table(&self.resolve(f)).ok())
                .and_then(|text| crate::driver::csv_pairs(&text).ok())
        };
        if let Some(rows) = &st.rows {
            for (k, x) in column_extremes("driver.steer.rows", rows, ["time", "angle_deg"]) {
                push(&k, x);
            }
        }
        if let Some(rows) = file_rows(&st.file) {
            for (k, x) in column_extremes("driver.steer.file", &rows, ["time", "angle_deg"]) {
                push(&k, x);
            }
        }
        if let Some(sp) = &self.driver.speed {
            for (k, x) in column_extremes("driver.speed.schedule", &sp.schedule, ["time", "speed"])
            {
                push(&k, x);
            }
            for (k, x) in [
                ("kp", Some(sp.kp)),
                ("ki", Some(sp.ki)),
                ("max_torque", Some(sp.max_torque)),
                ("front_share", Some(sp.front_share)),
                ("release_time", sp.release_time),
                ("release_x", sp.release_x),
                ("brake_torque", Some(sp.brake_torque)),
                ("brake_from", Some(sp.brake_from)),
                ("brake_front_share", Some(sp.brake_front_share)),
                ("stick_speed", Some(sp.stick_speed)),
                ("brake_current", Some(sp.brake_current)),
            ] {
                if let Some(x) = x {
                    push(&format!("driver.speed.{k}"), x);
                }
            }
            for &t in &sp.wheel_torque {
                push("driver.speed.wheel_torque", t);
            }
        }
        if let Some(ps) = &self.driver.path {
            if let Some(points) = &ps.points {
                for (k, x) in column_extremes("driver.path.points", points, ["x", "y"]) {
                    push(&k, x);
                }
            }
            if let Some(points) = file_rows(&ps.file) {
                for (k, x) in column_extremes("driver.path.file", &points, ["x", "y"]) {
                    push(&k, x);
                }
            }
            for (k, x) in [("vehicle_width", ps.vehicle_width), ("entry", ps.entry)] {
                if let Some(x) = x {
                    push(&format!("driver.path.{k}"), x);
                }
            }
            let f = &ps.follower;
            for (k, x) in [
                ("preview_time", f.preview_time),
                ("preview_distance", f.preview_distance),
                ("lateral_gain", f.lateral_gain),
                ("soft_speed", f.soft_speed),
                ("integral_gain", f.integral_gain),
                ("integral_limit", f.integral_limit),
                ("understeer_gradient", f.understeer_gradient),
                ("feedforward_time", f.feedforward_time),
                ("servo_time_constant", f.servo_time_constant),
                ("max_rate", f.max_rate),
                ("max_angle", f.max_angle),
                ("sideslip_weight", f.sideslip_weight),
                ("curvature_compensation", f.curvature_compensation),
            ] {
                push(&format!("driver.path.follower.{k}"), x);
            }
        }
        let r = &self.road;
        for (k, x) in [
            ("gd0", r.gd0),
            ("rms_velocity", r.rms_velocity),
            ("rms_cg_acceleration", r.rms_cg_acceleration),
            ("waviness", r.waviness),
            ("n_min", r.n_min),
            ("n_max", r.n_max),
            ("components", r.components.map(|c| c as f64)),
            ("correlation", r.correlation),
            ("grid_spacing", r.grid_spacing),
        ] {
            if let Some(x) = x {
                push(&format!("road.{k}"), x);
            }
        }
        let c = &self.control;
        if c.suspension == SuspensionMode::Skyhook || written("control.skyhook") {
            push("control.skyhook.damping", c.skyhook.damping);
            push("control.skyhook.force_limit", c.skyhook.force_limit);
            push("control.skyhook.period", c.skyhook.period);
        }
        if c.yaw == YawMode::Steer || written("control.steer") {
            let p = &c.steer;
            push("control.steer.kp", p.kp);
            push("control.steer.ki", p.ki);
            push("control.steer.current_limit", p.current_limit);
            push("control.steer.period", p.period);
            if let ReferenceSpeed::Fixed(u) = p.reference_speed {
                push("control.steer.reference_speed", u);
            }
        }
        if c.yaw == YawMode::Brake || written("control.brake") {
            let p = &c.brake;
            push("control.brake.kp", p.kp);
            push("control.brake.ki", p.ki);
            push("control.brake.current_limit", p.current_limit);
            push("control.brake.slip_limit", p.slip_limit);
            push("control.brake.deadband", p.deadband);
            push("control.brake.period", p.period);
            if let ReferenceSpeed::Fixed(u) = p.reference_speed {
                push("control.brake.reference_speed", u);
            }
        }
        for (name, cfg) in &self.sensors {
            for (k, x) in [
                ("sample_period", cfg.sample_period),
                ("noise_std", cfg.noise_std),
                ("bias", cfg.bias),
                ("lag", cfg.lag),
                ("delay", cfg.delay),
                ("quantum", cfg.quantum),
            ] {
                push(&format!("sensors.{name}.{k}"), x);
            }
        }
        push("output.interval", self.output.interval);
        v
    }

    /// A value outside its possible range ([`ranges`]): an error.
    fn check_possible(&self, cx: &Ctx) -> Result<(), ScenarioError> {
        for (key, v) in self.numeric_values() {
            // `inf` passed the parser's checks only where it means "no
            // limit" (a force or current limit).
            let Some(range) = ranges::range(&key).filter(|_| v != f64::INFINITY) else {
                continue;
            };
            if let Some((lo, hi)) = range.possible_range().filter(|_| !range.possible(v)) {
                return Err(cx.invalid(
                    &key,
                    &format!(
                        "a value in the possible range {} of a road-vehicle run (plausible: {}, {}; see docs/scenario-format.md)",
                        range.describe(lo, hi),
                        range.describe(range.lo, range.hi),
                        range.why
                    ),
                    ranges::num(v),
                ));
            }
        }
        Ok(())
    }

    /// Every value outside its plausible range ([`ranges::RANGES`]), in
    /// key order: accepted, but worth a warning with the run.
    ///
    /// ```
    /// use bondsim_drive::scenario::Scenario;
    /// let sc = Scenario::parse_str("[sim]\nduration = 1\n[initial]\nspeed = 100\n", "fast.toml")
    ///     .unwrap();
    /// let w = sc.warnings();
    /// assert_eq!(w[0].key, "initial.speed");
    /// assert!(w[0].to_string().starts_with("fast.toml:4: `initial.speed` = 100 m/s"));
    /// ```
    pub fn warnings(&self) -> Vec<ranges::ScenarioWarning> {
        let file = self.label();
        self.numeric_values()
            .into_iter()
            .filter_map(|(key, value)| {
                let range = ranges::range(&key).filter(|_| value != f64::INFINITY)?;
                (!range.plausible(value)).then(|| ranges::ScenarioWarning {
                    file: file.clone(),
                    line: self.lines.line(&key),
                    key,
                    value,
                    range: *range,
                })
            })
            .collect()
    }

    /// `output.columns` as written in a file: names of signals (checked
    /// against the plant when the run is set up). A standard column or a
    /// name given twice names the same signal and is written once; an empty
    /// name is an error.
    fn check_columns(&self, cx: &Ctx) -> Result<(), ScenarioError> {
        if self.output.columns.iter().any(|c| c.trim().is_empty()) {
            return Err(cx.invalid("output.columns", "signal names", "an empty name"));
        }
        Ok(())
    }

    fn settings(&self, cx: &Ctx) -> Result<(f64, f64, IntegratorSettings), ScenarioError> {
        let s = &self.sim;
        let duration = cx.positive("sim.duration", s.duration)?;
        let step = cx.positive("sim.step", s.step)?;
        if step > duration {
            return Err(cx.invalid("sim.step", "a step no longer than sim.duration", step));
        }
        let tick = cx.positive("sim.tick", self.tick())?;
        if tick > duration {
            return Err(cx.invalid("sim.tick", "a tick no longer than sim.duration", tick));
        }
        let settings = IntegratorSettings {
            kind: s.integrator,
            step,
            rtol: s.rtol,
            atol: s.atol,
            max_step: s.max_step.unwrap_or(f64::INFINITY),
            max_steps: s.max_steps,
        };
        settings.validate().map_err(|e| cx.param("sim", e.into()))?;
        let size = SimConfig {
            duration,
            tick,
            integrator: settings,
            output: standard_output(self.output.interval, &self.output.columns),
            ..SimConfig::default()
        };
        check_size(&size, 0).map_err(|e| {
            if e.key == "duration" && duration <= 1e5 {
                // A plausible duration: the tick (or the step it defaults
                // to) is what is too small.
                let key = if s.tick.is_some() {
                    "sim.tick"
                } else {
                    "sim.step"
                };
                return cx.invalid(
                    key,
                    "a control tick of at least sim.duration / 1e8 (the tick defaults to sim.step)",
                    tick,
                );
            }
            let prefix = if e.key.starts_with("output") {
                ""
            } else {
                "sim"
            };
            cx.param(prefix, e)
        })?;
        let v = self.initial.speed;
        if !(v.is_finite() && v >= 0.0) {
            return Err(cx.invalid("initial.speed", "a finite speed >= 0 m/s", v));
        }
        Ok((duration, tick, settings))
    }

    fn steer_profile(&self, cx: &Ctx) -> Result<SteerProfile, ScenarioError> {
        let st = &self.driver.steer;
        let key = |k: &str| format!("driver.steer.{k}");
        let deg = |v: f64| v.to_radians();
        let wrap = |r: Result<SteerProfile, ParamError>| r.map_err(|e| cx.param("driver.steer", e));
        let present = [
            ("amplitude_deg", st.amplitude_deg.is_some()),
            ("start", st.start.is_some()),
            ("duration", st.duration.is_some()),
            ("transition", st.transition.is_some()),
            ("frequency", st.frequency.is_some()),
            ("dwell", st.dwell.is_some()),
            ("rate_deg_s", st.rate_deg_s.is_some()),
            ("max_deg", st.max_deg.is_some()),
            ("f0", st.f0.is_some()),
            ("f1", st.f1.is_some()),
            ("file", st.file.is_some()),
            ("rows", st.rows.is_some()),
        ];
        let kind_name = format!(
            "kind = \"{}\"",
            match st.kind {
                SteerKind::None => "none",
                SteerKind::Ramp => "ramp",
                SteerKind::Step => "step",
                SteerKind::Sine => "sine",
                SteerKind::SineWithDwell => "sine_with_dwell",
                SteerKind::ConstantRate => "constant_rate",
                SteerKind::Chirp => "chirp",
                SteerKind::Table => "table",
            }
        );
        // Every key the kind does not use must be absent.
        let only = |allowed: &[&str]| -> Result<(), ScenarioError> {
            for (k, p) in present {
                if !allowed.contains(&k) {
                    cx.unused(&key(k), p, &kind_name)?;
                }
            }
            Ok(())
        };
        match st.kind {
            SteerKind::None => {
                only(&[])?;
                Ok(SteerProfile::none())
            }
            SteerKind::Ramp => {
                cx.unused(
                    &key("transition"),
                    st.transition.is_some(),
                    "kind = \"ramp\"",
                )?;
                cx.unused(&key("frequency"), st.frequency.is_some(), "kind = \"ramp\"")?;
                only(&["amplitude_deg", "duration", "start"])?;
                let a = cx.required(&key("amplitude_deg"), st.amplitude_deg, "kind = \"ramp\"")?;
                let d = cx.required(&key("duration"), st.duration, "kind = \"ramp\"")?;
                wrap(SteerProfile::ramp(deg(a), st.start.unwrap_or(0.0), d))
            }
            SteerKind::Step => {
                cx.unused(&key("duration"), st.duration.is_some(), "kind = \"step\"")?;
                cx.unused(&key("frequency"), st.frequency.is_some(), "kind = \"step\"")?;
                only(&["amplitude_deg", "transition", "start"])?;
                let a = cx.required(&key("amplitude_deg"), st.amplitude_deg, "kind = \"step\"")?;
                wrap(SteerProfile::step(
                    deg(a),
                    st.start.unwrap_or(0.0),
                    st.transition.unwrap_or(DEFAULT_STEP_TRANSITION),
                ))
            }
            SteerKind::Sine => {
                cx.unused(&key("duration"), st.duration.is_some(), "kind = \"sine\"")?;
                cx.unused(
                    &key("transition"),
                    st.transition.is_some(),
                    "kind = \"sine\"",
                )?;
                let a = cx.required(&key("amplitude_deg"), st.amplitude_deg, "kind = \"sine\"")?;
                let f = cx.required(&key("frequency"), st.frequency, "kind = \"sine\"")?;
                only(&["amplitude_deg", "frequency", "start"])?;
                wrap(SteerProfile::sine(deg(a), f, st.start.unwrap_or(0.0)))
            }
            SteerKind::SineWithDwell => {
                only(&["amplitude_deg", "frequency", "dwell", "start"])?;
                let a = cx.required(&key("amplitude_deg"), st.amplitude_deg, &kind_name)?;
                let f = cx.required(&key("frequency"), st.frequency, &kind_name)?;
                let d = cx.required(&key("dwell"), st.dwell, &kind_name)?;
                wrap(SteerProfile::sine_with_dwell(deg(a), f, d, st.start.unwrap_or(0.0)))
            }
            SteerKind::ConstantRate => {
                only(&["rate_deg_s", "max_deg", "start"])?;
                let r = cx.required(&key("rate_deg_s"), st.rate_deg_s, &kind_name)?;
                let m = cx.required(&key("max_deg"), st.max_deg, &kind_name)?;
                wrap(SteerProfile::constant_rate(deg(r), st.start.unwrap_or(0.0), deg(m)))
                    .map_err(|e| rename(e, "driver.steer.rate", "driver.steer.rate_deg_s"))
                    .map_err(|e| rename(e, "driver.steer.max_angle", "driver.steer.max_deg"))
            }
            SteerKind::Chirp => {
                only(&["amplitude_deg", "f0", "f1", "duration", "start"])?;
                let a = cx.required(&key("amplitude_deg"), st.amplitude_deg, &kind_name)?;
                let f0 = cx.required(&key("f0"), st.f0, &kind_name)?;
                let f1 = cx.required(&key("f1"), st.f1, &kind_name)?;
                let d = cx.required(&key("duration"), st.duration, &kind_name)?;
                wrap(SteerProfile::chirp(deg(a), f0, f1, d, st.start.unwrap_or(0.0)))
            }
            SteerKind::Table => {
                only(&["file", "rows"])?;
                match (&st.file, &st.rows) {
                    (Some(_), Some(_)) | (None, None) => Err(cx.invalid(
                        "driver.steer",
                        "exactly one of `file` (a CSV of time_s,angle_deg) and `rows` (for kind = \"table\")",
                        if st.file.is_some() { "both" } else { "neither" },
                    )),
                    (None, Some(rows)) => {
                        let rows: Vec<(f64, f64)> = rows.iter().map(|&(t, a)| (t, deg(a))).collect();
                        SteerProfile::table(&rows).map_err(|e| {
                            cx.invalid("driver.steer.rows", "rows [time s, angle deg] with times rising from >= 0 and the first angle 0, at least 2", e)
                        })
                    }
                    (Some(f), None) => {
                        let path = self.resolve(f);
                        let text = read_table(&path).map_err(|e| {
                            cx.invalid("driver.steer.file", "a readable CSV file of time_s,angle_deg rows", e)
                        })?;
                        SteerProfile::table_from_csv(&text, &path.display().to_string()).map_err(|e| {
                            cx.invalid("driver.steer.file", "a CSV of time_s,angle_deg rows (a header line, times rising from >= 0, first angle 0, at least 2 rows)", e)
                        })
                    }
                }
            }
        }
        .map_err(|e| match e {
            // ParamError keys are the constructor's argument names; map
            // `amplitude` back to the file's `amplitude_deg`.
            ScenarioError::Invalid {
                file,
                key,
                expected,
                found,
                ..
            } if key == "driver.steer.amplitude" => ScenarioError::Invalid {
                file,
                line: self.lines.line("driver.steer.amplitude_deg"),
                key: "driver.steer.amplitude_deg".into(),
                expected,
                found,
            },
            other => other,
        })
    }

    /// The standard course of `[driver.path] course`, if written: the
    /// course, the layout's vehicle width (`None`: the car's) and the
    /// run-up to the entry line \[m\], each checked.
    fn course_keys(
        &self,
        cx: &Ctx,
    ) -> Result<Option<(CourseKind, Option<f64>, f64)>, ScenarioError> {
        let Some(ps) = &self.driver.path else {
            return Ok(None);
        };
        let Some(name) = &ps.course else {
            for (k, v) in [("vehicle_width", ps.vehicle_width), ("entry", ps.entry)] {
                cx.unused(
                    &format!("driver.path.{k}"),
                    v.is_some(),
                    "a path of `points` or `file` (only for `course`)",
                )?;
            }
            return Ok(None);
        };
        let kind = CourseKind::from_name(name).ok_or_else(|| {
            let names: Vec<String> = CourseKind::NAMES.iter().map(|n| n.to_string()).collect();
            let hint = bondsim_sim::error::did_you_mean(name, &names)
                .map(|m| format!("; did you mean `{m}`?"))
                .unwrap_or_default();
            cx.invalid(
                "driver.path.course",
                &format!(
                    "one of {}{hint}",
                    CourseKind::NAMES.map(|n| format!("`{n}`")).join(", ")
                ),
                format!("`{}`", bondsim_engine::source::short(name)),
            )
        })?;
        let width = match ps.vehicle_width {
            Some(w) => Some(cx.positive("driver.path.vehicle_width", w)?),
            None => None,
        };
        let entry = ps.entry.unwrap_or(crate::course::LEAD_IN);
        if !(entry.is_finite() && entry >= 0.0) {
            return Err(cx.invalid("driver.path.entry", "a finite distance >= 0, in m", entry));
        }
        Ok(Some((kind, width, entry)))
    }

    /// The standard course of `[driver.path] course` laid out for the
    /// vehicle of `geometry`: the layout, the car's footprint and the
    /// driver's line through the cones (`None` without a course). What a
    /// run through it gave: [`crate::course::Passage::judge`] on its
    /// trace's `x`, `y`, `psi`.
    pub fn course(&self, geometry: &VehicleGeometry) -> Result<Option<CourseSetup>, ScenarioError> {
        let cx = Ctx {
            file: &self.label(),
            lines: &self.lines,
        };
        let Some((kind, width, entry)) = self.course_keys(&cx)? else {
            return Ok(None);
        };
        geometry.validate().map_err(|e| cx.param("vehicle", e))?;
        let footprint = Footprint::from_geometry(geometry);
        let layout = Layout::new(kind, width.unwrap_or(footprint.width));
        let line = course_path(&layout, &footprint, entry).map_err(|e| {
            cx.invalid(
                "driver.path.course",
                "a course the vehicle can follow",
                format!("`{}`: {e}", kind.name()),
            )
        })?;
        Ok(Some(CourseSetup {
            layout,
            footprint,
            line,
        }))
    }

    /// The path of `[driver.path]` and the follower's settings. A standard
    /// course needs the vehicle's dimensions: without `geometry` only its
    /// keys are checked and no path is returned.
    fn path(
        &self,
        cx: &Ctx,
        geometry: Option<&VehicleGeometry>,
    ) -> Result<Option<(Course, PathFollowerParams)>, ScenarioError> {
        let Some(ps) = &self.driver.path else {
            return Ok(None);
        };
        ps.follower
            .validate()
            .map_err(|e| cx.param("driver.path.follower", e))?;
        let too_few = |key: &str, e: PathError| match e {
            PathError::TurnsBack { .. } => cx.invalid(key, TURNS_BACK_EXPECTED, e),
            _ => cx.invalid(key, "at least 2 distinct, finite points (x m, y m)", e),
        };
        let given = [ps.points.is_some(), ps.file.is_some(), ps.course.is_some()];
        let count = given.iter().filter(|g| **g).count();
        if count != 1 {
            let names: Vec<&str> = ["points", "file", "course"]
                .iter()
                .zip(given)
                .filter(|(_, g)| *g)
                .map(|(n, _)| *n)
                .collect();
            return Err(cx.invalid(
                "driver.path",
                "exactly one of `points`, `file` and `course`",
                if count == 0 {
                    "none".to_string()
                } else {
                    names.join(" and ")
                },
            ));
        }
        if ps.course.is_some() {
            self.course_keys(cx)?;
            return match geometry {
                None => Ok(None),
                Some(g) => Ok(self.course(g)?.map(|c| (c.line.path, ps.follower))),
            };
        }
        self.course_keys(cx)?;
        let path = match (&ps.points, &ps.file) {
            // Not reached: exactly one of the three is given.
            (None, None) => return Ok(None),
            (Some(points), _) => {
                Course::from_points(points).map_err(|e| too_few("driver.path.points", e))?
            }
            (None, Some(f)) => {
                let file = self.resolve(f);
                let name = file.display().to_string();
                let text = read_table(&file).map_err(|e| {
                    cx.invalid("driver.path.file", "a readable CSV file of x_m,y_m rows", e)
                })?;
                let pts = crate::driver::csv_pairs(&text).map_err(|(line, found)| {
                    cx.invalid(
                        "driver.path.file",
                        "rows `x_m,y_m` after a header line",
                        format!("{name}: line {line}: `{found}`"),
                    )
                })?;
                Course::from_points(&pts).map_err(|e| match e {
                    PathError::TurnsBack { index, .. } => cx.invalid(
                        "driver.path.file",
                        TURNS_BACK_EXPECTED,
                        format!("{name}: line {}: {e}", csv_data_line(&text, index)),
                    ),
                    _ => cx.invalid(
                        "driver.path.file",
                        "at least 2 distinct, finite points (x_m,y_m rows)",
                        format!("{name}: {e}"),
                    ),
                })?
            }
        };
        Ok(Some((path, ps.follower)))
    }

    fn road_params(&self, cx: &Ctx) -> Result<Option<RandomRoadParams>, ScenarioError> {
        let r = &self.road;
        let key = |k: &str| format!("road.{k}");
        let fields = [
            ("seed", r.seed.is_some()),
            ("iso_class", r.iso_class.is_some()),
            ("gd0", r.gd0.is_some()),
            ("rms_velocity", r.rms_velocity.is_some()),
            ("rms_cg_acceleration", r.rms_cg_acceleration.is_some()),
            ("waviness", r.waviness.is_some()),
            ("n_min", r.n_min.is_some()),
            ("n_max", r.n_max.is_some()),
            ("components", r.components.is_some()),
            ("correlation", r.correlation.is_some()),
            ("grid_spacing", r.grid_spacing.is_some()),
        ];
        if r.kind == RoadKind::Smooth {
            for (k, present) in fields {
                cx.unused(&key(k), present, "kind = \"smooth\"")?;
            }
            return Ok(None);
        }
        let given = [
            r.iso_class.is_some(),
            r.gd0.is_some(),
            r.rms_velocity.is_some(),
            r.rms_cg_acceleration.is_some(),
        ]
        .iter()
        .filter(|b| **b)
        .count();
        if given > 1 {
            return Err(cx.invalid(
                "road",
                "at most one of iso_class, gd0, rms_velocity, rms_cg_acceleration",
                format!("{given} of them"),
            ));
        }
        // The level itself is calibrated against the plant at build time
        // (vehicle_plant::calibrate_road); here only the value is checked.
        if let Some(a) = r
            .rms_cg_acceleration
            .filter(|a| !(a.is_finite() && *a > 0.0))
        {
            return Err(cx.invalid(
                "road.rms_cg_acceleration",
                "a finite number > 0, in m/s^2",
                a,
            ));
        }
        let d = RandomRoadParams::default();
        let roughness = if let Some(c) = r.iso_class {
            Roughness::Iso(c)
        } else if let Some(g) = r.gd0 {
            Roughness::Gd0(g)
        } else if let Some(rms) = r.rms_velocity {
            if self.initial.speed <= 0.0 {
                return Err(cx.invalid(
                    "road.rms_velocity",
                    "initial.speed > 0 (the RMS is defined at that speed)",
                    self.initial.speed,
                ));
            }
            Roughness::RmsVelocity {
                rms,
                speed: self.initial.speed,
            }
        } else {
            d.roughness
        };
        let p = RandomRoadParams {
            seed: r.seed.unwrap_or(self.sim.seed),
            roughness,
            waviness: r.waviness.unwrap_or(d.waviness),
            n_min: r.n_min.unwrap_or(d.n_min),
            n_max: r.n_max.unwrap_or(d.n_max),
            components: r.components.unwrap_or(d.components),
            correlation: r.correlation.unwrap_or(d.correlation),
            grid_spacing: r.grid_spacing.unwrap_or(d.grid_spacing),
        };
        p.validate().map_err(|e| {
            let e = match e.key.as_str() {
                "rms_speed" => ParamError {
                    key: "rms_velocity".into(),
                    ..e
                },
                _ => e,
            };
            cx.param("road", e)
        })?;
        Ok(Some(p))
    }

    fn check_controls(&self, cx: &Ctx) -> Result<(), ScenarioError> {
        let c = &self.control;
        let tick = self.tick();
        let period_ok = |prefix: &str, p: f64| {
            if integer_ratio(p, tick).is_some() {
                Ok(())
            } else {
                Err(cx.invalid(
                    &format!("{prefix}.period"),
                    "a whole multiple of the tick",
                    p,
                ))
            }
        };
        // Only the controllers the run uses, or whose table the file writes,
        // are checked: the default period of an unused controller must not
        // fail a run with another tick.
        let written = |k: &str| self.lines.has(k);
        if c.suspension == SuspensionMode::Skyhook || written("control.skyhook") {
            c.skyhook
                .validate()
                .map_err(|e| cx.param("control.skyhook", e))?;
            period_ok("control.skyhook", c.skyhook.period)?;
        }
        if c.yaw == YawMode::Steer || written("control.steer") {
            c.steer
                .validate()
                .map_err(|e| cx.param("control.steer", e))?;
            period_ok("control.steer", c.steer.period)?;
        }
        if c.yaw == YawMode::Brake || written("control.brake") {
            c.brake
                .validate()
                .map_err(|e| cx.param("control.brake", e))?;
            period_ok("control.brake", c.brake.period)?;
        }
        // The pedal through the electric brakes and the brake yaw
        // controller would both drive `brake_current_<i>`.
        if c.yaw == YawMode::Brake
            && let Some(s) = &self.driver.speed
            && s.brake_current > 0.0
        {
            return Err(cx.invalid(
                "driver.speed.brake_current",
                "0 with control.yaw = \"brake\" (the brake yaw controller drives the brake currents; use brake_torque for a pedal)",
                s.brake_current,
            ));
        }
        Ok(())
    }

    /// Builds the run's parts for a vehicle with dimensions `geometry`.
    pub fn build(&self, geometry: &VehicleGeometry) -> Result<ScenarioParts, ScenarioError> {
        if let Some(a) = self.road.rms_cg_acceleration {
            return Err(ScenarioError::Invalid {
                file: self.label(),
                line: self.lines.line("road.rms_cg_acceleration"),
                key: "road.rms_cg_acceleration".into(),
                expected: "a plant to calibrate the road against (run the scenario with `bondsim run`, or build it with vehicle_plant::simulation_from_scenario)".into(),
                found: a.to_string(),
            });
        }
        let label = self.label();
        let cx = Ctx {
            file: &label,
            lines: &self.lines,
        };
        self.validate_as(&label)?;
        geometry.validate().map_err(|e| cx.param("vehicle", e))?;
        let (duration, tick, integrator) = self.settings(&cx)?;
        let driver = self.steer_profile(&cx)?;
        let speed = self.initial.speed;
        let road = match self.road_params(&cx)? {
            None => Road::smooth(),
            Some(p) => {
                let start = -(geometry.rear_axle + 1.0);
                let end = 1.5 * speed * duration + geometry.front_axle + 10.0;
                Road::random(&p, start, end).map_err(|e| cx.param("road", e))?
            }
        };
        let reference =
            NeutralSteer::new(geometry.wheelbase()).map_err(|e| cx.param("vehicle", e))?;
        let c = &self.control;
        let reference_speed = match c.yaw {
            YawMode::None => None,
            YawMode::Steer => c.steer.reference_speed.resolve(speed),
            YawMode::Brake => c.brake.reference_speed.resolve(speed),
        };
        let reference = reference
            .with_speed(reference_speed)
            .map_err(|e| cx.param("control", e))?;
        let mut controllers: Vec<Box<dyn Controller>> = Vec::new();
        match c.suspension {
            SuspensionMode::Passive => {
                controllers.push(Box::new(Passive::new("passive suspension")))
            }
            SuspensionMode::Skyhook => controllers.push(Box::new(
                Skyhook::new(c.skyhook).map_err(|e| cx.param("control.skyhook", e))?,
            )),
        }
        match c.yaw {
            YawMode::None => {}
            YawMode::Steer => controllers.push(Box::new(
                SteerYaw::new(c.steer, reference).map_err(|e| cx.param("control.steer", e))?,
            )),
            YawMode::Brake => controllers.push(Box::new(
                BrakeYaw::new(c.brake, reference).map_err(|e| cx.param("control.brake", e))?,
            )),
        }
        Ok(ScenarioParts {
            config: SimConfig {
                duration,
                tick,
                integrator,
                output: standard_output(self.output.interval, &self.output.columns),
                seed: self.sim.seed,
            },
            geometry: *geometry,
            controllers,
            sensors: self.sensors.clone(),
            road,
            driver,
            speed: self.driver.speed.clone(),
            path: self
                .path(&cx, Some(geometry))?
                .map(|(p, f)| (std::sync::Arc::new(p), f)),
            initial_speed: speed,
            reference_speed,
        })
    }
}

/// The smallest and the largest value of each column of `rows`, keyed
/// `prefix.name` (one entry when they are equal, none for no rows): what a
/// table's ranges are checked on.
fn column_extremes(prefix: &str, rows: &[(f64, f64)], names: [&str; 2]) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for (c, name) in names.iter().enumerate() {
        let col = rows.iter().map(|r| if c == 0 { r.0 } else { r.1 });
        let lo = col.clone().fold(f64::INFINITY, f64::min);
        let hi = col.fold(f64::NEG_INFINITY, f64::max);
        if lo <= hi {
            out.push((format!("{prefix}.{name}"), lo));
            if hi != lo {
                out.push((format!("{prefix}.{name}"), hi));
            }
        }
    }
    out
}

/// Largest table file a scenario names (`driver.steer.file`,
/// `driver.path.file`) \[bytes\]: 64 MiB, millions of rows.
pub const TABLE_MAX_BYTES: u64 = bondsim_engine::source::DEFAULT_MAX_BYTES;

/// Reads a table file the scenario names through the project's guarded
/// reader: a regular UTF-8 file of at most [`TABLE_MAX_BYTES`] (not
/// `/dev/zero`, a FIFO or a folder); the error names the file.
fn read_table(path: &Path) -> Result<String, String> {
    bondsim_engine::source::read_text(path, TABLE_MAX_BYTES).map_err(|e| e.to_string())
}

/// `e` with its key `from` renamed `to` (a constructor's argument name
/// mapped back to the file's key).
fn rename(e: ScenarioError, from: &str, to: &str) -> ScenarioError {
    match e {
        ScenarioError::Invalid {
            file,
            line,
            key,
            expected,
            found,
        } if key == from => ScenarioError::Invalid {
            file,
            line,
            key: to.into(),
            expected,
            found,
        },
        other => other,
    }
}

/// A TOML/serde message without Rust type names: `expected struct
/// SensorConfig` becomes `expected a table of keys`, `expected a sequence`
/// `expected an array`, `expected a map` `expected a table`.
fn plain_message(msg: &str) -> String {
    // Each line of the parser's message (it quotes the offending line up to
    // three times) cut to a readable length: a 15 MB value must not become
    // 45 MB of stderr.
    let msg: Vec<String> = msg
        .lines()
        .map(|l| {
            // An unknown key: cut the key (the file's text), keep the list
            // of the keys expected (ours, bounded; a long table's list
            // would otherwise lose its last keys).
            let (open, close) = ("unknown field `", "`, expected ");
            match (l.find(open), l.rfind(close)) {
                (Some(a), Some(b)) if b >= a + open.len() => format!(
                    "{}{}{}",
                    &l[..a + open.len()],
                    bondsim_engine::source::short(&l[a + open.len()..b]),
                    &l[b..]
                ),
                _ => bondsim_engine::source::short(l).into_owned(),
            }
        })
        .collect();
    let msg = msg.join("\n");
    let msg = msg.as_str();
    let mut out = String::with_capacity(msg.len());
    let mut rest = msg;
    while let Some(i) = rest.find("expected struct ") {
        out.push_str(&rest[..i]);
        out.push_str("expected a table of keys");
        rest = &rest[i + "expected struct ".len()..];
        let end = rest
            .find(|c: char| !(c.is_alphanumeric() || c == '_'))
            .unwrap_or(rest.len());
        rest = &rest[end..];
    }
    out.push_str(rest);
    out.replace("expected a sequence", "expected an array")
        .replace("expected a map", "expected a table")
        .replace("expected a borrowed string", "expected a string")
}

pub mod ranges;

/// What `[driver.path]` points must do at every point, for the message of
/// [`PathError::TurnsBack`].
const TURNS_BACK_EXPECTED: &str = "points along a path that turns by at most 90 deg at any point (check the points' order and signs; round a sharp corner with points every metre or two)";

/// The 1-based line of data row `index` (0-based) of a CSV table read by
/// [`crate::driver::csv_pairs`]: after the header, blank and `#` lines
/// skipped as it skips them.
fn csv_data_line(text: &str, index: usize) -> usize {
    text.lines()
        .enumerate()
        .skip(1)
        .filter(|(_, l)| {
            let l = l.trim();
            !l.is_empty() && !l.starts_with('#')
        })
        .nth(index)
        .map_or(0, |(k, _)| k + 1)
}

#[cfg(test)]
mod tests;
