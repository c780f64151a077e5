//! Line and point charts rendered to PNG and SVG with `plotters`' pure-Rust
//! backends. Text uses the embedded DejaVu Sans font (see
//! `assets/DejaVuSans-LICENSE.txt`), so no system font or graphics library
//! is needed.

use crate::ReportError;
use crate::write::{atomic_write, commit, ensure_parent, temp_path};
use plotters::coord::Shift;
use plotters::coord::combinators::BindKeyPoints;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::element::{DashedPathElement, Drawable, PointCollection};
use plotters::prelude::*;
use plotters_backend::BackendCoord;
use plotters_backend::DrawingErrorKind;
use std::path::{Path, PathBuf};
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        // The embedded font is valid; a failure would only leave text out.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// A line (solid unless the series sets a [`Dash`]).
    Line,
    /// Markers only.
    Points,
    /// A line with markers.
    LinePoints,
    /// Dashed line (reference values).
    Dashed,
    /// A closed polygon, filled with a light tint of the colour and
    /// outlined (areas such as no-fly discs).
    Filled,
    /// A closed polygon filled with the colour itself (arrowheads).
    Solid,
    /// Separate segments: points `2i` and `2i + 1` are joined, thin
    /// (hatching, arrows).
    Segments,
    /// Text only: label `i` of the series ([`Series::texts`]) is written
    /// at point `i` (annotations such as time marks).
    Text,
}

/// Line pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    /// Solid.
    Solid,
    /// Long dashes.
    Dashed,
    /// Short dashes.
    Short,
    /// Dots.
    Dotted,
}

/// Marker shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// Filled disc.
    Circle,
    /// Filled triangle pointing up.
    Triangle,
    /// Filled square.
    Square,
    /// Filled diamond.
    Diamond,
    /// An ×.
    Cross,
    /// Open ring (drawn over a filled marker it stays visible).
    Ring,
}

/// The line patterns and markers that tell series apart without colour,
/// in the order [`Series::styled`] assigns them.
const DASHES: [Dash; 4] = [Dash::Solid, Dash::Dashed, Dash::Dotted, Dash::Short];
const MARKERS: [Marker; 5] = [
    Marker::Circle,
    Marker::Triangle,
    Marker::Square,
    Marker::Diamond,
    Marker::Cross,
];

/// One named series of `(x, y)` points.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Points in drawing order.
    pub points: Vec<(f64, f64)>,
    /// How to draw them.
    pub style: Style,
    /// Colour index into the palette (default: the series' position).
    pub color: Option<usize>,
    /// Line pattern (default: solid, dashed for [`Style::Dashed`]).
    pub dash: Option<Dash>,
    /// Marker shape (default: a disc).
    pub marker: Option<Marker>,
    /// Marker radius in pixels of the SVG (default 4).
    pub marker_size: Option<u32>,
    /// Line width in pixels of the SVG (default 2).
    pub width: Option<u32>,
    /// Texts of [`Style::Text`], one per point.
    pub texts: Vec<String>,
}

impl Series {
    /// New series.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>, style: Style) -> Self {
        Self {
            name: name.into(),
            points,
            style,
            color: None,
            dash: None,
            marker: None,
            marker_size: None,
            width: None,
            texts: Vec::new(),
        }
    }

    /// Texts written at `points` ([`Style::Text`]).
    pub fn text(points: Vec<(f64, f64)>, texts: Vec<String>) -> Self {
        Self {
            texts,
            ..Self::new("", points, Style::Text)
        }
    }

    /// The same series with colour `c`.
    pub fn color(mut self, c: usize) -> Self {
        self.color = Some(c);
        self
    }

    /// The same series with line pattern `d`.
    pub fn dash(mut self, d: Dash) -> Self {
        self.dash = Some(d);
        self
    }

    /// The same series with marker `m`.
    pub fn marker(mut self, m: Marker) -> Self {
        self.marker = Some(m);
        self
    }

    /// The same series with marker radius `r` (SVG pixels).
    pub fn marker_size(mut self, r: u32) -> Self {
        self.marker_size = Some(r);
        self
    }

    /// The same series with line width `w` (SVG pixels).
    pub fn width(mut self, w: u32) -> Self {
        self.width = Some(w);
        self
    }

    /// The same series with colour, line pattern and marker number `i` of
    /// the colour-blind-safe set: series `0, 1, 2, …` differ in colour
    /// and also in line pattern and marker shape, so they stay apart in
    /// grey print and where curves overlap.
    pub fn styled(self, i: usize) -> Self {
        self.color(i)
            .dash(DASHES[i % DASHES.len()])
            .marker(MARKERS[i % MARKERS.len()])
    }
}

