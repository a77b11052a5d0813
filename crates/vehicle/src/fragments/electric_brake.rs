//! The electric brake: motor torque, ball screw, pad force, disc friction.

use std::sync::Arc;

use bondsim_engine::{BondGraph, BuildError, ResistorLaw};

use super::FragmentOptions;
use super::laws::{BrakeFrictionLaw, NoForce};
use crate::params::VehicleParams;

/// The electric-brake fragment (see the [module table](super)).
///
/// `motor` (MSe, Tb i) drives `ball_screw` (TF gb: pad speed = gb x motor
/// speed, so pad force = Tb i / gb) against `disc_contact` (Sf 0: the pad
/// does not move once it touches the disc, so the brake stores no energy
/// and adds no state, as the paper says). The pad force, read by an effort
/// detector, modulates `friction` (MR, [`BrakeFrictionLaw`]), whose single
/// bond is the port `disc`, to be bonded from the wheel's spin junction.
/// The signal port `wheel_torque` (N m) carries the sum of the other
/// torques on that junction (the wheel's `spin_torque`): the friction holds
/// the wheel against it up to its capacity (stiction).
pub fn electric_brake(p: &VehicleParams, opts: FragmentOptions) -> Result<BondGraph, BuildError> {
    let b = &p.brake;
    let mut g = BondGraph::new();
    let current = g.signal_port("current", "A")?;
    let wheel_torque = g.signal_port("wheel_torque", "N m")?;
    let torque = g.gain("motor_torque", "N m", b.motor_torque_constant, current)?;
    let motor = g.mse("motor", torque)?;
    let screw = g.tf("ball_screw", b.ball_screw_gain)?;
    let disc = g.sf("disc_contact", 0.0)?;
    g.bond(motor, screw.port(1))?;
    let b_pad = g.bond(screw.port(2), disc)?;
    let pad_force = g.effort_of("pad_force", "N", b_pad)?;
    g.expose_signal("pad_force", pad_force)?;
    let law = if opts.brakes {
        ResistorLaw::Nonlinear(Arc::new(BrakeFrictionLaw {
            torque_per_newton: 2.0 * b.pad_friction * b.pad_radius,
            stick_speed: b.stick_speed,
        }))
    } else {
        ResistorLaw::Nonlinear(Arc::new(NoForce))
    };
    let friction = g.modulated_resistor("friction", law, &[pad_force, wheel_torque])?;
    g.expose("disc", friction)?;
    Ok(g)
}
