//! Graphviz output: node labels, the power half-arrow and the causal stroke.

use bondsim_engine::{BondGraph, ResistorLaw, StorageLaw};

/// Se -> 1 -> I, 1 -> R, and an MSf on a 0-junction with a C: checks the
/// half-arrow direction (arrowhead at the `to` end, `lvee`) and the stroke
/// end (`tee` at the end that receives the effort).
#[test]
fn dot_marks_half_arrow_and_causal_stroke() {
    let mut g = BondGraph::new();
    let u = g.input("flow_cmd", "m/s").unwrap();
    let s = g.se("push", 2.0).unwrap(); // n0
    let j = g.one("v").unwrap(); // n1
    let m = g
        .inertia("mass", StorageLaw::Linear(0.5), "kg m/s")
        .unwrap(); // n2
    let r = g.resistor("damper", ResistorLaw::Linear(1.0)).unwrap(); // n3
    let src = g.msf("pump", u).unwrap(); // n4
    let z = g.zero("node").unwrap(); // n5
    let c = g
        .compliance("tank", StorageLaw::Linear(3.0), "m^3")
        .unwrap(); // n6
    let b_push = g.bond(s, j).unwrap();
    g.bond(j, m).unwrap();
    g.bond(r, j).unwrap(); // drawn into the junction on purpose
    g.bond(src, z).unwrap();
    g.bond(z, c).unwrap();
    let speed = g.flow_detector("speed", "m/s", b_push).unwrap();
    let _ = speed;
    let model = g.compile().unwrap();
    let dot = model.to_dot();

    // Labels KIND:name.
    for label in [
        "Se:push", "1:v", "I:mass", "R:damper", "MSf:pump", "0:node", "C:tank",
    ] {
        assert!(
            dot.contains(&format!("label=\"{label}\"")),
            "{label}\n{dot}"
        );
    }
    let edge = |from: usize, to: usize| -> String {
        dot.lines()
            .find(|l| l.trim_start().starts_with(&format!("n{from} -> n{to} ")))
            .unwrap_or_else(|| panic!("no edge n{from} -> n{to} in\n{dot}"))
            .to_string()
    };
    // Se -> 1: the source imposes the effort, so the junction (the `to`
    // end) receives it: stroke at the head, with the half-arrow.
    let e = edge(0, 1);
    assert!(
        e.contains("arrowhead=\"teelvee\"") && e.contains("arrowtail=\"none\""),
        "{e}"
    );
    assert!(e.contains("effort: push -> v"), "{e}");
    // 1 -> I: the junction imposes the effort on the inertia (integral
    // causality): stroke at the inertia, the head.
    let e = edge(1, 2);
    assert!(e.contains("arrowhead=\"teelvee\""), "{e}");
    // R -> 1, drawn from the resistor: the junction imposes the flow on R,
    // so R imposes the effort on the junction: the junction receives it and
    // the stroke is at the head (`to` = the junction).
    let e = edge(3, 1);
    assert!(e.contains("arrowhead=\"teelvee\""), "{e}");
    assert!(e.contains("effort: damper -> v"), "{e}");
    // MSf -> 0: the flow source imposes flow, the junction the effort: the
    // source receives it, so the stroke is at the tail (`from`).
    let e = edge(4, 5);
    assert!(
        e.contains("arrowhead=\"lvee\"") && e.contains("arrowtail=\"tee\""),
        "{e}"
    );
    // 0 -> C: the capacitor imposes the effort; the junction receives it:
    // stroke at the tail.
    let e = edge(5, 6);
    assert!(e.contains("arrowtail=\"tee\""), "{e}");
    // Every bond is drawn with both ends active.
    assert_eq!(dot.matches("dir=both").count(), 5);
    // Signals: the input modulating the pump and the detector are dashed.
    assert!(dot.contains("label=\"input:flow_cmd\""), "{dot}");
    assert!(dot.contains("label=\"Df:speed\""), "{dot}");
    let dashed: Vec<&str> = dot.lines().filter(|l| l.contains("style=dashed")).collect();
    assert_eq!(dashed.len(), 2, "{dashed:?}");
    assert!(
        dashed
            .iter()
            .any(|l| l.trim_start().starts_with("s0 -> n4")),
        "{dashed:?}"
    );
    // Without causality, no strokes at all.
    let plain = model.graph().to_dot(None);
    assert!(!plain.contains("tee"), "{plain}");
    assert!(plain.contains("arrowhead=\"lvee\""));
}

