//! The TOML model format: a bond graph as text.
//!
//! The format is described in `docs/model-format.md`. In short:
//!
//! ```toml
//! name = "series RLC"
//! bonds = [["V", "loop"], ["loop", "R"], ["loop", "L"], ["loop", "C"]]
//! outputs = ["i"]
//!
//! [parameters]
//! capacitance = 0.02
//!
//! [elements]
//! V    = { kind = "Se", value = 12.0 }
//! loop = { kind = "1" }
//! R    = { kind = "R", r = 1.0 }
//! L    = { kind = "I", m = 0.5, unit = "Wb" }
//! C    = { kind = "C", compliance = "capacitance", unit = "C" }
//! i    = { kind = "Df", bond = "L", unit = "A" }
//! ```
//!
//! Loading parses and checks the file and builds the [`BondGraph`];
//! compiling also assigns causality and derives the equations. Every error
//! is a [`FormatError`] that names the file, the item and the line.
//!
//! ```
//! use bondsim_engine::Model;
//! let text = r#"
//! bonds = [["V", "loop"], ["loop", "R"], ["loop", "L"], ["loop", "C"]]
//! [elements]
//! V    = { kind = "Se", value = 12.0 }
//! loop = { kind = "1" }
//! R    = { kind = "R", r = 1.0 }
//! L    = { kind = "I", m = 0.5, unit = "Wb" }
//! C    = { kind = "C", compliance = 0.02, unit = "C" }
//! "#;
//! let model = Model::from_toml_str(text, "rlc.toml").unwrap();
//! assert_eq!(model.state_names(), ["L.p", "C.q"]);
//! ```

mod bond;
mod build;
mod element;
mod error;
mod params;
mod scan;
mod spec;
mod walk;

use rustc_hash::FxHashMap as HashMap;
use std::path::Path;
use std::rc::Rc;
use std::sync::{Arc, OnceLock};

pub use error::{FormatError, FormatErrorKind};
pub use params::MAX_EXPRESSION_DEPTH;

use crate::error::ModelError;
use crate::graph::BondGraph;
use crate::model::Model;
use crate::source::{LineIndex, SourceFile, short};
use build::{Builder, Loc, Locations};
use error::Reporter;
use params::Env;
use spec::FileSpec;

/// A loaded model file: the graph, the file's name and description, and
/// where every element, bond and signal was defined (so that compile errors
/// can name the line).
///
/// ```
/// use bondsim_engine::format::ModelFile;
/// let file = ModelFile::parse(
///     "name = \"one mass\"\nbonds = [[\"F\", \"m\"]]\n[elements]\nF = { kind = \"Se\", value = 1 }\nm = { kind = \"I\", m = 2 }\n",
///     "mass.toml",
/// ).unwrap();
/// assert_eq!(file.name.as_deref(), Some("one mass"));
/// assert_eq!(file.element_line("m"), Some(5));
/// let model = file.compile().unwrap();
/// assert_eq!(model.state_names(), ["m.p"]);
/// ```
#[derive(Clone, Debug)]
pub struct ModelFile {
    /// The file's `name`, if given.
    pub name: Option<String>,
    /// The file's `description`, if given.
    pub description: Option<String>,
    /// The graph.
    pub graph: BondGraph,
    /// The origin (file path or label) used in error messages.
    pub origin: String,
    /// The text, for locating errors found later (by `compile`).
    text: Arc<str>,
    /// Its line index, built on the first lookup.
    lines: OnceLock<LineIndex>,
    locs: Locations,
}

