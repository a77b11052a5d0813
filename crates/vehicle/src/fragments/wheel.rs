//! One wheel: spin inertia, drive torque, the tyre's longitudinal and
//! lateral force elements at the contact, and (for a steered wheel) the
//! rotation from body axes into the wheel heading and the caster coupling to
//! the steering.

use std::sync::Arc;

use bondsim_engine::{BondGraph, BuildError, RFieldFn, ResistorLaw, StorageLaw};

use super::FragmentOptions;
use super::laws::{CarcassRates, RelaxedTyreFieldLaw, RollingResistanceLaw, SlipFn, TyreFieldLaw};
use crate::params::{ROLLING_RESISTANCE_SPEED, VehicleParams};
use crate::tyre::{AnyTyre, ContactTyre, Relaxation};

/// The wheel fragment (see the [module table](super)).
///
/// Power is drawn from the body towards the contact: the body's contact
/// velocity enters at the 1-junctions `body_x`, `body_y`; for a steered
/// wheel four MTFs (`heading_xl` cos, `heading_yl` sin, `heading_xt` -sin,
/// `heading_yt` cos, all of the steer angle) rotate it into the wheel frame,
/// and the TF `caster` (-Ca) adds the contact patch's sideways motion from
/// the steer rate. `heading_long` (0-junction) gives v_l on the bond
/// `long_velocity`; `contact_long` (0-junction, common effort -F_L) splits it
/// into the rolling velocity through `rim` (TF 1/Rw, to the spin 1-junction
/// `spin` with `spin_inertia` Jw and `drive` MSe) and the slip flow into
/// port 1 of `tyre` (a two-port R field modulated by v_l and N: the tyre
/// model's F_L and F_C, see [`TyreFieldLaw`]). `contact_lat` (0-junction,
/// common effort -F_C) feeds v_t to the field's port 2.
///
/// With `tyre.relaxation` (the relaxation-length tyre, [`Relaxation`]) the
/// fragment gains the carcass deflections as states, `tyre_defl_x` and
/// `tyre_defl_y` (m), integrating the rates of [`CarcassRates`] (a function
/// of the field's flows, v_l and the deflections), and the field becomes a
/// [`RelaxedTyreFieldLaw`], modulated by the deflections and their rates.
pub fn wheel(
    p: &VehicleParams,
    tyre: &Arc<AnyTyre>,
    nominal_load: f64,
    steered: bool,
    opts: FragmentOptions,
) -> Result<BondGraph, BuildError> {
    let mut g = BondGraph::new();
    let drive_torque = g.signal_port("drive_torque", "N m")?;
    let normal_force = g.signal_port("normal_force", "N")?;

    let spin = g.one("spin")?;
    g.expose("spin", spin)?;
    let inertia = g.inertia(
        "spin_inertia",
        StorageLaw::Linear(1.0 / p.wheel.spin_inertia),
        "kg m^2/s",
    )?;
    let b_spin = g.bond(spin, inertia)?;
    let drive = g.mse("drive", drive_torque)?;
    g.bond(drive, spin)?;
    // The torques on the spin junction other than the inertia's and the
    // brake's, for the brake's stiction law: drive + rim (+ rolling
    // resistance, below).
    let mut spin_torque_terms = vec![(1.0, drive_torque)];
    // Rolling resistance (only when asked for: the paper has none).
    if p.tyre.rolling_resistance > 0.0 {
        let law = RollingResistanceLaw {
            coefficient: if opts.tyre_forces {
                p.tyre.rolling_resistance * p.wheel.radius
            } else {
                0.0
            },
            speed: ROLLING_RESISTANCE_SPEED / p.wheel.radius,
        };
        let rr = g.modulated_resistor(
            "rolling_resistance",
            ResistorLaw::Nonlinear(Arc::new(law)),
            &[normal_force],
        )?;
        let b_rr = g.bond(spin, rr)?;
        // Drawn out of the junction: its effort is the torque absorbed.
        let e_rr = g.effort_of("rolling_resistance_torque", "N m", b_rr)?;
        spin_torque_terms.push((-1.0, e_rr));
    }

    let body_x = g.one("body_x")?;
    let body_y = g.one("body_y")?;
    g.expose("body_x", body_x)?;
    g.expose("body_y", body_y)?;
    let heading_long = g.zero("heading_long")?;
    let contact_long = g.zero("contact_long")?;
    let contact_lat = g.zero("contact_lat")?;
    if steered {
        let cos = g.signal_port("cos_delta", "1")?;
        let sin = g.signal_port("sin_delta", "1")?;
        let neg_sin = g.signal_port("neg_sin_delta", "1")?;
        for (name, from, to, m) in [
            ("heading_xl", body_x, heading_long, cos),
            ("heading_yl", body_y, heading_long, sin),
            ("heading_xt", body_x, contact_lat, neg_sin),
            ("heading_yt", body_y, contact_lat, cos),
        ] {
            let mtf = g.mtf(name, m)?;
            g.bond(from, mtf.port(1))?;
            g.bond(mtf.port(2), to)?;
        }
        // With no caster trail the tyre exerts no moment on the steering.
        if p.steering.caster_trail > 0.0 {
            let caster = g.tf("caster", -p.steering.caster_trail)?;
            g.bond(caster.port(2), contact_lat)?;
            g.expose("steer", caster.port(1))?;
        }
    } else {
        g.bond(body_x, heading_long)?;
        g.bond(body_y, contact_lat)?;
    }
    let b_long = g.bond_named("long_velocity", heading_long, contact_long)?;
    let rim = g.tf("rim", 1.0 / p.wheel.radius)?;
    g.bond(contact_long, rim.port(1))?;
    let b_rim = g.bond(rim.port(2), spin)?;
    let e_rim = g.effort_of("rim_torque", "N m", b_rim)?;
    spin_torque_terms.push((1.0, e_rim));
    let spin_torque = g.linear("spin_torque", "N m", &spin_torque_terms, 0.0)?;
    g.expose_signal("spin_torque", spin_torque)?;

    let tyre_law = opts
        .tyre_forces
        .then(|| ContactTyre::new(**tyre, nominal_load));
    let relaxation = Relaxation::new(p);
    let field_law: Arc<dyn RFieldFn> = if p.tyre.relaxation {
        Arc::new(RelaxedTyreFieldLaw {
            tyre: tyre_law,
            relaxation,
            nominal_load,
        })
    } else {
        Arc::new(TyreFieldLaw {
            tyre: tyre_law,
            nominal_load,
        })
    };
    let tyre_field = g.r_field("tyre", field_law, &[])?;
    let b_rlong = g.bond(contact_long, tyre_field.port(1))?;
    let b_rlat = g.bond(contact_lat, tyre_field.port(2))?;
    let v_l = g.flow_of("long_velocity", "m/s", b_long)?;
    let v_t = g.flow_of("lat_velocity", "m/s", b_rlat)?;
    let neg_vs = g.flow_of("neg_slip_velocity", "m/s", b_rlong)?;
    if p.tyre.relaxation {
        let defl_x = g.aux_state_deferred("tyre_defl_x", "m")?;
        let defl_y = g.aux_state_deferred("tyre_defl_y", "m")?;
        let rates = g.vector_function(
            &[("tyre_defl_rate_x", "m/s"), ("tyre_defl_rate_y", "m/s")],
            &[neg_vs, v_t, v_l, defl_x, defl_y],
            Arc::new(CarcassRates {
                relaxation,
                nominal_load,
            }),
        )?;
        g.set_aux_derivative(defl_x, rates[0])?;
        g.set_aux_derivative(defl_y, rates[1])?;
        g.set_modulation(
            tyre_field,
            &[v_l, normal_force, defl_x, defl_y, rates[0], rates[1]],
        )?;
        g.expose_signal("tyre_defl_x", defl_x)?;
        g.expose_signal("tyre_defl_y", defl_y)?;
    } else {
        g.set_modulation(tyre_field, &[v_l, normal_force])?;
    }

    let v_eps = p.tyre.regularisation_speed;
    let spin_speed = g.flow_of("spin_speed", "rad/s", b_spin)?;
    let slip = g.function(
        "slip",
        "1",
        &[neg_vs, v_l],
        Arc::new(SlipFn { v_eps, sign: -1.0 }),
    )?;
    let slip_angle = g.function(
        "slip_angle",
        "rad",
        &[v_t, v_l],
        Arc::new(SlipFn { v_eps, sign: 1.0 }),
    )?;
    let e_long = g.effort_of("long_effort", "N", b_rlong)?;
    let e_lat = g.effort_of("lat_effort", "N", b_rlat)?;
    let f_long = g.gain("force_long", "N", -1.0, e_long)?;
    let f_lat = g.gain("force_lat", "N", -1.0, e_lat)?;
    for (name, s) in [
        ("spin_speed", spin_speed),
        ("slip", slip),
        ("slip_angle", slip_angle),
        ("force_long", f_long),
        ("force_lat", f_lat),
        ("long_velocity", v_l),
    ] {
        g.expose_signal(name, s)?;
    }
    Ok(g)
}
