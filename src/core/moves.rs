//! What every move of a grid does, computed once per grid and shared by every query on it.
//!
//! The table is dense (`cell * actions + action`) and reference-counted, so each learning run,
//! and the obstacle-free prior, read it without rebuilding it: a planner serving many goals on
//! one map pays for it once, as a costmap is prepared once for many plans.

//! It knows nothing of the grid (the grid builds it, from its own rules of what a move may do),
//! so the two stay one-way: `grid` uses `moves`.

use crate::core::cell::CellId;
use std::sync::Arc;

/// Move-table entry of a move off the map.
pub const OFF_MAP: u32 = u32::MAX;
/// Move-table entry of a move into an obstacle (or cutting past one).
pub const REFUSED: u32 = u32::MAX - 1;

/// Whether the neighbour of action `b` is free in `around` (a bit per blocked neighbour).
const fn free(around: usize, b: usize) -> bool {
    around & (1 << b) == 0
}

/// The legal moves (bit per action) out of a cell away from the border, by which of its eight
/// neighbours are blocked (bit per action's target): [`crate::core::grid::Grid::can_move`]'s rule, a straight move
/// into a free cell, a diagonal one also with both cells beside it free.
const LEGAL: [u8; 256] = {
    let mut table = [0u8; 256];
    let mut around = 0;
    while around < 256 {
        // The straight moves beside each diagonal (the actions' order: E, S, W, N, SE, SW, NW, NE).
        let sides = [(0, 1), (2, 1), (2, 3), (0, 3)];
        let mut legal = 0u8;
        let mut b = 0;
        while b < 8 {
            let ok = if b < 4 {
                free(around, b)
            } else {
                free(around, b) && free(around, sides[b - 4].0) && free(around, sides[b - 4].1)
            };
            if ok {
                legal |= 1 << b;
            }
            b += 1;
        }
        table[around] = legal;
        around += 1;
    }
    table
};

/// The target cell of every move, or [`OFF_MAP`] / [`REFUSED`].
///
/// Two bytes a cell: a bit per action for "legal" and one for "stays on the map"; a legal
/// move's target is the cell's index plus the action's row-major offset. (A table of targets,
/// 4 bytes a move, was 32 bytes a cell: building one for each costmap update on a 5 cm map
/// touched 144 MB of fresh memory, 365 ms of page faults and writes, and a search read a
/// 32-byte row where it now reads a byte.)
#[derive(Clone, Debug, PartialEq)]
pub struct MoveTable {
    actions: usize,
    /// Each action's target as an offset of the cell's index.
    delta: [i64; 8],
    legal: Arc<[u8]>,
    on_map: Arc<[u8]>,
}

impl MoveTable {
    /// The table of a row-major `width` x `height` grid whose moves are `offsets` (`(dx, dy)`
    /// per action, at most 8), under the grid's rule ([`crate::core::grid::Grid::can_move`]): a
    /// move off the map is [`OFF_MAP`]; one into a blocked cell, or a diagonal past a blocked
    /// side cell, is [`REFUSED`]; moves out of blocked cells follow the same rule.
    pub fn for_rows(width: usize, height: usize, offsets: &[(i64, i64)], blocked: &[bool]) -> Self {
        let actions = offsets.len().min(8);
        let (w, h) = (width as i64, height as i64);
        let mut delta = [0i64; 8];
        for (d, &(dx, dy)) in delta.iter_mut().zip(offsets) {
            *d = dy * w + dx;
        }
        let mut legal = vec![0u8; width * height];
        let mut on_map = vec![0u8; width * height];
        // The table's rule for the eight moves in their order, away from the border: a byte of
        // the eight neighbours' blocked flags looked up (not a branch a move).
        let canonical = offsets == &crate::core::actions::Connectivity::Eight.offsets()[..actions];
        let all = if actions == 8 { 0xff } else { 0x0f };
        for y in 0..h {
            for x in 0..w {
                let c = (y * w + x) as usize;
                if x > 0 && y > 0 && x + 1 < w && y + 1 < h && canonical {
                    let mut around = 0u8;
                    for (b, &d) in delta.iter().enumerate().take(actions) {
                        around |= u8::from(blocked[(c as i64 + d) as usize]) << b;
                    }
                    legal[c] = LEGAL[usize::from(around)] & all;
                    on_map[c] = all;
                    continue;
                }
                legal[c] = legal_moves(x, y, w, h, offsets, blocked);
                on_map[c] = on_map_moves(x, y, w, h, offsets);
            }
        }
        MoveTable {
            actions,
            delta,
            legal: legal.into(),
            on_map: on_map.into(),
        }
    }

