//! The vehicle parameter set, [`VehicleParams`], read from TOML.
//!
//! The defaults are Table 1 of Margolis & Shim (2001) plus the values the
//! paper leaves open (each marked **Decision**). A file may give any subset
//! of the keys: missing keys keep their defaults, unknown keys are errors.
//! `vehicle/default.toml` at the workspace root is the complete default file.
//!
//! ```
//! use bondsim_vehicle::params::VehicleParams;
//!
//! let params = VehicleParams::from_toml_str("[body]\nmass = 1600\n", "inline").unwrap();
//! assert_eq!(params.body.mass, 1600.0);
//! assert_eq!(params.wheel.radius, 0.32); // default
//!
//! let err = VehicleParams::from_toml_str("[brake]\npad_radius = -1\n", "inline").unwrap_err();
//! assert_eq!(err.key(), Some("brake.pad_radius"));
//! assert_eq!(err.line, Some(2));
//! ```

mod body;
mod brake;
mod environment;
mod error;
pub mod ranges;
mod rules;
mod source;
mod steering;
mod suspension;
mod tyre;
mod wheel;

#[cfg(test)]
mod tests;

use std::path::Path;

use serde::{Deserialize, Serialize};
use toml::de::DeTable;

pub use body::{AttitudeCoupling, BodyParams};
pub use brake::BrakeParams;
pub use environment::EnvironmentParams;
pub use error::{ParamsError, ParamsErrorKind};
pub use steering::SteeringParams;
pub use suspension::SuspensionParams;
pub use tyre::{DugoffParams, PacejkaParams, ROLLING_RESISTANCE_SPEED, TyreModelKind, TyreParams};
pub use wheel::WheelParams;

use rules::{Field, out_of_range};

/// The complete parameter set of the four-wheel vehicle, SI units
/// throughout. One field per TOML section.
///
/// `VehicleParams::default()` is Table 1 of the paper plus the documented
/// decisions; it passes [`VehicleParams::validate`].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VehicleParams {
    /// `[body]`: sprung mass, inertias and geometry.
    pub body: BodyParams,
    /// `[suspension]`: spring and damper of each corner.
    pub suspension: SuspensionParams,
    /// `[wheel]`: radius, unsprung mass, spin inertia, vertical tyre
    /// stiffness.
    pub wheel: WheelParams,
    /// `[tyre]`: the horizontal tyre force law.
    pub tyre: TyreParams,
    /// `[brake]`: the electric brakes.
    pub brake: BrakeParams,
    /// `[steering]`: steering gear, differential and additive-steering
    /// motor.
    pub steering: SteeringParams,
    /// `[environment]`: gravity.
    pub environment: EnvironmentParams,
}

