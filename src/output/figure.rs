//! Small plotting helper: line plots of (x, y) series to SVG files with
//! plotters' SVG backend (no font files needed). Reusable for any curve:
//! theory predictions, measured forces, histograms drawn as step lines.
//!
//! ```no_run
//! use casimir::output::figure::{line_plot, Series};
//! let s = Series::new("F·D/T0", vec![(10.0, 0.5), (20.0, 0.2)]);
//! line_plot(std::path::Path::new("force.svg"), "force", "R / d", "F D / T0", &[s], false, false)
//!     .unwrap();
//! ```

use std::path::Path;

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;

use crate::error::{Error, Result};

/// One labelled curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// The points, drawn joined in the given order.
    pub points: Vec<(f64, f64)>,
    /// Vertical error bar (± this) of each point, if any.
    pub y_err: Option<Vec<f64>>,
    /// Draw markers only, not the joining line.
    pub markers_only: bool,
}

impl Series {
    /// A series from a label and points.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: label.into(),
            points,
            y_err: None,
            markers_only: false,
        }
    }

    /// The same series with vertical error bars.
    pub fn with_errors(mut self, y_err: Vec<f64>) -> Self {
        self.y_err = Some(y_err);
        self
    }

    /// The same series drawn as markers only.
    pub fn markers(mut self) -> Self {
        self.markers_only = true;
        self
    }
}

/// Width and height of the figures in pixels.
const SIZE: (u32, u32) = (800, 560);

/// Colours cycled over the series (the "tab10" set: ten that stay apart).
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
];

fn plot_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Runtime(format!("{}: cannot draw the figure: {e}", path.display()))
}

/// The data range of `values`, widened when empty or degenerate; on a log
/// axis only positive values count.
fn range(values: impl Iterator<Item = f64>, log: bool) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && (!log || *v > 0.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return None;
    }
    if log {
        let (lo, hi) = if lo == hi {
            (lo / 2.0, hi * 2.0)
        } else {
            (lo, hi)
        };
        Some((lo / 1.2, hi * 1.2))
    } else {
        let pad = if hi > lo {
            0.05 * (hi - lo)
        } else {
            lo.abs().max(1.0) * 0.1
        };
        Some((lo - pad, hi + pad))
    }
}

/// Draws `series` into `path` (an SVG file) with a title, axis labels and
/// a legend; `log_x`/`log_y` pick logarithmic axes, on which points with
/// non-positive coordinates are left out. Fails with an i/o-style runtime
/// error when the file cannot be written, and with an input error when no
/// series has a point that can be drawn.
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    log_x: bool,
    log_y: bool,
) -> Result<()> {
    let labels = Labels {
        title,
        x_label,
        y_label,
        log_x,
        log_y,
        legend: SeriesLabelPosition::UpperRight,
    };
    plot(path, &labels, series)
}

/// [`line_plot`] with the legend in the upper left corner, for figures whose
/// data crowd the right.
pub fn line_plot_legend_left(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    log_x: bool,
    log_y: bool,
) -> Result<()> {
    let labels = Labels {
        title,
        x_label,
        y_label,
        log_x,
        log_y,
        legend: SeriesLabelPosition::UpperLeft,
    };
    plot(path, &labels, series)
}

fn plot(path: &Path, labels: &Labels, series: &[Series]) -> Result<()> {
    let (log_x, log_y) = (labels.log_x, labels.log_y);
    let xs = series.iter().flat_map(|s| s.points.iter().map(|p| p.0));
    let ys = series.iter().flat_map(|s| s.points.iter().map(|p| p.1));
    let no_data = || {
        Error::input(
            path.display().to_string(),
            "nothing to plot: no drawable point",
        )
    };
    let (x0, x1) = range(xs, log_x).ok_or_else(no_data)?;
    let (y0, y1) = range(ys, log_y).ok_or_else(no_data)?;
    match (log_x, log_y) {
        (false, false) => draw(path, labels, series, x0..x1, y0..y1),
        (true, false) => draw(path, labels, series, (x0..x1).log_scale(), y0..y1),
        (false, true) => draw(path, labels, series, x0..x1, (y0..y1).log_scale()),
        (true, true) => draw(
            path,
            labels,
            series,
            (x0..x1).log_scale(),
            (y0..y1).log_scale(),
        ),
    }
}

/// Text and axis kinds of one figure.
struct Labels<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    log_x: bool,
    log_y: bool,
    legend: SeriesLabelPosition,
}

fn draw<X, Y>(path: &Path, labels: &Labels, series: &[Series], x: X, y: Y) -> Result<()>
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let root = SVGBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(labels.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(x, y)
        .map_err(|e| plot_error(path, e))?;
    chart
        .configure_mesh()
        .x_desc(labels.x_label)
        .y_desc(labels.y_label)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()
        .map_err(|e| plot_error(path, e))?;
    for (i, s) in series.iter().enumerate() {
        let colour = PALETTE[i % PALETTE.len()];
        let drawable = |&(px, py): &(f64, f64)| {
            px.is_finite()
                && py.is_finite()
                && (!labels.log_x || px > 0.0)
                && (!labels.log_y || py > 0.0)
        };
        let points: Vec<(f64, f64)> = s.points.iter().copied().filter(drawable).collect();
        let markers_only = s.markers_only;
        let line = if markers_only {
            Vec::new()
        } else {
            points.clone()
        };
        chart
            .draw_series(LineSeries::new(line, colour.stroke_width(2)))
            .map_err(|e| plot_error(path, e))?
            .label(s.label.clone())
            .legend(
                move |(lx, ly)| -> DynElement<'static, SVGBackend, (i32, i32)> {
                    if markers_only {
                        Circle::new((lx + 10, ly), 4, colour.filled()).into_dyn()
                    } else {
                        PathElement::new(vec![(lx, ly), (lx + 20, ly)], colour).into_dyn()
                    }
                },
            );
        let size = if s.markers_only { 5 } else { 3 };
        chart
            .draw_series(
                points
                    .iter()
                    .map(|&p| Circle::new(p, size, colour.filled())),
            )
            .map_err(|e| plot_error(path, e))?;
        if let Some(err) = &s.y_err {
            // On a log axis a bar reaching zero or below is cut at a
            // thousandth of the value.
            let bars =
                s.points
                    .iter()
                    .zip(err)
                    .filter(|(p, _)| drawable(p))
                    .map(|(&(x, y), &e)| {
                        let lo = if labels.log_y {
                            (y - e).max(y * 1e-3)
                        } else {
                            y - e
                        };
                        ErrorBar::new_vertical(x, lo, y, y + e, colour.stroke_width(1), 8)
                    });
            chart.draw_series(bars).map_err(|e| plot_error(path, e))?;
        }
    }
    chart
        .configure_series_labels()
        .position(labels.legend.clone())
        .label_font(("sans-serif", 14))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| plot_error(path, e))?;
    root.present().map_err(|e| plot_error(path, e))?;
    Ok(())
}
