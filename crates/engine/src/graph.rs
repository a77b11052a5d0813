//! The bond graph: arenas of elements, bonds and signals, the building API,
//! and hierarchical fragments with named ports.

use rustc_hash::FxHashMap as HashMap;
use std::sync::Arc;

use crate::bond::{Bond, PortRef};
use crate::causality::End;
use crate::element::{Element, ElementKind, Modulus};
use crate::error::BuildError;
use crate::handles::{BondId, NodeId, SignalId};
use crate::law::{ResistorLaw, SignalFn, StorageLaw};
use crate::signal::{Signal, SignalKind};

/// A bond graph under construction. It is also a *fragment*: a graph with
/// named power ports ([`expose`](Self::expose)) and signal ports
/// ([`signal_port`](Self::signal_port), [`expose_signal`](Self::expose_signal))
/// that can be instantiated inside another graph with
/// [`instantiate`](Self::instantiate). Instantiation prefixes every name with
/// the instance name, so path names such as `corner_fl.spring` survive into
/// the equations, the state vector and error messages.
///
/// ```
/// use bondsim_engine::{BondGraph, StorageLaw, ResistorLaw};
/// // A mass-spring-damper driven by a force.
/// let mut g = BondGraph::new();
/// let force = g.input("force", "N").unwrap();
/// let j = g.one("v").unwrap();
/// let f = g.mse("force_source", force).unwrap();
/// let m = g.inertia("mass", StorageLaw::Linear(1.0 / 2.0), "kg m/s").unwrap();
/// let k = g.compliance("spring", StorageLaw::Linear(50.0), "m").unwrap();
/// let b = g.resistor("damper", ResistorLaw::Linear(3.0)).unwrap();
/// g.bond(f, j).unwrap();
/// for e in [m, k, b] { g.bond(j, e).unwrap(); }
/// let model = g.compile().unwrap();
/// assert_eq!(model.energy_state_count(), 2);
/// let mut ev = model.evaluator();
/// let mut dx = [0.0; 2];
/// ev.derivatives(0.0, &[0.0, 0.0], &[10.0], &mut dx);
/// assert_eq!(dx, [10.0, 0.0]); // p' = F, q' = v = 0
/// ```
#[derive(Clone, Debug)]
pub struct BondGraph {
    /// This graph's identity, carried by the handles it issues.
    id: u32,
    pub(crate) nodes: Vec<Element>,
    pub(crate) bonds: Vec<Bond>,
    pub(crate) signals: Vec<Signal>,
    pub(crate) ports: Vec<(String, PortRef)>,
    pub(crate) signal_ports: Vec<(String, SignalId)>,
    pub(crate) pins: Vec<(BondId, End)>,
    node_names: HashMap<String, NodeId>,
    signal_names: HashMap<String, SignalId>,
    /// The first bond of each name (names need not be unique).
    bond_names: HashMap<String, BondId>,
    /// The bonds at each node, in insertion order (kept with `bonds`).
    adjacency: Vec<Vec<BondId>>,
    /// Auxiliary states made with `aux_state_deferred` whose derivative is
    /// not bound yet (an error at compile time).
    pub(crate) deferred_aux: Vec<SignalId>,
}

/// The names and handles of one instantiated fragment inside its parent.
#[derive(Clone, Debug)]
pub struct Instance {
    /// The instance name (the prefix of every name inside it).
    pub name: String,
    ports: HashMap<String, PortRef>,
    signals: HashMap<String, SignalId>,
    nodes: HashMap<String, NodeId>,
}

impl Instance {
    pub(crate) fn from_parts(
        name: &str,
        ports: Vec<(String, PortRef)>,
        signals: Vec<(String, SignalId)>,
    ) -> Instance {
        Instance {
            name: name.to_string(),
            ports: ports.into_iter().collect(),
            signals: signals.into_iter().collect(),
            nodes: HashMap::default(),
        }
    }

    /// The parent-graph port of the fragment's power port `name`.
    pub fn port(&self, name: &str) -> Result<PortRef, BuildError> {
        self.ports
            .get(name)
            .copied()
            .ok_or_else(|| BuildError::UnknownPort {
                instance: self.name.clone(),
                port: name.to_string(),
            })
    }
    /// The parent-graph signal of the fragment's exposed signal or signal
    /// port `name`.
    pub fn signal(&self, name: &str) -> Result<SignalId, BuildError> {
        self.signals
            .get(name)
            .copied()
            .ok_or_else(|| BuildError::UnknownPort {
                instance: self.name.clone(),
                port: name.to_string(),
            })
    }
    /// The parent-graph node of the fragment's element `local_name` (its
    /// name inside the fragment, without the instance prefix).
    pub fn node(&self, local_name: &str) -> Result<NodeId, BuildError> {
        self.nodes
            .get(local_name)
            .copied()
            .ok_or_else(|| BuildError::UnknownElement {
                name: format!("{}.{local_name}", self.name),
            })
    }
}

