//! The FMU's `resources/` folder: which model it is, as TOML text, and the
//! GUID that ties it to its `modelDescription.xml`.
//!
//! ```text
//! resources/bondsim.toml     kind = "model" | "vehicle", file = "model.toml"
//! resources/model.toml       the model file, or the complete vehicle parameter set
//! ```

use std::path::{Path, PathBuf};

use crate::error::FmuError;
use crate::source::{ModelSource, SourceKind};

/// Name of the manifest in `resources/`.
pub const MANIFEST: &str = "bondsim.toml";
/// Name of the model text in `resources/`.
pub const MODEL: &str = "model.toml";

/// The manifest text for a source.
pub fn manifest(kind: SourceKind) -> String {
    format!(
        "# Written by bondsim {}: what this FMU simulates.\nkind = \"{}\"\nfile = \"{MODEL}\"\n",
        env!("CARGO_PKG_VERSION"),
        kind.tag()
    )
}

/// The GUID of an FMU of `source`: a hash of the bondsim version, the kind
/// and the text, so an FMU whose resources were edited is refused.
pub fn guid(source: &ModelSource) -> String {
    fn fnv(seed: u64, parts: &[&[u8]]) -> u64 {
        let mut h = seed;
        for p in parts {
            for b in p.iter().chain([0xffu8].iter()) {
                h ^= u64::from(*b);
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        }
        h
    }
    let parts: [&[u8]; 3] = [
        env!("CARGO_PKG_VERSION").as_bytes(),
        source.kind.tag().as_bytes(),
        source.text.as_bytes(),
    ];
    let a = fnv(0xcbf2_9ce4_8422_2325, &parts);
    let b = fnv(0x6c62_272e_07bb_0142, &parts);
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

/// The folder named by an `fmuResourceLocation` URI (`file:///a/b`,
/// `file://localhost/a/b`, `file:/a/b`, with percent escapes) or plain path.
pub fn location_to_path(location: &str) -> Result<PathBuf, FmuError> {
    let bad = |message: &str| FmuError::Resources {
        location: location.to_string(),
        message: message.to_string(),
    };
    let rest = if let Some(r) = location.strip_prefix("file://") {
        let r = r.strip_prefix("localhost").unwrap_or(r);
        if !r.starts_with('/') {
            return Err(bad("only local file:// locations are supported"));
        }
        r
    } else if let Some(r) = location.strip_prefix("file:") {
        r
    } else if location.starts_with('/') {
        location
    } else {
        return Err(bad("expected a file:// URI"));
    };
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok();
            if let Some(v) = hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    let s = String::from_utf8(out).map_err(|_| bad("the path is not UTF-8"))?;
    Ok(PathBuf::from(s))
}

/// Largest resource file the FMU reads \[bytes\]: 64 MiB, the project's
/// cap for model and parameter files.
pub const RESOURCE_MAX_BYTES: u64 = bondsim_engine::source::DEFAULT_MAX_BYTES;

/// Reads one of the FMU's own resource files through the project's guarded
/// reader: a regular UTF-8 file of at most [`RESOURCE_MAX_BYTES`]. Before,
/// a FIFO or `/dev/zero` put in the unpacked resources hung the importer
/// or took its memory inside `fmi2Instantiate`.
fn read(path: &Path, location: &str) -> Result<String, FmuError> {
    bondsim_engine::source::read_text(path, RESOURCE_MAX_BYTES).map_err(|e| FmuError::Resources {
        location: location.to_string(),
        message: format!("cannot read {}: {}", path.display(), e.reason()),
    })
}

/// Loads the source from an unpacked FMU's resources; returns it with its
/// GUID.
pub fn load(location: &str) -> Result<(ModelSource, String), FmuError> {
    let dir = location_to_path(location)?;
    let manifest = read(&dir.join(MANIFEST), location)?;
    let bad = |message: String| FmuError::Resources {
        location: location.to_string(),
        message,
    };
    let table: toml::Table = manifest
        .parse()
        .map_err(|e| bad(format!("{MANIFEST}: {e}")))?;
    let kind = table
        .get("kind")
        .and_then(|k| k.as_str())
        .and_then(SourceKind::from_tag)
        .ok_or_else(|| {
            bad(format!(
                "{MANIFEST}: `kind` must be \"model\" or \"vehicle\""
            ))
        })?;
    let file = table
        .get("file")
        .and_then(|k| k.as_str())
        .ok_or_else(|| bad(format!("{MANIFEST}: `file` must name the model text")))?;
    let path = dir.join(file);
    let text = read(&path, location)?;
    let source = ModelSource::from_resources(kind, text, &format!("resources/{file}"))?;
    let g = guid(&source);
    Ok((source, g))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The FMU's resource files are read through the guarded reader: a
    /// manifest or model text that is `/dev/zero`, a FIFO or a huge file is
    /// an error naming it (before: read until memory ran out, or blocked).
    #[cfg(unix)]
    #[test]
    fn special_and_huge_resource_files_are_refused() {
        let dir = std::env::temp_dir().join(format!("bondsim-fmu-res-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let location = format!("file://{}", dir.display());
        let manifest = dir.join(MANIFEST);
        let fifo = |p: &Path| {
            std::process::Command::new("mkfifo")
                .arg(p)
                .status()
                .is_ok_and(|s| s.success())
        };
        // The manifest itself.
        std::os::unix::fs::symlink("/dev/zero", &manifest).unwrap();
        let e = load(&location).unwrap_err().to_string();
        assert!(
            e.contains(MANIFEST) && e.contains("not a regular file"),
            "{e}"
        );
        std::fs::remove_file(&manifest).unwrap();
        std::fs::File::create(&manifest)
            .unwrap()
            .set_len(RESOURCE_MAX_BYTES + 1)
            .unwrap();
        let e = load(&location).unwrap_err().to_string();
        assert!(e.contains("more than the limit"), "{e}");
        std::fs::remove_file(&manifest).unwrap();
        if fifo(&manifest) {
            let e = load(&location).unwrap_err().to_string();
            assert!(e.contains("not a regular file"), "{e}");
            std::fs::remove_file(&manifest).unwrap();
        }
        // The model text it names.
        for target in ["/dev/zero", "model.toml"] {
            std::fs::write(
                &manifest,
                format!("kind = \"model\"\nfile = \"{target}\"\n"),
            )
            .unwrap();
            if target == "model.toml" && !fifo(&dir.join(target)) {
                continue;
            }
            let e = load(&location).unwrap_err().to_string();
            assert!(e.contains("not a regular file"), "{target}: {e}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn resource_uris_become_paths() {
        for (uri, path) in [
            ("file:///tmp/a%20b/resources", "/tmp/a b/resources"),
            ("file:///tmp/x/resources/", "/tmp/x/resources/"),
            ("file://localhost/tmp/x", "/tmp/x"),
            ("file:/tmp/x", "/tmp/x"),
            ("/tmp/x", "/tmp/x"),
            ("file:///tmp/100%", "/tmp/100%"),
        ] {
            assert_eq!(location_to_path(uri).unwrap(), PathBuf::from(path), "{uri}");
        }
        assert!(location_to_path("http://host/x").is_err());
        assert!(location_to_path("file://host/x").is_err());
    }
}
