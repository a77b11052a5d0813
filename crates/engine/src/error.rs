//! Error types. Every error names the element, bond or signal at fault by
//! its path name.

use thiserror::Error;

/// An error while building a graph.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BuildError {
    /// A name was empty.
    #[error("names must not be empty")]
    EmptyName,
    /// Two elements share a name.
    #[error("duplicate element name `{name}`")]
    DuplicateElement {
        /// The name.
        name: String,
    },
    /// Two signals share a name.
    #[error("duplicate signal name `{name}`")]
    DuplicateSignal {
        /// The name.
        name: String,
    },
    /// Two ports of a fragment share a name.
    #[error("duplicate port name `{name}`")]
    DuplicatePort {
        /// The name.
        name: String,
    },
    /// A handle issued by another graph (each graph's handles are only
    /// valid for it).
    #[error(
        "handle {handle} belongs to another graph; expected a handle returned by this graph's own methods"
    )]
    ForeignHandle {
        /// The handle, e.g. `n3`.
        handle: String,
    },
    /// No element has this name or handle.
    #[error("unknown element `{name}`")]
    UnknownElement {
        /// The name or handle.
        name: String,
    },
    /// No bond has this handle.
    #[error("unknown bond `{name}`")]
    UnknownBond {
        /// The handle.
        name: String,
    },
    /// No signal has this name or handle.
    #[error("unknown signal `{name}`")]
    UnknownSignal {
        /// The name or handle.
        name: String,
    },
    /// A fragment instance has no port of this name.
    #[error("instance `{instance}` has no port `{port}`")]
    UnknownPort {
        /// The instance.
        instance: String,
        /// The port asked for.
        port: String,
    },
    /// A parameter was non-finite or out of range.
    #[error("element `{element}`: {parameter} = {value} is out of range, expected {expected}")]
    BadParameter {
        /// The element.
        element: String,
        /// The parameter.
        parameter: String,
        /// The value given.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A parameter of a built-in law was non-finite or out of range.
    #[error("law `{law}`: {parameter} = {value} is out of range, expected {expected}")]
    BadLawParameter {
        /// The law's name.
        law: &'static str,
        /// The parameter.
        parameter: &'static str,
        /// The value given.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A port of an element already has its bond.
    #[error("port {port} of `{element}` is used twice")]
    PortUsedTwice {
        /// The element.
        element: String,
        /// The port number (1 for one-ports).
        port: u8,
    },
    /// A bond to a two-port (or R field) must name its port.
    #[error("a bond to multiport `{element}` must name its port (1, 2, ...)")]
    PortNotNamed {
        /// The element.
        element: String,
    },
    /// A two-port has ports 1 and 2 only.
    #[error(
        "`{element}` has no port {port} (two-ports have ports 1 and 2, an n-port R field 1 to n)"
    )]
    NoSuchPort {
        /// The element.
        element: String,
        /// The port asked for.
        port: u8,
    },
    /// A bond from an element to itself.
    #[error("bond from `{element}` to itself")]
    SelfBond {
        /// The element.
        element: String,
    },
    /// The element has no state.
    #[error("`{element}` is not a storage element (C or I)")]
    NotStorage {
        /// The element.
        element: String,
    },
    /// The element is not an R element.
    #[error("`{element}` is not an R element")]
    NotResistor {
        /// The element.
        element: String,
    },
    /// The signal is not an auxiliary state.
    #[error("signal `{name}` is not an auxiliary state")]
    NotAux {
        /// The signal.
        name: String,
    },
    /// The signal is not an unbound signal port.
    #[error("signal `{name}` is not an unbound signal port")]
    NotAPort {
        /// The signal.
        name: String,
    },
}

