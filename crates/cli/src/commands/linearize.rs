//! `bondsim model linearize`: A, B, C, D about an operating point, the
//! eigenvalues and modes, and Bode diagrams of chosen input-output pairs.

use std::f64::consts::PI;
use std::io::Write;
use std::path::PathBuf;

use bondsim_engine::{LinearModel, LinearizeError, Mode, Model, unwrap_degrees};
use bondsim_vehicle::Vehicle;
use bondsim_vehicle::linear::BicycleModel;
use clap::Args;
use serde::Serialize;
use thiserror::Error;

use crate::bode::draw_bode;
use crate::output_dir::{OutputDir, OutputError};
use crate::plot::PlotError;

/// Arguments of `bondsim model linearize`.
#[derive(Debug, Args)]
pub struct LinearizeArgs {
    /// The model file; the built-in vehicle when omitted.
    pub file: Option<PathBuf>,
    /// Vehicle parameter file for the built-in vehicle (default: Table 1).
    #[arg(long, conflicts_with = "file")]
    pub vehicle: Option<PathBuf>,
    /// Built-in vehicle only: linearise about straight running at this
    /// forward speed, m/s (>= 0; default 0, the car at rest).
    #[arg(
        long,
        conflicts_with = "file",
        value_name = "M_PER_S",
        allow_negative_numbers = true
    )]
    pub speed: Option<f64>,
    /// Set a state or an input of the operating point: NAME=VALUE (SI
    /// units; repeatable). Unset states and inputs are zero for a model
    /// file, and the straight-running values for the vehicle.
    #[arg(long = "at", value_name = "NAME=VALUE")]
    pub at: Vec<String>,
    /// Time of the operating point, s (matters only for models with
    /// explicit time dependence).
    #[arg(long, default_value_t = 0.0, value_name = "S")]
    pub time: f64,
    /// Print the full result as JSON instead of the text summary.
    #[arg(long)]
    pub json: bool,
    /// Write linear.json, A.csv, B.csv, C.csv, D.csv, modes.csv (and the
    /// Bode files) into this folder.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write into a non-empty output folder, replacing files of the same name.
    #[arg(long, requires = "out")]
    pub force: bool,
    /// Frequency response of one input to one output, INPUT:OUTPUT
    /// (repeatable): bode_INPUT_OUTPUT.csv (frequency Hz, gain dB, phase
    /// deg) and .png in the output folder.
    #[arg(long, value_name = "INPUT:OUTPUT", requires = "out")]
    pub bode: Vec<String>,
    /// Lowest Bode frequency, Hz (default: a decade below the slowest mode).
    #[arg(long, value_name = "HZ")]
    pub fmin: Option<f64>,
    /// Highest Bode frequency, Hz (default: a decade above the fastest mode).
    #[arg(long, value_name = "HZ")]
    pub fmax: Option<f64>,
    /// Number of Bode frequencies, log-spaced.
    #[arg(long, default_value_t = 400, value_name = "N")]
    pub points: usize,
}

/// Why `model linearize` failed.
#[derive(Debug, Error)]
pub enum LinearizeCommandError {
    /// An argument is malformed or names nothing in the model.
    #[error("{0}")]
    Argument(String),
    /// The linearisation itself failed.
    #[error("{model}: {source}")]
    Linearize {
        /// The model.
        model: String,
        /// The cause.
        source: LinearizeError,
    },
    /// An output file could not be written.
    #[error("{path}: cannot write: {message}")]
    Write {
        /// The file.
        path: String,
        /// The cause.
        message: String,
    },
    /// A Bode figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// The output folder cannot be prepared, written or committed.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// The model to linearise and where it came from.
pub struct Subject<'a> {
    /// The model.
    pub model: &'a Model,
    /// The file, or "built-in (Table 1)".
    pub origin: String,
    /// The built-in vehicle, when that is the model.
    pub vehicle: Option<&'a Vehicle>,
}

#[derive(Serialize)]
struct Named {
    name: String,
    unit: String,
    value: f64,
}

