//! The vehicle's validity monitor: physical bounds on the outputs of the
//! four-wheel model, checked at every tick of a scenario run, and the
//! conditions counted as run warnings.
//!
//! | bound (stops the run) | value | why |
//! |---|---|---|
//! | forward and lateral speed `u`, `v` | \|.\| <= 150 m/s | no road car; beyond it the run has blown up numerically |
//! | body rates `roll_rate`, `pitch_rate`, `yaw_rate` | \|.\| <= 30 rad/s | about 5 turns a second |
//! | body angles `roll`, `pitch` | \|.\| <= 1 rad (57 deg) | the car has rolled over; the small-angle suspension geometry no longer holds |
//! | accelerations `ax`, `ay` | \|.\| <= 100 m/s^2 (10 g) | ten times what tyres can give |
//! | wheel speeds `wheel_speed_<i>` | \|.\| <= 1000 rad/s | 320 m/s at the rim |
//! | suspension travel from the static position | \|.\| <= 1 m | beyond any suspension |
//! | all four wheels off the ground | at most 0.5 s at a time | the car is flying, not driving |
//!
//! | warning (counted, reported) | threshold |
//! |---|---|
//! | all four wheels off the ground | every normal force <= 0 |
//! | suspension beyond its travel | \|deflection - static\| > 0.15 m at any corner |
//! | slip beyond the tyre model's range | \|slip\| > 1 or \|slip angle\| > 0.35 rad (20 deg) at any wheel |
//!
//! The likely cause named with a violation: a step too large for the
//! model's fastest modes (the stiff tyre, the wheel spin), or a parameter
//! outside its plausible range (see the vehicle warnings).

use bondsim_ode::IntegratorKind;
use bondsim_sim::error::SetupError;
use bondsim_sim::feed::PlantSignals;
use bondsim_sim::monitor::{EpisodeCounter, Monitor, RunWarning, Violation};
use bondsim_sim::plant::{SignalKind, index_of};

use crate::CORNERS;

/// Largest |u|, |v| \[m/s\].
pub const MAX_SPEED: f64 = 150.0;
/// Largest |body rate| \[rad/s\].
pub const MAX_RATE: f64 = 30.0;
/// Largest |roll|, |pitch| \[rad\].
pub const MAX_ANGLE: f64 = 1.0;
/// Largest |ax|, |ay| \[m/s^2\].
pub const MAX_ACCEL: f64 = 100.0;
/// Largest |wheel speed| \[rad/s\].
pub const MAX_WHEEL_SPEED: f64 = 1000.0;
/// Largest suspension travel from the static position \[m\].
pub const MAX_TRAVEL: f64 = 1.0;
/// Longest time with all four wheels off the ground \[s\].
pub const MAX_AIRBORNE: f64 = 0.5;
/// Suspension travel from the static position counted as beyond the
/// suspension's travel (bump or rebound stop) \[m\].
pub const TRAVEL_WARNING: f64 = 0.15;
/// Longitudinal slip beyond which the tyre model is extrapolating \[-\].
pub const SLIP_WARNING: f64 = 1.0;
/// Slip angle beyond which the tyre model is extrapolating \[rad\].
pub const SLIP_ANGLE_WARNING: f64 = 0.35;

/// The monitor of one scenario run.
#[derive(Debug, Clone)]
pub struct VehicleMonitor {
    cause: String,
    bounded: Vec<(usize, String, f64, &'static str)>,
    normal: [usize; 4],
    deflection: [usize; 4],
    slip: [usize; 4],
    slip_angle: [usize; 4],
    static_deflection: Option<[f64; 4]>,
    airborne: EpisodeCounter,
    travel: EpisodeCounter,
    slipping: EpisodeCounter,
}

impl VehicleMonitor {
    /// A monitor for a run with integrator `kind` and step `step` \[s\]
    /// (named in the likely cause of a violation).
    pub fn new(kind: IntegratorKind, step: f64) -> Self {
        let cause = match kind {
            IntegratorKind::Rk4 => format!(
                "the RK4 step sim.step = {step} s is too large for the model's fastest modes (tyre and wheel spin); try a step 10 times smaller or integrator = \"implicit\"; or a vehicle parameter outside its plausible range (see the warnings)"
            ),
            _ => "a vehicle parameter outside its plausible range (see the warnings), or tolerances too loose (sim.rtol, sim.atol)".to_string(),
        };
        Self {
            cause,
            bounded: Vec::new(),
            normal: [0; 4],
            deflection: [0; 4],
            slip: [0; 4],
            slip_angle: [0; 4],
            static_deflection: None,
            airborne: EpisodeCounter::default(),
            travel: EpisodeCounter::default(),
            slipping: EpisodeCounter::default(),
        }
    }

