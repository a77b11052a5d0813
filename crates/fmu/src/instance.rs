//! One FMU instance: the FMI 2.0 state machine over a compiled model, in
//! safe Rust. The C entry points (`ffi.rs`) only convert arguments and
//! call these methods.
//!
//! Every method returns a [`FmuError`] for a call the standard does not
//! allow (a value reference out of range, a non-finite value, a negative
//! or misplaced step, a call in the wrong phase); the instance then enters
//! the error phase, from which only getters, [`Instance::reset`] and
//! freeing are accepted, as FMI 2.0 prescribes after `fmi2Error`.

use bondsim_engine::Evaluator;
use bondsim_ode::{AnyIntegrator, Integrator, IntegratorKind, IntegratorSettings, OdeSystem};

use crate::control::{BuiltIn, YawControl};
use crate::error::FmuError;
use crate::source::{Compiled, ModelSource, SourceKind};
use crate::variables::{Method, Role, Solver, VariableTable};

/// Model Exchange or Co-Simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// The importer integrates (`fmi2ModelExchange`).
    ModelExchange,
    /// The FMU integrates in `fmi2DoStep` (`fmi2CoSimulation`).
    CoSimulation,
}

/// Where the instance is in the FMI 2.0 state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// After instantiation or reset: parameters and start values may be set.
    Instantiated,
    /// Between fmi2EnterInitializationMode and fmi2ExitInitializationMode.
    Initialization,
    /// Model Exchange event mode.
    EventMode,
    /// Model Exchange continuous-time mode.
    ContinuousTime,
    /// Co-Simulation: ready for fmi2DoStep.
    StepComplete,
    /// After fmi2Terminate.
    Terminated,
    /// After a call returned fmi2Error.
    Error,
}

impl Phase {
    fn describe(self) -> &'static str {
        match self {
            Phase::Instantiated => "before fmi2EnterInitializationMode",
            Phase::Initialization => "in initialization mode",
            Phase::EventMode => "in event mode",
            Phase::ContinuousTime => "in continuous-time mode",
            Phase::StepComplete => "after initialization (co-simulation step mode)",
            Phase::Terminated => "after fmi2Terminate",
            Phase::Error => "after an error",
        }
    }
}

struct System<'a> {
    ev: &'a mut Evaluator,
    u: &'a [f64],
    n: usize,
}

impl OdeSystem for System<'_> {
    fn dim(&self) -> usize {
        self.n
    }
    #[inline]
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.ev.derivatives(t, x, self.u, dx);
    }
}

/// An FMU instance.
pub struct Instance {
    source: ModelSource,
    table: VariableTable,
    kind: Kind,
    phase: Phase,
    /// Parameter values (same order as `params`).
    values: Vec<f64>,
    values_dirty: bool,
    speed: f64,
    solver: Solver,
    /// `control.yaw`: which built-in yaw controller runs.
    yaw: YawControl,
    /// The built-in controller, from fmi2ExitInitializationMode on.
    builtin: Option<BuiltIn>,
    compiled: Compiled,
    evaluator: Evaluator,
    integrator: Option<AnyIntegrator>,
    time: f64,
    x: Vec<f64>,
    u: Vec<f64>,
    dx: Vec<f64>,
    y: Vec<f64>,
    /// Whether `dx` belongs to the current (t, x, u).
    dx_fresh: bool,
    /// Whether `y` belongs to the current (t, x, u).
    y_fresh: bool,
    /// The warnings [`Instance::take_warnings`] has returned.
    warned: Vec<String>,
}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("model", &self.source.name)
            .field("kind", &self.kind)
            .field("phase", &self.phase)
            .field("time", &self.time)
            .finish()
    }
}

/// Checks that an output buffer has room for `n` values.
fn check_len(function: &'static str, what: &str, given: usize, n: usize) -> Result<(), FmuError> {
    if given != n {
        return Err(FmuError::bad(
            function,
            format!("{what}: {given} values given, the model has {n}"),
        ));
    }
    Ok(())
}

impl Instance {
    /// Compiles `source` with its own parameter values.
    pub fn new(source: ModelSource, kind: Kind) -> Result<Self, FmuError> {
        let params = source.parameters()?;
        let values: Vec<f64> = params.iter().map(|p| p.value).collect();
        let compiled = source.compile(&values)?;
        let table = VariableTable::new(source.kind, &compiled, &params);
        let evaluator = compiled.evaluator();
        let speed = crate::variables::DEFAULT_SPEED;
        let x = compiled.initial_state(speed);
        let (n, m, p) = (table.states, table.inputs, table.outputs);
        Ok(Instance {
            source,
            table,
            kind,
            phase: Phase::Instantiated,
            values,
            values_dirty: false,
            speed,
            solver: Solver::default(),
            yaw: YawControl::None,
            builtin: None,
            compiled,
            evaluator,
            integrator: None,
            time: 0.0,
            x,
            u: vec![0.0; m],
            dx: vec![0.0; n],
            y: vec![0.0; p],
            dx_fresh: false,
            y_fresh: false,
            warned: Vec::new(),
        })
    }