#[derive(Serialize)]
struct StatePoint {
    name: String,
    unit: String,
    value: f64,
    /// f(t0, x0, u0) for this state: zero at an equilibrium.
    derivative: f64,
}

#[derive(Serialize)]
struct OperatingPoint {
    t: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    speed: Option<f64>,
    states: Vec<StatePoint>,
    inputs: Vec<Named>,
    outputs: Vec<Named>,
    /// max |f(t0, x0, u0)| over the energy and auxiliary states.
    largest_derivative: f64,
}

#[derive(Serialize, Clone, Copy)]
struct C64 {
    re: f64,
    im: f64,
}

#[derive(Serialize)]
struct Share {
    state: String,
    share: f64,
}

#[derive(Serialize)]
struct ModeRow {
    eigenvalue: C64,
    multiplicity: usize,
    frequency_hz: f64,
    damped_frequency_hz: f64,
    damping_ratio: Option<f64>,
    dominant_states: Vec<String>,
    /// Participation shares of 0.01 and more, largest first.
    participation: Vec<Share>,
    residual: f64,
}

#[derive(Serialize)]
struct BicycleRow {
    speed: f64,
    mass: f64,
    yaw_inertia: f64,
    a: f64,
    b: f64,
    front_cornering_stiffness: f64,
    rear_cornering_stiffness: f64,
    understeer_gradient: f64,
    eigenvalues: Vec<C64>,
}

#[derive(Serialize)]
struct Report {
    model: String,
    method: &'static str,
    operating_point: OperatingPoint,
    states: Vec<String>,
    state_units: Vec<String>,
    inputs: Vec<String>,
    input_units: Vec<String>,
    outputs: Vec<String>,
    output_units: Vec<String>,
    #[serde(rename = "A")]
    a: Vec<Vec<f64>>,
    #[serde(rename = "B")]
    b: Vec<Vec<f64>>,
    #[serde(rename = "C")]
    c: Vec<Vec<f64>>,
    #[serde(rename = "D")]
    d: Vec<Vec<f64>>,
    eigenvalues: Vec<C64>,
    modes: Vec<ModeRow>,
    #[serde(skip_serializing_if = "Option::is_none")]
    bicycle: Option<BicycleRow>,
}

const METHOD: &str = "forward-mode differentiation of the compiled tape: exact for linear operations, products and quotients; Richardson-extrapolated central differences inside nonlinear law objects";

fn rows(m: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().copied().collect())
        .collect()
}

fn c64(z: nalgebra::Complex<f64>) -> C64 {
    C64 { re: z.re, im: z.im }
}

/// ` (did you mean `x`?)` for the candidate closest to a misspelt `name`
/// ([`bondsim_engine::suggest::did_you_mean`]), or nothing.
fn suggest<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> String {
    let candidates: Vec<String> = candidates.map(str::to_string).collect();
    bondsim_engine::suggest::did_you_mean(name, &candidates)
        .map(|c| format!(" (did you mean `{c}`?)"))
        .unwrap_or_default()
}

fn arg_err(s: String) -> LinearizeCommandError {
    LinearizeCommandError::Argument(s)
}

/// Parses one finite number given to `flag`.
fn finite(flag: &str, text: &str) -> Result<f64, LinearizeCommandError> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(arg_err(format!("{flag}: `{text}` is not a finite number"))),
    }
}

