//! Line plots with several labelled series, linear or logarithmic axes, decade ticks, a legend
//! and optional horizontal band lines (e.g. alarm/abort limits), as SVG or PNG.
//!
//! Text uses the bundled DejaVu Sans (registered once with plotters' `ab_glyph` renderer), so
//! PNGs look the same on every machine. Logarithmic axes are drawn in log10 space with ticks at
//! whole decades (labelled `1`, `10`, `100`, … or `1e-6`) and light lines at 2…9 × each decade.
//! Points that cannot be drawn (non-finite, or ≤ 0 on a log axis) are skipped.
//!
//! Hygiene (issue #23): every curve has its own colour *and* line style (solid, dashed, dotted,
//! long-dashed, short-dashed, cycled against the 8 colours), so a plot reads in grayscale; an
//! automatic logarithmic y range spans at most [`LOG_SPAN_DECADES`] decades below the data's
//! largest value (points below are drawn at the floor), and a fixed x range drops the points
//! outside it. In SVG every curve is one `<polyline class="curve cK">` with a `<title>` (its
//! legend text, shown on hover), its legend key is `class="key cK"`, and the root `<svg>`
//! carries the axes' mapping (`data-x-lo`, `data-x-hi`, `data-x-log`, the same for y, and
//! `data-area` = left, top, right, bottom of the plotting area in pixels) so that a page can
//! read values off the cursor. [`stack_svg`]/[`stacked_plot`] draw small multiples: panels one
//! under the other in one image.

use std::fmt::Write as _;
use std::ops::Range;
use std::path::{Path, PathBuf};

use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, ValueFormatter};
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use crate::math;

/// Font family under which the bundled font is registered.
const FONT: &str = "sans-serif";

/// One labelled line.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Abscissae, in the x axis's unit.
    pub x: Vec<f64>,
    /// Ordinates, in the y axis's unit (same length as `x`).
    pub y: Vec<f64>,
}

/// A horizontal reference line across the plot (tolerance band edge, limit, reference level).
#[derive(Debug, Clone, PartialEq)]
pub struct HLine {
    /// Ordinate, in the y axis's unit.
    pub y: f64,
    /// Legend text.
    pub label: String,
}

/// What a plot looks like.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotSpec {
    /// Title above the plot. Default empty.
    pub title: String,
    /// x axis label with unit, e.g. `"Frequency (Hz)"`. Default empty.
    pub x_label: String,
    /// y axis label with unit, e.g. `"PSD (g²/Hz)"`. Default empty.
    pub y_label: String,
    /// Logarithmic x axis. Default false.
    pub log_x: bool,
    /// Logarithmic y axis. Default false.
    pub log_y: bool,
    /// Horizontal lines drawn dashed, e.g. ±3 dB alarm limits. Default none.
    pub bands: Vec<HLine>,
    /// Fixed x range (unit of x); default `None`: from the data (whole decades on a log axis).
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; default `None`: from the data (whole decades on a log axis).
    pub y_range: Option<(f64, f64)>,
    /// Image size in pixels. Default 1000 × 650.
    pub size: (u32, u32),
    /// Corner of the legend. Default upper right.
    pub legend: Legend,
}

/// Where the legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Legend {
    /// Upper right corner.
    #[default]
    UpperRight,
    /// Upper left corner.
    UpperLeft,
    /// Lower right corner.
    LowerRight,
    /// Lower left corner.
    LowerLeft,
}

impl Default for PlotSpec {
    fn default() -> Self {
        PlotSpec {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            log_x: false,
            log_y: false,
            bands: Vec::new(),
            x_range: None,
            y_range: None,
            size: (1000, 650),
            legend: Legend::UpperRight,
        }
    }
}

/// Why a plot could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// Nothing drawable (no series, or no finite / positive points).
    #[error("plot {title:?} has no drawable points")]
    NoData {
        /// The plot's title.
        title: String,
    },
    /// The file name does not end in `.svg` or `.png`.
    #[error("{0}: plot file name must end in .svg or .png")]
    Format(PathBuf),
    /// A series whose `x` and `y` differ in length.
    #[error("series {label:?}: {x} x values but {y} y values")]
    Lengths {
        /// The series's label.
        label: String,
        /// Number of x values.
        x: usize,
        /// Number of y values.
        y: usize,
    },
    /// The drawing library failed.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// Writing the file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

