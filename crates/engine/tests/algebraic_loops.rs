//! Linear algebraic loops are solved at compile time: resistor ladders
//! between an effort source and a storage element, checked against their
//! hand-solved closed forms (Thevenin reduction), the power balance, the
//! Jacobian and generated code; nonlinear and singular loops are refused
//! with typed errors naming the elements.

mod common;

use bondsim_engine::builtin::Quadratic;
use bondsim_engine::{BondGraph, Model, ModelError, NodeId, ResistorLaw, StorageLaw};

/// What the ladder drives, through a last series resistor `r_out`.
#[derive(Clone, Copy, Debug)]
enum Load {
    /// A capacitor C (F): state `C.q`.
    C(f64),
    /// An inductor L (H): state `L.p`.
    I(f64),
    /// L and C in series: states `L.p`, `C.q`.
    Lc(f64, f64),
}

/// Se(v) -> [1: R_s1] -> [0: R_p1] -> ... -> [0: R_pN] -> [1: R_out, load].
/// Series resistors on 1-junctions, shunt resistors on 0-junctions: every
/// R's causality is open after the source and the storage are assigned.
fn ladder(v: f64, rs: &[f64], rp: &[f64], r_out: f64, load: Load) -> BondGraph {
    assert_eq!(rs.len(), rp.len());
    let mut g = BondGraph::new();
    let src = g.se("V", v).unwrap();
    let mut prev: NodeId = src;
    for (k, (a, b)) in rs.iter().zip(rp).enumerate() {
        let s = g.one(&format!("s{}", k + 1)).unwrap();
        let rsk = g
            .resistor(&format!("Rs{}", k + 1), ResistorLaw::resistance(*a))
            .unwrap();
        let p = g.zero(&format!("p{}", k + 1)).unwrap();
        let rpk = g
            .resistor(&format!("Rp{}", k + 1), ResistorLaw::resistance(*b))
            .unwrap();
        g.bond(prev, s).unwrap();
        g.bond(s, rsk).unwrap();
        g.bond(s, p).unwrap();
        g.bond(p, rpk).unwrap();
        prev = p;
    }
    let out = g.one("out").unwrap();
    let ro = g.resistor("Rout", ResistorLaw::resistance(r_out)).unwrap();
    g.bond(prev, out).unwrap();
    g.bond(out, ro).unwrap();
    match load {
        Load::C(c) => {
            let cc = g.compliance("C", StorageLaw::compliance(c), "C").unwrap();
            g.bond(out, cc).unwrap();
        }
        Load::I(l) => {
            let ll = g.inertia("L", StorageLaw::inertance(l), "Wb").unwrap();
            g.bond(out, ll).unwrap();
        }
        Load::Lc(l, c) => {
            let ll = g.inertia("L", StorageLaw::inertance(l), "Wb").unwrap();
            let cc = g.compliance("C", StorageLaw::compliance(c), "C").unwrap();
            g.bond(out, ll).unwrap();
            g.bond(out, cc).unwrap();
        }
    }
    g
}

/// Thevenin equivalent (voltage, resistance) of the ladder seen from the
/// output node, by hand: each stage puts R_s in series, then R_p across.
fn thevenin(v: f64, rs: &[f64], rp: &[f64]) -> (f64, f64) {
    let (mut vt, mut rt) = (v, 0.0);
    for (a, b) in rs.iter().zip(rp) {
        let r = rt + a;
        vt *= b / (r + b);
        rt = r * b / (r + b);
    }
    (vt, rt)
}

/// x' of the load behind the Thevenin source (vt, r), in the model's state
/// order (L.p before C.q).
fn closed_form_rhs(vt: f64, r: f64, load: Load, x: &[f64]) -> Vec<f64> {
    match load {
        Load::C(c) => vec![(vt - x[0] / c) / r],
        Load::I(l) => vec![vt - r * x[0] / l],
        Load::Lc(l, c) => vec![vt - r * x[0] / l - x[1] / c, x[0] / l],
    }
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * (1.0 + a.abs().max(b.abs()))
}

const RS: [f64; 3] = [1.0, 2.0, 3.0];
const RP: [f64; 3] = [4.0, 6.0, 8.0];

