//! The compiled evaluator: the equation set, ordered and folded into a flat
//! tape of operations over a register file.
//!
//! Compilation orders the quantities that a root set (state derivatives,
//! outputs, or every bond variable) needs, detects dependency cycles, and
//! folds every chain of linear relations (junction sums, TF and GY with
//! constant moduli, linear C, I and R laws) into one linear combination of
//! *basis* registers: time, states, inputs, and the results of nonlinear
//! operations. Only nonlinear operations and the linear combinations that
//! feed them or the roots are emitted, so the tape is short and evaluating it
//! allocates nothing.

use rustc_hash::FxHashMap as HashMap;
use std::sync::Arc;

use crate::equations::{Def, EquationSet, Leaf, Q};
use crate::error::ModelError;
use crate::graph::BondGraph;
use crate::law::{RFieldFn, ResistorFn, SignalFn, StorageFn, VectorFn};

#[derive(Clone, Copy, Debug)]
pub(crate) enum Op {
    /// r[dst] = c + sum_k coef[k] * r[src[k]], k in start..start+len.
    Lin {
        dst: u32,
        start: u32,
        len: u32,
        c: f64,
    },
    /// r[dst] = k * r[a] * r[b].
    Mul { dst: u32, a: u32, b: u32, k: f64 },
    /// r[dst] = k * r[a] / r[b].
    Div { dst: u32, a: u32, b: u32, k: f64 },
    /// r[dst] = k * storage_law(r[x]).
    Storage { dst: u32, law: u32, x: u32, k: f64 },
    /// r[dst] = out_k * law(arg_k * r[arg]; r[mods...]).
    Resistor {
        dst: u32,
        law: u32,
        arg: u32,
        arg_k: f64,
        out_k: f64,
        start: u32,
        len: u32,
        conductance: bool,
    },
    /// r[dst] = f(r[args...]).
    Func {
        dst: u32,
        f: u32,
        start: u32,
        len: u32,
    },
    /// r[dst..dst+n] = vector function(r[args[start..start+len]]).
    Vector {
        dst: u32,
        f: u32,
        start: u32,
        len: u32,
        n: u32,
    },
    /// r[dst..dst+n] = field(r[args[start..start+n]]; r[args[start+n..start+n+m]]).
    Field {
        dst: u32,
        law: u32,
        start: u32,
        n: u32,
        m: u32,
    },
}

/// A compiled tape. Register layout: 0 = time, 1..=n_states = x,
/// then the inputs, then computed registers.
#[derive(Clone)]
pub(crate) struct Program {
    pub ops: Vec<Op>,
    /// Terms (source register, coefficient) of the linear combinations.
    pub lin: Vec<(u32, f64)>,
    pub args: Vec<u32>,
    pub storage_laws: Vec<Arc<dyn StorageFn>>,
    pub resistor_laws: Vec<Arc<dyn ResistorFn>>,
    pub fns: Vec<Arc<dyn SignalFn>>,
    pub fields: Vec<Arc<dyn RFieldFn>>,
    pub vector_fns: Vec<Arc<dyn VectorFn>>,
    /// The numeric constants in the order generated code reads them.
    pub constants: Vec<f64>,
    pub n_regs: usize,
    pub max_args: usize,
    /// Register and scale of each root, in the order the roots were given:
    /// root = scale * r[register] (a root that is a scaled basis value needs
    /// no op of its own).
    pub roots: Vec<(u32, f64)>,
    pub n_states: usize,
    pub n_inputs: usize,
}

/// A linear combination `c + sum k * r[reg]` whose terms are the slice
/// `start..start + len` of the compiler's term pool (sorted by register,
/// no zero coefficient). One pool for every quantity instead of a vector
/// each: compiling a 5000-element graph made three allocations a quantity.
#[derive(Clone, Copy)]
struct LinComb {
    start: u32,
    len: u32,
    c: f64,
}

