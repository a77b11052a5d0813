//! Frequency-response estimation from a broadband test: the H1 estimate
//! `H1(f) = G_xy(f) / G_xx(f)` from Welch-averaged cross- and auto-spectra
//! (Hann window, 50 % overlap, each segment's linear trend removed), with
//! the coherence `gamma^2(f) = |G_xy|^2 / (G_xx G_yy)`; and the seeded
//! random steering input it is used with ([`RandomSteer`]).
//!
//! WHY this estimator: it is the one of ISO 7401's random-input method and
//! of every modal-testing handbook. Averaging over segments is what makes
//! the estimate consistent (one unaveraged record's ratio `Y / X` has a
//! variance that does not fall with the record's length), the window keeps
//! the leakage of strong low-frequency content from biasing the weak high
//! frequencies, H1 is unbiased by noise on the output (the vehicle's
//! response to what is not the steer: the road, the speed hold, nonlinear
//! distortion), and the coherence says, frequency by frequency, how much of
//! the output is linearly explained by the input: below about 0.9 the
//! point is not to be trusted.
//!
//! The spectra are evaluated at the segment's Fourier frequencies
//! `k / T` (`T` the segment length) by direct summation: a few dozen
//! frequencies of a few thousand samples, no FFT needed.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use thiserror::Error;

/// Why an estimate could not be made.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SpectralError {
    /// The input and output records differ in length, or a value is not
    /// finite.
    #[error("{0}")]
    Record(String),
    /// A setting is out of range.
    #[error("`{key}`: expected {expected}, found {found}")]
    Setting {
        /// The setting.
        key: &'static str,
        /// What is valid.
        expected: &'static str,
        /// The value.
        found: f64,
    },
    /// The record is shorter than two segments.
    #[error(
        "the record of {samples} samples is too short for {segment} samples a segment: at least two (half-overlapping) segments are needed"
    )]
    TooShort {
        /// Samples in the record.
        samples: usize,
        /// Samples a segment.
        segment: usize,
    },
    /// The input has no power at a frequency asked for.
    #[error("the input has no power at {0} Hz")]
    NoInput(f64),
}

/// One frequency of an estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResponsePoint {
    /// Frequency \[Hz\].
    pub frequency: f64,
    /// `|H1|` \[output unit per input unit\].
    pub gain: f64,
    /// `arg H1` \[deg\], unwrapped along the frequencies from the lowest
    /// (whose phase is in (-180, 180\]).
    pub phase_deg: f64,
    /// Coherence `gamma^2` \[-\], 0..1.
    pub coherence: f64,
    /// Normalised random error of the gain ([`random_error`]) \[-\]; also
    /// the phase's standard deviation \[rad\].
    pub random_error: f64,
}

/// An H1 estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// The frequencies, ascending.
    pub points: Vec<ResponsePoint>,
    /// Segments averaged.
    pub segments: usize,
    /// Frequency resolution `1 / T` \[Hz\].
    pub resolution: f64,
}

