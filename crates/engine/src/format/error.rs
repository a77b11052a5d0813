//! Errors of the TOML model format: every error names the file, the item
//! (element, bond, instance or key path), the line and column, and says what
//! was expected.

use std::fmt;
use std::ops::Range;
use std::sync::OnceLock;

use thiserror::Error;

use crate::error::{BuildError, ModelError};
use crate::source::{LineIndex, short, truncate_for_message};

/// An error in a TOML model file.
///
/// Displayed as `FILE:LINE:COLUMN: ITEM: WHAT` (without line and column when
/// the problem has no single place in the file, e.g. an unreadable file).
/// The details are boxed so that `Result<_, FormatError>` stays small.
///
/// ```
/// use bondsim_engine::BondGraph;
/// use bondsim_engine::format::FormatErrorKind;
/// let text = "[elements]\nspring = { kind = \"Q\" }\n";
/// let err = BondGraph::from_toml_str(text, "demo.toml").unwrap_err();
/// assert_eq!(err.line(), Some(2));
/// assert_eq!(err.item(), "elements.spring.kind");
/// assert!(matches!(err.kind(), FormatErrorKind::UnknownElementKind { .. }));
/// assert!(err.to_string().starts_with("demo.toml:2:"));
/// ```
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{}{}: {}{}{}", .0.file, place(.0.line, .0.column), .0.item, if .0.item.is_empty() { "" } else { ": " }, .0.kind)]
pub struct FormatError(Box<Details>);

#[derive(Debug, Clone, PartialEq)]
struct Details {
    file: String,
    line: Option<usize>,
    column: Option<usize>,
    item: String,
    kind: FormatErrorKind,
}

impl FormatError {
    /// An error at `line` and `column` (1-based) of `file`, about `item`.
    pub fn new(
        file: impl Into<String>,
        line: Option<usize>,
        column: Option<usize>,
        item: impl Into<String>,
        kind: FormatErrorKind,
    ) -> Self {
        let mut kind = kind;
        kind.shorten();
        let item: String = item.into();
        FormatError(Box::new(Details {
            file: file.into(),
            line,
            column,
            item: short_owned(item),
            kind,
        }))
    }
    /// The file (or origin string) the text came from.
    pub fn file(&self) -> &str {
        &self.0.file
    }
    /// 1-based line, when the error has a place in the file.
    pub fn line(&self) -> Option<usize> {
        self.0.line
    }
    /// 1-based column (in characters), with the line.
    pub fn column(&self) -> Option<usize> {
        self.0.column
    }
    /// The item at fault: an element or bond name, an instance, or a key
    /// path such as `fragment.corner.elements.spring.k`.
    pub fn item(&self) -> &str {
        &self.0.item
    }
    /// What is wrong and what was expected.
    pub fn kind(&self) -> &FormatErrorKind {
        &self.0.kind
    }
}

fn short_owned(s: String) -> String {
    match short(&s) {
        std::borrow::Cow::Borrowed(_) => s,
        std::borrow::Cow::Owned(t) => t,
    }
}