impl ModelFile {
    /// Parses and checks a model from TOML text; `origin` names it in
    /// errors (a path, or a label such as `<stdin>`).
    pub fn parse(text: &str, origin: &str) -> Result<ModelFile, FormatError> {
        let lines = OnceLock::new();
        let rep = Reporter {
            file: origin,
            text,
            lines: &lines,
        };
        // The fast paths read files that load (the scanner the plain
        // layout, the tree walk any shape); whatever they do not take goes
        // through serde, whose messages are the ones reported.
        let spec: FileSpec = match scan::file_spec(text).or_else(|| walk::file_spec(text)) {
            Some(spec) => spec,
            None => toml::from_str(text).map_err(|e| {
                // serde reports the alphabetically first unknown key, and
                // TOML errors carry only a span: name the first unknown
                // top-level key in file order, with its own line, first.
                unknown_top_level_key(rep).unwrap_or_else(|| rep.toml(&e))
            })?,
        };
        let depth = nesting_depth(&spec);
        if depth > MAX_FRAGMENT_DEPTH {
            return Err(FormatError::new(
                origin,
                None,
                None,
                "fragment",
                FormatErrorKind::NestedTooDeep {
                    depth,
                    limit: MAX_FRAGMENT_DEPTH,
                },
            ));
        }
        let build = || -> Result<(BondGraph, Locations), FormatError> {
            let top = spec.top();
            let global = Rc::new(Env::scope(
                rep,
                "",
                top.parameters,
                &HashMap::default(),
                None,
            )?);
            let mut b = Builder {
                rep,
                file: &spec,
                global: global.clone(),
                stack: Vec::new(),
                scope_ids: HashMap::default(),
            };
            let mut graph = BondGraph::new();
            let mut locs = Locations::default();
            b.build(&mut graph, &mut locs, &top, &global, "")?;
            Ok((graph, locs))
        };
        // Building recurses once per level of fragment nesting; deep files
        // are built on a thread with a stack sized for their depth.
        let (graph, locs) = if depth <= 16 {
            build()?
        } else {
            std::thread::scope(|s| {
                std::thread::Builder::new()
                    .name("bondsim-model-build".into())
                    .stack_size((1 << 20) + depth * STACK_PER_LEVEL)
                    .spawn_scoped(s, build)
                    .map_err(|e| {
                        FormatError::new(
                            origin,
                            None,
                            None,
                            "",
                            FormatErrorKind::Io {
                                message: format!("cannot start the model builder: {e}"),
                            },
                        )
                    })?
                    .join()
                    .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
            })?
        };
        if graph.element_count() == 0 {
            return Err(FormatError::new(
                origin,
                if text.trim().is_empty() {
                    None
                } else {
                    Some(1)
                },
                None,
                "elements",
                FormatErrorKind::EmptyModel,
            ));
        }
        let file = ModelFile {
            name: spec.name.clone(),
            description: spec.description.clone(),
            graph,
            origin: origin.to_string(),
            text: Arc::from(text),
            lines,
            locs,
        };
        file.check_ports()?;
        Ok(file)
    }

    /// Reads, parses and checks a model file. Only regular files of at most
    /// [`DEFAULT_MAX_BYTES`](crate::source::DEFAULT_MAX_BYTES) are read
    /// (see [`SourceFile`]).
    pub fn load(path: impl AsRef<Path>) -> Result<ModelFile, FormatError> {
        let path = path.as_ref();
        let origin = path.display().to_string();
        let src = SourceFile::read_default(path).map_err(|e| {
            FormatError::new(
                origin.clone(),
                None,
                None,
                "",
                FormatErrorKind::Io {
                    message: e.reason(),
                },
            )
        })?;
        Self::parse(src.text(), &origin)
    }

    /// Compiles the graph; a [`ModelError`] (a causal problem, say) is
    /// wrapped with the file and the line of the element it names.
    pub fn compile(&self) -> Result<Model, FormatError> {
        self.graph.compile().map_err(|e| self.locate(e))
    }

    /// [`compile`](Self::compile) without copying the graph: the model
    /// takes it over (for a 10 000-element file the copy costs as much as
    /// a tenth of the whole load). Errors are located as by `compile`.
    ///
    /// ```
    /// use bondsim_engine::format::ModelFile;
    /// let file = ModelFile::parse(
    ///     "bonds = [[\"v\", \"m\"]]\n[elements]\nv = { kind = \"Sf\", value = 1 }\nm = { kind = \"I\", m = 2 }\n",
    ///     "bad.toml",
    /// ).unwrap();
    /// let err = file.into_model().unwrap_err();
    /// assert!(err.to_string().starts_with("bad.toml:4:"), "{err}");
    /// ```
    pub fn into_model(self) -> Result<Model, FormatError> {
        let ModelFile {
            graph,
            origin,
            text,
            lines,
            locs,
            ..
        } = self;
        match Model::new_or_return(graph) {
            Ok(model) => Ok(model),
            Err((e, graph)) => Err(locate(
                &Where::new(&graph, &locs, &origin, &text, &lines),
                e,
            )),
        }
    }

