//! The closed-loop simulation.
//!
//! Time advances in ticks of `tick` seconds. At each tick the runner
//!
//! 1. evaluates the plant outputs `y(t_k)` (inputs as they stand at `t_k`)
//!    and shows them to every [`Feed`] ([`Feed::observe`]);
//! 2. passes each output through its sensor into the [`Measurements`],
//!    together with `t` and the signals the feeds offer;
//! 3. updates every controller whose period divides the tick count; its
//!    [`Commands`] are held until its next update (zero-order hold);
//! 4. records a trace row if the output interval divides the tick count;
//! 5. integrates the plant to the next tick. The integration stops at every
//!    feed breakpoint inside the tick, so neither a command change nor a
//!    jump of a fed input is ever stepped across. Then every feed advances
//!    ([`Feed::advance`]).
//!
//! During the integration the plant inputs are the held commands and the
//! feeds' inputs, evaluated by the feeds at each stage time. Plant inputs
//! that no feed drives and no controller claims stay zero.

use std::collections::BTreeMap;

use thiserror::Error;

use bondsim_ode::{
    AnyIntegrator, Integrator, IntegratorError, IntegratorKind, IntegratorSettings,
    IntegratorStats, OdeSystem,
};

use crate::controller::{Commands, Controller, Measurements};
use crate::error::{
    NonFiniteStart, ParamError, SetupError, integer_ratio, list, non_finite_start, positive,
};
use crate::feed::{Feed, PlantSignals};
use crate::monitor::{Monitor, RunWarning, Violation};
use crate::plant::Plant;
use crate::sensor::{Sensor, SensorConfig, stream_of};
use crate::trace::Trace;

/// Most control ticks in one run (`duration / tick`): 1e8, about 28 hours
/// of simulated time at the default 1 ms tick. A longer run is almost
/// surely a typo (`duration = 1e9`), and its trace would not fit in memory.
pub const MAX_TICKS: u64 = 100_000_000;

/// Most values (rows x columns) one trace may hold: 1.25e8, 1 GB of `f64`.
/// The trace grows as the run goes; this bound is checked at set-up, so an
/// oversized run fails at once instead of after hours.
pub const MAX_TRACE_VALUES: u64 = 125_000_000;

/// Checks that a run of `config` is of a size a computer can do: at most
/// [`MAX_TICKS`] ticks, a trace of at most [`MAX_TRACE_VALUES`] values
/// (counting `columns` columns when `config.output.columns` is empty), and
/// (RK4) at most `max_steps` steps per tick. Keys: `duration`, `step`,
/// `output.interval`. [`Simulation::new`] calls it; scenario files call it
/// to name the file's keys.
pub fn check_size(config: &SimConfig, columns: usize) -> Result<(), ParamError> {
    let ticks = ((config.duration / config.tick) - 1e-9).ceil().max(1.0);
    if ticks.is_nan() || ticks > MAX_TICKS as f64 {
        return Err(ParamError::new(
            "duration",
            "at most 1e8 control ticks (duration / tick); shorten the run or lengthen the tick",
            config.duration,
        ));
    }
    let columns = if config.output.columns.is_empty() {
        columns
    } else {
        config.output.columns.len()
    };
    if let Some(every) = integer_ratio(config.output.interval, config.tick) {
        let rows = ticks as u64 / every as u64 + 2;
        if rows.saturating_mul(columns as u64) > MAX_TRACE_VALUES {
            return Err(ParamError::new(
                "output.interval",
                "a trace of at most 1.25e8 values (rows x columns, 1 GB): a longer interval, fewer columns or a shorter run",
                config.output.interval,
            ));
        }
    }
    if config.integrator.kind == IntegratorKind::Rk4 {
        // RK4 takes ceil(tick / step) steps per tick; bound them like the
        // adaptive methods' steps (`max_steps` per call).
        let per_tick = (config.tick / config.integrator.step).ceil();
        if per_tick.is_nan() || per_tick > config.integrator.max_steps as f64 {
            return Err(ParamError::new(
                "step",
                "a step giving at most max_steps (default 100000) RK4 steps per control tick",
                config.integrator.step,
            ));
        }
    }
    Ok(())
}