impl FormatErrorKind {
    /// Cuts the values an error quotes from the file (names, expressions,
    /// parser messages) to a readable length, so that a 15 MB value gives
    /// a short message; lists of alternatives are already bounded.
    fn shorten(&mut self) {
        use FormatErrorKind as K;
        let cut = |s: &mut String| *s = short_owned(std::mem::take(s));
        let cut_long = |s: &mut String| {
            if s.len() > 4000 {
                *s = truncate_for_message(s, 4000).into_owned();
            }
        };
        match self {
            K::Io { message } | K::Syntax { message } => cut_long(message),
            K::UnknownKey { key, expected } => {
                cut(key);
                cut_long(expected);
            }
            K::KeyNotAllowed { key, .. } | K::MissingKey { key, .. } => cut(key),
            K::UnknownElementKind { kind } => cut(kind),
            K::UnknownLaw { law, kind, .. } => {
                cut(law);
                cut(kind);
            }
            K::InvalidName { name, .. }
            | K::DuplicateName { name, .. }
            | K::UnknownParameter { name, .. }
            | K::UnknownSignal { name, .. }
            | K::UnknownBond { name, .. }
            | K::UnknownFragment { name, .. } => cut(name),
            K::UnknownElement {
                name, available, ..
            } => {
                cut(name);
                cut_long(available);
            }
            K::BadBond { expected } => cut_long(expected),
            K::BadBondEnd { end, expected } => {
                cut(end);
                cut_long(expected);
            }
            K::DuplicateBond { a, b, .. } => {
                cut(a);
                cut(b);
            }
            K::WrongPortCount { element, .. }
            | K::MissingPort { element, .. }
            | K::PortUsedTwice { element, .. } => cut(element),
            K::BadParameter { parameter, .. } => cut(parameter),
            K::ExprSyntax { expr, message } => {
                cut(expr);
                cut_long(message);
            }
            K::ParameterCycle { names } | K::RecursiveFragment { chain: names } => {
                names.iter_mut().for_each(cut);
                if names.len() > 20 {
                    let n = names.len();
                    names.drain(10..n - 10);
                    names.insert(10, format!("... {} more ...", n - 20));
                }
            }
            K::UnknownPort { instance, port, .. } => {
                cut(instance);
                cut(port);
            }
            K::WrongSignalCount { law, .. } => cut(law),
            K::UnboundSignalPort { instance, port } => {
                cut(instance);
                cut(port);
            }
            K::EmptyModel | K::NestedTooDeep { .. } | K::Build(_) | K::Model(_) => {}
        }
    }
}

fn place(line: Option<usize>, column: Option<usize>) -> String {
    match (line, column) {
        (Some(l), Some(c)) => format!(":{l}:{c}"),
        (Some(l), None) => format!(":{l}"),
        _ => String::new(),
    }
}

/// How many names [`list`] shows before `and N more`.
const LIST_NAMES: usize = 40;

/// A comma-separated list of back-quoted names (for messages): at most
/// [`LIST_NAMES`] of them, each cut to a readable length.
pub(crate) fn list(names: &[String]) -> String {
    if names.is_empty() {
        return "(none)".to_string();
    }
    let mut out = names
        .iter()
        .take(LIST_NAMES)
        .map(|n| format!("`{}`", short(n)))
        .collect::<Vec<_>>()
        .join(", ");
    if names.len() > LIST_NAMES {
        out.push_str(&format!(" and {} more", names.len() - LIST_NAMES));
    }
    out
}

