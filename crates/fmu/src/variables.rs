//! The FMU's variables: value references, names, causality, units.
//!
//! One table, computed from the compiled model with the source's parameter
//! values, serves both the exporter (`modelDescription.xml`) and the
//! instance (value-reference lookup): the value reference of a variable is
//! its position in the table, and its index in the model description is
//! that plus one. The order:
//!
//! | block | causality | variability | initial |
//! |---|---|---|---|
//! | inputs `u` | input | continuous | (start 0) |
//! | outputs `y` | output | continuous | calculated |
//! | states `x` (a state named like an output gets the prefix `state.`) | local | continuous | exact (start 0) for a model file; calculated (static equilibrium) for the vehicle |
//! | derivatives `der(x)` | local | continuous | calculated |
//! | model parameters | parameter | fixed | exact |
//! | `initial.speed`, `control.yaw` (vehicle only) | parameter | fixed | exact |
//! | `solver.method`, `solver.step`, `solver.rtol`, `solver.atol` (co-simulation) | parameter | fixed | exact |

use crate::control::YawControl;
use crate::source::{Compiled, Parameter, SourceKind};

/// The co-simulation integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Classical RK4 with a fixed step (`solver.step`).
    Rk4 = 1,
    /// Adaptive Dormand-Prince 5(4) (`solver.rtol`, `solver.atol`,
    /// first trial step `solver.step`).
    Dopri5 = 2,
}

impl Method {
    /// From the enumeration value.
    pub fn from_value(v: i32) -> Option<Self> {
        match v {
            1 => Some(Method::Rk4),
            2 => Some(Method::Dopri5),
            _ => None,
        }
    }
}

/// Settings of the co-simulation integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solver {
    /// The method; default RK4.
    pub method: Method,
    /// RK4's fixed step, Dormand-Prince's first trial step \[s\]; default
    /// 1e-3. A communication step longer than this is split into equal
    /// steps no longer than it.
    pub step: f64,
    /// Relative tolerance of Dormand-Prince; default 1e-6.
    pub rtol: f64,
    /// Absolute tolerance of Dormand-Prince; default 1e-8.
    pub atol: f64,
}

impl Default for Solver {
    fn default() -> Self {
        Solver {
            method: Method::Rk4,
            step: 1e-3,
            rtol: 1e-6,
            atol: 1e-8,
        }
    }
}

/// `TypeDefinitions` name of `solver.method`'s enumeration.
pub const INTEGRATOR_TYPE: &str = "Integrator";
/// `TypeDefinitions` name of `control.yaw`'s enumeration.
pub const YAW_CONTROL_TYPE: &str = "YawControl";

/// The default initial speed of the vehicle FMU \[m/s\]: the paper's
/// manoeuvre speed.
pub const DEFAULT_SPEED: f64 = 12.5;

/// What a variable refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Model input `u[i]`.
    Input(usize),
    /// Model output `y[i]`.
    Output(usize),
    /// State `x[i]`.
    State(usize),
    /// Derivative `x'[i]`.
    Derivative(usize),
    /// Model parameter `i` of [`crate::source::ModelSource::parameters`].
    Parameter(usize),
    /// The vehicle's initial speed \[m/s\].
    InitialSpeed,
    /// `solver.method` (an enumeration, set with fmi2SetInteger).
    SolverMethod,
    /// `solver.step` \[s\].
    SolverStep,
    /// `solver.rtol`.
    SolverRtol,
    /// `solver.atol`.
    SolverAtol,
    /// `control.yaw` (vehicle only; an enumeration, set with
    /// fmi2SetInteger): the built-in yaw controller, [`crate::control`].
    ControlYaw,
}

/// FMI causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// `input`.
    Input,
    /// `output`.
    Output,
    /// `local`.
    Local,
    /// `parameter`.
    Parameter,
}

impl Causality {
    /// The XML attribute value.
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Parameter => "parameter",
        }
    }
}

/// One scalar variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Name, unique in the FMU.
    pub name: String,
    /// What it refers to.
    pub role: Role,
    /// Causality.
    pub causality: Causality,
    /// `continuous` or `fixed`.
    pub variability: &'static str,
    /// `exact`, `calculated`, or `None` (inputs: not given).
    pub initial: Option<&'static str>,
    /// Start value, where the causality and initial require one.
    pub start: Option<f64>,
    /// Unit (empty: none).
    pub unit: String,
    /// Description.
    pub description: String,
    /// For a derivative: the 1-based index of its state.
    pub derivative_of: Option<usize>,
    /// For an enumeration (an Integer-valued variable, rather than a
    /// Real): the name of its type in `TypeDefinitions`
    /// ([`INTEGRATOR_TYPE`], [`YAW_CONTROL_TYPE`]).
    pub enumeration: Option<&'static str>,
}

/// Every variable of an FMU.
#[derive(Debug, Clone, PartialEq)]
pub struct VariableTable {
    /// The variables, in value-reference order.
    pub vars: Vec<Variable>,
    /// Number of states.
    pub states: usize,
    /// Number of inputs.
    pub inputs: usize,
    /// Number of outputs.
    pub outputs: usize,
}

fn real(name: String, role: Role, causality: Causality, variability: &'static str) -> Variable {
    Variable {
        name,
        role,
        causality,
        variability,
        initial: None,
        start: None,
        unit: String::new(),
        description: String::new(),
        derivative_of: None,
        enumeration: None,
    }
}

