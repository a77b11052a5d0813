//! Feeds: what drives the plant inputs that no controller commands.
//!
//! A [`Feed`] owns some plant inputs and writes them as functions of time at
//! every stage of the integrator, so a feed's input is exact between ticks
//! (unlike a controller command, which is held). It may also read the plant
//! outputs once per tick ([`Feed::observe`]), keep state that advances from
//! tick to tick ([`Feed::advance`]), name times at which its inputs are not
//! smooth ([`Feed::breakpoints`], where the loop stops integrating), and
//! offer extra signals to the controllers and the trace ([`Feed::signals`]).
//!
//! The vehicle loop's driver (hand-wheel rate) and road (road velocity under
//! each wheel, at the car's distance along the road) are feeds; so are the
//! generic sources of a `bondsim simulate` run.

use crate::error::SetupError;

/// The names a feed binds against, as the plant lists them.
#[derive(Debug, Clone, Copy)]
pub struct PlantSignals<'a> {
    /// [`crate::plant::Plant::input_names`].
    pub inputs: &'a [String],
    /// [`crate::plant::Plant::output_names`].
    pub outputs: &'a [String],
}

/// A source of plant inputs that are functions of time (and, through
/// [`Feed::observe`], of the plant outputs sampled at the ticks).
///
/// The loop calls, in each run: [`Feed::reset`] once; then at every tick
/// `t_k`: [`Feed::write_inputs`] at `(t_k, t_k)`, the plant outputs,
/// [`Feed::observe`], [`Feed::write_signals`], the controllers,
/// [`Feed::write_inputs`] again where a trace row is recorded, and during
/// the integration to `t_{k+1}` [`Feed::write_inputs`] at every stage time
/// (or [`Feed::write_mean_inputs`] before each step); finally
/// [`Feed::advance`]`(t_k, t_{k+1})`. The inputs written must depend only
/// on the arguments and on the feed's state (which only [`Feed::observe`],
/// [`Feed::advance`] and [`Feed::reset`] change), so the loop may skip a
/// call whose result nothing reads. Every method except [`Feed::bind`]
/// must not allocate.
pub trait Feed: Send {
    /// A short name for messages.
    fn name(&self) -> &str;

    /// Looks up the plant inputs it drives (and outputs it reads); returns
    /// the indices of the inputs it drives, each at most once. Called once.
    fn bind(&mut self, plant: PlantSignals<'_>) -> Result<Vec<usize>, SetupError>;

    /// Writes the inputs it drives into `u` (indexed like the plant inputs)
    /// at time `t` \[s\]. `piece` is a time strictly inside the integration
    /// piece being stepped (or `t` itself at a tick): a feed with a jump at
    /// a breakpoint uses it to pick the side of the jump.
    fn write_inputs(&self, t: f64, piece: f64, u: &mut [f64]);

    /// Times \[s\] at which the inputs jump or kink, ascending; the loop
    /// never integrates across one. Default none.
    fn breakpoints(&self) -> &[f64] {
        &[]
    }

    /// Whether its inputs change within `(ta, tb)` \[s\] (a piece between
    /// breakpoints). The loop then holds them at their mean over each
    /// fixed integration step ([`Feed::write_mean_inputs`]) so that a
    /// fixed-step method integrates them exactly. Default false: the inputs
    /// are smooth enough to evaluate at the stage times.
    fn varies_on(&self, _ta: f64, _tb: f64) -> bool {
        false
    }

    /// Whether a whole event of its inputs (a transition shorter than the
    /// loop's breakpoint resolution) lies inside `[ta, tb]`, where no
    /// stage time sees it. The loop then holds the inputs at their mean
    /// over the piece, with any method. Default false.
    fn hidden_within(&self, _ta: f64, _tb: f64) -> bool {
        false
    }

    /// Whether [`Feed::write_inputs`]`(t, piece, u)` writes the same values,
    /// to the bit, for every `t` in `[ta, tb]` (a piece between
    /// breakpoints) when `piece` is the piece's midpoint: a driver's ramp,
    /// a held value. The loop then writes them once per piece instead of
    /// at every stage of the integrator. Default false.
    fn constant_on(&self, _ta: f64, _tb: f64) -> bool {
        false
    }

    /// Writes into `u` the mean of its inputs over `[ta, tb]`: their exact
    /// integral over the interval divided by its length. Default: the
    /// inputs at the midpoint (exact for inputs linear in time).
    fn write_mean_inputs(&self, ta: f64, tb: f64, u: &mut [f64]) {
        let mid = 0.5 * (ta + tb);
        self.write_inputs(mid, mid, u);
    }

    /// Reads the true plant outputs `y` at the tick `t` \[s\]. Default:
    /// nothing.
    fn observe(&mut self, _t: f64, _y: &[f64]) {}

    /// Moves its own state from tick `t0` to tick `t1` \[s\] after the plant
    /// was integrated over that interval. Default: nothing.
    fn advance(&mut self, _t0: f64, _t1: f64) {}

    /// Clears its state before a run.
    fn reset(&mut self) {}

    /// Names of the extra signals it offers to the controllers (as
    /// measurements) and the trace. Default none.
    fn signals(&self) -> Vec<String> {
        Vec::new()
    }

    /// Units of [`Feed::signals`], in that order (empty: not known).
    fn signal_units(&self) -> Vec<String> {
        Vec::new()
    }

    /// Writes the values of [`Feed::signals`], in that order, at the tick
    /// `t` \[s\], given the true plant outputs `y`.
    fn write_signals(&self, _t: f64, _y: &[f64], _out: &mut [f64]) {}
}
