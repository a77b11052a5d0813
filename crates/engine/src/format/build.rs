//! Building a graph from a scope (the top level or a fragment): inputs and
//! signal ports, elements, instances of fragments (built recursively), bonds,
//! detectors, auxiliary states, modulation, bindings, outputs and ports.

use rustc_hash::FxHashMap as HashMap;
use std::borrow::Cow;
use std::fmt;
use std::ops::Range;
use std::rc::Rc;

use toml::Spanned;

use super::bond::{self, EndRef};
use super::element::{self, Dotted, Kind, Pending};
use super::error::{FormatError, FormatErrorKind, Reporter, list};
use super::params::Env;
use super::spec::{FileSpec, InstanceSpec, Scope, in_file_order};
use crate::bond::PortRef;
use crate::element::{ElementKind, Modulus};
use crate::error::BuildError;
use crate::graph::{BondGraph, Instance};
use crate::handles::{BondId, NodeId, SignalId};
use crate::signal::SignalKind;
use crate::source::LineIndex;

/// Where an item was defined, as reported: its key path and its place in
/// the file.
#[derive(Clone, Debug)]
pub(crate) struct Loc {
    pub item: String,
    pub line: usize,
    pub column: usize,
}

/// Which table of its scope an item was defined in.
#[derive(Clone, Copy, Debug)]
pub(crate) enum What {
    Input,
    SignalPort,
    /// An element or a detector.
    Element,
    Aux,
    /// `instance[i]`.
    Instance(u32),
    /// `bonds[i]`.
    Bond(u32),
}

/// Where an item was defined, kept compact: the item's key path and line
/// are made from it only when an error or a caller asks
/// ([`Locations::loc`]), so a file that loads formats none of them.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Site {
    /// Byte offset of the definition.
    pub offset: usize,
    /// The scope (index into [`Locations::scopes`]).
    pub scope: u32,
    /// Length of the instance path (`a.b.`) in front of the local name.
    pub path_len: u32,
    pub what: What,
}

/// The definitions of the items of a built graph, by handle index (their
/// names are the graph's).
#[derive(Clone, Debug, Default)]
pub(crate) struct Locations {
    /// By element index.
    pub elements: Vec<Option<Site>>,
    /// By bond index.
    pub bonds: Vec<Option<Site>>,
    /// By signal index (`t` has none).
    pub signals: Vec<Option<Site>>,
    /// By instance path name.
    pub instances: HashMap<String, Site>,
    /// Fragment name of each scope; `None` (index 0) is the top level.
    pub scopes: Vec<Option<String>>,
}

fn put(v: &mut Vec<Option<Site>>, index: usize, site: Site) {
    if v.len() <= index {
        v.resize(index + 1, None);
    }
    v[index] = Some(site);
}

impl Locations {
    fn element(&self, g: &BondGraph, name: &str) -> Option<Site> {
        let id = g.node_by_name(name)?;
        self.elements.get(id.index()).copied().flatten()
    }
    fn signal(&self, g: &BondGraph, name: &str) -> Option<Site> {
        let id = g.signal_by_name(name)?;
        self.signals.get(id.index()).copied().flatten()
    }

    /// The element `name`'s definition, reported.
    pub(crate) fn element_loc(
        &self,
        g: &BondGraph,
        text: &str,
        lines: &LineIndex,
        name: &str,
    ) -> Option<Loc> {
        self.element(g, name)
            .map(|s| self.loc(s, name, text, lines))
    }
    /// The bond `name`'s definition, reported.
    pub(crate) fn bond_loc(
        &self,
        g: &BondGraph,
        text: &str,
        lines: &LineIndex,
        name: &str,
    ) -> Option<Loc> {
        let id = g.bond_by_name(name)?;
        let s = self.bonds.get(id.index()).copied().flatten()?;
        Some(self.loc(s, name, text, lines))
    }
    /// The signal `name`'s definition, reported.
    pub(crate) fn signal_loc(
        &self,
        g: &BondGraph,
        text: &str,
        lines: &LineIndex,
        name: &str,
    ) -> Option<Loc> {
        self.signal(g, name).map(|s| self.loc(s, name, text, lines))
    }
    /// The instance `name`'s definition, reported.
    pub(crate) fn instance_loc(&self, text: &str, lines: &LineIndex, name: &str) -> Option<Loc> {
        self.instances
            .get(name)
            .map(|s| self.loc(*s, name, text, lines))
    }

