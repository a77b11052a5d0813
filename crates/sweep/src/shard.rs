//! Shards: which runs one process does, so a scheduler's array of tasks
//! (a Slurm job array, a Kubernetes Indexed Job) covers a sweep exactly
//! once.
//!
//! Shard `K` of `N` (K counting from 0) runs `K, K + N, K + 2N, ...`:
//! interleaved rather than in blocks, so that shards of a factorial whose
//! first axis changes the run time (a longer duration, a faster car) get
//! equal work.

use std::fmt;

use crate::error::SweepError;

/// Shard `index` of `count`.
///
/// ```
/// use bondsim_sweep::shard::Shard;
/// let s: Shard = "1/4".parse().unwrap();
/// assert_eq!(s.runs(10).collect::<Vec<_>>(), vec![1, 5, 9]);
/// assert!("5/4".parse::<Shard>().unwrap_err().to_string().contains("0 to 3"));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, `0..count`.
    pub index: u64,
    /// Number of shards, >= 1.
    pub count: u64,
}

impl Default for Shard {
    /// The whole sweep: shard 0 of 1.
    fn default() -> Self {
        Self { index: 0, count: 1 }
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

fn shard_err(spec: &str, message: impl Into<String>) -> SweepError {
    SweepError::Shard {
        spec: spec.to_string(),
        message: message.into(),
    }
}

impl Shard {
    /// Checks `index < count`, `count >= 1`; `spec` names the source in
    /// the error.
    pub fn new(index: u64, count: u64, spec: &str) -> Result<Self, SweepError> {
        if count == 0 {
            return Err(shard_err(spec, "the shard count must be at least 1"));
        }
        if index >= count {
            return Err(shard_err(
                spec,
                format!(
                    "the shard index counts from 0 to {} for {count} shards, found {index}",
                    count - 1
                ),
            ));
        }
        Ok(Self { index, count })
    }

    /// The runs of this shard among `runs` runs, ascending.
    pub fn runs(&self, runs: u64) -> impl Iterator<Item = u64> + use<> {
        (self.index..runs).step_by(self.count as usize)
    }

    /// Whether run `run` belongs to this shard.
    pub fn contains(&self, run: u64) -> bool {
        run % self.count == self.index
    }

    /// The shard from the environment of a scheduler task, if any:
    /// `SLURM_ARRAY_TASK_ID` with `SLURM_ARRAY_TASK_COUNT` (offset by
    /// `SLURM_ARRAY_TASK_MIN`, step 1 required), else
    /// `JOB_COMPLETION_INDEX` (Kubernetes Indexed Job) with `count` (from
    /// `--shard-count`) or `BONDSIM_SHARD_COUNT`. `env` looks a variable up
    /// (`std::env::var(..).ok()` in the CLI; a map in tests).
    pub fn from_env(
        env: impl Fn(&str) -> Option<String>,
        count: Option<u64>,
    ) -> Result<Option<Self>, SweepError> {
        let num = |name: &str| -> Result<Option<u64>, SweepError> {
            match env(name) {
                None => Ok(None),
                Some(v) => v.trim().parse::<u64>().map(Some).map_err(|_| {
                    shard_err(&format!("{name}={v}"), "expected a non-negative integer")
                }),
            }
        };
        if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
            let spec = format!("SLURM_ARRAY_TASK_ID={id}");
            let n = match count {
                Some(n) => n,
                None => num("SLURM_ARRAY_TASK_COUNT")?.ok_or_else(|| {
                    shard_err(
                        &spec,
                        "SLURM_ARRAY_TASK_COUNT is not set (pass --shard-count N)",
                    )
                })?,
            };
            if let Some(step) = num("SLURM_ARRAY_TASK_STEP")?
                && step != 1
            {
                return Err(shard_err(
                    &spec,
                    format!(
                        "an array with step 1 (--array=0-{}), found step {step}",
                        n.saturating_sub(1)
                    ),
                ));
            }
            let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let index = id
                .checked_sub(min)
                .ok_or_else(|| shard_err(&spec, format!("below SLURM_ARRAY_TASK_MIN={min}")))?;
            return Self::new(index, n, &format!("{spec} of SLURM_ARRAY_TASK_COUNT={n}")).map(Some);
        }
        if let Some(id) = num("JOB_COMPLETION_INDEX")? {
            let spec = format!("JOB_COMPLETION_INDEX={id}");
            let n = match count {
                Some(n) => n,
                None => num("BONDSIM_SHARD_COUNT")?.ok_or_else(|| {
                    shard_err(
                        &spec,
                        "the shard count is not known: pass --shard-count N (the Job's `completions`) or set BONDSIM_SHARD_COUNT",
                    )
                })?,
            };
            return Self::new(id, n, &format!("{spec} of {n}")).map(Some);
        }
        // A count without an index is a task that would run the whole
        // sweep in every copy (a Job that is not Indexed, an array variable
        // lost): refused rather than run as shard 0/1.
        let given = [
            ("--shard-count", count.is_some()),
            ("BONDSIM_SHARD_COUNT", env("BONDSIM_SHARD_COUNT").is_some()),
            (
                "SLURM_ARRAY_TASK_COUNT",
                env("SLURM_ARRAY_TASK_COUNT").is_some(),
            ),
        ];
        if let Some((name, _)) = given.iter().find(|(_, set)| *set) {
            return Err(shard_err(
                name,
                "a shard count without the task's index: set SLURM_ARRAY_TASK_ID (a Slurm array task) or JOB_COMPLETION_INDEX (a Kubernetes Indexed Job), or pass --shard K/N",
            ));
        }
        Ok(None)
    }
}

impl std::str::FromStr for Shard {
    type Err = SweepError;

