//! A compiled model: states, inputs and outputs with names and units, the
//! causality result, and fast evaluators of x' = f(t, x, u) and y(t, x, u).

use std::sync::{Arc, OnceLock};

use crate::algebraic_loop::{self, SolvedLoop};
use crate::causality::{self, Causality};
use crate::element::ElementKind;
use crate::equations::{self, EquationSet, StateInfo, StateKind};
use crate::error::ModelError;
use crate::graph::BondGraph;
use crate::handles::{BondId, NodeId};
use crate::program::{self, Program};

/// A named model input or output signal.
#[derive(Clone, Debug, PartialEq)]
pub struct SignalInfo {
    /// Path name.
    pub name: String,
    /// Unit.
    pub unit: String,
}

/// Power bookkeeping at one instant: what each source delivers and each R
/// dissipates, and the rate of change of the stored energy.
#[derive(Clone, Debug, Default)]
pub struct PowerBalance {
    /// (source element, power delivered into the graph), W.
    pub sources: Vec<(String, f64)>,
    /// (R element, power dissipated), W.
    pub dissipation: Vec<(String, f64)>,
    /// dH/dt = grad H(x) . x', W.
    pub stored_rate: f64,
}

impl PowerBalance {
    /// Sum of source powers, W.
    pub fn total_source(&self) -> f64 {
        self.sources.iter().map(|(_, p)| p).sum()
    }
    /// Sum of dissipated powers, W.
    pub fn total_dissipation(&self) -> f64 {
        self.dissipation.iter().map(|(_, p)| p).sum()
    }
    /// dH/dt - (sources - dissipation): zero up to rounding for a correct
    /// model.
    pub fn residual(&self) -> f64 {
        self.stored_rate - (self.total_source() - self.total_dissipation())
    }
}

pub(crate) struct ModelInner {
    pub graph: BondGraph,
    pub causality: Causality,
    pub eq: EquationSet,
    pub rhs: Program,
    pub out: Program,
    /// Every bond's effort and flow, then x' (for [`Evaluator::bond_values`]
    /// and the power balance): compiled on first use, since most callers
    /// never ask and it is the largest of the three tapes. That its
    /// quantities can be ordered (no algebraic loop among them) is checked
    /// by [`Model::new`], so compiling it later cannot fail.
    pub all: OnceLock<Program>,
    pub inputs: Vec<SignalInfo>,
    pub outputs: Vec<SignalInfo>,
    pub loops: Vec<SolvedLoop>,
}

/// A compiled bond-graph model. Cheap to clone (shared).
#[derive(Clone)]
pub struct Model {
    pub(crate) inner: Arc<ModelInner>,
    /// A generated derivative function, if one is attached.
    pub(crate) native: Option<crate::native::Native>,
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("states", &self.state_names())
            .field("inputs", &self.inner.inputs)
            .field("outputs", &self.inner.outputs)
            .finish()
    }
}

/// The roots of the all-bonds tape: every bond's effort and flow, in bond
/// order, then x'.
fn all_roots(graph: &BondGraph, eq: &EquationSet) -> Vec<usize> {
    let mut roots = Vec::with_capacity(2 * graph.bonds.len() + eq.dx.len());
    for i in 0..graph.bonds.len() {
        roots.push(eq.effort(BondId::from_index(i)));
        roots.push(eq.flow(BondId::from_index(i)));
    }
    roots.extend(eq.dx.iter().copied());
    roots
}

impl ModelInner {
    /// The all-bonds tape, compiled on first use.
    fn all_tape(&self) -> &Program {
        self.all.get_or_init(|| {
            program::compile(&self.eq, &self.graph, &all_roots(&self.graph, &self.eq))
                .expect("ordered when the model was compiled")
        })
    }
}

fn validate(g: &BondGraph) -> Result<(), ModelError> {
    if let Some(aux) = g.deferred_aux.first() {
        return Err(ModelError::UnboundAux {
            name: g.signal_info(*aux).name.clone(),
        });
    }
    for (id, el) in g.elements() {
        let bonds: Vec<_> = g.bonds_at(id).collect();
        match el.kind.port_count() {
            None => {
                if bonds.is_empty() {
                    return Err(ModelError::EmptyJunction {
                        element: el.name.clone(),
                    });
                }
            }
            Some(n) => {
                if bonds.len() != n {
                    return Err(ModelError::WrongPortCount {
                        element: el.name.clone(),
                        kind: el.kind.symbol(),
                        expected: n,
                        found: bonds.len(),
                    });
                }
                if el.kind.is_multiport() {
                    for port in 1..=n as u8 {
                        if !bonds.iter().any(|(_, b)| b.port_at(id) == Some(port)) {
                            return Err(ModelError::MissingPort {
                                element: el.name.clone(),
                                port,
                            });
                        }
                    }
                }
            }
        }
    }
    Ok(())
}