    /// The report of `site`, the definition of the item with path name
    /// `full`: its key path (inside an instance both, `a.b.spring
    /// (fragment.f.elements.spring)`), line and column.
    pub(crate) fn loc(&self, site: Site, full: &str, text: &str, lines: &LineIndex) -> Loc {
        let (line, column) = lines.line_col(text, site.offset);
        let frag = self
            .scopes
            .get(site.scope as usize)
            .and_then(|s| s.as_deref());
        let prefix = frag.map(|f| format!("fragment.{f}.")).unwrap_or_default();
        let local = full.get(site.path_len as usize..).unwrap_or(full);
        let item = match site.what {
            What::Input => format!("{prefix}inputs.{local}"),
            What::SignalPort => format!("{prefix}signal_ports.{local}"),
            What::Element => format!("{prefix}elements.{local}"),
            What::Aux => format!("{prefix}aux.{local}"),
            What::Instance(i) => format!("{prefix}instance[{i}] `{local}`"),
            What::Bond(i) => bond_item(text, frag, &prefix, i as usize),
        };
        let item = if site.path_len == 0 {
            item
        } else {
            format!("{full} ({item})")
        };
        Loc { item, line, column }
    }
}

/// The item name of bond `index` of a scope, as the builder gave it in its
/// own errors (`bonds[3] (a -> b)`): the file is read again, which only an
/// error report does.
fn bond_item(text: &str, fragment: Option<&str>, prefix: &str, index: usize) -> String {
    let again = || -> Option<String> {
        let spec: FileSpec = toml::from_str(text).ok()?;
        let bonds = match fragment {
            None => &spec.bonds,
            Some(f) => &spec.fragment.get(f)?.get_ref().bonds,
        };
        let lines = std::sync::OnceLock::new();
        let rep = Reporter {
            file: "",
            text,
            lines: &lines,
        };
        let plan = bond::parse(rep, prefix, index, bonds.get(index)?).ok()?;
        Some(plan.item().to_string())
    };
    again().unwrap_or_else(|| format!("{prefix}bonds[{index}]"))
}

/// What a built scope offers its parent: its power and signal ports.
pub(crate) struct ScopePorts {
    pub ports: Vec<(String, PortRef)>,
    pub signal_ports: Vec<(String, SignalId)>,
}

/// Builds a whole file into one graph: each instance of a fragment is built
/// in place, its names prefixed by the instance path (`outer.inner.`), so
/// nothing is copied from level to level (nesting 1000 deep stays linear in
/// the number of elements).
pub(crate) struct Builder<'a> {
    pub rep: Reporter<'a>,
    pub file: &'a FileSpec,
    pub global: Rc<Env>,
    pub stack: Vec<String>,
    /// Scope index of each fragment built so far.
    pub scope_ids: HashMap<&'a str, u32>,
}

const NAME_RULE: &str = "expected letters, digits, `_` or `-` (no `.`, `:` or spaces: `.` separates instance paths and `:` ports)";

fn check_name(
    rep: Reporter<'_>,
    name: &str,
    item: &dyn fmt::Display,
    span: Range<usize>,
) -> Result<(), FormatError> {
    if name == "t" {
        return Err(reserved_t(rep, item, span));
    }
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_alphanumeric() || c == '_' || c == '-')
    {
        return Err(rep.at(
            Some(span),
            item,
            FormatErrorKind::InvalidName {
                name: name.to_string(),
                expected: NAME_RULE,
            },
        ));
    }
    Ok(())
}

/// `PREFIXTABLE.NAME`, the key path of an item, formatted only when an
/// error names it.
#[derive(Clone, Copy)]
struct Item<'a> {
    prefix: &'a str,
    table: &'static str,
    name: &'a str,
}

impl fmt::Display for Item<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}{}.{}", self.prefix, self.table, self.name)
    }
}

