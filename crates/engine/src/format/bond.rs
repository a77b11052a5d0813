//! Bonds: `["from", "to"]` or `{ from = "...", to = "...", name = "...",
//! effort = "from" | "to" }`, each end `element`, `two_port:1`,
//! `two_port:2` or `instance:port`.

use std::fmt;
use std::ops::Range;

use toml::Spanned;

use super::error::{FormatError, FormatErrorKind, Reporter};
use crate::causality::End;

const SHAPE: &str = "expected `[\"from\", \"to\"]` or a table `{ from = \"...\", to = \"...\" }` with optional `name` and `effort` (\"from\" or \"to\": the end that imposes the effort)";

/// One end as written: a name and an optional port part after `:`
/// (borrowed from the file).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct EndRef<'a> {
    pub name: &'a str,
    pub port: Option<&'a str>,
}

impl<'a> EndRef<'a> {
    fn parse(
        rep: Reporter<'_>,
        item: &dyn fmt::Display,
        span: &Range<usize>,
        s: &'a str,
    ) -> Result<Self, FormatError> {
        let bad = |expected: &str| {
            rep.at(
                Some(span.clone()),
                item,
                FormatErrorKind::BadBondEnd {
                    end: s.to_string(),
                    expected: expected.to_string(),
                },
            )
        };
        let (name, port) = match s.split_once(':') {
            Some((n, p)) => (n.trim(), Some(p.trim())),
            None => (s.trim(), None),
        };
        if name.is_empty() {
            return Err(bad("expected an element or instance name before the `:`"));
        }
        if let Some(p) = port
            && (p.is_empty() || p.contains(':'))
        {
            return Err(bad(
                "expected `element`, `two_port:1`, `two_port:2` or `instance:port`",
            ));
        }
        Ok(EndRef { name, port })
    }
}

impl fmt::Display for EndRef<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.port {
            Some(p) => write!(f, "{}:{p}", self.name),
            None => f.write_str(self.name),
        }
    }
}

/// `PREFIXbonds[INDEX]`, formatted only when an error names it.
#[derive(Clone, Copy)]
struct Base<'a> {
    prefix: &'a str,
    index: usize,
}

impl fmt::Display for Base<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}bonds[{}]", self.prefix, self.index)
    }
}

/// A parsed bond entry, borrowing its names from the file.
pub(crate) struct BondPlan<'a> {
    pub from: EndRef<'a>,
    pub to: EndRef<'a>,
    pub name: Option<&'a str>,
    pub effort: Option<End>,
    pub span: Range<usize>,
    base: Base<'a>,
}

impl BondPlan<'_> {
    /// The item name for errors: `bonds[3] (a -> b)`, `bonds[3] `x` (a ->
    /// b)` for a named bond (formatted when displayed).
    pub fn item(&self) -> BondItem<'_> {
        BondItem(self)
    }
}

/// See [`BondPlan::item`].
#[derive(Clone, Copy)]
pub(crate) struct BondItem<'p>(&'p BondPlan<'p>);

impl fmt::Display for BondItem<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = self.0;
        match p.name {
            Some(n) => write!(f, "{} `{n}` ({} -> {})", p.base, p.from, p.to),
            None => write!(f, "{} ({} -> {})", p.base, p.from, p.to),
        }
    }
}

/// Parses one entry of a `bonds` array. `prefix` is the scope's key prefix.
pub(crate) fn parse<'a>(
    rep: Reporter<'_>,
    prefix: &'a str,
    index: usize,
    v: &'a Spanned<toml::Value>,
) -> Result<BondPlan<'a>, FormatError> {
    let span = v.span();
    let base = Base { prefix, index };
    let bad = |expected: String| {
        rep.at(
            Some(span.clone()),
            base,
            FormatErrorKind::BadBond { expected },
        )
    };
    let (from, to, name, effort) = match v.get_ref() {
        toml::Value::Array(a) => match a.as_slice() {
            [toml::Value::String(from), toml::Value::String(to)] => {
                (from.as_str(), to.as_str(), None, None)
            }
            _ => {
                return Err(bad(format!(
                    "found an array of {} item(s); {SHAPE}",
                    a.len()
                )));
            }
        },
        toml::Value::Table(t) => {
            for k in t.keys() {
                if !["from", "to", "name", "effort"].contains(&k.as_str()) {
                    return Err(rep.at(
                        Some(span.clone()),
                        format!("{base}.{k}"),
                        FormatErrorKind::UnknownKey {
                            key: k.clone(),
                            expected: "one of `from`, `to`, `name`, `effort`".into(),
                        },
                    ));
                }
            }
            let get = |k: &str| -> Result<Option<&'a str>, FormatError> {
                match t.get(k) {
                    None => Ok(None),
                    Some(toml::Value::String(s)) => Ok(Some(s.as_str())),
                    Some(other) => Err(rep.at(
                        Some(span.clone()),
                        format!("{base}.{k}"),
                        FormatErrorKind::Syntax {
                            message: format!(
                                "invalid type: {}, expected a string",
                                other.type_str()
                            ),
                        },
                    )),
                }
            };
            let missing = |k: &str| {
                rep.at(
                    Some(span.clone()),
                    base,
                    FormatErrorKind::MissingKey {
                        key: k.to_string(),
                        expected: "the name of an element, `two_port:1|2` or `instance:port`"
                            .into(),
                    },
                )
            };
            let from = get("from")?.ok_or_else(|| missing("from"))?;
            let to = get("to")?.ok_or_else(|| missing("to"))?;
            let effort = match get("effort")? {
                None => None,
                Some("from") => Some(End::From),
                Some("to") => Some(End::To),
                Some(other) => {
                    return Err(rep.at(
                        Some(span.clone()),
                        format!("{base}.effort"),
                        FormatErrorKind::Syntax {
                            message: format!(
                                "unknown causality `{other}`, expected \"from\" or \"to\" (the end that imposes the effort)"
                            ),
                        },
                    ));
                }
            };
            (from, to, get("name")?, effort)
        }
        other => return Err(bad(format!("found a {}; {SHAPE}", other.type_str()))),
    };
    let from = EndRef::parse(rep, &base, &span, from)?;
    let to = EndRef::parse(rep, &base, &span, to)?;
    Ok(BondPlan {
        from,
        to,
        name,
        effort,
        span,
        base,
    })
}
