//! The bond-graph-derived vehicle f(x, u) against the hand-derived
//! reference equations of `docs/vehicle-model.md`, at random states and
//! inputs, for every tyre model and for the conservative variant.

use bondsim_vehicle::params::{AttitudeCoupling, TyreModelKind, VehicleParams};
use bondsim_vehicle::reference::{ReferenceModel, ReferenceOptions};
use bondsim_vehicle::{FragmentOptions, Vehicle};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A random but physically plausible state: speeds up to 35 m/s either way,
/// rates, deflections around and beyond the static ones (tyres may leave the
/// ground), steer angles up to 0.4 rad.
fn random_state(rng: &mut ChaCha8Rng, names: &[&str], p: &VehicleParams) -> Vec<f64> {
    names
        .iter()
        .map(|n| {
            let m = p.body.mass;
            match *n {
                "body.mass_x.p" => m * rng.random_range(-5.0..35.0),
                "body.mass_y.p" => m * rng.random_range(-3.0..3.0),
                "body.mass_z.p" => m * rng.random_range(-0.5..0.5),
                "body.roll_inertia.p" => p.body.roll_inertia * rng.random_range(-0.5..0.5),
                "body.pitch_inertia.p" => p.body.pitch_inertia * rng.random_range(-0.5..0.5),
                "body.yaw_inertia.p" => p.body.yaw_inertia * rng.random_range(-1.0..1.0),
                "steering.motor_inertia.p" => {
                    p.steering.motor_inertia * rng.random_range(-50.0..50.0)
                }
                "steering.delta" => rng.random_range(-0.4..0.4),
                "steering.motor_angle" => rng.random_range(-20.0..20.0),
                "trajectory.psi" => rng.random_range(-7.0..7.0),
                "attitude.roll" | "attitude.pitch" => rng.random_range(-0.2..0.2),
                "steering.handwheel_angle" => rng.random_range(-6.0..6.0),
                "trajectory.x" | "trajectory.y" => rng.random_range(-500.0..500.0),
                s if s.ends_with(".spring.q") => rng.random_range(0.0..0.5),
                s if s.ends_with(".tyre_spring.q") => rng.random_range(-0.01..0.05),
                s if s.ends_with(".unsprung_mass.p") => {
                    p.wheel.unsprung_mass * rng.random_range(-1.0..1.0)
                }
                // Carcass deflections from well inside to far beyond the
                // friction limit (0.2 m is kappa' = 1 at sigma_x = 0.2 m).
                s if s.ends_with(".tyre_defl_x") || s.ends_with(".tyre_defl_y") => {
                    rng.random_range(-0.25..0.25)
                }
                s if s.ends_with(".spin_inertia.p") => {
                    p.wheel.spin_inertia * rng.random_range(-10.0..110.0)
                }
                other => panic!("unexpected state {other}"),
            }
        })
        .collect()
}

fn random_input(rng: &mut ChaCha8Rng, names: &[&str]) -> Vec<f64> {
    names
        .iter()
        .map(|n| match *n {
            s if s.starts_with("road_velocity") => rng.random_range(-0.5..0.5),
            "handwheel_rate" => rng.random_range(-3.0..3.0),
            "steer_motor_current" => rng.random_range(-10.0..10.0),
            s if s.starts_with("brake_current") => rng.random_range(-2.0..25.0),
            s if s.starts_with("suspension_force") => rng.random_range(-3000.0..3000.0),
            s if s.starts_with("drive_torque") => rng.random_range(-500.0..500.0),
            other => panic!("unexpected input {other}"),
        })
        .collect()
}

