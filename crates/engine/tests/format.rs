//! The TOML model format: good files build the graphs they describe; every
//! kind of bad input gives a typed error naming the file, the item and the
//! line, and saying what was expected.

use bondsim_engine::format::{FormatError, FormatErrorKind, ModelFile};
use bondsim_engine::{BondGraph, Model, ModelError};

fn bad(text: &str) -> FormatError {
    match Model::from_toml_str(text, "bad.toml") {
        Ok(m) => panic!(
            "expected an error, got a model with states {:?}",
            m.state_names()
        ),
        Err(e) => {
            let msg = e.to_string();
            assert!(
                msg.starts_with("bad.toml"),
                "error must name the file: {msg}"
            );
            e
        }
    }
}

fn bad_file(name: &str) -> FormatError {
    let path = format!("{}/tests/bad/{name}", env!("CARGO_MANIFEST_DIR"));
    let e = Model::from_toml_file(&path).expect_err("bad file must not load");
    assert!(e.to_string().starts_with(&path), "{e}");
    e
}

/// Two elements on a junction, used as the healthy part of bad files.
const MASS: &str = "[elements]\npush = { kind = \"Se\", value = 1.0 }\nv = { kind = \"1\" }\nmass = { kind = \"I\", m = 2.0 }\n";

// ----- good files ---------------------------------------------------------

#[test]
fn a_minimal_file_compiles() {
    let text = format!("bonds = [[\"push\", \"v\"], [\"v\", \"mass\"]]\n{MASS}");
    let m = Model::from_toml_str(&text, "ok.toml").unwrap();
    assert_eq!(m.state_names(), ["mass.p"]);
    let mut ev = m.evaluator();
    let mut dx = [0.0];
    ev.derivatives(0.0, &[0.0], &[], &mut dx);
    assert_eq!(dx[0], 1.0);
}

/// Fragments instantiated hierarchically, with parameter overrides, signal
/// port bindings, paths into instances, two-port ends and a pin.
#[test]
fn fragments_instances_and_bindings() {
    let text = r#"
bonds = [
    ["drive", "axle"],
    ["axle", "left:hub"],
    ["axle", "right:hub"],
]
outputs = ["left.corner.spring_force", "travel"]

[parameters]
stiffness = 1000.0

[inputs]
force = { unit = "N" }
gain = { unit = "1" }

[elements]
drive = { kind = "MSe", signal = "force" }
axle = { kind = "0" }

[aux]
travel = { integral_of = "left.corner.rate", unit = "m" }

# A wheel: a lever driving a corner.
[fragment.wheel]
bonds = [["hub_j", "lever:1"], ["lever:2", "corner:top"]]
ports = { hub = "hub_j" }
signal_ports = { ratio = { unit = "1" } }
parameters = { k = 1.0 }

[fragment.wheel.elements]
hub_j = { kind = "1" }
lever = { kind = "MTF", signal = "ratio" }

[[fragment.wheel.instance]]
name = "corner"
fragment = "corner"
parameters = { k = "k * 2" }

# A corner: a mass on a spring.
[fragment.corner]
bonds = [
    ["top_j", "mass"],
    { from = "top_j", to = "spring", name = "spring_bond", effort = "to" },
]
ports = { top = "top_j" }
parameters = { k = 10.0 }

[fragment.corner.elements]
top_j = { kind = "1" }
mass = { kind = "I", m = 5.0, unit = "kg m/s" }
spring = { kind = "C", k = "k", unit = "m" }
spring_force = { kind = "De", bond = "spring_bond", unit = "N", output = false }
rate = { kind = "Df", bond = "spring_bond", unit = "m/s", output = false }

[[instance]]
name = "left"
fragment = "wheel"
bind = { ratio = "gain" }
parameters = { k = "stiffness" }

[[instance]]
name = "right"
fragment = "wheel"
bind = { ratio = "gain" }
"#;
    let file = ModelFile::parse(text, "frag.toml").unwrap();
    let m = file.compile().unwrap();
    assert_eq!(
        m.state_names(),
        [
            "left.corner.mass.p",
            "left.corner.spring.q",
            "right.corner.mass.p",
            "right.corner.spring.q",
            "travel"
        ]
    );
    let outs: Vec<_> = m.outputs().iter().map(|o| o.name.as_str()).collect();
    assert_eq!(outs, ["left.corner.spring_force", "travel"]);
    let ins: Vec<_> = m.inputs().iter().map(|o| o.name.as_str()).collect();
    assert_eq!(ins, ["force", "gain"]);
    // left's corner k = 2 * stiffness = 2000, right's = 2 * 1 = 2.
    let text_eq = m.equations_text();
    assert!(text_eq.contains("2000 * left.corner.spring.q"), "{text_eq}");
    assert!(text_eq.contains("2 * right.corner.spring.q"), "{text_eq}");
    assert!(file.element_line("left.corner.spring").is_some());
    // Both corners see the drive force through their levers.
    let mut ev = m.evaluator();
    let mut dx = [0.0; 5];
    ev.derivatives(0.0, &[0.0; 5], &[3.0, 0.5], &mut dx);
    // e1 = n e2: the tip effort is the drive force / n = 6.
    assert!((dx[0] - 6.0).abs() < 1e-12, "{dx:?}");
    assert!((dx[2] - 6.0).abs() < 1e-12, "{dx:?}");
}

