//! What a run through a course gave: the cones struck, the gated lanes
//! missed, when the car entered and left the course, and how far its cg
//! strayed from the driver's line.
//!
//! WHY the gates: the cones stand only along the sides of lanes 1, 3 and
//! 5, so a car that does not turn at all (on ice, or at a speed far above
//! what its tyres can do) passes beside lane 3's cones and strikes none.
//! It has not driven the course: its cg left a gated lane within that
//! lane's section.

use super::footprint::{Footprint, struck};
use super::layout::Layout;
use super::line::CoursePath;

/// The judgement of one run (the cg's `x`, `y` \[m\] and heading `psi`
/// \[rad\] at each output sample, in the vehicle's start frame).
#[derive(Debug, Clone, PartialEq)]
pub struct Passage {
    /// Sample at which the front of the car first reached the entry line
    /// (`None`: it never did).
    pub entry: Option<usize>,
    /// Sample at which the rear of the car first crossed the exit line
    /// (`None`: it never did).
    pub exit: Option<usize>,
    /// The cones struck, each once, ascending by index into
    /// [`Layout::cones`], with the first sample at which it lay inside the
    /// body's footprint.
    pub struck: Vec<(usize, usize)>,
    /// The indices of the struck cones (the first of each pair of
    /// [`Passage::struck`]).
    pub cones_struck: Vec<usize>,
    /// Largest distance of the cg from the driver's line between entry and
    /// exit (or the run's end) \[m\]; 0 when the car never entered.
    pub max_path_error: f64,
    /// The gated lanes (sections 1, 3, 5) whose sides the cg crossed while
    /// within the section, ascending.
    pub missed: Vec<MissedLane>,
}

/// A gated lane the car did not drive through.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissedLane {
    /// The section (1, 3 or 5).
    pub section: u8,
    /// The first sample at which the cg was outside the lane.
    pub sample: usize,
    /// Largest distance of the cg outside the lane's sides while within
    /// the section \[m\] (> 0).
    pub outside: f64,
}

impl Passage {
    /// Judges the samples `x`, `y`, `psi` (the shortest of the three sets
    /// the number of samples) of a car of footprint `f` through `layout`
    /// along `line`.
    pub fn judge(
        layout: &Layout,
        line: &CoursePath,
        f: &Footprint,
        x: &[f64],
        y: &[f64],
        psi: &[f64],
    ) -> Self {
        let n = x.len().min(y.len()).min(psi.len());
        let xc: Vec<f64> = x[..n].iter().map(|v| v - line.lead_in).collect();
        let entry = (0..n).find(|&i| xc[i] + f.front * psi[i].cos() >= 0.0);
        let exit = (0..n).find(|&i| xc[i] - f.rear * psi[i].cos() >= layout.length());
        let from = entry.unwrap_or(n);
        let to = exit.map_or(n, |e| e + 1).max(from);
        let mut hint = None;
        let mut max_path_error: f64 = 0.0;
        for i in from..to {
            let q = line.path.project(x[i], y[i], hint);
            hint = Some(q.segment);
            max_path_error = max_path_error.max(q.lateral.abs());
        }
        let hits = struck(f, &layout.cones, &xc, &y[..n], &psi[..n]);
        let mut missed = Vec::new();
        for lane in &layout.lanes {
            let mut first = None;
            let mut outside: f64 = 0.0;
            for i in 0..n {
                if xc[i] < lane.x_start || xc[i] > lane.x_end {
                    continue;
                }
                let d = (y[i] - lane.left()).max(lane.right() - y[i]);
                if d > 0.0 {
                    first.get_or_insert(i);
                    outside = outside.max(d);
                }
            }
            if let Some(sample) = first {
                missed.push(MissedLane {
                    section: lane.section,
                    sample,
                    outside,
                });
            }
        }
        Self {
            entry,
            exit,
            cones_struck: hits.iter().map(|h| h.0).collect(),
            struck: hits,
            max_path_error,
            missed,
        }
    }

