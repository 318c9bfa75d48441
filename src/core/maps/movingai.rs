//! Moving AI benchmark maps (`.map`) and scenario files (`.scen`).
//!
//! `.` `G` `S` are free; `@` `O` `T` `W` are blocked. `x` is the column and `y` the row from the
//! top, as in `.scen` files, so map row `y` is data row `y` (no flip).

use super::{MapError, OccupancyMap};

/// Parses a `.map` file into occupancy (0 free, 100 blocked), resolution 1 m.
pub fn parse_map(text: &str) -> Result<OccupancyMap, MapError> {
    let err = |line: usize, reason: String| MapError::MovingAi { line, reason };
    let mut lines = text.lines().enumerate();
    let mut width = None;
    let mut height = None;
    for (i, line) in lines.by_ref() {
        let mut parts = line.split_whitespace();
        match (parts.next(), parts.next()) {
            (Some("type"), _) => {}
            (Some("height"), Some(v)) => {
                height = Some(
                    v.parse::<u32>()
                        .map_err(|e| err(i + 1, format!("height: {e}")))?,
                )
            }
            (Some("width"), Some(v)) => {
                width = Some(
                    v.parse::<u32>()
                        .map_err(|e| err(i + 1, format!("width: {e}")))?,
                )
            }
            (Some("map"), None) => break,
            _ => return Err(err(i + 1, format!("unexpected header line '{line}'"))),
        }
    }
    let (Some(width), Some(height)) = (width, height) else {
        return Err(err(1, "header lacks width or height".into()));
    };
    let mut data = Vec::with_capacity(width as usize * height as usize);
    let mut rows = 0u32;
    for (i, line) in lines {
        let line = line.trim_end_matches('\r');
        if line.is_empty() && rows == height {
            continue;
        }
        if rows == height {
            return Err(err(i + 1, format!("more than {height} rows")));
        }
        if line.len() != width as usize {
            return Err(err(
                i + 1,
                format!("row has {} cells, expected {width}", line.len()),
            ));
        }
        for ch in line.chars() {
            data.push(match ch {
                '.' | 'G' | 'S' => 0,
                '@' | 'O' | 'T' | 'W' => 100,
                other => return Err(err(i + 1, format!("unknown terrain '{other}'"))),
            });
        }
        rows += 1;
    }
    if rows != height {
        return Err(err(0, format!("{rows} rows, expected {height}")));
    }
    Ok(OccupancyMap {
        width,
        height,
        resolution: 1.0,
        origin: [0.0; 3],
        data,
    })
}

/// One query of a `.scen` file.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenQuery {
    /// Bucket number.
    pub bucket: u32,
    /// The map file named.
    pub map: String,
    /// Start column.
    pub start_x: i64,
    /// Start row.
    pub start_y: i64,
    /// Goal column.
    pub goal_x: i64,
    /// Goal row.
    pub goal_y: i64,
    /// The optimal length the file gives (octile distance, Moving AI's 8-connected rules).
    pub optimal_length: f64,
}

/// Parses a `.scen` file (`version 1` header, tab-separated rows).
pub fn parse_scen(text: &str) -> Result<Vec<ScenQuery>, MapError> {
    let err = |line: usize, reason: String| MapError::Scenario { line, reason };
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim_end_matches('\r');
        if line.trim().is_empty() || (i == 0 && line.starts_with("version")) {
            continue;
        }
        let f: Vec<&str> = line.split('\t').collect();
        if f.len() != 9 {
            return Err(err(
                i + 1,
                format!("expected 9 tab-separated fields, got {}", f.len()),
            ));
        }
        let int = |k: usize| {
            f[k].trim()
                .parse::<i64>()
                .map_err(|e| err(i + 1, format!("field {}: {e}", k + 1)))
        };
        out.push(ScenQuery {
            bucket: int(0)? as u32,
            map: f[1].to_string(),
            start_x: int(4)?,
            start_y: int(5)?,
            goal_x: int(6)?,
            goal_y: int(7)?,
            optimal_length: f[8]
                .trim()
                .parse()
                .map_err(|e| err(i + 1, format!("field 9: {e}")))?,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terrain_and_row_order() {
        let m = parse_map("type octile\nheight 2\nwidth 3\nmap\n.@G\nTSW\n").unwrap();
        assert_eq!(m.data, vec![0, 100, 0, 100, 0, 100]);
    }

    #[test]
    fn malformed_maps_say_where() {
        let e = parse_map("type octile\nheight 2\nwidth 3\nmap\n.@G\n.x.\n").unwrap_err();
        assert!(matches!(e, MapError::MovingAi { line: 6, .. }), "{e}");
        assert!(parse_map("type octile\nheight 3\nwidth 3\nmap\n...\n").is_err());
    }

    #[test]
    fn scen_rows_parse() {
        let q = parse_scen("version 1\n3\tm.map\t32\t32\t11\t6\t7\t18\t13.65685425\n").unwrap();
        assert_eq!(
            (q[0].start_x, q[0].start_y, q[0].goal_x, q[0].goal_y),
            (11, 6, 7, 18)
        );
        assert!(parse_scen("version 1\n3\tm.map\t32\n").is_err());
    }
}
