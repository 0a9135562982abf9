//! Log-log transfer-function plots like the thesis figures (Figs 6-3, 6-12, 6-21, 6-22):
//! frequency in Hz against |H|, curves overlaid, decade tick labels, a legend. SVG and PNG,
//! drawn by [`super::plot`] (line styles, hover titles; more than 8 curves as small multiples).

use std::path::Path;

use super::plot::{Legend, PlotSpec, Series, render_svg, small_multiples, stack_svg, stacked_plot};
use crate::math;

use crate::frf::Frf;

/// One curve: a label for the legend and |H| at frequencies in Hz.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// Legend label.
    pub label: String,
    /// Frequencies, Hz (positive, ascending).
    pub frequency_hz: Vec<f64>,
    /// Magnitudes (positive; zeros and non-finite values are skipped).
    pub magnitude: Vec<f64>,
}

/// A log-log plot of magnitudes against frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct LogLogPlot {
    /// Title above the plot.
    pub title: String,
    /// Label of the y axis (with its unit, e.g. "|H| = |Ẍp / Ẍc| (g/g)").
    pub y_label: String,
    /// The curves, drawn in order.
    pub curves: Vec<Curve>,
    /// Lowest |H| shown as a fraction of the highest (deep notches are clipped). Default 1e-5.
    pub min_ratio: f64,
}

/// ((x0, x1), (y0, y1)) of a plot, data units.
type AxisRanges = ((f64, f64), (f64, f64));

/// Size of the rendered plots, pixels.
pub const SIZE: (u32, u32) = (1000, 700);

/// Errors of plotting.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// Nothing positive to plot.
    #[error("plot `{0}` has no positive data")]
    Empty(String),
    /// The drawing backend failed.
    #[error("drawing `{title}`: {message}")]
    Draw {
        /// Which plot.
        title: String,
        /// The backend's message.
        message: String,
    },
    /// Writing the file failed.
    #[error("writing {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
}

impl LogLogPlot {
    /// A plot with the default clipping.
    pub fn new(title: impl Into<String>, y_label: impl Into<String>, curves: Vec<Curve>) -> Self {
        LogLogPlot {
            title: title.into(),
            y_label: y_label.into(),
            curves,
            min_ratio: 1e-5,
        }
    }

    /// Axis ranges: x the data's span, y whole decades around the data (clipped below).
    fn ranges(&self) -> Result<AxisRanges, PlotError> {
        let mut fx = (f64::INFINITY, f64::NEG_INFINITY);
        let mut my = (f64::INFINITY, f64::NEG_INFINITY);
        for c in &self.curves {
            for (&f, &m) in c.frequency_hz.iter().zip(&c.magnitude) {
                if f > 0.0 && m > 0.0 && f.is_finite() && m.is_finite() {
                    fx = (fx.0.min(f), fx.1.max(f));
                    my = (my.0.min(m), my.1.max(m));
                }
            }
        }
        if fx.0 >= fx.1 || my.0 > my.1 || my.0.is_infinite() {
            return Err(PlotError::Empty(self.title.clone()));
        }
        let top = math::powf(
            10.0,
            math::log10(my.1).ceil().max(math::log10(my.1) + 0.1).ceil(),
        );
        let floor = my.0.max(my.1 * self.min_ratio);
        let bottom = math::powf(10.0, math::log10(floor).floor());
        // Pad by a hair so the end decades are inside the range and get their tick labels.
        Ok((
            fx,
            (bottom * (1.0 - 1e-6), top.max(bottom * 10.0) * (1.0 + 1e-6)),
        ))
    }

    /// The plot as panels of [`super::plot`] (small multiples beyond
    /// [`super::plot::MAX_CURVES`] curves): one renderer for every line plot, with its line
    /// styles, hover titles and axis mapping.
    fn panels(&self) -> Result<Vec<(PlotSpec, Vec<Series>)>, PlotError> {
        let ((x0, x1), (y0, y1)) = self.ranges()?;
        let spec = PlotSpec {
            title: self.title.clone(),
            x_label: "Frequency (Hz)".into(),
            y_label: self.y_label.clone(),
            log_x: true,
            log_y: true,
            x_range: Some((x0, x1)),
            y_range: Some((y0, y1)),
            size: SIZE,
            legend: Legend::LowerLeft,
            ..PlotSpec::default()
        };
        let series = self
            .curves
            .iter()
            .map(|c| Series {
                label: c.label.clone(),
                x: c.frequency_hz.clone(),
                y: c.magnitude.clone(),
            })
            .collect();
        Ok(small_multiples(&spec, series))
    }

    /// Render as an SVG document.
    ///
    /// # Errors
    /// [`PlotError::Empty`] without positive data; [`PlotError::Draw`] from the backend.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        let panels = self.panels()?;
        let r = if panels.len() == 1 {
            render_svg(&panels[0].0, &panels[0].1)
        } else {
            stack_svg(&panels)
        };
        r.map_err(|e| self.draw_err(e))
    }

    fn draw_err(&self, e: super::plot::PlotError) -> PlotError {
        PlotError::Draw {
            title: self.title.clone(),
            message: e.to_string(),
        }
    }

    /// Render as PNG into `path` (atomically: a temporary file beside it, then a rename).
    ///
    /// # Errors
    /// As [`LogLogPlot::to_svg`], and [`PlotError::Io`].
    pub fn write_png(&self, path: &Path) -> Result<(), PlotError> {
        let panels = self.panels()?;
        stacked_plot(path, &panels).map_err(|e| self.draw_err(e))
    }

    /// Write `<stem>.svg` and `<stem>.png` into `dir`.
    ///
    /// # Errors
    /// As [`LogLogPlot::to_svg`] and [`LogLogPlot::write_png`].
    pub fn write_both(&self, dir: &Path, stem: &str) -> Result<(), PlotError> {
        let svg = self.to_svg()?;
        let p = dir.join(format!("{stem}.svg"));
        crate::io::write_atomic(&p, svg.as_bytes()).map_err(|source| PlotError::Io {
            path: p.display().to_string(),
            source,
        })?;
        self.write_png(&dir.join(format!("{stem}.png")))
    }
}

/// The y-axis label of transfer-function plots.
pub const H_LABEL: &str = "|H| = |Ẍp / Ẍc|  (g/g)";

/// Channels overlaid, relative to the control channel (Figs 6-3, 6-12). Unknown channel labels
/// are skipped.
pub fn channels_plot(frf: &Frf, channels: &[&str], title: &str) -> LogLogPlot {
    let curves = channels
        .iter()
        .filter_map(|&name| frf.channel(name).map(|ch| (name, ch)))
        .map(|(name, ch)| Curve {
            label: if ch.node == frf.control_node {
                format!("{name} (control)")
            } else {
                format!("channel {name}")
            },
            frequency_hz: frf.frequency_hz.clone(),
            magnitude: ch.magnitude(),
        })
        .collect();
    LogLogPlot::new(title, H_LABEL, curves)
}

/// One channel under several variants overlaid (Figs 6-21, 6-22): `(legend label, frf)` pairs.
/// Variants without the channel are skipped.
pub fn variants_plot(variants: &[(&str, &Frf)], channel: &str, title: &str) -> LogLogPlot {
    let curves = variants
        .iter()
        .filter_map(|(label, frf)| {
            frf.channel(channel).map(|ch| Curve {
                label: label.to_string(),
                frequency_hz: frf.frequency_hz.clone(),
                magnitude: ch.magnitude(),
            })
        })
        .collect();
    LogLogPlot::new(title, H_LABEL, curves)
}