/// `PREFIXTABLE[INDEX]`, formatted only when an error names it.
#[derive(Clone, Copy)]
struct Indexed<'a> {
    prefix: &'a str,
    table: &'static str,
    index: usize,
}

impl fmt::Display for Indexed<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}{}[{}]", self.prefix, self.table, self.index)
    }
}

/// The line of an already placed item, for "first defined at" notes.
fn first_line(rep: Reporter<'_>, site: Option<Site>) -> Option<usize> {
    site.map(|s| rep.line(s.offset))
}

struct PlacedInstance<'s> {
    instance: Instance,
    spec: &'s Spanned<InstanceSpec>,
    item: String,
    ports: Vec<String>,
    signal_ports: Vec<String>,
}

/// `path` + `name` (the path name of an item of the scope at `path`),
/// borrowed at the top level, where the path is empty.
fn full_name<'n>(path: &str, name: &'n str) -> Cow<'n, str> {
    if path.is_empty() {
        Cow::Borrowed(name)
    } else {
        let mut s = String::with_capacity(path.len() + name.len());
        s.push_str(path);
        s.push_str(name);
        Cow::Owned(s)
    }
}

impl<'a> Builder<'a> {
    /// The scope index of `fragment` (`None`: the top level).
    fn scope_id(&mut self, locs: &mut Locations, fragment: Option<&'a str>) -> u32 {
        if locs.scopes.is_empty() {
            locs.scopes.push(None);
        }
        let Some(f) = fragment else { return 0 };
        if let Some(id) = self.scope_ids.get(f) {
            return *id;
        }
        let id = locs.scopes.len() as u32;
        locs.scopes.push(Some(f.to_string()));
        self.scope_ids.insert(f, id);
        id
    }

    /// Builds one scope with the evaluated parameters `env` into `g`, every
    /// name prefixed by `path` (`""` at the top, `inst.` inside an
    /// instance).
    pub(crate) fn build(
        &mut self,
        g: &mut BondGraph,
        locs: &mut Locations,
        scope: &Scope<'a>,
        env: &Env,
        path: &str,
    ) -> Result<ScopePorts, FormatError> {
        let rep = self.rep;
        let p = scope.prefix.as_str();
        let scope_id = self.scope_id(locs, scope.fragment);
        let site = |offset: usize, what: What| Site {
            offset,
            scope: scope_id,
            path_len: path.len() as u32,
            what,
        };
        let full = |name: &str| format!("{path}{name}");
        let mut own_signal_ports: Vec<(String, SignalId)> = Vec::new();
        let dup_signal = |name: &str,
                          item: &dyn fmt::Display,
                          span: Range<usize>,
                          g: &BondGraph,
                          locs: &Locations| {
            rep.at(
                Some(span),
                item,
                FormatErrorKind::DuplicateName {
                    name: name.to_string(),
                    what: "signal",
                    first_line: first_line(rep, locs.signal(g, &full(name))),
                },
            )
        };

        // 1. Inputs and signal ports.
        let mut signal_tables = vec![("inputs", scope.inputs)];
        if let Some(sp) = scope.signal_ports {
            signal_tables.push(("signal_ports", sp));
        }
        for (table, map) in signal_tables {
            for (name, spec) in in_file_order(map) {
                let item = Item {
                    prefix: p,
                    table,
                    name,
                };
                check_name(rep, name, &item, spec.span())?;
                let unit = &spec.get_ref().unit;
                let fname = full_name(path, name);
                let made = if table == "inputs" {
                    g.input(&fname, unit)
                } else {
                    g.port_signal(&fname, unit)
                };
                let id = made.map_err(|_| dup_signal(name, &item, spec.span(), g, locs))?;
                if table != "inputs" {
                    own_signal_ports.push((name.clone(), id));
                }
                let what = if table == "inputs" {
                    What::Input
                } else {
                    What::SignalPort
                };
                put(&mut locs.signals, id.index(), site(spec.span().start, what));
            }
        }

        // 2. Elements (detectors wait for the bonds).
        struct Placed<'s> {
            name: &'s str,
            spec: &'s Spanned<Box<super::spec::ElementSpec>>,
            kind: Kind,
            node: Option<NodeId>,
            unit: &'s str,
            pending: Pending,
        }
        let elements = in_file_order(scope.elements);
        let mut placed: Vec<Placed<'_>> = Vec::with_capacity(elements.len());
        g.reserve(elements.len(), 0);
        for (name, spec) in elements {
            let item = Item {
                prefix: p,
                table: "elements",
                name,
            };
            check_name(rep, name, &item, spec.span())?;
            let mut plan = element::plan(rep, &item, spec, env)?;
            let node = match plan.engine.take() {
                Some(kind) => {
                    let fname = full_name(path, name);
                    let id = g
                        .add_with_unit(&fname, kind, plan.unit)
                        .map_err(|e| rep.at(Some(spec.span()), item, FormatErrorKind::Build(e)))?;
                    put(
                        &mut locs.elements,
                        id.index(),
                        site(spec.span().start, What::Element),
                    );
                    Some(id)
                }
                None => None,
            };
            placed.push(Placed {
                name,
                spec,
                kind: plan.kind,
                node,
                unit: plan.unit,
                pending: plan.pending,
            });
        }