    /// Brings the table up to date after the cells `flipped` became blocked or free (`blocked`
    /// as it is now, the grid as in [`MoveTable::for_rows`]): a cell's moves depend only on
    /// its eight neighbours, so those of the flipped cells and their neighbours are computed
    /// again. The table's memory is copied first when it is shared.
    pub fn patch(
        &mut self,
        width: usize,
        height: usize,
        offsets: &[(i64, i64)],
        blocked: &[bool],
        flipped: &[CellId],
    ) {
        let (w, h) = (width as i64, height as i64);
        let legal = Arc::make_mut(&mut self.legal);
        for &f in flipped {
            let (fx, fy) = ((f.0 as usize % width) as i64, (f.0 as usize / width) as i64);
            for y in (fy - 1).max(0)..=(fy + 1).min(h - 1) {
                for x in (fx - 1).max(0)..=(fx + 1).min(w - 1) {
                    legal[(y * w + x) as usize] = legal_moves(x, y, w, h, offsets, blocked);
                }
            }
        }
    }

    /// Actions per cell.
    #[inline]
    pub fn actions(&self) -> usize {
        self.actions
    }

    /// The entry of `action` from `cell`.
    #[inline]
    pub fn get(&self, cell: CellId, action: usize) -> u32 {
        let i = cell.index();
        let bit = 1u8 << action;
        if self.legal[i] & bit != 0 {
            (i as i64 + self.delta[action]) as u32
        } else if self.on_map[i] & bit != 0 {
            REFUSED
        } else {
            OFF_MAP
        }
    }

    /// Action `action`'s target as an offset of the cell's index (where the move is legal).
    #[inline]
    pub fn offset(&self, action: usize) -> i64 {
        self.delta[action]
    }

    /// The legal move from `from` to `to`, if any: one byte read, the action found by its
    /// offset (two legal moves of a cell never share one: each reaches its own cell).
    #[inline]
    pub fn action_between(&self, from: CellId, to: CellId) -> Option<usize> {
        let offset = i64::from(to.0) - i64::from(from.0);
        let legal = self.legal[from.index()];
        (0..self.actions).find(|&a| self.delta[a] == offset && legal & (1 << a) != 0)
    }

    /// The legal moves of `cell`, a bit per action.
    #[inline]
    pub fn legal_mask(&self, cell: CellId) -> u8 {
        self.legal[cell.index()]
    }

    /// The legal moves of the cell at index `cell`, as `(action, target index)`: a bit of the
    /// cell's byte each, the target its index plus the action's offset.
    #[inline]
    pub fn legal_targets(&self, cell: usize) -> impl Iterator<Item = (usize, usize)> + '_ {
        let mut rest = self.legal[cell];
        std::iter::from_fn(move || {
            if rest == 0 {
                return None;
            }
            let a = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            Some((a, (cell as i64 + self.delta[a]) as usize))
        })
    }

    /// Cells the table covers.
    pub fn cells(&self) -> usize {
        self.legal.len()
    }

    /// Bytes per cell of the table.
    pub const BYTES_PER_CELL: usize = 2;
}

