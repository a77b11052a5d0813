//! Tests of loading, validation and derived quantities.

use super::rules::Rule;
use super::*;

const DEFAULT_TOML: &str = include_str!("../../../../vehicle/default.toml");

fn default_toml_path() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../vehicle/default.toml")
}

fn parse(text: &str) -> Result<VehicleParams, ParamsError> {
    VehicleParams::from_toml_str(text, "test.toml")
}

fn rel_eq(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs())
}

#[test]
fn default_file_equals_default_params() {
    let from_file = VehicleParams::from_file(default_toml_path()).unwrap();
    assert_eq!(from_file, VehicleParams::default());
    assert_eq!(parse(DEFAULT_TOML).unwrap(), VehicleParams::default());
}

#[test]
fn default_file_lists_every_key() {
    let doc = DeTable::parse(DEFAULT_TOML).unwrap();
    let table = doc.get_ref();
    for field in VehicleParams::default().fields() {
        assert!(
            source::span_of_key(table, field.key).is_some(),
            "default.toml lacks `{}`",
            field.key
        );
    }
    assert!(source::span_of_key(table, "tyre.model").is_some());
    assert!(source::span_of_key(table, "body.attitude_coupling").is_some());
}

#[test]
fn default_file_comments_every_key() {
    let lines: Vec<&str> = DEFAULT_TOML.lines().collect();
    for (i, line) in lines.iter().enumerate() {
        let trimmed = line.trim();
        if trimmed.is_empty() || trimmed.starts_with('#') || trimmed.starts_with('[') {
            continue;
        }
        assert!(
            i > 0 && lines[i - 1].trim_start().starts_with('#'),
            "default.toml line {} has no comment: {trimmed}",
            i + 1
        );
    }
}

#[test]
fn defaults_are_valid() {
    VehicleParams::default().validate().unwrap();
}

#[test]
fn serialised_params_read_back_unchanged() {
    let mut params = VehicleParams::default();
    params.tyre.model = TyreModelKind::Dugoff;
    params.body.mass = 1234.5;
    let text = params.to_toml_string().unwrap();
    assert_eq!(parse(&text).unwrap(), params);
}

#[test]
fn empty_file_gives_defaults() {
    assert_eq!(parse("").unwrap(), VehicleParams::default());
}

#[test]
fn partial_file_overrides_only_its_keys() {
    let text =
        "[body]\nmass = 1600\n[tyre]\nmodel = \"pacejka\"\n[tyre.pacejka]\nlat_shape = 1.4\n";
    let params = parse(text).unwrap();
    let mut expected = VehicleParams::default();
    expected.body.mass = 1600.0;
    expected.tyre.model = TyreModelKind::Pacejka;
    expected.tyre.pacejka.lat_shape = 1.4;
    assert_eq!(params, expected);
}

#[test]
fn dotted_and_inline_keys_are_accepted() {
    let params =
        parse("brake.pad_friction = 0.3\ntyre = { dugoff = { friction_reduction = 0.01 } }\n")
            .unwrap();
    assert_eq!(params.brake.pad_friction, 0.3);
    assert_eq!(params.tyre.dugoff.friction_reduction, 0.01);
}

#[test]
fn model_names_parse() {
    for kind in [
        TyreModelKind::Linear,
        TyreModelKind::LinearUncapped,
        TyreModelKind::Pacejka,
        TyreModelKind::Dugoff,
    ] {
        let text = format!("[tyre]\nmodel = \"{}\"\n", kind.name());
        assert_eq!(parse(&text).unwrap().tyre.model, kind);
    }
}

#[test]
fn unknown_top_level_key_is_named() {
    let err = parse("\nbogus = 1\n").unwrap_err();
    assert_eq!(err.key(), Some("bogus"));
    assert_eq!(err.line, Some(2));
    assert!(matches!(err.kind, ParamsErrorKind::UnknownKey(_)), "{err}");
}

#[test]
fn unknown_section_is_named() {
    let err = parse("[body]\nmass = 1500\n[chassis]\nmass = 1\n").unwrap_err();
    assert_eq!(err.key(), Some("chassis"));
    assert_eq!(err.line, Some(3));
    assert!(matches!(err.kind, ParamsErrorKind::UnknownKey(_)), "{err}");
}

#[test]
fn unknown_nested_key_is_named() {
    let err = parse("[brake]\npad_radius = 0.08\npad_radiu = 0.07\n").unwrap_err();
    assert_eq!(err.key(), Some("brake.pad_radiu"));
    assert_eq!(err.line, Some(3));
    match &err.kind {
        ParamsErrorKind::UnknownKey(message) => assert!(message.contains("pad_radius")),
        other => panic!("unexpected kind {other:?}"),
    }
}

