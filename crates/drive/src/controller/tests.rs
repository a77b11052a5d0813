//! Unit tests of the control laws.

use super::*;
use crate::CORNERS;
use bondsim_sim::controller::{Commands, Controller, Measurements, Pi};

fn corner_names(prefix: &str) -> Vec<String> {
    CORNERS.iter().map(|c| format!("{prefix}_{c}")).collect()
}

fn yaw_meas() -> Measurements {
    let mut names = vec!["yaw_rate".into(), "u".into(), "driver_delta".into()];
    names.extend(corner_names("slip"));
    Measurements::new(names)
}

fn set(m: &mut Measurements, name: &str, v: f64) {
    let id = m.id(name).unwrap();
    m.set(id, v);
}

fn cmd_value(c: &Commands, name: &str) -> f64 {
    let i = c.names().iter().position(|n| n == name).unwrap();
    c.values()[i]
}

const L: f64 = 2.85;

fn reference() -> NeutralSteer {
    NeutralSteer::new(L).unwrap()
}

#[test]
fn skyhook_opposes_corner_velocity_and_limits() {
    let mut meas = Measurements::new(corner_names("body_corner_velocity"));
    let mut cmd = Commands::new(corner_names("suspension_force"));
    let mut sky = Skyhook::new(SkyhookParams {
        force_limit: 1000.0,
        ..Default::default()
    })
    .unwrap();
    sky.bind(&meas, &mut cmd).unwrap();
    for (c, v) in CORNERS.iter().zip([0.1, -0.2, 1.0, -1.0]) {
        set(&mut meas, &format!("body_corner_velocity_{c}"), v);
    }
    sky.update(0.0, &meas, &mut cmd);
    assert!((cmd_value(&cmd, "suspension_force_fl") + 332.8).abs() < 1e-9);
    assert!((cmd_value(&cmd, "suspension_force_fr") - 665.6).abs() < 1e-9);
    assert_eq!(cmd_value(&cmd, "suspension_force_rl"), -1000.0);
    assert_eq!(cmd_value(&cmd, "suspension_force_rr"), 1000.0);
    assert_eq!(sky.period(), 1e-3);
    assert!(
        Skyhook::new(SkyhookParams {
            damping: -1.0,
            ..Default::default()
        })
        .is_err()
    );
}

#[test]
fn skyhook_needs_its_signals() {
    let meas = Measurements::new(vec![]);
    let mut cmd = Commands::new(corner_names("suspension_force"));
    let mut sky = Skyhook::new(SkyhookParams::default()).unwrap();
    assert!(matches!(
        sky.bind(&meas, &mut cmd),
        Err(bondsim_sim::error::SetupError::MissingSignal { .. })
    ));
    // Unbound: update does nothing and does not panic.
    sky.update(0.0, &meas, &mut cmd);
}

#[test]
fn neutral_steer_reference() {
    let r = reference();
    assert_eq!(r.yaw_rate(10.0, 0.0), 0.0);
    assert!((r.yaw_rate(12.5, -0.05) + 12.5 * 0.05 / L).abs() < 1e-15);
    assert!(NeutralSteer::new(0.0).is_err());
}

fn steer_setup(params: SteerYawParams) -> (SteerYaw, Measurements, Commands) {
    let meas = yaw_meas();
    let mut cmd = Commands::new(vec!["steer_motor_current".into()]);
    let mut c = SteerYaw::new(params, reference()).unwrap();
    c.bind(&meas, &mut cmd).unwrap();
    (c, meas, cmd)
}

