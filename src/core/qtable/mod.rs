//! The Q-table: one row of action values per cell.

use super::cell::{CellId, Coord};
use super::deferred::Deferred;
use super::env::Env;
use super::move_penalties::MovePenalties;
use super::prior::ObstacleFreePrior;
use std::sync::Arc;

mod paged;
mod reads;
mod rows;
pub use paged::{Paged, SparseBits, PAGE_CELLS};
pub use rows::{argmax_first, argmax_random, row_max, Row, Value};

/// Q-values, stored in one of two ways.
///
/// - **Zero tables** (the paper's): `f32` rows in one dense array (`cell * actions + action`),
///   starting at 0, with each row's largest value kept beside it. The paper's learners touch most
///   of the map, and its reference curves are reproduced bit for bit in this precision.
/// - **Tables with an [`ObstacleFreePrior`]**: a row not yet written reads the prior (one bit per
///   cell, in blocks allocated where rows are written, says which); written rows are `f64`, in pages of [`PAGE_CELLS`] rows allocated on their
///   first write, so a query costs memory and time for the cells learning touches, not for the
///   map. `f64` because octile costs summed over thousands of moves lose the 1e-6 relative
///   accuracy the cost-optimality checks ask for in `f32`. Beside the rows, a search may leave a
///   **state value** per cell ([`QTable::set_state_value`], pages of `f64` too): unwritten rows of
///   the cell's predecessors then read it in place of the prior's `V0`.
#[derive(Clone, Debug, PartialEq)]
pub struct QTable {
    actions: usize,
    cells: usize,
    /// Zero tables: every row, dense.
    dense: Vec<f32>,
    /// Zero tables: each row's largest value, kept with every write (successor bootstraps then
    /// read one value instead of a row).
    best: Vec<f32>,
    /// Tables with a prior: the pages of rows written so far.
    pages: Paged<f64>,
    /// Tables with a prior: pages of state values (NaN where none was set).
    values: Paged<f64>,
    /// Tables with a prior: the largest value of unwritten rows, as computed at `epoch`.
    memo: Paged<Remembered>,
    /// Bumped whenever a state value changes (which changes unwritten rows); starts at 1.
    epoch: u32,
    prior: Option<Arc<ObstacleFreePrior>>,
    /// One bit per cell: the row holds its own values (only with a prior).
    written: SparseBits,
    /// One bit per cell (tables with a prior): the cell's value is its exact return on the
    /// current map and its greedy moves lead to the goal with it (a kept path's tail after a map
    /// change, [`crate::core::repair`]). Allocated with the first mark (a fresh plan marks
    /// nothing); cleared through `marked`.
    exact: Vec<u64>,
    /// One bit per cell, as `exact`: the cell is next to an exact one (a search's tie-break).
    near_exact: Vec<u64>,
    /// The cells marked in `exact` or `near_exact`.
    marked: Vec<CellId>,
    /// Repairs after a map change that could not matter to that replan's query, for a later
    /// one ([`crate::core::relax`]).
    deferred: Deferred,
    /// Tables with a prior: formula 5's additions to unwritten rows ([`QTable::add`]).
    penalties: MovePenalties,
}

/// Sets `cell`'s bit in `bits`; false when `bits` does not cover it (a table without a prior).
fn set_bit(bits: &mut [u64], cell: CellId) -> bool {
    let i = cell.index();
    match bits.get_mut(i / 64) {
        Some(w) => {
            *w |= 1 << (i % 64);
            true
        }
        None => false,
    }
}

/// Whether `cell`'s bit is set in `bits`.
#[inline]
fn bit(bits: &[u64], cell: CellId) -> bool {
    let i = cell.index();
    bits.get(i / 64).is_some_and(|w| w >> (i % 64) & 1 == 1)
}

/// Copies a row of 4 or 8 values. `copy_from_slice` of a length known only at run time calls
/// `memcpy`, which was 6% of a short query's plan (a row is copied at every step of a walk).
#[inline]
fn copy_row(to: &mut [f64], from: &[f64]) {
    if let (Ok(t), Ok(f)) = (
        <&mut [f64; 8]>::try_from(&mut *to),
        <&[f64; 8]>::try_from(from),
    ) {
        *t = *f;
        return;
    }
    for (t, f) in to.iter_mut().zip(from) {
        *t = *f;
    }
}

/// A remembered row best and the epoch it was computed at.
type Remembered = (f64, u32);

impl QTable {
    /// A table of zeros for `cells` cells with `actions` actions each.
    pub fn new(cells: usize, actions: usize) -> Self {
        QTable {
            actions,
            cells,
            dense: vec![0.0; cells * actions],
            best: vec![0.0; cells],
            pages: Paged::new(0, actions, 0.0),
            values: Paged::new(0, 1, f64::NAN),
            memo: Paged::new(0, 1, (0.0, 0)),
            epoch: 1,
            prior: None,
            written: SparseBits::new(0),
            exact: Vec::new(),
            near_exact: Vec::new(),
            marked: Vec::new(),
            deferred: Deferred::default(),
            penalties: MovePenalties::default(),
        }
    }