/// Where the legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Legend {
    /// In a strip to the right of the plot, off the data (default).
    Right,
    /// Upper right corner, inside the plot.
    UpperRight,
    /// Upper left corner, inside the plot.
    UpperLeft,
    /// Lower right corner, inside the plot.
    LowerRight,
    /// Lower left corner, inside the plot.
    LowerLeft,
    /// No legend.
    None,
}

/// A chart: axes, series, legend.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    /// Caption above the plot.
    pub title: String,
    /// x-axis description, with its unit.
    pub x_label: String,
    /// y-axis description, with its unit.
    pub y_label: String,
    /// The series.
    pub series: Vec<Series>,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// Same scale on both axes (trajectories).
    pub equal_aspect: bool,
    /// Fixed x range (default: the data's, padded).
    pub x_range: Option<(f64, f64)>,
    /// Labelled x positions of a logarithmic x axis (default: chosen by
    /// the axis).
    pub x_ticks: Option<Vec<f64>>,
    /// Fixed y range (default: the data's, padded).
    pub y_range: Option<(f64, f64)>,
    /// Legend position.
    pub legend: Legend,
    /// Image size in pixels of the SVG (the PNG has [`PNG_SCALE`] times
    /// as many in each direction).
    pub size: (u32, u32),
}

/// The PNG's resolution relative to the SVG's pixel size; every font,
/// line and marker is scaled with it, so both images look the same.
pub const PNG_SCALE: f64 = 2.0;