/// Why a graph cannot be turned into explicit state equations.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// An element has the wrong number of bonds.
    #[error("`{element}` ({kind}) needs {expected} bond(s) but has {found}")]
    WrongPortCount {
        /// The element.
        element: String,
        /// Its kind symbol.
        kind: &'static str,
        /// The bonds it needs.
        expected: usize,
        /// The bonds it has.
        found: usize,
    },
    /// A two-port lacks a bond at one port.
    #[error("two-port `{element}` has no bond at port {port}")]
    MissingPort {
        /// The element.
        element: String,
        /// The port without a bond.
        port: u8,
    },
    /// A junction with no bond.
    #[error("junction `{element}` has no bonds")]
    EmptyJunction {
        /// The junction.
        element: String,
    },
    /// A signal port was never bound.
    #[error("signal port `{name}` is not bound to any signal")]
    UnboundSignalPort {
        /// The port.
        name: String,
    },
    /// Two causal requirements contradict each other.
    #[error(
        "causal conflict at {kind} `{at}`: bonds {} cannot all have the causality they need (elements {}){}",
        list(bonds), list(elements), if *pinned { "; a hand-pinned causality is involved" } else { "" }
    )]
    CausalConflict {
        /// The junction or element whose rule is violated.
        at: String,
        /// Its kind symbol.
        kind: &'static str,
        /// The bonds involved.
        bonds: Vec<String>,
        /// The elements at the far ends of those bonds.
        elements: Vec<String>,
        /// True if a hand-pinned causality is one of the requirements.
        pinned: bool,
    },
    /// A storage element is forced into derivative causality.
    #[error(
        "derivative causality at {}: forced along the causal path {}. Hint: {hint}",
        list(elements), path.join(" -> ")
    )]
    DerivativeCausality {
        /// The storage elements in derivative causality.
        elements: Vec<String>,
        /// The causal path (elements and bonds) from the element whose
        /// causality forced it to the first of `elements`.
        path: Vec<String>,
        /// How to fix the model.
        hint: String,
    },
    /// Resistive elements whose causality is not fixed by sources and
    /// storage, in an algebraic loop that is not solved: one that passes
    /// through a nonlinear or modulated law (named in `nonlinear`), an R
    /// field, or a junction structure with no element to fix it. (A loop of
    /// linear laws is solved at compile time: see
    /// [`Model::algebraic_loops`](crate::Model::algebraic_loops).)
    #[error(
        "algebraic loop: R elements {} and bonds {} form a loop with no storage element to break it{}. Hint: add a small storage element (C or I) in the loop, or merge the resistors",
        list(resistors),
        list(bonds),
        if nonlinear.is_empty() {
            String::new()
        } else {
            format!(", and the loop is not linear ({} nonlinear or modulated), so it cannot be solved at compile time", list(nonlinear))
        }
    )]
    AlgebraicLoop {
        /// The R elements involved.
        resistors: Vec<String>,
        /// The bonds whose causality had to be chosen arbitrarily (for a
        /// nonlinear loop found in the equations: the bonds of the loop).
        bonds: Vec<String>,
        /// The elements (or signals) whose laws make the loop nonlinear;
        /// empty when the loop is refused for its structure alone.
        nonlinear: Vec<String>,
    },
    /// A linear algebraic loop whose linear system has no unique solution
    /// (or is too ill-conditioned to give one to useful accuracy): the
    /// loop's equations do not fix its variables.
    #[error(
        "algebraic loop through {} has a singular linear system (condition number {condition:.3e}, the limit is {limit:.0e}): its equations do not fix {} uniquely. Hint: check the gains of controlled sources in the loop, or add a storage element (C or I) in it",
        list(elements),
        list(unknowns)
    )]
    SingularLoop {
        /// The elements (and signals) whose equations form the loop.
        elements: Vec<String>,
        /// The loop's unknowns (bond variables `e[bond]`, `f[bond]`).
        unknowns: Vec<String>,
        /// The condition number found (infinite for an exactly singular
        /// system).
        condition: f64,
        /// The largest condition number accepted.
        limit: f64,
    },
    /// A linear algebraic loop with more unknowns than the dense solver at
    /// compile time takes.
    #[error(
        "algebraic loop through {} has {unknowns} unknowns, more than the limit of {limit}. Hint: add storage elements (C or I) to break the loop into smaller ones",
        list(elements)
    )]
    LoopTooLarge {
        /// The elements whose equations form the loop (at most 20 named).
        elements: Vec<String>,
        /// The number of unknowns the loop needs.
        unknowns: usize,
        /// The limit ([`MAX_LOOP_UNKNOWNS`](crate::MAX_LOOP_UNKNOWNS)).
        limit: usize,
    },
    /// The signal dependencies (modulation, detectors, functions) form a
    /// cycle, so no evaluation order exists.
    #[error("algebraic loop through signals: {}", names.join(" -> "))]
    SignalLoop {
        /// The quantities in the cycle.
        names: Vec<String>,
    },
    /// A nonlinear R law cannot be evaluated in the causality it got.
    #[error(
        "R element `{element}` needs the {needed} form of its law, which the law does not provide"
    )]
    UnsupportedResistorForm {
        /// The element.
        element: String,
        /// `conductance (flow = f(effort))` or `resistance (effort = f(flow))`.
        needed: &'static str,
    },
    /// A build error surfaced while compiling.
    /// An auxiliary state made with
    /// [`BondGraph::aux_state_deferred`](crate::BondGraph::aux_state_deferred)
    /// whose derivative was never bound.
    #[error(
        "auxiliary state `{name}` has no derivative; expected a call of set_aux_derivative for it"
    )]
    UnboundAux {
        /// The state's name.
        name: String,
    },
    /// A slice given to an evaluator has the wrong length.
    #[error("{what} has {found} entries, expected {expected}")]
    SliceLength {
        /// `x (states)`, `u (inputs)`, `dx (derivatives)` or `y (outputs)`.
        what: &'static str,
        /// The model's count.
        expected: usize,
        /// The slice's length.
        found: usize,
    },
    #[error(transparent)]
    Build(#[from] BuildError),
}

fn list(v: &[String]) -> String {
    v.iter()
        .map(|s| format!("`{s}`"))
        .collect::<Vec<_>>()
        .join(", ")
}
