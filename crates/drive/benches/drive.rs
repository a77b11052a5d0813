//! A 10 s closed-loop run of each demo scenario (skyhook and yaw PI on a
//! rough road, RK4 at 1 ms) with the bond-graph vehicle, and with the small
//! test plant for reference.

use std::hint::black_box;
use std::path::Path;

use bondsim_drive::closed_loop::from_parts;
use bondsim_drive::scenario::Scenario;
use bondsim_drive::test_plant::TestCar;
use bondsim_drive::vehicle_plant::simulation_from_file;
use criterion::{Criterion, criterion_group, criterion_main};

fn scenario_path(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name)
}

fn closed_loop(c: &mut Criterion) {
    let mut group = c.benchmark_group("closed_loop_10s");
    group.sample_size(10);
    for case in ["uncontrolled", "steer_control", "brake_control"] {
        let mut sim =
            simulation_from_file(&scenario_path(&format!("{case}.toml"))).expect("scenario");
        group.bench_function(format!("{case}_vehicle"), |b| {
            b.iter(|| black_box(sim.run(|_| {}).expect("run")))
        });
    }
    let scenario =
        Scenario::from_file(&scenario_path("brake_control.toml")).expect("demo scenario");
    let parts = scenario
        .build(&TestCar::default().geometry())
        .expect("scenario parts");
    let car = TestCar::default();
    let x0 = car.initial_state(parts.initial_speed);
    let mut sim = from_parts(car, x0, parts).expect("simulation");
    group.bench_function("brake_control_test_plant", |b| {
        b.iter(|| black_box(sim.run(|_| {}).expect("run")))
    });
    group.finish();
}

criterion_group!(benches, closed_loop);
criterion_main!(benches);
