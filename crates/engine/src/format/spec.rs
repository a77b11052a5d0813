//! The raw shape of a model file, as deserialised (every table
//! `deny_unknown_fields`, values with their spans).

use std::collections::BTreeMap;
use std::ops::Range;

use serde::Deserialize;
use toml::Spanned;

/// A number, or a string holding an expression over parameters.
#[derive(Clone, Debug)]
pub(crate) enum Num {
    Value(f64),
    Expr(String),
}

/// By hand rather than `#[serde(untagged)]`, which buffers every value
/// first (a third of the load time of a 5000-element file).
impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Num;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a number or a string with an expression over parameters")
            }
            fn visit_f64<E>(self, v: f64) -> Result<Num, E> {
                Ok(Num::Value(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<Num, E> {
                Ok(Num::Value(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<Num, E> {
                Ok(Num::Value(v as f64))
            }
            fn visit_str<E>(self, v: &str) -> Result<Num, E> {
                Ok(Num::Expr(v.to_string()))
            }
            fn visit_string<E>(self, v: String) -> Result<Num, E> {
                Ok(Num::Expr(v))
            }
        }
        d.deserialize_any(V)
    }
}

/// The whole file: the top-level scope plus fragment definitions.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FileSpec {
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub description: Option<String>,
    #[serde(default)]
    pub parameters: BTreeMap<String, Spanned<Num>>,
    #[serde(default)]
    pub inputs: BTreeMap<String, Spanned<SignalSpec>>,
    #[serde(default)]
    pub elements: BTreeMap<String, Spanned<Box<ElementSpec>>>,
    #[serde(default)]
    pub bonds: Vec<Spanned<toml::Value>>,
    #[serde(default)]
    pub aux: BTreeMap<String, Spanned<AuxSpec>>,
    #[serde(default)]
    pub outputs: Vec<Spanned<String>>,
    #[serde(default)]
    pub instance: Vec<Spanned<InstanceSpec>>,
    #[serde(default)]
    pub fragment: BTreeMap<String, Spanned<FragmentSpec>>,
}

/// A fragment: a scope with power and signal ports.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FragmentSpec {
    /// Documentation only.
    #[serde(default, rename = "description")]
    pub _description: Option<String>,
    #[serde(default)]
    pub parameters: BTreeMap<String, Spanned<Num>>,
    #[serde(default)]
    pub inputs: BTreeMap<String, Spanned<SignalSpec>>,
    #[serde(default)]
    pub signal_ports: BTreeMap<String, Spanned<SignalSpec>>,
    #[serde(default)]
    pub elements: BTreeMap<String, Spanned<Box<ElementSpec>>>,
    #[serde(default)]
    pub bonds: Vec<Spanned<toml::Value>>,
    #[serde(default)]
    pub ports: BTreeMap<String, Spanned<String>>,
    #[serde(default)]
    pub aux: BTreeMap<String, Spanned<AuxSpec>>,
    #[serde(default)]
    pub outputs: Vec<Spanned<String>>,
    #[serde(default)]
    pub instance: Vec<Spanned<InstanceSpec>>,
}

/// An input or a signal port.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SignalSpec {
    #[serde(default)]
    pub unit: String,
    /// Documentation only.
    #[serde(default, rename = "description")]
    pub _description: Option<String>,
}

/// An auxiliary state: the integral of a named signal.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct AuxSpec {
    pub integral_of: Spanned<String>,
    #[serde(default)]
    pub unit: String,
    #[serde(default)]
    pub output: bool,
    /// Documentation only.
    #[serde(default, rename = "description")]
    pub _description: Option<String>,
}

/// An instance of a fragment.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct InstanceSpec {
    pub name: Spanned<String>,
    pub fragment: Spanned<String>,
    #[serde(default)]
    pub bind: BTreeMap<String, Spanned<String>>,
    #[serde(default)]
    pub parameters: BTreeMap<String, Spanned<Num>>,
    /// Documentation only.
    #[serde(default, rename = "description")]
    pub _description: Option<String>,
}

/// One element (or detector). Which keys apply depends on `kind` and
/// `law`; that is checked after deserialisation.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ElementSpec {
    pub kind: Spanned<String>,
    /// Documentation only.
    #[serde(default, rename = "description")]
    pub _description: Option<String>,
    #[serde(default)]
    pub law: Option<Spanned<String>>,
    #[serde(default)]
    pub unit: Option<Spanned<String>>,
    #[serde(default)]
    pub value: Option<Spanned<Num>>,
    #[serde(default)]
    pub modulus: Option<Spanned<Num>>,
    #[serde(default)]
    pub signal: Option<Spanned<String>>,
    #[serde(default)]
    pub modulation: Option<Spanned<Vec<String>>>,
    #[serde(default)]
    pub k: Option<Spanned<Num>>,
    #[serde(default)]
    pub k3: Option<Spanned<Num>>,
    #[serde(default)]
    pub compliance: Option<Spanned<Num>>,
    #[serde(default)]
    pub m: Option<Spanned<Num>>,
    #[serde(default)]
    pub r: Option<Spanned<Num>>,
    #[serde(default)]
    pub c: Option<Spanned<Num>>,
    #[serde(default)]
    pub force: Option<Spanned<Num>>,
    #[serde(default)]
    pub mu: Option<Spanned<Num>>,
    #[serde(default)]
    pub v0: Option<Spanned<Num>>,
    #[serde(default)]
    pub bond: Option<Spanned<String>>,
    #[serde(default)]
    pub output: Option<Spanned<bool>>,
}

