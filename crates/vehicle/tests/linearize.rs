//! The vehicle linearised about straight running at 12.5 m/s: body modes,
//! wheel hop, and the lateral (sideslip/yaw) pair against the linear
//! bicycle model, whose cornering stiffnesses come from the vehicle's own
//! tyre parameters and normal loads. See docs/model-format.md
//! ("Linearisation") for what is compared and why the tolerances are what
//! they are.

use std::f64::consts::PI;

use bondsim_engine::{LinearModel, Mode};
use bondsim_vehicle::linear::BicycleModel;
use bondsim_vehicle::params::{AttitudeCoupling, VehicleParams};
use bondsim_vehicle::{Corner, Vehicle};
use nalgebra::Matrix2;

const SPEED: f64 = 12.5;

fn car() -> Vehicle {
    Vehicle::new(VehicleParams::default()).unwrap()
}

fn names(lin: &LinearModel, m: &Mode) -> Vec<String> {
    m.dominant
        .iter()
        .map(|k| lin.states[*k].name.clone())
        .collect()
}

/// The mode whose dominant states include all of `want`.
fn mode_with<'a>(lin: &LinearModel, modes: &'a [Mode], want: &[&str]) -> Vec<&'a Mode> {
    modes
        .iter()
        .filter(|m| {
            let n = names(lin, m);
            want.iter().all(|w| n.iter().any(|s| s == w))
        })
        .collect()
}

#[test]
fn lateral_block_is_the_bicycle_model_plus_the_yaw_damping_of_longitudinal_slip() {
    let car = car();
    let p = car.params().clone();
    let lin = car.linearize_straight(SPEED).unwrap();
    let bike = BicycleModel::from_linearisation(&car, &lin).unwrap();
    // At the static state every tyre carries its nominal load, so each axle
    // has cornering stiffness 2 C_alpha.
    let axle = p.tyre.cornering_stiffness_per_axle;
    assert!((bike.front_cornering_stiffness - axle).abs() < 1e-9 * axle);
    assert!((bike.rear_cornering_stiffness - axle).abs() < 1e-9 * axle);
    // The (v, r) block of the vehicle's A: the states are momenta m v and
    // Iz r, so v' = A_yy v + A_yr Iz/m r and r' = A_ry m/Iz v + A_rr r.
    let iy = car.state_index("body.mass_y.p").unwrap();
    let ir = car.state_index("body.yaw_inertia.p").unwrap();
    let (m, iz) = (p.body.mass, p.body.yaw_inertia);
    let a = &lin.a;
    let block = Matrix2::new(
        a[(iy, iy)],
        a[(iy, ir)] * iz / m,
        a[(ir, iy)] * m / iz,
        a[(ir, ir)],
    );
    let want = bike.matrix();
    // Three entries are the bicycle's exactly.
    for (i, j) in [(0, 0), (0, 1), (1, 0)] {
        let (g, w) = (block[(i, j)], want[(i, j)]);
        assert!((g - w).abs() < 1e-9 * w.abs(), "[{i},{j}] {g} vs {w}");
    }
    // The yaw-rate entry has one more term: a yaw rate r changes the ground
    // speed of a wheel at lateral offset y = +-w/2 by -y r, so with the wheel
    // spin held the longitudinal slip changes by -y r / U and the force
    // Sl N s gives the yaw moment -sum Sl N y^2 r / U.
    let half_track = p.body.track / 2.0;
    let sl = p.tyre.slip_slope;
    let yaw_damping: f64 = Corner::ALL
        .iter()
        .map(|c| {
            let n = if c.is_front() {
                p.nominal_load_front()
            } else {
                p.nominal_load_rear()
            };
            sl * n * half_track * half_track / (iz * SPEED)
        })
        .sum();
    let w = want[(1, 1)] - yaw_damping;
    assert!(
        (block[(1, 1)] - w).abs() < 1e-9 * w.abs(),
        "{} vs {w}",
        block[(1, 1)]
    );
}

#[test]
fn lateral_pair_is_near_the_bicycle_model() {
    let car = car();
    let lin = car.linearize_straight(SPEED).unwrap();
    let modes = lin.modes();
    let lateral = mode_with(&lin, &modes, &["body.mass_y.p", "body.yaw_inertia.p"]);
    assert_eq!(lateral.len(), 1, "{modes:#?}");
    let lat = lateral[0];
    let bike = BicycleModel::from_linearisation(&car, &lin).unwrap();
    let [_, b] = bike.eigenvalues();
    let (bn, bz) = (b.norm(), -b.re / b.norm());
    let (vn, vz) = (lat.eigenvalue.norm(), lat.damping_ratio.unwrap());
    eprintln!(
        "lateral pair: vehicle {:.4} (wn {vn:.3} rad/s, zeta {vz:.4}); bicycle {b:.4} (wn {bn:.3} rad/s, zeta {bz:.4})",
        lat.eigenvalue
    );
    // Measured with Table 1: vehicle -9.50 +- 3.59i, bicycle -7.68 +- 3.21i.
    // The damping ratios agree to 0.02; the vehicle's natural frequency is
    // 22 % higher, from the yaw damping of longitudinal slip (see the test
    // above) and the coupling with roll (roll momentum takes part with a
    // share of about 0.16), neither of which the bicycle model has.
    assert!((vz - bz).abs() < 0.03, "zeta {vz} vs {bz}");
    assert!(vn > bn && vn < 1.3 * bn, "wn {vn} vs {bn}");
    // Both are damped oscillations, at a similar damped frequency.
    assert!(lat.eigenvalue.im > 0.0 && b.im > 0.0);
    assert!((lat.eigenvalue.im - b.im).abs() < 0.2 * b.im);
}

