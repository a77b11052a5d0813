//! Property test: random bond graphs of I, C, R (linear and built-in
//! nonlinear), TF, GY (constant and modulated), sources (Se, Sf, MSe, MSf)
//! and 0/1 junctions that compile with integral causality conserve power:
//! dH/dt = sum(source power) - sum(R dissipation) at random states and
//! inputs, to rounding.

use bondsim_engine::builtin::{Coulomb, Cubic, LinearModulated, Quadratic, Unilateral};
use bondsim_engine::{BondGraph, Model, NodeId, PortRef, ResistorLaw, StorageLaw};
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::TestRunner;

/// One construction step.
#[derive(Clone, Debug)]
enum Step {
    /// Attach element `what` to junction `parent` (index modulo the number
    /// of junctions so far); `dirs` picks the bond directions; `p` the
    /// parameter.
    Attach {
        parent: usize,
        what: u8,
        dirs: u8,
        p: f64,
    },
    /// Bond two existing junctions (closing a loop).
    Link { a: usize, b: usize, dir: bool },
}

fn step() -> impl Strategy<Value = Step> {
    prop_oneof![
        8 => (0usize..64, 0u8..22, any::<u8>(), 0.2f64..5.0)
            .prop_map(|(parent, what, dirs, p)| Step::Attach { parent, what, dirs, p }),
        1 => (0usize..64, 0usize..64, any::<bool>()).prop_map(|(a, b, dir)| Step::Link { a, b, dir }),
    ]
}

fn graph_steps() -> impl Strategy<Value = (bool, Vec<Step>)> {
    (any::<bool>(), prop::collection::vec(step(), 1..14))
}

