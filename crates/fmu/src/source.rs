//! What an FMU simulates: a bond-graph model file or the built-in vehicle,
//! kept as TOML text (the FMU carries it in `resources/`) and compiled when
//! the importer instantiates the FMU.
//!
//! The numeric top-level `[parameters]` of a model file, and every numeric
//! key of the vehicle parameter set, become FMU parameters. Changing one
//! rewrites that key in the TOML and recompiles; the result must have the
//! same states, inputs and outputs as the exported model (it always has for
//! the vehicle; a model file whose structure depends on a parameter reports
//! [`FmuError::Structure`]).

use std::path::Path;

use bondsim_engine::format::ModelFile;
use bondsim_engine::{Evaluator, Model};
use bondsim_vehicle::Vehicle;
use bondsim_vehicle::params::VehicleParams;

use crate::error::FmuError;

/// The vehicle's default parameter file, read for the descriptions and
/// units of the vehicle's parameters (the comment above each key).
const VEHICLE_DEFAULTS: &str = include_str!("../../../vehicle/default.toml");

/// Which kind of model a [`ModelSource`] holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SourceKind {
    /// A bond-graph model file (`docs/model-format.md`).
    ModelFile,
    /// The Margolis-Shim vehicle with a parameter set.
    Vehicle,
}

impl SourceKind {
    /// The tag written to the FMU's resources.
    pub fn tag(self) -> &'static str {
        match self {
            SourceKind::ModelFile => "model",
            SourceKind::Vehicle => "vehicle",
        }
    }
    /// The inverse of [`SourceKind::tag`].
    pub fn from_tag(tag: &str) -> Option<Self> {
        match tag {
            "model" => Some(SourceKind::ModelFile),
            "vehicle" => Some(SourceKind::Vehicle),
            _ => None,
        }
    }
}

/// A model parameter as an FMU sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Name: the key in `[parameters]` of a model file, the dotted key
    /// path (`body.mass`) of a vehicle parameter.
    pub name: String,
    /// The value in the source text.
    pub value: f64,
    /// Unit, when the source's comment gives one in brackets.
    pub unit: String,
    /// The source's comment.
    pub description: String,
}

/// A model as TOML text, with what is needed to compile it.
#[derive(Debug, Clone)]
pub struct ModelSource {
    /// What the text describes.
    pub kind: SourceKind,
    /// The TOML text: the model file, or the complete vehicle parameter set.
    pub text: String,
    /// Where it came from (a path), for error messages.
    pub origin: String,
    /// The model's name (the file's `name`, or "vehicle").
    pub name: String,
    /// The model's description.
    pub description: String,
}

/// A compiled source: the model, and the vehicle when it is one.
#[derive(Debug, Clone)]
pub struct Compiled {
    /// The compiled bond-graph model.
    pub model: Model,
    /// The vehicle, for a vehicle source.
    pub vehicle: Option<Vehicle>,
}

impl Compiled {
    /// A fresh evaluator (with the generated code for the vehicle).
    pub fn evaluator(&self) -> Evaluator {
        match &self.vehicle {
            Some(v) => v.evaluator(),
            None => self.model.evaluator(),
        }
    }

    /// The initial state: the vehicle's static equilibrium at `speed` m/s,
    /// zeros for a model file (its energy variables start at rest).
    pub fn initial_state(&self, speed: f64) -> Vec<f64> {
        match &self.vehicle {
            Some(v) => v.static_state(speed),
            None => vec![0.0; self.model.state_count()],
        }
    }

    /// A one-line summary of the names, to compare structures.
    fn signature(&self) -> (Vec<String>, Vec<String>, Vec<String>) {
        let m = &self.model;
        (
            m.state_names(),
            m.inputs().iter().map(|s| s.name.clone()).collect(),
            m.outputs().iter().map(|s| s.name.clone()).collect(),
        )
    }

    /// Fails unless `other` has the same states, inputs and outputs.
    pub fn check_same_structure(&self, other: &Compiled) -> Result<(), FmuError> {
        let (a, b) = (self.signature(), other.signature());
        let what = if a.0 != b.0 {
            "states"
        } else if a.1 != b.1 {
            "inputs"
        } else if a.2 != b.2 {
            "outputs"
        } else {
            return Ok(());
        };
        Err(FmuError::Structure {
            what: format!("its {what} differ"),
        })
    }
}

