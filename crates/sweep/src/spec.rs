//! Sweep files: a base scenario (or a test procedure), axes over its
//! keys, a design and the metrics to record.
//!
//! ```toml
//! [sweep]
//! scenario = "../scenarios/brake_control.toml"   # relative to this file
//! samples = 1000          # omit for a full factorial of the values/range axes
//! design = "random"       # or "latin_hypercube" (with samples); default "random"
//! seed = 7                # default 0: run i's values depend only on (seed, i)
//! metrics = ["yaw_ratio", "final_speed"]
//!
//! [[sweep.axis]]
//! key = "initial.speed"                          # any scenario key, dotted
//! range = { from = 10.0, to = 25.0, count = 4 }  # scale = "log" for equal ratios
//! [[sweep.axis]]
//! key = "control.yaw"
//! values = ["steer", "brake"]
//! [[sweep.axis]]
//! key = "vehicle.tyre.road_friction"             # vehicle keys via the scenario's [vehicle]
//! distribution = { kind = "uniform", low = 0.4, high = 1.0 }
//! [[sweep.axis]]
//! key = "road.seed"
//! distribution = { kind = "seed" }               # a fresh road for every run
//! ```
//!
//! A sweep of a test procedure names it instead of a scenario; its axes
//! are vehicle keys and `control`, its metrics the procedure's report
//! values and verdicts (see [`crate::procedure`]):
//!
//! ```toml
//! [sweep]
//! procedure = "fmvss126"          # any procedure of `bondsim test`
//! vehicle = "../vehicle/default.toml"   # optional; default Table 1
//! control = "none"                # optional; default "none"
//! samples = 200
//! metrics = ["pass", "yaw_ratio_1_00", "lateral_displacement.margin"]
//! [[sweep.axis]]
//! key = "vehicle.tyre.road_friction"
//! distribution = { kind = "uniform", low = 0.3, high = 1.0 }
//! ```
//!
//! Distributions: `uniform` (low, high), `normal` (mean, std), `lognormal`
//! (mu, sigma of ln x), `truncated_normal` (mean, std, low, high), `seed`.
//! Every table rejects unknown keys; every error names the file, the line
//! and the key.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use sha2::{Digest, Sha256};
use toml::Spanned;

use crate::axis::{Axis, AxisKind, AxisValue, Scale, range_levels};
use crate::distribution::Distribution;
use crate::error::{SweepError, line_of};

/// Largest number of runs a sweep may have.
pub const MAX_RUNS: u64 = 100_000_000;

/// How runs are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Design {
    /// Every combination of the levels of the `values`/`range` axes; the
    /// last axis varies fastest. `seed` axes give each run a fresh seed.
    Factorial,
    /// `samples` runs, each axis drawn independently: a level uniformly
    /// at random, a distribution through its quantile of a uniform draw.
    Random {
        /// Number of runs.
        samples: u64,
    },
    /// `samples` runs in a Latin hypercube: along every axis the
    /// probabilities `(k + U) / samples`, `k = 0..samples`, each used once,
    /// in an order shuffled per axis; levels are hit equally often (to
    /// within one when `samples` is not a multiple of their count).
    LatinHypercube {
        /// Number of runs.
        samples: u64,
    },
}

/// What a sweep runs: a scenario, or a standard test procedure on a
/// vehicle.
#[derive(Debug, Clone, PartialEq)]
pub enum Subject {
    /// A scenario file, resolved against the sweep file's folder; axes
    /// name any of its keys.
    Scenario(PathBuf),
    /// A test procedure of `bondsim test` (`fmvss126`, `iso4138`, ...);
    /// axes name vehicle keys (`vehicle.body.mass`) and the procedure's
    /// options (`control`).
    Procedure(ProcedureSpec),
}

/// `[sweep] procedure = "..."`: the procedure, its vehicle and options.
#[derive(Debug, Clone, PartialEq)]
pub struct ProcedureSpec {
    /// The procedure's name as written.
    pub name: String,
    /// 1-based line of `procedure`, for messages.
    pub line: usize,
    /// The base vehicle file, resolved against the sweep file's folder
    /// (`None`: Table 1, `vehicle/default.toml`).
    pub vehicle: Option<PathBuf>,
    /// The control variant run in every run unless a `control` axis
    /// varies it (`none`, `steer`, `brake`); default `none`.
    pub control: String,
    /// 1-based line of `control` (or of `procedure`).
    pub control_line: usize,
}

