//! Elements: kinds, which keys apply to each kind and law, parameter range
//! checks, and the engine element each entry becomes.

use std::fmt;
use std::ops::Range;

use toml::Spanned;

use super::error::{FormatError, FormatErrorKind, Reporter};
use super::params::Env;
use super::spec::ElementSpec;
use crate::builtin::{Coulomb, Cubic, LinearModulated, Quadratic, Unilateral};
use crate::element::{ElementKind, Modulus};
use crate::error::BuildError;
use crate::law::{ResistorLaw, StorageLaw};

/// The element kinds of the format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    Se,
    Sf,
    MSe,
    MSf,
    C,
    I,
    R,
    MR,
    Tf,
    MTf,
    Gy,
    MGy,
    Zero,
    One,
    De,
    Df,
}

impl Kind {
    fn parse(s: &str) -> Option<Kind> {
        Some(match s {
            "Se" => Kind::Se,
            "Sf" => Kind::Sf,
            "MSe" => Kind::MSe,
            "MSf" => Kind::MSf,
            "C" => Kind::C,
            "I" => Kind::I,
            "R" => Kind::R,
            "MR" => Kind::MR,
            "TF" => Kind::Tf,
            "MTF" => Kind::MTf,
            "GY" => Kind::Gy,
            "MGY" => Kind::MGy,
            "0" => Kind::Zero,
            "1" => Kind::One,
            "De" => Kind::De,
            "Df" => Kind::Df,
            _ => return None,
        })
    }
    fn laws(self) -> &'static [&'static str] {
        match self {
            Kind::C => &["linear", "cubic", "unilateral"],
            Kind::I => &["linear", "cubic", "unilateral"],
            Kind::R => &["linear", "quadratic", "coulomb"],
            Kind::MR => &["linear_modulated", "coulomb"],
            _ => &[],
        }
    }
    fn default_law(self) -> &'static str {
        match self {
            Kind::MR => "linear_modulated",
            _ => "linear",
        }
    }
    /// The keys that apply (besides `kind` and `description`) for `law`.
    fn keys(self, law: &str) -> &'static [&'static str] {
        match (self, law) {
            (Kind::Se | Kind::Sf, _) => &["value"],
            (Kind::MSe | Kind::MSf | Kind::MTf | Kind::MGy, _) => &["signal"],
            (Kind::Tf | Kind::Gy, _) => &["modulus"],
            (Kind::Zero | Kind::One, _) => &[],
            (Kind::De | Kind::Df, _) => &["bond", "unit", "output"],
            (Kind::C, "linear") => &["law", "unit", "k", "compliance"],
            (Kind::I, "linear") => &["law", "unit", "m"],
            (Kind::C | Kind::I, "cubic") => &["law", "unit", "k", "k3"],
            (Kind::C | Kind::I, "unilateral") => &["law", "unit", "k"],
            (Kind::R, "linear") => &["law", "r"],
            (Kind::R, "quadratic") => &["law", "c"],
            (Kind::R, "coulomb") => &["law", "force", "v0"],
            (Kind::MR, "linear_modulated") => &["law", "modulation", "r"],
            (Kind::MR, "coulomb") => &["law", "modulation", "mu", "v0"],
            _ => &[],
        }
    }
    pub(crate) fn is_detector(self) -> bool {
        matches!(self, Kind::De | Kind::Df)
    }
}

/// Signals an element reads, by name, resolved once every signal exists.
#[derive(Debug)]
pub(crate) enum Pending {
    None,
    /// The modulus of MSe, MSf, MTF, MGY.
    Modulus(Spanned<String>),
    /// The modulating signals of an MR.
    Modulation(Spanned<Vec<String>>),
}

/// A parsed element: the engine kind (with placeholder signals for
/// modulated ones), its state unit, and the signals still to resolve.
pub(crate) struct Plan<'s> {
    pub kind: Kind,
    pub engine: Option<ElementKind>,
    pub unit: &'s str,
    pub pending: Pending,
}

/// `ITEM.KEY`, formatted only when an error names it.
#[derive(Clone, Copy)]
pub(crate) struct Dotted<'a>(pub &'a dyn fmt::Display, pub &'a str);

impl fmt::Display for Dotted<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.0, self.1)
    }
}