fn check_finite(element: &str, what: &str, v: f64, positive: bool) -> Result<(), BuildError> {
    if !v.is_finite() || (positive && v <= 0.0) {
        return Err(BuildError::BadParameter {
            element: element.to_string(),
            parameter: what.to_string(),
            value: v,
            expected: if positive {
                "a finite number > 0"
            } else {
                "a finite number"
            },
        });
    }
    Ok(())
}

impl Default for BondGraph {
    fn default() -> Self {
        Self::new()
    }
}

impl BondGraph {
    /// An empty graph, with an identity of its own: handles it issues are
    /// refused by any other graph ([`BuildError::ForeignHandle`]).
    pub fn new() -> Self {
        BondGraph {
            id: crate::handles::next_graph_id(),
            nodes: Vec::new(),
            bonds: Vec::new(),
            signals: Vec::new(),
            ports: Vec::new(),
            signal_ports: Vec::new(),
            pins: Vec::new(),
            node_names: HashMap::default(),
            signal_names: HashMap::default(),
            bond_names: HashMap::default(),
            adjacency: Vec::new(),
            deferred_aux: Vec::new(),
        }
    }

    /// Reserves room for `nodes` more elements and `bonds` more bonds.
    pub(crate) fn reserve(&mut self, nodes: usize, bonds: usize) {
        self.nodes.reserve(nodes);
        self.adjacency.reserve(nodes);
        self.node_names.reserve(nodes);
        self.bonds.reserve(bonds);
        self.bond_names.reserve(bonds);
    }

    fn foreign(&self, handle: String) -> BuildError {
        BuildError::ForeignHandle { handle }
    }

    // ----- elements -------------------------------------------------------

    /// Adds an element or junction. Names must be unique and non-empty, and
    /// linear parameters finite (and > 0 for storage and resistor laws).
    pub fn add(&mut self, name: &str, kind: ElementKind) -> Result<NodeId, BuildError> {
        self.add_with_unit(name, kind, "")
    }

    /// Adds an element whose state (for C and I) has the given unit.
    pub fn add_with_unit(
        &mut self,
        name: &str,
        kind: ElementKind,
        state_unit: &str,
    ) -> Result<NodeId, BuildError> {
        if name.trim().is_empty() {
            return Err(BuildError::EmptyName);
        }
        if self.node_names.contains_key(name) {
            return Err(BuildError::DuplicateElement {
                name: name.to_string(),
            });
        }
        match &kind {
            ElementKind::Se(Modulus::Const(v)) | ElementKind::Sf(Modulus::Const(v)) => {
                check_finite(name, "value", *v, false)?
            }
            ElementKind::Tf(Modulus::Const(v)) => {
                check_finite(name, "modulus", *v, false)?;
                if *v == 0.0 {
                    return Err(BuildError::BadParameter {
                        element: name.to_string(),
                        parameter: "modulus".into(),
                        value: *v,
                        expected: "a finite, non-zero number",
                    });
                }
            }
            ElementKind::Gy(Modulus::Const(v)) => {
                check_finite(name, "modulus", *v, false)?;
                if *v == 0.0 {
                    return Err(BuildError::BadParameter {
                        element: name.to_string(),
                        parameter: "modulus".into(),
                        value: *v,
                        expected: "a finite, non-zero number",
                    });
                }
            }
            ElementKind::C(StorageLaw::Linear(k)) | ElementKind::I(StorageLaw::Linear(k)) => {
                check_finite(name, "parameter", *k, true)?
            }
            ElementKind::R {
                law: ResistorLaw::Linear(r),
                ..
            } => check_finite(name, "resistance", *r, true)?,
            _ => {}
        }
        for s in kind.signals() {
            if !s.belongs_to(self.id) {
                return Err(self.foreign(format!("{s:?}")));
            }
            if s.index() >= self.signals.len() {
                return Err(BuildError::UnknownSignal {
                    name: format!("{s:?}"),
                });
            }
        }
        let id = NodeId::from_index(self.nodes.len());
        self.nodes.push(Element {
            name: name.to_string(),
            kind,
            state_unit: state_unit.to_string(),
        });
        self.adjacency.push(Vec::new());
        self.node_names.insert(name.to_string(), id);
        Ok(id.of_graph(self.id))
    }

