//! Parameters: numbers, or expressions over other parameters
//! (`+ - * / ^`, parentheses, `sqrt(..)`, `abs(..)`), scoped lexically: a
//! fragment sees its own parameters (as overridden by the instance), then
//! the file's top-level ones.

use std::collections::BTreeMap;

use rustc_hash::FxHashMap as HashMap;
use std::ops::Range;
use std::rc::Rc;

use toml::Spanned;

use super::error::{FormatError, FormatErrorKind, Reporter, list};
use super::spec::Num;
use crate::source::short;

/// How deeply an expression may nest: parentheses, function calls, signs
/// and exponents together. Deeper expressions are an error
/// ([`FormatErrorKind::ExprSyntax`]), not a stack overflow.
pub const MAX_EXPRESSION_DEPTH: usize = 256;

/// Evaluated parameters of one scope, on top of the file's top-level ones
/// (shared, never copied).
#[derive(Clone, Debug, Default)]
pub(crate) struct Env {
    values: HashMap<String, f64>,
    outer: Option<Rc<Env>>,
}

impl Env {
    pub(crate) fn get(&self, name: &str) -> Option<f64> {
        match self.values.get(name) {
            Some(v) => Some(*v),
            None => self.outer.as_ref().and_then(|o| o.get(name)),
        }
    }
    fn names(&self) -> Vec<String> {
        let mut v: Vec<String> = self.values.keys().cloned().collect();
        if let Some(o) = &self.outer {
            v.extend(o.names());
        }
        v.sort();
        v.dedup();
        v
    }

    /// Evaluates a scope's parameter table on top of `outer`; `overrides`
    /// (already evaluated) replace entries. Parameters may refer to each
    /// other in any order and chains may be of any length: the dependency
    /// walk is iterative, each value is evaluated once.
    pub(crate) fn scope(
        rep: Reporter<'_>,
        prefix: &str,
        table: &BTreeMap<String, Spanned<Num>>,
        overrides: &HashMap<String, f64>,
        outer: Option<Rc<Env>>,
    ) -> Result<Env, FormatError> {
        let mut out = Env {
            values: HashMap::with_capacity_and_hasher(
                table.len() + overrides.len(),
                Default::default(),
            ),
            outer,
        };
        for (k, v) in overrides {
            out.values.insert(k.clone(), *v);
        }
        resolve_all(rep, prefix, table, overrides, &mut out)?;
        Ok(out)
    }

    /// Evaluates one value in this environment. `item` names the key for
    /// errors.
    pub(crate) fn eval(
        &self,
        rep: Reporter<'_>,
        item: &dyn std::fmt::Display,
        v: &Spanned<Num>,
    ) -> Result<f64, FormatError> {
        match v.get_ref() {
            Num::Value(x) => Ok(*x),
            Num::Expr(e) => {
                let mut lookup = |n: &str| self.get(n).ok_or(());
                eval_expr(e, &mut lookup)
                    .map_err(|err| self.expr_error(rep, item, v.span(), e, err))
            }
        }
    }

    fn expr_error(
        &self,
        rep: Reporter<'_>,
        item: &dyn std::fmt::Display,
        span: Range<usize>,
        expr: &str,
        err: ExprError,
    ) -> FormatError {
        let kind = match err {
            ExprError::Unknown(name) => FormatErrorKind::UnknownParameter {
                name: short(&name).into_owned(),
                available: list(&self.names()),
            },
            ExprError::Syntax(message) => FormatErrorKind::ExprSyntax {
                expr: short(expr).into_owned(),
                message,
            },
        };
        rep.at(Some(span), item, kind)
    }
}