/// The H1 estimate of the response of `y` to `x`, both sampled every `dt`
/// \[s\], at the Fourier frequencies `k / T` of segments of `segment`
/// samples (`T = segment dt`) from `f_min` to `f_max` \[Hz\] inclusive.
/// Segments overlap by half; each has its linear trend removed and a Hann
/// window applied.
///
/// ```
/// use bondsim_safety::spectral::{RandomSteer, h1};
/// // y = 2 x delayed by 0.1 s: gain 2, phase -36 deg at 1 Hz.
/// let dt = 0.01;
/// let input = RandomSteer { seed: 1, rms: 1.0, f_lo: 0.05, f_hi: 3.0, spacing: 0.01, fade: 0.0 };
/// let x: Vec<f64> = input.rows(dt, 120.0).iter().map(|r| r.1).collect();
/// let y: Vec<f64> = (0..x.len()).map(|k| if k >= 10 { 2.0 * x[k - 10] } else { 0.0 }).collect();
/// let e = h1(&x, &y, dt, 1000, 0.5, 2.0).unwrap();
/// let p = e.points.iter().find(|p| (p.frequency - 1.0).abs() < 1e-9).unwrap();
/// assert!((p.gain - 2.0).abs() < 0.02, "{p:?}");
/// assert!((p.phase_deg + 36.0).abs() < 1.0, "{p:?}");
/// assert!(p.coherence > 0.99);
/// ```
pub fn h1(
    x: &[f64],
    y: &[f64],
    dt: f64,
    segment: usize,
    f_min: f64,
    f_max: f64,
) -> Result<Estimate, SpectralError> {
    if x.len() != y.len() {
        return Err(SpectralError::Record(format!(
            "input and output records differ in length ({} and {} samples)",
            x.len(),
            y.len()
        )));
    }
    if let Some(k) = x.iter().chain(y).position(|v| !v.is_finite()) {
        return Err(SpectralError::Record(format!(
            "sample {} of the {} is not finite",
            k % x.len().max(1),
            if k < x.len() { "input" } else { "output" }
        )));
    }
    let bad = |key, expected, found| SpectralError::Setting {
        key,
        expected,
        found,
    };
    if !(dt.is_finite() && dt > 0.0) {
        return Err(bad("dt", "a finite sample interval > 0, in s", dt));
    }
    if segment < 8 {
        return Err(bad("segment", "at least 8 samples", segment as f64));
    }
    let hop = segment / 2;
    if x.len() < segment + hop {
        return Err(SpectralError::TooShort {
            samples: x.len(),
            segment,
        });
    }
    let t_seg = segment as f64 * dt;
    let resolution = 1.0 / t_seg;
    let nyquist = 0.5 / dt;
    if !(f_min.is_finite() && f_min > 0.0) {
        return Err(bad("f_min", "a frequency > 0, in Hz", f_min));
    }
    if !(f_max.is_finite() && f_max >= f_min && f_max < nyquist) {
        return Err(bad(
            "f_max",
            "a frequency >= f_min and below the Nyquist frequency",
            f_max,
        ));
    }
    let k_lo = (f_min / resolution - 1e-9).ceil().max(1.0) as usize;
    let k_hi = (f_max / resolution + 1e-9).floor() as usize;
    let bins: Vec<usize> = (k_lo..=k_hi).collect();
    let window: Vec<f64> = (0..segment)
        .map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / segment as f64).cos())
        .collect();
    let mut gxx = vec![0.0; bins.len()];
    let mut gyy = vec![0.0; bins.len()];
    let mut gxy = vec![(0.0, 0.0); bins.len()];
    let mut xs = vec![0.0; segment];
    let mut ys = vec![0.0; segment];
    let mut segments = 0;
    let mut start = 0;
    while start + segment <= x.len() {
        detrend_window(&x[start..start + segment], &window, &mut xs);
        detrend_window(&y[start..start + segment], &window, &mut ys);
        for (b, &k) in bins.iter().enumerate() {
            let (xr, xi) = dft(&xs, k);
            let (yr, yi) = dft(&ys, k);
            gxx[b] += xr * xr + xi * xi;
            gyy[b] += yr * yr + yi * yi;
            // conj(X) Y
            gxy[b].0 += xr * yr + xi * yi;
            gxy[b].1 += xr * yi - xi * yr;
        }
        segments += 1;
        start += hop;
    }
    let mut points = Vec::with_capacity(bins.len());
    let mut last_phase: Option<f64> = None;
    for (b, &k) in bins.iter().enumerate() {
        let f = k as f64 / t_seg;
        if gxx[b] <= 1e-300 {
            return Err(SpectralError::NoInput(f));
        }
        let (hr, hi) = (gxy[b].0 / gxx[b], gxy[b].1 / gxx[b]);
        let mut phase = hi.atan2(hr).to_degrees();
        if let Some(p) = last_phase {
            phase -= 360.0 * ((phase - p) / 360.0).round();
        }
        last_phase = Some(phase);
        let cross = gxy[b].0 * gxy[b].0 + gxy[b].1 * gxy[b].1;
        let coherence = if gyy[b] > 0.0 {
            (cross / (gxx[b] * gyy[b])).clamp(0.0, 1.0)
        } else {
            0.0
        };
        points.push(ResponsePoint {
            frequency: f,
            gain: hr.hypot(hi),
            phase_deg: phase,
            coherence,
            random_error: random_error(coherence, segments),
        });
    }
    Ok(Estimate {
        points,
        segments,
        resolution,
    })
}

