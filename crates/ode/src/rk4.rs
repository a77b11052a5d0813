//! Classical fixed-step fourth-order Runge-Kutta.

// Index loops over several parallel arrays read clearer than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use super::{Integrator, IntegratorError, IntegratorStats, OdeSystem, check_call};
use crate::error::positive;

/// Fixed-step RK4; allocation-free after construction.
///
/// Each call splits `\[t0, t1\]` into `n = ceil((t1 - t0) / step)` equal steps
/// (a tolerance of 1e-9 steps avoids an extra sliver step from rounding), so
/// it lands on `t1` exactly and no step is longer than `step`.
///
/// ```
/// use bondsim_ode::{Integrator, OdeSystem, Rk4};
/// struct Decay;
/// impl OdeSystem for Decay {
///     fn dim(&self) -> usize { 1 }
///     fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) { dx[0] = -x[0]; }
/// }
/// let mut rk4 = Rk4::new(1, 0.01).unwrap();
/// let mut x = [1.0];
/// rk4.integrate(&mut Decay, 0.0, 1.0, &mut x).unwrap();
/// assert!((x[0] - (-1.0f64).exp()).abs() < 1e-9);
/// ```
#[derive(Debug, Clone)]
pub struct Rk4 {
    step: f64,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
    stats: IntegratorStats,
}

impl Rk4 {
    /// An RK4 integrator for `dim` states with largest step `step` \[s\]
    /// (finite, > 0). Too large a step loses accuracy or stability; the
    /// cost grows as `1 / step`.
    pub fn new(dim: usize, step: f64) -> Result<Self, IntegratorError> {
        positive("step", step)?;
        Ok(Self {
            step,
            k1: vec![0.0; dim],
            k2: vec![0.0; dim],
            k3: vec![0.0; dim],
            k4: vec![0.0; dim],
            tmp: vec![0.0; dim],
            stats: IntegratorStats::default(),
        })
    }

    /// The largest step \[s\].
    pub fn step(&self) -> f64 {
        self.step
    }

    fn one_step<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, h: f64, x: &mut [f64]) {
        // Every buffer cut to the state's length once, so the loops below
        // index without a bounds check and without working out the length
        // of a zip of five slices; the compiler then fills the vector
        // registers (two lanes baseline, four with AVX: [`stage`],
        // [`combine`]). Each element's arithmetic is as written, so the
        // results are the same to the bit as any other loop form.
        let n = x.len();
        let Self {
            k1,
            k2,
            k3,
            k4,
            tmp,
            stats,
            ..
        } = self;
        let (k1, k2, k3, k4, tmp) = (
            &mut k1[..n],
            &mut k2[..n],
            &mut k3[..n],
            &mut k4[..n],
            &mut tmp[..n],
        );
        let half = 0.5 * h;
        sys.rhs(t, x, k1);
        stage(tmp, x, half, k1);
        sys.rhs(t + 0.5 * h, tmp, k2);
        stage(tmp, x, half, k2);
        sys.rhs(t + 0.5 * h, tmp, k3);
        stage(tmp, x, h, k3);
        sys.rhs(t + h, tmp, k4);
        combine(x, h / 6.0, k1, k2, k3, k4);
        stats.accepted += 1;
        stats.rhs_evals += 4;
    }
}

impl Rk4 {
    /// One step from `(t, x)` toward `t_end`: of the full step, or of what
    /// is left when that is less than 1.01 steps (so no sliver remains).
    pub(crate) fn step_toward<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        t_end: f64,
        x: &mut [f64],
    ) -> Result<f64, IntegratorError> {
        check_call(self.k1.len(), sys.dim(), x.len(), t, t_end)?;
        let remaining = t_end - t;
        if remaining <= 0.0 {
            return Ok(t);
        }
        let (h, t_next) = if remaining <= 1.01 * self.step {
            (remaining, t_end)
        } else {
            (self.step, t + self.step)
        };
        self.one_step(sys, t, h, x);
        if all_finite(x) {
            Ok(t_next)
        } else {
            Err(IntegratorError::NonFinite { t: t_next })
        }
    }
}

