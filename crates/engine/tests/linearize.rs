//! Linearisation of the example models against A, B, C, D written by hand
//! from their physics (the comments give each row), modes against the
//! closed-form second-order values, and the frequency response against the
//! transfer function evaluated directly.

use std::f64::consts::PI;

use bondsim_engine::{LinearModel, LinearizeError, Model};
use nalgebra::{Complex, DMatrix};

fn example(name: &str) -> Model {
    let path = format!("{}/../../examples/{name}", env!("CARGO_MANIFEST_DIR"));
    Model::from_toml_file(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// Every entry within 1e-9 relative (1e-9 absolute for entries below 1).
fn assert_close(what: &str, got: &DMatrix<f64>, want: &[f64]) {
    let want = DMatrix::from_row_slice(got.nrows(), got.ncols(), want);
    for i in 0..got.nrows() {
        for j in 0..got.ncols() {
            let (g, w) = (got[(i, j)], want[(i, j)]);
            assert!(
                (g - w).abs() <= 1e-9 * w.abs().max(1.0),
                "{what}[{i},{j}] = {g}, expected {w}\n{got}"
            );
        }
    }
}

#[test]
fn rlc_matrices_are_the_hand_derived_ones() {
    let (r, l, c) = (1.0, 0.5, 0.02);
    let m = example("rlc.toml");
    let lin = m.linearize(0.0, &[0.0, 0.0], &[]).unwrap();
    // p' = V - R p/L - q/C ; q' = p/L.
    assert_close("A", &lin.a, &[-r / l, -1.0 / c, 1.0 / l, 0.0]);
    assert_eq!(lin.b.shape(), (2, 0));
    // i = p/L ; v_C = q/C.
    assert_close("C", &lin.c, &[1.0 / l, 0.0, 0.0, 1.0 / c]);
    assert_eq!(lin.dx0, [12.0, 0.0]);
    // One underdamped mode: wn = 1/sqrt(LC), zeta = R/2 sqrt(C/L).
    let modes = lin.modes();
    assert_eq!(modes.len(), 1);
    let wn = 1.0 / (l * c).sqrt();
    assert!((modes[0].frequency_hz - wn / (2.0 * PI)).abs() < 1e-12 * wn);
    let zeta = r / 2.0 * (c / l).sqrt();
    assert!((modes[0].damping_ratio.unwrap() - zeta).abs() < 1e-12);
    // Both states take part equally in the LC exchange.
    assert_eq!(modes[0].dominant.len(), 2);
}

#[test]
fn dc_motor_matrices_are_the_hand_derived_ones() {
    let (ra, la, kt, b) = (1.5, 0.01, 0.2, 0.001);
    let j = 0.005 + 0.015;
    let m = example("dc_motor.toml");
    // Away from zero, to show nothing depends on the point.
    let lin = m.linearize(0.3, &[0.01, 0.2, 1.0], &[6.0]).unwrap();
    // lambda' = V - Ra lambda/La - kt h/J ; h' = kt lambda/La - b h/J ;
    // angle' = h/J.
    assert_close(
        "A",
        &lin.a,
        &[
            -ra / la,
            -kt / j,
            0.0,
            kt / la,
            -b / j,
            0.0,
            0.0,
            1.0 / j,
            0.0,
        ],
    );
    assert_close("B", &lin.b, &[1.0, 0.0, 0.0]);
    // speed = h/J ; current = lambda/La ; angle.
    #[rustfmt::skip]
    let cm = [
        0.0, 1.0 / j, 0.0,
        1.0 / la, 0.0, 0.0,
        0.0, 0.0, 1.0,
    ];
    assert_close("C", &lin.c, &cm);
    assert_close("D", &lin.d, &[0.0, 0.0, 0.0]);
    // The response of the angle to the voltage against the transfer
    // function kt / (s ((La s + Ra)(J s + b) + kt^2)).
    let f = [0.05, 1.0, 20.0, 300.0];
    let g = lin.frequency_response(0, 2, &f).unwrap();
    for (fi, gi) in f.iter().zip(&g) {
        let s = Complex::new(0.0, 2.0 * PI * fi);
        let want = kt / (s * ((s * la + ra) * (s * j + b) + kt * kt));
        assert!(
            (gi - want).norm() < 1e-12 * want.norm(),
            "{fi}: {gi} vs {want}"
        );
    }
}

#[test]
fn quarter_car_matrices_are_the_hand_derived_ones_at_static_equilibrium() {
    let (g, mb, mw, ks, c, kt) = (9.81, 300.0, 40.0, 20000.0, 1500.0, 200000.0);
    let m = example("quarter_car.toml");
    // Springs compressed by the static loads: the tyre (unilateral, a
    // nonlinear law object) is in contact, where its slope is kt.
    let x0 = [0.0, 0.0, mb * g / ks, (mb + mw) * g / kt, 0.0, 0.0];
    let lin = m.linearize(0.0, &x0, &[0.0]).unwrap();
    // It is an equilibrium.
    for d in &lin.dx0 {
        assert!(d.abs() < 1e-9, "{:?}", lin.dx0);
    }
    // pb' = ks qs + c (pw/mw - pb/mb) - mb g
    // pw' = kt qt - ks qs - c (pw/mw - pb/mb) - mw g
    // qs' = pw/mw - pb/mb ; qt' = v_road - pw/mw
    // body_height' = pb/mb ; road_height' = v_road
    #[rustfmt::skip]
    let a = [
        -c / mb,  c / mw,  ks,  0.0, 0.0, 0.0,
         c / mb, -c / mw, -ks,  kt,  0.0, 0.0,
        -1.0 / mb, 1.0 / mw, 0.0, 0.0, 0.0, 0.0,
         0.0, -1.0 / mw, 0.0, 0.0, 0.0, 0.0,
         1.0 / mb, 0.0, 0.0, 0.0, 0.0, 0.0,
         0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    ];
    assert_close("A", &lin.a, &a);
    assert_close("B", &lin.b, &[0.0, 0.0, 0.0, 1.0, 0.0, 1.0]);
    // body_velocity = pb/mb ; suspension_force = ks qs + c (pw/mw - pb/mb) ;
    // body_height.
    #[rustfmt::skip]
    let cm = [
        1.0 / mb, 0.0, 0.0, 0.0, 0.0, 0.0,
        -c / mb, c / mw, ks, 0.0, 0.0, 0.0,
        0.0, 0.0, 0.0, 0.0, 1.0, 0.0,
    ];
    assert_close("C", &lin.c, &cm);
    assert_close("D", &lin.d, &[0.0, 0.0, 0.0]);
    // Wheel hop is dominated by the wheel momentum and tyre compression.
    let modes = lin.modes();
    let hop = modes
        .iter()
        .max_by(|p, q| p.frequency_hz.total_cmp(&q.frequency_hz))
        .unwrap();
    let names: Vec<&str> = hop
        .dominant
        .iter()
        .map(|k| lin.states[*k].name.as_str())
        .collect();
    assert!(
        names.contains(&"wheel.p") && names.contains(&"tyre.q"),
        "{names:?}"
    );
    assert!((hop.frequency_hz - ((ks + kt) / mw).sqrt() / (2.0 * PI)).abs() < 0.5);
    // Two integrators, body height and road height: one mode at zero with
    // multiplicity 2, whose eigenvectors are the two height states.
    let zero: Vec<_> = modes.iter().filter(|m| m.damping_ratio.is_none()).collect();
    assert_eq!(zero.len(), 1);
    assert_eq!(zero[0].multiplicity, 2);
    let mut names: Vec<&str> = zero[0]
        .dominant
        .iter()
        .map(|k| lin.states[*k].name.as_str())
        .collect();
    names.sort();
    assert_eq!(names, ["body_height", "road_height"]);
}

#[test]
fn eigenvalues_match_the_characteristic_polynomial_of_the_rlc() {
    let m = example("rlc.toml");
    let lin = m.linearize(0.0, &[0.0, 0.0], &[]).unwrap();
    // s^2 + (R/L) s + 1/(LC) = 0.
    let (r, l, c): (f64, f64, f64) = (1.0, 0.5, 0.02);
    let disc = Complex::new((r / l).powi(2) - 4.0 / (l * c), 0.0).sqrt();
    let want = [(-r / l - disc) / 2.0, (-r / l + disc) / 2.0];
    let got = lin.eigenvalues();
    assert_eq!(got.len(), 2);
    for w in want {
        assert!(got.iter().any(|g| (g - w).norm() < 1e-12), "{got:?} vs {w}");
    }
}

#[test]
fn bad_operating_points_are_errors() {
    let m = example("dc_motor.toml");
    assert!(matches!(
        m.linearize(0.0, &[0.0; 2], &[0.0]),
        Err(LinearizeError::WrongLength { what: "state", .. })
    ));
    assert!(matches!(
        m.linearize(0.0, &[0.0; 3], &[]),
        Err(LinearizeError::WrongLength { what: "input", .. })
    ));
    let e = m.linearize(0.0, &[0.0, f64::NAN, 0.0], &[0.0]).unwrap_err();
    assert!(e.to_string().contains("load.p"), "{e}");
    let e = m.linearize(0.0, &[0.0; 3], &[f64::INFINITY]).unwrap_err();
    assert!(e.to_string().contains("voltage"), "{e}");
    let lin: LinearModel = m.linearize(0.0, &[0.0; 3], &[0.0]).unwrap();
    assert!(lin.frequency_response(0, 5, &[1.0]).is_err());
}
