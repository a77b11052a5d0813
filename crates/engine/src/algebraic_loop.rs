//! Linear algebraic loops, solved at compile time.
//!
//! When sources and storage elements do not fix the causality of some R
//! elements, causality assignment chooses it ([`Causality::resistor_choices`])
//! and the equations of those R elements and the junction structure between
//! them may depend on each other: an algebraic loop (a resistor ladder
//! between a source and a capacitor is the textbook case). This module finds
//! each loop as a strongly connected component of the equations' dependency
//! graph, and when every equation in it is linear with constant
//! coefficients (linear R, C and I laws, junctions, TF and GY with constant
//! moduli, linear signal relations), solves it:
//!
//! 1. *Tearing*: the output of each R element whose causality was chosen is
//!    made an unknown (and, if cycles remain, the target of every back edge
//!    of a depth-first search, so that every cycle is cut);
//! 2. the other equations of the loop, in dependency order, express every
//!    loop quantity as a linear combination of the unknowns and of
//!    quantities outside the loop (states, inputs, sources, results of
//!    nonlinear operations computed before the loop);
//! 3. each torn equation (unknown = its own definition) gives one row of a
//!    dense linear system `(I - M) z = B v + c` in the unknowns `z`, solved by
//!    LU decomposition with partial pivoting;
//! 4. every quantity of the loop is replaced by its explicit solution, a
//!    linear combination of quantities outside the loop.
//!
//! The equation set is then acyclic and everything downstream (ordering,
//! linear folding, the tape, generated code, the Jacobian, printing) works
//! on it unchanged. The solution's coefficients are numbers computed from
//! the parameter values, so a changed parameter needs a new compile; that is
//! how model files, FMUs and the Python package re-bind parameters already.
//!
//! A loop through a nonlinear or modulated law is refused with
//! [`ModelError::AlgebraicLoop`] naming it; a loop whose system is singular
//! or whose condition number exceeds [`MAX_LOOP_CONDITION`] with
//! [`ModelError::SingularLoop`]; one with more than [`MAX_LOOP_UNKNOWNS`]
//! unknowns with [`ModelError::LoopTooLarge`].

use std::collections::{BTreeSet, HashMap};

use crate::causality::Causality;
use crate::element::ElementKind;
use crate::equations::{Def, EquationSet, Q};
use crate::error::ModelError;
use crate::graph::BondGraph;
use crate::handles::{BondId, NodeId};

/// The largest number of unknowns (torn variables) of one algebraic loop.
/// The loop is solved densely, O(n^3) in this number, once per compile;
/// 200 unknowns take a few milliseconds.
pub const MAX_LOOP_UNKNOWNS: usize = 200;

/// The largest condition number of a loop's linear system that is accepted
/// (Skeel's condition number of the system after scaling each unknown to
/// unit size). Beyond it the solution would lose more than 12 of the 16
/// significant digits of a double; a singular system has an infinite one.
pub const MAX_LOOP_CONDITION: f64 = 1e12;

/// The largest dense work array (loop quantities x (unknowns + outside
/// quantities + 1)) built for one loop: 80 MB.
const MAX_DENSE_ENTRIES: usize = 10_000_000;

/// A linear algebraic loop that compilation solved.
#[derive(Clone, Debug, PartialEq)]
pub struct SolvedLoop {
    /// The R elements whose equations are in the loop, in element order.
    pub resistors: Vec<String>,
    /// Every element whose equations are in the loop (R elements,
    /// junctions, two-ports, sources), in element order, then the signals
    /// in the loop (detectors feeding controlled sources, say).
    pub elements: Vec<String>,
    /// The bonds whose effort or flow is in the loop, in bond order.
    pub bonds: Vec<String>,
    /// The unknowns the loop was torn at (`e[bond]` or `f[bond]`: the
    /// output of each R element whose causality was chosen, and more when
    /// needed to cut every cycle).
    pub unknowns: Vec<String>,
    /// The number of equations (bond efforts and flows, signals) of the
    /// loop, all replaced by their explicit solution.
    pub equations: usize,
    /// Skeel's condition number of the loop's linear system after scaling
    /// each unknown to unit size (1 for a loop with one unknown).
    pub condition: f64,
}