impl Chart {
    /// A chart with default settings (linear axes, legend to the right,
    /// 1000×600 px).
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            log_x: false,
            log_y: false,
            equal_aspect: false,
            x_range: None,
            x_ticks: None,
            y_range: None,
            legend: Legend::Right,
            size: (1000, 600),
        }
    }

    /// Adds a series.
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    /// Writes `<base>.png` and `<base>.svg` and returns their paths.
    pub fn render(&self, base: &Path) -> Result<[PathBuf; 2], ReportError> {
        Figure {
            panels: vec![self.clone()],
            cols: 1,
            size: self.size,
        }
        .render(base)
    }

    /// Width (SVG pixels) of the legend strip of [`Legend::Right`].
    fn legend_width(&self) -> u32 {
        if self.legend != Legend::Right {
            return 0;
        }
        let longest = self
            .series
            .iter()
            .filter(|s| !s.name.is_empty())
            .map(|s| s.name.chars().count())
            .max();
        match longest {
            None => 0,
            Some(n) => ((n as f64 * 7.4 + 56.0) as u32).min(self.size.0 * 9 / 20),
        }
    }

    fn draw_any<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        scale: f64,
        size: (u32, u32),
    ) -> Result<(), String> {
        let ((x0, x1), (y0, y1)) = self.ranges(size);
        // Logarithmic axes get their labels chosen here (1-2-5 per decade,
        // or the explicit x ticks), so no two read the same.
        let xt = self.x_ticks.clone().unwrap_or_else(|| log_ticks(x0, x1));
        let yt = log_ticks(y0, y1);
        match (self.log_x, self.log_y) {
            (false, false) => self.draw(root, x0..x1, y0..y1, scale),
            (true, false) => self.draw(
                root,
                (x0..x1).log_scale().with_key_points(xt),
                y0..y1,
                scale,
            ),
            (false, true) => self.draw(
                root,
                x0..x1,
                (y0..y1).log_scale().with_key_points(yt),
                scale,
            ),
            (true, true) => self.draw(
                root,
                (x0..x1).log_scale().with_key_points(xt),
                (y0..y1).log_scale().with_key_points(yt),
                scale,
            ),
        }
    }

    fn draw<DB, X, Y>(
        &self,
        root: &DrawingArea<DB, Shift>,
        xs: X,
        ys: Y,
        scale: f64,
    ) -> Result<(), String>
    where
        DB: DrawingBackend,
        X: AsRangedCoord<Value = f64>,
        Y: AsRangedCoord<Value = f64>,
        X::CoordDescType: ValueFormatter<f64>,
        Y::CoordDescType: ValueFormatter<f64>,
    {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let px = |v: f64| (v * scale).round() as i32;
        let pxu = |v: f64| (v * scale).round().max(1.0) as u32;
        root.fill(&WHITE).map_err(err)?;
        let strip = self.legend_width();
        let (plot_area, legend_area) = if strip > 0 {
            let w = root.dim_in_pixel().0 as i32;
            let (a, b) = root.split_horizontally(w - px(strip as f64));
            (a, Some(b))
        } else {
            (root.clone(), None)
        };
        let (xr, yr) = self.ranges(self.size);
        let (xfmt, yfmt) = (
            TickFormat::new(xr, self.log_x),
            TickFormat::new(yr, self.log_y),
        );
        let mut chart = ChartBuilder::on(&plot_area)
            .caption(&self.title, ("sans-serif", px(22.0)))
            .margin(px(14.0))
            .x_label_area_size(px(52.0))
            .y_label_area_size(px(78.0))
            .build_cartesian_2d(xs, ys)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .axis_desc_style(("sans-serif", px(17.0)))
            .label_style(("sans-serif", px(14.0)))
            .x_label_formatter(&|v| xfmt.format(*v))
            .y_label_formatter(&|v| yfmt.format(*v))
            .light_line_style(RGBColor(238, 238, 238).stroke_width(pxu(1.0)))
            .bold_line_style(RGBColor(212, 212, 212).stroke_width(pxu(1.0)))
            .axis_style(BLACK.stroke_width(pxu(1.0)))
            .draw()
            .map_err(err)?;
        let mut entries: Vec<&Series> = Vec::new();
        for (i, s) in self.series.iter().enumerate() {
            let color = palette(s.color.unwrap_or(i));
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .filter(|p| (!self.log_x || p.0 > 0.0) && (!self.log_y || p.1 > 0.0))
                .collect();
            let line = color.stroke_width(pxu(s.width.unwrap_or(2) as f64));
            let r = px(s.marker_size.unwrap_or(4) as f64);
            let marker = s.marker.unwrap_or(Marker::Circle);
            let dash = s.dash.unwrap_or(if s.style == Style::Dashed {
                Dash::Dashed
            } else {
                Dash::Solid
            });
            let draw_line =
                |chart: &mut ChartContext<'_, DB, _>, pts: Vec<(f64, f64)>| match dash_lengths(
                    dash, scale,
                ) {
                    None => chart
                        .draw_series(std::iter::once(PathElement::new(pts, line)))
                        .map(|_| ()),
                    Some((on, off)) => chart
                        .draw_series(std::iter::once(DashedPathElement::new(pts, on, off, line)))
                        .map(|_| ()),
                };
            match s.style {
                Style::Line | Style::Dashed => draw_line(&mut chart, pts).map_err(err)?,
                Style::Points => {
                    chart
                        .draw_series(pts.iter().map(|p| marker_at(marker, *p, r, color, scale)))
                        .map_err(err)?;
                }
                Style::LinePoints => {
                    draw_line(&mut chart, pts.clone()).map_err(err)?;
                    chart
                        .draw_series(pts.iter().map(|p| marker_at(marker, *p, r, color, scale)))
                        .map_err(err)?;
                }
                Style::Filled | Style::Solid => {
                    let mut ring = pts.clone();
                    if let Some(&p0) = pts.first() {
                        ring.push(p0);
                    }
                    let fill = if s.style == Style::Solid {
                        color.filled()
                    } else {
                        color.mix(0.3).filled()
                    };
                    chart
                        .draw_series(std::iter::once(Polygon::new(pts, fill)))
                        .map_err(err)?;
                    draw_line(&mut chart, ring).map_err(err)?;
                }
                Style::Segments => {
                    chart
                        .draw_series(pts.chunks_exact(2).map(|c| {
                            PathElement::new(vec![c[0], c[1]], color.stroke_width(pxu(1.0)))
                        }))
                        .map_err(err)?;
                }
                Style::Text => {
                    chart
                        .draw_series(pts.iter().zip(&s.texts).map(|(p, t)| Mark {
                            at: *p,
                            kind: MarkKind::Text(t.clone(), px(13.0), color),
                            scale,
                        }))
                        .map_err(err)?;
                }
            }
            if !s.name.is_empty() {
                entries.push(s);
            }
        }
        let colors: Vec<RGBColor> = self
            .series
            .iter()
            .enumerate()
            .filter(|(_, s)| !s.name.is_empty())
            .map(|(i, s)| palette(s.color.unwrap_or(i)))
            .collect();
        if let Some(area) = legend_area {
            draw_legend(&area, &entries, &colors, scale).map_err(err)?;
        } else if !entries.is_empty() && self.legend != Legend::None {
            // An inside legend: plotters draws it, from the series' samples.
            let pos = match self.legend {
                Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
                Legend::LowerRight => SeriesLabelPosition::LowerRight,
                Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
                _ => SeriesLabelPosition::UpperRight,
            };
            for (s, c) in entries.iter().zip(&colors) {
                let (s, c) = ((*s).clone(), *c);
                chart
                    .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                    .map_err(err)?
                    .label(s.name.clone())
                    .legend(move |(x, y)| {
                        // The line sample (or the marker of a point series).
                        sample(&s, c, (x, y), scale, 18.0)
                            .into_iter()
                            .next()
                            .unwrap_or(Shape::Path(PathElement::new(vec![(x, y)], c)))
                    });
            }
            chart
                .configure_series_labels()
                .position(pos)
                .label_font(("sans-serif", px(14.0)))
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(120, 120, 120))
                .draw()
                .map_err(err)?;
        }
        Ok(())
    }

    /// Axis ranges: the given ones, or the data's padded by 5 % (in log
    /// space on log axes); equal aspect widens the shorter side (for a
    /// chart drawn at `size`).
    fn ranges(&self, size: (u32, u32)) -> ((f64, f64), (f64, f64)) {
        let finite = |v: f64, log: bool| v.is_finite() && (!log || v > 0.0);
        let xs = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0))
            .filter(|v| finite(*v, self.log_x));
        let ys = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .filter(|v| finite(*v, self.log_y));
        let mut xr = self
            .x_range
            .unwrap_or_else(|| pad(bounds(xs, self.log_x), self.log_x, false));
        let mut yr = self
            .y_range
            .unwrap_or_else(|| pad(bounds(ys, self.log_y), self.log_y, true));
        if self.equal_aspect && !self.log_x && !self.log_y {
            // Plot area: the image minus the legend strip, label areas,
            // margins and caption.
            let w = size.0 as f64 - self.legend_width() as f64 - 106.0;
            let h = size.1 as f64 - 110.0;
            let (dx, dy) = (xr.1 - xr.0, yr.1 - yr.0);
            if dx / w > dy / h {
                let c = 0.5 * (yr.0 + yr.1);
                let half = 0.5 * dx * h / w;
                yr = (c - half, c + half);
            } else {
                let c = 0.5 * (xr.0 + xr.1);
                let half = 0.5 * dy * w / h;
                xr = (c - half, c + half);
            }
        }
        (xr, yr)
    }
}

