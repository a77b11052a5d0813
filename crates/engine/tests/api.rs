//! The Rust building API's guarantees (issue 7, part 5): handles know their
//! graph, `instantiate` is all-or-nothing, an unbound deferred auxiliary
//! state does not compile, evaluator slices of the wrong length are errors
//! on both the interpreted and the generated path, and the named law
//! constructors mean what they say.

#[path = "../benches/support/chain.rs"]
mod support;

#[path = "../benches/support/chain12_native.rs"]
#[rustfmt::skip]
#[allow(clippy::all, unused_parens, dead_code)] // `CODE` unused: this test attaches with `with_native`
mod native;

use bondsim_engine::{BondGraph, BuildError, ModelError, ResistorLaw, StorageLaw};

#[test]
fn a_handle_from_another_graph_is_an_error() {
    let mut a = BondGraph::new();
    let mut b = BondGraph::new();
    let a_mass = a.inertia("m", StorageLaw::inertance(1.0), "").unwrap();
    let a_src = a.se("F", 1.0).unwrap();
    let b_src = b.se("F", 1.0).unwrap();
    let _b_mass = b.inertia("m", StorageLaw::inertance(1.0), "").unwrap();
    // Same indices, different graphs: refused, nothing bonded.
    let err = b.bond(b_src, a_mass).unwrap_err();
    assert!(matches!(err, BuildError::ForeignHandle { .. }), "{err}");
    assert!(err.to_string().contains("another graph"));
    assert_eq!(b.bond_count(), 0);
    let sig = a.input("u", "N").unwrap();
    assert!(matches!(
        b.mse("push", sig),
        Err(BuildError::ForeignHandle { .. })
    ));
    let bond = a.bond(a_src, a_mass).unwrap();
    assert!(matches!(
        b.effort_detector("e", "N", bond),
        Err(BuildError::ForeignHandle { .. })
    ));
    // Handles found by name or by iterating are the graph's own.
    let found = b.node_by_name("m").unwrap();
    b.bond(b_src, found).unwrap();
    let (first, _) = b.elements().next().unwrap();
    assert!(matches!(
        a.state_of("x", "", first),
        Err(BuildError::ForeignHandle { .. })
    ));
    // A clone accepts the original's handles.
    let mut c = a.clone();
    c.effort_detector("e", "N", bond).unwrap();
}

#[test]
fn instantiate_is_all_or_nothing() {
    let mut frag = BondGraph::new();
    let j = frag.one("j").unwrap();
    let m = frag.inertia("m", StorageLaw::inertance(1.0), "").unwrap();
    frag.bond(j, m).unwrap();
    frag.expose("p", j).unwrap();
    let mut g = BondGraph::new();
    // A parent element that clashes with the fragment's last element.
    g.one("inst.m").unwrap();
    let before = (g.element_count(), g.bond_count(), g.signals().count());
    let err = g.instantiate("inst", &frag, &[]).unwrap_err();
    assert!(matches!(err, BuildError::DuplicateElement { ref name } if name == "inst.m"));
    assert_eq!(
        (g.element_count(), g.bond_count(), g.signals().count()),
        before,
        "a failed instantiate left part of the fragment behind"
    );
    assert!(g.node_by_name("inst.j").is_none());
    // Under another name it works, and the instance's handles are usable.
    let inst = g.instantiate("ok", &frag, &[]).unwrap();
    let src = g.se("F", 1.0).unwrap();
    g.bond(src, inst.port("p").unwrap()).unwrap();
}

#[test]
fn an_unbound_deferred_aux_state_does_not_compile() {
    let mut g = BondGraph::new();
    let f = g.se("F", 1.0).unwrap();
    let m = g.inertia("m", StorageLaw::inertance(2.0), "").unwrap();
    g.bond(f, m).unwrap();
    let heading = g.aux_state_deferred("heading", "rad").unwrap();
    let err = g.compile().unwrap_err();
    assert!(
        matches!(err, ModelError::UnboundAux { ref name } if name == "heading"),
        "{err}"
    );
    // Bound, it compiles and integrates what it was given.
    let rate = g.constant("rate", "rad/s", 0.5).unwrap();
    g.set_aux_derivative(heading, rate).unwrap();
    let model = g.compile().unwrap();
    let mut ev = model.evaluator();
    let mut dx = [0.0; 2];
    ev.derivatives(0.0, &[0.0, 0.0], &[], &mut dx);
    assert_eq!(dx, [1.0, 0.5]);
    // Inside a fragment too: the pending state travels with the instance.
    let mut frag = BondGraph::new();
    frag.aux_state_deferred("angle", "rad").unwrap();
    let mut g = BondGraph::new();
    let f = g.se("F", 1.0).unwrap();
    let m = g.inertia("m", StorageLaw::inertance(2.0), "").unwrap();
    g.bond(f, m).unwrap();
    g.instantiate("wheel", &frag, &[]).unwrap();
    assert!(matches!(
        g.compile(),
        Err(ModelError::UnboundAux { ref name }) if name == "wheel.angle"
    ));
}