#[test]
fn steer_pi_signs_in_both_turn_directions() {
    for turn in [1.0, -1.0] {
        let (mut c, mut meas, mut cmd) = steer_setup(SteerYawParams::default());
        set(&mut meas, "u", 12.5);
        set(&mut meas, "driver_delta", turn * 0.04);
        let r_des = 12.5 * 0.04 / L;
        // Understeer: |r| below |r_des| -> steer further into the turn.
        set(&mut meas, "yaw_rate", turn * 0.8 * r_des);
        c.update(0.0, &meas, &mut cmd);
        let i = cmd.values()[0];
        assert!(i * turn > 0.0, "turn {turn}: current {i}");
        let expected = 100.0 * turn * 0.2 * r_des + 1000.0 * turn * 0.2 * r_des * 1e-3;
        assert!((i - expected).abs() < 1e-12);
        // Oversteer -> steer out of the turn.
        c.reset();
        set(&mut meas, "yaw_rate", turn * 1.2 * r_des);
        c.update(0.0, &meas, &mut cmd);
        assert!(cmd.values()[0] * turn < 0.0);
    }
}

#[test]
fn steer_pi_limits_and_does_not_wind_up() {
    let (mut c, mut meas, mut cmd) = steer_setup(SteerYawParams::default());
    set(&mut meas, "u", 12.5);
    set(&mut meas, "driver_delta", 0.04);
    set(&mut meas, "yaw_rate", -1.0); // huge error
    for k in 0..5000 {
        c.update(k as f64 * 1e-3, &meas, &mut cmd);
        assert_eq!(cmd.values()[0], 20.0);
    }
    let wound = c.pi().integral();
    assert!(wound < 0.05, "integral {wound}");
    // Error reverses: the output leaves the limit at once.
    set(&mut meas, "yaw_rate", 1.0);
    c.update(5.0, &meas, &mut cmd);
    assert!(cmd.values()[0] < 0.0);
}

fn brake_setup(params: BrakeYawParams) -> (BrakeYaw, Measurements, Commands) {
    let meas = yaw_meas();
    let mut cmd = Commands::new(corner_names("brake_current"));
    let mut c = BrakeYaw::new(params, reference()).unwrap();
    c.bind(&meas, &mut cmd).unwrap();
    (c, meas, cmd)
}

fn braked(cmd: &Commands) -> Vec<(String, f64)> {
    cmd.names()
        .iter()
        .zip(cmd.values())
        .filter(|(_, v)| **v != 0.0)
        .map(|(n, v)| (n.clone(), *v))
        .collect()
}

#[test]
fn brake_pi_selects_the_wheel() {
    let r_des = 12.5 * 0.04 / L;
    let cases = [
        // (turn, yaw rate as a fraction of r_des, wheel braked)
        (1.0, 0.8, "brake_current_rl"),
        (1.0, 1.2, "brake_current_fr"),
        (-1.0, 0.8, "brake_current_rr"),
        (-1.0, 1.2, "brake_current_fl"),
    ];
    for (turn, frac, wheel) in cases {
        let (mut c, mut meas, mut cmd) = brake_setup(BrakeYawParams::default());
        set(&mut meas, "u", 12.5);
        set(&mut meas, "driver_delta", turn * 0.04);
        set(&mut meas, "yaw_rate", turn * frac * r_des);
        c.update(0.0, &meas, &mut cmd);
        let b = braked(&cmd);
        assert_eq!(b.len(), 1, "{b:?}");
        assert_eq!(b[0].0, wheel);
        assert!(b[0].1 > 0.0);
        let err = (1.0 - frac).abs() * r_des;
        let expected = 300.0 * err + 3000.0 * err * 1e-3;
        assert!((b[0].1 - expected).abs() < 1e-9, "{} vs {expected}", b[0].1);
    }
}

#[test]
fn brake_pi_straight_ahead_does_nothing() {
    let (mut c, mut meas, mut cmd) = brake_setup(BrakeYawParams::default());
    set(&mut meas, "u", 12.5);
    set(&mut meas, "driver_delta", 0.0);
    set(&mut meas, "yaw_rate", 0.3);
    c.update(0.0, &meas, &mut cmd);
    assert!(braked(&cmd).is_empty());
}

