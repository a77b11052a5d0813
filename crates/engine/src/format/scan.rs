//! The fastest path of reading a model file's shape: a single pass over
//! the text for the plain layout that generated and hand-written model
//! files use, straight into a [`FileSpec`], without building the TOML
//! document tree first (parsing that tree was half of loading a 5000-element
//! ladder, and most of its cost was allocating its nodes).
//!
//! It takes a strict subset of TOML and gives up (`None`) at anything
//! else, leaving the file to the tree walk ([`super::walk`]) and then to
//! serde, whose messages are the ones users see:
//!
//! * top-level `name`, `description` (strings), `bonds` (an array of arrays
//!   or inline tables of strings) and `outputs` (an array of strings);
//! * the tables `[parameters]` (numbers or expression strings),
//!   `[inputs]`, `[elements]` and `[aux]` (inline tables), each once, with
//!   bare keys;
//! * basic strings without escapes, decimal numbers without underscores
//!   (no leading zeros, no `inf`/`nan`, integers within `i64`), `true`,
//!   `false`; single-line inline tables without a trailing comma; arrays
//!   over several lines, with comments and a trailing comma;
//! * comments without control characters, `\n` or `\r\n` line ends.
//!
//! Fragments, instances, dotted or quoted keys, literal or multi-line
//! strings, repeated keys or tables: all go to the general path. Whatever
//! this path accepts, the tree walk accepts too and reads into the same
//! spec, spans included (tested below, also on randomly damaged files).

use std::collections::BTreeMap;

use toml::Spanned;

use super::spec::{AuxSpec, ElementSpec, FileSpec, Num, SignalSpec};

/// The file's shape, or `None` where the general path must decide.
pub(crate) fn file_spec(text: &str) -> Option<FileSpec> {
    let mut s = Scanner {
        b: text.as_bytes(),
        t: text,
        i: 0,
    };
    let mut f = FileSpec::default();
    // Which top-level keys and tables were seen (each at most once).
    let mut seen: [bool; 8] = [false; 8];
    #[derive(Clone, Copy, PartialEq)]
    enum Table {
        Top,
        Parameters,
        Inputs,
        Elements,
        Aux,
    }
    let mut table = Table::Top;
    // Table entries in file order, made maps at the end.
    let mut parameters = Vec::new();
    let mut inputs = Vec::new();
    let mut elements = Vec::new();
    let mut aux_states = Vec::new();
    loop {
        s.skip_blank_lines()?;
        let Some(c) = s.peek() else { break };
        if c == b'[' {
            s.i += 1;
            let name = s.bare_key()?;
            s.expect(b']')?;
            s.line_end()?;
            let (slot, t) = match name {
                "parameters" => (4, Table::Parameters),
                "inputs" => (5, Table::Inputs),
                "elements" => (6, Table::Elements),
                "aux" => (7, Table::Aux),
                _ => return None,
            };
            if std::mem::replace(&mut seen[slot], true) {
                return None;
            }
            table = t;
            continue;
        }
        let key = s.bare_key()?;
        s.spaces();
        s.expect(b'=')?;
        s.spaces();
        let v = s.value()?;
        s.line_end()?;
        match table {
            Table::Top => {
                let slot = match key {
                    "name" => {
                        f.name = Some(v.string()?.1.to_string());
                        0
                    }
                    "description" => {
                        f.description = Some(v.string()?.1.to_string());
                        1
                    }
                    "bonds" => {
                        f.bonds = v.array()?.iter().map(bond).collect::<Option<_>>()?;
                        2
                    }
                    "outputs" => {
                        f.outputs = v
                            .array()?
                            .iter()
                            .map(spanned_string)
                            .collect::<Option<_>>()?;
                        3
                    }
                    // A table given inline, or an unknown key.
                    _ => return None,
                };
                if std::mem::replace(&mut seen[slot], true) {
                    return None;
                }
            }
            Table::Parameters => parameters.push((key, num(&v)?)),
            Table::Inputs => inputs.push((key, signal(&v)?)),
            Table::Elements => elements.push((key, element(&v)?)),
            Table::Aux => aux_states.push((key, aux(&v)?)),
        }
    }
    f.parameters = into_map(parameters)?;
    f.inputs = into_map(inputs)?;
    f.elements = into_map(elements)?;
    f.aux = into_map(aux_states)?;
    Some(f)
}

