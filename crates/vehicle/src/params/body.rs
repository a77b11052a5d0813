//! `[body]`: the sprung mass and its geometry.

use serde::{Deserialize, Serialize};

use super::rules::{Field, Rule};

/// The sprung body: a rigid body with its centre of gravity (cg) at the
/// origin of the ISO 8855 body axes (x forward, y left, z up).
///
/// The sprung mass carries all the horizontal inertia of the car; the four
/// unsprung masses move only vertically relative to it (see
/// `docs/vehicle-model.md`, Assumptions).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BodyParams {
    /// Sprung mass m, kg, > 0. Default 1513 (Table 1).
    ///
    /// Too large a value makes the body sluggish (lower suspension and
    /// yaw frequencies, more understeer through the static loads); too small
    /// a value lets the unsprung masses dominate the dynamics.
    pub mass: f64,
    /// Roll moment of inertia Jr about the body x axis through the cg,
    /// kg m^2, > 0. Default 637.26 (Table 1).
    ///
    /// Larger values slow the roll mode; very small values make roll the
    /// fastest (stiffest) mode of the model and shrink the stable step size.
    pub roll_inertia: f64,
    /// Pitch moment of inertia Jp about the body y axis through the cg,
    /// kg m^2, > 0. Default 2443.26 (Table 1). Effects as for `roll_inertia`,
    /// on the pitch mode.
    pub pitch_inertia: f64,
    /// Yaw moment of inertia Jy about the body z axis through the cg,
    /// kg m^2, > 0. Default 2345.53 (Table 1).
    ///
    /// Larger values slow the yaw response to steering; very small values
    /// make the yaw mode fast and lightly damped.
    pub yaw_inertia: f64,
    /// Longitudinal distance a from the cg forward to the front axle, m, > 0.
    /// Default 1.17 (Table 1). The front corners sit at x = +a.
    ///
    /// With `cg_to_rear_axle` it sets the wheelbase L = a + b and the static
    /// load split: a larger a moves load to the rear (N0_rear = m g a/(2L) +
    /// mu g) and, with equal axle cornering stiffnesses, reduces understeer.
    pub cg_to_front_axle: f64,
    /// Longitudinal distance b from the cg back to the rear axle, m, > 0.
    /// Default 1.68 (Table 1). The rear corners sit at x = -b.
    ///
    /// A larger b moves load to the front and, with equal axle cornering
    /// stiffnesses, increases understeer (K = m/L (b/Cf - a/Cr)).
    pub cg_to_rear_axle: f64,
    /// Height h of the cg above the tyre contact points, m, > 0 and below
    /// `track`. Default 0.55 (Table 1). The contact points lie at z = -h.
    ///
    /// Sets the roll and pitch moments of the tyre forces, hence lateral and
    /// longitudinal load transfer; too large a value lifts the inner wheels
    /// in moderate cornering.
    pub cg_height: f64,
    /// Track w, the lateral distance between left and right contact points,
    /// m, > 0. Default 1.54 (Table 1). Left corners at y = +w/2, right at
    /// y = -w/2.
    ///
    /// A narrow track gives small roll stiffness (4 ks (w/2)^2) and large
    /// lateral load transfer; a wide one the opposite.
    pub track: f64,
    /// How the body's pitch and roll angles enter the vertical kinematics
    /// (`body.attitude_coupling`): `"consistent"` (default) or `"paper"`.
    /// See [`AttitudeCoupling`] and `docs/vehicle-model.md`, "Attitude
    /// coupling".
    pub attitude_coupling: AttitudeCoupling,
}

/// How the body's attitude (pitch angle theta, roll angle phi; the small
/// angles integrated from the body rates) enters the equations
/// (`body.attitude_coupling`).
///
/// The body's momenta are body-fixed, so the heave equation carries the
/// rigid-body transport term m u q. Whether the suspension and gravity
/// see the body's tilt decides whether that term is balanced:
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AttitudeCoupling {
    /// `"consistent"` (default): small-angle kinematics of a tilted body.
    /// The struts and gravity act along the earth vertical: each corner's
    /// vertical velocity gains `- theta u + phi v` (MTFs from the u and v
    /// junctions, so the x and y equations receive the along-axis parts
    /// `- theta F` and `+ phi F` of every strut force F), gravity has the
    /// body components `(m g theta, - m g phi, - m g)`, and the heave
    /// equation carries the full transport term `m (q u - p v)`. The heave
    /// and pitch modes do not depend on the forward speed.
    #[default]
    Consistent,
    /// `"paper"`: the paper's bond graph literally. Struts and gravity act
    /// along the body z axis whatever the attitude, the angles are outputs
    /// only, and the heave equation keeps the transport term m u q alone.
    /// The transport term is then unbalanced: a pitch-heave mode grows
    /// unstable with speed (0.28 1/s at 12.5 m/s, 0.57 1/s at 20 m/s).
    /// For comparison with the paper and with earlier bondsim results.
    Paper,
}

impl AttitudeCoupling {
    /// The name used in TOML files: `"consistent"` or `"paper"`.
    pub fn name(self) -> &'static str {
        match self {
            AttitudeCoupling::Consistent => "consistent",
            AttitudeCoupling::Paper => "paper",
        }
    }
}

impl Default for BodyParams {
    fn default() -> Self {
        BodyParams {
            mass: 1513.0,
            roll_inertia: 637.26,
            pitch_inertia: 2443.26,
            yaw_inertia: 2345.53,
            cg_to_front_axle: 1.17,
            cg_to_rear_axle: 1.68,
            cg_height: 0.55,
            track: 1.54,
            attitude_coupling: AttitudeCoupling::Consistent,
        }
    }
}

impl BodyParams {
    /// The numeric keys of `[body]` with their rules. The cross-field rule
    /// `cg_height < track` is checked by `VehicleParams::validate`.
    pub(crate) fn fields(&self) -> Vec<Field> {
        vec![
            Field::new("body.mass", self.mass, Rule::Positive, "kg"),
            Field::new(
                "body.roll_inertia",
                self.roll_inertia,
                Rule::Positive,
                "kg m^2",
            ),
            Field::new(
                "body.pitch_inertia",
                self.pitch_inertia,
                Rule::Positive,
                "kg m^2",
            ),
            Field::new(
                "body.yaw_inertia",
                self.yaw_inertia,
                Rule::Positive,
                "kg m^2",
            ),
            Field::new(
                "body.cg_to_front_axle",
                self.cg_to_front_axle,
                Rule::Positive,
                "m",
            ),
            Field::new(
                "body.cg_to_rear_axle",
                self.cg_to_rear_axle,
                Rule::Positive,
                "m",
            ),
            Field::new("body.cg_height", self.cg_height, Rule::Positive, "m"),
            Field::new("body.track", self.track, Rule::Positive, "m"),
        ]
    }
}