    /// The warnings of the compiled model not returned before: for the
    /// vehicle, its parameters outside their plausible range
    /// (`bondsim_vehicle::params::ranges`), as `bondsim run` prints them,
    /// prefixed with the resources' origin. The FMI layer logs them.
    pub fn take_warnings(&mut self) -> Vec<String> {
        let Some(v) = &self.compiled.vehicle else {
            return Vec::new();
        };
        let now: Vec<String> = v
            .params()
            .warnings()
            .iter()
            .map(|w| format!("{}: {w}", self.source.origin))
            .collect();
        let new: Vec<String> = now
            .into_iter()
            .filter(|w| !self.warned.contains(w))
            .collect();
        self.warned.extend(new.iter().cloned());
        new
    }

    /// The variables.
    pub fn table(&self) -> &VariableTable {
        &self.table
    }

    /// The phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Model Exchange or Co-Simulation.
    pub fn kind(&self) -> Kind {
        self.kind
    }

    /// Current time \[s\].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Runs `f`; an error puts the instance into the error phase.
    fn guard<T>(
        &mut self,
        f: impl FnOnce(&mut Self) -> Result<T, FmuError>,
    ) -> Result<T, FmuError> {
        let r = f(self);
        if r.is_err() {
            self.phase = Phase::Error;
        }
        r
    }

    fn require(&self, function: &'static str, allowed: &[Phase]) -> Result<(), FmuError> {
        if self.phase == Phase::Error && !allowed.contains(&Phase::Error) {
            return Err(FmuError::Failed { function });
        }
        if allowed.contains(&self.phase) {
            Ok(())
        } else {
            Err(FmuError::OutOfOrder {
                function,
                phase: self.phase.describe(),
            })
        }
    }

    /// Marks the instance failed (after a caught panic).
    pub fn fail(&mut self) {
        self.phase = Phase::Error;
    }

    /// Recompiles when parameters changed since the last compile.
    fn ensure_compiled(&mut self) -> Result<(), FmuError> {
        if self.values_dirty {
            let compiled = self.source.compile(&self.values)?;
            self.compiled.check_same_structure(&compiled)?;
            self.evaluator = compiled.evaluator();
            self.compiled = compiled;
            self.values_dirty = false;
            self.invalidate();
            if self.source.kind == SourceKind::Vehicle {
                self.x = self.compiled.initial_state(self.speed);
            }
        }
        Ok(())
    }

    /// Forgets the derivatives and outputs: time, states or inputs changed.
    #[inline]
    fn invalidate(&mut self) {
        self.dx_fresh = false;
        self.y_fresh = false;
    }

    /// The derivatives at the current (t, x, u), evaluated at most once
    /// per change (lazily: a co-simulation step that nobody asks
    /// derivatives of never evaluates them).
    fn evaluate_derivatives(&mut self) {
        if !self.dx_fresh {
            self.evaluator
                .derivatives(self.time, &self.x, &self.u, &mut self.dx);
            self.dx_fresh = true;
        }
    }

    /// The outputs at the current (t, x, u), evaluated at most once per
    /// change and only when one is read.
    fn evaluate_outputs(&mut self) {
        if !self.y_fresh {
            self.evaluator
                .outputs(self.time, &self.x, &self.u, &mut self.y);
            self.y_fresh = true;
        }
    }

    /// fmi2SetupExperiment: the start time (tolerance and stop time are
    /// accepted and not used).
    pub fn setup_experiment(&mut self, start: f64) -> Result<(), FmuError> {
        self.guard(|s| {
            s.require("fmi2SetupExperiment", &[Phase::Instantiated])?;
            if !start.is_finite() {
                return Err(FmuError::bad(
                    "fmi2SetupExperiment",
                    format!("start time {start} is not finite"),
                ));
            }
            s.time = start;
            s.invalidate();
            Ok(())
        })
    }

    /// fmi2EnterInitializationMode.
    pub fn enter_initialization(&mut self) -> Result<(), FmuError> {
        self.guard(|s| {
            s.require("fmi2EnterInitializationMode", &[Phase::Instantiated])?;
            s.phase = Phase::Initialization;
            Ok(())
        })
    }