/// The operating point: (x, u) with the `--at` overrides applied.
fn operating_point(
    subject: &Subject<'_>,
    args: &LinearizeArgs,
) -> Result<(Vec<f64>, Vec<f64>), LinearizeCommandError> {
    let model = subject.model;
    let (mut x, mut u) = match subject.vehicle {
        Some(car) => {
            let speed = args.speed.unwrap_or(0.0);
            if !speed.is_finite() || speed < 0.0 {
                return Err(arg_err(format!(
                    "--speed {speed}: expected a forward speed >= 0 m/s"
                )));
            }
            car.straight_running(speed)
        }
        None => (
            vec![0.0; model.state_count()],
            vec![0.0; model.inputs().len()],
        ),
    };
    for item in &args.at {
        let Some((name, value)) = item.rsplit_once('=') else {
            return Err(arg_err(format!(
                "--at {item}: expected NAME=VALUE (a state or input name and a number)"
            )));
        };
        let name = name.trim();
        let v = finite(&format!("--at {name}"), value)?;
        if let Some(k) = model.state_index(name) {
            x[k] = v;
        } else if let Some(k) = model.input_index(name) {
            u[k] = v;
        } else {
            let names = model
                .states()
                .iter()
                .map(|s| s.name.as_str())
                .chain(model.inputs().iter().map(|s| s.name.as_str()));
            return Err(arg_err(format!(
                "--at {name}: {} has no state or input `{name}`{}; `bondsim model info` lists them",
                subject.origin,
                suggest(name, names)
            )));
        }
    }
    Ok((x, u))
}

/// Resolves INPUT:OUTPUT to indices, trying every `:` as the separator.
fn bode_pair(lin: &LinearModel, spec: &str) -> Result<(usize, usize), LinearizeCommandError> {
    for (i, _) in spec.match_indices(':') {
        let (a, b) = (&spec[..i], &spec[i + 1..]);
        let ia = lin.inputs.iter().position(|s| s.name == a);
        let ib = lin.outputs.iter().position(|s| s.name == b);
        if let (Some(ia), Some(ib)) = (ia, ib) {
            return Ok((ia, ib));
        }
    }
    let Some((a, b)) = spec.split_once(':') else {
        return Err(arg_err(format!(
            "--bode {spec}: expected INPUT:OUTPUT (an input name, a colon, an output name)"
        )));
    };
    if !lin.inputs.iter().any(|s| s.name == a) {
        return Err(arg_err(format!(
            "--bode {spec}: no input `{a}`{}",
            suggest(a, lin.inputs.iter().map(|s| s.name.as_str()))
        )));
    }
    Err(arg_err(format!(
        "--bode {spec}: no output `{b}`{}",
        suggest(b, lin.outputs.iter().map(|s| s.name.as_str()))
    )))
}

fn mode_row(lin: &LinearModel, m: &Mode) -> ModeRow {
    ModeRow {
        eigenvalue: c64(m.eigenvalue),
        multiplicity: m.multiplicity,
        frequency_hz: m.frequency_hz,
        damped_frequency_hz: m.damped_frequency_hz,
        damping_ratio: m.damping_ratio,
        dominant_states: m
            .dominant
            .iter()
            .map(|k| lin.states[*k].name.clone())
            .collect(),
        participation: m
            .participation
            .iter()
            .filter(|(_, s)| *s >= 0.01)
            .map(|(k, s)| Share {
                state: lin.states[*k].name.clone(),
                share: *s,
            })
            .collect(),
        residual: m.residual,
    }
}

fn report(subject: &Subject<'_>, lin: &LinearModel, speed: Option<f64>) -> Report {
    let names = |v: &[bondsim_engine::SignalInfo]| v.iter().map(|s| s.name.clone()).collect();
    let units = |v: &[bondsim_engine::SignalInfo]| v.iter().map(|s| s.unit.clone()).collect();
    let bicycle = subject
        .vehicle
        .and_then(|car| BicycleModel::from_linearisation(car, lin))
        .map(|b| BicycleRow {
            speed: b.speed,
            mass: b.mass,
            yaw_inertia: b.yaw_inertia,
            a: b.a,
            b: b.b,
            front_cornering_stiffness: b.front_cornering_stiffness,
            rear_cornering_stiffness: b.rear_cornering_stiffness,
            understeer_gradient: b.understeer_gradient(),
            eigenvalues: b.eigenvalues().iter().map(|z| c64(*z)).collect(),
        });
    let named = |info: &[bondsim_engine::SignalInfo], v: &[f64]| {
        info.iter()
            .zip(v)
            .map(|(s, v)| Named {
                name: s.name.clone(),
                unit: s.unit.clone(),
                value: *v,
            })
            .collect()
    };
    Report {
        model: subject.origin.clone(),
        method: METHOD,
        operating_point: OperatingPoint {
            t: lin.t0,
            speed,
            states: lin
                .states
                .iter()
                .zip(lin.x0.iter().zip(&lin.dx0))
                .map(|(s, (v, d))| StatePoint {
                    name: s.name.clone(),
                    unit: s.unit.clone(),
                    value: *v,
                    derivative: *d,
                })
                .collect(),
            inputs: named(&lin.inputs, &lin.u0),
            outputs: named(&lin.outputs, &lin.y0),
            largest_derivative: lin.dx0.iter().fold(0.0, |m, d| m.max(d.abs())),
        },
        states: names(&lin.states),
        state_units: units(&lin.states),
        inputs: names(&lin.inputs),
        input_units: units(&lin.inputs),
        outputs: names(&lin.outputs),
        output_units: units(&lin.outputs),
        a: rows(&lin.a),
        b: rows(&lin.b),
        c: rows(&lin.c),
        d: rows(&lin.d),
        eigenvalues: lin.eigenvalues().iter().map(|z| c64(*z)).collect(),
        modes: lin.modes().iter().map(|m| mode_row(lin, m)).collect(),
        bicycle,
    }
}