/// What the trace records.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputSpec {
    /// Interval between rows \[s\]; a whole multiple of the tick. Default
    /// 0.01 s. The last row is always at the end time.
    pub interval: f64,
    /// Column names. Each is looked up, in this order, among: `t`, the
    /// plant outputs (true values), the plant inputs (as applied), the
    /// plant states, the signals the feeds offer, the plant's extras
    /// ([`Plant::extra_names`]), and `measured_<signal>` (a measurement as
    /// the controllers saw it). Empty (the default): `t`, then every plant
    /// output.
    pub columns: Vec<String>,
}

impl Default for OutputSpec {
    fn default() -> Self {
        Self {
            interval: 0.01,
            columns: Vec::new(),
        }
    }
}

/// Settings of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// Simulated time \[s\]; > 0.
    pub duration: f64,
    /// Control tick \[s\]: sensors are sampled and controllers may act only
    /// at multiples of it. Default 1e-3. Every controller period, sensor
    /// sample period and delay, and the output interval must be whole
    /// multiples of it.
    pub tick: f64,
    /// The integration method and its settings.
    pub integrator: IntegratorSettings,
    /// The trace.
    pub output: OutputSpec,
    /// Seed of the sensor noise.
    pub seed: u64,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            duration: 10.0,
            tick: 1e-3,
            integrator: IntegratorSettings::default(),
            output: OutputSpec::default(),
            seed: 0,
        }
    }
}

/// Sensor settings by plant output name; outputs without an entry are
/// measured exactly.
pub type SensorSuite = BTreeMap<String, SensorConfig>;

/// Where a run is, for a progress callback.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Simulated time reached \[s\].
    pub t: f64,
    /// End time \[s\].
    pub duration: f64,
}

impl Progress {
    /// Fraction done, in \[0, 1\].
    pub fn fraction(&self) -> f64 {
        (self.t / self.duration).clamp(0.0, 1.0)
    }
}

/// Why a simulation could not be set up or run.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// Signal lookup or wiring failed.
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// A controller's bind failed.
    #[error("controller `{controller}`: {source}")]
    Bind {
        /// The controller's name.
        controller: String,
        /// The cause.
        source: SetupError,
    },
    /// A setting is out of range.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The integrator failed.
    #[error("integration failed in the tick starting at t = {t} s: {source}")]
    Integrator {
        /// Tick start \[s\].
        t: f64,
        /// The cause.
        source: IntegratorError,
    },
    /// The derivatives are not finite at the initial state (an initial
    /// value too large for the model, or a singular point); the message
    /// names the state and its value.
    #[error(transparent)]
    NonFiniteStart(Box<NonFiniteStart>),
    /// A validity monitor stopped the run: an output left physical bounds.
    #[error(
        "the run left the model's valid range at t = {t} s: `{}` = {} breaks {}; likely cause: {}",
        violation.signal, violation.value, violation.bound, violation.cause
    )]
    Invalid {
        /// Time \[s\].
        t: f64,
        /// What the monitor found.
        violation: Box<Violation>,
    },
    /// An initial state is NaN or infinite. (A state that becomes
    /// non-finite during the run is the integrator's
    /// [`IntegratorError::NonFinite`], in [`SimError::Integrator`]: every
    /// integrator checks the state it returns.)
    #[error("plant state `{state}` became non-finite at t = {t} s")]
    NonFinite {
        /// Time \[s\].
        t: f64,
        /// The first offending state.
        state: String,
    },
}

#[derive(Debug, Clone, Copy)]
enum Column {
    Time,
    Output(usize),
    Input(usize),
    State(usize),
    /// A plant extra ([`Plant::extras`]).
    Extra(usize),
    /// A feed signal: its slot among the measurements (true value).
    Signal(usize),
    Measured(usize),
}

