//! Per-cell values stored only where they were written: small pages of cells in one arena.
//!
//! A plan touches the cells its search and walk reach, a thin band across the map. Pages of
//! consecutive cells allocated one by one cost a zeroed allocation for each (a vertical walk
//! enters a new page every map row), which was a quarter of a short query's learning time with
//! pages of 256 rows (16 KB each). Here a page is [`PAGE_CELLS`] cells, the pages live back to
//! back in one growing `Vec`, and the page table holds a 4-byte index per page, itself in
//! blocks of [`BLOCK_PAGES`] allocated where pages are: a new page is a few hundred bytes
//! appended, and a plan that touches a corner of a 2000x2000 map allocates kilobytes, not the
//! megabyte a flat page table of the map would take (zeroing it cost a short query on a 5 cm
//! map more than its search).

/// Cells per page.
pub const PAGE_CELLS: usize = 16;

/// Pages per block of the page table.
const BLOCK_PAGES: usize = 256;

/// Cells per block of the page table.
const BLOCK_CELLS: usize = BLOCK_PAGES * PAGE_CELLS;

/// Values of `width` slots per cell, allocated a page at a time on first write; unwritten
/// pages read as absent.
#[derive(Clone, Debug)]
pub struct Paged<T> {
    cells: usize,
    width: usize,
    fill: T,
    /// Per block of [`BLOCK_CELLS`] cells: 0 when no page of it was written, else 1 + the
    /// block's number in `index` (allocated with the first page).
    blocks: Vec<u32>,
    /// Per page of the blocks written: 0 when absent, else 1 + its number in `arena`.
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
            blocks: Vec::new(),
            index: Vec::new(),
            arena: Vec::new(),
        }
    }

    /// Where `cell`'s page number is in `index`, if its block was written.
    #[inline]
    fn slot(&self, cell: usize) -> Option<usize> {
        let block = *self.blocks.get(cell / BLOCK_CELLS)?;
        (block != 0).then(|| (block as usize - 1) * BLOCK_PAGES + cell % BLOCK_CELLS / PAGE_CELLS)
    }

    #[inline]
    fn offset(&self, cell: usize) -> Option<usize> {
        let page = self.index[self.slot(cell)?];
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
        if cell >= self.cells.next_multiple_of(PAGE_CELLS) {
            return None;
        }
        if self.blocks.is_empty() {
            self.blocks = vec![0; self.cells.div_ceil(BLOCK_CELLS)];
        }
        if self.blocks[cell / BLOCK_CELLS] == 0 {
            let block = self.index.len() / BLOCK_PAGES;
            self.index.resize(self.index.len() + BLOCK_PAGES, 0);
            self.blocks[cell / BLOCK_CELLS] = block as u32 + 1;
        }
        let at = self.slot(cell)?;
        if self.index[at] == 0 {
            let page = self.arena.len() / (PAGE_CELLS * self.width);
            self.arena
                .resize(self.arena.len() + PAGE_CELLS * self.width, self.fill);
            self.index[at] = page as u32 + 1;
        }
        self.get_mut(cell)
    }

    /// Makes room for `pages` more pages without moving the arena while they are added.
    pub fn reserve_pages(&mut self, pages: usize) {
        self.arena.reserve(pages * PAGE_CELLS * self.width);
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
        self.arena.capacity() * std::mem::size_of::<T>()
            + (self.index.capacity() + self.blocks.capacity()) * 4
    }

    /// Each written page: its first cell and its slots (`PAGE_CELLS * width`), in map order.
    fn pages_in_order(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        let span = PAGE_CELLS * self.width;
        self.blocks
            .iter()
            .enumerate()
            .filter(|(_, &b)| b != 0)
            .flat_map(move |(b, &block)| {
                let first = (block as usize - 1) * BLOCK_PAGES;
                self.index[first..first + BLOCK_PAGES]
                    .iter()
                    .enumerate()
                    .filter(|(_, &p)| p != 0)
                    .map(move |(k, &p)| (b * BLOCK_CELLS + k * PAGE_CELLS, (p as usize - 1) * span))
            })
    }

    /// Each written page's cells in turn: `f(cell, slots)`, cells of a page in order, pages in
    /// map order.
    pub fn for_each_mut(&mut self, mut f: impl FnMut(usize, &mut [T])) {
        let span = PAGE_CELLS * self.width;
        let pages: Vec<(usize, usize)> = self.pages_in_order().collect();
        for (first, start) in pages {
            let page = &mut self.arena[start..start + span];
            for (k, slots) in page.chunks_mut(self.width.max(1)).enumerate() {
                f(first + k, slots);
            }
        }
    }

    /// Each written page's cells in turn, as [`Paged::for_each_mut`].
    pub fn for_each(&self, mut f: impl FnMut(usize, &[T])) {
        let span = PAGE_CELLS * self.width;
        for (first, start) in self.pages_in_order() {
            let page = &self.arena[start..start + span];
            for (k, slots) in page.chunks(self.width.max(1)).enumerate() {
                f(first + k, slots);
            }
        }
    }
}

