use super::*;

fn err(text: &str) -> String {
    SweepSpec::parse_str(text, Path::new("sw.toml"))
        .unwrap_err()
        .to_string()
}

const HEAD: &str = "[sweep]\nscenario = \"s.toml\"\nsamples = 10\n";

#[test]
fn errors_name_file_line_and_key() {
    let cases = [
        (
            format!("{HEAD}[[sweep.axis]]\nkey = \"a.b\"\ndistribution = {{ kind = \"normal\", mean = 1.0, std = -2.0 }}\n"),
            "sw.toml:6: `sweep.axis[1].distribution.std`: expected a finite number > 0",
        ),
        (
            format!("{HEAD}[[sweep.axis]]\nkey = \"a.b\"\ndistribution = {{ kind = \"uniform\", low = 1.0, high = 0.5 }}\n"),
            "sw.toml:6: `sweep.axis[1].distribution.high`",
        ),
        (
            format!("{HEAD}[[sweep.axis]]\nkey = \"a.b\"\ndistribution = {{ kind = \"gamma\" }}\n"),
            "sw.toml:6: `sweep.axis[1].distribution.kind`: expected \"uniform\"",
        ),
        (
            format!("{HEAD}[[sweep.axis]]\nkey = \"a.b\"\ndistribution = {{ kind = \"seed\", low = 1.0 }}\n"),
            "sw.toml:6: `sweep.axis[1].distribution.low`: no such parameter",
        ),
        (
            format!("{HEAD}[[sweep.axis]]\nkey = \"a.b\"\ndistribution = {{ kind = \"normal\", mean = 1.0 }}\n"),
            "`sweep.axis[1].distribution.std`: a value (required",
        ),
        (
            format!("{HEAD}[[sweep.axis]]\nkey = \"a..b\"\nvalues = [1]\n"),
            "sw.toml:5: `sweep.axis[1].key`",
        ),
        (
            format!("{HEAD}[[sweep.axis]]\nkey = \"a.b\"\nvalues = [1]\nrange = {{ from = 1.0, to = 2.0, count = 2 }}\n"),
            "`sweep.axis[1]`: exactly one of",
        ),
        (
            format!("{HEAD}[[sweep.axis]]\nkey = \"a.b\"\nvalues = []\n"),
            "sw.toml:6: `sweep.axis[1].values`: expected at least one",
        ),
        (
            format!("{HEAD}[[sweep.axis]]\nkey = \"a.b\"\nvalues = [1.0, 1.0]\n"),
            "`sweep.axis[1].values[2]`: value 1.0 is listed twice",
        ),
        (
            format!("{HEAD}[[sweep.axis]]\nkey = \"a.b\"\nvalues = [1.0, nan]\n"),
            "`sweep.axis[1].values[2]`: expected a finite number",
        ),
        (
            format!("{HEAD}[[sweep.axis]]\nkey = \"a.b\"\nrange = {{ from = 0.0, to = 2.0, count = 3, scale = \"log\" }}\n"),
            "sw.toml:6: `sweep.axis[1].range.scale`: from > 0",
        ),
        (
            format!("{HEAD}[[sweep.axis]]\nkey = \"a.b\"\nvalues = [1]\n[[sweep.axis]]\nkey = \"a.b\"\nvalues = [2]\n"),
            "sw.toml:8: `sweep.axis[2].key`: `a.b` is already an axis (line 5)",
        ),
        (
            "[sweep]\nscenario = \"s.toml\"\n[[sweep.axis]]\nkey = \"a.b\"\ndistribution = { kind = \"uniform\", low = 0.0, high = 1.0 }\n".to_string(),
            "sw.toml:4: `sweep.axis[1]`: a distribution needs `samples`",
        ),
        (
            "[sweep]\nscenario = \"s.toml\"\nsamples = 0\n".to_string(),
            "sw.toml:3: `sweep.samples`: expected an integer in 1..=",
        ),
        (
            "[sweep]\nscenario = \"s.toml\"\ndesign = \"latin_hypercube\"\n".to_string(),
            "sw.toml:3: `sweep.design`: design = \"latin_hypercube\" needs `samples`",
        ),
        (
            "[sweep]\nscenario = \"s.toml\"\nseed = -1\n".to_string(),
            "sw.toml:3: `sweep.seed`: expected an integer >= 0",
        ),
        (
            "[sweep]\nscenario = \"s.toml\"\nmetrics = [\"a\", \"a\"]\n".to_string(),
            "sw.toml:3: `sweep.metrics[2]`: metric `a` is listed twice",
        ),
        (
            "[sweep]\nscenario = \"s.toml\"\nsampels = 3\n".to_string(),
            "sw.toml:3: `sweep.sampels`: unknown key `sampels`, expected one of `scenario`",
        ),
        (
            "[sweep]\nsamples = 3\n".to_string(),
            "sw.toml:1: `sweep.scenario`: a base scenario file (`scenario = \"...\"`) or a test procedure",
        ),
    ];
    for (text, want) in cases {
        let e = err(&text);
        assert!(e.contains(want), "want {want:?}\n got {e}\nfor\n{text}");
    }
}