/// Sums the terms of each register of `acc` into `out`, in the order they
/// were added (as a map accumulating `0.0 + t1 + t2 ...` would), sorted by
/// register, zero sums left out.
fn merge_terms(acc: &mut [(u32, f64)], out: &mut Vec<(u32, f64)>) {
    // Stable: the terms of one register keep their order, so the sums are
    // bit for bit those of accumulating in term order.
    acc.sort_by_key(|(r, _)| *r);
    let mut i = 0;
    while i < acc.len() {
        let r = acc[i].0;
        let mut x = 0.0;
        while i < acc.len() && acc[i].0 == r {
            x += acc[i].1;
            i += 1;
        }
        if x != 0.0 {
            out.push((r, x));
        }
    }
}

struct Compiler<'a> {
    eq: &'a EquationSet,
    n_states: usize,
    n_inputs: usize,
    /// The linear combination of basis registers each visited quantity is.
    lc: Vec<Option<LinComb>>,
    /// The terms of every `lc` (append-only).
    pool: Vec<(u32, f64)>,
    /// Scratch for summing a definition's terms.
    acc: Vec<(u32, f64)>,
    materialized: Vec<Option<u32>>,
    /// First output register of each R field already evaluated.
    fields: HashMap<usize, u32>,
    /// How many non-alias consumers each quantity has (through chains of
    /// single-term aliases).
    uses: Vec<usize>,
    /// Vector functions already evaluated: (function, argument registers) ->
    /// first output register.
    vectors: HashMap<(usize, Vec<u32>), u32>,
    /// Products and quotients already on the tape.
    products: HashMap<(bool, u32, u32, u64), u32>,
    /// Linear combinations already on the tape, by their exact terms.
    emitted: HashMap<(Vec<(u32, u64)>, u64), u32>,
    p: Program,
}

impl<'a> Compiler<'a> {
    fn new_reg(&mut self) -> u32 {
        let r = self.p.n_regs as u32;
        self.p.n_regs += 1;
        r
    }

    fn terms(&self, lc: LinComb) -> &[(u32, f64)] {
        &self.pool[lc.start as usize..(lc.start + lc.len) as usize]
    }

    fn emit_lin(&mut self, lc: LinComb) -> u32 {
        let terms = &self.pool[lc.start as usize..(lc.start + lc.len) as usize];
        if terms.len() == 1 && terms[0].1 == 1.0 && lc.c == 0.0 {
            return terms[0].0;
        }
        // The same combination is often needed by several elements (the
        // common flow of a junction feeding several two-ports): emit it once.
        let key: (Vec<(u32, u64)>, u64) = (
            terms.iter().map(|(r, v)| (*r, v.to_bits())).collect(),
            lc.c.to_bits(),
        );
        if let Some(r) = self.emitted.get(&key) {
            return *r;
        }
        let dst = self.p.n_regs as u32;
        self.p.n_regs += 1;
        self.emitted.insert(key, dst);
        let start = self.p.lin.len() as u32;
        self.p.lin.extend_from_slice(terms);
        self.p.ops.push(Op::Lin {
            dst,
            start,
            len: lc.len,
            c: lc.c,
        });
        dst
    }

    fn reg_of(&mut self, q: Q) -> u32 {
        if let Some(r) = self.materialized[q] {
            return r;
        }
        let lc = self.lc[q].expect("ordered before use");
        let r = self.emit_lin(lc);
        self.materialized[q] = Some(r);
        r
    }

    /// The register and scale of `q` when it is a single scaled basis value
    /// (c * r with no constant): a consumer with a coefficient of its own
    /// absorbs c instead of needing a linear-combination op.
    fn scaled_reg(&mut self, q: Q) -> (u32, f64) {
        if let Some(r) = self.materialized[q] {
            return (r, 1.0);
        }
        let lc = self.lc[q].expect("ordered before use");
        if lc.len == 1 && lc.c == 0.0 {
            return self.pool[lc.start as usize];
        }
        (self.reg_of(q), 1.0)
    }

    fn basis(&mut self, q: Q, r: u32) {
        let start = self.pool.len() as u32;
        self.pool.push((r, 1.0));
        self.lc[q] = Some(LinComb {
            start,
            len: 1,
            c: 0.0,
        });
        self.materialized[q] = Some(r);
    }

