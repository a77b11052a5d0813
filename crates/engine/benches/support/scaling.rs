//! Generators of large model files for the scaling benchmarks
//! (`benches/scaling.rs`) and for whole-process timings of `bondsim model
//! info` (`examples/generate_models.rs` writes them to disk). Nothing large
//! is committed: the files are made on demand, deterministically.

#![allow(dead_code)]

use std::fmt::Write;

/// A mass-spring-damper ladder of `stages` stages, 5 bonds a stage (4 for
/// the first): a force source on the first mass, every mass on a damper to
/// ground, a spring to ground under the first mass and a spring between
/// each mass and the next. `stages` = 1000 gives 4999 bonds and 5000
/// elements.
pub fn ladder(stages: usize) -> String {
    let mut s = String::with_capacity(stages * 200);
    let _ = writeln!(s, "name = \"mass-spring-damper ladder of {stages} stages\"");
    let _ = writeln!(s, "bonds = [");
    let _ = writeln!(
        s,
        "  [\"F\", \"v1\"], [\"v1\", \"m1\"], [\"v1\", \"k1\"], [\"v1\", \"b1\"],"
    );
    for i in 2..=stages {
        let _ = writeln!(
            s,
            "  [\"v{p}\", \"c{i}\"], [\"c{i}\", \"v{i}\"], [\"c{i}\", \"k{i}\"], [\"v{i}\", \"m{i}\"], [\"v{i}\", \"b{i}\"],",
            p = i - 1
        );
    }
    let _ = writeln!(s, "]");
    let _ = writeln!(s, "outputs = []");
    let _ = writeln!(s, "[parameters]");
    let _ = writeln!(s, "mass = 2.0\nstiffness = 400.0\ndamping = 3.0");
    let _ = writeln!(s, "[elements]");
    let _ = writeln!(s, "F = {{ kind = \"Se\", value = 1.0 }}");
    for i in 1..=stages {
        let _ = writeln!(s, "v{i} = {{ kind = \"1\" }}");
        if i > 1 {
            let _ = writeln!(s, "c{i} = {{ kind = \"0\" }}");
        }
        let _ = writeln!(
            s,
            "m{i} = {{ kind = \"I\", m = \"mass\", unit = \"kg m/s\" }}"
        );
        let _ = writeln!(
            s,
            "k{i} = {{ kind = \"C\", compliance = \"1 / stiffness\", unit = \"m\" }}"
        );
        let _ = writeln!(s, "b{i} = {{ kind = \"R\", r = \"damping\" }}");
    }
    s
}

/// One mass on a spring whose stiffness comes from a table of `n`
/// expression parameters (`p_i = "base * (1 + i / 1000)"`, independent of
/// each other) and a last one summing two of them.
pub fn expression_parameters(n: usize) -> String {
    let mut s = String::with_capacity(n * 40);
    let _ = writeln!(
        s,
        "bonds = [[\"F\", \"v\"], [\"v\", \"m\"], [\"v\", \"k\"]]"
    );
    let _ = writeln!(s, "[parameters]");
    let _ = writeln!(s, "base = 400.0");
    for i in 0..n {
        let _ = writeln!(s, "p{i} = \"base * (1 + {i} / 1000)\"");
    }
    let _ = writeln!(s, "[elements]");
    let _ = writeln!(s, "F = {{ kind = \"Se\", value = 1.0 }}");
    let _ = writeln!(s, "v = {{ kind = \"1\" }}");
    let _ = writeln!(s, "m = {{ kind = \"I\", m = 2.0 }}");
    let last = n.saturating_sub(1);
    let _ = writeln!(
        s,
        "k = {{ kind = \"C\", compliance = \"1 / (p0 + p{last})\" }}"
    );
    s
}

/// Fragments nested `depth` deep: fragment `level0` is a mass on a
/// 1-junction with power port `p`; `level{i}` instantiates `level{i-1}` as
/// `inner`, adds a damper on its own 1-junction bonded to the inner port,
/// and exposes that junction as `p`. The top level drives the outermost
/// port with a force. Path names grow to `inner.inner. ... .mass`.
pub fn nested_fragments(depth: usize) -> String {
    let mut s = String::with_capacity(depth * 300);
    let top = depth.saturating_sub(1);
    let _ = writeln!(s, "bonds = [[\"F\", \"outer:p\"]]");
    let _ = writeln!(s, "[elements]");
    let _ = writeln!(s, "F = {{ kind = \"Se\", value = 1.0 }}");
    let _ = writeln!(
        s,
        "[[instance]]\nname = \"outer\"\nfragment = \"level{top}\""
    );
    let _ = writeln!(s, "[fragment.level0]");
    let _ = writeln!(s, "ports = {{ p = \"v\" }}");
    let _ = writeln!(s, "bonds = [[\"v\", \"mass\"]]");
    let _ = writeln!(s, "[fragment.level0.elements]");
    let _ = writeln!(s, "v = {{ kind = \"1\" }}");
    let _ = writeln!(s, "mass = {{ kind = \"I\", m = 2.0 }}");
    for i in 1..depth {
        let _ = writeln!(s, "[fragment.level{i}]");
        let _ = writeln!(s, "ports = {{ p = \"v\" }}");
        let _ = writeln!(s, "bonds = [[\"v\", \"inner:p\"], [\"v\", \"damper\"]]");
        let _ = writeln!(s, "[fragment.level{i}.elements]");
        let _ = writeln!(s, "v = {{ kind = \"1\" }}");
        let _ = writeln!(s, "damper = {{ kind = \"R\", r = 0.5 }}");
        let _ = writeln!(
            s,
            "[[fragment.level{i}.instance]]\nname = \"inner\"\nfragment = \"level{}\"",
            i - 1
        );
    }
    s
}
