//! `bondsim simulate` on the example models, checked against closed forms,
//! and its errors.

mod common;
use common::{bondsim, col, example, read_trace, scratch_in, stderr, stdout};

use std::path::PathBuf;
use std::process::Output;

fn simulate(name: &str, extra: &[&str]) -> (PathBuf, Output) {
    let dir = scratch(name);
    let dirs = dir.display().to_string();
    let mut args = vec!["simulate"];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--out", &dirs]);
    let o = bondsim(&args);
    (dir, o)
}

#[test]
fn rlc_step_response_matches_the_closed_form() {
    let (dir, o) = simulate(
        "rlc",
        &[&example("rlc.toml"), "--run", &example("rlc.run.toml")],
    );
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
            "H",
            "dH_dt",
            "P_sources",
            "P_dissipated",
            "power_residual"
        ]
    );
    let (v, r, l, c) = (12.0f64, 1.0f64, 0.5f64, 0.02f64);
    let alpha = r / (2.0 * l);
    let wd = (1.0 / (l * c) - alpha * alpha).sqrt();
    let t = col(&h, &rows, "t");
    let vc = col(&h, &rows, "v_C");
    let i = col(&h, &rows, "i");
    assert_eq!(t.len(), 1001);
    let mut worst = 0.0f64;
    for k in 0..t.len() {
        let e = (-alpha * t[k]).exp();
        let vc_exact = v * (1.0 - e * ((wd * t[k]).cos() + alpha / wd * (wd * t[k]).sin()));
        let i_exact = v / (wd * l) * e * (wd * t[k]).sin();
        worst = worst
            .max((vc[k] - vc_exact).abs())
            .max((i[k] - i_exact).abs());
    }
    assert!(worst < 1e-6, "worst error {worst}");
    // Energy: H = p^2 / 2L + q^2 / 2C, and the power balance closes.
    let hh = col(&h, &rows, "H");
    let p = col(&h, &rows, "L.p");
    let q = col(&h, &rows, "C.q");
    for k in 0..t.len() {
        let exact = p[k] * p[k] / (2.0 * l) + q[k] * q[k] / (2.0 * c);
        assert!(
            (hh[k] - exact).abs() < 1e-12 * (1.0 + exact),
            "H at row {k}"
        );
    }
    let res = col(&h, &rows, "power_residual");
    assert!(res.iter().all(|r| r.abs() < 1e-9), "residual");
    // Units sidecar and figures.
    let units = std::fs::read_to_string(dir.join("trace.json")).unwrap();
    for needle in [
        "\"name\": \"v_C\"",
        "\"unit\": \"V\"",
        "\"unit\": \"J\"",
        "\"unit\": \"Wb\"",
    ] {
        assert!(units.contains(needle), "{needle} missing in {units}");
    }
    for f in ["signals.png", "energy.png", "manifest.json"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
}

