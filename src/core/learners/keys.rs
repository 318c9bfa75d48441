//! The look-ahead search's heap entries and the order they are popped in: keys quantized so
//! that a plateau of equally good cells ties, ties to the deeper cell.

use std::cmp::Ordering;

/// A heap entry, largest `order` first; ties prefer a kept path's exact tail, then cells next
/// to it, then deeper cells, then lower indices.
#[derive(Clone, Copy, Debug)]
pub(super) struct Entry {
    /// The key as an ordered integer: a test's key to [`KEY_QUANTUM`] ([`quantized`]), a
    /// backup value exactly ([`exact_order`]).
    pub(super) order: i64,
    /// A test: the reward gathered from the root. A backup: the value itself.
    pub(super) reward: f64,
    /// The depth in the low [`DEPTH_BITS`] bits, and above them the tie-break rank of the cell
    /// ([`super::guide::RANK_EXACT`], [`super::guide::RANK_NEAR`]).
    pub(super) depth: u32,
    pub(super) cell: u32,
}

/// Keys per unit of value the best-first order tells apart: 2^24, a step's cost to about 6e-8.
///
/// A key sums octile lengths (and cost factors) in an order that depends on the route, and
/// the cells of a plateau of equally good cells on open ground differ in the last bits of
/// theirs. Compared exactly, that rounding noise ordered them, and the search spread over the
/// whole plateau (on the Nav2 depot it tested 179,305 cells for 20 queries where A* expanded
/// 172,611). Compared to this quantum, they tie, ties go to the deeper cell, and the search
/// runs along the plateau to the goal. The path found costs the optimum to one quantum: the
/// goal is taken when no other key is more than a quantum above its own.
const KEY_QUANTUM: f64 = (1u64 << 24) as f64;

/// A test's key as an ordered integer (monotone, ties within [`KEY_QUANTUM`]).
#[inline]
pub(super) fn quantized(key: f64) -> i64 {
    (key * KEY_QUANTUM) as i64
}

/// `value` as an integer ordered as `f64::total_cmp` orders values: the Dijkstra backup's
/// order is exact.
#[inline]
pub(super) fn exact_order(value: f64) -> i64 {
    let bits = value.to_bits() as i64;
    bits ^ (((bits >> 63) as u64) >> 1) as i64
}

/// Bits of [`Entry::depth`] that hold the depth.
pub(super) const DEPTH_BITS: u32 = 30;

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        self.order
            .cmp(&other.order)
            .then(self.depth.cmp(&other.depth))
            .then(other.cell.cmp(&self.cell))
    }
}
