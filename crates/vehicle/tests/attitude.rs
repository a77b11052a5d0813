//! The body's heave, pitch and roll modes against an independently built
//! seven-degree-of-freedom ride model, at 0, 12.5, 20 and 30 m/s, for both
//! attitude couplings (`body.attitude_coupling`; docs/vehicle-model.md,
//! "Attitude coupling").
//!
//! The ride model is written here from the parameters alone (no bond
//! graph): body heave z, roll phi and pitch theta (ISO 8855: x forward,
//! y left, z up, theta positive nose down), four unsprung heights, springs
//! ks and dampers bs between the body corner (z + y phi - x theta) and the
//! unsprung mass, tyre springs kt on a flat road. Written in earth-vertical
//! coordinates it has no forward speed in it at all, so a vehicle whose
//! attitude kinematics are consistent must have its body modes whatever the
//! speed.

use bondsim_vehicle::Vehicle;
use bondsim_vehicle::fragments::FragmentOptions;
use bondsim_vehicle::params::{AttitudeCoupling, VehicleParams};
use nalgebra::{Complex, DMatrix};

const SPEEDS: [f64; 4] = [0.0, 12.5, 20.0, 30.0];

/// The oscillatory eigenvalues (positive imaginary part, sorted by
/// frequency) of a linear mass-spring-damper system: coordinates with
/// `mass`, and springs (stiffness, damping, elongation gradient g: the
/// spring's elongation is g . q).
fn oscillator_eigenvalues(mass: &[f64], springs: &[(f64, f64, Vec<f64>)]) -> Vec<Complex<f64>> {
    let n = mass.len();
    let mut k = DMatrix::<f64>::zeros(n, n);
    let mut c = DMatrix::<f64>::zeros(n, n);
    for (ks, bs, g) in springs {
        for r in 0..n {
            for s in 0..n {
                k[(r, s)] += ks * g[r] * g[s];
                c[(r, s)] += bs * g[r] * g[s];
            }
        }
    }
    let mut a = DMatrix::<f64>::zeros(2 * n, 2 * n);
    for r in 0..n {
        a[(r, n + r)] = 1.0;
        for s in 0..n {
            a[(n + r, s)] = -k[(r, s)] / mass[r];
            a[(n + r, n + s)] = -c[(r, s)] / mass[r];
        }
    }
    let mut ev: Vec<Complex<f64>> = a
        .complex_eigenvalues()
        .iter()
        .copied()
        .filter(|l| l.im > 1e-6)
        .collect();
    ev.sort_by(|x, y| x.im.total_cmp(&y.im));
    assert_eq!(ev.len(), n, "{ev:?}");
    ev
}

/// The half car of the symmetric (heave-pitch) motions: body heave z and
/// pitch theta, one unsprung height per axle (both wheels together: 2 mu,
/// 2 ks, 2 bs, 2 kt). Its two body modes, slower first.
fn half_car(p: &VehicleParams) -> [Complex<f64>; 2] {
    let b = &p.body;
    let (ks, bs) = (2.0 * p.suspension.stiffness, 2.0 * p.suspension.damping);
    let (mu, kt) = (2.0 * p.wheel.unsprung_mass, 2.0 * p.wheel.tyre_stiffness);
    let (a, r) = (b.cg_to_front_axle, b.cg_to_rear_axle);
    // q = (z, theta, z_front, z_rear); the body point at x moves up by
    // z - x theta, so a spring's elongation is z_axle - z + x theta.
    let ev = oscillator_eigenvalues(
        &[b.mass, b.pitch_inertia, mu, mu],
        &[
            (ks, bs, vec![-1.0, a, 1.0, 0.0]),
            (ks, bs, vec![-1.0, -r, 0.0, 1.0]),
            (kt, 0.0, vec![0.0, 0.0, 1.0, 0.0]),
            (kt, 0.0, vec![0.0, 0.0, 0.0, 1.0]),
        ],
    );
    [ev[0], ev[1]]
}