impl ElementSpec {
    /// An element with no keys yet (an empty `kind` at span 0..0), for the
    /// fast readers (`walk.rs`, `scan.rs`) to fill key by key.
    pub(crate) fn blank() -> Self {
        Self {
            kind: Spanned::new(0..0, String::new()),
            _description: None,
            law: None,
            unit: None,
            value: None,
            modulus: None,
            signal: None,
            modulation: None,
            k: None,
            k3: None,
            compliance: None,
            m: None,
            r: None,
            c: None,
            force: None,
            mu: None,
            v0: None,
            bond: None,
            output: None,
        }
    }
}

impl ElementSpec {
    /// The keys present besides `kind` and `description`, with their spans.
    pub(crate) fn present(&self) -> Vec<(&'static str, Range<usize>)> {
        let mut v = Vec::new();
        macro_rules! key {
            ($($f:ident),*) => {$(
                if let Some(x) = &self.$f {
                    v.push((stringify!($f), x.span()));
                }
            )*};
        }
        key!(
            law, unit, value, modulus, signal, modulation, k, k3, compliance, m, r, c, force, mu,
            v0, bond, output
        );
        v
    }

    /// A numeric key by name.
    pub(crate) fn num(&self, key: &str) -> Option<&Spanned<Num>> {
        match key {
            "value" => self.value.as_ref(),
            "modulus" => self.modulus.as_ref(),
            "k" => self.k.as_ref(),
            "k3" => self.k3.as_ref(),
            "compliance" => self.compliance.as_ref(),
            "m" => self.m.as_ref(),
            "r" => self.r.as_ref(),
            "c" => self.c.as_ref(),
            "force" => self.force.as_ref(),
            "mu" => self.mu.as_ref(),
            "v0" => self.v0.as_ref(),
            _ => None,
        }
    }
}

/// The parts of a file or a fragment that make a graph.
pub(crate) struct Scope<'a> {
    /// `None` for the top level, else the fragment name.
    pub fragment: Option<&'a str>,
    /// Key-path prefix of the scope's items (`""` or `fragment.NAME.`).
    pub prefix: String,
    pub parameters: &'a BTreeMap<String, Spanned<Num>>,
    pub inputs: &'a BTreeMap<String, Spanned<SignalSpec>>,
    pub signal_ports: Option<&'a BTreeMap<String, Spanned<SignalSpec>>>,
    pub elements: &'a BTreeMap<String, Spanned<Box<ElementSpec>>>,
    pub bonds: &'a [Spanned<toml::Value>],
    pub ports: Option<&'a BTreeMap<String, Spanned<String>>>,
    pub aux: &'a BTreeMap<String, Spanned<AuxSpec>>,
    pub outputs: &'a [Spanned<String>],
    pub instances: &'a [Spanned<InstanceSpec>],
}

impl FileSpec {
    pub(crate) fn top(&self) -> Scope<'_> {
        Scope {
            fragment: None,
            prefix: String::new(),
            parameters: &self.parameters,
            inputs: &self.inputs,
            signal_ports: None,
            elements: &self.elements,
            bonds: &self.bonds,
            ports: None,
            aux: &self.aux,
            outputs: &self.outputs,
            instances: &self.instance,
        }
    }
}

impl FragmentSpec {
    pub(crate) fn scope<'a>(&'a self, name: &'a str) -> Scope<'a> {
        Scope {
            fragment: Some(name),
            prefix: format!("fragment.{name}."),
            parameters: &self.parameters,
            inputs: &self.inputs,
            signal_ports: Some(&self.signal_ports),
            elements: &self.elements,
            bonds: &self.bonds,
            ports: Some(&self.ports),
            aux: &self.aux,
            outputs: &self.outputs,
            instances: &self.instance,
        }
    }
}

/// Entries of a map in file order.
pub(crate) fn in_file_order<T>(map: &BTreeMap<String, Spanned<T>>) -> Vec<(&String, &Spanned<T>)> {
    let mut v: Vec<_> = map.iter().collect();
    v.sort_by_key(|(_, s)| s.span().start);
    v
}
