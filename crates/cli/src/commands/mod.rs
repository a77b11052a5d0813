//! Subcommand groups, one file each: `model` inspects a model file or the
//! built-in vehicle, `run` runs a scenario, `simulate` any model file,
//! `sweep` many runs, `demo` the paper's demonstration,
//! `fmu` exports FMI 2.0 FMUs.

pub mod demo;
pub mod fmu;
pub mod linearize;
pub mod model;
pub mod run;
pub mod simulate;
pub mod sweep;
pub mod test;
