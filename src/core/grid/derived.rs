//! What a grid computes from its cells once and keeps (the move table, component labels), what
//! a map update takes over from the grid before, and the scratch memory learning runs hand on.

use super::change::MapChange;
use super::Grid;
use crate::core::cell::CellId;
use crate::core::moves::{components, relabel, MoveTable, NO_COMPONENT};
use std::any::Any;
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

/// What is computed from the cells once and kept: the move table and component labels.
/// Compared as always equal (it follows from the cells) and dropped whenever a cell changes.
#[derive(Clone, Default)]
pub(super) struct Derived {
    pub(super) moves: OnceLock<MoveTable>,
    pub(super) components: OnceLock<Arc<[u32]>>,
    scratch: ScratchSlot,
}

/// Per-cell scratch memory that learning runs on this grid hand on to each other, so a query
/// allocates (and the OS zeroes) nothing map-sized. Type-erased: the grid does not know learners.
#[derive(Default)]
struct ScratchSlot(Mutex<Option<Box<dyn Any + Send>>>);

impl ScratchSlot {
    /// The slot, locked (a panic while it was held leaves nothing worse than a stale box).
    fn lock(&self) -> MutexGuard<'_, Option<Box<dyn Any + Send>>> {
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }
}

impl Clone for ScratchSlot {
    fn clone(&self) -> Self {
        ScratchSlot::default()
    }
}

impl PartialEq for Derived {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for Derived {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Derived")
    }
}

impl Grid {
    /// Builds what queries share (the move table and component labels) now rather than on the
    /// first query: a map is prepared once, as a costmap is, and then serves many plans.
    pub fn prepare(&self) {
        if let Some(c) = (0..self.len() as u32).map(CellId).next() {
            self.connected(c, c);
        }
    }

    /// Takes what `old` computed from its cells (the move table, component labels) over to
    /// this grid, `change` being what differs between the two (`MapChange::between(old,
    /// self)`): as it is when no cell became blocked or free (costs alone changed), the move
    /// table patched around the cells that did. Nothing is taken from a grid of another shape
    /// or connectivity, or one that built nothing yet; what is not taken is built on first
    /// use. A costmap update moves a few hundred cells of a map of millions: rebuilding the
    /// table and labels for each was most of its intake. The labels follow the cells that
    /// flipped ([`crate::core::moves::relabel`]) unless a component may have split or joined
    /// there; then they are flooded again on first use.
    pub fn inherit_derived(&self, old: &Grid, change: &MapChange) {
        if old.width != self.width
            || old.height != self.height
            || old.connectivity != self.connectivity
        {
            return;
        }
        let Some(moves) = old.derived.moves.get() else {
            return;
        };
        let flipped: Vec<CellId> = change
            .new_obstacles()
            .iter()
            .chain(change.freed())
            .copied()
            .collect();
        if flipped.is_empty() {
            let _ = self.derived.moves.set(moves.clone());
            if let Some(labels) = old.derived.components.get() {
                let _ = self.derived.components.set(Arc::clone(labels));
            }
            return;
        }
        let mut patched = moves.clone();
        patched.patch(
            self.width as usize,
            self.height as usize,
            self.connectivity.offsets(),
            &self.blocked,
            &flipped,
        );
        let labels = old.derived.components.get().and_then(|old_labels| {
            relabel(
                &patched,
                self.width as usize,
                old_labels,
                change.new_obstacles(),
                change.freed(),
            )
        });
        let _ = self.derived.moves.set(patched);
        if let Some(labels) = labels {
            let _ = self.derived.components.set(labels.into());
        }
    }

    /// Makes this grid the successor of `old` after `change`, a map update of the same shape:
    /// the move table and labels taken over from `old` ([`Grid::inherit_derived`]), built
    /// where that could not be ([`Grid::prepare`]), and learning's scratch memory moved over
    /// ([`Grid::adopt_scratch`]). A plan on a grid without scratch first allocates and fills
    /// its map-sized arrays: on a 5 cm costmap of 4.5 million cells that took a plan from
    /// 1.8 ms to 46 ms (median of 20 queries), on the Nav2 depot's costmap from 1.3 to 2.3 ms.
    pub fn succeed(&self, old: &Grid, change: &MapChange) {
        self.inherit_derived(old, change);
        self.prepare();
        self.adopt_scratch(old);
    }

    /// Takes the scratch memory a previous learning run left, if it is a `T`.
    pub fn take_scratch<T: Any + Send>(&self) -> Option<T> {
        let mut slot = self.derived.scratch.lock();
        let boxed = slot.take()?;
        match boxed.downcast::<T>() {
            Ok(t) => Some(*t),
            Err(other) => {
                *slot = Some(other);
                None
            }
        }
    }

    /// Leaves scratch memory for the next learning run on this grid.
    pub fn put_scratch<T: Any + Send>(&self, scratch: T) {
        let mut slot = self.derived.scratch.lock();
        *slot = Some(Box::new(scratch));
    }

    /// Takes over the scratch memory `other` holds (a map update of the same size: the next
    /// learning run here then allocates nothing map-sized either).
    pub fn adopt_scratch(&self, other: &Grid) {
        if self.len() != other.len() || std::ptr::eq(self, other) {
            return;
        }
        let taken = other.derived.scratch.lock().take();
        if let Some(t) = taken {
            *self.derived.scratch.lock() = Some(t);
        }
    }

    /// Every move's outcome, built on first use and kept until a cell changes.
    pub fn moves(&self) -> &MoveTable {
        self.derived.moves.get_or_init(|| {
            MoveTable::for_rows(
                self.width as usize,
                self.height as usize,
                self.connectivity.offsets(),
                &self.blocked,
            )
        })
    }

    /// Whether `a` and `b` are free and joined by legal moves (component labels, built on first
    /// use and kept until a cell changes).
    pub fn connected(&self, a: CellId, b: CellId) -> bool {
        let labels = self
            .derived
            .components
            .get_or_init(|| components(self.moves(), |c| self.is_blocked(c)).into());
        labels[a.index()] != NO_COMPONENT && labels[a.index()] == labels[b.index()]
    }
}
