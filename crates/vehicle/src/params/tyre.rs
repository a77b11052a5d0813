//! `[tyre]`, `[tyre.pacejka]`, `[tyre.dugoff]`: the horizontal tyre force
//! laws.

use serde::{Deserialize, Serialize};

use super::rules::{Field, Rule};

/// Which tyre force law the vehicle uses (`tyre.model`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TyreModelKind {
    /// `"linear"` (default): the paper's eqs. 2-5, F_L = Sl s N,
    /// F_C = -C_alpha alpha N / N0, limited to the friction circle mu N.
    #[default]
    Linear,
    /// `"linear_uncapped"`: the paper's eqs. 2-5 literally, F_L = Sl s N,
    /// F_C = -C_alpha alpha N / N0, with **no** friction limit (the paper
    /// states none). With Sl = 8.33 the longitudinal force alone passes
    /// mu N = N at slip 0.12, so beyond the 12 % slip limit this tyre keeps
    /// gaining force where a real one saturates; use it to compare with the
    /// paper, not to study the limit.
    #[serde(rename = "linear_uncapped")]
    LinearUncapped,
    /// `"pacejka"`: Magic Formula curves, combined slip by normalised slips
    /// inside the friction ellipse; see [`PacejkaParams`].
    Pacejka,
    /// `"dugoff"`: Dugoff's combined-slip law; see [`DugoffParams`].
    Dugoff,
}

impl TyreModelKind {
    /// The name used in TOML files: `"linear"`, `"linear_uncapped"`,
    /// `"pacejka"` or `"dugoff"`.
    pub fn name(self) -> &'static str {
        match self {
            TyreModelKind::Linear => "linear",
            TyreModelKind::LinearUncapped => "linear_uncapped",
            TyreModelKind::Pacejka => "pacejka",
            TyreModelKind::Dugoff => "dugoff",
        }
    }
}