/// Builds the graph the steps describe (every step is valid by
/// construction), with one input per modulated element; junctions left with
/// a single bond get a resistor.
fn build(root_is_zero: bool, steps: &[Step]) -> BondGraph {
    let mut g = BondGraph::new();
    let mut junctions: Vec<(NodeId, bool)> = Vec::new(); // (node, is_zero)
    let mut n = 0usize;
    let mut name = |prefix: &str| {
        n += 1;
        format!("{prefix}{n}")
    };
    let root = if root_is_zero {
        g.zero(&name("zero")).unwrap()
    } else {
        g.one(&name("one")).unwrap()
    };
    junctions.push((root, root_is_zero));
    let mut linked: Vec<(usize, usize)> = Vec::new();
    for s in steps {
        match *s {
            Step::Attach {
                parent,
                what,
                dirs,
                p,
            } => {
                let (pj, pzero) = junctions[parent % junctions.len()];
                let bond = |g: &mut BondGraph, a: PortRef, b: PortRef, flip: bool| {
                    if flip {
                        g.bond(b, a).unwrap();
                    } else {
                        g.bond(a, b).unwrap();
                    }
                };
                let flip = dirs & 1 == 1;
                let one_port = |g: &mut BondGraph, el: NodeId| bond(g, pj.into(), el.into(), flip);
                // Sources mostly on the junction type they suit (an effort
                // source on a 1-junction, a flow source on a 0-junction),
                // which keeps the fraction of conflicting graphs down.
                let source = |g: &mut BondGraph,
                              effort: bool,
                              modulated: bool,
                              n: &mut dyn FnMut(&str) -> String| {
                    let e = match (effort, modulated) {
                        (true, false) => g.se(&n("Se"), p - 2.0).unwrap(),
                        (false, false) => g.sf(&n("Sf"), 2.0 - p).unwrap(),
                        (true, true) => {
                            let u = g.input(&n("u"), "").unwrap();
                            g.mse(&n("MSe"), u).unwrap()
                        }
                        (false, true) => {
                            let u = g.input(&n("u"), "").unwrap();
                            g.msf(&n("MSf"), u).unwrap()
                        }
                    };
                    bond(g, pj.into(), e.into(), flip);
                };
                match what {
                    0..=2 => {
                        let e = g
                            .inertia(&name("I"), StorageLaw::Linear(1.0 / p), "")
                            .unwrap();
                        one_port(&mut g, e);
                    }
                    3 => {
                        let law = Cubic::new(p, p * 0.3).unwrap().into_law();
                        let e = g.inertia(&name("Icubic"), law, "").unwrap();
                        one_port(&mut g, e);
                    }
                    4 | 5 => {
                        let e = g.compliance(&name("C"), StorageLaw::Linear(p), "").unwrap();
                        one_port(&mut g, e);
                    }
                    6 => {
                        let law = Cubic::new(p, 2.0).unwrap().into_law();
                        let e = g.compliance(&name("Ccubic"), law, "").unwrap();
                        one_port(&mut g, e);
                    }
                    7 => {
                        let law = Unilateral::new(p).unwrap().into_law();
                        let e = g.compliance(&name("Cstop"), law, "").unwrap();
                        one_port(&mut g, e);
                    }
                    8 => {
                        let e = g.resistor(&name("R"), ResistorLaw::Linear(p)).unwrap();
                        one_port(&mut g, e);
                    }
                    9 => {
                        let e = g
                            .resistor(&name("Rquad"), Quadratic::new(p).unwrap().into_law())
                            .unwrap();
                        one_port(&mut g, e);
                    }
                    10 => {
                        let law = Coulomb::new(p, 0.3).unwrap().into_law();
                        let e = g.resistor(&name("Rcoul"), law).unwrap();
                        one_port(&mut g, e);
                    }
                    11 => {
                        let u = g.input(&name("u"), "").unwrap();
                        let law = LinearModulated::new(p).unwrap().into_law();
                        let e = g.modulated_resistor(&name("MR"), law, &[u]).unwrap();
                        one_port(&mut g, e);
                    }
                    12 | 13 => source(&mut g, !pzero, dirs & 16 == 16, &mut name),
                    14 => source(&mut g, pzero, dirs & 16 == 16, &mut name),
                    15..=17 => {
                        // A junction of the other type.
                        let zero = !pzero;
                        let j = if zero {
                            g.zero(&name("zero")).unwrap()
                        } else {
                            g.one(&name("one")).unwrap()
                        };
                        bond(&mut g, pj.into(), j.into(), flip);
                        junctions.push((j, zero));
                    }
                    _ => {
                        // A two-port (TF, GY, MTF, MGY) to a new junction.
                        let tp = match what {
                            18 => g.tf(&name("TF"), p - 2.6).unwrap(),
                            19 => g.gy(&name("GY"), p).unwrap(),
                            20 => {
                                let u = g.input(&name("u"), "").unwrap();
                                g.mtf(&name("MTF"), u).unwrap()
                            }
                            _ => {
                                let u = g.input(&name("u"), "").unwrap();
                                g.mgy(&name("MGY"), u).unwrap()
                            }
                        };
                        let zero = dirs & 4 == 4;
                        let j = if zero {
                            g.zero(&name("zero")).unwrap()
                        } else {
                            g.one(&name("one")).unwrap()
                        };
                        // Either port may face the parent.
                        let (near, far) = if dirs & 8 == 8 { (1, 2) } else { (2, 1) };
                        bond(&mut g, pj.into(), tp.port(near), flip);
                        bond(&mut g, tp.port(far), j.into(), dirs & 2 == 2);
                        junctions.push((j, zero));
                    }
                }
            }
            Step::Link { a, b, dir } => {
                let (ia, ib) = (a % junctions.len(), b % junctions.len());
                let key = (ia.min(ib), ia.max(ib));
                if ia != ib && !linked.contains(&key) {
                    linked.push(key);
                    let (ja, jb) = (junctions[ia].0, junctions[ib].0);
                    if dir {
                        g.bond(ja, jb).unwrap();
                    } else {
                        g.bond(jb, ja).unwrap();
                    }
                }
            }
        }
    }
    // A junction with a single bond is a degenerate constraint (it forces
    // its flow or effort to zero); give each such junction a resistor.
    for (k, (j, _)) in junctions.iter().enumerate() {
        let degree = g
            .bonds()
            .filter(|(_, b)| b.from == *j || b.to == *j)
            .count();
        if degree <= 1 {
            let r = g
                .resistor(&format!("Rend{k}"), ResistorLaw::Linear(1.5))
                .unwrap();
            g.bond(*j, r).unwrap();
        }
    }
    g
}