#[test]
fn two_resistor_divider_into_an_inductor_matches_thevenin() {
    // V - R1 - (R2 || L): R1 and R2 form the loop (the inductor fixes the
    // flow of its branch, not the node's effort).
    let (v, r1, r2, l) = (10.0, 2.0, 3.0, 0.25);
    let mut g = BondGraph::new();
    let src = g.se("V", v).unwrap();
    let s = g.one("s").unwrap();
    let n = g.zero("n").unwrap();
    let ra = g.resistor("R1", ResistorLaw::resistance(r1)).unwrap();
    let rb = g.resistor("R2", ResistorLaw::resistance(r2)).unwrap();
    let ll = g.inertia("L", StorageLaw::inertance(l), "Wb").unwrap();
    for (a, b) in [(src, s), (s, ra), (s, n), (n, rb), (n, ll)] {
        g.bond(a, b).unwrap();
    }
    let model = g.compile().unwrap();
    let loops = model.algebraic_loops();
    assert_eq!(loops.len(), 1, "{loops:?}");
    assert_eq!(loops[0].resistors, ["R1", "R2"]);
    assert_eq!(loops[0].unknowns.len(), 1, "{:?}", loops[0]);
    assert!(loops[0].condition >= 1.0 && loops[0].condition < 10.0);
    // L di/dt = V R2/(R1+R2) - (R1 R2/(R1+R2)) i.
    let vt = v * r2 / (r1 + r2);
    let rt = r1 * r2 / (r1 + r2);
    let mut ev = model.evaluator();
    let mut dx = [0.0];
    for p in [-1.0, 0.0, 0.3, 2.5] {
        ev.derivatives(0.0, &[p], &[], &mut dx);
        let want = vt - rt * p / l;
        assert!(close(dx[0], want, 1e-14), "p = {p}: {} vs {want}", dx[0]);
    }
    // Steady state: all current through R1, i = V / R1 (R2 shorted by L).
    let x = common::rk4(&model, &[0.0], &[], 40.0 * l / rt, 40_000);
    assert!(close(x[0] / l, v / r1, 1e-9), "{}", x[0] / l);
    // Time constant: i(tau) = i_ss (1 - 1/e).
    let tau = l / rt;
    let x = common::rk4(&model, &[0.0], &[], tau, 10_000);
    let want = vt / rt * (1.0 - (-1.0f64).exp());
    assert!(close(x[0] / l, want, 1e-12), "{} vs {want}", x[0] / l);
}

#[test]
fn three_stage_ladder_into_a_capacitor_matches_thevenin() {
    let (v, r_out, c) = (12.0, 0.5, 0.1);
    let load = Load::C(c);
    let model = ladder(v, &RS, &RP, r_out, load).compile().unwrap();
    assert_eq!(model.state_names(), ["C.q"]);
    let loops = model.algebraic_loops();
    assert_eq!(loops.len(), 1, "{loops:?}");
    for r in ["Rs1", "Rp1", "Rs2", "Rp2", "Rs3", "Rp3"] {
        assert!(loops[0].resistors.iter().any(|x| x == r), "{loops:?}");
    }
    let (vt, rt) = thevenin(v, &RS, &RP);
    // Hand check of the reduction for these values: 288/71 V, 216/71 ohm.
    assert!(close(vt, 288.0 / 71.0, 1e-15) && close(rt, 216.0 / 71.0, 1e-15));
    let r = rt + r_out;
    let mut ev = model.evaluator();
    let mut dx = [0.0];
    for q in [-0.3, 0.0, 0.2, 0.4056] {
        ev.derivatives(0.0, &[q], &[], &mut dx);
        let want = closed_form_rhs(vt, r, load, &[q])[0];
        assert!(close(dx[0], want, 1e-14), "q = {q}: {} vs {want}", dx[0]);
    }
    // The step response: v_C(t) = V_th (1 - exp(-t / (R C))).
    let tau = r * c;
    for (t, steps) in [(tau, 4000), (3.0 * tau, 12_000)] {
        let x = common::rk4(&model, &[0.0], &[], t, steps);
        let want = c * vt * (1.0 - (-t / tau).exp());
        assert!(close(x[0], want, 1e-12), "t = {t}: {} vs {want}", x[0]);
    }
    // Every bond variable satisfies the resistor laws and Kirchhoff: the
    // power balance closes to rounding.
    let mut ev = model.evaluator();
    for q in [0.0, 0.1, 0.35] {
        let pb = ev.power_balance(0.0, &[q], &[]);
        assert!(pb.residual().abs() < 1e-12, "{pb:?}");
        assert!(pb.total_dissipation() > 0.0);
    }
}

