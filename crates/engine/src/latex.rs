//! Plain-text law forms turned into LaTeX, and LaTeX escaping of names.
//!
//! Law objects print themselves as plain text (`150000 * max(q, 0)`,
//! `tanh(w / 0.5)`) and may offer a LaTeX form; most user laws offer only
//! text. [`text_to_latex`] converts such text: known functions become their
//! LaTeX operators (`\cos`, `\tanh`, `\max`, `\sqrt{...}`), other calls
//! `\operatorname{name}`, parentheses `\left( ... \right)`, `*` `\cdot`,
//! identifiers with underscores subscripts, and every TeX special
//! character is escaped, so the result always compiles. Arguments are
//! passed through as opaque placeholders and substituted afterwards, so
//! their own LaTeX is never touched.

/// The placeholder for argument `k` in a law's text form: private-use
/// characters no law prints.
pub(crate) fn placeholder(k: usize) -> String {
    format!("\u{E000}{k}\u{E001}")
}

/// Replaces the placeholders in `s` by `args`.
pub(crate) fn substitute(s: &str, args: &[String]) -> String {
    let mut out = s.to_string();
    for (k, a) in args.iter().enumerate() {
        out = out.replace(&placeholder(k), a);
    }
    out
}

/// Escapes a name for use inside `\mathrm{...}` in math mode.
pub(crate) fn escape(name: &str) -> String {
    let mut s = String::with_capacity(name.len());
    for c in name.chars() {
        match c {
            '_' | '#' | '$' | '%' | '&' | '{' | '}' => {
                s.push('\\');
                s.push(c);
            }
            '\\' => s.push_str("\\backslash{}"),
            '^' => s.push_str("\\hat{}"),
            '~' => s.push_str("\\sim{}"),
            ' ' => s.push_str("\\ "),
            c if c.is_control() => s.push('?'),
            c => s.push(c),
        }
    }
    s
}

fn function(name: &str) -> Option<&'static str> {
    Some(match name {
        "sin" => "\\sin",
        "cos" => "\\cos",
        "tan" => "\\tan",
        "sinh" => "\\sinh",
        "cosh" => "\\cosh",
        "tanh" => "\\tanh",
        "exp" => "\\exp",
        "ln" | "log" => "\\ln",
        "log10" => "\\log_{10}",
        "max" => "\\max",
        "min" => "\\min",
        "atan" | "arctan" => "\\arctan",
        "asin" | "arcsin" => "\\arcsin",
        "acos" | "arccos" => "\\arccos",
        "atan2" => "\\operatorname{atan2}",
        "sign" | "sgn" | "signum" => "\\operatorname{sgn}",
        _ => return None,
    })
}

/// An identifier in math mode: a single letter as is, `v_eps` as
/// `v_{\mathrm{eps}}`, longer names upright.
fn identifier(id: &str) -> String {
    let upright = |s: &str| {
        if s.chars().count() == 1 {
            escape(s)
        } else {
            format!("\\mathrm{{{}}}", escape(s))
        }
    };
    match id.split_once('_') {
        Some((base, sub)) if !base.is_empty() && !sub.is_empty() => {
            format!("{}_{{{}}}", upright(base), upright(sub))
        }
        _ => upright(id),
    }
}

/// Converts a plain-text expression to LaTeX (math mode). Placeholders
/// from [`placeholder`] pass through unchanged.
pub(crate) fn text_to_latex(text: &str) -> String {
    #[derive(PartialEq)]
    enum Open {
        Paren,
        Sqrt,
        Bracket,
    }
    let chars: Vec<char> = text.chars().collect();
    let mut out = String::new();
    let mut stack: Vec<Open> = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c == '\u{E000}' {
            // A placeholder: copy through to its end marker.
            while i < chars.len() {
                out.push(chars[i]);
                if chars[i] == '\u{E001}' {
                    break;
                }
                i += 1;
            }
            i += 1;
            continue;
        }
        if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            let id: String = chars[start..i].iter().collect();
            let mut j = i;
            while j < chars.len() && chars[j] == ' ' {
                j += 1;
            }
            if j < chars.len() && chars[j] == '(' {
                if id == "sqrt" {
                    out.push_str("\\sqrt{");
                    stack.push(Open::Sqrt);
                } else {
                    match function(&id) {
                        Some(f) => out.push_str(f),
                        None => {
                            out.push_str(&format!("\\operatorname{{{}}}", escape(&id)));
                        }
                    }
                    out.push_str("\\left(");
                    stack.push(Open::Paren);
                }
                i = j + 1;
            } else {
                out.push_str(&identifier(&id));
            }
            continue;
        }
        if c.is_ascii_digit() || (c == '.' && chars.get(i + 1).is_some_and(|d| d.is_ascii_digit()))
        {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
                i += 1;
            }
            let mantissa: String = chars[start..i].iter().collect();
            // An exponent: 1e-5, 2.5E+3.
            if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
                let mut j = i + 1;
                if j < chars.len() && (chars[j] == '-' || chars[j] == '+') {
                    j += 1;
                }
                if j < chars.len() && chars[j].is_ascii_digit() {
                    let exp_start = i + 1;
                    while j < chars.len() && chars[j].is_ascii_digit() {
                        j += 1;
                    }
                    let exp: String = chars[exp_start..j].iter().collect();
                    let exp = exp.trim_start_matches('+');
                    out.push_str(&format!("{mantissa} \\times 10^{{{exp}}}"));
                    i = j;
                    continue;
                }
            }
            out.push_str(&mantissa);
            continue;
        }
        match c {
            '(' => {
                out.push_str("\\left(");
                stack.push(Open::Paren);
            }
            ')' => match stack.pop() {
                Some(Open::Sqrt) => out.push('}'),
                Some(Open::Paren) => out.push_str("\\right)"),
                Some(Open::Bracket) => out.push_str("\\right]"),
                None => out.push(')'),
            },
            '[' => {
                out.push_str("\\left[");
                stack.push(Open::Bracket);
            }
            ']' => match stack.last() {
                Some(Open::Bracket) => {
                    stack.pop();
                    out.push_str("\\right]");
                }
                _ => out.push(']'),
            },
            '*' => {
                if !out.ends_with(' ') {
                    out.push(' ');
                }
                out.push_str("\\cdot");
                if chars.get(i + 1) != Some(&' ') {
                    out.push(' ');
                }
            }
            '{' => out.push_str("\\{"),
            '}' => out.push_str("\\}"),
            '#' | '$' | '%' | '&' => {
                out.push('\\');
                out.push(c);
            }
            '~' => out.push_str("\\sim "),
            '\\' => out.push_str("\\backslash "),
            '^' => {
                // An exponent: the next number, name or placeholder.
                out.push_str("^{");
                let mut j = i + 1;
                while j < chars.len() && chars[j] == ' ' {
                    j += 1;
                }
                let start = j;
                if j < chars.len() && chars[j] == '-' {
                    j += 1;
                }
                while j < chars.len()
                    && (chars[j].is_ascii_alphanumeric() || chars[j] == '.' || chars[j] == '_')
                {
                    j += 1;
                }
                let exp: String = chars[start..j].iter().collect();
                out.push_str(&exp.replace('_', "\\_"));
                out.push('}');
                i = j;
                continue;
            }
            c if c.is_control() => {}
            c => out.push(c),
        }
        i += 1;
    }
    // Close what the text left open.
    while let Some(o) = stack.pop() {
        out.push_str(match o {
            Open::Sqrt => "}",
            Open::Paren | Open::Bracket => "\\right.",
        });
    }
    out
}