/// The legal moves (a bit per action) of the cell at `(x, y)` of a `w` x `h` grid:
/// [`MoveTable::for_rows`]'s rule, move by move.
fn legal_moves(x: i64, y: i64, w: i64, h: i64, offsets: &[(i64, i64)], blocked: &[bool]) -> u8 {
    let mut legal = 0u8;
    for (a, &(dx, dy)) in offsets.iter().enumerate().take(8) {
        let (nx, ny) = (x + dx, y + dy);
        if nx < 0 || ny < 0 || nx >= w || ny >= h {
            continue;
        }
        let cut = dx != 0
            && dy != 0
            && (blocked[(y * w + nx) as usize] || blocked[(ny * w + x) as usize]);
        if !blocked[(ny * w + nx) as usize] && !cut {
            legal |= 1 << a;
        }
    }
    legal
}

/// The moves (a bit per action) of the cell at `(x, y)` that stay on a `w` x `h` grid.
fn on_map_moves(x: i64, y: i64, w: i64, h: i64, offsets: &[(i64, i64)]) -> u8 {
    let mut on = 0u8;
    for (a, &(dx, dy)) in offsets.iter().enumerate().take(8) {
        let (nx, ny) = (x + dx, y + dy);
        if nx >= 0 && ny >= 0 && nx < w && ny < h {
            on |= 1 << a;
        }
    }
    on
}

/// Connected-component labels of the free cells (blocked cells: [`NO_COMPONENT`]).
pub const NO_COMPONENT: u32 = u32::MAX;

/// Labels every cell `is_blocked` leaves free with its component under `moves`, by a
/// depth-first flood over each cell's legal moves.
pub fn components(moves: &MoveTable, is_blocked: impl Fn(CellId) -> bool) -> Vec<u32> {
    let cells = moves.cells();
    let mut label = vec![NO_COMPONENT; cells];
    let mut stack: Vec<usize> = Vec::new();
    let mut next = 0u32;
    for seed in 0..cells {
        if label[seed] != NO_COMPONENT || is_blocked(CellId(seed as u32)) {
            continue;
        }
        label[seed] = next;
        stack.push(seed);
        // A legal move leads to a free cell.
        while let Some(c) = stack.pop() {
            for (_, n) in moves.legal_targets(c) {
                if label[n] == NO_COMPONENT {
                    label[n] = next;
                    stack.push(n);
                }
            }
        }
        next += 1;
    }
    label
}

/// Cells around a blob of new obstacles that the search for a way around it may use.
const DETOUR_MARGIN: i64 = 4;

