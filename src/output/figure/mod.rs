//! Small plotting helpers with plotters: line plots of (x, y) series, with
//! error bars, shaded bands and dashed lines, written as SVG with a PNG copy
//! beside it for a quick look; heat maps with a colour bar (PNG); the
//! colour maps and the PNG encoder the snapshot renderer shares. Text in
//! PNGs is drawn with the bundled DejaVu Sans (`assets/`, licence beside
//! it), registered as "sans-serif" before anything is drawn.
//!
//! ```no_run
//! use casimir::output::figure::{Legend, Plot, Series};
//! let s = Series::new("F·D/T0", vec![(10.0, 0.5), (20.0, 0.2)]).with_errors(vec![0.1, 0.1]);
//! Plot::new("force", "R (d)", "F D / T0")
//!     .legend(Legend::UpperLeft)
//!     .draw(std::path::Path::new("force.svg"), &[s.markers()])
//!     .unwrap();
//! ```

use std::path::Path;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;

/// Where a figure's legend goes.
pub use plotters::chart::SeriesLabelPosition as Legend;

use crate::error::{Error, Result};

mod colour;
mod heat_map;
pub use colour::{RED_BLUE, VIRIDIS, colour_at, write_png};
pub use heat_map::{HeatMap, colour_bar, heat_map};

/// The bundled font (DejaVu Sans 2.37; licence in assets/DejaVuSans-LICENSE.txt).
const FONT: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");

/// Registers the bundled font as plotters' "sans-serif" (once): plotters
/// lays out text with it for every backend, SVG included.
pub fn ensure_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
            .unwrap_or_else(|_| panic!("the bundled font is a valid TrueType font"));
    });
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Style {
    /// A line with a small marker at each point.
    #[default]
    LineAndMarkers,
    /// Markers only, larger, no joining line (measured points).
    Markers,
    /// A line without markers (a theory curve).
    Line,
    /// A dashed line without markers.
    Dashed,
}

/// One labelled curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text (none drawn when empty).
    pub label: String,
    /// The points, drawn joined in the given order.
    pub points: Vec<(f64, f64)>,
    /// Vertical error bar (± this) of each point, if any.
    pub y_err: Option<Vec<f64>>,
    /// A shaded band (lower, upper) at each point's x, if any.
    pub band: Option<Vec<(f64, f64)>>,
    /// How it is drawn.
    pub style: Style,
    /// Palette index of the colour (default: the series' position).
    pub colour: Option<usize>,
}

impl Series {
    /// A series from a label and points, a line with markers.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: label.into(),
            points,
            y_err: None,
            band: None,
            style: Style::default(),
            colour: None,
        }
    }

    /// The same series with vertical error bars.
    pub fn with_errors(mut self, y_err: Vec<f64>) -> Self {
        self.y_err = Some(y_err);
        self
    }

    /// The same series with a shaded band (lower, upper) at each point.
    pub fn with_band(mut self, band: Vec<(f64, f64)>) -> Self {
        self.band = Some(band);
        self
    }

    /// The same series drawn in `style`.
    pub fn style(mut self, style: Style) -> Self {
        self.style = style;
        self
    }

    /// The same series as markers only.
    pub fn markers(self) -> Self {
        self.style(Style::Markers)
    }

    /// The same series as a line without markers.
    pub fn plain(self) -> Self {
        self.style(Style::Line)
    }

    /// The same series as a dashed line without markers.
    pub fn dashed(self) -> Self {
        self.style(Style::Dashed)
    }

    /// The same series in palette colour `i`.
    pub fn colour(mut self, i: usize) -> Self {
        self.colour = Some(i);
        self
    }
}

/// Width and height of the figures in pixels.
const SIZE: (u32, u32) = (800, 560);

/// Colours cycled over the series (the "tab10" set: ten that stay apart).
pub const PALETTE: [RGBColor; 10] = [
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

/// A figure's title, axis labels, axis kinds and legend place; [`Plot::draw`]
/// draws series into it.
#[derive(Debug, Clone)]
pub struct Plot<'a> {
    title: &'a str,
    x_label: &'a str,
    y_label: &'a str,
    log_x: bool,
    log_y: bool,
    legend: SeriesLabelPosition,
}

impl<'a> Plot<'a> {
    /// Linear axes, the legend in the upper right corner.
    pub fn new(title: &'a str, x_label: &'a str, y_label: &'a str) -> Self {
        Plot {
            title,
            x_label,
            y_label,
            log_x: false,
            log_y: false,
            legend: SeriesLabelPosition::UpperRight,
        }
    }

