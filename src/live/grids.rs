//! The live view's grids: the map, the value field and the tested cells as `foxglove.Grid`
//! messages of RGBA cells, thinned to at most a set number of cells so that a large map does not
//! flood a browser.

use crate::core::cell::CellId;
use crate::core::grid::Grid as CellGrid;
use crate::core::qtable::QTable;
use foxglove::messages::packed_element_field::NumericType;
use foxglove::messages::{Grid, PackedElementField, Pose, Quaternion, Timestamp, Vector2, Vector3};

/// Where the grids lie: the frame, metres per cell and the corner of cell (0, 0).
#[derive(Clone, Debug, PartialEq)]
pub struct LiveFrame {
    /// The frame the grids and poses are in (`map`).
    pub frame_id: String,
    /// Metres per cell (1.0 for Moving AI maps).
    pub resolution: f64,
    /// Corner of cell (0, 0): x, y.
    pub origin: (f64, f64),
}

impl LiveFrame {
    /// The centre of `cell` of `grid`, in the frame.
    pub fn centre(&self, grid: &CellGrid, cell: CellId) -> (f64, f64) {
        let c = grid.coord(cell);
        (
            self.origin.0 + (c.x as f64 + 0.5) * self.resolution,
            self.origin.1 + (c.y as f64 + 0.5) * self.resolution,
        )
    }
}

/// How a grid of `width` x `height` cells is thinned: each shown cell covers `stride` x `stride`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Thinning {
    /// Map cells per shown cell along each axis (1 = every cell).
    pub stride: u32,
    /// Shown cells along x.
    pub columns: u32,
    /// Shown cells along y.
    pub rows: u32,
}

impl Thinning {
    /// The smallest stride that shows at most `max_cells` cells (at least one cell).
    pub fn of(width: u32, height: u32, max_cells: usize) -> Thinning {
        let cells = width as f64 * height as f64;
        let mut stride = (cells / max_cells.max(1) as f64).sqrt().ceil().max(1.0) as u32;
        let shown = |s: u32| width.div_ceil(s) as usize * height.div_ceil(s) as usize;
        while shown(stride) > max_cells.max(1) {
            stride += 1;
        }
        Thinning {
            stride,
            columns: width.div_ceil(stride),
            rows: height.div_ceil(stride),
        }
    }

    /// The shown cell that map cell (`x`, `y`) falls in.
    fn shown(&self, x: u32, y: u32) -> usize {
        (y / self.stride) as usize * self.columns as usize + (x / self.stride) as usize
    }
}

const RGBA: [(&str, u32); 4] = [("red", 0), ("green", 1), ("blue", 2), ("alpha", 3)];

fn message(frame: &LiveFrame, thin: Thinning, stamp: Timestamp, data: Vec<u8>) -> Grid {
    let size = frame.resolution * thin.stride as f64;
    Grid {
        timestamp: Some(stamp),
        frame_id: frame.frame_id.clone(),
        pose: Some(Pose {
            position: Some(Vector3 {
                x: frame.origin.0,
                y: frame.origin.1,
                z: 0.0,
            }),
            orientation: Some(Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            }),
        }),
        column_count: thin.columns,
        cell_size: Some(Vector2 { x: size, y: size }),
        row_stride: thin.columns * 4,
        cell_stride: 4,
        fields: RGBA
            .iter()
            .map(|(name, offset)| PackedElementField {
                name: name.to_string(),
                offset: *offset,
                r#type: NumericType::Uint8 as i32,
            })
            .collect(),
        data: data.into(),
    }
}

/// The map: free cells white, occupied black, unknown grey, costs shaded (a shown cell takes the
/// worst of the cells it covers: occupied, then unknown, then the highest cost).
pub fn map_grid(frame: &LiveFrame, grid: &CellGrid, max_cells: usize, stamp: Timestamp) -> Grid {
    let thin = Thinning::of(grid.width(), grid.height(), max_cells);
    // Per shown cell, a badness: 0..=100 cost, 101 unknown-like, 102 occupied.
    let mut worst = vec![0u8; thin.columns as usize * thin.rows as usize];
    for i in 0..grid.len() as u32 {
        let cell = CellId(i);
        let c = grid.coord(cell);
        let bad = if grid.is_blocked(cell) {
            102
        } else {
            grid.cost_value(cell).min(100)
        };
        let s = &mut worst[thin.shown(c.x as u32, c.y as u32)];
        *s = (*s).max(bad);
    }
    let mut data = Vec::with_capacity(worst.len() * 4);
    for bad in worst {
        let grey = if bad >= 102 {
            0
        } else {
            255 - (bad as u32 * 160 / 100) as u8
        };
        data.extend_from_slice(&[grey, grey, grey, 255]);
    }
    message(frame, thin, stamp, data)
}