fn check(params: VehicleParams, options: FragmentOptions, samples: usize, seed: u64) {
    let reference = ReferenceModel::with_options(
        &params,
        ReferenceOptions {
            dampers: options.dampers,
            tyre_forces: options.tyre_forces,
            gravity: options.gravity,
            brakes: options.brakes,
        },
    )
    .unwrap();
    let car = Vehicle::with_options(params.clone(), options).unwrap();
    let model = car.model();
    let ref_names = reference.model_state_names();
    let ref_states = &ref_names[..];
    let ref_inputs = ReferenceModel::input_names();
    assert_eq!(model.state_count(), ref_states.len());
    assert_eq!(model.inputs().len(), ref_inputs.len());
    // Map reference order -> model order by name.
    let smap: Vec<usize> = ref_states
        .iter()
        .map(|n| {
            model
                .state_index(n)
                .unwrap_or_else(|| panic!("model lacks state {n}"))
        })
        .collect();
    let umap: Vec<usize> = ref_inputs
        .iter()
        .map(|n| {
            model
                .input_index(n)
                .unwrap_or_else(|| panic!("model lacks input {n}"))
        })
        .collect();
    let mut ev = model.evaluator();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = ref_states.len();
    let (mut x, mut u) = (vec![0.0; n], vec![0.0; ref_inputs.len()]);
    let (mut dx_model, mut dx_ref) = (vec![0.0; n], vec![0.0; n]);
    let mut worst: f64 = 0.0;
    for _ in 0..samples {
        let xr = random_state(&mut rng, ref_states, &params);
        let ur = random_input(&mut rng, ref_inputs);
        for k in 0..n {
            x[smap[k]] = xr[k];
        }
        for k in 0..ur.len() {
            u[umap[k]] = ur[k];
        }
        reference.derivatives(&xr, &ur, &mut dx_ref);
        ev.derivatives(0.0, &x, &u, &mut dx_model);
        for k in 0..n {
            let a = dx_ref[k];
            let b = dx_model[smap[k]];
            let scale = a.abs().max(b.abs()).max(1.0);
            let rel = (a - b).abs() / scale;
            worst = worst.max(rel);
            assert!(
                rel <= 1e-9,
                "{}: reference {a} vs bond graph {b} (rel {rel:e})\nstate {xr:?}\ninput {ur:?}",
                ref_states[k]
            );
        }
    }
    eprintln!("worst relative difference over {samples} samples: {worst:e}");
}

#[test]
fn derived_equations_match_reference_linear_tyre() {
    check(
        VehicleParams::default(),
        FragmentOptions::default(),
        3000,
        1,
    );
}

#[test]
fn derived_equations_match_reference_pacejka() {
    let mut p = VehicleParams::default();
    p.tyre.model = TyreModelKind::Pacejka;
    check(p, FragmentOptions::default(), 1000, 2);
}

#[test]
fn derived_equations_match_reference_dugoff() {
    let mut p = VehicleParams::default();
    p.tyre.model = TyreModelKind::Dugoff;
    check(p, FragmentOptions::default(), 1000, 3);
}

/// The relaxation-length tyre (carcass deflection states) with every law.
#[test]
fn derived_equations_match_reference_relaxation_tyre() {
    for (k, model) in [
        TyreModelKind::Linear,
        TyreModelKind::LinearUncapped,
        TyreModelKind::Pacejka,
        TyreModelKind::Dugoff,
    ]
    .into_iter()
    .enumerate()
    {
        let mut p = VehicleParams::default();
        p.tyre.model = model;
        p.tyre.relaxation = true;
        check(p, FragmentOptions::default(), 1000, 10 + k as u64);
    }
    // No carcass damping, a slow slide, other lengths.
    let mut p = VehicleParams::default();
    p.tyre.relaxation = true;
    p.tyre.carcass_damping_time = 0.0;
    p.tyre.relaxation_sliding_speed = 0.2;
    p.tyre.relaxation_length_long = 0.1;
    p.tyre.relaxation_length_lat = 0.5;
    check(p.clone(), FragmentOptions::default(), 1000, 20);
    check(p.clone(), FragmentOptions::conservative(), 300, 21);
    // With rolling resistance, with and without the carcass.
    p.tyre.rolling_resistance = 0.012;
    check(p.clone(), FragmentOptions::default(), 1000, 22);
    p.tyre.relaxation = false;
    check(p, FragmentOptions::default(), 1000, 23);
}

#[test]
fn derived_equations_match_reference_conservative() {
    check(
        VehicleParams::default(),
        FragmentOptions::conservative(),
        1000,
        4,
    );
}

/// The paper's attitude coupling (struts and gravity along the body z
/// axis, the angles outputs only) against the reference with the same
/// option, full and conservative, with the linear tyre and with carcass
/// relaxation.
#[test]
fn derived_equations_match_reference_paper_attitude_coupling() {
    let mut p = VehicleParams::default();
    p.body.attitude_coupling = AttitudeCoupling::Paper;
    check(p.clone(), FragmentOptions::default(), 1000, 30);
    check(p.clone(), FragmentOptions::conservative(), 300, 31);
    p.tyre.relaxation = true;
    check(p, FragmentOptions::default(), 500, 32);
}
