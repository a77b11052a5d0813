//! The rigid body: six inertias in body-fixed axes at the cg, the reduced
//! modulated-gyrator couplings, and the transfer of the cg velocities to the
//! four corners.

use bondsim_engine::{BondGraph, BuildError, StorageLaw};

use super::FragmentOptions;
use crate::corner::Corner;
use crate::params::{AttitudeCoupling, VehicleParams};

/// The body fragment (see the [module table](super)).
///
/// Inertias `mass_x`, `mass_y`, `mass_z` (m) and `roll_inertia`,
/// `pitch_inertia`, `yaw_inertia` on the 1-junctions `u v w p q r`. The two
/// MGYs kept under "U large, rates small" are `gyro_uv` (modulus -m r: adds
/// +m r v to the x equation and -m r u to the y equation) and `gyro_uw`
/// (modulus m q: -m q w on x, +m q u on z). Gravity is the Se `gravity`
/// (-m g on w). Each corner c has 0-junctions summing the contact-point
/// velocity from the cg rates through TFs (`<c>.x_sum`: u - h q - y r;
/// `<c>.y_sum`: v + h p + x r; `<c>.z`: w + y p - x q), then 1-junctions
/// `<c>.x`, `<c>.y` that distribute it to the tyre.
///
/// With `body.attitude_coupling = "consistent"` (the default) the fragment
/// has two signal ports, `pitch_angle` and `roll_angle` (theta, phi, rad:
/// the small attitude angles, integrals of the pitch and roll rates), and
/// the struts and gravity act along the earth vertical
/// (`docs/vehicle-model.md`, "Attitude coupling"):
///
/// * each `<c>.z` also sums `- theta u` (MTF `<c>.pitch_tilt` from `u`,
///   modulus `- theta`) and `+ phi v` (MTF `<c>.roll_tilt` from `v`,
///   modulus phi), so its flow is the earth-vertical velocity of the body
///   corner and the x and y equations receive the along-axis parts
///   `- theta F` and `+ phi F` of the strut force F (power-conserving, no
///   source);
/// * `gravity_x` (MSe, m g theta on `u`) and `gravity_y` (MSe, - m g phi on
///   `v`) are gravity's components along the tilted body axes;
/// * `gyro_vw` (modulus - m p: + m p w on y, - m p v on z) completes the
///   translational transport terms, so that d/dt(w - theta u + phi v) has
///   none left.
///
/// With `"paper"` none of these exist (the paper's graph).
pub fn rigid_body(p: &VehicleParams, opts: FragmentOptions) -> Result<BondGraph, BuildError> {
    let b = &p.body;
    let m = b.mass;
    let h = b.cg_height;
    let mut g = BondGraph::new();
    let ju = g.one("u")?;
    let jv = g.one("v")?;
    let jw = g.one("w")?;
    let jp = g.one("p")?;
    let jq = g.one("q")?;
    let jr = g.one("r")?;
    let specs = [
        ("mass_x", m, ju, "u", "kg m/s", "m/s"),
        ("mass_y", m, jv, "v", "kg m/s", "m/s"),
        ("mass_z", m, jw, "w", "kg m/s", "m/s"),
        (
            "roll_inertia",
            b.roll_inertia,
            jp,
            "roll_rate",
            "kg m^2/s",
            "rad/s",
        ),
        (
            "pitch_inertia",
            b.pitch_inertia,
            jq,
            "pitch_rate",
            "kg m^2/s",
            "rad/s",
        ),
        (
            "yaw_inertia",
            b.yaw_inertia,
            jr,
            "yaw_rate",
            "kg m^2/s",
            "rad/s",
        ),
    ];
    let mut rates = Vec::new();
    for (name, inertia, j, signal, unit, rate_unit) in specs {
        let el = g.inertia(name, StorageLaw::Linear(1.0 / inertia), unit)?;
        let bond = g.bond(j, el)?;
        let s = g.flow_of(signal, rate_unit, bond)?;
        g.expose_signal(signal, s)?;
        rates.push(s);
    }
    let (roll_rate, pitch, yaw) = (rates[3], rates[4], rates[5]);
    let consistent = b.attitude_coupling == AttitudeCoupling::Consistent;
    let weight = if opts.gravity {
        m * p.environment.gravity
    } else {
        0.0
    };
    // The attitude angles (consistent coupling only).
    let tilt = if consistent {
        let theta = g.signal_port("pitch_angle", "rad")?;
        let phi = g.signal_port("roll_angle", "rad")?;
        let neg_theta = g.gain("pitch_tilt_modulus", "1", -1.0, theta)?;
        Some((theta, phi, neg_theta))
    } else {
        None
    };
    let gravity = g.se("gravity", -weight)?;
    g.bond(gravity, jw)?;

    // Reduced gyroscopic couplings (energy conserving).
    let m_uv = g.gain("gyro_uv_modulus", "kg/s", -m, yaw)?;
    let gyro_uv = g.mgy("gyro_uv", m_uv)?;
    g.bond(ju, gyro_uv.port(1))?;
    g.bond(gyro_uv.port(2), jv)?;
    let m_uw = g.gain("gyro_uw_modulus", "kg/s", m, pitch)?;
    let gyro_uw = g.mgy("gyro_uw", m_uw)?;
    g.bond(ju, gyro_uw.port(1))?;
    g.bond(gyro_uw.port(2), jw)?;

    if let Some((theta, phi, _)) = tilt {
        // The rest of the transport term: - m p v on z, + m p w on y.
        let m_vw = g.gain("gyro_vw_modulus", "kg/s", -m, roll_rate)?;
        let gyro_vw = g.mgy("gyro_vw", m_vw)?;
        g.bond(jv, gyro_vw.port(1))?;
        g.bond(gyro_vw.port(2), jw)?;
        // Gravity along the tilted x and y axes: (m g theta, - m g phi).
        let gx = g.gain("gravity_x_effort", "N", weight, theta)?;
        let gx = g.mse("gravity_x", gx)?;
        g.bond(gx, ju)?;
        let gy = g.gain("gravity_y_effort", "N", -weight, phi)?;
        let gy = g.mse("gravity_y", gy)?;
        g.bond(gy, jv)?;
    }

    for c in Corner::ALL {
        let t = c.tag();
        let (x, y) = (c.x(p), c.y(p));
        // x: u - h q - y r
        let xs = g.zero(&format!("{t}.x_sum"))?;
        g.bond(ju, xs)?;
        let tf = g.tf(&format!("{t}.pitch_to_x"), -h)?;
        g.bond(jq, tf.port(1))?;
        g.bond(tf.port(2), xs)?;
        let tf = g.tf(&format!("{t}.yaw_to_x"), -y)?;
        g.bond(jr, tf.port(1))?;
        g.bond(tf.port(2), xs)?;
        let xj = g.one(&format!("{t}.x"))?;
        let bx = g.bond(xs, xj)?;
        // The junction's common effort is minus the force on the body.
        let ex = g.effort_of(&format!("{t}.x_effort"), "N", bx)?;
        let fx = g.gain(&format!("{t}.force_x"), "N", -1.0, ex)?;
        g.expose_signal(&format!("{t}.force_x"), fx)?;
        g.expose(&format!("{t}.x"), xj)?;
        // y: v + h p + x r
        let ys = g.zero(&format!("{t}.y_sum"))?;
        g.bond(jv, ys)?;
        let tf = g.tf(&format!("{t}.roll_to_y"), h)?;
        g.bond(jp, tf.port(1))?;
        g.bond(tf.port(2), ys)?;
        let tf = g.tf(&format!("{t}.yaw_to_y"), x)?;
        g.bond(jr, tf.port(1))?;
        g.bond(tf.port(2), ys)?;
        let yj = g.one(&format!("{t}.y"))?;
        let by = g.bond(ys, yj)?;
        let ey = g.effort_of(&format!("{t}.y_effort"), "N", by)?;
        let fy = g.gain(&format!("{t}.force_y"), "N", -1.0, ey)?;
        g.expose_signal(&format!("{t}.force_y"), fy)?;
        g.expose(&format!("{t}.y"), yj)?;
        // z: w + y p - x q
        let zs = g.zero(&format!("{t}.z"))?;
        let bz = g.bond(jw, zs)?;
        let ez = g.effort_of(&format!("{t}.z_effort"), "N", bz)?;
        let fz = g.gain(&format!("{t}.force_z"), "N", -1.0, ez)?;
        g.expose_signal(&format!("{t}.force_z"), fz)?;
        let tf = g.tf(&format!("{t}.roll_to_z"), y)?;
        g.bond(jp, tf.port(1))?;
        g.bond(tf.port(2), zs)?;
        let tf = g.tf(&format!("{t}.pitch_to_z"), -x)?;
        g.bond(jq, tf.port(1))?;
        g.bond(tf.port(2), zs)?;
        if let Some((_, phi, neg_theta)) = tilt {
            // Earth vertical: - theta u + phi v.
            let mtf = g.mtf(&format!("{t}.pitch_tilt"), neg_theta)?;
            g.bond(ju, mtf.port(1))?;
            g.bond(mtf.port(2), zs)?;
            let mtf = g.mtf(&format!("{t}.roll_tilt"), phi)?;
            g.bond(jv, mtf.port(1))?;
            g.bond(mtf.port(2), zs)?;
        }
        g.expose(&format!("{t}.z"), zs)?;
    }
    Ok(g)
}
