//! The cone layouts of ISO 3888-1 (double lane change) and ISO 3888-2
//! (obstacle avoidance) from the vehicle width, and the cones' positions.
//!
//! Coordinates: the entry line of section 1 is `x = 0`, `x` along the
//! course, `y` to the left, the centre line of section 1 at `y = 0`. Both
//! courses change lanes to the left first (the standards' usual layout).

use serde::Serialize;

/// Which standard.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Course {
    /// ISO 3888-1 double lane change (handling).
    DoubleLaneChange,
    /// ISO 3888-2 obstacle avoidance ("moose test").
    ObstacleAvoidance,
}

impl Course {
    /// The names [`Course::from_name`] knows, as written in reports and
    /// scenario files.
    pub const NAMES: [&'static str; 2] = ["iso3888-1", "iso3888-2"];

    /// `iso3888-1` or `iso3888-2`.
    pub fn name(self) -> &'static str {
        match self {
            Self::DoubleLaneChange => "iso3888-1",
            Self::ObstacleAvoidance => "iso3888-2",
        }
    }

    /// The course called `iso3888-1` / `iso3888-2` (also without the dash
    /// after `iso`, case-insensitive).
    pub fn from_name(name: &str) -> Option<Self> {
        match name.to_ascii_lowercase().replace("iso-", "iso").as_str() {
            "iso3888-1" | "iso38881" => Some(Self::DoubleLaneChange),
            "iso3888-2" | "iso38882" => Some(Self::ObstacleAvoidance),
            _ => None,
        }
    }
}

/// Largest distance between neighbouring cones along a lane side \[m\]
/// (our choice; the standards' figures place the cones along the lane
/// sides, their exact spacing is not in the notes we have).
pub const CONE_SPACING: f64 = 3.0;

/// One gated section (1, 3 or 5): a lane between two rows of cones.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Lane {
    /// Section number (1, 3 or 5).
    pub section: u8,
    /// Where the section starts and ends along the course \[m\].
    pub x_start: f64,
    /// End of the section \[m\].
    pub x_end: f64,
    /// Width between the cone rows \[m\].
    pub width: f64,
    /// Lateral position of the lane's centre \[m, left positive\].
    pub centre: f64,
}

impl Lane {
    /// Left side \[m\].
    pub fn left(&self) -> f64 {
        self.centre + 0.5 * self.width
    }
    /// Right side \[m\].
    pub fn right(&self) -> f64 {
        self.centre - 0.5 * self.width
    }
}

/// Which row a cone stands in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// The lane's left side.
    Left,
    /// The lane's right side.
    Right,
}

/// A cone (a point: the lane widths are taken between cone centres).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Cone {
    /// 0-based index in [`Layout::cones`] (numbered section by section,
    /// left row then right row, in the direction of travel).
    pub index: usize,
    /// Section of the course (1, 3 or 5).
    pub section: u8,
    /// Row.
    pub side: Side,
    /// Position along the course \[m\].
    pub x: f64,
    /// Lateral position \[m\].
    pub y: f64,
}

/// A course laid out for a vehicle width.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Layout {
    /// The standard.
    pub course: Course,
    /// The vehicle width `b` the lanes are laid out for \[m\].
    pub vehicle_width: f64,
    /// Section lengths 1..5 \[m\].
    pub sections: [f64; 5],
    /// The three gated lanes (sections 1, 3, 5).
    pub lanes: [Lane; 3],
    /// Every cone.
    pub cones: Vec<Cone>,
}