impl ModelSource {
    /// A model file, read and checked (it must compile).
    pub fn model_file(path: &Path) -> Result<Self, FmuError> {
        // A regular file of at most 64 MiB (not `/dev/zero`, not a folder).
        let text =
            bondsim_engine::source::read_text(path, bondsim_engine::source::DEFAULT_MAX_BYTES)
                .map_err(|e| FmuError::Io {
                    path: path.display().to_string(),
                    source: std::io::Error::other(e.reason()),
                })?;
        Self::model_text(text, &path.display().to_string())
    }

    /// A model given as text; `origin` names it in errors.
    pub fn model_text(text: String, origin: &str) -> Result<Self, FmuError> {
        let file = ModelFile::parse(&text, origin)?;
        file.compile()?;
        let name = file.name.clone().unwrap_or_else(|| {
            Path::new(origin)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "model".to_string())
        });
        Ok(ModelSource {
            kind: SourceKind::ModelFile,
            text,
            origin: origin.to_string(),
            description: file.description.clone().unwrap_or_default(),
            name,
        })
    }

    /// The vehicle with the parameters of `params` (Table 1 where `None`),
    /// checked; the text kept is the complete parameter set.
    pub fn vehicle(params: Option<&Path>) -> Result<Self, FmuError> {
        let (p, origin) = match params {
            Some(path) => (VehicleParams::from_file(path)?, path.display().to_string()),
            None => (VehicleParams::default(), "vehicle/default.toml".to_string()),
        };
        Self::vehicle_params(&p, &origin)
    }

    /// The vehicle with a parameter set; `origin` names it in errors.
    pub fn vehicle_params(p: &VehicleParams, origin: &str) -> Result<Self, FmuError> {
        Vehicle::new(p.clone())?;
        let text = p.to_toml_string().map_err(|e| FmuError::Resources {
            location: origin.to_string(),
            message: format!("serialising the vehicle parameters: {e}"),
        })?;
        Ok(ModelSource {
            kind: SourceKind::Vehicle,
            text,
            origin: origin.to_string(),
            name: "vehicle".to_string(),
            description: "Margolis & Shim (2001) four-wheel vehicle with sensors, electric brakes, additive steering and suspension actuators".to_string(),
        })
    }

    /// Rebuilds a source from the FMU's resources.
    pub fn from_resources(kind: SourceKind, text: String, origin: &str) -> Result<Self, FmuError> {
        match kind {
            SourceKind::ModelFile => Self::model_text(text, origin),
            SourceKind::Vehicle => {
                let p = VehicleParams::from_toml_str(&text, origin)?;
                Self::vehicle_params(&p, origin)
            }
        }
    }

    /// The numeric parameters, in a fixed order (sorted by name).
    pub fn parameters(&self) -> Result<Vec<Parameter>, FmuError> {
        let table = self.table()?;
        let mut out = Vec::new();
        match self.kind {
            SourceKind::ModelFile => {
                let notes = comments(&self.text);
                if let Some(toml::Value::Table(params)) = table.get("parameters") {
                    for (k, v) in params {
                        if let Some(x) = number(v) {
                            let note = notes
                                .iter()
                                .find(|(s, key, _)| s == "parameters" && key == k);
                            out.push(parameter(k.clone(), x, note.map(|n| n.2.as_str())));
                        }
                    }
                }
            }
            SourceKind::Vehicle => {
                let notes = comments(VEHICLE_DEFAULTS);
                flatten("", &table, &mut |path, x| {
                    let (section, key) = path.rsplit_once('.').unwrap_or(("", path));
                    let note = notes.iter().find(|(s, k, _)| s == section && k == key);
                    out.push(parameter(path.to_string(), x, note.map(|n| n.2.as_str())));
                });
            }
        }
        out.sort_by(|a, b| a.name.cmp(&b.name));
        Ok(out)
    }

    fn table(&self) -> Result<toml::Table, FmuError> {
        self.text
            .parse::<toml::Table>()
            .map_err(|e| FmuError::Resources {
                location: self.origin.clone(),
                message: e.to_string(),
            })
    }

    /// Compiles the source with `values` for [`ModelSource::parameters`]
    /// (same order). Values equal to the source's compile the text as is,
    /// so errors keep its line numbers.
    pub fn compile(&self, values: &[f64]) -> Result<Compiled, FmuError> {
        let params = self.parameters()?;
        let changed: Vec<(&Parameter, f64)> = params
            .iter()
            .zip(values)
            .filter(|(p, v)| p.value.to_bits() != v.to_bits())
            .map(|(p, v)| (p, *v))
            .collect();
        let (text, origin) = if changed.is_empty() {
            (self.text.clone(), self.origin.clone())
        } else {
            let text = match self.kind {
                SourceKind::ModelFile => self.with_values_in_place(&changed)?,
                SourceKind::Vehicle => self.with_values_rewritten(&changed)?,
            };
            let names: Vec<&str> = changed.iter().map(|(p, _)| p.name.as_str()).collect();
            (
                text,
                format!("{} with FMU parameters {}", self.origin, names.join(", ")),
            )
        };
        match self.kind {
            SourceKind::ModelFile => Ok(Compiled {
                model: ModelFile::parse(&text, &origin)?.compile()?,
                vehicle: None,
            }),
            SourceKind::Vehicle => {
                let vehicle = Vehicle::new(VehicleParams::from_toml_str(&text, &origin)?)?;
                Ok(Compiled {
                    model: vehicle.model().clone(),
                    vehicle: Some(vehicle),
                })
            }
        }
    }
}

