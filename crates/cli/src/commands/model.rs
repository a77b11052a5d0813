//! `bondsim model ...`: inspect a model file, or the built-in vehicle when
//! no file is given.

use std::fmt::Write as _;
use std::io::Write;
use std::path::PathBuf;

use bondsim_engine::{Model, ModelFile, Reason};
use bondsim_vehicle::Vehicle;
use bondsim_vehicle::params::VehicleParams;
use clap::Subcommand;
use serde::Serialize;

use crate::error::CliError;

/// The `model` subcommands.
#[derive(Debug, Subcommand)]
pub enum ModelCommand {
    /// Print the states (name, unit, kind), inputs, outputs, the energy-state
    /// count and the causality result.
    Info {
        /// The model file (TOML, see docs/model-format.md); the built-in
        /// vehicle when omitted.
        file: Option<PathBuf>,
        /// Vehicle parameter file for the built-in vehicle (default: Table 1).
        #[arg(long, conflicts_with = "file")]
        vehicle: Option<PathBuf>,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Print the derived state equations.
    Equations {
        /// The model file; the built-in vehicle when omitted.
        file: Option<PathBuf>,
        /// Vehicle parameter file for the built-in vehicle (default: Table 1).
        #[arg(long, conflicts_with = "file")]
        vehicle: Option<PathBuf>,
        /// Print a LaTeX `align*` environment instead of plain text.
        #[arg(long)]
        latex: bool,
    },
    /// Print the bond graph in Graphviz DOT, with causal strokes; fragment
    /// instances as clusters, or as boxes with their ports with `--depth`.
    Graph {
        /// The model file; the built-in vehicle when omitted.
        file: Option<PathBuf>,
        /// Vehicle parameter file for the built-in vehicle (default: Table 1).
        #[arg(long, conflicts_with = "file")]
        vehicle: Option<PathBuf>,
        /// Fold every fragment instance this many levels down into one box
        /// showing its ports (1: the top-level instances, e.g. the
        /// vehicle's body, corners, wheels and steering). Default: every
        /// element, with instances drawn as clusters.
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
        depth: Option<u32>,
    },
    /// Print the compiled derivative and output tapes as Rust source, to be
    /// compiled into an application and attached with `Model::with_native`.
    Rust {
        /// The model file; the built-in vehicle when omitted.
        file: Option<PathBuf>,
        /// Vehicle parameter file for the built-in vehicle (default: Table 1).
        #[arg(long, conflicts_with = "file")]
        vehicle: Option<PathBuf>,
        /// Inline the constants (fastest, for exactly these parameter
        /// values) instead of reading them from the model (for every model
        /// of the same structure).
        #[arg(long)]
        inline: bool,
    },
    /// Linearise about an operating point: A, B, C, D with named rows and
    /// columns, eigenvalues, modes (frequency, damping ratio, dominant
    /// states) and Bode diagrams; see docs/model-format.md, "Linearisation".
    Linearize(super::linearize::LinearizeArgs),
}

/// Runs a `model` subcommand, writing to `out`.
pub fn run(cmd: ModelCommand, out: &mut dyn Write) -> Result<(), CliError> {
    match cmd {
        ModelCommand::Info {
            file,
            vehicle,
            json,
        } => {
            let (label, model, _) = load(file, vehicle)?;
            let info = Info::new(&label, &model);
            if json {
                // Encoded first, so a closed stdout is an I/O error (a
                // closed pipe ends the command quietly), not a JSON error.
                let text = serde_json::to_string_pretty(&info)?;
                out.write_all(text.as_bytes())?;
                writeln!(out)?;
            } else {
                // Buffered: stdout is line-buffered, and a 10 000-stage
                // model has 20 000 lines (one write call each otherwise).
                let mut buf = std::io::BufWriter::with_capacity(1 << 16, &mut *out);
                info.write_text(&mut buf)?;
                buf.flush()?;
            }
            // The process ends after this command: freeing a large model
            // piece by piece (a tenth of the run for 10 000 stages) only
            // hands back memory the exit releases at once.
            drop(info);
            std::mem::forget(model);
        }
        ModelCommand::Equations {
            file,
            vehicle,
            latex,
        } => {
            let (_, model, _) = load(file, vehicle)?;
            let text = if latex {
                model.equations_latex()
            } else {
                model.equations_text()
            };
            out.write_all(text.as_bytes())?;
        }
        ModelCommand::Graph {
            file,
            vehicle,
            depth,
        } => {
            let (_, model, _) = load(file, vehicle)?;
            let dot = model.to_dot_depth(depth.map(|d| d as usize));
            out.write_all(dot.as_bytes())?;
        }
        ModelCommand::Rust {
            file,
            vehicle,
            inline,
        } => {
            let (_, model, _) = load(file, vehicle)?;
            let constants = if inline {
                bondsim_engine::Constants::Inline
            } else {
                bondsim_engine::Constants::Table
            };
            out.write_all(model.rust_source(constants).as_bytes())?;
        }
        ModelCommand::Linearize(args) => {
            let (label, model, car) = load(args.file.clone(), args.vehicle.clone())?;
            let subject = super::linearize::Subject {
                model: &model,
                origin: label.file.clone(),
                vehicle: car.as_ref(),
            };
            super::linearize::run(subject, &args, out)?;
        }
    }
    Ok(())
}

/// Where a model came from, for the report.
struct Label {
    file: String,
    name: Option<String>,
    description: Option<String>,
}

/// The model file's model, or the built-in vehicle (with Table 1 or the
/// parameters of `vehicle`), which is then returned too.
fn load(
    file: Option<PathBuf>,
    vehicle: Option<PathBuf>,
) -> Result<(Label, Model, Option<Vehicle>), CliError> {
    if let Some(path) = file {
        let mut f: ModelFile = ModelFile::load(&path)?;
        let label = Label {
            file: f.origin.clone(),
            name: f.name.take(),
            description: f.description.take(),
        };
        // The model takes the graph over (no copy).
        let model = f.into_model()?;
        return Ok((label, model, None));
    }
    let (params, origin) = match vehicle {
        Some(p) => (VehicleParams::from_file(&p)?, p.display().to_string()),
        None => (VehicleParams::default(), "built-in (Table 1)".to_string()),
    };
    let car = Vehicle::new(params)?;
    let label = Label {
        file: origin,
        name: Some("Margolis-Shim four-wheel vehicle".to_string()),
        description: Some(
            "body, four suspension corners, four wheels with electric brakes, additive steering; assembled from bond-graph fragments".to_string(),
        ),
    };
    let model = car.model().clone();
    Ok((label, model, Some(car)))
}

/// What `model info` reports (also its JSON shape), borrowing the
/// model's names.
#[derive(Debug, Serialize)]
struct Info<'a> {
    file: &'a str,
    name: Option<&'a str>,
    description: Option<&'a str>,
    energy_states: usize,
    auxiliary_states: usize,
    states: Vec<StateRow<'a>>,
    inputs: Vec<SignalRow<'a>>,
    outputs: Vec<SignalRow<'a>>,
    causality: CausalityRow,
    /// The linear algebraic loops solved at compile time (empty for most
    /// models).
    algebraic_loops: Vec<LoopRow>,
    elements: usize,
    bonds: usize,
    tape_ops: usize,
}

