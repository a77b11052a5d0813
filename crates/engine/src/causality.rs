//! Causality assignment: the sequential causality assignment procedure
//! (SCAP) of Karnopp, Margolis and Rosenberg, with diagnostics.
//!
//! Order: hand pins, then the fixed causality of sources, each propagated
//! through junctions and two-ports; then storage elements one at a time in
//! preferred integral causality, each propagated; then R elements, each
//! propagated. A storage element that propagation forces into derivative
//! causality and a requirement that contradicts an earlier one are reported
//! as typed errors that name the culprits.
//!
//! R elements whose causality neither sources nor storage fixed get SCAP's
//! arbitrary choice (their preferred form) and are recorded in
//! [`Causality::resistor_choices`]: their equations may form an algebraic
//! loop, which [`algebraic_loop`](crate::algebraic_loop) solves when it is
//! linear. Choices that cannot lead to a solvable loop are refused here with
//! [`ModelError::AlgebraicLoop`]: a nonlinear R chosen arbitrarily, an R
//! field, a junction structure left open with no element to fix it, and a
//! nonlinear law that the choice forced into a form it lacks.

use crate::element::ElementKind;
use crate::error::ModelError;
use crate::graph::BondGraph;
use crate::handles::{BondId, NodeId};
use crate::law::{ResistorForm, ResistorLaw};

/// Which end of a bond imposes its effort (the end *without* the causal
/// stroke imposes the flow). In 20-sim's drawing the stroke sits at the end
/// that receives the effort.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum End {
    /// The bond's `from` node imposes the effort.
    From,
    /// The bond's `to` node imposes the effort.
    To,
}

impl End {
    fn flip(self) -> End {
        match self {
            End::From => End::To,
            End::To => End::From,
        }
    }
}

/// Why a bond got its causality (for diagnostics).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reason {
    /// Pinned by hand.
    Pin,
    /// The fixed causality of a source.
    Source(NodeId),
    /// The preferred integral causality of a storage element.
    Storage(NodeId),
    /// An arbitrary choice at an R element (algebraic loop).
    Resistor(NodeId),
    /// An arbitrary choice at a junction-structure loop.
    Arbitrary,
    /// Implied at `node` by the causality of `by`.
    Propagated {
        /// The junction or two-port whose rule implied it.
        node: NodeId,
        /// The bond whose causality triggered the rule.
        by: BondId,
    },
}

/// An R element whose causality sources and storage left open, so SCAP
/// chose it (its preferred form: resistance when the law has it).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ResistorChoice {
    /// The R element.
    pub resistor: NodeId,
    /// Its bond.
    pub bond: BondId,
    /// The bonds whose causality the choice settled (its own first), in
    /// bond order.
    pub settled: Vec<BondId>,
}

/// The causality of every bond of a graph that has all-integral causality.
#[derive(Clone, Debug)]
pub struct Causality {
    /// For each bond, the end that imposes the effort.
    pub effort_from: Vec<End>,
    /// For each bond, why.
    pub reasons: Vec<Reason>,
    /// The R elements whose causality was chosen rather than implied, in
    /// element order (empty for a graph without algebraic loops). Their
    /// equations may be coupled in an algebraic loop, which compilation
    /// solves when it is linear ([`Model::algebraic_loops`](crate::Model::algebraic_loops)).
    pub resistor_choices: Vec<ResistorChoice>,
}

impl Causality {
    /// The node that imposes the effort on `bond`.
    pub fn effort_setter(&self, g: &BondGraph, bond: BondId) -> NodeId {
        let b = &g.bonds[bond.index()];
        match self.effort_from[bond.index()] {
            End::From => b.from,
            End::To => b.to,
        }
    }
}

struct Assigner<'g> {
    g: &'g BondGraph,
    effort_from: Vec<Option<End>>,
    reasons: Vec<Option<Reason>>,
    queue: Vec<BondId>,
    /// Every bond in the order its causality was set (so that the bonds an
    /// R element's choice settled are a tail of this, not a rescan).
    log: Vec<BondId>,
}