        // 3. Instances of fragments.
        let mut instances: Vec<PlacedInstance<'_>> = Vec::new();
        let mut instance_index: HashMap<&str, usize> = HashMap::default();
        for (i, inst) in scope.instances.iter().enumerate() {
            let spec = inst.get_ref();
            let name = spec.name.get_ref();
            let item = format!("{p}instance[{i}] `{name}`");
            check_name(rep, name, &item, spec.name.span())?;
            let fname = full(name);
            let first = locs
                .element(g, &fname)
                .or_else(|| locs.instances.get(&fname).copied());
            if first.is_some() {
                return Err(rep.at(
                    Some(spec.name.span()),
                    &item,
                    FormatErrorKind::DuplicateName {
                        name: name.clone(),
                        what: "element or instance",
                        first_line: first_line(rep, first),
                    },
                ));
            }
            let frag_name = spec.fragment.get_ref();
            let Some((frag_key, frag)) = self.file.fragment.get_key_value(frag_name) else {
                return Err(rep.at(
                    Some(spec.fragment.span()),
                    format!("{item}.fragment"),
                    FormatErrorKind::UnknownFragment {
                        name: frag_name.clone(),
                        available: list(&self.file.fragment.keys().cloned().collect::<Vec<_>>()),
                    },
                ));
            };
            if self.stack.contains(frag_name) {
                let mut chain = self.stack.clone();
                chain.push(frag_name.clone());
                return Err(rep.at(
                    Some(spec.fragment.span()),
                    format!("{item}.fragment"),
                    FormatErrorKind::RecursiveFragment { chain },
                ));
            }
            let frag = frag.get_ref();
            let mut overrides = HashMap::default();
            for (k, v) in &spec.parameters {
                let key_item = format!("{item}.parameters.{k}");
                if !frag.parameters.contains_key(k) {
                    return Err(rep.at(
                        Some(v.span()),
                        key_item,
                        FormatErrorKind::UnknownPort {
                            instance: name.clone(),
                            what: "parameter",
                            port: k.clone(),
                            available: list(&frag.parameters.keys().cloned().collect::<Vec<_>>()),
                        },
                    ));
                }
                overrides.insert(k.clone(), env.eval(rep, &key_item, v)?);
            }
            let fscope = frag.scope(frag_key);
            let fenv = Env::scope(
                rep,
                &fscope.prefix,
                fscope.parameters,
                &overrides,
                Some(self.global.clone()),
            )?;
            self.stack.push(frag_name.clone());
            let sub_path = format!("{fname}.");
            let built = self.build(g, locs, &fscope, &fenv, &sub_path)?;
            self.stack.pop();
            let port_names = built.ports.iter().map(|(n, _)| n.clone()).collect();
            let signal_port_names = built.signal_ports.iter().map(|(n, _)| n.clone()).collect();
            let instance = Instance::from_parts(name, built.ports, built.signal_ports);
            locs.instances
                .insert(fname, site(inst.span().start, What::Instance(i as u32)));
            instance_index.insert(name.as_str(), instances.len());
            instances.push(PlacedInstance {
                instance,
                spec: inst,
                item,
                ports: port_names,
                signal_ports: signal_port_names,
            });
        }

