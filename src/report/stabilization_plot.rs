//! The stabilization diagram as SVG or PNG: the physical poles of every model order (y: order)
//! against frequency (x, Hz), one marker per status, over the sum FRF (mean |H| of all FRFs)
//! drawn on a log scale mapped onto the order axis (its scale is relative, so it has no tick
//! labels of its own), with a dashed vertical line at every selected mode.

use std::path::Path;

use plotters::prelude::*;

use super::plot::PlotError;
use crate::math;
use crate::modal::ident::{PoleStatus, Stabilization};

/// Draw `diagram` with the sum FRF (`frequency_hz`, `sum_frf` of the same length) and the
/// selected mode frequencies into `path` (`.svg` or `.png`, written atomically).
///
/// # Errors
/// [`PlotError::Format`] for another extension; [`PlotError::NoData`] for an empty diagram;
/// drawing and I/O failures.
pub fn stabilization_plot(
    path: &Path,
    title: &str,
    diagram: &Stabilization,
    frequency_hz: &[f64],
    sum_frf: &[f64],
    selected_hz: &[f64],
) -> Result<(), PlotError> {
    super::font::ensure_font();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let io = |source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    };
    if diagram.orders.is_empty() {
        return Err(PlotError::NoData {
            title: title.into(),
        });
    }
    let size = (1100, 700);
    match ext.as_deref() {
        Some("svg") => {
            let mut out = String::new();
            {
                let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
                draw(root, title, diagram, frequency_hz, sum_frf, selected_hz)
                    .map_err(PlotError::Draw)?;
            }
            crate::io::write_atomic(path, out.as_bytes()).map_err(io)
        }
        Some("png") => {
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(io)?;
            }
            let tmp = path.with_extension("tmp-slipsim.png");
            {
                let root = BitMapBackend::new(&tmp, size).into_drawing_area();
                draw(root, title, diagram, frequency_hz, sum_frf, selected_hz)
                    .map_err(PlotError::Draw)?;
            }
            std::fs::rename(&tmp, path).map_err(io)
        }
        _ => Err(PlotError::Format(path.to_path_buf())),
    }
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    diagram: &Stabilization,
    frequency_hz: &[f64],
    sum_frf: &[f64],
    selected_hz: &[f64],
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (lo, hi) = diagram.band_hz;
    let omax = diagram.orders.last().map_or(2, |o| o.order) as f64 + 2.0;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(lo..hi, 0.0..omax)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("Frequency (Hz)")
        .y_desc("Model order")
        .label_style(("sans-serif", 15))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(e)?;
    // Sum FRF, log10 mapped onto [0.5, omax - 0.5].
    let pts: Vec<(f64, f64)> = frequency_hz
        .iter()
        .zip(sum_frf)
        .filter(|(f, v)| **f >= lo && **f <= hi && v.is_finite() && **v > 0.0)
        .map(|(f, v)| (*f, math::log10(*v)))
        .collect();
    if let (Some(a), Some(b)) = (
        pts.iter().map(|p| p.1).reduce(f64::min),
        pts.iter().map(|p| p.1).reduce(f64::max),
    ) && b > a
    {
        let map = |v: f64| 0.5 + (v - a) / (b - a) * (omax - 1.0);
        let grey = RGBColor(120, 120, 120);
        chart
            .draw_series(LineSeries::new(
                pts.iter().map(|&(f, v)| (f, map(v))),
                grey.stroke_width(1),
            ))
            .map_err(e)?
            .label("sum FRF (mean |H|, log scale)")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], grey));
    }
    for &f in selected_hz {
        chart
            .draw_series(DashedLineSeries::new(
                [(f, 0.0), (f, omax)],
                6,
                4,
                RGBColor(0, 0, 0).mix(0.5).stroke_width(1),
            ))
            .map_err(e)?;
    }
    let styles: [(PoleStatus, RGBColor, &str); 5] = [
        (PoleStatus::New, RGBColor(180, 180, 180), "new (o)"),
        (
            PoleStatus::Frequency,
            RGBColor(230, 159, 0),
            "frequency stable (f)",
        ),
        (
            PoleStatus::Damping,
            RGBColor(86, 180, 233),
            "f + damping (d)",
        ),
        (PoleStatus::Shape, RGBColor(204, 121, 167), "f + shape (v)"),
        (
            PoleStatus::Stable,
            RGBColor(0, 114, 178),
            "f + damping + shape (s)",
        ),
    ];
    for (status, colour, label) in styles {
        let pts: Vec<(f64, f64)> = diagram
            .orders
            .iter()
            .flat_map(|o| {
                o.poles
                    .iter()
                    .filter(move |p| p.status == status)
                    .map(move |p| (p.pole.frequency_hz, o.order as f64))
            })
            .collect();
        let filled = status == PoleStatus::Stable;
        chart
            .draw_series(pts.iter().map(|&(f, o)| {
                Circle::new(
                    (f, o),
                    3,
                    if filled {
                        colour.filled()
                    } else {
                        colour.stroke_width(1)
                    },
                )
            }))
            .map_err(e)?
            .label(label)
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, colour.filled()));
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .position(SeriesLabelPosition::UpperMiddle)
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}
