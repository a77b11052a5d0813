//! Property tests of the tyre models.

use proptest::prelude::*;

use super::*;
use crate::params::{TyreModelKind, VehicleParams};

const KINDS: [TyreModelKind; 3] = [
    TyreModelKind::Linear,
    TyreModelKind::Pacejka,
    TyreModelKind::Dugoff,
];

fn params_with(kind: TyreModelKind, road_friction: f64) -> VehicleParams {
    let mut params = VehicleParams::default();
    params.tyre.model = kind;
    params.tyre.road_friction = road_friction;
    params.tyre.dugoff.friction_reduction = 0.015;
    params
}

fn models(road_friction: f64) -> Vec<AnyTyre> {
    KINDS
        .iter()
        .map(|&kind| AnyTyre::from_params(&params_with(kind, road_friction)))
        .collect()
}

/// A velocity in m/s, often exactly zero or near the regularisation band.
fn velocity(range: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => Just(0.0),
        1 => -1.5..1.5f64,
        4 => -range..range,
    ]
}

fn normal_force() -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => Just(0.0),
        1 => -100.0..0.0f64,
        4 => 0.0..20_000.0f64,
    ]
}

prop_compose! {
    fn tyre_input()(
        slip_velocity in velocity(60.0),
        long_velocity in velocity(60.0),
        lat_velocity in velocity(30.0),
        normal_force in normal_force(),
        nominal_load in prop_oneof![1 => Just(0.0), 8 => 1000.0..8000.0f64],
    ) -> TyreInput {
        TyreInput { slip_velocity, long_velocity, lat_velocity, normal_force, nominal_load }
    }
}

