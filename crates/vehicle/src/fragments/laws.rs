//! The vehicle's nonlinear constitutive laws, as engine law objects.
//!
//! Each law documents the element-side convention the engine uses: flow and
//! effort are taken with power flowing *into* the element, so a passive law
//! has effort * flow >= 0.
//!
//! Every law names its type ([`StorageFn::rust_type`] and the like), so
//! the generated vehicle code ([`crate::native`]) calls it directly and
//! the compiler inlines it.

use bondsim_engine::{RFieldFn, ResistorFn, SignalFn, StorageFn, VectorFn};

use crate::tyre::{ContactTyre, Relaxation, regularised_speed};

/// Tyre vertical spring that carries no tension: N = kt max(q, 0), energy
/// kt max(q, 0)^2 / 2 (q the tyre compression, m).
#[derive(Debug, Clone, Copy)]
pub struct TyreSpringLaw {
    /// Vertical tyre stiffness kt, N/m.
    pub stiffness: f64,
}

impl StorageFn for TyreSpringLaw {
    #[inline]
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
    fn rust_type(&self) -> Option<&'static str> {
        Some("bondsim_vehicle::fragments::laws::TyreSpringLaw")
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
///
/// The tyre is held by value with its nominal load ([`ContactTyre`]), so a
/// call follows no pointer and repeats no division that depends only on
/// the parameters; the forces are bit for bit the model's
/// [`crate::tyre::TyreModel::forces`].
#[derive(Debug, Clone)]
pub struct TyreFieldLaw {
    /// The tyre at its nominal load, or `None` for the conservative
    /// variant.
    pub tyre: Option<ContactTyre>,
    /// Nominal load N0 of this tyre, N (printed in [`RFieldFn::text`]; the
    /// forces use `tyre`'s own).
    pub nominal_load: f64,
}

impl RFieldFn for TyreFieldLaw {
    fn ports(&self) -> usize {
        2
    }
    #[inline]
    fn efforts(&self, flows: &[f64], m: &[f64], efforts: &mut [f64]) {
        // One length check instead of one per index below.
        assert!(flows.len() >= 2 && m.len() >= 2 && efforts.len() >= 2);
        let Some(tyre) = &self.tyre else {
            efforts[0] = 0.0;
            efforts[1] = 0.0;
            return;
        };
        let f = tyre.forces(-flows[0], m[0], flows[1], m[1]);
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
    fn rust_type(&self) -> Option<&'static str> {
        Some("bondsim_vehicle::fragments::laws::TyreFieldLaw")
    }
}

/// The tyre's horizontal force law with carcass compliance (the
/// relaxation-length tyre, [`Relaxation`]): the same two-port R field at
/// the contact as [`TyreFieldLaw`], but the forces are the steady law's at
/// the contact patch's slips, which follow from the carcass deflections
/// and their rates rather than from the wheel's slip velocities directly.
///
/// Flows as for [`TyreFieldLaw`] (-v_s on port 1, v_t on port 2; they
/// reach the forces through the deflection rates). Modulation: [v_l, N,
/// u_x, u_y, u_x', u_y'] (m/s, N, m, m, m/s, m/s). When `tyre` is `None`
/// the field takes no force.
#[derive(Debug, Clone)]
pub struct RelaxedTyreFieldLaw {
    /// The steady tyre law at its nominal load, or `None` for the
    /// conservative variant.
    pub tyre: Option<ContactTyre>,
    /// The carcass model.
    pub relaxation: Relaxation,
    /// Nominal load N0 of this tyre, N (the carcass law's; the forces use
    /// `tyre`'s own).
    pub nominal_load: f64,
}

impl RFieldFn for RelaxedTyreFieldLaw {
    fn ports(&self) -> usize {
        2
    }
    #[inline]
    fn efforts(&self, _flows: &[f64], m: &[f64], efforts: &mut [f64]) {
        let Some(tyre) = &self.tyre else {
            efforts[0] = 0.0;
            efforts[1] = 0.0;
            return;
        };
        let slips = self.relaxation.patch_slips((m[2], m[3]), (m[4], m[5]));
        let input = self
            .relaxation
            .law_input(slips, m[0], m[1], self.nominal_load);
        let f = tyre.forces(
            input.slip_velocity,
            input.long_velocity,
            input.lat_velocity,
            input.normal_force,
        );
        efforts[0] = -f.long;
        efforts[1] = -f.lat;
    }
    fn text(&self, f: &[String], m: &[String]) -> Vec<String> {
        let name = self.tyre.as_ref().map_or("none", |t| t.name());
        let r = &self.relaxation;
        let args = format!(
            "kappa_p = ({} + {} {}) / {}, alpha_p = ({} + {} {}) / {}; v_l = {}, N = {}, N0 = {}; flows {}, {}",
            m[2],
            r.damping_time,
            m[4],
            r.length_long,
            m[3],
            r.damping_time,
            m[5],
            r.length_lat,
            m[0],
            m[1],
            self.nominal_load,
            f[0],
            f[1]
        );
        vec![
            format!("-F_L[{name}]({args})"),
            format!("-F_C[{name}]({args})"),
        ]
    }
    fn latex(&self, _f: &[String], m: &[String]) -> Vec<String> {
        let args = format!(
            r"\left(\kappa_p = ({} + \tau_c {}) / \sigma_x,\ \alpha_p = ({} + \tau_c {}) / \sigma_y;\ v_l = {},\ N = {}\right)",
            m[2], m[4], m[3], m[5], m[0], m[1]
        );
        vec![
            format!("-F_{{\\mathrm{{L}}}}{args}"),
            format!("-F_{{\\mathrm{{C}}}}{args}"),
        ]
    }
    fn rust_type(&self) -> Option<&'static str> {
        Some("bondsim_vehicle::fragments::laws::RelaxedTyreFieldLaw")
    }
}