/// What is wrong in a model file.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FormatErrorKind {
    /// The file could not be read.
    #[error("cannot read the model file: {message}")]
    Io {
        /// The operating system's message.
        message: String,
    },
    /// The text is not valid TOML, or a value has the wrong type.
    #[error("{message}")]
    Syntax {
        /// The parser's message (it says what it expected).
        message: String,
    },
    /// A key that the format does not know (tables are
    /// `deny_unknown_fields`).
    #[error("unknown key `{key}`, expected {expected}")]
    UnknownKey {
        /// The key.
        key: String,
        /// The keys allowed there.
        expected: String,
    },
    /// A key that is known but does not apply to this element kind or law.
    #[error("key `{key}` does not apply to {context}; its keys are {allowed}")]
    KeyNotAllowed {
        /// The key.
        key: String,
        /// The element kind and law, e.g. `a C element with law \`linear\``.
        context: String,
        /// The keys that do apply.
        allowed: String,
    },
    /// A required key is missing.
    #[error("missing key `{key}`: expected {expected}")]
    MissingKey {
        /// The key.
        key: String,
        /// What it should hold.
        expected: String,
    },
    /// An element kind the format does not know.
    #[error(
        "unknown element kind `{kind}`, expected one of Se, Sf, MSe, MSf, C, I, R, MR, TF, MTF, GY, MGY, 0, 1, De, Df"
    )]
    UnknownElementKind {
        /// The kind given.
        kind: String,
    },
    /// A law name that does not exist for this element kind.
    #[error("unknown law `{law}` for a {kind} element, expected one of {expected}")]
    UnknownLaw {
        /// The law given.
        law: String,
        /// The element kind.
        kind: String,
        /// The laws available for that kind.
        expected: String,
    },
    /// A name with characters the format does not allow.
    #[error("invalid name `{name}`: {expected}")]
    InvalidName {
        /// The name.
        name: String,
        /// What a name may contain.
        expected: &'static str,
    },
    /// Two items of the same kind share a name.
    #[error("duplicate {what} name `{name}`{}", first_line.map(|l| format!(" (first defined on line {l})")).unwrap_or_default())]
    DuplicateName {
        /// The name.
        name: String,
        /// `element`, `bond`, `signal`, `instance`, ...
        what: &'static str,
        /// Where the first one is.
        first_line: Option<usize>,
    },
    /// A bond end (or a port) names no element or instance of its scope.
    #[error(
        "`{name}` is not an element or instance of this model{}; expected one of {available}",
        scope_note(scope)
    )]
    UnknownElement {
        /// The name.
        name: String,
        /// The fragment the bond is in, if any.
        scope: Option<String>,
        /// The elements and instances that exist there.
        available: String,
    },
    /// A bond written in a form the format does not know.
    #[error("bad bond: {expected}")]
    BadBond {
        /// What a bond looks like.
        expected: String,
    },
    /// A bond end with a bad port part.
    #[error("bad bond end `{end}`: {expected}")]
    BadBondEnd {
        /// The end as written.
        end: String,
        /// What was expected.
        expected: String,
    },
    /// The same two ports are bonded twice.
    #[error("duplicate bond between `{a}` and `{b}`{}; remove one of them", first_line.map(|l| format!(" (the first is on line {l})")).unwrap_or_default())]
    DuplicateBond {
        /// One end.
        a: String,
        /// The other end.
        b: String,
        /// Where the first bond is.
        first_line: Option<usize>,
    },
    /// An element with the wrong number of bonds.
    #[error("{kind} element `{element}` needs {expected} bond(s) but has {found}")]
    WrongPortCount {
        /// The element (path name).
        element: String,
        /// Its kind symbol.
        kind: &'static str,
        /// Bonds needed.
        expected: usize,
        /// Bonds found.
        found: usize,
    },
    /// A two-port port without a bond.
    #[error(
        "two-port `{element}` has no bond at port {port}; expected a bond to `{element}:{port}`"
    )]
    MissingPort {
        /// The element.
        element: String,
        /// The port.
        port: u8,
    },
    /// A port bonded twice.
    #[error("port {port} of `{element}` is used twice; expected one bond per port")]
    PortUsedTwice {
        /// The element.
        element: String,
        /// The port (1 for a one-port).
        port: u8,
    },
    /// A parameter value is non-finite or out of range.
    #[error("`{parameter}` = {value} is out of range, expected {expected}")]
    BadParameter {
        /// The parameter key.
        parameter: String,
        /// Its value.
        value: f64,
        /// What was expected.
        expected: String,
    },
    /// An expression names a parameter that does not exist.
    #[error("unknown parameter `{name}`, expected one of {available}")]
    UnknownParameter {
        /// The name.
        name: String,
        /// The parameters in scope.
        available: String,
    },
    /// An expression that does not parse.
    #[error("bad expression `{expr}`: {message}")]
    ExprSyntax {
        /// The expression.
        expr: String,
        /// What went wrong and what was expected.
        message: String,
    },
    /// Parameters defined in terms of each other.
    #[error("parameters defined in a cycle: {}", names.join(" -> "))]
    ParameterCycle {
        /// The cycle.
        names: Vec<String>,
    },
    /// A signal name that is not an input, signal port, detector, auxiliary
    /// state, `t`, or a path into an instance.
    #[error(
        "unknown signal `{name}`, expected an input, signal port, detector (De/Df), auxiliary state, `t`, or `instance.signal`; signals here: {available}"
    )]
    UnknownSignal {
        /// The name.
        name: String,
        /// The signals in scope.
        available: String,
    },
    /// A detector on a bond that does not exist.
    #[error("unknown bond `{name}`, expected one of {available}")]
    UnknownBond {
        /// The name.
        name: String,
        /// The bonds in scope.
        available: String,
    },
    /// An instance of a fragment that the file does not define.
    #[error("unknown fragment `{name}`, expected one of {available}")]
    UnknownFragment {
        /// The name.
        name: String,
        /// The fragments defined.
        available: String,
    },
    /// A fragment that instantiates itself (directly or not).
    #[error("fragment instantiates itself: {}", chain.join(" -> "))]
    RecursiveFragment {
        /// The instantiation chain.
        chain: Vec<String>,
    },
    /// A model without elements (an empty file, say).
    #[error(
        "the model has no elements; expected an `[elements]` table and `bonds` (see docs/model-format.md)"
    )]
    EmptyModel,
    /// Fragments nested deeper than
    /// [`MAX_FRAGMENT_DEPTH`](crate::format::MAX_FRAGMENT_DEPTH).
    #[error("fragments are nested {depth} levels deep, more than the limit of {limit}")]
    NestedTooDeep {
        /// The nesting depth of the file.
        depth: usize,
        /// The limit.
        limit: usize,
    },
    /// A port that an instance's fragment does not have.
    #[error("instance `{instance}` has no {what} `{port}`, expected one of {available}")]
    UnknownPort {
        /// The instance.
        instance: String,
        /// `power port`, `signal port` or `parameter`.
        what: &'static str,
        /// The port asked for.
        port: String,
        /// The ones it has.
        available: String,
    },
    /// A modulated law with the wrong number of modulating signals.
    #[error(
        "law `{law}` takes exactly {expected} modulating signal(s) in `modulation`, found {found}"
    )]
    WrongSignalCount {
        /// The law.
        law: String,
        /// Signals it takes.
        expected: usize,
        /// Signals given.
        found: usize,
    },
    /// A signal port of an instance that nothing binds.
    #[error(
        "signal port `{port}` of instance `{instance}` is not bound, expected it in the instance's `bind` table"
    )]
    UnboundSignalPort {
        /// The instance.
        instance: String,
        /// The port.
        port: String,
    },
    /// Another graph-building error.
    #[error(transparent)]
    Build(BuildError),
    /// The model does not compile: a causal problem (derivative causality,
    /// conflict, algebraic loop) or another [`ModelError`].
    #[error(transparent)]
    Model(ModelError),
}