/// One algebraic loop of `model info` (see `bondsim_engine::SolvedLoop`).
#[derive(Debug, Serialize)]
struct LoopRow {
    /// The R elements whose equations are in the loop.
    resistors: Vec<String>,
    /// Every element (then signal) whose equations are in the loop.
    elements: Vec<String>,
    /// The bonds whose effort or flow is in the loop.
    bonds: Vec<String>,
    /// The variables the loop was torn at: the unknowns of its system.
    unknowns: Vec<String>,
    /// The number of loop equations replaced by their explicit solution.
    equations: usize,
    /// Condition number of the loop's linear system.
    condition: f64,
    /// How the loop was solved.
    method: &'static str,
}

/// What `model info` says of how a loop is solved.
const LOOP_METHOD: &str = "linear, solved at compile time: torn at its unknowns, the system (I - M) z = B v + c solved by LU decomposition with partial pivoting, every loop quantity replaced by its explicit solution (docs/architecture.md, \"Algebraic loops\")";

#[derive(Debug, Serialize)]
struct StateRow<'a> {
    name: &'a str,
    unit: &'a str,
    kind: &'static str,
}

#[derive(Debug, Serialize)]
struct SignalRow<'a> {
    name: &'a str,
    unit: &'a str,
}

#[derive(Debug, Serialize)]
struct CausalityRow {
    /// Always "integral" here: a model with causal problems does not compile.
    status: &'static str,
    bonds: usize,
    from_sources: usize,
    from_storage: usize,
    propagated: usize,
    pinned: usize,
    /// Bonds whose causality was chosen at an R element that sources and
    /// storage left open (the start of an algebraic loop).
    chosen_at_resistors: usize,
}

