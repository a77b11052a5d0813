//! The fast path of reading a model file's shape: the parsed TOML tree
//! (`toml::de::DeTable`, which carries every span) turned into a
//! [`FileSpec`] directly, without serde's field-by-field deserialisation
//! (which, with a span on every value, cost about a sixth of loading a
//! 5000-element ladder).
//!
//! The fast path accepts only what the serde path ([`FileSpec`]'s
//! `Deserialize`, every table `deny_unknown_fields`) accepts and builds the
//! same values with the same spans. At the first thing it does not take
//! (an unknown key, a value of another type, a missing key, an integer
//! beyond `i64`, a bond that is not a plain array or table of strings) it
//! gives up, and the caller runs the serde path, whose error messages are
//! the ones users see. So errors read exactly as they did; only files that
//! load take the fast path.

use std::collections::BTreeMap;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use super::spec::{AuxSpec, ElementSpec, FileSpec, FragmentSpec, InstanceSpec, Num, SignalSpec};

type Value<'i> = Spanned<DeValue<'i>>;

/// The file's shape, or `None` where the serde path must decide.
pub(crate) fn file_spec(text: &str) -> Option<FileSpec> {
    let doc = DeTable::parse(text).ok()?;
    let mut f = FileSpec::default();
    for (k, v) in doc.get_ref() {
        match k.get_ref().as_ref() {
            "name" => f.name = Some(string(v)?),
            "description" => f.description = Some(string(v)?),
            "parameters" => f.parameters = map(v, num)?,
            "inputs" => f.inputs = map(v, signal)?,
            "elements" => f.elements = map(v, element)?,
            "bonds" => f.bonds = list(v, bond)?,
            "aux" => f.aux = map(v, aux)?,
            "outputs" => f.outputs = list(v, spanned_string)?,
            "instance" => f.instance = list(v, instance)?,
            "fragment" => f.fragment = map(v, fragment)?,
            _ => return None,
        }
    }
    Some(f)
}

fn table<'a, 'i>(v: &'a Value<'i>) -> Option<&'a DeTable<'i>> {
    match v.get_ref() {
        DeValue::Table(t) => Some(t),
        _ => None,
    }
}

fn string(v: &Value<'_>) -> Option<String> {
    match v.get_ref() {
        DeValue::String(s) => Some(s.to_string()),
        _ => None,
    }
}

fn spanned_string(v: &Value<'_>) -> Option<Spanned<String>> {
    Some(Spanned::new(v.span(), string(v)?))
}

fn boolean(v: &Value<'_>) -> Option<bool> {
    match v.get_ref() {
        DeValue::Boolean(b) => Some(*b),
        _ => None,
    }
}

/// A number or an expression, converted as toml's deserialiser converts
/// them (an integer through `i64`; a float as written, refusing one that
/// overflowed to infinity).
fn num(v: &Value<'_>) -> Option<Spanned<Num>> {
    let n = match v.get_ref() {
        DeValue::String(s) => Num::Expr(s.to_string()),
        DeValue::Integer(i) => Num::Value(i64::from_str_radix(i.as_str(), i.radix()).ok()? as f64),
        DeValue::Float(x) => {
            let f: f64 = x.as_str().parse().ok()?;
            if f.is_infinite() && !x.as_str().contains("inf") {
                return None;
            }
            Num::Value(f)
        }
        _ => return None,
    };
    Some(Spanned::new(v.span(), n))
}

/// A table of `T` by key.
fn map<T>(v: &Value<'_>, item: impl Fn(&Value<'_>) -> Option<T>) -> Option<BTreeMap<String, T>> {
    table(v)?
        .iter()
        .map(|(k, v)| Some((k.get_ref().to_string(), item(v)?)))
        .collect()
}

/// An array of `T`.
fn list<T>(v: &Value<'_>, item: impl Fn(&Value<'_>) -> Option<T>) -> Option<Vec<T>> {
    match v.get_ref() {
        DeValue::Array(a) => a.iter().map(item).collect(),
        _ => None,
    }
}