/// `tmp = x + a k`, element by element.
#[inline(always)]
fn stage_kernel(tmp: &mut [f64], x: &[f64], a: f64, k: &[f64]) {
    let n = tmp.len();
    let (x, k) = (&x[..n], &k[..n]);
    for i in 0..n {
        tmp[i] = x[i] + a * k[i];
    }
}

/// `x += sixth (k1 + 2 (k2 + k3) + k4)`, element by element.
#[inline(always)]
fn combine_kernel(x: &mut [f64], sixth: f64, k1: &[f64], k2: &[f64], k3: &[f64], k4: &[f64]) {
    let n = x.len();
    let (k1, k2, k3, k4) = (&k1[..n], &k2[..n], &k3[..n], &k4[..n]);
    for i in 0..n {
        x[i] += sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    }
}

// The two loops of a step compiled for AVX as well, chosen at run time:
// four lanes a register instead of the baseline's two. Each element's
// operations are the same (separate multiplications and additions, no
// FMA), so the bits are the baseline's (test `avx_loops_match_baseline`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn stage_avx(tmp: &mut [f64], x: &[f64], a: f64, k: &[f64]) {
    stage_kernel(tmp, x, a, k);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn combine_avx(x: &mut [f64], sixth: f64, k1: &[f64], k2: &[f64], k3: &[f64], k4: &[f64]) {
    combine_kernel(x, sixth, k1, k2, k3, k4);
}

#[inline]
fn stage(tmp: &mut [f64], x: &[f64], a: f64, k: &[f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX, the only feature `stage_avx` enables.
        return unsafe { stage_avx(tmp, x, a, k) };
    }
    stage_kernel(tmp, x, a, k);
}

#[inline]
fn combine(x: &mut [f64], sixth: f64, k1: &[f64], k2: &[f64], k3: &[f64], k4: &[f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX, the only feature `combine_avx` enables.
        return unsafe { combine_avx(x, sixth, k1, k2, k3, k4) };
    }
    combine_kernel(x, sixth, k1, k2, k3, k4);
}

/// Whether every entry of `x` is finite, without a branch per entry: an
/// entry is infinite or NaN exactly when its exponent field is all ones,
/// that is when adding one to the field carries into the sign bit; the
/// carries of all entries are OR-ed (integer lanes, so the loop runs two
/// entries to an SSE register).
#[inline]
fn all_finite(x: &[f64]) -> bool {
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    const ONE: u64 = 0x0010_0000_0000_0000;
    let carry = x
        .iter()
        .fold(0u64, |acc, v| acc | ((v.to_bits() & EXPONENT) + ONE));
    carry >> 63 == 0
}

