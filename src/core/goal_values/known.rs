//! Which parts of the map hold values: a map change is taken in only where it can meet a
//! computed value, and most of a live costmap's changes (people across the map) meet none.
//!
//! A layer answers from the cells a search from the goal towards the robot reached; the rest
//! stay unknown (`g` infinite) until a search reaches them, and then read the map as it is. So
//! a change to an unknown cell, and to the moves past it, changes no value. Telling that from
//! each cell's `g` is a random read of 8 bytes per changed cell (and nine for a cell that
//! flipped); a bit per run of 8 cells along a row, set when any of them gets a value and
//! cleared only with the values, answers for most changed cells from a small array that stays
//! in cache, with shifts instead of the divisions a 2-D block would need.

/// Cells in a run (consecutive indices: along a row, or across a row's end).
const RUN_SHIFT: u32 = 3;

/// Runs of 8 consecutive cells that may hold values (never a false "no").
#[derive(Clone, Debug, Default)]
pub(super) struct KnownRuns {
    width: usize,
    cells: usize,
    bits: Vec<u64>,
}

impl KnownRuns {
    /// None known, on a grid `width` cells wide of `cells` cells.
    pub(super) fn new(width: usize, cells: usize) -> Self {
        let runs = (cells >> RUN_SHIFT) + 1;
        KnownRuns {
            width,
            cells,
            bits: vec![0; runs.div_ceil(64)],
        }
    }

    /// Every run known (after a value for every cell).
    pub(super) fn all(&mut self) {
        self.bits.fill(u64::MAX);
    }

    /// Cell `index` got a value.
    #[inline]
    pub(super) fn mark(&mut self, index: usize) {
        let run = index >> RUN_SHIFT;
        self.bits[run >> 6] |= 1 << (run & 63);
    }

    #[inline]
    fn run_known(&self, run: usize) -> bool {
        self.bits[run >> 6] >> (run & 63) & 1 == 1
    }

    /// Whether cell `index` may hold a value.
    #[inline]
    pub(super) fn may_hold(&self, index: usize) -> bool {
        self.run_known(index >> RUN_SHIFT)
    }

    /// Whether cell `index` or one of its eight neighbours may hold a value: the runs from the
    /// cell before to the cell after, in its row and the rows above and below (a neighbour
    /// across the grid's side is a cell of the next row: looked at too, which only costs a
    /// look).
    #[inline]
    pub(super) fn may_hold_around(&self, index: usize) -> bool {
        let last = self.cells - 1;
        let row = |centre: usize| {
            let (from, to) = (centre.saturating_sub(1), (centre + 1).min(last));
            (from >> RUN_SHIFT..=to >> RUN_SHIFT).any(|r| self.run_known(r))
        };
        row(index)
            || (index >= self.width && row(index - self.width))
            || (index + self.width <= last && row(index + self.width))
    }

    /// Bytes held.
    pub(super) fn bytes(&self) -> usize {
        self.bits.capacity() * std::mem::size_of::<u64>()
    }
}

/// A bit per cell, for marks a call sets and clears again (cheaper to ask than a sorted list's
/// binary search, and an eighth of a byte a cell kept).
#[derive(Clone, Debug, Default)]
pub(super) struct CellMarks {
    bits: Vec<u64>,
}

impl CellMarks {
    /// None marked, for `cells` cells.
    pub(super) fn new(cells: usize) -> Self {
        CellMarks {
            bits: vec![0; cells.div_ceil(64)],
        }
    }

    /// Marks or unmarks cell `index`.
    #[inline]
    pub(super) fn set(&mut self, index: usize, on: bool) {
        let (word, bit) = (index >> 6, 1u64 << (index & 63));
        if on {
            self.bits[word] |= bit;
        } else {
            self.bits[word] &= !bit;
        }
    }

    /// Whether cell `index` is marked.
    #[inline]
    pub(super) fn get(&self, index: usize) -> bool {
        self.bits[index >> 6] >> (index & 63) & 1 == 1
    }

    /// Bytes held.
    pub(super) fn bytes(&self) -> usize {
        self.bits.capacity() * std::mem::size_of::<u64>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mark_is_set_and_cleared() {
        let mut m = CellMarks::new(130);
        m.set(129, true);
        m.set(64, true);
        assert!(m.get(129) && m.get(64) && !m.get(63) && !m.get(128));
        m.set(129, false);
        assert!(!m.get(129) && m.get(64));
    }

    #[test]
    fn a_value_is_seen_from_its_run_and_from_its_neighbours() {
        let mut k = KnownRuns::new(20, 400);
        assert!(!k.may_hold(0) && !k.may_hold_around(0));
        // (8, 8): its run is cells 168..176 of row 8; (7, 7) and (9, 9) are its neighbours.
        k.mark(8 * 20 + 8);
        assert!(k.may_hold(8 * 20 + 8) && k.may_hold(8 * 20 + 15));
        assert!(!k.may_hold(7 * 20 + 7));
        assert!(k.may_hold_around(7 * 20 + 7) && k.may_hold_around(9 * 20 + 9));
        assert!(!k.may_hold_around(6 * 20 + 6) && !k.may_hold_around(10 * 20 + 8));
        // The grid's last cell, in a run shorter than the others.
        k.mark(399);
        assert!(k.may_hold(399) && k.may_hold_around(398) && k.may_hold_around(379));
    }
}