    /// fmi2ExitInitializationMode: compiles with the parameters set and, for
    /// co-simulation, builds the integrator.
    pub fn exit_initialization(&mut self) -> Result<(), FmuError> {
        self.guard(|s| {
            s.require("fmi2ExitInitializationMode", &[Phase::Initialization])?;
            s.ensure_compiled()?;
            match s.kind {
                Kind::ModelExchange if s.yaw != YawControl::None => {
                    return Err(FmuError::bad(
                        "fmi2ExitInitializationMode",
                        format!(
                            "`control.yaw` = {}: the built-in controllers run in co-simulation only (they are discrete, ticked every period); use the co-simulation interface or leave it at none",
                            s.yaw.name()
                        ),
                    ));
                }
                Kind::ModelExchange => s.phase = Phase::EventMode,
                Kind::CoSimulation => {
                    s.builtin = match &s.compiled.vehicle {
                        Some(v) => BuiltIn::new(s.yaw, v, s.time).map_err(|m| {
                            FmuError::bad(
                                "fmi2ExitInitializationMode",
                                format!("`control.yaw` = {}: {m}", s.yaw.name()),
                            )
                        })?,
                        None => None,
                    };
                    // Its commands start at zero, as in a run.
                    if let Some(b) = &s.builtin {
                        for &i in b.claimed() {
                            s.u[i] = 0.0;
                        }
                    }
                    let settings = IntegratorSettings {
                        kind: match s.solver.method {
                            Method::Rk4 => IntegratorKind::Rk4,
                            Method::Dopri5 => IntegratorKind::Dopri5,
                        },
                        step: s.solver.step,
                        rtol: s.solver.rtol,
                        atol: s.solver.atol,
                        ..IntegratorSettings::default()
                    };
                    let integ = AnyIntegrator::new(&settings, s.table.states).map_err(|e| {
                        FmuError::bad(
                            "fmi2ExitInitializationMode",
                            format!("solver settings: {e}"),
                        )
                    })?;
                    s.integrator = Some(integ);
                    s.phase = Phase::StepComplete;
                }
            }
            Ok(())
        })
    }

    /// fmi2Terminate.
    pub fn terminate(&mut self) -> Result<(), FmuError> {
        self.guard(|s| {
            s.require(
                "fmi2Terminate",
                &[Phase::EventMode, Phase::ContinuousTime, Phase::StepComplete],
            )?;
            s.phase = Phase::Terminated;
            Ok(())
        })
    }

    /// fmi2Reset: back to the state right after instantiation.
    pub fn reset(&mut self) -> Result<(), FmuError> {
        let fresh = Instance::new(self.source.clone(), self.kind)?;
        *self = fresh;
        Ok(())
    }

    const GET_PHASES: [Phase; 7] = [
        Phase::Initialization,
        Phase::EventMode,
        Phase::ContinuousTime,
        Phase::StepComplete,
        Phase::Terminated,
        Phase::Error,
        Phase::Instantiated,
    ];

