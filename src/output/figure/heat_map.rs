//! Heat maps over the box with a colour bar (PNG).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{colour_at, ensure_font, plot_error, tick, write_png};
use crate::error::Result;

/// A heat map over a box: `values` row by row from y = 0 (x fastest) on
/// `grid` = [nx, ny] equal cells of the box `size` (d); NaN cells grey.
#[derive(Debug, Clone)]
pub struct HeatMap<'a> {
    /// Title.
    pub title: &'a str,
    /// Colour-bar label (with units).
    pub label: &'a str,
    /// The cell values.
    pub values: &'a [f64],
    /// [nx, ny].
    pub grid: [usize; 2],
    /// Box [Lx, Ly] (d).
    pub size: [f64; 2],
    /// Colour range (values outside are clamped).
    pub range: (f64, f64),
    /// Colour stops (e.g. [`VIRIDIS`], [`RED_BLUE`]).
    pub stops: &'a [[u8; 3]],
    /// Circles (x, y, radius) drawn as outlines (the intruders, d).
    pub circles: &'a [(f64, f64, f64)],
}

/// Draws a heat map with axes in d and a colour bar as PNG.
pub fn heat_map(path: &Path, map: &HeatMap) -> Result<()> {
    ensure_font();
    let [nx, ny] = map.grid;
    let [lx, ly] = map.size;
    let side = 600.0;
    let (pw, ph) = if lx >= ly {
        (side, side * ly / lx)
    } else {
        (side * lx / ly, side)
    };
    let (pw, ph) = (pw.round() as u32, ph.round() as u32);
    let (left, right, top, bottom, bar) = (70u32, 16u32, 44u32, 50u32, 150u32);
    let pad = 14u32;
    let (w, h) = (pad + left + pw + right + bar, top + ph + bottom);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
        let (main, _) = root.split_horizontally(pad + left + pw + right);
        let mut chart = ChartBuilder::on(&main)
            .caption(map.title, ("sans-serif", 20))
            .margin_top(8)
            .margin_left(pad)
            .margin_right(right)
            .x_label_area_size(bottom - 8)
            .y_label_area_size(left)
            .build_cartesian_2d(0.0..lx, 0.0..ly)
            .map_err(|e| plot_error(path, e))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (d)")
            .y_desc("y (d)")
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .draw()
            .map_err(|e| plot_error(path, e))?;
        let (wx, wy) = (lx / nx as f64, ly / ny as f64);
        let (lo, hi) = map.range;
        let span = if hi > lo { hi - lo } else { 1.0 };
        let cells = (0..ny).flat_map(|iy| (0..nx).map(move |ix| (ix, iy)));
        chart
            .draw_series(cells.map(|(ix, iy)| {
                let v = map.values[iy * nx + ix];
                let c = if v.is_finite() {
                    let [r, g, b] = colour_at(map.stops, (v - lo) / span);
                    RGBColor(r, g, b)
                } else {
                    RGBColor(190, 190, 190)
                };
                Rectangle::new(
                    [
                        (ix as f64 * wx, iy as f64 * wy),
                        ((ix + 1) as f64 * wx, (iy + 1) as f64 * wy),
                    ],
                    c.filled(),
                )
            }))
            .map_err(|e| plot_error(path, e))?;
        for &(cx, cy, r) in map.circles {
            let ring: Vec<(f64, f64)> = (0..=120)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / 120.0;
                    (cx + r * a.cos(), cy + r * a.sin())
                })
                .collect();
            chart
                .draw_series(std::iter::once(PathElement::new(
                    ring,
                    BLACK.stroke_width(2),
                )))
                .map_err(|e| plot_error(path, e))?;
        }
        let plot_top = chart.plotting_area().get_pixel_range().1.start;
        let plot_bottom = chart.plotting_area().get_pixel_range().1.end;
        colour_bar(
            &root,
            path,
            map.label,
            map.range,
            map.stops,
            ((pad + left + pw + right + 20) as i32, plot_top, plot_bottom),
        )?;
        root.present().map_err(|e| plot_error(path, e))?;
    }
    write_png(path, w, h, &buf)
}

/// A vertical colour bar of 24 pixels at column `x` from row `top` to
/// `bottom` (exclusive) of `area`, over `range` (bottom to top), with six
/// ticks and a label turned along it.
pub fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    path: &Path,
    label: &str,
    range: (f64, f64),
    stops: &[[u8; 3]],
    (x, top, bottom): (i32, i32, i32),
) -> Result<()> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let (lo, hi) = if range.1 > range.0 {
        range
    } else {
        (range.0 - 0.5, range.0 + 0.5)
    };
    let rows = (bottom - top).max(1);
    for r in 0..rows {
        let t = 1.0 - (r as f64 + 0.5) / rows as f64;
        let [red, g, b] = colour_at(stops, t);
        area.draw(&Rectangle::new(
            [(x, top + r), (x + 24, top + r + 1)],
            RGBColor(red, g, b).filled(),
        ))
        .map_err(|e| plot_error(path, e))?;
    }
    area.draw(&Rectangle::new(
        [(x, top), (x + 24, bottom)],
        BLACK.stroke_width(1),
    ))
    .map_err(|e| plot_error(path, e))?;
    let style = TextStyle::from(("sans-serif", 13).into_font())
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for k in 0..=5 {
        let f = k as f64 / 5.0;
        let y = bottom - (f * rows as f64).round() as i32;
        area.draw(&PathElement::new(
            vec![(x + 24, y), (x + 29, y)],
            BLACK.stroke_width(1),
        ))
        .map_err(|e| plot_error(path, e))?;
        area.draw(&Text::new(
            tick(lo + f * (hi - lo)),
            (x + 32, y),
            style.clone(),
        ))
        .map_err(|e| plot_error(path, e))?;
    }
    let turned = TextStyle::from(("sans-serif", 15).into_font())
        .color(&BLACK)
        .transform(FontTransform::Rotate270)
        .pos(Pos::new(HPos::Center, VPos::Center));
    area.draw(&Text::new(
        label.to_string(),
        (x + 100, (top + bottom) / 2),
        turned,
    ))
    .map_err(|e| plot_error(path, e))?;
    Ok(())
}