impl SolvedLoop {
    /// A one-line description, e.g. ``R elements `R1`, `R2`: 1 unknown(s)
    /// (e[R1]), 6 equations, condition number 1.000``.
    pub fn summary(&self) -> String {
        format!(
            "R elements {}: {} unknown(s) ({}), {} equations, condition number {:.3}",
            quoted(&self.resistors),
            self.unknowns.len(),
            self.unknowns.join(", "),
            self.equations,
            self.condition
        )
    }
}

fn quoted(v: &[String]) -> String {
    v.iter()
        .map(|s| format!("`{s}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Who computes a quantity: the node that imposes it, or a signal.
enum Owner {
    Node(NodeId),
    Signal(String),
}

struct Ctx<'a> {
    g: &'a BondGraph,
    c: &'a Causality,
    eq: &'a EquationSet,
}

impl Ctx<'_> {
    fn owner(&self, q: Q) -> Owner {
        let nb = self.eq.n_bonds;
        if q < 2 * nb {
            let b = BondId::from_index(q / 2);
            let setter = self.c.effort_setter(self.g, b);
            if q.is_multiple_of(2) {
                Owner::Node(setter)
            } else {
                Owner::Node(self.g.bonds[b.index()].other(setter))
            }
        } else {
            Owner::Signal(self.eq.name(self.g, q))
        }
    }

    /// (R elements, every element then signal, bonds) of a loop.
    fn describe(&self, members: &[Q]) -> (Vec<String>, Vec<String>, Vec<String>) {
        let nb = self.eq.n_bonds;
        let mut nodes = BTreeSet::new();
        let mut signals = Vec::new();
        let mut bonds = BTreeSet::new();
        for &q in members {
            if q < 2 * nb {
                bonds.insert(q / 2);
                // Both ends of a bond in the loop take part in it.
                let b = &self.g.bonds[q / 2];
                nodes.insert(b.from.index());
                nodes.insert(b.to.index());
            }
            if let Owner::Signal(s) = self.owner(q)
                && !signals.contains(&s)
            {
                signals.push(s);
            }
        }
        let resistors = nodes
            .iter()
            .filter(|n| matches!(self.g.nodes[**n].kind, ElementKind::R { .. }))
            .map(|n| self.g.nodes[*n].name.clone())
            .collect();
        let mut elements: Vec<String> = nodes
            .iter()
            .map(|n| self.g.nodes[*n].name.clone())
            .collect();
        elements.extend(signals);
        let bonds = bonds
            .iter()
            .map(|b| self.g.bonds[*b].name.clone())
            .collect();
        (resistors, elements, bonds)
    }
}

/// Finds the algebraic loops that the causality's R choices lead to, solves
/// the linear ones in place (each loop quantity's definition becomes its
/// explicit solution) and describes them; refuses the others.
pub(crate) fn solve(
    g: &BondGraph,
    c: &Causality,
    eq: &mut EquationSet,
) -> Result<Vec<SolvedLoop>, ModelError> {
    if c.resistor_choices.is_empty() {
        return Ok(Vec::new());
    }
    let seeds: Vec<Q> = c
        .resistor_choices
        .iter()
        .flat_map(|ch| [eq.effort(ch.bond), eq.flow(ch.bond)])
        .collect();
    let components = strongly_connected(&eq.defs, &seeds);
    let mut is_seed = vec![false; eq.defs.len()];
    for q in &seeds {
        is_seed[*q] = true;
    }
    // The R outputs a choice made: the preferred tears.
    let mut preferred = vec![false; eq.defs.len()];
    for ch in &c.resistor_choices {
        let q = if c.effort_setter(g, ch.bond) == ch.resistor {
            eq.effort(ch.bond)
        } else {
            eq.flow(ch.bond)
        };
        preferred[q] = true;
    }
    let mut solved = Vec::new();
    let mut member = vec![u32::MAX; eq.defs.len()];
    for comp in components {
        if !comp.iter().any(|q| is_seed[*q]) {
            // A cycle through signals alone: ordering reports it.
            continue;
        }
        let new_defs;
        {
            let ctx = Ctx { g, c, eq };
            let (loop_, defs) = solve_one(&ctx, &comp, &preferred, &mut member)?;
            solved.push(loop_);
            new_defs = defs;
        }
        for (q, d) in comp.iter().zip(new_defs) {
            eq.defs[*q] = d;
        }
        for q in &comp {
            member[*q] = u32::MAX;
        }
    }
    Ok(solved)
}

/// Solves one loop (`comp`, the quantities of a strongly connected
/// component): returns its description and the new definition of each of
/// its quantities, in `comp`'s order. `preferred` marks the quantities to
/// tear first (the outputs of the chosen R elements); `member` is all
/// `u32::MAX` on entry and is filled with local indices.
fn solve_one(
    ctx: &Ctx<'_>,
    comp: &[Q],
    preferred: &[bool],
    member: &mut [u32],
) -> Result<(SolvedLoop, Vec<Def>), ModelError> {
    let defs = &ctx.eq.defs;
    let n = comp.len();
    for (i, q) in comp.iter().enumerate() {
        member[*q] = i as u32;
    }
    let local = |q: Q, member: &[u32]| -> Option<usize> {
        let m = member[q];
        (m != u32::MAX).then_some(m as usize)
    };

    // Linear only.
    let mut nonlinear = Vec::new();
    for &q in comp {
        if !matches!(defs[q], Def::Lin(..)) {
            let name = match ctx.owner(q) {
                Owner::Node(nd) => ctx.g.nodes[nd.index()].name.clone(),
                Owner::Signal(s) => s,
            };
            if !nonlinear.contains(&name) {
                nonlinear.push(name);
            }
        }
    }
    if !nonlinear.is_empty() {
        let (resistors, _, bonds) = ctx.describe(comp);
        return Err(ModelError::AlgebraicLoop {
            resistors,
            bonds,
            nonlinear,
        });
    }
    let terms_of = |q: Q| -> (&[(f64, Q)], f64) {
        match &defs[q] {
            Def::Lin(t, c) => (t.as_slice(), *c),
            _ => unreachable!("checked linear above"),
        }
    };

    // Tearing: the chosen R outputs first, then every back-edge target of
    // a depth-first search over the loop (which cuts every cycle: each one
    // contains a back edge, whose target's outgoing edge on the cycle is
    // then no longer followed).
    let mut torn = vec![false; n];
    let mut tears: Vec<usize> = Vec::new();
    for (i, &q) in comp.iter().enumerate() {
        if preferred[q] {
            torn[i] = true;
            tears.push(i);
        }
    }
    // A quantity torn before the search is an unknown: its dependencies
    // are not needed to compute the others, so the search does not follow
    // them (that could only tear more than needed).
    let torn_first = torn.clone();
    let mut state = vec![0u8; n]; // 0 new, 1 open, 2 done
    let mut post = Vec::with_capacity(n);
    let mut stack: Vec<(usize, usize)> = Vec::new();
    for start in 0..n {
        if state[start] != 0 {
            continue;
        }
        state[start] = 1;
        stack.push((start, 0));
        while let Some((u, next)) = stack.last_mut() {
            let u = *u;
            let terms = terms_of(comp[u]).0;
            let limit = if torn_first[u] { 0 } else { terms.len() };
            if *next < limit {
                let d = terms[*next].1;
                *next += 1;
                if let Some(w) = local(d, member) {
                    match state[w] {
                        0 => {
                            state[w] = 1;
                            stack.push((w, 0));
                        }
                        1 if !torn[w] => {
                            torn[w] = true;
                            tears.push(w);
                        }
                        _ => {}
                    }
                }
            } else {
                state[u] = 2;
                post.push(u);
                stack.pop();
            }
        }
    }
    let m = tears.len();
    let (resistors, elements, bonds) = ctx.describe(comp);
    let unknown_names: Vec<String> = tears.iter().map(|i| ctx.eq.name(ctx.g, comp[*i])).collect();
    if m > MAX_LOOP_UNKNOWNS {
        return Err(ModelError::LoopTooLarge {
            elements: elements.into_iter().take(20).collect(),
            unknowns: m,
            limit: MAX_LOOP_UNKNOWNS,
        });
    }
    let mut tear_index = vec![usize::MAX; n];
    for (k, i) in tears.iter().enumerate() {
        tear_index[*i] = k;
    }

    // Quantities outside the loop that it reads, in first-seen order.
    let mut outside: Vec<Q> = Vec::new();
    let mut outside_index: HashMap<Q, usize> = HashMap::new();
    for &q in comp {
        for &(_, d) in terms_of(q).0 {
            if local(d, member).is_none() && !outside_index.contains_key(&d) {
                outside_index.insert(d, outside.len());
                outside.push(d);
            }
        }
    }
    let k = outside.len();
    let w = m + k + 1; // unknowns, outside quantities, constant
    if n.saturating_mul(w) > MAX_DENSE_ENTRIES {
        return Err(ModelError::LoopTooLarge {
            elements: elements.into_iter().take(20).collect(),
            unknowns: m,
            limit: MAX_LOOP_UNKNOWNS,
        });
    }

    // Every non-torn quantity as a combination of (unknowns, outside, 1),
    // in dependency order; then each torn equation's right-hand side.
    let mut rows = vec![0.0f64; n * w];
    let row_of =
        |i: usize, rows: &[f64], member: &[u32], torn: &[bool], tear_index: &[usize]| -> Vec<f64> {
            let (terms, c) = terms_of(comp[i]);
            let mut r = vec![0.0f64; w];
            r[w - 1] = c;
            for &(coef, d) in terms {
                match local(d, member) {
                    Some(j) if torn[j] => r[tear_index[j]] += coef,
                    Some(j) => {
                        let src = &rows[j * w..(j + 1) * w];
                        for (a, b) in r.iter_mut().zip(src) {
                            *a += coef * b;
                        }
                    }
                    None => r[m + outside_index[&d]] += coef,
                }
            }
            r
        };
    for &i in &post {
        if torn[i] {
            continue;
        }
        let r = row_of(i, &rows, member, &torn, &tear_index);
        rows[i * w..(i + 1) * w].copy_from_slice(&r);
    }
    // (I - M) z = rhs, row-major m x m and m x (k + 1).
    let mut a = vec![0.0f64; m * m];
    let mut rhs = vec![0.0f64; m * (k + 1)];
    for (t, &i) in tears.iter().enumerate() {
        let r = row_of(i, &rows, member, &torn, &tear_index);
        for j in 0..m {
            a[t * m + j] = f64::from(u8::from(t == j)) - r[j];
        }
        rhs[t * (k + 1)..(t + 1) * (k + 1)].copy_from_slice(&r[m..]);
    }
    let singular = |condition: f64| ModelError::SingularLoop {
        elements: elements.clone(),
        unknowns: unknown_names.clone(),
        condition,
        limit: MAX_LOOP_CONDITION,
    };
    let Some(lu) = Lu::new(&a, m) else {
        return Err(singular(f64::INFINITY));
    };
    let condition = lu.condition(&a);
    // A NaN is refused too.
    if condition.is_nan() || condition > MAX_LOOP_CONDITION {
        return Err(singular(condition));
    }
    lu.solve_in_place(&mut rhs, k + 1);
    if rhs.iter().any(|v| !v.is_finite()) {
        return Err(singular(f64::INFINITY));
    }

    // Substitute the unknowns: every loop quantity in terms of the outside.
    let mut new_defs = Vec::with_capacity(n);
    let mut acc = vec![0.0f64; k + 1];
    for i in 0..n {
        if torn[i] {
            let t = tear_index[i];
            acc.copy_from_slice(&rhs[t * (k + 1)..(t + 1) * (k + 1)]);
        } else {
            let r = &rows[i * w..(i + 1) * w];
            acc.copy_from_slice(&r[m..]);
            for t in 0..m {
                let z = r[t];
                if z != 0.0 {
                    for (a, b) in acc.iter_mut().zip(&rhs[t * (k + 1)..(t + 1) * (k + 1)]) {
                        *a += z * b;
                    }
                }
            }
        }
        let terms: Vec<(f64, Q)> = outside
            .iter()
            .zip(&acc)
            .filter(|(_, v)| **v != 0.0)
            .map(|(q, v)| (*v, *q))
            .collect();
        new_defs.push(Def::Lin(terms, acc[k]));
    }
    Ok((
        SolvedLoop {
            resistors,
            elements,
            bonds,
            unknowns: unknown_names,
            equations: n,
            condition,
        },
        new_defs,
    ))
}

/// An LU decomposition with partial pivoting of a small dense matrix.
struct Lu {
    n: usize,
    /// L (unit diagonal, below) and U (on and above), row-major.
    lu: Vec<f64>,
    /// Row `i` of the factorisation is row `perm[i]` of the matrix.
    perm: Vec<usize>,
}

impl Lu {
    /// Factorises `a` (row-major n x n); None if a pivot is exactly zero.
    fn new(a: &[f64], n: usize) -> Option<Lu> {
        let mut lu = a.to_vec();
        let mut perm: Vec<usize> = (0..n).collect();
        for col in 0..n {
            let (p, max) = (col..n)
                .map(|r| (r, lu[r * n + col].abs()))
                .fold((col, -1.0), |best, x| if x.1 > best.1 { x } else { best });
            if max == 0.0 || !max.is_finite() {
                return None;
            }
            if p != col {
                for j in 0..n {
                    lu.swap(p * n + j, col * n + j);
                }
                perm.swap(p, col);
            }
            let pivot = lu[col * n + col];
            for r in col + 1..n {
                let f = lu[r * n + col] / pivot;
                lu[r * n + col] = f;
                if f != 0.0 {
                    for j in col + 1..n {
                        lu[r * n + j] -= f * lu[col * n + j];
                    }
                }
            }
        }
        Some(Lu { n, lu, perm })
    }

    /// Solves A X = B for `b` (row-major n x cols), in place.
    fn solve_in_place(&self, b: &mut [f64], cols: usize) {
        let n = self.n;
        let mut x = vec![0.0f64; n * cols];
        for i in 0..n {
            x[i * cols..(i + 1) * cols].copy_from_slice(&b[self.perm[i] * cols..][..cols]);
        }
        for i in 0..n {
            for j in 0..i {
                let l = self.lu[i * n + j];
                if l != 0.0 {
                    for c in 0..cols {
                        x[i * cols + c] -= l * x[j * cols + c];
                    }
                }
            }
        }
        for i in (0..n).rev() {
            for j in i + 1..n {
                let u = self.lu[i * n + j];
                if u != 0.0 {
                    for c in 0..cols {
                        x[i * cols + c] -= u * x[j * cols + c];
                    }
                }
            }
            let d = self.lu[i * n + i];
            for c in 0..cols {
                x[i * cols + c] /= d;
            }
        }
        b.copy_from_slice(&x);
    }

    /// Skeel's condition number of `a` after scaling each column (unknown)
    /// to unit largest entry: with A' = A D, cond = max_i sum_j
    /// (|A'^-1| |A'|)_ij, which does not depend on the units of the
    /// unknowns.
    fn condition(&self, a: &[f64]) -> f64 {
        let n = self.n;
        // Column scales of A.
        let scale: Vec<f64> = (0..n)
            .map(|j| {
                let s = (0..n).map(|i| a[i * n + j].abs()).fold(0.0, f64::max);
                if s > 0.0 { 1.0 / s } else { 1.0 }
            })
            .collect();
        // A^-1 from the factorisation; A'^-1 = D^-1 A^-1.
        let mut inv = vec![0.0f64; n * n];
        for i in 0..n {
            inv[i * n + i] = 1.0;
        }
        self.solve_in_place(&mut inv, n);
        // The matrix is nonnegative, so its infinity norm is the largest
        // entry of |A'^-1| |A'| 1 = D^-1 |A^-1| (|A| d): O(n^2) beyond the
        // inverse.
        let w: Vec<f64> = (0..n)
            .map(|kk| (0..n).map(|j| a[kk * n + j].abs() * scale[j]).sum())
            .collect();
        let mut worst = 0.0f64;
        for i in 0..n {
            let row: f64 = (0..n).map(|kk| inv[i * n + kk].abs() * w[kk]).sum();
            worst = worst.max(row / scale[i]);
        }
        if worst.is_nan() { f64::INFINITY } else { worst }
    }
}

/// The strongly connected components of the dependency graph of `defs`
/// reachable from `seeds` that contain a cycle (more than one quantity, or
/// one that depends on itself), each sorted. Iterative Tarjan.
fn strongly_connected(defs: &[Def], seeds: &[Q]) -> Vec<Vec<Q>> {
    const NEW: u32 = u32::MAX;
    let n = defs.len();
    let mut index = vec![NEW; n];
    let mut low = vec![0u32; n];
    let mut on_stack = vec![false; n];
    let mut stack: Vec<Q> = Vec::new();
    let mut counter = 0u32;
    let mut out = Vec::new();
    let mut call: Vec<(Q, usize)> = Vec::new();
    for &seed in seeds {
        if index[seed] != NEW {
            continue;
        }
        index[seed] = counter;
        low[seed] = counter;
        counter += 1;
        stack.push(seed);
        on_stack[seed] = true;
        call.push((seed, 0));
        while let Some((q, i)) = call.last_mut() {
            let q = *q;
            if *i < defs[q].dep_count() {
                let d = defs[q].dep(*i);
                *i += 1;
                if index[d] == NEW {
                    index[d] = counter;
                    low[d] = counter;
                    counter += 1;
                    stack.push(d);
                    on_stack[d] = true;
                    call.push((d, 0));
                } else if on_stack[d] {
                    low[q] = low[q].min(index[d]);
                }
            } else {
                call.pop();
                if let Some((parent, _)) = call.last() {
                    low[*parent] = low[*parent].min(low[q]);
                }
                if low[q] == index[q] {
                    let mut comp = Vec::new();
                    while let Some(x) = stack.pop() {
                        on_stack[x] = false;
                        comp.push(x);
                        if x == q {
                            break;
                        }
                    }
                    if comp.len() > 1 || defs[q].deps().any(|d| d == q) {
                        comp.sort_unstable();
                        out.push(comp);
                    }
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_solves_and_measures_condition() {
        // [[4, 3], [6, 3]] x = [10, 12] -> x = [1, 2].
        let a = [4.0, 3.0, 6.0, 3.0];
        let lu = Lu::new(&a, 2).unwrap();
        let mut b = [10.0, 12.0];
        lu.solve_in_place(&mut b, 1);
        assert!(
            (b[0] - 1.0).abs() < 1e-15 && (b[1] - 2.0).abs() < 1e-15,
            "{b:?}"
        );
        assert!(lu.condition(&a) > 1.0);
        // The identity is perfectly conditioned.
        let id = [1.0, 0.0, 0.0, 1.0];
        assert_eq!(Lu::new(&id, 2).unwrap().condition(&id), 1.0);
        // Singular: a zero pivot.
        assert!(Lu::new(&[1.0, 2.0, 2.0, 4.0], 2).is_none());
    }

    #[test]
    fn condition_does_not_depend_on_the_units_of_the_unknowns() {
        let a = [2.0, 1.0, 1.0, 3.0];
        let c1 = Lu::new(&a, 2).unwrap().condition(&a);
        // Second unknown in mA instead of A: column scaled by 1e-3.
        let b = [2.0, 1e-3, 1.0, 3e-3];
        let c2 = Lu::new(&b, 2).unwrap().condition(&b);
        assert!((c1 - c2).abs() < 1e-9 * c1, "{c1} vs {c2}");
        // A nearly singular system has a huge one.
        let s = [1.0, 1.0, 1.0, 1.0 + 1e-14];
        assert!(Lu::new(&s, 2).unwrap().condition(&s) > MAX_LOOP_CONDITION);
    }
}
