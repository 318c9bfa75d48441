//! Per-cell values stored only where they were written: small pages of cells in one arena.
//!
//! A plan touches the cells its search and walk reach, a thin band across the map. Pages of
//! consecutive cells allocated one by one cost a zeroed allocation for each (a vertical walk
//! enters a new page every map row), which was a quarter of a short query's learning time with
//! pages of 256 rows (16 KB each). Here a page is [`PAGE_CELLS`] cells, the pages live back to
//! back in one growing `Vec`, and the page table holds a 4-byte index per page: a new page is a
//! few hundred bytes appended, a table is cloned in two copies, and the page table of a
//! 2000x2000 map is 1 MB.

/// Cells per page.
pub const PAGE_CELLS: usize = 16;

/// Values of `width` slots per cell, allocated a page at a time on first write; unwritten
/// pages read as absent.
#[derive(Clone, Debug)]
pub struct Paged<T> {
    cells: usize,
    width: usize,
    fill: T,
    /// Per page: 0 when absent, else 1 + its number in `arena`; allocated with the first page
    /// (a plan that writes nothing pays nothing for the map's size).
    index: Vec<u32>,
    arena: Vec<T>,
}

impl<T: Copy> Paged<T> {
    /// No pages yet, for `cells` cells of `width` slots each; a new page starts as `fill`.
    pub fn new(cells: usize, width: usize, fill: T) -> Self {
        Paged {
            cells,
            width,
            fill,
            index: Vec::new(),
            arena: Vec::new(),
        }
    }

    /// Slots per cell.
    pub fn width(&self) -> usize {
        self.width
    }

    #[inline]
    fn offset(&self, cell: usize) -> Option<usize> {
        let page = *self.index.get(cell / PAGE_CELLS)?;
        (page != 0).then(|| ((page as usize - 1) * PAGE_CELLS + cell % PAGE_CELLS) * self.width)
    }

    /// The slots of `cell`, if its page was written.
    #[inline]
    pub fn get(&self, cell: usize) -> Option<&[T]> {
        let at = self.offset(cell)?;
        Some(&self.arena[at..at + self.width])
    }

    /// The slots of `cell` to change, if its page was written.
    #[inline]
    pub fn get_mut(&mut self, cell: usize) -> Option<&mut [T]> {
        let at = self.offset(cell)?;
        Some(&mut self.arena[at..at + self.width])
    }

    /// The slots of `cell`, its page added (as `fill`) if need be; `None` past the cells.
    #[inline]
    pub fn get_or_insert(&mut self, cell: usize) -> Option<&mut [T]> {
        if self.index.is_empty() {
            if cell >= self.cells.next_multiple_of(PAGE_CELLS) {
                return None;
            }
            self.index = vec![0; self.cells.div_ceil(PAGE_CELLS)];
        }
        let slot = self.index.get(cell / PAGE_CELLS).copied()?;
        if slot == 0 {
            let page = self.arena.len() / (PAGE_CELLS * self.width);
            self.arena
                .resize(self.arena.len() + PAGE_CELLS * self.width, self.fill);
            self.index[cell / PAGE_CELLS] = page as u32 + 1;
        }
        self.get_mut(cell)
    }

    /// Pages written.
    pub fn pages(&self) -> usize {
        self.arena.len() / (PAGE_CELLS * self.width).max(1)
    }

    /// Whether no page was written.
    pub fn is_empty(&self) -> bool {
        self.arena.is_empty()
    }

    /// Bytes held: the arena as allocated and the page table.
    pub fn bytes(&self) -> usize {
        self.arena.capacity() * std::mem::size_of::<T>() + self.index.len() * 4
    }

    /// Each written page's cells in turn: `f(cell, slots)`, cells of a page in order, pages in
    /// map order.
    pub fn for_each_mut(&mut self, mut f: impl FnMut(usize, &mut [T])) {
        let span = PAGE_CELLS * self.width;
        for (p, &slot) in self.index.iter().enumerate() {
            if slot == 0 {
                continue;
            }
            let start = (slot as usize - 1) * span;
            let page = &mut self.arena[start..start + span];
            for (k, slots) in page.chunks_mut(self.width.max(1)).enumerate() {
                f(p * PAGE_CELLS + k, slots);
            }
        }
    }

    /// Each written page's cells in turn, as [`Paged::for_each_mut`].
    pub fn for_each(&self, mut f: impl FnMut(usize, &[T])) {
        let span = PAGE_CELLS * self.width;
        for (p, &slot) in self.index.iter().enumerate() {
            if slot == 0 {
                continue;
            }
            let start = (slot as usize - 1) * span;
            let page = &self.arena[start..start + span];
            for (k, slots) in page.chunks(self.width.max(1)).enumerate() {
                f(p * PAGE_CELLS + k, slots);
            }
        }
    }
}

impl<T: Copy + PartialEq> PartialEq for Paged<T> {
    /// The same pages written with the same slots, whatever order they were written in.
    fn eq(&self, other: &Self) -> bool {
        self.width == other.width
            && self.cells == other.cells
            && (0..self.index.len().max(other.index.len())).all(|p| {
                let cell = p * PAGE_CELLS;
                match (self.offset(cell), other.offset(cell)) {
                    (None, None) => true,
                    (Some(a), Some(b)) => {
                        let span = PAGE_CELLS * self.width;
                        self.arena[a..a + span] == other.arena[b..b + span]
                    }
                    _ => false,
                }
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pages_appear_where_written_and_compare_by_content() {
        let mut a = Paged::new(100, 2, 0u8);
        assert!(a.get(40).is_none() && a.is_empty());
        a.get_or_insert(40).unwrap()[1] = 7;
        a.get_or_insert(3).unwrap()[0] = 5;
        assert_eq!(a.get(40), Some(&[0, 7][..]));
        assert_eq!(a.get(41), Some(&[0, 0][..]));
        assert!(a.get(60).is_none() && a.get_or_insert(112).is_none());
        assert_eq!(a.pages(), 2);
        // Written in the other order: equal.
        let mut b = Paged::new(100, 2, 0u8);
        b.get_or_insert(3).unwrap()[0] = 5;
        b.get_or_insert(40).unwrap()[1] = 7;
        assert_eq!(a, b);
        b.get_mut(41).unwrap()[0] = 1;
        assert_ne!(a, b);
        let mut seen = Vec::new();
        a.for_each(|c, s| {
            if s != [0, 0] {
                seen.push(c)
            }
        });
        assert_eq!(seen, vec![3, 40]);
    }
}