#[test]
fn from_toml_str_gives_the_graph_and_the_model_file_its_metadata() {
    let text = format!(
        "name = \"m\"\ndescription = \"d\"\nbonds = [[\"push\", \"v\"], [\"v\", \"mass\"]]\n{MASS}"
    );
    let g = BondGraph::from_toml_str(&text, "x").unwrap();
    assert_eq!(g.element_count(), 3);
    assert_eq!(g.bond_count(), 2);
    let f = ModelFile::parse(&text, "x").unwrap();
    assert_eq!(f.name.as_deref(), Some("m"));
    assert_eq!(f.description.as_deref(), Some("d"));
}

#[test]
fn builtin_laws_by_name() {
    let text = r#"
bonds = [["v", "drag"], ["v", "stop"], ["v", "hard"], ["v", "mass"], ["v", "fric"], ["v", "mr"], ["v", "cf"]]
[inputs]
current = {}
normal = { unit = "N" }
[elements]
v = { kind = "1" }
mass = { kind = "I", m = 1.0 }
drag = { kind = "R", law = "quadratic", c = 0.5 }
stop = { kind = "C", law = "unilateral", k = 1e4 }
hard = { kind = "C", law = "cubic", k = 10.0, k3 = 100.0 }
fric = { kind = "R", law = "coulomb", force = 3.0, v0 = 0.1 }
mr = { kind = "MR", law = "linear_modulated", r = 2.0, modulation = ["current"] }
cf = { kind = "MR", law = "coulomb", mu = 0.5, v0 = 0.1, modulation = ["normal"] }
"#;
    let m = Model::from_toml_str(text, "laws.toml").unwrap();
    let eq = m.equations_text();
    for s in [
        "abs(",
        "max(",
        "^3",
        "tanh(",
        "current * 2",
        "max(normal, 0)",
    ] {
        assert!(eq.contains(s), "{s} missing in\n{eq}");
    }
}

// ----- bad files ----------------------------------------------------------

/// Not TOML at all: an unterminated string.
#[test]
fn syntax_error_names_line() {
    let e = bad("name = \"x\nbonds = []\n");
    assert!(matches!(e.kind(), FormatErrorKind::Syntax { .. }), "{e}");
    assert_eq!(e.line(), Some(1));
}

/// A value of the wrong type: the kind must be a string.
#[test]
fn wrong_type_is_a_syntax_error_with_expectation() {
    let e = bad("[elements]\nv = { kind = 1 }\n");
    assert!(matches!(e.kind(), FormatErrorKind::Syntax { .. }), "{e}");
    assert_eq!(e.line(), Some(2));
    assert!(e.to_string().contains("expected"), "{e}");
}

/// Element kind "K" does not exist (file under tests/bad/).
#[test]
fn unknown_element_kind() {
    let e = bad_file("unknown_kind.toml");
    assert!(
        matches!(e.kind(), FormatErrorKind::UnknownElementKind { kind } if kind == "K"),
        "{e}"
    );
    assert_eq!(e.line(), Some(8));
    assert_eq!(e.item(), "elements.spring.kind");
    assert!(e.to_string().contains("expected one of Se, Sf"), "{e}");
}

