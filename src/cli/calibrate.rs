//! `slipsim calibrate`: tune the model to measured transfer functions the way the thesis did
//! (§5.2.2 pin joint from the first notch of C, Eq. 5.12; §5.2.3 dampers from half-power
//! bandwidths, Eqs 5.13–5.14; numerics in [`crate::study::calibrate`]) and write the calibrated
//! test file.
//!
//! The calibrated file is the input file's text with the numbers of the changed connections'
//! `k` and `c` replaced (as bare SI numbers, N/m and kg/s, printed so that they read back
//! exactly; a missing `c` is added), and one comment line on top. Everything else — comments,
//! order, units of unchanged values — is kept. The new text is re-read and checked against the
//! calibrated model before it is written (atomically).

use std::path::PathBuf;

use serde::Serialize;

use super::common::to_json;
use super::correlate::{load_measured, study_err};
use super::{CliError, CliResult, bad_msg, failed_msg};
use crate::model::file::FileDoc;
use crate::model::{Model, load_str};
use crate::study::calibrate::{
    DampingEstimate, JointCalibration, JointParams, apply_damping, calibrate_joint,
    estimate_damping,
};

/// How to calibrate the damping.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DampingMethod {
    /// ζ from the half-power bandwidths of the measured peaks (Eq. 5.14), c = 2ζmω (Eq. 5.13).
    HalfPower,
}

/// Arguments of `slipsim calibrate`.
#[derive(Debug, Clone, clap::Args)]
pub struct CalibrateArgs {
    /// Measured transfer functions (UFF58 or CSV, as for `slipsim correlate`).
    pub measured: PathBuf,
    /// Test description (TOML) to calibrate. Without it, the embedded Los Alamos default.
    pub file: Option<PathBuf>,
    /// Control channel (the reference of the measured transfer functions).
    #[arg(long, default_value = "8")]
    pub control: String,
    /// Calibrate the pin-joint springs to the first notch of this channel (Eq. 5.12; thesis: C).
    #[arg(long, value_name = "CHANNEL")]
    pub joint_from: Option<String>,
    /// Calibrate the connection dampers.
    #[arg(long, value_enum, value_name = "METHOD")]
    pub damping: Option<DampingMethod>,
    /// The calibrated test file to write.
    #[arg(long, value_name = "CALIBRATED.toml")]
    pub out: PathBuf,
    /// JSON instead of the text summary.
    #[arg(long)]
    pub json: bool,
}

/// One changed connection.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Change {
    /// `a-b` as in the file.
    pub connection: String,
    /// Old stiffness, N/m.
    pub k_old: f64,
    /// New stiffness, N/m.
    pub k_new: f64,
    /// Old damping, kg/s.
    pub c_old: f64,
    /// New damping, kg/s.
    pub c_new: f64,
}

#[derive(Serialize)]
struct CalibrateJson<'a> {
    out: String,
    joint: Option<&'a JointCalibration>,
    damping: Option<&'a DampingEstimate>,
    changes: &'a [Change],
}

/// The changes between `old` and `new` over the listed connections (the first `n_listed`).
fn changes(old: &Model, new: &Model, n_listed: usize) -> Vec<Change> {
    (0..n_listed)
        .filter(|&i| old.connections[i] != new.connections[i])
        .map(|i| {
            let (o, n) = (&old.connections[i], &new.connections[i]);
            Change {
                connection: format!("{}-{}", old.nodes[o.a].name, old.nodes[o.b].name),
                k_old: o.k,
                k_new: n.k,
                c_old: o.c,
                c_new: n.c,
            }
        })
        .collect()
}

/// Rewrite the `k` and `c` numbers of the listed connections that differ between `old` and
/// `new` in `text` (the file `old` was read from). Returns the new text.
pub fn rewrite_connections(text: &str, old: &Model, new: &Model) -> Result<String, CliError> {
    let doc: FileDoc =
        toml::from_str(text).map_err(|e| failed_msg(format!("re-reading the test file: {e}")))?;
    // (start, end, replacement), applied from the back.
    let mut edits: Vec<(usize, usize, String)> = vec![];
    for (i, cd) in doc.connections.iter().enumerate() {
        let (o, n) = (&old.connections[i], &new.connections[i]);
        if o.k != n.k {
            let span =
                cd.k.as_ref()
                    .ok_or_else(|| failed_msg("a connection without k changed its k"))?
                    .span();
            edits.push((span.start, span.end, format!("{:e}", n.k)));
        }
        if o.c != n.c {
            match &cd.c {
                Some(c) => {
                    let span = c.span();
                    edits.push((span.start, span.end, format!("{:e}", n.c)));
                }
                None => {
                    let end = cd.k.as_ref().map_or(cd.nodes.span().end, |k| k.span().end);
                    edits.push((end, end, format!(", c = {:e}", n.c)));
                }
            }
        }
    }
    edits.sort_by_key(|e| std::cmp::Reverse(e.0));
    let mut out = text.to_string();
    for (a, b, s) in edits {
        out.replace_range(a..b, &s);
    }
    Ok(out)
}

