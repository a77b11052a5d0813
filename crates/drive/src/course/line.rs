//! The driver's line: the path the driver follows through a cone layout.
//!
//! The lanes' centre lines, joined by quintic lane changes
//! ([`crate::path::Path::lanes`], continuous curvature). A
//! lane change confined to the gap between two gated sections is needlessly
//! sharp: the car has slack in the lanes (a lane is `0.1 b + 0.25` m or
//! more wider than the car). So each lane change starts a distance `d`
//! before the end of its lane and ends `d` after the start of the next,
//! with the largest `d` (at most the whole first lane, half the middle one)
//! for which a car driven *exactly* on the path, its body along the path's
//! tangent, keeps [`CLEARANCE`] from every cone (or [`RELAXED`] of the
//! best clearance any `d` gives, when that is less). The longer lane change
//! lowers the peak path curvature (by half and more on ISO 3888-1) and so
//! the lateral acceleration a speed needs; what is left of the clearance is
//! the room for the driver's tracking error.

use thiserror::Error;

use crate::path::{Path, PathError};

use super::footprint::Footprint;
use super::layout::{Cone, Layout};

/// Clearance of the ideal run from every cone \[m\] (our choice): half the
/// smallest slack of ISO 3888-1's first lane for a 1.8 m car is 0.11 m.
/// Where no lane change keeps that much (ISO 3888-2's first: at most 0.094
/// m for Table 1's 4.70 m body, whose rear swings out of lane 1 as the car
/// turns), [`RELAXED`] of the best clearance any length gives.
pub const CLEARANCE: f64 = 0.1;
/// Share of the best achievable clearance required when that is below
/// [`CLEARANCE`] \[-\].
pub const RELAXED: f64 = 0.8;
/// Default straight run-up before the entry line \[m\]: the car starts
/// this far before it (the ISO 3888 procedures' value and the scenario
/// key `driver.path.entry`'s default). At 130 km/h it is 1.7 s of
/// driving, time for the speed hold and the path follower to settle after
/// the start.
pub const LEAD_IN: f64 = 60.0;
/// Straight after the exit line \[m\].
pub const EXIT: f64 = 40.0;
/// Resolution of the search for `d` \[m\].
const D_STEP: f64 = 0.1;

/// Why a course's path could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CourseError {
    /// No lane change, however long, lets the car pass two gated sections
    /// even when driven exactly on the path.
    #[error(
        "a {width:.2} m wide, {length:.2} m long car cannot pass the cones of sections {from} and {to} even exactly on the lane centres, whatever the lane change's length (lanes {from_width:.2} and {to_width:.2} m wide; best clearance {best:.3} m)"
    )]
    CannotPass {
        /// The car's width \[m\].
        width: f64,
        /// The car's length \[m\].
        length: f64,
        /// The section the lane change leaves (1 or 3).
        from: u8,
        /// The section it enters (3 or 5).
        to: u8,
        /// Width of the lane left \[m\].
        from_width: f64,
        /// Width of the lane entered \[m\].
        to_width: f64,
        /// The best clearance any length gives \[m\] (<= 0).
        best: f64,
    },
    /// The run-up is negative or not finite.
    #[error("the run-up before the entry line: expected a finite length >= 0 m, found {0}")]
    LeadIn(f64),
    /// The path itself could not be built.
    #[error("the course's path: {0}")]
    Path(#[from] PathError),
}

/// The driver's path through a layout, in the vehicle's coordinates: the
/// car starts at the origin, `lead_in` before the entry line, so course
/// coordinates are `(x - lead_in, y)`.
#[derive(Debug, Clone)]
pub struct CoursePath {
    /// The path.
    pub path: Path,
    /// Straight run-up from the start to the entry line \[m\].
    pub lead_in: f64,
    /// Extension of each lane change into the lanes around it \[m\].
    pub extension: [f64; 2],
    /// Smallest distance of the ideal run's body from a cone \[m\].
    pub clearance: f64,
    /// Largest path curvature \[1/m\].
    pub peak_curvature: f64,
}

