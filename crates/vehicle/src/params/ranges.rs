//! Plausible ranges of the vehicle keys: where the model is valid for a
//! road vehicle (passenger car to light truck).
//!
//! Two bounds per key, both documented in `docs/vehicle-model.md`'s key
//! table (generated from [`RANGES`] by a test):
//!
//! * the **plausible range** `[lo, hi]`: a value outside it is accepted but
//!   gives a [`RangeWarning`], printed and recorded with every run;
//! * the **possible range** `[lo / 1000, hi * 1000]` (`lo = 0` stays 0):
//!   a value outside it cannot be a road vehicle (a spin inertia of
//!   1e-308 kg m^2, gravity 5e-324 m/s^2, a wheel radius of 9e18 m) and is
//!   an error naming the key and both ranges.
//!
//! WHY a factor of 1000: wide enough that any deliberate study (a toy
//! model car, a mining truck, a stiff test rig) passes with a warning,
//! narrow enough that a typo of several orders of magnitude or a fuzzed
//! value is stopped before it produces numbers.

use std::fmt;

/// How far outside the plausible range a value may still lie (factor on
/// each side) before it is an error.
pub const POSSIBLE_FACTOR: f64 = 1e3;

/// `(dotted key, lo, hi)`: the plausible range of each numeric key, in the
/// key's SI unit.
pub const RANGES: &[(&str, f64, f64)] = &[
    ("body.mass", 300.0, 5000.0),
    ("body.roll_inertia", 50.0, 5000.0),
    ("body.pitch_inertia", 200.0, 20000.0),
    ("body.yaw_inertia", 200.0, 20000.0),
    ("body.cg_to_front_axle", 0.5, 3.0),
    ("body.cg_to_rear_axle", 0.5, 3.0),
    ("body.cg_height", 0.2, 1.5),
    ("body.track", 1.0, 2.5),
    ("suspension.stiffness", 5e3, 2e5),
    ("suspension.damping", 100.0, 2e4),
    ("wheel.radius", 0.2, 0.6),
    ("wheel.unsprung_mass", 10.0, 200.0),
    ("wheel.spin_inertia", 0.3, 10.0),
    ("wheel.tyre_stiffness", 5e4, 1e6),
    ("tyre.cornering_stiffness_per_axle", 1e4, 3e5),
    ("tyre.slip_slope", 2.0, 50.0),
    ("tyre.road_friction", 0.05, 1.5),
    ("tyre.regularisation_speed", 0.01, 10.0),
    ("tyre.relaxation_length_long", 0.05, 1.0),
    ("tyre.relaxation_length_lat", 0.05, 1.5),
    ("tyre.carcass_damping_time", 0.0, 0.05),
    ("tyre.relaxation_sliding_speed", 0.1, 10.0),
    ("tyre.rolling_resistance", 0.0, 0.03),
    ("tyre.pacejka.long_shape", 1.2, 2.0),
    ("tyre.pacejka.lat_shape", 1.0, 2.0),
    ("tyre.pacejka.long_curvature", -10.0, 1.0),
    ("tyre.pacejka.lat_curvature", -10.0, 1.0),
    ("tyre.dugoff.friction_reduction", 0.0, 0.05),
    ("brake.pad_radius", 0.03, 0.25),
    ("brake.ball_screw_gain", 1e-5, 1e-2),
    ("brake.motor_torque_constant", 0.01, 5.0),
    ("brake.motor_resistance", 0.01, 10.0),
    ("brake.pad_friction", 0.1, 0.8),
    ("brake.stick_speed", 0.01, 20.0),
    ("steering.caster_trail", 0.0, 0.1),
    ("steering.motor_torque_constant", 0.01, 5.0),
    ("steering.motor_inertia", 1e-5, 0.1),
    ("steering.gear_ratio", 0.02, 0.2),
    ("steering.worm_ratio", 0.01, 1.0),
    ("steering.differential_ratio", 0.01, 1.0),
    ("steering.hold_stiffness", 0.0, 100.0),
    ("steering.hold_damping", 0.0, 10.0),
    ("environment.gravity", 9.78, 9.84),
];

/// The plausible range of `key`, if it has one.
pub fn plausible(key: &str) -> Option<(f64, f64)> {
    RANGES
        .iter()
        .find(|(k, _, _)| *k == key)
        .map(|&(_, lo, hi)| (lo, hi))
}

