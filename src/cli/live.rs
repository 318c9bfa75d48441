//! `--live`: the command line's live view. The map is sent at start, each learning run is
//! watched episode by episode, and after the last run the view is held (Enter, or
//! `--live-hold`) so that a viewer can look at the final state.

use super::args::LiveArgs;
use super::error::CliError;
use crate::core::grid::Grid;
use crate::core::maps::OccupancyMap;
use crate::live::{Live, LiveConfig, LiveFrame, LiveWatch, Topic};
use std::io::BufRead;
use std::time::Duration;

/// The exit status of a live view that could not start (its port taken, say).
pub const LIVE_EXIT: i32 = 10;

/// A live view serving one command's runs.
pub struct LiveSession {
    live: Live,
    frame: LiveFrame,
    args: LiveArgs,
}

impl LiveSession {
    /// Starts the view when `--live` is given, sends the map and waits for a viewer when
    /// `--live-wait` asks to; `None` without `--live`.
    pub fn start(
        args: &LiveArgs,
        map: &OccupancyMap,
        grid: &Grid,
    ) -> Result<Option<Self>, CliError> {
        let Some(port) = args.live else {
            return Ok(None);
        };
        let seconds = |s: f64| s >= 0.0 && s.is_finite();
        if !seconds(args.live_wait)
            || !seconds(args.live_pace)
            || args.live_hold.is_some_and(|h| !seconds(h))
        {
            return Err(CliError::usage(
                "--live-wait, --live-pace and --live-hold take a number of seconds, 0 or more",
            ));
        }
        let config = LiveConfig {
            host: args.live_host.clone(),
            port,
            grid_hz: args.live_rate,
            max_cells: args.live_max_cells,
        };
        let live = Live::start(config, "tql_planner")
            .map_err(|e| CliError::new("live_view_failed", e.to_string(), LIVE_EXIT))?;
        eprintln!(
            "live view: ws://{}:{} (Foxglove WebSocket; open it in Foxglove or Lichtblick)",
            args.live_host,
            live.port()
        );
        let frame = LiveFrame {
            frame_id: "map".to_string(),
            resolution: map.resolution,
            origin: (map.origin[0], map.origin[1]),
        };
        let session = LiveSession {
            live,
            frame,
            args: args.clone(),
        };
        LiveWatch::new(&session.live, session.frame.clone(), "map").map(grid);
        if args.live_wait > 0.0 {
            let seen = session
                .live
                .wait_for_subscriber(Topic::Values, Duration::from_secs_f64(args.live_wait));
            if !seen {
                eprintln!(
                    "live view: no viewer subscribed within {} s; learning anyway",
                    args.live_wait
                );
            }
        }
        Ok(Some(session))
    }

    /// A watch of one run.
    pub fn watch(&self, run: &str) -> LiveWatch<'_> {
        LiveWatch::new(&self.live, self.frame.clone(), run)
            .paced(Duration::from_secs_f64(self.args.live_pace))
    }

    /// Keeps serving after the last run: `--live-hold` seconds, else until Enter (or the end of
    /// standard input).
    pub fn hold(&self) {
        match self.args.live_hold {
            Some(s) => {
                eprintln!("live view: holding for {s} s");
                std::thread::sleep(Duration::from_secs_f64(s));
            }
            None => {
                eprintln!("live view: press Enter to exit");
                let mut line = String::new();
                let _ = std::io::stdin().lock().read_line(&mut line);
            }
        }
    }
}