/// The roll car of the antisymmetric motions: body roll phi, one
/// antisymmetric unsprung height per axle (left up, right down). Its body
/// mode.
fn roll_car(p: &VehicleParams) -> Complex<f64> {
    let b = &p.body;
    let (ks, bs) = (2.0 * p.suspension.stiffness, 2.0 * p.suspension.damping);
    let (mu, kt) = (2.0 * p.wheel.unsprung_mass, 2.0 * p.wheel.tyre_stiffness);
    let y = b.track / 2.0;
    // The left body corner moves up by y phi.
    let ev = oscillator_eigenvalues(
        &[b.roll_inertia, mu, mu],
        &[
            (ks, bs, vec![-y, 1.0, 0.0]),
            (ks, bs, vec![-y, 0.0, 1.0]),
            (kt, 0.0, vec![0.0, 1.0, 0.0]),
            (kt, 0.0, vec![0.0, 0.0, 1.0]),
        ],
    );
    ev[0]
}

/// The eigenvalue (positive imaginary part) of the vehicle's mode in which
/// the roll momentum dominates most, between 0.5 and 1.5 Hz.
fn roll_mode(car: &Vehicle, speed: f64) -> Complex<f64> {
    let lin = car.linearize_straight(speed).unwrap();
    let k = car.state_index("body.roll_inertia.p").unwrap();
    lin.modes()
        .into_iter()
        .filter(|m| m.frequency_hz > 0.5 && m.frequency_hz < 1.5)
        .max_by(|a, b| {
            let share = |m: &bondsim_engine::Mode| {
                m.participation
                    .iter()
                    .find(|(i, _)| *i == k)
                    .map_or(0.0, |s| s.1)
            };
            share(a).total_cmp(&share(b))
        })
        .unwrap()
        .eigenvalue
}

/// Zero eigenvalues of the integrators (trajectory, heading, angles, forward
/// momentum) come out of the finite-difference linearisation as +-4e-6 where
/// they form Jordan chains; anything above this bound is a growing mode.
const ZERO: f64 = 1e-4;

fn car(coupling: AttitudeCoupling, options: FragmentOptions) -> Vehicle {
    let mut p = VehicleParams::default();
    p.body.attitude_coupling = coupling;
    Vehicle::with_options(p, options).unwrap()
}

/// The vehicle's eigenvalue nearest to `target`.
fn nearest(eigenvalues: &[Complex<f64>], target: Complex<f64>) -> Complex<f64> {
    *eigenvalues
        .iter()
        .min_by(|x, y| (*x - target).norm().total_cmp(&(*y - target).norm()))
        .unwrap()
}

fn no_tyre_forces() -> FragmentOptions {
    FragmentOptions {
        tyre_forces: false,
        ..FragmentOptions::default()
    }
}

/// Without horizontal tyre forces nothing couples the body's vertical
/// motion to the horizontal one except the attitude kinematics: with the
/// consistent coupling the vehicle's heave-pitch pairs are the half car's
/// and its roll pair the roll car's at every speed (to 1e-6 relative: the
/// linearisation's finite differences).
#[test]
fn without_tyre_forces_the_body_modes_are_the_half_and_roll_cars_at_every_speed() {
    let p = VehicleParams::default();
    let [hp1, hp2] = half_car(&p);
    let roll = roll_car(&p);
    let car = car(AttitudeCoupling::Consistent, no_tyre_forces());
    for speed in SPEEDS {
        let ev = car.linearize_straight(speed).unwrap().eigenvalues();
        for want in [hp1, hp2, roll] {
            let got = nearest(&ev, want);
            assert!(
                (got - want).norm() < 1e-6 * want.norm(),
                "{speed} m/s: {got} vs {want}"
            );
        }
        assert!(ev.iter().all(|l| l.re < ZERO), "{speed} m/s: {ev:?}");
    }
}