        // 4. Bonds.
        // (end, end) of each bond drawn so far, ordered, with its offset.
        type End = (NodeId, Option<u8>);
        let mut seen: HashMap<(End, End), usize> = HashMap::default();
        seen.reserve(scope.bonds.len());
        g.reserve(0, scope.bonds.len());
        for (i, b) in scope.bonds.iter().enumerate() {
            let plan = bond::parse(rep, p, i, b)?;
            let item = plan.item();
            let lookup = Lookup {
                g,
                path,
                instances: &instances,
                index: &instance_index,
            };
            let from = self.resolve_end(&lookup, scope, &plan.from, &item, &plan.span)?;
            let to = self.resolve_end(&lookup, scope, &plan.to, &item, &plan.span)?;
            let (ka, kb) = ((from.node, from.port), (to.node, to.port));
            let key = if ka <= kb { (ka, kb) } else { (kb, ka) };
            if let Some(first) = seen.get(&key) {
                return Err(rep.at(
                    Some(plan.span.clone()),
                    item,
                    FormatErrorKind::DuplicateBond {
                        a: plan.from.to_string(),
                        b: plan.to.to_string(),
                        first_line: Some(rep.line(*first)),
                    },
                ));
            }
            seen.insert(key, plan.span.start);
            let made = match plan.name {
                Some(n) => {
                    check_name(rep, n, &item, plan.span.clone())?;
                    g.bond_named(&full_name(path, n), from, to)
                }
                None => {
                    let mut name = g.default_bond_name(from, to, path);
                    if !path.is_empty() {
                        name.insert_str(0, path);
                    }
                    g.bond_named_owned(name, from, to)
                }
            };
            let id = made.map_err(|e| {
                let kind = match e {
                    BuildError::PortUsedTwice { element, port } => {
                        FormatErrorKind::PortUsedTwice { element, port }
                    }
                    BuildError::SelfBond { element } => FormatErrorKind::BadBond {
                        expected: format!(
                            "a bond between two different elements, found `{element}` to itself"
                        ),
                    },
                    other => FormatErrorKind::Build(other),
                };
                rep.at(Some(plan.span.clone()), item, kind)
            })?;
            // Bond names are unique in a file: the graph indexes the first
            // bond of each name, which is this one unless the name repeats.
            let bname = &g.bond_info(id).name;
            if let Some(first) = g.bond_by_name(bname).filter(|f| *f != id) {
                let first = locs.bonds.get(first.index()).copied().flatten();
                return Err(rep.at(
                    Some(plan.span.clone()),
                    item,
                    FormatErrorKind::DuplicateName {
                        name: bname.clone(),
                        what: "bond (give one of them a `name`)",
                        first_line: first_line(rep, first),
                    },
                ));
            }
            if let Some(end) = plan.effort {
                g.pin_causality(id, end).map_err(|e| {
                    rep.at(Some(plan.span.clone()), item, FormatErrorKind::Build(e))
                })?;
            }
            put(
                &mut locs.bonds,
                id.index(),
                site(plan.span.start, What::Bond(i as u32)),
            );
        }

        // 5. Detectors.
        for pl in placed.iter().filter(|pl| pl.kind.is_detector()) {
            let spec = pl.spec.get_ref();
            let item = Item {
                prefix: p,
                table: "elements",
                name: pl.name,
            };
            let Some(bond_ref) = &spec.bond else { continue };
            let bname = bond_ref.get_ref();
            let Some(bid) = g.bond_by_name(&full_name(path, bname)) else {
                let mut names: Vec<String> = g
                    .bonds()
                    .filter_map(|(_, b)| b.name.strip_prefix(path))
                    .filter(|n| !n.contains('.'))
                    .map(str::to_string)
                    .collect();
                names.sort();
                return Err(rep.at(
                    Some(bond_ref.span()),
                    format!("{item}.bond"),
                    FormatErrorKind::UnknownBond {
                        name: bname.clone(),
                        available: list(&names),
                    },
                ));
            };
            let bid: BondId = bid;
            let output = spec.output.as_ref().is_none_or(|o| *o.get_ref());
            let fname = full_name(path, pl.name);
            let made = match (pl.kind, output) {
                (Kind::De, true) => g.effort_detector(&fname, pl.unit, bid),
                (Kind::De, false) => g.effort_of(&fname, pl.unit, bid),
                (_, true) => g.flow_detector(&fname, pl.unit, bid),
                (_, false) => g.flow_of(&fname, pl.unit, bid),
            };
            let id = made.map_err(|_| dup_signal(pl.name, &item, pl.spec.span(), g, locs))?;
            put(
                &mut locs.signals,
                id.index(),
                site(pl.spec.span().start, What::Element),
            );
        }