/// Most decades an automatic logarithmic y axis spans below the data's largest value.
pub const LOG_SPAN_DECADES: f64 = 6.0;

/// Most curves (series and band lines) a panel should carry; callers split beyond that.
pub const MAX_CURVES: usize = 8;

/// Dash patterns (on, off in pixels; `None` solid), cycled with the colours: five patterns
/// against eight colours, so the first eight curves differ in both.
const DASHES: [Option<(u32, u32)>; 5] = [
    None,
    Some((10, 5)),
    Some((2, 4)),
    Some((18, 6)),
    Some((6, 3)),
];

/// Colour and dash pattern of the `i`-th curve.
fn style_of(i: usize) -> (RGBColor, Option<(u32, u32)>) {
    (COLOURS[i % COLOURS.len()], DASHES[i % DASHES.len()])
}

fn register_font() {
    super::font::ensure_font();
}

/// Colours that stay distinct in print and for common colour blindness (Okabe–Ito).
const COLOURS: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(240, 228, 66),
];

/// An axis: linear, or log10 (values are plotted as their log10).
#[derive(Debug, Clone)]
struct Axis {
    log: bool,
    lo: f64,
    hi: f64,
}

impl Axis {
    /// A plotted-space value back in the axis's unit.
    fn unmap(&self, v: f64) -> f64 {
        if self.log { math::powf(10.0, v) } else { v }
    }

    fn map(&self, v: f64) -> Option<f64> {
        if !v.is_finite() || (self.log && v <= 0.0) {
            None
        } else if self.log {
            Some(math::log10(v))
        } else {
            Some(v)
        }
    }

    /// Decide the drawn range (in plotted space) from data extents (plotted space).
    fn new(
        log: bool,
        fixed: Option<(f64, f64)>,
        data: Option<(f64, f64)>,
        max_span: Option<f64>,
    ) -> Option<Axis> {
        let (lo, hi) = match fixed {
            Some((a, b)) if log => (math::log10(a), math::log10(b)),
            Some(r) => r,
            None => {
                let (a, b) = data?;
                let a = max_span.map_or(a, |d| a.max(b - d));
                if log {
                    let (a, b) = (a.floor(), b.ceil());
                    if a == b { (a, a + 1.0) } else { (a, b) }
                } else if a == b {
                    (a - 0.5 * a.abs().max(1.0), b + 0.5 * b.abs().max(1.0))
                } else {
                    let pad = 0.05 * (b - a);
                    (a - pad, b + pad)
                }
            }
        };
        (lo.is_finite() && hi.is_finite() && lo < hi).then_some(Axis { log, lo, hi })
    }

    /// Bold (labelled) and light tick positions in plotted space.
    fn ticks(&self) -> (Vec<f64>, Vec<f64>) {
        if self.log {
            let bold: Vec<f64> = (self.lo.ceil() as i32..=self.hi.floor() as i32)
                .map(f64::from)
                .collect();
            let light = (self.lo.floor() as i32..=self.hi.ceil() as i32)
                .flat_map(|d| (2..10).map(move |m| f64::from(d) + math::log10(f64::from(m))))
                .filter(|&v| v > self.lo && v < self.hi)
                .collect();
            (bold, light)
        } else {
            let raw = (self.hi - self.lo) / 8.0;
            let mag = math::powf(10.0, math::log10(raw).floor());
            let step = [1.0, 2.0, 5.0, 10.0]
                .iter()
                .map(|m| m * mag)
                .find(|s| *s >= raw)
                .unwrap_or(10.0 * mag);
            let first = (self.lo / step).ceil() as i64;
            let last = (self.hi / step).floor() as i64;
            let bold: Vec<f64> = (first..=last).map(|i| i as f64 * step).collect();
            let light = (first - 1..=last)
                .map(|i| (i as f64 + 0.5) * step)
                .filter(|&v| v > self.lo && v < self.hi)
                .collect();
            (bold, light)
        }
    }

    fn coord(&self) -> TickAxis {
        let (bold, light) = self.ticks();
        TickAxis {
            lo: self.lo,
            hi: self.hi,
            bold,
            light,
        }
    }

    fn label(&self, v: f64) -> String {
        if self.log {
            let e = v.round() as i32;
            if (-3..=5).contains(&e) {
                format_plain(10f64.powi(e))
            } else {
                format!("1e{e}")
            }
        } else {
            format_plain(v)
        }
    }
}

