//! R fields, linear/product signals and vector functions: each against a
//! closed form, and the power balance with an R field.

use std::sync::Arc;

use bondsim_engine::{BondGraph, RFieldFn, SinCos, StorageLaw};

/// A coupled two-port damper: e = B f with a symmetric positive-definite B.
struct Coupled {
    b: [[f64; 2]; 2],
}

impl RFieldFn for Coupled {
    fn ports(&self) -> usize {
        2
    }
    fn efforts(&self, f: &[f64], _m: &[f64], e: &mut [f64]) {
        e[0] = self.b[0][0] * f[0] + self.b[0][1] * f[1];
        e[1] = self.b[1][0] * f[0] + self.b[1][1] * f[1];
    }
    fn text(&self, f: &[String], _m: &[String]) -> Vec<String> {
        vec![
            format!("B0.({}, {})", f[0], f[1]),
            format!("B1.({}, {})", f[0], f[1]),
        ]
    }
}

/// Two masses, each on its own 1-junction, damped by one coupled field.
#[test]
fn r_field_couples_two_masses_and_dissipates() {
    let b = [[3.0, 1.0], [1.0, 2.0]];
    let mut g = BondGraph::new();
    let j1 = g.one("v1").unwrap();
    let j2 = g.one("v2").unwrap();
    let m1 = g
        .inertia("m1", StorageLaw::Linear(1.0 / 2.0), "kg m/s")
        .unwrap();
    let m2 = g
        .inertia("m2", StorageLaw::Linear(1.0 / 5.0), "kg m/s")
        .unwrap();
    g.bond(j1, m1).unwrap();
    g.bond(j2, m2).unwrap();
    let field = g.r_field("damper", Arc::new(Coupled { b }), &[]).unwrap();
    g.bond(j1, field.port(1)).unwrap();
    g.bond(j2, field.port(2)).unwrap();
    let model = g.compile().unwrap();
    let mut ev = model.evaluator();
    let x = [1.0, -4.0]; // p1, p2: v1 = 0.5, v2 = -0.8
    let mut dx = [0.0; 2];
    ev.derivatives(0.0, &x, &[], &mut dx);
    let (v1, v2) = (0.5, -0.8);
    assert!((dx[0] + (b[0][0] * v1 + b[0][1] * v2)).abs() < 1e-15);
    assert!((dx[1] + (b[1][0] * v1 + b[1][1] * v2)).abs() < 1e-15);
    let pb = ev.power_balance(0.0, &x, &[]);
    let dissipated = v1 * (b[0][0] * v1 + b[0][1] * v2) + v2 * (b[1][0] * v1 + b[1][1] * v2);
    assert!((pb.total_dissipation() - dissipated).abs() < 1e-12);
    assert!(pb.residual().abs() < 1e-12);
    // The field's law is evaluated once for both ports.
    assert!(
        model.tape_summary().contains("1 field"),
        "{}",
        model.tape_summary()
    );
}

/// An MSe driven by `a * sin(t) + 2 b cos(t)` built from a vector function,
/// products and a linear combination of signals.
#[test]
fn linear_product_and_vector_signals() {
    let mut g = BondGraph::new();
    let a = g.input("a", "N").unwrap();
    let b = g.input("b", "N").unwrap();
    let t = g.time().unwrap();
    let sc = g
        .vector_function(&[("sin_t", "1"), ("cos_t", "1")], &[t], Arc::new(SinCos))
        .unwrap();
    let a_sin = g.product("a_sin", "N", a, sc[0]).unwrap();
    let b_cos = g.product("b_cos", "N", b, sc[1]).unwrap();
    let force = g
        .linear("force", "N", &[(1.0, a_sin), (2.0, b_cos)], 0.5)
        .unwrap();
    g.mark_output(force).unwrap();
    let src = g.mse("push", force).unwrap();
    let j = g.one("v").unwrap();
    let m = g.inertia("m", StorageLaw::Linear(1.0), "kg m/s").unwrap();
    g.bond(src, j).unwrap();
    g.bond(j, m).unwrap();
    let model = g.compile().unwrap();
    let mut ev = model.evaluator();
    let (ta, av, bv) = (0.7f64, 3.0, -1.5);
    let expected = av * ta.sin() + 2.0 * bv * ta.cos() + 0.5;
    let mut dx = [0.0];
    ev.derivatives(ta, &[0.0], &[av, bv], &mut dx);
    assert!((dx[0] - expected).abs() < 1e-14);
    let mut y = [0.0];
    ev.outputs(ta, &[0.0], &[av, bv], &mut y);
    assert!((y[0] - expected).abs() < 1e-14);
    // One sin_cos evaluation serves both components.
    assert!(
        model.tape_summary().contains("1 vector"),
        "{}",
        model.tape_summary()
    );
    // Wrong number of output names is an error, not a panic.
    assert!(
        g.vector_function(&[("only_one", "1")], &[t], Arc::new(SinCos))
            .is_err()
    );
}

