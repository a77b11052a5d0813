//! What a procedure returns: measured values, criteria with limit, margin
//! and verdict per control variant, side-by-side tables, and the data of
//! the figures (drawn by the CLI).

use serde::Serialize;
use serde_json::{Map, Value};

use crate::setup::Control;

/// How a criterion compares its value with its limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Compare {
    /// Passes when `value <= limit`.
    #[serde(rename = "<=")]
    AtMost,
    /// Passes when `value >= limit`.
    #[serde(rename = ">=")]
    AtLeast,
}

/// One pass/fail criterion.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Criterion {
    /// Short name, e.g. `yaw_ratio_1_00 (4.5 A left)`.
    pub name: String,
    /// The measured value, in `unit`.
    pub value: f64,
    /// The limit, in `unit`.
    pub limit: f64,
    /// The comparison.
    pub compare: Compare,
    /// How far inside the limit the value is (negative = outside), in `unit`.
    pub margin: f64,
    /// The verdict.
    pub pass: bool,
    /// Unit (`-` for ratios).
    pub unit: String,
}

impl Criterion {
    /// A criterion `value compare limit`.
    pub fn new(
        name: impl Into<String>,
        value: f64,
        compare: Compare,
        limit: f64,
        unit: &str,
    ) -> Self {
        let margin = match compare {
            Compare::AtMost => limit - value,
            Compare::AtLeast => value - limit,
        };
        Self {
            name: name.into(),
            value,
            limit,
            compare,
            margin,
            pass: margin >= 0.0 && value.is_finite(),
            unit: unit.to_string(),
        }
    }
}

/// The result for one control variant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantReport {
    /// The variant.
    pub control: Control,
    /// Why the test could not be run with this variant (the vehicle could
    /// not reach the speed, could not follow the course, ...); then
    /// `pass` is false and the criteria may be incomplete.
    pub could_not_run: Option<String>,
    /// Every measured value, by the procedure's keys.
    pub measured: Map<String, Value>,
    /// The criteria.
    pub criteria: Vec<Criterion>,
    /// Verdict: every criterion passed and the test could be run.
    pub pass: bool,
}

impl VariantReport {
    /// A report for `control` from its measured values and criteria.
    pub fn new(control: Control, measured: Map<String, Value>, criteria: Vec<Criterion>) -> Self {
        let pass = criteria.iter().all(|c| c.pass);
        Self {
            control,
            could_not_run: None,
            measured,
            criteria,
            pass,
        }
    }

    /// A variant that could not be run, with the reason.
    pub fn not_run(control: Control, reason: impl Into<String>) -> Self {
        Self {
            control,
            could_not_run: Some(reason.into()),
            measured: Map::new(),
            criteria: Vec::new(),
            pass: false,
        }
    }
}

/// A curve of a figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
    /// Drawn as separate points (cones) rather than a line.
    pub points: bool,
    /// The control variant whose colour it takes (index into the report's
    /// variants); `None`: by its position among the figure's series.
    pub group: Option<usize>,
}

/// A marked point of a figure (a criterion instant).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Marker {
    /// Index of the series group (control variant) it belongs to, for its colour.
    pub group: usize,
    /// What it marks, e.g. `1.00 s after COS`.
    pub label: String,
    /// Abscissa.
    pub x: f64,
    /// Ordinate.
    pub y: f64,
}

/// The data of one figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Figure {
    /// File stem, e.g. `swd_yaw_rate`.
    pub file: String,
    /// Title.
    pub title: String,
    /// Abscissa label with unit.
    pub x_label: String,
    /// Ordinate label with unit.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
    /// The criterion instants.
    pub markers: Vec<Marker>,
}

/// The report of one procedure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Procedure name (`fmvss126`, ...).
    pub procedure: String,
    /// Human title.
    pub title: String,
    /// The vehicle under test.
    pub vehicle: String,
    /// What the procedure does and where its numbers come from, one
    /// paragraph each.
    pub notes: Vec<String>,
    /// One per control variant, in the setup's order.
    pub variants: Vec<VariantReport>,
    /// Extra markdown sections (heading, body), e.g. the runs table.
    #[serde(skip)]
    pub sections: Vec<(String, String)>,
    /// The figures' data.
    #[serde(skip)]
    pub figures: Vec<Figure>,
}

fn verdict(v: &VariantReport) -> &'static str {
    if v.could_not_run.is_some() {
        "not run"
    } else if v.pass {
        "PASS"
    } else {
        "FAIL"
    }
}

impl Report {
    /// Whether a yaw controller gives a different verdict from the
    /// uncontrolled car (`None` when the uncontrolled car was not run).
    pub fn controller_changes_verdict(&self) -> Option<bool> {
        let base = self.variants.iter().find(|v| v.control == Control::None)?;
        Some(
            self.variants
                .iter()
                .filter(|v| v.control != Control::None)
                .any(|v| v.pass != base.pass),
        )
    }

    /// One sentence per controller on how it changes the verdict.
    pub fn verdict_sentence(&self) -> String {
        let Some(base) = self.variants.iter().find(|v| v.control == Control::None) else {
            return "The uncontrolled car was not run, so no controller is compared with it."
                .into();
        };
        let mut s = format!("Uncontrolled: {}.", verdict(base));
        for v in self.variants.iter().filter(|v| v.control != Control::None) {
            let change = if v.pass == base.pass {
                "does not change the verdict"
            } else {
                "changes the verdict"
            };
            s.push_str(&format!(
                " With {}: {} ({change}).",
                v.control.label(),
                verdict(v)
            ));
        }
        s
    }

