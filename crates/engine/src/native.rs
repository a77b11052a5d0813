//! Ahead-of-time compilation of a model's derivative tape to Rust source.
//!
//! The interpreter in `program.rs` evaluates any model. For a model that is
//! run millions of times with a fixed structure and fixed linear
//! coefficients (a product's default vehicle, say), the same tape can be
//! written out as straight-line Rust, compiled with the application, and
//! attached to the model with [`Model::with_native`]: the evaluator then
//! calls the compiled function instead of interpreting the tape. This is
//! what 20-sim's C-code export does for its models.
//!
//! Two kinds of code ([`Constants`]): with the tape's numeric constants
//! inlined as literals (fastest; valid for one parameter set, carrying the
//! [`Model::exact_fingerprint`]), or reading them from [`Laws::constants`]
//! (valid for every model of the same structure whatever its parameter
//! values, carrying the structural [`Model::fingerprint`]: every operation,
//! register, law and argument index). Either way the nonlinear laws are
//! called through [`Laws`], so their parameters may differ.
//! [`Model::with_native`] attaches code only to a model whose fingerprint
//! matches, so a model whose structure differs (a parameter that removes an
//! element, a coefficient that folds to zero) silently keeps the
//! interpreter.
//!
//! A law that names its concrete type ([`StorageFn::rust_type`] and the
//! like) is called by that type, not through its trait object, so the
//! compiler inlines it into the generated code: no indirect call, no
//! arguments passed through memory, no spilling of the caller's live
//! values around the call. The generated file then also has a function
//! that takes those laws from a model by downcasting them once, when the
//! code is attached ([`Model::with_native_code`]); a model whose law has
//! another type keeps the interpreter. The law's own code runs either
//! way, so the results are the same to the bit.
//! The generated code reproduces the interpreter's arithmetic exactly (the
//! same operations, each with its terms in the same order), so both give
//! bit-identical results. It evaluates the operations in another order than
//! the tape (`Program::schedule`): the calls first, each value as late as
//! possible, so that little is live across a call. That relies on every law
//! being a function of its arguments only (no state that a call changes),
//! as repeatable evaluations rely on anyway; a law whose result nothing
//! reads is not called.

use std::any::Any;
use std::fmt::Write as _;
use std::sync::Arc;

use crate::law::{RFieldFn, ResistorFn, SignalFn, StorageFn, VectorFn};
use crate::model::Model;
use crate::program::{Op, Program};

/// The nonlinear laws of a compiled model, in tape order, for generated
/// code to call.
pub struct Laws<'a> {
    /// Storage laws.
    pub storage: &'a [Arc<dyn StorageFn>],
    /// Resistor laws.
    pub resistors: &'a [Arc<dyn ResistorFn>],
    /// R-field laws.
    pub fields: &'a [Arc<dyn RFieldFn>],
    /// Signal functions.
    pub functions: &'a [Arc<dyn SignalFn>],
    /// Vector functions.
    pub vectors: &'a [Arc<dyn VectorFn>],
    /// The tape's numeric constants (linear coefficients, scales, offsets),
    /// in the order the generated code reads them.
    pub constants: &'a [f64],
    /// The laws generated code calls by their concrete types, as its
    /// [`PrepareFn`] made them when the code was attached (`None` when the
    /// code has none).
    pub prepared: Option<&'a (dyn Any + Send + Sync)>,
}

/// How generated code gets the tape's numeric constants.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Constants {
    /// As literals: the fastest code, valid for exactly one parameter set
    /// (attached by the exact fingerprint).
    Inline,
    /// Read from [`Laws::constants`]: valid for every model of the same
    /// structure whatever its parameter values (attached by the structural
    /// fingerprint), a little slower.
    Table,
}