        // 6. Auxiliary states (created first, so that they may refer to
        // each other).
        let mut aux_ids = Vec::new();
        for (name, spec) in in_file_order(scope.aux) {
            let item = Item {
                prefix: p,
                table: "aux",
                name,
            };
            check_name(rep, name, &item, spec.span())?;
            let fname = full_name(path, name);
            let id = g
                .aux_state_deferred(&fname, &spec.get_ref().unit)
                .map_err(|_| dup_signal(name, &item, spec.span(), g, locs))?;
            put(
                &mut locs.signals,
                id.index(),
                site(spec.span().start, What::Aux),
            );
            aux_ids.push((id, item, spec));
        }
        for (id, item, spec) in aux_ids {
            let a = spec.get_ref();
            let target =
                resolve_signal(rep, g, path, &a.integral_of, &Dotted(&item, "integral_of"))?;
            g.set_aux_derivative(id, target)
                .map_err(|e| rep.at(Some(spec.span()), item, FormatErrorKind::Build(e)))?;
            if a.output {
                g.signals[id.index()].is_output = true;
            }
        }

        // 7. Modulation of the modulated elements.
        for pl in &placed {
            let Some(node) = pl.node else { continue };
            let item = Item {
                prefix: p,
                table: "elements",
                name: pl.name,
            };
            match &pl.pending {
                Pending::None => {}
                Pending::Modulus(sig) => {
                    let s = resolve_signal(rep, g, path, sig, &Dotted(&item, "signal"))?;
                    let kind = &mut g.nodes[node.index()].kind;
                    *kind = match kind {
                        ElementKind::Se(_) => ElementKind::Se(Modulus::Signal(s)),
                        ElementKind::Sf(_) => ElementKind::Sf(Modulus::Signal(s)),
                        ElementKind::Tf(_) => ElementKind::Tf(Modulus::Signal(s)),
                        _ => ElementKind::Gy(Modulus::Signal(s)),
                    };
                }
                Pending::Modulation(list) => {
                    let mut ids = Vec::new();
                    for name in list.get_ref() {
                        let named = Spanned::new(list.span(), name.clone());
                        ids.push(resolve_signal(
                            rep,
                            g,
                            path,
                            &named,
                            &Dotted(&item, "modulation"),
                        )?);
                    }
                    if let ElementKind::R { modulation, .. } = &mut g.nodes[node.index()].kind {
                        *modulation = ids;
                    }
                }
            }
        }

        // 8. Signal-port bindings of the instances.
        for pi in &instances {
            let spec = pi.spec.get_ref();
            for (port, target) in &spec.bind {
                let key_item = format!("{}.bind.{port}", pi.item);
                let port_sig = pi
                    .instance
                    .signal(port)
                    .ok()
                    .filter(|s| matches!(g.signal_info(*s).kind, SignalKind::Port));
                let Some(port_sig) = port_sig else {
                    return Err(rep.at(
                        Some(target.span()),
                        key_item,
                        FormatErrorKind::UnknownPort {
                            instance: spec.name.get_ref().clone(),
                            what: "signal port",
                            port: port.clone(),
                            available: list(&pi.signal_ports),
                        },
                    ));
                };
                let t = resolve_signal(rep, g, path, target, &key_item)?;
                g.bind_signal(port_sig, t).map_err(|e| {
                    rep.at(Some(target.span()), &key_item, FormatErrorKind::Build(e))
                })?;
            }
            for port in &pi.signal_ports {
                if let Ok(s) = pi.instance.signal(port)
                    && matches!(g.signal_info(s).kind, SignalKind::Port)
                {
                    return Err(rep.at(
                        Some(pi.spec.span()),
                        &pi.item,
                        FormatErrorKind::UnboundSignalPort {
                            instance: spec.name.get_ref().clone(),
                            port: port.clone(),
                        },
                    ));
                }
            }
        }

