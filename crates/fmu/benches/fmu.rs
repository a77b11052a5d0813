//! fmi2DoStep of 1 ms on the vehicle against the same RK4 step in process,
//! and the Rust references for the Python package's benchmark
//! (crates/python/bench/bench.py): one vehicle derivative and a 10 s run
//! of the uncontrolled demo scenario.

use std::hint::black_box;
use std::path::Path;

use bondsim_drive::vehicle_plant::simulation_from_file;
use bondsim_fmu::instance::{Instance, Kind};
use bondsim_fmu::source::ModelSource;
use bondsim_ode::{Integrator, OdeSystem, Rk4};
use bondsim_vehicle::Vehicle;
use bondsim_vehicle::params::VehicleParams;
use criterion::{Criterion, criterion_group, criterion_main};

struct Car<'a> {
    ev: &'a mut bondsim_engine::Evaluator,
    u: &'a [f64],
    n: usize,
}

impl OdeSystem for Car<'_> {
    fn dim(&self) -> usize {
        self.n
    }
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.ev.derivatives(t, x, self.u, dx);
    }
}

fn step(c: &mut Criterion) {
    let mut group = c.benchmark_group("vehicle_step_1ms");
    let h = 1e-3;
    // In process: the evaluator and RK4 as `bondsim run` uses them.
    let car = Vehicle::new(VehicleParams::default()).expect("vehicle");
    let mut ev = car.evaluator();
    let n = car.model().state_count();
    let mut u = vec![0.0; car.model().inputs().len()];
    u[car.input_index("handwheel_rate").expect("input")] = 0.1;
    let x0 = car.static_state(12.5);
    let mut rk4 = Rk4::new(n, h).expect("rk4");
    let mut x = x0.clone();
    let mut t = 0.0;
    group.bench_function("in_process_rk4", |b| {
        b.iter(|| {
            let mut sys = Car {
                ev: &mut ev,
                u: &u,
                n,
            };
            rk4.integrate(&mut sys, t, t + h, &mut x).expect("step");
            t += h;
            if t > 5.0 {
                x.copy_from_slice(&x0);
                t = 0.0;
            }
            black_box(&x);
        })
    });
    // Through the FMU's instance: fmi2SetReal of the steer input, fmi2DoStep,
    // fmi2GetReal of the yaw rate (what an importer does every step).
    let source = ModelSource::vehicle(None).expect("source");
    let mut fmu = Instance::new(source, Kind::CoSimulation).expect("instance");
    let steer = fmu.table().vr("handwheel_rate").expect("vr");
    let yaw = fmu.table().vr("yaw_rate").expect("vr");
    fmu.enter_initialization().expect("init");
    fmu.exit_initialization().expect("init");
    let mut t = 0.0;
    let mut y = [0.0];
    group.bench_function("fmu_do_step", |b| {
        b.iter(|| {
            if t > 5.0 {
                fmu.reset().expect("reset");
                fmu.enter_initialization().expect("init");
                fmu.exit_initialization().expect("init");
                t = 0.0;
            }
            fmu.set_real(&[steer], &[0.1]).expect("set");
            fmu.do_step(t, h).expect("step");
            fmu.get_real(&[yaw], &mut y).expect("get");
            t += h;
            black_box(y);
        })
    });
    group.finish();
}

fn references(c: &mut Criterion) {
    let car = Vehicle::new(VehicleParams::default()).expect("vehicle");
    let mut ev = car.evaluator();
    let x = car.static_state(12.5);
    let u = vec![0.0; car.model().inputs().len()];
    let mut dx = vec![0.0; x.len()];
    c.bench_function("vehicle_rhs_rust", |b| {
        b.iter(|| {
            ev.derivatives(0.0, black_box(&x), black_box(&u), &mut dx);
            black_box(&dx);
        })
    });
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/uncontrolled.toml");
    let mut group = c.benchmark_group("run_10s");
    group.sample_size(10);
    group.bench_function("uncontrolled_rust_setup_and_run", |b| {
        b.iter(|| {
            let mut sim = simulation_from_file(&path).expect("scenario");
            black_box(sim.run(|_| {}).expect("run"))
        })
    });
    group.finish();
}

criterion_group!(benches, step, references);
criterion_main!(benches);