    /// fmi2GetReal.
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), FmuError> {
        const F: &str = "fmi2GetReal";
        // Getting before initialization is allowed for parameters and
        // start values only; computed values need the initialization mode.
        self.require(F, &Self::GET_PHASES)?;
        check_len(F, "values", out.len(), vrs.len())?;
        let computing = self.phase != Phase::Instantiated && self.phase != Phase::Error;
        if computing {
            self.guard(|s| s.ensure_compiled())?;
        }
        for (&vr, slot) in vrs.iter().zip(out.iter_mut()) {
            *slot = match self.role(F, vr)? {
                Role::Input(i) => self.u[i],
                Role::State(i) => self.x[i],
                Role::Parameter(i) => self.values[i],
                Role::InitialSpeed => self.speed,
                Role::SolverStep => self.solver.step,
                Role::SolverRtol => self.solver.rtol,
                Role::SolverAtol => self.solver.atol,
                Role::Output(_) | Role::Derivative(_) if !computing => {
                    return self.guard(|s| {
                        Err(FmuError::OutOfOrder {
                            function: "fmi2GetReal of an output or derivative",
                            phase: s.phase.describe(),
                        })
                    });
                }
                Role::Output(i) => {
                    self.evaluate_outputs();
                    self.y[i]
                }
                Role::Derivative(i) => {
                    self.evaluate_derivatives();
                    self.dx[i]
                }
                Role::SolverMethod | Role::ControlYaw => {
                    return self.guard(|_| Err(wrong_type(F, vr, "Integer")));
                }
            };
        }
        Ok(())
    }

    /// The role of value reference `vr` (no allocation: the hot path of
    /// every getter), or an unknown-reference error.
    #[inline]
    fn role(&mut self, function: &'static str, vr: u32) -> Result<Role, FmuError> {
        match self.table.get(vr) {
            Some(v) => Ok(v.role),
            None => {
                let count = self.table.vars.len();
                self.guard(|_| {
                    Err(FmuError::UnknownReference {
                        function,
                        vr,
                        count,
                    })
                })
            }
        }
    }

    /// fmi2SetReal.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError> {
        const F: &str = "fmi2SetReal";
        self.guard(|s| {
            s.require(
                F,
                &[
                    Phase::Instantiated,
                    Phase::Initialization,
                    Phase::EventMode,
                    Phase::ContinuousTime,
                    Phase::StepComplete,
                ],
            )?;
            check_len(F, "values", values.len(), vrs.len())?;
            let before_init = matches!(s.phase, Phase::Instantiated | Phase::Initialization);
            for (&vr, &value) in vrs.iter().zip(values) {
                let count = s.table.vars.len();
                let Some(v) = s.table.get(vr) else {
                    return Err(FmuError::UnknownReference { function: F, vr, count });
                };
                if !value.is_finite() {
                    return Err(FmuError::bad(F, format!("`{}` = {value}: values must be finite", v.name)));
                }
                let fixed = |name: &str| {
                    FmuError::bad(
                        F,
                        format!("`{name}` is a fixed parameter or start value: it may be set only before fmi2ExitInitializationMode"),
                    )
                };
                match v.role {
                    // An input the built-in controller drives keeps its
                    // command (docs/interop.md).
                    Role::Input(i) if s.builtin.as_ref().is_some_and(|b| b.drives(i)) => {}
                    Role::Input(i) => s.u[i] = value,
                    Role::State(_) | Role::Parameter(_) | Role::InitialSpeed | Role::SolverStep
                    | Role::SolverRtol | Role::SolverAtol
                        if !before_init =>
                    {
                        return Err(fixed(&v.name));
                    }
                    Role::State(i) => {
                        if s.source.kind == SourceKind::Vehicle {
                            return Err(FmuError::bad(
                                F,
                                format!("`{}` is calculated from `initial.speed` (static equilibrium); set that instead", v.name),
                            ));
                        }
                        s.x[i] = value;
                    }
                    Role::Parameter(i) => {
                        if s.values[i].to_bits() != value.to_bits() {
                            s.values[i] = value;
                            s.values_dirty = true;
                        }
                    }
                    Role::InitialSpeed => {
                        s.speed = value;
                        s.x = s.compiled.initial_state(value);
                    }
                    Role::SolverStep | Role::SolverRtol | Role::SolverAtol => {
                        if value <= 0.0 {
                            return Err(FmuError::bad(F, format!("`{}` = {value}: must be > 0", v.name)));
                        }
                        match v.role {
                            Role::SolverStep => s.solver.step = value,
                            Role::SolverRtol => s.solver.rtol = value,
                            _ => s.solver.atol = value,
                        }
                    }
                    Role::Output(_) | Role::Derivative(_) => {
                        return Err(FmuError::bad(F, format!("`{}` is computed by the model and cannot be set", v.name)));
                    }
                    Role::SolverMethod | Role::ControlYaw => return Err(wrong_type(F, vr, "Integer")),
                }
            }
            s.invalidate();
            Ok(())
        })
    }

    /// fmi2GetInteger (`solver.method`, `control.yaw`).
    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), FmuError> {
        const F: &str = "fmi2GetInteger";
        self.require(F, &Self::GET_PHASES)?;
        check_len(F, "values", out.len(), vrs.len())?;
        for (&vr, slot) in vrs.iter().zip(out.iter_mut()) {
            *slot = match self.role(F, vr)? {
                Role::SolverMethod => self.solver.method as i32,
                Role::ControlYaw => self.yaw as i32,
                _ => return self.guard(|_| Err(wrong_type(F, vr, "Real"))),
            };
        }
        Ok(())
    }

    /// fmi2SetInteger (`solver.method`: 1 = rk4, 2 = dopri5; the vehicle's
    /// `control.yaw`: 1 = none, 2 = steer, 3 = brake).
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmuError> {
        const F: &str = "fmi2SetInteger";
        self.guard(|s| {
            s.require(F, &[Phase::Instantiated, Phase::Initialization])?;
            check_len(F, "values", values.len(), vrs.len())?;
            for (&vr, &value) in vrs.iter().zip(values) {
                let count = s.table.vars.len();
                let Some(v) = s.table.get(vr) else {
                    return Err(FmuError::UnknownReference {
                        function: F,
                        vr,
                        count,
                    });
                };
                match v.role {
                    Role::SolverMethod => {
                        s.solver.method = Method::from_value(value).ok_or_else(|| {
                            FmuError::bad(
                                F,
                                format!(
                                    "`solver.method` = {value}: expected 1 (rk4) or 2 (dopri5)"
                                ),
                            )
                        })?;
                    }
                    Role::ControlYaw => {
                        s.yaw = YawControl::from_value(value).ok_or_else(|| {
                            FmuError::bad(
                                F,
                                format!(
                                    "`control.yaw` = {value}: expected 1 (none), 2 (steer) or 3 (brake)"
                                ),
                            )
                        })?;
                    }
                    _ => return Err(wrong_type(F, vr, "Real")),
                }
            }
            Ok(())
        })
    }

    /// A getter or setter for a type this FMU has no variables of
    /// (Boolean, String): only an empty call succeeds.
    pub fn no_variables(&mut self, function: &'static str, vrs: &[u32]) -> Result<(), FmuError> {
        match vrs.first() {
            None => Ok(()),
            Some(&vr) => {
                let count = self.table.vars.len();
                self.guard(|_| {
                    Err(FmuError::UnknownReference {
                        function,
                        vr,
                        count,
                    })
                })
            }
        }
    }

    /// fmi2DoStep: integrates from `t` to `t + h` with the inputs held.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmuError> {
        const F: &str = "fmi2DoStep";
        self.guard(|s| {
            s.require(F, &[Phase::StepComplete])?;
            if !(h.is_finite() && h > 0.0) {
                return Err(FmuError::bad(
                    F,
                    format!("communication step size {h} s: must be finite and > 0"),
                ));
            }
            let tol = 1e-9 * s.time.abs().max(h).max(1e-9);
            if !t.is_finite() || (t - s.time).abs() > tol {
                return Err(FmuError::bad(
                    F,
                    format!(
                        "current communication point {t} s differs from the FMU's time {} s",
                        s.time
                    ),
                ));
            }
            let end = t + h;
            let n = s.table.states;
            let integ = s
                .integrator
                .as_mut()
                .expect("built at fmi2ExitInitializationMode");
            // Without a built-in controller: one piece. With one: ticks at
            // its times (k P), the inputs it drives held in between, as
            // `bondsim run`'s runner does.
            let mut ta = t;
            loop {
                let mut tb = end;
                if let Some(b) = s.builtin.as_mut() {
                    let eps = 1e-9 * b.period_s();
                    if b.next_tick() <= ta + eps {
                        s.evaluator.outputs(ta, &s.x, &s.u, &mut s.y);
                        b.tick(ta, &s.x, &mut s.u, &s.y);
                    }
                    if b.next_tick() < end - eps {
                        tb = b.next_tick();
                    }
                }
                let mut sys = System {
                    ev: &mut s.evaluator,
                    u: &s.u,
                    n,
                };
                integ
                    .integrate(&mut sys, ta, tb, &mut s.x)
                    .map_err(|e| FmuError::Integration {
                        t: ta,
                        message: e.to_string(),
                    })?;
                if tb >= end {
                    break;
                }
                ta = tb;
            }
            s.time = end;
            s.invalidate();
            Ok(())
        })
    }

    /// fmi2SetTime.
    pub fn set_time(&mut self, t: f64) -> Result<(), FmuError> {
        self.guard(|s| {
            s.require("fmi2SetTime", &[Phase::EventMode, Phase::ContinuousTime])?;
            if !t.is_finite() {
                return Err(FmuError::bad(
                    "fmi2SetTime",
                    format!("time {t} is not finite"),
                ));
            }
            s.time = t;
            s.invalidate();
            Ok(())
        })
    }

    /// fmi2SetContinuousStates.
    pub fn set_states(&mut self, x: &[f64]) -> Result<(), FmuError> {
        const F: &str = "fmi2SetContinuousStates";
        self.guard(|s| {
            s.require(F, &[Phase::EventMode, Phase::ContinuousTime])?;
            check_len(F, "states", x.len(), s.table.states)?;
            if let Some(i) = x.iter().position(|v| !v.is_finite()) {
                return Err(FmuError::bad(
                    F,
                    format!(
                        "state `{}` = {}: values must be finite",
                        s.table.vars[s.first_state() + i].name,
                        x[i]
                    ),
                ));
            }
            s.x.copy_from_slice(x);
            s.invalidate();
            Ok(())
        })
    }

    fn first_state(&self) -> usize {
        self.table.inputs + self.table.outputs
    }

    const ME_READ: [Phase; 5] = [
        Phase::Initialization,
        Phase::EventMode,
        Phase::ContinuousTime,
        Phase::Terminated,
        Phase::Error,
    ];

    /// fmi2GetContinuousStates.
    pub fn get_states(&mut self, out: &mut [f64]) -> Result<(), FmuError> {
        const F: &str = "fmi2GetContinuousStates";
        self.require(F, &Self::ME_READ)?;
        let n = self.table.states;
        self.guard(|s| {
            check_len(F, "states", out.len(), n)?;
            s.ensure_compiled()
        })?;
        out.copy_from_slice(&self.x);
        Ok(())
    }

    /// fmi2GetDerivatives.
    pub fn get_derivatives(&mut self, out: &mut [f64]) -> Result<(), FmuError> {
        const F: &str = "fmi2GetDerivatives";
        self.require(F, &Self::ME_READ)?;
        let n = self.table.states;
        self.guard(|s| {
            check_len(F, "derivatives", out.len(), n)?;
            s.ensure_compiled()
        })?;
        self.evaluate_derivatives();
        out.copy_from_slice(&self.dx);
        Ok(())
    }

    /// fmi2GetNominalsOfContinuousStates: 1 for every state.
    pub fn get_nominals(&mut self, out: &mut [f64]) -> Result<(), FmuError> {
        const F: &str = "fmi2GetNominalsOfContinuousStates";
        self.require(
            F,
            &[
                Phase::Instantiated,
                Phase::Initialization,
                Phase::EventMode,
                Phase::ContinuousTime,
                Phase::Terminated,
                Phase::Error,
            ],
        )?;
        let n = self.table.states;
        self.guard(|_| check_len(F, "nominals", out.len(), n))?;
        out.fill(1.0);
        Ok(())
    }

    /// fmi2GetEventIndicators: the model has none.
    pub fn get_event_indicators(&mut self, n: usize) -> Result<(), FmuError> {
        const F: &str = "fmi2GetEventIndicators";
        self.require(F, &Self::ME_READ)?;
        self.guard(|_| check_len(F, "event indicators", n, 0))
    }

    /// fmi2EnterEventMode.
    pub fn enter_event_mode(&mut self) -> Result<(), FmuError> {
        self.guard(|s| {
            s.require(
                "fmi2EnterEventMode",
                &[Phase::EventMode, Phase::ContinuousTime],
            )?;
            s.phase = Phase::EventMode;
            Ok(())
        })
    }

    /// fmi2NewDiscreteStates: nothing discrete; no further iteration or
    /// time event.
    pub fn new_discrete_states(&mut self) -> Result<(), FmuError> {
        self.guard(|s| s.require("fmi2NewDiscreteStates", &[Phase::EventMode]))
    }

    /// fmi2EnterContinuousTimeMode.
    pub fn enter_continuous_time_mode(&mut self) -> Result<(), FmuError> {
        self.guard(|s| {
            s.require("fmi2EnterContinuousTimeMode", &[Phase::EventMode])?;
            s.phase = Phase::ContinuousTime;
            Ok(())
        })
    }

    /// fmi2CompletedIntegratorStep: never asks for an event.
    pub fn completed_integrator_step(&mut self) -> Result<(), FmuError> {
        self.guard(|s| s.require("fmi2CompletedIntegratorStep", &[Phase::ContinuousTime]))
    }

    /// Whether a function belonging to `kind` may be called on this
    /// instance.
    pub fn check_kind(&mut self, function: &'static str, kind: Kind) -> Result<(), FmuError> {
        if self.kind == kind {
            return Ok(());
        }
        let what = match self.kind {
            Kind::ModelExchange => "a model-exchange instance",
            Kind::CoSimulation => "a co-simulation instance",
        };
        self.guard(|_| Err(FmuError::bad(function, format!("not available on {what}"))))
    }
}

