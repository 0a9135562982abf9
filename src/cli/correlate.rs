//! `slipsim correlate`: measured against predicted transfer functions per channel (overlay plots
//! like Figs 6-13…6-15), the first-notch table (measured, predicted, error %) and FRAC per
//! channel.

use std::path::PathBuf;

use serde::Serialize;

use super::common::{ModelArgs, to_json};
use super::error::{CliResult, bad_msg, failed_msg};
use super::measured::{load_measured, study_err};
use slipsim::frf::{NotchParams, c64};
use slipsim::math;
use slipsim::report::frf_plot::{Curve, H_LABEL, LogLogPlot};
use slipsim::study::calibrate::{Correlation, correlate};

/// Arguments of `slipsim correlate`.
#[derive(Debug, Clone, clap::Args)]
pub struct CorrelateArgs {
    /// Measured transfer functions: UFF58 (`.uff`, `.unv`; FRF records, response node = channel,
    /// reference = control) or CSV (`frequency_hz, <ch>, <ch>_phase_deg`).
    pub measured: PathBuf,
    #[command(flatten)]
    /// File and variants.
    pub model: ModelArgs,
    /// Control channel (the reference of the measured transfer functions).
    #[arg(long, default_value = "8")]
    pub control: String,
    /// Write overlay plots (SVG and PNG) and `correlation.json` into this directory.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Overwrite existing outputs. Without it an existing non-empty output file or directory
    /// is refused (exit 2) before any work starts.
    #[arg(long)]
    pub force: bool,
    /// JSON instead of the table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct CorrelateJson<'a> {
    measured: String,
    model: &'a str,
    #[serde(flatten)]
    correlation: &'a Correlation,
    note: &'static str,
}

const NOTE: &str = "FRAC = |sum conj(Hm) Hp|^2 / (sum |Hm|^2 sum |Hp|^2) over each channel's measured lines; \
     phase_used = false means magnitudes only (no phase in the measured data)";

/// The overlay plot of one channel.
fn overlay(c: &slipsim::study::calibrate::ChannelCorrelation, control: &str) -> LogLogPlot {
    let mag = |h: &[c64]| h.iter().map(|v| math::norm(*v)).collect::<Vec<_>>();
    LogLogPlot::new(
        format!(
            "Channel {} re control {control}: measured vs model (FRAC {:.3})",
            c.channel, c.frac
        ),
        H_LABEL,
        vec![
            Curve {
                label: "measured".into(),
                frequency_hz: c.frequency_hz.clone(),
                magnitude: mag(&c.measured),
            },
            Curve {
                label: "model".into(),
                frequency_hz: c.frequency_hz.clone(),
                magnitude: mag(&c.predicted),
            },
        ],
    )
}

/// Run `slipsim correlate`.
pub fn run(args: &CorrelateArgs) -> CliResult {
    // Outputs are checked before any work starts (issue #22, item 2).
    if let Some(p) = &args.out {
        super::common::check_output_dir(p, "--out", args.force)?;
    }
    // 1. Validate.
    let asm = args.model.assembly()?;
    let model = asm
        .lumped_only("correlate")
        .map_err(|e| bad_msg(e.to_string()))?;
    let measured = load_measured(&args.measured, &args.control, model)?;
    // 2. Compute.
    let corr = correlate(model, &measured, &NotchParams::default()).map_err(study_err)?;
    let json = to_json(&CorrelateJson {
        measured: args.measured.display().to_string(),
        model: &model.title,
        correlation: &corr,
        note: NOTE,
    })?;
    // 3. Write.
    if let Some(dir) = &args.out {
        for c in &corr.channels {
            if c.channel == corr.control {
                continue;
            }
            let stem = format!("correlate_{}", sanitize(&c.channel));
            overlay(c, &corr.control)
                .write_both(dir, &stem)
                .map_err(failed_msg)?;
        }
        let p = dir.join("correlation.json");
        slipsim::io::write_atomic(&p, json.as_bytes())
            .map_err(|e| failed_msg(format!("writing {}: {e}", p.display())))?;
    }
    if args.json {
        crate::outln!("{json}");
        return Ok(());
    }
    crate::outln!("{}", model.title);
    crate::outln!(
        "measured {} re control {} ({} channels)",
        args.measured.display(),
        corr.control,
        corr.channels.len()
    );
    crate::outln!(
        "{:>7} {:>6} {:>8} {:>6} {:>13} {:>13} {:>9}",
        "channel",
        "lines",
        "FRAC",
        "phase",
        "meas notch Hz",
        "model notch Hz",
        "error %"
    );
    let opt = |v: Option<f64>, d: usize| v.map_or("-".to_string(), |x| format!("{x:.d$}"));
    for c in &corr.channels {
        crate::outln!(
            "{:>7} {:>6} {:>8.4} {:>6} {:>13} {:>13} {:>9}",
            c.channel,
            c.lines,
            c.frac,
            if c.phase_used { "yes" } else { "no" },
            opt(c.measured_notch_hz, 1),
            opt(c.predicted_notch_hz, 1),
            opt(c.notch_error_pct, 2)
        );
    }
    if corr.channels.iter().any(|c| !c.phase_used) {
        crate::outln!("phase = no: the measured data have no phase; FRAC compares magnitudes only");
    }
    Ok(())
}

/// A channel label as a file-name fragment.
fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}