/// The horizontal tyre force law shared by the four tyres.
///
/// All three models share the small-slip slopes: longitudinal Sl N per unit
/// slip and lateral C_alpha N / N0 per radian (C_alpha the per-wheel
/// cornering stiffness), so they agree with each other and with the paper
/// near zero slip and differ only towards the friction limit mu N.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TyreParams {
    /// The force law: `"linear"` (default: eqs. 2-5 limited to the friction
    /// circle mu N), `"linear_uncapped"` (eqs. 2-5 with no limit, as the
    /// paper writes them), `"pacejka"` or `"dugoff"`.
    pub model: TyreModelKind,
    /// Cornering stiffness of one axle (two tyres) at the nominal load,
    /// N/rad, > 0. Default 61 754 (Table 1); each tyre gets half, scaled by
    /// N / N0.
    ///
    /// Larger values make the car respond faster to steering and, for equal
    /// front and rear values, do not change the understeer sign (set by the
    /// load split); very small values make the car drift with large slip
    /// angles.
    pub cornering_stiffness_per_axle: f64,
    /// Slope Sl of the longitudinal force / normal force vs slip curve at
    /// zero slip, dimensionless (N per N per unit slip), > 0. Default 8.33
    /// (Table 1). F_L = Sl s N in the linear range.
    ///
    /// Larger values give stiffer wheel-slip dynamics (at standstill their
    /// rate is Rw^2 Sl N / (v_eps/2) / Jw, which bounds the explicit step);
    /// small values give large slip for a given brake torque.
    pub slip_slope: f64,
    /// Tyre-road friction coefficient mu, dimensionless, in [0.01, 3].
    /// Default 1.0 (**Decision:** the paper gives none; 1.0 is dry asphalt).
    ///
    /// The resultant tyre force never exceeds mu N. Values near 0.1 are ice;
    /// below 0.01 the Magic Formula's stiffness factor B = BCD/(C D) grows
    /// without bound, so such values are rejected; above 3 no tyre exists.
    pub road_friction: f64,
    /// Regularisation speed v_eps of the slip definitions, m/s, > 0.
    /// Default 4.0 (**Decision**: at standstill the wheel-spin equation's
    /// slope is Sl N Rw^2 / (Jw v_eps/2), about 1800 1/s at 4 m/s with a
    /// braking front load, inside the stability limit 2.8/h of fixed-step RK4
    /// at h = 1 ms together with the brake law; at 1 m/s RK4 at 1 ms goes
    /// unstable at rest). Slips divide by d(v_l) = |v_l| above
    /// v_eps and by (v_l^2 + v_eps^2)/(2 v_eps) >= v_eps/2 below it.
    ///
    /// Too small a value makes the low-speed slip law nearly singular
    /// (slope Sl N / (v_eps/2)) and the ODE very stiff when braking to rest;
    /// too large a value turns the slip law viscous over a wide speed range
    /// and weakens low-speed tyre forces.
    pub regularisation_speed: f64,
    /// Whether the tyre has carcass compliance (the first-order
    /// relaxation-length model, `docs/vehicle-model.md`, "Relaxation-length
    /// tyre"). Default `false`: the forces follow the slips instantly, as in
    /// the paper.
    ///
    /// With `true` each wheel gains two states, the longitudinal and lateral
    /// carcass deflections `wheel_<c>.tyre_defl_x` and `wheel_<c>.tyre_defl_y`
    /// (m); the forces lag the slips by sigma / |v_l| at speed and, at rest,
    /// the tyre is a spring (stiffness C / sigma) with carcass damping that
    /// holds the car elastically instead of letting it creep. The model then
    /// runs through the engine's interpreter (the generated code is for the
    /// default graph), about 2x slower per derivative.
    pub relaxation: bool,
    /// Longitudinal relaxation length sigma_x, m, > 0. Default 0.2
    /// (**Decision**: passenger-car tyres measure 0.1-0.3 m; with Sl N0 it
    /// gives a longitudinal carcass stiffness Sl N0 / sigma_x of 2.0e5 N/m
    /// front, 1.4e5 N/m rear). Used only with `relaxation = true`.
    ///
    /// The force builds up over a rolled distance sigma_x (time sigma_x /
    /// |v_l|). Too large a value makes the brake-slip response sluggish and
    /// the car rock on soft tyres at rest; too small a value makes the
    /// carcass stiff (wheel-spin mode at rest sqrt(Rw^2 Sl N / (sigma_x Jw)),
    /// 100 rad/s at the default) and, below about 0.01 m, limits the
    /// explicit step.
    pub relaxation_length_long: f64,
    /// Lateral relaxation length sigma_y, m, > 0. Default 0.3
    /// (**Decision**: passenger-car tyres measure 0.3-0.6 m, about their
    /// radius; lateral carcass stiffness C_alpha / sigma_y = 1.0e5 N/m).
    /// Used only with `relaxation = true`.
    ///
    /// The cornering force builds up over a rolled distance sigma_y. Too
    /// large a value delays the yaw response (at 12.5 m/s, 0.3 m is 24 ms);
    /// too small a value makes the carcass stiff, as for the longitudinal
    /// length.
    pub relaxation_length_lat: f64,
    /// Carcass damping time tau_c = c / k of the carcass's Kelvin-Voigt
    /// damper, s, >= 0. Default 0.005 (**Decision**: a damping ratio of
    /// about 0.25 for the wheel's spin mode at rest, 0.05 for the body on
    /// its tyres). Used only with `relaxation = true`.
    ///
    /// At rest the tyre is a spring k in parallel with a damper tau_c k. At
    /// speed the lag becomes sigma / |v_l| + tau_c (with an instantaneous
    /// share tau_c / (sigma / |v_l| + tau_c)). 0 leaves the carcass
    /// undamped, so a car at rest rings on its tyres; much more than 0.02 s
    /// adds a lag that no longer scales with sigma / |v_l|.
    pub carcass_damping_time: f64,
    /// Sliding speed v_slide of the contact patch, m/s, > 0. Default 1.0
    /// (**Decision**). Used only with `relaxation = true` and a law with a
    /// friction limit (not `linear_uncapped`).
    ///
    /// A deflection beyond the friction limit (linear carcass force
    /// |(Sl kappa', C_alpha alpha' / N0)| N above mu N, by a factor 1 + e)
    /// is patch sliding: it relaxes at the speed max(|v_l|, v_slide e)
    /// instead of |v_l|, so a wheel that locks or spins at standstill does
    /// not wind the carcass up without bound. Above v_slide e the model is
    /// the plain relaxation model. Too small a value lets a locked stop end
    /// with a carcass wound up to sigma (the car then springs back up to
    /// sigma); too large a value changes the saturated (sliding) slip seen
    /// by the Pacejka and Dugoff laws up to v_slide e.
    pub relaxation_sliding_speed: f64,
    /// Rolling-resistance coefficient f_r, dimensionless, >= 0. Default 0
    /// (**Decision**: the paper has none, and 0 keeps its equations). With
    /// f_r > 0 each wheel carries the torque -f_r N Rw tanh(Rw omega /
    /// v_rr), v_rr = [`ROLLING_RESISTANCE_SPEED`]: a Coulomb force f_r N
    /// against rolling, smoothed below 5 cm/s of rolling speed.
    ///
    /// Passenger-car tyres on asphalt have 0.008-0.015. Without it nothing
    /// resists free rolling: a car at rest with free wheels that gets the
    /// smallest push (a steer at standstill) rolls on for ever. Large values
    /// (> 0.03, soft ground) brake the car noticeably at speed.
    pub rolling_resistance: f64,
    /// Magic Formula shape and curvature factors (`[tyre.pacejka]`), used
    /// when `model = "pacejka"`.
    pub pacejka: PacejkaParams,
    /// Dugoff parameters (`[tyre.dugoff]`), used when `model = "dugoff"`.
    pub dugoff: DugoffParams,
}