/// Splits a long right-hand side at top-level `+` and `-` signs into lines
/// of at most about `width` characters of source, for `align*`.
pub(crate) fn break_lines(rhs: &str, width: usize) -> Vec<String> {
    if rhs.len() <= width {
        return vec![rhs.to_string()];
    }
    let bytes = rhs.as_bytes();
    let mut depth: i64 = 0;
    let mut cuts = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'{' => depth += 1,
            b'}' => depth -= 1,
            b'\\' => {
                if rhs[i..].starts_with("\\left") {
                    depth += 1;
                } else if rhs[i..].starts_with("\\right") {
                    depth -= 1;
                }
            }
            b' ' if depth == 0
                && i + 2 < bytes.len()
                && (bytes[i + 1] == b'+' || bytes[i + 1] == b'-')
                && bytes[i + 2] == b' ' =>
            {
                cuts.push(i);
            }
            _ => {}
        }
        i += 1;
    }
    let mut lines = Vec::new();
    let mut start = 0;
    for &c in &cuts {
        if c - start >= width {
            lines.push(rhs[start..c].trim().to_string());
            start = c;
        }
    }
    lines.push(rhs[start..].trim().to_string());
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn functions_parentheses_products_and_specials() {
        assert_eq!(
            text_to_latex("150000 * max(q, 0)"),
            "150000 \\cdot \\max\\left(q, 0\\right)"
        );
        assert_eq!(text_to_latex("cos(a)"), "\\cos\\left(a\\right)");
        assert_eq!(text_to_latex("sqrt(x + 1)"), "\\sqrt{x + 1}");
        assert_eq!(text_to_latex("d(v)"), "\\operatorname{d}\\left(v\\right)");
        assert_eq!(text_to_latex("v_eps"), "v_{\\mathrm{eps}}");
        assert_eq!(text_to_latex("1e-5 * x"), "1 \\times 10^{-5} \\cdot x");
        assert_eq!(text_to_latex("x^2"), "x^{2}");
        assert_eq!(
            text_to_latex("a % b & c # {d}"),
            "a \\% b \\& c \\# \\{d\\}"
        );
        // Unbalanced input still gives balanced output.
        assert_eq!(text_to_latex("f(a"), "\\operatorname{f}\\left(a\\right.");
        assert_eq!(text_to_latex("a)"), "a)");
    }

    #[test]
    fn placeholders_pass_through() {
        let p = placeholder(0);
        let t = text_to_latex(&format!("tanh({p} / 0.5)"));
        assert_eq!(
            substitute(&t, &["\\omega_{x}".to_string()]),
            "\\tanh\\left(\\omega_{x} / 0.5\\right)"
        );
    }

    #[test]
    fn long_sums_break_at_top_level_signs_only() {
        let rhs = "a + \\left(b + c\\right) - d + e";
        // Greedy: a line ends at the first top-level sign once it is at
        // least `width` long; the `+` inside the parentheses is never a cut.
        let lines = break_lines(rhs, 5);
        assert_eq!(lines, ["a + \\left(b + c\\right)", "- d + e"]);
        assert_eq!(
            break_lines(rhs, 1),
            ["a", "+ \\left(b + c\\right)", "- d", "+ e"]
        );
        assert_eq!(break_lines("short", 80), ["short"]);
    }
}
