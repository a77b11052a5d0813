//! Building a graph from a scope (the top level or a fragment): inputs and
//! signal ports, elements, instances of fragments (built recursively), bonds,
//! detectors, auxiliary states, modulation, bindings, outputs and ports.

use std::collections::HashMap;
use std::ops::Range;
use std::rc::Rc;

use toml::Spanned;

use super::bond::{self, EndRef};
use super::element::{self, Kind, Pending};
use super::error::{FormatError, FormatErrorKind, Reporter, list};
use super::params::Env;
use super::spec::{FileSpec, InstanceSpec, Scope, in_file_order};
use crate::bond::PortRef;
use crate::element::{ElementKind, Modulus};
use crate::error::BuildError;
use crate::graph::{BondGraph, Instance};
use crate::handles::{BondId, NodeId, SignalId};
use crate::signal::SignalKind;

/// Where an item was defined: its key path and its place in the file.
#[derive(Clone, Debug)]
pub(crate) struct Loc {
    pub item: String,
    pub line: usize,
    pub column: usize,
}

/// The definitions of the items of a built graph, by path name.
#[derive(Clone, Debug, Default)]
pub(crate) struct Locations {
    pub elements: HashMap<String, Loc>,
    pub bonds: HashMap<String, Loc>,
    pub signals: HashMap<String, Loc>,
    pub instances: HashMap<String, Loc>,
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
}

const NAME_RULE: &str = "expected letters, digits, `_` or `-` (no `.`, `:` or spaces: `.` separates instance paths and `:` ports)";

fn check_name(
    rep: Reporter<'_>,
    name: &str,
    item: &str,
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

struct PlacedInstance<'s> {
    instance: Instance,
    spec: &'s Spanned<InstanceSpec>,
    item: String,
    ports: Vec<String>,
    signal_ports: Vec<String>,
}