/// A closed-loop simulation of plant `P`.
///
/// ```
/// use bondsim_sim::controller::Controller;
/// use bondsim_sim::feed::Feed;
/// use bondsim_sim::plant::Plant;
/// use bondsim_sim::runner::{SensorSuite, SimConfig, Simulation};
///
/// /// x' = u - x, y = x.
/// struct Lag { names: [Vec<String>; 3] }
/// impl Plant for Lag {
///     fn state_names(&self) -> &[String] { &self.names[0] }
///     fn input_names(&self) -> &[String] { &self.names[1] }
///     fn output_names(&self) -> &[String] { &self.names[2] }
///     fn derivatives(&mut self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) { dx[0] = u[0] - x[0]; }
///     fn outputs(&mut self, _t: f64, x: &[f64], _u: &[f64], y: &mut [f64]) { y[0] = x[0]; }
/// }
/// let plant = Lag { names: [vec!["x".into()], vec!["u".into()], vec!["y".into()]] };
/// let config = SimConfig { duration: 1.0, ..Default::default() };
/// let controllers: Vec<Box<dyn Controller>> = Vec::new();
/// let feeds: Vec<Box<dyn Feed>> = Vec::new();
/// // No feed drives `u` and no controller claims it: it stays 0.
/// let mut sim = Simulation::new(plant, vec![1.0], config, controllers, SensorSuite::new(), feeds)
///     .unwrap();
/// let trace = sim.run(|_| {}).unwrap();
/// assert_eq!(trace.columns(), ["t", "y"]);
/// assert!((trace.column("y").unwrap()[100] - (-1.0f64).exp()).abs() < 1e-12);
/// ```
pub struct Simulation<P: Plant> {
    plant: P,
    config: SimConfig,
    x0: Vec<f64>,
    x: Vec<f64>,
    u: Vec<f64>,
    y: Vec<f64>,
    /// Per plant input: `Some(i)` = command slot `i`; `None` = a feed's.
    commands_of: Vec<Option<usize>>,
    /// `(plant input, command slot)` of every slot a controller claimed:
    /// the only command-driven inputs that can be non-zero, so the only
    /// ones written after the controllers run.
    claimed: Vec<(usize, usize)>,
    feeds: Vec<Box<dyn Feed>>,
    /// Per feed: where its signals start among the measurements, and how many.
    feed_signals: Vec<(usize, usize)>,
    /// Every feed's breakpoints, merged and ascending.
    breakpoints: Vec<f64>,
    /// Per feed: held at its mean over the current integration piece.
    feed_mean: Vec<bool>,
    /// Per feed: its inputs are not written at each stage over the current
    /// piece (held at their mean, or constant on it: [`Feed::constant_on`]).
    feed_held: Vec<bool>,
    monitors: Vec<Box<dyn Monitor>>,
    controllers: Vec<Box<dyn Controller>>,
    /// Ticks between updates; 0 = only at t = 0.
    every: Vec<u64>,
    sensors: Vec<(usize, Sensor)>,
    meas: Measurements,
    cmd: Commands,
    /// Index of `t` among the measurements.
    meas_t: usize,
    integrator: AnyIntegrator,
    columns: Vec<Column>,
    column_names: Vec<String>,
    column_units: Vec<String>,
    row: Vec<f64>,
    /// Plant extras at the current trace row.
    extra: Vec<f64>,
    wants_extras: bool,
    n_ticks: u64,
    out_every: u64,
}

impl<P: Plant> std::fmt::Debug for Simulation<P> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("config", &self.config)
            .field("states", &self.x0.len())
            .field(
                "feeds",
                &self
                    .feeds
                    .iter()
                    .map(|c| c.name().to_string())
                    .collect::<Vec<_>>(),
            )
            .field(
                "controllers",
                &self
                    .controllers
                    .iter()
                    .map(|c| c.name().to_string())
                    .collect::<Vec<_>>(),
            )
            .finish_non_exhaustive()
    }
}

