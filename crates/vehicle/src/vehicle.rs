//! The assembled vehicle model.

use bondsim_engine::{Evaluator, Model};

use crate::assembly::vehicle_graph;
use crate::corner::Corner;
use crate::error::VehicleError;
use crate::fragments::FragmentOptions;
use crate::params::VehicleParams;

/// The Margolis-Shim vehicle: parameters and the model compiled from its
/// bond graph.
///
/// ```
/// use bondsim_vehicle::{Vehicle, params::VehicleParams};
/// let car = Vehicle::new(VehicleParams::default()).unwrap();
/// assert_eq!(car.model().energy_state_count(), 23);
/// let x0 = car.static_state(12.5);
/// let mut ev = car.model().evaluator();
/// let u = vec![0.0; car.model().inputs().len()];
/// let mut dx = vec![0.0; x0.len()];
/// ev.derivatives(0.0, &x0, &u, &mut dx);
/// assert!(dx[car.state_index("body.mass_x.p").unwrap()].abs() < 1e-6);
/// ```
#[derive(Clone, Debug)]
pub struct Vehicle {
    params: VehicleParams,
    options: FragmentOptions,
    model: Model,
}

impl Vehicle {
    /// Validates `params` and builds the full model.
    pub fn new(params: VehicleParams) -> Result<Self, VehicleError> {
        Self::with_options(params, FragmentOptions::default())
    }

    /// Builds the model with some effects removed (see [`FragmentOptions`]).
    ///
    /// Code compiled ahead of time (see [`crate::native`]) is attached when
    /// the compiled tape is the default vehicle's, or has its structure;
    /// results are bit-identical either way.
    pub fn with_options(
        params: VehicleParams,
        options: FragmentOptions,
    ) -> Result<Self, VehicleError> {
        let mut car = Self::interpreted(params, options)?;
        use crate::native::{default_vehicle as exact, vehicle_structure as general};
        let (model, attached) = car.model.clone().with_native_code(&exact::CODE);
        car.model = if attached {
            model
        } else {
            car.model.with_native_code(&general::CODE).0
        };
        Ok(car)
    }

    /// Builds the model without attaching generated code: every evaluation
    /// interprets the compiled tape.
    pub fn interpreted(
        params: VehicleParams,
        options: FragmentOptions,
    ) -> Result<Self, VehicleError> {
        params.validate()?;
        let graph = vehicle_graph(&params, options)?;
        let model = graph.compile()?;
        Ok(Vehicle {
            params,
            options,
            model,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &VehicleParams {
        &self.params
    }
    /// The options the model was built with.
    pub fn options(&self) -> FragmentOptions {
        self.options
    }
    /// The compiled bond-graph model.
    pub fn model(&self) -> &Model {
        &self.model
    }
    /// A new evaluator of the model.
    pub fn evaluator(&self) -> Evaluator {
        self.model.evaluator()
    }

    /// Index of a state by name.
    pub fn state_index(&self, name: &str) -> Result<usize, VehicleError> {
        self.model
            .state_index(name)
            .ok_or_else(|| VehicleError::UnknownName {
                what: "state",
                name: name.to_string(),
            })
    }
    /// Index of an input by name.
    pub fn input_index(&self, name: &str) -> Result<usize, VehicleError> {
        self.model
            .input_index(name)
            .ok_or_else(|| VehicleError::UnknownName {
                what: "input",
                name: name.to_string(),
            })
    }
    /// Index of an output by name.
    pub fn output_index(&self, name: &str) -> Result<usize, VehicleError> {
        self.model
            .output_index(name)
            .ok_or_else(|| VehicleError::UnknownName {
                what: "output",
                name: name.to_string(),
            })
    }

    /// The static equilibrium driving straight at `speed` (m/s) on a smooth
    /// road with no inputs: forward momentum m U, wheels rolling at U / Rw,
    /// springs and tyres compressed by their static loads (the sprung share
    /// m g b / (2L) front and m g a / (2L) rear; the tyres also carry the
    /// unsprung weight), everything else zero. With gravity switched off
    /// the springs and tyres are unloaded.
    pub fn static_state(&self, speed: f64) -> Vec<f64> {
        let p = &self.params;
        let mut x = vec![0.0; self.model.state_count()];
        let mut set = |name: &str, v: f64| {
            if let Some(i) = self.model.state_index(name) {
                x[i] = v;
            }
        };
        set("body.mass_x.p", p.body.mass * speed);
        let loaded = self.options.gravity;
        for c in Corner::ALL {
            let t = c.tag();
            set(
                &format!("wheel_{t}.spin_inertia.p"),
                p.wheel.spin_inertia * speed / p.wheel.radius,
            );
            if loaded {
                let (spring, tyre) = if c.is_front() {
                    (
                        p.static_spring_compression_front(),
                        p.static_tyre_compression_front(),
                    )
                } else {
                    (
                        p.static_spring_compression_rear(),
                        p.static_tyre_compression_rear(),
                    )
                };
                set(&format!("corner_{t}.spring.q"), spring);
                set(&format!("corner_{t}.tyre_spring.q"), tyre);
            }
        }
        x
    }
}
