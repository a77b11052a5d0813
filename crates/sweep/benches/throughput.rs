//! Sweep throughput (issue 9, part 5): runs of the 10 s uncontrolled demo
//! scenario, each on its own ISO 8608 road seed, metrics only
//! (`examples/sweeps/road_seeds.toml`), in process, without file output.
//!
//! * `sweep/one_run`: one run, set-up included (scenario from the sweep
//!   file, a fresh road, the vehicle cloned from the one compiled per
//!   sweep), and its metrics;
//! * `sweep/40_runs/jobs_1`, `.../jobs_2`: 40 runs on one and on two
//!   threads; their ratio is the parallel speed-up.
//!
//! `cargo bench -p bondsim-sweep --bench throughput -- --warm-up-time 1 --measurement-time 10`

use std::hint::black_box;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use bondsim_sweep::Sweep;
use bondsim_sweep::metrics::DriveMetrics;
use criterion::{Criterion, criterion_group, criterion_main};

fn sweep() -> Sweep {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/sweeps/road_seeds.toml");
    Sweep::load(&path).expect("the example sweep loads")
}

fn bench(c: &mut Criterion) {
    let sw = sweep();
    let metrics = DriveMetrics;
    let runs: Vec<u64> = (0..40).collect();
    let prepared = sw.prepare(&runs, &metrics).expect("runs check");
    let stop = AtomicBool::new(false);

    let mut g = c.benchmark_group("sweep");
    g.sample_size(10);
    let mut i = 0;
    g.bench_function("one_run", |b| {
        b.iter(|| {
            // A different road seed every iteration, as in the sweep.
            let p = &prepared[i % prepared.len()];
            i += 1;
            black_box(sw.run_one(p, &metrics, false))
        })
    });
    for jobs in [1, 2] {
        g.bench_function(format!("40_runs/jobs_{jobs}"), |b| {
            b.iter(|| {
                sw.execute(&prepared, jobs, &metrics, false, &stop, &|r| {
                    black_box(r);
                })
                .expect("pool starts")
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