    /// Logarithmic axes where asked (points with non-positive coordinates
    /// on them are left out).
    pub fn log(mut self, x: bool, y: bool) -> Self {
        (self.log_x, self.log_y) = (x, y);
        self
    }

    /// The legend at `at` (upper left for figures whose data crowd the
    /// right).
    pub fn legend(mut self, at: SeriesLabelPosition) -> Self {
        self.legend = at;
        self
    }

    /// Draws `series` into `path`. A path ending in `.png` gets a PNG; any
    /// other gets an SVG and a PNG copy beside it (same name, `.png`). Fails
    /// with an i/o-style runtime error when a file cannot be written, and
    /// with an input error when no series has a point that can be drawn.
    pub fn draw(&self, path: &Path, series: &[Series]) -> Result<()> {
        plot(path, self, series)
    }
}

fn is_png(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
}

fn plot(path: &Path, labels: &Plot, series: &[Series]) -> Result<()> {
    ensure_font();
    let (log_x, log_y) = (labels.log_x, labels.log_y);
    let xs = series.iter().flat_map(|s| s.points.iter().map(|p| p.0));
    // Error bars and bands are inside the frame, not cut by it; on a log
    // axis a bar reaching toward zero may leave the frame a decade below
    // its point.
    let ys = series.iter().flat_map(|s| {
        let bars = s.y_err.iter().flat_map(move |e| {
            s.points.iter().zip(e).flat_map(move |(p, e)| {
                let lo = p.1 - e.abs();
                let lo = if log_y { lo.max(0.1 * p.1) } else { lo };
                [lo, p.1 + e.abs()]
            })
        });
        s.points
            .iter()
            .map(|p| p.1)
            .chain(s.band.iter().flatten().flat_map(|b| [b.0, b.1]))
            .chain(bars)
    });
    let no_data = || {
        Error::input(
            path.display().to_string(),
            "nothing to plot: no drawable point",
        )
    };
    let (x0, x1) = range(xs, log_x).ok_or_else(no_data)?;
    let (y0, y1) = range(ys, log_y).ok_or_else(no_data)?;
    if !is_png(path) {
        let root = SVGBackend::new(path, SIZE).into_drawing_area();
        draw_axes(&root, path, labels, series, (x0, x1), (y0, y1))?;
        root.present().map_err(|e| plot_error(path, e))?;
    }
    let png = path.with_extension("png");
    let mut buf = vec![255u8; (SIZE.0 * SIZE.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area();
        draw_axes(&root, &png, labels, series, (x0, x1), (y0, y1))?;
        root.present().map_err(|e| plot_error(&png, e))?;
    }
    write_png(&png, SIZE.0, SIZE.1, &buf)
}

fn draw_axes<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    path: &Path,
    labels: &Plot,
    series: &[Series],
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Result<()> {
    match (labels.log_x, labels.log_y) {
        (false, false) => draw(root, path, labels, series, x0..x1, y0..y1),
        (true, false) => draw(root, path, labels, series, (x0..x1).log_scale(), y0..y1),
        (false, true) => draw(root, path, labels, series, x0..x1, (y0..y1).log_scale()),
        (true, true) => draw(
            root,
            path,
            labels,
            series,
            (x0..x1).log_scale(),
            (y0..y1).log_scale(),
        ),
    }
}

/// A tick label: at most four significant digits, trailing zeros dropped,
/// in exponent form outside [10⁻³, 10⁵).
pub fn tick(v: f64) -> String {
    let a = v.abs();
    // Zero reached by summing steps (−5.55e−17) is zero.
    let a = if a < 1e-14 { 0.0 } else { a };
    if a == 0.0 || !a.is_finite() {
        return if a == 0.0 { "0".into() } else { v.to_string() };
    }
    if (1e-3..1e5).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{v:.2e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
        format!("{m}e{e}")
    }
}

/// A tick label on an axis that may be logarithmic: there, only the
/// mantissas 1, 2 and 5 are labelled (the 3…9 of a decade crowd into each
/// other near its end); the grid lines stay.
fn log_tick(v: f64, log: bool) -> String {
    if log && v > 0.0 {
        let mantissa = v / 10f64.powf(v.log10().floor());
        let m = mantissa.round();
        if (mantissa - m).abs() < 1e-6 * m && ![1.0, 2.0, 5.0, 10.0].contains(&m) {
            return String::new();
        }
    }
    tick(v)
}

fn draw<DB: DrawingBackend, X, Y>(
    root: &DrawingArea<DB, Shift>,
    path: &Path,
    labels: &Plot,
    series: &[Series],
    x: X,
    y: Y,
) -> Result<()>
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let mut chart = ChartBuilder::on(root)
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
        .x_label_formatter(&|v| log_tick(*v, labels.log_x))
        .y_label_formatter(&|v| log_tick(*v, labels.log_y))
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .draw()
        .map_err(|e| plot_error(path, e))?;
    let drawable = |p: &(f64, f64)| drawable(labels, p);
    // Bands first, under every line.
    for (i, s) in series.iter().enumerate() {
        draw_band(&mut chart, path, s, colour(s, i), &drawable)?;
    }
    for (i, s) in series.iter().enumerate() {
        draw_series(&mut chart, path, labels, s, colour(s, i))?;
    }
    if series.iter().any(|s| !s.label.is_empty()) {
        chart
            .configure_series_labels()
            .position(labels.legend.clone())
            .label_font(("sans-serif", 14))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| plot_error(path, e))?;
    }
    Ok(())
}

