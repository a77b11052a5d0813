//! Paths in the ground plane for the path-following driver: a polyline
//! through given points, or a standard course (straight, circle, the
//! ISO 3888 lane changes' centre lines).
//!
//! Coordinates are those of the vehicle outputs `x`, `y` \[m\]: the start
//! pose is the origin, heading along +x, `y` to the left.

use thiserror::Error;

/// Why a path could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PathError {
    /// Fewer than two distinct points.
    #[error("a path needs at least 2 distinct points, found {found}")]
    TooFewPoints {
        /// Distinct points given.
        found: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("path point {} is not finite: ({x}, {y})", index + 1)]
    NonFinite {
        /// 0-based index of the point in the list as given (the message
        /// counts from 1, as for [`PathError::TurnsBack`]).
        index: usize,
        /// x \[m\].
        x: f64,
        /// y \[m\].
        y: f64,
    },
    /// The path turns by more than [`MAX_TURN_DEG`] at a point: it
    /// doubles back on itself (points out of order, a sign error) or has a
    /// corner no car can drive.
    #[error(
        "at point {} ({x}, {y}) the path turns by {turn_deg:.0} deg, more than {MAX_TURN_DEG} deg: it doubles back on itself",
        index + 1
    )]
    TurnsBack {
        /// 0-based index of the point in the list as given.
        index: usize,
        /// x \[m\].
        x: f64,
        /// y \[m\].
        y: f64,
        /// The change of direction there \[deg\], in (90, 180].
        turn_deg: f64,
    },
    /// A geometric parameter is out of range.
    #[error("`{key}`: expected {expected}, found {found}")]
    Param {
        /// The parameter.
        key: &'static str,
        /// What is valid.
        expected: &'static str,
        /// The value.
        found: f64,
    },
}

/// Where a point lies relative to a path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Arc length of the closest path point \[m\].
    pub s: f64,
    /// Signed distance from the path, left of it positive \[m\].
    pub lateral: f64,
    /// Heading of the path's tangent there \[rad\].
    pub heading: f64,
    /// Index of the segment it lies on.
    pub segment: usize,
}

/// A polyline with arc length, tangent heading and curvature at its
/// vertices.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    x: Vec<f64>,
    y: Vec<f64>,
    s: Vec<f64>,
    heading: Vec<f64>,
    curvature: Vec<f64>,
}

/// Largest change of direction at a point of a path \[deg\].
///
/// WHY 90: the curvature at a point is that of the circle through it and
/// its neighbours, `2 sin(turn) / chord`, which grows with the turn only up
/// to 90 deg; past it the circle grows again (a reversal, 180 deg, gives
/// curvature 0), so the follower's feed-forward would steer less into a
/// sharper corner, and a point whose next segment runs back along the last
/// one is closest to two parts of the path at once. A path that turns back
/// on itself is almost always a mistake (unsorted points, a sign error);
/// a real hairpin is drawn with points every metre or two.
pub const MAX_TURN_DEG: f64 = 90.0;

/// Spacing of the points of the standard courses \[m\].
pub const COURSE_SPACING: f64 = 0.25;

fn param(key: &'static str, expected: &'static str, v: f64, ok: bool) -> Result<(), PathError> {
    if ok && v.is_finite() {
        Ok(())
    } else {
        Err(PathError::Param {
            key,
            expected,
            found: v,
        })
    }
}

