//! Reports: plots (SVG and PNG) of spectra, frequency responses and controller histories.
//! Reads results, never computes them; numerics never import this module.

pub mod plot;

pub use plot::{HLine, PlotError, PlotSpec, Series, line_plot, render_svg};
