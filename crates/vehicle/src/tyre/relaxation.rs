//! Carcass compliance: the first-order relaxation-length tyre.
//!
//! The steady-state laws of this module ([`super::LinearTyre`],
//! [`super::PacejkaTyre`], [`super::DugoffTyre`]) give the force from the
//! wheel's slip at once. A real tyre's carcass first has to deflect: the
//! force builds up over a rolled distance, the relaxation length sigma, and
//! at rest the deflected carcass is a spring, not a damper. This is the
//! single-contact-point transient model (Pacejka, *Tire and Vehicle
//! Dynamics*, ch. 7; the SAE relaxation-length model of Bernard and Clover,
//! SAE 950311) with a Kelvin-Voigt carcass damper and a sliding limit. See
//! `docs/vehicle-model.md`, "Relaxation-length tyre", for the derivation.
//!
//! Per wheel the states are the carcass deflections u_x (along the wheel
//! heading) and u_y (across it), m. With kappa' = u_x / sigma_x and
//! alpha' = u_y / sigma_y (the transient slips):
//!
//! ```text
//! e    = max(0, |(Sl kappa', C_alpha alpha' / N0)| / mu - 1)   (0 for linear_uncapped)
//! V_r  = max(|v_l|, v_slide e)
//! u_x' = (v_s - V_r kappa') / (1 + tau_c V_r / sigma_x)
//! u_y' = (v_t - V_r alpha') / (1 + tau_c V_r / sigma_y)
//! kappa_p = (u_x + tau_c u_x') / sigma_x,   alpha_p = (u_y + tau_c u_y') / sigma_y
//! (F_L, F_C) = law(kappa_p, alpha_p; N, N0)
//! ```
//!
//! kappa_p and alpha_p are the contact patch's slips: in steady state
//! (u' = 0) they equal the wheel's, v_s / |v_l| and v_t / |v_l|, so the
//! forces are the steady law's; at rest (V_r = 0) u' = (v_s, v_t) and the
//! force is k u + tau_c k u' with k = Sl N / sigma_x (longitudinal) and
//! C_alpha (N / N0) / sigma_y (lateral).

use super::slip::regularised_speed;
use super::{MIN_NOMINAL_LOAD, TyreInput};
use crate::params::{TyreModelKind, VehicleParams};

/// The parameters of the carcass model, with the slopes of the steady law
/// that define its friction limit (see the [module documentation](self)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Relaxation {
    /// Longitudinal relaxation length sigma_x, m (`tyre.relaxation_length_long`).
    pub length_long: f64,
    /// Lateral relaxation length sigma_y, m (`tyre.relaxation_length_lat`).
    pub length_lat: f64,
    /// Carcass damping time tau_c, s (`tyre.carcass_damping_time`).
    pub damping_time: f64,
    /// Patch sliding speed v_slide, m/s (`tyre.relaxation_sliding_speed`).
    pub sliding_speed: f64,
    /// Longitudinal slope Sl, N per N per unit slip.
    pub slip_slope: f64,
    /// Cornering stiffness of one tyre at its nominal load, C_alpha, N/rad.
    pub cornering_stiffness: f64,
    /// Road friction mu.
    pub road_friction: f64,
    /// Whether the law has a friction limit (every law but
    /// `linear_uncapped`); without one the patch never slides.
    pub friction_limit: bool,
    /// The laws' regularisation speed v_eps, m/s: only used to hand the
    /// patch slips to the laws as slip velocities (the laws divide by
    /// d(v_l) again, so the slips reach them unchanged).
    pub regularisation_speed: f64,
}

impl Relaxation {
    /// The carcass model of a (validated) parameter set. It is built
    /// whether or not `tyre.relaxation` is on.
    pub fn new(params: &VehicleParams) -> Self {
        let t = &params.tyre;
        Relaxation {
            length_long: t.relaxation_length_long,
            length_lat: t.relaxation_length_lat,
            damping_time: t.carcass_damping_time,
            sliding_speed: t.relaxation_sliding_speed,
            slip_slope: t.slip_slope,
            cornering_stiffness: params.cornering_stiffness_per_wheel(),
            road_friction: t.road_friction,
            friction_limit: t.model != TyreModelKind::LinearUncapped,
            regularisation_speed: t.regularisation_speed,
        }
    }

    /// The speed V_r at which the deflections relax, m/s: |v_l|, or the
    /// sliding speed v_slide e when the deflection is beyond the friction
    /// limit by the factor 1 + e and that is faster.
    #[inline]
    pub fn relaxation_speed(&self, v_l: f64, defl_x: f64, defl_y: f64, nominal_load: f64) -> f64 {
        let speed = v_l.abs();
        if !self.friction_limit {
            return speed;
        }
        let long = self.slip_slope * defl_x / self.length_long;
        let lat = self.cornering_stiffness / nominal_load.max(MIN_NOMINAL_LOAD) * defl_y
            / self.length_lat;
        let excess = long.hypot(lat) / self.road_friction - 1.0;
        if excess > 0.0 {
            speed.max(self.sliding_speed * excess)
        } else {
            speed
        }
    }