impl Path {
    /// The polyline through `points` (x, y) \[m\]; repeated consecutive
    /// points are dropped. Curvature at a vertex is that of the circle
    /// through it and its neighbours (zero at the ends). A turn of more
    /// than [`MAX_TURN_DEG`] at a point is an error
    /// ([`PathError::TurnsBack`]).
    ///
    /// ```
    /// use bondsim_drive::path::Path;
    /// let p = Path::from_points(&[(0.0, 0.0), (10.0, 0.0)]).unwrap();
    /// let q = p.project(4.0, 1.5, None);
    /// assert_eq!((q.s, q.lateral), (4.0, 1.5));
    /// assert!(Path::from_points(&[(0.0, 0.0)]).is_err());
    /// ```
    pub fn from_points(points: &[(f64, f64)]) -> Result<Self, PathError> {
        let mut x: Vec<f64> = Vec::with_capacity(points.len());
        let mut y: Vec<f64> = Vec::with_capacity(points.len());
        // Index of each kept point in `points`, for messages.
        let mut given: Vec<usize> = Vec::with_capacity(points.len());
        for (i, &(px, py)) in points.iter().enumerate() {
            if !(px.is_finite() && py.is_finite()) {
                return Err(PathError::NonFinite {
                    index: i,
                    x: px,
                    y: py,
                });
            }
            if let (Some(&lx), Some(&ly)) = (x.last(), y.last())
                && (px - lx).hypot(py - ly) < 1e-9
            {
                continue;
            }
            x.push(px);
            y.push(py);
            given.push(i);
        }
        let n = x.len();
        if n < 2 {
            return Err(PathError::TooFewPoints { found: n });
        }
        let mut s = vec![0.0; n];
        for i in 1..n {
            s[i] = s[i - 1] + (x[i] - x[i - 1]).hypot(y[i] - y[i - 1]);
        }
        let seg_heading: Vec<f64> = (0..n - 1)
            .map(|i| (y[i + 1] - y[i]).atan2(x[i + 1] - x[i]))
            .collect();
        let mut heading = vec![0.0; n];
        let mut curvature = vec![0.0; n];
        heading[0] = seg_heading[0];
        heading[n - 1] = seg_heading[n - 2];
        for i in 1..n - 1 {
            let d = wrap(seg_heading[i] - seg_heading[i - 1]);
            // A hair's tolerance: a right-angle corner computed through
            // atan2 may come out a few ulps above 90 deg.
            if d.abs() > MAX_TURN_DEG.to_radians() * (1.0 + 1e-12) {
                return Err(PathError::TurnsBack {
                    index: given[i],
                    x: x[i],
                    y: y[i],
                    turn_deg: d.abs().to_degrees(),
                });
            }
            heading[i] = seg_heading[i - 1] + 0.5 * d;
            // Circle through three points: kappa = 2 sin(turn) / chord.
            let chord = (x[i + 1] - x[i - 1]).hypot(y[i + 1] - y[i - 1]);
            curvature[i] = 2.0 * d.sin() / chord;
        }
        Ok(Self {
            x,
            y,
            s,
            heading,
            curvature,
        })
    }

    /// A straight line of `length` \[m\] (> 0) along +x.
    pub fn straight(length: f64) -> Result<Self, PathError> {
        param("length", "a finite number > 0, in m", length, length > 0.0)?;
        Self::from_points(&[(0.0, 0.0), (length, 0.0)])
    }

    /// `lead_in` \[m\] straight along +x, then a circle of `radius` \[m\]
    /// (> 0) turning left (`left = true`) or right, for `angle` \[rad\]
    /// (> 0) of arc, at [`COURSE_SPACING`].
    pub fn circle(radius: f64, left: bool, lead_in: f64, angle: f64) -> Result<Self, PathError> {
        param("radius", "a finite number > 0, in m", radius, radius > 0.0)?;
        param(
            "lead_in",
            "a finite number >= 0, in m",
            lead_in,
            lead_in >= 0.0,
        )?;
        param("angle", "a finite number > 0, in rad", angle, angle > 0.0)?;
        let side = if left { 1.0 } else { -1.0 };
        let m = (lead_in / COURSE_SPACING).ceil() as usize;
        let mut pts: Vec<(f64, f64)> = (0..=m)
            .map(|k| (lead_in * k as f64 / m.max(1) as f64, 0.0))
            .collect();
        let n = ((radius * angle / COURSE_SPACING).ceil() as usize).clamp(8, 2_000_000);
        for k in 1..=n {
            let a = angle * k as f64 / n as f64;
            pts.push((lead_in + radius * a.sin(), side * radius * (1.0 - a.cos())));
        }
        Self::from_points(&pts)
    }

