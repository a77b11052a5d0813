//! Any compiled bond-graph [`Model`] as a [`Plant`].

use bondsim_engine::{Evaluator, Model};

use crate::plant::Plant;

/// The names of the energy columns [`ModelPlant`] offers as plant extras,
/// in order: stored energy `H` \[J\], its rate `dH_dt` \[W\], the power the
/// sources deliver `P_sources` \[W\], the power the R elements dissipate
/// `P_dissipated` \[W\], and the power-balance residual
/// `power_residual = dH_dt - P_sources + P_dissipated` \[W\] (zero up to
/// rounding for a correct model).
pub const ENERGY_COLUMNS: [&str; 5] = ["H", "dH_dt", "P_sources", "P_dissipated", "power_residual"];

/// A compiled [`Model`] behind the [`Plant`] interface: its states, inputs
/// and outputs with their names and units, evaluated by the engine's
/// [`Evaluator`]; the energy bookkeeping of [`ENERGY_COLUMNS`] as extras.
///
/// ```
/// use bondsim_engine::Model;
/// use bondsim_sim::model_plant::ModelPlant;
/// use bondsim_sim::plant::Plant;
/// let model = Model::from_toml_str(r#"
///     bonds = [["F", "m"]]
///     [inputs]
///     force = { unit = "N" }
///     [elements]
///     F = { kind = "MSe", signal = "force" }
///     m = { kind = "I", m = 2.0 }
/// "#, "doc.toml").unwrap();
/// let mut plant = ModelPlant::new(model);
/// assert_eq!(plant.state_names(), ["m.p"]);
/// assert_eq!(plant.input_names(), ["force"]);
/// let mut dx = [0.0];
/// plant.derivatives(0.0, &[0.0], &[3.0], &mut dx);
/// assert_eq!(dx, [3.0]);
/// let mut e = [0.0; 5];
/// plant.extras(0.0, &[4.0], &[3.0], &mut e);
/// assert_eq!(e[0], 4.0); // H = p^2 / 2m
/// assert_eq!(e[4], 0.0); // dH/dt = v F = 2 * 3 = P_sources
/// ```
pub struct ModelPlant {
    model: Model,
    evaluator: Evaluator,
    states: Vec<String>,
    state_units: Vec<String>,
    inputs: Vec<String>,
    input_units: Vec<String>,
    outputs: Vec<String>,
    output_units: Vec<String>,
    extras: Vec<String>,
    extra_units: Vec<String>,
}

impl std::fmt::Debug for ModelPlant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ModelPlant")
            .field("states", &self.states)
            .field("inputs", &self.inputs)
            .field("outputs", &self.outputs)
            .finish_non_exhaustive()
    }
}

impl ModelPlant {
    /// Wraps a compiled model.
    pub fn new(model: Model) -> Self {
        let states = model.state_names();
        let state_units = model.states().iter().map(|s| s.unit.clone()).collect();
        let inputs = model.inputs().iter().map(|s| s.name.clone()).collect();
        let input_units = model.inputs().iter().map(|s| s.unit.clone()).collect();
        let outputs = model.outputs().iter().map(|s| s.name.clone()).collect();
        let output_units = model.outputs().iter().map(|s| s.unit.clone()).collect();
        let evaluator = model.evaluator();
        Self {
            model,
            evaluator,
            states,
            state_units,
            inputs,
            input_units,
            outputs,
            output_units,
            extras: ENERGY_COLUMNS.iter().map(|s| s.to_string()).collect(),
            extra_units: vec!["J".into(), "W".into(), "W".into(), "W".into(), "W".into()],
        }
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }
}

impl Plant for ModelPlant {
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
    fn state_units(&self) -> &[String] {
        &self.state_units
    }
    fn input_units(&self) -> &[String] {
        &self.input_units
    }
    fn output_units(&self) -> &[String] {
        &self.output_units
    }
    fn extra_names(&self) -> &[String] {
        &self.extras
    }
    fn extra_units(&self) -> &[String] {
        &self.extra_units
    }
    fn extras(&mut self, t: f64, x: &[f64], u: &[f64], out: &mut [f64]) {
        let pb = self.evaluator.power_balance(t, x, u);
        let values = [
            self.model.energy(x),
            pb.stored_rate,
            pb.total_source(),
            pb.total_dissipation(),
            pb.residual(),
        ];
        for (o, v) in out.iter_mut().zip(values) {
            *o = v;
        }
    }
}
