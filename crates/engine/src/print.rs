//! The derived equations as plain text and LaTeX, in evaluation order, with
//! element path names. Junction copies (e.g. the common effort of a
//! 0-junction handed to each bond) are substituted rather than printed.

use crate::equations::{Def, EquationSet, Q};
use crate::graph::BondGraph;
use crate::latex::{break_lines, escape, placeholder, substitute, text_to_latex};
use crate::model::Model;
use crate::program;

#[derive(Clone, Copy, PartialEq)]
enum Style {
    Text,
    Latex,
}

fn num(v: f64) -> String {
    let direct = format!("{v}");
    let inv = 1.0 / v;
    let inv_s = format!("{inv}");
    if direct.len() > 8 && inv_s.len() + 2 < direct.len() && inv.is_finite() {
        format!("1/{inv_s}")
    } else {
        direct
    }
}

fn latex_name(n: &str) -> String {
    // e[x.y] -> e_{\mathrm{x.y}}; d/dt handled separately.
    let esc = escape;
    if let Some(rest) = n.strip_prefix("e[").and_then(|r| r.strip_suffix(']')) {
        format!("e_{{\\mathrm{{{}}}}}", esc(rest))
    } else if let Some(rest) = n.strip_prefix("f[").and_then(|r| r.strip_suffix(']')) {
        format!("f_{{\\mathrm{{{}}}}}", esc(rest))
    } else {
        format!("\\mathrm{{{}}}", esc(n))
    }
}

struct Printer<'a> {
    eq: &'a EquationSet,
    graph: &'a BondGraph,
    shown: Vec<Option<String>>,
    style: Style,
}

impl Printer<'_> {
    fn show(&self, q: Q) -> String {
        self.shown[q].clone().unwrap_or_else(|| match self.style {
            Style::Text => self.eq.name(self.graph, q),
            Style::Latex => latex_name(&self.eq.name(self.graph, q)),
        })
    }

    fn term(&self, k: f64, q: Q, first: bool) -> String {
        let name = self.show(q);
        let name = if name.contains(' ') && !name.starts_with('(') {
            format!("({name})")
        } else {
            name
        };
        let mul = if self.style == Style::Latex {
            " \\cdot "
        } else {
            " * "
        };
        let (sign, mag) = if k < 0.0 { ("-", -k) } else { ("+", k) };
        let body = if mag == 1.0 {
            name
        } else {
            format!("{}{mul}{name}", num(mag))
        };
        match (first, sign) {
            (true, "+") => body,
            (true, _) => format!("-{body}"),
            (false, s) => format!(" {s} {body}"),
        }
    }

    fn expr(&self, d: &Def) -> String {
        let mul = if self.style == Style::Latex {
            " \\cdot "
        } else {
            " * "
        };
        let scaled = |k: f64, s: String| {
            if k == 1.0 {
                s
            } else if k == -1.0 {
                format!("-{s}")
            } else {
                format!("{}{mul}{s}", num(k))
            }
        };
        match d {
            Def::Leaf(_) => String::new(),
            Def::Lin(terms, c) => {
                let mut s = String::new();
                for (i, (k, q)) in terms.iter().enumerate() {
                    s.push_str(&self.term(*k, *q, i == 0));
                }
                if *c != 0.0 || terms.is_empty() {
                    if terms.is_empty() {
                        s.push_str(&num(*c));
                    } else if *c < 0.0 {
                        s.push_str(&format!(" - {}", num(-c)));
                    } else {
                        s.push_str(&format!(" + {}", num(*c)));
                    }
                }
                s
            }
            Def::Mul(a, b, k) => scaled(*k, format!("{}{mul}{}", self.show(*a), self.show(*b))),
            Def::Div(a, b, k) => {
                let frac = if self.style == Style::Latex {
                    format!("\\frac{{{}}}{{{}}}", self.show(*a), self.show(*b))
                } else {
                    format!("{} / {}", self.show(*a), self.show(*b))
                };
                scaled(*k, frac)
            }
            Def::Storage { law, arg, k, .. } => {
                let a = self.show(*arg);
                let s = if self.style == Style::Latex {
                    let p = placeholder(0);
                    let (t, l) = (law.text(&p), law.latex(&p));
                    if l != t {
                        law.latex(&a)
                    } else {
                        substitute(&text_to_latex(&t), &[a])
                    }
                } else {
                    law.text(&a)
                };
                scaled(*k, s)
            }
            Def::Resistor {
                law,
                arg,
                arg_k,
                out_k,
                mods,
                ..
            } => {
                let a = scaled(*arg_k, self.show(*arg));
                let m: Vec<String> = mods.iter().map(|q| self.show(*q)).collect();
                let s = if self.style == Style::Latex {
                    let pa = placeholder(0);
                    let pm: Vec<String> = (1..=m.len()).map(placeholder).collect();
                    let (t, l) = (law.text(&pa, &pm), law.latex(&pa, &pm));
                    if l != t {
                        law.latex(&a, &m)
                    } else {
                        let mut all = vec![a];
                        all.extend(m);
                        substitute(&text_to_latex(&t), &all)
                    }
                } else {
                    law.text(&a, &m)
                };
                scaled(*out_k, s)
            }
            Def::Field {
                law,
                port,
                flows,
                mods,
                ..
            } => {
                let fl: Vec<String> = flows
                    .iter()
                    .map(|(s, q)| scaled(*s, self.show(*q)))
                    .collect();
                let m: Vec<String> = mods.iter().map(|q| self.show(*q)).collect();
                let forms = if self.style == Style::Latex {
                    let pf: Vec<String> = (0..fl.len()).map(placeholder).collect();
                    let pm: Vec<String> = (fl.len()..fl.len() + m.len()).map(placeholder).collect();
                    let (t, l) = (law.text(&pf, &pm), law.latex(&pf, &pm));
                    if l != t {
                        law.latex(&fl, &m)
                    } else {
                        let mut all = fl.clone();
                        all.extend(m);
                        t.iter()
                            .map(|f| substitute(&text_to_latex(f), &all))
                            .collect()
                    }
                } else {
                    law.text(&fl, &m)
                };
                forms.get(*port).cloned().unwrap_or_default()
            }
            Def::Component { f, args, index } => {
                let m: Vec<String> = args.iter().map(|q| self.show(*q)).collect();
                if self.style == Style::Latex {
                    // Vector functions print as text only.
                    let pa: Vec<String> = (0..m.len()).map(placeholder).collect();
                    let t = f.text(&pa).get(*index).cloned().unwrap_or_default();
                    substitute(&text_to_latex(&t), &m)
                } else {
                    f.text(&m).get(*index).cloned().unwrap_or_default()
                }
            }
            Def::Func { f, args } => {
                let m: Vec<String> = args.iter().map(|q| self.show(*q)).collect();
                if self.style == Style::Latex {
                    let pa: Vec<String> = (0..m.len()).map(placeholder).collect();
                    let (t, l) = (f.text(&pa), f.latex(&pa));
                    if l != t {
                        f.latex(&m)
                    } else {
                        substitute(&text_to_latex(&t), &m)
                    }
                } else {
                    f.text(&m)
                }
            }
        }
    }
}

