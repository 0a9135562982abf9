//! `slipsim calibrate`: tune the model to measured transfer functions the way the thesis did
//! (§5.2.2 pin joint from the first notch of C, Eq. 5.12; §5.2.3 dampers from half-power
//! bandwidths, Eqs 5.13–5.14; numerics in [`slipsim::study::calibrate`]) and write the calibrated
//! test file.
//!
//! The calibrated file is the input file's text with the numbers of the changed connections'
//! `k` and `c` replaced (as bare SI numbers, N/m and kg/s, printed so that they read back
//! exactly; a missing `c` is added), and one comment line on top. Everything else — comments,
//! order, units of unchanged values — is kept. The new text is re-read and checked against the
//! calibrated model before it is written (atomically).
//!
//! With `--modes` the objective is modal instead (issue #25): the measured FRFs must be
//! drive-referenced ([`slipsim::io::modalfrf`]; the base-driven model predicts the modes of FRFs
//! per unit drive acceleration), their modes are identified ([`slipsim::modal::ident`]) and the
//! `--param` groups are updated to them ([`slipsim::study::update`]: weighted frequency, damping
//! and MAC residuals, Levenberg–Marquardt on finite-difference sensitivities, bounds).

use std::path::PathBuf;

use serde::Serialize;

use super::common::to_json;
use super::error::{CliError, CliResult, bad, bad_msg, failed_msg};
use super::measured::{load_measured, study_err};
use slipsim::io::modalfrf::{self, ReadOptions, ReferenceKind};
use slipsim::modal::ident::{IdentParams, identify};
use slipsim::model::file::FileDoc;
use slipsim::model::{Model, load_str};
use slipsim::study::calibrate::{
    DampingCalibration, DampingParams, JointCalibration, JointParams, calibrate_damping,
    calibrate_joint,
};
use slipsim::study::update::{
    Pair, ParamKind, TargetMode, Targets, UpdateSettings, Weights, parse_param, update,
};

/// How to calibrate the damping.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DampingMethod {
    /// ζ from the half-power bandwidths of the measured peaks (Eq. 5.14), matched by scaling
    /// every listed damper by one factor until the model's peaks, read the same way, show it.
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
    /// Overwrite existing outputs. Without it an existing non-empty output file or directory
    /// is refused (exit 2) before any work starts.
    #[arg(long)]
    pub force: bool,
    /// JSON instead of the text summary.
    #[arg(long)]
    pub json: bool,
    /// Mode-based objective: identify the modes of the (drive-referenced) measured FRFs and
    /// update the `--param` groups to them.
    #[arg(long, conflicts_with_all = ["joint_from", "damping"])]
    pub modes: bool,
    /// A parameter for `--modes`: `k:GROUP` (springs) or `c:GROUP` (dampers), GROUP = `pin`,
    /// `all`, `within:N1,N2,…` or `N1-N2+N3-N4`, optional bounds on the factor `@LO..HI`
    /// (default 0.2..5). Repeatable.
    #[arg(long = "param", value_name = "SPEC", requires = "modes")]
    pub params: Vec<String>,
    /// Band for the identification with `--modes`, Hz, LO:HI (default: all lines).
    #[arg(long, value_name = "LO:HI", requires = "modes")]
    pub band: Option<String>,
    /// Highest LSCF model order for `--modes`.
    #[arg(long, default_value_t = 60)]
    pub order: usize,
    /// Drive labels for `--modes` (acceleration ratios must be relative to one of them).
    #[arg(long, default_value = "A,B", value_delimiter = ',')]
    pub drive: Vec<String>,
    /// Weight of the relative frequency residuals (`--modes`).
    #[arg(long, default_value_t = 1.0)]
    pub weight_frequency: f64,
    /// Weight of the relative damping-ratio residuals (`--modes`).
    #[arg(long, default_value_t = 0.1)]
    pub weight_damping: f64,
    /// Weight of the 1 − MAC residuals (`--modes`).
    #[arg(long, default_value_t = 1.0)]
    pub weight_mac: f64,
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
    damping: Option<&'a DampingCalibration>,
    #[serde(skip_serializing_if = "Option::is_none")]
    modes: Option<&'a ModesJson>,
    changes: &'a [Change],
}