/// A table's entries as a map, built in one go from the sorted entries
/// (cheaper than inserting them one by one); a repeated key is the general
/// path's to report.
fn into_map<T>(mut entries: Vec<(&str, T)>) -> Option<BTreeMap<String, T>> {
    entries.sort_by(|a, b| a.0.cmp(b.0));
    if entries.windows(2).any(|w| w[0].0 == w[1].0) {
        return None;
    }
    Some(
        entries
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect(),
    )
}

/// A value as scanned, with its byte span.
enum Val<'a> {
    Str(Span, &'a str),
    /// A number's token (validated), and whether it is an integer.
    Num(Span, &'a str, bool),
    Bool(Span, bool),
    Array(Span, Vec<Val<'a>>),
    /// Keys in file order (no repeats).
    Table(Span, Vec<(&'a str, Val<'a>)>),
}

type Span = std::ops::Range<usize>;

impl<'a> Val<'a> {
    fn span(&self) -> Span {
        match self {
            Val::Str(s, _)
            | Val::Num(s, _, _)
            | Val::Bool(s, _)
            | Val::Array(s, _)
            | Val::Table(s, _) => s.clone(),
        }
    }
    fn string(&self) -> Option<(Span, &'a str)> {
        match self {
            Val::Str(s, x) => Some((s.clone(), x)),
            _ => None,
        }
    }
    fn array(&self) -> Option<&[Val<'a>]> {
        match self {
            Val::Array(_, a) => Some(a),
            _ => None,
        }
    }
    fn table(&self) -> Option<&[(&'a str, Val<'a>)]> {
        match self {
            Val::Table(_, t) => Some(t),
            _ => None,
        }
    }
}

struct Scanner<'a> {
    b: &'a [u8],
    t: &'a str,
    i: usize,
}

/// Inline tables and arrays nested deeper than this go to the general
/// path (which has its own limits); model files need two levels.
const MAX_DEPTH: usize = 4;

impl<'a> Scanner<'a> {
    fn peek(&self) -> Option<u8> {
        self.b.get(self.i).copied()
    }

    fn expect(&mut self, c: u8) -> Option<()> {
        (self.peek()? == c).then(|| self.i += 1)
    }

    /// Spaces and tabs.
    fn spaces(&mut self) {
        while let Some(b' ' | b'\t') = self.peek() {
            self.i += 1;
        }
    }

    /// A comment's body, from `#` to the end of the line (not included);
    /// `None` if it holds a control character TOML forbids there.
    fn comment(&mut self) -> Option<()> {
        debug_assert_eq!(self.peek(), Some(b'#'));
        while let Some(c) = self.peek() {
            match c {
                b'\n' | b'\r' => break,
                b'\t' => {}
                0..=0x1f | 0x7f => return None,
                _ => {}
            }
            self.i += 1;
        }
        Some(())
    }

    /// A line break (`\n` or `\r\n`), if one is next.
    fn newline(&mut self) -> Option<bool> {
        match self.peek() {
            Some(b'\n') => {
                self.i += 1;
                Some(true)
            }
            Some(b'\r') => {
                if self.b.get(self.i + 1) == Some(&b'\n') {
                    self.i += 2;
                    Some(true)
                } else {
                    None
                }
            }
            _ => Some(false),
        }
    }

    /// The rest of a line after an expression: spaces, a comment, the
    /// line break or the end of the text.
    fn line_end(&mut self) -> Option<()> {
        self.spaces();
        if self.peek() == Some(b'#') {
            self.comment()?;
        }
        if self.peek().is_none() || self.newline()? {
            Some(())
        } else {
            None
        }
    }

    /// Empty and comment-only lines.
    fn skip_blank_lines(&mut self) -> Option<()> {
        loop {
            let at = self.i;
            self.spaces();
            if self.peek() == Some(b'#') {
                self.comment()?;
            }
            if self.peek().is_none() {
                return Some(());
            }
            if !self.newline()? {
                // Something on this line: back to its first byte, so the
                // caller sees the indentation skipped only once.
                self.i = at;
                self.spaces();
                return Some(());
            }
        }
    }

    /// Whitespace, line breaks and comments (inside arrays).
    fn blanks(&mut self) -> Option<()> {
        loop {
            self.spaces();
            if self.peek() == Some(b'#') {
                self.comment()?;
            }
            if !self.newline()? {
                return Some(());
            }
        }
    }

    /// A bare key: ASCII letters, digits, `_` and `-`.
    fn bare_key(&mut self) -> Option<&'a str> {
        let start = self.i;
        while let Some(b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'_' | b'-') = self.peek() {
            self.i += 1;
        }
        (self.i > start).then(|| &self.t[start..self.i])
    }

    fn value(&mut self) -> Option<Val<'a>> {
        self.value_at(0)
    }

    fn value_at(&mut self, depth: usize) -> Option<Val<'a>> {
        let start = self.i;
        match self.peek()? {
            b'"' => {
                self.i += 1;
                let body = self.i;
                loop {
                    match self.peek()? {
                        b'"' => break,
                        // Escapes, line breaks and control characters:
                        // the general path's.
                        b'\\' | 0..=0x08 | 0x0a..=0x1f | 0x7f => return None,
                        _ => self.i += 1,
                    }
                }
                let s = &self.t[body..self.i];
                self.i += 1;
                // `"""` opens a multi-line string.
                if s.is_empty() && self.peek() == Some(b'"') {
                    return None;
                }
                Some(Val::Str(start..self.i, s))
            }
            b'[' if depth < MAX_DEPTH => {
                self.i += 1;
                let mut items = Vec::with_capacity(2);
                loop {
                    self.blanks()?;
                    if self.peek()? == b']' {
                        break;
                    }
                    items.push(self.value_at(depth + 1)?);
                    self.blanks()?;
                    match self.peek()? {
                        b',' => self.i += 1,
                        b']' => break,
                        _ => return None,
                    }
                }
                self.i += 1;
                Some(Val::Array(start..self.i, items))
            }
            b'{' if depth < MAX_DEPTH => {
                self.i += 1;
                let mut entries: Vec<(&'a str, Val<'a>)> = Vec::with_capacity(6);
                self.spaces();
                if self.peek()? != b'}' {
                    loop {
                        self.spaces();
                        let key = self.bare_key()?;
                        if entries.iter().any(|(k, _)| *k == key) {
                            return None;
                        }
                        self.spaces();
                        self.expect(b'=')?;
                        self.spaces();
                        let v = self.value_at(depth + 1)?;
                        entries.push((key, v));
                        self.spaces();
                        match self.peek()? {
                            b',' => self.i += 1,
                            b'}' => break,
                            _ => return None,
                        }
                    }
                }
                self.i += 1;
                Some(Val::Table(start..self.i, entries))
            }
            b't' if self.b[self.i..].starts_with(b"true") => {
                self.i += 4;
                self.word_end()?;
                Some(Val::Bool(start..self.i, true))
            }
            b'f' if self.b[self.i..].starts_with(b"false") => {
                self.i += 5;
                self.word_end()?;
                Some(Val::Bool(start..self.i, false))
            }
            b'+' | b'-' | b'0'..=b'9' => {
                let integer = self.number()?;
                self.word_end()?;
                Some(Val::Num(start..self.i, &self.t[start..self.i], integer))
            }
            _ => None,
        }
    }

    /// What may follow a number or a boolean: a separator, not more of a
    /// token (`1979-05-27`, `truex`, `1.5.2` are the general path's).
    fn word_end(&self) -> Option<()> {
        match self.peek() {
            None | Some(b' ' | b'\t' | b'\n' | b'\r' | b',' | b']' | b'}' | b'#') => Some(()),
            _ => None,
        }
    }

    /// A decimal integer or float in TOML's grammar, without underscores:
    /// `[+-]? (0 | [1-9][0-9]*) ( . [0-9]+ )? ( [eE] [+-]? [0-9]+ )?`.
    /// Returns whether it is an integer.
    fn number(&mut self) -> Option<bool> {
        if let Some(b'+' | b'-') = self.peek() {
            self.i += 1;
        }
        let digits = |s: &mut Self| {
            let at = s.i;
            while let Some(b'0'..=b'9') = s.peek() {
                s.i += 1;
            }
            s.i - at
        };
        let int_start = self.i;
        let n = digits(self);
        if n == 0 || (n > 1 && self.b[int_start] == b'0') {
            return None;
        }
        let mut integer = true;
        if self.peek() == Some(b'.') {
            self.i += 1;
            if digits(self) == 0 {
                return None;
            }
            integer = false;
        }
        if let Some(b'e' | b'E') = self.peek() {
            self.i += 1;
            if let Some(b'+' | b'-') = self.peek() {
                self.i += 1;
            }
            if digits(self) == 0 {
                return None;
            }
            integer = false;
        }
        Some(integer)
    }
}

