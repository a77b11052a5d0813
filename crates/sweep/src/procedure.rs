//! Sweeps of a standard test procedure (`[sweep] procedure = "fmvss126"`):
//! the procedure of `bondsim test` run once per sweep run, on the base
//! vehicle with the run's vehicle keys set, for one control variant.
//!
//! Axes name vehicle keys (`vehicle.body.mass`, checked by the vehicle
//! parameter parser exactly as in a vehicle file), the procedure's
//! option `control` (`none`, `steer`, `brake`) and the yaw controllers'
//! settings (`control.steer.ki`, `control.brake.slip_limit`, ...: the keys
//! of a scenario's `[control.steer]` and `[control.brake]`, checked as
//! there). The metrics are read from
//! the procedure's report for the run's variant:
//!
//! | metric | value |
//! |---|---|
//! | `pass` | the verdict: every criterion passed and the test could be run |
//! | a measured key (`A_deg`, `understeer_gradient_deg_per_g`, ...) | the report's number |
//! | a criterion family `F` (`yaw_ratio_1_00`, `lateral_displacement`, ...) | the value of the family's decisive criterion: the one with the least margin |
//! | `F.margin` | that least margin (negative: outside the limit), in the criterion's unit |
//! | `F.pass` | whether every criterion of the family passed |
//!
//! A criterion family is a criterion's name up to its first space: FMVSS
//! 126 judges `yaw_ratio_1_00` at every sine-with-dwell amplitude and
//! direction (`yaw_ratio_1_00 4.5 A left`, ...), so `yaw_ratio_1_00` is the
//! worst of them. The names a procedure offers are those its report gives
//! for the base vehicle: the sweep runs the procedure once on it before
//! any run starts (`bondsim sweep metrics --procedure NAME` lists them).
//! When the car could not be tested (it could not reach the speed, ...),
//! `pass` is `fail` and the other metrics are empty; the row's status is
//! `ok`, because the procedure ran and gave its verdict.

use std::path::PathBuf;
use std::sync::OnceLock;

use bondsim_drive::controller::{BrakeYawParams, SteerYawParams};
use bondsim_drive::scenario::Scenario;
use bondsim_safety::report::VariantReport;
use bondsim_safety::{Control, Procedure, TestSetup};
use bondsim_vehicle::params::VehicleParams;
use sha2::{Digest, Sha256};

use crate::apply::{one_line, set_path};
use crate::axis::{Axis, AxisValue};
use crate::error::SweepError;
use crate::metrics::MetricValue;
use crate::spec::{ProcedureSpec, hex};

/// The axis key of the control variant.
pub const CONTROL_KEY: &str = "control";

/// A procedure sweep's base: the procedure, the vehicle and the control
/// variant every run starts from.
#[derive(Debug)]
pub struct BaseProcedure {
    /// The procedure.
    pub procedure: Procedure,
    /// The vehicle file, with its SHA-256 (`None`: Table 1).
    pub vehicle_file: Option<(PathBuf, String)>,
    /// How reports name the vehicle.
    pub vehicle_label: String,
    /// The base vehicle's parameters.
    pub params: VehicleParams,
    /// The base control variant.
    pub control: Control,
    tree: toml::Table,
    catalogue: OnceLock<Result<Vec<ProcedureMetric>, String>>,
}

/// One metric a procedure offers.
#[derive(Debug, Clone, PartialEq)]
pub struct ProcedureMetric {
    /// Name, as in the sweep file and the `results.csv` header.
    pub name: String,
    /// Unit (`-` for ratios and verdicts).
    pub unit: String,
    /// What it is.
    pub description: String,
}

/// What a procedure sweep's run is given: the vehicle (`None`: the
/// base's), the control variant, the controllers' settings (`None`: the
/// defaults).
pub type RunSettings = (Option<VehicleParams>, Control, Option<Box<Gains>>);

/// Whether `key` is a yaw controller's setting (`control.steer.ki`,
/// `control.brake.slip_limit`, ...), which a procedure sweep may vary.
pub fn is_gain_key(key: &str) -> bool {
    ["control.steer.", "control.brake."]
        .iter()
        .any(|p| key.strip_prefix(p).is_some_and(|rest| !rest.is_empty()))
}

