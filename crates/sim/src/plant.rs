//! The plant interface: what the simulation needs from a model.

use crate::error::{SetupError, list};

/// A continuous-time model `x' = f(t, x, u)`, `y = g(t, x, u)` with named
/// states, inputs and outputs.
///
/// The simulation looks every signal up by name once, at set-up; it never
/// relies on positions. Both evaluation methods are called in the inner loop
/// and must not allocate. They take `&mut self` so a plant may keep scratch
/// buffers.
///
/// The loop knows no signal name in advance: feeds, sensors, controllers
/// and trace columns name the signals they use, and the loop resolves the
/// names against these lists once, at set-up.
pub trait Plant {
    /// Names of the states, in the order of `x`.
    fn state_names(&self) -> &[String];
    /// Names of the inputs, in the order of `u`.
    fn input_names(&self) -> &[String];
    /// Names of the outputs, in the order of `y`.
    fn output_names(&self) -> &[String];
    /// x' = f(t, x, u); allocation-free.
    fn derivatives(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]);
    /// y = g(t, x, u); allocation-free.
    fn outputs(&mut self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]);

    /// Units of the states, in the order of `x` (empty: not known).
    fn state_units(&self) -> &[String] {
        &[]
    }
    /// Units of the inputs, in the order of `u` (empty: not known).
    fn input_units(&self) -> &[String] {
        &[]
    }
    /// Units of the outputs, in the order of `y` (empty: not known).
    fn output_units(&self) -> &[String] {
        &[]
    }

    /// Names of extra signals the plant can compute for the trace only
    /// (stored energy, power balance, ...). Default none.
    fn extra_names(&self) -> &[String] {
        &[]
    }
    /// Units of [`Plant::extra_names`] (empty: not known).
    fn extra_units(&self) -> &[String] {
        &[]
    }
    /// Writes the extra signals at `(t, x, u)`, in the order of
    /// [`Plant::extra_names`]. Called only at trace rows that record one of
    /// them, so it may be slower than the two evaluations above.
    fn extras(&mut self, _t: f64, _x: &[f64], _u: &[f64], _out: &mut [f64]) {}
}

/// Which list of a plant a name is looked up in (for error messages).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SignalKind {
    /// [`Plant::input_names`].
    Input,
    /// [`Plant::output_names`].
    Output,
    /// [`Plant::state_names`].
    State,
}

impl SignalKind {
    fn label(self) -> &'static str {
        match self {
            Self::Input => "plant inputs",
            Self::Output => "plant outputs",
            Self::State => "plant states",
        }
    }
}

/// Position of `name` in `names`, or a [`SetupError::MissingSignal`] that
/// names `part` (the one asking) and lists what is available.
///
/// ```
/// use bondsim_sim::plant::{SignalKind, index_of};
/// let names = vec!["position".to_string(), "speed".to_string()];
/// assert_eq!(index_of(&names, "speed", SignalKind::Output, "doc").unwrap(), 1);
/// assert!(index_of(&names, "force", SignalKind::Output, "doc").is_err());
/// ```
pub fn index_of(
    names: &[String],
    name: &str,
    kind: SignalKind,
    part: &str,
) -> Result<usize, SetupError> {
    names
        .iter()
        .position(|n| n == name)
        .ok_or_else(|| SetupError::MissingSignal {
            part: part.to_string(),
            name: name.to_string(),
            kind: kind.label(),
            available: list(names),
        })
}
