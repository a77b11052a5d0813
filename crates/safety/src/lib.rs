//! Standard vehicle-safety test procedures, run on the bondsim vehicle and
//! judged against their criteria.
//!
//! | procedure | module | what |
//! |---|---|---|
//! | `fmvss126` (alias `r140`) | [`fmvss126`] | ESC: slowly increasing steer for A, then sine with dwell from 1.5 A; yaw-rate ratios and lateral displacement |
//! | `iso3888-1`, `iso3888-2` | [`iso3888`] | lane changes through cones laid out from the vehicle width: cones struck, the highest entry speed that passes (bisection) |
//! | `iso4138` | [`iso4138`] | steady-state circular driving, constant radius: steering-wheel angle, sideslip, roll against a_y; understeer gradient |
//! | `iso7401` | [`iso7401`] | lateral transient response: step-steer times and overshoot; yaw-rate gain, phase and coherence from a random steer (H1, Welch-averaged; [`spectral`]), continuous sines as a cross-check |
//!
//! Every procedure runs the car once per [`Control`] variant (uncontrolled
//! and with each of the paper's yaw controllers), and returns a
//! [`report::Report`]: measured values, criteria with limit, margin and
//! verdict, and the data of its figures (drawn by the CLI).
//!
//! ```no_run
//! use bondsim_safety::{Control, Procedure, TestSetup};
//! let setup = TestSetup::new(Default::default(), vec![Control::None, Control::Steer]);
//! let report = Procedure::from_name("fmvss126").unwrap().run(&setup).unwrap();
//! println!("{}", report.markdown());
//! ```

#![warn(missing_docs)]

pub mod bicycle;
pub mod fmvss126;
pub mod iso3888;
pub mod iso4138;
pub mod iso7401;
pub mod report;
pub mod setup;
pub mod spectral;

pub use report::Report;
pub use setup::{Control, RunSpec, SafetyError, TestSetup};

/// A standard test procedure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Procedure {
    /// FMVSS 126 sine with dwell (also UN R140's name `r140`).
    Fmvss126 {
        /// Reported under UN R140's name.
        r140: bool,
    },
    /// ISO 3888-1 double lane change or ISO 3888-2 obstacle avoidance.
    Iso3888(iso3888::layout::Course),
    /// ISO 4138 steady-state circular driving, constant radius.
    Iso4138,
    /// ISO 7401 lateral transient response.
    Iso7401,
}

/// The names [`Procedure::from_name`] knows.
pub const PROCEDURES: [&str; 6] = [
    "fmvss126",
    "r140",
    "iso3888-1",
    "iso3888-2",
    "iso4138",
    "iso7401",
];

impl Procedure {
    /// The procedure called `name` (case-insensitive).
    pub fn from_name(name: &str) -> Result<Self, SafetyError> {
        Ok(match name.to_ascii_lowercase().as_str() {
            "fmvss126" | "fmvss-126" => Self::Fmvss126 { r140: false },
            "r140" | "unr140" | "un-r140" => Self::Fmvss126 { r140: true },
            "iso4138" | "iso-4138" => Self::Iso4138,
            "iso7401" | "iso-7401" => Self::Iso7401,
            other => match iso3888::layout::Course::from_name(other) {
                Some(c) => Self::Iso3888(c),
                None => {
                    return Err(SafetyError::UnknownProcedure {
                        name: name.to_string(),
                        known: PROCEDURES.join(", "),
                    });
                }
            },
        })
    }

    /// The procedure's name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Fmvss126 { r140: false } => "fmvss126",
            Self::Fmvss126 { r140: true } => "r140",
            Self::Iso3888(c) => c.name(),
            Self::Iso4138 => "iso4138",
            Self::Iso7401 => "iso7401",
        }
    }

    /// Runs the procedure for every control variant of `setup`.
    /// The report's notes end with the settings of the yaw controllers it
    /// ran ([`TestSetup::controller_notes`]).
    pub fn run(self, setup: &TestSetup) -> Result<Report, SafetyError> {
        let mut report = match self {
            Self::Fmvss126 { r140 } => fmvss126::run(setup, r140),
            Self::Iso3888(c) => iso3888::run(setup, c),
            Self::Iso4138 => iso4138::run(setup),
            Self::Iso7401 => iso7401::run(setup),
        }?;
        report.notes.extend(setup.controller_notes());
        Ok(report)
    }
}