#[test]
fn unknown_key_in_sub_table_is_named() {
    let err = parse("[tyre.pacejka]\nlat_shape = 1.3\nlat_b = 7\n").unwrap_err();
    assert_eq!(err.key(), Some("tyre.pacejka.lat_b"));
    assert_eq!(err.line, Some(3));
    assert!(matches!(err.kind, ParamsErrorKind::UnknownKey(_)));
}

/// A misspelt key gets the closest accepted key of its section (issue 11:
/// before, only the list of every key).
#[test]
fn a_misspelt_key_gets_a_suggestion() {
    for (text, key, hint) in [
        (
            "[body]\nmasss = 1500\n",
            "body.masss",
            "did you mean `mass`?",
        ),
        (
            "[brakes]\npad_radius = 0.1\n",
            "brakes",
            "did you mean `brake`?",
        ),
        (
            "[tyre.pacejka]\nLat_Shape = 1.3\n",
            "tyre.pacejka.Lat_Shape",
            "did you mean `lat_shape`?",
        ),
        (
            "[suspension]\nstifness = 1\n",
            "suspension.stifness",
            "did you mean `stiffness`?",
        ),
    ] {
        let err = parse(text).unwrap_err();
        assert_eq!(err.key(), Some(key), "{err}");
        let msg = err.to_string();
        assert!(msg.ends_with(&format!("{hint})")), "{msg}");
    }
    // Nothing close: the list only.
    let msg = parse("[body]\nwheelbase = 2\n").unwrap_err().to_string();
    assert!(!msg.contains("did you mean"), "{msg}");
}

#[test]
fn non_finite_values_are_rejected() {
    for value in ["nan", "+nan", "-nan", "inf", "+inf", "-inf"] {
        let text = format!("[suspension]\nstiffness = 14900\ndamping = {value}\n");
        let err = parse(&text).unwrap_err();
        assert_eq!(err.key(), Some("suspension.damping"), "{value}");
        assert_eq!(err.line, Some(3));
        match &err.kind {
            ParamsErrorKind::OutOfRange { expected, .. } => {
                assert_eq!(expected, "must be a finite number >= 0, in N s/m")
            }
            other => panic!("unexpected kind {other:?}"),
        }
    }
}

#[test]
fn negative_mass_is_rejected() {
    let err = parse("[body]\nmass = -1513\n").unwrap_err();
    assert_eq!(err.key(), Some("body.mass"));
    assert_eq!(err.line, Some(2));
    let text = err.to_string();
    assert_eq!(
        text,
        "test.toml:2: `body.mass`: value -1513 is invalid: must be a finite number > 0, in kg"
    );
}

#[test]
fn zero_radius_is_rejected() {
    let err = parse("[wheel]\nradius = 0.0\n").unwrap_err();
    assert_eq!(err.key(), Some("wheel.radius"));
    assert!(
        err.to_string()
            .contains("must be a finite number > 0, in m")
    );
}

#[test]
fn wrong_type_is_named_with_expectation() {
    let err = parse("[brake]\n\npad_radius = \"big\"\n").unwrap_err();
    assert_eq!(err.key(), Some("brake.pad_radius"));
    assert_eq!(err.line, Some(3));
    match &err.kind {
        ParamsErrorKind::WrongType { message, expected } => {
            assert!(message.contains("string"), "{message}");
            assert_eq!(expected, "must be a finite number > 0, in m");
        }
        other => panic!("unexpected kind {other:?}"),
    }
    let err = parse("[body]\nmass = [1, 2]\n").unwrap_err();
    assert_eq!(err.key(), Some("body.mass"));
    let err = parse("[tyre]\npacejka = 3\n").unwrap_err();
    assert_eq!(err.key(), Some("tyre.pacejka"));
    assert!(matches!(err.kind, ParamsErrorKind::WrongType { .. }));
    let err = parse("body = 3\n").unwrap_err();
    assert_eq!(err.key(), Some("body"));
}

#[test]
fn unknown_tyre_model_is_named() {
    let err = parse("[tyre]\nmodel = \"brush\"\n").unwrap_err();
    assert_eq!(err.key(), Some("tyre.model"));
    assert_eq!(err.line, Some(2));
    match &err.kind {
        ParamsErrorKind::WrongType { message, expected } => {
            assert!(message.contains("brush"), "{message}");
            assert!(expected.contains("\"dugoff\""), "{expected}");
        }
        other => panic!("unexpected kind {other:?}"),
    }
    let err = parse("[tyre]\nmodel = 3\n").unwrap_err();
    assert_eq!(err.key(), Some("tyre.model"));
}