impl BondGraph {
    /// Assigns causality and derives and compiles the state equations.
    pub fn compile(&self) -> Result<Model, ModelError> {
        Model::new(self.clone())
    }

    /// Only assigns causality (no equations).
    pub fn causality(&self) -> Result<Causality, ModelError> {
        validate(self)?;
        causality::assign(self)
    }
}

impl Model {
    /// Compiles `graph` (see [`BondGraph::compile`]).
    pub fn new(graph: BondGraph) -> Result<Model, ModelError> {
        Self::new_or_return(graph).map_err(|(e, _)| e)
    }

    /// [`new`](Self::new) that hands the graph back with the error, so a
    /// caller that gave its graph away (rather than a clone) can still look
    /// up the culprits' names in it.
    pub(crate) fn new_or_return(graph: BondGraph) -> Result<Model, (ModelError, Box<BondGraph>)> {
        match Self::compile_parts(&graph) {
            Ok(parts) => Ok(Model {
                inner: Arc::new(ModelInner { graph, ..parts }),
                native: None,
            }),
            Err(e) => Err((e, Box::new(graph))),
        }
    }

    /// Everything of a [`ModelInner`] but the graph (left empty).
    fn compile_parts(graph: &BondGraph) -> Result<ModelInner, ModelError> {
        validate(graph)?;
        let causality = causality::assign(graph)?;
        let mut eq = equations::derive(graph, &causality)?;
        let loops = algebraic_loop::solve(graph, &causality, &mut eq)?;
        let rhs = program::compile(&eq, graph, &eq.dx)?;
        let out_roots: Vec<usize> = eq.outputs.iter().map(|s| eq.signal(*s)).collect();
        let out = program::compile(&eq, graph, &out_roots)?;
        program::order(&eq, graph, &all_roots(graph, &eq))?;
        let inputs = eq
            .inputs
            .iter()
            .map(|s| {
                let sig = graph.signal_info(*s);
                SignalInfo {
                    name: sig.name.clone(),
                    unit: sig.unit.clone(),
                }
            })
            .collect();
        let outputs = eq
            .outputs
            .iter()
            .map(|s| {
                let sig = graph.signal_info(*s);
                SignalInfo {
                    name: sig.name.clone(),
                    unit: sig.unit.clone(),
                }
            })
            .collect();
        Ok(ModelInner {
            graph: BondGraph::new(),
            causality,
            eq,
            rhs,
            out,
            all: OnceLock::new(),
            inputs,
            outputs,
            loops,
        })
    }