/// One bit per cell, stored in blocks of 4,096 bits allocated where a bit is first
/// set: which rows a table wrote, without a map's worth of bits per plan. Not a [`Paged`] of
/// words: every row read asks whether the row is written, and a block of words answers in two
/// dependent loads where a page table takes three.
#[derive(Clone, Debug, Default)]
pub struct SparseBits {
    cells: usize,
    /// Per block: 0 when no bit of it was set, else 1 + its number in `words`.
    blocks: Vec<u32>,
    words: Vec<u64>,
}

/// Words per block of [`SparseBits`].
const BLOCK_WORDS: usize = BLOCK_CELLS / 64;

impl SparseBits {
    /// No bit set, for `cells` cells.
    pub fn new(cells: usize) -> Self {
        SparseBits {
            cells,
            blocks: Vec::new(),
            words: Vec::new(),
        }
    }

    #[inline]
    fn word(&self, cell: usize) -> Option<usize> {
        let block = *self.blocks.get(cell / BLOCK_CELLS)?;
        (block != 0).then(|| (block as usize - 1) * BLOCK_WORDS + cell % BLOCK_CELLS / 64)
    }

    /// Whether no bit was ever set (a bit set and cleared again still counts as set).
    pub fn never_set(&self) -> bool {
        self.words.is_empty()
    }

    /// Whether `cell`'s bit is set.
    #[inline]
    pub fn get(&self, cell: usize) -> bool {
        self.word(cell)
            .is_some_and(|w| self.words[w] >> (cell % 64) & 1 == 1)
    }

    /// Sets `cell`'s bit; false past the cells.
    #[inline]
    pub fn set(&mut self, cell: usize) -> bool {
        if cell >= self.cells {
            return false;
        }
        if self.blocks.is_empty() {
            self.blocks = vec![0; self.cells.div_ceil(BLOCK_CELLS)];
        }
        if self.blocks[cell / BLOCK_CELLS] == 0 {
            let block = self.words.len() / BLOCK_WORDS;
            self.words.resize(self.words.len() + BLOCK_WORDS, 0);
            self.blocks[cell / BLOCK_CELLS] = block as u32 + 1;
        }
        match self.word(cell) {
            Some(w) => {
                self.words[w] |= 1 << (cell % 64);
                true
            }
            None => false,
        }
    }

    /// Clears `cell`'s bit.
    #[inline]
    pub fn clear(&mut self, cell: usize) {
        if let Some(w) = self.word(cell) {
            self.words[w] &= !(1 << (cell % 64));
        }
    }

    /// The cells whose bit is set, in index order.
    pub fn ones(&self) -> impl Iterator<Item = usize> + '_ {
        self.blocks
            .iter()
            .enumerate()
            .filter(|(_, &b)| b != 0)
            .flat_map(move |(b, &block)| {
                let first = (block as usize - 1) * BLOCK_WORDS;
                self.words[first..first + BLOCK_WORDS]
                    .iter()
                    .enumerate()
                    .filter(|(_, &w)| w != 0)
                    .flat_map(move |(k, &w)| {
                        (0..64)
                            .filter(move |i| w >> i & 1 == 1)
                            .map(move |i| b * BLOCK_CELLS + k * 64 + i)
                    })
            })
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.words.capacity() * 8 + self.blocks.capacity() * 4
    }
}

impl PartialEq for SparseBits {
    /// The same bits set.
    fn eq(&self, other: &Self) -> bool {
        self.cells == other.cells && self.ones().eq(other.ones())
    }
}

impl<T: Copy + PartialEq> PartialEq for Paged<T> {
    /// The same pages written with the same slots, whatever order they were written in.
    fn eq(&self, other: &Self) -> bool {
        self.width == other.width
            && self.cells == other.cells
            && (0..self.cells.div_ceil(PAGE_CELLS)).all(|p| {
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

    #[test]
    fn sparse_bits_set_clear_and_list_in_order() {
        let mut b = SparseBits::new(10_000);
        assert!(!b.get(9_000) && b.bytes() == 0);
        assert!(b.set(9_000) && b.set(3) && b.set(4_100) && !b.set(10_000));
        assert!(b.get(9_000) && b.get(3) && !b.get(4));
        assert_eq!(b.ones().collect::<Vec<_>>(), vec![3, 4_100, 9_000]);
        b.clear(3);
        assert_eq!(b.ones().collect::<Vec<_>>(), vec![4_100, 9_000]);
    }
}
