//! [`GraphBuilder`]: the [`BondGraph`] building API without a `Result` per
//! call. Each method returns its handle directly; the first problem is kept
//! and reported by [`GraphBuilder::compile`] (or [`GraphBuilder::finish`]),
//! naming the element, bond or signal at fault, so a model is written as a
//! list of parts and checked once.

use std::sync::Arc;

use crate::bond::PortRef;
use crate::causality::End;
use crate::error::{BuildError, ModelError};
use crate::graph::{BondGraph, Instance};
use crate::handles::{BondId, NodeId, SignalId};
use crate::law::{ResistorLaw, SignalFn, StorageLaw};
use crate::model::Model;

/// A [`BondGraph`] under construction whose checks are deferred: every
/// method returns a handle at once, the first error is remembered, and
/// [`compile`](Self::compile) reports it (later calls that depend on a
/// failed one are not reported again).
///
/// ```
/// use bondsim_engine::{GraphBuilder, ModelError, ResistorLaw, StorageLaw};
/// // A series RLC driven by a voltage input: no unwrap per part.
/// let mut b = GraphBuilder::new();
/// let u = b.input("voltage", "V");
/// let v = b.mse("V", u);
/// let j = b.one("loop");
/// let r = b.resistor("R", ResistorLaw::resistance(2.0));
/// let l = b.inertia("L", StorageLaw::inertance(0.5), "Wb");
/// let c = b.compliance("C", StorageLaw::compliance(0.02), "C");
/// b.bond(v, j);
/// for e in [r, l, c] {
///     b.bond(j, e);
/// }
/// let model = b.compile().unwrap();
/// assert_eq!(model.state_names(), ["L.p", "C.q"]);
///
/// // A mistake is reported once, at the end, naming the culprit.
/// let mut b = GraphBuilder::new();
/// let m = b.inertia("m", StorageLaw::inertance(-1.0), "");
/// let f = b.se("F", 1.0);
/// b.bond(f, m);
/// let err = b.compile().unwrap_err();
/// assert!(err.to_string().contains("element `m`"), "{err}");
/// ```
#[derive(Debug, Default)]
pub struct GraphBuilder {
    graph: BondGraph,
    error: Option<BuildError>,
}

/// A handle that no graph has: what a failed call returns.
fn dead_node() -> NodeId {
    NodeId::from_index(u32::MAX as usize)
}
fn dead_bond() -> BondId {
    BondId::from_index(u32::MAX as usize)
}
fn dead_signal() -> SignalId {
    SignalId::from_index(u32::MAX as usize)
}

