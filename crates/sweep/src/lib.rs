//! Parameter sweeps and Monte Carlo runs over bondsim scenarios.
//!
//! A sweep file ([`spec`]) names a base scenario, axes over any of its
//! keys (vehicle keys through its `[vehicle]` section), or a standard test
//! procedure with axes over vehicle keys ([`procedure`]), a design (full
//! factorial, random or Latin-hypercube samples) and the metrics to record.
//! Run `i`'s values depend only on the sweep seed and `i` ([`plan`]), so a
//! run gives the same row whichever thread, shard ([`shard`]) or machine
//! runs it. [`runner`] checks every run of a shard before any starts, runs
//! them on a rayon pool and appends each row to `results.csv`
//! ([`results`]) as it finishes; [`merge`] joins the shards' folders into
//! the table one process would have written, byte for byte. [`stats`]
//! gives the per-metric statistics of `summary.md`.
//!
//! | module | concept |
//! |---|---|
//! | [`spec`] | the sweep file |
//! | [`axis`] | axis keys, levels, values |
//! | [`distribution`] | the distributions of Monte Carlo axes |
//! | [`plan`] | run index -> axis values |
//! | [`shard`] | `K/N` shards, from flags or Slurm / Kubernetes variables |
//! | [`apply`] | axis values into the scenario, through its parser |
//! | [`metrics`] | the by-name metric interface the runner calls |
//! | [`procedure`] | sweeps of a test procedure: vehicle keys in, report values out |
//! | [`runner`] | checking and running a shard |
//! | [`results`] | `results.csv` |
//! | [`manifest`] | `manifest.json` |
//! | [`merge`] | shards into one folder |
//! | [`stats`] | mean, standard deviation, percentiles, pass rates |
//!
//! This crate draws no figures and computes no metric: the CLI passes the
//! metrics library in and draws the figures from the table.

#![warn(missing_docs)]

pub mod apply;
pub mod axis;
pub mod distribution;
pub mod error;
pub mod manifest;
pub mod merge;
pub mod metrics;
pub mod plan;
pub mod procedure;
pub mod results;
pub mod runner;
pub mod shard;
pub mod spec;
pub mod stats;

pub use error::SweepError;
pub use runner::{RunOptions, Sweep, SweepReport};
