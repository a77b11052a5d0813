//! Controllers in the loop.
//!
//! A [`Controller`] runs at its own period. At each of its ticks it reads
//! [`Measurements`] (sensed plant outputs, the signals the feeds offer, and
//! `t`) and writes [`Commands`] (plant inputs no feed drives); between its
//! ticks the commands are held (zero-order hold). Signals are resolved by
//! name once, in [`Controller::bind`].
//!
//! Generic parts here: the trait, the signal slots, a [`Pi`] law and the
//! [`Passive`] controller. The vehicle's controllers (skyhook, yaw PI by
//! steering and by braking) live in `bondsim-drive`.

mod passive;
mod pi;
mod signals;

pub use passive::Passive;
pub use pi::Pi;
pub use signals::{CmdId, Commands, MeasId, Measurements};

use crate::error::SetupError;

/// A discrete-time controller.
///
/// The runner calls [`Controller::bind`] once, then, in each run,
/// [`Controller::reset`] and [`Controller::update`] at `t = 0, P, 2P, ...`
/// with `P = period()`. The period must be a whole multiple of the
/// simulation tick, or `inf` for a controller that acts only at `t = 0`.
/// Controllers are `Send` so that runs can be spread over threads.
pub trait Controller: Send {
    /// Update period \[s\].
    fn period(&self) -> f64;
    /// Looks up the measurements it reads and claims the commands it writes.
    fn bind(&mut self, meas: &Measurements, cmd: &mut Commands) -> Result<(), SetupError>;
    /// One tick at time `t` \[s\]: read `meas`, write `cmd`. Must not allocate.
    fn update(&mut self, t: f64, meas: &Measurements, cmd: &mut Commands);
    /// A short name for messages and traces.
    fn name(&self) -> &str;
    /// Clears internal state (integrators, memories) before a run.
    fn reset(&mut self) {}
}

/// The default period of the built-in controllers \[s\].
pub const DEFAULT_PERIOD: f64 = 1e-3;