impl<'a> Info<'a> {
    fn new(f: &'a Label, model: &'a Model) -> Info<'a> {
        let c = model.causality();
        let count = |p: fn(&Reason) -> bool| c.reasons.iter().filter(|r| p(r)).count();
        let states: Vec<StateRow> = model
            .states()
            .iter()
            .map(|s| StateRow {
                name: &s.name,
                unit: &s.unit,
                kind: s.kind.as_str(),
            })
            .collect();
        let signals = |v: &'a [bondsim_engine::SignalInfo]| {
            v.iter()
                .map(|s| SignalRow {
                    name: &s.name,
                    unit: &s.unit,
                })
                .collect()
        };
        Info {
            file: &f.file,
            name: f.name.as_deref(),
            description: f.description.as_deref(),
            energy_states: model.energy_state_count(),
            auxiliary_states: model.state_count() - model.energy_state_count(),
            states,
            inputs: signals(model.inputs()),
            outputs: signals(model.outputs()),
            causality: CausalityRow {
                status: "integral",
                bonds: c.effort_from.len(),
                from_sources: count(|r| matches!(r, Reason::Source(_))),
                from_storage: count(|r| matches!(r, Reason::Storage(_))),
                propagated: count(|r| matches!(r, Reason::Propagated { .. })),
                pinned: count(|r| matches!(r, Reason::Pin)),
                chosen_at_resistors: count(|r| matches!(r, Reason::Resistor(_))),
            },
            algebraic_loops: model
                .algebraic_loops()
                .iter()
                .map(|l| LoopRow {
                    resistors: l.resistors.clone(),
                    elements: l.elements.clone(),
                    bonds: l.bonds.clone(),
                    unknowns: l.unknowns.clone(),
                    equations: l.equations,
                    condition: l.condition,
                    method: LOOP_METHOD,
                })
                .collect(),
            elements: model.graph().element_count(),
            bonds: model.graph().bond_count(),
            tape_ops: model.op_count(),
        }
    }

    fn write_text(&self, out: &mut dyn Write) -> std::io::Result<()> {
        match &self.name {
            Some(n) => writeln!(out, "model: {n} ({})", self.file)?,
            None => writeln!(out, "model: {}", self.file)?,
        }
        if let Some(d) = &self.description {
            writeln!(out, "  {d}")?;
        }
        writeln!(
            out,
            "graph: {} elements, {} bonds; evaluation tape: {} operation(s)",
            self.elements, self.bonds, self.tape_ops
        )?;
        let c = &self.causality;
        writeln!(
            out,
            "causality: integral, all {} bonds assigned ({} from sources, {} from storage, {}{} propagated{}); no derivative causality, {}",
            c.bonds,
            c.from_sources,
            c.from_storage,
            if c.chosen_at_resistors > 0 {
                format!("{} chosen at R elements, ", c.chosen_at_resistors)
            } else {
                String::new()
            },
            c.propagated,
            if c.pinned > 0 {
                format!(", {} pinned by hand", c.pinned)
            } else {
                String::new()
            },
            match self.algebraic_loops.len() {
                0 => "no algebraic loop".to_string(),
                1 => "1 linear algebraic loop, solved".to_string(),
                n => format!("{n} linear algebraic loops, solved"),
            }
        )?;
        for (i, l) in self.algebraic_loops.iter().enumerate() {
            writeln!(
                out,
                "algebraic loop {}: R elements {}; {} unknown(s) {}; {} equations, condition number {:.3}",
                i + 1,
                names(&l.resistors),
                l.unknowns.len(),
                names(&l.unknowns),
                l.equations,
                l.condition
            )?;
            writeln!(out, "  elements: {}", names(&l.elements))?;
            writeln!(out, "  bonds: {}", names(&l.bonds))?;
            writeln!(
                out,
                "  solved at compile time: torn at the unknowns, their linear system solved by LU decomposition with partial pivoting, every loop quantity replaced by its explicit solution"
            )?;
        }
        writeln!(
            out,
            "states: {} ({} energy, {} auxiliary)",
            self.states.len(),
            self.energy_states,
            self.auxiliary_states
        )?;
        // Columns as wide as their widest entry, in characters, capped so
        // one very long name neither pads every line nor exceeds what the
        // formatter's width argument allows (it panics from 65 536).
        let width = |names: &mut dyn Iterator<Item = &str>| {
            names
                .map(|n| n.chars().count())
                .max()
                .unwrap_or(0)
                .min(MAX_COLUMN)
        };
        let w = width(&mut self.states.iter().map(|s| s.name));
        let wu = width(&mut self.states.iter().map(|s| s.unit)).max(1);
        for s in &self.states {
            writeln!(
                out,
                "  {}  {}  {}",
                Pad(s.name, w),
                Pad(unit(s.unit), wu),
                s.kind
            )?;
        }
        for (title, rows) in [("inputs", &self.inputs), ("outputs", &self.outputs)] {
            writeln!(out, "{title}: {}", rows.len())?;
            let w = width(&mut rows.iter().map(|s| s.name));
            for s in rows {
                writeln!(out, "  {}  {}", Pad(s.name, w), unit(s.unit))?;
            }
        }
        Ok(())
    }
}

/// Widest column of `model info`'s tables, characters; longer entries are
/// printed whole and push the rest of their line right.
const MAX_COLUMN: usize = 60;

/// Names joined by ", ", the first 12 and then how many more.
fn names(v: &[String]) -> String {
    const SHOWN: usize = 12;
    let mut s = v
        .iter()
        .take(SHOWN)
        .map(String::as_str)
        .collect::<Vec<_>>()
        .join(", ");
    if v.len() > SHOWN {
        s.push_str(&format!(" and {} more", v.len() - SHOWN));
    }
    s
}

/// `s` followed by spaces up to `width` characters (written in place, no
/// intermediate string).
struct Pad<'a>(&'a str, usize);

impl std::fmt::Display for Pad<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.0)?;
        for _ in self.0.chars().count()..self.1 {
            f.write_char(' ')?;
        }
        Ok(())
    }
}

fn unit(u: &str) -> &str {
    if u.is_empty() { "-" } else { u }
}
