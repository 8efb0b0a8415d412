//! Colour maps (Viridis, red–blue) and the PNG encoder that the figures
//! and the snapshot renderer share.

use std::path::Path;

use crate::error::{Error, Result};

/// Viridis (perceptually uniform, dark blue to yellow) at 9 equally spaced
/// stops (R viridisLite's `viridis(9)`, the data of matplotlib's map),
/// interpolated linearly between them.
pub const VIRIDIS: [[u8; 3]; 9] = [
    [0x44, 0x01, 0x54],
    [0x47, 0x2d, 0x7b],
    [0x3b, 0x52, 0x8b],
    [0x2c, 0x72, 0x8e],
    [0x21, 0x90, 0x8c],
    [0x27, 0xad, 0x81],
    [0x5d, 0xc8, 0x63],
    [0xaa, 0xdc, 0x32],
    [0xfd, 0xe7, 0x25],
];

/// ColorBrewer's diverging RdBu (7 classes), from blue (−1) through
/// near-white (0) to red (+1).
pub const RED_BLUE: [[u8; 3]; 7] = [
    [0x21, 0x66, 0xac],
    [0x67, 0xa9, 0xcf],
    [0xd1, 0xe5, 0xf0],
    [0xf7, 0xf7, 0xf7],
    [0xfd, 0xdb, 0xc7],
    [0xef, 0x8a, 0x62],
    [0xb2, 0x18, 0x2b],
];

/// The colour of `t` in [0, 1] (clamped; NaN as 0) on a map of stops.
pub fn colour_at(stops: &[[u8; 3]], t: f64) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let x = t * (stops.len() - 1) as f64;
    let i = (x.floor() as usize).min(stops.len() - 2);
    let f = x - i as f64;
    std::array::from_fn(|c| {
        let (a, b) = (stops[i][c] as f64, stops[i + 1][c] as f64);
        (a + (b - a) * f).round() as u8
    })
}

/// Writes an RGB image (row by row from the top, 3 bytes a pixel) as PNG,
/// atomically.
pub fn write_png(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<()> {
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        // Figures are mostly flat colour: adaptive filters and the best
        // deflate make them several times smaller, at a few ms each.
        enc.set_compression(png::Compression::Best);
        enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        let mut w = enc
            .write_header()
            .map_err(|e| Error::io(path, std::io::Error::other(e.to_string())))?;
        w.write_image_data(rgb)
            .map_err(|e| Error::io(path, std::io::Error::other(e.to_string())))?;
    }
    crate::output::write_atomic(path, &bytes)
}