impl Integrator for Rk4 {
    fn integrate<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t0: f64,
        t1: f64,
        x: &mut [f64],
    ) -> Result<(), IntegratorError> {
        check_call(self.k1.len(), sys.dim(), x.len(), t0, t1)?;
        let span = t1 - t0;
        if span <= 0.0 {
            return Ok(());
        }
        // ceil(r).max(1) without the libm call when one step covers the
        // span (one step a tick, the usual case): ceil(r) <= 1 for r <= 1.
        let r = (span / self.step) - 1e-9;
        let n = if r <= 1.0 { 1 } else { r.ceil() as u64 };
        let nf = n as f64;
        let mut t = t0;
        for k in 1..=n {
            // Times from the step index, so rounding does not accumulate and
            // the last step ends on t1 exactly.
            let t_next = if k == n {
                t1
            } else {
                t0 + span * (k as f64) / nf
            };
            self.one_step(sys, t, t_next - t, x);
            t = t_next;
        }
        if all_finite(x) {
            Ok(())
        } else {
            Err(IntegratorError::NonFinite { t: t1 })
        }
    }

    fn stats(&self) -> IntegratorStats {
        self.stats
    }

    fn reset(&mut self) {
        self.stats = IntegratorStats::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn avx_loops_match_baseline() {
        // Lengths around the lane counts, values of every magnitude and
        // sign, subnormals and zeros of both signs.
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            let e = (seed >> 52) as i32 % 40 - 20;
            let m = (seed & 0xfffff) as f64 / 1048576.0 - 0.5;
            match seed % 17 {
                0 => -0.0,
                1 => 0.0,
                2 => 1e-310,
                _ => m * 10f64.powi(e),
            }
        };
        let mut compared = 0;
        for n in [1, 2, 3, 4, 5, 7, 8, 9, 31, 64, 65] {
            for _ in 0..50 {
                let v: Vec<Vec<f64>> = (0..6).map(|_| (0..n).map(|_| next()).collect()).collect();
                let a = next();
                let (mut t1, mut t2) = (vec![0.0; n], vec![0.0; n]);
                stage_kernel(&mut t1, &v[0], a, &v[1]);
                stage(&mut t2, &v[0], a, &v[1]);
                let (mut x1, mut x2) = (v[5].clone(), v[5].clone());
                combine_kernel(&mut x1, a, &v[0], &v[1], &v[2], &v[3]);
                combine(&mut x2, a, &v[0], &v[1], &v[2], &v[3]);
                let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&t1), bits(&t2), "stage, n = {n}");
                assert_eq!(bits(&x1), bits(&x2), "combine, n = {n}");
                compared += n;
            }
        }
        assert_eq!(compared, 9950);
    }

    #[test]
    fn all_finite_finds_any_non_finite_entry() {
        for n in 0..11 {
            let x: Vec<f64> = (0..n).map(|i| i as f64 * -1.5e300).collect();
            assert!(all_finite(&x), "n {n}");
            for i in 0..n {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let mut y = x.clone();
                    y[i] = bad;
                    assert!(!all_finite(&y), "n {n}, {bad} at {i}");
                }
            }
        }
        assert!(all_finite(&[f64::MAX, f64::MIN, -0.0, 5e-324]));
    }

    /// A nonlinear system of 7 states (not a multiple of the loops' lane
    /// counts): `x_i' = sin(t + x_{i+1}) - 0.3 x_i`.
    struct Ring;
    impl OdeSystem for Ring {
        fn dim(&self) -> usize {
            7
        }
        fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
            for i in 0..7 {
                dx[i] = (t + x[(i + 1) % 7]).sin() - 0.3 * x[i];
            }
        }
    }

    #[test]
    fn steps_are_the_textbook_formula_to_the_bit() {
        let h = 0.013;
        let mut rk4 = Rk4::new(7, h).unwrap();
        let mut x = [0.1, -0.2, 0.3, 0.4, -0.5, 0.6, 0.7];
        let mut r = x;
        let mut t = 0.0;
        for _ in 0..50 {
            rk4.integrate(&mut Ring, t, t + h, &mut x).unwrap();
            // The reference: the same arithmetic, one element at a time.
            let f = |t: f64, x: &[f64; 7]| {
                let mut d = [0.0; 7];
                Ring.rhs(t, x, &mut d);
                d
            };
            let hh = (t + h) - t;
            let k1 = f(t, &r);
            let k2 = f(
                t + 0.5 * hh,
                &std::array::from_fn(|i| r[i] + 0.5 * hh * k1[i]),
            );
            let k3 = f(
                t + 0.5 * hh,
                &std::array::from_fn(|i| r[i] + 0.5 * hh * k2[i]),
            );
            let k4 = f(t + hh, &std::array::from_fn(|i| r[i] + hh * k3[i]));
            for i in 0..7 {
                r[i] += hh / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
            }
            t += h;
            assert_eq!(x, r, "t {t}");
        }
    }
}