/// `set_modulation` rewires an MR whose modulation refers to bonds created
/// after it; a non-R element is refused.
#[test]
fn set_modulation_checks_its_element() {
    let mut g = BondGraph::new();
    let j = g.one("v").unwrap();
    let m = g.inertia("m", StorageLaw::Linear(1.0), "kg m/s").unwrap();
    let bm = g.bond(j, m).unwrap();
    let v = g.flow_of("speed", "m/s", bm).unwrap();
    assert!(g.set_modulation(m, &[v]).is_err());
}

/// Generated code calls a law that names its type (`SinCos`) by that type
/// and one that does not (the test's `Coupled` field) through its trait
/// object; `with_native_code` hands the generated function the laws its
/// `PrepareFn` took from the model, and keeps the interpreter when they
/// have other types.
#[test]
fn typed_laws_are_prepared_once_and_checked_when_attached() {
    use bondsim_engine::{Constants, Laws, NativeCode, typed_law};
    use std::any::Any;
    let mut g = BondGraph::new();
    let t = g.time().unwrap();
    let sc = g
        .vector_function(&[("sin_t", "1"), ("cos_t", "1")], &[t], Arc::new(SinCos))
        .unwrap();
    let src = g.mse("push", sc[0]).unwrap();
    let j1 = g.one("v1").unwrap();
    let j2 = g.one("v2").unwrap();
    let m1 = g.inertia("m1", StorageLaw::Linear(0.5), "kg m/s").unwrap();
    let m2 = g.inertia("m2", StorageLaw::Linear(0.2), "kg m/s").unwrap();
    g.bond(src, j1).unwrap();
    g.bond(j1, m1).unwrap();
    g.bond(j2, m2).unwrap();
    let b = [[3.0, 1.0], [1.0, 2.0]];
    let field = g.r_field("damper", Arc::new(Coupled { b }), &[]).unwrap();
    g.bond(j1, field.port(1)).unwrap();
    g.bond(j2, field.port(2)).unwrap();
    let model = g.compile().unwrap();
    let source = model.rust_source(Constants::Table);
    assert!(
        source.contains("vectors0: std::sync::Arc<bondsim_engine::SinCos>"),
        "{source}"
    );
    assert!(source.contains("bondsim_engine::VectorFn::eval(&*p.vectors0, &[r0]"));
    assert!(source.contains("laws.fields[0].efforts("), "{source}");
    assert!(source.contains("derivatives_laws: Some(derivatives_laws)"));

    // The plumbing, with hand-written stand-ins for the generated pieces.
    fn prepare(laws: &Laws<'_>) -> Option<Arc<dyn Any + Send + Sync>> {
        let sin_cos: Arc<SinCos> = typed_law(laws.vectors.first()?.clone())?;
        Some(sin_cos)
    }
    fn refuse(_: &Laws<'_>) -> Option<Arc<dyn Any + Send + Sync>> {
        None
    }
    fn derivatives(laws: &Laws<'_>, _t: f64, _x: &[f64], _u: &[f64], out: &mut [f64]) {
        let typed = laws.prepared.and_then(|p| p.downcast_ref::<SinCos>());
        out.fill(if typed.is_some() { 42.0 } else { -1.0 });
    }
    let code = |derivatives_laws| NativeCode {
        fingerprint: model.fingerprint(),
        derivatives,
        derivatives_laws,
        outputs_fingerprint: 0,
        outputs: derivatives,
        outputs_laws: None,
    };
    let (native, attached) = model.clone().with_native_code(&code(Some(prepare)));
    assert!(attached && native.has_native());
    let mut dx = [0.0; 2];
    native
        .evaluator()
        .derivatives(0.3, &[1.0, 2.0], &[], &mut dx);
    assert_eq!(dx, [42.0, 42.0]);
    let (kept, attached) = model.clone().with_native_code(&code(Some(refuse)));
    assert!(!attached && !kept.has_native());
    kept.evaluator().derivatives(0.3, &[1.0, 2.0], &[], &mut dx);
    assert_ne!(dx[0], 42.0);
}
