//! Signal sources: plant inputs as given functions of time.
//!
//! A [`Source`] is one scalar signal `u(t)`: a constant, a step, a ramp, a
//! sine, or a [`Table`] read from CSV with linear interpolation. [`Sources`]
//! drives named plant inputs with them as one [`Feed`], so they are exact
//! at every integrator stage, and the loop stops integrating at every jump
//! or kink ([`Source::breakpoints`]).

use std::collections::BTreeMap;

use crate::error::{ParamError, SetupError, finite, non_negative, positive};
use crate::feed::{Feed, PlantSignals};
use crate::plant::{SignalKind, index_of};
use crate::table::Table;

/// One scalar signal of time, in the unit of the input it drives.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// `u = value`.
    Constant(f64),
    /// `u = before` for `t < at`, `u = after` from `t = at` on.
    Step {
        /// Time of the jump \[s\].
        at: f64,
        /// Value before the jump.
        before: f64,
        /// Value from the jump on.
        after: f64,
    },
    /// `u` goes linearly from `from` to `to` over `[start, start + duration]`
    /// and holds outside.
    Ramp {
        /// Start of the ramp \[s\].
        start: f64,
        /// Length of the ramp \[s\]; > 0.
        duration: f64,
        /// Value up to `start`.
        from: f64,
        /// Value from `start + duration` on.
        to: f64,
    },
    /// `u = offset + amplitude sin(2 pi frequency (t - start) + phase)` from
    /// `t = start` on, `offset` before.
    Sine {
        /// Amplitude.
        amplitude: f64,
        /// Frequency \[Hz\]; > 0.
        frequency: f64,
        /// Phase at `t = start` \[rad\].
        phase: f64,
        /// Mean value.
        offset: f64,
        /// When the sine starts \[s\].
        start: f64,
    },
    /// Linear interpolation in a table, held constant outside it.
    Table(Table),
}

impl Source {
    /// Checks every parameter; the error's key names the parameter as in a
    /// run file (`at`, `duration`, `frequency`, ...).
    pub fn validate(&self) -> Result<(), ParamError> {
        match *self {
            Self::Constant(v) => {
                finite("value", v)?;
            }
            Self::Step { at, before, after } => {
                non_negative("at", at)?;
                finite("before", before)?;
                finite("after", after)?;
            }
            Self::Ramp {
                start,
                duration,
                from,
                to,
            } => {
                non_negative("start", start)?;
                positive("duration", duration)?;
                finite("from", from)?;
                finite("to", to)?;
            }
            Self::Sine {
                amplitude,
                frequency,
                phase,
                offset,
                start,
            } => {
                finite("amplitude", amplitude)?;
                positive("frequency", frequency)?;
                finite("phase", phase)?;
                finite("offset", offset)?;
                non_negative("start", start)?;
            }
            Self::Table(_) => {}
        }
        Ok(())
    }

    /// The value at time `t` \[s\]. `piece` is a time inside the
    /// integration piece (or `t` itself at a tick): at a jump the value of
    /// the side that contains `piece` is returned.
    ///
    /// ```
    /// use bondsim_sim::source::Source;
    /// let s = Source::Step { at: 1.0, before: 0.0, after: 5.0 };
    /// assert_eq!(s.value(0.5, 0.5), 0.0);
    /// // At the jump itself: the side of the piece being integrated.
    /// assert_eq!(s.value(1.0, 0.9), 0.0);
    /// assert_eq!(s.value(1.0, 1.0), 5.0);
    /// let r = Source::Ramp { start: 1.0, duration: 2.0, from: 0.0, to: 4.0 };
    /// assert_eq!(r.value(2.0, 2.0), 2.0);
    /// assert_eq!(r.value(9.0, 9.0), 4.0);
    /// ```
    #[inline]
    pub fn value(&self, t: f64, piece: f64) -> f64 {
        match self {
            Self::Constant(v) => *v,
            Self::Step { at, before, after } => {
                if piece < *at {
                    *before
                } else {
                    *after
                }
            }
            Self::Ramp {
                start,
                duration,
                from,
                to,
            } => {
                let s = ((t - start) / duration).clamp(0.0, 1.0);
                from + (to - from) * s
            }
            Self::Sine {
                amplitude,
                frequency,
                phase,
                offset,
                start,
            } => {
                if piece < *start {
                    *offset
                } else {
                    offset
                        + amplitude
                            * (2.0 * std::f64::consts::PI * frequency * (t - start) + phase).sin()
                }
            }
            Self::Table(tab) => tab.value(t, piece),
        }
    }