    /// A 0-junction (common effort).
    pub fn zero(&mut self, name: &str) -> Result<NodeId, BuildError> {
        self.add(name, ElementKind::Zero)
    }
    /// A 1-junction (common flow).
    pub fn one(&mut self, name: &str) -> Result<NodeId, BuildError> {
        self.add(name, ElementKind::One)
    }
    /// A constant effort source Se.
    pub fn se(&mut self, name: &str, effort: f64) -> Result<NodeId, BuildError> {
        self.add(name, ElementKind::Se(Modulus::Const(effort)))
    }
    /// A modulated effort source MSe, its effort the value of `signal`.
    pub fn mse(&mut self, name: &str, signal: SignalId) -> Result<NodeId, BuildError> {
        self.add(name, ElementKind::Se(Modulus::Signal(signal)))
    }
    /// A constant flow source Sf.
    pub fn sf(&mut self, name: &str, flow: f64) -> Result<NodeId, BuildError> {
        self.add(name, ElementKind::Sf(Modulus::Const(flow)))
    }
    /// A modulated flow source MSf, its flow the value of `signal`.
    pub fn msf(&mut self, name: &str, signal: SignalId) -> Result<NodeId, BuildError> {
        self.add(name, ElementKind::Sf(Modulus::Signal(signal)))
    }
    /// A C element; `state_unit` is the unit of its displacement q.
    pub fn compliance(
        &mut self,
        name: &str,
        law: StorageLaw,
        state_unit: &str,
    ) -> Result<NodeId, BuildError> {
        self.add_with_unit(name, ElementKind::C(law), state_unit)
    }
    /// An I element; `state_unit` is the unit of its momentum p.
    pub fn inertia(
        &mut self,
        name: &str,
        law: StorageLaw,
        state_unit: &str,
    ) -> Result<NodeId, BuildError> {
        self.add_with_unit(name, ElementKind::I(law), state_unit)
    }
    /// An R element.
    pub fn resistor(&mut self, name: &str, law: ResistorLaw) -> Result<NodeId, BuildError> {
        self.add(
            name,
            ElementKind::R {
                law,
                modulation: Vec::new(),
            },
        )
    }
    /// A modulated R element (MR): the law receives the values of
    /// `modulation`, in order.
    pub fn modulated_resistor(
        &mut self,
        name: &str,
        law: ResistorLaw,
        modulation: &[SignalId],
    ) -> Result<NodeId, BuildError> {
        self.add(
            name,
            ElementKind::R {
                law,
                modulation: modulation.to_vec(),
            },
        )
    }
    /// A multiport resistive field (R field) with ports 1..=`law.ports()`,
    /// modulated by `modulation`.
    pub fn r_field(
        &mut self,
        name: &str,
        law: std::sync::Arc<dyn crate::law::RFieldFn>,
        modulation: &[SignalId],
    ) -> Result<NodeId, BuildError> {
        self.add(
            name,
            ElementKind::RField {
                law,
                modulation: modulation.to_vec(),
            },
        )
    }

    /// A transformer TF with constant modulus n (f2 = n f1, e1 = n e2).
    pub fn tf(&mut self, name: &str, n: f64) -> Result<NodeId, BuildError> {
        self.add(name, ElementKind::Tf(Modulus::Const(n)))
    }
    /// A modulated transformer MTF whose modulus is the value of `signal`.
    pub fn mtf(&mut self, name: &str, signal: SignalId) -> Result<NodeId, BuildError> {
        self.add(name, ElementKind::Tf(Modulus::Signal(signal)))
    }
    /// A gyrator GY with constant modulus r (e1 = r f2, e2 = r f1).
    pub fn gy(&mut self, name: &str, r: f64) -> Result<NodeId, BuildError> {
        self.add(name, ElementKind::Gy(Modulus::Const(r)))
    }
    /// A modulated gyrator MGY whose modulus is the value of `signal`.
    pub fn mgy(&mut self, name: &str, signal: SignalId) -> Result<NodeId, BuildError> {
        self.add(name, ElementKind::Gy(Modulus::Signal(signal)))
    }

    /// Replaces the modulating signals of an R element (for laws that are
    /// modulated by variables of bonds created after the element).
    pub fn set_modulation(
        &mut self,
        node: NodeId,
        modulation: &[SignalId],
    ) -> Result<(), BuildError> {
        for s in modulation {
            self.check_signal(*s)?;
        }
        self.check_port_node(node)?;
        let el = self
            .nodes
            .get_mut(node.index())
            .ok_or_else(|| BuildError::UnknownElement {
                name: format!("{node:?}"),
            })?;
        match &mut el.kind {
            ElementKind::R { modulation: m, .. } | ElementKind::RField { modulation: m, .. } => {
                *m = modulation.to_vec();
                Ok(())
            }
            _ => Err(BuildError::NotResistor {
                element: el.name.clone(),
            }),
        }
    }

    // ----- bonds ----------------------------------------------------------

    /// Adds a bond with power positive from `from` to `to`. A two-port end
    /// must name its port (`tf.port(1)`); a one-port element takes one bond;
    /// a junction takes any number.
    pub fn bond(
        &mut self,
        from: impl Into<PortRef>,
        to: impl Into<PortRef>,
    ) -> Result<BondId, BuildError> {
        let (from, to) = (from.into(), to.into());
        let name = self.default_bond_name(from, to, "");
        self.bond_named(&name, from, to)
    }