/// A linear plotters axis (in plotted space) with our own bold and light tick positions.
struct TickAxis {
    lo: f64,
    hi: f64,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl Ranged for TickAxis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let frac = (value - self.lo) / (self.hi - self.lo);
        (f64::from(limit.0) + frac * f64::from(limit.1 - limit.0)).round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        self.lo..self.hi
    }
}

impl ValueFormatter<f64> for TickAxis {
    fn format(value: &f64) -> String {
        format_plain(*value)
    }
}

fn format_plain(v: f64) -> String {
    let s = format!("{:.6}", v);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

type Pts = Vec<(f64, f64)>;

/// Map series to plotted space and work out the axes.
fn prepare(spec: &PlotSpec, series: &[Series]) -> Result<(Axis, Axis, Vec<Pts>), PlotError> {
    let probe_x = Axis {
        log: spec.log_x,
        lo: 0.0,
        hi: 1.0,
    };
    let probe_y = Axis {
        log: spec.log_y,
        lo: 0.0,
        hi: 1.0,
    };
    let mut all = Vec::new();
    for s in series {
        if s.x.len() != s.y.len() {
            return Err(PlotError::Lengths {
                label: s.label.clone(),
                x: s.x.len(),
                y: s.y.len(),
            });
        }
        let pts: Pts =
            s.x.iter()
                .zip(&s.y)
                .filter_map(|(&x, &y)| Some((probe_x.map(x)?, probe_y.map(y)?)))
                .collect();
        all.push(pts);
    }
    let extent = |f: &dyn Fn(&(f64, f64)) -> f64, extra: &[f64]| {
        let vals: Vec<f64> = all
            .iter()
            .flatten()
            .map(f)
            .chain(extra.iter().copied())
            .collect();
        if vals.is_empty() {
            None
        } else {
            Some(
                vals.iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                        (a.min(v), b.max(v))
                    }),
            )
        }
    };
    let band_y: Vec<f64> = spec.bands.iter().filter_map(|b| probe_y.map(b.y)).collect();
    let no_data = || PlotError::NoData {
        title: spec.title.clone(),
    };
    if all.iter().all(Vec::is_empty) {
        return Err(no_data());
    }
    let xa =
        Axis::new(spec.log_x, spec.x_range, extent(&|p| p.0, &[]), None).ok_or_else(no_data)?;
    let span = spec.log_y.then_some(LOG_SPAN_DECADES);
    let ya =
        Axis::new(spec.log_y, spec.y_range, extent(&|p| p.1, &band_y), span).ok_or_else(no_data)?;
    // Points outside a fixed x range are dropped; ordinates outside the y range are drawn at
    // its edge (a deep notch sits on the floor instead of running off the plot).
    for pts in &mut all {
        pts.retain(|p| p.0 >= xa.lo && p.0 <= xa.hi);
        for p in pts.iter_mut() {
            p.1 = p.1.clamp(ya.lo, ya.hi);
        }
    }
    Ok((xa, ya, all))
}

/// What [`draw`] drew: the curves in order (legend text, dash pattern) and the plotting area in
/// pixels (left, top, right, bottom).
struct Drawn {
    curves: Vec<(String, Option<(u32, u32)>)>,
    area: (i32, i32, i32, i32),
}

