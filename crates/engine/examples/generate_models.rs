//! Writes the large model files of the scaling benchmarks to a folder, for
//! whole-process timings of `bondsim model info`:
//!
//! ```text
//! cargo run -p bondsim-engine --release --example generate_models -- /tmp/scaling
//! for f in /tmp/scaling/*.toml; do /usr/bin/time -f "%e s %M KiB $f" bondsim model info "$f" > /dev/null; done
//! ```
//!
//! Files: `ladder_N.toml` (mass-spring-damper ladders of N stages, 5 bonds a
//! stage), `params_25000.toml` (25 000 expression parameters),
//! `nested_N.toml` (fragments nested N deep). See
//! `benches/support/scaling.rs` for what each contains.

#[path = "../benches/support/scaling.rs"]
mod scaling;

use std::path::PathBuf;

fn main() -> std::io::Result<()> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "scaling-models".to_string()),
    );
    std::fs::create_dir_all(&dir)?;
    let mut files: Vec<(String, String)> = Vec::new();
    for n in [100, 1000, 5000, 10_000] {
        files.push((format!("ladder_{n}.toml"), scaling::ladder(n)));
    }
    files.push((
        "params_25000.toml".to_string(),
        scaling::expression_parameters(25_000),
    ));
    for n in [100, 400, 1000] {
        files.push((format!("nested_{n}.toml"), scaling::nested_fragments(n)));
    }
    for (name, text) in files {
        let path = dir.join(&name);
        std::fs::write(&path, text)?;
        println!("{}", path.display());
    }
    Ok(())
}