/// The normalised random error of an H1 gain estimate (Bendat & Piersol,
/// *Random Data*, 4th ed., eq. 9.90): `sqrt(1 - gamma^2) / (gamma sqrt(2
/// n))` for coherence `gamma^2` and `n` averaged segments \[-\]; the
/// phase's standard deviation in radians is the same number. (Half-
/// overlapping Hann segments are nearly independent: `n` is their count.)
///
/// ```
/// use bondsim_safety::spectral::random_error;
/// assert!((random_error(0.99, 10) - 0.0225).abs() < 1e-4);
/// assert_eq!(random_error(1.0, 10), 0.0);
/// ```
pub fn random_error(coherence: f64, segments: usize) -> f64 {
    let g2 = coherence.clamp(1e-12, 1.0);
    (1.0 - g2).sqrt() / (g2.sqrt() * (2.0 * segments.max(1) as f64).sqrt())
}

/// `out = window * (v - its least-squares line)`.
fn detrend_window(v: &[f64], window: &[f64], out: &mut [f64]) {
    let n = v.len() as f64;
    let mean_i = 0.5 * (n - 1.0);
    let mean_v = v.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, &vi) in v.iter().enumerate() {
        let di = i as f64 - mean_i;
        sxy += di * (vi - mean_v);
        sxx += di * di;
    }
    let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    for (i, o) in out.iter_mut().enumerate() {
        *o = window[i] * (v[i] - mean_v - slope * (i as f64 - mean_i));
    }
}

/// `sum_i v_i exp(-2 pi j k i / n)` as (re, im), by a rotating phasor
/// (renormalised every 256 samples against drift).
fn dft(v: &[f64], k: usize) -> (f64, f64) {
    let n = v.len();
    let step = -std::f64::consts::TAU * k as f64 / n as f64;
    let (s, c) = step.sin_cos();
    let (mut pr, mut pi) = (1.0f64, 0.0f64);
    let (mut re, mut im) = (0.0, 0.0);
    for (i, &vi) in v.iter().enumerate() {
        if i % 256 == 0 {
            let (si, ci) = (step * i as f64).sin_cos();
            pr = ci;
            pi = si;
        }
        re += vi * pr;
        im += vi * pi;
        let r = pr * c - pi * s;
        pi = pr * s + pi * c;
        pr = r;
    }
    (re, im)
}

/// A seeded random steering input: a sum of sines at every multiple of
/// `spacing` from `f_lo` to `f_hi`, equal amplitudes, phases drawn
/// uniformly from the seed, scaled to the RMS `rms`, faded in over `fade`
/// by a raised cosine (a steer table starts at 0). Its spectrum is flat
/// over the band and empty outside it (no steering above `f_hi`, which the
/// tyres' relaxation and the wheel-hop modes would otherwise see); the same
/// seed gives the same input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RandomSteer {
    /// Seed of the phases.
    pub seed: u64,
    /// RMS angle once faded in \[rad\].
    pub rms: f64,
    /// Lowest component \[Hz\] (> 0).
    pub f_lo: f64,
    /// Highest component \[Hz\] (>= f_lo).
    pub f_hi: f64,
    /// Spacing of the components \[Hz\] (> 0): far below the estimate's
    /// resolution, so every analysis band holds many components and the
    /// sum behaves as random noise (not a periodic multisine).
    pub spacing: f64,
    /// Fade-in time \[s\] (>= 0).
    pub fade: f64,
}

