//! `tql_planner_node`: the ROS 2 node. See `tql_planner::ros`.

use tql_planner::ros::{args, node};

fn main() {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    if argv.iter().any(|a| a == "-h" || a == "--help") {
        println!("usage: tql_planner_node [--ros-args [-r from:=to] [-p name:=value] [--params-file FILE] [--log-level LEVEL]]");
        return;
    }
    let parsed = match args::parse(argv) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("tql_planner_node: {e}");
            std::process::exit(2);
        }
    };
    let domain = match args::domain_id(std::env::var("ROS_DOMAIN_ID").ok().as_deref()) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("tql_planner_node: {e}");
            std::process::exit(2);
        }
    };
    if let Err(e) = node::run_blocking(parsed, domain) {
        eprintln!("tql_planner_node: {e}");
        std::process::exit(1);
    }
}