macro_rules! deferred {
    ($(#[$doc:meta])* $name:ident ( $($arg:ident : $ty:ty),* ) -> $ret:ty, $dead:expr) => {
        $(#[$doc])*
        pub fn $name(&mut self, $($arg: $ty),*) -> $ret {
            let r = self.graph.$name($($arg),*);
            self.keep(r, $dead)
        }
    };
}

impl GraphBuilder {
    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }

    fn keep<T>(&mut self, r: Result<T, BuildError>, dead: T) -> T {
        match r {
            Ok(v) => v,
            Err(e) => {
                if self.error.is_none() {
                    self.error = Some(e);
                }
                dead
            }
        }
    }

    /// The first error so far, if any.
    pub fn error(&self) -> Option<&BuildError> {
        self.error.as_ref()
    }

    /// The graph, or the first error.
    pub fn finish(self) -> Result<BondGraph, BuildError> {
        match self.error {
            Some(e) => Err(e),
            None => Ok(self.graph),
        }
    }

    /// Compiles the graph ([`BondGraph::compile`]); the first building error
    /// comes first, as [`ModelError::Build`].
    pub fn compile(self) -> Result<Model, ModelError> {
        self.finish()?.compile()
    }

    /// The graph built so far (for queries such as
    /// [`BondGraph::bond_by_name`]).
    pub fn graph(&self) -> &BondGraph {
        &self.graph
    }

    deferred!(
        /// [`BondGraph::zero`].
        zero(name: &str) -> NodeId, dead_node());
    deferred!(
        /// [`BondGraph::one`].
        one(name: &str) -> NodeId, dead_node());
    deferred!(
        /// [`BondGraph::se`].
        se(name: &str, effort: f64) -> NodeId, dead_node());
    deferred!(
        /// [`BondGraph::mse`].
        mse(name: &str, signal: SignalId) -> NodeId, dead_node());
    deferred!(
        /// [`BondGraph::sf`].
        sf(name: &str, flow: f64) -> NodeId, dead_node());
    deferred!(
        /// [`BondGraph::msf`].
        msf(name: &str, signal: SignalId) -> NodeId, dead_node());
    deferred!(
        /// [`BondGraph::compliance`].
        compliance(name: &str, law: StorageLaw, state_unit: &str) -> NodeId, dead_node());
    deferred!(
        /// [`BondGraph::inertia`].
        inertia(name: &str, law: StorageLaw, state_unit: &str) -> NodeId, dead_node());
    deferred!(
        /// [`BondGraph::resistor`].
        resistor(name: &str, law: ResistorLaw) -> NodeId, dead_node());
    deferred!(
        /// [`BondGraph::modulated_resistor`].
        modulated_resistor(name: &str, law: ResistorLaw, modulation: &[SignalId]) -> NodeId, dead_node());
    deferred!(
        /// [`BondGraph::tf`].
        tf(name: &str, n: f64) -> NodeId, dead_node());
    deferred!(
        /// [`BondGraph::mtf`].
        mtf(name: &str, signal: SignalId) -> NodeId, dead_node());
    deferred!(
        /// [`BondGraph::gy`].
        gy(name: &str, r: f64) -> NodeId, dead_node());
    deferred!(
        /// [`BondGraph::mgy`].
        mgy(name: &str, signal: SignalId) -> NodeId, dead_node());
    deferred!(
        /// [`BondGraph::pin_causality`].
        pin_causality(bond: BondId, effort_from: End) -> (), ());
    deferred!(
        /// [`BondGraph::input`].
        input(name: &str, unit: &str) -> SignalId, dead_signal());
    deferred!(
        /// [`BondGraph::effort_detector`].
        effort_detector(name: &str, unit: &str, bond: BondId) -> SignalId, dead_signal());
    deferred!(
        /// [`BondGraph::flow_detector`].
        flow_detector(name: &str, unit: &str, bond: BondId) -> SignalId, dead_signal());
    deferred!(
        /// [`BondGraph::effort_of`].
        effort_of(name: &str, unit: &str, bond: BondId) -> SignalId, dead_signal());
    deferred!(
        /// [`BondGraph::flow_of`].
        flow_of(name: &str, unit: &str, bond: BondId) -> SignalId, dead_signal());
    deferred!(
        /// [`BondGraph::state_of`].
        state_of(name: &str, unit: &str, node: NodeId) -> SignalId, dead_signal());
    deferred!(
        /// [`BondGraph::aux_state`].
        aux_state(name: &str, unit: &str, derivative: SignalId) -> SignalId, dead_signal());
    deferred!(
        /// [`BondGraph::aux_state_deferred`].
        aux_state_deferred(name: &str, unit: &str) -> SignalId, dead_signal());
    deferred!(
        /// [`BondGraph::set_aux_derivative`].
        set_aux_derivative(aux: SignalId, derivative: SignalId) -> (), ());
    deferred!(
        /// [`BondGraph::function`].
        function(name: &str, unit: &str, args: &[SignalId], f: Arc<dyn SignalFn>) -> SignalId, dead_signal());
    deferred!(
        /// [`BondGraph::linear`].
        linear(name: &str, unit: &str, terms: &[(f64, SignalId)], constant: f64) -> SignalId, dead_signal());
    deferred!(
        /// [`BondGraph::product`].
        product(name: &str, unit: &str, a: SignalId, b: SignalId) -> SignalId, dead_signal());
    deferred!(
        /// [`BondGraph::gain`].
        gain(name: &str, unit: &str, k: f64, s: SignalId) -> SignalId, dead_signal());
    deferred!(
        /// [`BondGraph::constant`].
        constant(name: &str, unit: &str, value: f64) -> SignalId, dead_signal());
    deferred!(
        /// [`BondGraph::time`].
        time() -> SignalId, dead_signal());
    deferred!(
        /// [`BondGraph::mark_output`].
        mark_output(signal: SignalId) -> (), ());
    deferred!(
        /// [`BondGraph::signal_port`].
        signal_port(name: &str, unit: &str) -> SignalId, dead_signal());
    deferred!(
        /// [`BondGraph::bind_signal`].
        bind_signal(port: SignalId, to: SignalId) -> (), ());
    deferred!(
        /// [`BondGraph::expose_signal`].
        expose_signal(name: &str, signal: SignalId) -> (), ());

    /// [`BondGraph::bond`].
    pub fn bond(&mut self, from: impl Into<PortRef>, to: impl Into<PortRef>) -> BondId {
        let r = self.graph.bond(from, to);
        self.keep(r, dead_bond())
    }
    /// [`BondGraph::bond_named`].
    pub fn bond_named(
        &mut self,
        name: &str,
        from: impl Into<PortRef>,
        to: impl Into<PortRef>,
    ) -> BondId {
        let r = self.graph.bond_named(name, from, to);
        self.keep(r, dead_bond())
    }
    /// [`BondGraph::expose`].
    pub fn expose(&mut self, name: &str, port: impl Into<PortRef>) {
        let r = self.graph.expose(name, port);
        self.keep(r, ())
    }
    /// [`BondGraph::instantiate`]; `None` if it failed (the error is kept).
    pub fn instantiate(
        &mut self,
        name: &str,
        fragment: &BondGraph,
        bindings: &[(&str, SignalId)],
    ) -> Option<Instance> {
        let r = self.graph.instantiate(name, fragment, bindings).map(Some);
        self.keep(r, None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_error_is_kept_and_later_ones_are_not_reported() {
        let mut b = GraphBuilder::new();
        let f = b.se("F", 1.0);
        let bad = b.se("F", 2.0); // duplicate name: the first error
        b.bond(f, bad); // fails too (dead handle), not reported
        assert!(matches!(
            b.error(),
            Some(BuildError::DuplicateElement { name }) if name == "F"
        ));
        let err = b.compile().unwrap_err();
        assert!(
            err.to_string().contains("duplicate element name `F`"),
            "{err}"
        );
    }

    #[test]
    fn a_clean_build_compiles_like_the_graph_api() {
        let mut b = GraphBuilder::new();
        let u = b.input("force", "N");
        let push = b.mse("push", u);
        let v = b.one("v");
        let m = b.inertia("m", StorageLaw::inertance(2.0), "kg m/s");
        b.bond(push, v);
        let mb = b.bond(v, m);
        b.flow_detector("speed", "m/s", mb);
        let model = b.compile().unwrap();
        let mut ev = model.evaluator();
        let mut dx = [0.0];
        ev.derivatives(0.0, &[4.0], &[3.0], &mut dx);
        assert_eq!(dx, [3.0]);
        let mut y = [0.0];
        ev.outputs(0.0, &[4.0], &[3.0], &mut y);
        assert_eq!(y, [2.0]);
    }
}