impl<'g> Assigner<'g> {
    fn end_of(&self, b: BondId, node: NodeId) -> End {
        if self.g.bonds[b.index()].from == node {
            End::From
        } else {
            End::To
        }
    }

    /// Does `node` impose the effort on `b`? None while unassigned.
    fn node_sets_effort(&self, b: BondId, node: NodeId) -> Option<bool> {
        self.effort_from[b.index()].map(|e| e == self.end_of(b, node))
    }

    fn pinned(&self, b: BondId) -> bool {
        matches!(self.reasons[b.index()], Some(Reason::Pin))
    }

    /// Requires that `node` does (or does not) impose the effort on `b`.
    fn require(
        &mut self,
        b: BondId,
        node: NodeId,
        node_sets_effort: bool,
        reason: Reason,
        context: &[BondId],
    ) -> Result<(), ModelError> {
        let end = if node_sets_effort {
            self.end_of(b, node)
        } else {
            self.end_of(b, node).flip()
        };
        match self.effort_from[b.index()] {
            None => {
                self.effort_from[b.index()] = Some(end);
                self.reasons[b.index()] = Some(reason);
                self.queue.push(b);
                self.log.push(b);
                Ok(())
            }
            Some(e) if e == end => Ok(()),
            Some(_) => {
                // Locate the conflict at the junction or two-port whose rule
                // is violated, if any; else at the element itself.
                let old = self.reasons[b.index()];
                let mut bonds: Vec<BondId> = context.to_vec();
                if !bonds.contains(&b) {
                    bonds.push(b);
                }
                let at = match (reason, old) {
                    (Reason::Propagated { node, .. }, _) => node,
                    (_, Some(Reason::Propagated { node, by })) => {
                        if !bonds.contains(&by) {
                            bonds.push(by);
                        }
                        node
                    }
                    (Reason::Source(n) | Reason::Storage(n) | Reason::Resistor(n), _) => n,
                    _ => node,
                };
                Err(self.conflict(at, &bonds, matches!(reason, Reason::Pin)))
            }
        }
    }

    fn conflict(&self, at: NodeId, bonds: &[BondId], pin: bool) -> ModelError {
        let g = self.g;
        let el = &g.nodes[at.index()];
        let pinned = pin || bonds.iter().any(|b| self.pinned(*b));
        let mut elements = Vec::new();
        if !el.kind.is_junction() {
            elements.push(el.name.clone());
        }
        for b in bonds {
            let other = g.bonds[b.index()].other(at);
            let name = g.nodes[other.index()].name.clone();
            if !elements.contains(&name) {
                elements.push(name);
            }
        }
        // Name the root elements (sources, storage) behind the conflict too.
        for b in bonds {
            if let Some(root) = self.root_of(*b) {
                let name = g.nodes[root.index()].name.clone();
                if !elements.contains(&name) {
                    elements.push(name);
                }
            }
        }
        ModelError::CausalConflict {
            at: el.name.clone(),
            kind: el.kind.symbol(),
            bonds: bonds
                .iter()
                .map(|b| g.bonds[b.index()].name.clone())
                .collect(),
            elements,
            pinned,
        }
    }

    fn root_of(&self, mut b: BondId) -> Option<NodeId> {
        for _ in 0..self.g.bonds.len() + 1 {
            match self.reasons[b.index()]? {
                Reason::Propagated { by, .. } => b = by,
                Reason::Source(n) | Reason::Storage(n) | Reason::Resistor(n) => return Some(n),
                _ => return None,
            }
        }
        None
    }

    fn propagate(&mut self) -> Result<(), ModelError> {
        while let Some(b) = self.queue.pop() {
            let bond = &self.g.bonds[b.index()];
            for node in [bond.from, bond.to] {
                self.apply_rule(node, b)?;
            }
        }
        Ok(())
    }

