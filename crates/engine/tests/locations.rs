//! Where errors found after loading (by `compile`, by the port check) and
//! "first defined at" notes point: the item's key path, with the instance
//! path inside fragments, and its line and column. The expected messages
//! were produced by the loader before it kept its definitions compact
//! (commit 17c6fbd), so these tests pin that the reports did not change.

use bondsim_engine::format::ModelFile;

/// The error of loading and compiling `text`, as displayed.
fn error(text: &str) -> String {
    match ModelFile::parse(text, "m.toml") {
        Err(e) => e.to_string(),
        Ok(f) => {
            let by_ref = f.compile().map(|_| ()).unwrap_err().to_string();
            let by_value = f.into_model().map(|_| ()).unwrap_err().to_string();
            assert_eq!(by_ref, by_value);
            by_value
        }
    }
}

const DRIVEN: &str = r#"
[[instance]]
name = "outer"
fragment = "wrap"

[fragment.wrap]
[[fragment.wrap.instance]]
name = "inner"
fragment = "cell"

[fragment.cell]
bonds = [["v", "m"]]
[fragment.cell.elements]
v = { kind = "Sf", value = 1.0 }
m = { kind = "I", m = 2.0 }
"#;

#[test]
fn compile_errors_inside_instances_name_path_and_definition() {
    let e = error(DRIVEN);
    assert!(
        e.starts_with(
            "m.toml:15:5: outer.inner.m (fragment.cell.elements.m): derivative causality at `outer.inner.m`"
        ),
        "{e}"
    );
    let f = ModelFile::parse(DRIVEN, "m.toml").unwrap();
    assert_eq!(f.element_line("outer.inner.m"), Some(15));
    assert_eq!(f.element_line("outer.inner.v"), Some(14));
    assert_eq!(f.element_line("outer.inner"), None);
}

#[test]
fn port_check_errors_inside_instances_name_path_and_definition() {
    let text = r#"
bonds = [["F", "a:p"]]
[elements]
F = { kind = "Se", value = 1.0 }
[[instance]]
name = "a"
fragment = "f"
[fragment.f]
ports = { p = "j" }
bonds = [["j", "m"]]
[fragment.f.elements]
j = { kind = "1" }
m = { kind = "I", m = 2.0 }
loose = { kind = "R", r = 1.0 }
"#;
    assert_eq!(
        error(text),
        "m.toml:14:9: a.loose (fragment.f.elements.loose): R element `a.loose` needs 1 bond(s) but has 0"
    );
}

#[test]
fn signal_loops_name_their_first_culprit() {
    let text = r#"
bonds = [{ from = "S", to = "R", name = "b" }]
[elements]
S = { kind = "MSe", signal = "d" }
R = { kind = "R", r = 2.0 }
d = { kind = "Df", bond = "b" }
"#;
    assert_eq!(
        error(text),
        "m.toml:6:5: elements.d: algebraic loop through signals: d -> f[b] -> e[b] -> d"
    );
}

#[test]
fn repeated_names_say_where_the_first_was() {
    let bonds = r#"
bonds = [["F", "a:p"]]
[elements]
F = { kind = "Se", value = 1.0 }
[[instance]]
name = "a"
fragment = "f"
[fragment.f]
ports = { p = "j" }
bonds = [
  { from = "j", to = "m", name = "x" },
  { from = "j", to = "k", name = "x" },
]
[fragment.f.elements]
j = { kind = "1" }
m = { kind = "I", m = 2.0 }
k = { kind = "C", k = 2.0 }
"#;
    assert_eq!(
        error(bonds),
        "m.toml:12:3: fragment.f.bonds[1] `x` (j -> k): duplicate bond (give one of them a `name`) name `a.x` (first defined on line 11)"
    );
    let signals = r#"
bonds = [["F", "m"]]
[inputs]
u = { unit = "N" }
[elements]
F = { kind = "MSe", signal = "u" }
m = { kind = "I", m = 2.0 }
[aux]
u = { integral_of = "t" }
"#;
    assert_eq!(
        error(signals),
        "m.toml:9:5: aux.u: duplicate signal name `u` (first defined on line 4)"
    );
    let instance = r#"
bonds = [["F", "m"]]
[elements]
F = { kind = "Se", value = 1.0 }
m = { kind = "I", m = 2.0 }
[[instance]]
name = "m"
fragment = "f"
[fragment.f.elements]
n = { kind = "I", m = 2.0 }
"#;
    assert_eq!(
        error(instance),
        "m.toml:7:8: instance[0] `m`: duplicate element or instance name `m` (first defined on line 5)"
    );
}