    /// `K/N`, e.g. `0/4` .. `3/4`.
    fn from_str(s: &str) -> Result<Self, SweepError> {
        let bad = || shard_err(s, "expected K/N with integers 0 <= K < N, e.g. 0/4");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let k: u64 = k.trim().parse().map_err(|_| bad())?;
        let n: u64 = n.trim().parse().map_err(|_| bad())?;
        Self::new(k, n, s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let m: BTreeMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k| m.get(k).cloned()
    }

    #[test]
    fn shards_partition_the_runs() {
        for n in 1..6 {
            let mut seen = vec![0; 23];
            for k in 0..n {
                let s = Shard::new(k, n, "t").unwrap();
                for r in s.runs(23) {
                    assert!(s.contains(r));
                    seen[r as usize] += 1;
                }
            }
            assert!(seen.iter().all(|&c| c == 1), "{n}: {seen:?}");
        }
    }

    #[test]
    fn bad_specs_are_rejected() {
        for s in ["5/4", "4/4", "0/0", "1", "a/b", "-1/3", ""] {
            let e = s.parse::<Shard>().unwrap_err().to_string();
            assert!(e.starts_with(&format!("shard {s}:")), "{e}");
        }
    }

    #[test]
    fn slurm_and_kubernetes_variables() {
        let s = Shard::from_env(
            env(&[
                ("SLURM_ARRAY_TASK_ID", "2"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ]),
            None,
        )
        .unwrap();
        assert_eq!(s, Some(Shard { index: 2, count: 4 }));
        // An array 1-4 counts from its minimum.
        let s = Shard::from_env(
            env(&[
                ("SLURM_ARRAY_TASK_ID", "4"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
                ("SLURM_ARRAY_TASK_MIN", "1"),
            ]),
            None,
        )
        .unwrap();
        assert_eq!(s, Some(Shard { index: 3, count: 4 }));
        let e = Shard::from_env(
            env(&[
                ("SLURM_ARRAY_TASK_ID", "2"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
                ("SLURM_ARRAY_TASK_STEP", "2"),
            ]),
            None,
        )
        .unwrap_err();
        assert!(e.to_string().contains("step 1"), "{e}");
        let s = Shard::from_env(env(&[("JOB_COMPLETION_INDEX", "3")]), Some(8)).unwrap();
        assert_eq!(s, Some(Shard { index: 3, count: 8 }));
        let e = Shard::from_env(env(&[("JOB_COMPLETION_INDEX", "3")]), None).unwrap_err();
        assert!(e.to_string().contains("--shard-count"), "{e}");
        let e = Shard::from_env(env(&[("JOB_COMPLETION_INDEX", "8")]), Some(8)).unwrap_err();
        assert!(e.to_string().contains("0 to 7"), "{e}");
        let e = Shard::from_env(env(&[("JOB_COMPLETION_INDEX", "x")]), Some(8)).unwrap_err();
        assert!(e.to_string().contains("JOB_COMPLETION_INDEX=x"), "{e}");
        assert_eq!(Shard::from_env(env(&[]), None).unwrap(), None);
        // A count without an index would run the whole sweep in every task.
        for (vars, count, name) in [
            (&[][..], Some(3), "--shard-count"),
            (
                &[("BONDSIM_SHARD_COUNT", "4")][..],
                None,
                "BONDSIM_SHARD_COUNT",
            ),
            (
                &[("SLURM_ARRAY_TASK_COUNT", "4")][..],
                None,
                "SLURM_ARRAY_TASK_COUNT",
            ),
        ] {
            let e = Shard::from_env(env(vars), count).unwrap_err().to_string();
            assert!(
                e.contains(name) && e.contains("a shard count without the task's index"),
                "{e}"
            );
        }
    }
}