fn wrong_type(function: &'static str, vr: u32, actual: &str) -> FmuError {
    FmuError::bad(
        function,
        format!("value reference {vr} is a variable of type {actual}"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn rlc(kind: Kind) -> Instance {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/rlc.toml");
        Instance::new(ModelSource::model_file(&path).unwrap(), kind).unwrap()
    }

    #[test]
    fn a_parameter_set_before_initialization_is_used() {
        let mut fmu = rlc(Kind::ModelExchange);
        let supply = fmu.table().vr("supply").unwrap();
        fmu.set_real(&[supply], &[24.0]).unwrap();
        fmu.enter_initialization().unwrap();
        fmu.exit_initialization().unwrap();
        let mut dx = [0.0; 2];
        fmu.get_derivatives(&mut dx).unwrap();
        assert_eq!(dx, [24.0, 0.0]);
    }

    #[test]
    fn bad_calls_are_errors_and_reset_recovers() {
        let mut fmu = rlc(Kind::CoSimulation);
        let err = fmu.do_step(0.0, 1e-3).unwrap_err().to_string();
        assert!(
            err.contains("not allowed before fmi2EnterInitializationMode"),
            "{err}"
        );
        assert_eq!(fmu.phase(), Phase::Error);
        let err = fmu.enter_initialization().unwrap_err().to_string();
        assert!(err.contains("error state"), "{err}");
        fmu.reset().unwrap();
        fmu.enter_initialization().unwrap();
        fmu.exit_initialization().unwrap();
        let err = fmu.set_real(&[999], &[1.0]).unwrap_err().to_string();
        assert!(err.contains("unknown value reference 999"), "{err}");
        fmu.reset().unwrap();
        let supply = fmu.table().vr("supply").unwrap();
        let err = fmu
            .set_real(&[supply], &[f64::NAN])
            .unwrap_err()
            .to_string();
        assert!(err.contains("must be finite"), "{err}");
        fmu.reset().unwrap();
        fmu.enter_initialization().unwrap();
        fmu.exit_initialization().unwrap();
        for (t, h) in [(0.0, -1e-3), (0.0, 0.0), (0.0, f64::NAN), (0.5, 1e-3)] {
            assert!(fmu.do_step(t, h).is_err(), "t = {t}, h = {h}");
            fmu.reset().unwrap();
            fmu.enter_initialization().unwrap();
            fmu.exit_initialization().unwrap();
        }
        let i = fmu.table().vr("i").unwrap();
        let err = fmu.set_real(&[i], &[1.0]).unwrap_err().to_string();
        assert!(err.contains("computed by the model"), "{err}");
        fmu.reset().unwrap();
        fmu.enter_initialization().unwrap();
        fmu.exit_initialization().unwrap();
        let err = fmu.set_real(&[supply], &[1.0]).unwrap_err().to_string();
        assert!(
            err.contains("only before fmi2ExitInitializationMode"),
            "{err}"
        );
        let mut me = rlc(Kind::CoSimulation);
        assert!(
            me.check_kind("fmi2GetDerivatives", Kind::ModelExchange)
                .is_err()
        );
    }

    fn quarter_car(kind: Kind) -> Instance {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/quarter_car.toml");
        Instance::new(ModelSource::model_file(&path).unwrap(), kind).unwrap()
    }

    #[test]
    fn lazily_evaluated_values_follow_every_change() {
        // Outputs and derivatives are evaluated only when read, each at
        // most once per change of (t, x, u): reading one must not leave the
        // other stale, and every setter must invalidate both.
        let mut fmu = quarter_car(Kind::ModelExchange);
        fmu.enter_initialization().unwrap();
        fmu.exit_initialization().unwrap();
        let t = fmu.table().clone();
        let road = t.vr("road_velocity").unwrap();
        let der_tyre = t.vr("der(tyre.q)").unwrap();
        let force = t.vr("suspension_force").unwrap();
        let mut v = [0.0; 2];
        fmu.get_real(&[der_tyre, force], &mut v).unwrap();
        // At rest: the tyre's compression rate is v_road - v_wheel = 0.
        assert_eq!(v[0], 0.0);
        fmu.set_real(&[road], &[0.25]).unwrap();
        let mut d = [0.0];
        fmu.get_real(&[der_tyre], &mut d).unwrap();
        assert_eq!(d[0], 0.25, "the derivative follows the input");
        let mut dx = vec![0.0; t.states];
        fmu.get_derivatives(&mut dx).unwrap();
        assert!(dx.contains(&0.25));
        // A state change reaches outputs read afterwards: compressing the
        // spring by 1 cm adds k_spring * 0.01 = 200 N.
        let mut x = vec![0.0; t.states];
        fmu.get_states(&mut x).unwrap();
        let spring = t.vr("spring.q").unwrap() as usize - (t.inputs + t.outputs);
        x[spring] += 0.01;
        fmu.set_states(&x).unwrap();
        let mut f = [0.0];
        fmu.get_real(&[force], &mut f).unwrap();
        assert!(
            ((f[0] - v[1]).abs() - 200.0).abs() < 1e-9,
            "{} {}",
            f[0],
            v[1]
        );

        // Co-simulation: the outputs after a step are those of the state
        // the step ended on, as the model's own evaluator gives them.
        let mut cs = quarter_car(Kind::CoSimulation);
        cs.enter_initialization().unwrap();
        cs.exit_initialization().unwrap();
        cs.set_real(&[road], &[0.1]).unwrap();
        let mut before = [0.0; 3];
        let outs: Vec<u32> = (t.inputs..t.inputs + t.outputs).map(|i| i as u32).collect();
        cs.get_real(&outs, &mut before).unwrap();
        cs.do_step(0.0, 0.01).unwrap();
        let mut after = [0.0; 3];
        cs.get_real(&outs, &mut after).unwrap();
        assert_ne!(before, after, "a step changes the outputs");
        let states: Vec<u32> = (0..t.states)
            .map(|i| (t.inputs + t.outputs + i) as u32)
            .collect();
        let mut xs = vec![0.0; t.states];
        cs.get_real(&states, &mut xs).unwrap();
        let mut expect = [0.0; 3];
        cs.compiled
            .evaluator()
            .outputs(0.01, &xs, &[0.1], &mut expect);
        assert_eq!(after, expect);
    }

    /// Drives the vehicle co-simulation instance with `control.yaw` =
    /// `mode` through the steer ramp of `data/fmu_steer_<mode>.toml` and
    /// returns (yaw rate every 10 ms, the reference trace of the runner).
    fn builtin_against_runner(mode: YawControl) -> (Vec<f64>, bondsim_sim::trace::Trace) {
        let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../python/tests/data");
        let file = match mode {
            YawControl::None => "fmu_steer.toml".to_string(),
            m => format!("fmu_steer_{}.toml", m.name()),
        };
        let scenario = bondsim_drive::scenario::Scenario::from_file(&data.join(file)).unwrap();
        let trace = bondsim_drive::vehicle_plant::simulation_from_scenario(&scenario)
            .unwrap()
            .run(|_| {})
            .unwrap();
        let mut fmu =
            Instance::new(ModelSource::vehicle(None).unwrap(), Kind::CoSimulation).unwrap();
        let t = fmu.table().clone();
        let yaw_vr = t.vr("control.yaw").unwrap();
        fmu.set_integer(&[yaw_vr], &[mode as i32]).unwrap();
        let mut got = [0];
        fmu.get_integer(&[yaw_vr], &mut got).unwrap();
        assert_eq!(got[0], mode as i32);
        fmu.enter_initialization().unwrap();
        fmu.exit_initialization().unwrap();
        let (rate, steer, yaw) = (
            t.vr("handwheel_rate").unwrap(),
            t.vr("steer_motor_current").unwrap(),
            t.vr("yaw_rate").unwrap(),
        );
        let h = 1e-3;
        let ramp = 45f64.to_radians();
        let mut r = [0.0];
        fmu.get_real(&[yaw], &mut r).unwrap();
        let mut out = vec![r[0]];
        for k in 0..3000 {
            let tk = k as f64 * h;
            let w = if (0.5..1.5).contains(&tk) { ramp } else { 0.0 };
            fmu.set_real(&[rate], &[w]).unwrap();
            if mode != YawControl::None {
                // A value for an input the controller drives is ignored
                // (the brake controller does not drive the steering: for
                // it this must be the controller's zero, see below).
                fmu.set_real(
                    &[steer],
                    &[if mode == YawControl::Steer { 55.0 } else { 0.0 }],
                )
                .unwrap();
            }
            fmu.do_step(tk, h).unwrap();
            if (k + 1) % 10 == 0 {
                fmu.get_real(&[yaw], &mut r).unwrap();
                out.push(r[0]);
            }
        }
        (out, trace)
    }

    #[test]
    fn built_in_yaw_controllers_tick_as_the_runner_does() {
        // The first 3 s (the ramp and the turn-in) against `bondsim run` of
        // the same manoeuvre with the same controller, row by row.
        let mut runs = Vec::new();
        for mode in [YawControl::None, YawControl::Steer, YawControl::Brake] {
            let (yaw, trace) = builtin_against_runner(mode);
            let reference = trace.column("yaw_rate").unwrap();
            let scale = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(scale > 0.1, "the manoeuvre turns the car");
            for (k, (a, b)) in yaw.iter().zip(&reference).enumerate() {
                assert!(
                    (a - b).abs() <= 1e-9 * scale,
                    "{mode:?}: row {k}: FMU {a}, bondsim run {b}"
                );
            }
            runs.push(yaw);
        }
        // The controllers act: each gives its own yaw rate.
        let differ = |a: &[f64], b: &[f64]| a.iter().zip(b).any(|(x, y)| (x - y).abs() > 1e-3);
        assert!(differ(&runs[1], &runs[0]), "steer vs none");
        assert!(differ(&runs[2], &runs[0]), "brake vs none");
        assert!(differ(&runs[1], &runs[2]), "steer vs brake");
    }

    #[test]
    fn built_in_controllers_are_refused_in_model_exchange() {
        let mut me =
            Instance::new(ModelSource::vehicle(None).unwrap(), Kind::ModelExchange).unwrap();
        let vr = me.table().vr("control.yaw").unwrap();
        let err = me.set_integer(&[vr], &[4]).unwrap_err().to_string();
        assert!(
            err.contains("expected 1 (none), 2 (steer) or 3 (brake)"),
            "{err}"
        );
        me.reset().unwrap();
        me.set_integer(&[vr], &[2]).unwrap();
        me.enter_initialization().unwrap();
        let err = me.exit_initialization().unwrap_err().to_string();
        assert!(err.contains("co-simulation only"), "{err}");
    }

    #[test]
    fn co_simulation_steps_match_model_exchange_derivatives() {
        // One RK4 step by hand from the derivatives the ME interface gives
        // equals one fmi2DoStep of the CS interface.
        let h = 1e-3;
        let mut me = rlc(Kind::ModelExchange);
        me.enter_initialization().unwrap();
        me.exit_initialization().unwrap();
        me.enter_continuous_time_mode().unwrap();
        let x0 = [0.0, 0.0];
        let mut k = [[0.0; 2]; 4];
        let stages: [(f64, usize); 4] = [(0.0, 0), (0.5, 0), (0.5, 1), (1.0, 2)];
        for (s, (c, prev)) in stages.into_iter().enumerate() {
            let mut x = x0;
            if s > 0 {
                for j in 0..2 {
                    x[j] += c * h * k[prev][j];
                }
            }
            me.set_time(c * h).unwrap();
            me.set_states(&x).unwrap();
            me.get_derivatives(&mut k[s]).unwrap();
        }
        let by_hand: Vec<f64> = (0..2)
            .map(|j| x0[j] + h / 6.0 * (k[0][j] + 2.0 * k[1][j] + 2.0 * k[2][j] + k[3][j]))
            .collect();
        let mut cs = rlc(Kind::CoSimulation);
        cs.enter_initialization().unwrap();
        cs.exit_initialization().unwrap();
        cs.do_step(0.0, h).unwrap();
        let states = [cs.table().vr("L.p").unwrap(), cs.table().vr("C.q").unwrap()];
        let mut x = [0.0; 2];
        cs.get_real(&states, &mut x).unwrap();
        for j in 0..2 {
            assert!(
                (x[j] - by_hand[j]).abs() <= 1e-15 * by_hand[j].abs().max(1.0),
                "{x:?} {by_hand:?}"
            );
        }
    }
}
