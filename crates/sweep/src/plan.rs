//! Which values run `i` gets.
//!
//! A run's values depend only on the sweep (its axes, design and seed) and
//! the run index: each run draws from its own ChaCha8 stream, `stream = i`
//! of the generator seeded with the sweep seed, so the same run gets the
//! same values whichever thread, shard or machine computes it, and
//! whether or not the runs before it were computed. The Latin hypercube
//! also needs, per axis, one permutation of the strata, drawn from a
//! stream of its own (`2^63 + axis`) and the same everywhere.

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::axis::{AxisKind, AxisValue};
use crate::spec::{Design, SweepSpec};

/// Largest Latin-hypercube sample (the per-axis permutations are held in
/// memory: 4 bytes a run and axis).
pub const MAX_LHS_SAMPLES: u64 = 10_000_000;

/// The run table of a sweep, computed on demand.
///
/// ```
/// use bondsim_sweep::plan::Plan;
/// use bondsim_sweep::spec::SweepSpec;
/// let spec = SweepSpec::parse_str(r#"
/// [sweep]
/// scenario = "s.toml"
/// [[sweep.axis]]
/// key = "initial.speed"
/// values = [10.0, 20.0]
/// [[sweep.axis]]
/// key = "control.yaw"
/// values = ["steer", "brake", "none"]
/// "#, "sweep.toml".as_ref()).unwrap();
/// let plan = Plan::new(&spec);
/// assert_eq!(plan.runs(), 6);
/// assert_eq!(plan.values(4)[0].to_string(), "20.0");
/// assert_eq!(plan.values(4)[1].to_string(), "brake");
/// ```
#[derive(Debug, Clone)]
pub struct Plan {
    seed: u64,
    design: Design,
    kinds: Vec<AxisKind>,
    runs: u64,
    /// Per axis, the stratum of each run (Latin hypercube only).
    strata: Vec<Vec<u32>>,
}