    /// What locating an item needs.
    pub(crate) fn at<'a>(&'a self, graph: &'a BondGraph) -> Where<'a> {
        Where::new(graph, &self.locs, &self.origin, &self.text, &self.lines)
    }

    /// The line on which element `name` (a path name, such as
    /// `corner_fl.spring`) is defined.
    pub fn element_line(&self, name: &str) -> Option<usize> {
        let w = self.at(&self.graph);
        w.locs
            .element_loc(w.graph, w.text, w.lines, name)
            .map(|l| l.line)
    }

    /// Wraps a [`ModelError`] of this file's graph in a [`FormatError`]
    /// that names the file and the line of the first culprit it names.
    pub fn locate(&self, e: ModelError) -> FormatError {
        locate(&self.at(&self.graph), e)
    }

    /// Every element has its bonds: one for a one-port, both ports of a
    /// two-port, at least one for a junction.
    fn check_ports(&self) -> Result<(), FormatError> {
        let g = &self.graph;
        let mut count = vec![0usize; g.element_count()];
        let mut port_used: Vec<Vec<bool>> = g
            .elements()
            .map(|(_, el)| vec![false; el.kind.port_count().unwrap_or(0)])
            .collect();
        for (_, b) in g.bonds() {
            for (node, port) in [(b.from, b.from_port), (b.to, b.to_port)] {
                count[node.index()] += 1;
                if let Some(used) = port
                    .and_then(|k| (k as usize).checked_sub(1))
                    .and_then(|k| port_used[node.index()].get_mut(k))
                {
                    *used = true;
                }
            }
        }
        for (id, el) in g.elements() {
            let found = count[id.index()];
            let kind = match el.kind.port_count() {
                None if found == 0 => Some(FormatErrorKind::WrongPortCount {
                    element: el.name.clone(),
                    kind: el.kind.symbol(),
                    expected: 1,
                    found,
                }),
                Some(n) if found != n => Some(FormatErrorKind::WrongPortCount {
                    element: el.name.clone(),
                    kind: el.kind.symbol(),
                    expected: n,
                    found,
                }),
                Some(n) if n >= 2 => port_used[id.index()].iter().position(|u| !u).map(|k| {
                    FormatErrorKind::MissingPort {
                        element: el.name.clone(),
                        port: k as u8 + 1,
                    }
                }),
                _ => None,
            };
            if let Some(kind) = kind {
                let w = self.at(g);
                let loc = w.locs.element_loc(g, w.text, w.lines, &el.name);
                return Err(FormatError::new(
                    self.origin.clone(),
                    loc.as_ref().map(|l| l.line),
                    loc.as_ref().map(|l| l.column),
                    loc.map(|l| l.item).unwrap_or_else(|| el.name.clone()),
                    kind,
                ));
            }
        }
        Ok(())
    }
}

/// What locating a culprit needs: the graph (names to handles), the
/// definitions, and the text.
pub(crate) struct Where<'a> {
    graph: &'a BondGraph,
    locs: &'a Locations,
    origin: &'a str,
    text: &'a str,
    lines: &'a LineIndex,
}

impl<'a> Where<'a> {
    fn new(
        graph: &'a BondGraph,
        locs: &'a Locations,
        origin: &'a str,
        text: &'a str,
        lines: &'a OnceLock<LineIndex>,
    ) -> Self {
        Where {
            graph,
            locs,
            origin,
            text,
            lines: lines.get_or_init(|| LineIndex::new(text)),
        }
    }
}

