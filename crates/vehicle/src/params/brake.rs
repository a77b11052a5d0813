//! `[brake]`: the electric brake of each wheel.

use serde::{Deserialize, Serialize};

use super::rules::{Field, Rule};

/// The electromechanical brake of one wheel (all four are equal): a DC motor
/// (torque Tb i_b) drives a ball screw (gain gb) that presses the pads on the
/// disc at radius rd.
///
/// Pad force F_pad = max(Tb i_b / gb, 0) (a negative current retracts the
/// pads), friction torque capacity T_c = 2 pad_friction rd F_pad (two pad
/// faces). The friction holds the wheel at rest against the other torques
/// on it up to T_c and is Coulomb's T_c sign(omega) when sliding (a
/// Karnopp-style stiction law,
/// [`BrakeFrictionLaw`](crate::fragments::laws::BrakeFrictionLaw)).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BrakeParams {
    /// Effective pad radius rd on the disc, m, > 0. Default 0.076 (Table 1).
    /// Brake torque is proportional to it.
    pub pad_radius: f64,
    /// Ball-screw gain gb, pad travel per motor-shaft radian, m/rad, > 0.
    /// Default 0.00032 (Table 1). Pad force is Tb i_b / gb: a smaller gain
    /// gives more force per amp.
    pub ball_screw_gain: f64,
    /// Brake-motor torque constant Tb, N m/A, > 0. Default 0.6076 (Table 1).
    /// Brake torque is proportional to it.
    pub motor_torque_constant: f64,
    /// Brake-motor winding resistance Rb, ohm, > 0. Default 0.143 (Table 1).
    ///
    /// The model takes the motor current as its input, so Rb enters only
    /// the electrical power a controller needs (Rb i_b^2); it does not change
    /// the dynamics.
    pub motor_resistance: f64,
    /// Pad-disc friction coefficient, dimensionless, >= 0 (0 disables the
    /// brakes). Default 0.4 (**Decision:** not in the paper; 0.4 is a
    /// typical organic pad on cast iron).
    ///
    /// With the defaults the brake delivers 115 N m per amp; too large a
    /// value locks the wheels at small currents.
    pub pad_friction: f64,
    /// Stick speed omega_stick of the stiction law, rad/s, > 0. Default 3.0
    /// (**Decision**: the slope T_c / omega_stick / Jw stays below 800 1/s
    /// up to 40 A, within RK4's stability limit at 1 ms).
    ///
    /// A held wheel (other torques below T_c) comes to rest with damping
    /// T_c / omega_stick, time constant Jw omega_stick / T_c (17 ms at 3 A),
    /// and stays at omega = 0; from 2 omega_stick on the torque is the
    /// kinetic T_c sign(omega). Too small a value makes the law steep (slope
    /// T_c / omega_stick / Jw) and the ODE stiff; too large a value slows
    /// the approach to rest and widens the band (2 omega_stick, 1.9 m/s at
    /// the rim with the defaults) below which the torque is not yet
    /// Coulomb's. Plausible 0.01-20 rad/s (`ranges.rs`); RK4 at 1 ms needs
    /// T_c / (omega_stick Jw) h < 2.78, omega_stick > 0.85 rad/s at 40 A
    /// (below, use the implicit integrator).
    pub stick_speed: f64,
}

impl Default for BrakeParams {
    fn default() -> Self {
        BrakeParams {
            pad_radius: 0.076,
            ball_screw_gain: 0.00032,
            motor_torque_constant: 0.6076,
            motor_resistance: 0.143,
            pad_friction: 0.4,
            stick_speed: 3.0,
        }
    }
}

impl BrakeParams {
    /// The numeric keys of `[brake]` with their rules.
    pub(crate) fn fields(&self) -> Vec<Field> {
        vec![
            Field::new("brake.pad_radius", self.pad_radius, Rule::Positive, "m"),
            Field::new(
                "brake.ball_screw_gain",
                self.ball_screw_gain,
                Rule::Positive,
                "m/rad",
            ),
            Field::new(
                "brake.motor_torque_constant",
                self.motor_torque_constant,
                Rule::Positive,
                "N m/A",
            ),
            Field::new(
                "brake.motor_resistance",
                self.motor_resistance,
                Rule::Positive,
                "ohm",
            ),
            Field::new(
                "brake.pad_friction",
                self.pad_friction,
                Rule::NonNegative,
                "1",
            ),
            Field::new(
                "brake.stick_speed",
                self.stick_speed,
                Rule::Positive,
                "rad/s",
            ),
        ]
    }
}