    /// Adds a named bond (the name appears in equations and diagnostics).
    pub fn bond_named(
        &mut self,
        name: &str,
        from: impl Into<PortRef>,
        to: impl Into<PortRef>,
    ) -> Result<BondId, BuildError> {
        self.bond_named_owned(name.to_string(), from, to)
    }

    /// [`bond_named`](Self::bond_named) taking the name it keeps.
    pub(crate) fn bond_named_owned(
        &mut self,
        name: String,
        from: impl Into<PortRef>,
        to: impl Into<PortRef>,
    ) -> Result<BondId, BuildError> {
        let (from, to) = (from.into(), to.into());
        for p in [from, to] {
            self.check_port(p)?;
        }
        if from.node == to.node {
            return Err(BuildError::SelfBond {
                element: self.nodes[from.node.index()].name.clone(),
            });
        }
        let id = BondId::from_index(self.bonds.len());
        self.push_bond(Bond {
            name,
            from: from.node,
            from_port: from.port,
            to: to.node,
            to_port: to.port,
        });
        Ok(id.of_graph(self.id))
    }

    /// Appends a bond, keeping the name index and the adjacency current.
    fn push_bond(&mut self, bond: Bond) {
        let id = BondId::from_index(self.bonds.len());
        self.bond_names.entry(bond.name.clone()).or_insert(id);
        self.adjacency[bond.from.index()].push(id);
        self.adjacency[bond.to.index()].push(id);
        self.bonds.push(bond);
    }

    fn check_port(&self, p: PortRef) -> Result<(), BuildError> {
        if !p.node.belongs_to(self.id) {
            return Err(self.foreign(format!("{:?}", p.node)));
        }
        let el = self
            .nodes
            .get(p.node.index())
            .ok_or_else(|| BuildError::UnknownElement {
                name: format!("{:?}", p.node),
            })?;
        match el.kind.port_count() {
            None => Ok(()),
            Some(1) => {
                if self.bonds_at(p.node).count() >= 1 {
                    return Err(BuildError::PortUsedTwice {
                        element: el.name.clone(),
                        port: 1,
                    });
                }
                Ok(())
            }
            Some(n) => {
                let port = p.port.ok_or_else(|| BuildError::PortNotNamed {
                    element: el.name.clone(),
                })?;
                if port == 0 || port as usize > n {
                    return Err(BuildError::NoSuchPort {
                        element: el.name.clone(),
                        port,
                    });
                }
                let used = self.bonds_at(p.node).any(|(_, b)| {
                    (b.from == p.node && b.from_port == Some(port))
                        || (b.to == p.node && b.to_port == Some(port))
                });
                if used {
                    return Err(BuildError::PortUsedTwice {
                        element: el.name.clone(),
                        port,
                    });
                }
                Ok(())
            }
        }
    }

    /// The name a bond gets when none is given: the element's name for a
    /// bond between a junction and an element, `a-b` otherwise; `strip` is
    /// a path prefix left out of the element names (the caller adds it
    /// once in front).
    pub(crate) fn default_bond_name(&self, from: PortRef, to: PortRef, strip: &str) -> String {
        let label = |p: PortRef| {
            let el = &self.nodes[p.node.index()];
            let name = el.name.strip_prefix(strip).unwrap_or(&el.name);
            match p.port {
                Some(k) => format!("{name}.{k}"),
                None => name.to_string(),
            }
        };
        let fj = self
            .nodes
            .get(from.node.index())
            .is_some_and(|e| e.kind.is_junction());
        let tj = self
            .nodes
            .get(to.node.index())
            .is_some_and(|e| e.kind.is_junction());
        if from.node.index() >= self.nodes.len() || to.node.index() >= self.nodes.len() {
            return String::new();
        }
        match (fj, tj) {
            (true, false) => label(to),
            (false, true) => label(from),
            _ => format!("{}-{}", label(from), label(to)),
        }
    }

    /// The bonds at the node of index `node`, in insertion order.
    pub(crate) fn adjacent(&self, node: usize) -> &[BondId] {
        &self.adjacency[node]
    }

    /// The bonds at `node`, in insertion order (from the adjacency lists:
    /// O(degree), not a scan of all bonds).
    pub(crate) fn bonds_at(&self, node: NodeId) -> impl Iterator<Item = (BondId, &Bond)> {
        self.adjacency
            .get(node.index())
            .map(Vec::as_slice)
            .unwrap_or(&[])
            .iter()
            .map(|b| (*b, &self.bonds[b.index()]))
    }

    /// Pins the causality of a bond by hand: `effort_from` is the end whose
    /// node imposes the effort. A pin that conflicts with the rest of the
    /// graph is reported as a causal conflict.
    pub fn pin_causality(&mut self, bond: BondId, effort_from: End) -> Result<(), BuildError> {
        self.check_bond(bond)?;
        if bond.index() >= self.bonds.len() {
            return Err(BuildError::UnknownBond {
                name: format!("{bond:?}"),
            });
        }
        self.pins.retain(|(b, _)| *b != bond);
        self.pins.push((bond, effort_from));
        Ok(())
    }