/// A value of the wrong type: before, only the parser's "expected a
/// sequence" or "expected struct RawRange", without the key.
#[test]
fn wrong_types_name_the_key_and_what_it_takes() {
    let axis = "[[sweep.axis]]\nkey = \"initial.speed\"\n";
    let cases = [
        (
            format!("{HEAD}{axis}values = 3.0\n"),
            "sw.toml:6: `sweep.axis[1].values`: expected a list of values, e.g. `values = [10.0, 15.0, 20.0]` or `values = [\"steer\", \"brake\"]` (one value is a list of one: `values = [3.0]`), found `3.0` (a number)",
        ),
        (
            format!("{HEAD}{axis}range = \"a\"\n"),
            "sw.toml:6: `sweep.axis[1].range`: expected a table of `from`, `to` and `count`, e.g. `range = { from = 10.0, to = 25.0, count = 4 }`, found `\"a\"` (a string)",
        ),
        (
            format!("{HEAD}{axis}distribution = 5\n"),
            "sw.toml:6: `sweep.axis[1].distribution`: expected a table with `kind` and its parameters, e.g. `distribution = { kind = \"uniform\", low = 0.4, high = 1.0 }`, found `5` (an integer)",
        ),
        (
            format!(
                "{HEAD}[[sweep.axis]]\nkey = \"a.b\"\nvalues = [1]\n{axis}range = {{ from = 1.0, to = \"x\", count = 3 }}\n"
            ),
            "sw.toml:9: `sweep.axis[2].range.to`: expected a number, e.g. `to = 25.0`, found `\"x\"` (a string)",
        ),
        (
            format!("{HEAD}{axis}[sweep.axis.range]\nfrom = 1.0\nto = 2.0\ncount = 2.5\n"),
            "sw.toml:9: `sweep.axis[1].range.count`: expected an integer number of levels, e.g. `count = 4`, found `2.5` (a number)",
        ),
        (
            format!("{HEAD}{axis}distribution = {{ kind = 1 }}\n"),
            "sw.toml:6: `sweep.axis[1].distribution.kind`: expected \"uniform\", \"normal\"",
        ),
        (
            format!("{HEAD}[[sweep.axis]]\nkey = 3\nvalues = [1]\n"),
            "sw.toml:5: `sweep.axis[1].key`: expected a dotted scenario key as a string, e.g. `key = \"initial.speed\"`, found `3` (an integer)",
        ),
        (
            format!("{HEAD}{axis}range = {{ from = 1.0, count = 3 }}\n"),
            "sw.toml:6: `sweep.axis[1].range`: missing key `to`",
        ),
        (
            format!("{HEAD}{axis}valuse = [1.0]\n"),
            "sw.toml:6: `sweep.axis[1].valuse`: unknown key `valuse`, expected one of `key`, `values`, `range`, `distribution`",
        ),
        (
            "[sweep]\nscenario = \"s.toml\"\nsamples = \"10\"\n".to_string(),
            "sw.toml:3: `sweep.samples`: expected an integer number of runs, e.g. `samples = 100`, found `\"10\"` (a string)",
        ),
        (
            "[sweep]\nscenario = \"s.toml\"\nmetrics = \"final_speed\"\n".to_string(),
            "sw.toml:3: `sweep.metrics`: expected a list of metric names, e.g. `metrics = [\"yaw_ratio\", \"final_speed\"]`, found `\"final_speed\"` (a string)",
        ),
        (
            "[sweep]\nscenario = \"s.toml\"\nmetrics = [\"a\", 2]\n".to_string(),
            "sw.toml:3: `sweep.metrics[2]`: expected a metric name as a string, e.g. `\"final_speed\"`, found `2` (an integer)",
        ),
        (
            "[sweep]\nscenario = \"s.toml\"\naxis = 3\n".to_string(),
            "sw.toml:3: `sweep.axis`: expected axes as `[[sweep.axis]]` tables",
        ),
    ];
    for (text, want) in cases {
        let e = err(&text);
        assert!(e.starts_with(want), "want {want:?}\n got {e}\nfor\n{text}");
        assert!(!e.contains("Raw"), "{e}");
    }
    // A syntax error keeps the parser's message, with line and column.
    let e = err("[sweep]\nscenario = \n");
    assert!(e.starts_with("sw.toml: TOML parse error at line 2"), "{e}");
}