#[test]
fn brake_slip_limiter_releases_and_scales() {
    let r_des = 12.5 * 0.04 / L;
    for action in [SlipAction::Release, SlipAction::Scale] {
        let (mut c, mut meas, mut cmd) = brake_setup(BrakeYawParams {
            slip_action: action,
            ..Default::default()
        });
        set(&mut meas, "u", 12.5);
        set(&mut meas, "driver_delta", 0.04);
        set(&mut meas, "yaw_rate", 0.5 * r_des);
        set(&mut meas, "slip_rl", -0.05);
        c.update(0.0, &meas, &mut cmd);
        let normal = cmd_value(&cmd, "brake_current_rl");
        assert!(normal > 0.0);
        // The wheel starts to lock: slip beyond 12 %.
        set(&mut meas, "slip_rl", -0.24);
        c.update(1e-3, &meas, &mut cmd);
        let cut = cmd_value(&cmd, "brake_current_rl");
        match action {
            SlipAction::Release => assert_eq!(cut, 0.0),
            SlipAction::Scale => {
                let i_pi = c.pi().integral() * 3000.0 + 300.0 * 0.5 * r_des;
                assert!((cut - 0.5 * i_pi).abs() < 1e-9, "{cut} vs {i_pi}");
            }
        }
        // The integral is frozen while limited.
        let frozen = c.pi().integral();
        c.update(2e-3, &meas, &mut cmd);
        assert_eq!(c.pi().integral(), frozen);
        // Slip recovers: braking resumes (the spike pattern of Fig. 13).
        set(&mut meas, "slip_rl", -0.05);
        c.update(3e-3, &meas, &mut cmd);
        c.update(4e-3, &meas, &mut cmd);
        assert!(cmd_value(&cmd, "brake_current_rl") > 0.0);
    }
}

#[test]
fn brake_pi_limits_current() {
    let (mut c, mut meas, mut cmd) = brake_setup(BrakeYawParams::default());
    set(&mut meas, "u", 12.5);
    set(&mut meas, "driver_delta", 0.04);
    set(&mut meas, "yaw_rate", -2.0);
    for k in 0..3000 {
        c.update(k as f64 * 1e-3, &meas, &mut cmd);
    }
    assert_eq!(cmd_value(&cmd, "brake_current_rl"), 30.0);
    assert!(c.pi().integral() < 0.1);
}

#[test]
fn command_conflicts_are_detected() {
    let meas = yaw_meas();
    let mut cmd = Commands::new(vec!["steer_motor_current".into()]);
    let mut a = SteerYaw::new(SteerYawParams::default(), reference()).unwrap();
    let mut b = SteerYaw::new(SteerYawParams::default(), reference()).unwrap();
    cmd.set_claimant("a");
    a.bind(&meas, &mut cmd).unwrap();
    cmd.set_claimant("b");
    assert!(matches!(
        b.bind(&meas, &mut cmd),
        Err(bondsim_sim::error::SetupError::CommandConflict { .. })
    ));
}

#[test]
fn bad_params_are_rejected() {
    assert!(
        SteerYaw::new(
            SteerYawParams {
                current_limit: 0.0,
                ..Default::default()
            },
            reference()
        )
        .is_err()
    );
    assert!(
        BrakeYaw::new(
            BrakeYawParams {
                slip_limit: f64::NAN,
                ..Default::default()
            },
            reference()
        )
        .is_err()
    );
    assert!(
        BrakeYaw::new(
            BrakeYawParams {
                kp: -1.0,
                ..Default::default()
            },
            reference()
        )
        .is_err()
    );
}

#[test]
fn pi_freezes_integral_when_overridden() {
    let mut pi = Pi::new(0.0, 1.0, -10.0, 10.0);
    pi.update(5.0, 0.1, true);
    assert!((pi.integral() - 0.5).abs() < 1e-15);
    // Overridden: an error that would raise the output is not integrated...
    pi.update(1.0, 0.1, false);
    assert!((pi.integral() - 0.5).abs() < 1e-15);
    // ... one that lowers it is.
    pi.update(-1.0, 0.1, false);
    assert!((pi.integral() - 0.4).abs() < 1e-15);
    // A non-finite error leaves the state alone.
    assert!((pi.update(f64::NAN, 0.1, true) - 0.4).abs() < 1e-15);
}