#[test]
fn ladders_into_an_inductor_and_an_rlc_match_thevenin_for_many_sizes() {
    for stages in 1..=8 {
        let rs: Vec<f64> = (0..stages).map(|k| 0.5 + k as f64 * 0.7).collect();
        let rp: Vec<f64> = (0..stages).map(|k| 3.0 + (k * 5 % 7) as f64).collect();
        let (vt, rt) = thevenin(9.0, &rs, &rp);
        for load in [Load::I(0.2), Load::Lc(0.5, 0.02), Load::C(1e-3)] {
            let model = ladder(9.0, &rs, &rp, 0.25, load).compile().unwrap();
            assert_eq!(model.algebraic_loops().len(), 1, "{stages} {load:?}");
            let n = model.state_count();
            let mut ev = model.evaluator();
            let mut dx = vec![0.0; n];
            for k in 0..5 {
                let x: Vec<f64> = (0..n).map(|i| (k * 3 + i) as f64 * 0.1 - 0.4).collect();
                ev.derivatives(0.0, &x, &[], &mut dx);
                let want = closed_form_rhs(vt, rt + 0.25, load, &x);
                for i in 0..n {
                    assert!(
                        close(dx[i], want[i], 1e-13),
                        "{stages} stages, {load:?}, x = {x:?}: {dx:?} vs {want:?}"
                    );
                }
                let pb = ev.power_balance(0.0, &x, &[]);
                let scale = pb.total_source().abs() + pb.total_dissipation();
                assert!(
                    pb.residual().abs() < 1e-13 * scale,
                    "{stages} {load:?}: {pb:?}"
                );
            }
        }
    }
}

/// A changed resistance is a new compile, and the new compile gives the
/// new answer (the loop's solution is computed from the values).
#[test]
fn changing_a_resistance_changes_the_solution() {
    for rp1 in [0.1, 4.0, 250.0] {
        let rp = [rp1, RP[1], RP[2]];
        let model = ladder(12.0, &RS, &rp, 0.5, Load::C(0.1)).compile().unwrap();
        let (vt, rt) = thevenin(12.0, &RS, &rp);
        let mut dx = [0.0];
        model.evaluator().derivatives(0.0, &[0.0], &[], &mut dx);
        assert!(close(dx[0], vt / (rt + 0.5), 1e-14), "{rp1}");
    }
}

#[test]
fn the_jacobian_of_a_loop_model_is_the_hand_written_a() {
    let (l, c, r_out) = (0.5, 0.02, 0.25);
    let model = ladder(12.0, &RS, &RP, r_out, Load::Lc(l, c))
        .compile()
        .unwrap();
    assert_eq!(model.state_names(), ["L.p", "C.q"]);
    let (_, rt) = thevenin(12.0, &RS, &RP);
    let r = rt + r_out;
    let a = [[-r / l, -1.0 / c], [1.0 / l, 0.0]];
    let lin = model.linearize(0.0, &[0.1, -0.01], &[]).unwrap();
    for (i, row) in a.iter().enumerate() {
        for (j, want) in row.iter().enumerate() {
            let got = lin.a[(i, j)];
            assert!(
                (got - want).abs() <= 1e-9 * want.abs().max(1.0),
                "A[{i}][{j}] = {got} vs {want}"
            );
        }
    }
}

/// The generated code (`Model::rust_source`, constants read from the
/// model) for the three-stage ladder into a series L-C; `BONDSIM_REGENERATE=1
/// cargo test -p bondsim-engine --test algebraic_loops` rewrites it.
#[path = "support/ladder_native.rs"]
#[rustfmt::skip]
#[allow(clippy::all, unused_parens)]
mod native;

fn native_ladder(rp1: f64) -> Model {
    ladder(12.0, &RS, &[rp1, RP[1], RP[2]], 0.5, Load::Lc(0.5, 0.02))
        .compile()
        .unwrap()
}