/// Charts drawn side by side (`cols` per row) in one image.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The panels, row by row.
    pub panels: Vec<Chart>,
    /// Panels per row.
    pub cols: usize,
    /// Image size in SVG pixels (the PNG is [`PNG_SCALE`] times larger).
    pub size: (u32, u32),
}

impl Figure {
    /// Writes `<base>.png` and `<base>.svg` and returns their paths.
    pub fn render(&self, base: &Path) -> Result<[PathBuf; 2], ReportError> {
        register_font();
        let png = base.with_extension("png");
        let svg = base.with_extension("svg");
        ensure_parent(&png)?;
        // PNG: drawn into a temporary file with a .png name, then renamed.
        let tmp = temp_path(&png);
        let big = (
            (self.size.0 as f64 * PNG_SCALE) as u32,
            (self.size.1 as f64 * PNG_SCALE) as u32,
        );
        {
            let root = BitMapBackend::new(&tmp, big).into_drawing_area();
            self.draw(&root, PNG_SCALE)
                .map_err(|m| ReportError::plot(&png, m))?;
            root.present()
                .map_err(|e| ReportError::plot(&png, e.to_string()))?;
        }
        commit(&tmp, &png)?;
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, self.size).into_drawing_area();
            self.draw(&root, 1.0)
                .map_err(|m| ReportError::plot(&svg, m))?;
            root.present()
                .map_err(|e| ReportError::plot(&svg, e.to_string()))?;
        }
        atomic_write(&svg, text.as_bytes())?;
        Ok([png, svg])
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        scale: f64,
    ) -> Result<(), String> {
        let cols = self.cols.max(1);
        let rows = self.panels.len().div_ceil(cols).max(1);
        if rows == 1 && self.panels.len() > 1 {
            // One row: the panels share the width in proportion to their
            // own widths.
            let total: u32 = self.panels.iter().map(|c| c.size.0).sum();
            let mut rest = root.clone();
            for (i, chart) in self.panels.iter().enumerate() {
                let w = self.size.0 * chart.size.0 / total.max(1);
                let cell = (w, self.size.1);
                let c = Chart {
                    size: cell,
                    ..chart.clone()
                };
                if i + 1 == self.panels.len() {
                    c.draw_any(&rest, scale, cell)?;
                } else {
                    let (a, b) = rest.split_horizontally((w as f64 * scale).round() as i32);
                    c.draw_any(&a, scale, cell)?;
                    rest = b;
                }
            }
            return Ok(());
        }
        let areas = root.split_evenly((rows, cols));
        let cell = (self.size.0 / cols as u32, self.size.1 / rows as u32);
        for (chart, area) in self.panels.iter().zip(&areas) {
            let c = Chart {
                size: cell,
                ..chart.clone()
            };
            c.draw_any(area, scale, cell)?;
        }
        Ok(())
    }
}

