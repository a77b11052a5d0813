//! The neutral-steer reference yaw rate, and the speed it is computed at.

use serde::de::{self, Deserializer, Visitor};
use serde::{Deserialize, Serialize, Serializer};

use bondsim_sim::error::ParamError;

/// Which forward speed `U` a yaw controller puts into its neutral-steer
/// reference `r_des = U delta / L` (scenario key `reference_speed` of
/// `\[control.steer\]` and `\[control.brake\]`).
///
/// * `"measured"` (default): the forward speed `u` as measured at each
///   tick. The reference follows the car as it slows, so it is the yaw
///   rate a neutral-steer car would have *at the present speed*.
/// * `"initial"`: the scenario's `\[initial\] speed`, held for the whole
///   run. This is the reading of Margolis & Shim (2001) under which their
///   Figs. 12-13 appear: as braking slows the car, a reference fixed at the
///   entry speed asks for more and more yaw than the car can give, and the
///   brake controller loses it (see `docs/reproduction.md`).
/// * a number: that speed \[m/s, finite, >= 0\], held for the whole run.
///
/// ```
/// use bondsim_drive::controller::ReferenceSpeed;
/// #[derive(serde::Deserialize)]
/// struct T { reference_speed: ReferenceSpeed }
/// let t: T = toml::from_str("reference_speed = \"initial\"").unwrap();
/// assert_eq!(t.reference_speed, ReferenceSpeed::Initial);
/// let t: T = toml::from_str("reference_speed = 12.5").unwrap();
/// assert_eq!(t.reference_speed, ReferenceSpeed::Fixed(12.5));
/// assert_eq!(t.reference_speed.resolve(20.0), Some(12.5));
/// assert_eq!(ReferenceSpeed::Initial.resolve(20.0), Some(20.0));
/// assert_eq!(ReferenceSpeed::Measured.resolve(20.0), None);
/// assert!(toml::from_str::<T>("reference_speed = \"entry\"").is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ReferenceSpeed {
    /// The measured forward speed, at every tick.
    #[default]
    Measured,
    /// The run's initial speed, held.
    Initial,
    /// A given speed \[m/s\], held.
    Fixed(f64),
}

impl ReferenceSpeed {
    /// The held speed \[m/s\] for a run that starts at `initial_speed`
    /// \[m/s\], or `None` for [`ReferenceSpeed::Measured`].
    pub fn resolve(self, initial_speed: f64) -> Option<f64> {
        match self {
            Self::Measured => None,
            Self::Initial => Some(initial_speed),
            Self::Fixed(u) => Some(u),
        }
    }

    /// Checks a [`ReferenceSpeed::Fixed`] speed: finite and >= 0.
    pub fn validate(self) -> Result<(), ParamError> {
        match self {
            Self::Fixed(u) if !(u.is_finite() && u >= 0.0) => Err(ParamError::new(
                "reference_speed",
                "\"measured\", \"initial\" or a finite speed >= 0 m/s",
                u,
            )),
            _ => Ok(()),
        }
    }
}

impl std::fmt::Display for ReferenceSpeed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Measured => f.write_str("measured"),
            Self::Initial => f.write_str("initial"),
            Self::Fixed(u) => write!(f, "{u} m/s"),
        }
    }
}

impl Serialize for ReferenceSpeed {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Measured => s.serialize_str("measured"),
            Self::Initial => s.serialize_str("initial"),
            Self::Fixed(u) => s.serialize_f64(*u),
        }
    }
}

impl<'de> Deserialize<'de> for ReferenceSpeed {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = ReferenceSpeed;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("\"measured\", \"initial\" or a speed in m/s")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<ReferenceSpeed, E> {
                match v {
                    "measured" => Ok(ReferenceSpeed::Measured),
                    "initial" => Ok(ReferenceSpeed::Initial),
                    _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
                }
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<ReferenceSpeed, E> {
                Ok(ReferenceSpeed::Fixed(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<ReferenceSpeed, E> {
                Ok(ReferenceSpeed::Fixed(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<ReferenceSpeed, E> {
                Ok(ReferenceSpeed::Fixed(v as f64))
            }
        }
        d.deserialize_any(V)
    }
}

/// The yaw rate a neutral-steer car would have: `r_des = U delta / L`.
///
/// `U` is the forward speed \[m/s\] (the measured one, or a held speed, see
/// [`ReferenceSpeed`]), `delta` the driver's road-wheel steer command
/// \[rad\] (hand-wheel angle times the steering gear ratio) and `L` the
/// wheelbase \[m\].
///
/// ```
/// use bondsim_drive::controller::NeutralSteer;
/// let r = NeutralSteer::new(2.85).unwrap();
/// assert!((r.yaw_rate(12.5, 0.043) - 12.5 * 0.043 / 2.85).abs() < 1e-15);
/// // held at 12.5 m/s: the measured speed is ignored
/// let held = r.with_speed(Some(12.5)).unwrap();
/// assert_eq!(held.yaw_rate(6.0, 0.043), r.yaw_rate(12.5, 0.043));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeutralSteer {
    wheelbase: f64,
    speed: Option<f64>,
}

impl NeutralSteer {
    /// A reference for wheelbase `wheelbase` \[m\] (> 0; Table 1: 2.85 m)
    /// at the measured speed.
    pub fn new(wheelbase: f64) -> Result<Self, ParamError> {
        bondsim_sim::error::positive("wheelbase", wheelbase)?;
        Ok(Self {
            wheelbase,
            speed: None,
        })
    }

    /// The same reference at a held speed \[m/s, finite, >= 0\], or at the
    /// measured speed for `None`.
    pub fn with_speed(self, speed: Option<f64>) -> Result<Self, ParamError> {
        if let Some(u) = speed {
            ReferenceSpeed::Fixed(u).validate()?;
        }
        Ok(Self { speed, ..self })
    }

    /// The wheelbase \[m\].
    pub fn wheelbase(&self) -> f64 {
        self.wheelbase
    }

    /// The held speed \[m/s\], or `None` when the measured speed is used.
    pub fn held_speed(&self) -> Option<f64> {
        self.speed
    }

    /// Reference yaw rate \[rad/s\] at measured speed `u` \[m/s\] (ignored if
    /// the speed is held) and road-wheel command `delta` \[rad\].
    pub fn yaw_rate(&self, u: f64, delta: f64) -> f64 {
        self.speed.unwrap_or(u) * delta / self.wheelbase
    }
}