#[test]
fn generated_loop_code_is_current() {
    let model = native_ladder(RP[0]);
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/support/ladder_native.rs");
    let text = format!(
        "// Generated by the engine (`Model::rust_source`, `Constants::Table`) for the\n// three-stage resistor ladder into a series L-C of tests/algebraic_loops.rs;\n// `BONDSIM_REGENERATE=1 cargo test -p bondsim-engine --test algebraic_loops`\n// rewrites it.\n\n{}",
        model.rust_source(bondsim_engine::Constants::Table)
    );
    if std::env::var_os("BONDSIM_REGENERATE").is_some() {
        std::fs::write(&path, &text).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap();
    assert!(
        committed == text,
        "{} is stale: rerun with BONDSIM_REGENERATE=1",
        path.display()
    );
}

#[test]
fn generated_loop_code_is_bit_identical_and_serves_other_resistances() {
    // The loop's solution is folded into the tape's linear combinations, so
    // generated code is the same arithmetic; with the constants read from
    // the model, the one function serves every resistance of the same
    // structure and still matches the closed form.
    for rp1 in [RP[0], 0.7, 30.0] {
        let model = native_ladder(rp1);
        let (model, attached) = model.with_native_code(&native::CODE);
        assert!(attached && model.has_native(), "rp1 = {rp1}");
        let (vt, rt) = thevenin(12.0, &RS, &[rp1, RP[1], RP[2]]);
        let mut ev = model.evaluator();
        let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
        for k in 0..50 {
            let x = [k as f64 * 0.03 - 0.7, 0.01 * k as f64 - 0.2];
            ev.derivatives(0.0, &x, &[], &mut a);
            ev.derivatives_interpreted(0.0, &x, &[], &mut b);
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
            let want = closed_form_rhs(vt, rt + 0.5, Load::Lc(0.5, 0.02), &x);
            for i in 0..2 {
                assert!(
                    close(a[i], want[i], 1e-13),
                    "rp1 = {rp1}: {a:?} vs {want:?}"
                );
            }
        }
    }
    // The tape holds only linear operations: the loop added no op kind.
    let summary = native_ladder(RP[0]).tape_summary();
    for kind in ["resistor", "div", "mul", "function"] {
        assert!(!summary.contains(kind), "{summary}");
    }
}

#[test]
fn the_equations_print_the_solved_loop() {
    let model = ladder(12.0, &RS, &RP, 0.5, Load::C(0.1)).compile().unwrap();
    let text = model.equations_text();
    assert!(text.contains("algebraic loop"), "{text}");
    assert!(text.contains("Rs1"), "{text}");
    let latex = model.equations_latex();
    assert!(latex.contains("% algebraic loop"), "{latex}");
}

#[test]
fn two_resistors_between_two_sources_are_solved() {
    // source_a (1 V) -> [1: r1] -> [0: r2] -> [1: r3] <- source_b (2 V),
    // no storage at all. By hand: with e the 0-junction's effort,
    // e = 1 - r1 i1, i1 = e / r2 + (e + 2) / r3; r = 1, 2, 3 gives
    // e = 2/11 V, i1 = 9/11 A.
    let mut g = BondGraph::new();
    let s1 = g.se("source_a", 1.0).unwrap();
    let j1 = g.one("j1").unwrap();
    let r1 = g.resistor("r1", ResistorLaw::Linear(1.0)).unwrap();
    let j0 = g.zero("j0").unwrap();
    let r2 = g.resistor("r2", ResistorLaw::Linear(2.0)).unwrap();
    let j2 = g.one("j2").unwrap();
    let r3 = g.resistor("r3", ResistorLaw::Linear(3.0)).unwrap();
    let s2 = g.se("source_b", 2.0).unwrap();
    let b_a = g.bond(s1, j1).unwrap();
    g.bond(j1, r1).unwrap();
    g.bond(j1, j0).unwrap();
    let b_r2 = g.bond(j0, r2).unwrap();
    g.bond(j0, j2).unwrap();
    g.bond(j2, r3).unwrap();
    g.bond(s2, j2).unwrap();
    let model = g.compile().unwrap();
    assert_eq!(model.state_count(), 0);
    assert_eq!(model.algebraic_loops().len(), 1);
    let bv = model.evaluator().bond_values(0.0, &[], &[]);
    assert!(close(bv[b_a.index()].1, 9.0 / 11.0, 1e-15), "{bv:?}");
    assert!(close(bv[b_r2.index()].0, 2.0 / 11.0, 1e-15), "{bv:?}");
    let pb = model.evaluator().power_balance(0.0, &[], &[]);
    assert!(pb.residual().abs() < 1e-14, "{pb:?}");
}

fn nonlinear_ladder() -> BondGraph {
    // The ladder with its first shunt resistor quadratic.
    let mut g = BondGraph::new();
    let src = g.se("V", 12.0).unwrap();
    let s = g.one("s1").unwrap();
    let rs = g.resistor("Rs1", ResistorLaw::resistance(1.0)).unwrap();
    let p = g.zero("p1").unwrap();
    let rp = g
        .resistor("Rp1", Quadratic::new(2.0).unwrap().into_law())
        .unwrap();
    let out = g.one("out").unwrap();
    let ro = g.resistor("Rout", ResistorLaw::resistance(0.5)).unwrap();
    let c = g.compliance("C", StorageLaw::compliance(0.1), "C").unwrap();
    for (a, b) in [
        (src, s),
        (s, rs),
        (s, p),
        (p, rp),
        (p, out),
        (out, ro),
        (out, c),
    ] {
        g.bond(a, b).unwrap();
    }
    g
}

#[test]
fn a_nonlinear_loop_is_refused_naming_the_nonlinear_resistor() {
    let err = nonlinear_ladder().compile().unwrap_err();
    let ModelError::AlgebraicLoop {
        resistors,
        bonds,
        nonlinear,
    } = &err
    else {
        panic!("expected an algebraic loop, got {err}");
    };
    assert_eq!(nonlinear, &["Rp1"], "{err}");
    assert!(resistors.iter().any(|r| r == "Rs1"), "{err}");
    assert!(!bonds.is_empty());
    let text = err.to_string();
    assert!(text.starts_with("algebraic loop: R elements"), "{text}");
    assert!(text.contains("cannot be solved"), "{text}");
}

#[test]
fn a_loop_through_a_modulated_transformer_is_refused() {
    // V -> [1: R1] -> MTF(m) -> [0: R2, -> 1: R3, C]: the modulus is a
    // signal, so the loop's coefficients are only known at run time.
    let mut g = BondGraph::new();
    let m = g.input("m", "1").unwrap();
    let src = g.se("V", 1.0).unwrap();
    let s = g.one("s").unwrap();
    let r1 = g.resistor("R1", ResistorLaw::resistance(1.0)).unwrap();
    let tf = g.mtf("lever", m).unwrap();
    let p = g.zero("p").unwrap();
    let r2 = g.resistor("R2", ResistorLaw::resistance(2.0)).unwrap();
    let out = g.one("out").unwrap();
    let r3 = g.resistor("R3", ResistorLaw::resistance(3.0)).unwrap();
    let c = g.compliance("C", StorageLaw::compliance(1.0), "C").unwrap();
    g.bond(src, s).unwrap();
    g.bond(s, r1).unwrap();
    g.bond(s, tf.port(1)).unwrap();
    g.bond(tf.port(2), p).unwrap();
    for (a, b) in [(p, r2), (p, out), (out, r3), (out, c)] {
        g.bond(a, b).unwrap();
    }
    let err = g.compile().unwrap_err();
    let ModelError::AlgebraicLoop { nonlinear, .. } = &err else {
        panic!("expected an algebraic loop, got {err}");
    };
    assert_eq!(nonlinear, &["lever"], "{err}");
}

#[test]
fn a_singular_loop_is_a_typed_error_naming_the_elements() {
    // A voltage-controlled voltage source in the loop: V = K e[R2] across
    // R1 + R2 in series. The current i satisfies (R1 + R2) i = K R2 i, so
    // with K = (R1 + R2) / R2 = 2 every i is a solution: singular.
    for (k, singular) in [(2.0, true), (1.5, false)] {
        let mut g = BondGraph::new();
        let j = g.one("j").unwrap();
        let r1 = g.resistor("R1", ResistorLaw::resistance(1.0)).unwrap();
        let r2 = g.resistor("R2", ResistorLaw::resistance(1.0)).unwrap();
        let b2 = g.bond(j, r2).unwrap();
        let e2 = g.effort_of("e2", "V", b2).unwrap();
        let ks = g.gain("k_e2", "V", k, e2).unwrap();
        let src = g.mse("vcvs", ks).unwrap();
        g.bond(src, j).unwrap();
        g.bond(j, r1).unwrap();
        // Something to integrate, outside the loop.
        let c = g.compliance("C", StorageLaw::compliance(1.0), "C").unwrap();
        let sf = g.sf("I0", 1.0).unwrap();
        let n = g.zero("n").unwrap();
        g.bond(sf, n).unwrap();
        g.bond(n, c).unwrap();
        match g.compile() {
            Ok(model) => {
                assert!(!singular);
                // Homogeneous and regular: i = 0.
                let bv = model.evaluator().bond_values(0.0, &[0.0], &[]);
                assert!(bv.iter().all(|(e, f)| e.is_finite() && f.is_finite()));
                assert!(bv[b2.index()].1.abs() < 1e-15, "{bv:?}");
            }
            Err(err) => {
                assert!(singular, "{err}");
                let ModelError::SingularLoop {
                    elements,
                    unknowns,
                    condition,
                    ..
                } = &err
                else {
                    panic!("expected a singular loop, got {err}");
                };
                for e in ["R1", "R2", "vcvs"] {
                    assert!(elements.iter().any(|x| x == e), "{err}");
                }
                assert!(!unknowns.is_empty());
                assert!(*condition > bondsim_engine::MAX_LOOP_CONDITION);
                assert!(err.to_string().contains("singular"), "{err}");
            }
        }
    }
}

#[test]
fn a_graph_without_loops_reports_none() {
    let model: Model = {
        let mut g = BondGraph::new();
        let v = g.se("V", 1.0).unwrap();
        let j = g.one("j").unwrap();
        let r = g.resistor("R", ResistorLaw::resistance(1.0)).unwrap();
        let c = g.compliance("C", StorageLaw::compliance(1.0), "C").unwrap();
        for (a, b) in [(v, j), (j, r), (j, c)] {
            g.bond(a, b).unwrap();
        }
        g.compile().unwrap()
    };
    assert!(model.algebraic_loops().is_empty());
    assert!(model.causality().resistor_choices.is_empty());
}

#[test]
fn a_long_ladder_is_solved_up_to_the_limit_and_refused_beyond_it() {
    // One unknown a stage (the series resistor's effort).
    let n_ok = bondsim_engine::MAX_LOOP_UNKNOWNS - 10;
    let rs = vec![0.1; n_ok];
    let rp = vec![50.0; n_ok];
    let model = ladder(12.0, &rs, &rp, 1.0, Load::C(1e-3))
        .compile()
        .unwrap();
    let loops = model.algebraic_loops();
    assert_eq!(loops.len(), 1);
    assert!(loops[0].unknowns.len() <= bondsim_engine::MAX_LOOP_UNKNOWNS);
    let (vt, rt) = thevenin(12.0, &rs, &rp);
    let mut dx = [0.0];
    model.evaluator().derivatives(0.0, &[2e-3], &[], &mut dx);
    let want = (vt - 2e-3 / 1e-3) / (rt + 1.0);
    assert!(close(dx[0], want, 1e-12), "{} vs {want}", dx[0]);

    let n_big = bondsim_engine::MAX_LOOP_UNKNOWNS + 20;
    let err = ladder(
        12.0,
        &vec![0.1; n_big],
        &vec![50.0; n_big],
        1.0,
        Load::C(1e-3),
    )
    .compile()
    .unwrap_err();
    let ModelError::LoopTooLarge {
        elements,
        unknowns,
        limit,
    } = &err
    else {
        panic!("expected a loop too large, got {err}");
    };
    assert_eq!(*limit, bondsim_engine::MAX_LOOP_UNKNOWNS);
    assert!(*unknowns > *limit);
    assert!(!elements.is_empty() && elements.len() <= 20);
    assert!(
        err.to_string().contains("more than the limit of 200"),
        "{err}"
    );
}

/// The ladder driven by a modulated source (the input `u`, V) into a
/// capacitor C: a loop between an input and a state.
fn driven_ladder(cap: StorageLaw) -> BondGraph {
    let mut g = BondGraph::new();
    let u = g.input("u", "V").unwrap();
    let src = g.mse("V", u).unwrap();
    let mut prev = src;
    for k in 0..3 {
        let s = g.one(&format!("s{k}")).unwrap();
        let rs = g
            .resistor(&format!("Rs{k}"), ResistorLaw::resistance(RS[k]))
            .unwrap();
        let p = g.zero(&format!("p{k}")).unwrap();
        let rp = g
            .resistor(&format!("Rp{k}"), ResistorLaw::resistance(RP[k]))
            .unwrap();
        for (a, b) in [(prev, s), (s, rs), (s, p), (p, rp)] {
            g.bond(a, b).unwrap();
        }
        prev = p;
    }
    let out = g.one("out").unwrap();
    let ro = g.resistor("Rout", ResistorLaw::resistance(0.5)).unwrap();
    let c = g.compliance("C", cap, "C").unwrap();
    for (a, b) in [(prev, out), (out, ro), (out, c)] {
        g.bond(a, b).unwrap();
    }
    g
}

#[test]
fn a_loop_between_an_input_and_a_state_linearizes_to_the_hand_written_a_and_b() {
    let c = 0.1;
    let model = driven_ladder(StorageLaw::compliance(c)).compile().unwrap();
    assert_eq!(model.algebraic_loops().len(), 1);
    // dq/dt = (g u - q / C) / R with g = V_th / V the ladder's ratio.
    let (vt, rt) = thevenin(1.0, &RS, &RP);
    let r = rt + 0.5;
    let lin = model.linearize(0.0, &[0.02], &[3.0]).unwrap();
    let (a, b) = (-1.0 / (r * c), vt / r);
    assert!(
        (lin.a[(0, 0)] - a).abs() <= 1e-9 * a.abs(),
        "{} vs {a}",
        lin.a[(0, 0)]
    );
    assert!(
        (lin.b[(0, 0)] - b).abs() <= 1e-9 * b.abs(),
        "{} vs {b}",
        lin.b[(0, 0)]
    );
}

#[test]
fn a_nonlinear_storage_law_outside_the_loop_feeds_it() {
    // A cubic capacitor: its effort k q + k3 q^3 is computed before the
    // loop (from the state), so the loop stays linear and is solved.
    let (k, k3) = (10.0, 400.0);
    let law = bondsim_engine::builtin::Cubic::new(k, k3)
        .unwrap()
        .into_law();
    let model = driven_ladder(law).compile().unwrap();
    assert_eq!(model.algebraic_loops().len(), 1);
    let (vt, rt) = thevenin(1.0, &RS, &RP);
    let mut ev = model.evaluator();
    let mut dx = [0.0];
    for (q, u) in [(0.0, 1.0), (0.05, 2.0), (-0.1, -3.0)] {
        ev.derivatives(0.0, &[q], &[u], &mut dx);
        let want = (vt * u - (k * q + k3 * q * q * q)) / (rt + 0.5);
        assert!(close(dx[0], want, 1e-14), "q = {q}: {} vs {want}", dx[0]);
        let pb = ev.power_balance(0.0, &[q], &[u]);
        assert!(
            pb.residual().abs() < 1e-13 * (1.0 + pb.total_dissipation()),
            "{pb:?}"
        );
    }
}

#[test]
fn independent_loops_are_found_and_solved_separately() {
    // Two dividers V - R1 - (R2 || L) in one graph, with other values.
    let mut g = BondGraph::new();
    let mut want = Vec::new();
    for (tag, v, r1, r2, l) in [("a", 10.0, 2.0, 3.0, 0.25), ("b", 5.0, 1.0, 9.0, 2.0)] {
        let src = g.se(&format!("V_{tag}"), v).unwrap();
        let s = g.one(&format!("s_{tag}")).unwrap();
        let n = g.zero(&format!("n_{tag}")).unwrap();
        let ra = g
            .resistor(&format!("R1_{tag}"), ResistorLaw::resistance(r1))
            .unwrap();
        let rb = g
            .resistor(&format!("R2_{tag}"), ResistorLaw::resistance(r2))
            .unwrap();
        let ll = g
            .inertia(&format!("L_{tag}"), StorageLaw::inertance(l), "Wb")
            .unwrap();
        for (a, b) in [(src, s), (s, ra), (s, n), (n, rb), (n, ll)] {
            g.bond(a, b).unwrap();
        }
        want.push((v * r2 / (r1 + r2), r1 * r2 / (r1 + r2), l));
    }
    let model = g.compile().unwrap();
    let loops = model.algebraic_loops();
    assert_eq!(loops.len(), 2, "{loops:?}");
    assert_eq!(loops[0].resistors, ["R1_a", "R2_a"]);
    assert_eq!(loops[1].resistors, ["R1_b", "R2_b"]);
    let x = [0.4, -1.0];
    let mut dx = [0.0; 2];
    model.evaluator().derivatives(0.0, &x, &[], &mut dx);
    for (i, (vt, rt, l)) in want.iter().enumerate() {
        let w = vt - rt * x[i] / l;
        assert!(close(dx[i], w, 1e-14), "{i}: {} vs {w}", dx[i]);
    }
}