fn signal(v: &Value<'_>) -> Option<Spanned<SignalSpec>> {
    let mut s = SignalSpec {
        unit: String::new(),
        _description: None,
    };
    for (k, x) in table(v)? {
        match k.get_ref().as_ref() {
            "unit" => s.unit = string(x)?,
            "description" => s._description = Some(string(x)?),
            _ => return None,
        }
    }
    Some(Spanned::new(v.span(), s))
}

fn aux(v: &Value<'_>) -> Option<Spanned<AuxSpec>> {
    let mut integral_of = None;
    let mut a = AuxSpec {
        integral_of: Spanned::new(0..0, String::new()),
        unit: String::new(),
        output: false,
        _description: None,
    };
    for (k, x) in table(v)? {
        match k.get_ref().as_ref() {
            "integral_of" => integral_of = Some(spanned_string(x)?),
            "unit" => a.unit = string(x)?,
            "output" => a.output = boolean(x)?,
            "description" => a._description = Some(string(x)?),
            _ => return None,
        }
    }
    a.integral_of = integral_of?;
    Some(Spanned::new(v.span(), a))
}

fn element(v: &Value<'_>) -> Option<Spanned<Box<ElementSpec>>> {
    let mut kind = None;
    let mut e = ElementSpec::blank();
    for (key, x) in table(v)? {
        match key.get_ref().as_ref() {
            "kind" => kind = Some(spanned_string(x)?),
            "description" => e._description = Some(string(x)?),
            "law" => e.law = Some(spanned_string(x)?),
            "unit" => e.unit = Some(spanned_string(x)?),
            "signal" => e.signal = Some(spanned_string(x)?),
            "bond" => e.bond = Some(spanned_string(x)?),
            "modulation" => {
                e.modulation = Some(Spanned::new(x.span(), list(x, string)?));
            }
            "output" => e.output = Some(Spanned::new(x.span(), boolean(x)?)),
            "value" => e.value = Some(num(x)?),
            "modulus" => e.modulus = Some(num(x)?),
            "k" => e.k = Some(num(x)?),
            "k3" => e.k3 = Some(num(x)?),
            "compliance" => e.compliance = Some(num(x)?),
            "m" => e.m = Some(num(x)?),
            "r" => e.r = Some(num(x)?),
            "c" => e.c = Some(num(x)?),
            "force" => e.force = Some(num(x)?),
            "mu" => e.mu = Some(num(x)?),
            "v0" => e.v0 = Some(num(x)?),
            _ => return None,
        }
    }
    e.kind = kind?;
    Some(Spanned::new(v.span(), Box::new(e)))
}

/// A bond entry as the `toml::Value` the serde path makes of it, for the
/// plain shapes only: an array of strings, or a table of strings.
fn bond(v: &Value<'_>) -> Option<Spanned<toml::Value>> {
    let value = match v.get_ref() {
        DeValue::Array(a) => toml::Value::Array(
            a.iter()
                .map(|x| string(x).map(toml::Value::String))
                .collect::<Option<Vec<_>>>()?,
        ),
        DeValue::Table(t) => {
            let mut out = toml::Table::new();
            for (k, x) in t {
                out.insert(k.get_ref().to_string(), toml::Value::String(string(x)?));
            }
            toml::Value::Table(out)
        }
        _ => return None,
    };
    Some(Spanned::new(v.span(), value))
}

fn instance(v: &Value<'_>) -> Option<Spanned<InstanceSpec>> {
    let (mut name, mut fragment) = (None, None);
    let mut i = InstanceSpec {
        name: Spanned::new(0..0, String::new()),
        fragment: Spanned::new(0..0, String::new()),
        bind: BTreeMap::new(),
        parameters: BTreeMap::new(),
        _description: None,
    };
    for (k, x) in table(v)? {
        match k.get_ref().as_ref() {
            "name" => name = Some(spanned_string(x)?),
            "fragment" => fragment = Some(spanned_string(x)?),
            "bind" => i.bind = map(x, spanned_string)?,
            "parameters" => i.parameters = map(x, num)?,
            "description" => i._description = Some(string(x)?),
            _ => return None,
        }
    }
    i.name = name?;
    i.fragment = fragment?;
    Some(Spanned::new(v.span(), i))
}