/// Labelled values of a logarithmic axis over `[lo, hi]`: 1, 2, 5 times
/// the powers of ten (every integer multiple when the axis spans less
/// than a decade, only the powers when it spans more than five).
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return vec![1.0, 10.0];
    }
    let (a, b) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let span = hi.log10() - lo.log10();
    let mults: &[f64] = if span < 1.0 {
        &[1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]
    } else if span <= 5.0 {
        &[1.0, 2.0, 5.0]
    } else {
        &[1.0]
    };
    let mut v = Vec::new();
    for d in a..=b {
        for m in mults {
            let x = m * 10f64.powi(d);
            if x >= lo * (1.0 - 1e-12) && x <= hi * (1.0 + 1e-12) {
                v.push(x);
            }
        }
    }
    if v.len() < 2 {
        v = vec![lo, hi];
    }
    v
}

/// On and off lengths (pixels) of a line pattern; `None` for solid.
fn dash_lengths(d: Dash, scale: f64) -> Option<(i32, i32)> {
    let s = |v: f64| (v * scale).round() as i32;
    match d {
        Dash::Solid => None,
        Dash::Dashed => Some((s(11.0), s(6.0))),
        Dash::Short => Some((s(5.0), s(4.0))),
        Dash::Dotted => Some((s(2.0), s(4.0))),
    }
}

/// A marker of shape `m`, radius `r` pixels, at data point `at`.
fn marker_at(m: Marker, at: (f64, f64), r: i32, color: RGBColor, scale: f64) -> Mark {
    Mark {
        at,
        kind: MarkKind::Marker(m, r, color),
        scale,
    }
}

/// A marker or a text at a data point, drawn in pixels around it.
struct Mark {
    at: (f64, f64),
    kind: MarkKind,
    scale: f64,
}

enum MarkKind {
    Marker(Marker, i32, RGBColor),
    /// Text, font size and colour; written up and to the right of the point.
    Text(String, i32, RGBColor),
}

impl<'b> PointCollection<'b, (f64, f64)> for &'b Mark {
    type Point = &'b (f64, f64);
    type IntoIter = std::iter::Once<&'b (f64, f64)>;
    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.at)
    }
}

impl<DB: DrawingBackend> Drawable<DB> for Mark {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        mut pos: I,
        backend: &mut DB,
        ps: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        let Some(c) = pos.next() else {
            return Ok(());
        };
        match &self.kind {
            MarkKind::Marker(m, r, color) => {
                for shape in marker_px(*m, c, *r, *color, self.scale) {
                    let pts: Vec<BackendCoord> = (&shape).point_iter();
                    shape.draw(pts.into_iter(), backend, ps)?;
                }
                Ok(())
            }
            MarkKind::Text(t, size, color) => {
                let font = ("sans-serif", *size).into_font().color(color);
                let p = (c.0 + size / 3, c.1 - size - size / 4);
                backend.draw_text(t, &font, p)
            }
        }
    }
}