    fn apply_rule(&mut self, node: NodeId, trigger: BondId) -> Result<(), ModelError> {
        let g = self.g;
        let reason = Reason::Propagated { node, by: trigger };
        // The graph's own adjacency lists (borrowed from the graph, not
        // from `self`: no copy per rule).
        let adj = g.adjacent(node.index());
        match &g.nodes[node.index()].kind {
            ElementKind::Zero | ElementKind::One => {
                // For a 0-junction the special bond imposes effort on the
                // junction; for a 1-junction the junction imposes effort on
                // the special bond (the special bond imposes the flow).
                let special_is_junction_setting =
                    matches!(g.nodes[node.index()].kind, ElementKind::One);
                let is_special = |s: &Self, x: BondId| {
                    s.node_sets_effort(x, node)
                        .map(|sets| sets == special_is_junction_setting)
                };
                // The special bond, if one is set (counted, not collected:
                // this runs for every bond settled).
                let mut specials = adj
                    .iter()
                    .copied()
                    .filter(|x| is_special(self, *x) == Some(true));
                let (first, more) = (specials.next(), specials.next().is_some());
                if more {
                    let specials: Vec<BondId> = adj
                        .iter()
                        .copied()
                        .filter(|x| is_special(self, *x) == Some(true))
                        .collect();
                    return Err(self.conflict(node, &specials, false));
                }
                if let Some(k) = first {
                    for &x in adj {
                        if x != k {
                            self.require(
                                x,
                                node,
                                !special_is_junction_setting,
                                Reason::Propagated { node, by: k },
                                &[k],
                            )?;
                        }
                    }
                } else {
                    let mut open = adj
                        .iter()
                        .copied()
                        .filter(|x| self.effort_from[x.index()].is_none());
                    let (first, more) = (open.next(), open.next().is_some());
                    if let (Some(b), false) = (first, more) {
                        self.require(b, node, special_is_junction_setting, reason, &[])?;
                    } else if first.is_none() && !adj.is_empty() {
                        // Every bond is ordinary: no bond fixes the junction's
                        // common variable.
                        return Err(self.conflict(node, adj, false));
                    }
                }
            }
            ElementKind::Tf(_) | ElementKind::Gy(_) => {
                let is_tf = matches!(g.nodes[node.index()].kind, ElementKind::Tf(_));
                if adj.len() != 2 {
                    return Ok(());
                }
                let other = if adj[0] == trigger { adj[1] } else { adj[0] };
                if let Some(sets) = self.node_sets_effort(trigger, node) {
                    // TF: exactly one port's effort is imposed by the TF.
                    // GY: both or neither.
                    let want = if is_tf { !sets } else { sets };
                    self.require(other, node, want, reason, &[trigger])?;
                }
            }
            _ => {}
        }
        Ok(())
    }
}

