//! Causal problems produce typed errors that name the culprits.

use bondsim_engine::builtin::Quadratic;
use bondsim_engine::{BondGraph, End, ModelError, ResistorLaw, StorageLaw};

#[test]
fn two_inertias_on_one_junction_is_derivative_causality() {
    let mut g = BondGraph::new();
    let f = g.se("push", 1.0).unwrap();
    let j = g.one("axle").unwrap();
    let m1 = g
        .inertia("wheel", StorageLaw::Linear(1.0), "kg m/s")
        .unwrap();
    let m2 = g.inertia("hub", StorageLaw::Linear(0.5), "kg m/s").unwrap();
    g.bond(f, j).unwrap();
    g.bond(j, m1).unwrap();
    g.bond(j, m2).unwrap();
    let err = g.compile().unwrap_err();
    match &err {
        ModelError::DerivativeCausality {
            elements,
            path,
            hint,
        } => {
            assert_eq!(elements, &["hub"]);
            assert_eq!(path.first().map(String::as_str), Some("wheel"));
            assert!(path.iter().any(|p| p == "axle"), "{path:?}");
            assert_eq!(path.last().map(String::as_str), Some("hub"));
            assert!(hint.contains("merge"), "{hint}");
        }
        other => panic!("expected derivative causality, got {other}"),
    }
    let msg = err.to_string();
    assert!(msg.contains("`hub`") && msg.contains("wheel"), "{msg}");
}

#[test]
fn flow_source_on_inertia_is_derivative_causality() {
    let mut g = BondGraph::new();
    let v = g.sf("drive", 1.0).unwrap();
    let m = g
        .inertia("mass", StorageLaw::Linear(1.0), "kg m/s")
        .unwrap();
    g.bond(v, m).unwrap();
    let err = g.compile().unwrap_err();
    let ModelError::DerivativeCausality { elements, path, .. } = err else {
        panic!("expected derivative causality");
    };
    assert_eq!(elements, ["mass"]);
    assert_eq!(path[0], "drive");
}

#[test]
fn two_effort_sources_on_a_zero_junction_conflict() {
    let mut g = BondGraph::new();
    let a = g.se("battery_a", 12.0).unwrap();
    let b = g.se("battery_b", 9.0).unwrap();
    let j = g.zero("node").unwrap();
    let r = g.resistor("load", ResistorLaw::Linear(10.0)).unwrap();
    g.bond(a, j).unwrap();
    g.bond(b, j).unwrap();
    g.bond(j, r).unwrap();
    let err = g.compile().unwrap_err();
    let ModelError::CausalConflict {
        at, kind, elements, ..
    } = &err
    else {
        panic!("expected conflict, got {err}");
    };
    assert_eq!(at, "node");
    assert_eq!(*kind, "0");
    assert!(elements.contains(&"battery_a".to_string()), "{elements:?}");
    assert!(elements.contains(&"battery_b".to_string()), "{elements:?}");
}

/// A resistor network between two effort sources whose resistors are not
/// fixed by either: the classic algebraic loop. With a nonlinear resistor
/// in it the loop is not solved, and the diagnostic names the resistors,
/// the bonds and the nonlinear law (the linear version is solved: see
/// tests/algebraic_loops.rs).
#[test]
fn nonlinear_resistor_network_between_sources_is_an_algebraic_loop() {
    // Se -> 1 -> (R1) ; 1 -> 0 -> (R2), 0 -> 1b -> (R3), 1b -> Se2
    for nonlinear_at in ["r1", "r2", "r3"] {
        let mut g = BondGraph::new();
        let law = |name: &str| {
            if name == nonlinear_at {
                Quadratic::new(0.5).unwrap().into_law()
            } else {
                ResistorLaw::Linear(2.0)
            }
        };
        let s1 = g.se("source_a", 1.0).unwrap();
        let j1 = g.one("j1").unwrap();
        let r1 = g.resistor("r1", law("r1")).unwrap();
        let j0 = g.zero("j0").unwrap();
        let r2 = g.resistor("r2", law("r2")).unwrap();
        let j2 = g.one("j2").unwrap();
        let r3 = g.resistor("r3", law("r3")).unwrap();
        let s2 = g.se("source_b", 2.0).unwrap();
        g.bond(s1, j1).unwrap();
        g.bond(j1, r1).unwrap();
        g.bond(j1, j0).unwrap();
        g.bond(j0, r2).unwrap();
        g.bond(j0, j2).unwrap();
        g.bond(j2, r3).unwrap();
        g.bond(s2, j2).unwrap();
        let err = g.compile().unwrap_err();
        let ModelError::AlgebraicLoop {
            resistors,
            bonds,
            nonlinear,
        } = &err
        else {
            panic!("expected algebraic loop, got {err}");
        };
        assert!(!resistors.is_empty());
        for r in resistors {
            assert!(["r1", "r2", "r3"].contains(&r.as_str()), "{r}");
        }
        assert!(!bonds.is_empty());
        assert_eq!(nonlinear, &[nonlinear_at], "{err}");
        let text = err.to_string();
        assert!(text.contains("algebraic loop"), "{text}");
        assert!(
            text.contains(&format!("`{nonlinear_at}` nonlinear or modulated")),
            "{text}"
        );
    }
}