    /// A table that reads `prior` until a row is written.
    pub fn with_prior(cells: usize, actions: usize, prior: ObstacleFreePrior) -> Self {
        QTable {
            actions,
            cells,
            dense: Vec::new(),
            best: Vec::new(),
            pages: Paged::new(cells, actions, 0.0),
            values: Paged::new(cells, 1, f64::NAN),
            memo: Paged::new(cells, 1, (0.0, 0)),
            epoch: 1,
            prior: Some(Arc::new(prior)),
            written: SparseBits::new(cells),
            exact: Vec::new(),
            near_exact: Vec::new(),
            marked: Vec::new(),
            deferred: Deferred::default(),
            penalties: MovePenalties::new(cells, actions),
        }
    }

    /// Actions per cell.
    pub fn actions(&self) -> usize {
        self.actions
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.cells
    }

    /// Whether the table reads a prior (and keeps state values).
    pub fn has_prior(&self) -> bool {
        self.prior.is_some()
    }

    /// The prior, when the table holds nothing else yet: no row written, no state value kept,
    /// no cell marked exact (a fresh plan's first search). Every cell's
    /// [`QTable::state_value`] is then the prior's `V0`, which a search may compute without
    /// the table's lookups.
    pub fn pristine_prior(&self) -> Option<&ObstacleFreePrior> {
        let prior = self.prior.as_deref()?;
        (self.written.never_set() && self.values.is_empty() && self.marked.is_empty())
            .then_some(prior)
    }

    /// Bytes held: the allocated pages, the page indices and the written-row bits.
    pub fn bytes(&self) -> usize {
        (self.dense.len() + self.best.len()) * std::mem::size_of::<f32>()
            + self.pages.bytes()
            + self.values.bytes()
            + self.memo.bytes()
            + self.written.bytes()
            + (self.exact.len() + self.near_exact.len()) * 8
            + self.penalties.bytes()
    }

    /// The stored row of `cell`, if its page exists (tables with a prior).
    #[inline]
    fn stored(&self, cell: CellId) -> Option<&[f64]> {
        self.pages.get(cell.index())
    }

    /// The stored row of `cell` in a table with a prior, its page allocated (zeros) if need be.
    #[inline]
    fn stored_mut(&mut self, cell: CellId) -> &mut [f64] {
        // Every cell of a table with a prior has a page slot.
        self.pages.get_or_insert(cell.index()).unwrap_or_default()
    }

    /// The prior to read for `cell`, if its row is not written yet.
    #[inline]
    fn pending(&self, cell: CellId) -> Option<&ObstacleFreePrior> {
        let prior = self.prior.as_deref()?;
        let i = cell.index();
        (!self.written.get(i)).then_some(prior)
    }

    /// The state value a search left for `cell`, if any.
    #[inline]
    fn kept_value(&self, cell: CellId) -> Option<f64> {
        let v = self.values.get(cell.index())?[0];
        (!v.is_nan()).then_some(v)
    }

    /// The value an unwritten row's move into `cell` (at `at`) bootstraps from: a kept state
    /// value, else the prior's `V0`; 0 at the terminal goal.
    #[inline]
    fn successor_estimate(&self, prior: &ObstacleFreePrior, cell: CellId, at: Coord) -> f64 {
        if cell == prior.goal() {
            return 0.0;
        }
        self.kept_value(cell).unwrap_or_else(|| prior.v0(at))
    }

    /// The unwritten row's value of `action` from `cell` (at `at`).
    #[inline]
    fn lazy(&self, prior: &ObstacleFreePrior, cell: CellId, at: Coord, action: usize) -> f64 {
        prior.value_with(cell, at, action, self.kept_value(cell), |c, to| {
            self.successor_estimate(prior, c, to)
        })
    }

    /// `Q(cell, action)`.
    #[inline]
    pub fn get(&self, cell: CellId, action: usize) -> f64 {
        if self.prior.is_none() {
            return self.dense[cell.index() * self.actions + action] as f64;
        }
        match self.pending(cell) {
            Some(p) => self.lazy(p, cell, p.coord(cell), action) + self.penalties.get(cell, action),
            None => self.stored(cell).map_or(0.0, |row| row[action]),
        }
    }