    fn visit(&mut self, q: Q) {
        // Borrowed from the equation set, not from `self`.
        let eq = self.eq;
        match &eq.defs[q] {
            Def::Leaf(l) => {
                let r = match *l {
                    Leaf::Time => 0,
                    Leaf::State(k) => 1 + k as u32,
                    Leaf::Input(j) => 1 + (self.n_states + j) as u32,
                };
                self.basis(q, r);
            }
            Def::Lin(terms, c) => {
                let mut acc = std::mem::take(&mut self.acc);
                acc.clear();
                let mut cc = *c;
                for &(k, t) in terms {
                    let lc = self.lc[t].expect("ordered");
                    acc.extend(self.terms(lc).iter().map(|(r, v)| (*r, k * v)));
                    cc += k * lc.c;
                }
                let start = self.pool.len() as u32;
                merge_terms(&mut acc, &mut self.pool);
                self.acc = acc;
                let n_terms = self.pool.len() - start as usize;
                self.lc[q] = Some(LinComb {
                    start,
                    len: n_terms as u32,
                    c: cc,
                });
                // A combination of several terms that several consumers use
                // (a junction's common effort feeding the body's force and
                // moment sums, say) is cheaper computed once than expanded
                // into each consumer.
                // Cost model in multiply-adds: expanded, the terms are
                // repeated in every consumer; materialized, each consumer
                // reads one register and the op itself costs about four.
                let uses = self.uses[q];
                if uses >= 2 && n_terms * (uses - 1) > uses + 4 {
                    let r = self.reg_of(q);
                    self.basis(q, r);
                }
            }
            Def::Mul(a, b, k) | Def::Div(a, b, k) => {
                let is_mul = matches!(eq.defs[q], Def::Mul(..));
                let (ra, ca) = self.scaled_reg(*a);
                let (rb, cb) = self.scaled_reg(*b);
                let k = if is_mul { k * ca * cb } else { k * ca / cb };
                let key = (is_mul, ra, rb, k.to_bits());
                if let Some(r) = self.products.get(&key) {
                    let r = *r;
                    self.basis(q, r);
                    return;
                }
                let dst = self.new_reg();
                self.products.insert(key, dst);
                self.p.ops.push(if is_mul {
                    Op::Mul {
                        dst,
                        a: ra,
                        b: rb,
                        k,
                    }
                } else {
                    Op::Div {
                        dst,
                        a: ra,
                        b: rb,
                        k,
                    }
                });
                self.basis(q, dst);
            }
            Def::Storage { law, arg, k, .. } => {
                let x = self.reg_of(*arg);
                let dst = self.new_reg();
                let id = self.p.storage_laws.len() as u32;
                self.p.storage_laws.push(law.clone());
                self.p.ops.push(Op::Storage {
                    dst,
                    law: id,
                    x,
                    k: *k,
                });
                self.basis(q, dst);
            }
            Def::Resistor {
                law,
                arg,
                arg_k,
                out_k,
                mods,
                conductance,
                ..
            } => {
                let (ra, ca) = self.scaled_reg(*arg);
                let arg_k = arg_k * ca;
                let start = self.p.args.len() as u32;
                for m in mods {
                    let r = self.reg_of(*m);
                    self.p.args.push(r);
                }
                self.p.max_args = self.p.max_args.max(mods.len());
                let dst = self.new_reg();
                let id = self.p.resistor_laws.len() as u32;
                self.p.resistor_laws.push(law.clone());
                self.p.ops.push(Op::Resistor {
                    dst,
                    law: id,
                    arg: ra,
                    arg_k,
                    out_k: *out_k,
                    start,
                    len: mods.len() as u32,
                    conductance: *conductance,
                });
                self.basis(q, dst);
            }
            Def::Field {
                law,
                node,
                port,
                flows,
                mods,
            } => {
                let base = match self.fields.get(&node.index()) {
                    Some(b) => *b,
                    None => {
                        let mut regs: Vec<u32> = Vec::new();
                        for (s, q) in flows {
                            let lc = self.lc[*q].expect("ordered");
                            let start = self.pool.len() as u32;
                            for i in lc.start..lc.start + lc.len {
                                let (r, v) = self.pool[i as usize];
                                self.pool.push((r, v * s));
                            }
                            let scaled = LinComb {
                                start,
                                len: lc.len,
                                c: lc.c * s,
                            };
                            regs.push(self.emit_lin(scaled));
                        }
                        for m in mods {
                            regs.push(self.reg_of(*m));
                        }
                        let start = self.p.args.len() as u32;
                        self.p.args.extend(&regs);
                        self.p.max_args = self.p.max_args.max(regs.len());
                        let n = flows.len();
                        let dst = self.p.n_regs as u32;
                        self.p.n_regs += n;
                        let id = self.p.fields.len() as u32;
                        self.p.fields.push(law.clone());
                        self.p.ops.push(Op::Field {
                            dst,
                            law: id,
                            start,
                            n: n as u32,
                            m: mods.len() as u32,
                        });
                        self.fields.insert(node.index(), dst);
                        dst
                    }
                };
                self.basis(q, base + *port as u32);
            }
            Def::Component { f, args, index } => {
                let regs: Vec<u32> = args.iter().map(|m| self.reg_of(*m)).collect();
                // Identity of the block: the shared function object and its
                // arguments (the map is only looked up, never iterated).
                let key = (Arc::as_ptr(f) as *const () as usize, regs.clone());
                let base = match self.vectors.get(&key) {
                    Some(b) => *b,
                    None => {
                        let start = self.p.args.len() as u32;
                        self.p.args.extend(&regs);
                        self.p.max_args = self.p.max_args.max(regs.len());
                        let n = f.outputs();
                        let dst = self.p.n_regs as u32;
                        self.p.n_regs += n;
                        let id = self.p.vector_fns.len() as u32;
                        self.p.vector_fns.push(f.clone());
                        self.p.ops.push(Op::Vector {
                            dst,
                            f: id,
                            start,
                            len: regs.len() as u32,
                            n: n as u32,
                        });
                        self.vectors.insert(key, dst);
                        dst
                    }
                };
                self.basis(q, base + *index as u32);
            }
            Def::Func { f, args } => {
                let start = self.p.args.len() as u32;
                for m in args {
                    let r = self.reg_of(*m);
                    self.p.args.push(r);
                }
                self.p.max_args = self.p.max_args.max(args.len());
                let dst = self.new_reg();
                let id = self.p.fns.len() as u32;
                self.p.fns.push(f.clone());
                self.p.ops.push(Op::Func {
                    dst,
                    f: id,
                    start,
                    len: args.len() as u32,
                });
                self.basis(q, dst);
            }
        }
    }
}

