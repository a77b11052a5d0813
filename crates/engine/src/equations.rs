//! Equations derived from a causal graph: every bond effort and flow, every
//! signal and every state derivative gets exactly one defining expression,
//! read off the element or junction that causality says computes it.

use std::sync::Arc;

use crate::causality::Causality;
use crate::element::{ElementKind, Modulus};
use crate::error::ModelError;
use crate::graph::BondGraph;
use crate::handles::{BondId, NodeId, SignalId};
use crate::law::{RFieldFn, ResistorFn, ResistorLaw, SignalFn, StorageFn, StorageLaw, VectorFn};
use crate::signal::SignalKind;

/// Index of a quantity in the equation set.
pub(crate) type Q = usize;

/// A leaf value supplied at evaluation time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Leaf {
    Time,
    State(usize),
    Input(usize),
}

/// The defining expression of one quantity.
#[derive(Clone)]
pub(crate) enum Def {
    /// Supplied from outside.
    Leaf(Leaf),
    /// sum(coef * q) + constant.
    Lin(Vec<(f64, Q)>, f64),
    /// k * a * b.
    Mul(Q, Q, f64),
    /// k * a / b.
    Div(Q, Q, f64),
    /// k * law(q) for a nonlinear storage law.
    Storage {
        law: Arc<dyn StorageFn>,
        arg: Q,
        k: f64,
    },
    /// out_k * law(arg_k * arg; mods) for a nonlinear resistor.
    Resistor {
        law: Arc<dyn ResistorFn>,
        arg: Q,
        arg_k: f64,
        out_k: f64,
        mods: Vec<Q>,
        conductance: bool,
    },
    /// f(args).
    Func { f: Arc<dyn SignalFn>, args: Vec<Q> },
    /// Output `index` of a vector function.
    Component {
        f: Arc<dyn VectorFn>,
        args: Vec<Q>,
        index: usize,
    },
    /// Output `port` (0-based) of an R field, from the element-side flows
    /// sign_j * flows_j and the modulating signals. All outputs of one
    /// field share one evaluation (keyed by `node`).
    Field {
        law: Arc<dyn RFieldFn>,
        node: NodeId,
        port: usize,
        flows: Vec<(f64, Q)>,
        mods: Vec<Q>,
    },
}

impl Def {
    /// How many quantities the definition reads (with repeats).
    pub(crate) fn dep_count(&self) -> usize {
        match self {
            Def::Leaf(_) => 0,
            Def::Lin(t, _) => t.len(),
            Def::Mul(..) | Def::Div(..) => 2,
            Def::Storage { .. } => 1,
            Def::Resistor { mods, .. } => 1 + mods.len(),
            Def::Func { args, .. } | Def::Component { args, .. } => args.len(),
            Def::Field { flows, mods, .. } => flows.len() + mods.len(),
        }
    }

    /// The `i`-th quantity the definition reads (`i < dep_count()`), so
    /// walks over the dependencies need no list of their own.
    pub(crate) fn dep(&self, i: usize) -> Q {
        match self {
            Def::Leaf(_) => panic!("a leaf reads no quantity"),
            Def::Lin(t, _) => t[i].1,
            Def::Mul(a, b, _) | Def::Div(a, b, _) => [*a, *b][i],
            Def::Storage { arg, .. } => [*arg][i],
            Def::Resistor { arg, mods, .. } => {
                if i == 0 {
                    *arg
                } else {
                    mods[i - 1]
                }
            }
            Def::Func { args, .. } | Def::Component { args, .. } => args[i],
            Def::Field { flows, mods, .. } => match flows.get(i) {
                Some((_, q)) => *q,
                None => mods[i - flows.len()],
            },
        }
    }

    /// The quantities the definition reads, in order.
    pub(crate) fn deps(&self) -> impl Iterator<Item = Q> + '_ {
        (0..self.dep_count()).map(|i| self.dep(i))
    }
}

/// What kind of state a state-vector entry is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateKind {
    /// A momentum p of an I element or a displacement q of a C element.
    Energy,
    /// A named auxiliary integrator (no energy stored).
    Auxiliary,
}

