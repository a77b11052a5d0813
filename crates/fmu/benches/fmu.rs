//! One co-simulation step of 1 ms on the vehicle through the FMU against
//! the same step in process, and the Rust references for the Python
//! package's benchmark (crates/python/bench/bench.py): one vehicle
//! derivative and a 10 s run of the uncontrolled demo scenario.
//!
//! The co-simulation step is what a controller co-simulating the vehicle
//! does every communication step: write three commands (hand-wheel rate,
//! steering-motor current, rear-left brake current), advance 1 ms, read
//! five measurements (speed, yaw rate, lateral acceleration, sideslip,
//! steering-wheel angle). In process that is: three stores into `u`, one
//! RK4 step (four derivatives), one evaluation of the outputs at the new
//! state (as `bondsim run`'s runner does every tick for its controllers),
//! five loads. Through the FMU it is fmi2SetReal of 3, fmi2DoStep,
//! fmi2GetReal of 5, called through the library's C entry points
//! (`bondsim_fmu::ffi`, with their pointer checks and `catch_unwind`), as
//! an importer calls them.
//!
//! `step_only` rows leave out the reads (no output evaluation on either
//! side): the bare integration step.
//!
//! The co-simulation rows report the benchmark thread's CPU time per step
//! (criterion's `iter_custom`), not wall time: the machine is shared.

use std::ffi::CString;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use bondsim_drive::vehicle_plant::simulation_from_file;
use bondsim_fmu::ffi::{self, OK, fmi2Component};
use bondsim_fmu::resources;
use bondsim_fmu::source::ModelSource;
use bondsim_ode::{Integrator, OdeSystem, Rk4};
use bondsim_vehicle::Vehicle;
use bondsim_vehicle::params::VehicleParams;
use criterion::{Criterion, criterion_group, criterion_main};

const INPUTS: [&str; 3] = ["handwheel_rate", "steer_motor_current", "brake_current_rl"];
const COMMANDS: [f64; 3] = [0.1, 0.5, 1.0];
const OUTPUTS: [&str; 5] = ["u", "yaw_rate", "ay", "sideslip", "steering_wheel_angle"];
const H: f64 = 1e-3;
/// Steps between restarts from the initial state (2 s of the manoeuvre),
/// so the benchmark stays in its range. A restart of the FMU is
/// fmi2Reset, which recompiles the vehicle (milliseconds): restarts are
/// not timed, on either side.
const CHUNK: u64 = 2000;

/// CPU time of the calling thread. The benchmark machine is shared with
/// other builds (load 10+ on 2 cores): wall time would count the time the
/// thread waits for a core, CPU time counts only the work.
fn thread_cpu() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid timespec to write; the clock exists on Linux.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID)");
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

/// A side of the comparison.
trait Side {
    fn restart(&mut self);
    fn step(&mut self, read: bool) -> f64;
    fn time(&mut self, iters: u64, read: bool) -> Duration {
        let mut total = Duration::ZERO;
        let mut left = iters;
        while left > 0 {
            let n = left.min(CHUNK);
            self.restart();
            let start = thread_cpu();
            for _ in 0..n {
                black_box(self.step(read));
            }
            total += thread_cpu() - start;
            left -= n;
        }
        total
    }
}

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

/// The vehicle in process: evaluator, RK4, state, inputs, outputs.
struct InProcess {
    ev: bondsim_engine::Evaluator,
    rk4: Rk4,
    x0: Vec<f64>,
    x: Vec<f64>,
    u: Vec<f64>,
    y: Vec<f64>,
    t: f64,
    inputs: [usize; 3],
    outputs: [usize; 5],
}

impl Side for InProcess {
    fn restart(&mut self) {
        self.x.copy_from_slice(&self.x0);
        self.t = 0.0;
    }

    fn step(&mut self, read: bool) -> f64 {
        self.step_once(read)
    }
}

impl InProcess {
    fn new() -> Self {
        let car = Vehicle::new(VehicleParams::default()).expect("vehicle");
        let m = car.model();
        let x0 = car.static_state(12.5);
        Self {
            ev: car.evaluator(),
            rk4: Rk4::new(m.state_count(), H).expect("rk4"),
            x: x0.clone(),
            x0,
            u: vec![0.0; m.inputs().len()],
            y: vec![0.0; m.outputs().len()],
            t: 0.0,
            inputs: INPUTS.map(|n| m.input_index(n).expect("input")),
            outputs: OUTPUTS.map(|n| m.output_index(n).expect("output")),
        }
    }

