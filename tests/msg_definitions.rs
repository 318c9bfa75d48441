//! The Rust structs of the project's own interfaces match `msg/*.msg`, field by field and in order
//! (CDR is positional, so the order is the wire format).
#![cfg(feature = "ros")]

use tql_planner::ros::msgs::tql_planner::PlannerStatus;

struct MsgFile {
    fields: Vec<(String, String)>,
    constants: Vec<(String, String, String)>,
}

fn parse(text: &str) -> MsgFile {
    let mut fields = Vec::new();
    let mut constants = Vec::new();
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let (ty, rest) = line.split_once(char::is_whitespace).expect("type and name");
        let rest = rest.trim();
        match rest.split_once('=') {
            Some((name, value)) => constants.push((
                ty.to_string(),
                name.trim().to_string(),
                value.trim().to_string(),
            )),
            None => fields.push((rest.to_string(), ty.to_string())),
        }
    }
    MsgFile { fields, constants }
}

#[test]
fn planner_status_matches_its_msg_file() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/msg/PlannerStatus.msg"
    ))
    .unwrap();
    let msg = parse(&text);
    let rust: Vec<(String, String)> = PlannerStatus::FIELDS
        .iter()
        .map(|(n, t)| (n.to_string(), t.to_string()))
        .collect();
    assert_eq!(msg.fields, rust);
    let consts: Vec<(String, String, String)> = PlannerStatus::CONSTANTS
        .iter()
        .map(|(n, v)| ("uint8".to_string(), n.to_string(), v.to_string()))
        .collect();
    assert_eq!(msg.constants, consts);
}

#[test]
fn planner_status_serialises_exactly_the_declared_fields() {
    // serde's field names are the struct's; they must be the .msg names, all of them.
    let value = serde_json::to_value(PlannerStatus::default()).unwrap();
    let mut names: Vec<&str> = value
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    let mut declared: Vec<&str> = PlannerStatus::FIELDS.iter().map(|(n, _)| *n).collect();
    names.sort_unstable();
    declared.sort_unstable();
    assert_eq!(names, declared);
}