#[test]
fn conflicting_pin_is_reported_as_conflict() {
    let mut g = BondGraph::new();
    let s = g.se("source", 1.0).unwrap();
    let j = g.one("j").unwrap();
    let r = g.resistor("r", ResistorLaw::Linear(1.0)).unwrap();
    let b = g.bond(s, j).unwrap();
    g.bond(j, r).unwrap();
    // Pin: the junction imposes the effort on the source bond, against Se.
    g.pin_causality(b, End::To).unwrap();
    let err = g.compile().unwrap_err();
    let ModelError::CausalConflict {
        pinned, elements, ..
    } = &err
    else {
        panic!("expected conflict, got {err}");
    };
    assert!(*pinned);
    assert!(elements.contains(&"source".to_string()));
}

#[test]
fn consistent_pin_is_accepted() {
    let mut g = BondGraph::new();
    let s = g.se("source", 1.0).unwrap();
    let j = g.one("j").unwrap();
    let r = g.resistor("r", ResistorLaw::Linear(1.0)).unwrap();
    let m = g.inertia("m", StorageLaw::Linear(1.0), "kg m/s").unwrap();
    let b = g.bond(s, j).unwrap();
    g.bond(j, r).unwrap();
    g.bond(j, m).unwrap();
    g.pin_causality(b, End::From).unwrap();
    assert!(g.compile().is_ok());
}

#[test]
fn structural_errors_name_the_element() {
    let mut g = BondGraph::new();
    let tf = g.tf("lever", 2.0).unwrap();
    let j = g.one("j").unwrap();
    g.bond(j, tf.port(1)).unwrap();
    let err = g.compile().unwrap_err();
    assert!(
        matches!(err, ModelError::WrongPortCount { ref element, .. } if element == "lever"),
        "{err}"
    );

    let mut g = BondGraph::new();
    let c = g
        .compliance("spring", StorageLaw::Linear(1.0), "m")
        .unwrap();
    let j = g.zero("j").unwrap();
    g.bond(j, c).unwrap();
    assert!(g.bond(j, c).is_err(), "a one-port takes one bond");
    assert!(
        g.compliance("spring", StorageLaw::Linear(1.0), "m")
            .is_err()
    );
    assert!(
        g.compliance("bad", StorageLaw::Linear(f64::NAN), "m")
            .is_err()
    );
    assert!(
        g.inertia("neg", StorageLaw::Linear(-1.0), "kg m/s")
            .is_err()
    );
    assert!(g.tf("zero", 0.0).is_err());
    let t2 = g.tf("t2", 1.0).unwrap();
    assert!(g.bond(j, t2).is_err(), "a two-port bond must name its port");
    assert!(g.bond(j, t2.port(3)).is_err());
}

#[test]
fn unbound_signal_port_is_an_error() {
    let mut frag = BondGraph::new();
    let p = frag.signal_port("force_cmd", "N").unwrap();
    let s = frag.mse("actuator", p).unwrap();
    let j = frag.one("j").unwrap();
    let m = frag
        .inertia("m", StorageLaw::Linear(1.0), "kg m/s")
        .unwrap();
    frag.bond(s, j).unwrap();
    frag.bond(j, m).unwrap();
    let mut g = BondGraph::new();
    g.instantiate("unit", &frag, &[]).unwrap();
    let err = g.compile().unwrap_err();
    assert!(
        matches!(err, ModelError::UnboundSignalPort { ref name } if name == "unit.force_cmd"),
        "{err}"
    );
    // Bound, it compiles and the names carry the prefix.
    let mut g = BondGraph::new();
    let u = g.input("force", "N").unwrap();
    let inst = g.instantiate("unit", &frag, &[("force_cmd", u)]).unwrap();
    assert!(inst.node("m").is_ok());
    let model = g.compile().unwrap();
    assert_eq!(model.state_names(), ["unit.m.p"]);
    assert_eq!(model.inputs()[0].name, "force");
}

#[test]
fn signal_cycle_is_reported() {
    // An MSe whose effort is its own bond's effort (through a detector).
    let mut g = BondGraph::new();
    let j = g.one("j").unwrap();
    let m = g.inertia("m", StorageLaw::Linear(1.0), "kg m/s").unwrap();
    let r = g.resistor("r", ResistorLaw::Linear(1.0)).unwrap();
    g.bond(j, m).unwrap();
    let br = g.bond(j, r).unwrap();
    let eff = g.effort_of("r_effort", "N", br).unwrap();
    let port = g.signal_port("cmd", "N").unwrap();
    let src = g.mse("feedback", port).unwrap();
    let bs = g.bond(src, j).unwrap();
    let e_src = g.effort_of("src_effort", "N", bs).unwrap();
    let _ = eff;
    g.bind_signal(port, e_src).unwrap();
    let err = g.compile().unwrap_err();
    assert!(matches!(err, ModelError::SignalLoop { .. }), "{err}");
}
