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
            "unknown field `sampels`",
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