impl RandomSteer {
    /// The rows (t \[s\], angle \[rad\]) every `dt` \[s\] from 0 to
    /// `duration` \[s\], for [`bondsim_drive::driver::SteerProfile::table`].
    pub fn rows(&self, dt: f64, duration: f64) -> Vec<(f64, f64)> {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let m = ((self.f_hi - self.f_lo) / self.spacing + 1e-9).floor() as usize + 1;
        let comps: Vec<(f64, f64)> = (0..m)
            .map(|j| {
                (
                    std::f64::consts::TAU * (self.f_lo + self.spacing * j as f64),
                    std::f64::consts::TAU * rng.random::<f64>(),
                )
            })
            .collect();
        let amp = self.rms * (2.0 / m as f64).sqrt();
        let n = (duration / dt).round() as usize;
        (0..=n)
            .map(|k| {
                let t = k as f64 * dt;
                let ramp = if t >= self.fade {
                    1.0
                } else {
                    0.5 - 0.5 * (std::f64::consts::PI * t / self.fade).cos()
                };
                let v: f64 = comps.iter().map(|(w, p)| (w * t + p).sin()).sum();
                (t, amp * ramp * v)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bicycle::Bicycle;
    use bondsim_vehicle::params::VehicleParams;

    /// The linear bicycle model driven by the random steer: the H1 estimate
    /// against the model's closed-form yaw-rate response.
    #[test]
    fn h1_of_the_bicycle_model_is_its_closed_form_response() {
        let bike = Bicycle::from_params(&VehicleParams::default());
        let u = 80.0 / 3.6;
        let dt = 0.01;
        let rows = RandomSteer {
            seed: 7,
            rms: 0.1,
            f_lo: 0.05,
            f_hi: 3.0,
            spacing: 0.01,
            fade: 2.0,
        }
        .rows(dt, 65.0);
        let table = |t: f64| {
            let k = ((t / dt).floor() as usize).min(rows.len() - 2);
            let (t0, a0) = rows[k];
            let (t1, a1) = rows[k + 1];
            a0 + (a1 - a0) * ((t - t0) / (t1 - t0)).clamp(0.0, 1.0)
        };
        let out = bike.simulate(u, table, 0.001, 65.0);
        // Every 10th RK4 step is an output sample at the rows' times.
        let from = 500; // 5 s
        let x: Vec<f64> = rows[from..].iter().map(|r| r.1).collect();
        let y: Vec<f64> = (from..rows.len()).map(|k| out[10 * k].1).collect();
        let e = h1(&x, &y, dt, 1000, 0.1, 2.5).unwrap();
        assert_eq!(e.segments, 11);
        assert_eq!(e.points.len(), 25);
        let mut worst: f64 = 0.0;
        for p in &e.points {
            let (g, ph) = bike.yaw_response(u, p.frequency);
            // The estimate's normalised random error (Bendat & Piersol):
            // sqrt(1 - gamma^2) / (gamma sqrt(2 n)); with no noise it is the
            // leakage of the response to input outside each segment.
            let eps = random_error(p.coherence, e.segments);
            let rel = p.gain / g - 1.0;
            let dphi = (p.phase_deg - ph).to_radians();
            worst = worst.max(rel.abs().max(dphi.abs()) / eps);
            assert!(p.coherence > 0.99, "{p:?}");
            assert!(
                rel.abs() < 3.5 * eps + 1e-3,
                "{p:?}: gain {g}, {rel} > 3.5 x {eps}"
            );
            assert!(dphi.abs() < 3.5 * eps + 1e-3, "{p:?}: phase {ph}");
        }
        eprintln!("bicycle H1: largest error {worst:.2} times the random error");
    }

    /// A 2nd-order system with uncorrelated noise on the output: H1 stays
    /// unbiased, the coherence falls where the noise dominates, as gamma^2
    /// = S / (S + N) says. (Damping 0.5: the resonance's half-power
    /// bandwidth, 1 Hz, is wide against the Hann window's 0.15 Hz, so the
    /// resolution bias, -(1/3) (0.15 / 1)^2 = -0.75 %, stays below the
    /// random error; at damping 0.2 it is -5 % at the peak and the
    /// coherence there drops to 0.92 without any noise.)
    #[test]
    fn output_noise_lowers_the_coherence_not_the_gain() {
        let (wn, zeta) = (std::f64::consts::TAU * 1.0, 0.5);
        let dt = 0.005;
        let rows = RandomSteer {
            seed: 3,
            rms: 1.0,
            f_lo: 0.05,
            f_hi: 4.0,
            spacing: 0.01,
            fade: 1.0,
        }
        .rows(dt, 120.0);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (mut p, mut v) = (0.0f64, 0.0f64);
        let mut y = Vec::with_capacity(rows.len());
        for &(_, u) in &rows {
            y.push(p);
            // Semi-implicit Euler at 1/20 of the sample interval.
            for _ in 0..20 {
                let h = dt / 20.0;
                v += h * (wn * wn * (u - p) - 2.0 * zeta * wn * v);
                p += h * v;
            }
        }
        let sigma = 0.5;
        let noisy: Vec<f64> = y
            .iter()
            .map(|v| {
                // Uniform noise of standard deviation sigma.
                v + sigma * 3f64.sqrt() * (2.0 * rng.random::<f64>() - 1.0)
            })
            .collect();
        let x: Vec<f64> = rows.iter().map(|r| r.1).collect();
        let e = h1(&x, &noisy, dt, 2000, 0.2, 3.0).unwrap();
        // One-sided PSDs: the input's rms^2 spread over its 3.95 Hz band,
        // the noise's sigma^2 over 0 .. the Nyquist frequency.
        let (sxx, snn) = (1.0 / 3.95, sigma * sigma / (0.5 / dt));
        for q in &e.points {
            let s = std::f64::consts::TAU * q.frequency;
            let g = wn * wn / ((wn * wn - s * s).powi(2) + (2.0 * zeta * wn * s).powi(2)).sqrt();
            let rel = q.gain / g - 1.0;
            let theory = g * g * sxx / (g * g * sxx + snn);
            assert!(rel.abs() < 3.5 * q.random_error + 0.01, "{q:?} against {g}");
            // The coherence estimate's standard deviation (Bendat &
            // Piersol eq. 9.82): sqrt(2) gamma (1 - gamma^2) / sqrt(n).
            let sd = 2f64.sqrt() * theory.sqrt() * (1.0 - theory) / (e.segments as f64).sqrt();
            assert!(
                (q.coherence - theory).abs() < 3.0 * sd + 0.02,
                "{q:?}: coherence theory {theory} +- {sd}"
            );
        }
        let at = |f: f64| {
            e.points
                .iter()
                .find(|p| (p.frequency - f).abs() < 1e-9)
                .copied()
                .unwrap()
        };
        // Near resonance the response dominates; at 3 Hz the noise does.
        assert!(at(1.0).coherence > 0.95, "{:?}", at(1.0));
        assert!(at(3.0).coherence < at(1.0).coherence - 0.1, "{:?}", at(3.0));
    }

    #[test]
    fn bad_records_and_settings_are_errors() {
        let x = vec![1.0; 100];
        assert!(matches!(
            h1(&x, &x[..99], 0.01, 20, 1.0, 2.0),
            Err(SpectralError::Record(_))
        ));
        let mut n = x.clone();
        n[5] = f64::NAN;
        assert!(h1(&n, &x, 0.01, 20, 1.0, 2.0).is_err());
        assert!(matches!(
            h1(&x, &x, 0.01, 80, 1.0, 2.0),
            Err(SpectralError::TooShort { .. })
        ));
        assert!(h1(&x, &x, 0.0, 20, 1.0, 2.0).is_err());
        assert!(h1(&x, &x, 0.01, 20, 1.0, 60.0).is_err());
        // A constant input has no power once detrended.
        assert!(matches!(
            h1(&x, &x, 0.01, 20, 5.0, 10.0),
            Err(SpectralError::NoInput(_))
        ));
        // The same seed, the same input.
        let r = RandomSteer {
            seed: 1,
            rms: 0.1,
            f_lo: 0.1,
            f_hi: 2.0,
            spacing: 0.05,
            fade: 1.0,
        };
        assert_eq!(r.rows(0.01, 5.0), r.rows(0.01, 5.0));
        assert_eq!(r.rows(0.01, 5.0)[0], (0.0, 0.0));
        assert_ne!(
            r.rows(0.01, 5.0),
            RandomSteer { seed: 2, ..r }.rows(0.01, 5.0)
        );
    }
}
