//! Skyhook suspension control.

use serde::Deserialize;

use bondsim_sim::controller::{CmdId, Commands, Controller, MeasId, Measurements};

use super::default_period;
use crate::CORNERS;
use bondsim_sim::error::{ParamError, SetupError, positive, positive_or_inf};

/// Settings of [`Skyhook`] (scenario table `\[control.skyhook\]`).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SkyhookParams {
    /// Skyhook damping `bc` \[N s/m\]. Default 3328 (Table 1). Larger damps
    /// body motion more but passes more road input at wheel-hop frequency;
    /// much larger makes the discrete loop ring.
    pub damping: f64,
    /// Largest actuator force magnitude \[N\]. Default 4000. Too small clips
    /// the skyhook force on rough roads; `inf` for an ideal actuator.
    pub force_limit: f64,
    /// Update period \[s\]. Default 1e-3. Larger adds phase lag; beyond
    /// about 10 ms the loop loses its damping at wheel-hop frequency.
    pub period: f64,
}

impl Default for SkyhookParams {
    fn default() -> Self {
        Self {
            damping: 3328.0,
            force_limit: 4000.0,
            period: default_period(),
        }
    }
}

impl SkyhookParams {
    /// Checks every value.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("damping", self.damping)?;
        positive_or_inf("force_limit", self.force_limit)?;
        positive("period", self.period)?;
        Ok(())
    }
}

/// Skyhook damping at each corner: the actuator force opposes the absolute
/// vertical velocity of the body corner,
/// `suspension_force_<i> = clamp(-bc body_corner_velocity_<i>, +-limit)`.
///
/// Reads `body_corner_velocity_<i>` \[m/s, up\]; writes
/// `suspension_force_<i>` \[N, pushes the body up\], `<i>` in fl, fr, rl, rr.
///
/// ```
/// use bondsim_drive::controller::{Skyhook, SkyhookParams};
/// use bondsim_sim::controller::{Commands, Controller, Measurements};
/// let names = |p: &str| ["fl", "fr", "rl", "rr"].map(|c| format!("{p}_{c}")).to_vec();
/// let mut meas = Measurements::new(names("body_corner_velocity"));
/// let mut cmd = Commands::new(names("suspension_force"));
/// let mut sky = Skyhook::new(SkyhookParams::default()).unwrap();
/// sky.bind(&meas, &mut cmd).unwrap();
/// let v = meas.id("body_corner_velocity_fl").unwrap();
/// meas.set(v, 0.1); // corner moving up
/// sky.update(0.0, &meas, &mut cmd);
/// let f = cmd.claim("suspension_force_fl"); // same claimant: returns the id again
/// assert!((cmd.get(f.unwrap()) + 332.8).abs() < 1e-9);
/// ```
#[derive(Debug, Clone)]
pub struct Skyhook {
    params: SkyhookParams,
    slots: Option<Vec<(MeasId, CmdId)>>,
}

impl Skyhook {
    /// A skyhook controller; fails on invalid settings.
    pub fn new(params: SkyhookParams) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            params,
            slots: None,
        })
    }
}

impl Controller for Skyhook {
    fn period(&self) -> f64 {
        self.params.period
    }

    fn bind(&mut self, meas: &Measurements, cmd: &mut Commands) -> Result<(), SetupError> {
        let mut slots = Vec::with_capacity(4);
        for c in CORNERS {
            slots.push((
                meas.id(&format!("body_corner_velocity_{c}"))?,
                cmd.claim(&format!("suspension_force_{c}"))?,
            ));
        }
        self.slots = Some(slots);
        Ok(())
    }

    fn update(&mut self, _t: f64, meas: &Measurements, cmd: &mut Commands) {
        let Some(slots) = &self.slots else { return };
        let lim = self.params.force_limit;
        for &(m, c) in slots.iter() {
            let f = (-self.params.damping * meas.get(m)).clamp(-lim, lim);
            cmd.set(c, if f.is_nan() { 0.0 } else { f });
        }
    }

    fn name(&self) -> &str {
        "skyhook"
    }
}
