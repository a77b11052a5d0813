//! Graphviz DOT output of a bond graph.
//!
//! Drawing conventions:
//!
//! * Every element and junction is a node labelled `KIND:name` (`C:spring`,
//!   `0:node`, `MSe:force`); junction nodes are circles, elements boxes.
//! * Every bond is an edge drawn from its `from` node to its `to` node, with
//!   `dir=both`. The **power half-arrow** is the arrowhead at the `to` end:
//!   `lvee` (the left half of an arrow), so the half-arrow points the way
//!   positive power flows.
//! * With causality, the **causal stroke** is a `tee` at the end that
//!   *receives* the effort (the end opposite to the node that imposes it),
//!   as in Karnopp, Margolis and Rosenberg and in 20-sim. When the stroke is
//!   at the `to` end it shares the arrowhead with the half-arrow:
//!   `arrowhead="teelvee"` (the stroke nearest the node); when it is at the
//!   `from` end it is the arrowtail: `arrowtail="tee"`. Each bond edge also
//!   carries a `comment` attribute spelling the causality out
//!   (`effort: a -> b`).
//! * Signals (inputs, detectors, auxiliary states, functions, constants,
//!   time) are plain-text nodes (`input:name`, `De:name`, `Df:name`,
//!   `aux:name`, `fn:name`, `lin:name`, `const:name`, `state:name`, `time:t`), and every
//!   signal connection is a **dashed** edge in the direction information
//!   flows (a detector's edge starts at the detected bond's `to` node).
//!   Aliases (bound signal ports) are drawn as their targets.
//!
//! Fragment instances are recognised by the path names the engine gives
//! what they contain (`instance.element`, nested as `a.b.element`):
//!
//! * At full depth ([`BondGraph::to_dot`]) every instance is a DOT cluster
//!   (`subgraph cluster_N { label="corner_fl"; ... }`), nested as the
//!   instances are.
//! * At depth d ([`BondGraph::to_dot_depth`]) every element and signal whose
//!   path has more than d parts is folded into the box of its instance at
//!   depth d (the first d parts): one node drawn as a table whose title row
//!   is the instance and whose other rows are its **ports**, the elements
//!   and signals inside it that a bond or signal edge connects to something
//!   outside (`KIND:local name`). Bonds and signal edges inside a box are
//!   not drawn; those that cross are drawn to the port, with their
//!   half-arrows and causal strokes.

use std::collections::{BTreeMap, HashMap};
use std::fmt::Write;

use crate::causality::{Causality, End};
use crate::graph::BondGraph;
use crate::handles::SignalId;
use crate::model::Model;
use crate::signal::SignalKind;