#[test]
fn body_modes_and_wheel_hop_at_12_5_m_per_s() {
    let car = car();
    let p = car.params().clone();
    let lin = car.linearize_straight(SPEED).unwrap();
    let modes = lin.modes();
    // Four wheel-hop modes near the quarter-car wheel frequency
    // sqrt((ks + kt) / mu) / 2 pi, each dominated by unsprung momenta and
    // tyre compressions.
    let f_hop = ((p.suspension.stiffness + p.wheel.tyre_stiffness) / p.wheel.unsprung_mass).sqrt()
        / (2.0 * PI);
    let hop: Vec<&Mode> = modes
        .iter()
        .filter(|m| {
            names(&lin, m)
                .iter()
                .any(|n| n.ends_with("unsprung_mass.p"))
        })
        .collect();
    assert_eq!(hop.len(), 4, "{modes:#?}");
    for m in &hop {
        assert!(
            (m.frequency_hz - f_hop).abs() < 0.3,
            "{} vs {f_hop}",
            m.frequency_hz
        );
        let z = m.damping_ratio.unwrap();
        assert!(z > 0.05 && z < 0.2, "{z}");
    }
    // Three body modes (heave, roll, pitch) between 0.7 and 1.7 Hz, each
    // dominated by body momenta and spring compressions.
    let body: Vec<&Mode> = modes
        .iter()
        .filter(|m| m.frequency_hz > 0.7 && m.frequency_hz < 1.4)
        .collect();
    assert_eq!(body.len(), 3, "{modes:#?}");
    for m in &body {
        let n = names(&lin, m);
        assert!(
            n.iter().any(|s| s == "body.mass_z.p"
                || s == "body.roll_inertia.p"
                || s == "body.pitch_inertia.p"),
            "{n:?}"
        );
    }
    // Roll dominates one of them (it also takes part in the lateral pair).
    let roll = mode_with(&lin, &modes, &["body.roll_inertia.p"]);
    assert_eq!(roll.iter().filter(|m| m.frequency_hz < 1.4).count(), 1);
    // Nine integrators: x, y, heading, roll and pitch angles, hand-wheel
    // angle, steer angle, steering-motor angle, and the forward momentum
    // (no drag or rolling resistance).
    let zero = modes.iter().find(|m| m.damping_ratio.is_none()).unwrap();
    assert_eq!(zero.multiplicity, 9);
    let zeros: Vec<String> = zero
        .participation
        .iter()
        .filter(|(_, s)| *s > 0.01)
        .map(|(k, _)| lin.states[*k].name.clone())
        .collect();
    // Their eigenvectors: the integrators nothing reads back (heading,
    // steering-motor angle and forward momentum sit in Jordan chains behind
    // them, so they have no eigenvectors of their own).
    for n in ["trajectory.x", "trajectory.y", "steering.handwheel_angle"] {
        assert!(zeros.iter().any(|z| z == n), "{n}: {zeros:?}");
    }
}