/// Law "cubik" is not a law of a C element.
#[test]
fn unknown_law() {
    let e = bad("[elements]\nk = { kind = \"C\", law = \"cubik\", k = 1.0 }\n");
    let FormatErrorKind::UnknownLaw { law, expected, .. } = e.kind() else {
        panic!("{e}")
    };
    assert_eq!(law, "cubik");
    assert!(expected.contains("`cubic`") && expected.contains("`unilateral`"));
    assert_eq!(e.line(), Some(2));
    assert_eq!(e.item(), "elements.k.law");
}

/// A law on an element kind that has none.
#[test]
fn law_on_a_junction_is_not_allowed() {
    let e = bad("[elements]\nj = { kind = \"0\", law = \"linear\" }\n");
    assert!(
        matches!(e.kind(), FormatErrorKind::KeyNotAllowed { key, .. } if key == "law"),
        "{e}"
    );
}

/// A bond to `dampr`, which does not exist (file under tests/bad/).
#[test]
fn dangling_bond() {
    let e = bad_file("dangling_bond.toml");
    let FormatErrorKind::UnknownElement {
        name, available, ..
    } = e.kind()
    else {
        panic!("{e}")
    };
    assert_eq!(name, "dampr");
    assert!(available.contains("`damper`"), "{available}");
    assert_eq!(e.line(), Some(6));
    assert!(e.item().starts_with("bonds[1]"), "{}", e.item());
}