impl StateKind {
    /// "energy" or "auxiliary".
    pub fn as_str(self) -> &'static str {
        match self {
            StateKind::Energy => "energy",
            StateKind::Auxiliary => "auxiliary",
        }
    }
}

/// One entry of the state vector.
#[derive(Clone, Debug)]
pub struct StateInfo {
    /// `<element>.p`, `<element>.q`, or the auxiliary state's name.
    pub name: String,
    /// Unit.
    pub unit: String,
    /// Energy or auxiliary.
    pub kind: StateKind,
    /// The storage element, for energy states.
    pub element: Option<NodeId>,
    /// The auxiliary signal, for auxiliary states.
    pub signal: Option<SignalId>,
}

/// The equation set of a causal graph.
pub(crate) struct EquationSet {
    pub defs: Vec<Def>,
    /// Bonds, then signals, of the graph (quantity names are made from
    /// the graph on demand: see [`name`](Self::name)).
    pub n_bonds: usize,
    pub n_signals: usize,
    pub states: Vec<StateInfo>,
    /// Quantity of each state derivative.
    pub dx: Vec<Q>,
    /// Signals that are model inputs, with the input index.
    pub inputs: Vec<SignalId>,
    /// Signals that are outputs.
    pub outputs: Vec<SignalId>,
}

impl EquationSet {
    pub(crate) fn effort(&self, b: BondId) -> Q {
        2 * b.index()
    }
    pub(crate) fn flow(&self, b: BondId) -> Q {
        2 * b.index() + 1
    }
    pub(crate) fn signal(&self, s: SignalId) -> Q {
        2 * self.n_bonds + s.index()
    }

    /// The name of quantity `q` of the equations derived from `g`:
    /// `e[bond]`, `f[bond]`, a signal's name, a state's name, or
    /// `d/dt state`. Made on demand (only printing and error reports ask):
    /// naming every quantity of a 5000-element graph up front was a tenth
    /// of compiling it.
    pub(crate) fn name(&self, g: &BondGraph, q: Q) -> String {
        let (nb, ns, nx) = (self.n_bonds, self.n_signals, self.states.len());
        if q < 2 * nb {
            let b = &g.bonds[q / 2].name;
            if q.is_multiple_of(2) {
                format!("e[{b}]")
            } else {
                format!("f[{b}]")
            }
        } else if q < 2 * nb + ns {
            g.signals[q - 2 * nb].name.clone()
        } else if q < 2 * nb + ns + nx {
            self.states[q - 2 * nb - ns].name.clone()
        } else {
            format!("d/dt {}", self.states[q - 2 * nb - ns - nx].name)
        }
    }
}