impl<P: Plant> Simulation<P> {
    /// Wires the parts together by signal name and checks every setting.
    ///
    /// Each feed claims the plant inputs it drives (two feeds may not drive
    /// the same input); every other plant input is a command slot that
    /// controllers may claim (zero unless one does). `x0` is the initial
    /// state, in the order of [`Plant::state_names`].
    pub fn new(
        plant: P,
        x0: Vec<f64>,
        config: SimConfig,
        controllers: Vec<Box<dyn Controller>>,
        sensors: SensorSuite,
        feeds: Vec<Box<dyn Feed>>,
    ) -> Result<Self, SimError> {
        let n_x = plant.state_names().len();
        if x0.len() != n_x {
            return Err(SetupError::InitialState {
                expected: n_x,
                found: x0.len(),
            }
            .into());
        }
        if let Some(j) = x0.iter().position(|v| !v.is_finite()) {
            return Err(SimError::NonFinite {
                t: 0.0,
                state: plant.state_names()[j].clone(),
            });
        }
        positive("duration", config.duration)?;
        positive("tick", config.tick)?;
        config.integrator.validate().map_err(ParamError::from)?;
        check_size(&config, plant.output_names().len() + 1)?;
        let n_ticks = ((config.duration / config.tick) - 1e-9).ceil().max(1.0) as u64;
        let out_every = integer_ratio(config.output.interval, config.tick).ok_or_else(|| {
            ParamError::new(
                "output.interval",
                "a whole multiple of the tick",
                config.output.interval,
            )
        })? as u64;

        // Inputs: the feeds claim theirs, the rest are command slots.
        let in_names = plant.input_names().to_vec();
        let out_names = plant.output_names().to_vec();
        let mut feeds = feeds;
        let mut owner: Vec<Option<usize>> = vec![None; in_names.len()];
        for (f, feed) in feeds.iter_mut().enumerate() {
            let claimed = feed.bind(PlantSignals {
                inputs: &in_names,
                outputs: &out_names,
            })?;
            for j in claimed {
                if let Some(first) = owner[j] {
                    return Err(SetupError::InputConflict {
                        name: in_names[j].clone(),
                        first: feed_label(first, &*feeds[first]),
                        second: feed_label(f, &*feeds[f]),
                    }
                    .into());
                }
                owner[j] = Some(f);
            }
        }
        let mut cmd_names = Vec::new();
        let mut commands_of = Vec::with_capacity(in_names.len());
        for (j, name) in in_names.iter().enumerate() {
            if owner[j].is_some() {
                commands_of.push(None);
            } else {
                commands_of.push(Some(cmd_names.len()));
                cmd_names.push(name.clone());
            }
        }
        let mut breakpoints: Vec<f64> = feeds
            .iter()
            .flat_map(|f| f.breakpoints().iter().copied())
            .collect();
        breakpoints.sort_by(f64::total_cmp);
        breakpoints.dedup();

        // Measurements: plant outputs, `t`, then the feeds' signals.
        let mut meas_names = out_names.clone();
        let mut offered_by: Vec<String> = vec!["the plant outputs".to_string(); out_names.len()];
        let mut offer = |name: String, by: String| -> Result<(), SetupError> {
            if let Some(i) = meas_names.iter().position(|n| *n == name) {
                return Err(SetupError::DuplicateSignal {
                    name,
                    first: offered_by[i].clone(),
                    second: by,
                });
            }
            meas_names.push(name);
            offered_by.push(by);
            Ok(())
        };
        let meas_t = out_names.len();
        offer("t".to_string(), "the runner (time)".to_string())?;
        let mut feed_signals = Vec::with_capacity(feeds.len());
        let mut signal_names: Vec<String> = Vec::new();
        for (f, feed) in feeds.iter().enumerate() {
            let names = feed.signals();
            feed_signals.push((meas_t + 1 + signal_names.len(), names.len()));
            for n in names {
                offer(n.clone(), feed_label(f, &**feed))?;
                signal_names.push(n);
            }
        }
        let meas = Measurements::new(meas_names);
        let mut cmd = Commands::new(cmd_names);

        // Sensors.
        let mut sens = Vec::new();
        for (name, cfg) in &sensors {
            let j = out_names.iter().position(|n| n == name).ok_or_else(|| {
                SetupError::UnknownSensorSignal {
                    suggestion: crate::error::did_you_mean(name, &out_names)
                        .map(|m| format!("; did you mean `{m}`?"))
                        .unwrap_or_default(),
                    name: name.clone(),
                    available: list(&out_names),
                }
            })?;
            if cfg.is_ideal() {
                continue;
            }
            let s = Sensor::new(cfg, config.tick, config.seed, stream_of(name))
                .map_err(|e| e.prefixed(&format!("sensors.{name}")))?;
            sens.push((j, s));
        }

        // Controllers.
        let mut controllers = controllers;
        let mut every = Vec::with_capacity(controllers.len());
        for (i, c) in controllers.iter_mut().enumerate() {
            // Claims are per controller instance, so two controllers of one
            // kind still conflict.
            cmd.set_claimant(&format!("{} (controller #{})", c.name(), i + 1));
            c.bind(&meas, &mut cmd).map_err(|source| SimError::Bind {
                controller: c.name().to_string(),
                source,
            })?;
            let p = c.period();
            if p == f64::INFINITY {
                every.push(0);
            } else {
                let n = integer_ratio(p, config.tick).ok_or_else(|| {
                    ParamError::new(
                        format!("period of controller `{}`", c.name()),
                        "a whole multiple of the tick, or inf",
                        p,
                    )
                })?;
                every.push(n as u64);
            }
        }
        let claimed: Vec<(usize, usize)> = commands_of
            .iter()
            .enumerate()
            .filter_map(|(j, src)| src.filter(|&i| cmd.is_claimed(i)).map(|i| (j, i)))
            .collect();

        // Trace columns.
        let column_names: Vec<String> = if config.output.columns.is_empty() {
            std::iter::once("t".to_string())
                .chain(out_names.iter().cloned())
                .collect()
        } else {
            config.output.columns.clone()
        };
        let mut columns = Vec::with_capacity(column_names.len());
        for name in &column_names {
            let col = if name == "t" {
                Column::Time
            } else if let Some(j) = out_names.iter().position(|n| n == name) {
                Column::Output(j)
            } else if let Some(j) = in_names.iter().position(|n| n == name) {
                Column::Input(j)
            } else if let Some(j) = plant.state_names().iter().position(|n| n == name) {
                Column::State(j)
            } else if let Some(j) = meas.names()[meas_t + 1..].iter().position(|n| n == name) {
                Column::Signal(meas_t + 1 + j)
            } else if let Some(j) = plant.extra_names().iter().position(|n| n == name) {
                Column::Extra(j)
            } else if let Some(j) = name
                .strip_prefix("measured_")
                .and_then(|m| meas.names().iter().position(|n| n == m))
            {
                Column::Measured(j)
            } else {
                let mut avail = vec!["t".to_string()];
                avail.extend(out_names.iter().cloned());
                avail.extend(in_names.iter().cloned());
                avail.extend(plant.state_names().iter().cloned());
                avail.extend(signal_names.iter().cloned());
                avail.extend(plant.extra_names().iter().cloned());
                avail.push("measured_<signal>".into());
                return Err(SetupError::MissingSignal {
                    part: "trace".into(),
                    name: name.clone(),
                    kind: "traceable signals",
                    available: list(&avail),
                }
                .into());
            };
            columns.push(col);
        }

        let n_feeds = feeds.len();
        let integrator = AnyIntegrator::new(&config.integrator, n_x)
            .map_err(|source| SimError::Integrator { t: 0.0, source })?;
        let column_units = column_units(&plant, &columns, &feeds, &feed_signals, meas_t);
        let n_extra = plant.extra_names().len();
        let wants_extras = columns.iter().any(|c| matches!(c, Column::Extra(_)));
        Ok(Self {
            extra: vec![0.0; n_extra],
            wants_extras,
            column_units,
            x: x0.clone(),
            u: vec![0.0; in_names.len()],
            y: vec![0.0; out_names.len()],
            row: vec![0.0; columns.len()],
            column_names,
            plant,
            config,
            x0,
            commands_of,
            claimed,
            feeds,
            feed_mean: vec![false; n_feeds],
            feed_held: vec![false; n_feeds],
            monitors: Vec::new(),
            feed_signals,
            breakpoints,
            controllers,
            every,
            sensors: sens,
            meas,
            cmd,
            meas_t,
            integrator,
            columns,
            n_ticks,
            out_every,
        })
    }