    /// A lane-change centre line: `y(x)` from `stations` (x \[m\], lane
    /// centre y \[m\]) held constant between consecutive stations of equal
    /// y and blended by a quintic smoothstep (continuous curvature) where y
    /// changes; extended `lead_in` \[m\] before the first station.
    pub fn lanes(stations: &[(f64, f64)], lead_in: f64) -> Result<Self, PathError> {
        param(
            "lead_in",
            "a finite number >= 0, in m",
            lead_in,
            lead_in >= 0.0,
        )?;
        if stations.len() < 2 {
            return Err(PathError::TooFewPoints {
                found: stations.len(),
            });
        }
        let x0 = stations[0].0 - lead_in;
        let x_end = stations[stations.len() - 1].0;
        let n = ((x_end - x0) / COURSE_SPACING).ceil().max(1.0) as usize;
        let mut pts = Vec::with_capacity(n + 1);
        for k in 0..=n {
            let x = x0 + (x_end - x0) * k as f64 / n as f64;
            let j = stations
                .partition_point(|st| st.0 <= x)
                .clamp(1, stations.len() - 1);
            let (xa, ya) = stations[j - 1];
            let (xb, yb) = stations[j];
            let y = if x <= xa {
                ya
            } else {
                let t = ((x - xa) / (xb - xa)).clamp(0.0, 1.0);
                ya + (yb - ya) * t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
            };
            pts.push((x, y));
        }
        Self::from_points(&pts)
    }

    /// Total length \[m\].
    pub fn length(&self) -> f64 {
        self.s[self.s.len() - 1]
    }

    /// The vertices (x, y) \[m\].
    pub fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.x.iter().copied().zip(self.y.iter().copied())
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Always false: a path has at least two points.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The point (x, y) \[m\] and tangent heading \[rad\] at arc length `s`
    /// (clamped to the path; beyond the end the last segment is extended).
    pub fn at(&self, s: f64) -> (f64, f64, f64) {
        let n = self.x.len();
        let i = self.s.partition_point(|&v| v <= s).clamp(1, n - 1) - 1;
        let ds = self.s[i + 1] - self.s[i];
        let w = (s - self.s[i]) / ds;
        let w = w.max(0.0);
        let x = self.x[i] + w * (self.x[i + 1] - self.x[i]);
        let y = self.y[i] + w * (self.y[i + 1] - self.y[i]);
        let h = (self.y[i + 1] - self.y[i]).atan2(self.x[i + 1] - self.x[i]);
        (x, y, h)
    }

    /// Tangent heading \[rad\] at arc length `s`, interpolated between
    /// the vertex headings (smooth along a finely sampled curve, where the
    /// segment heading of [`Path::at`] steps at every vertex).
    pub fn tangent(&self, s: f64) -> f64 {
        let n = self.x.len();
        let i = self.s.partition_point(|&v| v <= s).clamp(1, n - 1) - 1;
        let w = ((s - self.s[i]) / (self.s[i + 1] - self.s[i])).clamp(0.0, 1.0);
        self.heading[i] + w * wrap(self.heading[i + 1] - self.heading[i])
    }

    /// Curvature \[1/m, left positive\] at arc length `s`, interpolated
    /// between vertices.
    pub fn curvature(&self, s: f64) -> f64 {
        let n = self.x.len();
        let i = self.s.partition_point(|&v| v <= s).clamp(1, n - 1) - 1;
        let w = ((s - self.s[i]) / (self.s[i + 1] - self.s[i])).clamp(0.0, 1.0);
        self.curvature[i] + w * (self.curvature[i + 1] - self.curvature[i])
    }

    /// Projects (px, py) onto the path. With `hint` (the segment of the
    /// previous projection) only segments near it are searched, so a
    /// driver calling this every tick does O(1) work; without, all are.
    pub fn project(&self, px: f64, py: f64, hint: Option<usize>) -> Projection {
        let nseg = self.x.len() - 1;
        let (lo, hi) = match hint {
            Some(h) => (h.saturating_sub(8), (h + 64).min(nseg)),
            None => (0, nseg),
        };
        let mut best = (f64::INFINITY, 0usize, 0.0f64);
        for i in lo..hi {
            let (ax, ay) = (self.x[i], self.y[i]);
            let (dx, dy) = (self.x[i + 1] - ax, self.y[i + 1] - ay);
            let l2 = dx * dx + dy * dy;
            let mut w = ((px - ax) * dx + (py - ay) * dy) / l2;
            // Extend the first and last segments beyond the path's ends.
            let wmin = if i == 0 { f64::NEG_INFINITY } else { 0.0 };
            let wmax = if i + 1 == nseg { f64::INFINITY } else { 1.0 };
            w = w.clamp(wmin, wmax);
            let d2 = (px - ax - w * dx).powi(2) + (py - ay - w * dy).powi(2);
            if d2 < best.0 {
                best = (d2, i, w);
            }
        }
        let (_, i, w) = best;
        let (dx, dy) = (self.x[i + 1] - self.x[i], self.y[i + 1] - self.y[i]);
        let l = dx.hypot(dy);
        let cross = dx * (py - self.y[i]) - dy * (px - self.x[i]);
        Projection {
            s: self.s[i] + w * l,
            lateral: cross / l,
            heading: dy.atan2(dx),
            segment: i,
        }
    }