/// Draw the plot. In SVG (`svg`) every curve is one solid polyline (its dash pattern is added
/// as `stroke-dasharray` afterwards, see [`mark_svg`]); in PNG dashes are drawn as segments.
fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    spec: &PlotSpec,
    series: &[Series],
    prepared: (Axis, Axis, Vec<Pts>),
    svg: bool,
) -> Result<Drawn, String> {
    let (xa, ya, pts) = prepared;
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(&spec.title, (FONT, 24))
        .margin(16)
        .margin_top(24)
        .margin_right(44)
        .x_label_area_size(56)
        .y_label_area_size(84)
        .build_cartesian_2d(xa.coord(), ya.coord())
        .map_err(e)?;
    let xl = |v: &f64| xa.label(*v);
    let yl = |v: &f64| ya.label(*v);
    chart
        .configure_mesh()
        .x_desc(&spec.x_label)
        .y_desc(&spec.y_label)
        .x_label_formatter(&xl)
        .y_label_formatter(&yl)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 18))
        .bold_line_style(BLACK.mix(0.25))
        .light_line_style(BLACK.mix(0.08))
        .draw()
        .map_err(e)?;
    let mut items: Vec<(String, Pts)> = series
        .iter()
        .zip(pts)
        .filter(|(_, p)| !p.is_empty())
        .map(|(s, p)| (s.label.clone(), p))
        .collect();
    for b in &spec.bands {
        if let Some(y) = ya.map(b.y).filter(|y| *y >= ya.lo && *y <= ya.hi) {
            items.push((b.label.clone(), vec![(xa.lo, y), (xa.hi, y)]));
        }
    }
    let mut curves = Vec::new();
    for (i, (label, p)) in items.into_iter().enumerate() {
        let (c, dash) = style_of(i);
        let style = c.stroke_width(2);
        let (on, off) = dash.unwrap_or((10_000, 1));
        let anno = if svg || dash.is_none() {
            chart.draw_series(LineSeries::new(p, style)).map_err(e)?
        } else {
            chart
                .draw_series(DashedLineSeries::new(p, on, off, style))
                .map_err(e)?
        };
        if svg {
            anno.label(label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
        } else {
            anno.label(label.as_str()).legend(move |(x, y)| {
                DashedPathElement::new(vec![(x, y), (x + 24, y)], on, off, style)
            });
        }
        curves.push((label, dash));
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .position(match spec.legend {
            Legend::UpperRight => SeriesLabelPosition::UpperRight,
            Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
            Legend::LowerRight => SeriesLabelPosition::LowerRight,
            Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
        })
        .draw()
        .map_err(e)?;
    let (px, py) = chart.plotting_area().get_pixel_range();
    root.present().map_err(e)?;
    Ok(Drawn {
        curves,
        area: (px.start, py.start, px.end, py.end),
    })
}

/// Mark the curves and legend keys of plotters' SVG (see the module doc): the `k`-th polyline of
/// stroke width 2 is curve `k` while `k` < the number of curves, then the legend keys in the
/// same order (plotters draws the series first and the legend last; axes and grid lines are
/// drawn with width 1).
fn mark_svg(svg: &str, spec: &PlotSpec, drawn: &Drawn, xa: &Axis, ya: &Axis) -> String {
    let n = drawn.curves.len();
    let mut out = String::with_capacity(svg.len() + 200 * n);
    let mut k = 0usize;
    let mut rest = svg;
    while let Some(at) = rest.find("<polyline ") {
        out.push_str(&rest[..at]);
        let tail = &rest[at..];
        let end = tail.find("/>").map_or(tail.len(), |e| e + 2);
        let el = &tail[..end];
        if el.contains("stroke-width=\"2\"") && k < 2 * n {
            let (label, dash) = &drawn.curves[k % n];
            let class = if k < n { "curve" } else { "key" };
            let dash = dash.map_or(String::new(), |(a, b)| {
                format!(" stroke-dasharray=\"{a} {b}\"")
            });
            let body = &el["<polyline ".len()..el.len() - 2];
            let _ = write!(
                out,
                "<polyline class=\"{class} c{}\"{dash} {body}><title>{}</title></polyline>",
                k % n,
                xml_escape(label)
            );
            k += 1;
        } else {
            out.push_str(el);
        }
        rest = &tail[end..];
    }
    out.push_str(rest);
    // The axes' mapping on the root element.
    let (l, t, r, b) = drawn.area;
    let attrs = format!(
        "<svg data-x-lo=\"{}\" data-x-hi=\"{}\" data-x-log=\"{}\" data-y-lo=\"{}\" data-y-hi=\"{}\" data-y-log=\"{}\" data-area=\"{l} {t} {r} {b}\" data-x-label=\"{}\" data-y-label=\"{}\"",
        xa.unmap(xa.lo),
        xa.unmap(xa.hi),
        xa.log,
        ya.unmap(ya.lo),
        ya.unmap(ya.hi),
        ya.log,
        xml_escape(&spec.x_label),
        xml_escape(&spec.y_label)
    );
    out.replacen("<svg", &attrs, 1)
}

/// Escape text for XML.
fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Render a plot as SVG text.
pub fn render_svg(spec: &PlotSpec, series: &[Series]) -> Result<String, PlotError> {
    register_font();
    let (xa, ya, pts) = prepare(spec, series)?;
    let axes = (xa.clone(), ya.clone());
    let mut out = String::new();
    let drawn = {
        let root = SVGBackend::with_string(&mut out, spec.size).into_drawing_area();
        draw(root, spec, series, (xa, ya, pts), true).map_err(PlotError::Draw)?
    };
    Ok(mark_svg(&out, spec, &drawn, &axes.0, &axes.1))
}

/// Small multiples as one SVG: the panels' SVGs ([`render_svg`]) one under the other, each a
/// nested `<svg class="panel">` at its offset.
pub fn stack_svg(panels: &[(PlotSpec, Vec<Series>)]) -> Result<String, PlotError> {
    let mut body = String::new();
    let (mut w, mut h) = (0u32, 0u32);
    for (spec, series) in panels {
        let svg = render_svg(spec, series)?;
        let svg = svg.replacen(
            "<svg",
            &format!("<svg class=\"panel\" x=\"0\" y=\"{h}\""),
            1,
        );
        body.push_str(&svg);
        w = w.max(spec.size.0);
        h += spec.size.1;
    }
    Ok(format!(
        "<svg width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" xmlns=\"http://www.w3.org/2000/svg\">\n{body}</svg>\n"
    ))
}

/// Split `series` into panels of at most [`MAX_CURVES`] curves (fewer, evenly, e.g. 17 → 6, 6,
/// 5), each with `spec` and the title suffixed `(k of n)` when there is more than one.
pub fn small_multiples(spec: &PlotSpec, series: Vec<Series>) -> Vec<(PlotSpec, Vec<Series>)> {
    let room = MAX_CURVES.saturating_sub(spec.bands.len()).max(1);
    let n = series.len().div_ceil(room).max(1);
    let per = series.len().div_ceil(n).max(1);
    let mut out = Vec::new();
    let mut it = series.into_iter().peekable();
    let mut k = 0;
    while it.peek().is_some() || out.is_empty() {
        k += 1;
        let chunk: Vec<Series> = it.by_ref().take(per).collect();
        let mut s = spec.clone();
        if n > 1 {
            s.title = format!("{} ({k} of {n})", spec.title);
        }
        out.push((s, chunk));
    }
    out
}

/// Draw small multiples into `path` (`.svg` or `.png`), atomically: the panels one under the
/// other in one image.
pub fn stacked_plot(path: &Path, panels: &[(PlotSpec, Vec<Series>)]) -> Result<(), PlotError> {
    if panels.len() == 1 {
        return line_plot(path, &panels[0].0, &panels[0].1);
    }
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let io = |source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    };
    match ext.as_deref() {
        Some("svg") => {
            let svg = stack_svg(panels)?;
            crate::io::write_atomic(path, svg.as_bytes()).map_err(io)
        }
        Some("png") => {
            register_font();
            let prepared = panels
                .iter()
                .map(|(spec, series)| prepare(spec, series))
                .collect::<Result<Vec<_>, _>>()?;
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(io)?;
            }
            let w = panels.iter().map(|p| p.0.size.0).max().unwrap_or(1000);
            let h: u32 = panels.iter().map(|p| p.0.size.1).sum();
            let tmp = path.with_extension("tmp-slipsim.png");
            {
                let root = BitMapBackend::new(&tmp, (w, h)).into_drawing_area();
                let mut top = 0i32;
                for ((spec, series), prep) in panels.iter().zip(prepared) {
                    let hh = spec.size.1 as i32;
                    let area = root.clone().shrink((0, top), (w, spec.size.1));
                    draw(area, spec, series, prep, false).map_err(PlotError::Draw)?;
                    top += hh;
                }
                root.present().map_err(|e| PlotError::Draw(e.to_string()))?;
            }
            std::fs::rename(&tmp, path).map_err(io)
        }
        _ => Err(PlotError::Format(path.to_path_buf())),
    }
}

