//! Inputs that used to crash, hang or be accepted silently (issue 11), and
//! the large generated models of the scaling benchmarks (issue 7) loading
//! correctly. None of these tests is timed: the time targets are checked by
//! `benches/scaling.rs`.

#[path = "../benches/support/scaling.rs"]
mod scaling;

use bondsim_engine::Model;
use bondsim_engine::format::{FormatErrorKind, MAX_EXPRESSION_DEPTH, ModelFile};

fn mass_with_m(m: &str) -> String {
    format!(
        "bonds = [[\"F\", \"v\"], [\"v\", \"m\"]]\n[parameters]\nbase = 2.0\n[elements]\nF = {{ kind = \"Se\", value = 1 }}\nv = {{ kind = \"1\" }}\nm = {{ kind = \"I\", m = \"{m}\" }}\n"
    )
}

#[test]
fn deep_expressions_get_a_depth_error_not_a_stack_overflow() {
    let cases = [
        format!("{}base{}", "(".repeat(50_000), ")".repeat(50_000)),
        format!("{}base", "-".repeat(50_000)),
    ];
    for expr in cases {
        let err = ModelFile::parse(&mass_with_m(&expr), "deep.toml").unwrap_err();
        assert!(
            matches!(err.kind(), FormatErrorKind::ExprSyntax { .. }),
            "{err}"
        );
        let msg = err.to_string();
        assert!(
            msg.contains(&format!("{MAX_EXPRESSION_DEPTH} levels")),
            "{msg}"
        );
        assert!(msg.starts_with("deep.toml:7:"), "{msg}");
        // The 100 000-character expression is not repeated in full.
        assert!(msg.len() < 1000, "{} characters", msg.len());
    }
    // Just under the limit is fine.
    let ok = format!("{}base{}", "(".repeat(200), ")".repeat(200));
    let f = ModelFile::parse(&mass_with_m(&ok), "ok.toml").unwrap();
    assert_eq!(f.compile().unwrap().state_names(), ["m.p"]);
}

#[test]
fn a_long_chain_of_parameters_is_resolved_without_recursion() {
    // p0 = 1, p_i = p_{i-1} + 1, written in reverse order so that every
    // lookup walks the whole remaining chain first.
    let n = 15_000;
    let mut text = String::from("bonds = [[\"F\", \"v\"], [\"v\", \"m\"]]\n[parameters]\n");
    for i in (1..n).rev() {
        text.push_str(&format!("p{i} = \"p{} + 1\"\n", i - 1));
    }
    text.push_str("p0 = 1.0\n[elements]\nF = { kind = \"Se\", value = \"p14999\" }\n");
    text.push_str("v = { kind = \"1\" }\nm = { kind = \"I\", m = 2.0 }\n");
    let model = Model::from_toml_str(&text, "chain.toml").unwrap();
    let mut ev = model.evaluator();
    let mut dx = [0.0];
    ev.derivatives(0.0, &[0.0], &[], &mut dx);
    assert_eq!(dx[0], n as f64, "p' = F = p14999 = 15000");
    // A cycle through the chain is still reported, with a bounded message.
    let cyclic = text.replace("p0 = 1.0", "p0 = \"p14999\"");
    let err = ModelFile::parse(&cyclic, "cycle.toml").unwrap_err();
    assert!(
        matches!(err.kind(), FormatErrorKind::ParameterCycle { .. }),
        "{err}"
    );
    assert!(err.to_string().len() < 2000);
}

#[test]
fn the_name_t_is_reserved_everywhere() {
    let element = "bonds = [[\"F\", \"t\"]]\n[elements]\nF = { kind = \"Se\", value = 1 }\nt = { kind = \"I\", m = 2 }\n";
    let err = ModelFile::parse(element, "t.toml").unwrap_err();
    assert!(
        matches!(err.kind(), FormatErrorKind::InvalidName { name, .. } if name == "t"),
        "{err}"
    );
    assert_eq!(err.line(), Some(4));
    let input = "bonds = [[\"F\", \"m\"]]\n[inputs]\nt = {}\n[elements]\nF = { kind = \"MSe\", signal = \"t\" }\nm = { kind = \"I\", m = 2 }\n";
    let err = ModelFile::parse(input, "t.toml").unwrap_err();
    assert!(err.to_string().contains("reserved"), "{err}");
    let bond = "bonds = [{ from = \"F\", to = \"m\", name = \"t\" }]\n[elements]\nF = { kind = \"Se\", value = 1 }\nm = { kind = \"I\", m = 2 }\n";
    let err = ModelFile::parse(bond, "t.toml").unwrap_err();
    assert!(err.to_string().contains("reserved"), "{err}");
    // Time itself may still be used as a signal.
    let time = "bonds = [[\"F\", \"m\"]]\n[elements]\nF = { kind = \"MSe\", signal = \"t\" }\nm = { kind = \"I\", m = 2 }\n";
    assert!(ModelFile::parse(time, "t.toml").is_ok());
}

#[test]
fn an_empty_model_is_an_error() {
    for text in ["", "\n\n# only a comment\n", "name = \"nothing\"\n"] {
        let err = ModelFile::parse(text, "empty.toml").unwrap_err();
        assert!(
            matches!(err.kind(), FormatErrorKind::EmptyModel),
            "{text:?}: {err}"
        );
        assert!(err.to_string().contains("no elements"), "{err}");
    }
}

