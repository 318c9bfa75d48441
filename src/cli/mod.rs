//! The `tql_planner` command line: flags parsed and validated here, work done by [`crate::core`].

mod args;
mod bench;
mod costmap;
mod day_bench;
mod error;
mod experiment;
mod grid_export;
#[cfg(feature = "live")]
mod live;
mod map_changes;
mod map_info;
mod measure;
mod people;
mod plan;
mod plots;
mod progress;
mod replan_bench;
mod replan_measure;
#[cfg(feature = "ros")]
mod replay;
mod setup;
mod smooth_bench;

pub use args::{Cli, Command};
pub use error::CliError;

use clap::Parser;
use serde_json::Value;
use std::io::Write as _;

/// Runs the command line and returns the process exit status.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return argument_error(e),
    };
    let json = cli.command.json();
    let result = match cli.command {
        Command::Plan(a) => plan::run(&a),
        Command::MapInfo(a) => map_info::run(&a),
        Command::Bench(a) => bench::run(&a),
        Command::Experiment(a) => experiment::run(&a),
        Command::Costmap(a) => costmap::run(&a),
        #[cfg(feature = "ros")]
        Command::Replay(a) => replay::run(&a),
    };
    report(result, json)
}

/// Reports a command line clap refused: as the JSON error object when `--json` was given
/// (code `invalid_arguments`, exit 2), else clap's own message; help and version print as usual.
fn argument_error(e: clap::Error) -> i32 {
    use clap::error::ErrorKind;
    if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
        let _ = e.print();
        return 0;
    }
    if std::env::args().any(|a| a == "--json") {
        // clap's first line names the problem; the rest is usage help.
        let text = e.to_string();
        let first = text.lines().next().unwrap_or_default();
        let message = first.trim_start_matches("error: ").to_string();
        report(Err(CliError::usage(message)), true)
    } else {
        let _ = e.print();
        2
    }
}

/// Prints a command's outcome (JSON on stdout with `--json`, text otherwise) and gives its exit status.
fn report(result: Result<(Value, String), CliError>, json: bool) -> i32 {
    match result {
        Ok((value, text)) => {
            // A closed stdout (`| head`) is not an error of the command: nothing to print to.
            let mut out = std::io::stdout().lock();
            let _ = if json {
                writeln!(out, "{value}")
            } else {
                write!(out, "{text}")
            };
            0
        }
        Err(e) => {
            if json {
                let _ = writeln!(
                    std::io::stdout().lock(),
                    "{}",
                    serde_json::json!({"status": "error", "error": {"code": e.code, "message": e.message}})
                );
            }
            eprintln!("tql_planner: error [{}]: {}", e.code, e.message);
            e.exit_status
        }
    }
}

/// `--live` in a build without the live view: a clear error rather than a silent no-op.
#[cfg(not(feature = "live"))]
fn live_unavailable(args: &args::LiveArgs) -> Result<(), CliError> {
    match args.live {
        Some(_) => Err(CliError::usage(
            "--live needs the live view, and this build has it off (cargo feature `live`)",
        )),
        None => Ok(()),
    }
}