/// The linearised pitch mode at 12.5 m/s (the oscillation between 0.7 and
/// 1.7 Hz in which the pitch momentum takes the largest part), and the
/// growth rate of the same oscillation in the nonlinear model: the model
/// is started on the real part of the mode's eigenvector (found by inverse
/// iteration, scaled to a pitch momentum of 1 kg m^2/s) and integrated by
/// RK4 at 1 ms; a least-squares line through the logarithms of the peaks
/// of |pitch momentum| gives the envelope's rate. Returns (eigenvalue,
/// simulated rate).
fn pitch_mode_and_simulated_rate(car: &Vehicle) -> (nalgebra::Complex<f64>, f64) {
    use nalgebra::{Complex, DMatrix, DVector};
    let lin = car.linearize_straight(SPEED).unwrap();
    let modes = lin.modes();
    let k = car.state_index("body.pitch_inertia.p").unwrap();
    let pitch = modes
        .iter()
        .filter(|m| m.frequency_hz > 0.7 && m.frequency_hz < 1.7)
        .max_by(|a, b| {
            let share = |m: &Mode| {
                m.participation
                    .iter()
                    .find(|(i, _)| *i == k)
                    .map_or(0.0, |s| s.1)
            };
            share(a).total_cmp(&share(b))
        })
        .unwrap();
    let lambda = pitch.eigenvalue;
    // Inverse iteration on A - (lambda + small) I for the eigenvector.
    let n = lin.a.nrows();
    let shift = lambda + Complex::new(1e-7, 1e-7);
    let shifted = DMatrix::from_fn(n, n, |i, j| {
        Complex::new(lin.a[(i, j)], 0.0)
            - if i == j {
                shift
            } else {
                Complex::new(0.0, 0.0)
            }
    })
    .lu();
    let mut z = DVector::from_element(n, Complex::new(1.0, 0.0));
    for _ in 0..4 {
        z = shifted.solve(&z).unwrap();
        z /= Complex::new(z.norm(), 0.0);
    }
    // Phase the vector so that its pitch-momentum entry is real, 1.
    let z = &z / z[k];
    let (mut x, u) = car.straight_running(SPEED);
    for i in 0..n {
        x[i] += z[i].re;
    }
    let mut ev = car.evaluator();
    let h = 1e-3;
    let mut k1 = vec![0.0; n];
    let mut k2 = vec![0.0; n];
    let mut k3 = vec![0.0; n];
    let mut k4 = vec![0.0; n];
    let mut tmp = vec![0.0; n];
    let mut trace = Vec::new();
    for step in 0..8_000 {
        trace.push((step as f64 * h, x[k]));
        ev.derivatives(0.0, &x, &u, &mut k1);
        for i in 0..n {
            tmp[i] = x[i] + 0.5 * h * k1[i];
        }
        ev.derivatives(0.0, &tmp, &u, &mut k2);
        for i in 0..n {
            tmp[i] = x[i] + 0.5 * h * k2[i];
        }
        ev.derivatives(0.0, &tmp, &u, &mut k3);
        for i in 0..n {
            tmp[i] = x[i] + h * k3[i];
        }
        ev.derivatives(0.0, &tmp, &u, &mut k4);
        for i in 0..n {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    let peaks: Vec<(f64, f64)> = trace
        .windows(3)
        .filter(|w| w[0].0 > 0.5 && w[1].1.abs() > w[0].1.abs() && w[1].1.abs() >= w[2].1.abs())
        .map(|w| (w[1].0, w[1].1.abs().ln()))
        .collect();
    assert!(peaks.len() >= 10, "{peaks:?}");
    let nf = peaks.len() as f64;
    let (mt, ml) = (
        peaks.iter().map(|p| p.0).sum::<f64>() / nf,
        peaks.iter().map(|p| p.1).sum::<f64>() / nf,
    );
    let slope = peaks.iter().map(|p| (p.0 - mt) * (p.1 - ml)).sum::<f64>()
        / peaks.iter().map(|p| (p.0 - mt).powi(2)).sum::<f64>();
    eprintln!(
        "pitch mode {lambda:.4}: real part {:.4} 1/s; simulated envelope {slope:.4} 1/s",
        lambda.re
    );
    (lambda, slope)
}

/// The default (consistent attitude coupling): a pitch disturbance at 12.5
/// m/s decays, at the rate of the linearised pitch mode (-0.7230 1/s, to 1
/// %), and the mode is the half car's pitch pair (-0.727 +- 7.053i; see
/// tests/attitude.rs) within 0.01 1/s.
#[test]
fn pitch_disturbance_decays_at_the_rate_of_the_linearised_pitch_mode() {
    let (lambda, slope) = pitch_mode_and_simulated_rate(&car());
    assert!(lambda.re < -0.7 && lambda.re > -0.74, "{lambda}");
    assert!((lambda.im - 7.03).abs() < 0.05, "{lambda}");
    assert!(slope < 0.0, "the pitch oscillation must decay: {slope}");
    assert!(
        (slope - lambda.re).abs() < 0.01 * lambda.re.abs(),
        "{slope} vs {lambda}"
    );
}

/// The paper's coupling (`body.attitude_coupling = "paper"`): the same
/// disturbance grows, at the real part of its unstable pitch mode (0.2848
/// +- 7.7858i at 12.5 m/s; see docs/model-format.md), to 1 %.
#[test]
fn paper_coupling_pitch_disturbance_grows_at_the_rate_of_its_unstable_mode() {
    let mut p = VehicleParams::default();
    p.body.attitude_coupling = AttitudeCoupling::Paper;
    let (lambda, slope) = pitch_mode_and_simulated_rate(&Vehicle::new(p).unwrap());
    assert!((lambda.re - 0.2848).abs() < 1e-3, "{lambda}");
    assert!((lambda.im - 7.7858).abs() < 1e-3, "{lambda}");
    assert!(
        (slope - lambda.re).abs() < 0.01 * lambda.re,
        "{slope} vs {lambda}"
    );
}

#[test]
fn at_rest_every_oscillation_is_damped_and_there_is_no_bicycle() {
    let car = car();
    let lin = car.linearize_straight(0.0).unwrap();
    for m in lin.modes() {
        if let Some(z) = m.damping_ratio {
            assert!(z > 0.0, "{m:?}");
        }
    }
    assert!(BicycleModel::from_linearisation(&car, &lin).is_none());
}