/// The outcome of causality assignment: either all-integral causality, or
/// the first problem found.
pub fn assign(g: &BondGraph) -> Result<Causality, ModelError> {
    let mut a = Assigner {
        g,
        effort_from: vec![None; g.bonds.len()],
        reasons: vec![None; g.bonds.len()],
        queue: Vec::new(),
        log: Vec::with_capacity(g.bonds.len()),
    };

    // 1. Hand pins.
    for (b, end) in &g.pins {
        let setter = match end {
            End::From => g.bonds[b.index()].from,
            End::To => g.bonds[b.index()].to,
        };
        a.require(*b, setter, true, Reason::Pin, &[])?;
        a.propagate()?;
    }

    // 2. Sources.
    for (i, el) in g.nodes.iter().enumerate() {
        let node = NodeId::from_index(i);
        let sets = match el.kind {
            ElementKind::Se(_) => true,
            ElementKind::Sf(_) => false,
            _ => continue,
        };
        if let Some(&b) = g.adjacent(i).first() {
            a.require(b, node, sets, Reason::Source(node), &[])?;
            a.propagate()?;
        }
    }

    // 3. Storage in preferred integral causality.
    for (i, el) in g.nodes.iter().enumerate() {
        let node = NodeId::from_index(i);
        let sets = match el.kind {
            ElementKind::C(_) => true,
            ElementKind::I(_) => false,
            _ => continue,
        };
        if let Some(&b) = g.adjacent(i).first()
            && a.effort_from[b.index()].is_none()
        {
            a.require(b, node, sets, Reason::Storage(node), &[])?;
            a.propagate()?;
        }
    }
    let mut derivative = Vec::new();
    for (i, el) in g.nodes.iter().enumerate() {
        let node = NodeId::from_index(i);
        let want = match el.kind {
            ElementKind::C(_) => true,
            ElementKind::I(_) => false,
            _ => continue,
        };
        if let Some(&b) = g.adjacent(i).first()
            && a.node_sets_effort(b, node) != Some(want)
        {
            derivative.push((node, b));
        }
    }
    if let Some(&(node, b)) = derivative.first() {
        return Err(derivative_error(g, &a, node, b, &derivative));
    }

    // 4. R elements. A choice at a linear R may start a linear algebraic
    // loop that compilation solves; everything else that needs a choice is
    // refused below with the elements and bonds involved.
    let mut choices: Vec<ResistorChoice> = Vec::new();
    let mut loop_resistors = Vec::new();
    let mut loop_bonds = Vec::new();
    let mut nonlinear = Vec::new();
    for (i, el) in g.nodes.iter().enumerate() {
        let node = NodeId::from_index(i);
        let ElementKind::R { law, .. } = &el.kind else {
            continue;
        };
        if let Some(&b) = g.adjacent(i).first()
            && a.effort_from[b.index()].is_none()
        {
            let sets = law.form() != ResistorForm::Conductance;
            let before = a.log.len();
            a.require(b, node, sets, Reason::Resistor(node), &[])?;
            a.propagate()?;
            loop_resistors.push(el.name.clone());
            if !matches!(law, ResistorLaw::Linear(_)) {
                nonlinear.push(el.name.clone());
            }
            let mut settled: Vec<BondId> = a.log[before..].to_vec();
            settled.sort();
            loop_bonds.extend(settled.iter().map(|k| g.bonds[k.index()].name.clone()));
            choices.push(ResistorChoice {
                resistor: node,
                bond: b,
                settled,
            });
        }
    }
    // R fields: every port in resistance causality.
    let mut refused = !nonlinear.is_empty();
    for (i, el) in g.nodes.iter().enumerate() {
        let node = NodeId::from_index(i);
        if !matches!(el.kind, ElementKind::RField { .. }) {
            continue;
        }
        let bonds = g.adjacent(i);
        let mut any = false;
        for &b in bonds {
            if a.effort_from[b.index()].is_none() {
                let before = a.log.len();
                a.require(b, node, true, Reason::Resistor(node), &[])?;
                a.propagate()?;
                any = true;
                let mut settled: Vec<BondId> = a.log[before..].to_vec();
                settled.sort();
                loop_bonds.extend(settled.iter().map(|k| g.bonds[k.index()].name.clone()));
            }
        }
        if any {
            loop_resistors.push(el.name.clone());
            nonlinear.push(el.name.clone());
            refused = true;
        }
    }
    // 5. Junction-structure loops left open (the scan resumes where it
    // stopped: bonds before it are all set).
    let mut scan = 0;
    while let Some(k) = a.effort_from[scan..]
        .iter()
        .position(|e| e.is_none())
        .map(|k| k + scan)
    {
        scan = k;
        let b = BondId::from_index(k);
        let from = g.bonds[k].from;
        a.require(b, from, true, Reason::Arbitrary, &[])?;
        a.propagate()?;
        loop_bonds.push(g.bonds[k].name.clone());
        refused = true;
    }
    let loop_error = |nonlinear: Vec<String>| ModelError::AlgebraicLoop {
        resistors: loop_resistors.clone(),
        bonds: loop_bonds.clone(),
        nonlinear,
    };
    if refused {
        return Err(loop_error(nonlinear));
    }

    // Nonlinear R laws must support the form they got.
    for (i, el) in g.nodes.iter().enumerate() {
        let node = NodeId::from_index(i);
        if let ElementKind::RField { .. } = el.kind {
            if g.adjacent(i)
                .iter()
                .any(|b| a.node_sets_effort(*b, node) != Some(true))
            {
                if !choices.is_empty() {
                    return Err(loop_error(vec![el.name.clone()]));
                }
                return Err(ModelError::UnsupportedResistorForm {
                    element: el.name.clone(),
                    needed: "conductance (flow = f(effort))",
                });
            }
            continue;
        }
        let ElementKind::R { law, .. } = &el.kind else {
            continue;
        };
        if let Some(&b) = g.adjacent(i).first() {
            let sets = a.node_sets_effort(b, node) == Some(true);
            let unsupported = matches!(
                (law.form(), sets),
                (ResistorForm::Conductance, true) | (ResistorForm::Resistance, false)
            );
            if unsupported && !choices.is_empty() {
                // The choice forced the law into a form it lacks: the loop
                // it starts is nonlinear anyway.
                return Err(loop_error(vec![el.name.clone()]));
            }
            match (law.form(), sets) {
                (ResistorForm::Conductance, true) => {
                    return Err(ModelError::UnsupportedResistorForm {
                        element: el.name.clone(),
                        needed: "resistance (effort = f(flow))",
                    });
                }
                (ResistorForm::Resistance, false) => {
                    return Err(ModelError::UnsupportedResistorForm {
                        element: el.name.clone(),
                        needed: "conductance (flow = f(effort))",
                    });
                }
                _ => {}
            }
        }
    }

    Ok(Causality {
        effort_from: a
            .effort_from
            .into_iter()
            .map(|e| e.unwrap_or(End::From))
            .collect(),
        reasons: a
            .reasons
            .into_iter()
            .map(|r| r.unwrap_or(Reason::Arbitrary))
            .collect(),
        resistor_choices: choices,
    })
}

