//! Constitutive laws of storage and resistive elements, and functions of
//! signals.
//!
//! Linear laws are plain numbers, so the compiler can fold them into linear
//! combinations; nonlinear laws are trait objects supplied by the user (or
//! one of the built-ins in [`builtin`](crate::builtin)).

use std::any::Any;
use std::fmt;
use std::sync::Arc;

/// A nonlinear storage law: the constitutive relation of a C element
/// (effort = output(q)) or of an I element (flow = output(p)).
///
/// `output` must be the derivative of `energy` for the energy balance to
/// hold: for a C element dE/dq = e, for an I element dE/dp = f.
pub trait StorageFn: Any + Send + Sync {
    /// The co-energy variable from the state: e = Phi(q) for C, f = Phi(p) for I.
    fn output(&self, state: f64) -> f64;
    /// The stored energy E(state), in J.
    fn energy(&self, state: f64) -> f64;
    /// Plain-text form of the law applied to `arg`, e.g. `150000 * max(q, 0)`.
    fn text(&self, arg: &str) -> String;
    /// LaTeX form of the law applied to `arg`.
    fn latex(&self, arg: &str) -> String {
        self.text(arg)
    }
    /// The Rust path of this law's concrete type, for generated code
    /// ([`Model::rust_source`](crate::Model::rust_source)) to call it
    /// directly (inlined) instead of through the trait object; `None` (the
    /// default) keeps the call through the trait object. The path must name
    /// this very type and be public from the crate that compiles the
    /// generated code; generated code is only attached to a model whose law
    /// has that type (checked by downcasting).
    fn rust_type(&self) -> Option<&'static str> {
        None
    }
}

/// The constitutive law of a C or I element.
#[derive(Clone)]
pub enum StorageLaw {
    /// output = k * state, energy = k state^2 / 2. For a C element k is the
    /// stiffness 1/C (N/m, 1/F, ...); for an I element k is 1/mass (1/kg, 1/H,
    /// ...). Must be finite and > 0.
    Linear(f64),
    /// A user-supplied nonlinear law.
    Nonlinear(Arc<dyn StorageFn>),
}

impl StorageLaw {
    /// The linear law of an I element with inertance `m` (mass in kg,
    /// inductance in H, moment of inertia in kg m^2): flow = p / m. Same as
    /// `Linear(1.0 / m)`; `m` must be finite and > 0 (checked when the
    /// element is added).
    ///
    /// ```
    /// use bondsim_engine::StorageLaw;
    /// assert_eq!(StorageLaw::inertance(2.0).output(4.0), 2.0); // v = p / m
    /// assert_eq!(StorageLaw::compliance(0.5).output(1.0), 2.0); // F = q / C
    /// assert_eq!(StorageLaw::stiffness(400.0).output(0.01), 4.0); // F = k q
    /// ```
    pub fn inertance(m: f64) -> StorageLaw {
        StorageLaw::Linear(1.0 / m)
    }
    /// The linear law of a C element with compliance `c` (m/N, F, ...):
    /// effort = q / c. `c` must be finite and > 0.
    pub fn compliance(c: f64) -> StorageLaw {
        StorageLaw::Linear(1.0 / c)
    }
    /// The linear law of a C element with stiffness `k` = 1/C (N/m, 1/F,
    /// ...): effort = k q. Same as `Linear(k)`.
    pub fn stiffness(k: f64) -> StorageLaw {
        StorageLaw::Linear(k)
    }

    /// Evaluates the co-energy variable.
    pub fn output(&self, state: f64) -> f64 {
        match self {
            StorageLaw::Linear(k) => k * state,
            StorageLaw::Nonlinear(f) => f.output(state),
        }
    }
    /// Evaluates the stored energy, in J.
    pub fn energy(&self, state: f64) -> f64 {
        match self {
            StorageLaw::Linear(k) => 0.5 * k * state * state,
            StorageLaw::Nonlinear(f) => f.energy(state),
        }
    }
}

impl fmt::Debug for StorageLaw {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StorageLaw::Linear(k) => write!(f, "Linear({k})"),
            StorageLaw::Nonlinear(l) => write!(f, "Nonlinear({})", l.text("x")),
        }
    }
}

