//! A linear algebraic loop through the binary: `examples/resistor_ladder.toml`
//! (a three-stage resistor ladder driving a series L-C) is simulated against
//! its closed form (the load behind the ladder's Thevenin equivalent),
//! `model info` names the loop, its elements and how it was solved (text and
//! JSON), `model linearize` gives the hand-written A, and a nonlinear loop
//! is still refused naming the culprits.

mod common;
use common::{bondsim, col, example, read_trace, scratch_in, stderr, stdout};

use serde_json::Value;

/// The example's values (examples/resistor_ladder.toml).
const V: f64 = 12.0;
const RS: [f64; 3] = [1.0, 2.0, 3.0];
const RP: [f64; 3] = [4.0, 6.0, 8.0];
const L: f64 = 0.5;
const C: f64 = 0.02;

/// Thevenin equivalent of the ladder seen from the load, by hand: each
/// stage puts Rs in series, then Rp across.
fn thevenin() -> (f64, f64) {
    let (mut vt, mut rt) = (V, 0.0);
    for (a, b) in RS.iter().zip(RP) {
        let r = rt + a;
        vt *= b / (r + b);
        rt = r * b / (r + b);
    }
    (vt, rt)
}

#[test]
fn the_ladder_step_response_matches_the_thevenin_closed_form() {
    let dir = scratch("ladder");
    let d = dir.display().to_string();
    let o = bondsim(&[
        "simulate",
        &example("resistor_ladder.toml"),
        "--run",
        &example("resistor_ladder.run.toml"),
        "--out",
        &d,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (h, rows) = read_trace(&dir);
    assert_eq!(
        h,
        [
            "t",
            "L.p",
            "C.q",
            "i",
            "v_C",
            "i_source",
            "v_p1",
            "H",
            "dH_dt",
            "P_sources",
            "P_dissipated",
            "power_residual"
        ]
    );
    let (vt, r) = thevenin();
    assert!((vt - 288.0 / 71.0).abs() < 1e-14 && (r - 216.0 / 71.0).abs() < 1e-14);
    let alpha = r / (2.0 * L);
    let wd = (1.0 / (L * C) - alpha * alpha).sqrt();
    let t = col(&h, &rows, "t");
    let vc = col(&h, &rows, "v_C");
    let i = col(&h, &rows, "i");
    let i_src = col(&h, &rows, "i_source");
    let v_p1 = col(&h, &rows, "v_p1");
    assert_eq!(t.len(), 1001);
    let mut worst = 0.0f64;
    let mut worst_kirchhoff = 0.0f64;
    for k in 0..t.len() {
        let e = (-alpha * t[k]).exp();
        let vc_exact = vt * (1.0 - e * ((wd * t[k]).cos() + alpha / wd * (wd * t[k]).sin()));
        let i_exact = vt / (wd * L) * e * (wd * t[k]).sin();
        worst = worst
            .max((vc[k] - vc_exact).abs())
            .max((i[k] - i_exact).abs());
        // Inside the loop, at every row: the first series resistor's law,
        // V - Rs1 i_source = v_p1.
        worst_kirchhoff = worst_kirchhoff.max((V - RS[0] * i_src[k] - v_p1[k]).abs());
    }
    assert!(worst < 1e-6, "worst error {worst}");
    assert!(worst_kirchhoff < 1e-12, "Kirchhoff {worst_kirchhoff}");
    // Steady state (i -> 0, exp(-15) = 3e-7): the unloaded ladder.
    let last = t.len() - 1;
    assert!((i_src[last] - 252.0 / 71.0).abs() < 1e-5, "{}", i_src[last]);
    assert!((v_p1[last] - 600.0 / 71.0).abs() < 1e-5, "{}", v_p1[last]);
    // Energy and the power balance: H = p^2 / 2L + q^2 / 2C, and
    // dH/dt = P_sources - P_dissipated to rounding, with the six loop
    // resistors dissipating.
    let hh = col(&h, &rows, "H");
    let p = col(&h, &rows, "L.p");
    let q = col(&h, &rows, "C.q");
    let ps = col(&h, &rows, "P_sources");
    let pd = col(&h, &rows, "P_dissipated");
    let res = col(&h, &rows, "power_residual");
    let mut worst_res = 0.0f64;
    for k in 0..t.len() {
        let exact = p[k] * p[k] / (2.0 * L) + q[k] * q[k] / (2.0 * C);
        assert!(
            (hh[k] - exact).abs() < 1e-12 * (1.0 + exact),
            "H at row {k}"
        );
        assert!((ps[k] - V * i_src[k]).abs() < 1e-12 * (1.0 + ps[k].abs()));
        assert!(pd[k] > 0.0);
        worst_res = worst_res.max(res[k].abs());
    }
    assert!(worst_res < 1e-12, "power residual {worst_res}");
    for f in ["signals.png", "energy.png", "manifest.json", "trace.json"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
}

#[test]
fn model_info_names_the_loop_its_elements_and_how_it_was_solved() {
    let o = bondsim(&["model", "info", &example("resistor_ladder.toml")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("3 chosen at R elements") && text.contains("1 linear algebraic loop, solved"),
        "{text}"
    );
    assert!(
        text.contains("algebraic loop 1: R elements Rs1, Rp1, Rs2, Rp2, Rs3, Rp3; 3 unknown(s) e[Rs1], e[Rs2], e[Rs3]"),
        "{text}"
    );
    assert!(
        text.contains("LU decomposition with partial pivoting"),
        "{text}"
    );
    assert!(text.contains("  elements: s1, Rs1, p1, Rp1"), "{text}");

    let o = bondsim(&["model", "info", &example("resistor_ladder.toml"), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let loops = v["algebraic_loops"].as_array().unwrap();
    assert_eq!(loops.len(), 1);
    let l = &loops[0];
    assert_eq!(
        l["resistors"],
        serde_json::json!(["Rs1", "Rp1", "Rs2", "Rp2", "Rs3", "Rp3"])
    );
    assert_eq!(l["unknowns"].as_array().unwrap().len(), 3);
    assert!(l["bonds"].as_array().unwrap().iter().any(|b| b == "s1-p1"));
    assert!(l["equations"].as_u64().unwrap() > 3);
    let cond = l["condition"].as_f64().unwrap();
    assert!((1.0..100.0).contains(&cond), "{cond}");
    assert!(l["method"].as_str().unwrap().contains("compile time"));
    assert_eq!(v["causality"]["chosen_at_resistors"], 3);

    // A model without a loop says so, and has an empty list.
    let o = bondsim(&["model", "info", &example("rlc.toml"), "--json"]);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["algebraic_loops"], serde_json::json!([]));
    let o = bondsim(&["model", "info", &example("rlc.toml")]);
    assert!(stdout(&o).contains("no algebraic loop"), "{}", stdout(&o));
}

#[test]
fn linearize_gives_the_hand_written_a_of_the_loop_model() {
    let o = bondsim(&[
        "model",
        "linearize",
        &example("resistor_ladder.toml"),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["states"], serde_json::json!(["L.p", "C.q"]));
    // p' = -R_th/L p - q/C ; q' = p/L.
    let (_, r) = thevenin();
    let want = [[-r / L, -1.0 / C], [1.0 / L, 0.0]];
    for (i, row) in want.iter().enumerate() {
        for (j, w) in row.iter().enumerate() {
            let got = v["A"][i][j].as_f64().unwrap();
            assert!(
                (got - w).abs() <= 1e-9 * w.abs().max(1.0),
                "A[{i}][{j}] = {got}, expected {w}"
            );
        }
    }
}

#[test]
fn equations_print_the_loop_note() {
    let o = bondsim(&["model", "equations", &example("resistor_ladder.toml")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.starts_with("# algebraic loop 1: R elements `Rs1`"),
        "{text}"
    );
    assert!(text.contains("d/dt C.q = "), "{text}");
}

#[test]
fn a_nonlinear_loop_is_refused_naming_the_culprits() {
    let dir = scratch("nonlinear");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(example("resistor_ladder.toml"))
        .unwrap()
        .replace(
            "Rp2 = { kind = \"R\", r = \"rp2\" }",
            "Rp2 = { kind = \"R\", law = \"quadratic\", c = 2.0 }",
        );
    assert!(text.contains("quadratic"));
    let file = dir.join("nonlinear_ladder.toml");
    std::fs::write(&file, text).unwrap();
    let f = file.display().to_string();
    let o = bondsim(&["model", "info", &f]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("algebraic loop: R elements"), "{err}");
    assert!(err.contains("`Rp2` nonlinear or modulated"), "{err}");
    assert!(
        err.contains("nonlinear_ladder.toml:55:7: elements.Rp2:"),
        "{err}"
    );
    let o = bondsim(&[
        "simulate",
        &f,
        "--out",
        &dir.join("out").display().to_string(),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("`Rp2` nonlinear or modulated"),
        "{}",
        stderr(&o)
    );
}

/// A fresh, empty folder under the target directory.
fn scratch(name: &str) -> std::path::PathBuf {
    scratch_in("loop", name)
}
