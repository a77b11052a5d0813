//! `docs/scenario-format.md` is kept in step with the parser: every key the
//! parser accepts is documented (found by asking the parser itself, table
//! by table, which keys it expects), and every documented example parses.

use std::collections::BTreeSet;
use std::path::Path;

use bondsim_drive::scenario::Scenario;

const BASE: &str = "[sim]\nduration = 1\n[initial]\nspeed = 1\n";

fn doc() -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/scenario-format.md"),
    )
    .unwrap()
}

/// The keys the parser lists for `table` (dotted; "" = the top level), or
/// `None` if `table` is not a table of fixed keys.
fn accepted(table: &str) -> Option<Vec<String>> {
    let text = match table {
        "" => format!("zz_unknown = 1\n{BASE}"),
        "sim" => "[sim]\nzz_unknown = 1\nduration = 1\n[initial]\nspeed = 1\n".to_string(),
        "initial" => "[sim]\nduration = 1\n[initial]\nzz_unknown = 1\nspeed = 1\n".to_string(),
        _ => format!("{BASE}[{table}]\nzz_unknown = 1\n"),
    };
    let msg = match Scenario::parse_str(&text, "k.toml") {
        Ok(_) => return None,
        Err(e) => e.to_string(),
    };
    let at = msg.find("unknown field `zz_unknown`, expected ")?;
    let list = &msg[at..];
    let list = &list[..list.find('\n').unwrap_or(list.len())];
    let keys: Vec<String> = list
        .split('`')
        .skip(3)
        .step_by(2)
        .map(str::to_string)
        .collect();
    Some(keys)
}

/// Every dotted key the parser accepts, found by asking it table by table
/// (a sensor's keys under `sensors.yaw_rate`).
fn parser_keys() -> BTreeSet<String> {
    let mut queue = vec![String::new(), "sensors.yaw_rate".to_string()];
    let mut seen = BTreeSet::new();
    let mut keys = BTreeSet::new();
    while let Some(table) = queue.pop() {
        if !seen.insert(table.clone()) {
            continue;
        }
        let Some(found) = accepted(&table) else {
            continue;
        };
        for k in found {
            let path = if table.is_empty() {
                k
            } else {
                format!("{table}.{k}")
            };
            keys.insert(path.clone());
            queue.push(path);
        }
    }
    keys
}

#[test]
fn every_key_the_parser_accepts_is_documented() {
    let doc = doc();
    let keys = parser_keys();
    // Sensors are per output: documented as `sensors.<output>.<key>`.
    let missing: BTreeSet<String> = keys
        .iter()
        .map(|k| k.replace("sensors.yaw_rate", "sensors.<output>"))
        .filter(|k| !doc.contains(&format!("`{k}`")))
        .collect();
    assert!(keys.len() > 50, "only {} keys found", keys.len());
    assert!(
        missing.is_empty(),
        "not in docs/scenario-format.md: {missing:?}"
    );
}

#[test]
fn every_documented_example_parses() {
    let doc = doc();
    let mut n = 0;
    for block in doc.split("```toml\n").skip(1) {
        let text = &block[..block.find("```").unwrap()];
        if let Err(e) = Scenario::parse_str(text, "example.toml") {
            panic!("example {n} does not parse: {e}\n{text}");
        }
        n += 1;
    }
    assert!(n >= 2, "{n} examples");
}

/// The `plausible` column of every table is the range the parser checks
/// (`crates/drive/src/scenario/ranges.rs`), key by key.
#[test]
fn the_plausible_ranges_are_the_ones_checked() {
    use bondsim_drive::scenario::ranges::RANGES;
    let doc = doc();
    let mut checked = 0;
    for r in RANGES {
        let key = r.key.replace("sensors.*.", "sensors.<output>.");
        let row = doc
            .lines()
            .find(|l| l.starts_with(&format!("| `{key}` |")))
            .unwrap_or_else(|| panic!("no row for `{key}`"));
        let cell = row.split(" | ").nth(4).unwrap_or_default();
        let mut want = r.describe(r.lo, r.hi);
        if !r.possible {
            want.push_str(" (warning only)");
        }
        assert_eq!(cell, want, "`{key}`: plausible column");
        checked += 1;
    }
    assert!(checked >= 40, "{checked}");
}

/// Every key the parser accepts has a plausible range
/// (`crates/drive/src/scenario/ranges.rs`), or is named below with why it
/// has none. A key added to the parser without either fails here.
#[test]
fn every_numeric_key_the_parser_accepts_has_a_range() {
    use bondsim_drive::scenario::ranges::{RANGES, range};
    // Tables of rows: a range per column.
    const COLUMNS: &[&str] = &[
        "driver.steer.rows",
        "driver.speed.schedule",
        "driver.path.points",
    ];
    // (key, why it has no range)
    const NONE: &[(&str, &str)] = &[
        ("sim", "a table"),
        ("sim.integrator", "a choice"),
        ("sim.seed", "a seed: any u64"),
        ("initial", "a table"),
        ("driver", "a table"),
        ("driver.steer", "a table"),
        ("driver.steer.kind", "a choice"),
        (
            "driver.steer.file",
            "a file (its rows: driver.steer.rows.*)",
        ),
        ("driver.speed", "a table"),
        ("driver.path", "a table"),
        (
            "driver.path.file",
            "a file (its rows: driver.path.points.*)",
        ),
        ("driver.path.course", "a name"),
        ("driver.path.follower", "a table"),
        ("road", "a table"),
        ("road.kind", "a choice"),
        ("road.seed", "a seed"),
        ("road.iso_class", "a choice"),
        ("control", "a table"),
        ("control.suspension", "a choice"),
        ("control.yaw", "a choice"),
        ("control.skyhook", "a table"),
        ("control.steer", "a table"),
        ("control.brake", "a table"),
        ("control.brake.slip_action", "a choice"),
        ("sensors", "a table of sensors"),
        ("sensors.yaw_rate", "a table"),
        ("sensors.yaw_rate.noise_std", "in the signal's unit"),
        ("sensors.yaw_rate.bias", "in the signal's unit"),
        ("sensors.yaw_rate.quantum", "in the signal's unit"),
        ("vehicle", "the vehicle's keys have their own ranges"),
        ("output", "a table"),
        ("output.columns", "names"),
    ];
    let mut keys = parser_keys();
    keys.insert("sensors".into());
    keys.insert("sensors.yaw_rate".into());
    let mut unranged = Vec::new();
    let mut ranged = 0;
    for k in &keys {
        let columns = COLUMNS.contains(&k.as_str())
            && RANGES.iter().any(|r| r.key.starts_with(&format!("{k}.")));
        if range(k).is_some() || columns {
            ranged += 1;
        } else if !NONE.iter().any(|(n, _)| n == k) {
            unranged.push(k.clone());
        }
    }
    assert!(
        unranged.is_empty(),
        "keys with neither a range nor a reason for none: {unranged:?}"
    );
    // No stale entry.
    for (n, _) in NONE {
        assert!(keys.contains(*n), "`{n}` is not a key");
    }
    assert!(ranged >= 70, "{ranged} ranged keys of {}", keys.len());
    eprintln!("{ranged} of {} keys ranged", keys.len());
}