    /// Whether the car went through: it crossed the exit line, struck no
    /// cone and drove through every gated lane.
    pub fn clean(&self) -> bool {
        self.exit.is_some() && self.cones_struck.is_empty() && self.missed.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::course::layout::Course;
    use crate::course::line::{LEAD_IN, course_path};

    fn car() -> Footprint {
        Footprint {
            width: 1.79,
            front: 2.02,
            rear: 2.68,
        }
    }

    #[test]
    fn a_straight_run_enters_exits_misses_lane_3_and_records_its_error() {
        let f = car();
        let layout = Layout::new(Course::DoubleLaneChange, f.width);
        let line = course_path(&layout, &f, 20.0).unwrap();
        // Straight along y = 0 from the start to past the exit.
        let x: Vec<f64> = (0..2000).map(|i| 0.1 * i as f64).collect();
        let zero = vec![0.0; x.len()];
        let p = Passage::judge(&layout, &line, &f, &x, &zero, &zero);
        // The front reaches the entry line at x = 20 - 2.02 m.
        assert!((x[p.entry.unwrap()] - (20.0 - f.front)).abs() < 0.1 + 1e-9);
        assert!((x[p.exit.unwrap()] - (20.0 + 110.0 + f.rear)).abs() < 0.1 + 1e-9);
        // Lane 3 lies 3.5 m and more to the left and lane 5 shares lane
        // 1's right side: a car on lane 1's centre line all the way
        // strikes nothing, but it misses lane 3 (its cg 3.5 m right of
        // the lane's right side from the section's start), and its path
        // error is the lane change's height.
        assert!(p.cones_struck.is_empty(), "{:?}", p.cones_struck);
        let h = layout.lanes[1].centre - layout.lanes[0].centre;
        assert!((p.max_path_error - h).abs() < 0.01, "{}", p.max_path_error);
        assert_eq!(p.missed.len(), 1, "{:?}", p.missed);
        let m = p.missed[0];
        assert_eq!(m.section, 3);
        assert!((m.outside - layout.lanes[1].right()).abs() < 1e-12);
        assert!((x[m.sample] - line.lead_in - layout.lanes[1].x_start).abs() < 0.1 + 1e-9);
        assert!(!p.clean());
        // On the line itself: through every gate.
        let (mut lx, mut ly, mut lpsi) = (vec![], vec![], vec![]);
        for k in 0..=4000 {
            let s = line.path.length() * k as f64 / 4000.0;
            let (px, py, _) = line.path.at(s);
            lx.push(px);
            ly.push(py);
            lpsi.push(line.path.tangent(s));
        }
        let on = Passage::judge(&layout, &line, &f, &lx, &ly, &lpsi);
        assert!(on.clean(), "{on:?}");
        // 1 m to the left: the left rows of sections 1 and 5 are struck.
        let left = vec![1.0; x.len()];
        let p = Passage::judge(&layout, &line, &f, &x, &left, &zero);
        assert!(!p.clean());
        assert!(
            p.cones_struck
                .iter()
                .all(|&i| layout.cones[i].side == crate::course::layout::Side::Left)
        );
        assert_eq!(p.cones_struck.len(), p.struck.len());
    }

    #[test]
    fn a_run_that_stops_short_neither_exits_nor_enters() {
        let f = car();
        let layout = Layout::new(Course::ObstacleAvoidance, f.width);
        let line = course_path(&layout, &f, LEAD_IN).unwrap();
        let x: Vec<f64> = (0..100).map(|i| 0.1 * i as f64).collect();
        let zero = vec![0.0; x.len()];
        let p = Passage::judge(&layout, &line, &f, &x, &zero, &zero);
        assert_eq!((p.entry, p.exit), (None, None));
        assert_eq!(p.max_path_error, 0.0);
        assert!(!p.clean());
        // No samples at all.
        let p = Passage::judge(&layout, &line, &f, &[], &[], &[]);
        assert_eq!((p.entry, p.exit, p.cones_struck.len()), (None, None, 0));
    }
}
