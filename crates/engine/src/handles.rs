//! Typed handles into a [`BondGraph`](crate::BondGraph)'s arenas.
//!
//! Handles are arena indices wrapped in distinct types so that a node can
//! never be passed where a bond is expected. Each handle the building API
//! returns also carries the identity of the graph that issued it: passing it
//! to another graph is an error ([`BuildError::ForeignHandle`]), not a bond
//! to whatever node has the same index there. Two handles compare equal when
//! their indices are equal (a handle is only meaningful for its graph).
//! A clone of a graph accepts the handles of the original.
//!
//! [`BuildError::ForeignHandle`]: crate::BuildError::ForeignHandle

use std::fmt;
use std::hash::{Hash, Hasher};
use std::sync::atomic::{AtomicU32, Ordering};

/// A fresh graph identity (never 0, which marks handles made inside the
/// engine that are valid for the graph they are used in).
pub(crate) fn next_graph_id() -> u32 {
    static NEXT: AtomicU32 = AtomicU32::new(1);
    let id = NEXT.fetch_add(1, Ordering::Relaxed);
    if id == 0 {
        NEXT.fetch_add(1, Ordering::Relaxed)
    } else {
        id
    }
}

macro_rules! handle {
    ($(#[$doc:meta])* $name:ident, $prefix:literal) => {
        $(#[$doc])*
        #[derive(Clone, Copy)]
        pub struct $name {
            index: u32,
            graph: u32,
        }

        impl $name {
            /// The arena index of this handle.
            pub fn index(self) -> usize {
                self.index as usize
            }
            pub(crate) fn from_index(i: usize) -> Self {
                Self { index: i as u32, graph: 0 }
            }
            /// The same handle, marked as issued by graph `graph`.
            pub(crate) fn of_graph(self, graph: u32) -> Self {
                Self { graph, ..self }
            }
            /// Whether graph `graph` may use this handle.
            pub(crate) fn belongs_to(self, graph: u32) -> bool {
                self.graph == 0 || self.graph == graph
            }
        }

        impl PartialEq for $name {
            fn eq(&self, other: &Self) -> bool {
                self.index == other.index
            }
        }
        impl Eq for $name {}
        impl Hash for $name {
            fn hash<H: Hasher>(&self, state: &mut H) {
                self.index.hash(state)
            }
        }
        impl PartialOrd for $name {
            fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
                Some(self.cmp(other))
            }
        }
        impl Ord for $name {
            fn cmp(&self, other: &Self) -> std::cmp::Ordering {
                self.index.cmp(&other.index)
            }
        }

        impl fmt::Debug for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, concat!($prefix, "{}"), self.index)
            }
        }
    };
}

handle!(
    /// A node of the graph: an element or a junction.
    NodeId,
    "n"
);
handle!(
    /// A bond between two nodes.
    BondId,
    "b"
);
handle!(
    /// A signal: a model input, a detector, an auxiliary state, a function of
    /// other signals, a constant, time, or an unbound fragment signal port.
    SignalId,
    "s"
);