impl VehicleParams {
    /// Parses and validates a TOML text. `origin` names the text in errors
    /// (usually its file path).
    ///
    /// Keys missing from the text keep their defaults. Errors name the
    /// origin, the dotted key path, the line and what the key accepts.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, ParamsError> {
        let document = DeTable::parse(text).map_err(|err| ParamsError {
            origin: origin.to_string(),
            key: None,
            line: err.span().map(|span| source::line_of(text, span.start)),
            kind: ParamsErrorKind::Syntax(
                bondsim_engine::source::short(err.message()).into_owned(),
            ),
        })?;
        let table = document.get_ref();
        let params: VehicleParams =
            toml::from_str(text).map_err(|err| deserialise_error(&err, text, table, origin))?;
        params.validate().map_err(|mut err| {
            err.origin = origin.to_string();
            err.line = err
                .key
                .as_deref()
                .and_then(|key| source::span_of_key(table, key))
                .map(|span| source::line_of(text, span.start));
            err
        })?;
        Ok(params)
    }

    /// Reads, parses and validates a TOML file; errors name the file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ParamsError> {
        let path = path.as_ref();
        let origin = path.display().to_string();
        // A regular file of at most 64 MiB (not `/dev/zero`, not a folder).
        let text =
            bondsim_engine::source::read_text(path, bondsim_engine::source::DEFAULT_MAX_BYTES)
                .map_err(|err| ParamsError {
                    origin: origin.clone(),
                    key: None,
                    line: None,
                    kind: ParamsErrorKind::Io(std::io::Error::other(err.reason())),
                })?;
        Self::from_toml_str(&text, &origin)
    }

    /// Serialises the parameter set as a complete TOML document (every key)
    /// that [`VehicleParams::from_toml_str`] reads back unchanged.
    pub fn to_toml_string(&self) -> Result<String, toml::ser::Error> {
        toml::to_string(self)
    }

    /// Checks every key: all values finite; masses, inertias, stiffnesses,
    /// lengths, the radius, ratios, speeds and gravity positive; dampings,
    /// caster trail, hold stiffness, pad friction and the Dugoff friction
    /// reduction non-negative; road friction in [0.01, 3]; Magic Formula
    /// shape factors in (0, 2] and curvatures <= 1; the cg height below the
    /// track. Returns the first violation, naming its key; the origin is
    /// [`ParamsError::IN_MEMORY`] and the line unknown.
    pub fn validate(&self) -> Result<(), ParamsError> {
        for field in self.fields() {
            field.check()?;
        }
        let h = self.body.cg_height;
        if h >= self.body.track {
            return Err(out_of_range(
                "body.cg_height",
                h,
                format!(
                    "must be a finite number > 0 and below body.track ({} m), in m",
                    self.body.track
                ),
            ));
        }
        Ok(())
    }

    /// Every value outside its plausible range ([`ranges::RANGES`]), in
    /// file order: accepted, but worth a warning with the run.
    pub fn warnings(&self) -> Vec<ranges::RangeWarning> {
        self.fields().iter().filter_map(Field::warning).collect()
    }

    /// Every numeric key with its value and rule, in file order.
    pub(crate) fn fields(&self) -> Vec<Field> {
        let mut fields = self.body.fields();
        fields.extend(self.suspension.fields());
        fields.extend(self.wheel.fields());
        fields.extend(self.tyre.fields());
        fields.extend(self.brake.fields());
        fields.extend(self.steering.fields());
        fields.extend(self.environment.fields());
        fields
    }

    /// Wheelbase L = a + b, m.
    pub fn wheelbase(&self) -> f64 {
        self.body.cg_to_front_axle + self.body.cg_to_rear_axle
    }

    /// Static share of the sprung weight carried by one front spring,
    /// m g b / (2 L), N (4374 N by default).
    pub fn static_corner_load_front(&self) -> f64 {
        self.body.mass * self.environment.gravity * self.body.cg_to_rear_axle
            / (2.0 * self.wheelbase())
    }

    /// Static share of the sprung weight carried by one rear spring,
    /// m g a / (2 L), N (3047 N by default).
    pub fn static_corner_load_rear(&self) -> f64 {
        self.body.mass * self.environment.gravity * self.body.cg_to_front_axle
            / (2.0 * self.wheelbase())
    }

    /// Static normal load of one front tyre, N0_front = m g b / (2 L) +
    /// mu g, N (4751 N by default): the front tyres' nominal load.
    pub fn nominal_load_front(&self) -> f64 {
        self.static_corner_load_front() + self.unsprung_weight()
    }

    /// Static normal load of one rear tyre, N0_rear = m g a / (2 L) + mu g,
    /// N (3424 N by default): the rear tyres' nominal load.
    pub fn nominal_load_rear(&self) -> f64 {
        self.static_corner_load_rear() + self.unsprung_weight()
    }

    /// Weight of one unsprung mass, mu g, N.
    pub fn unsprung_weight(&self) -> f64 {
        self.wheel.unsprung_mass * self.environment.gravity
    }

    /// Cornering stiffness of one tyre at its nominal load, C_alpha =
    /// cornering_stiffness_per_axle / 2, N/rad (30 877 by default).
    pub fn cornering_stiffness_per_wheel(&self) -> f64 {
        self.tyre.cornering_stiffness_per_axle / 2.0
    }

    /// Static compression of a front suspension spring from its unloaded
    /// length, m g b / (2 L) / ks, m (0.294 m by default).
    pub fn static_spring_compression_front(&self) -> f64 {
        self.static_corner_load_front() / self.suspension.stiffness
    }

    /// Static compression of a rear suspension spring, m g a / (2 L) / ks,
    /// m (0.204 m by default).
    pub fn static_spring_compression_rear(&self) -> f64 {
        self.static_corner_load_rear() / self.suspension.stiffness
    }

    /// Static compression of a front tyre, N0_front / kt, m.
    pub fn static_tyre_compression_front(&self) -> f64 {
        self.nominal_load_front() / self.wheel.tyre_stiffness
    }

    /// Static compression of a rear tyre, N0_rear / kt, m.
    pub fn static_tyre_compression_rear(&self) -> f64 {
        self.nominal_load_rear() / self.wheel.tyre_stiffness
    }

    /// Brake friction-torque capacity per amp of positive brake current,
    /// 2 pad_friction rd Tb / gb, N m/A (115.4 by default).
    pub fn brake_torque_per_amp(&self) -> f64 {
        2.0 * self.brake.pad_friction * self.brake.pad_radius * self.brake.motor_torque_constant
            / self.brake.ball_screw_gain
    }

    /// Ratio from the steering motor to the steering-gear input, r1 r2
    /// (1/86 by default): the motor's speed adds r1 r2 omega_m to the
    /// hand-wheel rate.
    pub fn steer_motor_ratio(&self) -> f64 {
        self.steering.differential_ratio * self.steering.worm_ratio
    }
}