fn scope_note(scope: &Option<String>) -> String {
    match scope {
        Some(s) => format!(" (in fragment `{s}`)"),
        None => String::new(),
    }
}

/// Key paths of places in one text (for TOML errors, which carry only a
/// span).
pub(crate) struct Lines<'a> {
    text: &'a str,
}

impl<'a> Lines<'a> {
    pub(crate) fn new(text: &'a str) -> Self {
        Self { text }
    }
    /// A best-effort dotted key path of the place `offset`: the enclosing
    /// `[table]` header, the key that starts the line, and the key at the
    /// offset, e.g. `elements.spring.foo`.
    pub(crate) fn key_path(&self, offset: usize) -> String {
        let offset = floor_char_boundary(self.text, offset.min(self.text.len()));
        let before = &self.text[..offset];
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let mut parts: Vec<String> = Vec::new();
        for l in before[..line_start].lines().rev() {
            let t = l.trim();
            if t.starts_with('[') {
                let h = t.trim_start_matches('[');
                let h = h.split(']').next().unwrap_or("").trim();
                if !h.is_empty() {
                    parts.push(h.replace(['"', '\''], ""));
                }
                break;
            }
        }
        let line = self.text[line_start..].lines().next().unwrap_or("");
        let leading = line.split('=').next().unwrap_or("").trim();
        if line.contains('=') && is_key(leading) {
            parts.push(leading.trim_matches(['"', '\'']).to_string());
        }
        let rest = &self.text[offset..];
        let token: String = rest
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == '-')
            .collect();
        let after = rest[token.len()..].trim_start();
        if !token.is_empty() && after.starts_with('=') {
            if parts.last() != Some(&token) {
                parts.push(token);
            }
        } else if let Some(eq) = before[line_start..].rfind('=') {
            // A value inside an inline table: the key before its `=`.
            let head = before[line_start..line_start + eq].trim_end();
            let key: String = head
                .chars()
                .rev()
                .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == '-')
                .collect::<Vec<_>>()
                .into_iter()
                .rev()
                .collect();
            if !key.is_empty() && parts.last() != Some(&key) {
                parts.push(key);
            }
        }
        parts.join(".")
    }
}