/// Orders the quantities `roots` depend on (dependencies first), or reports
/// a cycle by name (names from `g`, the graph the equations came from).
pub(crate) fn order(eq: &EquationSet, g: &BondGraph, roots: &[Q]) -> Result<Vec<Q>, ModelError> {
    #[derive(Clone, Copy, PartialEq)]
    enum Mark {
        New,
        Open,
        Done,
    }
    let n = eq.defs.len();
    let mut mark = vec![Mark::New; n];
    let mut out = Vec::with_capacity(n);
    // Iterative DFS: (quantity, next dependency index).
    let mut stack: Vec<(Q, usize)> = Vec::new();
    for &root in roots {
        if mark[root] != Mark::New {
            continue;
        }
        mark[root] = Mark::Open;
        stack.push((root, 0));
        while let Some((q, i)) = stack.last_mut() {
            let def = &eq.defs[*q];
            if *i < def.dep_count() {
                let d = def.dep(*i);
                *i += 1;
                match mark[d] {
                    Mark::New => {
                        mark[d] = Mark::Open;
                        stack.push((d, 0));
                    }
                    Mark::Open => {
                        // A cycle: the open path from d to the top.
                        let pos = stack.iter().position(|(x, _)| *x == d).unwrap_or(0);
                        let mut names: Vec<String> =
                            stack[pos..].iter().map(|(x, _)| eq.name(g, *x)).collect();
                        names.push(eq.name(g, d));
                        return Err(ModelError::SignalLoop { names });
                    }
                    Mark::Done => {}
                }
            } else {
                let q = *q;
                mark[q] = Mark::Done;
                out.push(q);
                stack.pop();
            }
        }
    }
    Ok(out)
}