/// The possible range of `key` (the plausible range widened by
/// [`POSSIBLE_FACTOR`] on each side, towards zero for a negative bound).
pub fn possible(key: &str) -> Option<(f64, f64)> {
    plausible(key).map(|(lo, hi)| (widen_down(lo), widen_up(hi)))
}

fn widen_down(lo: f64) -> f64 {
    if lo > 0.0 {
        lo / POSSIBLE_FACTOR
    } else {
        lo * POSSIBLE_FACTOR
    }
}

fn widen_up(hi: f64) -> f64 {
    if hi > 0.0 {
        hi * POSSIBLE_FACTOR
    } else {
        hi / POSSIBLE_FACTOR
    }
}

/// A vehicle value outside its plausible range: accepted, but the model
/// may not be valid there.
#[derive(Clone, Debug, PartialEq)]
pub struct RangeWarning {
    /// Dotted key.
    pub key: String,
    /// The value.
    pub value: f64,
    /// Plausible range, lower end.
    pub lo: f64,
    /// Plausible range, upper end.
    pub hi: f64,
    /// SI unit.
    pub unit: &'static str,
}

/// ` N/m` after a number, nothing for a dimensionless key (unit `1`), so
/// that `0.03 is outside` has no double space.
pub(crate) fn unit_suffix(unit: &str) -> String {
    if unit == "1" || unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    }
}

impl fmt::Display for RangeWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let unit = unit_suffix(self.unit);
        write!(
            f,
            "vehicle `{}` = {}{unit} is outside the plausible range [{}, {}]{unit} of a road vehicle; the results may be outside the model's validity",
            self.key, self.value, self.lo, self.hi
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::VehicleParams;

    #[test]
    fn every_numeric_key_has_a_range_containing_its_default() {
        let p = VehicleParams::default();
        for field in p.fields() {
            let (lo, hi) = plausible(field.key)
                .unwrap_or_else(|| panic!("{} has no plausible range", field.key));
            assert!(
                (lo..=hi).contains(&field.value),
                "{} default {} outside [{lo}, {hi}]",
                field.key,
                field.value
            );
        }
        assert!(p.warnings().is_empty());
        for (k, _, _) in RANGES {
            assert!(p.fields().iter().any(|f| f.key == *k), "{k} is not a key");
        }
    }

    #[test]
    fn absurd_values_are_errors_and_unusual_ones_warnings() {
        for (text, key) in [
            ("[wheel]\nspin_inertia = 1e-308\n", "wheel.spin_inertia"),
            ("[environment]\ngravity = 5e-324\n", "environment.gravity"),
            ("[wheel]\nradius = 9e18\n", "wheel.radius"),
            ("[wheel]\nunsprung_mass = 1e6\n", "wheel.unsprung_mass"),
        ] {
            let e = VehicleParams::from_toml_str(text, "v.toml").unwrap_err();
            assert_eq!(e.key(), Some(key), "{e}");
            assert_eq!(e.line, Some(2), "{e}");
            assert!(e.to_string().contains("plausible"), "{e}");
        }
        let p = VehicleParams::from_toml_str("[wheel]\ntyre_stiffness = 1e9\n", "v.toml").unwrap();
        let w = p.warnings();
        assert_eq!(w.len(), 1);
        assert_eq!(w[0].key, "wheel.tyre_stiffness");
        assert!(
            w[0].to_string().contains("[50000, 1000000] N/m"),
            "{}",
            w[0]
        );
    }

    /// A dimensionless key's warning and error have no double space
    /// (before: `= 1.7  is outside the plausible range [0.05, 1.5]  of`).
    #[test]
    fn dimensionless_values_read_without_a_gap() {
        let p = VehicleParams::from_toml_str("[tyre]\nroad_friction = 1.7\n", "v.toml").unwrap();
        assert_eq!(
            p.warnings()[0].to_string(),
            "vehicle `tyre.road_friction` = 1.7 is outside the plausible range [0.05, 1.5] of a road vehicle; the results may be outside the model's validity"
        );
        let p = VehicleParams::from_toml_str("[wheel]\nradius = 0.7\n", "v.toml").unwrap();
        assert_eq!(
            p.warnings()[0].to_string(),
            "vehicle `wheel.radius` = 0.7 m is outside the plausible range [0.2, 0.6] m of a road vehicle; the results may be outside the model's validity"
        );
        let e = VehicleParams::from_toml_str("[tyre]\nslip_slope = 1e6\n", "v.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("must lie within [0.002, 50000] (plausible range [2, 50])"),
            "{e}"
        );
        assert!(!e.contains("  ") && !e.contains(" )"), "{e}");
    }
}