/// Distance of a point from the footprint (positive outside, negative
/// inside: minus the distance to the nearest edge).
fn distance(f: &Footprint, x: f64, y: f64, psi: f64, px: f64, py: f64) -> f64 {
    let (s, c) = psi.sin_cos();
    let (dx, dy) = (px - x, py - y);
    let along = c * dx + s * dy;
    let across = (-s * dx + c * dy).abs();
    let ox = (along - f.front).max(-f.rear - along).max(0.0);
    let oy = (across - 0.5 * f.width).max(0.0);
    if ox > 0.0 || oy > 0.0 {
        ox.hypot(oy)
    } else {
        -(f.front - along)
            .min(along + f.rear)
            .min(0.5 * f.width - across)
    }
}

/// Smallest distance of the body from the cones when the cg runs exactly
/// along `path` (course coordinates `x - lead_in`).
pub fn ideal_clearance(path: &Path, lead_in: f64, f: &Footprint, cones: &[Cone]) -> f64 {
    let lo = cones.iter().map(|c| c.x).fold(f64::INFINITY, f64::min) - f.front.max(f.rear) - 1.0;
    let hi =
        cones.iter().map(|c| c.x).fold(f64::NEG_INFINITY, f64::max) + f.front.max(f.rear) + 1.0;
    let mut best = f64::INFINITY;
    let n = (path.length() / 0.05).ceil() as usize;
    for k in 0..=n {
        let s = path.length() * k as f64 / n as f64;
        let (x, y, _) = path.at(s);
        let x = x - lead_in;
        if x < lo || x > hi {
            continue;
        }
        let psi = path.tangent(s);
        for c in cones {
            if (c.x - x).abs() < f.front.max(f.rear) + f.width {
                best = best.min(distance(f, x, y, psi, c.x, c.y));
            }
        }
    }
    best
}

fn build(layout: &Layout, d: [f64; 2], lead_in: f64) -> Result<Path, PathError> {
    let [l1, l3, l5] = layout.lanes;
    let stations = [
        (l1.x_start, l1.centre),
        (l1.x_end - d[0], l1.centre),
        (l3.x_start + d[0], l3.centre),
        (l3.x_end - d[1], l3.centre),
        (l5.x_start + d[1], l5.centre),
        (l5.x_end + EXIT, l5.centre),
    ];
    let shifted: Vec<(f64, f64)> = stations.iter().map(|&(x, y)| (x + lead_in, y)).collect();
    Path::lanes(&shifted, lead_in)
}

