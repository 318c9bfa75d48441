//! The `tql_planner` command line.

fn main() {
    std::process::exit(tql_planner::cli::main());
}
