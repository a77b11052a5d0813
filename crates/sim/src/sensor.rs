//! Sensor pipelines: what a controller sees of a true signal.
//!
//! Each measured signal passes through its own [`Sensor`], whose stages are
//! applied in this order, each off by default:
//!
//! 1. first-order lag (sensor dynamics), time constant `lag`;
//! 2. pure delay (transport or bus latency), `delay`;
//! 3. sample and hold at `sample_period` (between samples the last sample
//!    is held);
//! 4. additive bias and Gaussian noise (a new draw at each sample, held with
//!    it);
//! 5. quantisation to a multiple of `quantum`.
//!
//! The sensor is clocked by the simulation tick `dt`: [`Sensor::sample`] is
//! called once per tick. Delays and sample periods must be whole multiples
//! of the tick. Noise comes from a ChaCha8 generator seeded with the
//! simulation seed and a stream number derived from the sensor's signal
//! name, so each sensor's noise is independent of the others, of their
//! order, and of which other sensors exist; the same seed gives the same
//! noise bit for bit.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::Deserialize;

use crate::error::{ParamError, finite, integer_ratio, non_negative, positive};

/// Settings of one sensor; every stage is off at its default value 0.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorConfig {
    /// Sample period \[s\]; 0 samples at every tick. Must be a multiple of the
    /// tick. Too large: the controller acts on stale values, loops may go
    /// unstable.
    pub sample_period: f64,
    /// Standard deviation of additive white Gaussian noise \[signal unit\];
    /// 0 is noise-free. Too large drowns the signal; a PI controller
    /// integrates it into a random walk of the command.
    pub noise_std: f64,
    /// Constant additive bias \[signal unit\]; default 0. A bias on a
    /// measured error makes a PI controller act at rest.
    pub bias: f64,
    /// Time constant of a first-order lag \[s\]; 0 is no lag. Too large adds
    /// phase lag that destabilises feedback loops.
    pub lag: f64,
    /// Pure delay \[s\]; 0 is none. Must be a multiple of the tick. Like the
    /// lag, but phase lag grows with frequency without bound.
    pub delay: f64,
    /// Quantisation step \[signal unit\]; 0 is no quantisation. The output is
    /// rounded to the nearest multiple. Too large: limit cycles in loops.
    pub quantum: f64,
}

/// Longest delay line \[ticks\]: 1e6 values (8 MB).
pub const MAX_DELAY_TICKS: usize = 1_000_000;

impl SensorConfig {
    /// Checks every value against the simulation tick `dt` \[s\].
    pub fn validate(&self, dt: f64) -> Result<(), ParamError> {
        non_negative("sample_period", self.sample_period)?;
        non_negative("noise_std", self.noise_std)?;
        finite("bias", self.bias)?;
        non_negative("lag", self.lag)?;
        non_negative("delay", self.delay)?;
        non_negative("quantum", self.quantum)?;
        if self.sample_period > 0.0 && integer_ratio(self.sample_period, dt).is_none() {
            return Err(ParamError::new(
                "sample_period",
                "0 or a whole multiple of the simulation tick",
                self.sample_period,
            ));
        }
        if self.delay > 0.0 && integer_ratio(self.delay, dt).is_none() {
            return Err(ParamError::new(
                "delay",
                "0 or a whole multiple of the simulation tick",
                self.delay,
            ));
        }
        // The delay line holds one value per tick of delay.
        if self.delay / dt > MAX_DELAY_TICKS as f64 {
            return Err(ParamError::new(
                "delay",
                "at most 1e6 ticks of delay (1000 s at a 1 ms tick; sensor delays are milliseconds)",
                self.delay,
            ));
        }
        Ok(())
    }

    /// True when every stage is off: the sensor passes the signal through.
    pub fn is_ideal(&self) -> bool {
        *self == Self::default()
    }
}