/// Whether a point can be drawn on the plot's axes (finite; positive on a
/// log axis).
fn drawable(labels: &Plot, &(px, py): &(f64, f64)) -> bool {
    px.is_finite() && py.is_finite() && (!labels.log_x || px > 0.0) && (!labels.log_y || py > 0.0)
}

/// A series' colour: its own, or the palette's at its place.
fn colour(s: &Series, i: usize) -> RGBColor {
    PALETTE[s.colour.unwrap_or(i) % PALETTE.len()]
}

/// A series' band (a filled polygon between its lower and upper edges).
fn draw_band<DB: DrawingBackend, CT: CoordTranslate<From = (f64, f64)>>(
    chart: &mut ChartContext<'_, DB, CT>,
    path: &Path,
    s: &Series,
    colour: RGBColor,
    drawable: &dyn Fn(&(f64, f64)) -> bool,
) -> Result<()> {
    let Some(band) = &s.band else { return Ok(()) };
    let pts: Vec<(f64, f64, f64)> = s
        .points
        .iter()
        .zip(band)
        .map(|(p, b)| (p.0, b.0, b.1))
        .filter(|&(x, lo, hi)| drawable(&(x, lo)) && drawable(&(x, hi)))
        .collect();
    if pts.len() < 2 {
        return Ok(());
    }
    let outline: Vec<(f64, f64)> = pts
        .iter()
        .map(|p| (p.0, p.2))
        .chain(pts.iter().rev().map(|p| (p.0, p.1)))
        .collect();
    let polygon = Polygon::new(outline, colour.mix(0.25).filled());
    chart
        .draw_series(std::iter::once(polygon))
        .map_err(|e| plot_error(path, e))?;
    Ok(())
}

/// A series' line (solid or dashed), its legend entry, markers and error
/// bars.
fn draw_series<'a, DB: DrawingBackend + 'a, CT: CoordTranslate<From = (f64, f64)>>(
    chart: &mut ChartContext<'a, DB, CT>,
    path: &Path,
    labels: &Plot,
    s: &Series,
    colour: RGBColor,
) -> Result<()> {
    let points: Vec<(f64, f64)> = s
        .points
        .iter()
        .copied()
        .filter(|p| drawable(labels, p))
        .collect();
    let style = s.style;
    let line = match style {
        Style::Markers => Vec::new(),
        _ => points.clone(),
    };
    let stroke = colour.stroke_width(2);
    let anno = match style {
        Style::Dashed => chart.draw_series(DashedLineSeries::new(line, 8, 5, stroke)),
        _ => chart.draw_series(LineSeries::new(line, stroke)),
    }
    .map_err(|e| plot_error(path, e))?;
    if !s.label.is_empty() {
        anno.label(s.label.clone()).legend(move |(lx, ly)| {
            let e: DynElement<'static, DB, (i32, i32)> = match style {
                Style::Markers => Circle::new((lx + 10, ly), 4, colour.filled()).into_dyn(),
                Style::Dashed => PathElement::new(vec![(lx, ly), (lx + 7, ly)], stroke).into_dyn(),
                _ => PathElement::new(vec![(lx, ly), (lx + 20, ly)], stroke).into_dyn(),
            };
            e
        });
    }
    if matches!(style, Style::LineAndMarkers | Style::Markers) {
        let size = if style == Style::Markers { 5 } else { 3 };
        let markers = points
            .iter()
            .map(|&p| Circle::new(p, size, colour.filled()));
        chart
            .draw_series(markers)
            .map_err(|e| plot_error(path, e))?;
    }
    if let Some(err) = &s.y_err {
        // On a log axis a bar reaching zero or below is cut at a thousandth
        // of the value.
        let bars = s
            .points
            .iter()
            .zip(err)
            .filter(|(p, _)| drawable(labels, p))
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
    Ok(())
}
