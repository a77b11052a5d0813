//! A value of the wrong TOML type in a sweep file (`values = 3.0`,
//! `range = "a"`, `distribution = 5`), told as the file's line, the dotted
//! key (`sweep.axis[1].values`) and what the key takes, with an example.
//!
//! WHY: the TOML deserializer knows only the Rust types it was asked for
//! ("expected a sequence", "expected struct RawRange"); the span of its
//! error is looked up in the parsed document (which keeps every span) to
//! find the key, and the key's expectation is written here in the sweep
//! file's own terms.

use std::ops::Range;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use crate::error::{SweepError, line_of};

/// What each key of a sweep file takes, with an example; `[]` stands for
/// any index of a list (`sweep.axis[2]` is `sweep.axis[]`).
const EXPECTED: &[(&str, &str)] = &[
    ("sweep", "a table `[sweep]`"),
    (
        "sweep.scenario",
        "a path to a scenario file as a string, e.g. `scenario = \"../scenarios/uncontrolled.toml\"`",
    ),
    (
        "sweep.procedure",
        "a test procedure's name as a string, e.g. `procedure = \"fmvss126\"`",
    ),
    (
        "sweep.vehicle",
        "a path to a vehicle file as a string, e.g. `vehicle = \"../vehicle/default.toml\"`",
    ),
    (
        "sweep.control",
        "\"none\", \"steer\" or \"brake\" as a string, e.g. `control = \"steer\"`",
    ),
    (
        "sweep.samples",
        "an integer number of runs, e.g. `samples = 100`",
    ),
    (
        "sweep.design",
        "\"factorial\", \"random\" or \"latin_hypercube\" as a string, e.g. `design = \"latin_hypercube\"`",
    ),
    ("sweep.seed", "an integer >= 0, e.g. `seed = 7`"),
    (
        "sweep.metrics",
        "a list of metric names, e.g. `metrics = [\"yaw_ratio\", \"final_speed\"]`",
    ),
    (
        "sweep.metrics[]",
        "a metric name as a string, e.g. `\"final_speed\"`",
    ),
    (
        "sweep.axis",
        "axes as `[[sweep.axis]]` tables, each with `key` and one of `values`, `range` and `distribution`",
    ),
    (
        "sweep.axis[]",
        "a `[[sweep.axis]]` table with `key` and one of `values`, `range` and `distribution`",
    ),
    (
        "sweep.axis[].key",
        "a dotted scenario key as a string, e.g. `key = \"initial.speed\"`",
    ),
    (
        "sweep.axis[].values",
        "a list of values, e.g. `values = [10.0, 15.0, 20.0]` or `values = [\"steer\", \"brake\"]` (one value is a list of one: `values = [3.0]`)",
    ),
    (
        "sweep.axis[].range",
        "a table of `from`, `to` and `count`, e.g. `range = { from = 10.0, to = 25.0, count = 4 }`",
    ),
    ("sweep.axis[].range.from", "a number, e.g. `from = 10.0`"),
    ("sweep.axis[].range.to", "a number, e.g. `to = 25.0`"),
    (
        "sweep.axis[].range.count",
        "an integer number of levels, e.g. `count = 4`",
    ),
    (
        "sweep.axis[].range.scale",
        "\"linear\" or \"log\" as a string, e.g. `scale = \"log\"`",
    ),
    (
        "sweep.axis[].distribution",
        "a table with `kind` and its parameters, e.g. `distribution = { kind = \"uniform\", low = 0.4, high = 1.0 }`",
    ),
    (
        "sweep.axis[].distribution.kind",
        "\"uniform\", \"normal\", \"lognormal\", \"truncated_normal\" or \"seed\" as a string, e.g. `kind = \"normal\"`",
    ),
    (
        "sweep.axis[].distribution.low",
        "a number, e.g. `low = 0.4`",
    ),
    (
        "sweep.axis[].distribution.high",
        "a number, e.g. `high = 1.0`",
    ),
    (
        "sweep.axis[].distribution.mean",
        "a number, e.g. `mean = 0.8`",
    ),
    (
        "sweep.axis[].distribution.std",
        "a number > 0, e.g. `std = 0.1`",
    ),
    (
        "sweep.axis[].distribution.mu",
        "a number (the mean of ln x), e.g. `mu = 0.0`",
    ),
    (
        "sweep.axis[].distribution.sigma",
        "a number > 0 (the standard deviation of ln x), e.g. `sigma = 0.2`",
    ),
];

