//! Jacobians of a compiled tape by forward-mode differentiation.
//!
//! The tape is run once for the values; then every register's gradient with
//! respect to the states and inputs is carried through the same operations
//! in order (forward mode, all directions at once). Linear combinations,
//! products and quotients are differentiated exactly. A nonlinear law object
//! (storage law, resistor law, R field, signal function, vector function) is
//! opaque to the engine, so its partial derivatives with respect to each of
//! its arguments are taken numerically, at the operating point, by a central
//! difference with one Richardson extrapolation step (truncation error of
//! order h^4), and then chained exactly with the rest of the tape.
//!
//! Consequences: a model whose tape holds only linear operations (every
//! linear C, I, R, TF, GY and junction folds into `Lin` operations) gets its
//! Jacobian exactly, up to the rounding of the coefficients themselves. A
//! model with nonlinear laws gets it to about 1e-10 relative wherever the
//! laws are smooth within the step `h = 1e-4 max(|v|, 1)` of their argument
//! `v`; at a kink (a unilateral spring at zero compression, a friction
//! circle reached exactly) the result is the mean of the two one-sided
//! slopes.

use crate::program::{Op, Program};

/// Relative step of the numerical derivative of a law object.
const REL_STEP: f64 = 1e-4;

/// The step used for an argument of value `v`.
fn step(v: f64) -> f64 {
    REL_STEP * v.abs().max(1.0)
}

/// d g / d v at `v` by Richardson-extrapolated central differences:
/// D(h) = (g(v+h) - g(v-h)) / 2h, result (4 D(h/2) - D(h)) / 3.
fn derivative(v: f64, mut g: impl FnMut(f64) -> f64) -> f64 {
    let h = step(v);
    let d1 = (g(v + h) - g(v - h)) / (2.0 * h);
    let h2 = 0.5 * h;
    let d2 = (g(v + h2) - g(v - h2)) / (2.0 * h2);
    (4.0 * d2 - d1) / 3.0
}

/// Partial derivatives of a vector-valued function of several arguments:
/// `jac[i * args.len() + k]` = d out_i / d arg_k.
fn vector_partials(args: &[f64], n_out: usize, mut f: impl FnMut(&[f64], &mut [f64])) -> Vec<f64> {
    let m = args.len();
    let mut jac = vec![0.0; n_out * m];
    let mut a = args.to_vec();
    let mut plus = vec![0.0; n_out];
    let mut minus = vec![0.0; n_out];
    let mut d1 = vec![0.0; n_out];
    for k in 0..m {
        let v = args[k];
        let h0 = step(v);
        for (pass, h) in [h0, 0.5 * h0].into_iter().enumerate() {
            a[k] = v + h;
            f(&a, &mut plus);
            a[k] = v - h;
            f(&a, &mut minus);
            a[k] = v;
            for i in 0..n_out {
                let d = (plus[i] - minus[i]) / (2.0 * h);
                if pass == 0 {
                    d1[i] = d;
                } else {
                    jac[i * m + k] = (4.0 * d - d1[i]) / 3.0;
                }
            }
        }
    }
    jac
}

/// The Jacobian of a program's roots with respect to the states and inputs.
pub(crate) struct TapeJacobian {
    /// Number of directions: states then inputs.
    pub n_dir: usize,
    /// Row-major, one row per root: d root / d (x, u).
    pub rows: Vec<f64>,
    /// The root values at the point.
    pub values: Vec<f64>,
}

