//! Choosing the tyre model named in the parameters.

use super::{DugoffTyre, LinearTyre, PacejkaTyre, TyreForces, TyreInput, TyreModel};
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
}

impl TyreModel for AnyTyre {
    #[inline]
    fn forces(&self, input: &TyreInput) -> TyreForces {
        match self {
            AnyTyre::Linear(tyre) => tyre.forces(input),
            AnyTyre::Pacejka(tyre) => tyre.forces(input),
            AnyTyre::Dugoff(tyre) => tyre.forces(input),
        }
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