fn esc(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

/// Escapes text for a Graphviz HTML-like label.
fn html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Where an edge ends: a node of its own, or a port of an instance box.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
enum End2 {
    Node(String),
    /// A box and the port's label; the port is registered only when an
    /// edge to it is drawn.
    Port {
        group: usize,
        label: String,
    },
}

/// An instance box at the chosen depth.
struct Group {
    path: String,
    ports: Vec<String>,
    port_index: HashMap<String, usize>,
}

/// Places elements and signals: drawn alone, or folded into a box.
struct Layout {
    depth: Option<usize>,
    groups: Vec<Group>,
    group_index: HashMap<String, usize>,
}

/// An item folded into a box: (group path, local label).
enum Place {
    Alone,
    Folded(String, String),
}

impl Layout {
    fn place(&self, name: &str) -> Place {
        let Some(d) = self.depth else {
            return Place::Alone;
        };
        let parts: Vec<&str> = name.split('.').collect();
        if parts.len() <= d {
            return Place::Alone;
        }
        Place::Folded(parts[..d].join("."), parts[d..].join("."))
    }

    fn group(&mut self, path: &str) -> usize {
        if let Some(g) = self.group_index.get(path) {
            return *g;
        }
        let g = self.groups.len();
        self.groups.push(Group {
            path: path.to_string(),
            ports: Vec::new(),
            port_index: HashMap::new(),
        });
        self.group_index.insert(path.to_string(), g);
        g
    }

    /// The end for an item named `name` with node id `id` and kind `kind`.
    fn end(&mut self, id: String, name: &str, kind: &str) -> End2 {
        match self.place(name) {
            Place::Alone => End2::Node(id),
            Place::Folded(path, local) => End2::Port {
                group: self.group(&path),
                label: format!("{kind}:{local}"),
            },
        }
    }

    /// The DOT text of an end of a drawn edge, registering its port.
    fn end_text(&mut self, e: &End2) -> String {
        match e {
            End2::Node(id) => id.clone(),
            End2::Port { group, label } => {
                let g = &mut self.groups[*group];
                let port = match g.port_index.get(label) {
                    Some(p) => *p,
                    None => {
                        g.ports.push(label.clone());
                        g.port_index.insert(label.clone(), g.ports.len() - 1);
                        g.ports.len() - 1
                    }
                };
                format!("g{group}:p{port}")
            }
        }
    }
}

/// The clusters an item named `name` sits in: every proper prefix of its
/// path, down to `limit` parts.
fn cluster_path(name: &str, limit: usize) -> Vec<String> {
    let parts: Vec<&str> = name.split('.').collect();
    let upto = parts.len().saturating_sub(1).min(limit);
    (1..=upto).map(|k| parts[..k].join(".")).collect()
}

/// Node lines grouped by cluster, emitted as nested `subgraph cluster_N`.
#[derive(Default)]
struct Clusters {
    lines: BTreeMap<String, Vec<String>>,
    children: BTreeMap<String, Vec<String>>,
}

impl Clusters {
    fn add(&mut self, path: &[String], line: String) {
        let mut parent = String::new();
        for p in path {
            let kids = self.children.entry(parent.clone()).or_default();
            if !kids.contains(p) {
                kids.push(p.clone());
            }
            parent = p.clone();
        }
        self.lines.entry(parent).or_default().push(line);
    }

    fn emit(&self, out: &mut String, at: &str, indent: usize, counter: &mut usize) {
        let pad = "  ".repeat(indent);
        for line in self.lines.get(at).into_iter().flatten() {
            let _ = writeln!(out, "{pad}{line}");
        }
        for child in self.children.get(at).into_iter().flatten() {
            let label = child.rsplit('.').next().unwrap_or(child);
            let _ = writeln!(
                out,
                "{pad}subgraph cluster_{} {{\n{pad}  label=\"{}\"; style=rounded; color=\"#999999\";",
                *counter,
                esc(label)
            );
            *counter += 1;
            self.emit(out, child, indent + 1, counter);
            let _ = writeln!(out, "{pad}}}");
        }
    }
}

impl BondGraph {
    /// The graph in Graphviz DOT, with the causal strokes drawn when
    /// `causality` is given, every element and signal at full depth and
    /// fragment instances as clusters.
    ///
    /// Conventions: nodes are labelled `KIND:name`; a bond `a -> b` is an
    /// edge `a -> b` with the power half-arrow `lvee` at `b`; the causal
    /// stroke `tee` sits at the end that receives the effort, so a bond
    /// whose effort `a` imposes has `arrowhead="teelvee"`, and one whose
    /// effort `b` imposes has `arrowtail="tee"` (and the plain half-arrow
    /// `arrowhead="lvee"`). Every bond edge has `dir=both` and, with
    /// causality, a `comment="effort: setter -> receiver"`. Signals are
    /// plain-text nodes (`input:u`, `De:name`, `Df:name`, `aux:name`, ...)
    /// and signal edges are dashed.
    ///
    /// ```
    /// use bondsim_engine::{BondGraph, StorageLaw};
    /// let mut g = BondGraph::new();
    /// let s = g.se("push", 1.0).unwrap();
    /// let m = g.inertia("mass", StorageLaw::Linear(1.0), "kg m/s").unwrap();
    /// g.bond(s, m).unwrap();
    /// let model = g.compile().unwrap();
    /// let dot = model.to_dot();
    /// assert!(dot.contains("label=\"Se:push\""));
    /// // The source imposes the effort on the mass: stroke at the mass end.
    /// assert!(dot.contains("n0 -> n1 [dir=both, arrowhead=\"teelvee\", arrowtail=\"none\""));
    /// ```
    pub fn to_dot(&self, causality: Option<&Causality>) -> String {
        self.to_dot_depth(causality, None)
    }

    /// The graph in Graphviz DOT down to instance depth `depth`: with
    /// `Some(d)`, everything inside an instance d levels down is folded
    /// into one box showing the instance's ports (see the module
    /// documentation); `None` (or `Some(0)`) is [`to_dot`](Self::to_dot).
    ///
    /// ```
    /// use bondsim_engine::{BondGraph, StorageLaw};
    /// // A fragment: a mass on a 1-junction, its port the junction.
    /// let mut frag = BondGraph::new();
    /// let j = frag.one("v").unwrap();
    /// let m = frag.inertia("m", StorageLaw::Linear(1.0), "kg m/s").unwrap();
    /// frag.bond(j, m).unwrap();
    /// frag.expose("hub", j).unwrap();
    /// let mut g = BondGraph::new();
    /// let push = g.se("push", 1.0).unwrap();
    /// let cart = g.instantiate("cart", &frag, &[]).unwrap();
    /// g.bond(push, cart.port("hub").unwrap()).unwrap();
    /// let dot = g.compile().unwrap().to_dot_depth(Some(1));
    /// // One box for the instance, with the junction as its port; the bond
    /// // inside (v -> m) is not drawn.
    /// assert!(dot.contains("<b>cart</b>") && dot.contains("1:v"));
    /// assert_eq!(dot.matches("dir=both").count(), 1);
    /// ```
    pub fn to_dot_depth(&self, causality: Option<&Causality>, depth: Option<usize>) -> String {
        let depth = depth.filter(|d| *d > 0);
        let mut layout = Layout {
            depth,
            groups: Vec::new(),
            group_index: HashMap::new(),
        };
        // Edges with their ends; ports are registered in drawing order.
        let mut edges: Vec<(End2, End2, String)> = Vec::new();
        let mut push_edge = |from: End2, to: End2, attrs: String| {
            if let (End2::Port { group: a, .. }, End2::Port { group: b, .. }) = (&from, &to)
                && a == b
            {
                return;
            }
            edges.push((from, to, attrs));
        };
        let node_end = |layout: &mut Layout, id: crate::handles::NodeId| {
            let el = self.element(id);
            layout.end(format!("n{}", id.index()), &el.name, el.kind.symbol())
        };
        let resolve = |mut sid: SignalId| {
            for _ in 0..self.signals.len() {
                match self.signals[sid.index()].kind {
                    SignalKind::Alias(t) => sid = t,
                    _ => break,
                }
            }
            sid
        };
        let prefix = |kind: &SignalKind| -> Option<&'static str> {
            Some(match kind {
                SignalKind::Input => "input",
                SignalKind::Effort(_) => "De",
                SignalKind::Flow(_) => "Df",
                SignalKind::State(_) => "state",
                SignalKind::Aux { .. } => "aux",
                SignalKind::Function { .. } => "fn",
                SignalKind::Linear { .. } => "lin",
                SignalKind::Constant(_) => "const",
                SignalKind::Product(..) => "product",
                SignalKind::Component { .. } => "fn",
                SignalKind::Time => "time",
                SignalKind::Port => "port",
                SignalKind::Alias(_) => return None,
            })
        };
        let signal_end = |layout: &mut Layout, sid: SignalId| {
            let sid = resolve(sid);
            let sig = &self.signals[sid.index()];
            let kind = prefix(&sig.kind).unwrap_or("signal");
            layout.end(format!("s{}", sid.index()), &sig.name, kind)
        };
        for (id, b) in self.bonds() {
            let (head, tail, comment) = match causality.map(|c| c.effort_from[id.index()]) {
                // `from` imposes the effort: `to` receives it, stroke at `to`.
                Some(End::From) => (
                    "teelvee",
                    "none",
                    format!(
                        ", comment=\"effort: {} -> {}\"",
                        esc(&self.element(b.from).name),
                        esc(&self.element(b.to).name)
                    ),
                ),
                Some(End::To) => (
                    "lvee",
                    "tee",
                    format!(
                        ", comment=\"effort: {} -> {}\"",
                        esc(&self.element(b.to).name),
                        esc(&self.element(b.from).name)
                    ),
                ),
                None => ("lvee", "none", String::new()),
            };
            let from = node_end(&mut layout, b.from);
            let to = node_end(&mut layout, b.to);
            push_edge(
                from,
                to,
                format!(
                    "dir=both, arrowhead=\"{head}\", arrowtail=\"{tail}\", label=\"{}\"{comment}",
                    esc(&b.name)
                ),
            );
        }
        let dashed = "style=dashed, arrowhead=normal";
        for (sid, sig) in self.signals() {
            if matches!(sig.kind, SignalKind::Alias(_)) {
                continue;
            }
            let me = |layout: &mut Layout| signal_end(layout, sid);
            match &sig.kind {
                SignalKind::Effort(b) | SignalKind::Flow(b) => {
                    let bond = self.bond_info(*b);
                    let from = node_end(&mut layout, bond.to);
                    let to = me(&mut layout);
                    push_edge(from, to, format!("{dashed}, label=\"{}\"", esc(&bond.name)));
                }
                SignalKind::State(n) => {
                    let from = node_end(&mut layout, *n);
                    let to = me(&mut layout);
                    push_edge(from, to, dashed.to_string());
                }
                SignalKind::Aux { derivative } => {
                    let from = signal_end(&mut layout, *derivative);
                    let to = me(&mut layout);
                    push_edge(from, to, format!("{dashed}, label=\"integral\""));
                }
                SignalKind::Function { args, .. } => {
                    for a in args {
                        let from = signal_end(&mut layout, *a);
                        let to = me(&mut layout);
                        push_edge(from, to, dashed.to_string());
                    }
                }
                SignalKind::Linear { terms, .. } => {
                    for (_, a) in terms {
                        let from = signal_end(&mut layout, *a);
                        let to = me(&mut layout);
                        push_edge(from, to, dashed.to_string());
                    }
                }
                _ => {}
            }
        }
        for (id, el) in self.elements() {
            for m in el.kind.signals() {
                let from = signal_end(&mut layout, m);
                let to = node_end(&mut layout, id);
                push_edge(from, to, dashed.to_string());
            }
        }
        let edges: Vec<String> = edges
            .into_iter()
            .map(|(from, to, attrs)| {
                let (a, b) = (layout.end_text(&from), layout.end_text(&to));
                format!("{a} -> {b} [{attrs}];")
            })
            .collect();
        // Nodes: those drawn alone inside their clusters, then the boxes.
        let limit = depth.unwrap_or(usize::MAX);
        let mut clusters = Clusters::default();
        let mut boxes: Vec<String> = Vec::new();
        for (id, el) in self.elements() {
            match layout.place(&el.name) {
                Place::Alone => {
                    let shape = if el.kind.is_junction() {
                        "circle"
                    } else {
                        "box"
                    };
                    clusters.add(
                        &cluster_path(&el.name, limit),
                        format!(
                            "n{} [label=\"{}:{}\", shape={shape}];",
                            id.index(),
                            el.kind.symbol(),
                            esc(&el.name)
                        ),
                    );
                }
                Place::Folded(path, _) => boxes.push(path),
            }
        }
        for (sid, sig) in self.signals() {
            let Some(p) = prefix(&sig.kind) else { continue };
            match layout.place(&sig.name) {
                Place::Alone => clusters.add(
                    &cluster_path(&sig.name, limit),
                    format!(
                        "s{} [label=\"{p}:{}\", shape=plaintext];",
                        sid.index(),
                        esc(&sig.name)
                    ),
                ),
                Place::Folded(path, _) => boxes.push(path),
            }
        }
        for path in boxes {
            layout.group(&path);
        }
        for (k, g) in layout.groups.iter().enumerate() {
            let name = g.path.rsplit('.').next().unwrap_or(&g.path);
            let mut label = format!(
                "<table border=\"1\" cellborder=\"0\" cellspacing=\"0\" cellpadding=\"3\"><tr><td bgcolor=\"#dddddd\"><b>{}</b></td></tr>",
                html(name)
            );
            for (j, port) in g.ports.iter().enumerate() {
                let _ = write!(label, "<tr><td port=\"p{j}\">{}</td></tr>", html(port));
            }
            label.push_str("</table>");
            clusters.add(
                &cluster_path(&g.path, limit),
                format!("g{k} [shape=plaintext, label=<{label}>];"),
            );
        }
        let mut s = String::from("digraph bondgraph {\n");
        s.push_str("  rankdir=LR;\n  node [fontname=\"Helvetica\"];\n  edge [fontname=\"Helvetica\", fontsize=10];\n");
        let mut counter = 0;
        clusters.emit(&mut s, "", 1, &mut counter);
        for e in edges {
            let _ = writeln!(s, "  {e}");
        }
        s.push_str("}\n");
        s
    }
}