    // ----- signals --------------------------------------------------------

    fn add_signal(
        &mut self,
        name: &str,
        unit: &str,
        kind: SignalKind,
    ) -> Result<SignalId, BuildError> {
        if name.trim().is_empty() {
            return Err(BuildError::EmptyName);
        }
        if self.signal_names.contains_key(name) {
            return Err(BuildError::DuplicateSignal {
                name: name.to_string(),
            });
        }
        let id = SignalId::from_index(self.signals.len());
        self.signals.push(Signal {
            name: name.to_string(),
            unit: unit.to_string(),
            kind,
            is_output: false,
        });
        self.signal_names.insert(name.to_string(), id);
        Ok(id.of_graph(self.id))
    }

    fn check_signal(&self, s: SignalId) -> Result<(), BuildError> {
        if !s.belongs_to(self.id) {
            return Err(self.foreign(format!("{s:?}")));
        }
        if s.index() >= self.signals.len() {
            return Err(BuildError::UnknownSignal {
                name: format!("{s:?}"),
            });
        }
        Ok(())
    }

    /// A model input u_j (the caller supplies its value).
    pub fn input(&mut self, name: &str, unit: &str) -> Result<SignalId, BuildError> {
        self.add_signal(name, unit, SignalKind::Input)
    }

    /// An effort detector (De) on `bond`, marked as an output.
    pub fn effort_detector(
        &mut self,
        name: &str,
        unit: &str,
        bond: BondId,
    ) -> Result<SignalId, BuildError> {
        self.check_bond(bond)?;
        let s = self.add_signal(name, unit, SignalKind::Effort(bond))?;
        self.signals[s.index()].is_output = true;
        Ok(s)
    }

    /// A flow detector (Df) on `bond`, marked as an output.
    pub fn flow_detector(
        &mut self,
        name: &str,
        unit: &str,
        bond: BondId,
    ) -> Result<SignalId, BuildError> {
        self.check_bond(bond)?;
        let s = self.add_signal(name, unit, SignalKind::Flow(bond))?;
        self.signals[s.index()].is_output = true;
        Ok(s)
    }

    /// An internal effort signal on `bond` (not an output).
    pub fn effort_of(
        &mut self,
        name: &str,
        unit: &str,
        bond: BondId,
    ) -> Result<SignalId, BuildError> {
        self.check_bond(bond)?;
        self.add_signal(name, unit, SignalKind::Effort(bond))
    }

    /// An internal flow signal on `bond` (not an output).
    pub fn flow_of(
        &mut self,
        name: &str,
        unit: &str,
        bond: BondId,
    ) -> Result<SignalId, BuildError> {
        self.check_bond(bond)?;
        self.add_signal(name, unit, SignalKind::Flow(bond))
    }

    fn check_bond(&self, bond: BondId) -> Result<(), BuildError> {
        if !bond.belongs_to(self.id) {
            return Err(self.foreign(format!("{bond:?}")));
        }
        if bond.index() >= self.bonds.len() {
            return Err(BuildError::UnknownBond {
                name: format!("{bond:?}"),
            });
        }
        Ok(())
    }

    /// The state (p or q) of storage element `node` as a signal.
    pub fn state_of(
        &mut self,
        name: &str,
        unit: &str,
        node: NodeId,
    ) -> Result<SignalId, BuildError> {
        self.check_port_node(node)?;
        let el = self
            .nodes
            .get(node.index())
            .ok_or_else(|| BuildError::UnknownElement {
                name: format!("{node:?}"),
            })?;
        if !el.kind.is_storage() {
            return Err(BuildError::NotStorage {
                element: el.name.clone(),
            });
        }
        self.add_signal(name, unit, SignalKind::State(node))
    }

    /// A named auxiliary integrator: a state, holding no energy, whose
    /// derivative is the value of `derivative`. Returns the state's signal.
    pub fn aux_state(
        &mut self,
        name: &str,
        unit: &str,
        derivative: SignalId,
    ) -> Result<SignalId, BuildError> {
        self.check_signal(derivative)?;
        self.add_signal(name, unit, SignalKind::Aux { derivative })
    }

    /// An auxiliary integrator whose derivative is bound later with
    /// [`set_aux_derivative`](Self::set_aux_derivative) (for integrators whose
    /// derivative depends on their own value, such as a heading angle).
    ///
    /// Compiling a graph with a deferred state left unbound is an error
    /// ([`ModelError::UnboundAux`](crate::ModelError::UnboundAux)).
    pub fn aux_state_deferred(&mut self, name: &str, unit: &str) -> Result<SignalId, BuildError> {
        let id = SignalId::from_index(self.signals.len());
        let s = self.add_signal(name, unit, SignalKind::Aux { derivative: id })?;
        self.deferred_aux.push(s);
        Ok(s)
    }