/// Blue (low) to red (high), through green and yellow: a value's colour for `t` in 0..=1.
fn ramp(t: f64) -> [u8; 3] {
    let t = t.clamp(0.0, 1.0);
    let stops = [
        [48.0, 18.0, 160.0],
        [30.0, 150.0, 240.0],
        [60.0, 200.0, 90.0],
        [250.0, 210.0, 40.0],
        [220.0, 40.0, 30.0],
    ];
    let x = t * (stops.len() - 1) as f64;
    let i = (x.floor() as usize).min(stops.len() - 2);
    let f = x - i as f64;
    let mix = |k: usize| (stops[i][k] * (1.0 - f) + stops[i + 1][k] * f).round() as u8;
    [mix(0), mix(1), mix(2)]
}

/// The cells the table holds values for: written rows (a table with a prior), or rows with a
/// non-zero value (the paper's zero tables), never blocked cells.
pub fn held_cells(grid: &CellGrid, q: &QTable) -> Vec<CellId> {
    let held: Vec<CellId> = if q.has_prior() {
        q.written_cells().collect()
    } else {
        (0..grid.len() as u32)
            .map(CellId)
            .filter(|c| q.row(*c).iter().any(|v| *v != 0.0))
            .collect()
    };
    held.into_iter().filter(|c| !grid.is_blocked(*c)).collect()
}

/// The value field: each held cell's best action value, coloured by its rank among the held
/// values (blue lowest, red highest: ranks, not the values themselves, so that a few cells near
/// the goal do not leave the rest of the field one colour); a shown cell takes the highest of its
/// cells; cells without a value are clear. Also returns how many cells are held.
pub fn value_grid(
    frame: &LiveFrame,
    grid: &CellGrid,
    q: &QTable,
    max_cells: usize,
    stamp: Timestamp,
) -> (Grid, usize) {
    let thin = Thinning::of(grid.width(), grid.height(), max_cells);
    let held = held_cells(grid, q);
    let mut best = vec![f64::NEG_INFINITY; thin.columns as usize * thin.rows as usize];
    for &cell in &held {
        let v = q.max(cell);
        if v.is_finite() {
            let c = grid.coord(cell);
            let s = &mut best[thin.shown(c.x as u32, c.y as u32)];
            *s = s.max(v);
        }
    }
    let mut sorted: Vec<f64> = best.iter().copied().filter(|v| v.is_finite()).collect();
    sorted.sort_by(f64::total_cmp);
    let top = sorted.len().saturating_sub(1).max(1) as f64;
    let mut data = Vec::with_capacity(best.len() * 4);
    for v in best {
        if v.is_finite() {
            let rank = sorted.partition_point(|x| *x < v) as f64;
            let [r, g, b] = ramp(rank / top);
            data.extend_from_slice(&[r, g, b, 230]);
        } else {
            data.extend_from_slice(&[0, 0, 0, 0]);
        }
    }
    (message(frame, thin, stamp, data), held.len())
}

/// The cells an episode's deep tests expanded, orange; the rest clear.
pub fn tested_grid(
    frame: &LiveFrame,
    grid: &CellGrid,
    tested: &[CellId],
    max_cells: usize,
    stamp: Timestamp,
) -> Grid {
    let thin = Thinning::of(grid.width(), grid.height(), max_cells);
    let mut data = vec![0u8; thin.columns as usize * thin.rows as usize * 4];
    for &cell in tested {
        if cell.index() >= grid.len() {
            continue;
        }
        let c = grid.coord(cell);
        let i = thin.shown(c.x as u32, c.y as u32) * 4;
        data[i..i + 4].copy_from_slice(&[255, 140, 0, 200]);
    }
    message(frame, thin, stamp, data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_every_cell_of_a_small_map_and_caps_a_large_one() {
        assert_eq!(
            Thinning::of(100, 50, 10_000),
            Thinning {
                stride: 1,
                columns: 100,
                rows: 50
            }
        );
        let t = Thinning::of(2012, 3348, 262_144);
        assert!(t.columns as usize * t.rows as usize <= 262_144, "{t:?}");
        assert!(t.stride >= 2);
        let big = Thinning::of(5000, 5000, 262_144);
        assert!(big.columns as usize * big.rows as usize <= 262_144);
    }

    #[test]
    fn the_ramp_runs_from_blue_to_red() {
        let low = ramp(0.0);
        let high = ramp(1.0);
        assert!(low[2] > low[0] && high[0] > high[2]);
    }
}