#[test]
fn attitude_coupling_takes_its_two_names_and_names_an_unknown_one() {
    assert_eq!(
        VehicleParams::default().body.attitude_coupling,
        AttitudeCoupling::Consistent
    );
    for kind in [AttitudeCoupling::Consistent, AttitudeCoupling::Paper] {
        let text = format!("[body]\nattitude_coupling = \"{}\"\n", kind.name());
        assert_eq!(parse(&text).unwrap().body.attitude_coupling, kind);
    }
    let err = parse("[body]\nmass = 1500\nattitude_coupling = \"exact\"\n").unwrap_err();
    assert_eq!(err.key(), Some("body.attitude_coupling"));
    assert_eq!(err.line, Some(3));
    match &err.kind {
        ParamsErrorKind::WrongType { message, expected } => {
            assert!(message.contains("exact"), "{message}");
            assert!(expected.contains("\"consistent\""), "{expected}");
            assert!(expected.contains("\"paper\""), "{expected}");
        }
        other => panic!("unexpected kind {other:?}"),
    }
    let err = parse("[body]\nattitude_coupling = true\n").unwrap_err();
    assert_eq!(err.key(), Some("body.attitude_coupling"));
}

#[test]
fn relaxation_switch_takes_a_boolean() {
    let p = parse("[tyre]\nrelaxation = true\nrelaxation_length_lat = 0.4\n").unwrap();
    assert!(p.tyre.relaxation);
    assert_eq!(p.tyre.relaxation_length_lat, 0.4);
    let err = parse("[tyre]\nrelaxation = 1\n").unwrap_err();
    assert_eq!(err.key(), Some("tyre.relaxation"));
    assert_eq!(err.line, Some(2));
    assert!(err.to_string().contains("true or false"), "{err}");
    let err = parse("[tyre]\nrelaxation_length_long = 0\n").unwrap_err();
    assert_eq!(err.key(), Some("tyre.relaxation_length_long"));
}

#[test]
fn missing_file_is_named() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("no/such/vehicle.toml");
    let err = VehicleParams::from_file(&path).unwrap_err();
    assert!(matches!(err.kind, ParamsErrorKind::Io(_)));
    assert_eq!(err.origin, path.display().to_string());
    assert!(err.to_string().contains("vehicle.toml"));
    assert_eq!(err.key(), None);
}

#[test]
fn syntax_error_gives_the_line() {
    let err = parse("[body]\nmass = 1500\nmass = 1600\n").unwrap_err();
    assert!(matches!(err.kind, ParamsErrorKind::Syntax(_)), "{err}");
    assert_eq!(err.line, Some(3));
    let err = parse("[body\n").unwrap_err();
    assert!(matches!(err.kind, ParamsErrorKind::Syntax(_)));
    assert!(err.to_string().starts_with("test.toml:1"), "{err}");
}

/// Values that break `rule`, each with a short label.
fn invalid_values(rule: Rule) -> Vec<f64> {
    let mut values = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    match rule {
        Rule::Positive => values.extend([0.0, -1.0]),
        Rule::NonNegative => values.extend([-1e-9, -1.0]),
        Rule::AtMost(hi) => values.push(hi + 0.5),
        Rule::Interval {
            lo,
            lo_open,
            hi,
            hi_open,
        } => {
            values.push(if lo_open { lo } else { lo - 1e-3 });
            values.push(if hi_open { hi } else { hi + 1e-3 });
        }
    }
    values
}

fn toml_number(value: f64) -> String {
    if value.is_nan() {
        "nan".to_string()
    } else if value.is_infinite() {
        if value > 0.0 { "inf" } else { "-inf" }.to_string()
    } else {
        format!("{value:?}")
    }
}

#[test]
fn every_rule_rejects_its_invalid_values_and_names_the_key() {
    let fields = VehicleParams::default().fields();
    assert_eq!(fields.len(), 43);
    for field in fields {
        let (section, name) = field.key.rsplit_once('.').unwrap();
        for value in invalid_values(field.rule) {
            let text = format!("# header\n[{section}]\n{name} = {}\n", toml_number(value));
            let err = parse(&text).unwrap_err();
            assert_eq!(err.key(), Some(field.key), "{text}");
            assert_eq!(err.line, Some(3), "{text}");
            assert_eq!(err.origin, "test.toml");
            match &err.kind {
                ParamsErrorKind::OutOfRange { expected, .. } => {
                    assert_eq!(expected, &field.expected());
                    assert!(err.to_string().contains(field.unit) || field.unit == "1");
                }
                other => panic!("{text}: unexpected kind {other:?}"),
            }
        }
    }
}