/// The carcass deflection rates of the relaxation-length tyre
/// ([`Relaxation::deflection_rates`]). Arguments: [-v_s, v_t, v_l, u_x,
/// u_y] (m/s, m/s, m/s, m, m); outputs [u_x', u_y'] (m/s).
#[derive(Debug, Clone, Copy)]
pub struct CarcassRates {
    /// The carcass model.
    pub relaxation: Relaxation,
    /// Nominal load N0 of this tyre, N.
    pub nominal_load: f64,
}

impl VectorFn for CarcassRates {
    fn outputs(&self) -> usize {
        2
    }
    #[inline]
    fn eval(&self, a: &[f64], out: &mut [f64]) {
        let (x, y) =
            self.relaxation
                .deflection_rates(-a[0], a[1], a[2], a[3], a[4], self.nominal_load);
        out[0] = x;
        out[1] = y;
    }
    fn text(&self, a: &[String]) -> Vec<String> {
        let r = &self.relaxation;
        let v_r = format!(
            "V_r(|{}|, {}, {}; v_slide = {})",
            a[2], a[3], a[4], r.sliding_speed
        );
        vec![
            format!(
                "(-({}) - {v_r} {} / {}) / (1 + {} {v_r} / {})",
                a[0], a[3], r.length_long, r.damping_time, r.length_long
            ),
            format!(
                "({} - {v_r} {} / {}) / (1 + {} {v_r} / {})",
                a[1], a[4], r.length_lat, r.damping_time, r.length_lat
            ),
        ]
    }
    fn rust_type(&self) -> Option<&'static str> {
        Some("bondsim_vehicle::fragments::laws::CarcassRates")
    }
}

/// Brake disc friction with stiction: a Karnopp-style stick-slip law
/// (Karnopp 1985, "Computer simulation of stick-slip friction in mechanical
/// dynamic systems") made continuous, modulated by the pad force and by the
/// other torques on the wheel:
///
/// ```text
/// T_c  = 2 mu_pad rd max(F_pad, 0)                       (capacity, N m)
/// lo   = T_c clamp(omega / omega_stick - 1, -1, 1)
/// hi   = T_c clamp(omega / omega_stick + 1, -1, 1)
/// T    = clamp(T_w + (T_c / omega_stick) omega, lo, hi)
/// ```
///
/// T_w (N m) is the sum of every other torque on the wheel's spin junction
/// (drive torque, the tyre's torque at the rim, rolling resistance), so the
/// wheel's momentum obeys p' = T_w - T.
///
/// * **Sliding**, |omega| >= 2 omega_stick: lo = hi = T_c sign(omega), the
///   kinetic Coulomb torque, exactly (the paper's brake law).
/// * **Stick**, omega = 0: lo = -T_c, hi = T_c, so T = T_w as long as
///   |T_w| <= T_c: the brake holds the wheel at omega = 0 exactly (static
///   and kinetic capacity are equal); above T_c the wheel breaks away.
/// * **Between**, the friction takes the torque that holds the wheel plus a
///   damping (T_c / omega_stick) omega, within bounds that narrow
///   continuously from +-T_c at rest to the kinetic torque: an unsaturated
///   wheel obeys p' = -(T_c / omega_stick) omega and comes to rest
///   exponentially, time constant Jw omega_stick / T_c.
///
/// Every slope is at most T_c / omega_stick, the same as the regularised
/// law T_c tanh(omega / omega_stick) it replaces, so the stiffness it adds
/// is unchanged. Flow: wheel spin omega (rad/s); effort: the friction torque
/// absorbed (N m). Modulation: `[F_pad, T_w]` (N, N m).
#[derive(Debug, Clone, Copy)]
pub struct BrakeFrictionLaw {
    /// Torque capacity per newton of pad force, 2 mu_pad rd, m.
    pub torque_per_newton: f64,
    /// Stick speed omega_stick, rad/s: the stick band's damping is
    /// T_c / omega_stick, and the torque is the kinetic one from
    /// 2 omega_stick on.
    pub stick_speed: f64,
}