/// Stream number of a sensor's noise generator: the 64-bit FNV-1a hash of
/// its signal name.
pub fn stream_of(name: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.as_bytes() {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// A running sensor pipeline; allocation-free after construction.
///
/// ```
/// use bondsim_sim::sensor::{Sensor, SensorConfig};
/// let cfg = SensorConfig { delay: 0.003, ..Default::default() };
/// let mut s = Sensor::new(&cfg, 0.001, 7, 0).unwrap();
/// let out: Vec<f64> = (0..6).map(|k| s.sample(k as f64)).collect();
/// assert_eq!(out, [0.0, 0.0, 0.0, 0.0, 1.0, 2.0]);
/// ```
#[derive(Debug, Clone)]
pub struct Sensor {
    cfg: SensorConfig,
    /// Lag update gain `1 - exp(-dt / lag)`; 1 when there is no lag.
    lag_gain: f64,
    lag_state: f64,
    /// Ring buffer of the lagged signal, `delay / dt + 1` long.
    ring: Vec<f64>,
    head: usize,
    /// Ticks between samples.
    every: u64,
    tick: u64,
    held: f64,
    started: bool,
    seed: u64,
    stream: u64,
    rng: ChaCha8Rng,
}

impl Sensor {
    /// A sensor clocked every `dt` \[s\] with noise from stream `stream` of
    /// seed `seed` (see [`stream_of`]).
    pub fn new(cfg: &SensorConfig, dt: f64, seed: u64, stream: u64) -> Result<Self, ParamError> {
        positive("tick", dt)?;
        cfg.validate(dt)?;
        let lag_gain = if cfg.lag > 0.0 {
            -(-dt / cfg.lag).exp_m1()
        } else {
            1.0
        };
        let n_delay = if cfg.delay > 0.0 {
            integer_ratio(cfg.delay, dt).unwrap_or(0)
        } else {
            0
        };
        let every = if cfg.sample_period > 0.0 {
            integer_ratio(cfg.sample_period, dt).unwrap_or(1) as u64
        } else {
            1
        };
        Ok(Self {
            cfg: *cfg,
            lag_gain,
            lag_state: 0.0,
            ring: vec![0.0; n_delay + 1],
            head: 0,
            every,
            tick: 0,
            held: 0.0,
            started: false,
            seed,
            stream,
            rng: Self::rng(seed, stream),
        })
    }

    fn rng(seed: u64, stream: u64) -> ChaCha8Rng {
        let mut r = ChaCha8Rng::seed_from_u64(seed);
        r.set_stream(stream);
        r
    }

    /// The settings.
    pub fn config(&self) -> &SensorConfig {
        &self.cfg
    }

    /// Returns to the state after construction (same noise sequence).
    pub fn reset(&mut self) {
        self.lag_state = 0.0;
        self.ring.fill(0.0);
        self.head = 0;
        self.tick = 0;
        self.held = 0.0;
        self.started = false;
        self.rng = Self::rng(self.seed, self.stream);
    }

    /// Feeds the true value at the current tick and returns the measured
    /// value. Call exactly once per tick. The lag and the delay line start
    /// at the first value fed (the sensor is taken to have been on for a
    /// long time before the run).
    pub fn sample(&mut self, truth: f64) -> f64 {
        if !self.started {
            self.lag_state = truth;
            self.ring.fill(truth);
            self.started = true;
        }
        // 1. lag, exact for a signal held over the tick.
        if self.cfg.lag > 0.0 {
            self.lag_state += self.lag_gain * (truth - self.lag_state);
        } else {
            self.lag_state = truth;
        }
        // 2. delay: write the newest, read the one `len - 1` ticks old.
        let len = self.ring.len();
        self.ring[self.head] = self.lag_state;
        self.head = (self.head + 1) % len;
        let delayed = self.ring[self.head % len];
        // 3-4. sample and hold, with bias and noise drawn at the sample.
        if self.tick.is_multiple_of(self.every) {
            let noise = if self.cfg.noise_std > 0.0 {
                let z: f64 = self.rng.sample(StandardNormal);
                self.cfg.noise_std * z
            } else {
                0.0
            };
            self.held = delayed + self.cfg.bias + noise;
        }
        self.tick += 1;
        // 5. quantisation.
        if self.cfg.quantum > 0.0 {
            (self.held / self.cfg.quantum).round() * self.cfg.quantum
        } else {
            self.held
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.001;

    fn sensor(cfg: SensorConfig) -> Sensor {
        Sensor::new(&cfg, DT, 42, stream_of("speed")).unwrap()
    }

    #[test]
    fn ideal_sensor_passes_through() {
        let mut s = sensor(SensorConfig::default());
        for k in 0..100 {
            let x = (k as f64 * 0.37).sin();
            assert_eq!(s.sample(x), x);
        }
    }

    #[test]
    fn lag_step_response_is_exponential() {
        let tau = 0.05;
        let mut s = sensor(SensorConfig {
            lag: tau,
            ..Default::default()
        });
        assert_eq!(s.sample(0.0), 0.0);
        // A unit step applied at tick 1 and held.
        for k in 1..=300 {
            let y = s.sample(1.0);
            let expected = 1.0 - (-(k as f64) * DT / tau).exp();
            assert!((y - expected).abs() < 1e-12, "tick {k}: {y} vs {expected}");
        }
    }

    #[test]
    fn delay_is_exact() {
        let mut s = sensor(SensorConfig {
            delay: 0.025,
            ..Default::default()
        });
        let input: Vec<f64> = (0..200).map(|k| (k as f64).powi(2)).collect();
        let out: Vec<f64> = input.iter().map(|&x| s.sample(x)).collect();
        for k in 25..200 {
            assert_eq!(out[k], input[k - 25]);
        }
        for v in &out[..25] {
            assert_eq!(*v, input[0]);
        }
    }

    #[test]
    fn sample_and_hold() {
        let mut s = sensor(SensorConfig {
            sample_period: 0.004,
            ..Default::default()
        });
        let out: Vec<f64> = (0..12).map(|k| s.sample(k as f64)).collect();
        assert_eq!(out, [0., 0., 0., 0., 4., 4., 4., 4., 8., 8., 8., 8.]);
    }

    #[test]
    fn quantisation_rounds_to_nearest_step() {
        let mut s = sensor(SensorConfig {
            quantum: 0.5,
            ..Default::default()
        });
        for (x, q) in [
            (0.0, 0.0),
            (0.24, 0.0),
            (0.26, 0.5),
            (1.1, 1.0),
            (-0.8, -1.0),
        ] {
            assert_eq!(s.sample(x), q);
        }
    }

    #[test]
    fn bias_adds() {
        let mut s = sensor(SensorConfig {
            bias: 0.25,
            ..Default::default()
        });
        assert_eq!(s.sample(1.0), 1.25);
    }

    #[test]
    fn noise_has_the_set_mean_and_std() {
        let sigma = 0.02;
        let mut s = sensor(SensorConfig {
            noise_std: sigma,
            bias: 0.1,
            ..Default::default()
        });
        let n = 200_000;
        let v: Vec<f64> = (0..n).map(|_| s.sample(0.0)).collect();
        let mean = v.iter().sum::<f64>() / n as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        assert!((mean - 0.1).abs() < 4.0 * sigma / (n as f64).sqrt());
        assert!((var.sqrt() / sigma - 1.0).abs() < 0.01);
    }

    #[test]
    fn noise_is_deterministic_per_seed_and_stream() {
        let cfg = SensorConfig {
            noise_std: 1.0,
            ..Default::default()
        };
        let run = |seed, stream| {
            let mut s = Sensor::new(&cfg, DT, seed, stream).unwrap();
            (0..64)
                .map(|_| s.sample(0.0).to_bits())
                .collect::<Vec<u64>>()
        };
        assert_eq!(run(1, 5), run(1, 5));
        assert_ne!(run(1, 5), run(2, 5));
        assert_ne!(run(1, 5), run(1, 6));
        let mut s = Sensor::new(&cfg, DT, 1, 5).unwrap();
        let first: Vec<u64> = (0..64).map(|_| s.sample(0.0).to_bits()).collect();
        s.reset();
        let again: Vec<u64> = (0..64).map(|_| s.sample(0.0).to_bits()).collect();
        assert_eq!(first, again);
        assert_ne!(stream_of("speed"), stream_of("position"));
    }

    #[test]
    fn stages_compose_in_order() {
        // Lag-free delay of 2 ticks, then sampling every 2 ticks, quantised.
        let mut s = sensor(SensorConfig {
            delay: 0.002,
            sample_period: 0.002,
            quantum: 1.0,
            ..Default::default()
        });
        let out: Vec<f64> = (0..8).map(|k| s.sample(k as f64 + 0.2)).collect();
        assert_eq!(out, [0., 0., 0., 0., 2., 2., 4., 4.]);
    }

    #[test]
    fn bad_settings_are_rejected() {
        let bad = [
            SensorConfig {
                lag: -1.0,
                ..Default::default()
            },
            SensorConfig {
                noise_std: f64::NAN,
                ..Default::default()
            },
            SensorConfig {
                delay: 0.0015,
                ..Default::default()
            },
            SensorConfig {
                sample_period: 0.0025,
                ..Default::default()
            },
            SensorConfig {
                bias: f64::INFINITY,
                ..Default::default()
            },
        ];
        for cfg in bad {
            assert!(Sensor::new(&cfg, DT, 0, 0).is_err(), "{cfg:?}");
        }
        assert!(Sensor::new(&SensorConfig::default(), 0.0, 0, 0).is_err());
    }
}
