//! The ahead-of-time compiled derivative of the default vehicle.

use bondsim_vehicle::params::{TyreModelKind, VehicleParams};
use bondsim_vehicle::{FragmentOptions, Vehicle, native};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn native_code_is_current() {
    let car = Vehicle::interpreted(VehicleParams::default(), FragmentOptions::default()).unwrap();
    for (file, constants) in native::GENERATED {
        let expected = native::generated_file(car.model(), constants);
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
        let committed = std::fs::read_to_string(&path).unwrap();
        assert!(
            committed == expected,
            "{} is stale: run `cargo run -p bondsim-vehicle --example codegen`",
            path.display()
        );
    }
}

#[test]
fn native_is_attached_to_every_tape_of_the_same_structure() {
    assert!(
        Vehicle::new(VehicleParams::default())
            .unwrap()
            .model()
            .has_native()
    );
    // Other values, same structure: the generated code reads the constants
    // from the model, so it applies, and agrees with the interpreter.
    let mut p = VehicleParams::default();
    p.tyre.model = TyreModelKind::Pacejka;
    p.brake.pad_friction = 0.3;
    p.body.mass = 1600.0;
    p.suspension.stiffness = 20_000.0;
    p.steering.caster_trail = 0.03;
    let car = Vehicle::new(p).unwrap();
    assert!(car.model().has_native());
    check_bit_identical(&car, 300, 5);
    // A parameter that removes an element changes the structure: the
    // interpreter is used.
    let mut p = VehicleParams::default();
    p.suspension.damping = 0.0;
    assert!(!Vehicle::new(p).unwrap().model().has_native());
    let mut p = VehicleParams::default();
    p.steering.caster_trail = 0.0;
    assert!(!Vehicle::new(p).unwrap().model().has_native());
}

fn check_bit_identical(car: &Vehicle, samples: usize, seed: u64) {
    let model = car.model();
    let mut ev = model.evaluator();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let x0 = car.static_state(12.5);
    let n = x0.len();
    let m = model.inputs().len();
    let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
    for _ in 0..samples {
        let x: Vec<f64> = x0
            .iter()
            .map(|v| v * (1.0 + rng.random_range(-0.3..0.3)) + rng.random_range(-0.5..0.5))
            .collect();
        let u: Vec<f64> = (0..m).map(|_| rng.random_range(-5.0..5.0)).collect();
        ev.derivatives(0.0, &x, &u, &mut a);
        ev.derivatives_interpreted(0.0, &x, &u, &mut b);
        for k in 0..n {
            assert_eq!(a[k].to_bits(), b[k].to_bits(), "{}", model.states()[k].name);
        }
    }
}

#[test]
fn native_and_interpreted_are_bit_identical() {
    let car = Vehicle::new(VehicleParams::default()).unwrap();
    let model = car.model();
    let mut ev = model.evaluator();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let x0 = car.static_state(12.5);
    let n = x0.len();
    let m = model.inputs().len();
    let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
    for _ in 0..2000 {
        let x: Vec<f64> = x0
            .iter()
            .map(|v| v * (1.0 + rng.random_range(-0.3..0.3)) + rng.random_range(-0.5..0.5))
            .collect();
        let u: Vec<f64> = (0..m).map(|_| rng.random_range(-5.0..5.0)).collect();
        ev.derivatives(0.0, &x, &u, &mut a);
        ev.derivatives_interpreted(0.0, &x, &u, &mut b);
        for k in 0..n {
            assert_eq!(a[k].to_bits(), b[k].to_bits(), "{}", model.states()[k].name);
        }
    }
}

#[test]
fn native_and_interpreted_outputs_are_bit_identical() {
    let car = Vehicle::new(VehicleParams::default()).unwrap();
    let model = car.model();
    let mut ev = model.evaluator();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let x0 = car.static_state(12.5);
    let m = model.inputs().len();
    let ny = model.outputs().len();
    let (mut a, mut b) = (vec![0.0; ny], vec![0.0; ny]);
    for _ in 0..500 {
        let x: Vec<f64> = x0
            .iter()
            .map(|v| v * (1.0 + rng.random_range(-0.3..0.3)) + rng.random_range(-0.5..0.5))
            .collect();
        let u: Vec<f64> = (0..m).map(|_| rng.random_range(-5.0..5.0)).collect();
        ev.outputs(0.0, &x, &u, &mut a);
        ev.outputs_interpreted(0.0, &x, &u, &mut b);
        for k in 0..ny {
            assert_eq!(
                a[k].to_bits(),
                b[k].to_bits(),
                "{}",
                model.outputs()[k].name
            );
        }
    }
}

/// States and inputs made largely of zeros of both signs (the generated
/// code leaves out `0.0 + s` where the sign of a zero in `s` cannot
/// matter, and evaluates the tape in another order than the interpreter):
/// derivatives and outputs, of the code with inlined constants and of the
/// one reading them from the model, still bit-identical (NaN: both NaN).
#[test]
fn native_and_interpreted_agree_on_zeros_of_both_signs() {
    let mut heavier = VehicleParams::default();
    heavier.body.mass = 1600.0;
    for (params, seed) in [(VehicleParams::default(), 21), (heavier, 22)] {
        let car = Vehicle::new(params).unwrap();
        let model = car.model();
        assert!(model.has_native());
        let mut ev = model.evaluator();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let x0 = car.static_state(12.5);
        let (n, m, ny) = (x0.len(), model.inputs().len(), model.outputs().len());
        let mut pick = |typical: f64| match rng.random_range(0..4) {
            0 => 0.0,
            1 => -0.0,
            2 => typical,
            _ => rng.random_range(-2.0..2.0),
        };
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        let (mut a, mut b) = (vec![0.0; n.max(ny)], vec![0.0; n.max(ny)]);
        for _ in 0..3000 {
            let x: Vec<f64> = x0.iter().map(|v| pick(*v)).collect();
            let u: Vec<f64> = (0..m).map(|_| pick(1.0)).collect();
            ev.derivatives(0.0, &x, &u, &mut a[..n]);
            ev.derivatives_interpreted(0.0, &x, &u, &mut b[..n]);
            for k in 0..n {
                assert!(
                    same(a[k], b[k]),
                    "{}: {} vs {}",
                    model.states()[k].name,
                    a[k],
                    b[k]
                );
            }
            ev.outputs(0.0, &x, &u, &mut a[..ny]);
            ev.outputs_interpreted(0.0, &x, &u, &mut b[..ny]);
            for k in 0..ny {
                assert!(
                    same(a[k], b[k]),
                    "{}: {} vs {}",
                    model.outputs()[k].name,
                    a[k],
                    b[k]
                );
            }
        }
    }
}