        // 9. Outputs.
        for (i, o) in scope.outputs.iter().enumerate() {
            let item = Indexed {
                prefix: p,
                table: "outputs",
                index: i,
            };
            let s = resolve_signal(rep, g, path, o, &item)?;
            g.mark_output(s)
                .map_err(|e| rep.at(Some(o.span()), item, FormatErrorKind::Build(e)))?;
        }

        // 10. Power ports of a fragment.
        let mut ports = Vec::new();
        if let Some(table) = scope.ports {
            for (name, target) in in_file_order(table) {
                let item = Item {
                    prefix: p,
                    table: "ports",
                    name,
                };
                check_name(rep, name, &item, target.span())?;
                let span = target.span();
                let end = parse_port_target(rep, &item, &span, target.get_ref())?;
                let lookup = Lookup {
                    g,
                    path,
                    instances: &instances,
                    index: &instance_index,
                };
                let pr = self.resolve_end(&lookup, scope, &end, &item, &span)?;
                ports.push((name.clone(), pr));
            }
        }
        Ok(ScopePorts {
            ports,
            signal_ports: own_signal_ports,
        })
    }

    /// Resolves a bond end or a port target in the scope being built.
    fn resolve_end(
        &self,
        lookup: &Lookup<'_, '_>,
        scope: &Scope<'_>,
        end: &EndRef<'_>,
        item: &dyn fmt::Display,
        span: &Range<usize>,
    ) -> Result<PortRef, FormatError> {
        let rep = self.rep;
        let g = lookup.g;
        let instances = lookup.instances;
        let bad = |expected: String| {
            rep.at(
                Some(span.clone()),
                item,
                FormatErrorKind::BadBondEnd {
                    end: end.to_string(),
                    expected,
                },
            )
        };
        if !end.name.contains('.') {
            if let Some(node) = g.node_by_name(&full_name(lookup.path, end.name)) {
                let el = g.element(node);
                return match (el.kind.port_count(), end.port) {
                    (Some(n), port) if n >= 2 => {
                        match port
                            .and_then(|p| p.parse::<u8>().ok())
                            .filter(|k| (1..=n).contains(&(*k as usize)))
                        {
                            Some(k) => Ok(node.port(k)),
                            None if n == 2 => Err(bad(format!(
                                "`{0}` is a two-port ({1}): expected `{0}:1` or `{0}:2`",
                                end.name,
                                el.kind.symbol()
                            ))),
                            None => Err(bad(format!(
                                "`{0}` is a {1}-port ({2}): expected `{0}:K` with K from 1 to {1}",
                                end.name,
                                n,
                                el.kind.symbol()
                            ))),
                        }
                    }
                    (_, None) => Ok(node.into()),
                    (_, Some(_)) => Err(bad(format!(
                        "`{}` is a {} element, which has no numbered ports: expected just `{}`",
                        end.name,
                        el.kind.symbol(),
                        end.name
                    ))),
                };
            }
            if let Some(pi) = lookup.index.get(end.name).map(|i| &instances[*i]) {
                let Some(port) = end.port else {
                    return Err(bad(format!(
                        "instance `{0}` is bonded through its ports: expected `{0}:PORT` with PORT one of {1}",
                        end.name,
                        list(&pi.ports)
                    )));
                };
                return pi.instance.port(port).map_err(|_| {
                    rep.at(
                        Some(span.clone()),
                        item,
                        FormatErrorKind::UnknownPort {
                            instance: end.name.to_string(),
                            what: "power port",
                            port: port.to_string(),
                            available: list(&pi.ports),
                        },
                    )
                });
            }
        }
        let mut available: Vec<String> = scope
            .elements
            .iter()
            .filter(|(_, e)| !matches!(e.get_ref().kind.get_ref().as_str(), "De" | "Df"))
            .map(|(n, _)| n.clone())
            .collect();
        available.extend(
            instances
                .iter()
                .map(|pi| format!("{}:PORT", pi.instance.name)),
        );
        Err(rep.at(
            Some(span.clone()),
            item,
            FormatErrorKind::UnknownElement {
                name: end.name.to_string(),
                scope: scope.fragment.map(str::to_string),
                available: list(&available),
            },
        ))
    }
}

