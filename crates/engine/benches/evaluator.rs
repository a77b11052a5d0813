//! Engine benchmarks:
//!
//! * `rhs/*`: x' = f(x, u) of a 12-mass chain with a spring and a damper
//!   between neighbours (24 states, one force input), by the compiled
//!   bond-graph tape (interpreted, and compiled ahead of time to Rust by the
//!   engine) and by a hand-written Rust function of the same equations.
//! * `derive/*`: causality, equation derivation, ordering and compilation
//!   (`BondGraph::compile`) of a 100-mass spring chain (~400 bonds) and of a
//!   100-mass spring-damper chain (~600 bonds).
//!
//! Run with `cargo bench -p bondsim-engine -- --warm-up-time 1
//! --measurement-time 3`; the numbers are recorded in `docs/performance.md`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};

#[path = "support/chain.rs"]
mod support;
use support::{C, K, M, chain};

/// The chain of 12 with dampers, compiled ahead of time by the engine
/// (`tests/native_chain.rs` keeps the file current).
#[path = "support/chain12_native.rs"]
#[rustfmt::skip]
#[allow(clippy::all, unused_parens)]
mod native;

/// The same equations as `chain(N, true)`, by hand.
#[inline(never)]
fn hand_written<const N: usize>(x: &[f64], u: &[f64], dx: &mut [f64]) {
    let inv_m = 1.0 / M;
    // Force in spring-damper i (compression positive).
    let mut v_prev = 0.0;
    for i in 0..N {
        let v = x[2 * i] * inv_m;
        let rel = if i == 0 { v } else { v_prev - v };
        let f = K * x[2 * i + 1] + C * rel;
        dx[2 * i + 1] = rel;
        if i == 0 {
            dx[0] = -f;
        } else {
            dx[2 * i] = f;
            dx[2 * (i - 1)] -= f;
        }
        v_prev = v;
    }
    dx[2 * (N - 1)] += u[0];
}

fn bench_rhs(c: &mut Criterion) {
    const N: usize = 12;
    let model = chain(N, true).compile().unwrap();
    assert_eq!(model.state_count(), 2 * N);
    let mut ev = model.evaluator();
    let x: Vec<f64> = (0..2 * N)
        .map(|i| ((i * 7919) % 13) as f64 * 0.1 - 0.6)
        .collect();
    let u = [1.5];
    // Same numbers both ways, to rounding.
    let (mut a, mut b) = (vec![0.0; 2 * N], vec![0.0; 2 * N]);
    ev.derivatives(0.0, &x, &u, &mut a);
    hand_written::<N>(&x, &u, &mut b);
    for (p, q) in a.iter().zip(&b) {
        assert!((p - q).abs() <= 1e-12 * (1.0 + q.abs()), "{a:?}\n{b:?}");
    }
    println!(
        "chain of {N}: {} states, {} bonds, {} tape ops",
        model.state_count(),
        model.graph().bond_count(),
        model.op_count()
    );
    let mut dx = vec![0.0; 2 * N];
    c.bench_function("rhs/bond_graph_24_states", |bench| {
        bench.iter(|| {
            ev.derivatives(0.0, black_box(&x), black_box(&u), &mut dx);
            black_box(&dx);
        })
    });
    let (model_native, attached) = model.clone().with_native_code(&native::CODE);
    assert!(attached, "benches/support/chain12_native.rs is stale");
    let mut ev_native = model_native.evaluator();
    c.bench_function("rhs/bond_graph_native_24_states", |bench| {
        bench.iter(|| {
            ev_native.derivatives(0.0, black_box(&x), black_box(&u), &mut dx);
            black_box(&dx);
        })
    });
    c.bench_function("rhs/hand_written_24_states", |bench| {
        bench.iter(|| {
            hand_written::<N>(black_box(&x), black_box(&u), &mut dx);
            black_box(&dx);
        })
    });
}

fn bench_derive(c: &mut Criterion) {
    for (name, dampers) in [
        ("derive/chain_100_springs", false),
        ("derive/chain_100_spring_dampers", true),
    ] {
        let g = chain(100, dampers);
        println!(
            "{name}: {} elements, {} bonds",
            g.element_count(),
            g.bond_count()
        );
        c.bench_function(name, |bench| {
            bench.iter(|| black_box(black_box(&g).compile().unwrap()))
        });
    }
}

criterion_group!(benches, bench_rhs, bench_derive);
criterion_main!(benches);
