//! The car's body footprint in the ground plane, and which cones it
//! strikes.

use serde::Serialize;

use bondsim_vehicle::params::VehicleParams;

use super::layout::Cone;
use crate::geometry::VehicleGeometry;

/// Body width beyond the track (a tyre's width and the body's flanks)
/// \[m\]: our choice, the vehicle parameters have no body width.
pub const WIDTH_OVER_TRACK: f64 = 0.25;
/// Front overhang beyond the front axle \[m\] (our choice, a typical
/// passenger car's).
pub const FRONT_OVERHANG: f64 = 0.85;
/// Rear overhang behind the rear axle \[m\] (our choice).
pub const REAR_OVERHANG: f64 = 1.0;

/// The body as a rectangle fixed to the car: `front` ahead of the cg,
/// `rear` behind it, `width` across, centred on the body's x axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Footprint {
    /// Width \[m\] (> 0); also the `b` of the ISO 3888 lane widths.
    pub width: f64,
    /// Distance of the front from the cg \[m\] (> 0).
    pub front: f64,
    /// Distance of the rear from the cg \[m\] (> 0).
    pub rear: f64,
}

impl Footprint {
    /// From the vehicle parameters: width = track + [`WIDTH_OVER_TRACK`],
    /// front = a + [`FRONT_OVERHANG`], rear = b + [`REAR_OVERHANG`]. Table
    /// 1: 1.79 m wide, 4.70 m long.
    pub fn from_params(p: &VehicleParams) -> Self {
        Self {
            width: p.body.track + WIDTH_OVER_TRACK,
            front: p.body.cg_to_front_axle + FRONT_OVERHANG,
            rear: p.body.cg_to_rear_axle + REAR_OVERHANG,
        }
    }

    /// The same from the loop's vehicle dimensions (track, `a`, `b`).
    pub fn from_geometry(g: &VehicleGeometry) -> Self {
        Self {
            width: g.track + WIDTH_OVER_TRACK,
            front: g.front_axle + FRONT_OVERHANG,
            rear: g.rear_axle + REAR_OVERHANG,
        }
    }

    /// Length \[m\].
    pub fn length(&self) -> f64 {
        self.front + self.rear
    }

    /// Whether the point (px, py) lies inside (or on the edge of) the
    /// footprint of a car with its cg at (x, y) and heading `psi` \[rad\].
    pub fn contains(&self, x: f64, y: f64, psi: f64, px: f64, py: f64) -> bool {
        let (s, c) = psi.sin_cos();
        let (dx, dy) = (px - x, py - y);
        let along = c * dx + s * dy;
        let across = -s * dx + c * dy;
        along <= self.front && along >= -self.rear && across.abs() <= 0.5 * self.width
    }

    /// The four corners (front left, front right, rear right, rear left,
    /// front left again) for plotting.
    pub fn outline(&self, x: f64, y: f64, psi: f64) -> [(f64, f64); 5] {
        let (s, c) = psi.sin_cos();
        let h = 0.5 * self.width;
        let p = |a: f64, b: f64| (x + c * a - s * b, y + s * a + c * b);
        let fl = p(self.front, h);
        [
            fl,
            p(self.front, -h),
            p(-self.rear, -h),
            p(-self.rear, h),
            fl,
        ]
    }
}

/// The cones struck along a run: a cone is struck when it lies inside the
/// footprint at any sample of the trace (cg `x`, `y`, heading `psi`).
/// Returns the indices of the struck cones, ascending, each once, with the
/// first sample at which it was inside.
pub fn struck(
    footprint: &Footprint,
    cones: &[Cone],
    x: &[f64],
    y: &[f64],
    psi: &[f64],
) -> Vec<(usize, usize)> {
    let reach = footprint
        .front
        .max(footprint.rear)
        .hypot(0.5 * footprint.width);
    let mut hit: Vec<Option<usize>> = vec![None; cones.len()];
    for i in 0..x.len().min(y.len()).min(psi.len()) {
        for (k, c) in cones.iter().enumerate() {
            if hit[k].is_none()
                && (c.x - x[i]).abs() <= reach
                && footprint.contains(x[i], y[i], psi[i], c.x, c.y)
            {
                hit[k] = Some(i);
            }
        }
    }
    hit.iter()
        .enumerate()
        .filter_map(|(k, h)| h.map(|i| (cones[k].index, i)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::course::layout::{Course, Layout};

    #[test]
    fn table_1_footprint() {
        let f = Footprint::from_params(&VehicleParams::default());
        assert!((f.width - 1.79).abs() < 1e-12);
        assert!((f.length() - 4.70).abs() < 1e-12);
        let plant = crate::vehicle_plant::VehiclePlant::new(
            bondsim_vehicle::Vehicle::new(VehicleParams::default()).unwrap(),
        );
        assert_eq!(Footprint::from_geometry(&plant.geometry()), f);
    }

    #[test]
    fn containment_by_hand() {
        let f = Footprint {
            width: 2.0,
            front: 2.0,
            rear: 3.0,
        };
        assert!(f.contains(0.0, 0.0, 0.0, 1.9, 0.9));
        assert!(!f.contains(0.0, 0.0, 0.0, 2.1, 0.0));
        assert!(f.contains(0.0, 0.0, 0.0, -2.9, -0.9));
        assert!(!f.contains(0.0, 0.0, 0.0, -3.1, 0.0));
        // Turned 90 deg left: the front points along +y.
        let q = std::f64::consts::FRAC_PI_2;
        assert!(f.contains(0.0, 0.0, q, 0.0, 1.9));
        assert!(!f.contains(0.0, 0.0, q, 1.1, 0.0));
        let o = f.outline(0.0, 0.0, q);
        assert!((o[0].0 + 1.0).abs() < 1e-12 && (o[0].1 - 2.0).abs() < 1e-12);
    }

    #[test]
    fn a_straight_run_through_lane_1_strikes_nothing_and_one_beside_it_strikes_a_row() {
        let l = Layout::new(Course::DoubleLaneChange, 1.8);
        let f = Footprint {
            width: 1.8,
            front: 2.0,
            rear: 2.7,
        };
        let x: Vec<f64> = (0..400).map(|i| -10.0 + 0.1 * i as f64).collect();
        let centre = vec![0.0; x.len()];
        let psi = vec![0.0; x.len()];
        // Lane 1 is 2.23 m wide: 0.215 m either side.
        assert!(struck(&f, &l.cones[..12], &x, &centre, &psi).is_empty());
        // 0.3 m to the left: the whole left row of section 1 (6 cones).
        let left = vec![0.3; x.len()];
        let s = struck(&f, &l.cones, &x, &left, &psi);
        let idx: Vec<usize> = s.iter().map(|h| h.0).collect();
        assert_eq!(idx, vec![0, 1, 2, 3, 4, 5]);
        // The first hit of cone 0 is when the front reaches x = 0.
        assert!((x[s[0].1] + 2.0).abs() < 0.1 + 1e-9);
    }
}
