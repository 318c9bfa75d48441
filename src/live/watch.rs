//! Learning as the live view shows it: a [`LiveWatch`] takes each episode's view (from a
//! watching [`crate::core::episodes::Monitor`]) and sends the value field, the tested cells and
//! the greedy path at most `grid_hz` times a second, and every episode's length.

use super::{map_grid, tested_grid, value_grid, Live, LiveFrame, Topic};
use crate::core::cell::CellId;
use crate::core::episodes::EpisodeView;
use crate::core::grid::Grid;
use crate::core::qtable::QTable;
use foxglove::messages::Timestamp;
use std::time::{Duration, Instant};

/// Most `/episodes` lines a second: a fast learner runs thousands of episodes a second.
const MAX_EPISODE_LINES_HZ: f64 = 1000.0;

/// Sends one learning run to a [`Live`] view.
pub struct LiveWatch<'a> {
    live: &'a Live,
    frame: LiveFrame,
    every: Duration,
    last_grids: Option<Instant>,
    last_line: Option<Instant>,
    run: String,
    pace: Duration,
}

impl<'a> LiveWatch<'a> {
    /// A watch of one run (`run` names it in the `/episodes` lines: a method, a goal).
    pub fn new(live: &'a Live, frame: LiveFrame, run: impl Into<String>) -> Self {
        LiveWatch {
            live,
            every: Duration::from_secs_f64(1.0 / live.config().grid_hz),
            frame,
            last_grids: None,
            last_line: None,
            run: run.into(),
            pace: Duration::ZERO,
        }
    }

    /// Waits `pace` after each episode, so that learning that takes milliseconds can be watched.
    pub fn paced(mut self, pace: Duration) -> Self {
        self.pace = pace;
        self
    }

    /// Sends the map (at once: a map is sent when it changes, not at the grid rate).
    pub fn map(&self, grid: &Grid) {
        let msg = map_grid(
            &self.frame,
            grid,
            self.live.config().max_cells,
            Timestamp::now(),
        );
        self.live.send(Topic::Map, &msg);
    }

    /// One episode: its line, and the grids when they are due.
    pub fn seen(&mut self, view: &EpisodeView<'_>) {
        let now = Instant::now();
        let line_due = self
            .last_line
            .is_none_or(|t| now - t >= Duration::from_secs_f64(1.0 / MAX_EPISODE_LINES_HZ));
        let grids_due = self.last_grids.is_none_or(|t| now - t >= self.every);
        if grids_due {
            self.last_grids = Some(now);
            let held = self.grids(view.grid, view.q, view.tested);
            if let Some(path) = view.greedy {
                self.path(view.grid, path.cells());
            }
            self.line(view, Some(held));
        } else if line_due {
            self.line(view, None);
        }
        if grids_due || line_due {
            self.last_line = Some(now);
        }
        if !self.pace.is_zero() {
            std::thread::sleep(self.pace);
        }
    }

    fn line(&self, view: &EpisodeView<'_>, held: Option<usize>) {
        let r = view.report;
        let line = serde_json::json!({
            "run": self.run,
            "episode": r.episode,
            "steps": r.steps,
            "reached": r.reached,
            "greedy_length": r.greedy_length,
            "tested": view.tested.len(),
            "held_cells": held,
        });
        self.live.send_json(Topic::Episodes, &line);
    }

    fn grids(&self, grid: &Grid, q: &QTable, tested: &[CellId]) -> usize {
        let cap = self.live.config().max_cells;
        let (values, held) = value_grid(&self.frame, grid, q, cap, Timestamp::now());
        self.live.send(Topic::Values, &values);
        let tested = tested_grid(&self.frame, grid, tested, cap, Timestamp::now());
        self.live.send(Topic::Tested, &tested);
        held
    }

    fn path(&self, grid: &Grid, cells: &[CellId]) {
        let poses = poses_of(&self.frame, grid, cells);
        self.live.send_poses(Topic::Plan, &self.frame, &poses);
    }

    /// The run's end: the final value field and plan, whatever the rate (`/tested` keeps the
    /// last episode it showed).
    pub fn finish(&mut self, grid: &Grid, q: &QTable, path: Option<&[CellId]>) {
        let cap = self.live.config().max_cells;
        let (values, _) = value_grid(&self.frame, grid, q, cap, Timestamp::now());
        self.live.send(Topic::Values, &values);
        if let Some(cells) = path {
            self.path(grid, cells);
        }
        self.last_grids = Some(Instant::now());
    }
}

/// Cell centres along `cells`, each facing the next (the last as the one before it).
pub fn poses_of(frame: &LiveFrame, grid: &Grid, cells: &[CellId]) -> Vec<(f64, f64, f64)> {
    let pts: Vec<(f64, f64)> = cells.iter().map(|c| frame.centre(grid, *c)).collect();
    let mut yaw = 0.0;
    (0..pts.len())
        .map(|i| {
            if let Some(next) = pts.get(i + 1) {
                yaw = (next.1 - pts[i].1).atan2(next.0 - pts[i].0);
            }
            (pts[i].0, pts[i].1, yaw)
        })
        .collect()
}
