//! The vehicle's nonlinear constitutive laws, as engine law objects.
//!
//! Each law documents the element-side convention the engine uses: flow and
//! effort are taken with power flowing *into* the element, so a passive law
//! has effort * flow >= 0.

use std::sync::Arc;

use bondsim_engine::{RFieldFn, ResistorFn, SignalFn, StorageFn};

use crate::tyre::{AnyTyre, TyreInput, TyreModel, regularised_speed};

/// Tyre vertical spring that carries no tension: N = kt max(q, 0), energy
/// kt max(q, 0)^2 / 2 (q the tyre compression, m).
#[derive(Debug, Clone, Copy)]
pub struct TyreSpringLaw {
    /// Vertical tyre stiffness kt, N/m.
    pub stiffness: f64,
}

impl StorageFn for TyreSpringLaw {
    fn output(&self, q: f64) -> f64 {
        self.stiffness * q.max(0.0)
    }
    fn energy(&self, q: f64) -> f64 {
        let c = q.max(0.0);
        0.5 * self.stiffness * c * c
    }
    fn text(&self, arg: &str) -> String {
        format!("{} * max({arg}, 0)", self.stiffness)
    }
    fn latex(&self, arg: &str) -> String {
        format!("{} \\max\\left({arg}, 0\\right)", self.stiffness)
    }
}

/// The tyre's horizontal force law as a modulated two-port R field at the
/// contact: port 1 on the longitudinal contact 0-junction, port 2 on the
/// lateral one. Both forces depend on both slips (combined slip), so one
/// field, evaluated once, gives both.
///
/// The junctions' bonds are drawn from the body towards the contact, so
/// their common efforts are -F_L and -F_C, and the flows into the field are
/// -v_s = v_l - Rw omega (port 1) and v_t (port 2). Modulation: [v_l, N]
/// (m/s, N). When `tyre` is `None` the field takes no force.
#[derive(Debug, Clone)]
pub struct TyreFieldLaw {
    /// The tyre model, or `None` for the conservative variant.
    pub tyre: Option<Arc<AnyTyre>>,
    /// Nominal load N0 of this tyre, N.
    pub nominal_load: f64,
}

impl RFieldFn for TyreFieldLaw {
    fn ports(&self) -> usize {
        2
    }
    #[inline]
    fn efforts(&self, flows: &[f64], m: &[f64], efforts: &mut [f64]) {
        let Some(tyre) = &self.tyre else {
            efforts[0] = 0.0;
            efforts[1] = 0.0;
            return;
        };
        let f = tyre.forces(&TyreInput {
            slip_velocity: -flows[0],
            long_velocity: m[0],
            lat_velocity: flows[1],
            normal_force: m[1],
            nominal_load: self.nominal_load,
        });
        efforts[0] = -f.long;
        efforts[1] = -f.lat;
    }
    fn text(&self, f: &[String], m: &[String]) -> Vec<String> {
        let name = self.tyre.as_ref().map_or("none", |t| t.name());
        let args = format!(
            "v_s = -({}), v_t = {}; v_l = {}, N = {}, N0 = {}",
            f[0], f[1], m[0], m[1], self.nominal_load
        );
        vec![
            format!("-F_L[{name}]({args})"),
            format!("-F_C[{name}]({args})"),
        ]
    }
    fn latex(&self, f: &[String], m: &[String]) -> Vec<String> {
        // The forces as functions of the slip velocities, the contact
        // speed and the normal force (the law and N0 are parameters,
        // documented in docs/vehicle-model.md).
        let args = format!(
            "\\left(v_s = -{},\\ v_t = {};\\ v_l = {},\\ N = {}\\right)",
            f[0], f[1], m[0], m[1]
        );
        vec![
            format!("-F_{{\\mathrm{{L}}}}{args}"),
            format!("-F_{{\\mathrm{{C}}}}{args}"),
        ]
    }
}

/// Brake disc friction: a regularised Coulomb law modulated by the pad
/// force, T = T_c tanh(omega / omega_stick) with T_c = 2 mu_pad rd
/// max(F_pad, 0). Flow: wheel spin omega (rad/s); effort: the friction
/// torque absorbed (N m). Modulation: `[F_pad]` (N).
#[derive(Debug, Clone, Copy)]
pub struct BrakeFrictionLaw {
    /// Torque capacity per newton of pad force, 2 mu_pad rd, m.
    pub torque_per_newton: f64,
    /// Stick speed omega_stick, rad/s.
    pub stick_speed: f64,
}

impl ResistorFn for BrakeFrictionLaw {
    fn effort(&self, omega: f64, m: &[f64]) -> f64 {
        let capacity = self.torque_per_newton * m[0].max(0.0);
        if capacity == 0.0 {
            // Pads off the disc: no torque (and no tanh to evaluate).
            return 0.0;
        }
        capacity * (omega / self.stick_speed).tanh()
    }
    fn text(&self, arg: &str, m: &[String]) -> String {
        format!(
            "{} * max({}, 0) * tanh({arg} / {})",
            self.torque_per_newton, m[0], self.stick_speed
        )
    }
}

/// A resistor that takes no force: used to remove dampers or tyre forces in
/// the conservative variants of the model while keeping the graph (and its
/// causality) the same.
#[derive(Debug, Clone, Copy)]
pub struct NoForce;

impl ResistorFn for NoForce {
    fn form(&self) -> bondsim_engine::ResistorForm {
        bondsim_engine::ResistorForm::Both
    }
    fn effort(&self, _flow: f64, _m: &[f64]) -> f64 {
        0.0
    }
    fn flow(&self, _effort: f64, _m: &[f64]) -> f64 {
        0.0
    }
    fn text(&self, _arg: &str, _m: &[String]) -> String {
        "0".to_string()
    }
}

/// A slip quantity v / d(v_l) with the low-speed regularisation of the tyre
/// models. Arguments: [numerator (m/s), v_l (m/s)].
#[derive(Debug, Clone, Copy)]
pub struct SlipFn {
    /// Regularisation speed v_eps, m/s.
    pub v_eps: f64,
    /// Sign applied to the numerator.
    pub sign: f64,
}

impl SignalFn for SlipFn {
    fn eval(&self, a: &[f64]) -> f64 {
        self.sign * a[0] / regularised_speed(a[1], self.v_eps)
    }
    fn text(&self, a: &[String]) -> String {
        let s = if self.sign < 0.0 { "-" } else { "" };
        format!("{s}{} / d({})", a[0], a[1])
    }
}