    /// Adds a validity monitor, bound to the plant's signals: it sees the
    /// outputs at every tick and may stop the run
    /// ([`SimError::Invalid`]).
    pub fn with_monitor(mut self, mut monitor: Box<dyn Monitor>) -> Result<Self, SimError> {
        monitor.bind(PlantSignals {
            inputs: self.plant.input_names(),
            outputs: self.plant.output_names(),
        })?;
        self.monitors.push(monitor);
        Ok(self)
    }

    /// The conditions the monitors counted in the last run.
    pub fn warnings(&self) -> Vec<RunWarning> {
        self.monitors.iter().flat_map(|m| m.warnings()).collect()
    }

    /// The plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }

    /// The settings.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// The names of the trace columns, in order.
    pub fn column_names(&self) -> &[String] {
        &self.column_names
    }

    /// The unit of each trace column, in order (`s` for `t`; a plant
    /// signal's or feed signal's unit as they state it; `measured_<x>` that
    /// of `<x>`; empty where not known).
    pub fn column_units(&self) -> &[String] {
        &self.column_units
    }

    /// The feeds, in the order given to [`Simulation::new`].
    pub fn feeds(&self) -> &[Box<dyn Feed>] {
        &self.feeds
    }

    /// The state at the end of the last run (the initial state before).
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// Integrator work of the last run.
    pub fn integrator_stats(&self) -> IntegratorStats {
        self.integrator.stats()
    }

