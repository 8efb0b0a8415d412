//! Pictures of snapshots (`casimir render`): the box with its grains
//! coloured by speed on viridis, the intruders grey, and a colour bar.
//!
//! Layout of an image (pixels, rows counted from the top): the box's
//! corner (0, Ly) is at the top-left pixel corner (`left`, `top`) of
//! [`Layout`], and `scale` pixels make one d, so pixel (px, py) covers
//! x ∈ [(px − left)/scale, (px + 1 − left)/scale) and
//! y ∈ (Ly − (py + 1 − top)/scale, Ly − (py − top)/scale]. A pixel is
//! painted with a disk when its centre lies inside the disk (a grain also
//! through the box's periodic images, so one crossing an edge shows on
//! both sides); no anti-aliasing, so a disk's colour is exact. A grain of
//! speed |v| gets the viridis colour at |v|/vmax (clamped to 1 above
//! vmax); intruders are [`INTRUDER`] grey, the box's inside
//! [`BACKGROUND`] white, and the colour bar (`bar_left`..`bar_left` +
//! [`BAR_WIDTH`] columns, the box's rows) runs from speed 0 at the bottom
//! to vmax at the top, each row the colour of its centre's speed.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::extxyz::{Frame, Kind};
use super::figure::{self, VIRIDIS, colour_at};
use crate::error::{Error, Result};

/// Colour of the box's inside.
pub const BACKGROUND: [u8; 3] = [255, 255, 255];
/// Colour of the intruders.
pub const INTRUDER: [u8; 3] = [128, 128, 128];
/// Colour of the box's outline (one pixel outside it).
pub const OUTLINE: [u8; 3] = [0, 0, 0];
/// Width of the colour bar (pixels).
pub const BAR_WIDTH: u32 = 24;
/// Margin left of the box (pixels).
pub const LEFT: u32 = 20;
/// Margin above the box, for the title (pixels).
pub const TOP: u32 = 44;
/// Gap between the box and the colour bar (pixels).
pub const BAR_GAP: u32 = 30;
/// Room right of the colour bar for its labels (pixels).
pub const BAR_LABELS: u32 = 120;
/// Margin below the box (pixels).
pub const BOTTOM: u32 = 20;

/// Where things are in an image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    /// Image width and height (pixels).
    pub width: u32,
    /// Image height (pixels).
    pub height: u32,
    /// Left edge of the box (pixel column).
    pub left: u32,
    /// Top edge of the box (pixel row).
    pub top: u32,
    /// Pixels per d.
    pub scale: f64,
    /// Box width and height (pixels).
    pub box_px: [u32; 2],
    /// Left column of the colour bar.
    pub bar_left: u32,
}

/// The layout of a box of `size` (d) whose longer side takes `side` pixels.
pub fn layout(size: [f64; 2], side: u32) -> Layout {
    let scale = side as f64 / size[0].max(size[1]);
    let box_px = [
        (size[0] * scale).round() as u32,
        (size[1] * scale).round() as u32,
    ];
    let bar_left = LEFT + box_px[0] + BAR_GAP;
    Layout {
        width: bar_left + BAR_WIDTH + BAR_LABELS,
        height: TOP + box_px[1] + BOTTOM,
        left: LEFT,
        top: TOP,
        scale,
        box_px,
        bar_left,
    }
}

/// How to draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderOptions {
    /// Pixels of the box's longer side.
    pub side: u32,
    /// Speed (√(e0/m)) at the top of the colour scale.
    pub vmax: f64,
}

/// The speed scale's default top for a set of frames: the 99th percentile
/// of the grains' speeds (a few fast grains do not darken the rest).
pub fn default_vmax<'a>(frames: impl Iterator<Item = &'a Frame>) -> f64 {
    let mut v: Vec<f64> = frames
        .flat_map(|f| f.particles.iter())
        .filter(|p| p.kind == Kind::Grain)
        .map(|p| p.vel[0].hypot(p.vel[1]))
        .filter(|s| s.is_finite())
        .collect();
    if v.is_empty() {
        return 1.0;
    }
    v.sort_by(f64::total_cmp);
    let q = v[((v.len() - 1) as f64 * 0.99).round() as usize];
    if q > 0.0 { q } else { 1.0 }
}

/// An RGB image (3 bytes a pixel, rows from the top).
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width (pixels).
    pub width: u32,
    /// Height (pixels).
    pub height: u32,
    /// The pixels.
    pub rgb: Vec<u8>,
}

impl Image {
    /// The colour of pixel (column `x`, row `y`).
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = 3 * (y as usize * self.width as usize + x as usize);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    fn put(&mut self, x: u32, y: u32, c: [u8; 3]) {
        let i = 3 * (y as usize * self.width as usize + x as usize);
        self.rgb[i..i + 3].copy_from_slice(&c);
    }
}