/// One updated parameter in the JSON report.
#[derive(Debug, Clone, Serialize)]
pub struct ParamJson {
    /// The spec.
    pub label: String,
    /// What it scales.
    pub kind: ParamKind,
    /// The connections, `a-b`.
    pub connections: Vec<String>,
    /// The factor found (1 = unchanged).
    pub factor: f64,
    /// Bounds on the factor.
    pub bounds: (f64, f64),
    /// Whether the factor ended on a bound.
    pub at_bound: bool,
    /// ∂ln f/∂ln p per identified mode.
    pub frequency_sensitivity: Vec<f64>,
    /// ∂ln ζ/∂ln p per identified mode.
    pub damping_sensitivity: Vec<f64>,
}

/// The mode-based calibration in the JSON report.
#[derive(Debug, Clone, Serialize)]
pub struct ModesJson {
    /// The identified modes: (frequency Hz, damping ratio).
    pub identified: Vec<(f64, f64)>,
    /// The parameters.
    pub parameters: Vec<ParamJson>,
    /// Correlation before.
    pub before: Vec<Pair>,
    /// Correlation after.
    pub after: Vec<Pair>,
    /// Weighted cost before and after.
    pub cost: (f64, f64),
    /// Iterations.
    pub iterations: usize,
    /// Residual weights.
    pub weights: Weights,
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

/// Rewrite the `k` and `c` values of the listed connections that differ between `old` and
/// `new` in `text` (the file `old` was read from), each with its SI unit (`"1.2e9 N/m"`,
/// `"2409 kg/s"`; `{:e}` writes the shortest digits that read back to the same bits). Returns
/// the new text.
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
            edits.push((span.start, span.end, format!("\"{:e} N/m\"", n.k)));
        }
        if o.c != n.c {
            match &cd.c {
                Some(c) => {
                    let span = c.span();
                    edits.push((span.start, span.end, format!("\"{:e} kg/s\"", n.c)));
                }
                None => {
                    let end = cd.k.as_ref().map_or(cd.nodes.span().end, |k| k.span().end);
                    edits.push((end, end, format!(", c = \"{:e} kg/s\"", n.c)));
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
    // Outputs are checked before any work starts (issue #22, item 2).
    super::common::check_output_file(&args.out, "--out", args.force)?;
    // 1. Validate.
    if args.modes && args.params.is_empty() {
        return Err(bad_msg(
            "--modes: choose what to update with --param, e.g. --param k:pin --param c:pin",
        ));
    }
    if !args.modes && args.joint_from.is_none() && args.damping.is_none() {
        return Err(bad_msg(
            "nothing to calibrate: give --joint-from CHANNEL (e.g. C) and/or --damping half-power, \
             or --modes with --param SPEC",
        ));
    }
    let (text, name) = super::common::file_text(args.file.as_deref())?;
    let asm = slipsim::model::Assembly::from_text(&text, &name).map_err(CliError::BadInput)?;
    super::common::show_warnings(&asm);
    let model = asm
        .lumped_only("calibrate")
        .map_err(|e| bad_msg(e.to_string()))?
        .clone();
    if args.modes {
        return run_modes(args, &text, &model);
    }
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
            // After the joint: the damping stage sees the model with its calibrated joint.
            let (m, d) =
                calibrate_damping(&new, &measured, &DampingParams::default()).map_err(study_err)?;
            new = m;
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
            "dampers x{:.6} to the measured half-power zeta {:.5}",
            d.scale, d.measured_zeta
        ));
    }
    stamp_and_check(&mut out_text, "calibrate", args, &what, &new)?;

    // 3. Write.
    slipsim::io::write_atomic(&args.out, out_text.as_bytes())
        .map_err(|e| failed_msg(format!("writing {}: {e}", args.out.display())))?;
    if args.json {
        crate::outln!(
            "{}",
            to_json(&CalibrateJson {
                out: args.out.display().to_string(),
                joint: joint.as_ref(),
                damping: damping.as_ref(),
                modes: None,
                changes: &changed,
            })?
        );
        return Ok(());
    }
    crate::outln!("{}", model.title);
    if let Some(j) = &joint {
        crate::outln!(
            "pin joint from channel {}: measured first notch {:.2} Hz",
            j.channel,
            j.measured_notch_hz
        );
        for (i, it) in j.iterations.iter().enumerate() {
            crate::outln!(
                "  iteration {i}: scale {:.6}, model notch {:.3} Hz",
                it.scale,
                it.notch_hz
            );
        }
        crate::outln!(
            "  result: pin-joint springs x{:.6}, model notch {:.3} Hz",
            j.scale,
            j.model_notch_hz
        );
    }
    if let Some(d) = &damping {
        crate::outln!(
            "damping (half-power bandwidth, Eq. 5.14, on the data and on the model alike):"
        );
        for (ch, p) in &d.measured.peaks {
            crate::outln!(
                "  channel {ch}: peak {:.2} Hz, half-power {:.2}–{:.2} Hz, zeta {:.5}{}",
                p.frequency_hz,
                p.lower_hz,
                p.upper_hz,
                p.zeta,
                if d.matched.contains(ch) {
                    ""
                } else {
                    " (no model peak near it: not used)"
                }
            );
        }
        crate::outln!(
            "  measured mean zeta {:.5}; model {:.5} before, {:.5} after: every listed damper x{:.6} ({} iterations)",
            d.measured_zeta,
            d.model_zeta_before,
            d.model_zeta_after,
            d.scale,
            d.iterations
        );
    }
    print_changes(&changed, &args.out);
    Ok(())
}