/// Compiles the tape computing `roots` (of the equations derived from `g`).
pub(crate) fn compile(eq: &EquationSet, g: &BondGraph, roots: &[Q]) -> Result<Program, ModelError> {
    let n_states = eq.states.len();
    let n_inputs = eq.inputs.len();
    let ordered = order(eq, g, roots)?;
    // Effective use counts, in reverse evaluation order: a single-term
    // linear definition passes its own uses on to its source.
    let mut uses = vec![0usize; eq.defs.len()];
    for &r in roots {
        uses[r] += 1;
    }
    for &q in ordered.iter().rev() {
        match &eq.defs[q] {
            Def::Lin(t, _) if t.len() == 1 => uses[t[0].1] += uses[q].max(1),
            d => {
                for dep in d.deps() {
                    uses[dep] += 1;
                }
            }
        }
    }
    let mut c = Compiler {
        uses,
        eq,
        n_states,
        n_inputs,
        lc: vec![None; eq.defs.len()],
        pool: Vec::with_capacity(2 * eq.defs.len()),
        acc: Vec::new(),
        materialized: vec![None; eq.defs.len()],
        fields: HashMap::default(),
        emitted: HashMap::default(),
        products: HashMap::default(),
        vectors: HashMap::default(),
        p: Program {
            ops: Vec::new(),
            lin: Vec::new(),
            args: Vec::new(),
            storage_laws: Vec::new(),
            resistor_laws: Vec::new(),
            fns: Vec::new(),
            fields: Vec::new(),
            vector_fns: Vec::new(),
            constants: Vec::new(),
            n_regs: 1 + n_states + n_inputs,
            max_args: 0,
            roots: Vec::new(),
            n_states,
            n_inputs,
        },
    };
    for q in ordered {
        c.visit(q);
    }
    let mut root_regs = Vec::with_capacity(roots.len());
    for &r in roots {
        root_regs.push(c.scaled_reg(r));
    }
    c.p.roots = root_regs;
    let _ = c.n_inputs;
    c.p.check();
    let mut constants = Vec::new();
    c.p.visit_constants(|k| constants.push(k));
    c.p.constants = constants;
    Ok(c.p)
}

impl Program {
    /// Checks every index on the tape against the register file and the
    /// side tables. `run` relies on this for its unchecked loads, so it is
    /// called once at the end of [`compile`]; a failure is a compiler bug.
    fn check(&self) {
        let n = self.n_regs;
        let reg = |r: u32| assert!((r as usize) < n, "register {r} out of {n}");
        let args = |s: u32, l: u32| {
            assert!((s + l) as usize <= self.args.len());
            assert!(l as usize <= self.max_args);
            for r in &self.args[s as usize..(s + l) as usize] {
                reg(*r);
            }
        };
        for op in &self.ops {
            match *op {
                Op::Lin {
                    dst, start, len, ..
                } => {
                    reg(dst);
                    assert!((start + len) as usize <= self.lin.len());
                    for (r, _) in &self.lin[start as usize..(start + len) as usize] {
                        reg(*r);
                    }
                }
                Op::Mul { dst, a, b, .. } | Op::Div { dst, a, b, .. } => {
                    reg(dst);
                    reg(a);
                    reg(b);
                }
                Op::Storage { dst, law, x, .. } => {
                    reg(dst);
                    reg(x);
                    assert!((law as usize) < self.storage_laws.len());
                }
                Op::Resistor {
                    dst,
                    law,
                    arg,
                    start,
                    len,
                    ..
                } => {
                    reg(dst);
                    reg(arg);
                    args(start, len);
                    assert!((law as usize) < self.resistor_laws.len());
                }
                Op::Vector {
                    dst,
                    f,
                    start,
                    len,
                    n: k,
                } => {
                    assert!(((dst + k) as usize) <= n);
                    args(start, len);
                    assert!((f as usize) < self.vector_fns.len());
                }
                Op::Field {
                    dst,
                    law,
                    start,
                    n: k,
                    m,
                } => {
                    assert!(((dst + k) as usize) <= n);
                    args(start, k + m);
                    assert!((law as usize) < self.fields.len());
                }
                Op::Func { dst, f, start, len } => {
                    reg(dst);
                    args(start, len);
                    assert!((f as usize) < self.fns.len());
                }
            }
        }
        for (r, _) in &self.roots {
            reg(*r);
        }
        assert!(1 + self.n_states + self.n_inputs <= n);
    }