/// A probability in (0, 1) from 53 random bits (never 0 or 1, so every
/// quantile is finite).
fn unit(raw: u64) -> f64 {
    ((raw >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// The generator of run `run`.
fn stream(seed: u64, run: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(run);
    rng
}

impl Plan {
    /// The plan of `spec`.
    pub fn new(spec: &SweepSpec) -> Self {
        let kinds: Vec<AxisKind> = spec.axes.iter().map(|a| a.kind.clone()).collect();
        let runs = spec.runs;
        let mut strata = Vec::new();
        if let Design::LatinHypercube { samples } = spec.design {
            let n = samples.min(MAX_LHS_SAMPLES) as u32;
            for j in 0..kinds.len() {
                let mut rng = stream(spec.seed, (1u64 << 63) + j as u64);
                let mut perm: Vec<u32> = (0..n).collect();
                for i in (1..n as usize).rev() {
                    let k = rng.random_range(0..=i);
                    perm.swap(i, k);
                }
                strata.push(perm);
            }
        }
        Self {
            seed: spec.seed,
            design: spec.design,
            kinds,
            runs,
            strata,
        }
    }

    /// Number of runs.
    pub fn runs(&self) -> u64 {
        self.runs
    }

    /// The values of run `run` (< [`Plan::runs`]), one per axis.
    pub fn values(&self, run: u64) -> Vec<AxisValue> {
        let mut rng = stream(self.seed, run);
        // Mixed-radix digits of a factorial run: the last axis fastest.
        let mut digits = vec![0usize; self.kinds.len()];
        if self.design == Design::Factorial {
            let mut rest = run;
            for (d, kind) in digits.iter_mut().zip(&self.kinds).rev() {
                if let AxisKind::Levels(l) = kind {
                    let n = l.len() as u64;
                    *d = (rest % n) as usize;
                    rest /= n;
                }
            }
        }
        let mut out = Vec::with_capacity(self.kinds.len());
        for (j, kind) in self.kinds.iter().enumerate() {
            // One draw per axis per run, in axis order, whatever the kind.
            let raw = rng.next_u64();
            let u = unit(raw);
            let p = match self.design {
                Design::LatinHypercube { samples } => {
                    (f64::from(self.strata[j][run as usize]) + u) / samples as f64
                }
                _ => u,
            };
            out.push(match kind {
                AxisKind::Seed => AxisValue::Int((raw >> 1) as i64),
                AxisKind::Levels(l) => {
                    let i = if self.design == Design::Factorial {
                        digits[j]
                    } else {
                        ((p * l.len() as f64) as usize).min(l.len() - 1)
                    };
                    l[i].clone()
                }
                AxisKind::Distribution(d) => AxisValue::Float(d.quantile(p)),
            });
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> SweepSpec {
        SweepSpec::parse_str(text, "t.toml".as_ref()).unwrap()
    }

    const MC: &str = r#"
[sweep]
scenario = "s.toml"
samples = 400
seed = 7
design = "DESIGN"
[[sweep.axis]]
key = "initial.speed"
range = { from = 10.0, to = 25.0, count = 4 }
[[sweep.axis]]
key = "vehicle.tyre.road_friction"
distribution = { kind = "uniform", low = 0.4, high = 1.0 }
[[sweep.axis]]
key = "road.seed"
distribution = { kind = "seed" }
"#;

    #[test]
    fn a_run_depends_only_on_seed_and_index() {
        let plan = Plan::new(&spec(&MC.replace("DESIGN", "random")));
        let forward: Vec<_> = (0..400).map(|i| plan.values(i)).collect();
        let backward: Vec<_> = (0..400).rev().map(|i| plan.values(i)).collect();
        for i in 0..400 {
            assert_eq!(forward[i], backward[399 - i]);
        }
        // A different seed changes the values.
        let other = Plan::new(&spec(
            &MC.replace("DESIGN", "random")
                .replace("seed = 7", "seed = 8"),
        ));
        assert_ne!(other.values(0), plan.values(0));
        // Seeds differ between runs.
        let seeds: std::collections::BTreeSet<String> =
            forward.iter().map(|v| v[2].to_string()).collect();
        assert_eq!(seeds.len(), 400);
    }

    #[test]
    fn random_draws_cover_the_distribution() {
        let plan = Plan::new(&spec(&MC.replace("DESIGN", "random")));
        let mu: Vec<f64> = (0..400)
            .map(|i| plan.values(i)[1].as_f64().unwrap())
            .collect();
        assert!(mu.iter().all(|m| (0.4..=1.0).contains(m)));
        let mean = mu.iter().sum::<f64>() / 400.0;
        // Uniform mean 0.7, std of the mean 0.6/sqrt(12*400) = 0.0087.
        assert!((mean - 0.7).abs() < 0.035, "{mean}");
    }

    #[test]
    fn latin_hypercube_fills_every_stratum_once() {
        let plan = Plan::new(&spec(&MC.replace("DESIGN", "latin_hypercube")));
        let mut strata = vec![0; 400];
        let mut levels = [0; 4];
        for i in 0..400 {
            let v = plan.values(i);
            let mu = v[1].as_f64().unwrap();
            strata[((mu - 0.4) / 0.6 * 400.0) as usize] += 1;
            let speed = v[0].as_f64().unwrap();
            levels[((speed - 10.0) / 5.0).round() as usize] += 1;
        }
        assert!(strata.iter().all(|&n| n == 1));
        assert_eq!(levels, [100; 4]);
    }

    #[test]
    fn factorial_counts_with_the_last_axis_fastest() {
        let s = spec(
            r#"
[sweep]
scenario = "s.toml"
[[sweep.axis]]
key = "a.x"
values = [1, 2]
[[sweep.axis]]
key = "road.seed"
distribution = { kind = "seed" }
[[sweep.axis]]
key = "a.y"
range = { from = 0.0, to = 1.0, count = 3 }
"#,
        );
        let plan = Plan::new(&s);
        assert_eq!(plan.runs(), 6);
        let cells: Vec<(String, String)> = (0..6)
            .map(|i| {
                let v = plan.values(i);
                (v[0].to_string(), v[2].to_string())
            })
            .collect();
        assert_eq!(cells[0], ("1".into(), "0.0".into()));
        assert_eq!(cells[2], ("1".into(), "1.0".into()));
        assert_eq!(cells[3], ("2".into(), "0.0".into()));
        assert_eq!(cells[5], ("2".into(), "1.0".into()));
    }
}
