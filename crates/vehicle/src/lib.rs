//! The Margolis-Shim (2001) four-wheel nonlinear vehicle model.
//!
//! * [`params`]: the vehicle parameter set ([`params::VehicleParams`]), read
//!   from TOML, with the paper's Table 1 as defaults.
//! * [`tyre`]: the horizontal tyre force laws (linear, Pacejka, Dugoff)
//!   behind the [`tyre::TyreModel`] trait.
//! * [`reference`](mod@reference): the hand-derived state equations x' = f(x, u) of
//!   `docs/vehicle-model.md`, written independently of the bond-graph
//!   engine, against which the assembled bond graph is checked.
//!
//! * [`fragments`] and [`assembly`]: the bond-graph fragments (body,
//!   suspension corner, wheel, electric brake, steering) and their assembly
//!   into one graph, which the engine compiles into the [`Vehicle`] model.
//!
//! Units are SI throughout; axes are ISO 8855 (x forward, y left, z up).

// The generated code in `native` names the laws by their paths from
// outside (`bondsim_vehicle::fragments::laws::...`), as the engine's
// generator writes them; this makes those paths valid inside the crate.
extern crate self as bondsim_vehicle;

pub mod assembly;
pub mod corner;
pub mod error;
pub mod fragments;
pub mod linear;
pub mod native;
pub mod params;
pub mod reference;
pub mod tyre;
mod vehicle;

pub use corner::Corner;
pub use error::VehicleError;
pub use fragments::FragmentOptions;
pub use vehicle::Vehicle;
