//! Decoders for the image formats map_server reads: PGM (binary P5 and ASCII P2) and PNG.

use super::MapError;

/// A decoded image: samples scaled to `0.0..=1.0`, row 0 at the top, as in the file.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Colour channels per pixel: 1 (grey) or 3 (RGB).
    pub colour_channels: usize,
    /// Whether a last alpha channel follows the colour channels (1.0 = opaque).
    pub has_alpha: bool,
    /// Interleaved samples, row-major.
    pub samples: Vec<f64>,
}

impl Image {
    /// Samples per pixel.
    pub fn channels(&self) -> usize {
        self.colour_channels + usize::from(self.has_alpha)
    }

    /// The samples of pixel `(x, y)`, `y` counted from the top.
    pub fn pixel(&self, x: u32, y: u32) -> &[f64] {
        let n = self.channels();
        let i = (y as usize * self.width as usize + x as usize) * n;
        &self.samples[i..i + n]
    }
}

/// Decodes PGM or PNG, chosen by the file's magic bytes.
pub fn decode(bytes: &[u8]) -> Result<Image, MapError> {
    if bytes.starts_with(b"\x89PNG") {
        decode_png(bytes)
    } else if bytes.starts_with(b"P5") || bytes.starts_with(b"P2") {
        decode_pgm(bytes)
    } else {
        Err(MapError::Image(
            "unsupported image format (expected PGM P5/P2 or PNG)".into(),
        ))
    }
}

/// Decodes a PGM image (8- or 16-bit binary P5, or ASCII P2).
pub fn decode_pgm(bytes: &[u8]) -> Result<Image, MapError> {
    let bad = |m: &str| MapError::Image(format!("PGM: {m}"));
    let ascii = bytes.starts_with(b"P2");
    let mut pos = 2;
    let mut header = [0u32; 3];
    for field in header.iter_mut() {
        *field = next_number(bytes, &mut pos).ok_or_else(|| bad("truncated header"))?;
    }
    let [width, height, maxval] = header;
    if width == 0 || height == 0 {
        return Err(bad("zero width or height"));
    }
    if maxval == 0 || maxval > 65535 {
        return Err(bad("maxval must be in 1..=65535"));
    }
    let count = width as usize * height as usize;
    let scale = maxval as f64;
    let samples: Vec<f64> = if ascii {
        (0..count)
            .map(|_| next_number(bytes, &mut pos).map(|v| v as f64 / scale))
            .collect::<Option<_>>()
            .ok_or_else(|| bad("fewer samples than width*height"))?
    } else {
        // Exactly one whitespace byte separates the header from the raster.
        let raster = bytes.get(pos + 1..).ok_or_else(|| bad("no raster"))?;
        let wide = maxval > 255;
        let need = count * if wide { 2 } else { 1 };
        if raster.len() < need {
            return Err(bad("raster shorter than width*height"));
        }
        if wide {
            raster[..need]
                .chunks_exact(2)
                .map(|b| u16::from_be_bytes([b[0], b[1]]) as f64 / scale)
                .collect()
        } else {
            raster[..need].iter().map(|&b| b as f64 / scale).collect()
        }
    };
    Ok(Image {
        width,
        height,
        colour_channels: 1,
        has_alpha: false,
        samples,
    })
}

/// Reads the next decimal number of a PGM header or ASCII raster, skipping `#` comments.
fn next_number(bytes: &[u8], pos: &mut usize) -> Option<u32> {
    loop {
        match bytes.get(*pos)? {
            b'#' => {
                while *bytes.get(*pos)? != b'\n' {
                    *pos += 1;
                }
            }
            b if b.is_ascii_whitespace() => *pos += 1,
            _ => break,
        }
    }
    let start = *pos;
    while bytes.get(*pos).is_some_and(u8::is_ascii_digit) {
        *pos += 1;
    }
    std::str::from_utf8(&bytes[start..*pos]).ok()?.parse().ok()
}

/// Decodes a PNG image: grey, grey+alpha, RGB, RGBA or palette, any bit depth.
pub fn decode_png(bytes: &[u8]) -> Result<Image, MapError> {
    let bad = |e: png::DecodingError| MapError::Image(format!("PNG: {e}"));
    let mut decoder = png::Decoder::new(bytes);
    // Palette and low bit depths become 8-bit samples; tRNS becomes an alpha channel.
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder.read_info().map_err(bad)?;
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).map_err(bad)?;
    let (colour_channels, has_alpha) = match info.color_type {
        png::ColorType::Grayscale => (1, false),
        png::ColorType::GrayscaleAlpha => (1, true),
        png::ColorType::Rgb => (3, false),
        png::ColorType::Rgba => (3, true),
        png::ColorType::Indexed => {
            return Err(MapError::Image("PNG: palette was not expanded".into()))
        }
    };
    let data = &buf[..info.buffer_size()];
    let samples = match info.bit_depth {
        png::BitDepth::Sixteen => data
            .chunks_exact(2)
            .map(|b| u16::from_be_bytes([b[0], b[1]]) as f64 / 65535.0)
            .collect(),
        _ => data.iter().map(|&b| b as f64 / 255.0).collect(),
    };
    Ok(Image {
        width: info.width,
        height: info.height,
        colour_channels,
        has_alpha,
        samples,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ascii_and_binary_pgm_agree() {
        let ascii = b"P2\n# c\n2 2\n255\n0 255\n128 64\n";
        let mut binary = b"P5\n2 2\n255\n".to_vec();
        binary.extend_from_slice(&[0, 255, 128, 64]);
        assert_eq!(decode(ascii).unwrap(), decode(&binary).unwrap());
        assert_eq!(decode(ascii).unwrap().pixel(0, 1), &[128.0 / 255.0]);
    }

    #[test]
    fn truncated_and_unknown_images_are_errors() {
        assert!(decode(b"P5\n2 2\n255\n\x00").is_err());
        assert!(decode(b"GIF89a").is_err());
        assert!(decode(b"\x89PNG\r\n\x1a\nrubbish").is_err());
    }
}