/// The linear law exactly as it was written before its per-tyre gains were
/// factored out ([`ContactTyre`]): -C_alpha / N0 divided at every call. The
/// refactored law must give these bits, not merely close values.
fn linear_law_as_written(t: &LinearTyre, input: &TyreInput) -> TyreForces {
    let n = input.normal_force.max(0.0);
    if n == 0.0 {
        return TyreForces::ZERO;
    }
    let d = regularised_speed(input.long_velocity, t.regularisation_speed);
    let largest = input.slip_velocity.abs().max(input.lat_velocity.abs());
    let (s, alpha) = if largest > MAX_SLIP * d {
        let scale = MAX_SLIP / largest;
        (input.slip_velocity * scale, input.lat_velocity * scale)
    } else {
        (input.slip_velocity / d, input.lat_velocity / d)
    };
    let mut long = t.slip_slope * s;
    let mut lat = -t.cornering_stiffness / input.nominal_load.max(MIN_NOMINAL_LOAD) * alpha;
    let squared = long * long + lat * lat;
    if t.friction_cap && squared > t.road_friction * t.road_friction {
        let scale = t.road_friction / squared.sqrt();
        long *= scale;
        lat *= scale;
    }
    TyreForces {
        long: long * n,
        lat: lat * n,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn contact_tyre_gives_the_models_bits(input in tyre_input(), mu in 0.05..1.5f64) {
        let mut all = models(mu);
        all.push(AnyTyre::from_params(&params_with(TyreModelKind::LinearUncapped, mu)));
        for model in all {
            let tyre = ContactTyre::new(model, input.nominal_load);
            let got = tyre.forces(input.slip_velocity, input.long_velocity, input.lat_velocity, input.normal_force);
            let want = model.forces(&input);
            prop_assert_eq!(got.long.to_bits(), want.long.to_bits(), "{} {:?}", model.name(), input);
            prop_assert_eq!(got.lat.to_bits(), want.lat.to_bits(), "{} {:?}", model.name(), input);
            if let AnyTyre::Linear(linear) = model {
                let paper = linear_law_as_written(&linear, &input);
                prop_assert_eq!(got.long.to_bits(), paper.long.to_bits(), "{:?}", input);
                prop_assert_eq!(got.lat.to_bits(), paper.lat.to_bits(), "{:?}", input);
            }
        }
    }

    #[test]
    fn forces_are_finite(input in tyre_input(), mu in 0.05..1.5f64) {
        for model in models(mu) {
            let f = model.forces(&input);
            prop_assert!(f.long.is_finite() && f.lat.is_finite(), "{} {input:?} -> {f:?}", model.name());
        }
    }

    #[test]
    fn forces_oppose_the_slip(input in tyre_input(), mu in 0.05..1.5f64) {
        for model in models(mu) {
            let f = model.forces(&input);
            prop_assert!(f.long * input.slip_velocity >= 0.0, "{} {input:?} -> {f:?}", model.name());
            prop_assert!(f.lat * input.lat_velocity <= 0.0, "{} {input:?} -> {f:?}", model.name());
            prop_assert!(f.dissipated_power(&input) >= 0.0);
        }
    }

    #[test]
    fn forces_stay_in_the_friction_circle(input in tyre_input(), mu in 0.05..1.5f64) {
        for model in models(mu) {
            let f = model.forces(&input);
            let limit = mu * input.normal_force.max(0.0);
            prop_assert!(f.magnitude() <= limit * (1.0 + 1e-12), "{} {input:?} -> {f:?}, limit {limit}", model.name());
        }
    }

    #[test]
    fn forces_vanish_without_load(mut input in tyre_input(), mu in 0.05..1.5f64) {
        input.normal_force = 0.0;
        for model in models(mu) {
            prop_assert_eq!(model.forces(&input), TyreForces::ZERO);
        }
    }

    #[test]
    fn forces_are_odd_in_the_slips(input in tyre_input()) {
        let mirrored = TyreInput {
            slip_velocity: -input.slip_velocity,
            lat_velocity: -input.lat_velocity,
            ..input
        };
        for model in models(1.0) {
            let f = model.forces(&input);
            let g = model.forces(&mirrored);
            prop_assert_eq!(f.long, -g.long);
            prop_assert_eq!(f.lat, -g.lat);
        }
    }

    /// Below the friction limit the linear model is the paper's law,
    /// F_L = Sl s N0 (N / N0) and F_C = -C_alpha alpha N / N0 with
    /// s = v_s / |v_l| and alpha = v_t / |v_l| (|v_l| >= v_eps).
    #[test]
    fn linear_model_is_the_papers_law_in_its_linear_range(
        v_l in prop_oneof![4.0..60.0f64, -60.0..-4.0f64],
        s in -0.1..0.1f64,
        alpha in -0.12..0.12f64,
        n in 1.0..15_000.0f64,
        n0 in 2000.0..6000.0f64,
    ) {
        let params = VehicleParams::default();
        let tyre = LinearTyre::new(&params);
        let input = TyreInput {
            slip_velocity: s * v_l.abs(),
            long_velocity: v_l,
            lat_velocity: alpha * v_l.abs(),
            normal_force: n,
            nominal_load: n0,
        };
        let paper_s = input.slip_velocity / input.long_velocity.abs();
        let paper_alpha = input.lat_velocity / input.long_velocity.abs();
        let sl = params.tyre.slip_slope;
        let c_alpha = params.tyre.cornering_stiffness_per_axle / 2.0;
        let paper_long = sl * paper_s * n0 * (n / n0);
        let paper_lat = -c_alpha * paper_alpha * (n / n0);
        prop_assume!(paper_long.hypot(paper_lat) <= params.tyre.road_friction * n * (1.0 - 1e-9));
        let f = tyre.forces(&input);
        prop_assert!((f.long - paper_long).abs() <= 1e-12 * paper_long.abs().max(1e-9), "{f:?} vs {paper_long}");
        prop_assert!((f.lat - paper_lat).abs() <= 1e-12 * paper_lat.abs().max(1e-9), "{f:?} vs {paper_lat}");
    }

    /// Above the limit the linear model keeps the paper's direction and has
    /// magnitude mu N.
    #[test]
    fn linear_model_saturates_on_the_circle(
        v_l in 4.0..40.0f64,
        s in -2.0..2.0f64,
        alpha in -1.0..1.0f64,
        n in 1.0..15_000.0f64,
    ) {
        let params = VehicleParams::default();
        let tyre = LinearTyre::new(&params);
        let n0 = params.nominal_load_front();
        let input = TyreInput {
            slip_velocity: s * v_l,
            long_velocity: v_l,
            lat_velocity: alpha * v_l,
            normal_force: n,
            nominal_load: n0,
        };
        let unlimited_long = params.tyre.slip_slope * s * n;
        let unlimited_lat = -params.cornering_stiffness_per_wheel() * alpha * n / n0;
        let unlimited = unlimited_long.hypot(unlimited_lat);
        prop_assume!(unlimited > n * 1.001);
        let f = tyre.forces(&input);
        prop_assert!((f.magnitude() - n).abs() <= 1e-9 * n);
        let cross = f.long * unlimited_lat - f.lat * unlimited_long;
        prop_assert!(cross.abs() <= 1e-9 * n * unlimited);
    }

    /// The Magic Formula's slopes at zero slip equal the linear model's:
    /// Sl N longitudinally and C_alpha N / N0 laterally, for any road
    /// friction.
    #[test]
    fn pacejka_slope_at_zero_matches_the_stiffness(
        v_l in 4.0..40.0f64,
        n in 100.0..12_000.0f64,
        n0 in 2000.0..6000.0f64,
        mu in 0.1..1.5f64,
    ) {
        let params = params_with(TyreModelKind::Pacejka, mu);
        let tyre = PacejkaTyre::new(&params);
        let h = 1e-7;
        let at = |s: f64, alpha: f64| tyre.forces(&TyreInput {
            slip_velocity: s * v_l,
            long_velocity: v_l,
            lat_velocity: alpha * v_l,
            normal_force: n,
            nominal_load: n0,
        });
        let long_slope = (at(h, 0.0).long - at(-h, 0.0).long) / (2.0 * h);
        let lat_slope = (at(0.0, h).lat - at(0.0, -h).lat) / (2.0 * h);
        let expected_long = params.tyre.slip_slope * n;
        let expected_lat = -params.cornering_stiffness_per_wheel() * n / n0;
        prop_assert!((long_slope - expected_long).abs() <= 1e-5 * expected_long, "{long_slope} vs {expected_long}");
        prop_assert!((lat_slope - expected_lat).abs() <= 1e-5 * expected_lat.abs(), "{lat_slope} vs {expected_lat}");
    }

    /// With pure slip the combined Magic Formula is the pure-slip curve.
    #[test]
    fn pacejka_pure_slip_is_the_magic_formula(
        v_l in 4.0..40.0f64,
        s in -3.0..3.0f64,
        n in 100.0..12_000.0f64,
    ) {
        let params = params_with(TyreModelKind::Pacejka, 0.9);
        let tyre = PacejkaTyre::new(&params);
        let f = tyre.forces(&TyreInput {
            slip_velocity: s * v_l,
            long_velocity: v_l,
            lat_velocity: 0.0,
            normal_force: n,
            nominal_load: params.nominal_load_rear(),
        });
        let p = &params.tyre.pacejka;
        let b = tyre.long_stiffness_factor();
        let expected = 0.9 * n * s.signum() * magic_formula(b * s.abs(), p.long_shape, p.long_curvature);
        prop_assert!((f.long - expected).abs() <= 1e-9 * n);
        prop_assert_eq!(f.lat, 0.0);
    }

    /// Dugoff equals the linear law while the linear force is below
    /// mu N / 2.
    #[test]
    fn dugoff_is_linear_at_small_slip(input in tyre_input()) {
        let mut params = params_with(TyreModelKind::Dugoff, 1.0);
        params.tyre.dugoff.friction_reduction = 0.0;
        let dugoff = DugoffTyre::new(&params).forces(&input);
        let linear = LinearTyre::new(&params).forces(&input);
        if linear.magnitude() <= 0.5 * input.normal_force.max(0.0) {
            prop_assert_eq!(dugoff, linear);
        } else {
            prop_assert!(dugoff.magnitude() >= 0.5 * input.normal_force * (1.0 - 1e-12));
        }
    }

    /// The forces are continuous where the regularisation switches branch,
    /// |v_l| = v_eps.
    #[test]
    fn forces_are_continuous_across_v_eps(
        v_s in -5.0..5.0f64,
        v_t in -3.0..3.0f64,
        n in 100.0..12_000.0f64,
        sign in prop_oneof![Just(1.0), Just(-1.0)],
    ) {
        for model in models(1.0) {
            let v_eps = VehicleParams::default().tyre.regularisation_speed;
            let at = |v_l: f64| model.forces(&TyreInput {
                slip_velocity: v_s,
                long_velocity: sign * v_l,
                lat_velocity: v_t,
                normal_force: n,
                nominal_load: 4000.0,
            });
            let below = at(v_eps * (1.0 - 1e-9));
            let exact = at(v_eps);
            let above = at(v_eps * (1.0 + 1e-9));
            for f in [below, above] {
                prop_assert!((f.long - exact.long).abs() <= 1e-6 * n, "{}", model.name());
                prop_assert!((f.lat - exact.lat).abs() <= 1e-6 * n, "{}", model.name());
            }
        }
    }

    #[test]
    fn regularised_speed_is_bounded_below_and_exact_above(v_l in -10.0..10.0f64, v_eps in 0.01..3.0f64) {
        let d = regularised_speed(v_l, v_eps);
        prop_assert!(d >= 0.5 * v_eps);
        prop_assert!(d >= v_l.abs());
        prop_assert_eq!(d, regularised_speed(-v_l, v_eps));
        if v_l.abs() >= v_eps {
            prop_assert_eq!(d, v_l.abs());
        }
        prop_assert_eq!(slip_ratio(2.0 * d, v_l, v_eps), 2.0);
        prop_assert_eq!(slip_angle(-d, v_l, v_eps), -1.0);
    }
}

#[test]
fn regularised_speed_is_c1_at_v_eps() {
    let v_eps = 0.7;
    let h = 1e-6;
    let left = (regularised_speed(v_eps, v_eps) - regularised_speed(v_eps - h, v_eps)) / h;
    let right = (regularised_speed(v_eps + h, v_eps) - regularised_speed(v_eps, v_eps)) / h;
    assert!((left - 1.0).abs() < 1e-5, "{left}");
    assert!((right - 1.0).abs() < 1e-9, "{right}");
    assert_eq!(regularised_speed(v_eps, v_eps), v_eps);
    assert_eq!(regularised_speed(0.0, v_eps), 0.5 * v_eps);
}

#[test]
fn extreme_inputs_give_finite_bounded_forces() {
    let big = [0.0, 1e-300, 1.0, 1e6, 1e100, 1e300, f64::MAX];
    for model in models(1.0) {
        for &v_s in &big {
            for &v_l in &big {
                for &v_t in &big {
                    for &n in &[0.0, 1e-300, 5000.0, 1e30] {
                        for &n0 in &[0.0, 1e-300, 4000.0, 1e300] {
                            for signs in [(1.0, 1.0, 1.0), (-1.0, -1.0, 1.0), (1.0, 1.0, -1.0)] {
                                let input = TyreInput {
                                    slip_velocity: signs.0 * v_s,
                                    long_velocity: signs.1 * v_l,
                                    lat_velocity: signs.2 * v_t,
                                    normal_force: n,
                                    nominal_load: n0,
                                };
                                let f = model.forces(&input);
                                assert!(
                                    f.long.is_finite() && f.lat.is_finite(),
                                    "{} {input:?} -> {f:?}",
                                    model.name()
                                );
                                assert!(f.magnitude() <= n * (1.0 + 1e-12));
                                assert!(f.long * input.slip_velocity >= 0.0);
                                assert!(f.lat * input.lat_velocity <= 0.0);
                            }
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn locked_wheel_at_standstill_is_a_viscous_law() {
    // At v_l = 0 the slip law is linear in the slip velocity with slope
    // Sl N / (v_eps / 2).
    let params = VehicleParams::default();
    let tyre = LinearTyre::new(&params);
    let n = 4000.0;
    let v_s = 1e-3;
    let f = tyre.forces(&TyreInput {
        slip_velocity: v_s,
        long_velocity: 0.0,
        lat_velocity: 0.0,
        normal_force: n,
        nominal_load: 4000.0,
    });
    let slope = params.tyre.slip_slope * n / (0.5 * params.tyre.regularisation_speed);
    assert!((f.long - slope * v_s).abs() < 1e-9 * slope * v_s);
}

#[test]
fn magic_formula_shape() {
    assert_eq!(magic_formula(0.0, 1.3, -1.0), 0.0);
    // Peak 1 for C > 1, sliding value sin(C pi/2).
    let peak = (0..20_000)
        .map(|i| magic_formula(i as f64 * 1e-3, 1.65, -0.5))
        .fold(0.0, f64::max);
    assert!((peak - 1.0).abs() < 1e-6, "{peak}");
    let sliding = magic_formula(1e12, 1.65, -0.5);
    assert!((sliding - (1.65 * std::f64::consts::FRAC_PI_2).sin()).abs() < 1e-9);
    let h = 1e-8;
    assert!((magic_formula(h, 1.3, -1.0) / h - 1.3).abs() < 1e-6);
    for curvature in [-5.0, -1.0, 0.0, 0.5, 1.0] {
        for i in 0..1000 {
            let value = magic_formula(i as f64 * 0.05, 2.0, curvature);
            assert!((0.0..=1.0).contains(&value), "{curvature} {i} {value}");
        }
    }
}

#[test]
fn factory_builds_the_named_model() {
    for kind in KINDS {
        let params = params_with(kind, 1.0);
        assert_eq!(tyre_model_from_params(&params).name(), kind.name());
        assert_eq!(AnyTyre::from_params(&params).name(), kind.name());
        let input = TyreInput {
            slip_velocity: 0.3,
            long_velocity: 10.0,
            lat_velocity: -0.4,
            normal_force: 4000.0,
            nominal_load: 4500.0,
        };
        assert_eq!(
            tyre_model_from_params(&params).forces(&input),
            AnyTyre::from_params(&params).forces(&input)
        );
    }
}

#[test]
fn all_models_agree_near_zero_slip() {
    let input = TyreInput {
        slip_velocity: 1e-4,
        long_velocity: 15.0,
        lat_velocity: -2e-4,
        normal_force: 4300.0,
        nominal_load: 4751.0,
    };
    let reference = models(1.0)[0].forces(&input);
    for model in models(1.0) {
        let f = model.forces(&input);
        assert!((f.long - reference.long).abs() < 1e-6 * reference.long.abs());
        assert!((f.lat - reference.lat).abs() < 1e-6 * reference.lat.abs());
    }
}

/// `"linear_uncapped"` is the paper's eqs. 2-5 literally: equal to the capped
/// law inside the friction circle, and beyond it still Sl s N and
/// -C_alpha alpha N / N0. With Sl = 8.33 and mu = 1 the capped law reaches
/// mu N at slip 1/8.33 = 0.12.
#[test]
fn uncapped_linear_tyre_is_the_papers_law_beyond_the_friction_circle() {
    let capped = tyre_model_from_params(&params_with(TyreModelKind::Linear, 1.0));
    let uncapped = tyre_model_from_params(&params_with(TyreModelKind::LinearUncapped, 1.0));
    assert_eq!(uncapped.name(), "linear_uncapped");
    let n = 4000.0;
    let at = |slip: f64, alpha: f64| TyreInput {
        slip_velocity: slip * 20.0,
        long_velocity: 20.0,
        lat_velocity: alpha * 20.0,
        normal_force: n,
        nominal_load: n,
    };
    let sl = VehicleParams::default().tyre.slip_slope;
    // Inside the circle both agree exactly.
    for (s, a) in [(0.05, 0.0), (-0.1, 0.01), (0.0, 0.02)] {
        assert_eq!(capped.forces(&at(s, a)), uncapped.forces(&at(s, a)));
    }
    // The cap binds at slip 1/Sl = 0.12 (the paper's slip limit).
    let edge = 1.0 / sl;
    assert!((edge - 0.12).abs() < 0.001);
    let f = capped.forces(&at(-edge, 0.0)).long;
    assert!((f + n).abs() < 1e-9, "{f}");
    // Beyond it the capped force stays at mu N, the uncapped one grows.
    for s in [0.2, 0.5, 1.0] {
        assert!((capped.forces(&at(-s, 0.0)).long + n).abs() < 1e-9);
        let f = uncapped.forces(&at(-s, 0.0)).long;
        assert!((f + sl * s * n).abs() < 1e-9 * sl * n, "{s}: {f}");
    }
}