    /// The graph the model was compiled from.
    pub fn graph(&self) -> &BondGraph {
        &self.inner.graph
    }
    /// The causality of every bond.
    pub fn causality(&self) -> &Causality {
        &self.inner.causality
    }
    /// The linear algebraic loops that compilation solved (empty for most
    /// models): which R elements, elements and bonds, the unknowns it was
    /// torn at, and its condition number. See
    /// [`SolvedLoop`] and docs/architecture.md, "Algebraic loops".
    ///
    /// ```
    /// use bondsim_engine::{BondGraph, ResistorLaw, StorageLaw};
    /// // Se - R1 - (R2 || (R3 - C)): the source sees R1 in series with R2
    /// // in parallel with the R3-C branch; neither the source nor the
    /// // capacitor fixes the causality of the resistors: an algebraic loop.
    /// let mut g = BondGraph::new();
    /// let v = g.se("V", 10.0).unwrap();
    /// let s1 = g.one("s1").unwrap();
    /// let n = g.zero("n").unwrap();
    /// let s2 = g.one("s2").unwrap();
    /// let r1 = g.resistor("R1", ResistorLaw::resistance(1.0)).unwrap();
    /// let r2 = g.resistor("R2", ResistorLaw::resistance(4.0)).unwrap();
    /// let r3 = g.resistor("R3", ResistorLaw::resistance(2.0)).unwrap();
    /// let c = g.compliance("C", StorageLaw::compliance(1e-3), "C").unwrap();
    /// for (a, b) in [(v, s1), (s1, r1), (s1, n), (n, r2), (n, s2), (s2, r3), (s2, c)] {
    ///     g.bond(a, b).unwrap();
    /// }
    /// let model = g.compile().unwrap();
    /// let loops = model.algebraic_loops();
    /// assert_eq!(loops.len(), 1);
    /// assert_eq!(loops[0].resistors, ["R1", "R2", "R3"]);
    /// // The capacitor charges towards the Thevenin voltage V R2 / (R1 + R2)
    /// // through R3 + R1 || R2: at q = 0, dq/dt = 8 V / 2.8 ohm.
    /// let mut dx = [0.0];
    /// model.evaluator().derivatives(0.0, &[0.0], &[], &mut dx);
    /// assert!((dx[0] - 8.0 / 2.8).abs() < 1e-12);
    /// ```
    pub fn algebraic_loops(&self) -> &[SolvedLoop] {
        &self.inner.loops
    }
    /// All states: energy states first (in element order), then auxiliary
    /// states.
    pub fn states(&self) -> &[StateInfo] {
        &self.inner.eq.states
    }
    /// State names, in state-vector order.
    pub fn state_names(&self) -> Vec<String> {
        self.states().iter().map(|s| s.name.clone()).collect()
    }
    /// Number of states (energy + auxiliary).
    pub fn state_count(&self) -> usize {
        self.inner.eq.states.len()
    }
    /// Number of energy states (momenta and displacements).
    pub fn energy_state_count(&self) -> usize {
        self.states()
            .iter()
            .filter(|s| s.kind == StateKind::Energy)
            .count()
    }
    /// Index of the state with this name.
    pub fn state_index(&self, name: &str) -> Option<usize> {
        self.states().iter().position(|s| s.name == name)
    }
    /// The model inputs u, in input-vector order.
    pub fn inputs(&self) -> &[SignalInfo] {
        &self.inner.inputs
    }
    /// Index of the input with this name.
    pub fn input_index(&self, name: &str) -> Option<usize> {
        self.inputs().iter().position(|s| s.name == name)
    }
    /// The model outputs y, in output-vector order.
    pub fn outputs(&self) -> &[SignalInfo] {
        &self.inner.outputs
    }
    /// Index of the output with this name.
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.outputs().iter().position(|s| s.name == name)
    }
    /// Number of operations in the compiled derivative tape.
    pub fn op_count(&self) -> usize {
        self.inner.rhs.op_count()
    }

    /// A one-line summary of the compiled derivative tape: operation kinds,
    /// their counts and (for linear combinations) the total number of terms.
    pub fn tape_summary(&self) -> String {
        let parts: Vec<String> = self
            .inner
            .rhs
            .histogram()
            .iter()
            .map(|(n, c, w)| {
                if n == &"lin" {
                    format!("{c} {n} ({w} terms)")
                } else {
                    format!("{c} {n}")
                }
            })
            .collect();
        format!("{} ops: {}", self.op_count(), parts.join(", "))
    }

    /// The compiled derivative tape as text, one operation a line: registers
    /// `r0` = t, `r1..` = states, then inputs, then computed values.
    pub fn tape_listing(&self) -> String {
        self.inner.rhs.listing()
    }

    /// A new evaluator (owns its scratch memory; create one per thread).
    pub fn evaluator(&self) -> Evaluator {
        let p = &self.inner;
        let n = p.rhs.n_regs.max(p.out.n_regs);
        let m = p.rhs.max_args.max(p.out.max_args).max(1);
        Evaluator {
            model: self.clone(),
            regs: vec![0.0; n],
            scratch: vec![0.0; m],
        }
    }

    /// Total stored energy H(x), J (auxiliary states hold none).
    pub fn energy(&self, x: &[f64]) -> f64 {
        let g = &self.inner.graph;
        let mut h = 0.0;
        for (k, s) in self.states().iter().enumerate() {
            if let Some(node) = s.element {
                h += match &g.element(node).kind {
                    ElementKind::C(law) | ElementKind::I(law) => law.energy(x[k]),
                    _ => 0.0,
                };
            }
        }
        h
    }

    /// The state index of a storage element.
    pub fn state_of_element(&self, node: NodeId) -> Option<usize> {
        self.states().iter().position(|s| s.element == Some(node))
    }
}

/// Evaluates a [`Model`] without allocating.
///
/// ```
/// # use bondsim_engine::{BondGraph, StorageLaw};
/// let mut g = BondGraph::new();
/// let j = g.zero("node").unwrap();
/// let c = g.compliance("cap", StorageLaw::Linear(1.0 / 1e-3), "C").unwrap();
/// let src = g.sf("current", 2.0).unwrap();
/// g.bond(src, j).unwrap();
/// g.bond(j, c).unwrap();
/// let model = g.compile().unwrap();
/// let mut ev = model.evaluator();
/// let mut dx = [0.0];
/// ev.derivatives(0.0, &[0.0], &[], &mut dx);
/// assert_eq!(dx[0], 2.0); // q' = i
/// ```
pub struct Evaluator {
    model: Model,
    regs: Vec<f64>,
    scratch: Vec<f64>,
}

