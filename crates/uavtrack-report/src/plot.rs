//! Line and point charts rendered to PNG and SVG with `plotters`' pure-Rust
//! backends. Text uses the embedded DejaVu Sans font (see
//! `assets/DejaVuSans-LICENSE.txt`), so no system font or graphics library
//! is needed.

use crate::ReportError;
use crate::write::{atomic_write, commit, ensure_parent, temp_path};
use plotters::coord::Shift;
use plotters::coord::combinators::BindKeyPoints;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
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
    /// Solid line.
    Line,
    /// Markers only.
    Points,
    /// Solid line with markers.
    LinePoints,
    /// Dashed line (reference values).
    Dashed,
    /// A closed polygon, filled with a light tint of the colour and
    /// outlined (areas such as no-fly discs).
    Filled,
    /// Separate segments: points `2i` and `2i + 1` are joined, thin
    /// (hatching, arrows).
    Segments,
}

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
}

impl Series {
    /// New series.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>, style: Style) -> Self {
        Self {
            name: name.into(),
            points,
            style,
            color: None,
        }
    }

    /// The same series with colour `c`.
    pub fn color(mut self, c: usize) -> Self {
        self.color = Some(c);
        self
    }
}

/// Where the legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Legend {
    /// Upper right corner.
    UpperRight,
    /// Upper left corner.
    UpperLeft,
    /// Lower right corner.
    LowerRight,
    /// Lower left corner.
    LowerLeft,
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
    /// Image size in pixels.
    pub size: (u32, u32),
}