    /// The deflection rates (u_x', u_y'), m/s, from the wheel's slip
    /// velocity v_s = Rw omega - v_l, its lateral velocity v_t, its
    /// longitudinal velocity v_l (all m/s), the deflections (m) and the
    /// tyre's nominal load (N).
    #[inline]
    pub fn deflection_rates(
        &self,
        v_s: f64,
        v_t: f64,
        v_l: f64,
        defl_x: f64,
        defl_y: f64,
        nominal_load: f64,
    ) -> (f64, f64) {
        let v_r = self.relaxation_speed(v_l, defl_x, defl_y, nominal_load);
        let rate_x = (v_s - v_r * defl_x / self.length_long)
            / (1.0 + self.damping_time * v_r / self.length_long);
        let rate_y = (v_t - v_r * defl_y / self.length_lat)
            / (1.0 + self.damping_time * v_r / self.length_lat);
        (rate_x, rate_y)
    }

    /// The contact patch's slips (kappa_p, alpha_p) from the deflections
    /// and their rates.
    #[inline]
    pub fn patch_slips(&self, defl: (f64, f64), rate: (f64, f64)) -> (f64, f64) {
        (
            (defl.0 + self.damping_time * rate.0) / self.length_long,
            (defl.1 + self.damping_time * rate.1) / self.length_lat,
        )
    }

    /// The input that makes a steady law evaluate the patch slips: slip
    /// velocities kappa_p d(v_l) and alpha_p d(v_l), which the law divides
    /// by d(v_l) again.
    #[inline]
    pub fn law_input(
        &self,
        slips: (f64, f64),
        v_l: f64,
        normal_force: f64,
        nominal_load: f64,
    ) -> TyreInput {
        let d = regularised_speed(v_l, self.regularisation_speed);
        TyreInput {
            slip_velocity: slips.0 * d,
            long_velocity: v_l,
            lat_velocity: slips.1 * d,
            normal_force,
            nominal_load,
        }
    }

    /// Longitudinal carcass stiffness at normal load N, Sl N / sigma_x, N/m.
    pub fn stiffness_long(&self, normal_force: f64) -> f64 {
        self.slip_slope * normal_force.max(0.0) / self.length_long
    }

    /// Lateral carcass stiffness at normal load N, C_alpha (N / N0) /
    /// sigma_y, N/m.
    pub fn stiffness_lat(&self, normal_force: f64, nominal_load: f64) -> f64 {
        self.cornering_stiffness * normal_force.max(0.0)
            / nominal_load.max(MIN_NOMINAL_LOAD)
            / self.length_lat
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tyre::{AnyTyre, TyreModel};

    fn relax() -> (Relaxation, AnyTyre, f64) {
        let p = VehicleParams::default();
        (
            Relaxation::new(&p),
            AnyTyre::from_params(&p),
            p.nominal_load_front(),
        )
    }

    #[test]
    fn steady_state_is_the_steady_law() {
        let (r, tyre, n0) = relax();
        for (v_l, v_s, v_t) in [(12.5f64, -0.5, 0.3), (20.0, 0.1, -1.0), (30.0, -30.0, 0.0)] {
            // u' = 0 at u = sigma v / |v_l|, below the friction limit.
            let (ux, uy) = (
                r.length_long * v_s / v_l.abs(),
                r.length_lat * v_t / v_l.abs(),
            );
            let rate = r.deflection_rates(v_s, v_t, v_l, ux, uy, n0);
            let steady = tyre.forces(&TyreInput {
                slip_velocity: v_s,
                long_velocity: v_l,
                lat_velocity: v_t,
                normal_force: n0,
                nominal_load: n0,
            });
            let f = tyre.forces(&r.law_input(r.patch_slips((ux, uy), rate), v_l, n0, n0));
            if v_s.abs() < 1.0 {
                assert!(rate.0.abs() < 1e-12 && rate.1.abs() < 1e-12, "{rate:?}");
                assert!((f.long - steady.long).abs() < 1e-9 * n0, "{f:?} {steady:?}");
                assert!((f.lat - steady.lat).abs() < 1e-9 * n0, "{f:?} {steady:?}");
            } else {
                // A locked wheel: the sliding term keeps the slip a little
                // below 1 (here 20 / (20 + v_slide e)), on the friction
                // limit all the same.
                assert!((f.magnitude() - n0).abs() < 1e-9 * n0, "{f:?}");
            }
        }
    }

    #[test]
    fn at_rest_it_is_a_spring_with_a_damper() {
        let (r, tyre, n0) = relax();
        let (ux, uy) = (0.002, -0.001);
        let rate = r.deflection_rates(0.01, 0.02, 0.0, ux, uy, n0);
        assert_eq!(rate, (0.01, 0.02));
        let f = tyre.forces(&r.law_input(r.patch_slips((ux, uy), rate), 0.0, n0, n0));
        let kx = r.stiffness_long(n0);
        let ky = r.stiffness_lat(n0, n0);
        assert!((f.long - kx * (ux + r.damping_time * 0.01)).abs() < 1e-9 * n0);
        assert!((f.lat + ky * (uy + r.damping_time * 0.02)).abs() < 1e-9 * n0);
    }

    #[test]
    fn a_deflection_beyond_the_friction_limit_relaxes_by_sliding() {
        let (r, _, n0) = relax();
        // At rest, a carcass wound up to kappa' = -1 unwinds at v_slide e.
        let e = r.slip_slope / r.road_friction - 1.0;
        let v_r = r.relaxation_speed(0.0, -r.length_long, 0.0, n0);
        assert!((v_r - r.sliding_speed * e).abs() < 1e-12);
        // Inside the limit, only the rolling speed relaxes it.
        assert_eq!(r.relaxation_speed(-3.0, 0.001, 0.001, n0), 3.0);
    }
}
