//! Nav2 map_server maps: a YAML description and an image, converted as `map_io.cpp` does.
//!
//! Per pixel: `shade` is the mean of the R, G, B samples (a grey pixel counts three times), and in
//! trinary mode with an alpha channel the alpha sample joins that mean. `occ = 1 - shade` (or
//! `shade` when `negate`). Trinary: `occ > occupied_thresh` is 100, `occ < free_thresh` is 0, else
//! -1. Scale: a pixel that is not opaque is -1, then as trinary but the middle band becomes
//! `rint((occ - free) / (occupied - free) * 100)`. Raw: `round(shade * 255)` if in 0..=100, else -1.
//! The image's top row becomes the last data row (row 0 of an OccupancyGrid is the bottom).

use super::image::Image;
use super::{MapError, OccupancyMap};
use serde_yaml::Value;

/// How pixel values become occupancy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Free, occupied or unknown.
    Trinary,
    /// Free, occupied, or a value in between.
    Scale,
    /// The pixel value itself.
    Raw,
}

/// The fields of a map_server YAML file.
#[derive(Clone, Debug, PartialEq)]
pub struct MapYaml {
    /// The image file, relative to the YAML file unless absolute.
    pub image: String,
    /// Metres per cell.
    pub resolution: f64,
    /// Pose of the lower-left cell's corner: x, y, yaw.
    pub origin: [f64; 3],
    /// Whether black means free.
    pub negate: bool,
    /// Above this occupancy probability a cell is occupied.
    pub occupied_thresh: f64,
    /// Below this a cell is free.
    pub free_thresh: f64,
    /// Conversion mode.
    pub mode: Mode,
}

/// Parses a map_server YAML file.
pub fn parse_yaml(text: &str) -> Result<MapYaml, MapError> {
    let doc: Value = serde_yaml::from_str(text).map_err(|e| MapError::Yaml(e.to_string()))?;
    let map = doc
        .as_mapping()
        .ok_or_else(|| MapError::Yaml("the document is not a mapping".into()))?;
    let get = |key: &'static str| map.get(key);
    let number = |key: &'static str| -> Result<f64, MapError> {
        let v = get(key).ok_or(MapError::MissingKey(key))?;
        let n = v.as_f64().ok_or_else(|| MapError::BadValue {
            key,
            reason: format!("must be a number, got {v:?}"),
        })?;
        if !n.is_finite() {
            return Err(MapError::BadValue {
                key,
                reason: "must be finite".into(),
            });
        }
        Ok(n)
    };
    let image = get("image")
        .ok_or(MapError::MissingKey("image"))?
        .as_str()
        .ok_or_else(|| MapError::BadValue {
            key: "image",
            reason: "must be a string".into(),
        })?
        .to_string();
    let resolution = number("resolution")?;
    if resolution <= 0.0 {
        return Err(MapError::BadValue {
            key: "resolution",
            reason: format!("must be positive, got {resolution}"),
        });
    }
    let origin_seq = get("origin")
        .ok_or(MapError::MissingKey("origin"))?
        .as_sequence()
        .filter(|s| s.len() == 3)
        .ok_or_else(|| MapError::BadValue {
            key: "origin",
            reason: "must be a list [x, y, yaw]".into(),
        })?;
    let mut origin = [0.0; 3];
    for (o, v) in origin.iter_mut().zip(origin_seq) {
        *o = v
            .as_f64()
            .filter(|n| n.is_finite())
            .ok_or_else(|| MapError::BadValue {
                key: "origin",
                reason: "must hold three finite numbers".into(),
            })?;
    }
    let negate = match get("negate") {
        None => false,
        Some(Value::Bool(b)) => *b,
        Some(v) => match v.as_i64() {
            Some(0) => false,
            Some(1) => true,
            _ => {
                return Err(MapError::BadValue {
                    key: "negate",
                    reason: "must be 0 or 1".into(),
                })
            }
        },
    };
    let occupied_thresh = number("occupied_thresh")?;
    let free_thresh = number("free_thresh")?;
    let mode = match get("mode").map(|v| v.as_str()) {
        None | Some(Some("trinary")) => Mode::Trinary,
        Some(Some("scale")) => Mode::Scale,
        Some(Some("raw")) => Mode::Raw,
        Some(other) => {
            return Err(MapError::BadValue {
                key: "mode",
                reason: format!("must be trinary, scale or raw, got {other:?}"),
            })
        }
    };
    Ok(MapYaml {
        image,
        resolution,
        origin,
        negate,
        occupied_thresh,
        free_thresh,
        mode,
    })
}

