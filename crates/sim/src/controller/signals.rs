//! Named signal slots shared by the runner and the controllers.

use crate::error::{SetupError, list};

/// Handle of a measurement slot, resolved by name at set-up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct MeasId(usize);

/// Handle of a command slot, resolved (and claimed) by name at set-up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct CmdId(usize);

/// What the controllers see: one slot per plant output (after its sensor),
/// then `t` \[s\] (the tick time), then the signals the feeds offer
/// ([`crate::feed::Feed::signals`], true values).
///
/// Controllers look slots up once in [`super::Controller::bind`] and read
/// them by handle in the loop.
///
/// ```
/// use bondsim_sim::controller::Measurements;
/// let mut m = Measurements::new(vec!["speed".into(), "t".into()]);
/// let r = m.id("speed").unwrap();
/// m.set(r, 0.2);
/// assert_eq!(m.get(r), 0.2);
/// assert!(m.id("position").is_err());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Measurements {
    names: Vec<String>,
    values: Vec<f64>,
}

impl Measurements {
    /// Slots with the given names, all zero.
    pub fn new(names: Vec<String>) -> Self {
        let values = vec![0.0; names.len()];
        Self { names, values }
    }

    /// Handle of the slot called `name`.
    pub fn id(&self, name: &str) -> Result<MeasId, SetupError> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(MeasId)
            .ok_or_else(|| SetupError::MissingSignal {
                part: "controller".into(),
                name: name.into(),
                kind: "measurements",
                available: list(&self.names),
            })
    }

    /// Current value of a slot; NaN for a handle from another set.
    pub fn get(&self, id: MeasId) -> f64 {
        self.values.get(id.0).copied().unwrap_or(f64::NAN)
    }

    /// Writes a slot (the runner does this each tick).
    pub fn set(&mut self, id: MeasId, value: f64) {
        if let Some(v) = self.values.get_mut(id.0) {
            *v = value;
        }
    }

    /// Slot names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// All values, in the order of [`Measurements::names`].
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    pub(crate) fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }
}

/// What the controllers drive: one slot per plant input that no feed
/// drives.
/// Values persist between writes, which is the zero-order hold: a slot
/// keeps its value until its controller's next tick. Slots nobody writes
/// stay zero.
///
/// Each slot has at most one writer: [`Commands::claim`] fails if another
/// controller already claimed it.
///
/// ```
/// use bondsim_sim::controller::Commands;
/// let mut c = Commands::new(vec!["voltage".into()]);
/// c.set_claimant("speed PI");
/// let i = c.claim("voltage").unwrap();
/// c.set(i, 3.0);
/// assert_eq!(c.get(i), 3.0);
/// c.set_claimant("other");
/// assert!(c.claim("voltage").is_err());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Commands {
    names: Vec<String>,
    values: Vec<f64>,
    owners: Vec<Option<String>>,
    claimant: String,
}

impl Commands {
    /// Slots with the given names, all zero and unclaimed.
    pub fn new(names: Vec<String>) -> Self {
        let n = names.len();
        Self {
            names,
            values: vec![0.0; n],
            owners: vec![None; n],
            claimant: "<unnamed>".into(),
        }
    }

    /// Names the controller whose claims follow (the runner calls this
    /// before each controller's `bind`).
    pub fn set_claimant(&mut self, name: &str) {
        self.claimant = name.to_string();
    }

    /// Claims the slot called `name` for the current claimant and returns
    /// its handle.
    pub fn claim(&mut self, name: &str) -> Result<CmdId, SetupError> {
        let i =
            self.names
                .iter()
                .position(|n| n == name)
                .ok_or_else(|| SetupError::MissingSignal {
                    part: "controller".into(),
                    name: name.into(),
                    kind: "commands",
                    available: list(&self.names),
                })?;
        match &self.owners[i] {
            Some(first) if *first != self.claimant => Err(SetupError::CommandConflict {
                name: name.into(),
                first: first.clone(),
                second: self.claimant.clone(),
            }),
            _ => {
                self.owners[i] = Some(self.claimant.clone());
                Ok(CmdId(i))
            }
        }
    }

    /// Writes a slot; ignored for a handle from another set.
    pub fn set(&mut self, id: CmdId, value: f64) {
        if let Some(v) = self.values.get_mut(id.0) {
            *v = value;
        }
    }

    /// Current value of a slot; NaN for a handle from another set.
    pub fn get(&self, id: CmdId) -> f64 {
        self.values.get(id.0).copied().unwrap_or(f64::NAN)
    }

    /// Slot names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// All values, in the order of [`Commands::names`].
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Sets every value to zero (start of a run); claims are kept.
    pub(crate) fn zero(&mut self) {
        self.values.fill(0.0);
    }

    /// Whether a controller claimed slot `i`: a [`CmdId`] comes only from
    /// [`Commands::claim`], so no other slot ever leaves zero.
    pub(crate) fn is_claimed(&self, i: usize) -> bool {
        self.owners.get(i).is_some_and(|o| o.is_some())
    }
}
