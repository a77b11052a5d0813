//! `bondsim model graph --depth 1` on the built-in vehicle: one box per
//! top-level fragment instance, and exactly the bonds between instances.

use std::collections::HashMap;
use std::process::Command;

fn graph(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_bondsim"))
        .args(["model", "graph"])
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

#[test]
fn depth_one_draws_the_vehicle_as_its_instances() {
    let full = graph(&[]);
    // Element names of the full drawing, by node id.
    let mut names: HashMap<String, String> = HashMap::new();
    for line in full.lines().map(str::trim) {
        if let Some((id, rest)) = line.split_once(" [label=\"")
            && id.starts_with('n')
            && !id.contains(' ')
        {
            let label = rest.split('"').next().unwrap();
            let name = label.split_once(':').unwrap().1;
            names.insert(id.to_string(), name.to_string());
        }
    }
    let top = |id: &str| -> Option<String> {
        let n = &names[id];
        n.split_once('.').map(|(a, _)| a.to_string())
    };
    // Bonds whose two ends lie in different top-level instances (or at the
    // top level itself), counted from the full drawing.
    let mut crossing = 0;
    let mut bonds = 0;
    for line in full.lines().filter(|l| l.contains("dir=both")) {
        bonds += 1;
        let (a, rest) = line.trim().split_once(" -> ").unwrap();
        let b = rest.split(' ').next().unwrap();
        let (ta, tb) = (top(a), top(b));
        if ta.is_none() || ta != tb {
            crossing += 1;
        }
    }
    assert!(bonds > 200, "the vehicle has 224 bonds, found {bonds}");
    let folded = graph(&["--depth", "1"]);
    assert_eq!(folded.matches("dir=both").count(), crossing);
    assert!(crossing > 0 && crossing < bonds / 4, "{crossing}");
    // One box per top-level instance (body, steering, the trajectory and
    // attitude integrators, and per corner a suspension corner, a wheel and
    // a brake), counted from the full drawing's element names.
    let mut instances: Vec<String> = names
        .values()
        .filter_map(|n| n.split_once('.').map(|(a, _)| a.to_string()))
        .collect();
    instances.sort();
    instances.dedup();
    let boxes = folded.matches("shape=plaintext, label=<").count();
    assert!(
        boxes >= instances.len() && boxes >= 14,
        "{boxes} {instances:?}"
    );
    for name in ["body", "steering", "corner_fl", "wheel_rr", "brake_rl"] {
        assert!(folded.contains(&format!("<b>{name}</b>")), "{name}");
    }
    // The full drawing keeps every element, with the instances as clusters.
    assert!(full.matches("subgraph cluster_").count() >= 15);
    assert!(folded.len() * 3 < full.len());
    // A depth of 0 is refused by the command line.
    let o = Command::new(env!("CARGO_BIN_EXE_bondsim"))
        .args(["model", "graph", "--depth", "0"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}