    fn tick_time(&self, k: u64) -> f64 {
        if k >= self.n_ticks {
            self.config.duration
        } else {
            k as f64 * self.config.tick
        }
    }

    /// Runs from `t = 0` to the end and returns the trace. Every run starts
    /// afresh from the initial state (feeds, controllers, sensors and
    /// integrator are reset), so repeated runs give bit-identical traces.
    /// `progress` is called after each trace row.
    pub fn run<F: FnMut(Progress)>(&mut self, mut progress: F) -> Result<Trace, SimError> {
        self.x.copy_from_slice(&self.x0);
        self.cmd.zero();
        self.integrator.reset();
        for f in self.feeds.iter_mut() {
            f.reset();
        }
        for c in self.controllers.iter_mut() {
            c.reset();
        }
        for (_, s) in self.sensors.iter_mut() {
            s.reset();
        }
        for m in self.monitors.iter_mut() {
            m.reset();
        }
        // Command-driven inputs hold the commands (zero now); feeds never
        // write them, so from here on they change only when a controller
        // updates.
        for (v, src) in self.u.iter_mut().zip(&self.commands_of) {
            if src.is_some() {
                *v = 0.0;
            }
        }
        let rows = (self.n_ticks / self.out_every + 2) as usize;
        let mut trace = Trace::new(self.column_names.clone(), rows);
        let fixed_step = (self.config.integrator.kind == IntegratorKind::Rk4)
            .then_some(self.config.integrator.step);
        let eps = 1e-9 * self.config.tick;
        for k in 0..=self.n_ticks {
            let t = self.tick_time(k);
            // 1. Outputs, with the inputs as they stand at t: the commands
            // held since the last update, the feeds' inputs at t.
            self.write_feed_inputs(t);
            self.plant.outputs(t, &self.x, &self.u, &mut self.y);
            for f in self.feeds.iter_mut() {
                f.observe(t, &self.y);
            }
            for m in self.monitors.iter_mut() {
                m.check(t, self.config.tick, &self.y)
                    .map_err(|violation| SimError::Invalid {
                        t,
                        violation: Box::new(violation),
                    })?;
            }
            // 2. Measurements.
            {
                let m = self.meas.values_mut();
                m[..self.y.len()].copy_from_slice(&self.y);
                for (j, sensor) in self.sensors.iter_mut() {
                    m[*j] = sensor.sample(self.y[*j]);
                }
                m[self.meas_t] = t;
                for (f, &(start, len)) in self.feeds.iter().zip(&self.feed_signals) {
                    f.write_signals(t, &self.y, &mut m[start..start + len]);
                }
            }
            // 3. Controllers (zero-order hold in between).
            let mut updated = false;
            for (c, &n) in self.controllers.iter_mut().zip(&self.every) {
                let due = if n == 0 { k == 0 } else { k % n == 0 };
                if due {
                    c.update(t, &self.meas, &mut self.cmd);
                    updated = true;
                }
            }
            if updated {
                let cmd = self.cmd.values();
                for &(j, i) in &self.claimed {
                    self.u[j] = cmd[i];
                }
            }
            // 4. Trace. Only a row reads the fed inputs at t after the feeds
            // observed the outputs: the integration below writes them anew
            // at every stage time (or their means, before each step).
            if k % self.out_every == 0 || k == self.n_ticks {
                self.write_feed_inputs(t);
                self.record(t, &mut trace);
                progress(Progress {
                    t,
                    duration: self.config.duration,
                });
            }
            if k == self.n_ticks {
                break;
            }
            // 5. Integrate to the next tick, stopping at breakpoints.
            let t_next = self.tick_time(k + 1);
            let mut ta = t;
            let bps = &self.breakpoints;
            let mut bi = 0;
            loop {
                while bi < bps.len() && bps[bi] <= ta + eps {
                    bi += 1;
                }
                let tb = if bi < bps.len() && bps[bi] < t_next - eps {
                    bps[bi]
                } else {
                    t_next
                };
                // A feed's inputs are evaluated at each stage time where
                // the integrator resolves them; where they vary within a
                // fixed (RK4) step, or where a whole event of theirs lies
                // inside the piece (a transition shorter than the
                // breakpoint resolution), they are held at their exact
                // mean over each step instead (their analytic integral),
                // so the integrated inputs are exact at every step's end.
                let mid = 0.5 * (ta + tb);
                // A feed whose inputs are constant on the piece is written
                // once, here, instead of at every stage.
                let mut n_sub = 1usize;
                let mut any_mean = false;
                let feeds = self.feeds.iter().zip(&mut self.feed_mean);
                for ((f, mean), held) in feeds.zip(&mut self.feed_held) {
                    let hidden = f.hidden_within(ta, tb);
                    let varies = f.varies_on(ta, tb);
                    *mean = hidden || (varies && fixed_step.is_some());
                    any_mean |= *mean;
                    *held = *mean;
                    if let (Some(h), true, false) = (fixed_step, varies, hidden) {
                        n_sub = n_sub.max(((tb - ta) / h).ceil().max(1.0) as usize);
                    }
                    if !*mean && f.constant_on(ta, tb) {
                        f.write_inputs(mid, mid, &mut self.u);
                        *held = true;
                    }
                }
                for j in 0..n_sub {
                    let frac = |i: usize| ta + (tb - ta) * i as f64 / n_sub as f64;
                    let sa = if j == 0 { ta } else { frac(j) };
                    let sb = if j + 1 == n_sub { tb } else { frac(j + 1) };
                    if any_mean {
                        for (f, &mean) in self.feeds.iter().zip(&self.feed_mean) {
                            if mean {
                                f.write_mean_inputs(sa, sb, &mut self.u);
                            }
                        }
                    }
                    let mut sys = Closed {
                        plant: &mut self.plant,
                        u: &mut self.u,
                        feeds: &self.feeds,
                        held: &self.feed_held,
                        piece: mid,
                        dim: self.x.len(),
                    };
                    // Every integrator returns `Ok` only with a finite
                    // state (a non-finite one is its `NonFinite` error), so
                    // the state needs no scan of its own here.
                    let done = self.integrator.integrate(&mut sys, sa, sb, &mut self.x);
                    if let Err(source) = done {
                        return Err(self.integrator_failure(t, source));
                    }
                }
                ta = tb;
                if tb >= t_next {
                    break;
                }
            }
            for f in self.feeds.iter_mut() {
                f.advance(t, t_next);
            }
        }
        Ok(trace)
    }