    /// Sets `Q(cell, action)`.
    #[inline]
    pub fn set(&mut self, cell: CellId, action: usize, value: f64) {
        if self.prior.is_none() {
            let start = cell.index() * self.actions;
            self.dense[start + action] = value as f32;
            self.best[cell.index()] = row_max(&self.dense[start..start + self.actions]);
            return;
        }
        if self.pending(cell).is_some() {
            let row = self.row(cell);
            self.stored_mut(cell).copy_from_slice(&row);
            self.penalties.clear(cell);
            let i = cell.index();
            self.written.set(i);
        }
        self.stored_mut(cell)[action] = value;
    }

    /// Sets the whole row of `cell` (`values`, one per action) in one write: what
    /// [`QTable::set`] of every action in turn leaves, without reading the prior's row first.
    pub fn set_row(&mut self, cell: CellId, values: &[f64]) {
        if self.prior.is_none() {
            let start = cell.index() * self.actions;
            for (out, v) in self.dense[start..start + self.actions]
                .iter_mut()
                .zip(values)
            {
                *out = *v as f32;
            }
            self.best[cell.index()] = row_max(&self.dense[start..start + self.actions]);
            return;
        }
        if self.pending(cell).is_some() {
            self.penalties.clear(cell);
            let i = cell.index();
            self.written.set(i);
        }
        copy_row(self.stored_mut(cell), values);
    }

    /// Makes room for the rows of the walk along `cells` (tables with a prior), so that the
    /// arena of rows is not moved while the walk writes them: growing it a page at a time
    /// copied it again and again, 2% of a short query's plan. Reserves one page for each run
    /// of `cells` in one page, an upper bound of the pages the walk adds.
    pub fn reserve_rows_along(&mut self, cells: impl Iterator<Item = CellId>) {
        if self.prior.is_none() {
            return;
        }
        let mut runs = 0;
        let mut last = usize::MAX;
        for c in cells {
            let page = c.index() / PAGE_CELLS;
            if page != last {
                runs += 1;
                last = page;
            }
        }
        self.pages.reserve_pages(runs);
    }

    /// Adds `delta` to `Q(cell, action)` (formula 5): on a row still read from the prior the
    /// addition is counted beside it ([`MovePenalties`]) instead of writing the whole row.
    pub fn add(&mut self, cell: CellId, action: usize, delta: f64) {
        if self.pending(cell).is_some() && self.penalties.add(cell, action, delta) {
            self.forget_remembered(cell);
            return;
        }
        let v = self.get(cell, action);
        self.set(cell, action, v + delta);
    }

    /// Drops the remembered largest value of `cell`'s unwritten row ([`QTable::max_remembered`]).
    fn forget_remembered(&mut self, cell: CellId) {
        if let Some(slot) = self.memo.get_mut(cell.index()) {
            slot[0].1 = 0;
        }
    }

    /// Leaves `value` as what a search learned of `cell`'s value (tables with a prior; returns
    /// whether it was kept). Unwritten rows of `cell`'s predecessors read it from then on.
    #[inline]
    pub fn set_state_value(&mut self, cell: CellId, value: f64) -> bool {
        if self.prior.is_none() {
            return false;
        }
        if let Some(slot) = self.values.get_or_insert(cell.index()) {
            slot[0] = value;
        }
        self.epoch = self.epoch.wrapping_add(1).max(1);
        true
    }

    /// [`QTable::set_state_value`] for each of `values`, each cell's row forgotten
    /// ([`QTable::forget_row`]) so that it reads the new value: a window's adaptive update.
    /// The memo epoch moves once, and rows are forgotten only where any was ever written or
    /// counted an addition (a fresh plan's first window has none to forget).
    pub fn set_window_values(&mut self, values: impl Iterator<Item = (CellId, f64)>) {
        if self.prior.is_none() {
            return;
        }
        let forget = !self.written.never_set() || !self.penalties.is_empty();
        for (cell, value) in values {
            if let Some(slot) = self.values.get_or_insert(cell.index()) {
                slot[0] = value;
            }
            if forget {
                self.forget_row(cell);
            }
        }
        self.epoch = self.epoch.wrapping_add(1).max(1);
    }

    /// Reads `prior` from now on (a table with a prior; returns whether it took it). A table kept
    /// for a replan after the map changed takes the new map's prior: the prior's rows read the
    /// map's moves and costs, and the old map's would let unwritten rows move through new walls.
    pub fn rebind_prior(&mut self, prior: ObstacleFreePrior) -> bool {
        if self.prior.is_none() {
            return false;
        }
        // Counted additions are to the old prior's values: those rows are written first.
        for cell in self.penalties.cells() {
            let row = self.row(cell);
            self.stored_mut(cell).copy_from_slice(&row);
            self.written.set(cell.index());
            self.penalties.clear(cell);
        }
        self.prior = Some(Arc::new(prior));
        self.epoch = self.epoch.wrapping_add(1).max(1);
        true
    }

