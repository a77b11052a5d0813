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

#[test]
fn every_key_the_parser_accepts_is_documented() {
    let doc = doc();
    let mut missing = BTreeSet::new();
    let mut queue = vec![String::new(), "sensors.yaw_rate".to_string()];
    let mut seen = BTreeSet::new();
    let mut count = 0;
    while let Some(table) = queue.pop() {
        if !seen.insert(table.clone()) {
            continue;
        }
        let Some(keys) = accepted(&table) else {
            continue;
        };
        for k in keys {
            let path = if table.is_empty() {
                k.clone()
            } else {
                format!("{table}.{k}")
            };
            // Sensors are per output: documented as `sensors.<output>.<key>`.
            let documented = path.replace("sensors.yaw_rate", "sensors.<output>");
            count += 1;
            if !doc.contains(&format!("`{documented}`")) {
                missing.insert(documented);
            }
            queue.push(path);
        }
    }
    assert!(count > 50, "only {count} keys found");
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