impl Evaluator {
    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Checks the lengths of the slices of one evaluation: `x` and the
    /// result must have `result_len` and the model's state count entries,
    /// `u` one per input. Inlined into every evaluation: three compares
    /// in the inner loop, the error built out of line.
    #[inline]
    fn check(
        &self,
        x: &[f64],
        u: &[f64],
        out: (&'static str, usize, usize),
    ) -> Result<(), ModelError> {
        let inner = &self.model.inner;
        let n = inner.eq.states.len();
        let m = inner.inputs.len();
        if x.len() == n && u.len() == m && out.1 == out.2 {
            Ok(())
        } else {
            Err(slice_length_error([
                ("x (states)", n, x.len()),
                ("u (inputs)", m, u.len()),
                out,
            ]))
        }
    }

    /// x' = f(t, x, u), with the slice lengths checked: `x` and `dx` must
    /// have [`Model::state_count`] entries, `u` one per input
    /// ([`Model::inputs`]); otherwise [`ModelError::SliceLength`] and `dx`
    /// is left alone. The check covers the interpreter and generated code
    /// alike.
    ///
    /// ```
    /// # use bondsim_engine::{BondGraph, StorageLaw, ModelError};
    /// let mut g = BondGraph::new();
    /// let f = g.se("F", 1.0).unwrap();
    /// let m = g.inertia("m", StorageLaw::inertance(2.0), "kg m/s").unwrap();
    /// g.bond(f, m).unwrap();
    /// let mut ev = g.compile().unwrap().evaluator();
    /// let mut dx = [0.0; 2];
    /// let err = ev.try_derivatives(0.0, &[0.0], &[], &mut dx).unwrap_err();
    /// assert!(matches!(err, ModelError::SliceLength { expected: 1, found: 2, .. }));
    /// ev.try_derivatives(0.0, &[0.0], &[], &mut dx[..1]).unwrap();
    /// assert_eq!(dx[0], 1.0);
    /// ```
    #[inline]
    pub fn try_derivatives(
        &mut self,
        t: f64,
        x: &[f64],
        u: &[f64],
        dx: &mut [f64],
    ) -> Result<(), ModelError> {
        let n = self.model.inner.eq.states.len();
        self.check(x, u, ("dx (derivatives)", n, dx.len()))?;
        self.derivatives_unchecked(t, x, u, dx);
        Ok(())
    }

    /// y(t, x, u) with the slice lengths checked (`y` one entry per
    /// output), as [`try_derivatives`](Self::try_derivatives).
    #[inline]
    pub fn try_outputs(
        &mut self,
        t: f64,
        x: &[f64],
        u: &[f64],
        y: &mut [f64],
    ) -> Result<(), ModelError> {
        let m = self.model.inner.outputs.len();
        self.check(x, u, ("y (outputs)", m, y.len()))?;
        self.outputs_unchecked(t, x, u, y);
        Ok(())
    }

    /// x' = f(t, x, u). `x` has [`Model::state_count`] entries, `u`
    /// [`Model::inputs`]`.len()`, `dx` the same as `x`.
    ///
    /// # Panics
    ///
    /// If a slice has the wrong length (the message names which); use
    /// [`try_derivatives`](Self::try_derivatives) for an error instead.
    #[inline]
    pub fn derivatives(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        if let Err(e) = self.try_derivatives(t, x, u, dx) {
            panic!("Evaluator::derivatives: {e}");
        }
    }

    #[inline]
    fn derivatives_unchecked(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        if let Some(n) = self
            .model
            .native
            .as_ref()
            .and_then(|n| n.derivatives.as_ref())
        {
            n.call(&self.model.inner.rhs, t, x, u, dx);
            return;
        }
        self.derivatives_interpreted(t, x, u, dx);
    }

    /// x' = f(t, x, u) by the tape interpreter, even when a generated
    /// function is attached (for checking one against the other).
    ///
    /// # Panics
    ///
    /// If a slice has the wrong length.
    pub fn derivatives_interpreted(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let n = self.model.inner.eq.states.len();
        if let Err(e) = self.check(x, u, ("dx (derivatives)", n, dx.len())) {
            panic!("Evaluator::derivatives_interpreted: {e}");
        }
        let p = &self.model.inner.rhs;
        p.run(t, x, u, &mut self.regs, &mut self.scratch);
        for (d, (r, k)) in dx.iter_mut().zip(&p.roots) {
            *d = k * self.regs[*r as usize];
        }
    }

    /// y(t, x, u), in [`Model::outputs`] order.
    ///
    /// # Panics
    ///
    /// If a slice has the wrong length; see [`try_outputs`](Self::try_outputs).
    #[inline]
    pub fn outputs(&mut self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        if let Err(e) = self.try_outputs(t, x, u, y) {
            panic!("Evaluator::outputs: {e}");
        }
    }

    #[inline]
    fn outputs_unchecked(&mut self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        if let Some(n) = self.model.native.as_ref().and_then(|n| n.outputs.as_ref()) {
            n.call(&self.model.inner.out, t, x, u, y);
            return;
        }
        self.outputs_interpreted(t, x, u, y);
    }

    /// y(t, x, u) by the tape interpreter, even when a generated function
    /// is attached.
    pub fn outputs_interpreted(&mut self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        let m = self.model.inner.outputs.len();
        if let Err(e) = self.check(x, u, ("y (outputs)", m, y.len())) {
            panic!("Evaluator::outputs_interpreted: {e}");
        }
        let p = &self.model.inner.out;
        p.run(t, x, u, &mut self.regs, &mut self.scratch);
        for (d, (r, k)) in y.iter_mut().zip(&p.roots) {
            *d = k * self.regs[*r as usize];
        }
    }

    /// Every bond's (effort, flow), in bond order.
    pub fn bond_values(&mut self, t: f64, x: &[f64], u: &[f64]) -> Vec<(f64, f64)> {
        let p = self.model.inner.all_tape();
        // Sized for the other two tapes at first (see `Model::evaluator`).
        if self.regs.len() < p.n_regs {
            self.regs.resize(p.n_regs, 0.0);
        }
        if self.scratch.len() < p.max_args {
            self.scratch.resize(p.max_args, 0.0);
        }
        p.run(t, x, u, &mut self.regs, &mut self.scratch);
        let nb = self.model.inner.graph.bond_count();
        (0..nb)
            .map(|i| (p.root(&self.regs, 2 * i), p.root(&self.regs, 2 * i + 1)))
            .collect()
    }

    /// Power delivered by each source and dissipated by each R, and dH/dt.
    pub fn power_balance(&mut self, t: f64, x: &[f64], u: &[f64]) -> PowerBalance {
        let bv = self.bond_values(t, x, u);
        let inner = &self.model.inner;
        let g = &inner.graph;
        let p = inner.all_tape();
        let nb = g.bond_count();
        let mut out = PowerBalance::default();
        for (id, el) in g.elements() {
            if let ElementKind::RField { .. } = el.kind {
                let p: f64 = g
                    .bonds_at(id)
                    .map(|(b, bond)| bond.sign_at(id) * bv[b.index()].0 * bv[b.index()].1)
                    .sum();
                out.dissipation.push((el.name.clone(), p));
                continue;
            }
            let Some((b, bond)) = g.bonds_at(id).next() else {
                continue;
            };
            let (e, f) = bv[b.index()];
            let s = bond.sign_at(id);
            match &el.kind {
                ElementKind::Se(_) | ElementKind::Sf(_) => {
                    out.sources.push((el.name.clone(), -s * e * f))
                }
                ElementKind::R { .. } => out.dissipation.push((el.name.clone(), s * e * f)),
                _ => {}
            }
        }
        let mut rate = 0.0;
        for (k, st) in inner.eq.states.iter().enumerate() {
            let Some(node) = st.element else { continue };
            let dxk = p.root(&self.regs, 2 * nb + k);
            let grad = match &g.element(node).kind {
                ElementKind::C(law) | ElementKind::I(law) => law.output(x[k]),
                _ => 0.0,
            };
            rate += grad * dxk;
        }
        out.stored_rate = rate;
        out
    }
}

/// The error of the first of `checks` (what, expected, found) whose
/// lengths differ ([`Evaluator`]'s slice check, out of the inner loop).
#[cold]
#[inline(never)]
fn slice_length_error(checks: [(&'static str, usize, usize); 3]) -> ModelError {
    let (what, expected, found) = checks
        .into_iter()
        .find(|&(_, e, f)| e != f)
        .unwrap_or(checks[2]); // not reached: the caller found a difference
    ModelError::SliceLength {
        what,
        expected,
        found,
    }
}