fn parse_port_target<'s>(
    rep: Reporter<'_>,
    item: &dyn fmt::Display,
    span: &Range<usize>,
    s: &'s str,
) -> Result<EndRef<'s>, FormatError> {
    let (name, port) = match s.split_once(':') {
        Some((n, p)) => (n.trim(), Some(p.trim())),
        None => (s.trim(), None),
    };
    if name.is_empty() || port == Some("") {
        return Err(rep.at(
            Some(span.clone()),
            item,
            FormatErrorKind::BadBondEnd {
                end: s.to_string(),
                expected: "expected `element`, `two_port:1|2` or `instance:port`".into(),
            },
        ));
    }
    Ok(EndRef { name, port })
}

fn reserved_t(rep: Reporter<'_>, item: &dyn fmt::Display, span: Range<usize>) -> FormatError {
    rep.at(
        Some(span),
        item,
        FormatErrorKind::InvalidName {
            name: "t".into(),
            expected: "a name other than `t`, which is reserved for simulation time",
        },
    )
}

/// What a scope's bond ends and ports may name.
struct Lookup<'g, 's> {
    g: &'g BondGraph,
    path: &'g str,
    instances: &'g [PlacedInstance<'s>],
    index: &'g HashMap<&'s str, usize>,
}

/// Finds a signal by (path) name in the scope at `path`; `t` is time.
fn resolve_signal(
    rep: Reporter<'_>,
    g: &mut BondGraph,
    path: &str,
    name: &Spanned<String>,
    item: &dyn fmt::Display,
) -> Result<SignalId, FormatError> {
    let n = name.get_ref();
    if n == "t" {
        return g
            .time()
            .map_err(|e| rep.at(Some(name.span()), item, FormatErrorKind::Build(e)));
    }
    if let Some(s) = g.signal_by_name(&full_name(path, n)) {
        return Ok(s);
    }
    let mut names: Vec<String> = g
        .signals()
        .filter_map(|(_, s)| s.name.strip_prefix(path))
        .filter(|n| !n.contains('.'))
        .map(str::to_string)
        .collect();
    names.sort();
    names.dedup();
    Err(rep.at(
        Some(name.span()),
        item,
        FormatErrorKind::UnknownSignal {
            name: n.clone(),
            available: list(&names),
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::super::ModelFile;

    /// A bond's report is made again from the file when asked; it must
    /// read as the builder's own errors name the bond (inside an instance:
    /// path name, then the definition).
    #[test]
    fn bond_reports_are_made_from_the_file_as_the_builder_names_them() {
        let text = "bonds = [[\"F\", \"a:p\"]]\n[elements]\nF = { kind = \"Se\", value = 1.0 }\n[[instance]]\nname = \"a\"\nfragment = \"f\"\n[fragment.f]\nports = { p = \"j\" }\nbonds = [\n  { from = \"j\", to = \"m\", name = \"x\" }, [\"j\", \"k\"],\n]\n[fragment.f.elements]\nj = { kind = \"1\" }\nm = { kind = \"I\", m = 2.0 }\nk = { kind = \"C\", k = 2.0 }\n";
        let f = ModelFile::parse(text, "m.toml").unwrap();
        let w = f.at(&f.graph);
        let loc = |n: &str| w.locs.bond_loc(w.graph, w.text, w.lines, n).unwrap();
        let x = loc("a.x");
        assert_eq!(x.item, "a.x (fragment.f.bonds[0] `x` (j -> m))");
        assert_eq!((x.line, x.column), (10, 3));
        let k = loc("a.k");
        assert_eq!(k.item, "a.k (fragment.f.bonds[1] (j -> k))");
        assert_eq!((k.line, k.column), (10, 41));
        let top = loc("F");
        assert_eq!(top.item, "bonds[0] (F -> a:p)");
        assert_eq!((top.line, top.column), (1, 10));
    }
}
