//! State and input names of the vehicle model, in the reference model's
//! order, and their indices.

/// Number of energy states (momenta of I elements, displacements of C
/// elements): 6 body + 4 x 3 corner + 1 steering motor + 4 wheel spins.
pub const N_ENERGY_STATES: usize = 23;

/// Number of auxiliary states (integrated flows storing no energy in the
/// paper's count): steer angle, motor angle, heading, x, y, roll and pitch
/// angle, hand-wheel angle.
pub const N_AUX_STATES: usize = 8;

/// Total number of states, 23 energy + 8 auxiliary.
pub const N_STATES: usize = N_ENERGY_STATES + N_AUX_STATES;

/// Number of inputs.
pub const N_INPUTS: usize = 18;

/// The state names of `docs/vehicle-model.md`, in the order of its tables:
/// body 6, corners fl, fr, rl, rr (spring, unsprung mass, tyre spring),
/// steering motor, wheels fl..rr, then the 8 auxiliary states.
pub const STATE_NAMES: [&str; N_STATES] = [
    "body.mass_x.p",
    "body.mass_y.p",
    "body.mass_z.p",
    "body.roll_inertia.p",
    "body.pitch_inertia.p",
    "body.yaw_inertia.p",
    "corner_fl.spring.q",
    "corner_fl.unsprung_mass.p",
    "corner_fl.tyre_spring.q",
    "corner_fr.spring.q",
    "corner_fr.unsprung_mass.p",
    "corner_fr.tyre_spring.q",
    "corner_rl.spring.q",
    "corner_rl.unsprung_mass.p",
    "corner_rl.tyre_spring.q",
    "corner_rr.spring.q",
    "corner_rr.unsprung_mass.p",
    "corner_rr.tyre_spring.q",
    "steering.motor_inertia.p",
    "wheel_fl.spin_inertia.p",
    "wheel_fr.spin_inertia.p",
    "wheel_rl.spin_inertia.p",
    "wheel_rr.spin_inertia.p",
    "steering.delta",
    "steering.motor_angle",
    "trajectory.psi",
    "trajectory.x",
    "trajectory.y",
    "attitude.roll",
    "attitude.pitch",
    "steering.handwheel_angle",
];

/// Number of carcass-deflection states of the relaxation-length tyre
/// (`tyre.relaxation = true`): two per wheel.
pub const N_RELAXATION_STATES: usize = 8;

/// The carcass-deflection states of the relaxation-length tyre, after the
/// 31 states of [`STATE_NAMES`] when `tyre.relaxation = true`: per wheel
/// fl, fr, rl, rr the longitudinal then the lateral deflection.
pub const RELAXATION_STATE_NAMES: [&str; N_RELAXATION_STATES] = [
    "wheel_fl.tyre_defl_x",
    "wheel_fl.tyre_defl_y",
    "wheel_fr.tyre_defl_x",
    "wheel_fr.tyre_defl_y",
    "wheel_rl.tyre_defl_x",
    "wheel_rl.tyre_defl_y",
    "wheel_rr.tyre_defl_x",
    "wheel_rr.tyre_defl_y",
];

/// The input names of `docs/vehicle-model.md`, in the reference model's
/// order.
pub const INPUT_NAMES: [&str; N_INPUTS] = [
    "road_velocity_fl",
    "road_velocity_fr",
    "road_velocity_rl",
    "road_velocity_rr",
    "handwheel_rate",
    "steer_motor_current",
    "brake_current_fl",
    "brake_current_fr",
    "brake_current_rl",
    "brake_current_rr",
    "suspension_force_fl",
    "suspension_force_fr",
    "suspension_force_rl",
    "suspension_force_rr",
    "drive_torque_fl",
    "drive_torque_fr",
    "drive_torque_rl",
    "drive_torque_rr",
];

// State indices.
pub(crate) const PX: usize = 0;
pub(crate) const PY: usize = 1;
pub(crate) const PZ: usize = 2;
pub(crate) const HX: usize = 3;
pub(crate) const HY: usize = 4;
pub(crate) const HZ: usize = 5;
/// `corner_<i>.spring.q` is at `CORNER + 3 i`.
pub(crate) const CORNER: usize = 6;
/// Offset of `spring.q` within a corner's block.
pub(crate) const SPRING: usize = 0;
/// Offset of `unsprung_mass.p` within a corner's block.
pub(crate) const UNSPRUNG: usize = 1;
/// Offset of `tyre_spring.q` within a corner's block.
pub(crate) const TYRE: usize = 2;
pub(crate) const MOTOR_P: usize = 18;
/// `wheel_<i>.spin_inertia.p` is at `WHEEL + i`.
pub(crate) const WHEEL: usize = 19;
pub(crate) const DELTA: usize = 23;
pub(crate) const MOTOR_ANGLE: usize = 24;
pub(crate) const PSI: usize = 25;
pub(crate) const POS_X: usize = 26;
pub(crate) const POS_Y: usize = 27;
pub(crate) const ROLL: usize = 28;
pub(crate) const PITCH: usize = 29;
pub(crate) const HANDWHEEL_ANGLE: usize = 30;
/// `wheel_<i>.tyre_defl_x` is at `RELAX + 2 i`, `tyre_defl_y` at
/// `RELAX + 2 i + 1` (relaxation-length tyre only).
pub(crate) const RELAX: usize = 31;

// Input indices.
/// `road_velocity_<i>` is at `ROAD + i`.
pub(crate) const ROAD: usize = 0;
pub(crate) const HANDWHEEL: usize = 4;
pub(crate) const STEER_CURRENT: usize = 5;
/// `brake_current_<i>` is at `BRAKE + i`.
pub(crate) const BRAKE: usize = 6;
/// `suspension_force_<i>` is at `SUSPENSION + i`.
pub(crate) const SUSPENSION: usize = 10;
/// `drive_torque_<i>` is at `DRIVE + i`.
pub(crate) const DRIVE: usize = 14;

/// Index of state `i`'s block start for corner `i` (0 = fl .. 3 = rr).
#[inline]
pub(crate) const fn corner(i: usize) -> usize {
    CORNER + 3 * i
}