/// The yaw controllers' settings of a procedure sweep's run, checked as a
/// scenario's `[control.steer]` and `[control.brake]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Gains {
    /// The steering-control variant's settings.
    pub steer: SteerYawParams,
    /// The brake-control variant's settings.
    pub brake: BrakeYawParams,
    /// Values outside their plausible range, one line each.
    pub warnings: Vec<String>,
}

/// What a procedure run gave for its variant.
#[derive(Debug, Clone)]
pub struct ProcedureOutcome {
    /// The variant's report.
    pub report: VariantReport,
}

impl BaseProcedure {
    /// Checks the procedure's name, the control variant and the vehicle
    /// file of `spec` (from sweep file `file`).
    pub fn load(spec: &ProcedureSpec, file: &str) -> Result<Self, SweepError> {
        let err = |line: usize, key: &str, message: String| SweepError::Spec {
            file: file.to_string(),
            line,
            key: key.to_string(),
            message,
        };
        let procedure = Procedure::from_name(&spec.name)
            .map_err(|e| err(spec.line, "sweep.procedure", e.to_string()))?;
        let control = Control::from_name(&spec.control)
            .map_err(|e| err(spec.control_line, "sweep.control", e.to_string()))?;
        let (params, tree, vehicle_file, vehicle_label) = match &spec.vehicle {
            None => (
                VehicleParams::default(),
                toml::Table::new(),
                None,
                "Table 1 (vehicle/default.toml)".to_string(),
            ),
            Some(path) => {
                // A regular file of at most 64 MiB, UTF-8 (not `/dev/zero`).
                let label = path.display().to_string();
                let text = bondsim_engine::source::read_text(
                    path,
                    bondsim_engine::source::DEFAULT_MAX_BYTES,
                )
                .map_err(|e| SweepError::Results {
                    path: label.clone(),
                    message: format!("cannot read: {}", e.reason()),
                })?;
                let params = VehicleParams::from_toml_str(&text, &label)
                    .map_err(|e| SweepError::Scenario(format!("{file}: `sweep.vehicle`: {e}")))?;
                let tree: toml::Table = text
                    .parse()
                    .map_err(|e: toml::de::Error| SweepError::Scenario(format!("{label}: {e}")))?;
                let hash = hex(&Sha256::digest(text.as_bytes()));
                (params, tree, Some((path.clone(), hash)), label)
            }
        };
        Ok(Self {
            procedure,
            vehicle_file,
            vehicle_label,
            params,
            control,
            tree,
            catalogue: OnceLock::new(),
        })
    }

    /// The vehicle parameters (`None`: the base's, no vehicle key set), the
    /// control variant and the yaw controllers' settings (`None`: the
    /// defaults, no controller key set) of a run whose axes `axes` take
    /// `values`. The error is the vehicle parser's or the scenario's
    /// controller check's message, or names the control.
    pub fn with_values(&self, axes: &[Axis], values: &[AxisValue]) -> Result<RunSettings, String> {
        let mut tree = self.tree.clone();
        let mut changed = false;
        let mut control = self.control;
        let mut gains_tree = toml::Table::new();
        for (axis, value) in axes.iter().zip(values) {
            if axis.key == CONTROL_KEY {
                let AxisValue::Text(name) = value else {
                    return Err(format!(
                        "`control`: expected \"none\", \"steer\" or \"brake\", found {value}"
                    ));
                };
                control = Control::from_name(name).map_err(|e| format!("`control`: {e}"))?;
            } else if let Some(key) = axis.key.strip_prefix("vehicle.") {
                set_path(&mut tree, key, value.to_toml()).map_err(|m| {
                    format!(
                        "`{}`: {}",
                        axis.key,
                        m.replace("the scenario", "the vehicle")
                    )
                })?;
                changed = true;
            } else if is_gain_key(&axis.key) {
                set_path(&mut gains_tree, &axis.key, value.to_toml()).map_err(|m| {
                    format!(
                        "`{}`: {}",
                        axis.key,
                        m.replace("the scenario", "the controller settings")
                    )
                })?;
            } else {
                return Err(format!(
                    "`{}`: a procedure sweep varies vehicle keys, `control` and the yaw controllers' keys (`control.steer.ki`, ...) only",
                    axis.key
                ));
            }
        }
        let gains = if gains_tree.is_empty() {
            None
        } else {
            let text = toml::to_string(&gains_tree).map_err(|e| one_line(&e.to_string()))?;
            // The message without the generated text's file and line: the
            // sweep's error names its own file, line and axis.
            let (steer, brake, warnings) =
                Scenario::yaw_controls_of(&text, "sweep").map_err(|e| e.message())?;
            Some(Box::new(Gains {
                steer,
                brake,
                // Without the generated text's file and line.
                warnings: warnings.iter().map(|w| w.message()).collect(),
            }))
        };
        let params = if changed {
            let text = toml::to_string(&tree).map_err(|e| one_line(&e.to_string()))?;
            let origin = format!("{} with the sweep's vehicle keys", self.vehicle_label);
            Some(
                VehicleParams::from_toml_str(&text, &origin)
                    .map_err(|e| one_line(&e.to_string()))?,
            )
        } else {
            None
        };
        Ok((params, control, gains))
    }