/// Differentiates `p` at (t, x, u) with respect to (x, u).
pub(crate) fn differentiate(p: &Program, t: f64, x: &[f64], u: &[f64]) -> TapeJacobian {
    let ns = p.n_states;
    let nu = p.n_inputs;
    let nd = ns + nu;
    let mut regs = vec![0.0; p.n_regs];
    let mut scratch = vec![0.0; p.max_args.max(1)];
    p.run(t, x, u, &mut regs, &mut scratch);
    // Tangents: register r's gradient is tan[r * nd .. (r + 1) * nd].
    let mut tan = vec![0.0; p.n_regs * nd];
    for d in 0..nd {
        tan[(1 + d) * nd + d] = 1.0;
    }
    // tan[dst] += k * tan[src], with dst != src (the tape is in SSA form:
    // every operation writes fresh registers).
    fn axpy(tan: &mut [f64], nd: usize, dst: usize, src: usize, k: f64) {
        if k == 0.0 {
            return;
        }
        let (lo, hi) = tan.split_at_mut(dst.max(src) * nd);
        let (d, s) = if dst > src {
            (&mut hi[..nd], &lo[src * nd..src * nd + nd])
        } else {
            (&mut lo[dst * nd..dst * nd + nd], &hi[..nd])
        };
        for (a, b) in d.iter_mut().zip(s) {
            *a += k * b;
        }
    }
    let arg_regs =
        |start: u32, len: u32| -> &[u32] { &p.args[start as usize..(start + len) as usize] };
    for op in &p.ops {
        match *op {
            Op::Lin {
                dst, start, len, ..
            } => {
                for &(src, k) in &p.lin[start as usize..(start + len) as usize] {
                    axpy(&mut tan, nd, dst as usize, src as usize, k);
                }
            }
            Op::Mul { dst, a, b, k } => {
                let (va, vb) = (regs[a as usize], regs[b as usize]);
                axpy(&mut tan, nd, dst as usize, a as usize, k * vb);
                axpy(&mut tan, nd, dst as usize, b as usize, k * va);
            }
            Op::Div { dst, a, b, k } => {
                let (va, vb) = (regs[a as usize], regs[b as usize]);
                axpy(&mut tan, nd, dst as usize, a as usize, k / vb);
                axpy(&mut tan, nd, dst as usize, b as usize, -k * va / (vb * vb));
            }
            Op::Storage { dst, law, x, k } => {
                let law = &p.storage_laws[law as usize];
                let d = derivative(regs[x as usize], |v| law.output(v));
                axpy(&mut tan, nd, dst as usize, x as usize, k * d);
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
                let law = &p.resistor_laws[law as usize];
                let mods: Vec<f64> = arg_regs(start, len)
                    .iter()
                    .map(|r| regs[*r as usize])
                    .collect();
                let eval = |v: f64, m: &[f64]| {
                    if conductance {
                        law.flow(v, m)
                    } else {
                        law.effort(v, m)
                    }
                };
                let mut all = Vec::with_capacity(1 + mods.len());
                all.push(arg_k * regs[arg as usize]);
                all.extend(&mods);
                let jac = vector_partials(&all, 1, |a, out| out[0] = eval(a[0], &a[1..]));
                axpy(
                    &mut tan,
                    nd,
                    dst as usize,
                    arg as usize,
                    out_k * jac[0] * arg_k,
                );
                for (i, r) in arg_regs(start, len).iter().enumerate() {
                    axpy(&mut tan, nd, dst as usize, *r as usize, out_k * jac[1 + i]);
                }
            }
            Op::Func { dst, f, start, len } => {
                let f = &p.fns[f as usize];
                let idx = arg_regs(start, len);
                let vals: Vec<f64> = idx.iter().map(|r| regs[*r as usize]).collect();
                let jac = vector_partials(&vals, 1, |a, out| out[0] = f.eval(a));
                for (i, r) in idx.iter().enumerate() {
                    axpy(&mut tan, nd, dst as usize, *r as usize, jac[i]);
                }
            }
            Op::Vector {
                dst,
                f,
                start,
                len,
                n,
            } => {
                let f = &p.vector_fns[f as usize];
                let idx = arg_regs(start, len);
                let vals: Vec<f64> = idx.iter().map(|r| regs[*r as usize]).collect();
                let n = n as usize;
                let jac = vector_partials(&vals, n, |a, out| f.eval(a, out));
                for o in 0..n {
                    for (i, r) in idx.iter().enumerate() {
                        let k = jac[o * idx.len() + i];
                        axpy(&mut tan, nd, dst as usize + o, *r as usize, k);
                    }
                }
            }
            Op::Field {
                dst,
                law,
                start,
                n,
                m,
            } => {
                let law = &p.fields[law as usize];
                let idx = arg_regs(start, n + m);
                let vals: Vec<f64> = idx.iter().map(|r| regs[*r as usize]).collect();
                let n = n as usize;
                let jac = vector_partials(&vals, n, |a, out| {
                    let (flows, mods) = a.split_at(n);
                    law.efforts(flows, mods, out)
                });
                for o in 0..n {
                    for (i, r) in idx.iter().enumerate() {
                        let k = jac[o * idx.len() + i];
                        axpy(&mut tan, nd, dst as usize + o, *r as usize, k);
                    }
                }
            }
        }
    }
    let mut rows = Vec::with_capacity(p.roots.len() * nd);
    let mut values = Vec::with_capacity(p.roots.len());
    for &(r, scale) in &p.roots {
        let r = r as usize;
        rows.extend(tan[r * nd..(r + 1) * nd].iter().map(|v| scale * v));
        values.push(scale * regs[r]);
    }
    TapeJacobian {
        n_dir: nd,
        rows,
        values,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn richardson_derivative_is_accurate_on_smooth_functions() {
        for v in [-3.0, -0.2, 0.0, 0.7, 25.0] {
            let d = derivative(v, f64::sin);
            assert!((d - f64::cos(v)).abs() < 1e-10, "{v}: {d}");
            let d = derivative(v, |x| x * x * x);
            assert!(
                (d - 3.0 * v * v).abs() < 1e-9 * (1.0 + 3.0 * v * v),
                "{v}: {d}"
            );
        }
    }

    #[test]
    fn vector_partials_fill_every_entry() {
        let j = vector_partials(&[1.0, 2.0], 2, |a, out| {
            out[0] = a[0] * a[1];
            out[1] = a[0] + 3.0 * a[1];
        });
        let want = [2.0, 1.0, 1.0, 3.0];
        for (g, w) in j.iter().zip(want) {
            assert!((g - w).abs() < 1e-10, "{j:?}");
        }
    }
}