    /// Sets the derivative of an auxiliary state made with
    /// [`aux_state_deferred`](Self::aux_state_deferred).
    pub fn set_aux_derivative(
        &mut self,
        aux: SignalId,
        derivative: SignalId,
    ) -> Result<(), BuildError> {
        self.check_signal(aux)?;
        self.check_signal(derivative)?;
        match &mut self.signals[aux.index()].kind {
            SignalKind::Aux { derivative: d } => {
                *d = derivative;
                self.deferred_aux.retain(|a| *a != aux);
                Ok(())
            }
            _ => Err(BuildError::NotAux {
                name: self.signals[aux.index()].name.clone(),
            }),
        }
    }

    /// A function of other signals.
    pub fn function(
        &mut self,
        name: &str,
        unit: &str,
        args: &[SignalId],
        f: Arc<dyn SignalFn>,
    ) -> Result<SignalId, BuildError> {
        for a in args {
            self.check_signal(*a)?;
        }
        self.add_signal(
            name,
            unit,
            SignalKind::Function {
                args: args.to_vec(),
                f,
            },
        )
    }

    /// A linear combination of signals, `constant + sum(k * s)`.
    pub fn linear(
        &mut self,
        name: &str,
        unit: &str,
        terms: &[(f64, SignalId)],
        constant: f64,
    ) -> Result<SignalId, BuildError> {
        for (k, s) in terms {
            self.check_signal(*s)?;
            check_finite(name, "coefficient", *k, false)?;
        }
        check_finite(name, "constant", constant, false)?;
        self.add_signal(
            name,
            unit,
            SignalKind::Linear {
                terms: terms.to_vec(),
                constant,
            },
        )
    }

    /// A function with several outputs, one signal per output, named and
    /// united by `outputs` (as many as `f.outputs()`).
    pub fn vector_function(
        &mut self,
        outputs: &[(&str, &str)],
        args: &[SignalId],
        f: Arc<dyn crate::law::VectorFn>,
    ) -> Result<Vec<SignalId>, BuildError> {
        for a in args {
            self.check_signal(*a)?;
        }
        if outputs.len() != f.outputs() {
            return Err(BuildError::BadParameter {
                element: outputs.first().map(|o| o.0.to_string()).unwrap_or_default(),
                parameter: "number of outputs".into(),
                value: outputs.len() as f64,
                expected: "as many names as the function has outputs",
            });
        }
        let mut ids = Vec::new();
        for (index, (name, unit)) in outputs.iter().enumerate() {
            ids.push(self.add_signal(
                name,
                unit,
                SignalKind::Component {
                    args: args.to_vec(),
                    f: f.clone(),
                    index,
                },
            )?);
        }
        Ok(ids)
    }

    /// The product of two signals, `a * b`.
    pub fn product(
        &mut self,
        name: &str,
        unit: &str,
        a: SignalId,
        b: SignalId,
    ) -> Result<SignalId, BuildError> {
        self.check_signal(a)?;
        self.check_signal(b)?;
        self.add_signal(name, unit, SignalKind::Product(a, b))
    }

    /// A signal scaled by a constant gain, `k * s`.
    pub fn gain(
        &mut self,
        name: &str,
        unit: &str,
        k: f64,
        s: SignalId,
    ) -> Result<SignalId, BuildError> {
        self.linear(name, unit, &[(k, s)], 0.0)
    }

    /// A constant signal.
    pub fn constant(&mut self, name: &str, unit: &str, value: f64) -> Result<SignalId, BuildError> {
        check_finite(name, "value", value, false)?;
        self.add_signal(name, unit, SignalKind::Constant(value))
    }

    /// Simulation time t, in s.
    pub fn time(&mut self) -> Result<SignalId, BuildError> {
        if let Some(s) = self.signal_names.get("t")
            && matches!(self.signals[s.index()].kind, SignalKind::Time)
        {
            return Ok(*s);
        }
        self.add_signal("t", "s", SignalKind::Time)
    }

    /// Marks a signal as one of the model's outputs y.
    pub fn mark_output(&mut self, signal: SignalId) -> Result<(), BuildError> {
        self.check_signal(signal)?;
        self.signals[signal.index()].is_output = true;
        Ok(())
    }

    /// A placeholder signal (a fragment's signal port) that is not one of
    /// this graph's own ports: the format's builder makes these for the
    /// instances it builds in place.
    pub(crate) fn port_signal(&mut self, name: &str, unit: &str) -> Result<SignalId, BuildError> {
        self.add_signal(name, unit, SignalKind::Port)
    }

    /// A signal port of this fragment: a placeholder the parent binds when it
    /// instantiates the fragment.
    pub fn signal_port(&mut self, name: &str, unit: &str) -> Result<SignalId, BuildError> {
        let s = self.add_signal(name, unit, SignalKind::Port)?;
        self.signal_ports.push((name.to_string(), s));
        Ok(s)
    }