#[test]
fn boundary_values_where_zero_is_meaningful_are_accepted() {
    let text = "[suspension]\ndamping = 0\n[steering]\ncaster_trail = 0\nhold_stiffness = 0\nhold_damping = 0\n[brake]\npad_friction = 0\n[tyre]\nroad_friction = 0.01\n[tyre.pacejka]\nlat_shape = 2\nlat_curvature = 1\n";
    let params = parse(text).unwrap();
    assert_eq!(params.suspension.damping, 0.0);
    assert_eq!(params.brake_torque_per_amp(), 0.0);
}

#[test]
fn cg_above_track_is_rejected() {
    let err = parse("[body]\ncg_height = 2.0\n").unwrap_err();
    assert_eq!(err.key(), Some("body.cg_height"));
    assert_eq!(err.line, Some(2));
    // The limit comes from the track: a wider car may have a higher cg.
    parse("[body]\ncg_height = 2.0\ntrack = 2.5\n").unwrap();
    // A narrower track alone makes the default cg height invalid, which is
    // reported at cg_height even though the file does not set it.
    let err = parse("[body]\ntrack = 0.5\n").unwrap_err();
    assert_eq!(err.key(), Some("body.cg_height"));
    assert_eq!(err.line, None);
}

#[test]
fn in_memory_validation_names_the_key() {
    let mut params = VehicleParams::default();
    params.steering.motor_inertia = -4.0;
    let err = params.validate().unwrap_err();
    assert_eq!(err.key(), Some("steering.motor_inertia"));
    assert_eq!(err.origin, ParamsError::IN_MEMORY);
    assert_eq!(err.line, None);
}

#[test]
fn derived_quantities_match_table_1() {
    let p = VehicleParams::default();
    assert!(rel_eq(p.wheelbase(), 2.85, 1e-12));
    let m = 1513.0;
    let g = 9.81;
    let front_corner = m * g * 1.68 / (2.0 * 2.85);
    let rear_corner = m * g * 1.17 / (2.0 * 2.85);
    assert!(rel_eq(p.static_corner_load_front(), front_corner, 1e-12));
    assert!(rel_eq(p.static_corner_load_rear(), rear_corner, 1e-12));
    assert!(rel_eq(
        p.nominal_load_front(),
        front_corner + 38.42 * g,
        1e-12
    ));
    assert!(rel_eq(
        p.nominal_load_rear(),
        rear_corner + 38.42 * g,
        1e-12
    ));
    assert!(rel_eq(p.nominal_load_front(), 4751.5, 1e-4));
    assert!(rel_eq(p.nominal_load_rear(), 3423.5, 1e-4));
    // The four static tyre loads carry the whole car.
    let total = 2.0 * (p.nominal_load_front() + p.nominal_load_rear());
    assert!(rel_eq(total, (m + 4.0 * 38.42) * g, 1e-12));
    assert_eq!(p.cornering_stiffness_per_wheel(), 30_877.0);
    assert!(rel_eq(
        p.static_spring_compression_front(),
        front_corner / 14_900.0,
        1e-12
    ));
    assert!(rel_eq(
        p.static_spring_compression_rear(),
        rear_corner / 14_900.0,
        1e-12
    ));
    assert!(rel_eq(
        p.static_tyre_compression_front(),
        p.nominal_load_front() / 150_000.0,
        1e-12
    ));
    assert!(rel_eq(
        p.static_tyre_compression_rear(),
        p.nominal_load_rear() / 150_000.0,
        1e-12
    ));
    assert!(rel_eq(
        p.brake_torque_per_amp(),
        2.0 * 0.4 * 0.076 * 0.6076 / 0.00032,
        1e-12
    ));
    assert!(rel_eq(p.brake_torque_per_amp(), 115.444, 1e-5));
    assert!(rel_eq(p.steer_motor_ratio(), 1.0 / 86.0, 1e-12));
    assert_eq!(p.steering.gear_ratio, 0.0546448087431694);
}

#[test]
fn hold_damping_default_gives_damping_ratio_near_0_7() {
    let s = VehicleParams::default().steering;
    let zeta = s.hold_damping / (2.0 * (s.hold_stiffness * s.motor_inertia).sqrt());
    assert!((zeta - 0.7).abs() < 0.01, "zeta = {zeta}");
}
