//! The ISO 3888 courses: the cone layouts from the vehicle width, the
//! body's footprint and the cones it strikes, the driver's line through
//! the cones, and the judgement of a run through them.
//!
//! | file | concept |
//! |---|---|
//! | [`layout`] | the standards' lanes and cones from the vehicle width |
//! | [`footprint`] | the body's rectangle and the cones it strikes |
//! | [`line`] | the driver's path through the cones |
//! | [`passage`] | what a run through a course gave: cones struck, gated lanes missed, entry and exit, path error |
//!
//! A scenario drives a course with `[driver.path] course = "iso3888-1"`
//! (or `"iso3888-2"`); `bondsim test iso3888-1` (crate `bondsim-safety`)
//! searches the highest passing speed on the same geometry.
//!
//! ```
//! use bondsim_drive::course::{Course, Footprint, Layout, LEAD_IN, course_path};
//! let car = Footprint { width: 1.79, front: 2.02, rear: 2.68 };
//! let layout = Layout::new(Course::DoubleLaneChange, car.width);
//! let line = course_path(&layout, &car, LEAD_IN).unwrap();
//! // Driven exactly on the line, the car strikes no cone.
//! let n = 4000;
//! let (mut x, mut y, mut psi) = (vec![], vec![], vec![]);
//! for k in 0..=n {
//!     let s = line.path.length() * k as f64 / n as f64;
//!     let (px, py, _) = line.path.at(s);
//!     x.push(px);
//!     y.push(py);
//!     psi.push(line.path.tangent(s));
//! }
//! let p = bondsim_drive::course::Passage::judge(&layout, &line, &car, &x, &y, &psi);
//! assert!(p.cones_struck.is_empty() && p.entry.is_some() && p.exit.is_some());
//! assert!(p.max_path_error < 1e-6);
//! ```

pub mod footprint;
pub mod layout;
pub mod line;
pub mod passage;

pub use footprint::{Footprint, struck};
pub use layout::{Cone, Course, Layout};
pub use line::{CourseError, CoursePath, LEAD_IN, course_path};
pub use passage::{MissedLane, Passage};