fn is_key(s: &str) -> bool {
    !s.is_empty()
        && !s.starts_with('[')
        && s.chars()
            .all(|c| c.is_alphanumeric() || "_-.\"' ".contains(c))
}

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// Builds errors with places in one file.
#[derive(Clone, Copy)]
pub(crate) struct Reporter<'a> {
    pub file: &'a str,
    pub text: &'a str,
    /// Built once per file, on the first error (a file that loads never
    /// needs it): locating an item is then O(log n), not a rescan.
    pub lines: &'a OnceLock<LineIndex>,
}

impl<'a> Reporter<'a> {
    pub(crate) fn at(
        &self,
        span: Option<Range<usize>>,
        item: impl fmt::Display,
        kind: FormatErrorKind,
    ) -> FormatError {
        let (line, column) = match span {
            Some(s) => {
                let (l, c) = self.line_col(s.start);
                (Some(l), Some(c))
            }
            None => (None, None),
        };
        FormatError::new(self.file, line, column, item.to_string(), kind)
    }

    /// 1-based (line, column) of a byte offset.
    pub(crate) fn line_col(&self, offset: usize) -> (usize, usize) {
        self.lines
            .get_or_init(|| LineIndex::new(self.text))
            .line_col(self.text, offset)
    }

    /// 1-based line of a byte offset.
    pub(crate) fn line(&self, offset: usize) -> usize {
        self.lines
            .get_or_init(|| LineIndex::new(self.text))
            .line(offset)
    }

    /// Converts a TOML parse or type error.
    pub(crate) fn toml(&self, e: &toml::de::Error) -> FormatError {
        let span = e.span();
        let item = span
            .clone()
            .map(|s| Lines::new(self.text).key_path(s.start))
            .unwrap_or_default();
        let msg = e.message().trim().to_string();
        let kind = match msg.strip_prefix("unknown field `") {
            Some(rest) => {
                let (key, tail) = rest.split_once('`').unwrap_or((rest, ""));
                let expected = tail
                    .trim_start_matches(',')
                    .trim()
                    .trim_start_matches("expected ")
                    .trim_start_matches("one of ");
                FormatErrorKind::UnknownKey {
                    key: key.to_string(),
                    expected: if expected.is_empty() || expected == "there are no fields" {
                        "no keys here".to_string()
                    } else {
                        format!("one of {expected}")
                    },
                }
            }
            None => FormatErrorKind::Syntax { message: msg },
        };
        self.at(span, item, kind)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_path_joins_header_line_key_and_token() {
        let text = "[elements]\nspring = { kind = \"C\", foo = 1 }\n";
        let off = text.find("foo").unwrap();
        assert_eq!(Lines::new(text).key_path(off), "elements.spring.foo");
        let off = text.find("spring").unwrap();
        assert_eq!(Lines::new(text).key_path(off), "elements.spring");
        let text = "[elements]\nv = { kind = 1 }\n";
        let off = text.find('1').unwrap();
        assert_eq!(Lines::new(text).key_path(off), "elements.v.kind");
        let text = "name = \"x\n";
        assert_eq!(Lines::new(text).key_path(7), "name");
    }
}