/// Parses one element entry.
pub(crate) fn plan<'s>(
    rep: Reporter<'_>,
    item: &dyn fmt::Display,
    spec: &'s Spanned<Box<ElementSpec>>,
    env: &Env,
) -> Result<Plan<'s>, FormatError> {
    let e = spec.get_ref();
    let kind = Kind::parse(e.kind.get_ref()).ok_or_else(|| {
        rep.at(
            Some(e.kind.span()),
            format!("{item}.kind"),
            FormatErrorKind::UnknownElementKind {
                kind: e.kind.get_ref().clone(),
            },
        )
    })?;
    let law_name = match &e.law {
        Some(l) => {
            if kind.laws().contains(&l.get_ref().as_str()) {
                l.get_ref().as_str()
            } else if kind.laws().is_empty() {
                return Err(not_allowed(rep, item, "law", l.span(), kind, "", e));
            } else {
                return Err(rep.at(
                    Some(l.span()),
                    format!("{item}.law"),
                    FormatErrorKind::UnknownLaw {
                        law: l.get_ref().clone(),
                        kind: e.kind.get_ref().clone(),
                        expected: quoted(kind.laws()),
                    },
                ));
            }
        }
        None => kind.default_law(),
    };
    let allowed = kind.keys(law_name);
    for (key, span) in e.present() {
        if !allowed.contains(&key) {
            return Err(not_allowed(rep, item, key, span, kind, law_name, e));
        }
    }
    let num = |key: &str, rule: Rule| -> Result<f64, FormatError> {
        let v = e.num(key).ok_or_else(|| {
            rep.at(
                Some(spec.span()),
                item,
                FormatErrorKind::MissingKey {
                    key: key.to_string(),
                    expected: rule.expected().to_string(),
                },
            )
        })?;
        let key_item = Dotted(item, key);
        let x = env.eval(rep, &key_item, v)?;
        if !rule.ok(x) {
            return Err(rep.at(
                Some(v.span()),
                key_item,
                FormatErrorKind::BadParameter {
                    parameter: key.to_string(),
                    value: x,
                    expected: rule.expected().to_string(),
                },
            ));
        }
        Ok(x)
    };
    let signal = || -> Result<Spanned<String>, FormatError> {
        e.signal.clone().ok_or_else(|| {
            rep.at(
                Some(spec.span()),
                item,
                FormatErrorKind::MissingKey {
                    key: "signal".into(),
                    expected: "the name of the modulating signal (an input, detector, auxiliary state, signal port or `t`)".into(),
                },
            )
        })
    };
    let unit = e.unit.as_ref().map_or("", |u| u.get_ref().as_str());
    let placeholder = Modulus::Const(1.0);
    let (engine, pending) = match kind {
        Kind::Se => (
            Some(ElementKind::Se(Modulus::Const(num("value", Rule::Finite)?))),
            Pending::None,
        ),
        Kind::Sf => (
            Some(ElementKind::Sf(Modulus::Const(num("value", Rule::Finite)?))),
            Pending::None,
        ),
        Kind::MSe => (
            Some(ElementKind::Se(placeholder)),
            Pending::Modulus(signal()?),
        ),
        Kind::MSf => (
            Some(ElementKind::Sf(placeholder)),
            Pending::Modulus(signal()?),
        ),
        Kind::MTf => (
            Some(ElementKind::Tf(placeholder)),
            Pending::Modulus(signal()?),
        ),
        Kind::MGy => (
            Some(ElementKind::Gy(placeholder)),
            Pending::Modulus(signal()?),
        ),
        Kind::Tf => (
            Some(ElementKind::Tf(Modulus::Const(num(
                "modulus",
                Rule::NonZero,
            )?))),
            Pending::None,
        ),
        Kind::Gy => (
            Some(ElementKind::Gy(Modulus::Const(num(
                "modulus",
                Rule::NonZero,
            )?))),
            Pending::None,
        ),
        Kind::Zero => (Some(ElementKind::Zero), Pending::None),
        Kind::One => (Some(ElementKind::One), Pending::None),
        Kind::De | Kind::Df => {
            if e.bond.is_none() {
                return Err(rep.at(
                    Some(spec.span()),
                    item,
                    FormatErrorKind::MissingKey {
                        key: "bond".into(),
                        expected: "the name of the bond the detector measures".into(),
                    },
                ));
            }
            (None, Pending::None)
        }
        Kind::C | Kind::I => {
            let law = match law_name {
                "cubic" => law_result(
                    rep,
                    item,
                    e,
                    Cubic::new(num("k", Rule::Positive)?, num("k3", Rule::NonNegative)?)
                        .map(Cubic::into_law),
                )?,
                "unilateral" => law_result(
                    rep,
                    item,
                    e,
                    Unilateral::new(num("k", Rule::Positive)?).map(Unilateral::into_law),
                )?,
                _ if kind == Kind::I => StorageLaw::Linear(1.0 / num("m", Rule::Positive)?),
                _ => match (&e.k, &e.compliance) {
                    (Some(_), Some(c)) => {
                        return Err(rep.at(
                            Some(c.span()),
                            format!("{item}.compliance"),
                            FormatErrorKind::KeyNotAllowed {
                                key: "compliance".into(),
                                context: "a C element that already has a stiffness `k`".into(),
                                allowed: "exactly one of `k` (stiffness, e = k q) and `compliance` (e = q / compliance)".into(),
                            },
                        ));
                    }
                    (None, Some(_)) => StorageLaw::Linear(1.0 / num("compliance", Rule::Positive)?),
                    (Some(_), None) => StorageLaw::Linear(num("k", Rule::Positive)?),
                    (None, None) => {
                        return Err(rep.at(
                            Some(spec.span()),
                            item,
                            FormatErrorKind::MissingKey {
                                key: "k".into(),
                                expected: "the stiffness `k` (e = k q) or the `compliance` (e = q / compliance), a finite number > 0".into(),
                            },
                        ));
                    }
                },
            };
            let k = if kind == Kind::C {
                ElementKind::C(law)
            } else {
                ElementKind::I(law)
            };
            (Some(k), Pending::None)
        }
        Kind::R => {
            let law = match law_name {
                "quadratic" => law_result(
                    rep,
                    item,
                    e,
                    Quadratic::new(num("c", Rule::Positive)?).map(Quadratic::into_law),
                )?,
                "coulomb" => law_result(
                    rep,
                    item,
                    e,
                    Coulomb::new(num("force", Rule::NonNegative)?, num("v0", Rule::Positive)?)
                        .map(Coulomb::into_law),
                )?,
                _ => ResistorLaw::Linear(num("r", Rule::Positive)?),
            };
            (
                Some(ElementKind::R {
                    law,
                    modulation: Vec::new(),
                }),
                Pending::None,
            )
        }
        Kind::MR => {
            let modulation = e.modulation.clone().ok_or_else(|| {
                rep.at(
                    Some(spec.span()),
                    item,
                    FormatErrorKind::MissingKey {
                        key: "modulation".into(),
                        expected:
                            "the list of modulating signal names, e.g. `modulation = [\"current\"]`"
                                .into(),
                    },
                )
            })?;
            if modulation.get_ref().len() != 1 {
                return Err(rep.at(
                    Some(modulation.span()),
                    format!("{item}.modulation"),
                    FormatErrorKind::WrongSignalCount {
                        law: law_name.to_string(),
                        expected: 1,
                        found: modulation.get_ref().len(),
                    },
                ));
            }
            let law = match law_name {
                "coulomb" => law_result(
                    rep,
                    item,
                    e,
                    Coulomb::normal_force_scaled(
                        num("mu", Rule::NonNegative)?,
                        num("v0", Rule::Positive)?,
                    )
                    .map(Coulomb::into_law),
                )?,
                _ => law_result(
                    rep,
                    item,
                    e,
                    LinearModulated::new(num("r", Rule::Positive)?).map(LinearModulated::into_law),
                )?,
            };
            (
                Some(ElementKind::R {
                    law,
                    modulation: Vec::new(),
                }),
                Pending::Modulation(modulation),
            )
        }
    };
    Ok(Plan {
        kind,
        engine,
        unit,
        pending,
    })
}

