//! Writing a `.fmu`: a zip archive with `modelDescription.xml`,
//! `binaries/linux64/<id>.so` (this crate's cdylib) and `resources/`.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::description::{Header, Interfaces, model_description};
use crate::error::FmuError;
use crate::resources;
use crate::source::{ModelSource, SourceKind};
use crate::variables::VariableTable;

/// The shared library's file name as cargo builds it.
pub const LIBRARY_FILE: &str = "libbondsim_fmu.so";

/// The environment variable that names the shared library explicitly.
pub const LIBRARY_ENV: &str = "BONDSIM_FMU_LIBRARY";

/// What to export.
#[derive(Debug, Clone)]
pub struct ExportOptions {
    /// Interfaces to offer.
    pub interfaces: Interfaces,
    /// `modelIdentifier` and the library's base name; a C identifier.
    pub identifier: String,
    /// Default experiment stop time \[s\].
    pub stop_time: f64,
    /// Default experiment communication step \[s\].
    pub step: f64,
}

/// A model identifier from an output file name: letters, digits and `_`,
/// not starting with a digit.
pub fn identifier_from(path: &Path) -> String {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut id: String = stem
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if id.is_empty() || id.starts_with(|c: char| c.is_ascii_digit()) {
        id.insert_str(0, "fmu_");
    }
    id
}

/// The model description for `source`, as the FMU will carry it.
pub fn describe(source: &ModelSource, options: &ExportOptions) -> Result<String, FmuError> {
    let params = source.parameters()?;
    let values: Vec<f64> = params.iter().map(|p| p.value).collect();
    let compiled = source.compile(&values)?;
    let table = VariableTable::new(source.kind, &compiled, &params);
    let guid = resources::guid(source);
    let description = if source.description.is_empty() {
        format!("bondsim model {}", source.name)
    } else {
        source.description.clone()
    };
    Ok(model_description(
        &Header {
            model_name: &source.name,
            description: &description,
            identifier: &options.identifier,
            guid: &guid,
            stop_time: options.stop_time,
            step: options.step,
        },
        &table,
        options.interfaces,
    ))
}

/// Finds this crate's shared library: `$BONDSIM_FMU_LIBRARY`, else next to
/// the running executable or in its `deps/` folder (where cargo puts the
/// cdylib of a dependency: `target/<profile>/deps/libbondsim_fmu.so` beside
/// `target/<profile>/bondsim`); the newest of these when several exist.
pub fn find_library() -> Result<PathBuf, FmuError> {
    if let Some(p) = std::env::var_os(LIBRARY_ENV) {
        let p = PathBuf::from(p);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(FmuError::Io {
                path: p.display().to_string(),
                source: std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    format!("{LIBRARY_ENV} names no file"),
                ),
            })
        };
    }
    let exe = std::env::current_exe().map_err(|source| FmuError::Io {
        path: "<current executable>".into(),
        source,
    })?;
    let dir = exe.parent().unwrap_or(Path::new("."));
    // `cargo build -p bondsim-fmu` puts a copy in target/<profile>/, a
    // build of the CLI one in target/<profile>/deps/: take the newest.
    let candidates = [
        dir.join(LIBRARY_FILE),
        dir.join("deps").join(LIBRARY_FILE),
        // A test or example binary lives in target/<profile>/deps itself.
        dir.join("..").join(LIBRARY_FILE),
    ];
    let newest = candidates
        .iter()
        .filter_map(|c| Some((std::fs::metadata(c).ok()?.modified().ok()?, c)))
        .max_by_key(|(t, _)| *t);
    if let Some((_, c)) = newest {
        return Ok(c.clone());
    }
    let tried: Vec<String> = candidates.iter().map(|c| c.display().to_string()).collect();
    Err(FmuError::Io {
        path: LIBRARY_FILE.into(),
        source: std::io::Error::new(
            std::io::ErrorKind::NotFound,
            format!(
                "the FMU shared library was not found (tried {}); build it with `cargo build --release -p bondsim-fmu` and set {LIBRARY_ENV} to its path",
                tried.join(", ")
            ),
        ),
    })
}

/// Writes the FMU for `source` to `out`, with the shared library `library`.
pub fn export(
    source: &ModelSource,
    options: &ExportOptions,
    library: &Path,
    out: &Path,
) -> Result<(), FmuError> {
    if !(options.interfaces.model_exchange || options.interfaces.co_simulation) {
        return Err(FmuError::Archive {
            path: out.display().to_string(),
            message: "no interface chosen (model exchange, co-simulation or both)".into(),
        });
    }
    let xml = describe(source, options)?;
    let lib = read_library(library)?;
    let arch = |e: &dyn std::fmt::Display| FmuError::Archive {
        path: out.display().to_string(),
        message: e.to_string(),
    };
    let file = std::fs::File::create(out).map_err(|source| FmuError::Io {
        path: out.display().to_string(),
        source,
    })?;
    let mut zip = zip::ZipWriter::new(std::io::BufWriter::new(file));
    let text = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644);
    let binary = text.unix_permissions(0o755);
    let kind = match source.kind {
        SourceKind::ModelFile => "model file",
        SourceKind::Vehicle => "vehicle",
    };
    let manifest = resources::manifest(source.kind);
    let entries: [(String, &[u8], _); 4] = [
        ("modelDescription.xml".into(), xml.as_bytes(), text),
        (
            format!("binaries/linux64/{}.so", options.identifier),
            &lib,
            binary,
        ),
        (
            format!("resources/{}", resources::MANIFEST),
            manifest.as_bytes(),
            text,
        ),
        (
            format!("resources/{}", resources::MODEL),
            source.text.as_bytes(),
            text,
        ),
    ];
    for (name, bytes, opts) in entries {
        zip.start_file(name, opts).map_err(|e| arch(&e))?;
        zip.write_all(bytes).map_err(|e| arch(&e))?;
    }
    let readme = format!(
        "bondsim {} FMU of the {kind} `{}` (FMI 2.0).\nBinaries: linux64 only; other platforms are not built yet.\nSee docs/interop.md in the bondsim repository for the variables and their conventions.\n",
        env!("CARGO_PKG_VERSION"),
        source.name
    );
    zip.start_file("documentation/index.txt", text)
        .map_err(|e| arch(&e))?;
    zip.write_all(readme.as_bytes()).map_err(|e| arch(&e))?;
    zip.finish().map_err(|e| arch(&e))?;
    Ok(())
}

/// The shared library's bytes: a regular file (not `/dev/zero`, not a
/// folder) of at most 1 GiB.
fn read_library(library: &Path) -> Result<Vec<u8>, FmuError> {
    use std::io::Read;
    const MAX: u64 = 1 << 30;
    let io = |source: std::io::Error| FmuError::Io {
        path: library.display().to_string(),
        source,
    };
    let meta = std::fs::metadata(library).map_err(io)?;
    if !meta.is_file() {
        let what = if meta.is_dir() {
            "a directory"
        } else {
            "a device, FIFO or socket"
        };
        return Err(io(std::io::Error::other(format!(
            "not a regular file ({what}); expected the bondsim FMU shared library"
        ))));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(library)
        .and_then(|f| f.take(MAX + 1).read_to_end(&mut bytes))
        .map_err(io)?;
    if bytes.len() as u64 > MAX {
        return Err(io(std::io::Error::other(format!(
            "more than {MAX} bytes; expected the bondsim FMU shared library"
        ))));
    }
    Ok(bytes)
}
