//! The whole FMVSS 126 series (slowly increasing steer both ways, then
//! every sine-with-dwell run) on the Table 1 car: target <= 3 s wall on
//! 2 cores.

use bondsim_safety::{Control, Procedure, TestSetup};
use criterion::{Criterion, criterion_group, criterion_main};

fn series(c: &mut Criterion) {
    let mut g = c.benchmark_group("fmvss126_series");
    g.sample_size(10);
    for (name, controls) in [
        ("uncontrolled", vec![Control::None]),
        ("all_three_variants", Control::ALL.to_vec()),
    ] {
        let setup = TestSetup::new(Default::default(), controls);
        g.bench_function(name, |b| {
            b.iter(|| {
                Procedure::from_name("fmvss126")
                    .unwrap()
                    .run(&setup)
                    .unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, series);
criterion_main!(benches);