impl Model {
    /// One comment line per algebraic loop solved at compile time: the
    /// printed equations of its quantities are the explicit solution.
    fn loop_notes(&self) -> Vec<String> {
        self.algebraic_loops()
            .iter()
            .enumerate()
            .map(|(i, l)| {
                format!(
                    "algebraic loop {}: {}; solved at compile time, so its quantities below are printed as their explicit solution",
                    i + 1,
                    l.summary(),
                )
            })
            .collect()
    }

    fn print(&self, style: Style) -> Vec<(String, String)> {
        let eq = &self.inner.eq;
        let mut roots = eq.dx.clone();
        roots.extend(eq.outputs.iter().map(|s| eq.signal(*s)));
        let graph = &self.inner.graph;
        let order = program::order(eq, graph, &roots).unwrap_or_default();
        let mut p = Printer {
            eq,
            graph,
            shown: vec![None; eq.defs.len()],
            style,
        };
        let dx_start = eq.dx.first().copied().unwrap_or(usize::MAX);
        let mut lines = Vec::new();
        for q in order {
            let d = &eq.defs[q];
            if matches!(d, Def::Leaf(_)) {
                continue;
            }
            let is_dx = q >= dx_start;
            let is_output = eq.outputs.iter().any(|s| eq.signal(*s) == q);
            if let Def::Lin(t, c) = d
                && !is_dx
                && !is_output
                && t.len() == 1
                && *c == 0.0
                && t[0].0.abs() == 1.0
            {
                let inner = p.show(t[0].1);
                p.shown[q] = Some(if t[0].0 < 0.0 {
                    format!("-{inner}")
                } else {
                    inner
                });
                continue;
            }
            let rhs = p.expr(d);
            let lhs = if is_dx {
                let name = eq.name(graph, q);
                let state = name.trim_start_matches("d/dt ").to_string();
                match style {
                    Style::Text => format!("d/dt {state}"),
                    Style::Latex => format!("\\dot{{{}}}", latex_name(&state)),
                }
            } else {
                match style {
                    Style::Text => eq.name(graph, q),
                    Style::Latex => latex_name(&eq.name(graph, q)),
                }
            };
            if lhs != rhs {
                // An output that is itself a state (an auxiliary integrator
                // marked as output) would print as `x = x`.
                lines.push((lhs, rhs));
            }
        }
        lines
    }

    /// The derived equations as plain text: one assignment a line, in
    /// evaluation order, ending with the state equations `d/dt <state> = ...`
    /// and the outputs.
    pub fn equations_text(&self) -> String {
        let mut s = String::new();
        for line in self.loop_notes() {
            s.push_str(&format!("# {line}\n"));
        }
        for (l, r) in self.print(Style::Text) {
            s.push_str(&format!("{l} = {r}\n"));
        }
        s
    }

    /// The derived equations as a LaTeX `align*` environment (amsmath),
    /// inside a group with `\allowdisplaybreaks` so a long system breaks
    /// across pages; right-hand sides longer than about 160 characters of
    /// source are broken at top-level signs onto continuation lines. Law
    /// objects that print only text are converted (`\cos`, `\left(`,
    /// `\cdot`, escaped specials), so the result compiles with
    /// `\usepackage{amsmath}`.
    pub fn equations_latex(&self) -> String {
        let mut s =
            String::from("% bondsim model equations --latex: needs \\usepackage{amsmath}\n");
        for line in self.loop_notes() {
            s.push_str(&format!("% {line}\n"));
        }
        s.push_str("{\\allowdisplaybreaks\n\\begin{align*}\n");
        for (l, r) in self.print(Style::Latex) {
            let lines = break_lines(&r, 160);
            s.push_str(&format!("{l} &= {}", lines[0]));
            for more in &lines[1..] {
                s.push_str(&format!(" \\\\\n  &\\quad {more}"));
            }
            s.push_str(" \\\\\n");
        }
        s.push_str("\\end{align*}\n}\n");
        s
    }
}
