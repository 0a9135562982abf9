//! Plan view of the FE table mesh (issue #21): element outlines and the named points, in
//! inches, as SVG or PNG. Reads a mesh, never computes one.

use std::path::Path;

use plotters::prelude::*;

use super::plot::PlotError;
use crate::fe::mesh::Mesh;
use crate::units::INCH;

const FONT: &str = "sans-serif";

/// What to draw: the mesh, its outline size and the named points (label, x, y in m).
#[derive(Debug, Clone, Copy)]
pub struct PlanView<'a> {
    /// Title.
    pub title: &'a str,
    /// The mesh.
    pub mesh: &'a Mesh,
    /// Table length along x, m.
    pub length: f64,
    /// Table width along y, m.
    pub width: f64,
    /// Named points: label and the mesh node carrying it.
    pub points: &'a [(String, usize)],
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    v: &PlanView,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (lx, ly) = (v.length / INCH, v.width / INCH);
    let pad = 0.04 * lx.max(ly);
    let mut chart = ChartBuilder::on(&root)
        .caption(v.title, (FONT, 22))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(56)
        .build_cartesian_2d(-pad..lx + pad, -pad..ly + pad)
        .map_err(e)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (in), excitation →")
        .y_desc("y (in)")
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .draw()
        .map_err(e)?;
    let grey = RGBColor(120, 120, 120);
    let at = |n: usize| (v.mesh.nodes[n][0] / INCH, v.mesh.nodes[n][1] / INCH);
    chart
        .draw_series(v.mesh.elements.iter().map(|el| {
            let mut p: Vec<(f64, f64)> = el.iter().map(|&n| at(n)).collect();
            p.push(p[0]);
            PathElement::new(p, grey.stroke_width(1))
        }))
        .map_err(e)?;
    let blue = RGBColor(0, 114, 178);
    for (label, node) in v.points {
        let (x, y) = at(*node);
        chart
            .draw_series(std::iter::once(Circle::new((x, y), 5, blue.filled())))
            .map_err(e)?;
        chart
            .draw_series(std::iter::once(Text::new(
                label.clone(),
                (x + 0.01 * lx, y + 0.01 * ly),
                (FONT, 16).into_font().color(&BLACK),
            )))
            .map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Draw the plan view into `path` (`.svg` or `.png`), atomically (temporary file, rename).
pub fn plan_view(path: &Path, v: &PlanView) -> Result<(), PlotError> {
    super::font::ensure_font();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let io = |source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    };
    let size = (800, 800);
    match ext.as_deref() {
        Some("svg") => {
            let mut out = String::new();
            {
                let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
                draw(root, v).map_err(PlotError::Draw)?;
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
                draw(root, v).map_err(PlotError::Draw)?;
            }
            std::fs::rename(&tmp, path).map_err(io)
        }
        _ => Err(PlotError::Format(path.to_path_buf())),
    }
}