impl BrakeFrictionLaw {
    /// The friction torque absorbed, N m, at spin `omega` (rad/s) with pad
    /// force `pad_force` (N) and other torques `wheel_torque` (N m) on the
    /// wheel.
    #[inline]
    pub fn torque(&self, omega: f64, pad_force: f64, wheel_torque: f64) -> f64 {
        stiction_torque(
            omega,
            self.torque_per_newton * pad_force.max(0.0),
            self.stick_speed,
            wheel_torque,
        )
    }
}

/// The stiction law of [`BrakeFrictionLaw`] for a capacity `capacity` =
/// T_c >= 0 (N m), stick speed `stick_speed` > 0 (rad/s) and other torques
/// `wheel_torque` = T_w (N m) at spin `omega` (rad/s): the torque absorbed,
/// N m.
///
/// ```
/// use bondsim_vehicle::fragments::laws::stiction_torque;
/// // At rest it holds any load up to the capacity, exactly ...
/// assert_eq!(stiction_torque(0.0, 300.0, 3.0, -120.0), -120.0);
/// // ... and breaks away beyond it.
/// assert_eq!(stiction_torque(0.0, 300.0, 3.0, 500.0), 300.0);
/// // Sliding (|omega| >= 2 omega_stick) it is Coulomb friction.
/// assert_eq!(stiction_torque(-10.0, 300.0, 3.0, 1000.0), -300.0);
/// ```
#[inline]
pub fn stiction_torque(omega: f64, capacity: f64, stick_speed: f64, wheel_torque: f64) -> f64 {
    if capacity == 0.0 {
        // Pads off the disc: no torque.
        return 0.0;
    }
    let ratio = omega / stick_speed;
    let lo = capacity * (ratio - 1.0).clamp(-1.0, 1.0);
    let hi = capacity * (ratio + 1.0).clamp(-1.0, 1.0);
    // max/min rather than clamp: clamp panics on NaN bounds, and a
    // non-finite state must reach the validity monitor, not a panic.
    (wheel_torque + capacity * ratio).max(lo).min(hi)
}

impl ResistorFn for BrakeFrictionLaw {
    #[inline]
    fn effort(&self, omega: f64, m: &[f64]) -> f64 {
        self.torque(omega, m[0], m[1])
    }
    fn text(&self, arg: &str, m: &[String]) -> String {
        let capacity = format!("{} * max({}, 0)", self.torque_per_newton, m[0]);
        format!(
            "clamp({} + {capacity} / {} * {arg}, -{capacity}, {capacity})",
            m[1], self.stick_speed
        )
    }
    fn rust_type(&self) -> Option<&'static str> {
        Some("bondsim_vehicle::fragments::laws::BrakeFrictionLaw")
    }
}

/// Rolling resistance on the wheel's spin: T = f_r Rw N tanh(omega /
/// omega_rr) (N m), omega_rr = v_rr / Rw. Flow: wheel spin omega (rad/s);
/// effort: the torque absorbed. Modulation: `[N]` (N). A `coefficient` of 0
/// takes no torque (the conservative variant).
#[derive(Debug, Clone, Copy)]
pub struct RollingResistanceLaw {
    /// f_r Rw, m.
    pub coefficient: f64,
    /// omega_rr, rad/s.
    pub speed: f64,
}

impl ResistorFn for RollingResistanceLaw {
    #[inline]
    fn effort(&self, omega: f64, m: &[f64]) -> f64 {
        // libm's tanh: the same bits on every x86-64 (glibc's tanh calls
        // its expm1, which picks an FMA or a non-FMA path by CPU).
        self.coefficient * m[0].max(0.0) * libm::tanh(omega / self.speed)
    }
    fn text(&self, arg: &str, m: &[String]) -> String {
        format!(
            "{} * max({}, 0) * tanh({arg} / {})",
            self.coefficient, m[0], self.speed
        )
    }
    fn rust_type(&self) -> Option<&'static str> {
        Some("bondsim_vehicle::fragments::laws::RollingResistanceLaw")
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
    fn rust_type(&self) -> Option<&'static str> {
        Some("bondsim_vehicle::fragments::laws::NoForce")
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
    #[inline]
    fn eval(&self, a: &[f64]) -> f64 {
        self.sign * a[0] / regularised_speed(a[1], self.v_eps)
    }
    fn text(&self, a: &[String]) -> String {
        let s = if self.sign < 0.0 { "-" } else { "" };
        format!("{s}{} / d({})", a[0], a[1])
    }
    fn rust_type(&self) -> Option<&'static str> {
        Some("bondsim_vehicle::fragments::laws::SlipFn")
    }
}