/// Evaluates every parameter of `table` into `out`, dependencies first, by
/// an explicit depth-first walk (no recursion: a chain of 100 000
/// parameters is fine).
fn resolve_all(
    rep: Reporter<'_>,
    prefix: &str,
    table: &BTreeMap<String, Spanned<Num>>,
    overrides: &HashMap<String, f64>,
    out: &mut Env,
) -> Result<(), FormatError> {
    const OPEN: u8 = 1;
    const DONE: u8 = 2;
    let mut state: HashMap<&str, u8> =
        HashMap::with_capacity_and_hasher(table.len(), Default::default());
    // (parameter, the local parameters its expression names, next to visit)
    let mut stack: Vec<(&str, Vec<&str>, usize)> = Vec::new();
    let deps = |name: &str| -> Vec<&str> {
        match table[name].get_ref() {
            Num::Value(_) => Vec::new(),
            Num::Expr(e) => names_in(e)
                .iter()
                .filter_map(|d| table.get_key_value(d.as_str()).map(|(k, _)| k.as_str()))
                .collect(),
        }
    };
    for root in table.keys() {
        let root = root.as_str();
        if overrides.contains_key(root) || state.contains_key(root) {
            continue;
        }
        state.insert(root, OPEN);
        stack.push((root, deps(root), 0));
        while let Some((name, names, next)) = stack.last_mut() {
            if let Some(dep) = names.get(*next).copied() {
                *next += 1;
                if overrides.contains_key(dep) {
                    continue;
                }
                match state.get(dep) {
                    Some(&DONE) => {}
                    Some(_) => {
                        let start = stack.iter().position(|(n, _, _)| *n == dep).unwrap_or(0);
                        let mut names: Vec<String> = stack[start..]
                            .iter()
                            .map(|(n, _, _)| n.to_string())
                            .collect();
                        names.push(dep.to_string());
                        return Err(rep.at(
                            Some(table[dep].span()),
                            format!("{prefix}parameters.{dep}"),
                            FormatErrorKind::ParameterCycle { names },
                        ));
                    }
                    None => {
                        state.insert(dep, OPEN);
                        let d = deps(dep);
                        stack.push((dep, d, 0));
                    }
                }
                continue;
            }
            let name: &str = name;
            let v = &table[name];
            let item = || format!("{prefix}parameters.{name}");
            let value = match v.get_ref() {
                Num::Value(x) => *x,
                Num::Expr(e) => {
                    let env = &*out;
                    let mut lookup = |n: &str| env.get(n).ok_or(());
                    eval_expr(e, &mut lookup)
                        .map_err(|err| env.expr_error(rep, &item(), v.span(), e, err))?
                }
            };
            if !value.is_finite() {
                return Err(rep.at(
                    Some(v.span()),
                    item(),
                    FormatErrorKind::BadParameter {
                        parameter: name.to_string(),
                        value,
                        expected: "a finite number".to_string(),
                    },
                ));
            }
            state.insert(name, DONE);
            out.values.insert(name.to_string(), value);
            stack.pop();
        }
    }
    Ok(())
}

#[derive(Debug, PartialEq)]
enum ExprError {
    Unknown(String),
    Syntax(String),
}

fn names_in(e: &str) -> Vec<String> {
    let mut v = Vec::new();
    let mut cur = String::new();
    let mut prev_digit = false;
    for ch in e.chars().chain(std::iter::once(' ')) {
        if ch.is_alphanumeric() || ch == '_' {
            if cur.is_empty() && ch.is_ascii_digit() {
                prev_digit = true;
            }
            if !prev_digit {
                cur.push(ch);
            }
        } else {
            if !cur.is_empty() {
                v.push(std::mem::take(&mut cur));
            }
            prev_digit = ch == '.' && prev_digit;
        }
    }
    v
}

/// A small recursive-descent evaluator:
/// expr = term (("+"|"-") term)*; term = unary (("*"|"/") unary)*;
/// unary = "-" unary | power; power = atom ("^" unary)?;
/// atom = number | name | name "(" expr ")" | "(" expr ")".
struct Parser<'s, 'f> {
    s: &'s [u8],
    i: usize,
    depth: usize,
    lookup: &'f mut dyn FnMut(&str) -> Result<f64, ()>,
}

impl Parser<'_, '_> {
    fn ws(&mut self) {
        while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
    }
    fn peek(&mut self) -> Option<u8> {
        self.ws();
        self.s.get(self.i).copied()
    }
    fn err<T>(&self, what: &str) -> Result<T, ExprError> {
        Err(ExprError::Syntax(format!(
            "{what} at character {}",
            self.i + 1
        )))
    }
    fn expr(&mut self) -> Result<f64, ExprError> {
        let mut v = self.term()?;
        while let Some(c @ (b'+' | b'-')) = self.peek() {
            self.i += 1;
            let r = self.term()?;
            v = if c == b'+' { v + r } else { v - r };
        }
        Ok(v)
    }
    fn term(&mut self) -> Result<f64, ExprError> {
        let mut v = self.unary()?;
        while let Some(c @ (b'*' | b'/')) = self.peek() {
            self.i += 1;
            let r = self.unary()?;
            v = if c == b'*' { v * r } else { v / r };
        }
        Ok(v)
    }
    fn unary(&mut self) -> Result<f64, ExprError> {
        // Every nesting (parentheses, a call, a sign, an exponent) passes
        // here, so this bounds the recursion.
        self.depth += 1;
        if self.depth > MAX_EXPRESSION_DEPTH {
            return self.err(&format!(
                "nested more than {MAX_EXPRESSION_DEPTH} levels deep (parentheses, calls, signs and exponents), the limit"
            ));
        }
        let v = self.unary_inner();
        self.depth -= 1;
        v
    }
    fn unary_inner(&mut self) -> Result<f64, ExprError> {
        match self.peek() {
            Some(b'-') => {
                self.i += 1;
                Ok(-self.unary()?)
            }
            Some(b'+') => {
                self.i += 1;
                self.unary()
            }
            _ => self.power(),
        }
    }
    fn power(&mut self) -> Result<f64, ExprError> {
        let base = self.atom()?;
        if self.peek() == Some(b'^') {
            self.i += 1;
            let e = self.unary()?;
            return Ok(base.powf(e));
        }
        Ok(base)
    }
    fn atom(&mut self) -> Result<f64, ExprError> {
        match self.peek() {
            Some(b'(') => {
                self.i += 1;
                let v = self.expr()?;
                if self.peek() != Some(b')') {
                    return self.err("expected `)`");
                }
                self.i += 1;
                Ok(v)
            }
            Some(c) if c.is_ascii_digit() || c == b'.' => {
                let start = self.i;
                while self.i < self.s.len()
                    && (self.s[self.i].is_ascii_digit() || self.s[self.i] == b'.')
                {
                    self.i += 1;
                }
                if self.i < self.s.len() && (self.s[self.i] == b'e' || self.s[self.i] == b'E') {
                    self.i += 1;
                    if self.i < self.s.len() && (self.s[self.i] == b'+' || self.s[self.i] == b'-') {
                        self.i += 1;
                    }
                    while self.i < self.s.len() && self.s[self.i].is_ascii_digit() {
                        self.i += 1;
                    }
                }
                let text = std::str::from_utf8(&self.s[start..self.i]).unwrap_or("");
                match text.parse::<f64>() {
                    Ok(v) => Ok(v),
                    Err(_) => self.err(&format!("bad number `{text}`")),
                }
            }
            Some(c) if c.is_ascii_alphabetic() || c == b'_' => {
                let start = self.i;
                while self.i < self.s.len()
                    && (self.s[self.i].is_ascii_alphanumeric() || self.s[self.i] == b'_')
                {
                    self.i += 1;
                }
                let name = std::str::from_utf8(&self.s[start..self.i])
                    .unwrap_or("")
                    .to_string();
                if self.peek() == Some(b'(') {
                    self.i += 1;
                    let arg = self.expr()?;
                    if self.peek() != Some(b')') {
                        return self.err("expected `)`");
                    }
                    self.i += 1;
                    return match name.as_str() {
                        "sqrt" => Ok(arg.sqrt()),
                        "abs" => Ok(arg.abs()),
                        _ => Err(ExprError::Syntax(format!(
                            "unknown function `{name}`, expected `sqrt` or `abs`"
                        ))),
                    };
                }
                (self.lookup)(&name).map_err(|_| ExprError::Unknown(name))
            }
            Some(c) => self.err(&format!(
                "unexpected `{}`, expected a number, a parameter name or `(`",
                c as char
            )),
            None => self.err("unexpected end, expected a number, a parameter name or `(`"),
        }
    }
}

