//! Reports: plots (SVG and PNG) of spectra, frequency responses and controller histories.
//! Reads results, never computes them; numerics never import this module. The HTML pages
//! (`run`, `study thesis`, `advise`) share [`html`].
//!
//! Plots use the bundled DejaVu Sans (registered once as "sans-serif" by [`ensure_font`]) so that
//! PNGs render the same on every machine.

pub mod advise_report;
pub mod frf_plot;
pub mod html;
pub mod mesh_plot;
pub mod plot;
pub mod run_report;
pub mod stabilization_plot;
pub mod study_report;

use std::sync::Once;

pub use plot::{HLine, Legend, PlotError, PlotSpec, Series, line_plot, render_svg};

/// Register the bundled font as "sans-serif" with plotters. Idempotent; call before drawing.
pub fn ensure_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType font shipped with the crate; a failure is a build bug.
        plotters::style::register_font(
            "sans-serif",
            plotters::style::FontStyle::Normal,
            include_bytes!("../../assets/fonts/DejaVuSans.ttf"),
        )
        .unwrap_or_else(|_| panic!("the bundled DejaVuSans.ttf is not a valid font"));
    });
}
