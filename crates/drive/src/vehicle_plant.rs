//! The bondsim vehicle as a [`Plant`], and the set-up of a complete run from
//! a scenario file.

use std::path::{Path, PathBuf};

use bondsim_engine::Evaluator;
use bondsim_vehicle::params::{ParamsError, ParamsErrorKind, VehicleParams};
use bondsim_vehicle::{Vehicle, VehicleError};
use thiserror::Error;

use bondsim_sim::error::SetupError;
use bondsim_sim::plant::Plant;
use bondsim_sim::runner::{SimError, Simulation};

use crate::closed_loop::from_parts;
use crate::geometry::VehicleGeometry;
use crate::scenario::{KeyLines, Scenario, ScenarioError};
use crate::validity::VehicleMonitor;

/// The Margolis-Shim vehicle model (compiled from its bond graph) behind the
/// [`Plant`] interface.
///
/// ```
/// use bondsim_sim::plant::Plant;
/// use bondsim_drive::vehicle_plant::VehiclePlant;
/// use bondsim_vehicle::{Vehicle, params::VehicleParams};
/// let plant = VehiclePlant::new(Vehicle::new(VehicleParams::default()).unwrap());
/// assert!(plant.input_names().iter().any(|n| n == "steer_motor_current"));
/// assert_eq!(plant.initial_state(12.5).len(), plant.state_names().len());
/// ```
pub struct VehiclePlant {
    vehicle: Vehicle,
    evaluator: Evaluator,
    states: Vec<String>,
    inputs: Vec<String>,
    outputs: Vec<String>,
}

impl VehiclePlant {
    /// Wraps a built vehicle.
    pub fn new(vehicle: Vehicle) -> Self {
        let model = vehicle.model();
        let states = model.state_names();
        let inputs = model.inputs().iter().map(|s| s.name.clone()).collect();
        let outputs = model.outputs().iter().map(|s| s.name.clone()).collect();
        let evaluator = model.evaluator();
        VehiclePlant {
            vehicle,
            evaluator,
            states,
            inputs,
            outputs,
        }
    }

    /// The vehicle.
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// The dimensions the simulation layer needs, from the vehicle's
    /// parameters.
    pub fn geometry(&self) -> VehicleGeometry {
        let p = self.vehicle.params();
        VehicleGeometry {
            front_axle: p.body.cg_to_front_axle,
            rear_axle: p.body.cg_to_rear_axle,
            track: p.body.track,
            steering_ratio: p.steering.gear_ratio,
        }
    }

    /// The linear bicycle model's understeer gradient `K = m / l (b / C_f
    /// - a / C_r)` \[rad per m/s^2 of lateral acceleration, at the road
    /// wheels\] from the vehicle's parameters (cornering stiffness per
    /// axle `C`, both axles alike in Table 1): the steady-state road-wheel
    /// angle is `delta = l / R + K a_y`. Positive = understeer.
    pub fn understeer_gradient(&self) -> f64 {
        let p = self.vehicle.params();
        let c = p.tyre.cornering_stiffness_per_axle;
        p.body.mass / p.wheelbase() * (p.body.cg_to_rear_axle / c - p.body.cg_to_front_axle / c)
    }

    /// Static equilibrium driving straight at `speed` m/s.
    pub fn initial_state(&self, speed: f64) -> Vec<f64> {
        self.vehicle.static_state(speed)
    }
}

impl Plant for VehiclePlant {
    fn state_names(&self) -> &[String] {
        &self.states
    }
    fn input_names(&self) -> &[String] {
        &self.inputs
    }
    fn output_names(&self) -> &[String] {
        &self.outputs
    }
    #[inline]
    fn derivatives(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        self.evaluator.derivatives(t, x, u, dx);
    }
    #[inline]
    fn outputs(&mut self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        self.evaluator.outputs(t, x, u, y);
    }
}