/// Run `slipsim calibrate`.
pub fn run(args: &CalibrateArgs) -> CliResult {
    // 1. Validate.
    if args.joint_from.is_none() && args.damping.is_none() {
        return Err(bad_msg(
            "nothing to calibrate: give --joint-from CHANNEL (e.g. C) and/or --damping half-power",
        ));
    }
    let (text, name) = match &args.file {
        None => (
            crate::model::DEFAULT_TOML.to_string(),
            "<embedded default: los-alamos-t1000.toml>".to_string(),
        ),
        Some(p) => (
            std::fs::read_to_string(p)
                .map_err(|e| bad_msg(format!("cannot read {}: {e}", p.display())))?,
            p.display().to_string(),
        ),
    };
    let (model, _) = load_str(&text, &name).map_err(CliError::BadInput)?;
    let measured = load_measured(&args.measured, &args.control, &model)?;
    if let Some(ch) = &args.joint_from
        && model.channel_index(ch).is_none()
    {
        return Err(bad_msg(format!(
            "--joint-from `{ch}`: not a channel of the model"
        )));
    }
    let n_listed = toml::from_str::<FileDoc>(&text)
        .map_err(|e| failed_msg(format!("re-reading the test file: {e}")))?
        .connections
        .len();

    // 2. Compute.
    let mut new = model.clone();
    let joint = match &args.joint_from {
        Some(ch) => {
            let params = JointParams {
                channel: ch.clone(),
                ..JointParams::default()
            };
            let (m, j) = calibrate_joint(&new, &measured, &params).map_err(study_err)?;
            new = m;
            Some(j)
        }
        None => None,
    };
    let damping = match args.damping {
        Some(DampingMethod::HalfPower) => {
            let d = estimate_damping(&measured, 3.0).map_err(study_err)?;
            apply_damping(&mut new, d.zeta, d.frequency_hz);
            Some(d)
        }
        None => None,
    };
    let changed = changes(&model, &new, n_listed);
    let mut out_text = rewrite_connections(&text, &model, &new)?;
    let mut what = vec![];
    if let Some(j) = &joint {
        what.push(format!(
            "pin joint x{:.6} from the first notch of {} ({:.2} Hz)",
            j.scale, j.channel, j.measured_notch_hz
        ));
    }
    if let Some(d) = &damping {
        what.push(format!(
            "dampers from zeta = {:.5} at {:.1} Hz (half-power)",
            d.zeta, d.frequency_hz
        ));
    }
    out_text.insert_str(
        0,
        &format!(
            "# calibrated by slipsim calibrate against {}: {}\n",
            args.measured.display(),
            what.join("; ")
        ),
    );
    // Check: the new text reads back to the calibrated model.
    let (back, _) = load_str(&out_text, &args.out.display().to_string())
        .map_err(|e| failed_msg(format!("the calibrated file does not read back: {e:?}")))?;
    if back.connections != new.connections {
        return Err(failed_msg(
            "the calibrated file does not read back to the calibrated model",
        ));
    }

    // 3. Write.
    crate::io::write_atomic(&args.out, out_text.as_bytes())
        .map_err(|e| failed_msg(format!("writing {}: {e}", args.out.display())))?;
    if args.json {
        println!(
            "{}",
            to_json(&CalibrateJson {
                out: args.out.display().to_string(),
                joint: joint.as_ref(),
                damping: damping.as_ref(),
                changes: &changed,
            })?
        );
        return Ok(());
    }
    println!("{}", model.title);
    if let Some(j) = &joint {
        println!(
            "pin joint from channel {}: measured first notch {:.2} Hz",
            j.channel, j.measured_notch_hz
        );
        for (i, it) in j.iterations.iter().enumerate() {
            println!(
                "  iteration {i}: scale {:.6}, model notch {:.3} Hz",
                it.scale, it.notch_hz
            );
        }
        println!(
            "  result: pin-joint springs x{:.6}, model notch {:.3} Hz",
            j.scale, j.model_notch_hz
        );
    }
    if let Some(d) = &damping {
        println!("damping (half-power bandwidth, Eq. 5.14):");
        for (ch, p) in &d.peaks {
            println!(
                "  channel {ch}: peak {:.2} Hz, half-power {:.2}–{:.2} Hz, zeta {:.5}",
                p.frequency_hz, p.lower_hz, p.upper_hz, p.zeta
            );
        }
        println!(
            "  mean zeta {:.5} at {:.1} Hz; c = 2 zeta m omega with m = |k|/omega^2 (listed connections)",
            d.zeta, d.frequency_hz
        );
    }
    println!("changed connections (old -> new):");
    for c in &changed {
        let mut parts = vec![];
        if c.k_old != c.k_new {
            parts.push(format!("k {:.5e} -> {:.5e} N/m", c.k_old, c.k_new));
        }
        if c.c_old != c.c_new {
            parts.push(format!("c {:.5e} -> {:.5e} kg/s", c.c_old, c.c_new));
        }
        println!("  {:>5}: {}", c.connection, parts.join(", "));
    }
    println!("wrote {}", args.out.display());
    Ok(())
}
