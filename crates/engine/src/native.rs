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
//! The generated code reproduces the interpreter's arithmetic exactly (same
//! operations in the same order), so both give bit-identical results.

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

/// The attached native functions.
#[derive(Clone, Copy, Default)]
pub(crate) struct Native {
    pub derivatives: Option<NativeFn>,
    pub outputs: Option<NativeFn>,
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
        let _ = writeln!(s, "    let r0 = t;");
        for i in 0..self.n_states {
            let _ = writeln!(s, "    let r{} = x[{i}];", 1 + i);
        }
        for j in 0..self.n_inputs {
            let _ = writeln!(s, "    let r{} = u[{j}];", 1 + self.n_states + j);
        }
        for op in &self.ops {
            match *op {
                Op::Lin { dst, start, len, c } => {
                    let terms = &self.lin[start as usize..(start + len) as usize];
                    if inline && c.to_bits() != (-0.0f64).to_bits() {
                        let _ = writeln!(s, "    let {} = {};", r(dst), inline_lin(terms, c));
                        continue;
                    }
                    // The interpreter's order: four partial sums over chunks
                    // of four, the remainder into the first partial sums.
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
                Op::Mul { dst, a, b, k } => {
                    let ka = scaled(inline, k, &r(a), &f);
                    let _ = writeln!(s, "    let {} = {ka} * {};", r(dst), r(b));
                }
                Op::Div { dst, a, b, k } => {
                    let ka = scaled(inline, k, &r(a), &f);
                    let _ = writeln!(s, "    let {} = {ka} / {};", r(dst), r(b));
                }
                Op::Storage { dst, law, x, k } => {
                    let call = format!("laws.storage[{law}].output({})", r(x));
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
                    let call = format!(
                        "laws.resistors[{law}].{method}({argument}, &[{}])",
                        args(start, len)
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
                    let _ = writeln!(
                        s,
                        "    laws.fields[{law}].efforts(&[{}], &[{}], &mut o{dst});",
                        args(start, n),
                        args(start + n, m)
                    );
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
                    let _ = writeln!(
                        s,
                        "    let {} = laws.functions[{id}].eval(&[{}]);",
                        r(dst),
                        args(start, len)
                    );
                }
                Op::Vector {
                    dst,
                    f: id,
                    start,
                    len,
                    n,
                } => {
                    let _ = writeln!(s, "    let mut o{dst} = [0.0_f64; {n}];");
                    let _ = writeln!(
                        s,
                        "    laws.vectors[{id}].eval(&[{}], &mut o{dst});",
                        args(start, len)
                    );
                    for k in 0..n {
                        let _ = writeln!(s, "    let {} = o{dst}[{k}];", r(dst + k));
                    }
                }
            }
        }
        for (i, (reg, k)) in self.roots.iter().enumerate() {
            let _ = writeln!(s, "    out[{i}] = {};", scaled(inline, *k, &r(*reg), &f));
        }
        s
    }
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
        for (name, p, fp, what) in [
            (
                "derivatives",
                &self.inner.rhs,
                "FINGERPRINT",
                "x' = f(t, x, u)",
            ),
            (
                "outputs",
                &self.inner.out,
                "OUTPUTS_FINGERPRINT",
                "y = g(t, x, u)",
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
            s.push_str(&p.rust_body(inline));
            s.push_str("}\n\n");
        }
        s
    }

    /// This model with generated functions attached: `derivatives` if
    /// `fingerprint` matches the model's structural fingerprint
    /// ([`Model::fingerprint`], code generated with [`Constants::Table`]) or
    /// its exact one ([`Model::exact_fingerprint`], code generated with
    /// [`Constants::Inline`]), `outputs` likewise; what does not match keeps
    /// the interpreter. Returns the model and whether the derivative
    /// function was attached.
    pub fn with_native(
        mut self,
        fingerprint: u64,
        derivatives: NativeFn,
        outputs_fingerprint: u64,
        outputs: NativeFn,
    ) -> (Model, bool) {
        let mut native = self.native.unwrap_or_default();
        let (rhs, out) = (&self.inner.rhs, &self.inner.out);
        let attached = fingerprint == rhs.fingerprint() || fingerprint == rhs.exact_fingerprint();
        if attached {
            native.derivatives = Some(derivatives);
        }
        if outputs_fingerprint == out.fingerprint()
            || outputs_fingerprint == out.exact_fingerprint()
        {
            native.outputs = Some(outputs);
        }
        self.native = Some(native);
        (self, attached)
    }

    /// True if a generated derivative function is attached.
    pub fn has_native(&self) -> bool {
        self.native.is_some_and(|n| n.derivatives.is_some())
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