    /// Runs the tape.
    ///
    /// # Panics
    ///
    /// If `x` is shorter than the state vector, `u` than the input vector,
    /// or the buffers than the program needs.
    #[inline]
    pub(crate) fn run(&self, t: f64, x: &[f64], u: &[f64], regs: &mut [f64], scratch: &mut [f64]) {
        assert!(regs.len() >= self.n_regs && scratch.len() >= self.max_args);
        regs[0] = t;
        regs[1..1 + self.n_states].copy_from_slice(&x[..self.n_states]);
        regs[1 + self.n_states..1 + self.n_states + self.n_inputs]
            .copy_from_slice(&u[..self.n_inputs]);
        let regs = &mut regs[..self.n_regs];
        // SAFETY (all unchecked accesses below): `check` verified at compile
        // time that every register index on the tape is < n_regs, every
        // argument range lies inside `args` and is no longer than
        // `max_args`, every linear-term range lies inside `lin`, and every
        // law index is valid; `regs` has n_regs entries and `scratch` at
        // least max_args (asserted above).
        macro_rules! r {
            ($i:expr) => {
                unsafe { *regs.get_unchecked($i as usize) }
            };
        }
        macro_rules! w {
            ($i:expr, $v:expr) => {{
                let v = $v;
                unsafe { *regs.get_unchecked_mut($i as usize) = v }
            }};
        }
        let gather = |regs: &[f64], scratch: &mut [f64], s: u32, l: u32| {
            let idx = unsafe { self.args.get_unchecked(s as usize..(s + l) as usize) };
            for (slot, r) in scratch.iter_mut().zip(idx) {
                *slot = unsafe { *regs.get_unchecked(*r as usize) };
            }
        };
        for op in &self.ops {
            match *op {
                Op::Lin { dst, start, len, c } => {
                    let terms = unsafe {
                        self.lin
                            .get_unchecked(start as usize..(start + len) as usize)
                    };
                    // Four partial sums: a single running sum would make
                    // every term wait for the previous add.
                    let mut acc = [0.0f64; 4];
                    let mut chunks = terms.chunks_exact(4);
                    for ch in &mut chunks {
                        acc[0] += ch[0].1 * r!(ch[0].0);
                        acc[1] += ch[1].1 * r!(ch[1].0);
                        acc[2] += ch[2].1 * r!(ch[2].0);
                        acc[3] += ch[3].1 * r!(ch[3].0);
                    }
                    for (i, (src, k)) in chunks.remainder().iter().enumerate() {
                        acc[i] += k * r!(*src);
                    }
                    w!(dst, c + ((acc[0] + acc[1]) + (acc[2] + acc[3])));
                }
                Op::Mul { dst, a, b, k } => w!(dst, k * r!(a) * r!(b)),
                Op::Div { dst, a, b, k } => w!(dst, k * r!(a) / r!(b)),
                Op::Storage { dst, law, x, k } => {
                    let law = unsafe { self.storage_laws.get_unchecked(law as usize) };
                    w!(dst, k * law.output(r!(x)));
                }
                Op::Resistor {
                    dst,
                    law,
                    arg,
                    arg_k,
                    out_k,
                    start,
                    len,
                    conductance,
                } => {
                    gather(regs, scratch, start, len);
                    let m = &scratch[..len as usize];
                    let v = arg_k * r!(arg);
                    let law = unsafe { self.resistor_laws.get_unchecked(law as usize) };
                    let out = if conductance {
                        law.flow(v, m)
                    } else {
                        law.effort(v, m)
                    };
                    w!(dst, out_k * out);
                }
                Op::Vector {
                    dst,
                    f,
                    start,
                    len,
                    n,
                } => {
                    gather(regs, scratch, start, len);
                    let f = unsafe { self.vector_fns.get_unchecked(f as usize) };
                    let d = dst as usize;
                    f.eval(&scratch[..len as usize], &mut regs[d..d + n as usize]);
                }
                Op::Field {
                    dst,
                    law,
                    start,
                    n,
                    m,
                } => {
                    gather(regs, scratch, start, n + m);
                    let (flows, mods) = scratch[..(n + m) as usize].split_at(n as usize);
                    let law = unsafe { self.fields.get_unchecked(law as usize) };
                    let d = dst as usize;
                    law.efforts(flows, mods, &mut regs[d..d + n as usize]);
                }
                Op::Func { dst, f, start, len } => {
                    gather(regs, scratch, start, len);
                    let f = unsafe { self.fns.get_unchecked(f as usize) };
                    w!(dst, f.eval(&scratch[..len as usize]));
                }
            }
        }
    }