    /// Runs the procedure for `control` on `params` (one thread: the sweep
    /// runs procedures side by side).
    pub fn run(
        &self,
        params: &VehicleParams,
        control: Control,
        gains: Option<&Gains>,
    ) -> Result<ProcedureOutcome, String> {
        let mut setup = TestSetup::new(params.clone(), vec![control]);
        setup.threads = 1;
        setup.vehicle_label = self.vehicle_label.clone();
        if let Some(g) = gains {
            (setup.steer, setup.brake) = (g.steer, g.brake);
        }
        let report = self.procedure.run(&setup).map_err(|e| e.to_string())?;
        let report = report
            .variants
            .into_iter()
            .next()
            .ok_or_else(|| "the procedure reported no variant".to_string())?;
        Ok(ProcedureOutcome { report })
    }

    /// The metrics the procedure offers: those of its report for the base
    /// vehicle and control (the procedure is run once, the first time), or
    /// of the uncontrolled car's if the base control could not be tested.
    pub fn catalogue(&self) -> Result<&[ProcedureMetric], String> {
        self.catalogue
            .get_or_init(|| {
                let mut outcome = self.run(&self.params, self.control, None)?;
                // The names do not depend on the variant: when the base
                // variant cannot be tested (the steering controller's
                // default gains ring on ISO 4138's circle, the sweep varies
                // them), the uncontrolled car's report names them.
                if outcome.report.could_not_run.is_some() && self.control != Control::None {
                    let plain = self.run(&self.params, Control::None, None)?;
                    if plain.report.could_not_run.is_none() {
                        outcome = plain;
                    }
                }
                if let Some(reason) = &outcome.report.could_not_run {
                    return Err(format!(
                        "the base vehicle could not be tested by {} ({reason}), so the procedure's metrics are unknown",
                        self.procedure.name()
                    ));
                }
                Ok(catalogue_of(&outcome.report))
            })
            .as_ref()
            .map(Vec::as_slice)
            .map_err(Clone::clone)
    }

    /// `Ok` if `name` is one of [`Self::catalogue`]'s metrics.
    pub fn check(&self, name: &str) -> Result<(), String> {
        let list = self.catalogue()?;
        if list.iter().any(|m| m.name == name) {
            return Ok(());
        }
        Err(format!(
            "unknown metric `{name}` of procedure {}; it reports: {}",
            self.procedure.name(),
            list.iter()
                .map(|m| m.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ))
    }
}

/// The family of a criterion: its name up to the first space.
fn family(criterion: &str) -> &str {
    criterion.split(' ').next().unwrap_or(criterion)
}

/// The unit a measured key's suffix names.
fn unit_of_key(key: &str) -> &'static str {
    const SUFFIXES: [(&str, &str); 9] = [
        ("_deg_per_g", "deg/g"),
        ("_km_h", "km/h"),
        ("_m_s2", "m/s^2"),
        ("_m_s", "m/s"),
        ("_deg", "deg"),
        ("_kg", "kg"),
        ("_m", "m"),
        ("_s", "s"),
        ("_hz", "Hz"),
    ];
    SUFFIXES
        .iter()
        .find(|(s, _)| key.ends_with(s))
        .map_or("-", |(_, u)| u)
}

