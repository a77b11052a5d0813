//! The simulation loop does not allocate: the number of allocations of a
//! run does not grow with its length.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use bondsim_drive::closed_loop::from_parts;
use bondsim_drive::scenario::Scenario;
use bondsim_drive::test_plant::TestCar;
use bondsim_ode::IntegratorKind;
use bondsim_sim::sensor::SensorConfig;

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Whether this thread's allocations are counted: only the thread
    /// running the simulation, so the test harness allocating on its own
    /// thread at the same moment does not change the count.
    static COUNTED: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    if COUNTED.with(Cell::get) {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations(kind: IntegratorKind, yaw: &str, duration: f64) -> usize {
    let path = format!("{}/../../scenarios/{yaw}.toml", env!("CARGO_MANIFEST_DIR"));
    let mut sc = Scenario::from_file(std::path::Path::new(&path)).unwrap();
    sc.sim.duration = duration;
    sc.sim.integrator = kind;
    sc.sensors.insert(
        "yaw_rate".into(),
        SensorConfig {
            noise_std: 1e-3,
            lag: 0.01,
            delay: 0.002,
            ..Default::default()
        },
    );
    let parts = sc.build(&TestCar::default().geometry()).unwrap();
    let car = TestCar::default();
    let x0 = car.initial_state(parts.initial_speed);
    let mut sim = from_parts(car, x0, parts).unwrap();
    let before = ALLOCS.load(Ordering::Relaxed);
    COUNTED.with(|c| c.set(true));
    let trace = sim.run(|_| {}).unwrap();
    COUNTED.with(|c| c.set(false));
    let n = ALLOCS.load(Ordering::Relaxed) - before;
    drop(trace);
    n
}

#[test]
fn run_allocation_count_does_not_grow_with_duration() {
    for kind in [
        IntegratorKind::Rk4,
        IntegratorKind::Dopri5,
        IntegratorKind::Implicit,
    ] {
        for scenario in ["steer_control", "brake_control"] {
            let short = allocations(kind, scenario, 0.5);
            let long = allocations(kind, scenario, 1.5);
            assert_eq!(
                short, long,
                "{kind:?} {scenario}: {short} vs {long} allocations"
            );
            // The trace's buffer and its column names, nothing else.
            assert!(
                short <= 40,
                "{kind:?} {scenario}: {short} allocations per run"
            );
        }
    }
}