/// Paints the pixels of the box whose centres lie within `r` of (cx, cy)
/// (d), or of its periodic images if `periodic`.
fn disk(
    img: &mut Image,
    l: &Layout,
    size: [f64; 2],
    (cx, cy, r): (f64, f64, f64),
    periodic: bool,
    c: [u8; 3],
) {
    let shifts: &[f64] = if periodic { &[-1.0, 0.0, 1.0] } else { &[0.0] };
    let [lx, ly] = size;
    for &sx in shifts {
        for &sy in shifts {
            let (x0, y0) = (cx + sx * lx, cy + sy * ly);
            if x0 + r < 0.0 || x0 - r > lx || y0 + r < 0.0 || y0 - r > ly {
                continue;
            }
            // Columns and rows whose centres may be inside.
            let col = |x: f64| (l.left as f64 + x * l.scale - 0.5).floor();
            let row = |y: f64| (l.top as f64 + (ly - y) * l.scale - 0.5).floor();
            let (c0, c1) = (
                col(x0 - r).max(l.left as f64),
                (col(x0 + r) + 1.0).min((l.left + l.box_px[0] - 1) as f64),
            );
            let (r0, r1) = (
                row(y0 + r).max(l.top as f64),
                (row(y0 - r) + 1.0).min((l.top + l.box_px[1] - 1) as f64),
            );
            let (mut py, mut px);
            py = r0;
            while py <= r1 {
                px = c0;
                while px <= c1 {
                    let x = (px + 0.5 - l.left as f64) / l.scale;
                    let y = ly - (py + 0.5 - l.top as f64) / l.scale;
                    if (x - x0).powi(2) + (y - y0).powi(2) <= r * r {
                        img.put(px as u32, py as u32, c);
                    }
                    px += 1.0;
                }
                py += 1.0;
            }
        }
    }
}

/// Draws `frame` (its number `index` in the title).
pub fn render(frame: &Frame, index: usize, opts: &RenderOptions) -> Result<Image> {
    figure::ensure_font();
    let l = layout(frame.size, opts.side);
    let mut img = Image {
        width: l.width,
        height: l.height,
        rgb: vec![255; (l.width * l.height * 3) as usize],
    };
    for py in l.top..l.top + l.box_px[1] {
        for px in l.left..l.left + l.box_px[0] {
            img.put(px, py, BACKGROUND);
        }
    }
    // Outline, one pixel outside the box.
    let (x0, x1) = (l.left - 1, l.left + l.box_px[0]);
    let (y0, y1) = (l.top - 1, l.top + l.box_px[1]);
    for px in x0..=x1 {
        img.put(px, y0, OUTLINE);
        img.put(px, y1, OUTLINE);
    }
    for py in y0..=y1 {
        img.put(x0, py, OUTLINE);
        img.put(x1, py, OUTLINE);
    }
    for p in frame.particles.iter().filter(|p| p.kind == Kind::Intruder) {
        disk(
            &mut img,
            &l,
            frame.size,
            (p.pos[0], p.pos[1], p.radius),
            true,
            INTRUDER,
        );
    }
    let vmax = if opts.vmax > 0.0 && opts.vmax.is_finite() {
        opts.vmax
    } else {
        1.0
    };
    for p in frame.particles.iter().filter(|p| p.kind == Kind::Grain) {
        let speed = p.vel[0].hypot(p.vel[1]);
        let c = colour_at(&VIRIDIS, speed / vmax);
        disk(
            &mut img,
            &l,
            frame.size,
            (p.pos[0], p.pos[1], p.radius),
            true,
            c,
        );
    }
    for py in l.top..l.top + l.box_px[1] {
        let t = 1.0 - (py - l.top) as f64 / l.box_px[1] as f64 - 0.5 / l.box_px[1] as f64;
        let c = colour_at(&VIRIDIS, t);
        for px in l.bar_left..l.bar_left + BAR_WIDTH {
            img.put(px, py, c);
        }
    }
    text(&mut img, &l, frame, index, vmax)?;
    Ok(img)
}

/// The title, the colour bar's ticks and label.
fn text(img: &mut Image, l: &Layout, frame: &Frame, index: usize, vmax: f64) -> Result<()> {
    let err = |e: &dyn std::fmt::Display| Error::Runtime(format!("cannot draw text: {e}"));
    let grains = frame
        .particles
        .iter()
        .filter(|p| p.kind == Kind::Grain)
        .count();
    let title = format!(
        "frame {index}: t = {:.2} t0, {grains} grains, {} intruders, {} × {} d",
        frame.time,
        frame.particles.len() - grains,
        frame.size[0],
        frame.size[1]
    );
    let root = BitMapBackend::with_buffer(&mut img.rgb, (l.width, l.height)).into_drawing_area();
    let style = TextStyle::from(("sans-serif", 16).into_font()).color(&BLACK);
    root.draw(&Text::new(title, (l.left as i32, 12), style.clone()))
        .map_err(|e| err(&e))?;
    let ticks = 5;
    let tick_style = TextStyle::from(("sans-serif", 13).into_font())
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for k in 0..=ticks {
        let f = k as f64 / ticks as f64;
        let y = l.top as f64 + (1.0 - f) * l.box_px[1] as f64;
        let x = (l.bar_left + BAR_WIDTH) as i32;
        root.draw(&PathElement::new(
            vec![(x, y as i32), (x + 4, y as i32)],
            BLACK.stroke_width(1),
        ))
        .map_err(|e| err(&e))?;
        root.draw(&Text::new(
            format!("{:.2}", f * vmax),
            (x + 7, y as i32),
            tick_style.clone(),
        ))
        .map_err(|e| err(&e))?;
    }
    let label_style = TextStyle::from(("sans-serif", 14).into_font())
        .color(&BLACK)
        .transform(FontTransform::Rotate270)
        .pos(Pos::new(HPos::Center, VPos::Center));
    root.draw(&Text::new(
        "speed |v| (√(e0/m))",
        (
            (l.bar_left + BAR_WIDTH + 78) as i32,
            (l.top + l.box_px[1] / 2) as i32,
        ),
        label_style,
    ))
    .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