/// A quarter-car-like chain of two instances of one fragment (a mass on a
/// spring), nested one level further in a third instance, driven from the
/// top level.
fn two_stage_model() -> bondsim_engine::Model {
    let mut stage = BondGraph::new();
    let v = stage.one("v").unwrap();
    let m = stage
        .inertia("mass", StorageLaw::Linear(1.0), "kg m/s")
        .unwrap();
    let f = stage.zero("f").unwrap();
    let k = stage
        .compliance("spring", StorageLaw::Linear(10.0), "m")
        .unwrap();
    let vm = stage.bond(v, m).unwrap();
    stage.bond(v, f).unwrap();
    stage.bond(f, k).unwrap();
    stage.expose("top", v).unwrap();
    stage.expose("bottom", f).unwrap();
    stage.flow_detector("speed", "m/s", vm).unwrap();
    // A holder with two stages in series.
    let mut holder = BondGraph::new();
    let a = holder.instantiate("upper", &stage, &[]).unwrap();
    let b = holder.instantiate("lower", &stage, &[]).unwrap();
    let link = holder.one("link").unwrap();
    holder.bond(a.port("bottom").unwrap(), link).unwrap();
    holder.bond(link, b.port("top").unwrap()).unwrap();
    let r = holder.resistor("damper", ResistorLaw::Linear(2.0)).unwrap();
    holder.bond(link, r).unwrap();
    holder.expose("drive", a.port("top").unwrap()).unwrap();
    holder.expose("ground", b.port("bottom").unwrap()).unwrap();
    let mut g = BondGraph::new();
    let push = g.se("push", 1.0).unwrap();
    let h = g.instantiate("rig", &holder, &[]).unwrap();
    g.bond(push, h.port("drive").unwrap()).unwrap();
    let wall = g.sf("wall", 0.0).unwrap();
    g.bond(h.port("ground").unwrap(), wall).unwrap();
    g.compile().unwrap()
}

#[test]
fn full_depth_draws_instances_as_nested_clusters() {
    let model = two_stage_model();
    let dot = model.to_dot();
    // rig, rig.upper, rig.lower.
    assert_eq!(dot.matches("subgraph cluster_").count(), 3, "{dot}");
    for label in ["label=\"rig\"", "label=\"upper\"", "label=\"lower\""] {
        assert!(dot.contains(label), "{label}\n{dot}");
    }
    // Every element and every bond is still drawn.
    let g = model.graph();
    for (_, el) in g.elements() {
        assert!(dot.contains(&format!(":{}\"", el.name)), "{}", el.name);
    }
    assert_eq!(dot.matches("dir=both").count(), g.bond_count());
    // The nested clusters are nested: `upper` opens inside `rig`.
    let rig = dot.find("label=\"rig\"").unwrap();
    let upper = dot.find("label=\"upper\"").unwrap();
    assert!(upper > rig);
}

#[test]
fn depth_folds_instances_into_boxes_with_their_ports() {
    let model = two_stage_model();
    let g = model.graph();
    let group = |name: &str, d: usize| -> Option<String> {
        let parts: Vec<&str> = name.split('.').collect();
        (parts.len() > d).then(|| parts[..d].join("."))
    };
    for depth in [1usize, 2] {
        let dot = model.to_dot_depth(Some(depth));
        // The bonds drawn are exactly those whose ends are not in the same
        // box, counted from the graph itself.
        let crossing = g
            .bonds()
            .filter(|(_, b)| {
                let (x, y) = (
                    group(&g.element(b.from).name, depth),
                    group(&g.element(b.to).name, depth),
                );
                x.is_none() || x != y
            })
            .count();
        assert_eq!(
            dot.matches("dir=both").count(),
            crossing,
            "depth {depth}\n{dot}"
        );
        // No edge runs from a box back into itself.
        for line in dot.lines().filter(|l| l.contains(" -> ")) {
            let ends: Vec<&str> = line.trim().split(" -> ").collect();
            let box_of = |e: &str| {
                e.split(':')
                    .next()
                    .unwrap()
                    .split(' ')
                    .next()
                    .unwrap()
                    .to_string()
            };
            let (a, b) = (box_of(ends[0]), box_of(ends[1]));
            assert!(!(a.starts_with('g') && a == b), "{line}");
        }
        if depth == 1 {
            // One box, `rig`, whose ports are the two ends the top level
            // bonds to; nothing inside it is drawn on its own.
            assert_eq!(dot.matches("shape=plaintext, label=<").count(), 1, "{dot}");
            assert!(dot.contains("<b>rig</b>"), "{dot}");
            assert!(
                dot.contains("port=\"p0\">1:upper.v<") || dot.contains(">1:upper.v<"),
                "{dot}"
            );
            assert!(dot.contains(">0:lower.f<"), "{dot}");
            assert!(!dot.contains("link"), "{dot}");
            assert_eq!(crossing, 2);
        } else {
            // Two boxes inside the cluster `rig`; the link junction and the
            // damper are drawn on their own.
            assert_eq!(dot.matches("shape=plaintext, label=<").count(), 2, "{dot}");
            assert!(dot.contains("<b>upper</b>") && dot.contains("<b>lower</b>"));
            assert!(dot.contains("label=\"1:rig.link\""), "{dot}");
            assert_eq!(dot.matches("subgraph cluster_").count(), 1, "{dot}");
        }
    }
    // Depth 0 is full depth.
    assert_eq!(model.to_dot_depth(Some(0)), model.to_dot());
}