/// The dotted path (1-based list indices: `sweep.axis[1].values`) and
/// span of the node of `doc` at the error's `span`: an exact key or value
/// span first, otherwise the deepest key, or value that is not a table,
/// containing its start.
fn node_at<'a, 'i>(
    doc: &'a DeTable<'i>,
    span: &Range<usize>,
) -> Option<(String, &'a Spanned<DeValue<'i>>)> {
    struct Best<'a, 'i> {
        exact: bool,
        depth: usize,
        path: String,
        value: &'a Spanned<DeValue<'i>>,
    }
    fn visit<'a, 'i>(
        path: String,
        depth: usize,
        key: Option<Range<usize>>,
        value: &'a Spanned<DeValue<'i>>,
        span: &Range<usize>,
        best: &mut Option<Best<'a, 'i>>,
    ) {
        let vspan = value.span();
        let is_table = matches!(value.get_ref(), DeValue::Table(_));
        let exact = key.as_ref() == Some(span) || vspan == *span;
        let contains = key.as_ref().is_some_and(|k| k.contains(&span.start))
            || (!is_table && vspan.contains(&span.start));
        if exact || contains {
            let better = best
                .as_ref()
                .is_none_or(|b| (exact && !b.exact) || (exact == b.exact && depth > b.depth));
            if better {
                *best = Some(Best {
                    exact,
                    depth,
                    path: path.clone(),
                    value,
                });
            }
        }
        match value.get_ref() {
            DeValue::Table(t) => {
                for (k, v) in t.iter() {
                    let p = if path.is_empty() {
                        k.get_ref().to_string()
                    } else {
                        format!("{path}.{}", k.get_ref())
                    };
                    visit(p, depth + 1, Some(k.span()), v, span, best);
                }
            }
            DeValue::Array(a) => {
                for (i, v) in a.iter().enumerate() {
                    visit(format!("{path}[{}]", i + 1), depth + 1, None, v, span, best);
                }
            }
            _ => {}
        }
    }
    let mut best = None;
    for (k, v) in doc.iter() {
        visit(
            k.get_ref().to_string(),
            1,
            Some(k.span()),
            v,
            span,
            &mut best,
        );
    }
    best.map(|b| (b.path, b.value))
}

/// `path` with every list index replaced by `[]`.
fn pattern(path: &str) -> String {
    let mut out = String::with_capacity(path.len());
    let mut in_index = false;
    for c in path.chars() {
        match c {
            '[' => {
                in_index = true;
                out.push_str("[]");
            }
            ']' => in_index = false,
            _ if in_index => {}
            _ => out.push(c),
        }
    }
    out
}

/// The value as a user reads it: its text in the file and its TOML type.
fn found(text: &str, value: &Spanned<DeValue<'_>>) -> String {
    let kind = match value.get_ref() {
        DeValue::String(_) => "a string",
        DeValue::Integer(_) => "an integer",
        DeValue::Float(_) => "a number",
        DeValue::Boolean(_) => "a boolean",
        DeValue::Datetime(_) => "a date",
        DeValue::Array(_) => "a list",
        DeValue::Table(_) => return "a table".into(),
    };
    let span = value.span();
    let written = text.get(span).unwrap_or("").trim();
    format!(
        "`{}` ({kind})",
        bondsim_engine::source::short(written).replace('\n', " ")
    )
}

/// The typed error for a deserialisation error `e` of sweep file `file`
/// (text `text`), when its span names a key; `None` for a syntax error or
/// an error without a span (the caller keeps the parser's message).
pub(super) fn spec_error(file: &str, text: &str, e: &toml::de::Error) -> Option<SweepError> {
    let span = e.span()?;
    let doc = DeTable::parse(text).ok()?;
    let (path, value) = node_at(doc.get_ref(), &span)?;
    let message = e.message().trim();
    let message = if message.starts_with("invalid type") {
        match EXPECTED.iter().find(|(k, _)| *k == pattern(&path)) {
            Some((_, expected)) => format!("expected {expected}, found {}", found(text, value)),
            None => format!("{message} (found {})", found(text, value)),
        }
    } else {
        // Unknown or missing keys: the parser's message lists them.
        message
            .lines()
            .next()
            .unwrap_or(message)
            .replace("unknown field", "unknown key")
            .replace("missing field", "missing key")
    };
    Some(SweepError::Spec {
        file: file.to_string(),
        line: line_of(text, span.start),
        key: path,
        message,
    })
}