/// The `--modes` path of [`run`].
fn run_modes(args: &CalibrateArgs, text: &str, model: &Model) -> CliResult {
    // 1. Validate.
    let params = args
        .params
        .iter()
        .map(|s| parse_param(s, model).map_err(bad_msg))
        .collect::<Result<Vec<_>, _>>()?;
    for (w, name) in [
        (args.weight_frequency, "--weight-frequency"),
        (args.weight_damping, "--weight-damping"),
        (args.weight_mac, "--weight-mac"),
    ] {
        if !(w.is_finite() && w >= 0.0) {
            return Err(bad_msg(format!("{name} {w}: must be a number ≥ 0")));
        }
    }
    let band = args
        .band
        .as_deref()
        .map(|b| super::common::parse_lo_hi("--band", b))
        .transpose()?;
    let options = ReadOptions {
        drive: args.drive.iter().map(|s| s.trim().to_string()).collect(),
    };
    let measured = modalfrf::read(&args.measured, &options)
        .map_err(|e| bad(miette::Report::new(e).wrap_err(args.measured.display().to_string())))?;
    if let Some(q) = measured
        .quantities
        .iter()
        .find(|q| q.reference != ReferenceKind::DriveAcceleration)
    {
        return Err(bad_msg(format!(
            "{}: the FRFs are {}; the model is base-driven and predicts the modes of FRFs per \
             unit drive acceleration only (a force or voltage drive is not modelled yet)",
            args.measured.display(),
            q.name()
        )));
    }
    for c in &measured.data.channels {
        if model.channel_index(&c.response).is_none() && model.node_index(&c.response).is_none() {
            return Err(bad_msg(format!(
                "{}: response `{}` is not a channel or node of the model",
                args.measured.display(),
                c.response
            )));
        }
    }
    let n_listed = toml::from_str::<FileDoc>(text)
        .map_err(|e| failed_msg(format!("re-reading the test file: {e}")))?
        .connections
        .len();

    // 2. Compute.
    let id = identify(
        &measured.data,
        &IdentParams {
            band_hz: band,
            max_order: args.order,
            ..IdentParams::default()
        },
    )
    .map_err(|e| match e {
        slipsim::modal::ident::IdentError::Numerical(_) => super::error::computed(e, true),
        other => bad_msg(other),
    })?;
    if id.modes.is_empty() {
        return Err(failed_msg("no stable modes were identified in the band"));
    }
    let targets = Targets {
        responses: measured
            .data
            .channels
            .iter()
            .map(|c| c.response.clone())
            .collect(),
        modes: id
            .modes
            .iter()
            .map(|m| TargetMode {
                frequency_hz: m.frequency_hz,
                damping_ratio: m.damping_ratio,
                shape: m.residues.clone(),
            })
            .collect(),
    };
    let settings = UpdateSettings {
        weights: Weights {
            frequency: args.weight_frequency,
            damping: args.weight_damping,
            mac: args.weight_mac,
        },
        ..UpdateSettings::default()
    };
    let u = update(model, &params, &targets, &settings).map_err(failed_msg)?;
    let new = u.model.clone();
    let changed = changes(model, &new, n_listed);
    if new.connections[n_listed..] != model.connections[n_listed..] {
        return Err(bad_msg(
            "a --param group holds plate or test-mass connections, which the file does not list \
             (use listed connections only)",
        ));
    }
    let mut out_text = rewrite_connections(text, model, &new)?;
    let what: Vec<String> = u
        .params
        .iter()
        .zip(&u.factors)
        .map(|(p, f)| format!("{} x{f:.6}", p.label))
        .collect();
    stamp_and_check(&mut out_text, "calibrate --modes", args, &what, &new)?;
    let conn_name = |i: usize| {
        let c = &model.connections[i];
        format!("{}-{}", model.nodes[c.a].name, model.nodes[c.b].name)
    };
    let report = ModesJson {
        identified: id
            .modes
            .iter()
            .map(|m| (m.frequency_hz, m.damping_ratio))
            .collect(),
        parameters: u
            .params
            .iter()
            .enumerate()
            .map(|(j, p)| ParamJson {
                label: p.label.clone(),
                kind: p.kind,
                connections: p.connections.iter().map(|&i| conn_name(i)).collect(),
                factor: u.factors[j],
                bounds: p.bounds,
                at_bound: u.at_bound[j],
                frequency_sensitivity: u.frequency_sensitivity.iter().map(|r| r[j]).collect(),
                damping_sensitivity: u.damping_sensitivity.iter().map(|r| r[j]).collect(),
            })
            .collect(),
        before: u.before.clone(),
        after: u.after.clone(),
        cost: u.cost,
        iterations: u.iterations,
        weights: settings.weights,
    };

    // 3. Write.
    slipsim::io::write_atomic(&args.out, out_text.as_bytes())
        .map_err(|e| failed_msg(format!("writing {}: {e}", args.out.display())))?;
    if args.json {
        crate::outln!(
            "{}",
            to_json(&CalibrateJson {
                out: args.out.display().to_string(),
                joint: None,
                damping: None,
                modes: Some(&report),
                changes: &changed,
            })?
        );
        return Ok(());
    }
    crate::outln!("{}", model.title);
    crate::outln!(
        "modes identified from {} ({} FRFs): {}",
        args.measured.display(),
        measured.data.channels.len(),
        report
            .identified
            .iter()
            .map(|(f, z)| format!("{f:.2} Hz (ζ {:.3} %)", 100.0 * z))
            .collect::<Vec<_>>()
            .join(", ")
    );
    crate::outln!("parameters (factor on today's values; sensitivity ∂ln f/∂ln p per mode):");
    for p in &report.parameters {
        crate::outln!(
            "  {:<28} x{:.5}{}  bounds {}..{}  [{}]",
            p.label,
            p.factor,
            if p.at_bound { " (at bound)" } else { "" },
            p.bounds.0,
            p.bounds.1,
            p.frequency_sensitivity
                .iter()
                .map(|v| format!("{v:+.4}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    crate::outln!("correlation  measured              before                      after");
    crate::outln!("mode   f Hz     ζ %      f Hz     ζ %    MAC       f Hz     ζ %    MAC");
    for (b, a) in report.before.iter().zip(&report.after) {
        let fmt = |p: &Pair| match (p.model_frequency_hz, p.model_damping_ratio) {
            (Some(f), Some(z)) => format!("{f:>8.2} {:>7.3} {:>6.4}", 100.0 * z, p.mac),
            _ => "   (unpaired)          ".to_string(),
        };
        crate::outln!(
            "{:>4} {:>8.2} {:>7.3}  {}   {}",
            b.target + 1,
            b.frequency_hz,
            100.0 * b.damping_ratio,
            fmt(b),
            fmt(a)
        );
    }
    crate::outln!(
        "cost {:.4e} -> {:.4e} in {} iterations",
        report.cost.0,
        report.cost.1,
        report.iterations
    );
    print_changes(&changed, &args.out);
    Ok(())
}

/// Head the calibrated file with what was done, and check that it reads back to the calibrated
/// model `new`.
fn stamp_and_check(
    out_text: &mut String,
    how: &str,
    args: &CalibrateArgs,
    what: &[String],
    new: &slipsim::model::Model,
) -> Result<(), CliError> {
    out_text.insert_str(
        0,
        &format!(
            "# calibrated by slipsim {how} against {}: {}\n",
            args.measured.display(),
            what.join("; ")
        ),
    );
    let (back, _) = load_str(out_text, &args.out.display().to_string())
        .map_err(|e| failed_msg(format!("the calibrated file does not read back: {e:?}")))?;
    if back.connections != new.connections {
        return Err(failed_msg(
            "the calibrated file does not read back to the calibrated model",
        ));
    }
    Ok(())
}

/// The changed connections (old → new) and the file written.
fn print_changes(changed: &[Change], out: &std::path::Path) {
    crate::outln!("changed connections (old -> new):");
    for c in changed {
        let mut parts = vec![];
        if c.k_old != c.k_new {
            parts.push(format!("k {:.5e} -> {:.5e} N/m", c.k_old, c.k_new));
        }
        if c.c_old != c.c_new {
            parts.push(format!("c {:.5e} -> {:.5e} kg/s", c.c_old, c.c_new));
        }
        crate::outln!("  {:>5}: {}", c.connection, parts.join(", "));
    }
    crate::outln!("wrote {}", out.display());
}
