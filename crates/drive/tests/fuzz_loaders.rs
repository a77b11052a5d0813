//! Fuzzing that stays: mutated model, scenario and vehicle files through
//! their loaders, in bounded time in CI.
//!
//! Each case takes a valid seed file (the shipped examples, scenarios and
//! `vehicle/default.toml`) and applies 1-4 seeded mutations: a byte flipped,
//! a line deleted or duplicated, a value replaced by an extreme (`nan`,
//! `inf`, `-1e308`, `5e-324`, `0`, a 10 000-character string, a deep
//! array), a key renamed, a table header doubled. The property: the loader
//! never panics, and whatever it says is bounded (< 8 kB) and names the
//! file. A scenario that loads is also built against the test car, and its
//! `[vehicle]` overrides are applied.
//!
//! Default: 10 000 cases (4 000 scenario, 3 000 vehicle, 3 000 model), a
//! few seconds in a debug build. `BONDSIM_FUZZ_CASES=N` runs N per loader
//! (the longer run is recorded in docs/scenario-format.md, "Fuzzing").

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

use bondsim_drive::scenario::Scenario;
use bondsim_drive::test_plant::TestCar;
use bondsim_drive::vehicle_plant::vehicle_params;
use bondsim_vehicle::params::VehicleParams;

/// SplitMix64: a seeded, portable generator (no dependency needed).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const EXTREMES: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "-1e308",
    "1e308",
    "5e-324",
    "0",
    "-0.0",
    "1e15",
    "-1",
    "\"\"",
    "\"x\"",
    "[]",
    "{}",
    "[[[[[[[[1]]]]]]]]",
    "true",
    "18446744073709551615",
];

fn mutate(seed: &str, rng: &mut Rng) -> String {
    let mut lines: Vec<String> = seed.lines().map(str::to_string).collect();
    for _ in 0..1 + rng.below(4) {
        if lines.is_empty() {
            lines.push("[x]".into());
        }
        let i = rng.below(lines.len());
        match rng.below(8) {
            0 => {
                lines.remove(i);
            }
            1 => {
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            2 | 3 => {
                // Replace a value.
                if let Some(eq) = lines[i].find('=') {
                    let v = if rng.below(10) == 0 {
                        format!("\"{}\"", "y".repeat(10_000))
                    } else {
                        EXTREMES[rng.below(EXTREMES.len())].to_string()
                    };
                    lines[i] = format!("{}= {v}", &lines[i][..eq]);
                }
            }
            4 => {
                // Rename a key.
                if let Some(eq) = lines[i].find('=') {
                    lines[i] = format!("{}_typo {}", lines[i][..eq].trim_end(), &lines[i][eq..]);
                }
            }
            5 => {
                // Flip a byte (keeping UTF-8).
                let mut b = lines[i].clone().into_bytes();
                if !b.is_empty() {
                    let j = rng.below(b.len());
                    let pool = b" =[]\".#x0-9e\n";
                    b[j] = pool[rng.below(pool.len())];
                }
                lines[i] = String::from_utf8_lossy(&b).into_owned();
            }
            6 => {
                let j = rng.below(lines.len());
                lines.swap(i, j);
            }
            _ => {
                let header = lines.iter().find(|l| l.starts_with('[')).cloned();
                if let Some(h) = header {
                    lines.insert(i, h);
                }
            }
        }
    }
    lines.join("\n")
}

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn seeds(files: &[&str]) -> Vec<String> {
    files
        .iter()
        .map(|f| std::fs::read_to_string(root().join(f)).unwrap())
        .collect()
}

fn cases(default: usize) -> usize {
    std::env::var("BONDSIM_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Runs `load` on `n` mutants of `seeds`; returns (loaded, rejected).
fn fuzz(
    name: &str,
    seeds: &[String],
    n: usize,
    salt: u64,
    load: impl Fn(&str) -> Result<(), String>,
) -> (usize, usize) {
    let (mut ok, mut err) = (0, 0);
    for k in 0..n {
        let mut rng = Rng(salt ^ (k as u64).wrapping_mul(0x2545_F491_4F6C_DD1D));
        let text = mutate(&seeds[k % seeds.len()], &mut rng);
        match catch_unwind(AssertUnwindSafe(|| load(&text))) {
            Ok(Ok(())) => ok += 1,
            Ok(Err(msg)) => {
                assert!(
                    msg.len() < 8192,
                    "{name} case {k}: {} bytes of message",
                    msg.len()
                );
                assert!(
                    msg.contains("fuzz.toml"),
                    "{name} case {k}: no file in `{msg}`\n{text}"
                );
                err += 1;
            }
            Err(_) => panic!("{name} case {k} panicked on:\n{text}"),
        }
    }
    eprintln!("{name}: {n} cases, {ok} loaded, {err} rejected, 0 panics");
    (ok, err)
}

/// A scenario seed with `[vehicle]` overrides in several sections.
const VEHICLE_OVERRIDES: &str = r#"[sim]
duration = 1.0
step = 0.001

[initial]
speed = 15.0

[driver.steer]
kind = "step"
amplitude_deg = 30.0
start = 0.2

[vehicle.body]
mass = 1500.0
cg_height = 0.55

[vehicle.wheel]
radius = 0.31
tyre_stiffness = 2.2e5

[vehicle.tyre]
model = "pacejka"
road_friction = 0.9

[vehicle.tyre.pacejka]
lat_shape = 1.3

[vehicle.brake]
pad_friction = 0.4
"#;

#[test]
fn scenario_files() {
    let mut seeds = seeds(&[
        "scenarios/uncontrolled.toml",
        "scenarios/steer_control.toml",
        "scenarios/brake_control.toml",
    ]);
    // The shipped scenarios have no `[vehicle]` overrides: one that does,
    // so the overlay and its messages are fuzzed too.
    seeds.push(VEHICLE_OVERRIDES.to_string());
    let geometry = TestCar::default().geometry();
    let (ok, err) = fuzz("scenario", &seeds, cases(4000), 1, |text| {
        let sc = Scenario::parse_str(text, "fuzz.toml").map_err(|e| e.to_string())?;
        sc.build(&geometry).map_err(|e| e.to_string())?;
        vehicle_params(&sc).map(|_| ()).map_err(|e| e.to_string())
    });
    assert!(ok > 0 && err > 0, "the mutations both keep and break files");
}

#[test]
fn vehicle_files() {
    let seeds = seeds(&["vehicle/default.toml"]);
    let (ok, err) = fuzz("vehicle", &seeds, cases(3000), 2, |text| {
        VehicleParams::from_toml_str(text, "fuzz.toml")
            .map(|_| ())
            .map_err(|e| e.to_string())
    });
    assert!(ok > 0 && err > 0);
}

#[test]
fn model_files() {
    let seeds = seeds(&[
        "examples/rlc.toml",
        "examples/dc_motor.toml",
        "examples/quarter_car.toml",
    ]);
    let (ok, err) = fuzz("model", &seeds, cases(3000), 3, |text| {
        bondsim_engine::Model::from_toml_str(text, "fuzz.toml")
            .map(|_| ())
            .map_err(|e| e.to_string())
    });
    assert!(ok > 0 && err > 0);
}