/// Draw `series` per `spec` into `path` (`.svg` or `.png`). The file appears whole or not at
/// all: it is drawn to a temporary file beside it, then renamed.
pub fn line_plot(path: &Path, spec: &PlotSpec, series: &[Series]) -> Result<(), PlotError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let io = |source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    };
    match ext.as_deref() {
        Some("svg") => {
            let svg = render_svg(spec, series)?;
            crate::io::write_atomic(path, svg.as_bytes()).map_err(io)
        }
        Some("png") => {
            register_font();
            let prepared = prepare(spec, series)?;
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(io)?;
            }
            // The encoder picks the format from the extension, so the temporary keeps ".png".
            let tmp = path.with_extension("tmp-slipsim.png");
            {
                let root = BitMapBackend::new(&tmp, spec.size).into_drawing_area();
                draw(root, spec, series, prepared, false).map_err(PlotError::Draw)?;
            }
            std::fs::rename(&tmp, path).map_err(io)
        }
        _ => Err(PlotError::Format(path.to_path_buf())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(label: &str, y: Vec<f64>) -> Series {
        Series {
            label: label.into(),
            x: (1..=y.len()).map(|i| i as f64).collect(),
            y,
        }
    }

    fn attr(svg: &str, k: &str) -> f64 {
        svg.split(&format!(" {k}=\""))
            .nth(1)
            .and_then(|s| s.split('"').next())
            .unwrap()
            .parse()
            .unwrap()
    }

    #[test]
    fn small_multiples_split_evenly_within_eight() {
        let spec = PlotSpec {
            title: "PSD".into(),
            ..PlotSpec::default()
        };
        let many = |n: usize| {
            (0..n)
                .map(|i| line(&format!("channel {i}"), vec![1.0]))
                .collect()
        };
        let sizes = |p: &[(PlotSpec, Vec<Series>)]| p.iter().map(|x| x.1.len()).collect::<Vec<_>>();
        let p = small_multiples(&spec, many(17));
        assert_eq!(sizes(&p), [6, 6, 5]);
        assert_eq!(p[2].0.title, "PSD (3 of 3)");
        let p = small_multiples(&spec, many(8));
        assert_eq!(sizes(&p), [8]);
        assert_eq!(p[0].0.title, "PSD");
        // Band lines take room: 8 series and 2 bands make two panels of 4 (+2 bands each).
        let banded = PlotSpec {
            bands: vec![
                HLine {
                    y: 1.0,
                    label: "alarm".into(),
                },
                HLine {
                    y: 2.0,
                    label: "abort".into(),
                },
            ],
            ..spec
        };
        assert_eq!(sizes(&small_multiples(&banded, many(8))), [4, 4]);
    }

    #[test]
    fn log_axis_spans_at_most_six_decades_below_the_data() {
        let spec = PlotSpec {
            log_y: true,
            ..PlotSpec::default()
        };
        // Data from 1e-29 to 3: the top is the next decade (10), the floor 6 decades below 3
        // rounded down to a decade (1e-6), not 1e-29.
        let svg = render_svg(&spec, &[line("channel 1", vec![1e-29, 1e-3, 3.0])]).unwrap();
        assert_eq!(attr(&svg, "data-y-hi"), 10.0);
        assert_eq!(attr(&svg, "data-y-lo"), 1e-6);
        // A fixed range is kept as given.
        let fixed = PlotSpec {
            y_range: Some((1e-30, 1.0)),
            ..spec
        };
        let svg = render_svg(&fixed, &[line("channel 1", vec![1e-29, 1.0])]).unwrap();
        assert!((attr(&svg, "data-y-lo") / 1e-30 - 1.0).abs() < 1e-9);
    }

    #[test]
    fn every_curve_is_marked_with_its_style_and_title() {
        let spec = PlotSpec {
            bands: vec![HLine {
                y: 0.5,
                label: "alarm band".into(),
            }],
            ..PlotSpec::default()
        };
        let series = [
            line("first <one>", vec![1.0, 2.0]),
            line("second", vec![2.0, 1.0]),
        ];
        let svg = render_svg(&spec, &series).unwrap();
        // Two series and one band: three curves and three legend keys.
        assert_eq!(svg.matches("<polyline class=\"curve ").count(), 3);
        assert_eq!(svg.matches("<polyline class=\"key ").count(), 3);
        assert!(svg.contains("<title>first &lt;one&gt;</title>"));
        assert!(svg.contains("<title>alarm band</title>"));
        // Curve 0 solid, curve 1 dashed, curve 2 dotted: styles differ as well as colours.
        let el = |k: usize| {
            svg.split(&format!("class=\"curve c{k}\""))
                .nth(1)
                .unwrap()
                .split('>')
                .next()
                .unwrap()
                .to_string()
        };
        assert!(!el(0).contains("stroke-dasharray"));
        assert!(el(1).contains("stroke-dasharray=\"10 5\""));
        assert!(el(2).contains("stroke-dasharray=\"2 4\""));
    }
}
