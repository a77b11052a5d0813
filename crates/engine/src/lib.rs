//! # bondsim-engine
//!
//! A general bond-graph engine. Build a graph from elements (Se, Sf, MSe,
//! MSf, C, I, R, MR, TF, MTF, GY, MGY, 0- and 1-junctions) and effort/flow
//! detectors, compose it hierarchically from fragments with named ports,
//! and compile it: causality is assigned automatically (sequential
//! causality assignment with preferred integral causality), linear
//! algebraic loops (resistor networks no storage element decouples) are
//! solved at compile time, problems are reported as typed errors naming
//! the culprit elements, and the explicit
//! state equations x' = f(t, x, u) are derived and compiled into an
//! allocation-free evaluator.
//!
//! The engine knows nothing about vehicles.
//!
//! ## Conventions
//!
//! * A bond's power is positive from its `from` node to its `to` node.
//! * States are the momenta p of I elements (`<name>.p`) and displacements q
//!   of C elements (`<name>.q`); named auxiliary integrators follow them.
//! * Element laws are written for power flowing *into* the element; the
//!   engine takes care of bonds drawn the other way.
//! * TF: f2 = n f1, e1 = n e2 (power in at port 1, out at port 2).
//!   GY: e1 = r f2, e2 = r f1.
//!
//! ```
//! use bondsim_engine::{BondGraph, StorageLaw, ResistorLaw};
//! // Series RLC driven by a voltage source.
//! let mut g = BondGraph::new();
//! let v = g.se("V", 1.0).unwrap();
//! let j = g.one("loop").unwrap();
//! let r = g.resistor("R", ResistorLaw::Linear(2.0)).unwrap();
//! let l = g.inertia("L", StorageLaw::Linear(1.0 / 0.5), "Wb").unwrap();
//! let c = g.compliance("C", StorageLaw::Linear(1.0 / 0.1), "C").unwrap();
//! g.bond(v, j).unwrap();
//! for e in [r, l, c] { g.bond(j, e).unwrap(); }
//! let model = g.compile().unwrap();
//! assert_eq!(model.state_names(), ["L.p", "C.q"]);
//! ```

mod algebraic_loop;
mod bond;
mod builder;
pub mod builtin;
mod causality;
mod dot;
mod element;
mod equations;
mod error;
pub mod format;
mod graph;
mod handles;
mod jacobian;
mod latex;
mod law;
mod linear_model;
mod model;
mod native;
mod print;
mod program;
mod signal;
pub mod source;
pub mod suggest;

pub use algebraic_loop::{MAX_LOOP_CONDITION, MAX_LOOP_UNKNOWNS, SolvedLoop};
pub use bond::{Bond, PortRef};
pub use builder::GraphBuilder;
pub use causality::{Causality, End, Reason, ResistorChoice};
pub use element::{Element, ElementKind, Modulus};
pub use equations::{StateInfo, StateKind};
pub use error::{BuildError, ModelError};
pub use format::{FormatError, FormatErrorKind, ModelFile};
pub use graph::{BondGraph, Instance};
pub use handles::{BondId, NodeId, SignalId};
pub use law::{
    ClosureFn, ClosureResistor, RFieldFn, ResistorFn, ResistorForm, ResistorLaw, SignalFn, SinCos,
    StorageFn, StorageLaw, VectorFn,
};
pub use linear_model::{LinearModel, LinearizeError, Mode, unwrap_degrees};
pub use model::{Evaluator, Model, PowerBalance, SignalInfo};
pub use native::{Constants, Laws, NativeCode, NativeFn, PrepareFn, typed_law};
pub use signal::{Signal, SignalKind};