/// A parsed, validated sweep file.
///
/// ```
/// use bondsim_sweep::spec::{Design, Subject, SweepSpec};
/// let text = r#"
/// [sweep]
/// scenario = "base.toml"
/// samples = 10
/// seed = 7
/// metrics = ["final_speed"]
/// [[sweep.axis]]
/// key = "initial.speed"
/// range = { from = 10.0, to = 25.0, count = 4 }
/// "#;
/// let spec = SweepSpec::parse_str(text, "dir/sweep.toml".as_ref()).unwrap();
/// assert_eq!(spec.design, Design::Random { samples: 10 });
/// assert_eq!(spec.subject, Subject::Scenario("dir/base.toml".into()));
/// assert_eq!(spec.axes[0].line, 8);
/// let bad = text.replace("count = 4", "count = 0");
/// let e = SweepSpec::parse_str(&bad, "sweep.toml".as_ref()).unwrap_err().to_string();
/// assert!(e.starts_with("sweep.toml:9: `sweep.axis[1].range.count`"), "{e}");
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSpec {
    /// The sweep file as named in messages.
    pub file: String,
    /// SHA-256 of the file's bytes, hex.
    pub hash: String,
    /// What each run runs.
    pub subject: Subject,
    /// The sweep seed.
    pub seed: u64,
    /// How runs are chosen.
    pub design: Design,
    /// Metric names, in column order.
    pub metrics: Vec<String>,
    /// 1-based line of each metric name, for messages.
    pub metric_lines: Vec<usize>,
    /// The axes, in column order.
    pub axes: Vec<Axis>,
    /// Number of runs.
    pub runs: u64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    sweep: RawSweep,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    scenario: Option<Spanned<String>>,
    procedure: Option<Spanned<String>>,
    vehicle: Option<Spanned<String>>,
    control: Option<Spanned<String>>,
    samples: Option<Spanned<i64>>,
    design: Option<Spanned<String>>,
    seed: Option<Spanned<i64>>,
    #[serde(default)]
    metrics: Vec<Spanned<String>>,
    #[serde(default)]
    axis: Vec<Spanned<RawAxis>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxis {
    key: Spanned<String>,
    values: Option<Spanned<Vec<Spanned<toml::Value>>>>,
    range: Option<Spanned<RawRange>>,
    distribution: Option<Spanned<RawDistribution>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRange {
    from: Spanned<f64>,
    to: Spanned<f64>,
    count: Spanned<i64>,
    scale: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDistribution {
    kind: Spanned<String>,
    low: Option<Spanned<f64>>,
    high: Option<Spanned<f64>>,
    mean: Option<Spanned<f64>>,
    std: Option<Spanned<f64>>,
    mu: Option<Spanned<f64>>,
    sigma: Option<Spanned<f64>>,
}

struct Cx<'a> {
    file: &'a str,
    text: &'a str,
}

impl Cx<'_> {
    fn err(
        &self,
        span: std::ops::Range<usize>,
        key: &str,
        message: impl Into<String>,
    ) -> SweepError {
        SweepError::Spec {
            file: self.file.to_string(),
            line: line_of(self.text, span.start),
            key: key.to_string(),
            message: message.into(),
        }
    }
}

/// A dotted scenario key: non-empty parts of letters, digits, `_` and `-`.
fn valid_key(key: &str) -> bool {
    !key.is_empty()
        && key.split('.').all(|p| {
            !p.is_empty()
                && p.chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        })
}

impl SweepSpec {
    /// Reads and parses a sweep file.
    pub fn from_file(path: &Path) -> Result<Self, SweepError> {
        // A regular file of at most 64 MiB (not `/dev/zero`, not a folder).
        let text =
            bondsim_engine::source::read_text(path, bondsim_engine::source::DEFAULT_MAX_BYTES)
                .map_err(|e| {
                    SweepError::io(path, "cannot read", std::io::Error::other(e.reason()))
                })?;
        Self::parse_str(&text, path)
    }

    /// Parses sweep-file `text`; `path` names it in messages and anchors the
    /// scenario path.
    pub fn parse_str(text: &str, path: &Path) -> Result<Self, SweepError> {
        let file = path.display().to_string();
        let raw: RawFile = toml::from_str(text).map_err(|e| {
            // A wrong type, an unknown or a missing key: named by line and
            // dotted key, in the sweep file's terms.
            wrong_type::spec_error(&file, text, &e).unwrap_or_else(|| SweepError::Parse {
                // A syntax error. Each line of the parser's message cut to a
                // readable length: it quotes the offending line, which may
                // be megabytes long.
                file: file.clone(),
                message: e
                    .to_string()
                    .trim_end()
                    .lines()
                    .map(|l| bondsim_engine::source::short(l).into_owned())
                    .collect::<Vec<_>>()
                    .join("\n"),
            })
        })?;
        let cx = Cx { file: &file, text };
        let s = raw.sweep;

        let resolve = |rel: &str| {
            let p = Path::new(rel);
            if p.is_absolute() {
                p.to_path_buf()
            } else {
                path.parent().unwrap_or(Path::new("")).join(p)
            }
        };
        let subject = match (&s.scenario, &s.procedure) {
            (Some(_), Some(p)) => {
                return Err(cx.err(
                    p.span(),
                    "sweep.procedure",
                    "either `scenario` or `procedure`, not both",
                ));
            }
            (None, None) => {
                return Err(SweepError::Spec {
                    file: file.clone(),
                    line: 1,
                    key: "sweep.scenario".into(),
                    message: "a base scenario file (`scenario = \"...\"`) or a test procedure (`procedure = \"fmvss126\"`)".into(),
                });
            }
            (Some(scen), None) => {
                for (key, v) in [("sweep.vehicle", &s.vehicle), ("sweep.control", &s.control)] {
                    if let Some(v) = v {
                        return Err(cx.err(v.span(), key, "only with `procedure` (a scenario names its vehicle and controllers itself: sweep its `vehicle.` and `control.` keys)"));
                    }
                }
                if scen.get_ref().trim().is_empty() {
                    return Err(cx.err(
                        scen.span(),
                        "sweep.scenario",
                        "expected a path to a scenario file, found an empty string",
                    ));
                }
                Subject::Scenario(resolve(scen.get_ref()))
            }
            (None, Some(p)) => {
                if p.get_ref().trim().is_empty() {
                    return Err(cx.err(
                        p.span(),
                        "sweep.procedure",
                        "expected a test procedure's name (fmvss126, r140, iso4138, iso7401, ...), found an empty string",
                    ));
                }
                let vehicle = match &s.vehicle {
                    Some(v) if v.get_ref().trim().is_empty() => {
                        return Err(cx.err(
                            v.span(),
                            "sweep.vehicle",
                            "expected a path to a vehicle file, found an empty string",
                        ));
                    }
                    Some(v) => Some(resolve(v.get_ref())),
                    None => None,
                };
                let line = line_of(text, p.span().start);
                let (control, control_line) = match &s.control {
                    Some(c) => (
                        c.get_ref().trim().to_string(),
                        line_of(text, c.span().start),
                    ),
                    None => ("none".to_string(), line),
                };
                Subject::Procedure(ProcedureSpec {
                    name: p.get_ref().trim().to_string(),
                    line,
                    vehicle,
                    control,
                    control_line,
                })
            }
        };

        let seed = match &s.seed {
            None => 0,
            Some(v) if *v.get_ref() >= 0 => *v.get_ref() as u64,
            Some(v) => {
                return Err(cx.err(
                    v.span(),
                    "sweep.seed",
                    format!("expected an integer >= 0, found {}", v.get_ref()),
                ));
            }
        };
        let samples = match &s.samples {
            None => None,
            Some(v) if (1..=MAX_RUNS as i64).contains(v.get_ref()) => Some(*v.get_ref() as u64),
            Some(v) => {
                return Err(cx.err(
                    v.span(),
                    "sweep.samples",
                    format!(
                        "expected an integer in 1..={MAX_RUNS}, found {}",
                        v.get_ref()
                    ),
                ));
            }
        };
        let design = match (&s.design, samples) {
            (None, None) => Design::Factorial,
            (None, Some(n)) => Design::Random { samples: n },
            (Some(d), n) => match (d.get_ref().as_str(), n) {
                ("factorial", None) => Design::Factorial,
                ("random", Some(n)) => Design::Random { samples: n },
                ("latin_hypercube", Some(n)) => Design::LatinHypercube { samples: n },
                ("factorial", Some(_)) => {
                    return Err(cx.err(d.span(), "sweep.design", "expected no `samples` with design = \"factorial\" (a factorial runs every combination)"));
                }
                ("random" | "latin_hypercube", None) => {
                    return Err(cx.err(
                        d.span(),
                        "sweep.design",
                        format!(
                            "design = \"{}\" needs `samples` (the number of runs)",
                            d.get_ref()
                        ),
                    ));
                }
                (other, _) => {
                    return Err(cx.err(d.span(), "sweep.design", format!("expected \"factorial\", \"random\" or \"latin_hypercube\", found \"{other}\"")));
                }
            },
        };

        let mut metrics = Vec::new();
        let mut metric_lines = Vec::new();
        for (i, m) in s.metrics.iter().enumerate() {
            let name = m.get_ref().trim();
            if name.is_empty() {
                return Err(cx.err(
                    m.span(),
                    &format!("sweep.metrics[{}]", i + 1),
                    "expected a metric name, found an empty string",
                ));
            }
            if metrics.iter().any(|x: &String| x == name) {
                return Err(cx.err(
                    m.span(),
                    &format!("sweep.metrics[{}]", i + 1),
                    format!("metric `{name}` is listed twice"),
                ));
            }
            metrics.push(name.to_string());
            metric_lines.push(line_of(text, m.span().start));
        }

        let mut axes: Vec<Axis> = Vec::new();
        for (i, a) in s.axis.iter().enumerate() {
            let axis = parse_axis(&cx, i + 1, a.get_ref(), a.span())?;
            if let Some(prev) = axes.iter().find(|p| p.key == axis.key) {
                return Err(cx.err(
                    a.get_ref().key.span(),
                    &format!("sweep.axis[{}].key", i + 1),
                    format!("`{}` is already an axis (line {})", axis.key, prev.line),
                ));
            }
            if let Subject::Procedure(p) = &subject
                && !(axis.key.starts_with("vehicle.")
                    || axis.key == "control"
                    || crate::procedure::is_gain_key(&axis.key))
            {
                return Err(cx.err(a.get_ref().key.span(), &format!("sweep.axis[{}].key", i + 1), format!("a vehicle key (`vehicle.body.mass`, `vehicle.tyre.road_friction`, ...), `control` or a yaw controller's key (`control.steer.ki`, `control.brake.kp`, ...) for a sweep of procedure `{}`, found `{}`", p.name, axis.key)));
            }
            if axis.key == "vehicle.file" {
                return Err(cx.err(a.get_ref().key.span(), &format!("sweep.axis[{}].key", i + 1), "a key with a number, string or boolean value; `vehicle.file` cannot vary (sweep the vehicle's keys instead)"));
            }
            if let (Design::Factorial, AxisKind::Distribution(_)) = (design, &axis.kind) {
                return Err(cx.err(a.get_ref().key.span(), &format!("sweep.axis[{}]", i + 1), "a distribution needs `samples` (random or Latin-hypercube runs); a full factorial takes only `values` and `range` axes (and `seed`)"));
            }
            axes.push(axis);
        }

        let runs = match design {
            Design::Random { samples } | Design::LatinHypercube { samples } => samples,
            Design::Factorial => {
                let mut n: u64 = 1;
                for a in &axes {
                    if let AxisKind::Levels(l) = &a.kind {
                        n = n.saturating_mul(l.len() as u64);
                    }
                }
                if n > MAX_RUNS {
                    let span = s.axis.last().map_or(0..0, |a| a.span());
                    return Err(cx.err(
                        span,
                        "sweep.axis",
                        format!(
                            "a factorial of at most {MAX_RUNS} runs; these axes make {}",
                            factorial_size(&axes)
                        ),
                    ));
                }
                n
            }
        };

        let hash = hex(&Sha256::digest(text.as_bytes()));
        Ok(Self {
            file,
            hash,
            subject,
            seed,
            design,
            metrics,
            metric_lines,
            axes,
            runs,
        })
    }
}

/// Lower-case hex of `bytes`.
pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn parse_axis(
    cx: &Cx,
    index: usize,
    a: &RawAxis,
    span: std::ops::Range<usize>,
) -> Result<Axis, SweepError> {
    let base = format!("sweep.axis[{index}]");
    let key = a.key.get_ref().trim().to_string();
    if !valid_key(&key) {
        return Err(cx.err(a.key.span(), &format!("{base}.key"), format!("expected a dotted scenario key such as `initial.speed` or `vehicle.tyre.road_friction`, found `{key}`")));
    }
    let given = [
        a.values.is_some(),
        a.range.is_some(),
        a.distribution.is_some(),
    ]
    .iter()
    .filter(|b| **b)
    .count();
    if given != 1 {
        return Err(cx.err(
            span,
            &base,
            format!("exactly one of `values`, `range` or `distribution`; found {given}"),
        ));
    }
    let line = line_of(cx.text, a.key.span().start);
    let kind = if let Some(values) = &a.values {
        let mut out = Vec::new();
        for (j, v) in values.get_ref().iter().enumerate() {
            let k = format!("{base}.values[{}]", j + 1);
            let value = AxisValue::from_toml(v.get_ref())
                .ok_or_else(|| cx.err(v.span(), &k, "expected a number, string or boolean"))?;
            if let AxisValue::Float(f) = value
                && !f.is_finite()
            {
                return Err(cx.err(v.span(), &k, format!("expected a finite number, found {f}")));
            }
            if out.contains(&value) {
                return Err(cx.err(v.span(), &k, format!("value {value} is listed twice")));
            }
            out.push(value);
        }
        if out.is_empty() {
            return Err(cx.err(
                values.span(),
                &format!("{base}.values"),
                "expected at least one value",
            ));
        }
        AxisKind::Levels(out)
    } else if let Some(r) = &a.range {
        let r = r.get_ref();
        let k = |f: &str| format!("{base}.range.{f}");
        let (from, to) = (*r.from.get_ref(), *r.to.get_ref());
        if !from.is_finite() {
            return Err(cx.err(
                r.from.span(),
                &k("from"),
                format!("expected a finite number, found {from}"),
            ));
        }
        if !to.is_finite() {
            return Err(cx.err(
                r.to.span(),
                &k("to"),
                format!("expected a finite number, found {to}"),
            ));
        }
        let count = *r.count.get_ref();
        if !(1..=1_000_000).contains(&count) {
            return Err(cx.err(
                r.count.span(),
                &k("count"),
                format!("expected an integer in 1..=1000000, found {count}"),
            ));
        }
        if count == 1 && from != to {
            return Err(cx.err(
                r.count.span(),
                &k("count"),
                "at least 2 levels to go from `from` to `to` (count = 1 only with from = to)",
            ));
        }
        if count > 1 && from == to {
            return Err(cx.err(
                r.to.span(),
                &k("to"),
                format!("a value different from `from` = {from} (or count = 1)"),
            ));
        }
        let scale = match r.scale.as_ref().map(|s| (s.get_ref().as_str(), s.span())) {
            None | Some(("linear", _)) => Scale::Linear,
            Some(("log", sp)) => {
                if !(from > 0.0 && to > 0.0) {
                    return Err(cx.err(
                        sp,
                        &k("scale"),
                        format!(
                            "from > 0 and to > 0 for a log scale, found from = {from}, to = {to}"
                        ),
                    ));
                }
                Scale::Log
            }
            Some((other, sp)) => {
                return Err(cx.err(
                    sp,
                    &k("scale"),
                    format!("expected \"linear\" or \"log\", found \"{other}\""),
                ));
            }
        };
        let levels = range_levels(from, to, count as usize, scale);
        // Levels closer than a float can tell apart (a range over a few
        // subnormals) would be the same run twice, as duplicate `values`.
        if let Some(w) = levels.windows(2).find(|w| w[0] == w[1]) {
            return Err(cx.err(
                r.count.span(),
                &k("count"),
                format!(
                    "levels that differ: {count} levels from {from:?} to {to:?} include {:?} twice (fewer levels or a wider range)",
                    w[0]
                ),
            ));
        }
        AxisKind::Levels(levels.into_iter().map(AxisValue::Float).collect())
    } else {
        let Some(d) = &a.distribution else {
            unreachable!("one of the three is given")
        };
        let d = d.get_ref();
        let k = |f: &str| format!("{base}.distribution.{f}");
        let kind = d.kind.get_ref().as_str();
        let fields: [(&str, &Option<Spanned<f64>>); 6] = [
            ("low", &d.low),
            ("high", &d.high),
            ("mean", &d.mean),
            ("std", &d.std),
            ("mu", &d.mu),
            ("sigma", &d.sigma),
        ];
        let wanted: &[&str] = match kind {
            "uniform" => &["low", "high"],
            "normal" => &["mean", "std"],
            "lognormal" => &["mu", "sigma"],
            "truncated_normal" => &["mean", "std", "low", "high"],
            "seed" => &[],
            other => {
                return Err(cx.err(d.kind.span(), &k("kind"), format!("expected \"uniform\", \"normal\", \"lognormal\", \"truncated_normal\" or \"seed\", found \"{other}\"")));
            }
        };
        for (name, v) in &fields {
            if let Some(v) = v
                && !wanted.contains(name)
            {
                return Err(cx.err(
                    v.span(),
                    &k(name),
                    format!(
                        "no such parameter for kind = \"{kind}\" (it takes {})",
                        if wanted.is_empty() {
                            "none".to_string()
                        } else {
                            wanted.join(", ")
                        }
                    ),
                ));
            }
        }
        let get = |name: &str| -> Result<f64, SweepError> {
            let (_, v) = fields
                .iter()
                .find(|(n, _)| *n == name)
                .expect("known field");
            v.as_ref().map(|s| *s.get_ref()).ok_or_else(|| {
                cx.err(
                    d.kind.span(),
                    &k(name),
                    format!("a value (required for kind = \"{kind}\")"),
                )
            })
        };
        let dist = match kind {
            "seed" => None,
            "uniform" => Some(Distribution::Uniform {
                low: get("low")?,
                high: get("high")?,
            }),
            "normal" => Some(Distribution::Normal {
                mean: get("mean")?,
                std: get("std")?,
            }),
            "lognormal" => Some(Distribution::LogNormal {
                mu: get("mu")?,
                sigma: get("sigma")?,
            }),
            _ => Some(Distribution::TruncatedNormal {
                mean: get("mean")?,
                std: get("std")?,
                low: get("low")?,
                high: get("high")?,
            }),
        };
        match dist {
            None => AxisKind::Seed,
            Some(dist) => {
                if let Err((name, message)) = dist.validate() {
                    let sp = fields
                        .iter()
                        .find(|(n, _)| *n == name)
                        .and_then(|(_, v)| v.as_ref().map(|s| s.span()))
                        .unwrap_or(d.kind.span());
                    return Err(cx.err(sp, &k(name), message));
                }
                AxisKind::Distribution(dist)
            }
        }
    };
    Ok(Axis { key, kind, line })
}

mod wrong_type;

/// The number of runs of a full factorial of `axes`, in words: exact up
/// to `u64::MAX`, else its size as a power of ten (`about 1e24`), never a
/// saturated count.
fn factorial_size(axes: &[Axis]) -> String {
    let mut n: u64 = 1;
    let mut log10 = 0.0;
    let mut overflow = false;
    for a in axes {
        if let AxisKind::Levels(l) = &a.kind {
            log10 += (l.len() as f64).log10();
            match n.checked_mul(l.len() as u64) {
                Some(m) => n = m,
                None => overflow = true,
            }
        }
    }
    if overflow {
        format!("about 1e{}", log10.round())
    } else {
        n.to_string()
    }
}

#[cfg(test)]
mod tests;
