//! The bundled font: DejaVu Sans, registered once as "sans-serif" for every plot.

use std::sync::Once;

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
