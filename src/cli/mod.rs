//! The `tql_planner` command line: flags parsed and validated here, work done by [`crate::core`].

mod args;
mod bench;
mod error;
mod experiment;
mod map_info;
mod measure;
mod plan;
mod plots;
mod progress;
mod setup;

pub use args::{Cli, Command};
pub use error::CliError;

use clap::Parser;
use serde_json::Value;

/// Runs the command line and returns the process exit status.
pub fn main() -> i32 {
    let cli = Cli::parse();
    let json = cli.command.json();
    let result = match cli.command {
        Command::Plan(a) => plan::run(&a),
        Command::MapInfo(a) => map_info::run(&a),
        Command::Bench(a) => bench::run(&a),
        Command::Experiment(a) => experiment::run(&a),
    };
    report(result, json)
}

/// Prints a command's outcome (JSON on stdout with `--json`, text otherwise) and gives its exit status.
fn report(result: Result<(Value, String), CliError>, json: bool) -> i32 {
    match result {
        Ok((value, text)) => {
            if json {
                println!("{value}");
            } else {
                print!("{text}");
            }
            0
        }
        Err(e) => {
            if json {
                println!(
                    "{}",
                    serde_json::json!({"status": "error", "error": {"code": e.code, "message": e.message}})
                );
            }
            eprintln!("tql_planner: error [{}]: {}", e.code, e.message);
            e.exit_status
        }
    }
}