/// A marker of shape `m`, radius `r`, centred on pixel `(x, y)`: one or
/// two shapes.
fn marker_px(m: Marker, (x, y): (i32, i32), r: i32, color: RGBColor, scale: f64) -> Vec<Shape> {
    let fill = color.filled();
    let w = |v: f64| color.stroke_width(((v * scale).round() as u32).max(1));
    match m {
        Marker::Circle => vec![Shape::Circle(Circle::new((x, y), r, fill))],
        Marker::Ring => vec![Shape::Circle(Circle::new((x, y), r, w(1.5)))],
        Marker::Triangle => {
            let h = (r as f64 * 1.25) as i32;
            vec![Shape::Polygon(Polygon::new(
                vec![(x, y - h), (x + h, y + h * 3 / 4), (x - h, y + h * 3 / 4)],
                fill,
            ))]
        }
        Marker::Square => vec![Shape::Rect(Rectangle::new(
            [(x - r + 1, y - r + 1), (x + r - 1, y + r - 1)],
            fill,
        ))],
        Marker::Diamond => {
            let h = (r as f64 * 1.35) as i32;
            vec![Shape::Polygon(Polygon::new(
                vec![(x, y - h), (x + h, y), (x, y + h), (x - h, y)],
                fill,
            ))]
        }
        Marker::Cross => vec![
            Shape::Path(PathElement::new(
                vec![(x - r, y - r), (x + r, y + r)],
                w(2.0),
            )),
            Shape::Path(PathElement::new(
                vec![(x - r, y + r), (x + r, y - r)],
                w(2.0),
            )),
        ],
    }
}

/// The pixel shapes markers and legend samples are made of.
enum Shape {
    Circle(Circle<(i32, i32), i32>),
    Polygon(Polygon<(i32, i32)>),
    Rect(Rectangle<(i32, i32)>),
    Path(PathElement<(i32, i32)>),
    Dashed(DashedPathElement<std::vec::IntoIter<(i32, i32)>, i32>),
}

impl<'b> PointCollection<'b, (i32, i32)> for &'b Shape {
    type Point = (i32, i32);
    type IntoIter = Vec<(i32, i32)>;
    fn point_iter(self) -> Self::IntoIter {
        match self {
            Shape::Circle(e) => e.point_iter().copied().collect(),
            Shape::Polygon(e) => e.point_iter().to_vec(),
            Shape::Rect(e) => e.point_iter().to_vec(),
            Shape::Path(e) => e.point_iter().to_vec(),
            Shape::Dashed(e) => e.point_iter().collect(),
        }
    }
}

impl<DB: DrawingBackend> Drawable<DB> for Shape {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        pos: I,
        backend: &mut DB,
        ps: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        match self {
            Shape::Circle(e) => e.draw(pos, backend, ps),
            Shape::Polygon(e) => e.draw(pos, backend, ps),
            Shape::Rect(e) => e.draw(pos, backend, ps),
            Shape::Path(e) => e.draw(pos, backend, ps),
            Shape::Dashed(e) => e.draw(pos, backend, ps),
        }
    }
}

/// The legend sample of series `s` (line pattern and marker) starting at
/// pixel `(x, y)`, `width` pixels wide at scale 1.
fn sample(s: &Series, color: RGBColor, (x, y): (i32, i32), scale: f64, width: f64) -> Vec<Shape> {
    let px = |v: f64| (v * scale).round() as i32;
    let w = px(width);
    let line = color.stroke_width(((s.width.unwrap_or(2) as f64 * scale).round() as u32).max(1));
    let marker = s.marker.unwrap_or(Marker::Circle);
    let r = px(s.marker_size.unwrap_or(4) as f64);
    let dash = s.dash.unwrap_or(if s.style == Style::Dashed {
        Dash::Dashed
    } else {
        Dash::Solid
    });
    let seg = vec![(x, y), (x + w, y)];
    let line_shape = match dash_lengths(dash, scale) {
        None => Shape::Path(PathElement::new(seg, line)),
        Some((on, off)) => Shape::Dashed(DashedPathElement::new(seg, on, off, line)),
    };
    match s.style {
        Style::Points => marker_px(marker, (x + w / 2, y), r, color, scale),
        Style::Filled | Style::Solid => {
            let fill = if s.style == Style::Solid {
                color.filled()
            } else {
                color.mix(0.3).filled()
            };
            vec![Shape::Rect(Rectangle::new(
                [(x, y - px(6.0)), (x + w, y + px(6.0))],
                fill,
            ))]
        }
        Style::LinePoints => {
            let mut v = vec![line_shape];
            v.extend(marker_px(marker, (x + w / 2, y), r, color, scale));
            v
        }
        _ => vec![line_shape],
    }
}

