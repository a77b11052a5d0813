//! Scaling of the model-file path (`bondsim model info` minus printing):
//! reading a TOML model, building the graph, assigning causality, deriving
//! and compiling the equations, on generated files (see
//! `support/scaling.rs`; nothing large is committed).
//!
//! * `load_compile/ladder/N`: mass-spring-damper ladders of N stages (5
//!   bonds a stage; N = 1000 is 5000 elements and 4999 bonds).
//! * `load_compile/params_25000`: 25 000 expression parameters.
//! * `load_compile/nested_1000`: fragments nested 1000 deep.
//!
//! Run with `cargo bench -p bondsim-engine --bench scaling -- --warm-up-time 1
//! --measurement-time 3`; the numbers are recorded in `docs/performance.md`.

use std::hint::black_box;

use bondsim_engine::ModelFile;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

#[path = "support/scaling.rs"]
mod scaling;

fn load_compile(text: &str) -> usize {
    let file = ModelFile::parse(text, "bench.toml").expect("generated model loads");
    let model = file.compile().expect("generated model compiles");
    model.state_names().len()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("load_compile");
    g.sample_size(10);
    for n in [100usize, 1000, 10_000] {
        let text = scaling::ladder(n);
        g.bench_with_input(BenchmarkId::new("ladder", n), &text, |b, t| {
            b.iter(|| black_box(load_compile(t)))
        });
    }
    let text = scaling::expression_parameters(25_000);
    g.bench_function("params_25000", |b| {
        b.iter(|| black_box(load_compile(&text)))
    });
    let text = scaling::nested_fragments(1000);
    g.bench_function("nested_1000", |b| b.iter(|| black_box(load_compile(&text))));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
