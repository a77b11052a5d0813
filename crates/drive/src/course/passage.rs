//! What a run through a course gave: the cones struck, when the car
//! entered and left the course, and how far its cg strayed from the
//! driver's line.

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
        Self {
            entry,
            exit,
            cones_struck: hits.iter().map(|h| h.0).collect(),
            struck: hits,
            max_path_error,
        }
    }

    /// Whether the car went through: it crossed the exit line and struck
    /// no cone.
    pub fn clean(&self) -> bool {
        self.exit.is_some() && self.cones_struck.is_empty()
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
    fn a_straight_run_enters_exits_and_records_its_error() {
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
        // strikes nothing, but its path error is the lane change's height.
        assert!(p.cones_struck.is_empty(), "{:?}", p.cones_struck);
        let h = layout.lanes[1].centre - layout.lanes[0].centre;
        assert!((p.max_path_error - h).abs() < 0.01, "{}", p.max_path_error);
        assert!(p.clean());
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