    fn violation(&self, signal: &str, value: f64, bound: String) -> Violation {
        Violation {
            signal: signal.to_string(),
            value,
            bound,
            cause: self.cause.clone(),
        }
    }
}

impl Monitor for VehicleMonitor {
    fn bind(&mut self, plant: PlantSignals<'_>) -> Result<(), SetupError> {
        let out =
            |name: &str| index_of(plant.outputs, name, SignalKind::Output, "validity monitor");
        self.bounded.clear();
        for (name, max, unit) in [
            ("u", MAX_SPEED, "m/s"),
            ("v", MAX_SPEED, "m/s"),
            ("roll_rate", MAX_RATE, "rad/s"),
            ("pitch_rate", MAX_RATE, "rad/s"),
            ("yaw_rate", MAX_RATE, "rad/s"),
            ("roll", MAX_ANGLE, "rad"),
            ("pitch", MAX_ANGLE, "rad"),
            ("ax", MAX_ACCEL, "m/s^2"),
            ("ay", MAX_ACCEL, "m/s^2"),
        ] {
            // Outputs a plant lacks (a reduced model) are not checked.
            if let Ok(j) = out(name) {
                self.bounded.push((j, name.to_string(), max, unit));
            }
        }
        for (c, corner) in CORNERS.iter().enumerate() {
            self.normal[c] = out(&format!("normal_force_{corner}"))?;
            self.deflection[c] = out(&format!("suspension_deflection_{corner}"))?;
            self.slip[c] = out(&format!("slip_{corner}"))?;
            self.slip_angle[c] = out(&format!("slip_angle_{corner}"))?;
            let name = format!("wheel_speed_{corner}");
            let j = out(&name)?;
            self.bounded.push((j, name, MAX_WHEEL_SPEED, "rad/s"));
        }
        Ok(())
    }

    fn reset(&mut self) {
        self.static_deflection = None;
        self.airborne = EpisodeCounter::default();
        self.travel = EpisodeCounter::default();
        self.slipping = EpisodeCounter::default();
    }

    fn check(&mut self, t: f64, tick: f64, y: &[f64]) -> Result<(), Violation> {
        for (j, name, max, unit) in &self.bounded {
            if y[*j].abs() > *max {
                return Err(self.violation(name, y[*j], format!("|{name}| <= {max} {unit}")));
            }
        }
        let d0 = *self.static_deflection.get_or_insert_with(|| {
            let mut d = [0.0; 4];
            for (v, &j) in d.iter_mut().zip(&self.deflection) {
                *v = y[j];
            }
            d
        });
        let mut beyond = false;
        for (c, (&j, d0)) in self.deflection.iter().zip(d0).enumerate() {
            let travel = (y[j] - d0).abs();
            if travel > MAX_TRAVEL {
                let name = format!("suspension_deflection_{}", CORNERS[c]);
                return Err(self.violation(
                    &name,
                    y[j],
                    format!("a travel of at most {MAX_TRAVEL} m from the static {d0} m"),
                ));
            }
            beyond |= travel > TRAVEL_WARNING;
        }
        self.travel.record(beyond, t, tick);
        let off = self.normal.iter().all(|&j| y[j] <= 0.0);
        self.airborne.record(off, t, tick);
        if self.airborne.current > MAX_AIRBORNE {
            return Err(self.violation(
                "normal_force_fl..rr",
                0.0,
                format!(
                    "at most {MAX_AIRBORNE} s with all four wheels off the ground (since t = {} s)",
                    t - self.airborne.current + tick
                ),
            ));
        }
        let slipping = self
            .slip
            .iter()
            .zip(&self.slip_angle)
            .any(|(&s, &a)| y[s].abs() > SLIP_WARNING || y[a].abs() > SLIP_ANGLE_WARNING);
        self.slipping.record(slipping, t, tick);
        Ok(())
    }

    fn warnings(&self) -> Vec<RunWarning> {
        [
            self.airborne.warning("all four wheels off the ground"),
            self.travel.warning(&format!(
                "suspension beyond its travel (more than {TRAVEL_WARNING} m from static)"
            )),
            self.slipping.warning(&format!(
                "slip beyond the tyre model's range (|slip| > {SLIP_WARNING} or |slip angle| > {SLIP_ANGLE_WARNING} rad)"
            )),
        ]
        .into_iter()
        .flatten()
        .collect()
    }
}