/// Converts a decoded image into the OccupancyGrid map_server would publish.
pub fn to_occupancy(yaml: &MapYaml, image: &Image) -> OccupancyMap {
    let (w, h) = (image.width, image.height);
    let mut data = vec![-1i8; w as usize * h as usize];
    for y in 0..h {
        for x in 0..w {
            let px = image.pixel(x, y);
            let colour = &px[..image.colour_channels];
            // Grey counts as R = G = B.
            let rgb_sum: f64 = if colour.len() == 1 {
                3.0 * colour[0]
            } else {
                colour.iter().sum()
            };
            let alpha = image.has_alpha.then(|| px[image.colour_channels]);
            let shade = match (yaml.mode, alpha) {
                (Mode::Trinary, Some(a)) => (rgb_sum + a) / 4.0,
                _ => rgb_sum / 3.0,
            };
            let occ = if yaml.negate { shade } else { 1.0 - shade };
            let cell = match yaml.mode {
                Mode::Trinary => trinary(yaml, occ),
                Mode::Scale if alpha.is_some_and(|a| a < 1.0) => -1,
                Mode::Scale => {
                    if yaml.occupied_thresh < occ {
                        100
                    } else if occ < yaml.free_thresh {
                        0
                    } else {
                        let span = yaml.occupied_thresh - yaml.free_thresh;
                        ((occ - yaml.free_thresh) / span * 100.0).round_ties_even() as i8
                    }
                }
                Mode::Raw => {
                    let v = (shade * 255.0).round();
                    if (0.0..=100.0).contains(&v) {
                        v as i8
                    } else {
                        -1
                    }
                }
            };
            data[(w * (h - y - 1) + x) as usize] = cell;
        }
    }
    OccupancyMap {
        width: w,
        height: h,
        resolution: yaml.resolution,
        origin: yaml.origin,
        data,
    }
}

fn trinary(yaml: &MapYaml, occ: f64) -> i8 {
    if yaml.occupied_thresh < occ {
        100
    } else if occ < yaml.free_thresh {
        0
    } else {
        -1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::maps::image::decode;

    const YAML: &str = "image: m.pgm\nresolution: 0.05\norigin: [-1.0, -2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

    #[test]
    fn yaml_fields_and_defaults() {
        let y = parse_yaml(YAML).unwrap();
        assert_eq!(y.mode, Mode::Trinary);
        assert_eq!(y.origin, [-1.0, -2.0, 0.0]);
        assert!(!y.negate);
    }

    #[test]
    fn bad_yaml_names_the_key() {
        let no_res = YAML.replace("resolution: 0.05\n", "");
        assert_eq!(parse_yaml(&no_res), Err(MapError::MissingKey("resolution")));
        let zero = YAML.replace("0.05", "0");
        assert!(matches!(
            parse_yaml(&zero),
            Err(MapError::BadValue {
                key: "resolution",
                ..
            })
        ));
        assert!(matches!(parse_yaml("mode: [1"), Err(MapError::Yaml(_))));
    }

    #[test]
    fn scale_and_raw_modes_follow_map_server() {
        // One row: black, mid grey, white.
        let mut pgm = b"P5\n3 1\n255\n".to_vec();
        pgm.extend_from_slice(&[0, 128, 255]);
        let img = decode(&pgm).unwrap();
        let mut y = parse_yaml(YAML).unwrap();
        y.mode = Mode::Scale;
        // occ of 128 is 1 - 128/255 = 0.498: rint((0.498 - 0.196) / (0.65 - 0.196) * 100) = 67.
        assert_eq!(to_occupancy(&y, &img).data, vec![100, 67, 0]);
        y.mode = Mode::Raw;
        // Raw: the value itself when in 0..=100, else unknown.
        assert_eq!(to_occupancy(&y, &img).data, vec![0, -1, -1]);
        y.negate = true;
        y.mode = Mode::Trinary;
        assert_eq!(to_occupancy(&y, &img).data, vec![0, -1, 100]);
    }

    #[test]
    fn alpha_joins_the_mean_in_trinary_and_marks_unknown_in_scale() {
        // Grey+alpha PNG-like image: white opaque, white fully transparent.
        let img = Image {
            width: 2,
            height: 1,
            colour_channels: 1,
            has_alpha: true,
            samples: vec![1.0, 1.0, 1.0, 0.0],
        };
        let mut y = parse_yaml(YAML).unwrap();
        // Transparent white: shade (3*1 + 0)/4 = 0.75, occ 0.25: neither free nor occupied.
        assert_eq!(to_occupancy(&y, &img).data, vec![0, -1]);
        y.mode = Mode::Scale;
        assert_eq!(to_occupancy(&y, &img).data, vec![0, -1]);
    }

    #[test]
    fn image_rows_are_flipped_and_thresholded() {
        // Top row: black (occupied), white (free); bottom row: mid grey (unknown), white.
        let mut pgm = b"P5\n2 2\n255\n".to_vec();
        pgm.extend_from_slice(&[0, 255, 205, 254]);
        let m = to_occupancy(&parse_yaml(YAML).unwrap(), &decode(&pgm).unwrap());
        assert_eq!(m.data, vec![-1, 0, 100, 0]);
    }
}
