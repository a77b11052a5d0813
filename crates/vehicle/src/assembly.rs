//! Assembly of the fragments into the vehicle's bond graph.

use std::sync::Arc;

use bondsim_engine::{BondGraph, BuildError, ClosureFn, SignalId, SinCos};

use crate::corner::Corner;
use crate::fragments::{
    FragmentOptions, electric_brake, rigid_body, steering, suspension_corner, wheel,
};
use crate::params::{AttitudeCoupling, VehicleParams};
use crate::tyre::AnyTyre;

/// Builds the complete vehicle bond graph: one body, four suspension
/// corners, four wheels with electric brakes, the additive steering, the
/// trajectory integrators, and the named inputs and outputs of
/// `docs/vehicle-model.md`.
pub fn vehicle_graph(p: &VehicleParams, opts: FragmentOptions) -> Result<BondGraph, BuildError> {
    let mut g = BondGraph::new();
    let tyre = Arc::new(AnyTyre::from_params(p));

    // Inputs, in the documented order.
    let mut road = Vec::new();
    for c in Corner::ALL {
        road.push(g.input(&format!("road_velocity_{}", c.tag()), "m/s")?);
    }
    let handwheel_rate = g.input("handwheel_rate", "rad/s")?;
    let steer_current = g.input("steer_motor_current", "A")?;
    let mut brake_current = Vec::new();
    for c in Corner::ALL {
        brake_current.push(g.input(&format!("brake_current_{}", c.tag()), "A")?);
    }
    let mut actuator = Vec::new();
    for c in Corner::ALL {
        actuator.push(g.input(&format!("suspension_force_{}", c.tag()), "N")?);
    }
    let mut drive = Vec::new();
    for c in Corner::ALL {
        drive.push(g.input(&format!("drive_torque_{}", c.tag()), "N m")?);
    }

    // The attitude angles: with the consistent coupling the body reads them
    // (so they are made first and their rates bound after the body exists).
    let consistent = p.body.attitude_coupling == AttitudeCoupling::Consistent;
    let (body, attitude) = if consistent {
        let roll = g.aux_state_deferred("attitude.roll", "rad")?;
        let pitch = g.aux_state_deferred("attitude.pitch", "rad")?;
        let body = g.instantiate(
            "body",
            &rigid_body(p, opts)?,
            &[("pitch_angle", pitch), ("roll_angle", roll)],
        )?;
        g.set_aux_derivative(roll, body.signal("roll_rate")?)?;
        g.set_aux_derivative(pitch, body.signal("pitch_rate")?)?;
        (body, Some((roll, pitch)))
    } else {
        (g.instantiate("body", &rigid_body(p, opts)?, &[])?, None)
    };
    let steer = g.instantiate(
        "steering",
        &steering(p, opts)?,
        &[
            ("handwheel_rate", handwheel_rate),
            ("motor_current", steer_current),
        ],
    )?;
    let corner_frag = suspension_corner(p, opts)?;
    let brake_frag = electric_brake(p, opts)?;
    let mut outputs: Vec<(String, &str, SignalId)> = Vec::new();
    let mut force_x = Vec::new();
    let mut force_y = Vec::new();
    let mut force_z = Vec::new();
    for (k, c) in Corner::ALL.into_iter().enumerate() {
        let t = c.tag();
        let corner = g.instantiate(
            &format!("corner_{t}"),
            &corner_frag,
            &[("road_velocity", road[k]), ("actuator_force", actuator[k])],
        )?;
        let b_z = g.bond(body.port(&format!("{t}.z"))?, corner.port("body")?)?;
        let v_z = g.flow_of(&format!("corner_{t}.body_velocity"), "m/s", b_z)?;
        let normal = corner.signal("normal_force")?;
        let mut bindings = vec![("drive_torque", drive[k]), ("normal_force", normal)];
        if c.is_front() {
            for s in ["cos_delta", "sin_delta", "neg_sin_delta"] {
                bindings.push((s, steer.signal(s)?));
            }
        }
        let w = g.instantiate(
            &format!("wheel_{t}"),
            &wheel(p, &tyre, c.nominal_load(p), c.is_front(), opts)?,
            &bindings,
        )?;
        g.bond(body.port(&format!("{t}.x"))?, w.port("body_x")?)?;
        g.bond(body.port(&format!("{t}.y"))?, w.port("body_y")?)?;
        if let (true, Ok(caster)) = (c.is_front(), w.port("steer")) {
            g.bond(steer.port("road_wheels")?, caster)?;
        }
        let brake = g.instantiate(
            &format!("brake_{t}"),
            &brake_frag,
            &[
                ("current", brake_current[k]),
                ("wheel_torque", w.signal("spin_torque")?),
            ],
        )?;
        g.bond(w.port("spin")?, brake.port("disc")?)?;

        force_x.push(body.signal(&format!("{t}.force_x"))?);
        force_y.push(body.signal(&format!("{t}.force_y"))?);
        force_z.push(body.signal(&format!("{t}.force_z"))?);
        outputs.push((format!("wheel_speed_{t}"), "rad/s", w.signal("spin_speed")?));
        outputs.push((
            format!("suspension_deflection_{t}"),
            "m",
            corner.signal("compression")?,
        ));
        outputs.push((
            format!("suspension_velocity_{t}"),
            "m/s",
            corner.signal("compression_rate")?,
        ));
        outputs.push((format!("body_corner_velocity_{t}"), "m/s", v_z));
        outputs.push((format!("normal_force_{t}"), "N", normal));
        outputs.push((format!("slip_{t}"), "1", w.signal("slip")?));
        outputs.push((format!("slip_angle_{t}"), "rad", w.signal("slip_angle")?));
        outputs.push((format!("tyre_force_long_{t}"), "N", w.signal("force_long")?));
        outputs.push((format!("tyre_force_lat_{t}"), "N", w.signal("force_lat")?));
        outputs.push((
            format!("wheel_long_velocity_{t}"),
            "m/s",
            w.signal("long_velocity")?,
        ));
        if p.tyre.relaxation {
            outputs.push((
                format!("tyre_deflection_long_{t}"),
                "m",
                w.signal("tyre_defl_x")?,
            ));
            outputs.push((
                format!("tyre_deflection_lat_{t}"),
                "m",
                w.signal("tyre_defl_y")?,
            ));
        }
        outputs.push((
            format!("brake_pad_force_{t}"),
            "N",
            brake.signal("pad_force")?,
        ));
    }

    // Accelerometer at the cg: the specific force of the tyre forces.
    let inv_m = 1.0 / p.body.mass;
    let ax_terms: Vec<(f64, SignalId)> = force_x.iter().map(|s| (inv_m, *s)).collect();
    let ay_terms: Vec<(f64, SignalId)> = force_y.iter().map(|s| (inv_m, *s)).collect();
    let ax = g.linear("accel_x", "m/s^2", &ax_terms, 0.0)?;
    let ay = g.linear("accel_y", "m/s^2", &ay_terms, 0.0)?;
    // Vertical acceleration of the cg (small angles): the suspension forces
    // on the body over m, minus gravity.
    let az_terms: Vec<(f64, SignalId)> = force_z.iter().map(|s| (inv_m, *s)).collect();
    let gravity = if opts.gravity {
        p.environment.gravity
    } else {
        0.0
    };
    let az = g.linear("accel_z", "m/s^2", &az_terms, -gravity)?;

    // Trajectory in the ground plane (small body angles).
    let u = body.signal("u")?;
    let v = body.signal("v")?;
    let r = body.signal("yaw_rate")?;
    let psi = g.aux_state("trajectory.psi", "rad", r)?;
    let sc = g.vector_function(
        &[("trajectory.sin_psi", "1"), ("trajectory.cos_psi", "1")],
        &[psi],
        Arc::new(SinCos),
    )?;
    let (sin_psi, cos_psi) = (sc[0], sc[1]);
    let u_cos = g.product("trajectory.u_cos_psi", "m/s", u, cos_psi)?;
    let u_sin = g.product("trajectory.u_sin_psi", "m/s", u, sin_psi)?;
    let v_cos = g.product("trajectory.v_cos_psi", "m/s", v, cos_psi)?;
    let v_sin = g.product("trajectory.v_sin_psi", "m/s", v, sin_psi)?;
    let xdot = g.linear(
        "trajectory.x_rate",
        "m/s",
        &[(1.0, u_cos), (-1.0, v_sin)],
        0.0,
    )?;
    let ydot = g.linear(
        "trajectory.y_rate",
        "m/s",
        &[(1.0, u_sin), (1.0, v_cos)],
        0.0,
    )?;
    let x = g.aux_state("trajectory.x", "m", xdot)?;
    let y = g.aux_state("trajectory.y", "m", ydot)?;

    // Body attitude (small angles: the integrals of the body-axis rates)
    // and sideslip; the hand-wheel angle the driver has turned.
    let roll_rate = body.signal("roll_rate")?;
    let pitch_rate = body.signal("pitch_rate")?;
    let (roll, pitch) = match attitude {
        Some(angles) => angles,
        None => (
            g.aux_state("attitude.roll", "rad", roll_rate)?,
            g.aux_state("attitude.pitch", "rad", pitch_rate)?,
        ),
    };
    let handwheel_angle = g.aux_state("steering.handwheel_angle", "rad", handwheel_rate)?;
    let sideslip = g.function(
        "attitude.sideslip",
        "rad",
        &[v, u],
        // libm's atan2: the same bits on every x86-64 (see SinCos).
        Arc::new(ClosureFn::new("atan2", |a: &[f64]| libm::atan2(a[0], a[1]))),
    )?;

    let mut top: Vec<(String, &str, SignalId)> = vec![
        ("u".into(), "m/s", u),
        ("v".into(), "m/s", v),
        ("w".into(), "m/s", body.signal("w")?),
        ("roll_rate".into(), "rad/s", roll_rate),
        ("pitch_rate".into(), "rad/s", pitch_rate),
        ("yaw_rate".into(), "rad/s", r),
        ("ax".into(), "m/s^2", ax),
        ("ay".into(), "m/s^2", ay),
        ("az".into(), "m/s^2", az),
        ("delta".into(), "rad", steer.signal("delta")?),
        ("steer_rate".into(), "rad/s", steer.signal("steer_rate")?),
        (
            "steer_motor_angle".into(),
            "rad",
            steer.signal("motor_angle")?,
        ),
        (
            "steer_motor_speed".into(),
            "rad/s",
            steer.signal("motor_speed")?,
        ),
        ("x".into(), "m", x),
        ("y".into(), "m", y),
        ("psi".into(), "rad", psi),
        ("roll".into(), "rad", roll),
        ("pitch".into(), "rad", pitch),
        ("sideslip".into(), "rad", sideslip),
        ("steering_wheel_angle".into(), "rad", handwheel_angle),
    ];
    top.extend(outputs);
    for (name, unit, s) in top {
        let out = g.linear(&name, unit, &[(1.0, s)], 0.0)?;
        g.mark_output(out)?;
    }
    Ok(g)
}
