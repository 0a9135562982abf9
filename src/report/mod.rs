//! Reports: plots (SVG and PNG) of spectra, frequency responses and controller histories.
//! Reads results, never computes them; numerics never import this module. The HTML pages
//! (`run`, `study thesis`, `advise`) share [`html`].
//!
//! Plots use the bundled DejaVu Sans (registered once as "sans-serif" by [`ensure_font`]) so that
//! PNGs render the same on every machine.

pub mod advise_report;
pub mod font;
pub mod frf_plot;
pub mod html;
pub mod mesh_plot;
pub mod plot;
pub mod run_report;
pub mod stabilization_plot;
pub mod study_report;

pub use font::ensure_font;
pub use plot::{HLine, Legend, PlotError, PlotSpec, Series, line_plot, render_svg};