#[test]
fn factorial_counts_runs_and_hashes_the_file() {
    let text = "[sweep]\nscenario = \"/abs/s.toml\"\n[[sweep.axis]]\nkey = \"a.b\"\nvalues = [1, 2, 3]\n[[sweep.axis]]\nkey = \"a.c\"\nrange = { from = 1.0, to = 1000.0, count = 4, scale = \"log\" }\n[[sweep.axis]]\nkey = \"road.seed\"\ndistribution = { kind = \"seed\" }\n";
    let s = SweepSpec::parse_str(text, Path::new("d/sw.toml")).unwrap();
    assert_eq!(s.runs, 12);
    assert_eq!(s.design, Design::Factorial);
    assert_eq!(s.subject, Subject::Scenario("/abs/s.toml".into()));
    assert_eq!(s.hash.len(), 64);
    let AxisKind::Levels(l) = &s.axes[1].kind else {
        panic!()
    };
    assert_eq!(l[3], AxisValue::Float(1000.0));
    let other = SweepSpec::parse_str(&text.replace("3]", "4]"), Path::new("d/sw.toml")).unwrap();
    assert_ne!(other.hash, s.hash);
}

#[test]
fn a_procedure_takes_vehicle_keys_and_control_only() {
    let text = "[sweep]\nprocedure = \"iso4138\"\nvehicle = \"car.toml\"\ncontrol = \"steer\"\nmetrics = [\"pass\"]\n[[sweep.axis]]\nkey = \"vehicle.body.mass\"\nvalues = [1400.0, 1600.0]\n[[sweep.axis]]\nkey = \"control\"\nvalues = [\"none\", \"brake\"]\n";
    let s = SweepSpec::parse_str(text, Path::new("dir/sw.toml")).unwrap();
    assert_eq!(
        s.subject,
        Subject::Procedure(ProcedureSpec {
            name: "iso4138".into(),
            line: 2,
            vehicle: Some("dir/car.toml".into()),
            control: "steer".into(),
            control_line: 4,
        })
    );
    assert_eq!(s.runs, 4);
    let bad = text.replace("key = \"control\"", "key = \"road.seed\"");
    let e = err(&bad);
    assert!(
        e.starts_with("sw.toml:10: `sweep.axis[2].key`: a vehicle key"),
        "{e}"
    );
    let e = err("[sweep]\nprocedure = \"\"\n");
    assert!(
        e.contains("`sweep.procedure`: expected a test procedure's name"),
        "{e}"
    );
    let e = err("[sweep]\nscenario = \"s.toml\"\nvehicle = \"car.toml\"\n");
    assert!(
        e.starts_with("sw.toml:3: `sweep.vehicle`: only with `procedure`"),
        "{e}"
    );
}