fn spanned_string(v: &Val<'_>) -> Option<Spanned<String>> {
    let (span, s) = v.string()?;
    Some(Spanned::new(span, s.to_string()))
}

fn boolean(v: &Val<'_>) -> Option<bool> {
    match v {
        Val::Bool(_, b) => Some(*b),
        _ => None,
    }
}

/// A number or an expression, converted as toml converts them (an integer
/// through `i64`, refusing one beyond it; a float as written, refusing one
/// that overflows to infinity).
fn num(v: &Val<'_>) -> Option<Spanned<Num>> {
    let n = match v {
        Val::Str(_, s) => Num::Expr(s.to_string()),
        Val::Num(_, t, true) => Num::Value(t.parse::<i64>().ok()? as f64),
        Val::Num(_, t, false) => {
            let f: f64 = t.parse().ok()?;
            if f.is_infinite() {
                return None;
            }
            Num::Value(f)
        }
        _ => return None,
    };
    Some(Spanned::new(v.span(), n))
}

fn signal(v: &Val<'_>) -> Option<Spanned<SignalSpec>> {
    let mut s = SignalSpec {
        unit: String::new(),
        _description: None,
    };
    for (k, x) in v.table()? {
        match *k {
            "unit" => s.unit = x.string()?.1.to_string(),
            "description" => s._description = Some(x.string()?.1.to_string()),
            _ => return None,
        }
    }
    Some(Spanned::new(v.span(), s))
}