/// The full vehicle (tyre forces on, consistent coupling): no eigenvalue
/// has a positive real part at 0, 12.5, 20 or 30 m/s, and the two
/// heave-pitch pairs stay within 0.01 1/s (real part) and 0.5 % (imaginary
/// part) of the half car's at every speed. Measured: -0.4664 +- 5.6570i and
/// -0.7220 +- 7.0285i at rest, -0.4668 +- 5.6569i and -0.7247 +- 7.0281i at
/// 30 m/s; the half car -0.4672 +- 5.6622i and -0.7270 +- 7.0534i (the
/// tyres' longitudinal forces at the contact height add a little pitch
/// coupling). The roll pair is damped at every speed and more so with speed
/// (-0.58 at rest, -1.13 at 12.5, -1.57 at 30 m/s): roll couples with the
/// lateral motion through the cornering forces at the contact height, the
/// same with either attitude coupling (see the next test).
#[test]
fn full_vehicle_body_modes_are_stable_and_heave_pitch_speed_independent() {
    let p = VehicleParams::default();
    let pairs = half_car(&p);
    let car = car(AttitudeCoupling::Consistent, FragmentOptions::default());
    let mut real_parts = Vec::new();
    for speed in SPEEDS {
        let ev = car.linearize_straight(speed).unwrap().eigenvalues();
        assert!(ev.iter().all(|l| l.re < ZERO), "{speed} m/s: {ev:?}");
        for want in pairs {
            let got = nearest(&ev, want);
            eprintln!("{speed} m/s heave-pitch: {got:.4} (half car {want:.4})");
            assert!(
                (got.re - want.re).abs() < 0.01,
                "{speed} m/s: {got} vs {want}"
            );
            assert!(
                (got.im - want.im).abs() < 5e-3 * want.im,
                "{speed} m/s: {got} vs {want}"
            );
            real_parts.push(got.re);
        }
        let roll = roll_mode(&car, speed);
        eprintln!("{speed} m/s roll: {roll:.4}");
        assert!(roll.re < -0.3, "{speed} m/s roll: {roll}");
    }
    // Speed-independent: each pair's real part within 0.005 1/s over 0-30
    // m/s (the paper's coupling moves the pitch pair by 0.85 1/s).
    for pair in 0..2 {
        let re: Vec<f64> = real_parts.iter().skip(pair).step_by(2).copied().collect();
        let spread = re.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - re.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(spread < 0.005, "pair {pair}: {re:?}");
    }
}

/// The paper's coupling: the same vehicle with struts and gravity along the
/// body z axis. At rest it has the same modes (the transport term m u q is
/// zero); with speed a pitch-heave pair is pushed unstable nearly in
/// proportion to u (0.2848 1/s at 12.5 m/s, 0.5663 at 20, 0.854 at 30),
/// with or without tyre forces, while the roll pair is the consistent
/// model's at every speed.
#[test]
fn paper_coupling_keeps_the_speed_proportional_pitch_instability() {
    let p = VehicleParams::default();
    let paper = car(AttitudeCoupling::Paper, FragmentOptions::default());
    let consistent = car(AttitudeCoupling::Consistent, FragmentOptions::default());
    let mut growth = Vec::new();
    for speed in SPEEDS {
        let ev = paper.linearize_straight(speed).unwrap().eigenvalues();
        growth.push(ev.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max));
        let (a, b) = (roll_mode(&paper, speed), roll_mode(&consistent, speed));
        assert!((a - b).norm() < 1e-6, "{speed} m/s roll: paper {a} vs {b}");
    }
    eprintln!("paper coupling, largest real part at {SPEEDS:?} m/s: {growth:?}");
    // At rest: the half car's pairs, nothing growing.
    let ev0 = paper.linearize_straight(0.0).unwrap().eigenvalues();
    for want in half_car(&p) {
        assert!((nearest(&ev0, want) - want).norm() < 0.05 * want.norm());
    }
    assert!(growth[0] < ZERO, "{growth:?}");
    // Unstable at speed, nearly in proportion to it (0.023 1/s per m/s).
    assert!((growth[1] - 0.2848).abs() < 5e-4, "{growth:?}");
    assert!((growth[2] - 0.5663).abs() < 5e-4, "{growth:?}");
    for k in 1..SPEEDS.len() {
        let per_speed = growth[k] / SPEEDS[k];
        assert!(
            (per_speed - 0.026).abs() < 0.005,
            "{} m/s: {} 1/s",
            SPEEDS[k],
            growth[k]
        );
    }
    // Without tyre forces it is unstable too: the kinematics, not the tyres.
    let bare = car(AttitudeCoupling::Paper, no_tyre_forces());
    let ev = bare.linearize_straight(12.5).unwrap().eigenvalues();
    assert!(ev.iter().any(|l| l.re > 0.2), "{ev:?}");
}