/// The metrics of a report: `pass`, its numeric measured keys, and per
/// criterion family the decisive value, margin and verdict.
pub fn catalogue_of(report: &VariantReport) -> Vec<ProcedureMetric> {
    let mut out = vec![ProcedureMetric {
        name: "pass".into(),
        unit: "-".into(),
        description: "the procedure's verdict: every criterion passed and the test could be run"
            .into(),
    }];
    for (key, value) in &report.measured {
        if value.is_number() {
            out.push(ProcedureMetric {
                name: key.clone(),
                unit: unit_of_key(key).into(),
                description: format!("measured value `{key}` of the report"),
            });
        }
    }
    let mut families: Vec<(&str, &bondsim_safety::report::Criterion)> = Vec::new();
    for c in &report.criteria {
        let f = family(&c.name);
        if !families.iter().any(|(g, _)| *g == f) {
            families.push((f, c));
        }
    }
    for (f, c) in families {
        let cmp = match c.compare {
            bondsim_safety::report::Compare::AtMost => "<=",
            bondsim_safety::report::Compare::AtLeast => ">=",
        };
        let limit = format!("{cmp} {} {}", c.limit, c.unit);
        if !out.iter().any(|m| m.name == f) {
            out.push(ProcedureMetric {
                name: f.to_string(),
                unit: c.unit.clone(),
                description: format!(
                    "criterion {f} (limit {limit}): the value of its least-margin instance"
                ),
            });
        }
        out.push(ProcedureMetric {
            name: format!("{f}.margin"),
            unit: c.unit.clone(),
            description: format!(
                "criterion {f}: the least margin to its limit ({limit}; negative = outside)"
            ),
        });
        out.push(ProcedureMetric {
            name: format!("{f}.pass"),
            unit: "-".into(),
            description: format!("criterion {f}: every instance passed"),
        });
    }
    out
}