/// A [`ModelError`] as a [`FormatError`] at the line of its first culprit.
fn locate(w: &Where<'_>, e: ModelError) -> FormatError {
    let loc = culprit(w, &e);
    FormatError::new(
        w.origin,
        loc.as_ref().map(|l| l.line),
        loc.as_ref().map(|l| l.column),
        loc.map(|l| l.item).unwrap_or_default(),
        FormatErrorKind::Model(e),
    )
}

fn culprit(w: &Where<'_>, e: &ModelError) -> Option<Loc> {
    let (g, locs, text, lines) = (w.graph, w.locs, w.text, w.lines);
    let el = |n: &str| locs.element_loc(g, text, lines, n);
    let bond = |n: &str| {
        let n = n
            .strip_prefix("e[")
            .or_else(|| n.strip_prefix("f["))
            .and_then(|r| r.strip_suffix(']'))
            .unwrap_or(n);
        locs.bond_loc(g, text, lines, n)
    };
    let sig = |n: &str| {
        locs.signal_loc(g, text, lines, n).or_else(|| {
            // A signal port `inst.port` belongs to instance `inst`.
            n.rsplit_once('.')
                .and_then(|(inst, _)| locs.instance_loc(text, lines, inst))
        })
    };
    match e {
        ModelError::WrongPortCount { element, .. }
        | ModelError::MissingPort { element, .. }
        | ModelError::EmptyJunction { element }
        | ModelError::UnsupportedResistorForm { element, .. } => el(element),
        ModelError::UnboundSignalPort { name } | ModelError::UnboundAux { name } => sig(name),
        ModelError::CausalConflict { at, elements, .. } => {
            el(at).or_else(|| elements.iter().find_map(|n| el(n)))
        }
        ModelError::DerivativeCausality { elements, .. }
        | ModelError::SingularLoop { elements, .. }
        | ModelError::LoopTooLarge { elements, .. } => elements.iter().find_map(|n| el(n)),
        // At the law that makes the loop nonlinear, if any.
        ModelError::AlgebraicLoop {
            resistors,
            bonds,
            nonlinear,
        } => nonlinear
            .iter()
            .chain(resistors)
            .find_map(|n| el(n))
            .or_else(|| bonds.iter().find_map(|n| bond(n))),
        ModelError::SignalLoop { names } => names
            .iter()
            .find_map(|n| sig(n).or_else(|| bond(n)).or_else(|| el(n))),
        _ => None,
    }
}

/// The keys a model file may have at its top level.
const TOP_LEVEL_KEYS: [&str; 10] = [
    "name",
    "description",
    "parameters",
    "inputs",
    "elements",
    "bonds",
    "aux",
    "outputs",
    "instance",
    "fragment",
];