impl Model {
    /// The model's graph in Graphviz DOT with its causal strokes; see
    /// [`BondGraph::to_dot`] for the drawing conventions.
    ///
    /// ```
    /// # use bondsim_engine::{BondGraph, StorageLaw};
    /// let mut g = BondGraph::new();
    /// let j = g.zero("node").unwrap();
    /// let c = g.compliance("cap", StorageLaw::Linear(1e3), "C").unwrap();
    /// let i = g.sf("current", 2.0).unwrap();
    /// g.bond(i, j).unwrap();
    /// g.bond(j, c).unwrap();
    /// let dot = g.compile().unwrap().to_dot();
    /// assert!(dot.starts_with("digraph"));
    /// // The capacitor imposes the effort on the junction: stroke at the
    /// // junction end, the bond's tail.
    /// assert!(dot.contains("n0 -> n1 [dir=both, arrowhead=\"lvee\", arrowtail=\"tee\""));
    /// ```
    pub fn to_dot(&self) -> String {
        self.graph().to_dot(Some(self.causality()))
    }

    /// The model's graph down to instance depth `depth`, with its causal
    /// strokes; see [`BondGraph::to_dot_depth`].
    pub fn to_dot_depth(&self, depth: Option<usize>) -> String {
        self.graph().to_dot_depth(Some(self.causality()), depth)
    }
}