/// The value of metric `name` in `report` (see the module table).
pub fn metric_of(report: &VariantReport, name: &str) -> MetricValue {
    if name == "pass" {
        return MetricValue::Pass(report.pass);
    }
    if let Some(reason) = &report.could_not_run {
        return MetricValue::NotApplicable(format!("the car could not be tested: {reason}"));
    }
    if let Some(v) = report.measured.get(name).and_then(|v| v.as_f64()) {
        return MetricValue::Value(v);
    }
    let (f, part) = match name.rsplit_once('.') {
        Some((f, p @ ("margin" | "pass"))) => (f, p),
        _ => (name, "value"),
    };
    let decisive = report
        .criteria
        .iter()
        .filter(|c| family(&c.name) == f)
        .min_by(|a, b| a.margin.total_cmp(&b.margin));
    match (decisive, part) {
        (None, _) => MetricValue::NotApplicable(format!("the report has no criterion {f}")),
        (Some(_), "pass") => MetricValue::Pass(
            report
                .criteria
                .iter()
                .filter(|c| family(&c.name) == f)
                .all(|c| c.pass),
        ),
        (Some(c), "margin") => MetricValue::Value(c.margin),
        (Some(c), _) => MetricValue::Value(c.value),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bondsim_safety::report::{Compare, Criterion};
    use serde_json::{Map, json};

    fn report() -> VariantReport {
        let mut m = Map::new();
        m.insert("A_deg".into(), json!(60.5));
        m.insert("runs".into(), json!([1, 2]));
        m.insert("limit".into(), json!("a note"));
        VariantReport::new(
            Control::None,
            m,
            vec![
                Criterion::new("ratio 1 left", 0.2, Compare::AtMost, 0.35, "-"),
                Criterion::new("ratio 2 right", 0.3, Compare::AtMost, 0.35, "-"),
                Criterion::new("disp 2 right", 1.5, Compare::AtLeast, 1.83, "m"),
            ],
        )
    }

    #[test]
    fn catalogue_lists_verdict_numbers_and_families() {
        let names: Vec<String> = catalogue_of(&report())
            .into_iter()
            .map(|m| m.name)
            .collect();
        assert_eq!(
            names,
            [
                "pass",
                "A_deg",
                "ratio",
                "ratio.margin",
                "ratio.pass",
                "disp",
                "disp.margin",
                "disp.pass"
            ]
        );
        assert_eq!(unit_of_key("A_deg"), "deg");
        assert_eq!(unit_of_key("reference_speed_km_h"), "km/h");
        assert_eq!(unit_of_key("understeer_gradient_deg_per_g"), "deg/g");
        assert_eq!(unit_of_key("steady_lateral_acceleration_m_s2"), "m/s^2");
    }

    #[test]
    fn family_metrics_take_the_least_margin_instance() {
        let r = report();
        assert_eq!(metric_of(&r, "pass"), MetricValue::Pass(false));
        assert_eq!(metric_of(&r, "A_deg"), MetricValue::Value(60.5));
        // 0.3 is 0.05 from the limit, 0.2 is 0.15 from it.
        assert_eq!(metric_of(&r, "ratio"), MetricValue::Value(0.3));
        match metric_of(&r, "ratio.margin") {
            MetricValue::Value(v) => assert!((v - 0.05).abs() < 1e-15),
            other => panic!("{other:?}"),
        }
        assert_eq!(metric_of(&r, "ratio.pass"), MetricValue::Pass(true));
        assert_eq!(metric_of(&r, "disp.pass"), MetricValue::Pass(false));
        assert!(matches!(
            metric_of(&r, "nope"),
            MetricValue::NotApplicable(_)
        ));
        let not_run = VariantReport::not_run(Control::Brake, "too slow");
        assert_eq!(metric_of(&not_run, "pass"), MetricValue::Pass(false));
        assert!(
            matches!(metric_of(&not_run, "A_deg"), MetricValue::NotApplicable(m) if m.contains("too slow"))
        );
    }

    /// A procedure sweep's controller keys set the run's settings, checked
    /// as a scenario's; without one the run keeps the defaults.
    #[test]
    fn controller_keys_set_the_runs_gains() {
        let text = "[sweep]\nprocedure = \"iso4138\"\ncontrol = \"steer\"\nmetrics = [\"pass\"]\n[[sweep.axis]]\nkey = \"control.steer.ki\"\nvalues = [300.0]\n[[sweep.axis]]\nkey = \"control.steer.reference_speed\"\nvalues = [\"initial\"]\n";
        let spec = crate::spec::SweepSpec::parse_str(text, std::path::Path::new("s.toml")).unwrap();
        let crate::spec::Subject::Procedure(p) = &spec.subject else {
            panic!("a procedure sweep")
        };
        let base = BaseProcedure::load(p, "s.toml").unwrap();
        let values = [AxisValue::Float(300.0), AxisValue::Text("initial".into())];
        let (params, control, gains) = base.with_values(&spec.axes, &values).unwrap();
        assert!(params.is_none());
        assert_eq!(control, Control::Steer);
        let g = gains.unwrap();
        assert_eq!(g.steer.ki, 300.0);
        assert_eq!(
            g.steer.reference_speed,
            bondsim_drive::controller::ReferenceSpeed::Initial
        );
        assert_eq!(g.brake, BrakeYawParams::default());
        assert!(g.warnings.is_empty());
        // An implausible value is a warning of the run, without the
        // generated text's file and line; an impossible one an error.
        let values = [AxisValue::Float(2e5), AxisValue::Text("measured".into())];
        let g = base.with_values(&spec.axes, &values).unwrap().2.unwrap();
        assert!(
            g.warnings[0]
                .starts_with("`control.steer.ki` = 200000 A/rad is outside the plausible range"),
            "{:?}",
            g.warnings
        );
        let values = [AxisValue::Float(1e9), AxisValue::Text("measured".into())];
        let e = base.with_values(&spec.axes, &values).unwrap_err();
        assert!(
            e.starts_with(
                "`control.steer.ki`: expected a value in the possible range [0, 1e8] A/rad"
            ),
            "{e}"
        );
        let (_, _, none) = base.with_values(&[], &[]).unwrap();
        assert!(none.is_none());
    }
}