fn write_text(r: &Report, out: &mut dyn Write) -> std::io::Result<()> {
    writeln!(out, "model: {}", r.model)?;
    let op = &r.operating_point;
    match op.speed {
        Some(s) => writeln!(
            out,
            "operating point: straight running at {s} m/s, t = {} s",
            op.t
        )?,
        None => writeln!(out, "operating point: t = {} s", op.t)?,
    }
    writeln!(
        out,
        "  largest |x'| there: {:.3e} ({})",
        op.largest_derivative,
        if op.largest_derivative == 0.0 {
            "an equilibrium"
        } else {
            "not an equilibrium of every state: see operating_point.states[].derivative in --json"
        }
    )?;
    writeln!(
        out,
        "linear model: {} states, {} inputs, {} outputs (A {}x{}, B {}x{}, C {}x{}, D {}x{}; --json or --out for the matrices)",
        r.states.len(),
        r.inputs.len(),
        r.outputs.len(),
        r.states.len(),
        r.states.len(),
        r.states.len(),
        r.inputs.len(),
        r.outputs.len(),
        r.states.len(),
        r.outputs.len(),
        r.inputs.len()
    )?;
    writeln!(out, "modes: {}", r.modes.len())?;
    writeln!(
        out,
        "  {:>10}  {:>8}  {:>24}  dominant states",
        "f [Hz]", "zeta", "eigenvalue [1/s]"
    )?;
    for m in &r.modes {
        let zeta = match m.damping_ratio {
            Some(z) => format!("{z:.4}"),
            None => "-".to_string(),
        };
        let ev = if m.eigenvalue.im == 0.0 {
            format!("{:.4}", m.eigenvalue.re)
        } else {
            format!("{:.4} +- {:.4}i", m.eigenvalue.re, m.eigenvalue.im)
        };
        let mult = if m.multiplicity > 1 {
            format!(" (x{})", m.multiplicity)
        } else {
            String::new()
        };
        writeln!(
            out,
            "  {:>10.4}  {:>8}  {:>24}  {}{mult}",
            m.frequency_hz,
            zeta,
            ev,
            m.dominant_states.join(", ")
        )?;
    }
    if let Some(b) = &r.bicycle {
        writeln!(
            out,
            "linear bicycle model at {} m/s (Cf = {:.0} N/rad, Cr = {:.0} N/rad, K = {:.5} rad s^2/m): eigenvalues {}",
            b.speed,
            b.front_cornering_stiffness,
            b.rear_cornering_stiffness,
            b.understeer_gradient,
            b.eigenvalues
                .iter()
                .map(|z| format!("{:.4}{:+.4}i", z.re, z.im))
                .collect::<Vec<_>>()
                .join(", ")
        )?;
    }
    Ok(())
}