/// Converts a deserialisation error into a [`ParamsError`] naming the key.
fn deserialise_error(
    err: &toml::de::Error,
    text: &str,
    table: &DeTable<'_>,
    origin: &str,
) -> ParamsError {
    // A quoted 10 000-character value is cut for the message.
    let message = bondsim_engine::source::short(err.message()).into_owned();
    let span = err.span();
    let key = span.as_ref().and_then(|span| source::key_at(table, span));
    let line = span.as_ref().map(|span| source::line_of(text, span.start));
    let kind = if message.starts_with("unknown field") {
        ParamsErrorKind::UnknownKey(format!("{message}{}", unknown_key_hint(err.message())))
    } else {
        let expected = key
            .as_deref()
            .map(expectation_for)
            .unwrap_or_else(|| "see vehicle/default.toml for the accepted keys".to_string());
        ParamsErrorKind::WrongType { message, expected }
    };
    ParamsError {
        origin: origin.to_string(),
        key,
        line,
        kind,
    }
}

/// `; did you mean `x`?` for serde's `unknown field `y`, expected one of
/// `a`, `b`, ...` when one accepted key is close to the misspelt one
/// ([`bondsim_engine::suggest::did_you_mean`]), else empty.
fn unknown_key_hint(message: &str) -> String {
    let Some(rest) = message.strip_prefix("unknown field `") else {
        return String::new();
    };
    let Some((name, accepted)) = rest.split_once("`, expected") else {
        return String::new();
    };
    // The accepted keys are every other backquoted piece.
    let accepted: Vec<String> = accepted
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect();
    bondsim_engine::suggest::did_you_mean(name, &accepted)
        .map(|m| format!("; did you mean `{m}`?"))
        .unwrap_or_default()
}

/// What the key at dotted `path` accepts, in words.
fn expectation_for(path: &str) -> String {
    if path == "tyre.relaxation" {
        return "must be true or false".to_string();
    }
    if path == "body.attitude_coupling" {
        return "must be one of \"consistent\", \"paper\"".to_string();
    }
    if path == "tyre.model" {
        return "must be one of \"linear\", \"pacejka\", \"dugoff\"".to_string();
    }
    if let Some(field) = VehicleParams::default()
        .fields()
        .into_iter()
        .find(|field| field.key == path)
    {
        return field.expected();
    }
    format!("`{path}` must be a table of parameters")
}