impl Chart {
    /// A chart with default settings (linear axes, 900×600 px).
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
            legend: Legend::UpperRight,
            size: (900, 600),
        }
    }

    /// Adds a series.
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    /// Writes `<base>.png` and `<base>.svg` and returns their paths.
    pub fn render(&self, base: &Path) -> Result<[PathBuf; 2], ReportError> {
        register_font();
        let png = base.with_extension("png");
        let svg = base.with_extension("svg");
        ensure_parent(&png)?;
        let (xr, yr) = self.ranges();
        // PNG: drawn into a temporary file with a .png name, then renamed.
        let tmp = temp_path(&png);
        {
            let root = BitMapBackend::new(&tmp, self.size).into_drawing_area();
            self.draw_any(&root, xr, yr)
                .map_err(|m| ReportError::plot(&png, m))?;
            root.present()
                .map_err(|e| ReportError::plot(&png, e.to_string()))?;
        }
        commit(&tmp, &png)?;
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, self.size).into_drawing_area();
            self.draw_any(&root, xr, yr)
                .map_err(|m| ReportError::plot(&svg, m))?;
            root.present()
                .map_err(|e| ReportError::plot(&svg, e.to_string()))?;
        }
        atomic_write(&svg, text.as_bytes())?;
        Ok([png, svg])
    }

    fn draw_any<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        (x0, x1): (f64, f64),
        (y0, y1): (f64, f64),
    ) -> Result<(), String> {
        let (lx, ly) = (self.log_x, self.log_y);
        match self.x_ticks.clone() {
            None => match (lx, ly) {
                (false, false) => self.draw(root, x0..x1, y0..y1),
                (true, false) => self.draw(root, (x0..x1).log_scale(), y0..y1),
                (false, true) => self.draw(root, x0..x1, (y0..y1).log_scale()),
                (true, true) => self.draw(root, (x0..x1).log_scale(), (y0..y1).log_scale()),
            },
            // Explicit ticks on logarithmic x axes only (a linear axis labels
            // itself well).
            Some(t) => match (lx, ly) {
                (false, false) => self.draw(root, x0..x1, y0..y1),
                (true, false) => self.draw(root, (x0..x1).log_scale().with_key_points(t), y0..y1),
                (false, true) => self.draw(root, x0..x1, (y0..y1).log_scale()),
                (true, true) => self.draw(
                    root,
                    (x0..x1).log_scale().with_key_points(t),
                    (y0..y1).log_scale(),
                ),
            },
        }
    }

    fn draw<DB, X, Y>(&self, root: &DrawingArea<DB, Shift>, xs: X, ys: Y) -> Result<(), String>
    where
        DB: DrawingBackend,
        X: AsRangedCoord<Value = f64>,
        Y: AsRangedCoord<Value = f64>,
        X::CoordDescType: ValueFormatter<f64>,
        Y::CoordDescType: ValueFormatter<f64>,
    {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 22))
            .margin(14)
            .x_label_area_size(52)
            .y_label_area_size(78)
            .build_cartesian_2d(xs, ys)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .axis_desc_style(("sans-serif", 17))
            .label_style(("sans-serif", 14))
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(210, 210, 210))
            .draw()
            .map_err(err)?;
        for (i, s) in self.series.iter().enumerate() {
            let color = palette(s.color.unwrap_or(i));
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .filter(|p| (!self.log_x || p.0 > 0.0) && (!self.log_y || p.1 > 0.0))
                .collect();
            let line = color.stroke_width(2);
            let anno = match s.style {
                Style::Line => chart.draw_series(LineSeries::new(pts, line)).map_err(err)?,
                Style::Dashed => chart
                    .draw_series(DashedLineSeries::new(pts, 10, 6, line))
                    .map_err(err)?,
                Style::Points => chart
                    .draw_series(pts.iter().map(|p| Circle::new(*p, 4, color.filled())))
                    .map_err(err)?,
                Style::Filled => {
                    let mut ring = pts.clone();
                    if let Some(&p0) = pts.first() {
                        ring.push(p0);
                    }
                    chart
                        .draw_series(std::iter::once(Polygon::new(pts, color.mix(0.3).filled())))
                        .map_err(err)?;
                    chart
                        .draw_series(LineSeries::new(ring, line))
                        .map_err(err)?
                }
                Style::Segments => chart
                    .draw_series(
                        pts.chunks_exact(2)
                            .map(|c| PathElement::new(vec![c[0], c[1]], color.stroke_width(1))),
                    )
                    .map_err(err)?,
                Style::LinePoints => {
                    chart
                        .draw_series(LineSeries::new(pts.clone(), line))
                        .map_err(err)?;
                    chart
                        .draw_series(pts.iter().map(|p| Circle::new(*p, 4, color.filled())))
                        .map_err(err)?
                }
            };
            if !s.name.is_empty() {
                let style = s.style;
                anno.label(&s.name)
                    .legend(move |(x, y)| -> DynElement<'static, DB, (i32, i32)> {
                        match style {
                            Style::Points => Circle::new((x + 10, y), 4, color.filled()).into_dyn(),
                            Style::Filled => Rectangle::new(
                                [(x, y - 5), (x + 20, y + 5)],
                                color.mix(0.3).filled(),
                            )
                            .into_dyn(),
                            _ => PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                                .into_dyn(),
                        }
                    });
            }
        }
        if self.series.iter().any(|s| !s.name.is_empty()) {
            let pos = match self.legend {
                Legend::UpperRight => SeriesLabelPosition::UpperRight,
                Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
                Legend::LowerRight => SeriesLabelPosition::LowerRight,
                Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
            };
            chart
                .configure_series_labels()
                .position(pos)
                .label_font(("sans-serif", 14))
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(120, 120, 120))
                .draw()
                .map_err(err)?;
        }
        Ok(())
    }

    /// Axis ranges: the given ones, or the data's padded by 5 % (in log
    /// space on log axes); equal aspect widens the shorter side.
    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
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
            // Plot area is roughly the image minus label areas and margins.
            let (w, h) = (self.size.0 as f64 - 110.0, self.size.1 as f64 - 110.0);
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

/// Tick label: up to four significant digits, trailing zeros removed.
fn tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e6).contains(&a) {
        return format!("{v:.1e}");
    }
    let decimals = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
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
    fn ecdf_is_a_staircase() {
        let s = ecdf_steps(&[2.0, 1.0, f64::NAN]);
        assert_eq!(s, vec![(1.0, 0.0), (1.0, 0.5), (2.0, 0.5), (2.0, 1.0)]);
    }
}