    /// Times \[s\] at which the value jumps or its slope does, ascending.
    pub fn breakpoints(&self) -> Vec<f64> {
        match self {
            Self::Constant(_) => Vec::new(),
            Self::Step { at, .. } => vec![*at],
            Self::Ramp {
                start, duration, ..
            } => vec![*start, start + duration],
            Self::Sine { start, .. } => vec![*start],
            Self::Table(tab) => tab.times().to_vec(),
        }
    }
}

/// Named plant inputs driven by [`Source`]s, as one [`Feed`].
///
/// ```
/// use bondsim_sim::feed::{Feed, PlantSignals};
/// use bondsim_sim::source::{Source, Sources};
/// let mut s = Sources::new();
/// s.insert("voltage", Source::Constant(12.0)).unwrap();
/// let inputs = vec!["voltage".to_string()];
/// let claimed = s.bind(PlantSignals { inputs: &inputs, outputs: &[] }).unwrap();
/// assert_eq!(claimed, vec![0]);
/// let mut u = [0.0];
/// s.write_inputs(0.0, 0.0, &mut u);
/// assert_eq!(u, [12.0]);
/// ```
#[derive(Debug, Clone, Default)]
pub struct Sources {
    by_name: BTreeMap<String, Source>,
    /// (plant input index, source), after bind.
    bound: Vec<(usize, Source)>,
    breakpoints: Vec<f64>,
}

impl Sources {
    /// No sources.
    pub fn new() -> Self {
        Self::default()
    }

    /// Drives plant input `input` with `source` (replacing an earlier one
    /// for the same input). The source is validated; the error's key is
    /// prefixed with `inputs.<input>`.
    pub fn insert(&mut self, input: impl Into<String>, source: Source) -> Result<(), ParamError> {
        let input = input.into();
        source
            .validate()
            .map_err(|e| e.prefixed(&format!("inputs.{input}")))?;
        self.by_name.insert(input, source);
        Ok(())
    }

    /// The sources by input name.
    pub fn sources(&self) -> &BTreeMap<String, Source> {
        &self.by_name
    }

    /// Whether no input is driven.
    pub fn is_empty(&self) -> bool {
        self.by_name.is_empty()
    }
}

impl Feed for Sources {
    fn name(&self) -> &str {
        "sources"
    }

    fn bind(&mut self, plant: PlantSignals<'_>) -> Result<Vec<usize>, SetupError> {
        self.bound.clear();
        let mut claimed = Vec::with_capacity(self.by_name.len());
        for (name, src) in &self.by_name {
            let j = index_of(plant.inputs, name, SignalKind::Input, "inputs")?;
            self.bound.push((j, src.clone()));
            claimed.push(j);
        }
        let mut bps: Vec<f64> = self
            .bound
            .iter()
            .flat_map(|(_, s)| s.breakpoints())
            .collect();
        bps.sort_by(f64::total_cmp);
        bps.dedup();
        self.breakpoints = bps;
        Ok(claimed)
    }

    #[inline]
    fn write_inputs(&self, t: f64, piece: f64, u: &mut [f64]) {
        for (j, s) in &self.bound {
            u[*j] = s.value(t, piece);
        }
    }

    fn breakpoints(&self) -> &[f64] {
        &self.breakpoints
    }
}