pub(crate) fn derive(g: &BondGraph, c: &Causality) -> Result<EquationSet, ModelError> {
    let nb = g.bonds.len();
    let ns = g.signals.len();
    let e = |b: BondId| 2 * b.index();
    let f = |b: BondId| 2 * b.index() + 1;
    let sig = |s: SignalId| 2 * nb + s.index();

    // States: energy states in element order, then auxiliary states.
    let mut states = Vec::new();
    let mut state_of_node = vec![usize::MAX; g.nodes.len()];
    for (i, el) in g.nodes.iter().enumerate() {
        let suffix = match el.kind {
            ElementKind::C(_) => "q",
            ElementKind::I(_) => "p",
            _ => continue,
        };
        state_of_node[i] = states.len();
        states.push(StateInfo {
            name: format!("{}.{suffix}", el.name),
            unit: el.state_unit.clone(),
            kind: StateKind::Energy,
            element: Some(NodeId::from_index(i)),
            signal: None,
        });
    }
    let mut state_of_aux = vec![usize::MAX; ns];
    for (i, s) in g.signals.iter().enumerate() {
        if let SignalKind::Aux { .. } = s.kind {
            state_of_aux[i] = states.len();
            states.push(StateInfo {
                name: s.name.clone(),
                unit: s.unit.clone(),
                kind: StateKind::Auxiliary,
                element: None,
                signal: Some(SignalId::from_index(i)),
            });
        }
    }
    let n_states = states.len();
    // Quantities: bond e/f, signals, then states' leaves, then dx.
    let state_leaf = |k: usize| 2 * nb + ns + k;
    let dx_q = |k: usize| 2 * nb + ns + n_states + k;
    let total = 2 * nb + ns + 2 * n_states;
    let mut defs: Vec<Option<Def>> = vec![None; total];
    for k in 0..n_states {
        defs[state_leaf(k)] = Some(Def::Leaf(Leaf::State(k)));
    }

    let set = |q: Q, d: Def, defs: &mut Vec<Option<Def>>| {
        debug_assert!(defs[q].is_none(), "quantity defined twice");
        defs[q] = Some(d);
    };
    let modq = |m: &Modulus| -> Result<Q, f64> {
        match m {
            Modulus::Const(v) => Err(*v),
            Modulus::Signal(s) => Ok(sig(*s)),
        }
    };

    // Signals.
    let mut inputs = Vec::new();
    let mut outputs = Vec::new();
    for (i, s) in g.signals.iter().enumerate() {
        let id = SignalId::from_index(i);
        let q = sig(id);
        let d = match &s.kind {
            SignalKind::Input => {
                inputs.push(id);
                Def::Leaf(Leaf::Input(inputs.len() - 1))
            }
            SignalKind::Effort(b) => Def::Lin(vec![(1.0, e(*b))], 0.0),
            SignalKind::Flow(b) => Def::Lin(vec![(1.0, f(*b))], 0.0),
            SignalKind::State(n) => {
                Def::Lin(vec![(1.0, state_leaf(state_of_node[n.index()]))], 0.0)
            }
            SignalKind::Aux { .. } => Def::Lin(vec![(1.0, state_leaf(state_of_aux[i]))], 0.0),
            SignalKind::Function { args, f } => Def::Func {
                f: f.clone(),
                args: args.iter().map(|a| sig(*a)).collect(),
            },
            SignalKind::Constant(v) => Def::Lin(Vec::new(), *v),
            SignalKind::Product(a, b) => Def::Mul(sig(*a), sig(*b), 1.0),
            SignalKind::Component { args, f, index } => Def::Component {
                f: f.clone(),
                args: args.iter().map(|a| sig(*a)).collect(),
                index: *index,
            },
            SignalKind::Linear { terms, constant } => Def::Lin(
                terms.iter().map(|(k, x)| (*k, sig(*x))).collect(),
                *constant,
            ),
            SignalKind::Time => Def::Leaf(Leaf::Time),
            SignalKind::Alias(t) => Def::Lin(vec![(1.0, sig(*t))], 0.0),
            SignalKind::Port => {
                return Err(ModelError::UnboundSignalPort {
                    name: s.name.clone(),
                });
            }
        };
        if s.is_output {
            outputs.push(id);
        }
        set(q, d, &mut defs);
    }
    // State derivatives of auxiliary states.
    for (i, s) in g.signals.iter().enumerate() {
        if let SignalKind::Aux { derivative } = s.kind {
            set(
                dx_q(state_of_aux[i]),
                Def::Lin(vec![(1.0, sig(derivative))], 0.0),
                &mut defs,
            );
        }
    }

    // Elements.
    // The graph's adjacency lists (bonds at each node in insertion order).
    let adj = |i: usize| g.adjacent(i);
    for (i, el) in g.nodes.iter().enumerate() {
        let node = NodeId::from_index(i);
        let sets_effort = |b: BondId| c.effort_setter(g, b) == node;
        let s_of = |b: BondId| g.bonds[b.index()].sign_at(node);
        match &el.kind {
            ElementKind::Se(m) => {
                let b = adj(i)[0];
                let d = match modq(m) {
                    Ok(q) => Def::Lin(vec![(1.0, q)], 0.0),
                    Err(v) => Def::Lin(Vec::new(), v),
                };
                set(e(b), d, &mut defs);
            }
            ElementKind::Sf(m) => {
                let b = adj(i)[0];
                let s = s_of(b);
                let d = match modq(m) {
                    Ok(q) => Def::Lin(vec![(-s, q)], 0.0),
                    Err(v) => Def::Lin(Vec::new(), -s * v),
                };
                set(f(b), d, &mut defs);
            }
            ElementKind::C(law) => {
                let b = adj(i)[0];
                let k = state_of_node[i];
                let d = match law {
                    StorageLaw::Linear(kk) => Def::Lin(vec![(*kk, state_leaf(k))], 0.0),
                    StorageLaw::Nonlinear(l) => Def::Storage {
                        law: l.clone(),
                        arg: state_leaf(k),
                        k: 1.0,
                    },
                };
                set(e(b), d, &mut defs);
                set(dx_q(k), Def::Lin(vec![(s_of(b), f(b))], 0.0), &mut defs);
            }
            ElementKind::I(law) => {
                let b = adj(i)[0];
                let k = state_of_node[i];
                let s = s_of(b);
                let d = match law {
                    StorageLaw::Linear(kk) => Def::Lin(vec![(s * kk, state_leaf(k))], 0.0),
                    StorageLaw::Nonlinear(l) => Def::Storage {
                        law: l.clone(),
                        arg: state_leaf(k),
                        k: s,
                    },
                };
                set(f(b), d, &mut defs);
                set(dx_q(k), Def::Lin(vec![(1.0, e(b))], 0.0), &mut defs);
            }
            ElementKind::R { law, modulation } => {
                let b = adj(i)[0];
                let s = s_of(b);
                let mods: Vec<Q> = modulation.iter().map(|m| sig(*m)).collect();
                if sets_effort(b) {
                    // Resistance causality: e = Phi(s f).
                    let d = match law {
                        ResistorLaw::Linear(r) => Def::Lin(vec![(r * s, f(b))], 0.0),
                        ResistorLaw::Nonlinear(l) => Def::Resistor {
                            law: l.clone(),
                            arg: f(b),
                            arg_k: s,
                            out_k: 1.0,
                            mods,
                            conductance: false,
                        },
                    };
                    set(e(b), d, &mut defs);
                } else {
                    // Conductance causality: f = s Psi(e).
                    let d = match law {
                        ResistorLaw::Linear(r) => Def::Lin(vec![(s / r, e(b))], 0.0),
                        ResistorLaw::Nonlinear(l) => Def::Resistor {
                            law: l.clone(),
                            arg: e(b),
                            arg_k: 1.0,
                            out_k: s,
                            mods,
                            conductance: true,
                        },
                    };
                    set(f(b), d, &mut defs);
                }
            }
            ElementKind::RField { law, modulation } => {
                // Ports in order 1..=n; every port receives its flow.
                let n = law.ports();
                let mut bonds = Vec::with_capacity(n);
                for k in 1..=n as u8 {
                    let b = adj(i)
                        .iter()
                        .copied()
                        .find(|b| g.bonds[b.index()].port_at(node) == Some(k))
                        .expect("validated multiport");
                    bonds.push(b);
                }
                let flows: Vec<(f64, Q)> = bonds.iter().map(|b| (s_of(*b), f(*b))).collect();
                let mods: Vec<Q> = modulation.iter().map(|m| sig(*m)).collect();
                for (k, b) in bonds.iter().enumerate() {
                    set(
                        e(*b),
                        Def::Field {
                            law: law.clone(),
                            node,
                            port: k,
                            flows: flows.clone(),
                            mods: mods.clone(),
                        },
                        &mut defs,
                    );
                }
            }
            ElementKind::Tf(m) => {
                let (b1, b2) = two_ports(g, node, adj(i));
                let (s1, s2) = (s_of(b1), s_of(b2));
                // Element-side flows phi_k = s_k f_k: phi2 = -n phi1, e1 = n e2.
                if sets_effort(b2) {
                    // e1 in, e2 = e1 / n; f2 in, phi1 = -phi2 / n.
                    match modq(m) {
                        Err(n) => {
                            set(e(b2), Def::Lin(vec![(1.0 / n, e(b1))], 0.0), &mut defs);
                            set(f(b1), Def::Lin(vec![(-s1 * s2 / n, f(b2))], 0.0), &mut defs);
                        }
                        Ok(nq) => {
                            set(e(b2), Def::Div(e(b1), nq, 1.0), &mut defs);
                            set(f(b1), Def::Div(f(b2), nq, -s1 * s2), &mut defs);
                        }
                    }
                } else {
                    // e2 in, e1 = n e2; f1 in, phi2 = -n phi1.
                    match modq(m) {
                        Err(n) => {
                            set(e(b1), Def::Lin(vec![(n, e(b2))], 0.0), &mut defs);
                            set(f(b2), Def::Lin(vec![(-s1 * s2 * n, f(b1))], 0.0), &mut defs);
                        }
                        Ok(nq) => {
                            set(e(b1), Def::Mul(e(b2), nq, 1.0), &mut defs);
                            set(f(b2), Def::Mul(f(b1), nq, -s1 * s2), &mut defs);
                        }
                    }
                }
            }
            ElementKind::Gy(m) => {
                let (b1, b2) = two_ports(g, node, adj(i));
                let (s1, s2) = (s_of(b1), s_of(b2));
                // e1 = -r phi2, e2 = r phi1.
                if sets_effort(b1) {
                    match modq(m) {
                        Err(r) => {
                            set(e(b1), Def::Lin(vec![(-r * s2, f(b2))], 0.0), &mut defs);
                            set(e(b2), Def::Lin(vec![(r * s1, f(b1))], 0.0), &mut defs);
                        }
                        Ok(rq) => {
                            set(e(b1), Def::Mul(f(b2), rq, -s2), &mut defs);
                            set(e(b2), Def::Mul(f(b1), rq, s1), &mut defs);
                        }
                    }
                } else {
                    // phi2 = -e1 / r, phi1 = e2 / r.
                    match modq(m) {
                        Err(r) => {
                            set(f(b2), Def::Lin(vec![(-s2 / r, e(b1))], 0.0), &mut defs);
                            set(f(b1), Def::Lin(vec![(s1 / r, e(b2))], 0.0), &mut defs);
                        }
                        Ok(rq) => {
                            set(f(b2), Def::Div(e(b1), rq, -s2), &mut defs);
                            set(f(b1), Def::Div(e(b2), rq, s1), &mut defs);
                        }
                    }
                }
            }
            ElementKind::Zero | ElementKind::One => {
                let zero = matches!(el.kind, ElementKind::Zero);
                // The special bond: for 0 the one imposing effort on the
                // junction; for 1 the one whose flow the junction receives.
                let k = adj(i)
                    .iter()
                    .copied()
                    .find(|b| sets_effort(*b) != zero)
                    .expect("causality gives every junction one special bond");
                let sk = s_of(k);
                // Quantity index of a bond's common and summed variable.
                type Pick = fn(BondId) -> Q;
                let (common, summed): (Pick, Pick) = if zero {
                    (|b| 2 * b.index(), |b| 2 * b.index() + 1)
                } else {
                    (|b| 2 * b.index() + 1, |b| 2 * b.index())
                };
                let mut terms = Vec::new();
                for &b in adj(i) {
                    if b != k {
                        set(common(b), Def::Lin(vec![(1.0, common(k))], 0.0), &mut defs);
                        terms.push((-sk * s_of(b), summed(b)));
                    }
                }
                set(summed(k), Def::Lin(terms, 0.0), &mut defs);
            }
        }
    }

    let defs: Vec<Def> = defs
        .into_iter()
        .map(|d| d.unwrap_or(Def::Lin(Vec::new(), 0.0)))
        .collect();
    let dx = (0..n_states).map(dx_q).collect();
    Ok(EquationSet {
        defs,
        n_bonds: nb,
        n_signals: ns,
        states,
        dx,
        inputs,
        outputs,
    })
}

fn two_ports(g: &BondGraph, node: NodeId, adj: &[BondId]) -> (BondId, BondId) {
    let p = |k: u8| {
        adj.iter()
            .copied()
            .find(|b| g.bonds[b.index()].port_at(node) == Some(k))
            .expect("validated two-port")
    };
    (p(1), p(2))
}
