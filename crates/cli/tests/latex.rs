//! `bondsim model equations --latex` is LaTeX a TeX engine accepts: checked
//! structurally always, and compiled with `pdflatex` when one is on the
//! PATH (Debian: `apt-get install texlive-latex-base`, about 80 packages;
//! CI machines without it run the structural checks only, and say so).

mod common;
use common::{TempDir, example};

use std::process::Command;

fn latex(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_bondsim"))
        .args(["model", "equations", "--latex"])
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

/// Structural checks: one align* in an \allowdisplaybreaks group, balanced
/// braces and \left/\right, exactly one alignment `&` a line, no unescaped
/// specials, no plain-text function calls, no internal law dumps.
fn check_structure(tex: &str, what: &str) {
    assert!(tex.contains("{\\allowdisplaybreaks"), "{what}");
    assert_eq!(tex.matches("\\begin{align*}").count(), 1, "{what}");
    assert_eq!(tex.matches("\\end{align*}").count(), 1, "{what}");
    let mut depth: i64 = 0;
    let mut prev = ' ';
    for c in tex.chars() {
        if prev != '\\' {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                _ => {}
            }
        }
        assert!(depth >= 0, "{what}: unbalanced braces");
        prev = if prev == '\\' && c == '\\' { ' ' } else { c };
    }
    assert_eq!(depth, 0, "{what}: unbalanced braces");
    assert_eq!(
        tex.matches("\\left").count(),
        tex.matches("\\right").count(),
        "{what}: \\left and \\right"
    );
    let body = tex
        .split("\\begin{align*}")
        .nth(1)
        .unwrap()
        .split("\\end{align*}")
        .next()
        .unwrap();
    for line in body.lines().filter(|l| !l.trim().is_empty()) {
        let unescaped = |ch: char| {
            line.char_indices()
                .filter(|(i, c)| *c == ch && (*i == 0 || line.as_bytes()[i - 1] != b'\\'))
                .count()
        };
        assert_eq!(unescaped('&'), 1, "{what}: {line}");
        for ch in ['#', '%', '$', '~'] {
            assert_eq!(unescaped(ch), 0, "{what}: `{ch}` in {line}");
        }
        for f in ["cos(", "sin(", "tanh(", "max(", "sqrt(", "exp("] {
            for (i, _) in line.match_indices(f) {
                assert!(
                    i > 0 && line.as_bytes()[i - 1] == b'\\',
                    "{what}: plain {f} in {line}"
                );
            }
        }
        assert!(line.ends_with("\\\\"), "{what}: {line}");
    }
    for dump in ["[linear]", "N0 =", "F_L[", "F_C["] {
        assert!(!tex.contains(dump), "{what}: {dump}");
    }
}

/// Compiles `tex` in an article with pdflatex, if there is one; returns
/// the page count.
fn compile(tex: &str, name: &str) -> Option<usize> {
    let ok = Command::new("pdflatex")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        eprintln!("pdflatex not found: {name} checked structurally only");
        return None;
    }
    let dir = TempDir::new(&format!("latex-{name}"));
    let doc = format!(
        "\\documentclass{{article}}\n\\usepackage{{amsmath}}\n\\begin{{document}}\n{tex}\\end{{document}}\n"
    );
    std::fs::write(dir.join("eq.tex"), doc).unwrap();
    let o = Command::new("pdflatex")
        .args(["-interaction=nonstopmode", "-halt-on-error", "eq.tex"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let log = std::fs::read_to_string(dir.join("eq.log")).unwrap_or_default();
    assert!(
        o.status.success(),
        "{name}: pdflatex failed:\n{}",
        &log[log.len().saturating_sub(3000)..]
    );
    let pages = log
        .split("Output written on eq.pdf (")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or(0);
    Some(pages)
}

#[test]
fn example_models_give_latex_that_compiles() {
    for name in ["rlc.toml", "dc_motor.toml", "quarter_car.toml"] {
        let tex = latex(&[&example(name)]);
        check_structure(&tex, name);
        if let Some(pages) = compile(&tex, name.trim_end_matches(".toml")) {
            assert!(pages >= 1, "{name}");
        }
    }
    // The quarter car's unilateral tyre is a law object printing its own
    // LaTeX: \max, not max.
    assert!(latex(&[&example("quarter_car.toml")]).contains("\\max"));
}

#[test]
fn the_vehicle_gives_latex_that_compiles_and_breaks_across_pages() {
    let tex = latex(&[]);
    check_structure(&tex, "vehicle");
    assert!(tex.contains("\\cos\\left(\\mathrm{steering.delta}\\right)"));
    assert!(
        tex.contains("-F_{\\mathrm{L}}\\left("),
        "the tyre law as a function"
    );
    if let Some(pages) = compile(&tex, "vehicle") {
        // Over 300 equations: several pages, so the display did break.
        assert!(pages >= 3, "{pages} pages");
    }
}