fn aux(v: &Val<'_>) -> Option<Spanned<AuxSpec>> {
    let mut integral_of = None;
    let mut a = AuxSpec {
        integral_of: Spanned::new(0..0, String::new()),
        unit: String::new(),
        output: false,
        _description: None,
    };
    for (k, x) in v.table()? {
        match *k {
            "integral_of" => integral_of = Some(spanned_string(x)?),
            "unit" => a.unit = x.string()?.1.to_string(),
            "output" => a.output = boolean(x)?,
            "description" => a._description = Some(x.string()?.1.to_string()),
            _ => return None,
        }
    }
    a.integral_of = integral_of?;
    Some(Spanned::new(v.span(), a))
}

fn element(v: &Val<'_>) -> Option<Spanned<Box<ElementSpec>>> {
    let mut kind = None;
    let mut e = ElementSpec::blank();
    for (key, x) in v.table()? {
        match *key {
            "kind" => kind = Some(spanned_string(x)?),
            "description" => e._description = Some(x.string()?.1.to_string()),
            "law" => e.law = Some(spanned_string(x)?),
            "unit" => e.unit = Some(spanned_string(x)?),
            "signal" => e.signal = Some(spanned_string(x)?),
            "bond" => e.bond = Some(spanned_string(x)?),
            "modulation" => {
                let list = x
                    .array()?
                    .iter()
                    .map(|s| Some(s.string()?.1.to_string()))
                    .collect::<Option<Vec<_>>>()?;
                e.modulation = Some(Spanned::new(x.span(), list));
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

/// A bond entry as the `toml::Value` the other paths make of it, for the
/// plain shapes only: an array of strings, or a table of strings.
fn bond(v: &Val<'_>) -> Option<Spanned<toml::Value>> {
    let value = match v {
        Val::Array(_, a) => toml::Value::Array(
            a.iter()
                .map(|x| Some(toml::Value::String(x.string()?.1.to_string())))
                .collect::<Option<Vec<_>>>()?,
        ),
        Val::Table(_, t) => {
            let mut out = toml::Table::new();
            for (k, x) in t {
                out.insert(
                    k.to_string(),
                    toml::Value::String(x.string()?.1.to_string()),
                );
            }
            toml::Value::Table(out)
        }
        _ => return None,
    };
    Some(Spanned::new(v.span(), value))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The general path's reading (tree walk, else serde), or `None` where
    /// it refuses the file.
    fn general(text: &str) -> Option<String> {
        match super::super::walk::file_spec(text) {
            Some(f) => Some(format!("{f:?}")),
            None => toml::from_str::<FileSpec>(text)
                .ok()
                .map(|f| format!("{f:?}")),
        }
    }

    const PLAIN: &str = "# a comment\r\nname = \"x\"   # trailing\ndescription = \"d é\"\nbonds = [\n  [\"F\", \"v\"], [\"v\", \"m\"],  # two\n  { from = \"v\", to = \"k\", name = \"b\", effort = \"to\" },\n  [\"v\",\"r\"]\n]\noutputs = [\"y\", ]\n\n[parameters]\nm = 2\nk = \"4 * m\"\nbig = 1e300\nneg = -16\nf = +1.5E-3\nz = -0\nzf = -0.0\n[inputs]\nu = { unit = \"N\", description = \"force\" }\nw = {}\n[aux]\nz = { integral_of = \"u\", unit = \"N s\", output = true }\n[elements]\n  F = { kind = \"MSe\", signal = \"u\" }\nv = {kind=\"1\"}\nm = { kind = \"I\", m = \"m\", unit = \"kg m/s\" }\nk = { kind = \"C\", compliance = 0.25 }\nr = { kind = \"MR\", law = \"coulomb\", modulation = [\"u\"], mu = 0.3, v0 = 0.01 }\ny = { kind = \"Df\", bond = \"b\", unit = \"m/s\", output = false }\n";

    /// Whatever the scanner reads, the general path reads alike (through
    /// `Debug`, spans included).
    #[test]
    fn agrees_with_the_general_path() {
        let files = [
            PLAIN,
            include_str!("../../../../examples/rlc.toml"),
            include_str!("../../../../examples/dc_motor.toml"),
            include_str!("../../../../examples/quarter_car.toml"),
            include_str!("../../../../examples/resistor_ladder.toml"),
        ];
        for text in files {
            let fast = file_spec(text).expect("plain file takes the scanner");
            assert_eq!(Some(format!("{fast:?}")), general(text), "{text}");
        }
    }

    /// What the scanner leaves to the general path: valid TOML it does not
    /// read, and files the general path refuses.
    #[test]
    fn leaves_the_rest_to_the_general_path() {
        for text in [
            "[elements]\nm = { kind = \"I\", mass = 2 }\n",
            "[elements]\nm = { kind = \"I\", m = true }\n",
            "[elements]\nm = { m = 2 }\n",
            "[elements]\nm = { kind = \"I\", m = 2, }\n",
            "[elements]\nm = { kind = \"I\",\n m = 2 }\n",
            "[elements]\nm = { kind = \"I\", kind = \"C\" }\n",
            "[elements]\nm = { kind = \"I\" }\nm = { kind = \"C\" }\n",
            "[elements]\n[elements]\n",
            "[elements]\n\"m\" = { kind = \"I\" }\n",
            "[elements]\nm.kind = \"I\"\n",
            "[elements.m]\nkind = \"I\"\n",
            "elements = { m = { kind = \"I\" } }\n",
            "name = \"a\"\nname = \"b\"\n",
            "name = 'a'\n",
            "name = \"\"\"a\"\"\"\n",
            "name = \"a\\tb\"\n",
            "name = \"a\" x\n",
            "name = \"a\"\r",
            "# bell \u{7}\nname = \"a\"\n",
            "bonds = [[\"a\", 1]]\n",
            "bonds = [\"a\"]\n",
            "[parameters]\nm = 18446744073709551615\n",
            "[parameters]\nm = 1e999\n",
            "[parameters]\nm = 01\n",
            "[parameters]\nm = 1_000\n",
            "[parameters]\nm = 0x10\n",
            "[parameters]\nm = inf\n",
            "[parameters]\nm = 1.\n",
            "[parameters]\nm = .5\n",
            "[parameters]\nm = 1e\n",
            "[parameters]\nm = 1979-05-27\n",
            "[[instance]]\nname = \"a\"\nfragment = \"f\"\n",
            "[fragment.f]\n",
            "colour = \"red\"\n",
            "\u{feff}name = \"a\"\n",
        ] {
            assert!(file_spec(text).is_none(), "{text:?}");
        }
    }

    /// Randomly damaged copies of a plain file (bytes deleted, doubled or
    /// replaced by TOML's punctuation, seeded): wherever the scanner
    /// reads one, the general path reads it alike.
    #[test]
    fn damaged_files_agree() {
        let alphabet = b" \t\n\r#=,.[]{}\"'\\-+_0123456789eEtfx";
        let base = PLAIN.as_bytes();
        let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let (mut read, mut refused) = (0, 0);
        for _ in 0..4000 {
            let mut b = base.to_vec();
            for _ in 0..1 + next() % 3 {
                let at = (next() % b.len() as u64) as usize;
                match next() % 3 {
                    0 => {
                        b.remove(at);
                    }
                    1 => b.insert(at, b[at]),
                    _ => b[at] = alphabet[(next() % alphabet.len() as u64) as usize],
                }
            }
            let Ok(text) = std::str::from_utf8(&b) else {
                continue;
            };
            match file_spec(text) {
                Some(fast) => {
                    read += 1;
                    assert_eq!(Some(format!("{fast:?}")), general(text), "{text:?}");
                }
                None => refused += 1,
            }
        }
        // Both outcomes are exercised.
        assert!(
            read > 100 && refused > 100,
            "read {read}, refused {refused}"
        );
    }
}
