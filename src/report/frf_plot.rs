//! Log-log transfer-function plots like the thesis figures (Figs 6-3, 6-12, 6-21, 6-22):
//! frequency in Hz against |H|, curves overlaid, decade tick labels, a legend. SVG and PNG.

use std::path::Path;

use plotters::prelude::*;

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
    /// Lowest |H| shown as a fraction of the highest (deep notches are clipped). Default 1e-4.
    pub min_ratio: f64,
}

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
            min_ratio: 1e-4,
        }
    }

    /// Axis ranges: x the data's span, y whole decades around the data (clipped below).
    fn ranges(&self) -> Result<((f64, f64), (f64, f64)), PlotError> {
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
        if !(fx.0 < fx.1) || !(my.0 <= my.1) {
            return Err(PlotError::Empty(self.title.clone()));
        }
        let top = 10f64.powf(my.1.log10().ceil().max(my.1.log10() + 0.1).ceil());
        let floor = my.0.max(my.1 * self.min_ratio);
        let bottom = 10f64.powf(floor.log10().floor());
        Ok((fx, (bottom, top.max(bottom * 10.0))))
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), PlotError>
    where
        DB::ErrorType: 'static,
    {
        super::ensure_font();
        let err = |e: &dyn std::fmt::Display| PlotError::Draw {
            title: self.title.clone(),
            message: e.to_string(),
        };
        let ((x0, x1), (y0, y1)) = self.ranges()?;
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&self.title, ("sans-serif", 24))
            .margin(16)
            .x_label_area_size(56)
            .y_label_area_size(84)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_labels(40)
            .y_labels(40)
            .x_label_formatter(&decade_label)
            .y_label_formatter(&decade_label)
            .x_desc("Frequency (Hz)")
            .y_desc(&self.y_label)
            .label_style(("sans-serif", 18))
            .axis_desc_style(("sans-serif", 20))
            .bold_line_style(BLACK.mix(0.12))
            .light_line_style(TRANSPARENT)
            .draw()
            .map_err(|e| err(&e))?;
        for (i, c) in self.curves.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            let style = ShapeStyle::from(&color).stroke_width(2);
            let pts: Vec<(f64, f64)> = c
                .frequency_hz
                .iter()
                .zip(&c.magnitude)
                .filter(|(f, m)| **f > 0.0 && f.is_finite() && m.is_finite() && **m > 0.0)
                .map(|(&f, &m)| (f, m.max(y0)))
                .collect();
            chart
                .draw_series(LineSeries::new(pts, style))
                .map_err(|e| err(&e))?
                .label(&c.label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .label_font(("sans-serif", 18))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.5))
            .draw()
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
        Ok(())
    }

    /// Render as an SVG document.
    ///
    /// # Errors
    /// [`PlotError::Empty`] without positive data; [`PlotError::Draw`] from the backend.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        let mut s = String::new();
        {
            let root = SVGBackend::with_string(&mut s, SIZE).into_drawing_area();
            self.draw(root)?;
        }
        Ok(s)
    }

    /// Render as PNG into `path` (atomically: a temporary file beside it, then a rename).
    ///
    /// # Errors
    /// As [`LogLogPlot::to_svg`], and [`PlotError::Io`].
    pub fn write_png(&self, path: &Path) -> Result<(), PlotError> {
        let io = |source| PlotError::Io {
            path: path.display().to_string(),
            source,
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        // The bitmap encoder picks the format from the extension, so the temporary keeps `.png`.
        let tmp = path.with_extension("tmp-slipsim.png");
        {
            let root = BitMapBackend::new(&tmp, SIZE).into_drawing_area();
            if let Err(e) = self.draw(root) {
                let _ = std::fs::remove_file(&tmp);
                return Err(e);
            }
        }
        std::fs::rename(&tmp, path).map_err(io)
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

/// Distinct colours for overlaid curves (colour-blind-friendly order, Okabe–Ito).
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 0, 0),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 158, 115),
    RGBColor(213, 94, 0),
    RGBColor(0, 114, 178),
    RGBColor(204, 121, 167),
    RGBColor(160, 160, 40),
];

/// Label only whole decades ("10", "100", "0.01"); other grid lines stay unlabelled.
fn decade_label(v: &f64) -> String {
    let e = v.log10();
    if (e - e.round()).abs() > 1e-9 {
        return String::new();
    }
    let e = e.round() as i32;
    if (-4..=5).contains(&e) {
        let s = format!("{:.*}", (-e).max(0) as usize, 10f64.powi(e));
        s
    } else {
        format!("1e{e}")
    }
}

/// The y-axis label of transfer-function plots.
pub const H_LABEL: &str = "|H| = |Ẍp / Ẍc|  (g/g)";

/// Channels overlaid, relative to the control channel (Figs 6-3, 6-12). Unknown channel labels
/// are skipped.
pub fn channels_plot(frf: &Frf, channels: &[&str], title: &str) -> LogLogPlot {
    let curves = channels
        .iter()
        .filter_map(|&name| frf.channel(name))
        .map(|ch| Curve {
            label: if ch.node == frf.control_node {
                format!("{} (control)", ch.name)
            } else {
                format!("channel {}", ch.name)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decade_labels() {
        assert_eq!(decade_label(&100.0), "100");
        assert_eq!(decade_label(&0.01), "0.01");
        assert_eq!(decade_label(&1.0), "1");
        assert_eq!(decade_label(&200.0), "");
        assert_eq!(decade_label(&1e-6), "1e-6");
    }
}