    fn step_once(&mut self, read: bool) -> f64 {
        for (&i, &c) in self.inputs.iter().zip(&COMMANDS) {
            self.u[i] = black_box(c);
        }
        let n = self.x.len();
        let mut sys = Car {
            ev: &mut self.ev,
            u: &self.u,
            n,
        };
        self.rk4
            .integrate(&mut sys, self.t, self.t + H, &mut self.x)
            .expect("step");
        self.t += H;
        if !read {
            return self.x[0];
        }
        self.ev.outputs(self.t, &self.x, &self.u, &mut self.y);
        self.outputs.iter().map(|&j| self.y[j]).sum()
    }
}

/// The vehicle FMU's library, instantiated through `fmi2Instantiate` on
/// resources written as `bondsim fmu export` writes them.
struct ThroughFmu {
    c: fmi2Component,
    inputs: [u32; 3],
    outputs: [u32; 5],
    t: f64,
}

impl Side for ThroughFmu {
    fn restart(&mut self) {
        // SAFETY: an instance from fmi2Instantiate.
        assert_eq!(unsafe { ffi::fmi2Reset(self.c) }, OK);
        self.start();
    }

    fn step(&mut self, read: bool) -> f64 {
        self.step_once(read)
    }
}

impl ThroughFmu {
    fn new() -> Self {
        let source = ModelSource::vehicle(None).expect("source");
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fmu_bench_resources");
        std::fs::create_dir_all(&dir).expect("resources folder");
        std::fs::write(
            dir.join(resources::MANIFEST),
            resources::manifest(source.kind),
        )
        .expect("manifest");
        std::fs::write(dir.join(resources::MODEL), &source.text).expect("model");
        let guid = CString::new(resources::guid(&source)).expect("guid");
        let location = CString::new(format!("file://{}", dir.display())).expect("uri");
        // SAFETY: valid C strings; no callbacks (a null pointer is allowed
        // by the library: it then logs nothing).
        let c = unsafe {
            ffi::fmi2Instantiate(
                c"bench".as_ptr(),
                1,
                guid.as_ptr(),
                location.as_ptr(),
                std::ptr::null(),
                0,
                0,
            )
        };
        assert!(!c.is_null(), "fmi2Instantiate failed");
        let instance =
            bondsim_fmu::instance::Instance::new(source, bondsim_fmu::instance::Kind::CoSimulation)
                .expect("instance");
        let vr = |n: &str| instance.table().vr(n).expect("vr");
        let mut me = Self {
            c,
            inputs: INPUTS.map(vr),
            outputs: OUTPUTS.map(vr),
            t: 0.0,
        };
        me.start();
        me
    }

    fn start(&mut self) {
        // SAFETY: an instance from fmi2Instantiate.
        unsafe {
            assert_eq!(ffi::fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(ffi::fmi2EnterInitializationMode(self.c), OK);
            assert_eq!(ffi::fmi2ExitInitializationMode(self.c), OK);
        }
        self.t = 0.0;
    }

    fn step_once(&mut self, read: bool) -> f64 {
        let commands = COMMANDS.map(black_box);
        let mut y = [0.0; 5];
        // SAFETY: arrays of the lengths passed.
        unsafe {
            assert_eq!(
                ffi::fmi2SetReal(self.c, self.inputs.as_ptr(), 3, commands.as_ptr()),
                OK
            );
            assert_eq!(ffi::fmi2DoStep(self.c, self.t, H, 1), OK);
            if read {
                assert_eq!(
                    ffi::fmi2GetReal(self.c, self.outputs.as_ptr(), 5, y.as_mut_ptr()),
                    OK
                );
            }
        }
        self.t += H;
        y.iter().sum()
    }
}

impl Drop for ThroughFmu {
    fn drop(&mut self) {
        // SAFETY: freed once.
        unsafe { ffi::fmi2FreeInstance(self.c) };
    }
}

fn cosim_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("vehicle_cosim_step_1ms");
    let mut local = InProcess::new();
    let mut fmu = ThroughFmu::new();
    // The two sides agree (same integrator, same code): a check that the
    // benchmark compares like with like.
    for _ in 0..100 {
        let (a, b) = (local.step_once(true), fmu.step_once(true));
        assert_eq!(a.to_bits(), b.to_bits(), "in process {a}, FMU {b}");
    }
    group.bench_function("in_process", |b| b.iter_custom(|n| local.time(n, true)));
    group.bench_function("fmu", |b| b.iter_custom(|n| fmu.time(n, true)));
    group.bench_function("in_process_step_only", |b| {
        b.iter_custom(|n| local.time(n, false))
    });
    group.bench_function("fmu_step_only", |b| b.iter_custom(|n| fmu.time(n, false)));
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

criterion_group!(benches, cosim_step, references);
criterion_main!(benches);