fn fragment(v: &Value<'_>) -> Option<Spanned<FragmentSpec>> {
    let mut f = FragmentSpec::default();
    for (k, x) in table(v)? {
        match k.get_ref().as_ref() {
            "description" => f._description = Some(string(x)?),
            "parameters" => f.parameters = map(x, num)?,
            "inputs" => f.inputs = map(x, signal)?,
            "signal_ports" => f.signal_ports = map(x, signal)?,
            "elements" => f.elements = map(x, element)?,
            "bonds" => f.bonds = list(x, bond)?,
            "ports" => f.ports = map(x, spanned_string)?,
            "aux" => f.aux = map(x, aux)?,
            "outputs" => f.outputs = list(x, spanned_string)?,
            "instance" => f.instance = list(x, instance)?,
            _ => return None,
        }
    }
    Some(Spanned::new(v.span(), f))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fast path and serde read the same files alike (compared through
    /// `Debug`, spans included), and the fast path leaves what it does not
    /// take to serde.
    #[test]
    fn fast_path_agrees_with_serde() {
        let files = [
            include_str!("../../../../examples/rlc.toml"),
            include_str!("../../../../examples/quarter_car.toml"),
            "name = \"x\"\ndescription = \"d\"\nbonds = [[\"F\", \"a:p\"], { from = \"a:q\", to = \"G\", name = \"b\", effort = \"to\" }]\noutputs = [\"y\"]\n[parameters]\nm = 2\nk = \"4 * m\"\nbig = 1e300\nneg = -16\nhex = 0x10\n[inputs]\nu = { unit = \"N\", description = \"force\" }\n[aux]\nz = { integral_of = \"u\", unit = \"N s\", output = true }\n[elements]\nF = { kind = \"MSe\", signal = \"u\" }\nG = { kind = \"Se\", value = 0.5 }\ny = { kind = \"Df\", bond = \"b\", unit = \"m/s\", output = false }\nr = { kind = \"MR\", law = \"coulomb\", modulation = [\"u\"], mu = 0.3, v0 = 0.01 }\n[[instance]]\nname = \"a\"\nfragment = \"f\"\nparameters = { c = 3.0 }\nbind = { s = \"u\" }\n[fragment.f]\ndescription = \"frag\"\nports = { p = \"j\", q = \"j\" }\nbonds = [[\"j\", \"m\"]]\noutputs = []\n[fragment.f.parameters]\nc = 1\n[fragment.f.signal_ports]\ns = {}\n[fragment.f.elements]\nj = { kind = \"1\" }\nm = { kind = \"I\", m = \"c\", unit = \"kg m/s\" }\n",
        ];
        for text in files {
            let fast = file_spec(text).expect("plain file takes the fast path");
            let slow: FileSpec = toml::from_str(text).unwrap();
            assert_eq!(format!("{fast:?}"), format!("{slow:?}"));
        }
        for text in [
            "[elements]\nm = { kind = \"I\", mass = 2 }\n",
            "[elements]\nm = { kind = \"I\", m = true }\n",
            "[elements]\nm = { m = 2 }\n",
            "bonds = [[\"a\", 1]]\n",
            "bonds = [\"a\"]\n",
            "[parameters]\nm = 18446744073709551615\n",
            "[parameters]\nm = 1e999\n",
            "instance = { name = \"a\", fragment = \"f\" }\n",
            "colour = \"red\"\n",
            "[elements]\nm = { kind = \"I\", m = 1979-05-27 }\n",
        ] {
            assert!(file_spec(text).is_none(), "{text}");
        }
    }
}