impl ModelSource {
    /// The model text with the changed values written over the old ones,
    /// byte for byte in place: the order of elements (and so of the
    /// states) and every line number stay as they were.
    fn with_values_in_place(&self, changed: &[(&Parameter, f64)]) -> Result<String, FmuError> {
        let doc = toml::de::DeTable::parse(&self.text).map_err(|e| FmuError::Resources {
            location: self.origin.clone(),
            message: e.to_string(),
        })?;
        let mut spans = Vec::new();
        let params = doc
            .get_ref()
            .iter()
            .find(|(k, _)| k.get_ref() == "parameters")
            .and_then(|(_, v)| v.get_ref().as_table());
        for (p, v) in changed {
            let span = params
                .and_then(|t| t.iter().find(|(k, _)| k.get_ref() == p.name.as_str()))
                .map(|(_, value)| value.span())
                .ok_or_else(|| FmuError::Resources {
                    location: self.origin.clone(),
                    message: format!("parameter `{}` not found in [parameters]", p.name),
                })?;
            spans.push((span, format!("{v:?}")));
        }
        spans.sort_by_key(|(s, _)| std::cmp::Reverse(s.start));
        let mut text = self.text.clone();
        for (span, value) in spans {
            text.replace_range(span, &value);
        }
        Ok(text)
    }

    /// The vehicle parameter set with the changed values (a complete set,
    /// so rewriting the document loses nothing).
    fn with_values_rewritten(&self, changed: &[(&Parameter, f64)]) -> Result<String, FmuError> {
        let mut table = self.table()?;
        for (p, v) in changed {
            let mut path: Vec<&str> = p.name.split('.').collect();
            let last = path.pop().unwrap_or_default();
            let mut t = &mut table;
            for key in path {
                match t.get_mut(key) {
                    Some(toml::Value::Table(inner)) => t = inner,
                    _ => unreachable!("parameter paths come from the same table"),
                }
            }
            t.insert(last.to_string(), toml::Value::Float(*v));
        }
        toml::to_string(&table).map_err(|e| FmuError::Resources {
            location: self.origin.clone(),
            message: e.to_string(),
        })
    }
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

fn flatten(prefix: &str, t: &toml::Table, f: &mut dyn FnMut(&str, f64)) {
    for (k, v) in t {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(inner) => flatten(&path, inner, f),
            v => {
                if let Some(x) = number(v) {
                    f(&path, x)
                }
            }
        }
    }
}