/// Which causal forms a nonlinear resistor law can evaluate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ResistorForm {
    /// Only effort = Phi(flow) (resistance causality: the R receives flow).
    Resistance,
    /// Only flow = Psi(effort) (conductance causality: the R receives effort).
    Conductance,
    /// Both.
    Both,
}

/// A nonlinear (possibly modulated) resistor law.
///
/// The element-side convention: `flow` and `effort` are taken with power
/// flowing into the R element, so a passive law has `effort * flow >= 0`.
/// `m` holds the values of the modulating signals, in the order they were
/// given when the element was created.
pub trait ResistorFn: Any + Send + Sync {
    /// Which causal forms are implemented.
    fn form(&self) -> ResistorForm {
        ResistorForm::Resistance
    }
    /// effort = Phi(flow; m). Used in resistance causality.
    fn effort(&self, flow: f64, m: &[f64]) -> f64;
    /// flow = Psi(effort; m). Used in conductance causality; only called when
    /// [`form`](Self::form) allows it.
    fn flow(&self, effort: f64, m: &[f64]) -> f64 {
        let _ = (effort, m);
        f64::NAN
    }
    /// Plain-text form of the law, `arg` being the input variable and `m` the
    /// modulating signals' names.
    fn text(&self, arg: &str, m: &[String]) -> String;
    /// LaTeX form of the law.
    fn latex(&self, arg: &str, m: &[String]) -> String {
        self.text(arg, m)
    }
    /// The Rust path of this law's concrete type, for generated code
    /// ([`Model::rust_source`](crate::Model::rust_source)) to call it
    /// directly (inlined) instead of through the trait object; `None` (the
    /// default) keeps the call through the trait object. The path must name
    /// this very type and be public from the crate that compiles the
    /// generated code; generated code is only attached to a model whose law
    /// has that type (checked by downcasting).
    fn rust_type(&self) -> Option<&'static str> {
        None
    }
}

/// The constitutive law of an R element.
#[derive(Clone)]
pub enum ResistorLaw {
    /// effort = R * flow. R must be finite and > 0 (N s/m, ohm, ...).
    Linear(f64),
    /// A user-supplied nonlinear law, possibly modulated by signals.
    Nonlinear(Arc<dyn ResistorFn>),
}

impl ResistorLaw {
    /// effort = r flow, with resistance `r` (N s/m, ohm, ...) finite and > 0.
    /// Same as `Linear(r)`.
    pub fn resistance(r: f64) -> ResistorLaw {
        ResistorLaw::Linear(r)
    }
    /// flow = g effort, with conductance `g` (m/(N s), S, ...) finite and
    /// > 0: `Linear(1.0 / g)`.
    ///
    /// ```
    /// use bondsim_engine::ResistorLaw;
    /// assert!(matches!(ResistorLaw::conductance(0.5), ResistorLaw::Linear(r) if r == 2.0));
    /// ```
    pub fn conductance(g: f64) -> ResistorLaw {
        ResistorLaw::Linear(1.0 / g)
    }

    /// Which causal forms the law supports.
    pub fn form(&self) -> ResistorForm {
        match self {
            ResistorLaw::Linear(_) => ResistorForm::Both,
            ResistorLaw::Nonlinear(f) => f.form(),
        }
    }
}

impl fmt::Debug for ResistorLaw {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ResistorLaw::Linear(r) => write!(f, "Linear({r})"),
            ResistorLaw::Nonlinear(l) => write!(f, "Nonlinear({})", l.text("f", &[])),
        }
    }
}