/// Why a scenario could not be turned into a run.
#[derive(Debug, Error)]
pub enum RunSetupError {
    /// The scenario file is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A key of `[vehicle]`, or of the vehicle file it names, is invalid:
    /// the error names the file the key is written in, its line and the
    /// key.
    #[error(transparent)]
    VehicleParams(#[from] ParamsError),
    /// The vehicle parameters are invalid.
    #[error(transparent)]
    VehicleModel(#[from] VehicleError),
    /// The closed loop could not be wired.
    #[error(transparent)]
    Sim(#[from] SimError),
}

/// Recursively overlays `over` onto `base` (tables merge, values replace).
fn merge(base: &mut toml::Table, over: &toml::Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

/// Whether the dotted `path` (or a table on it) is given in `table`.
fn has_path(table: &toml::Table, path: &str) -> bool {
    let mut t = table;
    let mut parts = path.split('.').peekable();
    while let Some(p) = parts.next() {
        match t.get(p) {
            None => return false,
            Some(toml::Value::Table(inner)) => t = inner,
            Some(_) => return parts.peek().is_none(),
        }
    }
    true
}

/// `an integer`, `a string`, ...: the TOML type of `v` for a message.
fn a_type(v: &toml::Value) -> String {
    let t = v.type_str();
    let article = if matches!(t, "integer" | "array") {
        "an"
    } else {
        "a"
    };
    format!("{article} {t}")
}

/// The sections a `[vehicle]` overlay may have besides `file`: the
/// top-level tables of `vehicle/default.toml`.
fn vehicle_sections() -> Vec<String> {
    match toml::Table::try_from(VehicleParams::default()) {
        Ok(t) => t.keys().cloned().collect(),
        Err(_) => Vec::new(),
    }
}

/// The vehicle parameters a scenario asks for: Table 1, overlaid with the
/// file named by `[vehicle] file` (relative to the scenario), overlaid with
/// the other keys of `[vehicle]` (same layout as `vehicle/default.toml`,
/// e.g. `[vehicle.tyre] model = "pacejka"`).
///
/// An invalid value is a [`ParamsError`] naming the file it was written in
/// and its line there: the scenario (key `vehicle.<section>.<key>`) for a
/// key of `[vehicle]`, the vehicle file (key `<section>.<key>`) for one of
/// its keys.
pub fn vehicle_params(scenario: &Scenario) -> Result<VehicleParams, RunSetupError> {
    let scenario_file = scenario.label();
    let in_scenario = |key: &str, kind: ParamsErrorKind| ParamsError {
        origin: scenario_file.clone(),
        line: scenario.lines.line(key),
        key: Some(key.to_string()),
        kind,
    };
    let mut overrides = scenario.vehicle.clone();
    let file = overrides.remove("file");
    let sections = vehicle_sections();
    for (k, v) in &overrides {
        if !sections.contains(k) {
            let mut accepted = vec!["file".to_string()];
            accepted.extend(sections.iter().cloned());
            let hint = bondsim_sim::error::did_you_mean(k, &accepted)
                .map(|m| format!("; did you mean `{m}`?"))
                .unwrap_or_default();
            return Err(in_scenario(
                &format!("vehicle.{k}"),
                ParamsErrorKind::UnknownKey(format!(
                    "`{}` is not a key of [vehicle]; expected one of {}{hint}",
                    bondsim_engine::source::short(k),
                    accepted
                        .iter()
                        .map(|a| format!("`{a}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
            )
            .into());
        }
        if !v.is_table() {
            return Err(in_scenario(
                &format!("vehicle.{k}"),
                ParamsErrorKind::WrongType {
                    message: format!("found {}", a_type(v)),
                    expected: format!("`[vehicle.{k}]` must be a table of parameters"),
                },
            )
            .into());
        }
    }
    let mut table = toml::Table::new();
    let mut from_file: Option<(String, KeyLines)> = None;
    if let Some(file) = file {
        let toml::Value::String(rel) = file else {
            return Err(in_scenario(
                "vehicle.file",
                ParamsErrorKind::WrongType {
                    message: format!("found {}", a_type(&file)),
                    expected:
                        "must be a string: a path to a vehicle TOML file, relative to the scenario"
                            .into(),
                },
            )
            .into());
        };
        let path: PathBuf = scenario.resolve(&rel);
        let name = path.display().to_string();
        let text =
            bondsim_engine::source::read_text(&path, bondsim_engine::source::DEFAULT_MAX_BYTES)
                .map_err(|e| {
                    in_scenario(
                        "vehicle.file",
                        ParamsErrorKind::Io(std::io::Error::other(format!(
                            "{name}: {}",
                            e.reason()
                        ))),
                    )
                })?;
        // The file on its own first: its errors name it and its lines.
        VehicleParams::from_toml_str(&text, &name)?;
        table = text.parse::<toml::Table>().map_err(|e| ParamsError {
            origin: name.clone(),
            key: None,
            line: None,
            kind: ParamsErrorKind::Syntax(bondsim_engine::source::short(e.message()).into_owned()),
        })?;
        from_file = Some((name, KeyLines::of(&text)));
    }
    merge(&mut table, &overrides);
    let text = toml::to_string(&table).map_err(|e| {
        in_scenario(
            "vehicle",
            ParamsErrorKind::Syntax(bondsim_engine::source::short(&e.to_string()).into_owned()),
        )
    })?;
    // The merged text is only an intermediate: its errors are moved to the
    // place the offending key was written.
    VehicleParams::from_toml_str(&text, "").map_err(|e| {
        let key = e.key.clone().unwrap_or_default();
        match &from_file {
            Some((name, lines)) if !has_path(&overrides, &key) && lines.has(&key) => ParamsError {
                origin: name.clone(),
                line: lines.line(&key),
                ..e
            },
            _ if key.is_empty() => ParamsError {
                origin: scenario_file.clone(),
                line: scenario.lines.line("vehicle"),
                ..e
            },
            _ => in_scenario(&format!("vehicle.{key}"), e.kind),
        }
        .into()
    })
}

/// The road level Gd(n0) \[m^3\] that gives the scenario's
/// `road.rms_cg_acceleration` (RMS of the output `az` about its mean over
/// t >= 1 s), found by pilot runs of the same scenario: the vertical
/// response is nearly linear in the road amplitude, so the PSD level scales
/// with the square of the acceleration ratio; three corrections from ISO
/// class C. Returns the level and the RMS the last pilot run measured at it.
pub fn calibrate_road(scenario: &Scenario, target: f64) -> Result<(f64, f64), RunSetupError> {
    let file = scenario.label();
    let invalid = |expected: &str, found: String| {
        RunSetupError::Scenario(ScenarioError::Invalid {
            file: file.clone(),
            line: scenario.lines.line("road.rms_cg_acceleration"),
            key: "road.rms_cg_acceleration".into(),
            expected: expected.into(),
            found,
        })
    };
    if !(target.is_finite() && target > 0.0) {
        return Err(invalid("a finite number > 0, in m/s^2", target.to_string()));
    }
    let mut pilot = scenario.clone();
    pilot.road.rms_cg_acceleration = None;
    if !pilot.output.columns.iter().any(|c| c == "az") {
        pilot.output.columns.push("az".to_string());
    }
    let mut gd0 = crate::road::IsoClass::C.gd0();
    let mut measured = f64::NAN;
    for pass in 0..4 {
        pilot.road.gd0 = Some(gd0);
        let trace = simulation_from_scenario(&pilot)?.run(|_| {})?;
        let (Some(t), Some(az)) = (trace.column("t"), trace.column("az")) else {
            return Err(invalid("a vehicle with an output `az`", "none".into()));
        };
        let tail: Vec<f64> = t
            .iter()
            .zip(&az)
            .filter(|(t, _)| **t >= 1.0)
            .map(|(_, a)| *a)
            .collect();
        if tail.len() < 2 {
            return Err(invalid(
                "sim.duration > 1 s (the RMS is taken over t >= 1 s)",
                scenario.sim.duration.to_string(),
            ));
        }
        let mean = tail.iter().sum::<f64>() / tail.len() as f64;
        measured =
            (tail.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / tail.len() as f64).sqrt();
        if !(measured.is_finite() && measured > 0.0) {
            return Err(invalid(
                "a road that moves the body (road.kind = \"random\")",
                format!("RMS {measured} m/s^2 at Gd(n0) = {gd0} m^3"),
            ));
        }
        if pass < 3 {
            gd0 *= (target / measured).powi(2);
        }
    }
    Ok((gd0, measured))
}

/// Everything a run needs, built from a scenario: the closed loop over the
/// vehicle, ready to [`run`](Simulation::run). A road given by
/// `rms_cg_acceleration` is calibrated first ([`calibrate_road`]).
pub fn simulation_from_scenario(
    scenario: &Scenario,
) -> Result<Simulation<VehiclePlant>, RunSetupError> {
    if let Some(target) = scenario.road.rms_cg_acceleration {
        let (gd0, _) = calibrate_road(scenario, target)?;
        let mut s = scenario.clone();
        s.road.rms_cg_acceleration = None;
        s.road.gd0 = Some(gd0);
        return simulation_from_scenario(&s);
    }
    let params = vehicle_params(scenario)?;
    let plant = VehiclePlant::new(Vehicle::new(params)?);
    let parts = scenario.build(&plant.geometry())?;
    let x0 = plant.initial_state(parts.initial_speed);
    let monitor = Box::new(VehicleMonitor::new(
        scenario.sim.integrator,
        scenario.sim.step,
    ));
    from_parts(plant, x0, parts)
        .and_then(|sim| sim.with_monitor(monitor))
        .map_err(|e| match e {
            // Name the scenario's file and line for a sensor on no output.
            SimError::Setup(SetupError::UnknownSensorSignal {
                suggestion,
                name,
                available,
            }) => {
                let key = format!("sensors.{name}");
                RunSetupError::Scenario(ScenarioError::Invalid {
                    file: scenario.label(),
                    line: scenario.lines.line(&key),
                    key,
                    expected: format!(
                        "a sensor on a vehicle output{suggestion} (outputs: {available})"
                    ),
                    found: format!("`{name}`"),
                })
            }
            // And for a trace column that is no signal.
            SimError::Setup(SetupError::MissingSignal {
                part,
                name,
                available,
                ..
            }) if part == "trace" && scenario.output.columns.contains(&name) => {
                let names: Vec<String> = available.split(", ").map(str::to_string).collect();
                let hint = bondsim_sim::error::did_you_mean(&name, &names)
                    .map(|m| format!("; did you mean `{m}`?"))
                    .unwrap_or_default();
                RunSetupError::Scenario(ScenarioError::Invalid {
                    file: scenario.label(),
                    line: scenario.lines.line("output.columns"),
                    key: "output.columns".into(),
                    expected: format!(
                        "names of signals: a vehicle output or input, a driver signal, or measured_<output>{hint} (signals: {available})"
                    ),
                    found: format!("`{}`", bondsim_engine::source::short(&name)),
                })
            }
            e => RunSetupError::Sim(e),
        })
}

/// [`simulation_from_scenario`] for a scenario file.
pub fn simulation_from_file(path: &Path) -> Result<Simulation<VehiclePlant>, RunSetupError> {
    simulation_from_scenario(&Scenario::from_file(path)?)
}

/// What a finished vehicle run warns of: its vehicle parameters outside
/// their plausible range, then what its validity monitor counted (wheels
/// off the ground, suspension beyond its travel, slip beyond the tyre
/// model's range). Each a line; empty for a clean run.
pub fn vehicle_run_warnings(sim: &Simulation<VehiclePlant>) -> Vec<String> {
    let mut out: Vec<String> = sim
        .plant()
        .vehicle()
        .params()
        .warnings()
        .iter()
        .map(ToString::to_string)
        .collect();
    out.extend(sim.warnings().iter().map(ToString::to_string));
    out
}

/// Every warning of a finished run of `scenario`, as `bondsim run` prints
/// and records them: the scenario's values outside their plausible range
/// ([`Scenario::warnings`], each naming the file and line), then
/// [`vehicle_run_warnings`]. The sweep runner, the Python package and the
/// CLI record the same list.
pub fn run_warnings(scenario: &Scenario, sim: &Simulation<VehiclePlant>) -> Vec<String> {
    let mut out: Vec<String> = scenario
        .warnings()
        .iter()
        .map(ToString::to_string)
        .collect();
    out.extend(vehicle_run_warnings(sim));
    out
}