    /// The error for an integrator failure in the tick starting at `t`. In
    /// the first tick, derivatives that are not finite at the initial state
    /// are told with the state and value that cause them
    /// ([`non_finite_start`]); the integrator sees only a non-finite step
    /// (or, implicit, a singular matrix).
    fn integrator_failure(&mut self, t: f64, source: IntegratorError) -> SimError {
        if t == 0.0 {
            // The held commands are in `u` already; the feeds' inputs at 0.
            self.write_feed_inputs(0.0);
            if let Some(e) = non_finite_start(&mut self.plant, 0.0, &self.x0, &self.u) {
                return SimError::NonFiniteStart(Box::new(e));
            }
        }
        SimError::Integrator { t, source }
    }

    /// Writes the feeds' inputs at the tick `t` into the plant input vector.
    fn write_feed_inputs(&mut self, t: f64) {
        for f in &self.feeds {
            f.write_inputs(t, t, &mut self.u);
        }
    }

    fn record(&mut self, t: f64, trace: &mut Trace) {
        if self.wants_extras {
            self.plant.extras(t, &self.x, &self.u, &mut self.extra);
        }
        for (v, col) in self.row.iter_mut().zip(&self.columns) {
            *v = match *col {
                Column::Time => t,
                Column::Output(j) => self.y[j],
                Column::Input(j) => self.u[j],
                Column::State(j) => self.x[j],
                Column::Extra(j) => self.extra[j],
                Column::Signal(j) | Column::Measured(j) => self.meas.values()[j],
            };
        }
        trace.push_row(&self.row);
    }
}

