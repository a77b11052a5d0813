//! `bondsim fmu export`: what it writes, and its errors (fmpy's checks of
//! the FMUs are in interop.rs).

mod common;
use common::{bondsim, root};

use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    let dir = root().join("target/fmu-export-tests");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn exports_a_model_file_with_the_library_built_alongside() {
    let out = tmp("rlc.fmu");
    let rlc = root().join("examples/rlc.toml");
    let o = bondsim(&[
        "fmu",
        "export",
        rlc.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(
        said.contains("2 states, 0 inputs, 2 outputs, 4 parameters"),
        "{said}"
    );
    // A zip archive (local file header magic) holding the description and the binary.
    let bytes = std::fs::read(&out).unwrap();
    assert_eq!(&bytes[..4], b"PK\x03\x04");
    let text = String::from_utf8_lossy(&bytes);
    assert!(text.contains("modelDescription.xml"));
    assert!(text.contains("binaries/linux64/rlc.so"));
}

#[test]
fn errors_name_the_file_and_exit_non_zero() {
    let out = tmp("bad.fmu");
    let bad = root().join("crates/engine/tests/bad/derivative_causality.toml");
    let o = bondsim(&[
        "fmu",
        "export",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("derivative_causality.toml:") && err.contains("derivative causality"),
        "{err}"
    );

    let missing = root().join("no/such/model.toml");
    let o = bondsim(&[
        "fmu",
        "export",
        missing.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no/such/model.toml"));

    let o = bondsim(&[
        "fmu",
        "export",
        "--out",
        out.to_str().unwrap(),
        "--library",
        "/no/lib.so",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/no/lib.so"));

    let o = bondsim(&["fmu", "export", "--out", out.to_str().unwrap(), "--step=-1"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--step -1"));

    let o = bondsim(&["fmu", "export", "--out", "/no/such/dir/x.fmu"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/no/such/dir/x.fmu"));

    let params = tmp("bad_params.toml");
    std::fs::write(&params, "[body]\nmass = -1.0\n").unwrap();
    let o = bondsim(&[
        "fmu",
        "export",
        "--vehicle",
        params.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad_params.toml:2") && err.contains("body.mass"),
        "{err}"
    );
}