/// The same two elements bonded twice (once each way).
#[test]
fn duplicated_bond() {
    let text =
        format!("bonds = [[\"push\", \"v\"], [\"v\", \"mass\"],\n  [\"v\", \"push\"]]\n{MASS}");
    let e = bad(&text);
    assert!(
        matches!(
            e.kind(),
            FormatErrorKind::DuplicateBond {
                first_line: Some(1),
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(e.line(), Some(2));
}

/// Two bonds between the same junctions get the same default name `a-b`
/// only if they are duplicates; an explicit duplicate name is caught.
#[test]
fn duplicated_bond_name() {
    let text = "bonds = [\n{ from = \"a\", to = \"j\", name = \"x\" },\n{ from = \"j\", to = \"m\", name = \"x\" }]\n[elements]\na = { kind = \"Se\", value = 1 }\nj = { kind = \"1\" }\nm = { kind = \"I\", m = 1 }\n";
    let e = bad(text);
    assert!(
        matches!(e.kind(), FormatErrorKind::DuplicateName { name, first_line: Some(2), .. } if name == "x"),
        "{e}"
    );
    assert_eq!(e.line(), Some(3));
}

/// A C element with no bond: wrong number of ports.
#[test]
fn wrong_number_of_ports() {
    let text = format!(
        "bonds = [[\"push\", \"v\"], [\"v\", \"mass\"]]\n{MASS}spring = {{ kind = \"C\", k = 1.0 }}\n"
    );
    let e = bad(&text);
    assert!(
        matches!(
            e.kind(),
            FormatErrorKind::WrongPortCount {
                expected: 1,
                found: 0,
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(e.line(), Some(6));
    assert_eq!(e.item(), "elements.spring");
}

/// A TF with a bond at port 1 only.
#[test]
fn two_port_missing_a_port() {
    let text = "bonds = [[\"push\", \"lever:1\"]]\n[elements]\npush = { kind = \"Se\", value = 1 }\nlever = { kind = \"TF\", modulus = 2 }\n";
    let e = bad(text);
    assert!(
        matches!(
            e.kind(),
            FormatErrorKind::WrongPortCount {
                expected: 2,
                found: 1,
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(e.line(), Some(4));
}

/// A bond to a two-port without its port, and to a port that does not exist.
#[test]
fn two_port_bond_without_port() {
    let base =
        "[elements]\npush = { kind = \"Se\", value = 1 }\nlever = { kind = \"TF\", modulus = 2 }\n";
    for end in ["lever", "lever:3"] {
        let e = bad(&format!("bonds = [[\"push\", \"{end}\"]]\n{base}"));
        let FormatErrorKind::BadBondEnd { expected, .. } = e.kind() else {
            panic!("{e}")
        };
        assert!(expected.contains("`lever:1` or `lever:2`"), "{expected}");
        assert_eq!(e.line(), Some(1));
    }
    let e = bad(&format!("bonds = [[\"push:1\", \"lever:1\"]]\n{base}"));
    assert!(
        matches!(e.kind(), FormatErrorKind::BadBondEnd { .. }),
        "{e}"
    );
}

/// A one-port element bonded twice: the port is used twice.
#[test]
fn port_used_twice() {
    let text =
        format!("bonds = [[\"push\", \"v\"], [\"v\", \"mass\"],\n  [\"mass\", \"push\"]]\n{MASS}");
    let e = bad(&text);
    assert!(
        matches!(e.kind(), FormatErrorKind::PortUsedTwice { element, port: 1 } if element == "mass"),
        "{e}"
    );
    assert_eq!(e.line(), Some(2));
    // And port 2 of a TF.
    let text = "bonds = [[\"a\", \"lever:1\"], [\"lever:2\", \"j\"], [\"lever:2\", \"k\"]]\n[elements]\na = { kind = \"Se\", value = 1 }\nlever = { kind = \"TF\", modulus = 2 }\nj = { kind = \"1\" }\nk = { kind = \"0\" }\n";
    let e = bad(text);
    assert!(
        matches!(e.kind(), FormatErrorKind::PortUsedTwice { port: 2, .. }),
        "{e}"
    );
}

/// Non-finite and out-of-range parameters.
#[test]
fn bad_parameters() {
    let cases = [
        ("m = { kind = \"I\", m = nan }", "m", "> 0"),
        ("m = { kind = \"I\", m = -2.0 }", "m", "> 0"),
        ("m = { kind = \"C\", k = inf }", "k", "> 0"),
        ("m = { kind = \"TF\", modulus = 0 }", "modulus", "non-zero"),
        (
            "m = { kind = \"Se\", value = \"1 / 0\" }",
            "value",
            "finite",
        ),
        (
            "m = { kind = \"C\", law = \"cubic\", k = 1, k3 = -1 }",
            "k3",
            ">= 0",
        ),
        (
            "m = { kind = \"R\", law = \"coulomb\", force = 1, v0 = 0 }",
            "v0",
            "> 0",
        ),
    ];
    for (line, key, expected) in cases {
        let e = bad(&format!("[elements]\n{line}\n"));
        let FormatErrorKind::BadParameter {
            parameter,
            expected: exp,
            ..
        } = e.kind()
        else {
            panic!("{line}: {e}")
        };
        assert_eq!(parameter, key, "{line}");
        assert!(exp.contains(expected), "{line}: {exp}");
        assert_eq!(e.line(), Some(2), "{line}");
        assert_eq!(e.item(), format!("elements.m.{key}"), "{line}");
    }
    // A non-finite parameter in [parameters].
    let e = bad("[parameters]\nbig = \"1e308 * 10\"\n");
    assert!(
        matches!(e.kind(), FormatErrorKind::BadParameter { .. }),
        "{e}"
    );
    assert_eq!(e.item(), "parameters.big");
}

/// Unknown keys everywhere: top level, element (file under tests/bad/),
/// instance, input, aux, bond tables.
#[test]
fn unknown_keys() {
    let e = bad_file("unknown_key.toml");
    let FormatErrorKind::UnknownKey { key, expected } = e.kind() else {
        panic!("{e}")
    };
    assert_eq!(key, "stiffness");
    assert!(expected.contains("`k`"), "{expected}");
    assert_eq!((e.line(), e.column()), (Some(7), Some(33)));
    assert_eq!(e.item(), "elements.spring.stiffness");

    for (text, key, line) in [
        ("nmae = \"x\"\n", "nmae", 1),
        ("[inputs]\nu = { unti = \"m\" }\n", "unti", 2),
        ("[aux]\nx = { integral_of = \"u\", foo = 1 }\n", "foo", 2),
        (
            "[[instance]]\nname = \"a\"\nfragment = \"b\"\nbnid = {}\n",
            "bnid",
            4,
        ),
        ("[fragment.f]\nport = {}\n", "port", 2),
        (
            "bonds = [{ from = \"a\", to = \"b\", dir = 1 }]\n",
            "dir",
            1,
        ),
    ] {
        let e = bad(text);
        assert!(
            matches!(e.kind(), FormatErrorKind::UnknownKey { key: k, .. } if k == key),
            "{text}: {e}"
        );
        assert_eq!(e.line(), Some(line), "{text}");
    }
}

/// A known key that does not apply to the element's kind or law.
#[test]
fn key_not_allowed_for_law() {
    let e = bad("[elements]\nk = { kind = \"C\", k = 1.0, k3 = 2.0 }\n");
    let FormatErrorKind::KeyNotAllowed { key, allowed, .. } = e.kind() else {
        panic!("{e}")
    };
    assert_eq!(key, "k3");
    assert!(allowed.contains("`compliance`"), "{allowed}");
    assert!(e.to_string().contains("law `linear`"), "{e}");
}

/// A required key missing.
#[test]
fn missing_keys() {
    for (line, key) in [
        ("x = { kind = \"Se\" }", "value"),
        ("x = { kind = \"MSe\" }", "signal"),
        ("x = { kind = \"I\" }", "m"),
        ("x = { kind = \"Df\" }", "bond"),
        ("x = { kind = \"MR\", r = 1 }", "modulation"),
    ] {
        let e = bad(&format!("[elements]\n{line}\n"));
        assert!(
            matches!(e.kind(), FormatErrorKind::MissingKey { key: k, .. } if k == key),
            "{line}: {e}"
        );
        assert_eq!(e.line(), Some(2));
    }
    let e = bad("[aux]\nx = { unit = \"m\" }\n");
    assert!(matches!(e.kind(), FormatErrorKind::Syntax { .. }), "{e}");
    assert!(e.to_string().contains("integral_of"), "{e}");
}

/// Signal names that do not exist: modulation, aux, outputs, bindings.
#[test]
fn unknown_signal_names() {
    let base = "bonds = [[\"src\", \"v\"], [\"v\", \"mass\"]]\n[inputs]\nforce = { unit = \"N\" }\n[elements]\nv = { kind = \"1\" }\nmass = { kind = \"I\", m = 1 }\n";
    let e = bad(&format!(
        "{base}src = {{ kind = \"MSe\", signal = \"forse\" }}\n"
    ));
    let FormatErrorKind::UnknownSignal { name, available } = e.kind() else {
        panic!("{e}")
    };
    assert_eq!(name, "forse");
    assert!(available.contains("`force`"), "{available}");
    assert_eq!(e.line(), Some(7));
    assert_eq!(e.item(), "elements.src.signal");

    let ok_src = "src = { kind = \"MSe\", signal = \"force\" }\n";
    let e = bad(&format!(
        "{base}{ok_src}[aux]\nx = {{ integral_of = \"speed\" }}\n"
    ));
    assert!(
        matches!(e.kind(), FormatErrorKind::UnknownSignal { name, .. } if name == "speed"),
        "{e}"
    );
    assert_eq!(e.line(), Some(9));

    let e = bad(&format!("outputs = [\"nothing\"]\n{base}{ok_src}"));
    assert!(
        matches!(e.kind(), FormatErrorKind::UnknownSignal { name, .. } if name == "nothing"),
        "{e}"
    );
    assert_eq!(e.line(), Some(1));

    let e = bad(&format!(
        "{base}src = {{ kind = \"MR\", modulation = [\"current\"], r = 1 }}\n"
    ));
    assert!(
        matches!(e.kind(), FormatErrorKind::UnknownSignal { name, .. } if name == "current"),
        "{e}"
    );
}

/// A detector on a bond that does not exist.
#[test]
fn unknown_detector_bond() {
    let text = format!(
        "bonds = [[\"push\", \"v\"], [\"v\", \"mass\"]]\n{MASS}speed = {{ kind = \"Df\", bond = \"masss\" }}\n"
    );
    let e = bad(&text);
    let FormatErrorKind::UnknownBond { name, available } = e.kind() else {
        panic!("{e}")
    };
    assert_eq!(name, "masss");
    assert!(available.contains("`mass`"), "{available}");
    assert_eq!(e.line(), Some(6));
}

/// A bond that is neither a pair nor a table.
#[test]
fn bad_bond_shape() {
    for text in [
        "bonds = [[\"a\"]]\n",
        "bonds = [\"a\"]\n",
        "bonds = [[\"a\", 1]]\n",
    ] {
        let e = bad(text);
        assert!(
            matches!(e.kind(), FormatErrorKind::BadBond { .. }),
            "{text}: {e}"
        );
        assert_eq!(e.line(), Some(1));
    }
    let e = bad("bonds = [{ from = \"a\" }]\n");
    assert!(
        matches!(e.kind(), FormatErrorKind::MissingKey { key, .. } if key == "to"),
        "{e}"
    );
    let e = bad(&format!(
        "bonds = [{{ from = \"push\", to = \"mass\", effort = \"left\" }}]\n{MASS}"
    ));
    assert!(e.to_string().contains("\"from\" or \"to\""), "{e}");
}

/// Names with path or port separators.
#[test]
fn invalid_names() {
    let e = bad("[elements]\n\"a.b\" = { kind = \"1\" }\n");
    assert!(
        matches!(e.kind(), FormatErrorKind::InvalidName { .. }),
        "{e}"
    );
    assert_eq!(e.line(), Some(2));
    let e = bad("[inputs]\nt = {}\n");
    assert!(
        matches!(e.kind(), FormatErrorKind::InvalidName { name, .. } if name == "t"),
        "{e}"
    );
    // A detector named like an input: duplicate signal.
    let e = bad(&format!(
        "bonds = [[\"push\", \"v\"], [\"v\", \"mass\"]]\n[inputs]\nspeed = {{}}\n{MASS}speed = {{ kind = \"Df\", bond = \"mass\" }}\n"
    ));
    assert!(
        matches!(
            e.kind(),
            FormatErrorKind::DuplicateName {
                what: "signal",
                first_line: Some(3),
                ..
            }
        ),
        "{e}"
    );
}

/// Parameters: unknown names, bad expressions, cycles.
#[test]
fn parameter_errors() {
    let e = bad("[parameters]\na = 1.0\n[elements]\nm = { kind = \"I\", m = \"2 * b\" }\n");
    let FormatErrorKind::UnknownParameter { name, available } = e.kind() else {
        panic!("{e}")
    };
    assert_eq!(name, "b");
    assert!(available.contains("`a`"));
    assert_eq!(e.line(), Some(4));

    let e = bad("[elements]\nm = { kind = \"I\", m = \"2 *\" }\n");
    assert!(
        matches!(e.kind(), FormatErrorKind::ExprSyntax { .. }),
        "{e}"
    );
    assert!(e.to_string().contains("expected a number"), "{e}");

    let e = bad("[parameters]\na = \"b + 1\"\nb = \"2 * a\"\n");
    let FormatErrorKind::ParameterCycle { names } = e.kind() else {
        panic!("{e}")
    };
    assert!(names.len() >= 2, "{names:?}");
}

/// Fragment problems: unknown fragment, recursion, ports, bindings, params.
#[test]
fn fragment_errors() {
    let frag = "[fragment.corner]\nbonds = [[\"j\", \"m\"]]\nports = { top = \"j\" }\nsignal_ports = { cmd = {} }\nparameters = { mass = 1.0 }\n[fragment.corner.elements]\nj = { kind = \"1\" }\nm = { kind = \"I\", m = \"mass\" }\n";
    let inst = |extra: &str| {
        format!(
            "[inputs]\nu = {{}}\n[[instance]]\nname = \"c\"\nfragment = \"corner\"\n{extra}\n{frag}"
        )
    };

    let e = bad("[[instance]]\nname = \"c\"\nfragment = \"coroner\"\n");
    assert!(
        matches!(e.kind(), FormatErrorKind::UnknownFragment { name, .. } if name == "coroner"),
        "{e}"
    );
    assert_eq!(e.line(), Some(3));

    let e = bad(
        "[[instance]]\nname = \"a\"\nfragment = \"loop\"\n[fragment.loop]\n[[fragment.loop.instance]]\nname = \"b\"\nfragment = \"loop\"\n",
    );
    let FormatErrorKind::RecursiveFragment { chain } = e.kind() else {
        panic!("{e}")
    };
    assert_eq!(chain, &["loop", "loop"]);
    assert_eq!(e.line(), Some(7));

    let e = bad(&inst("bind = { cmd = \"u\" }\nparameters = { mas = 2.0 }"));
    assert!(
        matches!(e.kind(), FormatErrorKind::UnknownPort { what: "parameter", port, available, .. } if port == "mas" && available.contains("`mass`")),
        "{e}"
    );

    let e = bad(&inst("bind = { cnd = \"u\" }"));
    assert!(
        matches!(e.kind(), FormatErrorKind::UnknownPort { what: "signal port", port, .. } if port == "cnd"),
        "{e}"
    );

    let e = bad(&inst(""));
    assert!(
        matches!(e.kind(), FormatErrorKind::UnboundSignalPort { port, .. } if port == "cmd"),
        "{e}"
    );
    assert_eq!(e.line(), Some(3));

    let e = bad(&format!(
        "bonds = [[\"src\", \"c:bottom\"]]\n{}",
        inst("bind = { cmd = \"u\" }\n[elements]\nsrc = { kind = \"Se\", value = 1 }")
    ));
    assert!(
        matches!(e.kind(), FormatErrorKind::UnknownPort { what: "power port", port, available, .. } if port == "bottom" && available.contains("`top`")),
        "{e}"
    );
    assert_eq!(e.line(), Some(1));

    // An instance bonded without a port.
    let e = bad(&format!(
        "bonds = [[\"src\", \"c\"]]\n{}",
        inst("bind = { cmd = \"u\" }\n[elements]\nsrc = { kind = \"Se\", value = 1 }")
    ));
    assert!(e.to_string().contains("`c:PORT`"), "{e}");

    // Errors inside a fragment name the fragment's key path.
    let e = bad(
        "[[instance]]\nname = \"a\"\nfragment = \"f\"\n[fragment.f.elements]\nx = { kind = \"Q\" }\n",
    );
    assert_eq!(e.item(), "fragment.f.elements.x.kind");
    assert_eq!(e.line(), Some(5));
}

/// Causal problems are wrapped ModelErrors with the culprit's line.
#[test]
fn causal_problems_name_file_and_line() {
    let e = bad_file("derivative_causality.toml");
    let FormatErrorKind::Model(ModelError::DerivativeCausality { elements, .. }) = e.kind() else {
        panic!("{e}")
    };
    assert_eq!(elements, &["hub"]);
    assert_eq!(e.line(), Some(12));
    assert_eq!(e.item(), "elements.hub");
    assert!(e.to_string().contains("Hint"), "{e}");

    let e = bad_file("algebraic_loop.toml");
    let FormatErrorKind::Model(ModelError::AlgebraicLoop {
        resistors,
        nonlinear,
        ..
    }) = e.kind()
    else {
        panic!("{e}")
    };
    assert_eq!(nonlinear, &["r2"], "{e}");
    assert!(resistors.iter().any(|r| r == "r1"), "{e}");
    // Located at the law that makes the loop nonlinear: r2, line 17.
    assert_eq!(e.line(), Some(17));
    assert_eq!(e.item(), "elements.r2");

    // Two effort sources on a 0-junction: a conflict at the junction.
    let e = bad(
        "bonds = [[\"a\", \"n\"], [\"b\", \"n\"], [\"n\", \"r\"]]\n[elements]\na = { kind = \"Se\", value = 1 }\nb = { kind = \"Se\", value = 2 }\nn = { kind = \"0\" }\nr = { kind = \"R\", r = 1 }\n",
    );
    assert!(
        matches!(e.kind(), FormatErrorKind::Model(ModelError::CausalConflict { at, .. }) if at == "n"),
        "{e}"
    );
    assert_eq!(e.line(), Some(5));

    // A pin against a source.
    let e = bad(
        "bonds = [{ from = \"s\", to = \"j\", effort = \"to\" }, [\"j\", \"r\"]]\n[elements]\ns = { kind = \"Se\", value = 1 }\nj = { kind = \"1\" }\nr = { kind = \"R\", r = 1 }\n",
    );
    assert!(
        matches!(
            e.kind(),
            FormatErrorKind::Model(ModelError::CausalConflict { pinned: true, .. })
        ),
        "{e}"
    );

    // Quadratic-free Coulomb friction forced into conductance causality.
    let e = bad(
        "bonds = [[\"s\", \"j\"], [\"j\", \"fr\"]]\n[elements]\ns = { kind = \"Se\", value = 1 }\nj = { kind = \"0\" }\nfr = { kind = \"R\", law = \"coulomb\", force = 1, v0 = 0.1 }\n",
    );
    assert!(
        matches!(
            e.kind(),
            FormatErrorKind::Model(ModelError::UnsupportedResistorForm { .. })
        ),
        "{e}"
    );
    assert_eq!(e.line(), Some(5));
}

/// A file that does not exist.
#[test]
fn missing_file_is_an_io_error() {
    let e = Model::from_toml_file("/nonexistent/model.toml").unwrap_err();
    assert!(matches!(e.kind(), FormatErrorKind::Io { .. }), "{e}");
    assert!(
        e.to_string().starts_with("/nonexistent/model.toml: "),
        "{e}"
    );
}