impl Default for TyreParams {
    fn default() -> Self {
        TyreParams {
            model: TyreModelKind::Linear,
            cornering_stiffness_per_axle: 61_754.0,
            slip_slope: 8.33,
            road_friction: 1.0,
            regularisation_speed: 4.0,
            relaxation: false,
            relaxation_length_long: 0.2,
            relaxation_length_lat: 0.3,
            carcass_damping_time: 0.005,
            relaxation_sliding_speed: 1.0,
            rolling_resistance: 0.0,
            pacejka: PacejkaParams::default(),
            dugoff: DugoffParams::default(),
        }
    }
}

/// Shape C and curvature E of the Magic Formula
/// F = D sin(C atan(B x - E (B x - atan(B x)))).
///
/// The peak D is mu N (D-scaling by the road friction). The stiffness factor
/// B is not a key: as in Pacejka '94 (B = BCD / (C D)) it follows from the
/// slope at zero slip, which is chosen equal to the linear model's:
/// B_x = Sl / (C_x mu) (slope Sl N), B_y = C_alpha / (N0 C_y mu) (slope
/// C_alpha N / N0, i.e. C_alpha at the nominal load). The lateral slip
/// variable is tan(alpha) = v_t / d.
///
/// Defaults are representative passenger-car values (Pacejka, Tire and
/// Vehicle Dynamics: C about 1.65 longitudinal and 1.3 lateral; negative E
/// moves the peak towards smaller slip). **Decision:** the paper has no
/// Magic Formula.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PacejkaParams {
    /// Longitudinal shape factor C_x, dimensionless, in (0, 2]. Default 1.65.
    ///
    /// Sets how far the force falls beyond its peak: sliding force is
    /// mu N sin(C_x pi/2). Values above 2 would make the force reverse at
    /// large slip (not dissipative), so they are rejected.
    pub long_shape: f64,
    /// Longitudinal curvature factor E_x, dimensionless, <= 1. Default -0.5.
    ///
    /// More negative values move the peak to smaller slip and sharpen it;
    /// values above 1 make the curve non-monotonic near zero and are
    /// rejected.
    pub long_curvature: f64,
    /// Lateral shape factor C_y, dimensionless, in (0, 2]. Default 1.3.
    /// Effects as for `long_shape`.
    pub lat_shape: f64,
    /// Lateral curvature factor E_y, dimensionless, <= 1. Default -1.0.
    /// Effects as for `long_curvature`.
    pub lat_curvature: f64,
}