    /// Binds a signal port (of this graph or of an instantiated fragment) to
    /// a signal: the port then carries that signal's value.
    pub fn bind_signal(&mut self, port: SignalId, to: SignalId) -> Result<(), BuildError> {
        self.check_signal(port)?;
        self.check_signal(to)?;
        let sig = &mut self.signals[port.index()];
        if !matches!(sig.kind, SignalKind::Port) {
            return Err(BuildError::NotAPort {
                name: sig.name.clone(),
            });
        }
        sig.kind = SignalKind::Alias(to);
        Ok(())
    }

    /// Exposes a power port of this fragment under `name`; the parent bonds
    /// to it after instantiation.
    pub fn expose(&mut self, name: &str, port: impl Into<PortRef>) -> Result<(), BuildError> {
        let port = port.into();
        if self.ports.iter().any(|(n, _)| n == name) {
            return Err(BuildError::DuplicatePort {
                name: name.to_string(),
            });
        }
        self.check_port_node(port.node)?;
        self.ports.push((name.to_string(), port));
        Ok(())
    }

    /// Exposes a signal of this fragment under `name`.
    pub fn expose_signal(&mut self, name: &str, signal: SignalId) -> Result<(), BuildError> {
        self.check_signal(signal)?;
        if self.signal_ports.iter().any(|(n, _)| n == name) {
            return Err(BuildError::DuplicatePort {
                name: name.to_string(),
            });
        }
        self.signal_ports.push((name.to_string(), signal));
        Ok(())
    }

    fn check_port_node(&self, node: NodeId) -> Result<(), BuildError> {
        if !node.belongs_to(self.id) {
            return Err(self.foreign(format!("{node:?}")));
        }
        if node.index() >= self.nodes.len() {
            return Err(BuildError::UnknownElement {
                name: format!("{node:?}"),
            });
        }
        Ok(())
    }

    /// Copies `fragment` into this graph with every element, bond and signal
    /// name prefixed by `name.`, binding its signal ports as given
    /// (`(port name, signal of this graph)`). Unbound signal ports stay ports
    /// of this graph (bind them later, or expose them further up).
    /// Model inputs of the fragment become inputs of this graph with the
    /// prefixed name.
    pub fn instantiate(
        &mut self,
        name: &str,
        fragment: &BondGraph,
        bindings: &[(&str, SignalId)],
    ) -> Result<Instance, BuildError> {
        if name.trim().is_empty() {
            return Err(BuildError::EmptyName);
        }
        for (port, sig) in bindings {
            self.check_signal(*sig)?;
            let found = fragment.signal_ports.iter().any(|(n, s)| {
                n == port && matches!(fragment.signals[s.index()].kind, SignalKind::Port)
            });
            if !found {
                return Err(BuildError::UnknownPort {
                    instance: name.to_string(),
                    port: port.to_string(),
                });
            }
        }
        let pre = |n: &str| format!("{name}.{n}");
        // All or nothing: every check before the first change.
        for s in &fragment.signals {
            let full = pre(&s.name);
            if self.signal_names.contains_key(&full) {
                return Err(BuildError::DuplicateSignal { name: full });
            }
        }
        for el in &fragment.nodes {
            let full = pre(&el.name);
            if self.node_names.contains_key(&full) {
                return Err(BuildError::DuplicateElement { name: full });
            }
        }
        let node_base = self.nodes.len();
        let bond_base = self.bonds.len();
        let sig_base = self.signals.len();
        // Signals first (elements refer to them); bound ports alias the parent.
        let mut sig_map: Vec<SignalId> = Vec::with_capacity(fragment.signals.len());
        for (i, _) in fragment.signals.iter().enumerate() {
            sig_map.push(SignalId::from_index(sig_base + i));
        }
        for s in &fragment.signals {
            let mut kind = s.kind.clone();
            let remap = |x: SignalId| sig_map[x.index()];
            kind = match kind {
                SignalKind::Effort(b) => {
                    SignalKind::Effort(BondId::from_index(bond_base + b.index()))
                }
                SignalKind::Flow(b) => SignalKind::Flow(BondId::from_index(bond_base + b.index())),
                SignalKind::State(n) => {
                    SignalKind::State(NodeId::from_index(node_base + n.index()))
                }
                SignalKind::Aux { derivative } => SignalKind::Aux {
                    derivative: remap(derivative),
                },
                SignalKind::Function { args, f } => SignalKind::Function {
                    args: args.iter().map(|a| remap(*a)).collect(),
                    f,
                },
                SignalKind::Alias(t) => SignalKind::Alias(remap(t)),
                SignalKind::Product(a, b) => SignalKind::Product(remap(a), remap(b)),
                SignalKind::Component { args, f, index } => SignalKind::Component {
                    args: args.iter().map(|a| remap(*a)).collect(),
                    f,
                    index,
                },
                SignalKind::Linear { terms, constant } => SignalKind::Linear {
                    terms: terms.iter().map(|(k, x)| (*k, remap(*x))).collect(),
                    constant,
                },
                SignalKind::Port => {
                    let port_name = fragment
                        .signal_ports
                        .iter()
                        .find(|(_, id)| fragment.signals[id.index()].name == s.name)
                        .map(|(n, _)| n.as_str());
                    match port_name.and_then(|p| bindings.iter().find(|(n, _)| *n == p)) {
                        Some((_, target)) => SignalKind::Alias(*target),
                        None => SignalKind::Port,
                    }
                }
                other => other,
            };
            let full = pre(&s.name);
            if self.signal_names.contains_key(&full) {
                return Err(BuildError::DuplicateSignal { name: full });
            }
            self.signal_names
                .insert(full.clone(), SignalId::from_index(self.signals.len()));
            self.signals.push(Signal {
                name: full,
                unit: s.unit.clone(),
                kind,
                is_output: s.is_output,
            });
        }
        let mut nodes = HashMap::default();
        for el in &fragment.nodes {
            let mut kind = el.kind.clone();
            kind.remap_signals(&|x| sig_map[x.index()]);
            let full = pre(&el.name);
            if self.node_names.contains_key(&full) {
                return Err(BuildError::DuplicateElement { name: full });
            }
            let id = NodeId::from_index(self.nodes.len());
            self.node_names.insert(full.clone(), id);
            nodes.insert(el.name.clone(), id);
            self.nodes.push(Element {
                name: full,
                kind,
                state_unit: el.state_unit.clone(),
            });
            self.adjacency.push(Vec::new());
        }
        for b in &fragment.bonds {
            self.push_bond(Bond {
                name: pre(&b.name),
                from: NodeId::from_index(node_base + b.from.index()),
                from_port: b.from_port,
                to: NodeId::from_index(node_base + b.to.index()),
                to_port: b.to_port,
            });
        }
        for (b, end) in &fragment.pins {
            self.pins
                .push((BondId::from_index(bond_base + b.index()), *end));
        }
        for a in &fragment.deferred_aux {
            self.deferred_aux.push(sig_map[a.index()]);
        }
        let me = self.id;
        let ports = fragment
            .ports
            .iter()
            .map(|(n, p)| {
                (
                    n.clone(),
                    PortRef {
                        node: NodeId::from_index(node_base + p.node.index()).of_graph(me),
                        port: p.port,
                    },
                )
            })
            .collect();
        let signals = fragment
            .signal_ports
            .iter()
            .map(|(n, s)| (n.clone(), sig_map[s.index()].of_graph(me)))
            .collect();
        let nodes = nodes
            .into_iter()
            .map(|(n, id): (String, NodeId)| (n, id.of_graph(me)))
            .collect();
        Ok(Instance {
            name: name.to_string(),
            ports,
            signals,
            nodes,
        })
    }