/// The legend of `entries` in its own strip `area` (right of the plot).
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[&Series],
    colors: &[RGBColor],
    scale: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let px = |v: f64| (v * scale).round() as i32;
    let font = ("sans-serif", px(14.0)).into_font().color(&BLACK);
    let step = px(22.0);
    let top = px(56.0);
    for (i, (s, c)) in entries.iter().zip(colors).enumerate() {
        let y = top + i as i32 * step;
        for shape in sample(s, *c, (px(6.0), y), scale, 28.0) {
            area.draw(&shape)?;
        }
        area.draw(&Text::new(
            s.name.clone(),
            (px(42.0), y - px(8.0)),
            font.clone(),
        ))?;
    }
    Ok(())
}

/// Tick labels whose precision follows the axis: on a linear axis every
/// label has as many decimals as the tick spacing needs (so adjacent
/// labels never read the same), on a logarithmic one three significant
/// digits.
struct TickFormat {
    decimals: Option<usize>,
}

impl TickFormat {
    fn new((lo, hi): (f64, f64), log: bool) -> Self {
        let span = (hi - lo).abs();
        let mag = lo.abs().max(hi.abs());
        if log || !span.is_finite() || span == 0.0 || !(1e-3..1e6).contains(&mag) {
            return Self { decimals: None };
        }
        // Ticks are at least span / 20 apart (plotters places about ten).
        let d = (-(span / 20.0).log10()).ceil().max(0.0) as usize;
        Self {
            decimals: Some(d.min(9)),
        }
    }

    fn format(&self, v: f64) -> String {
        let s = match self.decimals {
            Some(d) => trim(format!("{v:.d$}")),
            None => tick(v),
        };
        if s == "-0" { "0".into() } else { s }
    }
}

fn trim(s: String) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Tick label of a logarithmic axis: three significant digits, trailing
/// zeros removed.
fn tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e6).contains(&a) {
        let s = format!("{v:.2e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        return format!("{}e{e}", trim(m.to_string()));
    }
    let decimals = (2 - a.log10().floor() as i32).clamp(0, 6) as usize;
    trim(format!("{v:.decimals$}"))
}

fn bounds(it: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in it {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        if log { (1.0, 10.0) } else { (0.0, 1.0) }
    } else {
        (lo, hi)
    }
}

fn pad((lo, hi): (f64, f64), log: bool, decade: bool) -> (f64, f64) {
    if log {
        if !(lo > 0.0 && hi.is_finite()) {
            // No positive data: a fixed decade keeps the log axis finite.
            return (1.0, 10.0);
        }
        let (a, b) = (lo.log10(), hi.log10());
        let m = if b - a < 1e-9 { 0.5 } else { 0.05 * (b - a) };
        // Start just below a power of ten when the data spans less than
        // three decades, so the axis labels its lower values too.
        let floor = if decade && b - a < 3.0 {
            (a.floor() - 0.02).min(a - m)
        } else {
            a - m
        };
        (10f64.powf(floor), 10f64.powf(b + m))
    } else {
        let m = if hi - lo < 1e-12 {
            lo.abs().max(1.0) * 0.1
        } else {
            0.05 * (hi - lo)
        };
        (lo - m, hi + m)
    }
}

/// A colour-blind-friendly palette (Okabe–Ito), then further distinct
/// colours.
pub fn palette(i: usize) -> RGBColor {
    const P: [RGBColor; 13] = [
        RGBColor(0, 114, 178),
        RGBColor(213, 94, 0),
        RGBColor(0, 158, 115),
        RGBColor(204, 121, 167),
        RGBColor(230, 159, 0),
        RGBColor(86, 180, 233),
        RGBColor(0, 0, 0),
        RGBColor(240, 228, 66),
        RGBColor(120, 120, 120),
        RGBColor(170, 0, 0),
        RGBColor(110, 60, 170),
        RGBColor(140, 90, 40),
        RGBColor(0, 90, 60),
    ];
    P[i % P.len()]
}

