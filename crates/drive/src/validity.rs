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

/// Most bounded outputs: nine body signals and four wheel speeds.
const N_BOUNDS: usize = 13;

/// The monitor of one scenario run.
#[derive(Debug, Clone)]
pub struct VehicleMonitor {
    cause: String,
    /// The bounded outputs, in the table's order: name and unit (for the
    /// message); their indices and bounds are in `bound_index` and
    /// `bound_max`, kept apart so the check at every tick reads two dense
    /// arrays.
    bounded: Vec<(String, &'static str)>,
    /// Of fixed length, so the screen is unrolled; the entries past
    /// `bounded.len()` are never broken (output 0 within an infinite bound).
    bound_index: [usize; N_BOUNDS],
    bound_max: [f64; N_BOUNDS],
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
            bound_index: [0; N_BOUNDS],
            bound_max: [f64::INFINITY; N_BOUNDS],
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

    fn push_bound(&mut self, j: usize, name: String, max: f64, unit: &'static str) {
        let k = self.bounded.len();
        self.bounded.push((name, unit));
        self.bound_index[k] = j;
        self.bound_max[k] = max;
    }

    /// The violation of the first bound that `y` breaks (there is one).
    #[cold]
    fn bound_violation(&self, y: &[f64]) -> Violation {
        let k = self
            .bound_index
            .iter()
            .zip(&self.bound_max)
            .position(|(&j, &max)| y[j].abs() > max)
            .unwrap_or(0);
        let (name, unit) = &self.bounded[k];
        let (j, max) = (self.bound_index[k], self.bound_max[k]);
        self.violation(name, y[j], format!("|{name}| <= {max} {unit}"))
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
        self.bound_index = [0; N_BOUNDS];
        self.bound_max = [f64::INFINITY; N_BOUNDS];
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
                self.push_bound(j, name.to_string(), max, unit);
            }
        }
        for (c, corner) in CORNERS.iter().enumerate() {
            self.normal[c] = out(&format!("normal_force_{corner}"))?;
            self.deflection[c] = out(&format!("suspension_deflection_{corner}"))?;
            self.slip[c] = out(&format!("slip_{corner}"))?;
            self.slip_angle[c] = out(&format!("slip_angle_{corner}"))?;
            let name = format!("wheel_speed_{corner}");
            let j = out(&name)?;
            self.push_bound(j, name, MAX_WHEEL_SPEED, "rad/s");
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
        // Every bound at every tick, so a run is stopped at the first tick
        // that breaks one; but screened without a branch per bound, and
        // only a broken screen looks for which bound (the first in the
        // table's order, as the message names).
        let mut broken = false;
        for (&j, &max) in self.bound_index.iter().zip(&self.bound_max) {
            broken |= y[j].abs() > max;
        }
        if broken {
            let mut v = self.bound_violation(y);
            if t <= 0.0 {
                // Not the step: the run starts outside the bounds.
                v.cause = "the initial state is already outside this bound: an initial value of the scenario (`initial.speed`, ...) or a vehicle parameter lies beyond the range the model is valid in (see the warnings)".into();
            }
            return Err(v);
        }
        let d0 = *self.static_deflection.get_or_insert_with(|| {
            let mut d = [0.0; 4];
            for (v, &j) in d.iter_mut().zip(&self.deflection) {
                *v = y[j];
            }
            d
        });
        let mut travel = [0.0; 4];
        for ((v, &j), d0) in travel.iter_mut().zip(&self.deflection).zip(d0) {
            *v = (y[j] - d0).abs();
        }
        if let Some(c) = travel.iter().position(|&v| v > MAX_TRAVEL) {
            let j = self.deflection[c];
            let name = format!("suspension_deflection_{}", CORNERS[c]);
            return Err(self.violation(
                &name,
                y[j],
                format!(
                    "a travel of at most {MAX_TRAVEL} m from the static {} m",
                    d0[c]
                ),
            ));
        }
        let beyond = travel.iter().fold(false, |b, &v| b | (v > TRAVEL_WARNING));
        self.travel.record(beyond, t, tick);
        let off = self.normal.iter().fold(true, |o, &j| o & (y[j] <= 0.0));
        self.airborne.record(off, t, tick);
        if self.airborne.current > MAX_AIRBORNE {
            // The start as a tick time, to the tick's decimals: the summed
            // tick lengths would print as 0.009999999999999676.
            let start = t - self.airborne.current + tick;
            let digits = (-tick.log10()).ceil().clamp(0.0, 9.0) as usize;
            return Err(self.violation(
                "normal_force_fl..rr",
                0.0,
                format!(
                    "at most {MAX_AIRBORNE} s with all four wheels off the ground (since t = {start:.digits$} s)"
                ),
            ));
        }
        let mut slipping = false;
        for (&s, &a) in self.slip.iter().zip(&self.slip_angle) {
            slipping |= (y[s].abs() > SLIP_WARNING) | (y[a].abs() > SLIP_ANGLE_WARNING);
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The outputs the monitor reads, in a scrambled order, with two
    /// unrelated outputs among them.
    fn outputs() -> Vec<String> {
        let mut names: Vec<String> = ["yaw_rate", "x", "u", "ax", "roll", "v"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        for c in CORNERS {
            for p in [
                "wheel_speed",
                "normal_force",
                "slip",
                "suspension_deflection",
                "slip_angle",
            ] {
                names.push(format!("{p}_{c}"));
            }
        }
        names.extend(["pitch_rate", "ay", "pitch", "roll_rate", "psi"].map(String::from));
        names
    }

    struct Run {
        monitor: VehicleMonitor,
        names: Vec<String>,
        y: Vec<f64>,
    }

    impl Run {
        fn new() -> Self {
            let names = outputs();
            let mut monitor = VehicleMonitor::new(IntegratorKind::Rk4, 1e-3);
            monitor
                .bind(PlantSignals {
                    inputs: &[],
                    outputs: &names,
                })
                .unwrap();
            let mut y = vec![0.0; names.len()];
            for (j, n) in names.iter().enumerate() {
                y[j] = match n.as_str() {
                    "u" => 12.5,
                    n if n.starts_with("normal_force") => 3500.0,
                    n if n.starts_with("suspension_deflection") => -0.05,
                    n if n.starts_with("wheel_speed") => 40.0,
                    _ => 0.01,
                };
            }
            Self { monitor, names, y }
        }
        fn set(&mut self, name: &str, v: f64) {
            let j = self.names.iter().position(|n| n == name).unwrap();
            self.y[j] = v;
        }
        /// Checks ticks 0, 1, ... until the first violation, calling
        /// `at(k, self)` before tick k; the tick of the violation.
        fn until_violation(&mut self, mut at: impl FnMut(usize, &mut Self)) -> (usize, Violation) {
            self.monitor.reset();
            for k in 0..1000 {
                at(k, self);
                if let Err(v) = self.monitor.check(k as f64 * 1e-3, 1e-3, &self.y) {
                    return (k, v);
                }
            }
            panic!("no violation");
        }
    }

    #[test]
    fn every_bound_stops_the_run_at_the_tick_it_breaks() {
        let bounds = [
            ("u", MAX_SPEED, "|u| <= 150 m/s"),
            ("v", -MAX_SPEED, "|v| <= 150 m/s"),
            ("roll_rate", MAX_RATE, "|roll_rate| <= 30 rad/s"),
            ("pitch_rate", MAX_RATE, "|pitch_rate| <= 30 rad/s"),
            ("yaw_rate", -MAX_RATE, "|yaw_rate| <= 30 rad/s"),
            ("roll", MAX_ANGLE, "|roll| <= 1 rad"),
            ("pitch", MAX_ANGLE, "|pitch| <= 1 rad"),
            ("ax", MAX_ACCEL, "|ax| <= 100 m/s^2"),
            ("ay", MAX_ACCEL, "|ay| <= 100 m/s^2"),
            (
                "wheel_speed_fl",
                MAX_WHEEL_SPEED,
                "|wheel_speed_fl| <= 1000 rad/s",
            ),
            (
                "wheel_speed_rr",
                -MAX_WHEEL_SPEED,
                "|wheel_speed_rr| <= 1000 rad/s",
            ),
        ];
        for (name, max, bound) in bounds {
            let mut run = Run::new();
            // At the bound: allowed; just past it at tick 7: stopped there.
            let (k, v) = run.until_violation(|k, r| {
                let past = if max > 0.0 {
                    max.next_up()
                } else {
                    max.next_down()
                };
                r.set(name, if k < 7 { max } else { past });
            });
            assert_eq!(k, 7, "{name}");
            assert_eq!((v.signal.as_str(), v.bound.as_str()), (name, bound));
            assert!(v.cause.contains("sim.step = 0.001 s"), "{}", v.cause);
        }
        // Two broken at once: the first in the table's order is named.
        let mut run = Run::new();
        let (k, v) = run.until_violation(|k, r| {
            if k == 3 {
                r.set("wheel_speed_fr", 2000.0);
                r.set("pitch", -2.0);
            }
        });
        assert_eq!((k, v.signal.as_str(), v.value), (3, "pitch", -2.0));
        // NaN breaks no bound (the integrator reports non-finite states).
        let mut run = Run::new();
        run.set("u", f64::NAN);
        run.monitor.reset();
        assert!(run.monitor.check(0.0, 1e-3, &run.y).is_ok());
    }

    #[test]
    fn travel_and_airborne_stop_the_run_and_warnings_are_counted() {
        // Travel from the static deflection seen at the first tick.
        let mut run = Run::new();
        let (k, v) = run.until_violation(|k, r| {
            if k == 2 {
                r.set("suspension_deflection_rl", 0.2); // 0.25 m: a warning
            }
            if k == 4 {
                r.set("suspension_deflection_fr", -1.1); // 1.05 m
            }
        });
        assert_eq!((k, v.signal.as_str()), (4, "suspension_deflection_fr"));
        assert_eq!(v.bound, "a travel of at most 1 m from the static -0.05 m");
        let w = run.monitor.warnings();
        assert_eq!(w.len(), 1);
        assert!(w[0].what.starts_with("suspension beyond its travel"));
        // Ticks 2 and 3 counted; tick 4 stopped before counting.
        assert_eq!((w[0].episodes, w[0].first), (1, 2e-3));
        assert!((w[0].duration - 2e-3).abs() < 1e-15);

        // All four wheels off the ground from tick 10: stopped once that
        // has lasted more than 0.5 s (the 500th tick: 500 ticks of 1 ms
        // add up to 0.5000000000000003 s).
        let mut run = Run::new();
        let (k, v) = run.until_violation(|k, r| {
            if k == 10 {
                for c in CORNERS {
                    r.set(&format!("normal_force_{c}"), 0.0);
                }
            }
            if k == 12 {
                r.set("slip_angle_fl", 0.4);
            }
        });
        assert_eq!((k, v.signal.as_str()), (509, "normal_force_fl..rr"));
        assert_eq!(
            v.bound,
            "at most 0.5 s with all four wheels off the ground (since t = 0.010 s)"
        );
        let w = run.monitor.warnings();
        let what: Vec<&str> = w.iter().map(|w| w.what.as_str()).collect();
        assert_eq!(what.len(), 2, "{what:?}");
        assert_eq!(what[0], "all four wheels off the ground");
        assert!(what[1].starts_with("slip beyond"));
        assert_eq!((w[0].episodes, w[0].first), (1, 0.01));
        // The slip warning counted up to the tick before the stop.
        assert_eq!((w[1].episodes, w[1].first), (1, 0.012));
        assert!((w[1].duration - 497e-3).abs() < 1e-12, "{}", w[1].duration);
    }
}
