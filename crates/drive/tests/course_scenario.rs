//! A scenario file drives a standard course: `[driver.path] course =
//! "iso3888-1"` lays out the cones for the car and steers along the
//! driver's line; the shipped `scenarios/iso3888_1.toml` goes through
//! without striking a cone, within a stated distance of the line. Bad
//! course keys are errors naming the key.

use std::path::Path;

use bondsim_drive::course::Passage;
use bondsim_drive::scenario::Scenario;
use bondsim_drive::vehicle_plant::{VehiclePlant, simulation_from_scenario};
use bondsim_vehicle::Vehicle;
use bondsim_vehicle::params::VehicleParams;

/// Largest distance of the cg from the driver's line in the course at 60
/// km/h \[m\]: the path follower's error on the ISO 3888-1 lane changes
/// (0.21 m measured at 60 km/h by `bondsim test iso3888-1`'s probes,
/// docs/safety-tests.md), with a margin; the ideal line keeps 0.1 m from
/// the cones, so the body may graze the lane sides by the rest.
const MAX_PATH_ERROR: f64 = 0.3;

fn table_1() -> VehiclePlant {
    VehiclePlant::new(Vehicle::new(VehicleParams::default()).unwrap())
}

#[test]
fn the_shipped_iso3888_1_scenario_passes_the_cones_on_the_line() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/iso3888_1.toml");
    let sc = Scenario::from_file(&file).unwrap();
    let course = sc.course(&table_1().geometry()).unwrap().unwrap();
    assert_eq!(course.layout.cones.len(), 44);
    assert!((course.layout.vehicle_width - 1.79).abs() < 1e-12);
    assert_eq!(course.line.lead_in, 60.0);
    let tr = simulation_from_scenario(&sc).unwrap().run(|_| {}).unwrap();
    let col = |n: &str| tr.column(n).unwrap();
    let (x, y, psi, u) = (col("x"), col("y"), col("psi"), col("u"));
    let p = Passage::judge(
        &course.layout,
        &course.line,
        &course.footprint,
        &x,
        &y,
        &psi,
    );
    eprintln!(
        "ISO 3888-1 at 60 km/h: entry {:?} exit {:?}, cones struck {:?}, max path error {:.3} m, final speed {:.2} m/s",
        p.entry,
        p.exit,
        p.cones_struck,
        p.max_path_error,
        u[u.len() - 1]
    );
    assert!(p.entry.is_some() && p.exit.is_some(), "{p:?}");
    assert!(p.cones_struck.is_empty(), "{:?}", p.cones_struck);
    assert!(p.max_path_error < MAX_PATH_ERROR, "{}", p.max_path_error);
    // After the course the car is on the line of lane 5 (0.18 m left of
    // lane 1's: lane 5 shares lane 1's right side and is wider), speed held.
    let n = x.len() - 1;
    let q = course.line.path.project(x[n], y[n], None);
    assert!(
        (y[n] - course.layout.lanes[2].centre).abs() < 0.1,
        "{}",
        y[n]
    );
    assert!(q.lateral.abs() < 0.05, "{q:?}");
    assert!((u[n] - 16.67).abs() < 0.3, "{}", u[n]);
    // The same course laid out for a 1.2 m wide vehicle: lanes too narrow
    // for this 1.79 m car, an error naming the key.
    let narrow = Scenario::parse_str(
        &std::fs::read_to_string(&file)
            .unwrap()
            .replace("# vehicle_width = 1.79", "vehicle_width = 1.2"),
        "narrow.toml",
    )
    .unwrap();
    let e = match simulation_from_scenario(&narrow) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("a car wider than the lanes was given a path"),
    };
    assert!(
        e.contains("driver.path.course") && e.contains("cannot pass the cones"),
        "{e}"
    );
}

#[test]
fn course_keys_are_checked() {
    let base = "[sim]\nduration = 1\n[initial]\nspeed = 10\n[driver.path]\n";
    let err = |extra: &str| {
        Scenario::parse_str(&format!("{base}{extra}"), "c.toml")
            .unwrap_err()
            .to_string()
    };
    let e = err("course = \"iso3888-3\"\n");
    assert!(
        e.contains("c.toml:6")
            && e.contains("`driver.path.course`")
            && e.contains("`iso3888-1`, `iso3888-2`"),
        "{e}"
    );
    let e = err("course = \"iso388-1\"\n");
    assert!(e.contains("did you mean `iso3888-1`?"), "{e}");
    let e = err("course = \"iso3888-1\"\npoints = [[0, 0], [1, 0]]\n");
    assert!(
        e.contains("`driver.path`") && e.contains("points and course"),
        "{e}"
    );
    let e = err("points = [[0, 0], [1, 0]]\nentry = 10\n");
    assert!(e.contains("`driver.path.entry`"), "{e}");
    for bad in [
        "vehicle_width = -1",
        "vehicle_width = nan",
        "entry = -5",
        "entry = inf",
    ] {
        let e = err(&format!("course = \"iso3888-2\"\n{bad}\n"));
        let key = bad.split(' ').next().unwrap();
        assert!(e.contains(&format!("`driver.path.{key}`")), "{bad}: {e}");
    }
    // Accepted: other spellings of the names, a short run-up.
    for ok in [
        "course = \"ISO3888-2\"",
        "course = \"iso-3888-1\"\nentry = 0",
    ] {
        Scenario::parse_str(&format!("{base}{ok}\n"), "c.toml").unwrap();
    }
    // A run-up under 10 m is a warning, not an error.
    let sc = Scenario::parse_str(
        &format!("{base}course = \"iso3888-1\"\nentry = 5\n"),
        "c.toml",
    )
    .unwrap();
    assert!(
        sc.warnings()
            .iter()
            .any(|w| w.to_string().contains("driver.path.entry")),
        "{:?}",
        sc.warnings()
    );
}