/// The empirical CDF of `values` as a staircase `(x, F(x))` from 0 to 1.
pub fn ecdf_steps(values: &[f64]) -> Vec<(f64, f64)> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    let n = v.len() as f64;
    let mut pts = Vec::with_capacity(2 * v.len() + 1);
    for (i, x) in v.iter().enumerate() {
        pts.push((*x, i as f64 / n));
        pts.push((*x, (i + 1) as f64 / n));
    }
    pts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_png_and_svg_with_text() {
        let dir = std::env::temp_dir().join(format!("uavtrack-plot-{}", std::process::id()));
        let chart = Chart {
            log_y: true,
            ..Chart::new("Test chart", "x (m)", "y (s)")
        }
        .with(Series::new(
            "one",
            vec![(0.0, 1.0), (1.0, 10.0), (2.0, 100.0)],
            Style::LinePoints,
        ))
        .with(Series::new(
            "ref",
            vec![(0.0, 5.0), (2.0, 5.0)],
            Style::Dashed,
        ));
        let [png, svg] = chart.render(&dir.join("t")).unwrap();
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.starts_with("<svg") && text.contains("Test chart") && text.contains("x (m)"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn empty_log_chart_renders() {
        let dir = std::env::temp_dir().join(format!("uavtrack-plot-empty-{}", std::process::id()));
        let chart = Chart {
            log_x: true,
            log_y: true,
            ..Chart::new("Empty", "x", "y")
        }
        .with(Series::new("none", vec![(0.0, -1.0)], Style::Line));
        chart.render(&dir.join("e")).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn tick_labels_follow_the_axis_range() {
        // A narrow axis gets enough decimals that no two ticks read alike.
        let f = TickFormat::new((214.54, 214.63), false);
        let labels: Vec<String> = (0..10)
            .map(|i| f.format(214.54 + 0.01 * i as f64))
            .collect();
        for w in labels.windows(2) {
            assert_ne!(w[0], w[1], "{labels:?}");
        }
        assert_eq!(f.format(214.6), "214.6");
        let wide = TickFormat::new((0.0, 1000.0), false);
        assert_eq!(wide.format(200.0), "200");
        assert_eq!(wide.format(-0.0), "0");
        assert_eq!(tick(1.5e-4), "1.5e-4");
        assert_eq!(tick(0.05), "0.05");
    }

    #[test]
    fn log_ticks_are_distinct_and_in_range() {
        for (lo, hi) in [(0.01, 0.5), (10.0, 220.0), (150.0, 220.0), (1e-6, 1e3)] {
            let t = log_ticks(lo, hi);
            assert!(t.len() >= 2, "{lo}..{hi}: {t:?}");
            assert!(t.iter().all(|x| *x >= lo * 0.999 && *x <= hi * 1.001));
            let labels: Vec<String> = t.iter().map(|x| tick(*x)).collect();
            for w in labels.windows(2) {
                assert_ne!(w[0], w[1], "{labels:?}");
            }
        }
        assert_eq!(
            log_ticks(1.0, 100.0),
            vec![1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0]
        );
    }

    #[test]
    fn panels_and_styles_render() {
        let dir = std::env::temp_dir().join(format!("uavtrack-plot-fig-{}", std::process::id()));
        let panel = |t: &str| {
            let mut c = Chart::new(t, "x (m)", "y (s)");
            for i in 0..6 {
                c.series.push(
                    Series::new(
                        format!("s{i}"),
                        vec![(0.0, i as f64), (1.0, 1.0 + i as f64)],
                        Style::LinePoints,
                    )
                    .styled(i),
                );
            }
            c.series
                .push(Series::text(vec![(0.5, 0.5)], vec!["note".into()]));
            c.series.push(Series::new(
                "",
                vec![(0.0, 0.0), (0.2, 0.0), (0.1, 0.2)],
                Style::Solid,
            ));
            c
        };
        let f = Figure {
            panels: vec![panel("A"), panel("B")],
            cols: 2,
            size: (1200, 500),
        };
        let [png, svg] = f.render(&dir.join("f")).unwrap();
        let b = std::fs::read(&png).unwrap();
        // IHDR width: twice the SVG's.
        assert_eq!(u32::from_be_bytes(b[16..20].try_into().unwrap()), 2400);
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.contains(">\nA\n<") || text.contains("A"));
        assert!(text.contains("note") && text.contains("s5"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn ecdf_is_a_staircase() {
        let s = ecdf_steps(&[2.0, 1.0, f64::NAN]);
        assert_eq!(s, vec![(1.0, 0.0), (1.0, 0.5), (2.0, 0.5), (2.0, 1.0)]);
    }
}
