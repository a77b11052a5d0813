//! The cost of solving linear algebraic loops at compile time:
//!
//! * `loop_compile/ladder/N`: `BondGraph::compile` of an N-stage resistor
//!   ladder (series R on 1-junctions, shunt R on 0-junctions) between an
//!   effort source and a series L-C: one algebraic loop with N unknowns.
//! * `loop_compile/ladder_with_caps/N`: the same ladder with a capacitor on
//!   every shunt node, which fixes every resistor's causality: the same
//!   bonds and more states, no loop. The difference is what finding and
//!   solving the loop costs.
//! * `loop_rhs/ladder/3`: x' = f(x) of the three-stage ladder of
//!   `examples/resistor_ladder.toml`, whose solved loop folds into one
//!   linear combination.
//!
//! Run with `cargo bench -p bondsim-engine --bench algebraic_loop --
//! --warm-up-time 1 --measurement-time 3`; the numbers are recorded in
//! `docs/performance.md`.

use std::hint::black_box;

use bondsim_engine::{BondGraph, ResistorLaw, StorageLaw};
use criterion::{Criterion, criterion_group, criterion_main};

/// Se -> [1: Rs_k] -> [0: Rp_k (, C_k)] -> ... -> [1: L, C].
fn ladder(stages: usize, caps: bool) -> BondGraph {
    let mut g = BondGraph::new();
    let mut prev = g.se("V", 12.0).unwrap();
    for k in 0..stages {
        let s = g.one(&format!("s{k}")).unwrap();
        let rs = g
            .resistor(
                &format!("Rs{k}"),
                ResistorLaw::resistance(1.0 + k as f64 * 0.01),
            )
            .unwrap();
        let p = g.zero(&format!("p{k}")).unwrap();
        let rp = g
            .resistor(&format!("Rp{k}"), ResistorLaw::resistance(40.0))
            .unwrap();
        for (a, b) in [(prev, s), (s, rs), (s, p), (p, rp)] {
            g.bond(a, b).unwrap();
        }
        if caps {
            let c = g
                .compliance(&format!("C{k}"), StorageLaw::compliance(1e-3), "C")
                .unwrap();
            g.bond(p, c).unwrap();
        }
        prev = p;
    }
    let out = g.one("out").unwrap();
    let l = g.inertia("L", StorageLaw::inertance(0.5), "Wb").unwrap();
    let c = g
        .compliance("C", StorageLaw::compliance(0.02), "C")
        .unwrap();
    for (a, b) in [(prev, out), (out, l), (out, c)] {
        g.bond(a, b).unwrap();
    }
    g
}

fn benches(c: &mut Criterion) {
    let mut group = c.benchmark_group("loop_compile");
    for n in [3usize, 50, 190] {
        let g = ladder(n, false);
        assert_eq!(g.compile().unwrap().algebraic_loops().len(), 1);
        group.bench_function(format!("ladder/{n}"), |b| {
            b.iter(|| black_box(&g).compile().unwrap())
        });
        let g = ladder(n, true);
        assert!(g.compile().unwrap().algebraic_loops().is_empty());
        group.bench_function(format!("ladder_with_caps/{n}"), |b| {
            b.iter(|| black_box(&g).compile().unwrap())
        });
    }
    group.finish();

    let model = ladder(3, false).compile().unwrap();
    let mut ev = model.evaluator();
    let mut dx = [0.0; 2];
    c.bench_function("loop_rhs/ladder/3", |b| {
        b.iter(|| {
            ev.derivatives(0.0, black_box(&[0.3, 0.01]), &[], &mut dx);
            black_box(dx[0])
        })
    });
}

criterion_group!(loop_benches, benches);
criterion_main!(loop_benches);