/// The first top-level key (in file order) that the format does not know,
/// as an error at its own line; `None` if there is none (or the text is
/// not TOML).
fn unknown_top_level_key(rep: Reporter<'_>) -> Option<FormatError> {
    let doc = toml::de::DeTable::parse(rep.text).ok()?;
    let (key, _) = doc
        .get_ref()
        .iter()
        .filter(|(k, _)| !TOP_LEVEL_KEYS.contains(&k.get_ref().as_ref()))
        .min_by_key(|(k, _)| k.span().start)?;
    let name = key.get_ref().to_string();
    Some(rep.at(
        Some(key.span()),
        short(&name).into_owned(),
        FormatErrorKind::UnknownKey {
            key: name,
            expected: format!(
                "one of the top-level keys {}",
                TOP_LEVEL_KEYS
                    .iter()
                    .map(|k| format!("`{k}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        },
    ))
}

/// How deeply fragments may nest (an instance of a fragment that
/// instantiates another, and so on). Deeper files are an error
/// ([`FormatErrorKind::NestedTooDeep`]).
pub const MAX_FRAGMENT_DEPTH: usize = 2000;

/// Stack reserved per nesting level when a deep file is built (a level
/// takes about 3 KiB in an optimised build and under 32 KiB unoptimised).
const STACK_PER_LEVEL: usize = 64 * 1024;

/// The longest chain of fragment instances in the file (0 without
/// instances), by an iterative walk; cycles are left to the builder, which
/// reports them with their chain.
fn nesting_depth(spec: &FileSpec) -> usize {
    let mut depth: HashMap<&str, usize> = HashMap::default();
    let mut open: rustc_hash::FxHashSet<&str> = rustc_hash::FxHashSet::default();
    let children = |name: &str| -> Vec<&str> {
        spec.fragment
            .get(name)
            .map(|f| {
                f.get_ref()
                    .instance
                    .iter()
                    .map(|i| i.get_ref().fragment.get_ref().as_str())
                    .filter(|c| spec.fragment.contains_key(*c))
                    .collect()
            })
            .unwrap_or_default()
    };
    let mut best = 0;
    for root in spec.instance.iter() {
        let root = root.get_ref().fragment.get_ref().as_str();
        if !spec.fragment.contains_key(root) {
            continue;
        }
        let mut stack: Vec<(&str, Vec<&str>, usize)> = Vec::new();
        if !depth.contains_key(root) {
            open.insert(root);
            stack.push((root, children(root), 0));
        }
        while let Some((name, kids, next)) = stack.last_mut() {
            if let Some(k) = kids.get(*next).copied() {
                *next += 1;
                if !depth.contains_key(k) && !open.contains(k) {
                    open.insert(k);
                    let c = children(k);
                    stack.push((k, c, 0));
                }
                continue;
            }
            let name: &str = name;
            let d = 1 + kids
                .iter()
                .filter_map(|k| depth.get(k).copied())
                .max()
                .unwrap_or(0);
            depth.insert(name, d);
            open.remove(name);
            stack.pop();
        }
        best = best.max(depth.get(root).copied().unwrap_or(0));
    }
    best
}

impl BondGraph {
    /// Builds a graph from a TOML model (see `docs/model-format.md`);
    /// `origin` names the text in errors.
    ///
    /// ```
    /// use bondsim_engine::BondGraph;
    /// let g = BondGraph::from_toml_str(
    ///     "bonds = [[\"F\", \"m\"]]\n[elements]\nF = { kind = \"Se\", value = 1 }\nm = { kind = \"I\", m = 2 }\n",
    ///     "inline",
    /// ).unwrap();
    /// assert_eq!(g.element_count(), 2);
    /// let err = BondGraph::from_toml_str("[elements]\nm = { kind = \"I\" }\n", "inline").unwrap_err();
    /// assert!(err.to_string().contains("missing key `m`"), "{err}");
    /// ```
    pub fn from_toml_str(text: &str, origin: &str) -> Result<BondGraph, FormatError> {
        ModelFile::parse(text, origin).map(|f| f.graph)
    }

    /// Reads a TOML model file into a graph.
    pub fn from_toml_file(path: impl AsRef<Path>) -> Result<BondGraph, FormatError> {
        ModelFile::load(path).map(|f| f.graph)
    }
}

impl Model {
    /// Parses and compiles a TOML model; causal problems are reported as
    /// [`FormatErrorKind::Model`] with the file and line of the culprit.
    ///
    /// ```
    /// use bondsim_engine::Model;
    /// use bondsim_engine::format::FormatErrorKind;
    /// // A flow source driving a mass: derivative causality.
    /// let text = "bonds = [[\"v\", \"m\"]]\n[elements]\nv = { kind = \"Sf\", value = 1 }\nm = { kind = \"I\", m = 2 }\n";
    /// let err = Model::from_toml_str(text, "bad.toml").unwrap_err();
    /// assert!(matches!(err.kind(), FormatErrorKind::Model(_)));
    /// assert_eq!(err.line(), Some(4));
    /// assert!(err.to_string().starts_with("bad.toml:4:"));
    /// ```
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Model, FormatError> {
        ModelFile::parse(text, origin)?.compile()
    }

    /// Reads and compiles a TOML model file.
    pub fn from_toml_file(path: impl AsRef<Path>) -> Result<Model, FormatError> {
        ModelFile::load(path)?.compile()
    }
}
