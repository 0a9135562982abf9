//! Line plots with several labelled series, linear or logarithmic axes, decade ticks, a legend
//! and optional horizontal band lines (e.g. alarm/abort limits), as SVG or PNG.
//!
//! Text uses the bundled DejaVu Sans (registered once with plotters' `ab_glyph` renderer), so
//! PNGs look the same on every machine. Logarithmic axes are drawn in log10 space with ticks at
//! whole decades (labelled `1`, `10`, `100`, … or `1e-6`) and light lines at 2…9 × each decade.
//! Points that cannot be drawn (non-finite, or ≤ 0 on a log axis) are skipped.

use std::ops::Range;
use std::path::{Path, PathBuf};

use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, ValueFormatter};
use plotters::prelude::*;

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

fn register_font() {
    super::ensure_font();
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
struct Axis {
    log: bool,
    lo: f64,
    hi: f64,
}

impl Axis {
    fn map(&self, v: f64) -> Option<f64> {
        if !v.is_finite() || (self.log && v <= 0.0) {
            None
        } else if self.log {
            Some(v.log10())
        } else {
            Some(v)
        }
    }

    /// Decide the drawn range (in plotted space) from data extents (plotted space).
    fn new(log: bool, fixed: Option<(f64, f64)>, data: Option<(f64, f64)>) -> Option<Axis> {
        let (lo, hi) = match fixed {
            Some((a, b)) if log => (a.log10(), b.log10()),
            Some(r) => r,
            None => {
                let (a, b) = data?;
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
                .flat_map(|d| (2..10).map(move |m| f64::from(d) + f64::from(m).log10()))
                .filter(|&v| v > self.lo && v < self.hi)
                .collect();
            (bold, light)
        } else {
            let raw = (self.hi - self.lo) / 8.0;
            let mag = 10f64.powf(raw.log10().floor());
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
    let xa = Axis::new(spec.log_x, spec.x_range, extent(&|p| p.0, &[])).ok_or_else(no_data)?;
    let ya = Axis::new(spec.log_y, spec.y_range, extent(&|p| p.1, &band_y)).ok_or_else(no_data)?;
    Ok((xa, ya, all))
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    spec: &PlotSpec,
    series: &[Series],
    prepared: (Axis, Axis, Vec<Pts>),
) -> Result<(), String> {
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
    for (i, (s, p)) in series.iter().zip(pts).enumerate() {
        let c = COLOURS[i % COLOURS.len()];
        chart
            .draw_series(LineSeries::new(p, c.stroke_width(2)))
            .map_err(e)?
            .label(s.label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(2)));
    }
    for (i, b) in spec.bands.iter().enumerate() {
        let Some(y) = ya.map(b.y) else { continue };
        let c = COLOURS[(series.len() + i) % COLOURS.len()];
        chart
            .draw_series(DashedLineSeries::new(
                [(xa.lo, y), (xa.hi, y)],
                8,
                5,
                c.stroke_width(2),
            ))
            .map_err(e)?
            .label(b.label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(2)));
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
    root.present().map_err(e)?;
    Ok(())
}

/// Render a plot as SVG text.
pub fn render_svg(spec: &PlotSpec, series: &[Series]) -> Result<String, PlotError> {
    register_font();
    let prepared = prepare(spec, series)?;
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, spec.size).into_drawing_area();
        draw(root, spec, series, prepared).map_err(PlotError::Draw)?;
    }
    Ok(out)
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
                draw(root, spec, series, prepared).map_err(PlotError::Draw)?;
            }
            std::fs::rename(&tmp, path).map_err(io)
        }
        _ => Err(PlotError::Format(path.to_path_buf())),
    }
}