/// Writes linear.json, the matrices, the modes and the Bode files.
#[allow(clippy::too_many_arguments)]
fn write_folder(
    folder: &mut OutputDir,
    subject: &Subject<'_>,
    rep: &Report,
    lin: &LinearModel,
    json: &str,
    bode: &[(usize, usize)],
    (lo, hi): (f64, f64),
    points: usize,
) -> Result<(), LinearizeCommandError> {
    let err = |name: &str, e: csv::Error| LinearizeCommandError::Write {
        path: name.to_string(),
        message: e.to_string(),
    };
    folder.write(
        "linear.json",
        "the linear model: operating point, A, B, C, D, eigenvalues, modes",
        format!("{json}\n").as_bytes(),
    )?;
    let s = &rep.states;
    for (name, corner, r, c, m, what) in [
        (
            "A.csv",
            "A",
            s,
            s,
            &lin.a,
            "A = df/dx: rows state derivatives, columns states",
        ),
        (
            "B.csv",
            "B",
            s,
            &rep.inputs,
            &lin.b,
            "B = df/du: rows state derivatives, columns inputs",
        ),
        (
            "C.csv",
            "C",
            &rep.outputs,
            s,
            &lin.c,
            "C = dg/dx: rows outputs, columns states",
        ),
        (
            "D.csv",
            "D",
            &rep.outputs,
            &rep.inputs,
            &lin.d,
            "D = dg/du: rows outputs, columns inputs",
        ),
    ] {
        let bytes = csv_matrix(corner, r, c, m).map_err(|e| err(name, e))?;
        folder.write(name, what, &bytes)?;
    }
    let bytes = modes_csv(&rep.modes).map_err(|e| err("modes.csv", e))?;
    folder.write(
        "modes.csv",
        "one row a mode: frequencies (Hz), damping ratio, eigenvalue, dominant states",
        &bytes,
    )?;
    let freqs = LinearModel::log_frequencies(lo, hi, points);
    for &(i, o) in bode {
        let g = lin.frequency_response(i, o, &freqs).map_err(|source| {
            LinearizeCommandError::Linearize {
                model: subject.origin.clone(),
                source,
            }
        })?;
        let gain: Vec<f64> = g.iter().map(|z| 20.0 * z.norm().log10()).collect();
        let phase = unwrap_degrees(&g.iter().map(|z| z.arg() * 180.0 / PI).collect::<Vec<_>>());
        let (iname, oname) = (&lin.inputs[i].name, &lin.outputs[o].name);
        let stem = format!("bode_{}_{}", file_part(iname), file_part(oname));
        let csv_name = format!("{stem}.csv");
        let bytes = bode_csv(&freqs, &gain, &phase, &g).map_err(|e| err(&csv_name, e))?;
        folder.write(
            &csv_name,
            &format!("frequency response {iname} -> {oname}: frequency Hz, gain dB, phase deg"),
            &bytes,
        )?;
        let unit = |u: &str| {
            if u.is_empty() {
                "-".to_string()
            } else {
                u.to_string()
            }
        };
        let title = format!(
            "{oname} [{}] / {iname} [{}]",
            unit(&lin.outputs[o].unit),
            unit(&lin.inputs[i].unit)
        );
        let png = format!("{stem}.png");
        draw_bode(&folder.path(&png), &title, &freqs, &gain, &phase)?;
        folder.record(&png, &format!("Bode diagram {iname} -> {oname}"))?;
    }
    Ok(())
}

fn csv_matrix(
    corner: &str,
    rows: &[String],
    cols: &[String],
    m: &nalgebra::DMatrix<f64>,
) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec![corner.to_string()];
    header.extend(cols.iter().cloned());
    w.write_record(&header)?;
    for (i, r) in rows.iter().enumerate() {
        let mut rec = vec![r.clone()];
        rec.extend(m.row(i).iter().map(|v| format!("{v:e}")));
        w.write_record(&rec)?;
    }
    finish(w)
}

fn finish(w: csv::Writer<Vec<u8>>) -> Result<Vec<u8>, csv::Error> {
    w.into_inner().map_err(|e| csv::Error::from(e.into_error()))
}

