//! Setting axis values in the base scenario, through the scenario's own
//! parser and checks.
//!
//! The base scenario file is parsed once into a TOML tree. A run's
//! scenario is that tree with each axis key set (creating tables as
//! needed), deserialised and validated exactly as a scenario file is, so a
//! key that does not exist, a value of the wrong type or out of the key's
//! range is caught by the same code, with the same message, as in a file.
//! Keys under `vehicle.` are the scenario's `[vehicle]` overrides and go
//! through the vehicle parameter parser.

use std::path::{Path, PathBuf};

use bondsim_drive::scenario::Scenario;
use bondsim_drive::vehicle_plant::vehicle_params;
use bondsim_vehicle::params::VehicleParams;
use sha2::{Digest, Sha256};

use crate::axis::{Axis, AxisValue};
use crate::error::SweepError;
use crate::spec::hex;

/// The base scenario of a sweep.
#[derive(Debug, Clone)]
pub struct BaseScenario {
    /// The scenario file.
    pub path: PathBuf,
    /// SHA-256 of the scenario file, hex.
    pub hash: String,
    /// The vehicle file it names (`[vehicle] file`), with its SHA-256.
    pub vehicle_file: Option<(PathBuf, String)>,
    tree: toml::Table,
    /// The scenario as written.
    pub scenario: Scenario,
    /// Its vehicle parameters.
    pub params: VehicleParams,
}

fn sha256_file(path: &Path) -> Result<(Vec<u8>, String), SweepError> {
    // The scenario and vehicle files are TOML text: a regular file of at
    // most 64 MiB (not `/dev/zero`, not a folder).
    let bytes = bondsim_engine::source::read_text(path, bondsim_engine::source::DEFAULT_MAX_BYTES)
        .map_err(|e| SweepError::io(path, "cannot read", std::io::Error::other(e.reason())))?
        .into_bytes();
    let h = hex(&Sha256::digest(&bytes));
    Ok((bytes, h))
}

impl BaseScenario {
    /// Reads and checks the scenario file `path` (and the vehicle file it
    /// names).
    pub fn load(path: &Path) -> Result<Self, SweepError> {
        let (bytes, hash) = sha256_file(path)?;
        let label = path.display().to_string();
        let text = String::from_utf8(bytes).map_err(|_| SweepError::Results {
            path: label.clone(),
            message: "not UTF-8 text".into(),
        })?;
        let mut scenario =
            Scenario::parse_str(&text, &label).map_err(|e| SweepError::Scenario(e.to_string()))?;
        scenario.source = Some(path.to_path_buf());
        let tree: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| SweepError::Scenario(format!("{label}: {e}")))?;
        let params = vehicle_params(&scenario).map_err(|e| SweepError::Scenario(e.to_string()))?;
        let vehicle_file = match scenario.vehicle.get("file") {
            Some(toml::Value::String(rel)) => {
                let p = scenario.resolve(rel);
                let (_, h) = sha256_file(&p)?;
                Some((p, h))
            }
            _ => None,
        };
        Ok(Self {
            path: path.to_path_buf(),
            hash,
            vehicle_file,
            tree,
            scenario,
            params,
        })
    }

    /// The scenario with each `axes[j].key` set to `values[j]`, checked by
    /// the scenario parser, and its vehicle parameters when a `vehicle.`
    /// key changed (`None`: the base's). The error is the parser's message.
    pub fn with_values(
        &self,
        axes: &[Axis],
        values: &[AxisValue],
    ) -> Result<(Scenario, Option<VehicleParams>), String> {
        let mut tree = self.tree.clone();
        let mut vehicle_changed = false;
        for (axis, value) in axes.iter().zip(values) {
            set_path(&mut tree, &axis.key, value.to_toml())?;
            vehicle_changed |= axis.key.starts_with("vehicle.");
        }
        let label = self.path.display().to_string();
        let mut sc: Scenario = toml::Value::Table(tree).try_into().map_err(|e: toml::de::Error| {
            // A value of another kind than the base scenario's there (a
            // number for `control.yaw = "none"`): the parser's message
            // ("invalid type: unit variant") does not say so.
            let hint = axes
                .iter()
                .zip(values)
                .find_map(|(axis, value)| {
                    let old = get_path(&self.tree, &axis.key)?;
                    (old.type_str() != value.to_toml().type_str()).then(|| {
                        format!(
                            " (`{}` is a {} in the base scenario, {old}; the axis gives a {}, {value})",
                            axis.key,
                            old.type_str(),
                            value.to_toml().type_str()
                        )
                    })
                })
                .unwrap_or_default();
            format!("{label}: {}{hint}", one_line(&e.to_string()))
        })?;
        sc.source = Some(self.path.clone());
        sc.validate().map_err(|e| one_line(&e.to_string()))?;
        let params = if vehicle_changed {
            Some(vehicle_params(&sc).map_err(|e| one_line(&e.to_string()))?)
        } else {
            None
        };
        Ok((sc, params))
    }
}

/// A parser message on one line.
pub(crate) fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The value at dotted `key` in `tree`, if there is one.
fn get_path<'a>(tree: &'a toml::Table, key: &str) -> Option<&'a toml::Value> {
    let (last, parents) = match key.rsplit_once('.') {
        Some((p, l)) => (l, Some(p)),
        None => (key, None),
    };
    let mut table = tree;
    for part in parents.into_iter().flat_map(|p| p.split('.')) {
        table = table.get(part)?.as_table()?;
    }
    table.get(last)
}

/// Sets the dotted `key` in `tree` to `value`, creating tables on the way.
pub(crate) fn set_path(
    tree: &mut toml::Table,
    key: &str,
    value: toml::Value,
) -> Result<(), String> {
    let mut parts = key.split('.').peekable();
    let mut table = tree;
    let mut walked = String::new();
    while let Some(part) = parts.next() {
        if !walked.is_empty() {
            walked.push('.');
        }
        walked.push_str(part);
        if parts.peek().is_none() {
            if let Some(toml::Value::Table(_)) = table.get(part) {
                return Err(format!(
                    "`{walked}` is a table in the scenario, not a value: name one of its keys"
                ));
            }
            table.insert(part.to_string(), value);
            return Ok(());
        }
        let entry = table
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        match entry {
            toml::Value::Table(t) => table = t,
            _ => {
                return Err(format!(
                    "`{walked}` is a value in the scenario, not a table, so `{key}` does not exist"
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_path_creates_and_refuses() {
        let mut t: toml::Table = "[sim]\nduration = 1.0\n[road]\nkind = \"random\"\n"
            .parse()
            .unwrap();
        set_path(&mut t, "road.seed", toml::Value::Integer(3)).unwrap();
        set_path(
            &mut t,
            "vehicle.tyre.road_friction",
            toml::Value::Float(0.5),
        )
        .unwrap();
        assert_eq!(t["road"]["seed"].as_integer(), Some(3));
        assert_eq!(t["vehicle"]["tyre"]["road_friction"].as_float(), Some(0.5));
        let e = set_path(&mut t, "sim.duration.x", toml::Value::Float(1.0)).unwrap_err();
        assert!(e.contains("`sim.duration` is a value"), "{e}");
        let e = set_path(&mut t, "road", toml::Value::Float(1.0)).unwrap_err();
        assert!(e.contains("`road` is a table"), "{e}");
    }
}