    /// Lets `cell`'s row read through the prior and the state values again (a table with a
    /// prior): the deep tests' adaptive update does this for every cell it gives a value, so a
    /// row written on an earlier visit (or on an earlier map) does not outlive what the search
    /// has just learned of its successors.
    #[inline]
    pub fn forget_row(&mut self, cell: CellId) {
        if self.prior.is_some() {
            let i = cell.index();
            self.written.clear(i);
            self.penalties.clear(cell);
        }
    }

    /// Whether `cell`'s row holds values of its own (tables with a prior; zero tables always).
    #[inline]
    pub fn is_written(&self, cell: CellId) -> bool {
        self.pending(cell).is_none()
    }

    /// Marks `cell`'s value exact (see the `exact` field); tables with a prior only.
    pub fn mark_exact(&mut self, cell: CellId) {
        self.allocate_marks();
        if set_bit(&mut self.exact, cell) {
            self.marked.push(cell);
        }
    }

    /// The mark bits of a table with a prior, allocated with the first mark: a fresh plan marks
    /// nothing, and a map's worth of bits each plan is a fixed cost on short queries.
    fn allocate_marks(&mut self) {
        if self.prior.is_some() && self.exact.is_empty() {
            self.exact = vec![0; self.cells.div_ceil(64)];
            self.near_exact = vec![0; self.cells.div_ceil(64)];
        }
    }

    /// Whether `cell`'s value was marked exact.
    #[inline]
    pub fn is_exact(&self, cell: CellId) -> bool {
        bit(&self.exact, cell)
    }

    /// Marks `cell` as next to an exact one; tables with a prior only.
    pub fn mark_near_exact(&mut self, cell: CellId) {
        self.allocate_marks();
        if set_bit(&mut self.near_exact, cell) {
            self.marked.push(cell);
        }
    }

    /// Whether `cell` was marked as next to an exact one.
    #[inline]
    pub fn is_near_exact(&self, cell: CellId) -> bool {
        bit(&self.near_exact, cell)
    }

    /// Takes the repairs left for later (an empty queue stays behind).
    pub fn take_deferred(&mut self) -> Deferred {
        std::mem::take(&mut self.deferred)
    }

    /// Leaves `deferred` for a later repair.
    pub fn put_deferred(&mut self, deferred: Deferred) {
        self.deferred = deferred;
    }

    /// Whether repairs wait for a later replan.
    pub fn has_deferred(&self) -> bool {
        !self.deferred.is_empty()
    }

    /// Drops every exact and near-exact mark (values stay).
    pub fn clear_exact(&mut self) {
        for c in self.marked.drain(..) {
            let i = c.index();
            self.exact[i / 64] &= !(1 << (i % 64));
            self.near_exact[i / 64] &= !(1 << (i % 64));
        }
    }

    /// Calls `raise(cell, kept)` for every kept state value and keeps what it returns, if
    /// higher; returns the cells whose value rose. A replan after costs fell lifts the kept
    /// values that are no longer optimistic this way ([`crate::core::repair`]).
    pub fn raise_state_values(&mut self, mut raise: impl FnMut(CellId, f64) -> f64) -> Vec<CellId> {
        let mut raised = Vec::new();
        self.values.for_each_mut(|i, slot| {
            let v = &mut slot[0];
            if v.is_nan() {
                return;
            }
            let cell = CellId(i as u32);
            let up = raise(cell, *v);
            if up > *v {
                *v = up;
                raised.push(cell);
            }
        });
        if !raised.is_empty() {
            self.epoch = self.epoch.wrapping_add(1).max(1);
        }
        raised
    }

    /// The cells whose rows hold their own values (tables with a prior), in index order.
    pub fn written_cells(&self) -> impl Iterator<Item = CellId> + '_ {
        self.written.ones().map(|c| CellId(c as u32))
    }

    /// All values, row-major, and each row's largest, for a table without a prior (the
    /// learners' fast path). Whoever writes a value must update its row's largest.
    #[inline]
    pub fn dense_mut(&mut self) -> Option<(&mut [f32], &mut [f32])> {
        self.prior
            .is_none()
            .then_some((self.dense.as_mut_slice(), self.best.as_mut_slice()))
    }
}

/// Writes the obstacle-free prior with formula 5 into `q` for every free cell of `env`'s grid
/// (the eager form of [`ObstacleFreePrior`], which the tests compare the lazy one with).
pub fn write_obstacle_free(env: &Env<'_>, q: &mut QTable, gamma: f64, r_b: f64) {
    let prior = ObstacleFreePrior::new(env, gamma, r_b);
    for c in 0..env.grid.len() as u32 {
        let cell = CellId(c);
        if env.grid.is_blocked(cell) {
            continue;
        }
        for a in 0..env.actions() {
            q.set(cell, a, prior.value(cell, a));
        }
    }
}