fn derivative_error(
    g: &BondGraph,
    a: &Assigner<'_>,
    node: NodeId,
    bond: BondId,
    all: &[(NodeId, BondId)],
) -> ModelError {
    // Walk the reasons back from the storage element's bond to the root.
    let mut path = vec![g.nodes[node.index()].name.clone()];
    let mut b = bond;
    let mut root = None;
    for _ in 0..g.bonds.len() + 1 {
        path.push(format!("bond `{}`", g.bonds[b.index()].name));
        match a.reasons[b.index()] {
            Some(Reason::Propagated { node: via, by }) => {
                path.push(g.nodes[via.index()].name.clone());
                b = by;
            }
            Some(Reason::Source(n)) | Some(Reason::Storage(n)) | Some(Reason::Resistor(n)) => {
                root = Some(n);
                path.push(g.nodes[n.index()].name.clone());
                break;
            }
            Some(Reason::Pin) => {
                path.push("a hand-pinned causality".to_string());
                break;
            }
            _ => break,
        }
    }
    path.reverse();
    let el = &g.nodes[node.index()];
    let root_name = root.map(|r| g.nodes[r.index()].name.clone());
    let root_is_same_kind = root.is_some_and(|r| {
        std::mem::discriminant(&g.nodes[r.index()].kind) == std::mem::discriminant(&el.kind)
    });
    let hint = match (&el.kind, root_name) {
        (ElementKind::I(_), Some(r)) if root_is_same_kind => format!(
            "the inertias `{r}` and `{}` are rigidly coupled: merge them into one I element, or add a compliance (C) between them",
            el.name
        ),
        (ElementKind::C(_), Some(r)) if root_is_same_kind => format!(
            "the compliances `{r}` and `{}` are coupled without an inertia or resistance between them: merge them into one C element, or add an inertia (I) between them",
            el.name
        ),
        (ElementKind::I(_), Some(r)) => format!(
            "`{r}` fixes the flow of inertia `{}`: remove the inertia, or add a compliance (C) between them",
            el.name
        ),
        (_, Some(r)) => format!(
            "`{r}` fixes the effort of compliance `{}`: remove the compliance, or add an inertia (I) or resistance between them",
            el.name
        ),
        _ => "add a storage element to decouple it".to_string(),
    };
    ModelError::DerivativeCausality {
        elements: all
            .iter()
            .map(|(n, _)| g.nodes[n.index()].name.clone())
            .collect(),
        path,
        hint,
    }
}