    /// Vertex tangent headings \[rad\] (for tests and plots).
    pub fn headings(&self) -> &[f64] {
        &self.heading
    }
}

/// `a` wrapped into (-pi, pi].
pub fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let r = a.rem_euclid(t);
    if r > std::f64::consts::PI { r - t } else { r }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_geometry() {
        let c = Path::circle(50.0, true, 10.0, 1.0).unwrap();
        assert!((c.length() - 60.0).abs() < 0.01);
        assert!((c.curvature(40.0) - 0.02).abs() < 1e-4);
        assert!(c.curvature(5.0).abs() < 1e-12);
        // A point 1 m outside the circle is 1 m to the right.
        let a: f64 = 0.5;
        let (px, py) = (10.0 + 51.0 * a.sin(), 50.0 - 51.0 * a.cos());
        let q = c.project(px, py, None);
        assert!((q.lateral + 1.0).abs() < 1e-3, "{q:?}");
        assert!((q.s - 10.0 - 25.0).abs() < 0.01, "{q:?}");
        assert!((wrap(q.heading - a)).abs() < 0.01);
        let q2 = c.project(px, py, Some(q.segment));
        assert_eq!(q, q2);
    }

    #[test]
    fn bad_paths_are_errors() {
        assert_eq!(
            Path::from_points(&[(1.0, 1.0), (1.0, 1.0)]).unwrap_err(),
            PathError::TooFewPoints { found: 1 }
        );
        let e = Path::from_points(&[(0.0, 0.0), (f64::NAN, 1.0)]).unwrap_err();
        assert!(matches!(e, PathError::NonFinite { index: 1, .. }));
        // Counted from 1 in the message, as the turn is: the second point.
        assert_eq!(e.to_string(), "path point 2 is not finite: (NaN, 1)");
        assert!(Path::circle(0.0, true, 0.0, 1.0).is_err());
        // Doubling back (the third point behind the second), told at the
        // index as given (a repeated point before it is counted).
        let e =
            Path::from_points(&[(0.0, 0.0), (0.0, 0.0), (100.0, 0.0), (50.0, 0.0)]).unwrap_err();
        assert_eq!(
            e,
            PathError::TurnsBack {
                index: 2,
                x: 100.0,
                y: 0.0,
                turn_deg: 180.0
            }
        );
        assert_eq!(
            e.to_string(),
            "at point 3 (100, 0) the path turns by 180 deg, more than 90 deg: it doubles back on itself"
        );
        // 135 deg: a corner no car drives; 90 deg exactly is accepted.
        assert!(matches!(
            Path::from_points(&[(0.0, 0.0), (10.0, 0.0), (0.0, 10.0)]),
            Err(PathError::TurnsBack { index: 1, turn_deg, .. }) if (turn_deg - 135.0).abs() < 1e-9
        ));
        assert!(Path::from_points(&[(0.0, 0.0), (10.0, 0.0), (10.0, -10.0)]).is_ok());
        // The standard courses never turn that sharply.
        assert!(Path::circle(1.0, true, 5.0, 6.0).is_ok());
        assert!(Path::straight(-1.0).is_err());
        assert!(Path::lanes(&[(0.0, 0.0)], 1.0).is_err());
    }

    #[test]
    fn lane_change_is_smooth_and_reaches_its_lanes() {
        let p = Path::lanes(&[(0.0, 0.0), (15.0, 0.0), (45.0, 3.5), (70.0, 3.5)], 20.0).unwrap();
        let at = |x: f64| p.project(x, 0.0, None);
        assert!(at(-10.0).lateral.abs() < 1e-9);
        let (_, y, h) = p.at(p.project(60.0, 3.5, None).s);
        assert!((y - 3.5).abs() < 1e-9 && h.abs() < 1e-9);
        // Midway: half the offset, the steepest slope 15/8 * 3.5 / 30.
        let q = p.project(30.0, 1.75, None);
        assert!(q.lateral.abs() < 1e-3, "{q:?}");
        assert!((q.heading.tan() - 15.0 / 8.0 * 3.5 / 30.0).abs() < 1e-3);
    }
}