fn modes_csv(modes: &[ModeRow]) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "frequency_hz",
        "damped_frequency_hz",
        "damping_ratio",
        "re",
        "im",
        "multiplicity",
        "dominant_states",
    ])?;
    for m in modes {
        w.write_record([
            format!("{:e}", m.frequency_hz),
            format!("{:e}", m.damped_frequency_hz),
            m.damping_ratio.map_or(String::new(), |z| format!("{z:e}")),
            format!("{:e}", m.eigenvalue.re),
            format!("{:e}", m.eigenvalue.im),
            m.multiplicity.to_string(),
            m.dominant_states.join(";"),
        ])?;
    }
    finish(w)
}

fn bode_csv(
    freqs: &[f64],
    gain: &[f64],
    phase: &[f64],
    g: &[nalgebra::Complex<f64>],
) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["frequency_hz", "gain_db", "phase_deg", "re", "im"])?;
    for k in 0..freqs.len() {
        w.write_record([
            format!("{:e}", freqs[k]),
            format!("{:e}", gain[k]),
            format!("{:e}", phase[k]),
            format!("{:e}", g[k].re),
            format!("{:e}", g[k].im),
        ])?;
    }
    finish(w)
}

/// A file-name-safe form of a signal name.
fn file_part(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .take(80)
        .collect()
}

/// Runs `model linearize` on `subject`.
pub fn run(
    subject: Subject<'_>,
    args: &LinearizeArgs,
    out: &mut dyn Write,
) -> Result<(), crate::error::CliError> {
    let (x, u) = operating_point(&subject, args)?;
    let t = finite("--time", &args.time.to_string())?;
    let lin =
        subject
            .model
            .linearize(t, &x, &u)
            .map_err(|source| LinearizeCommandError::Linearize {
                model: subject.origin.clone(),
                source,
            })?;
    let bode: Vec<(usize, usize)> = args
        .bode
        .iter()
        .map(|s| bode_pair(&lin, s))
        .collect::<Result<_, _>>()?;
    let (dlo, dhi) = lin.default_frequency_range();
    let lo = match args.fmin {
        Some(f) => finite("--fmin", &f.to_string())?,
        None => dlo,
    };
    let hi = match args.fmax {
        Some(f) => finite("--fmax", &f.to_string())?,
        None => dhi.max(lo * 10.0),
    };
    if !(lo > 0.0 && hi > lo) {
        return Err(arg_err(format!(
            "--fmin {lo} --fmax {hi}: expected 0 < fmin < fmax (Hz)"
        ))
        .into());
    }
    if !(2..=100_000).contains(&args.points) {
        return Err(arg_err(format!(
            "--points {}: expected 2 to 100000 frequencies",
            args.points
        ))
        .into());
    }
    let speed = subject.vehicle.map(|_| args.speed.unwrap_or(0.0));
    let rep = report(&subject, &lin, speed);
    let json = serde_json::to_string_pretty(&rep)?;
    if let Some(dir) = &args.out {
        let mut folder =
            OutputDir::prepare(dir, args.force).map_err(LinearizeCommandError::from)?;
        write_folder(
            &mut folder,
            &subject,
            &rep,
            &lin,
            &json,
            &bode,
            (lo, hi),
            args.points,
        )?;
        folder
            .commit(serde_json::json!({
                "command": "model linearize",
                "model": subject.origin,
                "at": args.at,
                "speed": speed,
            }))
            .map_err(LinearizeCommandError::from)?;
    }
    if args.json {
        out.write_all(json.as_bytes())?;
        writeln!(out)?;
    } else {
        write_text(&rep, out)?;
        if let Some(dir) = &args.out {
            writeln!(out, "written to {}", dir.display())?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distance_and_suggestions() {
        assert_eq!(
            suggest("L.q", ["L.p", "C.q"].into_iter()),
            " (did you mean `L.p`?)"
        );
        assert_eq!(suggest("zzzzzz", ["L.p"].into_iter()), "");
    }

    #[test]
    fn file_names_are_safe() {
        assert_eq!(file_part("body.mass_x/p"), "body_mass_x_p");
    }
}