    /// `report.json`: the first variant's measured keys and verdict at the
    /// top level (the vehicle as asked for), and every variant under
    /// `variants`.
    pub fn json(&self) -> Value {
        let mut top = Map::new();
        top.insert("procedure".into(), Value::from(self.procedure.clone()));
        top.insert("title".into(), Value::from(self.title.clone()));
        top.insert("vehicle".into(), Value::from(self.vehicle.clone()));
        if let Some(first) = self.variants.first() {
            top.insert("control".into(), Value::from(first.control.name()));
            for (k, v) in &first.measured {
                top.insert(k.clone(), v.clone());
            }
            top.insert(
                "criteria".into(),
                serde_json::to_value(&first.criteria).unwrap_or(Value::Null),
            );
            top.insert(
                "could_not_run".into(),
                serde_json::to_value(&first.could_not_run).unwrap_or(Value::Null),
            );
            top.insert("pass".into(), Value::from(first.pass));
        }
        top.insert(
            "controller_changes_verdict".into(),
            serde_json::to_value(self.controller_changes_verdict()).unwrap_or(Value::Null),
        );
        top.insert("verdict".into(), Value::from(self.verdict_sentence()));
        top.insert(
            "variants".into(),
            serde_json::to_value(&self.variants).unwrap_or(Value::Null),
        );
        top.insert(
            "notes".into(),
            serde_json::to_value(&self.notes).unwrap_or(Value::Null),
        );
        Value::Object(top)
    }

    /// `report.md`: notes, the verdicts side by side, every criterion side
    /// by side, the procedure's own sections, the figures.
    pub fn markdown(&self) -> String {
        let mut md = format!("# {}\n\nVehicle: {}\n\n", self.title, self.vehicle);
        for n in &self.notes {
            md.push_str(n);
            md.push_str("\n\n");
        }
        md.push_str("## Verdict\n\n| | ");
        md.push_str(
            &self
                .variants
                .iter()
                .map(|v| v.control.label())
                .collect::<Vec<_>>()
                .join(" | "),
        );
        md.push_str(" |\n|---|");
        md.push_str(&"---|".repeat(self.variants.len()));
        md.push_str("\n| verdict | ");
        md.push_str(
            &self
                .variants
                .iter()
                .map(verdict)
                .collect::<Vec<_>>()
                .join(" | "),
        );
        md.push_str(" |\n\n");
        md.push_str(&self.verdict_sentence());
        md.push_str("\n\n");
        for v in &self.variants {
            if let Some(why) = &v.could_not_run {
                md.push_str(&format!(
                    "{}: the test could not be run: {why}\n\n",
                    v.control.label()
                ));
            }
        }
        // Criteria side by side, by name.
        let mut names: Vec<&str> = Vec::new();
        for v in &self.variants {
            for c in &v.criteria {
                if !names.contains(&c.name.as_str()) {
                    names.push(&c.name);
                }
            }
        }
        if !names.is_empty() {
            md.push_str("## Criteria\n\nEach cell: value (margin to the limit), pass or FAIL.\n\n| criterion | limit | ");
            md.push_str(
                &self
                    .variants
                    .iter()
                    .map(|v| v.control.label())
                    .collect::<Vec<_>>()
                    .join(" | "),
            );
            md.push_str(" |\n|---|---|");
            md.push_str(&"---|".repeat(self.variants.len()));
            md.push('\n');
            for name in names {
                let limit = self
                    .variants
                    .iter()
                    .flat_map(|v| &v.criteria)
                    .find(|c| c.name == name)
                    .map(|c| {
                        let op = if c.compare == Compare::AtMost {
                            "<="
                        } else {
                            ">="
                        };
                        format!("{op} {} {}", fmt(c.limit), c.unit)
                    })
                    .unwrap_or_default();
                md.push_str(&format!("| {name} | {limit} |"));
                for v in &self.variants {
                    match v.criteria.iter().find(|c| c.name == name) {
                        Some(c) => md.push_str(&format!(
                            " {} ({:+.3}) {} |",
                            fmt(c.value),
                            c.margin,
                            if c.pass { "pass" } else { "FAIL" }
                        )),
                        None => md.push_str(" - |"),
                    }
                }
                md.push('\n');
            }
            md.push('\n');
        }
        for (h, body) in &self.sections {
            md.push_str(&format!("## {h}\n\n{body}\n\n"));
        }
        if !self.figures.is_empty() {
            md.push_str("## Figures\n\n");
            for f in &self.figures {
                md.push_str(&format!("![{}]({}.png)\n\n", f.title, f.file));
            }
        }
        md
    }
}

/// A number with 4 significant digits.
pub fn fmt(v: f64) -> String {
    if !v.is_finite() {
        return "n/a".into();
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.3e}")
    } else if a >= 100.0 {
        format!("{v:.1}")
    } else if a >= 1.0 {
        format!("{v:.3}")
    } else {
        format!("{v:.4}")
    }
}