/// Unit of a time derivative.
fn per_second(unit: &str) -> String {
    match unit {
        "" => "1/s".to_string(),
        u if u.contains(' ') || u.contains('/') => format!("({u})/s"),
        u => format!("{u}/s"),
    }
}

impl VariableTable {
    /// The table for a compiled model with `params` (the source's
    /// parameters and their start values).
    pub fn new(kind: SourceKind, compiled: &Compiled, params: &[Parameter]) -> Self {
        let m = &compiled.model;
        let mut vars = Vec::new();
        for (i, s) in m.inputs().iter().enumerate() {
            let mut v = real(
                s.name.clone(),
                Role::Input(i),
                Causality::Input,
                "continuous",
            );
            v.start = Some(0.0);
            v.unit = s.unit.clone();
            v.description = "model input".to_string();
            vars.push(v);
        }
        for (i, s) in m.outputs().iter().enumerate() {
            let mut v = real(
                s.name.clone(),
                Role::Output(i),
                Causality::Output,
                "continuous",
            );
            v.initial = Some("calculated");
            v.unit = s.unit.clone();
            v.description = "model output".to_string();
            vars.push(v);
        }
        let first_state = vars.len();
        // A state named like an input or output (an auxiliary integrator
        // reported as an output) gets the prefix `state.`.
        let taken: Vec<String> = vars.iter().map(|v| v.name.clone()).collect();
        let state_names: Vec<String> = m
            .states()
            .iter()
            .map(|s| {
                if taken.contains(&s.name) {
                    format!("state.{}", s.name)
                } else {
                    s.name.clone()
                }
            })
            .collect();
        for (i, s) in m.states().iter().enumerate() {
            let mut v = real(
                state_names[i].clone(),
                Role::State(i),
                Causality::Local,
                "continuous",
            );
            match kind {
                SourceKind::ModelFile => {
                    v.initial = Some("exact");
                    v.start = Some(0.0);
                }
                SourceKind::Vehicle => v.initial = Some("calculated"),
            }
            v.unit = s.unit.clone();
            v.description = "state".to_string();
            vars.push(v);
        }
        for (i, s) in m.states().iter().enumerate() {
            let mut v = real(
                format!("der({})", state_names[i]),
                Role::Derivative(i),
                Causality::Local,
                "continuous",
            );
            v.initial = Some("calculated");
            v.unit = per_second(&s.unit);
            v.derivative_of = Some(first_state + i + 1);
            v.description = format!("time derivative of {}", s.name);
            vars.push(v);
        }
        for (i, p) in params.iter().enumerate() {
            let mut v = real(
                p.name.clone(),
                Role::Parameter(i),
                Causality::Parameter,
                "fixed",
            );
            v.initial = Some("exact");
            v.start = Some(p.value);
            v.unit = p.unit.clone();
            v.description = p.description.clone();
            vars.push(v);
        }
        let mut extra = |name: &str, role, start, unit: &str, description: &str| {
            let mut v = real(name.to_string(), role, Causality::Parameter, "fixed");
            v.initial = Some("exact");
            v.start = Some(start);
            v.unit = unit.to_string();
            v.description = description.to_string();
            v.enumeration = match role {
                Role::SolverMethod => Some(INTEGRATOR_TYPE),
                Role::ControlYaw => Some(YAW_CONTROL_TYPE),
                _ => None,
            };
            vars.push(v);
        };
        if kind == SourceKind::Vehicle {
            extra(
                "initial.speed",
                Role::InitialSpeed,
                DEFAULT_SPEED,
                "m/s",
                "initial forward speed; the states start at the static equilibrium driving straight at it",
            );
            extra(
                "control.yaw",
                Role::ControlYaw,
                YawControl::None as i32 as f64,
                "",
                "built-in yaw controller (co-simulation only): none, steer (PI through steer_motor_current) or brake (PI through brake_current_fl..rr, slip-limited), the scenario defaults, ticked every 1 ms; it drives the inputs it claims",
            );
        }
        let s = Solver::default();
        extra(
            "solver.method",
            Role::SolverMethod,
            s.method as i32 as f64,
            "",
            "co-simulation integrator: rk4 (fixed step) or dopri5 (adaptive)",
        );
        extra(
            "solver.step",
            Role::SolverStep,
            s.step,
            "s",
            "co-simulation: RK4 fixed step (a communication step is split into equal steps no longer than this), Dormand-Prince first trial step",
        );
        extra(
            "solver.rtol",
            Role::SolverRtol,
            s.rtol,
            "",
            "co-simulation: relative tolerance of Dormand-Prince",
        );
        extra(
            "solver.atol",
            Role::SolverAtol,
            s.atol,
            "",
            "co-simulation: absolute tolerance of Dormand-Prince, in state units",
        );
        VariableTable {
            vars,
            states: m.state_count(),
            inputs: m.inputs().len(),
            outputs: m.outputs().len(),
        }
    }

    /// The variable with value reference `vr`.
    pub fn get(&self, vr: u32) -> Option<&Variable> {
        self.vars.get(vr as usize)
    }

    /// The value reference of the variable named `name`.
    pub fn vr(&self, name: &str) -> Option<u32> {
        self.vars
            .iter()
            .position(|v| v.name == name)
            .map(|i| i as u32)
    }
}