fn eval_expr(e: &str, lookup: &mut dyn FnMut(&str) -> Result<f64, ()>) -> Result<f64, ExprError> {
    let mut p = Parser {
        s: e.as_bytes(),
        i: 0,
        depth: 0,
        lookup,
    };
    let v = p.expr()?;
    if p.peek().is_some() {
        return p.err("unexpected text, expected an operator (+ - * / ^) or the end");
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(e: &str) -> Result<f64, ExprError> {
        let mut l = |n: &str| match n {
            "m" => Ok(300.0),
            "g" => Ok(9.81),
            _ => Err(()),
        };
        eval_expr(e, &mut l)
    }

    #[test]
    fn expressions_follow_precedence() {
        assert_eq!(ev("1 + 2 * 3").unwrap(), 7.0);
        assert_eq!(ev("-2^2").unwrap(), -4.0);
        assert_eq!(ev("2^-1").unwrap(), 0.5);
        assert_eq!(ev("(1 + 2) * 3").unwrap(), 9.0);
        assert_eq!(ev("-m * g").unwrap(), -300.0 * 9.81);
        assert_eq!(ev("1/ 4e-2").unwrap(), 25.0);
        assert_eq!(ev("sqrt(abs(-16))").unwrap(), 4.0);
        assert_eq!(ev("2 * 3 / 4").unwrap(), 1.5);
    }

    #[test]
    fn expression_errors_say_what_was_expected() {
        assert_eq!(ev("x + 1"), Err(ExprError::Unknown("x".into())));
        assert!(matches!(ev("1 +"), Err(ExprError::Syntax(m)) if m.contains("expected a number")));
        assert!(matches!(ev("(1"), Err(ExprError::Syntax(m)) if m.contains("`)`")));
        assert!(matches!(ev("1 2"), Err(ExprError::Syntax(m)) if m.contains("operator")));
        assert!(matches!(ev("cos(1)"), Err(ExprError::Syntax(m)) if m.contains("sqrt")));
    }

    #[test]
    fn nesting_is_bounded_not_a_stack_overflow() {
        let ok = format!("{}1{}", "(".repeat(200), ")".repeat(200));
        assert_eq!(ev(&ok).unwrap(), 1.0);
        for deep in [
            format!("{}1{}", "(".repeat(50_000), ")".repeat(50_000)),
            format!("{}1", "-".repeat(50_000)),
            format!("{}1", "2^".repeat(50_000)),
            format!("{}1{}", "sqrt(".repeat(50_000), ")".repeat(50_000)),
        ] {
            match ev(&deep) {
                Err(ExprError::Syntax(m)) => assert!(m.contains("256 levels"), "{m}"),
                other => panic!("expected a depth error, got {other:?}"),
            }
        }
    }

    #[test]
    fn names_in_skips_numbers() {
        assert_eq!(names_in("2.5e3 * m_s + g"), vec!["m_s", "g"]);
    }
}