    /// The tape as text, one operation a line (registers as `r<n>`).
    pub(crate) fn listing(&self) -> String {
        let mut out = String::new();
        for op in &self.ops {
            let line = match *op {
                Op::Lin { dst, start, len, c } => {
                    let t: Vec<String> = self.lin[start as usize..(start + len) as usize]
                        .iter()
                        .map(|(r, k)| format!("{k:.4}*r{r}"))
                        .collect();
                    format!("r{dst} = {c} + {}", t.join(" + "))
                }
                Op::Mul { dst, a, b, k } => format!("r{dst} = {k} * r{a} * r{b}"),
                Op::Div { dst, a, b, k } => format!("r{dst} = {k} * r{a} / r{b}"),
                Op::Storage { dst, law, x, k } => format!("r{dst} = {k} * storage{law}(r{x})"),
                Op::Resistor {
                    dst,
                    law,
                    arg,
                    arg_k,
                    out_k,
                    ..
                } => {
                    format!("r{dst} = {out_k} * resistor{law}({arg_k} * r{arg}, ...)")
                }
                Op::Field { dst, law, n, .. } => {
                    format!("r{dst}..r{} = field{law}(...)", dst + n - 1)
                }
                Op::Vector { dst, f, n, .. } => {
                    format!("r{dst}..r{} = vector{f}(...)", dst + n - 1)
                }
                Op::Func { dst, f, start, len } => {
                    let a: Vec<String> = self.args[start as usize..(start + len) as usize]
                        .iter()
                        .map(|r| format!("r{r}"))
                        .collect();
                    format!("r{dst} = fn{f}({})", a.join(", "))
                }
            };
            out.push_str(&line);
            out.push('\n');
        }
        out
    }

    /// Counts of each operation kind, for diagnostics.
    pub(crate) fn histogram(&self) -> Vec<(&'static str, usize, usize)> {
        let mut v: Vec<(&'static str, usize, usize)> = Vec::new();
        for op in &self.ops {
            let (name, w) = match op {
                Op::Lin { len, .. } => ("lin", *len as usize),
                Op::Mul { .. } => ("mul", 1),
                Op::Div { .. } => ("div", 1),
                Op::Storage { .. } => ("storage", 1),
                Op::Resistor { .. } => ("resistor", 1),
                Op::Func { .. } => ("function", 1),
                Op::Field { .. } => ("field", 1),
                Op::Vector { .. } => ("vector", 1),
            };
            match v.iter_mut().find(|(n, _, _)| *n == name) {
                Some(e) => {
                    e.1 += 1;
                    e.2 += w;
                }
                None => v.push((name, 1, w)),
            }
        }
        v
    }

    /// The value of root `k` after [`run`](Self::run).
    #[inline]
    pub(crate) fn root(&self, regs: &[f64], k: usize) -> f64 {
        let (r, scale) = self.roots[k];
        scale * regs[r as usize]
    }

    /// Number of operations on the tape.
    pub(crate) fn op_count(&self) -> usize {
        self.ops.len()
    }
}