/// A multiport resistive field (an R field): n coupled resistive ports
/// whose efforts all follow from all their flows, e_k = Phi_k(f_1..f_n; m).
/// Resistance causality only: every port receives its flow.
///
/// The element-side convention holds port by port (flows into the field),
/// so a passive field has sum_k e_k f_k >= 0. Typical use: a tyre, whose
/// longitudinal and lateral forces both depend on both slips.
pub trait RFieldFn: Any + Send + Sync {
    /// The number of ports.
    fn ports(&self) -> usize;
    /// Writes the port efforts into `efforts` (length [`ports`](Self::ports))
    /// from the port flows and the modulating signals.
    fn efforts(&self, flows: &[f64], m: &[f64], efforts: &mut [f64]);
    /// Plain-text forms, one per port, of the efforts in terms of the named
    /// flows and modulating signals.
    fn text(&self, flows: &[String], m: &[String]) -> Vec<String>;
    /// LaTeX forms, one per port.
    fn latex(&self, flows: &[String], m: &[String]) -> Vec<String> {
        self.text(flows, m)
    }
    /// The Rust path of this law's concrete type, for generated code
    /// ([`Model::rust_source`](crate::Model::rust_source)) to call it
    /// directly (inlined) instead of through the trait object; `None` (the
    /// default) keeps the call through the trait object. The path must name
    /// this very type and be public from the crate that compiles the
    /// generated code; generated code is only attached to a model whose law
    /// has that type (checked by downcasting).
    fn rust_type(&self) -> Option<&'static str> {
        None
    }
}

/// A function of signals, y = f(a_1, ..., a_n).
pub trait SignalFn: Any + Send + Sync {
    /// Evaluates the function. `args` has the arity the signal was made with.
    fn eval(&self, args: &[f64]) -> f64;
    /// Plain-text form applied to the named arguments.
    fn text(&self, args: &[String]) -> String;
    /// LaTeX form applied to the named arguments.
    fn latex(&self, args: &[String]) -> String {
        self.text(args)
    }
    /// The Rust path of this law's concrete type, for generated code
    /// ([`Model::rust_source`](crate::Model::rust_source)) to call it
    /// directly (inlined) instead of through the trait object; `None` (the
    /// default) keeps the call through the trait object. The path must name
    /// this very type and be public from the crate that compiles the
    /// generated code; generated code is only attached to a model whose law
    /// has that type (checked by downcasting).
    fn rust_type(&self) -> Option<&'static str> {
        None
    }
}

/// A function of signals with several outputs (a block with several output
/// ports), evaluated once for all of them: y_k = f_k(a_1, ..., a_n).
pub trait VectorFn: Any + Send + Sync {
    /// The number of outputs.
    fn outputs(&self) -> usize;
    /// Writes all outputs.
    fn eval(&self, args: &[f64], out: &mut [f64]);
    /// Plain-text forms of the outputs applied to the named arguments.
    fn text(&self, args: &[String]) -> Vec<String>;
    /// The Rust path of this law's concrete type, for generated code
    /// ([`Model::rust_source`](crate::Model::rust_source)) to call it
    /// directly (inlined) instead of through the trait object; `None` (the
    /// default) keeps the call through the trait object. The path must name
    /// this very type and be public from the crate that compiles the
    /// generated code; generated code is only attached to a model whose law
    /// has that type (checked by downcasting).
    fn rust_type(&self) -> Option<&'static str> {
        None
    }
}

/// sin and cos of one angle, from one call: outputs [sin, cos].
///
/// Computed by the `libm` crate (musl's `sincos` in pure Rust), not by
/// `f64::sin_cos` (the platform's libm): on x86-64 Linux glibc chooses an
/// FMA or a non-FMA code path by CPU, so its results can differ in the last
/// bit between machines, and it saves and restores the MXCSR rounding mode
/// at every call. musl's is correct to within 1 ulp (it and glibc disagree
/// by at most 1 ulp), gives the same bits on every x86-64, and took 0.6x
/// the time (21 vs 33 ns at |x| < 0.05, 30 vs 49 ns at |x| < 4; 72 vs 113
/// instructions) in a micro-benchmark (docs/performance.md, issue 9
/// session 5). The default vehicle calls it twice per derivative and once
/// per output evaluation.
///
/// ```
/// use bondsim_engine::{SinCos, VectorFn};
/// let mut out = [0.0; 2];
/// SinCos.eval(&[0.0], &mut out);
/// assert_eq!(out, [0.0, 1.0]);
/// ```
#[derive(Debug, Clone, Copy, Default)]
pub struct SinCos;

