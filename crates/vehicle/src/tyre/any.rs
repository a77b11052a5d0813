//! Choosing the tyre model named in the parameters.

use super::{DugoffTyre, LinearTyre, PacejkaTyre, SlipGains, TyreForces, TyreInput, TyreModel};
use crate::params::{TyreModelKind, VehicleParams};

/// One of the three tyre models, dispatched statically with a `match`: the
/// type to store in a vehicle model whose derivative is evaluated millions
/// of times.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AnyTyre {
    /// The paper's linear law, capped or not ([`LinearTyre`]).
    Linear(LinearTyre),
    /// The Magic Formula ([`PacejkaTyre`]).
    Pacejka(PacejkaTyre),
    /// Dugoff's law ([`DugoffTyre`]).
    Dugoff(DugoffTyre),
}

impl AnyTyre {
    /// The model selected by `params.tyre.model`, built from `params`.
    pub fn from_params(params: &VehicleParams) -> Self {
        match params.tyre.model {
            TyreModelKind::Linear => AnyTyre::Linear(LinearTyre::new(params)),
            TyreModelKind::LinearUncapped => AnyTyre::Linear(LinearTyre::uncapped(params)),
            TyreModelKind::Pacejka => AnyTyre::Pacejka(PacejkaTyre::new(params)),
            TyreModelKind::Dugoff => AnyTyre::Dugoff(DugoffTyre::new(params)),
        }
    }

    /// The model's [`SlipGains`] at nominal load `nominal_load` (N).
    #[inline]
    pub fn gains(&self, nominal_load: f64) -> SlipGains {
        match self {
            AnyTyre::Linear(tyre) => tyre.gains(nominal_load),
            AnyTyre::Pacejka(tyre) => tyre.gains(nominal_load),
            AnyTyre::Dugoff(tyre) => tyre.gains(nominal_load),
        }
    }

    /// The force with precomputed slip gains (`self.gains(N0)` for this
    /// tyre's nominal load N0); `input.nominal_load` is not read. Bit for
    /// bit [`TyreModel::forces`] when `gains` is
    /// `self.gains(input.nominal_load)`.
    #[inline]
    pub fn forces_with(&self, input: &TyreInput, gains: SlipGains) -> TyreForces {
        match self {
            AnyTyre::Linear(tyre) => tyre.forces_with(input, gains),
            AnyTyre::Pacejka(tyre) => tyre.forces_with(input, gains),
            AnyTyre::Dugoff(tyre) => tyre.forces_with(input, gains),
        }
    }
}

impl TyreModel for AnyTyre {
    #[inline]
    fn forces(&self, input: &TyreInput) -> TyreForces {
        self.forces_with(input, self.gains(input.nominal_load))
    }

    fn name(&self) -> &'static str {
        match self {
            AnyTyre::Linear(tyre) => tyre.name(),
            AnyTyre::Pacejka(tyre) => tyre.name(),
            AnyTyre::Dugoff(tyre) => tyre.name(),
        }
    }
}

/// The tyre model selected by `params.tyre.model`, as a boxed trait object.
pub fn tyre_model_from_params(params: &VehicleParams) -> Box<dyn TyreModel> {
    match params.tyre.model {
        TyreModelKind::Linear => Box::new(LinearTyre::new(params)),
        TyreModelKind::LinearUncapped => Box::new(LinearTyre::uncapped(params)),
        TyreModelKind::Pacejka => Box::new(PacejkaTyre::new(params)),
        TyreModelKind::Dugoff => Box::new(DugoffTyre::new(params)),
    }
}