/// Checks the balance at one state and input vector (values in [-1, 1],
/// mapped: states to [-3, 3], inputs to +-[0.3, 3] so that modulated
/// moduli stay away from zero).
fn check_balance(model: &Model, xs: &[f64], us: &[f64]) -> Result<(), TestCaseError> {
    let n = model.state_count();
    let m = model.inputs().len();
    let x: Vec<f64> = (0..n).map(|i| 3.0 * xs[i % xs.len()]).collect();
    let u: Vec<f64> = (0..m)
        .map(|i| {
            let v = us[i % us.len()];
            v.signum() * (0.3 + 2.7 * v.abs())
        })
        .collect();
    let mut ev = model.evaluator();
    let pb = ev.power_balance(0.7, &x, &u);
    let bonds = ev.bond_values(0.7, &x, &u);
    let mut largest = pb.stored_rate.abs();
    for (_, p) in pb.sources.iter().chain(&pb.dissipation) {
        largest = largest.max(p.abs());
    }
    for (e, f) in &bonds {
        largest = largest.max((e * f).abs());
    }
    prop_assert!(
        pb.residual().abs() <= 1e-9 * largest.max(1e-300),
        "residual {} with largest power term {largest}: {pb:?}",
        pb.residual()
    );
    // Passivity, except for MR elements, whose modulating input may be
    // negative here (the law is passive only for m0 >= 0).
    for (name, d) in pb.dissipation.iter().filter(|(n, _)| !n.starts_with("MR")) {
        prop_assert!(*d >= -1e-12 * largest, "R {name} generates power: {d}");
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 512,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn compiled_random_graphs_conserve_power(
        (root_zero, steps) in graph_steps(),
        xs in prop::collection::vec(-1.0f64..1.0, 1..24),
        us in prop::collection::vec(-1.0f64..1.0, 1..8),
    ) {
        let g = build(root_zero, &steps);
        // Only graphs with all-integral causality and no algebraic loop are
        // models; the others are rejected by the compiler with a diagnostic.
        if let Ok(model) = g.compile() {
            check_balance(&model, &xs, &us)?;
        }
    }
}

/// The generator is worth running: a fair fraction of deterministic samples
/// compile, and those have states, sources and dissipation.
#[test]
fn a_fair_fraction_of_random_graphs_compile() {
    let mut runner = TestRunner::deterministic();
    let strategy = graph_steps();
    let total = 400;
    let (mut compiled, mut with_states, mut with_sources, mut with_r) = (0, 0, 0, 0);
    let mut nonlinear = 0;
    let mut with_loops = 0;
    for _ in 0..total {
        let (root_zero, steps) = strategy.new_tree(&mut runner).unwrap().current();
        let g = build(root_zero, &steps);
        let res = g.compile();
        if let Ok(model) = res {
            compiled += 1;
            with_states += usize::from(model.state_count() > 0);
            let names: Vec<String> = g.elements().map(|(_, e)| e.name.clone()).collect();
            with_sources += usize::from(names.iter().any(|n| n.contains("Se") || n.contains("Sf")));
            with_r += usize::from(
                names
                    .iter()
                    .any(|n| n.starts_with('R') || n.starts_with("MR")),
            );
            nonlinear += usize::from(names.iter().any(|n| {
                ["Icubic", "Ccubic", "Cstop", "Rquad", "Rcoul", "MR"]
                    .iter()
                    .any(|p| n.starts_with(p))
            }));
            with_loops += usize::from(!model.algebraic_loops().is_empty());
            check_balance(&model, &[0.3, -0.7, 0.9, 0.1], &[0.5, -0.9]).unwrap();
        }
    }
    println!(
        "{compiled}/{total} compiled; {with_states} with states, {with_sources} with sources, {with_r} with R, {nonlinear} with nonlinear laws, {with_loops} with solved algebraic loops"
    );
    // Linear algebraic loops are solved, and their solutions are held to
    // the same power balance.
    assert!(with_loops > 5, "only {with_loops} graphs with solved loops");
    assert!(compiled > 0);
    // About a third compile; the rest are rejected with a diagnostic
    // (derivative causality, algebraic loops, conflicts).
    assert!(
        compiled * 4 >= total,
        "only {compiled}/{total} random graphs compile"
    );
    assert!(with_states * 2 >= compiled);
    assert!(with_sources > 20 && with_r > 20 && nonlinear > 20);
}