    // ----- queries --------------------------------------------------------

    /// The element with this path name.
    pub fn node_by_name(&self, name: &str) -> Option<NodeId> {
        self.node_names.get(name).map(|h| h.of_graph(self.id))
    }
    /// The first bond with this path name.
    pub fn bond_by_name(&self, name: &str) -> Option<BondId> {
        self.bond_names.get(name).map(|h| h.of_graph(self.id))
    }
    /// The signal with this path name.
    pub fn signal_by_name(&self, name: &str) -> Option<SignalId> {
        self.signal_names.get(name).map(|h| h.of_graph(self.id))
    }
    /// The element behind a handle.
    pub fn element(&self, id: NodeId) -> &Element {
        &self.nodes[id.index()]
    }
    /// The bond behind a handle.
    pub fn bond_info(&self, id: BondId) -> &Bond {
        &self.bonds[id.index()]
    }
    /// The signal behind a handle.
    pub fn signal_info(&self, id: SignalId) -> &Signal {
        &self.signals[id.index()]
    }
    /// All elements, in insertion order.
    pub fn elements(&self) -> impl Iterator<Item = (NodeId, &Element)> {
        self.nodes
            .iter()
            .enumerate()
            .map(|(i, e)| (NodeId::from_index(i).of_graph(self.id), e))
    }
    /// All bonds, in insertion order.
    pub fn bonds(&self) -> impl Iterator<Item = (BondId, &Bond)> {
        self.bonds
            .iter()
            .enumerate()
            .map(|(i, b)| (BondId::from_index(i).of_graph(self.id), b))
    }
    /// All signals, in insertion order.
    pub fn signals(&self) -> impl Iterator<Item = (SignalId, &Signal)> {
        self.signals
            .iter()
            .enumerate()
            .map(|(i, s)| (SignalId::from_index(i).of_graph(self.id), s))
    }
    /// Number of elements (junctions included).
    pub fn element_count(&self) -> usize {
        self.nodes.len()
    }
    /// Number of bonds.
    pub fn bond_count(&self) -> usize {
        self.bonds.len()
    }
    /// The exposed power ports.
    pub fn ports(&self) -> &[(String, PortRef)] {
        &self.ports
    }
}