impl Layout {
    /// The layout of `course` for a vehicle `width` \[m\] wide (> 0,
    /// finite; checked by the caller).
    ///
    /// **ISO 3888-1:** sections 15 / 30 / 25 / 25 / 15 m; lane widths
    /// `1.1 b + 0.25` (section 1), `1.2 b + 0.25` (section 3), `1.3 b +
    /// 0.25` (section 5); the right side of lane 3 is 3.5 m left of the
    /// centre line of lane 1; lane 5 shares its right side with lane 1.
    ///
    /// **ISO 3888-2:** sections 12 / 13.5 / 11 / 12.5 / 12 m; widths
    /// `1.1 b + 0.25` (section 1), `b + 1` (section 3), `max(3, 1.3 b +
    /// 0.25)` (section 5); the right side of lane 3 is 1 m left of the
    /// left side of lane 1; lane 5 shares its right side with lane 1.
    ///
    /// ```
    /// use bondsim_drive::course::layout::{Course, Layout};
    /// let l = Layout::new(Course::ObstacleAvoidance, 1.8);
    /// assert!((l.lanes[0].width - 2.23).abs() < 1e-12);
    /// assert!((l.lanes[1].right() - (l.lanes[0].left() + 1.0)).abs() < 1e-12);
    /// assert_eq!(l.lanes[2].width, 3.0);
    /// ```
    pub fn new(course: Course, width: f64) -> Self {
        let b = width;
        let (sections, w, lane3_right) = match course {
            Course::DoubleLaneChange => {
                let w = [1.1 * b + 0.25, 1.2 * b + 0.25, 1.3 * b + 0.25];
                ([15.0, 30.0, 25.0, 25.0, 15.0], w, 3.5)
            }
            Course::ObstacleAvoidance => {
                let w = [1.1 * b + 0.25, b + 1.0, (1.3 * b + 0.25).max(3.0)];
                ([12.0, 13.5, 11.0, 12.5, 12.0], w, 0.5 * w[0] + 1.0)
            }
        };
        let mut x = 0.0;
        let mut starts = [0.0; 5];
        for (k, len) in sections.iter().enumerate() {
            starts[k] = x;
            x += len;
        }
        let right1 = -0.5 * w[0];
        let lane = |k: usize, section: u8, right: f64| Lane {
            section,
            x_start: starts[k],
            x_end: starts[k] + sections[k],
            width: w[section as usize / 2],
            centre: right + 0.5 * w[section as usize / 2],
        };
        let lanes = [
            lane(0, 1, right1),
            lane(2, 3, lane3_right),
            lane(4, 5, right1),
        ];
        let mut cones = Vec::new();
        for l in &lanes {
            let n = ((l.x_end - l.x_start) / CONE_SPACING).ceil().max(1.0) as usize;
            for (side, y) in [(Side::Left, l.left()), (Side::Right, l.right())] {
                for j in 0..=n {
                    cones.push(Cone {
                        index: cones.len(),
                        section: l.section,
                        side,
                        x: l.x_start + (l.x_end - l.x_start) * j as f64 / n as f64,
                        y,
                    });
                }
            }
        }
        Self {
            course,
            vehicle_width: width,
            sections,
            lanes,
            cones,
        }
    }

    /// The end of the course (the exit line of section 5) \[m\].
    pub fn length(&self) -> f64 {
        self.sections.iter().sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn double_lane_change_by_hand() {
        // b = 1.8 m: lanes 2.23, 2.41, 2.59 m wide.
        let l = Layout::new(Course::DoubleLaneChange, 1.8);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        assert!(close(l.lanes[0].width, 2.23));
        assert!(close(l.lanes[1].width, 2.41));
        assert!(close(l.lanes[2].width, 2.59));
        assert!(close(l.length(), 110.0));
        assert_eq!((l.lanes[1].x_start, l.lanes[1].x_end), (45.0, 70.0));
        assert_eq!((l.lanes[2].x_start, l.lanes[2].x_end), (95.0, 110.0));
        // Lane 3: right side 3.5 m left of lane 1's centre, centre 4.705 m.
        assert!(close(l.lanes[1].right(), 3.5));
        assert!(close(l.lanes[1].centre, 3.5 + 1.205));
        // Lane 5 shares its right side with lane 1.
        assert!(close(l.lanes[2].right(), -1.115));
        assert!(close(l.lanes[2].left(), -1.115 + 2.59));
        // 15 m at <= 3 m: 6 cones a row; 25 m: 10 a row.
        assert_eq!(l.cones.len(), 2 * (6 + 10 + 6));
        assert!(l.cones.iter().enumerate().all(|(i, c)| c.index == i));
        let first = l.cones[0];
        assert_eq!((first.section, first.side, first.x), (1, Side::Left, 0.0));
        assert!(close(first.y, 1.115));
    }

    #[test]
    fn obstacle_avoidance_by_hand() {
        let l = Layout::new(Course::ObstacleAvoidance, 1.8);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        assert!(close(l.length(), 61.0));
        assert!(close(l.lanes[0].width, 2.23));
        assert!(close(l.lanes[1].width, 2.8));
        assert_eq!((l.lanes[1].x_start, l.lanes[1].x_end), (25.5, 36.5));
        // Lane 3's right side 1 m left of lane 1's left side: 2.115 m.
        assert!(close(l.lanes[1].right(), 2.115));
        assert!(close(l.lanes[1].centre, 3.515));
        // Section 5: 1.3 b + 0.25 = 2.59 m, raised to 3 m.
        assert!(close(l.lanes[2].width, 3.0));
        assert!(close(l.lanes[2].right(), -1.115));
        // A wide vehicle: 1.3 * 2.5 + 0.25 = 3.5 m.
        let w = Layout::new(Course::ObstacleAvoidance, 2.5);
        assert!(close(w.lanes[2].width, 3.5));
        assert_eq!(
            Course::from_name("ISO-3888-2"),
            Some(Course::ObstacleAvoidance)
        );
        assert_eq!(Course::from_name("iso3888-3"), None);
    }
}