/// A generated derivative function: `dx = f(t, x, u)` with the model's laws.
pub type NativeFn = fn(&Laws<'_>, f64, &[f64], &[f64], &mut [f64]);

/// A generated function that takes the laws a [`NativeFn`] calls by their
/// concrete types from a model's laws ([`Laws::prepared`] is `None`
/// then), or `None` if one of them has another type.
pub type PrepareFn = fn(&Laws<'_>) -> Option<Arc<dyn Any + Send + Sync>>;

/// Everything a generated file provides, as its constant `CODE`, for
/// [`Model::with_native_code`].
#[derive(Clone, Copy)]
pub struct NativeCode {
    /// The fingerprint of the derivative tape (exact or structural).
    pub fingerprint: u64,
    /// `dx = f(t, x, u)`.
    pub derivatives: NativeFn,
    /// Its typed laws, if it calls any by type.
    pub derivatives_laws: Option<PrepareFn>,
    /// The fingerprint of the output tape.
    pub outputs_fingerprint: u64,
    /// `y = g(t, x, u)`.
    pub outputs: NativeFn,
    /// Its typed laws, if it calls any by type.
    pub outputs_laws: Option<PrepareFn>,
}

/// `law` as its concrete type `T`, or `None`: what a generated
/// [`PrepareFn`] calls for each typed law (a law trait object coerces to
/// the argument).
pub fn typed_law<T: Any + Send + Sync>(law: Arc<dyn Any + Send + Sync>) -> Option<Arc<T>> {
    law.downcast().ok()
}

/// One attached generated function and the typed laws it was given.
#[derive(Clone)]
pub(crate) struct NativeTape {
    pub f: NativeFn,
    pub laws: Option<Arc<dyn Any + Send + Sync>>,
}

/// The attached native functions.
#[derive(Clone, Default)]
pub(crate) struct Native {
    pub derivatives: Option<NativeTape>,
    pub outputs: Option<NativeTape>,
}

impl NativeTape {
    /// Calls the function with `program`'s laws.
    #[inline]
    pub(crate) fn call(&self, program: &Program, t: f64, x: &[f64], u: &[f64], out: &mut [f64]) {
        let mut laws = program.laws();
        laws.prepared = self.laws.as_deref();
        (self.f)(&laws, t, x, u, out);
    }
}

/// Which of a tape's laws generated code calls by type: (field name in
/// the typed-laws struct, its Rust type) per law, by kind.
struct TypedLaws {
    storage: Vec<Option<&'static str>>,
    resistors: Vec<Option<&'static str>>,
    fields: Vec<Option<&'static str>>,
    functions: Vec<Option<&'static str>>,
    vectors: Vec<Option<&'static str>>,
}

impl TypedLaws {
    /// (kind, index, field name, type) of every typed law.
    fn list(&self) -> Vec<(&'static str, usize, String, &'static str)> {
        let mut v = Vec::new();
        for (kind, laws) in [
            ("storage", &self.storage),
            ("resistors", &self.resistors),
            ("fields", &self.fields),
            ("functions", &self.functions),
            ("vectors", &self.vectors),
        ] {
            for (i, t) in laws.iter().enumerate() {
                if let Some(t) = t {
                    v.push((kind, i, format!("{kind}{i}"), *t));
                }
            }
        }
        v
    }
}

impl Program {
    pub(crate) fn laws(&self) -> Laws<'_> {
        Laws {
            storage: &self.storage_laws,
            resistors: &self.resistor_laws,
            fields: &self.fields,
            functions: &self.fns,
            vectors: &self.vector_fns,
            constants: &self.constants,
            prepared: None,
        }
    }

    fn typed_laws(&self) -> TypedLaws {
        TypedLaws {
            storage: self.storage_laws.iter().map(|l| l.rust_type()).collect(),
            resistors: self.resistor_laws.iter().map(|l| l.rust_type()).collect(),
            fields: self.fields.iter().map(|l| l.rust_type()).collect(),
            functions: self.fns.iter().map(|l| l.rust_type()).collect(),
            vectors: self.vector_fns.iter().map(|l| l.rust_type()).collect(),
        }
    }

    /// Calls `push` with every numeric constant of the tape, in the order
    /// [`Program::rust_body`] refers to them.
    pub(crate) fn visit_constants(&self, mut push: impl FnMut(f64)) {
        for op in &self.ops {
            match *op {
                Op::Lin { start, len, c, .. } => {
                    for (_, k) in &self.lin[start as usize..(start + len) as usize] {
                        push(*k);
                    }
                    push(c);
                }
                Op::Mul { k, .. } | Op::Div { k, .. } | Op::Storage { k, .. } => push(k),
                Op::Resistor { arg_k, out_k, .. } => {
                    push(out_k);
                    push(arg_k);
                }
                Op::Field { .. } | Op::Func { .. } | Op::Vector { .. } => {}
            }
        }
        for (_, k) in &self.roots {
            push(*k);
        }
    }

    /// FNV-1a over the tape's structure: every operation, register, law
    /// and argument index, but not the values of its numeric constants
    /// (the generated code reads those from [`Laws::constants`]).
    pub(crate) fn fingerprint(&self) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut put = |v: u64| {
            for b in v.to_le_bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        };
        put(self.n_regs as u64);
        put(self.n_states as u64);
        put(self.n_inputs as u64);
        for op in &self.ops {
            match *op {
                Op::Lin {
                    dst, start, len, ..
                } => {
                    put(1);
                    put(dst as u64);
                    put(len as u64);
                    for (r, _) in &self.lin[start as usize..(start + len) as usize] {
                        put(*r as u64);
                    }
                }
                Op::Mul { dst, a, b, .. } | Op::Div { dst, a, b, .. } => {
                    put(if matches!(op, Op::Mul { .. }) { 2 } else { 3 });
                    put(dst as u64);
                    put(a as u64);
                    put(b as u64);
                }
                Op::Storage { dst, law, x, .. } => {
                    put(4);
                    put(dst as u64);
                    put(law as u64);
                    put(x as u64);
                }
                Op::Resistor {
                    dst,
                    law,
                    arg,
                    start,
                    len,
                    conductance,
                    ..
                } => {
                    put(5);
                    put(dst as u64);
                    put(law as u64);
                    put(arg as u64);
                    put(conductance as u64);
                    for r in &self.args[start as usize..(start + len) as usize] {
                        put(*r as u64);
                    }
                }
                Op::Field {
                    dst,
                    law,
                    start,
                    n,
                    m,
                } => {
                    put(6);
                    put(dst as u64);
                    put(law as u64);
                    put(n as u64);
                    for r in &self.args[start as usize..(start + n + m) as usize] {
                        put(*r as u64);
                    }
                }
                Op::Func { dst, f, start, len } => {
                    put(7);
                    put(dst as u64);
                    put(f as u64);
                    for r in &self.args[start as usize..(start + len) as usize] {
                        put(*r as u64);
                    }
                }
                Op::Vector {
                    dst,
                    f,
                    start,
                    len,
                    n,
                } => {
                    put(8);
                    put(dst as u64);
                    put(f as u64);
                    put(n as u64);
                    for r in &self.args[start as usize..(start + len) as usize] {
                        put(*r as u64);
                    }
                }
            }
        }
        for (r, _) in &self.roots {
            put(*r as u64);
        }
        h
    }

    /// The structural fingerprint combined with the bits of every constant:
    /// equal only for tapes with the same arithmetic to the last bit.
    pub(crate) fn exact_fingerprint(&self) -> u64 {
        let mut h = self.fingerprint() ^ 0x9e37_79b9_7f4a_7c15;
        self.visit_constants(|k| {
            for b in k.to_bits().to_le_bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        });
        h
    }

    /// The tape as the body of a Rust function.
    pub(crate) fn rust_body(&self, inline: bool) -> String {
        let typed = self.typed_laws();
        // A law call: by type (`Trait::method(&*p.kindI, ...)`) or through
        // the trait object (`laws.kind[I].method(...)`).
        let call = |kind: &str,
                    types: &[Option<&'static str>],
                    i: u32,
                    tr: &str,
                    method: &str,
                    a: String| match types[i as usize] {
            Some(_) => format!("bondsim_engine::{tr}::{method}(&*p.{kind}{i}, {a})"),
            None => format!("laws.{kind}[{i}].{method}({a})"),
        };
        let next = std::cell::Cell::new(0usize);
        let f = |v: f64| {
            if inline {
                return format!("{v:?}_f64");
            }
            let i = next.get();
            next.set(i + 1);
            format!("k[{i}]")
        };
        let r = |i: u32| format!("r{i}");
        let args = |s: u32, l: u32| -> String {
            self.args[s as usize..(s + l) as usize]
                .iter()
                .map(|a| r(*a))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut s = String::new();
        if !inline {
            let mut n_consts = 0usize;
            self.visit_constants(|_| n_consts += 1);
            let _ = writeln!(
                s,
                "    let k: &[f64; {n_consts}] = laws.constants.try_into().expect(\"the tape's {n_consts} constants\");"
            );
        }
        // The inputs' lines (`r0 = t`, then x, then u), each written where
        // it is first needed (see `schedule`).
        let mut inputs = vec![String::from("    let r0 = t;\n")];
        for i in 0..self.n_states {
            inputs.push(format!("    let r{} = x[{i}];\n", 1 + i));
        }
        for j in 0..self.n_inputs {
            inputs.push(format!("    let r{} = u[{j}];\n", 1 + self.n_states + j));
        }
        // Each operation's lines, written in tape order (the order in which
        // `f` numbers the table's constants), emitted in `schedule`'s order.
        let mut lines = Vec::with_capacity(self.ops.len());
        for op in &self.ops {
            let mut s = String::new();
            match *op {
                Op::Lin { dst, start, len, c } => {
                    let terms = &self.lin[start as usize..(start + len) as usize];
                    if inline && c.to_bits() != (-0.0f64).to_bits() {
                        let _ = writeln!(s, "    let {} = {};", r(dst), inline_lin(terms, c));
                    } else {
                        // The interpreter's order: four partial sums over
                        // chunks of four, the remainder into the first
                        // partial sums.
                        let mut acc = [
                            String::from("0.0_f64"),
                            "0.0_f64".into(),
                            "0.0_f64".into(),
                            "0.0_f64".into(),
                        ];
                        let full = terms.len() / 4 * 4;
                        for (i, (src, k)) in terms.iter().enumerate() {
                            let lane = if i < full { i % 4 } else { i - full };
                            acc[lane] = format!("({} + {} * {})", acc[lane], f(*k), r(*src));
                        }
                        let _ = writeln!(
                            s,
                            "    let {} = {} + (({} + {}) + ({} + {}));",
                            r(dst),
                            f(c),
                            acc[0],
                            acc[1],
                            acc[2],
                            acc[3]
                        );
                    }
                }
                Op::Mul { dst, a, b, k } => {
                    let ka = scaled(inline, k, &r(a), &f);
                    let _ = writeln!(s, "    let {} = {ka} * {};", r(dst), r(b));
                }
                Op::Div { dst, a, b, k } => {
                    let ka = scaled(inline, k, &r(a), &f);
                    let _ = writeln!(s, "    let {} = {ka} / {};", r(dst), r(b));
                }
                Op::Storage { dst, law, x, k } => {
                    let call = call("storage", &typed.storage, law, "StorageFn", "output", r(x));
                    let _ = writeln!(s, "    let {} = {};", r(dst), scaled(inline, k, &call, &f));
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
                    let method = if conductance { "flow" } else { "effort" };
                    // Constants in the interpreter's order: out_k, then arg_k.
                    let out = if inline { None } else { Some(f(out_k)) };
                    let argument = scaled(inline, arg_k, &r(arg), &f);
                    let call = call(
                        "resistors",
                        &typed.resistors,
                        law,
                        "ResistorFn",
                        method,
                        format!("{argument}, &[{}]", args(start, len)),
                    );
                    let text = match out {
                        Some(o) => format!("{o} * {call}"),
                        None => scaled(true, out_k, &call, &f),
                    };
                    let _ = writeln!(s, "    let {} = {text};", r(dst));
                }
                Op::Field {
                    dst,
                    law,
                    start,
                    n,
                    m,
                } => {
                    let _ = writeln!(s, "    let mut o{dst} = [0.0_f64; {n}];");
                    let c = call(
                        "fields",
                        &typed.fields,
                        law,
                        "RFieldFn",
                        "efforts",
                        format!(
                            "&[{}], &[{}], &mut o{dst}",
                            args(start, n),
                            args(start + n, m)
                        ),
                    );
                    let _ = writeln!(s, "    {c};");
                    for k in 0..n {
                        let _ = writeln!(s, "    let {} = o{dst}[{k}];", r(dst + k));
                    }
                }
                Op::Func {
                    dst,
                    f: id,
                    start,
                    len,
                } => {
                    let c = call(
                        "functions",
                        &typed.functions,
                        id,
                        "SignalFn",
                        "eval",
                        format!("&[{}]", args(start, len)),
                    );
                    let _ = writeln!(s, "    let {} = {c};", r(dst));
                }
                Op::Vector {
                    dst,
                    f: id,
                    start,
                    len,
                    n,
                } => {
                    let _ = writeln!(s, "    let mut o{dst} = [0.0_f64; {n}];");
                    let c = call(
                        "vectors",
                        &typed.vectors,
                        id,
                        "VectorFn",
                        "eval",
                        format!("&[{}], &mut o{dst}", args(start, len)),
                    );
                    let _ = writeln!(s, "    {c};");
                    for k in 0..n {
                        let _ = writeln!(s, "    let {} = o{dst}[{k}];", r(dst + k));
                    }
                }
            }
            lines.push(s);
        }
        let roots: Vec<String> = self
            .roots
            .iter()
            .enumerate()
            .map(|(i, (reg, k))| format!("    out[{i}] = {};\n", scaled(inline, *k, &r(*reg), &f)))
            .collect();
        for item in self.schedule(&typed) {
            s.push_str(match item {
                Item::Input(i) => &inputs[i],
                Item::Op(i) => &lines[i],
                Item::Root(i) => &roots[i],
            });
        }
        s
    }

    /// The registers operation `op` reads.
    fn sources(&self, op: &Op) -> Vec<u32> {
        let args =
            |start: u32, len: u32| self.args[start as usize..(start + len) as usize].to_vec();
        match *op {
            Op::Lin { start, len, .. } => self.lin[start as usize..(start + len) as usize]
                .iter()
                .map(|(r, _)| *r)
                .collect(),
            Op::Mul { a, b, .. } | Op::Div { a, b, .. } => vec![a, b],
            Op::Storage { x, .. } => vec![x],
            Op::Resistor {
                arg, start, len, ..
            } => {
                let mut v = vec![arg];
                v.extend(args(start, len));
                v
            }
            Op::Field { start, n, m, .. } => args(start, n + m),
            Op::Func { start, len, .. } | Op::Vector { start, len, .. } => args(start, len),
        }
    }

    /// The order in which the generated code evaluates the tape: every
    /// operation after the ones whose registers it reads, as in the tape,
    /// but each value computed as late as possible. The operations that
    /// stay calls in the compiled code (R fields, vector functions, laws
    /// called through their trait objects) come first, in tape order, each
    /// right after what its arguments need; then the roots in order, each
    /// right after the operations it needs that are not yet done, and each
    /// input read where it is first used.
    ///
    /// In the x86-64 System V ABI (Linux, macOS) every register that holds
    /// an `f64` is lost in a call (AArch64 and Windows keep a few), so
    /// whatever is live across a call is stored to the stack and loaded
    /// back. In the tape's order the arithmetic of
    /// the roots is spread among the calls, so most of it is live across
    /// some call; here only the calls' results and the values both a call
    /// and a root read are. The operations are pure functions of their
    /// registers and each is written as before (the same operations in
    /// the same order within it), so the order changes no result; an
    /// operation no call and no root needs is left out.
    fn schedule(&self, typed: &TypedLaws) -> Vec<Item> {
        let n_in = 1 + self.n_states + self.n_inputs;
        let mut def = vec![usize::MAX; self.n_regs.max(n_in)];
        for (i, op) in self.ops.iter().enumerate() {
            let n = match *op {
                Op::Field { n, .. } | Op::Vector { n, .. } => n,
                _ => 1,
            };
            let dst = dst_of(op);
            for k in dst..dst + n {
                def[k as usize] = i;
            }
        }
        let sources: Vec<Vec<u32>> = self.ops.iter().map(|op| self.sources(op)).collect();
        let mut input_done = vec![false; n_in];
        let mut op_done = vec![false; self.ops.len()];
        let mut order = Vec::with_capacity(n_in + self.ops.len() + self.roots.len());
        // An input read, or an operation done after a post-order
        // depth-first walk of what it reads (a stack, not recursion: a
        // tape can be deep).
        let mut need = |item: Item, order: &mut Vec<Item>| {
            let start = match item {
                Item::Input(reg) => {
                    if !input_done[reg] {
                        input_done[reg] = true;
                        order.push(Item::Input(reg));
                    }
                    return;
                }
                Item::Op(i) => i,
                Item::Root(_) => unreachable!("roots are written by the caller"),
            };
            let mut stack = vec![(start, 0usize)];
            while let Some((i, next)) = stack.last_mut() {
                let i = *i;
                if op_done[i] {
                    stack.pop();
                } else if let Some(&src) = sources[i].get(*next) {
                    *next += 1;
                    let src = src as usize;
                    if src < n_in {
                        if !input_done[src] {
                            input_done[src] = true;
                            order.push(Item::Input(src));
                        }
                    } else if !op_done[def[src]] {
                        stack.push((def[src], 0));
                    }
                } else {
                    stack.pop();
                    op_done[i] = true;
                    order.push(Item::Op(i));
                }
            }
        };
        let stays_a_call = |op: &Op| match *op {
            Op::Field { .. } | Op::Vector { .. } => true,
            Op::Storage { law, .. } => typed.storage[law as usize].is_none(),
            Op::Resistor { law, .. } => typed.resistors[law as usize].is_none(),
            Op::Func { f, .. } => typed.functions[f as usize].is_none(),
            Op::Lin { .. } | Op::Mul { .. } | Op::Div { .. } => false,
        };
        for (i, op) in self.ops.iter().enumerate() {
            if stays_a_call(op) {
                need(Item::Op(i), &mut order);
            }
        }
        for (i, (reg, _)) in self.roots.iter().enumerate() {
            let reg = *reg as usize;
            need(
                if reg < n_in {
                    Item::Input(reg)
                } else {
                    Item::Op(def[reg])
                },
                &mut order,
            );
            order.push(Item::Root(i));
        }
        order
    }
}

/// The first register operation `op` writes.
fn dst_of(op: &Op) -> u32 {
    match *op {
        Op::Lin { dst, .. }
        | Op::Mul { dst, .. }
        | Op::Div { dst, .. }
        | Op::Storage { dst, .. }
        | Op::Resistor { dst, .. }
        | Op::Func { dst, .. }
        | Op::Field { dst, .. }
        | Op::Vector { dst, .. } => dst,
    }
}

/// One piece of a generated function body, as [`Program::schedule`] orders
/// them.
enum Item {
    /// The line reading input register `i` (t, x or u).
    Input(usize),
    /// The lines of operation `i`.
    Op(usize),
    /// The line writing root `i`.
    Root(usize),
}

/// `k * x` as source: with constants inlined, a factor 1.0 is dropped and
/// -1.0 becomes a negation, both exact in IEEE arithmetic (including zeros,
/// infinities and NaN); otherwise the constant is written by `f`.
fn scaled(inline: bool, k: f64, x: &str, f: &dyn Fn(f64) -> String) -> String {
    if inline && k == 1.0 {
        x.to_string()
    } else if inline && k == -1.0 {
        format!("(-{x})")
    } else {
        format!("{} * {x}", f(k))
    }
}

/// A linear combination `c + sum k_i r_i` with its constants inlined, in
/// the interpreter's order (four partial sums over chunks of four, the
/// remainder into the first partial sums), without the work on zeros and
/// unit coefficients:
///
/// * a partial sum starts at its first term instead of `0.0 + term`, and
///   empty partial sums are left out. `0.0 + y` equals `y` except that
///   `y = -0.0` gives `+0.0`, and a sum of terms that differ only in the
///   sign of a zero differs at most in the sign of a zero result, so the
///   partial sums combined can differ from the interpreter's only in the
///   sign of a zero; the constant `c` is still added last (also when it is
///   `+0.0`, not when it is `-0.0`, where this is not used), which makes
///   that zero `+0.0` or gives `c` itself either way;
/// * `k * r` with `k = 1` is `r`, with `k = -1` a subtraction (`a + (-1 r)`
///   is `a - r` exactly).
///
/// The result is bit-identical to the interpreter's; the vehicle's tests
/// compare them at random states.
fn inline_lin(terms: &[(u32, f64)], c: f64) -> String {
    let mut acc: [Option<String>; 4] = [None, None, None, None];
    let full = terms.len() / 4 * 4;
    for (i, (src, k)) in terms.iter().enumerate() {
        let lane = if i < full { i % 4 } else { i - full };
        let x = format!("r{src}");
        let k = *k;
        acc[lane] = Some(match acc[lane].take() {
            None => scaled(true, k, &x, &|v| format!("{v:?}_f64")),
            Some(a) if k == -1.0 => format!("({a} - {x})"),
            Some(a) if k == 1.0 => format!("({a} + {x})"),
            Some(a) => format!("({a} + {k:?}_f64 * {x})"),
        });
    }
    let pair = |a: Option<String>, b: Option<String>| match (a, b) {
        (Some(a), Some(b)) => Some(format!("({a} + {b})")),
        (a, None) => a,
        (None, b) => b,
    };
    let [a0, a1, a2, a3] = acc;
    match pair(pair(a0, a1), pair(a2, a3)) {
        Some(sum) => format!("{c:?}_f64 + {sum}"),
        None => format!("{c:?}_f64 + 0.0_f64"),
    }
}

impl Model {
    /// A hash of the structure of the compiled derivative tape: equal for
    /// two models whose derivative arithmetic has the same shape (the same
    /// operations on the same registers), whatever the values of their
    /// coefficients and of their laws' parameters.
    pub fn fingerprint(&self) -> u64 {
        self.inner.rhs.fingerprint()
    }

    /// The structural fingerprint combined with every constant's bits: equal
    /// only for models whose derivative arithmetic is identical.
    pub fn exact_fingerprint(&self) -> u64 {
        self.inner.rhs.exact_fingerprint()
    }

    /// The same for the output tape.
    pub fn outputs_fingerprint(&self) -> u64 {
        self.inner.out.fingerprint()
    }

    /// The derivative and output tapes as Rust source: constants
    /// `FINGERPRINT` and `OUTPUTS_FINGERPRINT` and functions
    /// `pub fn derivatives(laws, t, x, u, dx)` and
    /// `pub fn outputs(laws, t, x, u, y)` with the [`NativeFn`] signature,
    /// to be compiled with the application and attached with
    /// [`Model::with_native`].
    pub fn rust_source(&self, constants: Constants) -> String {
        let inline = constants == Constants::Inline;
        let mut s = String::new();
        let mut prepare = Vec::new();
        for (name, p, fp, what, laws_type) in [
            (
                "derivatives",
                &self.inner.rhs,
                "FINGERPRINT",
                "x' = f(t, x, u)",
                "DerivativesLaws",
            ),
            (
                "outputs",
                &self.inner.out,
                "OUTPUTS_FINGERPRINT",
                "y = g(t, x, u)",
                "OutputsLaws",
            ),
        ] {
            let _ = writeln!(
                s,
                "/// {} fingerprint of the tape `{name}` was generated from.\npub const {fp}: u64 = {:#018x};\n",
                if inline { "Exact" } else { "Structural" },
                if inline {
                    p.exact_fingerprint()
                } else {
                    p.fingerprint()
                }
            );
            let typed = p.typed_laws().list();
            if !typed.is_empty() {
                let _ = writeln!(
                    s,
                    "/// The laws `{name}` calls by their types (inlined).\npub struct {laws_type} {{"
                );
                for (_, _, field, ty) in &typed {
                    let _ = writeln!(s, "    {field}: std::sync::Arc<{ty}>,");
                }
                let _ = writeln!(
                    s,
                    "}}\n\n/// The laws `{name}` calls by type, taken from a model's laws; `None` if one has another type.\npub fn {name}_laws(laws: &bondsim_engine::Laws<'_>) -> Option<std::sync::Arc<dyn std::any::Any + Send + Sync>> {{\n    Some(std::sync::Arc::new({laws_type} {{"
                );
                for (kind, i, field, _) in &typed {
                    let _ = writeln!(
                        s,
                        "        {field}: bondsim_engine::typed_law(laws.{kind}.get({i})?.clone())?,"
                    );
                }
                let _ = writeln!(s, "    }}))\n}}\n");
                prepare.push(format!("Some({name}_laws)"));
            } else {
                prepare.push("None".to_string());
            }
            let _ = writeln!(
                s,
                "/// {what}, generated from the compiled bond-graph tape.\n#[allow(unused_variables, unused_comparisons, clippy::all)]\n#[inline(never)]\npub fn {name}(laws: &bondsim_engine::Laws<'_>, t: f64, x: &[f64], u: &[f64], out: &mut [f64]) {{"
            );
            let _ = writeln!(
                s,
                "    assert!(x.len() >= {} && u.len() >= {} && out.len() >= {});",
                p.n_states,
                p.n_inputs,
                p.roots.len()
            );
            if !typed.is_empty() {
                let _ = writeln!(
                    s,
                    "    let p: &{laws_type} = laws.prepared.and_then(|p| p.downcast_ref()).expect(\"`{name}` calls its laws by type: attach it with `Model::with_native_code`\");"
                );
            }
            s.push_str(&p.rust_body(inline));
            s.push_str("}\n\n");
        }
        let _ = writeln!(
            s,
            "/// This file's code, for `Model::with_native_code`.\npub const CODE: bondsim_engine::NativeCode = bondsim_engine::NativeCode {{\n    fingerprint: FINGERPRINT,\n    derivatives,\n    derivatives_laws: {},\n    outputs_fingerprint: OUTPUTS_FINGERPRINT,\n    outputs,\n    outputs_laws: {},\n}};",
            prepare[0], prepare[1]
        );
        s
    }

    /// This model with generated functions attached: `derivatives` if
    /// `fingerprint` matches the model's structural fingerprint
    /// ([`Model::fingerprint`], code generated with [`Constants::Table`]) or
    /// its exact one ([`Model::exact_fingerprint`], code generated with
    /// [`Constants::Inline`]), `outputs` likewise; what does not match keeps
    /// the interpreter. Returns the model and whether the derivative
    /// function was attached.
    ///
    /// For code that calls no law by its type; code that does must be
    /// attached with [`Model::with_native_code`] (its functions panic
    /// otherwise).
    pub fn with_native(
        self,
        fingerprint: u64,
        derivatives: NativeFn,
        outputs_fingerprint: u64,
        outputs: NativeFn,
    ) -> (Model, bool) {
        self.with_native_code(&NativeCode {
            fingerprint,
            derivatives,
            derivatives_laws: None,
            outputs_fingerprint,
            outputs,
            outputs_laws: None,
        })
    }

    /// This model with a generated file's functions attached (its constant
    /// `CODE`), each if its fingerprint matches (as for
    /// [`Model::with_native`]) and the laws it calls by type have those
    /// types in this model; what does not match keeps the interpreter.
    /// Returns the model and whether the derivative function was attached.
    pub fn with_native_code(mut self, code: &NativeCode) -> (Model, bool) {
        let mut native = self.native.take().unwrap_or_default();
        let (rhs, out) = (&self.inner.rhs, &self.inner.out);
        let tape = |p: &Program, fp: u64, f: NativeFn, prepare: Option<PrepareFn>| {
            if fp != p.fingerprint() && fp != p.exact_fingerprint() {
                return None;
            }
            match prepare {
                None => Some(NativeTape { f, laws: None }),
                Some(prepare) => prepare(&p.laws()).map(|laws| NativeTape {
                    f,
                    laws: Some(laws),
                }),
            }
        };
        let derivatives = tape(
            rhs,
            code.fingerprint,
            code.derivatives,
            code.derivatives_laws,
        );
        let attached = derivatives.is_some();
        if attached {
            native.derivatives = derivatives;
        }
        if let Some(o) = tape(
            out,
            code.outputs_fingerprint,
            code.outputs,
            code.outputs_laws,
        ) {
            native.outputs = Some(o);
        }
        self.native = Some(native);
        (self, attached)
    }

    /// True if a generated derivative function is attached.
    pub fn has_native(&self) -> bool {
        self.native
            .as_ref()
            .is_some_and(|n| n.derivatives.is_some())
    }
}

#[cfg(test)]
mod tests {
    //! The arithmetic `inline_lin` relies on, checked numerically: the
    //! interpreter's linear combination and the simplified one the
    //! generated code evaluates give the same bits (NaN: both NaN) for
    //! terms that include zeros of both signs, unit coefficients and
    //! infinities.
    use proptest::prelude::*;

    /// As `Program::eval` does it.
    fn interpreter(terms: &[(f64, f64)], c: f64) -> f64 {
        let mut acc = [0.0f64; 4];
        let mut chunks = terms.chunks_exact(4);
        for ch in &mut chunks {
            for l in 0..4 {
                acc[l] += ch[l].0 * ch[l].1;
            }
        }
        for (i, (k, x)) in chunks.remainder().iter().enumerate() {
            acc[i] += k * x;
        }
        c + ((acc[0] + acc[1]) + (acc[2] + acc[3]))
    }

    /// As the source written by `inline_lin` evaluates.
    fn generated(terms: &[(f64, f64)], c: f64) -> f64 {
        let mut acc: [Option<f64>; 4] = [None; 4];
        let full = terms.len() / 4 * 4;
        for (i, &(k, x)) in terms.iter().enumerate() {
            let lane = if i < full { i % 4 } else { i - full };
            acc[lane] = Some(match acc[lane] {
                None if k == 1.0 => x,
                None if k == -1.0 => -x,
                None => k * x,
                Some(a) if k == -1.0 => a - x,
                Some(a) if k == 1.0 => a + x,
                Some(a) => a + k * x,
            });
        }
        let pair = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => Some(a + b),
            (a, None) => a,
            (None, b) => b,
        };
        match pair(pair(acc[0], acc[1]), pair(acc[2], acc[3])) {
            Some(s) => c + s,
            None => c + 0.0,
        }
    }

    fn value() -> impl Strategy<Value = f64> {
        prop_oneof![
            Just(0.0),
            Just(-0.0),
            Just(1.0),
            Just(-1.0),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            -1e3..1e3f64,
        ]
    }

    fn coefficient() -> impl Strategy<Value = f64> {
        prop_oneof![
            Just(1.0),
            Just(-1.0),
            Just(0.5),
            Just(-2.0),
            Just(0.0),
            -10.0..10.0f64
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4000))]
        #[test]
        fn simplified_linear_combinations_are_bit_identical(
            terms in prop::collection::vec((coefficient(), value()), 0..11),
            c in prop_oneof![Just(0.0), Just(1.5), Just(-2.0)],
        ) {
            let (a, b) = (interpreter(&terms, c), generated(&terms, c));
            prop_assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()), "{a} vs {b}");
        }

        #[test]
        fn unit_factors_are_exact(x in value(), y in value()) {
            let (one, minus_one) = (std::hint::black_box(1.0), std::hint::black_box(-1.0));
            for (a, b) in [
                (one * x * y, x * y),
                (minus_one * x * y, (-x) * y),
                (one * x / y, x / y),
                (minus_one * x / y, (-x) / y),
            ] {
                prop_assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
            }
        }
    }

    #[test]
    fn a_negative_zero_constant_keeps_the_interpreters_form() {
        // -0.0 + s is s (also for s = -0.0), unlike +0.0 + s: with c = -0.0
        // the sign of a zero sum would show, so inline_lin is not used.
        let terms = [(-1.0, 0.0)];
        assert_eq!(interpreter(&terms, -0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!((-0.0f64 + -0.0f64).to_bits(), (-0.0f64).to_bits());
    }
}