/// The component labels after the cells `new_obstacles` became blocked and `freed` free, from
/// `old` (the labels before) and `moves` (the table after), or `None` when that cannot be told
/// around the changed cells and the labels must be flooded again ([`components`]).
///
/// A component that lost cells to a blob of new obstacles stays whole when the free cells
/// around the blob that it held still meet, within the blob's box widened by
/// [`DETOUR_MARGIN`]: every way between two of its cells that the blob cut ran through those
/// cells. A freed cell takes the one label of the free cells around it, or a label of its own
/// when no legal move joins it to one; two labels around it (it joins two components) send the
/// labels back to the flood. Both sides are the same as a flood's partition: a person walking
/// through open space changes no component, and its update costs the cells around it.
pub fn relabel(
    moves: &MoveTable,
    width: usize,
    old: &[u32],
    new_obstacles: &[CellId],
    freed: &[CellId],
) -> Option<Vec<u32>> {
    let cells = moves.cells();
    if old.len() != cells || width == 0 {
        return None;
    }
    let (w, h) = (width as i64, (cells / width) as i64);
    let xy = |c: usize| ((c % width) as i64, (c / width) as i64);
    let around = |c: usize| {
        let (x, y) = xy(c);
        (-1..=1)
            .flat_map(move |dy| (-1..=1).map(move |dx| (x + dx, y + dy)))
            .filter(move |&(nx, ny)| (nx, ny) != (x, y) && nx >= 0 && ny >= 0 && nx < w && ny < h)
            .map(move |(nx, ny)| (ny * w + nx) as usize)
    };
    let mut label = old.to_vec();
    for &c in new_obstacles {
        label[c.index()] = NO_COMPONENT;
    }
    // The blobs: new obstacles joined by 8-adjacency (`new_obstacles` is sorted).
    let mut in_blob = vec![false; new_obstacles.len()];
    let index_of = |c: usize| new_obstacles.binary_search(&CellId(c as u32)).ok();
    let mut stack = Vec::new();
    for start in 0..new_obstacles.len() {
        if in_blob[start] {
            continue;
        }
        in_blob[start] = true;
        stack.push(start);
        let mut blob = Vec::new();
        while let Some(k) = stack.pop() {
            let c = new_obstacles[k].index();
            blob.push(c);
            for n in around(c) {
                if let Some(j) = index_of(n) {
                    if !in_blob[j] {
                        in_blob[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
        // The blob's box, widened.
        let (mut x0, mut y0, mut x1, mut y1) = (i64::MAX, i64::MAX, i64::MIN, i64::MIN);
        for &c in &blob {
            let (x, y) = xy(c);
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
        }
        let (x0, y0) = ((x0 - DETOUR_MARGIN).max(0), (y0 - DETOUR_MARGIN).max(0));
        let (x1, y1) = (
            (x1 + DETOUR_MARGIN).min(w - 1),
            (y1 + DETOUR_MARGIN).min(h - 1),
        );
        let bw = (x1 - x0 + 1) as usize;
        let in_box = |c: usize| {
            let (x, y) = xy(c);
            x >= x0 && x <= x1 && y >= y0 && y <= y1
        };
        let local = |c: usize| {
            let (x, y) = xy(c);
            (y - y0) as usize * bw + (x - x0) as usize
        };
        // The cells around the blob that kept their label, by label.
        let mut ring: Vec<(u32, usize)> = blob
            .iter()
            .flat_map(|&c| around(c))
            .filter(|&n| label[n] != NO_COMPONENT)
            .map(|n| (label[n], n))
            .collect();
        ring.sort_unstable();
        ring.dedup();
        let mut seen = vec![false; bw * (y1 - y0 + 1) as usize];
        let mut queue = Vec::new();
        for group in ring.chunk_by(|a, b| a.0 == b.0) {
            if group.len() < 2 {
                continue;
            }
            seen.iter_mut().for_each(|s| *s = false);
            let first = group[0].1;
            seen[local(first)] = true;
            queue.clear();
            queue.push(first);
            while let Some(c) = queue.pop() {
                for (_, n) in moves.legal_targets(c) {
                    if in_box(n) && !seen[local(n)] {
                        seen[local(n)] = true;
                        queue.push(n);
                    }
                }
            }
            if group.iter().any(|&(_, n)| !seen[local(n)]) {
                return None;
            }
        }
    }
    // Freed cells, in order: a label of their own past every old one when nothing joins them
    // (the largest label found once, when first needed).
    let mut fresh: Option<u32> = None;
    for &f in freed {
        let f = f.index();
        let mut met = NO_COMPONENT;
        for n in around(f) {
            let l = label[n];
            if l == NO_COMPONENT || l == met {
                continue;
            }
            if met != NO_COMPONENT {
                return None;
            }
            met = l;
        }
        // The label only when a legal move reaches a cell holding it.
        let joined = moves
            .legal_targets(f)
            .any(|(_, n)| label[n] != NO_COMPONENT);
        label[f] = if joined {
            met
        } else {
            let last = *fresh.get_or_insert_with(|| {
                old.iter()
                    .copied()
                    .filter(|&l| l != NO_COMPONENT)
                    .max()
                    .unwrap_or(0)
            });
            fresh = Some(last + 1);
            last + 1
        };
    }
    Some(label)
}