impl VectorFn for SinCos {
    fn outputs(&self) -> usize {
        2
    }
    #[inline]
    fn eval(&self, args: &[f64], out: &mut [f64]) {
        let (s, c) = libm::sincos(args[0]);
        out[0] = s;
        out[1] = c;
    }
    fn text(&self, args: &[String]) -> Vec<String> {
        vec![format!("sin({})", args[0]), format!("cos({})", args[0])]
    }
    fn rust_type(&self) -> Option<&'static str> {
        Some("bondsim_engine::SinCos")
    }
}

/// A [`SignalFn`] from a closure and a display name.
///
/// ```
/// use bondsim_engine::ClosureFn;
/// use bondsim_engine::SignalFn;
/// let cos = ClosureFn::new("cos", |a: &[f64]| a[0].cos());
/// assert_eq!(cos.eval(&[0.0]), 1.0);
/// assert_eq!(cos.text(&["delta".to_string()]), "cos(delta)");
/// ```
pub struct ClosureFn<F> {
    name: String,
    f: F,
}

impl<F: Fn(&[f64]) -> f64 + Send + Sync> ClosureFn<F> {
    /// Wraps `f`, printed as `name(args...)`.
    pub fn new(name: impl Into<String>, f: F) -> Self {
        Self {
            name: name.into(),
            f,
        }
    }
}

impl<F: Fn(&[f64]) -> f64 + Send + Sync + 'static> SignalFn for ClosureFn<F> {
    fn eval(&self, args: &[f64]) -> f64 {
        (self.f)(args)
    }
    fn text(&self, args: &[String]) -> String {
        format!("{}({})", self.name, args.join(", "))
    }
    fn latex(&self, args: &[String]) -> String {
        format!(
            "\\mathrm{{{}}}\\left({}\\right)",
            self.name.replace('_', "\\_"),
            args.join(", ")
        )
    }
}

/// A [`ResistorFn`] from a closure (resistance form only) and a display name.
pub struct ClosureResistor<F> {
    name: String,
    f: F,
}

impl<F: Fn(f64, &[f64]) -> f64 + Send + Sync> ClosureResistor<F> {
    /// Wraps `effort = f(flow, m)`, printed as `name(flow; m...)`.
    pub fn new(name: impl Into<String>, f: F) -> Self {
        Self {
            name: name.into(),
            f,
        }
    }
}

impl<F: Fn(f64, &[f64]) -> f64 + Send + Sync + 'static> ResistorFn for ClosureResistor<F> {
    fn effort(&self, flow: f64, m: &[f64]) -> f64 {
        (self.f)(flow, m)
    }
    fn text(&self, arg: &str, m: &[String]) -> String {
        if m.is_empty() {
            format!("{}({arg})", self.name)
        } else {
            format!("{}({arg}; {})", self.name, m.join(", "))
        }
    }
    fn latex(&self, arg: &str, m: &[String]) -> String {
        let name = self.name.replace('_', "\\_");
        if m.is_empty() {
            format!("\\mathrm{{{name}}}\\left({arg}\\right)")
        } else {
            format!("\\mathrm{{{name}}}\\left({arg}; {}\\right)", m.join(", "))
        }
    }
}

#[cfg(test)]
mod sin_cos_tests {
    use super::*;

    /// The distance in units in the last place between two finite doubles
    /// of the same sign.
    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    /// libm's sin and cos stay within 1 ulp of the platform's over the
    /// angles a vehicle meets (steer and yaw angles, several turns), and
    /// keep the identities the model relies on.
    #[test]
    fn sin_cos_is_within_one_ulp_of_the_platform() {
        let mut out = [0.0; 2];
        for i in -20_000..=20_000 {
            let x = i as f64 * 1.37e-3;
            SinCos.eval(&[x], &mut out);
            let (s, c) = x.sin_cos();
            if s != 0.0 {
                assert!(
                    s.signum() == out[0].signum() && ulps(s, out[0]) <= 1,
                    "sin({x})"
                );
            }
            assert!(
                c.signum() == out[1].signum() && ulps(c, out[1]) <= 1,
                "cos({x})"
            );
            assert!((out[0] * out[0] + out[1] * out[1] - 1.0).abs() < 4.0 * f64::EPSILON);
        }
        SinCos.eval(&[-0.0], &mut out);
        assert!(out[0] == 0.0 && out[0].is_sign_negative() && out[1] == 1.0);
    }
}