/// The path for `layout` and a car of footprint `f` that starts `lead_in`
/// \[m\] (>= 0; [`LEAD_IN`] by default) before the entry line, or why the
/// course cannot be driven by that car (no lane change lets the car pass
/// the cones even when followed exactly: the car is too long or too wide
/// for the lanes).
///
/// ```
/// use bondsim_drive::course::{Course, Footprint, Layout, LEAD_IN, course_path};
/// let f = Footprint { width: 1.79, front: 2.02, rear: 2.68 };
/// let cp = course_path(&Layout::new(Course::DoubleLaneChange, f.width), &f, LEAD_IN).unwrap();
/// assert!(cp.clearance > 0.07);
/// // A 2.4 m wide car in lanes laid out for 1.79 m: no path.
/// let wide = Footprint { width: 2.4, ..f };
/// assert!(course_path(&Layout::new(Course::DoubleLaneChange, 1.79), &wide, LEAD_IN).is_err());
/// ```
pub fn course_path(
    layout: &Layout,
    f: &Footprint,
    lead_in: f64,
) -> Result<CoursePath, CourseError> {
    if !(lead_in.is_finite() && lead_in >= 0.0) {
        return Err(CourseError::LeadIn(lead_in));
    }
    let [l1, l3, l5] = layout.lanes;
    let max = [
        (l1.x_end - l1.x_start).min(0.5 * (l3.x_end - l3.x_start)),
        (0.5 * (l3.x_end - l3.x_start)).min(l5.x_end - l5.x_start),
    ];
    // Each lane change on its own: its cones are those of its two lanes.
    let mut d = [0.0, 0.0];
    for j in 0..2 {
        let cones: Vec<Cone> = layout
            .cones
            .iter()
            .filter(|c| c.section == [1, 3][j] || c.section == [3, 5][j])
            .copied()
            .collect();
        let clearance = |dj: f64| -> Result<f64, CourseError> {
            let mut t = d;
            t[j] = dj;
            let p = build(layout, t, lead_in)?;
            Ok(ideal_clearance(&p, lead_in, f, &cones))
        };
        // The clearance need not fall monotonically with d: scan.
        let steps = (max[j] / D_STEP).floor() as usize;
        let scan: Vec<(f64, f64)> = (0..=steps)
            .map(|k| {
                let dj = k as f64 * D_STEP;
                clearance(dj).map(|c| (dj, c))
            })
            .collect::<Result<_, _>>()?;
        let top = scan.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        if top <= 0.0 {
            return Err(CourseError::CannotPass {
                width: f.width,
                length: f.length(),
                from: [1, 3][j],
                to: [3, 5][j],
                from_width: layout.lanes[j].width,
                to_width: layout.lanes[j + 1].width,
                best: top,
            });
        }
        let required = CLEARANCE.min(RELAXED * top);
        let best = scan
            .iter()
            .filter(|p| p.1 >= required)
            .map(|p| p.0)
            .fold(0.0, f64::max);
        d[j] = best;
    }
    let path = build(layout, d, lead_in)?;
    let clearance = ideal_clearance(&path, lead_in, f, &layout.cones);
    let n = (path.length() / 0.1).ceil() as usize;
    let peak_curvature = (0..=n)
        .map(|k| path.curvature(path.length() * k as f64 / n as f64).abs())
        .fold(0.0, f64::max);
    Ok(CoursePath {
        path,
        lead_in,
        extension: d,
        clearance,
        peak_curvature,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::course::footprint::struck;
    use crate::course::layout::Course;

    fn car() -> Footprint {
        Footprint {
            width: 1.79,
            front: 2.02,
            rear: 2.68,
        }
    }

    #[test]
    fn the_path_threads_every_gate_with_the_clearance() {
        for course in [Course::DoubleLaneChange, Course::ObstacleAvoidance] {
            let f = car();
            let layout = Layout::new(course, f.width);
            let cp = course_path(&layout, &f, LEAD_IN).unwrap();
            assert!(cp.clearance >= 0.07, "{course:?}: {}", cp.clearance);
            // Driven exactly, along the tangent, it strikes no cone; 0.3 m
            // to the left of it, it does.
            let n = 4000;
            let (mut x, mut y, mut psi) = (vec![], vec![], vec![]);
            for k in 0..=n {
                let s = cp.path.length() * k as f64 / n as f64;
                let (px, py, _) = cp.path.at(s);
                x.push(px - LEAD_IN);
                y.push(py);
                psi.push(cp.path.tangent(s));
            }
            assert!(struck(&f, &layout.cones, &x, &y, &psi).is_empty());
            let shifted: Vec<f64> = y.iter().map(|v| v + 0.3).collect();
            assert!(!struck(&f, &layout.cones, &x, &shifted, &psi).is_empty());
            // In each lane's middle the path is on the lane's centre line.
            for l in &layout.lanes[..2] {
                let xm = 0.5 * (l.x_start + l.x_end);
                let q = cp.path.project(xm + LEAD_IN, l.centre, None);
                assert!(q.lateral.abs() < 0.05, "{course:?} {l:?}: {q:?}");
            }
            // The extension lowers the peak curvature below that of lane
            // changes confined to the gaps (15/8 h / L slope, 5.77 h / L^2).
            let h = layout.lanes[1].centre - layout.lanes[0].centre;
            let gap = layout.sections[1];
            assert!(cp.extension[0] > 0.5, "{:?}", cp.extension);
            assert!(cp.peak_curvature < 0.8 * 5.7735 * h / (gap * gap));
            eprintln!(
                "{course:?}: extensions {:?} m, clearance {:.3} m, peak curvature {:.4} 1/m",
                cp.extension, cp.clearance, cp.peak_curvature
            );
        }
    }

    #[test]
    fn a_car_too_wide_for_the_lanes_cannot_be_given_a_path() {
        // Lanes laid out for 1.8 m, a 2.3 m wide car.
        let layout = Layout::new(Course::DoubleLaneChange, 1.8);
        let f = Footprint {
            width: 2.3,
            ..car()
        };
        let e = course_path(&layout, &f, LEAD_IN).unwrap_err().to_string();
        assert!(e.contains("cannot pass the cones"), "{e}");
        // A long car: its rear swings into the cones of lane 1.
        let long = Footprint {
            front: 3.5,
            rear: 4.5,
            ..car()
        };
        let e = course_path(
            &Layout::new(Course::ObstacleAvoidance, 1.79),
            &long,
            LEAD_IN,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("cannot pass the cones of sections 1 and 3"),
            "{e}"
        );
    }
}
