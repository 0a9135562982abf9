//! The measured transfer functions that `slipsim correlate` and `slipsim calibrate` read
//! (UFF58 or CSV, relative to a control channel), checked against the model, and how the
//! calibration's errors map to exit codes.

use std::path::Path;

use super::error::{CliError, bad, bad_msg, failed_msg};
use slipsim::frf::c64;
use slipsim::io::{frfcsv, uff58};
use slipsim::model::Model;
use slipsim::study::calibrate::{CalibrateError, Measured, MeasuredChannel};

/// Which reader a measured file needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeasuredFormat {
    /// UFF dataset 58 / 58b.
    Uff58,
    /// CSV transfer functions.
    Csv,
}

/// Decide the format of a measured file by extension (`.uff`, `.unv`, `.uf`, `.58` / `.csv`),
/// else by content (a first line `frequency_hz…` is CSV, `-1` is UFF).
pub fn detect_format(path: &Path, bytes: &[u8]) -> Result<MeasuredFormat, CliError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("uff" | "unv" | "uf" | "58") => return Ok(MeasuredFormat::Uff58),
        Some("csv") => return Ok(MeasuredFormat::Csv),
        _ => {}
    }
    let head = String::from_utf8_lossy(&bytes[..bytes.len().min(4096)]);
    let first = head
        .trim_start_matches('\u{feff}')
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty())
        .unwrap_or("");
    if first.starts_with("frequency_hz") {
        Ok(MeasuredFormat::Csv)
    } else if first == "-1" {
        Ok(MeasuredFormat::Uff58)
    } else {
        Err(bad_msg(format!(
            "{}: cannot tell the format: expected a UFF58 file (first line \"    -1\") or a CSV \
             file (first column `frequency_hz`); name it .uff or .csv",
            path.display()
        )))
    }
}

fn model_channels(model: &Model) -> String {
    model
        .channels
        .iter()
        .map(|c| c.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Read measured transfer functions relative to `control` and check them against `model`:
/// every channel must be a channel of the model, every UFF reference must be `control`, no
/// channel twice. Errors name the dataset (UFF) or the line and column (CSV).
pub fn load_measured(path: &Path, control: &str, model: &Model) -> Result<Measured, CliError> {
    let bytes =
        std::fs::read(path).map_err(|e| bad_msg(format!("cannot read {}: {e}", path.display())))?;
    if model.channel_index(control).is_none() {
        return Err(bad_msg(format!(
            "--control `{control}`: not a channel of the model (known: {})",
            model_channels(model)
        )));
    }
    let mut channels: Vec<MeasuredChannel> = vec![];
    match detect_format(path, &bytes)? {
        MeasuredFormat::Uff58 => {
            let records = uff58::parse(&bytes)
                .map_err(|e| bad(miette::Report::new(e).wrap_err(path.display().to_string())))?;
            for (i, r) in records.iter().enumerate() {
                let Some(frf) = uff58::Frf::from_record(r) else {
                    continue;
                };
                let what = format!(
                    "{}: dataset {} ({:?})",
                    path.display(),
                    i + 1,
                    frf.description
                );
                let resp = frf.response.label();
                let refr = frf.reference.label();
                if refr != control {
                    return Err(bad_msg(format!(
                        "{what}: the reference `{refr}` is not the control channel `{control}` \
                         (give --control {refr} if that was the control)"
                    )));
                }
                if model.channel_index(&resp).is_none() {
                    return Err(bad_msg(format!(
                        "{what}: the response `{resp}` is not a channel of the model (known: {})",
                        model_channels(model)
                    )));
                }
                if channels.iter().any(|c| c.name == resp) {
                    return Err(bad_msg(format!("{what}: channel `{resp}` appears twice")));
                }
                let has_phase = matches!(r.data, uff58::Ordinate::Complex(_));
                channels.push(MeasuredChannel {
                    name: resp,
                    frequency_hz: frf.frequency_hz,
                    h: frf.h,
                    has_phase,
                });
            }
            if channels.is_empty() {
                return Err(bad_msg(format!(
                    "{}: no FRF (function type 4) or transmissibility (5) datasets",
                    path.display()
                )));
            }
        }
        MeasuredFormat::Csv => {
            let text = String::from_utf8(bytes)
                .map_err(|_| bad_msg(format!("{}: not UTF-8 text", path.display())))?;
            let csv = frfcsv::parse(&text)
                .map_err(|e| bad(miette::Report::new(e).wrap_err(path.display().to_string())))?;
            let header_line = text
                .trim_start_matches('\u{feff}')
                .lines()
                .position(|l| !l.trim().is_empty())
                .unwrap_or(0)
                + 1;
            let mut column = 2;
            for ch in &csv.channels {
                if model.channel_index(&ch.name).is_none() {
                    return Err(bad_msg(format!(
                        "{}: line {header_line}, column {column}: `{}` is not a channel of the \
                         model (known: {})",
                        path.display(),
                        ch.name,
                        model_channels(model)
                    )));
                }
                column += if ch.phase_deg.is_some() { 2 } else { 1 };
                let h: Vec<c64> = ch.to_complex();
                channels.push(MeasuredChannel {
                    name: ch.name.clone(),
                    frequency_hz: csv.frequency_hz.clone(),
                    h,
                    has_phase: ch.phase_deg.is_some(),
                });
            }
            if channels.is_empty() {
                return Err(bad_msg(format!(
                    "{}: line {header_line}: no channel columns after `frequency_hz`",
                    path.display()
                )));
            }
        }
    }
    let measured = Measured {
        control: control.to_string(),
        channels,
    };
    slipsim::study::calibrate::validate(model, &measured)
        .map_err(|e| bad_msg(format!("{}: {e}", path.display())))?;
    Ok(measured)
}

/// Classify a calibration error: problems of the input are bad input, the rest failures.
pub fn study_err(e: CalibrateError) -> CliError {
    match e {
        CalibrateError::Frf(f) => {
            let numerical = f.is_numerical();
            super::error::computed(f, numerical)
        }
        CalibrateError::NotConverged { .. } => failed_msg(e),
        other => bad_msg(other),
    }
}
