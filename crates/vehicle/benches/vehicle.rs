//! One evaluation of the 31-state (23 energy + 8 auxiliary) vehicle
//! derivative: the bond-graph-derived tape, compiled ahead of time to Rust
//! (`native`) and interpreted, against the hand-derived reference
//! equations, at a cornering state with every input active; and one
//! evaluation of all outputs (interpreted); and the 39-state vehicle with
//! the relaxation-length tyre (interpreted: its graph is not the default's).

use std::hint::black_box;

use bondsim_vehicle::Vehicle;
use bondsim_vehicle::params::VehicleParams;
use bondsim_vehicle::reference::ReferenceModel;
use criterion::{Criterion, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let params = VehicleParams::default();
    let car = Vehicle::new(params.clone()).unwrap();
    let reference = ReferenceModel::new(&params).unwrap();
    let model = car.model();
    let mut x = car.static_state(12.5);
    // A cornering state: some lateral speed, yaw rate, steer, roll.
    for (name, v) in [
        ("body.mass_y.p", 1513.0 * 0.3),
        ("body.yaw_inertia.p", 2345.53 * 0.1),
        ("body.roll_inertia.p", 637.26 * 0.02),
        ("steering.delta", 0.04),
    ] {
        x[car.state_index(name).unwrap()] = v;
    }
    let mut u = vec![0.0; model.inputs().len()];
    for (k, v) in u.iter_mut().enumerate() {
        *v = 0.1 * (k as f64 + 1.0);
    }
    let mut dx = vec![0.0; x.len()];
    let mut ev = model.evaluator();
    let mut g = c.benchmark_group("vehicle_derivative");
    assert!(model.has_native());
    g.bench_function("bond_graph_native", |b| {
        b.iter(|| ev.derivatives(0.0, black_box(&x), black_box(&u), &mut dx))
    });
    g.bench_function("bond_graph_interpreted", |b| {
        b.iter(|| ev.derivatives_interpreted(0.0, black_box(&x), black_box(&u), &mut dx))
    });
    // Another parameter set of the same structure: the generated code that
    // reads its constants from the model.
    let mut heavier = params.clone();
    heavier.body.mass = 1600.0;
    let other = Vehicle::new(heavier).unwrap();
    assert!(other.model().has_native());
    let mut ev_other = other.model().evaluator();
    g.bench_function("bond_graph_native_table_constants", |b| {
        b.iter(|| ev_other.derivatives(0.0, black_box(&x), black_box(&u), &mut dx))
    });
    // The relaxation-length tyre (8 more states): a different graph, so the
    // interpreter.
    let mut relaxed = params.clone();
    relaxed.tyre.relaxation = true;
    let relaxed = Vehicle::new(relaxed).unwrap();
    assert!(!relaxed.model().has_native());
    let mut xx = relaxed.static_state(12.5);
    for (name, v) in [
        ("body.mass_y.p", 1513.0 * 0.3),
        ("body.yaw_inertia.p", 2345.53 * 0.1),
        ("body.roll_inertia.p", 637.26 * 0.02),
        ("steering.delta", 0.04),
        ("wheel_fl.tyre_defl_y", -0.005),
        ("wheel_fl.tyre_defl_x", 0.001),
    ] {
        xx[relaxed.state_index(name).unwrap()] = v;
    }
    let mut dxx = vec![0.0; xx.len()];
    let mut ev_relaxed = relaxed.model().evaluator();
    g.bench_function("relaxation_tyre_interpreted", |b| {
        b.iter(|| ev_relaxed.derivatives(0.0, black_box(&xx), black_box(&u), &mut dxx))
    });
    // The reference in its own state/input order.
    let xr: Vec<f64> = ReferenceModel::state_names()
        .iter()
        .map(|n| x[car.state_index(n).unwrap()])
        .collect();
    let ur: Vec<f64> = ReferenceModel::input_names()
        .iter()
        .map(|n| u[car.input_index(n).unwrap()])
        .collect();
    let mut dxr = vec![0.0; xr.len()];
    g.bench_function("hand_derived", |b| {
        b.iter(|| reference.derivatives(black_box(&xr), black_box(&ur), &mut dxr))
    });
    g.finish();
    let mut y = vec![0.0; model.outputs().len()];
    c.bench_function("vehicle_outputs", |b| {
        b.iter(|| ev.outputs(0.0, black_box(&x), black_box(&u), &mut y))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