#[test]
fn the_first_unknown_top_level_key_is_reported_at_its_own_line() {
    let text = "bonds = [[\"F\", \"m\"]]\n[elements]\nF = { kind = \"Se\", value = 1 }\nm = { kind = \"I\", m = 2 }\n[sim]\nduration = 1\n[road]\nkind = \"flat\"\n[control]\nk = 1\n";
    let err = ModelFile::parse(text, "keys.toml").unwrap_err();
    assert!(
        matches!(err.kind(), FormatErrorKind::UnknownKey { key, .. } if key == "sim"),
        "{err}"
    );
    assert_eq!(err.line(), Some(5), "{err}");
    assert_eq!(err.item(), "sim");
    assert!(err.to_string().contains("`elements`"), "{err}");
    // A top-level scalar too.
    let err = ModelFile::parse("nmae = \"x\"\n[elements]\n", "keys.toml").unwrap_err();
    assert!(
        err.to_string()
            .starts_with("keys.toml:1:1: nmae: unknown key `nmae`"),
        "{err}"
    );
}

/// A fresh folder under the system temp folder, removed with its contents
/// when dropped (also when the test fails): the `tempfile` crate's guard.
struct TempDir(tempfile::TempDir);

impl TempDir {
    fn new(tag: &str) -> Self {
        let dir = tempfile::Builder::new()
            .prefix(&format!("bondsim-{tag}-"))
            .tempdir()
            .expect("a temporary folder");
        Self(dir)
    }
}

impl std::ops::Deref for TempDir {
    type Target = std::path::Path;
    fn deref(&self) -> &std::path::Path {
        self.0.path()
    }
}

#[test]
fn non_regular_and_oversized_files_are_refused() {
    let dir = TempDir::new("hardening");
    // A directory.
    let err = ModelFile::load(&*dir).unwrap_err();
    assert!(matches!(err.kind(), FormatErrorKind::Io { .. }), "{err}");
    assert!(err.to_string().contains("not a regular file"), "{err}");
    // A device that never ends.
    if std::path::Path::new("/dev/zero").exists() {
        let err = ModelFile::load("/dev/zero").unwrap_err();
        assert!(err.to_string().contains("not a regular file"), "{err}");
    }
    // A FIFO (opening it would block forever).
    let fifo = dir.join("pipe.toml");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|s| s.success()) {
        let err = ModelFile::load(&fifo).unwrap_err();
        assert!(err.to_string().contains("not a regular file"), "{err}");
    }
    // A (sparse) file over the cap is refused without being read.
    let big = dir.join("big.toml");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(bondsim_engine::source::DEFAULT_MAX_BYTES + 1)
        .unwrap();
    let err = ModelFile::load(&big).unwrap_err();
    assert!(err.to_string().contains("more than the limit"), "{err}");
}

#[test]
fn long_values_are_truncated_in_messages() {
    let huge = "Q".repeat(15_000_000);
    let text = format!("[elements]\nspring = {{ kind = \"{huge}\" }}\n");
    let err = ModelFile::parse(&text, "huge.toml").unwrap_err();
    let msg = err.to_string();
    assert!(msg.len() < 2000, "{} bytes", msg.len());
    assert!(
        msg.contains("15000000 characters in all"),
        "{}",
        &msg[..200]
    );
    let name = "n".repeat(1_000_000);
    let text =
        format!("bonds = [[\"F\", \"{name}\"]]\n[elements]\nF = {{ kind = \"Se\", value = 1 }}\n");
    let msg = ModelFile::parse(&text, "huge.toml")
        .unwrap_err()
        .to_string();
    assert!(msg.len() < 3000, "{} bytes", msg.len());
}

#[test]
fn fragments_nested_too_deep_are_an_error() {
    let limit = bondsim_engine::format::MAX_FRAGMENT_DEPTH;
    let err = ModelFile::parse(&scaling::nested_fragments(limit + 1), "deep.toml").unwrap_err();
    assert!(
        matches!(err.kind(), FormatErrorKind::NestedTooDeep { depth, .. } if *depth == limit + 1),
        "{err}"
    );
}

#[test]
fn generated_scaling_models_load_and_compile() {
    let ladder = Model::from_toml_str(&scaling::ladder(1000), "ladder.toml").unwrap();
    assert_eq!(ladder.state_names().len(), 2000);
    let file = ModelFile::parse(&scaling::ladder(1000), "ladder.toml").unwrap();
    assert_eq!(file.graph.bond_count(), 4999);
    assert_eq!(file.graph.element_count(), 4000 + 999 + 1);
    // 1014 lines of header, bonds and the first stage, 5 lines a stage after.
    assert_eq!(file.element_line("k1000"), Some(1014 + 5 * 998 + 4));

    let params = ModelFile::parse(&scaling::expression_parameters(25_000), "p.toml").unwrap();
    assert_eq!(params.graph.element_count(), 4);

    // 1000 levels deep, built on a test thread's small stack.
    let nested = ModelFile::parse(&scaling::nested_fragments(1000), "nested.toml").unwrap();
    assert_eq!(nested.graph.element_count(), 1 + 2 * 1000);
    let deepest = format!("outer.{}mass", "inner.".repeat(999));
    assert!(nested.graph.node_by_name(&deepest).is_some());
    let model = nested.compile().unwrap();
    assert_eq!(model.state_names(), [format!("{deepest}.p")]);
}
