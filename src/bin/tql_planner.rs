//! The `tql_planner` command line.

fn main() {
    tql_planner::process::fix_mmap_threshold();
    std::process::exit(tql_planner::cli::main());
}