#[test]
fn dc_motor_speed_matches_the_closed_form() {
    let (dir, o) = simulate(
        "dc_motor",
        &[
            &example("dc_motor.toml"),
            "--run",
            &example("dc_motor.run.toml"),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let (h, rows) = read_trace(&dir);
    // x = (i, w): x' = A x + B V for t >= t0.
    let (ra, la, kt, j, b, v, t0): (f64, f64, f64, f64, f64, f64, f64) =
        (1.5, 0.01, 0.2, 0.02, 0.001, 12.0, 0.1);
    let a = [[-ra / la, -kt / la], [kt / j, -b / j]];
    let tr = a[0][0] + a[1][1];
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    let disc = (tr * tr - 4.0 * det).sqrt();
    let (l1, l2) = (0.5 * (tr + disc), 0.5 * (tr - disc));
    let w_ss = kt * v / (kt * kt + ra * b);
    let i_ss = b * w_ss / kt;
    // x(t) = x_ss + exp(A tau) (0 - x_ss), with
    // exp(A tau) = (e^{l1 tau} (A - l2 I) - e^{l2 tau} (A - l1 I)) / (l1 - l2).
    let exact = |tau: f64| -> (f64, f64) {
        if tau <= 0.0 {
            return (0.0, 0.0);
        }
        let (e1, e2) = ((l1 * tau).exp(), (l2 * tau).exp());
        let m = |r: usize, c: usize| {
            let id = if r == c { 1.0 } else { 0.0 };
            (e1 * (a[r][c] - l2 * id) - e2 * (a[r][c] - l1 * id)) / (l1 - l2)
        };
        let d = [-i_ss, -w_ss];
        (
            i_ss + m(0, 0) * d[0] + m(0, 1) * d[1],
            w_ss + m(1, 0) * d[0] + m(1, 1) * d[1],
        )
    };
    let t = col(&h, &rows, "t");
    let w = col(&h, &rows, "speed");
    let i = col(&h, &rows, "current");
    for k in 0..t.len() {
        let (ie, we) = exact(t[k] - t0);
        assert!(
            (w[k] - we).abs() < 1e-6 * w_ss,
            "speed at t = {}: {} vs {we}",
            t[k],
            w[k]
        );
        assert!(
            (i[k] - ie).abs() < 1e-6 * 8.0,
            "current at t = {}: {} vs {ie}",
            t[k],
            i[k]
        );
        if t[k] < t0 {
            assert_eq!(w[k], 0.0, "moves before the step");
        }
    }
    assert!((w_ss - 57.831).abs() < 1e-3);
    // The output `angle` is the auxiliary state `angle`: listed once.
    assert_eq!(h.iter().filter(|c| *c == "angle").count(), 1);
}

#[test]
fn quarter_car_rests_at_the_static_deflections_and_crosses_the_bump() {
    // From unloaded springs, gravity settles the car at the closed-form
    // static deflections.
    let (dir, o) = simulate(
        "quarter_car_settle",
        &[
            &example("quarter_car.toml"),
            "--duration",
            "20",
            "--interval",
            "0.1",
            "--input",
            "road_velocity=0",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stdout(&o).contains("not driven"), "{}", stdout(&o));
    let (h, rows) = read_trace(&dir);
    let last = rows.len() - 1;
    let (mb, mw, g, ks, kt) = (300.0, 40.0, 9.81, 20000.0, 200000.0);
    let spring = col(&h, &rows, "spring.q")[last];
    let tyre = col(&h, &rows, "tyre.q")[last];
    let height = col(&h, &rows, "body_height")[last];
    assert!((spring - mb * g / ks).abs() < 1e-7, "spring {spring}");
    assert!((tyre - (mb + mw) * g / kt).abs() < 1e-7, "tyre {tyre}");
    assert!(
        (height + mb * g / ks + (mb + mw) * g / kt).abs() < 1e-7,
        "height {height}"
    );

    // Started there, it stays put until the bump, and is back after it.
    let (dir, o) = simulate(
        "quarter_car_bump",
        &[
            &example("quarter_car.toml"),
            "--run",
            &example("quarter_car.run.toml"),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let (h, rows) = read_trace(&dir);
    let t = col(&h, &rows, "t");
    let zb = col(&h, &rows, "body_height");
    let zr = col(&h, &rows, "road_height");
    for k in 0..t.len() {
        if t[k] <= 1.0 {
            assert!(
                zb[k].abs() < 1e-9,
                "moves before the bump: {} at {}",
                zb[k],
                t[k]
            );
        }
    }
    // The road integrates the table: 0.5 m/s over 0.1 s plus two ramps.
    let peak = zr.iter().fold(0.0f64, |m, v| m.max(*v));
    assert!((peak - 0.075).abs() < 1e-9, "bump height {peak}");
    assert!(zr[zr.len() - 1].abs() < 1e-9);
    assert!(zb.iter().fold(0.0f64, |m, v| m.max(*v)) > 0.05);
    assert!(zb[zb.len() - 1].abs() < 2e-3);
    let res = col(&h, &rows, "power_residual");
    assert!(res.iter().all(|r| r.abs() < 1e-8));
}

#[test]
fn the_three_integrators_agree_on_the_rlc() {
    let mut finals = Vec::new();
    for (k, step) in [("rk4", "1e-4"), ("dopri5", "1e-3"), ("implicit", "1e-3")] {
        let (dir, o) = simulate(
            &format!("rlc_{k}"),
            &[
                &example("rlc.toml"),
                "--integrator",
                k,
                "--step",
                step,
                "--duration",
                "1",
            ],
        );
        assert!(o.status.success(), "{k}: {}", stderr(&o));
        assert!(stdout(&o).contains(&format!("with {k}")), "{}", stdout(&o));
        let (h, rows) = read_trace(&dir);
        finals.push(col(&h, &rows, "v_C")[rows.len() - 1]);
    }
    let (r, l, c) = (1.0f64, 0.5f64, 0.02f64);
    let alpha = r / (2.0 * l);
    let wd = (1.0 / (l * c) - alpha * alpha).sqrt();
    let exact = 12.0 * (1.0 - (-alpha).exp() * (wd.cos() + alpha / wd * wd.sin()));
    for v in finals {
        assert!((v - exact).abs() < 1e-3, "{v} vs {exact}");
    }
}

#[test]
fn initial_states_and_constant_inputs_from_flags() {
    // A spinning rotor, no supply: --init sets load.p, the energy decays.
    let (dir, o) = simulate(
        "dc_init",
        &[
            &example("dc_motor.toml"),
            "--init",
            "load.p=0.4",
            "--duration",
            "0.5",
            "--integrator",
            "rk4",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("input `voltage` is not driven"),
        "{}",
        stdout(&o)
    );
    let (h, rows) = read_trace(&dir);
    assert_eq!(col(&h, &rows, "load.p")[0], 0.4);
    assert_eq!(col(&h, &rows, "speed")[0], 0.4 / 0.02);
    let hh = col(&h, &rows, "H");
    assert!(
        hh.windows(2).all(|w| w[1] <= w[0] + 1e-12),
        "energy must not grow"
    );
}

#[test]
fn bad_flags_and_run_files_name_what_is_wrong() {
    let rlc = example("rlc.toml");
    let dc = example("dc_motor.toml");
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec![&dc, "--input", "torque=1"],
            vec!["inputs.torque", "voltage"],
        ),
        (
            vec![&dc, "--input", "voltage"],
            vec!["--input", "NAME=VALUE"],
        ),
        (
            vec![&dc, "--input", "voltage=nan"],
            vec!["--input", "finite"],
        ),
        (
            vec![&rlc, "--init", "C.x=1"],
            vec!["initial.C.x", "L.p, C.q"],
        ),
        (vec![&rlc, "--duration=-1"], vec!["--duration", "> 0"]),
        (vec![&rlc, "--step", "0"], vec!["--step"]),
        (
            vec!["/nonexistent/model.toml"],
            vec!["/nonexistent/model.toml"],
        ),
        (
            vec![&rlc, "--run", "/nonexistent/run.toml"],
            vec!["/nonexistent/run.toml", "cannot read"],
        ),
    ];
    for (args, needles) in cases {
        let (_, o) = simulate("bad", &args);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let e = stderr(&o);
        for n in needles {
            assert!(e.contains(n), "{args:?}: `{n}` missing in {e}");
        }
        assert!(!e.contains("panicked"), "{e}");
    }
}

#[test]
fn run_file_errors_name_file_key_and_line() {
    let dir = scratch("runfiles");
    std::fs::create_dir_all(&dir).unwrap();
    let dc = example("dc_motor.toml");
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    std::fs::write(dir.join("table.csv"), "t,v\n0,0\n1,12\n1,13\n").unwrap();
    let cases = [
        (
            write("unknown_key.toml", "[sim]\nduration = 1.0\nsteps = 3\n"),
            vec!["unknown_key.toml", "line 3", "steps"],
        ),
        (
            write(
                "bad_kind.toml",
                "[inputs]\nvoltage = { kind = \"square\", at = 1.0 }\n",
            ),
            vec!["bad_kind.toml", "inputs.voltage.kind", "\"square\""],
        ),
        (
            write(
                "bad_key.toml",
                "[inputs]\nvoltage = { kind = \"step\", at = 1.0, after = 2.0, when = 3 }\n",
            ),
            vec!["inputs.voltage.when", "at, before, after"],
        ),
        (
            write(
                "negative.toml",
                "[inputs]\nvoltage = { kind = \"ramp\", duration = -1.0, to = 2.0 }\n",
            ),
            vec!["inputs.voltage.duration", "> 0"],
        ),
        (
            write("integrator.toml", "[sim]\nintegrator = \"euler\"\n"),
            vec!["sim.integrator", "\"euler\""],
        ),
        (
            write(
                "table.toml",
                "[inputs]\nvoltage = { kind = \"table\", file = \"table.csv\", column = \"v\" }\n",
            ),
            vec![
                "table.toml",
                "inputs.voltage",
                "table.csv",
                "row 4",
                "column `t` (1)",
            ],
        ),
        (
            write(
                "nocol.toml",
                "[inputs]\nvoltage = { kind = \"table\", file = \"table.csv\", column = \"u\" }\n",
            ),
            vec!["table.csv", "no column `u`", "t, v"],
        ),
        (
            write("plot.toml", "[output]\nplot = [\"torque\"]\n"),
            vec!["plot.toml", "output.plot", "torque"],
        ),
        (
            write(
                "tick.toml",
                "[sim]\ntick = 0.003\n[output]\ninterval = 0.01\n",
            ),
            vec!["output.interval", "multiple of the tick"],
        ),
    ];
    for (file, needles) in cases {
        let (_, o) = simulate("bad_run", &[&dc, "--run", &file, "--duration", "0.1"]);
        assert_eq!(o.status.code(), Some(1), "{file} succeeded");
        let e = stderr(&o);
        for n in needles {
            assert!(e.contains(n), "{file}: `{n}` missing in {e}");
        }
    }
}

#[test]
fn a_non_empty_output_folder_needs_force() {
    let rlc = example("rlc.toml");
    let (dir, o) = simulate("force", &[&rlc, "--duration", "0.1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let dirs = dir.display().to_string();
    let again = bondsim(&["simulate", &rlc, "--duration", "0.1", "--out", &dirs]);
    assert_eq!(again.status.code(), Some(1));
    assert!(stderr(&again).contains("--force"), "{}", stderr(&again));
    let forced = bondsim(&[
        "simulate",
        &rlc,
        "--duration",
        "0.1",
        "--out",
        &dirs,
        "--force",
    ]);
    assert!(forced.status.success(), "{}", stderr(&forced));
}

/// A fresh, empty folder under the target directory.
fn scratch(name: &str) -> std::path::PathBuf {
    scratch_in("simulate", name)
}

/// An initial state too large for the model (issue 9, session 5): before,
/// "state became non-finite at t = 0 s", without the state or its value.
/// With `L.p` = 1e308 Wb the current L.p / L (L = 0.5 H) is 2e308, beyond
/// the largest f64, before any step.
#[test]
fn an_initial_state_too_large_is_named_with_its_value() {
    let rlc = example("rlc.toml");
    for integrator in ["dopri5", "rk4", "implicit"] {
        let (_, o) = simulate(
            "huge_init",
            &[
                &rlc,
                "--init",
                "L.p=1e308",
                "--integrator",
                integrator,
                "--duration",
                "0.1",
            ],
        );
        assert_eq!(o.status.code(), Some(1), "{integrator}");
        assert_eq!(
            stderr(&o).trim_end(),
            format!(
                "error: {rlc} (`initial.L.p` from command line): the simulation failed: \
                 the initial state `L.p` = 1e308 Wb is too large for the model to evaluate: \
                 a quantity computed from it (a flow p / m, an effort q / C or k q, a power) \
                 exceeds the largest floating-point number (1.8e308), so the derivatives are \
                 not finite before the first step (d(L.p)/dt = -inf at t = 0 s; with `L.p` = 0 \
                 they are); start from a smaller initial value of `L.p`"
            ),
            "{integrator}"
        );
    }
    // From a run file, named with its key; two huge values at once.
    let dir = scratch("huge_init_run");
    std::fs::create_dir_all(&dir).unwrap();
    let run = dir.join("run.toml");
    std::fs::write(
        &run,
        "[sim]\nduration = 0.1\n[initial]\n\"L.p\" = -1e308\n\"C.q\" = 1e308\n",
    )
    .unwrap();
    let run = run.display().to_string();
    let (_, o) = simulate("huge_init", &[&rlc, "--run", &run]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.starts_with(&format!(
            "error: {rlc} (initial values from {run}): the simulation failed: the initial state \
             (`L.p` = -1e308, `C.q` = 1e308) is too large for the model to evaluate"
        )),
        "{e}"
    );
    // Large but evaluable: runs.
    let (_, o) = simulate(
        "huge_init",
        &[&rlc, "--init", "L.p=1e100", "--duration", "0.1"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // Its energy p^2 / 2L overflows at 1e200: the power balance says so
    // (before: "max |...| = 0.000e0 W", NaN skipped by the maximum).
    let (_, o) = simulate(
        "huge_init",
        &[&rlc, "--init", "L.p=1e200", "--duration", "0.1"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("power balance: not finite from t = 0 s (the stored energy H"),
        "{}",
        stdout(&o)
    );
}