impl Default for PacejkaParams {
    fn default() -> Self {
        PacejkaParams {
            long_shape: 1.65,
            long_curvature: -0.5,
            lat_shape: 1.3,
            lat_curvature: -1.0,
        }
    }
}

/// Extra parameter of the Dugoff model.
///
/// Dugoff's law uses the linear model's stiffnesses (Sl N and
/// C_alpha N / N0) and saturates smoothly towards mu N.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DugoffParams {
    /// Friction reduction factor eps, s/m, >= 0. Default 0 (no reduction).
    /// The effective friction is mu max(0, 1 - eps sqrt(v_s^2 + v_t^2)): it
    /// falls with the sliding speed.
    ///
    /// Typical published values are 0.01-0.02 s/m; large values make a
    /// sliding tyre lose its grip almost entirely (at 1/eps m/s sliding
    /// speed the force is zero).
    pub friction_reduction: f64,
}

impl Default for DugoffParams {
    fn default() -> Self {
        DugoffParams {
            friction_reduction: 0.0,
        }
    }
}

/// The rolling speed v_rr below which the rolling-resistance force
/// f_r N tanh(v / v_rr) is smoothed, m/s. **Decision:** 5 cm/s, so that the
/// force is fully developed at any speed a car drives and its slope at
/// rest, f_r N Rw^2 / (v_rr Jw) = 60 1/s with f_r = 0.012, stays far inside
/// the RK4 limit at 1 ms, while free rolling decays in under half a second.
pub const ROLLING_RESISTANCE_SPEED: f64 = 0.05;

/// Admissible Magic Formula shape factors C: positive and at most 2.
const SHAPE_RULE: Rule = Rule::Interval {
    lo: 0.0,
    lo_open: true,
    hi: 2.0,
    hi_open: false,
};

impl TyreParams {
    /// The numeric keys of `[tyre]` and its sub-tables with their rules.
    pub(crate) fn fields(&self) -> Vec<Field> {
        vec![
            Field::new(
                "tyre.cornering_stiffness_per_axle",
                self.cornering_stiffness_per_axle,
                Rule::Positive,
                "N/rad",
            ),
            Field::new("tyre.slip_slope", self.slip_slope, Rule::Positive, "1"),
            Field::new(
                "tyre.road_friction",
                self.road_friction,
                Rule::Interval {
                    lo: 0.01,
                    lo_open: false,
                    hi: 3.0,
                    hi_open: false,
                },
                "1",
            ),
            Field::new(
                "tyre.regularisation_speed",
                self.regularisation_speed,
                Rule::Positive,
                "m/s",
            ),
            Field::new(
                "tyre.relaxation_length_long",
                self.relaxation_length_long,
                Rule::Positive,
                "m",
            ),
            Field::new(
                "tyre.relaxation_length_lat",
                self.relaxation_length_lat,
                Rule::Positive,
                "m",
            ),
            Field::new(
                "tyre.carcass_damping_time",
                self.carcass_damping_time,
                Rule::NonNegative,
                "s",
            ),
            Field::new(
                "tyre.relaxation_sliding_speed",
                self.relaxation_sliding_speed,
                Rule::Positive,
                "m/s",
            ),
            Field::new(
                "tyre.rolling_resistance",
                self.rolling_resistance,
                Rule::NonNegative,
                "1",
            ),
            Field::new(
                "tyre.pacejka.long_shape",
                self.pacejka.long_shape,
                SHAPE_RULE,
                "1",
            ),
            Field::new(
                "tyre.pacejka.long_curvature",
                self.pacejka.long_curvature,
                Rule::AtMost(1.0),
                "1",
            ),
            Field::new(
                "tyre.pacejka.lat_shape",
                self.pacejka.lat_shape,
                SHAPE_RULE,
                "1",
            ),
            Field::new(
                "tyre.pacejka.lat_curvature",
                self.pacejka.lat_curvature,
                Rule::AtMost(1.0),
                "1",
            ),
            Field::new(
                "tyre.dugoff.friction_reduction",
                self.dugoff.friction_reduction,
                Rule::NonNegative,
                "s/m",
            ),
        ]
    }
}