impl Builder<'_> {
    /// Where `item` (a key path) is, for the item with path name `full`:
    /// inside an instance the message names both, `a.b.spring
    /// (fragment.f.elements.spring)`.
    fn loc(&self, path: &str, full: &str, item: String, span: &Range<usize>) -> Loc {
        let (line, column) = self.rep.line_col(span.start);
        let item = if path.is_empty() {
            item
        } else {
            format!("{full} ({item})")
        };
        Loc { item, line, column }
    }

    /// Builds one scope with the evaluated parameters `env` into `g`, every
    /// name prefixed by `path` (`""` at the top, `inst.` inside an
    /// instance).
    pub(crate) fn build(
        &mut self,
        g: &mut BondGraph,
        locs: &mut Locations,
        scope: &Scope<'_>,
        env: &Env,
        path: &str,
    ) -> Result<ScopePorts, FormatError> {
        let rep = self.rep;
        let p = scope.prefix.as_str();
        let full = |name: &str| format!("{path}{name}");
        let mut own_signal_ports: Vec<(String, SignalId)> = Vec::new();
        let dup_signal = |name: &str, item: &str, span: Range<usize>, locs: &Locations| {
            rep.at(
                Some(span),
                item,
                FormatErrorKind::DuplicateName {
                    name: name.to_string(),
                    what: "signal",
                    first_line: locs.signals.get(&full(name)).map(|l| l.line),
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
                let item = format!("{p}{table}.{name}");
                check_name(rep, name, &item, spec.span())?;
                let unit = &spec.get_ref().unit;
                let fname = full(name);
                let made = if table == "inputs" {
                    g.input(&fname, unit)
                } else {
                    g.port_signal(&fname, unit)
                };
                let id = made.map_err(|_| dup_signal(name, &item, spec.span(), locs))?;
                if table != "inputs" {
                    own_signal_ports.push((name.clone(), id));
                }
                let loc = self.loc(path, &fname, item, &spec.span());
                locs.signals.insert(fname, loc);
            }
        }

        // 2. Elements (detectors wait for the bonds).
        struct Placed<'s> {
            name: &'s str,
            item: String,
            spec: &'s Spanned<Box<super::spec::ElementSpec>>,
            kind: Kind,
            node: Option<NodeId>,
            unit: String,
            pending: Pending,
        }
        let mut placed: Vec<Placed<'_>> = Vec::new();
        for (name, spec) in in_file_order(scope.elements) {
            let item = format!("{p}elements.{name}");
            check_name(rep, name, &item, spec.span())?;
            let mut plan = element::plan(rep, &item, spec, env)?;
            let node = match plan.engine.take() {
                Some(kind) => {
                    let fname = full(name);
                    let id = g
                        .add_with_unit(&fname, kind, &plan.unit)
                        .map_err(|e| rep.at(Some(spec.span()), &item, FormatErrorKind::Build(e)))?;
                    let loc = self.loc(path, &fname, item.clone(), &spec.span());
                    locs.elements.insert(fname, loc);
                    Some(id)
                }
                None => None,
            };
            placed.push(Placed {
                name,
                item,
                spec,
                kind: plan.kind,
                node,
                unit: plan.unit,
                pending: plan.pending,
            });
        }

        // 3. Instances of fragments.
        let mut instances: Vec<PlacedInstance<'_>> = Vec::new();
        let mut instance_index: HashMap<&str, usize> = HashMap::new();
        for (i, inst) in scope.instances.iter().enumerate() {
            let spec = inst.get_ref();
            let name = spec.name.get_ref();
            let item = format!("{p}instance[{i}] `{name}`");
            check_name(rep, name, &item, spec.name.span())?;
            let fname = full(name);
            let first = locs
                .elements
                .get(&fname)
                .or_else(|| locs.instances.get(&fname))
                .map(|l| l.line);
            if first.is_some() {
                return Err(rep.at(
                    Some(spec.name.span()),
                    &item,
                    FormatErrorKind::DuplicateName {
                        name: name.clone(),
                        what: "element or instance",
                        first_line: first,
                    },
                ));
            }
            let frag_name = spec.fragment.get_ref();
            let Some(frag) = self.file.fragment.get(frag_name) else {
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
            let mut overrides = HashMap::new();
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
            let fscope = frag.scope(frag_name);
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
            let loc = self.loc(path, &fname, item.clone(), &inst.span());
            locs.instances.insert(fname, loc);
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
        // (end, end) of each bond drawn so far, ordered, with its line.
        type End = (NodeId, Option<u8>);
        let mut seen: HashMap<(End, End), usize> = HashMap::new();
        for (i, b) in scope.bonds.iter().enumerate() {
            let plan = bond::parse(rep, p, i, b)?;
            let lookup = Lookup {
                g,
                path,
                instances: &instances,
                index: &instance_index,
            };
            let from = self.resolve_end(&lookup, scope, &plan.from, &plan.item, &plan.span)?;
            let to = self.resolve_end(&lookup, scope, &plan.to, &plan.item, &plan.span)?;
            let (ka, kb) = ((from.node, from.port), (to.node, to.port));
            let key = if ka <= kb { (ka, kb) } else { (kb, ka) };
            if let Some(first) = seen.get(&key) {
                return Err(rep.at(
                    Some(plan.span.clone()),
                    &plan.item,
                    FormatErrorKind::DuplicateBond {
                        a: plan.from.to_string(),
                        b: plan.to.to_string(),
                        first_line: Some(*first),
                    },
                ));
            }
            seen.insert(key, rep.line(&plan.span));
            let made = match &plan.name {
                Some(n) => {
                    check_name(rep, n, &plan.item, plan.span.clone())?;
                    g.bond_named(&full(n), from, to)
                }
                None => {
                    let local = g.default_bond_name(from, to, path);
                    g.bond_named(&full(&local), from, to)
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
                rep.at(Some(plan.span.clone()), &plan.item, kind)
            })?;
            let bname = g.bond_info(id).name.clone();
            if let Some(first) = locs.bonds.get(&bname) {
                return Err(rep.at(
                    Some(plan.span.clone()),
                    &plan.item,
                    FormatErrorKind::DuplicateName {
                        name: bname,
                        what: "bond (give one of them a `name`)",
                        first_line: Some(first.line),
                    },
                ));
            }
            if let Some(end) = plan.effort {
                g.pin_causality(id, end).map_err(|e| {
                    rep.at(
                        Some(plan.span.clone()),
                        &plan.item,
                        FormatErrorKind::Build(e),
                    )
                })?;
            }
            let loc = self.loc(path, &bname, plan.item.clone(), &plan.span);
            locs.bonds.insert(bname, loc);
        }

        // 5. Detectors.
        for pl in placed.iter().filter(|pl| pl.kind.is_detector()) {
            let spec = pl.spec.get_ref();
            let Some(bond_ref) = &spec.bond else { continue };
            let bname = bond_ref.get_ref();
            let Some(bid) = g.bond_by_name(&full(bname)) else {
                let mut names: Vec<String> = g
                    .bonds()
                    .filter_map(|(_, b)| b.name.strip_prefix(path))
                    .filter(|n| !n.contains('.'))
                    .map(str::to_string)
                    .collect();
                names.sort();
                return Err(rep.at(
                    Some(bond_ref.span()),
                    format!("{}.bond", pl.item),
                    FormatErrorKind::UnknownBond {
                        name: bname.clone(),
                        available: list(&names),
                    },
                ));
            };
            let bid: BondId = bid;
            let output = spec.output.as_ref().is_none_or(|o| *o.get_ref());
            let fname = full(pl.name);
            let made = match (pl.kind, output) {
                (Kind::De, true) => g.effort_detector(&fname, &pl.unit, bid),
                (Kind::De, false) => g.effort_of(&fname, &pl.unit, bid),
                (_, true) => g.flow_detector(&fname, &pl.unit, bid),
                (_, false) => g.flow_of(&fname, &pl.unit, bid),
            };
            made.map_err(|_| dup_signal(pl.name, &pl.item, pl.spec.span(), locs))?;
            let loc = self.loc(path, &fname, pl.item.clone(), &pl.spec.span());
            locs.signals.insert(fname, loc);
        }

        // 6. Auxiliary states (created first, so that they may refer to
        // each other).
        let mut aux_ids = Vec::new();
        for (name, spec) in in_file_order(scope.aux) {
            let item = format!("{p}aux.{name}");
            check_name(rep, name, &item, spec.span())?;
            let fname = full(name);
            let id = g
                .aux_state_deferred(&fname, &spec.get_ref().unit)
                .map_err(|_| dup_signal(name, &item, spec.span(), locs))?;
            let loc = self.loc(path, &fname, item.clone(), &spec.span());
            locs.signals.insert(fname, loc);
            aux_ids.push((id, item, spec));
        }
        for (id, item, spec) in aux_ids {
            let a = spec.get_ref();
            let target =
                resolve_signal(rep, g, path, &a.integral_of, &format!("{item}.integral_of"))?;
            g.set_aux_derivative(id, target)
                .map_err(|e| rep.at(Some(spec.span()), &item, FormatErrorKind::Build(e)))?;
            if a.output {
                g.signals[id.index()].is_output = true;
            }
        }

        // 7. Modulation of the modulated elements.
        for pl in &placed {
            let Some(node) = pl.node else { continue };
            match &pl.pending {
                Pending::None => {}
                Pending::Modulus(sig) => {
                    let s = resolve_signal(rep, g, path, sig, &format!("{}.signal", pl.item))?;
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
                            &format!("{}.modulation", pl.item),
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
            let s = resolve_signal(rep, g, path, o, &format!("{p}outputs[{i}]"))?;
            g.mark_output(s).map_err(|e| {
                rep.at(
                    Some(o.span()),
                    format!("{p}outputs[{i}]"),
                    FormatErrorKind::Build(e),
                )
            })?;
        }

        // 10. Power ports of a fragment.
        let mut ports = Vec::new();
        if let Some(table) = scope.ports {
            for (name, target) in in_file_order(table) {
                let item = format!("{p}ports.{name}");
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
        end: &EndRef,
        item: &str,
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
            if let Some(node) = g.node_by_name(&format!("{}{}", lookup.path, end.name)) {
                let el = g.element(node);
                return match (el.kind.port_count(), end.port.as_deref()) {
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
            if let Some(pi) = lookup.index.get(end.name.as_str()).map(|i| &instances[*i]) {
                let Some(port) = &end.port else {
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
                            instance: end.name.clone(),
                            what: "power port",
                            port: port.clone(),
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
                name: end.name.clone(),
                scope: scope.fragment.map(str::to_string),
                available: list(&available),
            },
        ))
    }
}

fn parse_port_target(
    rep: Reporter<'_>,
    item: &str,
    span: &Range<usize>,
    s: &str,
) -> Result<EndRef, FormatError> {
    let (name, port) = match s.split_once(':') {
        Some((n, p)) => (n.trim(), Some(p.trim().to_string())),
        None => (s.trim(), None),
    };
    if name.is_empty() || port.as_deref() == Some("") {
        return Err(rep.at(
            Some(span.clone()),
            item,
            FormatErrorKind::BadBondEnd {
                end: s.to_string(),
                expected: "expected `element`, `two_port:1|2` or `instance:port`".into(),
            },
        ));
    }
    Ok(EndRef {
        name: name.to_string(),
        port,
    })
}

fn reserved_t(rep: Reporter<'_>, item: &str, span: Range<usize>) -> FormatError {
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
    item: &str,
) -> Result<SignalId, FormatError> {
    let n = name.get_ref();
    if n == "t" {
        return g
            .time()
            .map_err(|e| rep.at(Some(name.span()), item, FormatErrorKind::Build(e)));
    }
    if let Some(s) = g.signal_by_name(&format!("{path}{n}")) {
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