/// The unit of each column (see [`Simulation::column_units`]).
fn column_units<P: Plant>(
    plant: &P,
    columns: &[Column],
    feeds: &[Box<dyn Feed>],
    feed_signals: &[(usize, usize)],
    meas_t: usize,
) -> Vec<String> {
    let pick = |units: &[String], j: usize| units.get(j).cloned().unwrap_or_default();
    let measurement_unit = |j: usize| -> String {
        if j < meas_t {
            return pick(plant.output_units(), j);
        }
        if j == meas_t {
            return "s".into();
        }
        for (f, &(start, len)) in feeds.iter().zip(feed_signals) {
            if (start..start + len).contains(&j) {
                return pick(&f.signal_units(), j - start);
            }
        }
        String::new()
    };
    columns
        .iter()
        .map(|c| match *c {
            Column::Time => "s".into(),
            Column::Output(j) => pick(plant.output_units(), j),
            Column::Input(j) => pick(plant.input_units(), j),
            Column::State(j) => pick(plant.state_units(), j),
            Column::Extra(j) => pick(plant.extra_units(), j),
            Column::Signal(j) | Column::Measured(j) => measurement_unit(j),
        })
        .collect()
}

fn feed_label(i: usize, f: &dyn Feed) -> String {
    format!("feed `{}` (#{})", f.name(), i + 1)
}

/// The plant with its inputs closed over, as an ODE system for one piece
/// of a tick: commands as held, fed inputs evaluated at each stage time.
struct Closed<'a, P: Plant> {
    plant: &'a mut P,
    u: &'a mut [f64],
    feeds: &'a [Box<dyn Feed>],
    /// Per feed: its inputs are held (already written) over this piece.
    held: &'a [bool],
    piece: f64,
    dim: usize,
}

impl<P: Plant> OdeSystem for Closed<'_, P> {
    fn dim(&self) -> usize {
        self.dim
    }

    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        for (f, &held) in self.feeds.iter().zip(self.held) {
            if !held {
                f.write_inputs(t, self.piece, self.u);
            }
        }
        self.plant.derivatives(t, x, self.u, dx);
    }
}