#[test]
fn wrong_slice_lengths_are_errors_on_both_paths() {
    let model = support::chain(12, true).compile().unwrap();
    let (native_model, attached) = model.clone().with_native(
        native::FINGERPRINT,
        native::derivatives,
        native::OUTPUTS_FINGERPRINT,
        native::outputs,
    );
    assert!(attached);
    let n = model.state_count();
    let ny = model.outputs().len();
    for m in [&model, &native_model] {
        let mut ev = m.evaluator();
        let x = vec![0.1; n];
        let mut dx = vec![0.0; n];
        let mut y = vec![0.0; ny];
        ev.try_derivatives(0.0, &x, &[1.0], &mut dx).unwrap();
        for (x_len, u_len, dx_len, what) in [
            (n - 1, 1, n, "x (states)"),
            (n + 1, 1, n, "x (states)"),
            (n, 0, n, "u (inputs)"),
            (n, 2, n, "u (inputs)"),
            (n, 1, n - 1, "dx (derivatives)"),
            (n, 1, n + 3, "dx (derivatives)"),
        ] {
            let mut out = vec![7.0; dx_len];
            let err = ev
                .try_derivatives(0.0, &vec![0.1; x_len], &vec![1.0; u_len], &mut out)
                .unwrap_err();
            assert!(
                matches!(err, ModelError::SliceLength { what: w, .. } if w == what),
                "{err}"
            );
            assert!(out.iter().all(|v| *v == 7.0), "output touched on error");
        }
        ev.try_outputs(0.0, &x, &[1.0], &mut y).unwrap();
        let mut short = vec![0.0; ny + 1];
        assert!(matches!(
            ev.try_outputs(0.0, &x, &[1.0], &mut short),
            Err(ModelError::SliceLength {
                what: "y (outputs)",
                ..
            })
        ));
        // The infallible form panics with the same message.
        let mut ev2 = m.evaluator();
        let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let mut d = vec![0.0; n];
            ev2.derivatives(0.0, &vec![0.0; n - 1], &[1.0], &mut d);
        }));
        let msg = caught.unwrap_err();
        let msg = msg.downcast_ref::<String>().cloned().unwrap_or_default();
        assert!(
            msg.contains("x (states) has 23 entries, expected 24"),
            "{msg}"
        );
    }
}

#[test]
fn named_law_constructors_match_the_reciprocals() {
    // A mass m = 2 kg on a spring of compliance 1/400 m/N with a damper of
    // conductance 1/3: the same equations as Linear(1/2), Linear(400),
    // Linear(3).
    let build = |named: bool| {
        let mut g = BondGraph::new();
        let f = g.se("F", 10.0).unwrap();
        let j = g.one("v").unwrap();
        let (mass, spring, damper) = if named {
            (
                StorageLaw::inertance(2.0),
                StorageLaw::compliance(1.0 / 400.0),
                ResistorLaw::conductance(1.0 / 3.0),
            )
        } else {
            (
                StorageLaw::Linear(0.5),
                StorageLaw::Linear(400.0),
                ResistorLaw::Linear(3.0),
            )
        };
        let m = g.inertia("m", mass, "").unwrap();
        let k = g.compliance("k", spring, "").unwrap();
        let b = g.resistor("b", damper).unwrap();
        g.bond(f, j).unwrap();
        for e in [m, k, b] {
            g.bond(j, e).unwrap();
        }
        g.compile().unwrap()
    };
    let (a, b) = (build(true), build(false));
    let (mut ea, mut eb) = (a.evaluator(), b.evaluator());
    let x = [0.7, -0.01];
    let (mut da, mut db) = ([0.0; 2], [0.0; 2]);
    ea.derivatives(0.0, &x, &[], &mut da);
    eb.derivatives(0.0, &x, &[], &mut db);
    // p' = F - k q - b p/m, q' = p/m.
    let expect = [10.0 - 400.0 * -0.01 - 3.0 * 0.35, 0.35];
    for i in 0..2 {
        assert!((da[i] - expect[i]).abs() < 1e-12, "{da:?}");
        assert!((da[i] - db[i]).abs() < 1e-12);
    }
    // A non-positive mass is refused when the element is added.
    let mut g = BondGraph::new();
    assert!(g.inertia("m", StorageLaw::inertance(0.0), "").is_err());
    assert!(g.inertia("m", StorageLaw::inertance(-1.0), "").is_err());
}