fn law_result<T>(
    rep: Reporter<'_>,
    item: &dyn fmt::Display,
    e: &ElementSpec,
    r: Result<T, BuildError>,
) -> Result<T, FormatError> {
    r.map_err(|err| match err {
        BuildError::BadLawParameter {
            parameter,
            value,
            expected,
            ..
        } => rep.at(
            e.num(parameter).map(|v| v.span()),
            format!("{item}.{parameter}"),
            FormatErrorKind::BadParameter {
                parameter: parameter.to_string(),
                value,
                expected: expected.to_string(),
            },
        ),
        other => rep.at(
            e.law.as_ref().map(|l| l.span()),
            item,
            FormatErrorKind::Build(other),
        ),
    })
}

fn quoted(v: &[&str]) -> String {
    if v.is_empty() {
        return "(none)".into();
    }
    v.iter()
        .map(|k| format!("`{k}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn not_allowed(
    rep: Reporter<'_>,
    item: &dyn fmt::Display,
    key: &str,
    span: Range<usize>,
    kind: Kind,
    law: &str,
    e: &ElementSpec,
) -> FormatError {
    let mut allowed = vec!["kind", "description"];
    allowed.extend_from_slice(kind.keys(law));
    let context = if kind.laws().is_empty() {
        format!("a {} element", e.kind.get_ref())
    } else {
        format!("a {} element with law `{law}`", e.kind.get_ref())
    };
    rep.at(
        Some(span),
        format!("{item}.{key}"),
        FormatErrorKind::KeyNotAllowed {
            key: key.to_string(),
            context,
            allowed: quoted(&allowed),
        },
    )
}

/// Range rules of numeric parameters.
#[derive(Clone, Copy)]
enum Rule {
    Finite,
    Positive,
    NonNegative,
    NonZero,
}

impl Rule {
    fn ok(self, x: f64) -> bool {
        x.is_finite()
            && match self {
                Rule::Finite => true,
                Rule::Positive => x > 0.0,
                Rule::NonNegative => x >= 0.0,
                Rule::NonZero => x != 0.0,
            }
    }
    fn expected(self) -> &'static str {
        match self {
            Rule::Finite => "a finite number",
            Rule::Positive => "a finite number > 0",
            Rule::NonNegative => "a finite number >= 0",
            Rule::NonZero => "a finite, non-zero number",
        }
    }
}