fn parameter(name: String, value: f64, note: Option<&str>) -> Parameter {
    let description = note.unwrap_or_default().trim().to_string();
    // The unit is the last bracketed group of the comment that is not a
    // range: "Sprung mass m [kg].", "friction coefficient mu [1], in
    // [0.01, 3]." (a unit has no comma).
    let unit = description
        .split('[')
        .skip(1)
        .filter_map(|part| part.split_once(']').map(|(u, _)| u.trim()))
        .filter(|u| !u.contains(','))
        .last()
        .filter(|u| !u.is_empty() && *u != "1" && *u != "-")
        .unwrap_or_default()
        .to_string();
    Parameter {
        name,
        value,
        unit,
        description,
    }
}

/// (section, key, comment) for every `key = value` line of a TOML text:
/// the comment lines right above the key, or the comment after the value.
fn comments(text: &str) -> Vec<(String, String, String)> {
    let mut out = Vec::new();
    let mut section = String::new();
    let mut above: Vec<&str> = Vec::new();
    for line in text.lines() {
        let l = line.trim();
        if let Some(c) = l.strip_prefix('#') {
            above.push(c.trim());
            continue;
        }
        if l.starts_with('[') {
            section = l.trim_matches(|c| c == '[' || c == ']').trim().to_string();
        } else if let Some((key, rest)) = l.split_once('=') {
            let key = key.trim().to_string();
            let after = rest.split_once('#').map(|(_, c)| c.trim()).unwrap_or("");
            let note = if above.is_empty() {
                after.to_string()
            } else {
                above.join(" ")
            };
            out.push((section.clone(), key, note));
        }
        above.clear();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rlc() -> ModelSource {
        ModelSource::model_file(Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../examples/rlc.toml"
        )))
        .unwrap()
    }

    #[test]
    fn model_file_parameters_carry_units_from_comments() {
        let p = rlc().parameters().unwrap();
        let names: Vec<&str> = p.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["capacitance", "inductance", "resistance", "supply"]);
        assert_eq!(p[3].value, 12.0);
        assert_eq!(p[3].description, "V");
    }

    #[test]
    fn vehicle_parameter_units_come_from_the_defaults_comments() {
        let p = ModelSource::vehicle(None).unwrap().parameters().unwrap();
        let unit = |name: &str| {
            p.iter()
                .find(|p| p.name == name)
                .map(|p| p.unit.clone())
                .unwrap()
        };
        assert_eq!(unit("body.mass"), "kg");
        assert_eq!(unit("steering.motor_inertia"), "kg m^2");
        // "[1], in [0.01, 3]": dimensionless; the range is not a unit.
        assert_eq!(unit("tyre.road_friction"), "");
        assert!(
            p.iter().all(|p| !p.unit.contains(',')),
            "a range taken for a unit"
        );
    }

    #[test]
    fn changing_a_parameter_recompiles_with_the_new_value() {
        let src = rlc();
        let params = src.parameters().unwrap();
        let mut values: Vec<f64> = params.iter().map(|p| p.value).collect();
        let base = src.compile(&values).unwrap();
        values[3] = 24.0; // supply
        let changed = src.compile(&values).unwrap();
        base.check_same_structure(&changed).unwrap();
        let (x, u) = (vec![0.0; 2], vec![]);
        let (mut d0, mut d1) = (vec![0.0; 2], vec![0.0; 2]);
        base.evaluator().derivatives(0.0, &x, &u, &mut d0);
        changed.evaluator().derivatives(0.0, &x, &u, &mut d1);
        // dp/dt of the inductor is the supply voltage at rest.
        assert_eq!(d0[0], 12.0);
        assert_eq!(d1[0], 24.0);
    }

    #[test]
    fn a_bad_parameter_value_is_an_error_naming_it() {
        let src = ModelSource::vehicle(None).unwrap();
        let params = src.parameters().unwrap();
        let i = params.iter().position(|p| p.name == "body.mass").unwrap();
        assert_eq!(params[i].unit, "kg");
        let mut values: Vec<f64> = params.iter().map(|p| p.value).collect();
        values[i] = -1.0;
        let err = src.compile(&values).unwrap_err().to_string();
        assert!(err.contains("body.mass"), "{err}");
        assert!(err.contains("with FMU parameters body.mass"), "{err}");
    }
}
